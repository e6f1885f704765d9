//! The design report and the control-program settings: every section is
//! there, its numbers are the optimizer's, the HTML is self-contained, and the switch-off lead of
//! the recommended design is `simulate`'s stopping distance.

use crate::common;
use common::*;

use advisor::optimize::Design;
use advisor::problem::Problem;
use advisor::report::control::CONTROL_COLUMNS;
use advisor::report::design::SECTIONS;
use advisor::simulate::{simulate, Options};
use advisor::units::{format_quantity, Dim};
use serde_json::Value;
use std::path::Path;

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn design_of(v: &Value) -> Design {
    let area = |k: &str| v[k].as_f64();
    Design {
        opening_m: v["opening_m"].as_f64().unwrap(),
        response_time_s: v["response_time_s"].as_f64().unwrap(),
        throttle_a_m2: area("throttle_a_m2"),
        throttle_b_m2: area("throttle_b_m2"),
        relief_pressure_pa: v["relief_pressure_pa"].as_f64(),
    }
}

/// The numbers the report must show, formatted as it formats them.
fn expected_numbers(json: &Value) -> Vec<String> {
    let mut out = Vec::new();
    for key in ["design", "baseline"] {
        let (d, m) = if key == "design" {
            (&json["design"], &json["metrics"])
        } else {
            (&json["baseline"]["design"], &json["baseline"]["metrics"])
        };
        out.push(format!("{:.4} s", m["braking_time_s"].as_f64().unwrap()));
        out.push(format!(
            "{:.3} MPa",
            m["peak_pressure_pa"].as_f64().unwrap() / 1e6
        ));
        out.push(format!(
            "{:.4} m/s",
            m["steady_speed_m_s"].as_f64().unwrap()
        ));
        out.push(format_quantity(
            d["opening_m"].as_f64().unwrap(),
            Dim::Length,
        ));
        out.push(format_quantity(
            d["response_time_s"].as_f64().unwrap(),
            Dim::Time,
        ));
    }
    out
}

#[test]
fn report_has_every_section_and_the_optimizers_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let control = dir.path().join("control.csv");
    let run = advisor()
        .args([
            "report", "--pmax", PAPER_PMAX, "--mass", "47kg", "--format", "json",
        ])
        .arg("--out")
        .arg(&out)
        .arg("--control")
        .arg(&control)
        .assert()
        .success();
    let json: Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    assert_eq!(json["feasible"], true);
    let html = read(&out.join("index.html"));
    let md = read(&out.join("report.md"));

    for (i, h) in SECTIONS.iter().enumerate() {
        assert!(
            md.contains(&format!("## {}. {h}\n", i + 1)),
            "report.md lacks '{h}'"
        );
        assert!(
            html.contains(&format!("<h2>{}. {h}</h2>", i + 1)),
            "index.html lacks '{h}'"
        );
    }
    for n in expected_numbers(&json) {
        assert!(md.contains(&n), "report.md lacks {n}");
        assert!(html.contains(&n), "index.html lacks {n}");
    }
    // The other basin the command line lists is in the report too, with its braking time and
    // the word that its search stopped before converging (the JSON's `converged: false`).
    let alt = &json["alternatives"][0];
    assert_eq!(alt["converged"], false, "{alt}");
    let line = format!(
        "{:.4} m/s: braking time {:.4} s",
        alt["metrics"]["steady_speed_m_s"].as_f64().unwrap(),
        alt["metrics"]["braking_time_s"].as_f64().unwrap()
    );
    for page in [&md, &html] {
        let at = page
            .find(&line)
            .unwrap_or_else(|| panic!("the report lacks {line}"));
        let rest = &page[at..at + 600.min(page.len() - at)];
        assert!(
            rest.contains("its search stopped before converging"),
            "{rest}"
        );
    }
    // One point: the frontier's numbers are that point's runs, said as such, not "worst over
    // the envelope".
    let r: Value = serde_json::from_str(&read(&out.join("report.json"))).unwrap();
    let fr = figure(&r, "frontier");
    assert_eq!(fr["point"], "47 kg extend, paper physics", "{fr}");
    let caption = fr["caption"].as_str().unwrap();
    assert!(
        caption.contains("each the design's run at 47 kg extend, paper physics"),
        "{caption}"
    );
    let rows = tables(&r, 5);
    assert_eq!(rows[0].0[..3], ["speed ≥", "braking time", "peak pressure"]);
    assert!(
        !md.contains("worst over the envelope ("),
        "one point has no worst"
    );
    // required speed and pmax as given
    let req = format!("{:.4} m/s", json["required_speed_m_s"].as_f64().unwrap());
    assert!(md.contains(&req) && html.contains(&req), "{req}");
    assert!(md.contains("20.630 MPa"));

    // every figure linked from the Markdown exists beside it and is an SVG
    let mut figures = 0;
    for part in md.split("](").skip(1) {
        let name = part.split(')').next().unwrap();
        assert!(name.ends_with(".svg") && !name.contains('/'), "{name}");
        assert!(read(&out.join(name)).contains("<svg"), "{name}");
        figures += 1;
    }
    assert!(figures >= 9, "{figures} figures");
    assert_eq!(html.matches("<svg").count(), figures);

    // self-contained: no network or file references, no scripts
    assert!(!html.contains("http"), "index.html refers to a URL");
    assert!(!html.contains("src="), "index.html loads a file");
    assert!(!html.contains("<script") && !html.contains("url(") && !html.contains("@import"));
    for part in html.split("href=\"").skip(1) {
        assert!(
            part.starts_with('#'),
            "link to a file: {}",
            &part[..40.min(part.len())]
        );
    }

    // the control table: columns, and the lead of the recommended design = simulate's
    let csv = read(&control);
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CONTROL_COLUMNS.join(","));
    let design = design_of(&json["design"]);
    let mut p = Problem::default();
    p.set_text("mass", "47kg").unwrap();
    let sim = simulate(&design.apply(&p), &Options::default()).unwrap();
    let col = |name: &str| CONTROL_COLUMNS.iter().position(|c| *c == name).unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 25);
    let row = rows
        .iter()
        .find(|r| {
            r[col("opening_m")].parse::<f64>().unwrap() == design.opening_m
                && r[col("mass_kg")].parse::<f64>().unwrap() == 47.0
        })
        .expect("a row for the recommended design at the design mass");
    let sd: f64 = row[col("stopping_distance_m")].parse().unwrap();
    let lead: f64 = row[col("switch_off_lead_m")].parse().unwrap();
    let sim_sd = sim.metrics.stopping_distance_m;
    assert!(
        (sd - sim_sd).abs() <= 1e-12 * sim_sd.abs(),
        "{sd} vs {sim_sd}"
    );
    assert_eq!(lead, sd.abs());
    let lo: f64 = row[col("lead_mass_minus_10_m")].parse().unwrap();
    let hi: f64 = row[col("lead_mass_plus_10_m")].parse().unwrap();
    let spread: f64 = row[col("lead_spread_m")].parse().unwrap();
    assert!(
        lo < lead && lead < hi,
        "heavier rods stop later: {lo} {lead} {hi}"
    );
    assert!((spread - (hi - lo)).abs() < 1e-12);
    // ... and the report shows it
    let shown = format!("{:.3} mm", lead * 1e3);
    assert!(md.contains(&shown) && html.contains(&shown), "{shown}");
    figures_read_right(&out, &md);
    figures_pass_the_eye_test(&out);
}

/// Every figure of the report passes the shared checks (no overlapping texts, every text on
/// the canvas, legend entries drawn apart); the braking-time map's contour crosses no value;
/// the marked minimum of the response-time figure has a tick on either side; the frontier
/// marks the recommended design.
fn figures_pass_the_eye_test(out: &Path) {
    use crate::common::svg::assert_readable;
    for entry in std::fs::read_dir(out).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "svg") {
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            let s = assert_readable(&name, &read(&path));
            crate::common::svg::assert_well_labelled(&name, &s);
            assert!(
                s.unlabelled_colours(&IGNORED_COLOURS).is_empty()
                    || name.starts_with("map-")
                    || name.starts_with("sensitivity-"),
                "{name}: colours without a legend entry: {:?}",
                s.unlabelled_colours(&IGNORED_COLOURS)
            );
        }
    }
    for map in [
        "map-braking-time-baseline.svg",
        "map-peak-pressure-baseline.svg",
        "map-braking-time-recommended.svg",
        "map-peak-pressure-recommended.svg",
    ] {
        let s = crate::common::svg::parse(&read(&out.join(map)));
        let crossed: Vec<&str> = s
            .texts_crossed_by("#E61414")
            .iter()
            .filter(|t| t.fill != "#E61414")
            .map(|t| t.text.as_str())
            .collect();
        assert!(crossed.is_empty(), "{map}: the contour crosses {crossed:?}");
    }
    let rt = crate::common::svg::parse(&read(&out.join("response-time.svg")));
    // the marked point: the black dot that is no legend sample (no text just right of it)
    let dot = rt
        .dots
        .iter()
        .find(|d| {
            d.fill == "#000000"
                && !rt
                    .texts
                    .iter()
                    .any(|t| (t.b[0] - d.c.0).abs() < 35.0 && d.c.1 > t.b[1] && d.c.1 < t.b[3])
        })
        .unwrap();
    let ticks = rt.y_ticks_left_of(
        rt.lines
            .iter()
            .flat_map(|l| l.points.iter().map(|p| p.0))
            .fold(f64::INFINITY, f64::min),
    );
    assert!(
        ticks.iter().any(|t| t.1 > dot.c.1) && ticks.iter().any(|t| t.1 < dot.c.1),
        "response-time.svg: no tick on both sides of the marked point at y = {}: {ticks:?}",
        dot.c.1
    );
    let fr = crate::common::svg::parse(&read(&out.join("frontier.svg")));
    assert!(
        fr.legend()
            .iter()
            .any(|e| e.0.starts_with("recommended design") && e.1 == "#000000"),
        "frontier.svg: {:?}",
        fr.legend()
    );
}

/// Colours of the canvas itself: white, greys of the grid, axes and reference lines.
const IGNORED_COLOURS: [&str; 9] = [
    "#FFFFFF", "#EEEEEE", "#D4D4D4", "#505050", "#6E6E6E", "#969696", "#1E1E1E", "#CDCDCD",
    "#E61414",
];

/// The pixel points of the SVG elements `tag` (`circle`, `polyline`) in colour `attr="#RRGGBB"`.
fn elements<'a>(svg: &'a str, tag: &str, attr: &str) -> Vec<&'a str> {
    svg.split(&format!("<{tag}"))
        .skip(1)
        .map(|e| e.split('>').next().unwrap())
        .filter(|e| e.contains(attr))
        .collect()
}

fn attr_f(e: &str, name: &str) -> f64 {
    let at = e.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
    e[at..].split('"').next().unwrap().parse().unwrap()
}

/// The report figures and prose: the chosen point on its own curve, tornado bars apart,
/// the baseline stated beside the frontier, the other physics discussed, the studies' reach
/// beyond the paper named, no command-line flags in the prose.
fn figures_read_right(out: &Path, md: &str) {
    // Fig. 8 style: the design mass's curve (second colour) passes through the chosen point
    // (a black dot, the colour of marked points)
    let rt = read(&out.join("response-time.svg"));
    // (the point and its legend entry)
    let dots = elements(&rt, "circle", "fill=\"#000000\"");
    assert_eq!(dots.len(), 2, "the chosen point and its legend entry");
    let curve = elements(&rt, "polyline", "stroke=\"#D62728\"");
    assert!(
        dots.iter().any(|d| {
            let at = format!("{},{} ", attr_f(d, "cx"), attr_f(d, "cy"));
            curve.iter().any(|l| l.contains(&at))
        }),
        "the chosen point is not on the design mass's curve"
    );
    // tornado bars (low and high colours) never overlap
    for f in [
        "sensitivity-braking-time.svg",
        "sensitivity-peak-pressure.svg",
    ] {
        let svg = read(&out.join(f));
        let bars: Vec<[f64; 4]> = ["#1F77B4", "#D62728"]
            .iter()
            .flat_map(|c| elements(&svg, "rect", &format!("fill=\"{c}\"")))
            .map(|r| {
                let (x, y) = (attr_f(r, "x"), attr_f(r, "y"));
                [x, y, x + attr_f(r, "width"), y + attr_f(r, "height")]
            })
            .collect();
        for (i, p) in bars.iter().enumerate() {
            for q in &bars[i + 1..] {
                let overlap = p[0] < q[2] && q[0] < p[2] && p[1] < q[3] && q[1] < p[3];
                assert!(!overlap, "{f}: bars {p:?} and {q:?} overlap");
            }
        }
    }
    assert!(md.contains("The baseline brakes in"), "frontier caption");
    assert!(md.contains("Under realistic physics the design brakes in"));
    // the maps reach 1.4 x 47 kg = 65.8 kg, beyond the paper's 57 kg
    assert!(!md.contains("extrapolation: none"));
    assert!(md.contains("the maps and response-time curves around the design reach 65.8 kg"));
    // (table rule lines are |---|)
    let prose = md.split("## 10.").next().unwrap();
    for line in prose.lines().filter(|l| !l.starts_with("|---")) {
        assert!(
            !line.contains("--") && !line.contains('`'),
            "command-line words: {line}"
        );
    }
}

#[test]
fn optimize_writes_report_and_json_control_file() {
    let dir = tempfile::tempdir().unwrap();
    let control = dir.path().join("lead.json");
    advisor()
        .args([
            "optimize",
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "47kg",
            "--free",
            "opening,response_time",
        ])
        .arg("--report")
        .arg(dir.path().join("r"))
        .arg("--control")
        .arg(&control)
        .assert()
        .success();
    assert!(dir.path().join("r/index.html").exists());
    let v: Value = serde_json::from_str(&read(&control)).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 25);
    for k in CONTROL_COLUMNS {
        assert!(rows[0].get(k).is_some(), "{k}");
    }
    assert!(v["design"]["opening_m"].as_f64().is_some());
}

#[test]
fn given_design_is_reported_without_search() {
    let dir = tempfile::tempdir().unwrap();
    advisor()
        .args([
            "report",
            "--no-optimize",
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "47kg",
        ])
        .args(["--opening", "0.32mm", "--response-time", "20ms"])
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let md = read(&dir.path().join("report.md"));
    assert!(md.contains("given design"));
    assert!(md.contains("0.32 mm") && md.contains("20 ms"));
    assert!(md.contains("Not computed"));
}

#[test]
fn bad_control_file_name_is_usage_error() {
    advisor()
        .args(["optimize", "--pmax", PAPER_PMAX, "--control", "lead.txt"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains(".csv or .json"));
}

#[test]
fn report_bad_input_exits_2_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    advisor()
        .args(["report", "--pmax", "20.63"])
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("MPa"));
    advisor()
        .args(["report", "--pmax", PAPER_PMAX, "--mass", "-3kg"])
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    assert!(!out.exists());
}

/// `report` takes the envelope flags and shows the envelope (both directions
/// across the mass range, the worst point marked), the uncertainty corners, the fragility, the
/// real-oil check and, sampled, the Monte Carlo histograms — the optimizer's numbers.
#[test]
fn report_shows_the_envelope_corners_fragility_real_oil_and_monte_carlo() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rep");
    let run = advisor()
        .args([
            "report",
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "17kg..57kg",
            "--direction",
            "extend,retract",
            "--uncertain",
            "bulk_modulus=±15%",
            "--samples",
            "20",
            "--free",
            "opening,response_time",
            "--format",
            "json",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let json: Value = serde_json::from_slice(&run.get_output().stdout).unwrap();
    let md = read(&out.join("report.md"));
    let html = read(&out.join("index.html"));
    let section = md
        .split("## 10. Operating envelope, uncertainty and fragility\n")
        .nth(1)
        .expect("the envelope section")
        .split("\n## ")
        .next()
        .unwrap()
        .to_string();
    // The envelope figure: both directions, the worst point marked, pmax drawn.
    let svg = read(&out.join("envelope.svg"));
    let fig = crate::common::svg::assert_readable("envelope.svg", &svg);
    // the worst points in the marks' black, a colour no curve has
    let black = fig
        .legend()
        .into_iter()
        .filter(|e| e.1 == "#000000")
        .count();
    assert_eq!(black, 2, "{:?}", fig.legend());
    for needle in [
        "extend, nominal parameters",
        "retract, worst over the uncertainty box",
        "realistic physics",
        "worst braking time: ",
        "highest braking peak: ",
        "pmax 20.63 MPa",
    ] {
        assert!(svg.contains(needle), "envelope.svg lacks {needle}");
    }
    let worst_bt = json["envelope"]["worst"]["braking_time_s"]
        .as_f64()
        .unwrap();
    let worst_at = &json["envelope"]["worst"]["at"];
    let mass = worst_at["mass_kg"].as_f64().unwrap();
    let worst_label = format!(
        "worst braking time: {} {}",
        format_quantity(mass, Dim::Mass),
        worst_at["direction"].as_str().unwrap()
    );
    assert!(svg.contains(&worst_label), "{worst_label}");
    assert!(section.contains("(envelope.svg)"));
    // The corners: nominal and both ends of the box, the worst one the envelope's worst.
    for row in [
        "| nominal |",
        "| bulk_modulus -15 % |",
        "| bulk_modulus +15 % |",
    ] {
        assert!(section.contains(row), "corners table lacks {row}");
    }
    assert!(section.contains(&format!("{worst_bt:.4} s")), "{worst_bt}");
    // Fragility, real-oil check and Monte Carlo, with the JSON's numbers.
    let rob = &json["robustness"];
    let spread = rob["braking_time_spread_s"].as_f64().unwrap();
    assert!(section.contains(&format!("{spread:.4} s")), "{spread}");
    let real_peak = json["realistic"]["metrics"]["peak_pressure_pa"]
        .as_f64()
        .unwrap();
    assert!(section.contains("Real-oil check"));
    assert!(
        section.contains(&format!("{:.3} MPa", real_peak / 1e6)),
        "{real_peak}"
    );
    let rel = &json["reliability"];
    assert_eq!(rel["samples"], 20);
    let p95 = rel["braking_time_p95_s"].as_f64().unwrap();
    assert!(section.contains(&format!("{p95:.4} s")), "{p95}");
    let mc = read(&out.join("monte-carlo.svg"));
    assert!(mc.contains("20 samples") && mc.contains("pmax") && mc.contains("median"));
    assert!(html.contains("<h2>10. Operating envelope, uncertainty and fragility</h2>"));
    assert!(html.contains("P(peak &gt; pmax)") || html.contains("P(peak > pmax)"));

    // Without --samples and --uncertain the section says what adds them.
    let out2 = dir.path().join("rep2");
    advisor()
        .args(["report", "--pmax", PAPER_PMAX, "--mass", "47kg"])
        .args(["--free", "opening,response_time"])
        .arg("--out")
        .arg(&out2)
        .assert()
        .success();
    let md2 = read(&out2.join("report.md"));
    assert!(md2.contains("--uncertain NAME=±X%") && md2.contains("--samples N adds one"));
    assert!(!out2.join("monte-carlo.svg").exists());
    assert!(!out2.join("envelope.svg").exists());
    assert!(md2.contains("--mass 17kg..57kg") && md2.contains("--direction extend,retract"));
}

/// The press of the envelope report: 63/36 mm, 500 mm stroke, 16 MPa, 120 kg.
const PRESS: &str = "piston_diameter = \"63 mm\"\nrod_diameter = \"36 mm\"\nstroke = \"500 mm\"\npump_pressure = \"16 MPa\"\nmass = \"120 kg\"\n";

/// The blocks of section `n` (1-based) of a report's JSON.
fn blocks(report: &Value, n: usize) -> &Vec<Value> {
    report["sections"][n - 1]["blocks"].as_array().unwrap()
}

/// The tables of section `n`: header and rows.
fn tables(report: &Value, n: usize) -> Vec<(Vec<String>, Vec<Vec<String>>)> {
    let strings = |v: &Value| -> Vec<String> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap().to_string())
            .collect()
    };
    blocks(report, n)
        .iter()
        .filter_map(|b| b.get("table"))
        .map(|t| {
            (
                strings(&t["header"]),
                t["rows"].as_array().unwrap().iter().map(strings).collect(),
            )
        })
        .collect()
}

/// The figure `name` of a report's JSON.
fn figure<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["sections"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["blocks"].as_array().unwrap())
        .filter_map(|b| b.get("figure"))
        .find(|f| f["name"] == name)
        .unwrap_or_else(|| panic!("no figure {name}"))
}

/// The cell of `table` in the row labelled `row`, column `col`.
fn cell<'a>(t: &'a (Vec<String>, Vec<Vec<String>>), row: &str, col: usize) -> &'a str {
    &t.1.iter()
        .find(|r| r[0] == row)
        .unwrap_or_else(|| panic!("no row {row}: {:?}", t.1))[col]
}

/// A pressure as the tables write it.
fn mpa(pa: f64) -> String {
    format!("{:.3} MPa", pa / 1e6)
}

#[test]
#[ignore = "long: the envelope report of a press with 200 Monte Carlo samples, ~15 s (cargo test --test all -- --ignored)"]
fn the_envelope_report_names_every_point_and_its_figures_match_its_tables() {
    let dir = tempfile::tempdir().unwrap();
    let press = dir.path().join("press.toml");
    std::fs::write(&press, PRESS).unwrap();
    let out = dir.path().join("rep2");
    advisor()
        .args(["report", "--problem"])
        .arg(&press)
        .args([
            "--pmax",
            "25MPa",
            "--mass",
            "80kg..160kg",
            "--direction",
            "extend,retract",
            "--uncertain",
            "bulk_modulus=±15%",
            "--samples",
            "200",
        ])
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let md = read(&out.join("report.md"));
    let r: Value = serde_json::from_str(&read(&out.join("report.json"))).unwrap();
    let fp = Problem::from_toml(PRESS, "p").unwrap().fingerprint();
    // The title and section 1 state the envelope and the problem.
    let envelope =
        "m = 80 kg .. 160 kg, extend and retract, bulk_modulus 1.479 GPa..2.001 GPa, 200 Monte Carlo samples";
    let title = r["title"].as_str().unwrap();
    assert!(
        title.contains(envelope) && title.contains("press.toml"),
        "{title}"
    );
    assert!(md.starts_with(&format!("# {title}\n")));
    assert_eq!(r["problem"]["fingerprint"], fp);
    let intro = blocks(&r, 1)[1]["text"].as_str().unwrap();
    assert!(
        intro.contains(&format!("(fingerprint {fp})")) && intro.contains(envelope),
        "{intro}"
    );
    let setup = &tables(&r, 1)[0];
    assert!(cell(setup, "masses", 1).starts_with("80 kg .. 160 kg"));
    assert_eq!(cell(setup, "directions", 1), "extend and retract");
    assert!(cell(setup, "Monte Carlo samples", 1).starts_with("200"));
    // Section 2: each design's worst with its point, then both at one point.
    let cmp = tables(&r, 2);
    let (worst, at) = (&cmp[0], &cmp[1]);
    assert_eq!(worst.0[0], "worst over the envelope");
    for col in [1, 2] {
        for row in [
            "braking time, worst over the envelope",
            "rating pressure (the cycle's highest), worst over the envelope",
        ] {
            assert!(cell(worst, row, col).contains(" (at "), "{row}: {worst:?}");
        }
    }
    let reference = at.0[0].strip_prefix("at ").unwrap().to_string();
    assert_eq!(
        reference,
        "160 kg extend, nominal parameters, paper physics"
    );
    // The time histories are at that point and show the table's numbers there.
    for (name, col) in [
        ("time-history-baseline", 1),
        ("time-history-recommended", 2),
    ] {
        let f = figure(&r, name);
        assert_eq!(f["point"], reference.as_str(), "{name}");
        let v = &f["values"];
        assert_eq!(
            mpa(v["peak_pressure_pa"].as_f64().unwrap()),
            cell(at, "braking peak pressure", col)
        );
        assert_eq!(
            format!("{:.4} s", v["braking_time_s"].as_f64().unwrap()),
            cell(at, "braking time", col)
        );
        assert!(
            read(&out.join(format!("{name}.svg"))).contains(&format!(
                "peak {:.2} MPa",
                v["peak_pressure_pa"].as_f64().unwrap() / 1e6
            )),
            "{name}"
        );
    }
    // The envelope figure's worst points are section 2's.
    let env = figure(&r, "envelope");
    let peak = env["values"]["worst_rating_pressure_pa"].as_f64().unwrap();
    let shown = cell(
        worst,
        "rating pressure (the cycle's highest), worst over the envelope",
        2,
    );
    assert!(shown.starts_with(&mpa(peak)), "{shown} against {peak}");
    let at_point = shown.split(" (at ").nth(1).unwrap().trim_end_matches(')');
    assert!(
        env["point"]
            .as_str()
            .unwrap()
            .contains(&format!("rating pressure at {at_point}")),
        "{env}"
    );
    // The frontier's numbers are each design's worst over the envelope, and say so.
    let fr = figure(&r, "frontier");
    assert_eq!(fr["point"], "worst over the envelope", "{fr}");
    let frontier = &tables(&r, 5)[0];
    assert_eq!(frontier.0[1], "braking time, worst over the envelope");
    assert_eq!(frontier.0[7..], ["braking time worst at", "peak worst at"]);
    assert!(
        frontier.1.iter().all(|row| row[7].contains(" kg ")),
        "{frontier:?}"
    );
    // The response-time figure marks the design at the reference point.
    let rt = figure(&r, "response-time");
    assert_eq!(
        format!("{:.4} s", rt["values"]["braking_time_s"].as_f64().unwrap()),
        cell(at, "braking time", 2)
    );
    // The sensitivity bars are the table's changes from the reference point's values.
    let sens = &tables(&r, 8)[0];
    let nominal_peak: f64 = cell(at, "braking peak pressure", 2)
        .trim_end_matches(" MPa")
        .parse()
        .unwrap();
    let bars = figure(&r, "sensitivity-peak-pressure");
    for row in &sens.1 {
        let Ok(high) = row[7].trim_end_matches(" MPa").parse::<f64>() else {
            continue;
        };
        let key = bars["values"]
            .as_object()
            .unwrap()
            .keys()
            .find(|k| k.starts_with(&format!("{} ", row[0])) && k.ends_with(": high"))
            .unwrap_or_else(|| panic!("no bar for {}", row[0]))
            .clone();
        let bar = bars["values"][&key].as_f64().unwrap() / 1e6;
        assert!(
            (bar - (high - nominal_peak)).abs() < 1.5e-3,
            "{key}: {bar} against {high} - {nominal_peak}"
        );
    }
    // The studies span the duty's masses, the lightest included, and stay within them.
    let control = &tables(&r, 9)[0];
    let mut masses: Vec<String> = control.1.iter().map(|row| row[2].clone()).collect();
    masses.dedup();
    assert_eq!(masses, ["80 kg", "100 kg", "120 kg", "140 kg", "160 kg"]);
    let caption = rt["caption"].as_str().unwrap();
    assert!(caption.contains("(80 kg, 120 kg, 160 kg)"), "{caption}");
    assert_eq!(
        cell(sens, "mass", 3),
        "–",
        "no mass above the envelope's heaviest"
    );
    let warnings = blocks(&r, 11)[0]["list"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().contains("reach 176")),
        "{warnings:?}"
    );
    figures_pass_the_eye_test(&out);
}
