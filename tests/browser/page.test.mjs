// The page of `advisor serve` in a real browser (Debian's Chromium driven by playwright-core):
// it loads; moving the response-time slider changes the braking time and the plotted curve; the
// metrics it shows are `advisor simulate --format json`'s for the design it shows (run as the
// command line the page gives); Optimize and Control move the sliders onto the command line's
// recommendation, and Control takes a target range in its target field. Served with a problem file that is not the paper's (problems/press.toml, a
// 63/36 mm, 500 mm press of 80-160 kg), the page starts at that problem's duty, and its Optimize
// and Control show their answers (the command line's numbers), Control's with the rule table,
// the landing errors per load, the Structured Text and the move under the rule. Screenshots:
// target/serve-browser.png and target/serve-press.png (the whole pages, after the tests), and
// docs/serve.png and docs/serve-press.png (the README's and the guide's).
import { chromium } from "playwright-core";
import { execFileSync } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import assert from "node:assert/strict";
import { advisor, root, startServer } from "./serve.mjs";

const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
let passed = 0, failed = 0;
// The page writes a value with 10 significant digits: equal to that, relative to its size.
const close = (shown, value) => Math.abs(shown - value) <= 1e-9 * Math.max(1, Math.abs(value));
async function check(name, f) {
  const t0 = Date.now();
  try {
    await f();
    passed += 1;
    console.log(`ok - ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    failed += 1;
    console.log(`not ok - ${name}\n${e.stack}`);
  }
}

// The command line the page shows, run: its JSON.
function runShown(command, cwd) {
  const words = command.split(" ");
  assert.equal(words[0], "advisor");
  assert.ok(!command.includes("'"), `a quoted word: ${command}`);
  let out;
  try {
    out = execFileSync(advisor, words.slice(1), { encoding: "utf8", cwd });
  } catch (e) {
    // exit 1 (a limit not met) still prints its JSON
    if (e.status !== 1) throw e;
    out = e.stdout;
  }
  return JSON.parse(out);
}

const server = await startServer();
const profile = mkdtempSync(path.join(tmpdir(), "advisor-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath,
  headless: true,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
  viewport: { width: 1440, height: 1000 },
});
const page = context.pages()[0] || await context.newPage();
const external = [];
// The servers the page is served by (the paper's, then the press's): the first page may still
// poll its own server's status while the second server starts, which is not "elsewhere".
const serving = [server.url];
page.on("request", (r) => { if (!serving.some((u) => r.url().startsWith(u)) && !r.url().startsWith("data:") && !r.url().startsWith("blob:")) external.push(r.url()); });
const errors = [];
page.on("pageerror", (e) => { errors.push(String(e)); console.log(`  page error: ${e}`); });

const views = async () => Number(await page.evaluate(() => document.body.dataset.views || 0));
const shown = async () => page.evaluate(() => {
  const v = (id) => document.getElementById(id);
  const out = {};
  for (const k of ["steady_speed", "braking_time", "peak_pressure", "min_pressure", "stopping_distance"]) {
    out[k] = { value: Number(v(`m-${k}`).dataset.value), text: v(`m-${k}`).textContent, detail: v(`d-${k}`).textContent };
  }
  out.margin = Number(v("m-peak_pressure").dataset.margin);
  out.plot = v("plot").src;
  out.command = v("cmd-view").textContent;
  out.warnings = [...document.querySelectorAll("#warnings li")].map(l => l.textContent);
  return out;
});

// The page's metrics against the command line's for the design the page shows.
function sameAsCli(s) {
  const cli = runShown(s.command);
  const m = cli.metrics;
  assert.equal(s.steady_speed.value, m.steady_speed_m_s);
  assert.equal(s.braking_time.value, m.braking_time_s);
  assert.equal(s.peak_pressure.value, m.peak_pressure_pa);
  assert.equal(s.min_pressure.value, m.min_pressure_pa);
  assert.equal(s.stopping_distance.value, m.stopping_distance_m);
  assert.equal(s.braking_time.text, `${m.braking_time_s.toFixed(4)} s`);
  assert.equal(s.peak_pressure.text, `${(m.peak_pressure_pa / 1e6).toFixed(3)} MPa`);
  assert.equal(s.stopping_distance.text, `${(m.stopping_distance_m * 1e3).toFixed(3)} mm`);
  assert.ok(Math.abs(s.margin - (20.63e6 - m.rating_pressure_pa)) < 1, "margin to pmax, on the rating pressure");
  assert.deepEqual(s.warnings.filter(w => !w.startsWith("no warnings")), cli.warnings);
  return cli;
}

try {
  await check("the page loads and shows the default design's metrics, as simulate prints them", async () => {
    await page.goto(server.url + "/");
    await page.waitForFunction(() => Number(document.body.dataset.views || 0) >= 1, null, { timeout: 20000 });
    const s = await shown();
    assert.ok(s.plot.startsWith("data:image/svg+xml"), "a time-history figure");
    assert.match(s.command, /^advisor simulate /);
    sameAsCli(s);
    assert.match(s.min_pressure.detail, /vapour pressure/);
    assert.match(s.peak_pressure.detail, /margin to pmax/);
    await page.waitForFunction(() => document.getElementById("envelope-plot").src.startsWith("data:"), null, { timeout: 20000 });
  });

  await check("moving the response-time slider changes the braking time and the curve, as simulate says", async () => {
    const before = await shown();
    const n = await views();
    const t0 = Date.now();
    await page.locator("#response_time-range").fill("30");
    await page.waitForFunction((n) => Number(document.body.dataset.views) > n, n, { timeout: 10000 });
    const endToEnd = Date.now() - t0;
    const after = await shown();
    assert.notEqual(after.braking_time.text, before.braking_time.text);
    assert.notEqual(after.plot, before.plot);
    assert.match(after.command, /--response-time 30ms/);
    const cli = sameAsCli(after);
    assert.equal(cli.inputs.response_time_s, 0.03);
    const [ms, shownMs] = await page.evaluate(() => [document.body.dataset.lastViewMs, document.body.dataset.changeToShownMs]);
    console.log(`  slider moved to new metrics drawn: ${shownMs} ms in the page (its request ${ms} ms; ${endToEnd} ms as the test driver sees it)`);
    assert.ok(Number(shownMs) < 1000, `${shownMs} ms`);
  });

  await check("typed values with their units reach the kernel: 420 um is 0.42 mm", async () => {
    const n = await views();
    await page.selectOption("#opening-unit", "um");
    await page.fill("#opening-number", "420");
    await page.waitForFunction((n) => Number(document.body.dataset.views) > n, n, { timeout: 10000 });
    await page.waitForFunction(() => document.getElementById("cmd-view").textContent.includes("--opening 0.42mm"), null, { timeout: 10000 });
    sameAsCli(await shown());
  });

  await check("a refused value says why, as the command line does, and dims the last design's values", async () => {
    await page.selectOption("#opening-unit", "mm");
    await page.fill("#opening-number", "100");
    await page.waitForFunction(() => document.body.classList.contains("stale"), null, { timeout: 10000 });
    const message = await page.textContent("#view-error");
    assert.match(message, /opening: 100 mm is out of range, allowed \[0\.001, 50 mm\]/);
    const n = await views();
    await page.fill("#opening-number", "0.42");
    await page.waitForFunction((n) => Number(document.body.dataset.views) > n, n, { timeout: 10000 });
    assert.equal(await page.evaluate(() => document.body.classList.contains("stale")), false);
    assert.equal(await page.textContent("#view-error"), "");
  });

  await check("Optimize moves the sliders onto the command line's recommendation", async () => {
    await page.locator("#mass-range").fill("47");
    await page.fill("#env-lo", "47");
    await page.fill("#env-hi", "47");
    await page.uncheck("#env-retract");
    await page.click("#optimize");
    await page.waitForFunction(() => document.body.dataset.jobDone === "1", null, { timeout: 60000 });
    const command = await page.textContent("#cmd-job");
    assert.match(command, /^advisor optimize --pmax 20.63MPa --physics paper --mass 47kg --direction extend /);
    const cli = runShown(command);
    const d = cli.design;
    const number = async (k) => Number(await page.inputValue(`#${k}-number`));
    assert.ok(close(await number("opening"), d.opening_m * 1e3), "opening");
    assert.ok(close(await number("response_time"), d.response_time_s * 1e3), "response time");
    for (const k of ["throttle_a", "throttle_b"]) {
      assert.equal(await page.isChecked(`#${k}-on`), d[`${k}_m2`] !== null, k);
    }
    const text = await page.textContent("#job-text");
    assert.match(text, /the sliders show the recommended design/);
    // The view follows: its metrics are the recommended design's (at 47 kg, extend).
    await page.waitForFunction((c) => document.getElementById("cmd-view").textContent.includes(c), `--response-time ${String(Number((d.response_time_s * 1e3).toPrecision(10)))}ms`, { timeout: 10000 });
    const s = await shown();
    sameAsCli(s);
    assert.equal(s.braking_time.text, `${cli.metrics.braking_time_s.toFixed(4)} s`);
  });

  await check("Control moves the sliders onto advisor control's design", async () => {
    await page.click("#control");
    await page.waitForFunction(() => document.body.dataset.jobDone === "2", null, { timeout: 60000 });
    const command = await page.textContent("#cmd-job");
    assert.match(command, /^advisor control --from 100mm --target 600mm --tolerance 0.5mm --pmax 20.63MPa /);
    const d = runShown(command).design;
    const shown = async (k) => Number(await page.inputValue(`#${k}-number`));
    assert.ok(close(await shown("opening"), d.opening_m * 1e3), `opening ${await shown("opening")} mm, the answer's ${d.opening_m * 1e3}`);
    assert.ok(close(await shown("response_time"), d.response_time_s * 1e3), `response time ${await shown("response_time")} ms, the answer's ${d.response_time_s * 1e3}`);
  });

  await check("Control takes a target range in its target field: the command line's answer per load and target, the view's move to the farthest target", async () => {
    await page.fill("#move-target", "300mm..600mm");
    await page.click("#control");
    await page.waitForFunction(() => document.body.dataset.jobDone === "3", null, { timeout: 120000 });
    const command = await page.textContent("#cmd-job");
    assert.match(command, /^advisor control --from 100mm --target 300mm\.\.600mm --tolerance 0.5mm --pmax 20.63MPa /);
    const cli = runShown(command);
    assert.deepEqual(cli.results.targets_m, [0.3, 0.45, 0.6]);
    assert.match(await page.textContent("#answer-title"), /^Control: move 100\.0 → 300\.0 \.\. 600\.0 mm \(3 targets\) ±0\.500 mm/);
    const answer = await page.textContent("#answer-body");
    assert.ok(answer.includes(`worst cycle time ${cli.results.worst_cycle_time_s.toFixed(4)} s`), "the worst cycle time");
    for (const r of cli.rules) {
      for (const lead of r.leads_m) assert.ok(answer.includes((lead * 1e3).toFixed(3)), `the lead ${lead} m`);
    }
    const rows = await page.evaluate(() => {
      const head = [...document.querySelectorAll("#answer-body h3")].find(e => e.textContent.startsWith("landing error per load and target"));
      const t = head.nextElementSibling;
      return { head: [...t.querySelectorAll("th")].map(c => c.textContent), rows: [...t.querySelectorAll("tr")].slice(1).map(r => [...r.children].map(c => c.textContent)) };
    });
    const col = rows.head.indexOf("move mm");
    assert.ok(col > 0, `a move column: ${rows.head}`);
    assert.equal(rows.rows.length, cli.results.points.length);
    const moves = rows.rows.map(r => r[col]);
    for (const t of ["300.0", "375.0", "450.0", "525.0", "600.0"]) assert.ok(moves.includes(`100.0 → ${t}`), `the move to ${t} mm: ${moves}`);
    const points = [...cli.results.points].sort((a, b) => a.direction.localeCompare(b.direction) || a.mass_kg - b.mass_kg || a.start_m - b.start_m || a.target_m - b.target_m);
    points.forEach((p, i) => assert.equal(rows.rows[i][3], `${(p.error_min_m * 1e3).toFixed(4)} .. ${(p.error_max_m * 1e3).toFixed(4)}`));
    // The Structured Text of the range: the proven targets.
    await page.waitForFunction(() => document.getElementById("st-text").textContent.includes("EXT_TARGET_MIN_MM"), null, { timeout: 10000 });
    await page.waitForFunction(() => document.body.dataset.view === "move" && document.getElementById("cmd-view").textContent.includes("--rule"), null, { timeout: 20000 });
    assert.match(await page.textContent("#view-title"), /^Move 100\.0 → 600\.0 mm under the rule \(extend, /);
    await page.fill("#move-target", "600");
  });

  await check("the page loaded nothing from elsewhere and raised no script error", async () => {
    assert.deepEqual(external, []);
    assert.deepEqual(errors, []);
  });

  mkdirSync(path.join(root, "target"), { recursive: true });
  await page.waitForTimeout(500);
  await page.screenshot({ path: path.join(root, "target/serve-browser.png"), fullPage: true });
  if (process.env.UPDATE_README_SCREENSHOT) {
    // The README's: the recommendation over the load range in both directions.
    await page.fill("#env-lo", "17");
    await page.fill("#env-hi", "57");
    await page.check("#env-retract");
    await page.click("#optimize");
    await page.waitForFunction(() => document.body.dataset.jobDone === "4", null, { timeout: 60000 });
    await page.waitForTimeout(3000);
    await page.screenshot({ path: path.join(root, "docs/serve.png"), fullPage: true });
  }
} finally {
  await server.stop();
}

// The same page served with a problem file of another machine.
const press = path.join(root, "problems/press.toml");
const pressServer = await startServer(["--problem", press]);
serving.push(pressServer.url);
try {
  const text = async (id) => page.textContent(`#${id}`);
  await check("served with press.toml, the page starts at the problem's duty: its mass, an envelope around it, a move inside its stroke", async () => {
    await page.goto(pressServer.url + "/");
    await page.waitForFunction(() => Number(document.body.dataset.views || 0) >= 1, null, { timeout: 20000 });
    assert.match(await text("problem"), /^problem .*press\.toml \(fingerprint [0-9a-f]{16}\): 5 parameters differ from the paper's: .*stroke 500 mm/);
    assert.equal(Number(await page.inputValue("#mass-number")), 120);
    assert.ok(Number(await page.getAttribute("#mass-range", "max")) >= 160, "the mass slider reaches the envelope's heaviest mass");
    assert.equal(await page.inputValue("#env-lo"), "80");
    assert.equal(await page.inputValue("#env-hi"), "160");
    assert.equal(await page.isChecked("#env-extend"), true);
    assert.equal(await page.isChecked("#env-retract"), true);
    assert.equal(await page.inputValue("#move-from"), "62.5");
    assert.equal(await page.inputValue("#move-target"), "375");
    const s = await shown();
    assert.match(s.command, /^advisor simulate --problem \S*press\.toml /);
    sameAsCli(s);
  });

  await check("Optimize on press.toml shows the command line's answer: baseline against recommended at their points, gain, warnings, notes, frontier", async () => {
    await page.click("#optimize");
    await page.waitForFunction(() => document.body.dataset.jobDone === "1", null, { timeout: 120000 });
    const command = await text("cmd-job");
    assert.match(command, /^advisor optimize --problem \S*press\.toml --pmax 20\.63MPa --physics paper --mass 80kg\.\.160kg --direction extend,retract /);
    const cli = runShown(command);
    const answer = await text("answer-body");
    const w = cli.envelope.worst, bw = cli.envelope.baseline_worst;
    assert.ok(answer.includes(`${w.braking_time_s.toFixed(4)} s`), "the recommended worst braking time");
    assert.ok(answer.includes(`${bw.braking_time_s.toFixed(4)} s`), "the baseline's worst braking time");
    assert.ok(answer.includes(`${w.at.mass_kg} kg ${w.at.direction}`), "the point of the worst braking time");
    assert.ok(answer.includes(`(${cli.improvement.braking_time_percent.toFixed(1)} %)`), "the gain");
    const items = (h) => page.evaluate((h) => {
      const head = [...document.querySelectorAll("#answer-body h3")].find(e => e.textContent === h);
      const next = head && head.nextElementSibling;
      return next && next.tagName === "UL" ? [...next.querySelectorAll("li")].map(l => l.textContent) : [];
    }, h);
    assert.deepEqual(await items("warnings"), cli.warnings);
    assert.ok(cli.warnings.some(w => w.includes("pump pressure 16 MPa")), "the 16 MPa supply is outside the paper's range");
    assert.deepEqual(await items("notes"), cli.notes);
    const frontierRows = await page.evaluate(() => {
      const head = [...document.querySelectorAll("#answer-body h3")].find(e => e.textContent.startsWith("frontier"));
      return head ? [...head.nextElementSibling.querySelectorAll("tr")].slice(1).map(tr => [...tr.querySelectorAll("td")].map(td => td.textContent)) : [];
    });
    assert.equal(frontierRows.length, cli.frontier.length);
    // Each row names the points where its braking time and its peak are worst, as the JSON does.
    frontierRows.forEach((cells, i) => {
      const f = cli.frontier[i];
      assert.ok(cells[2].startsWith(`${f.braking_time_at.mass_kg} kg ${f.braking_time_at.direction}`), `row ${i}: ${cells}`);
      assert.ok(cells[4].startsWith(`${f.peak_pressure_at.mass_kg} kg ${f.peak_pressure_at.direction}`), `row ${i}: ${cells}`);
    });
    assert.ok(close(Number(await page.inputValue("#opening-number")), cli.design.opening_m * 1e3), "the sliders hold the design");
  });

  await check("Control on press.toml shows the rule table, the landing error per load, the worst cycle time and the Structured Text, and the view is the move under the rule", async () => {
    await page.click("#control");
    await page.waitForFunction(() => document.body.dataset.jobDone === "2", null, { timeout: 180000 });
    const command = await text("cmd-job");
    assert.match(command, /^advisor control --from 62\.5mm --target 375mm --tolerance 0\.5mm --pmax 20\.63MPa --problem \S*press\.toml |^advisor control --problem \S*press\.toml --from 62\.5mm --target 375mm --tolerance 0\.5mm /);
    const cli = runShown(command);
    assert.equal(cli.results.feasible, true, "the move is landed");
    const answer = await text("answer-body");
    assert.ok(answer.includes(`worst cycle time ${cli.results.worst_cycle_time_s.toFixed(4)} s`), "the worst cycle time");
    for (const r of cli.rules) {
      for (const lead of r.leads_m) assert.ok(answer.includes((lead * 1e3).toFixed(3)), `the lead ${lead} m`);
    }
    const pointRows = await page.evaluate(() => {
      const head = [...document.querySelectorAll("#answer-body h3")].find(e => e.textContent.startsWith("landing error per load"));
      return [...head.nextElementSibling.querySelectorAll("tr")].slice(1).map(r => [...r.children].map(c => c.textContent));
    });
    assert.equal(pointRows.length, cli.results.points.length);
    // in the command line's order: by direction, then mass
    const points = [...cli.results.points].sort((a, b) => a.direction.localeCompare(b.direction) || a.mass_kg - b.mass_kg);
    points.forEach((p, i) => {
      assert.equal(pointRows[i][0], p.direction);
      assert.equal(pointRows[i][3], `${(p.error_min_m * 1e3).toFixed(4)} .. ${(p.error_max_m * 1e3).toFixed(4)}`);
    });
    assert.ok(answer.includes(`throttle A ${cli.throttles.a}, throttle B ${cli.throttles.b}`), "the throttles as the rule file states them");
    await page.waitForFunction(() => document.body.dataset.structuredText === "1", null, { timeout: 10000 });
    const st = await text("st-text");
    assert.match(st, /FUNCTION_BLOCK/);
    assert.ok(st.includes(cli.problem.fingerprint), "the Structured Text names the problem's fingerprint");
    // The view: the move under the rule, its command line runs the downloaded rule file.
    await page.waitForFunction(() => document.body.dataset.view === "move" && document.getElementById("cmd-view").textContent.includes("--rule"), null, { timeout: 20000 });
    assert.match(await text("view-title"), /^Move 62\.5 → 375\.0 mm under the rule \(extend, 120kg\)/);
    // The rule file the page offers is the command line's answer.
    const rule = JSON.stringify(cli, null, 2);
    const offered = await page.evaluate(() => document.getElementById("download-rule").dataset.fingerprint);
    assert.equal(offered, cli.problem.fingerprint);
    const dir = mkdtempSync(path.join(tmpdir(), "advisor-rule-"));
    try {
      writeFileSync(path.join(dir, "rule.json"), rule);
      const s = await shown();
      assert.match(s.command, /^advisor simulate --rule rule\.json /);
      const replay = runShown(s.command, dir);
      assert.equal(s.stopping_distance.value, replay.metrics.stopping_distance_m);
      assert.ok(Math.abs(replay.metrics.final_position_m - 0.375) <= 0.0005, `landed at ${replay.metrics.final_position_m} m`);
    } finally {
      rmSync(dir, { recursive: true, force: true });
    }
    // The answer of Control with the view on the move, for the guide.
    await page.waitForTimeout(1000);
    await page.screenshot({ path: path.join(root, "target/serve-press.png"), fullPage: true });
    if (process.env.UPDATE_README_SCREENSHOT) {
      await page.screenshot({ path: path.join(root, "docs/serve-press.png"), fullPage: true });
    }
    // A change of the design leaves the move.
    const n = await views();
    await page.locator("#response_time-range").fill("20");
    await page.waitForFunction((n) => Number(document.body.dataset.views) > n, n, { timeout: 10000 });
    assert.equal(await page.evaluate(() => document.body.dataset.view), "pulse");
  });

  await check("the press page loaded nothing from elsewhere and raised no script error", async () => {
    assert.deepEqual(external, []);
    assert.deepEqual(errors, []);
  });
} finally {
  await context.close();
  rmSync(profile, { recursive: true, force: true });
  await pressServer.stop();
}
console.log(`browser: ${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
