//! Rule files know their machine and their proof: a rule made for a press (63/36 mm, 500 mm
//! stroke, 16 MPa, 80–160 kg) replays on its own machine without `--problem`, is refused on
//! another (naming the parameters that differ) unless asked for deliberately, exits 1 where it
//! does not land or lies outside what was proven, and every edit of what was proven is refused
//! naming the part that no longer matches its seal.

use crate::common::*;
use advisor::control::rule_file::{FileController, FileProblem, FileProof, RuleFile};
use advisor::control::{self, ControlSpec, RuleKind};
use advisor::optimize::{Design, DesignSpace, Uncertain};
use advisor::problem::{Direction, Problem};
use advisor::simulate::Controller;
use serde_json::{json, Value};

/// The press of the tests, as a problem file writes it.
const PRESS: &str = "piston_diameter = \"63 mm\"\nrod_diameter = \"36 mm\"\nstroke = \"500 mm\"\npump_pressure = \"16 MPa\"\nmass = \"120 kg\"\n";

fn press() -> Problem {
    Problem::from_toml(PRESS, "press.toml").unwrap()
}

/// A rule for the press's move 50 -> 420 mm over 80..160 kg under a 1 ms scan, made with the
/// library (one design's landings fitted, a bulk-modulus box recorded): what `control` writes
/// without its search.
fn press_rule() -> RuleFile {
    let base = press();
    let timing = Controller {
        scan_time_s: 1e-3,
        ..Controller::IDEAL
    };
    let spec = ControlSpec {
        from_m: 0.05,
        targets_m: vec![0.42],
        pmax_pa: 25e6,
        masses_kg: vec![80.0, 160.0],
        directions: vec![Direction::Extend],
        tolerance_m: 0.5e-3,
        stroke_margin_m: 0.01,
        space: DesignSpace { vars: vec![] },
        rule: RuleKind::SpeedTable,
        max_evaluations: 1,
        realistic_check: false,
        uncertain: vec![Uncertain::parse("bulk_modulus=±5%", &base).unwrap()],
        timing,
        proof: control::Proof::default(),
    };
    let design = Design {
        opening_m: 0.463e-3,
        response_time_s: 43e-3,
        throttle_a_m2: Some(37e-6),
        ..Design::of(&base)
    };
    let e = control::reland(&base, &spec, &design);
    assert!(e.failure.is_none(), "{:?}", e.failure);
    let proof = FileProof {
        physics: vec!["paper".into()],
        scan_offsets: 1,
        worst_error_m: e.worst_error_m(),
        feasible: true,
        worst_cycle_time_s: e.worst_cycle_time_s,
        stroke_m: base.params.stroke,
        stroke_margin_m: spec.stroke_margin_m,
        stop_speed_m_s: base.params.stop_speed,
    };
    let file = RuleFile::new(&base, "press.toml", &spec, &design, &e.rules, proof);
    assert_eq!(file.controller, FileController::of(&timing));
    file
}

/// The press rule written into a temporary folder with the press's problem file: the folder
/// and the rule's path.
fn written() -> (tempfile::TempDir, String, Value) {
    let dir = tempfile::tempdir().unwrap();
    let file = press_rule();
    let v = serde_json::to_value(&file).unwrap();
    let path = dir.path().join("rule.json");
    std::fs::write(&path, format!("{v:#}")).unwrap();
    std::fs::write(dir.path().join("press.toml"), PRESS).unwrap();
    (dir, path.to_str().unwrap().to_string(), v)
}

/// `simulate ARGS`: exit status, stdout, stderr.
fn run(args: &[&str]) -> (i32, String, String) {
    let o = advisor().args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_rule_file_carries_its_problem_and_replays_on_it_without_the_problem_file() {
    let (dir, rule, v) = written();
    let p = press();
    assert_eq!(v["problem"]["fingerprint"], p.fingerprint());
    assert_eq!(v["problem"]["origin"], "press.toml");
    let names: Vec<&str> = v["problem"]["differs_from_paper"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "pump_pressure",
            "piston_diameter",
            "rod_diameter",
            "stroke",
            "mass"
        ]
    );
    assert_eq!(v["problem"]["parameters"]["stroke"], 0.5);
    // No --problem: the file's own machine (0.5 m stroke, 16 MPa), inside the tolerance.
    let (code, out, err) = run(&[
        "simulate", "--rule", &rule, "--mass", "120kg", "--format", "json",
    ]);
    assert_eq!(code, 0, "{err}");
    let r: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["rule"]["within_tolerance"], true, "{r:#}");
    assert_eq!(r["rule"]["inside_envelope"], true, "{r:#}");
    assert_eq!(r["rule"]["run_fingerprint"], p.fingerprint());
    assert_eq!(r["inputs"]["pump_pressure_pa"], 16e6);
    // The same machine spelled otherwise (cm, bar) is the same fingerprint: it replays.
    let other_spelling = dir.path().join("press-cm.toml");
    std::fs::write(
        &other_spelling,
        "piston_diameter = \"6.3 cm\"\nrod_diameter = 0.036\nstroke = \"0.5 m\"\npump_pressure = \"160 bar\"\n",
    )
    .unwrap();
    let (code, _, err) = run(&[
        "simulate",
        "--rule",
        &rule,
        "--problem",
        other_spelling.to_str().unwrap(),
        "--mass",
        "100kg",
    ]);
    assert_eq!(code, 0, "{err}");
    // A value inside the recorded box is a corner of what was proven, not another machine.
    let (code, _, err) = run(&["simulate", "--rule", &rule, "--set", "bulk_modulus=1.7GPa"]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn a_rule_file_on_another_machine_is_refused_naming_what_differs() {
    let (dir, rule, v) = written();
    let fp = v["problem"]["fingerprint"].as_str().unwrap();
    // The paper's machine with the press's mass: four machine parameters differ.
    let paper = dir.path().join("paper-like.toml");
    std::fs::write(&paper, "mass = \"120 kg\"\n").unwrap();
    let args = [
        "simulate",
        "--rule",
        &rule,
        "--problem",
        paper.to_str().unwrap(),
    ];
    let (code, _, err) = run(&args);
    assert_eq!(code, 2, "{err}");
    let head = format!("was proven on problem press.toml (fingerprint {fp})");
    for needle in [
        head.as_str(),
        "4 machine parameters differ",
        "pump_pressure 6.3 MPa (rule's 16 MPa)",
        "stroke 800 mm (rule's 500 mm)",
        "without --problem",
        "--other-problem",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    // A parameter of the machine set on the file's own problem is another machine too.
    let (code, _, err) = run(&["simulate", "--rule", &rule, "--set", "viscous_friction=700"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("viscous_friction 700 N*s/m (rule's 1395 N*s/m)"),
        "{err}"
    );
    // Deliberately: it runs, says so, and lands outside (the paper's cylinder is faster).
    let mut deliberate = args.to_vec();
    deliberate.push("--other-problem");
    let (code, out, err) = run(&deliberate);
    assert_eq!(code, 1, "{err}");
    assert!(
        out.contains(
            "rule: replayed on another problem than the rule's (--other-problem), by request"
        ),
        "{out}"
    );
    assert!(
        out.contains("OUTSIDE what the rule was proven for: machine"),
        "{out}"
    );
    assert!(err.contains("outside the ±0.500 mm tolerance"), "{err}");
    deliberate.extend(["--format", "json"]);
    let (_, out, _) = run(&deliberate);
    let r: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(r["rule"]["other_problem"], true);
    assert_eq!(r["rule"]["outside"][0]["kind"], "machine");
    assert_eq!(r["rule"]["within_tolerance"], false);
}

#[test]
fn a_replay_outside_what_was_proven_exits_1_naming_the_quantity() {
    let (_dir, rule, _) = written();
    for (extra, words) in [
        (vec!["--mass", "200kg"], "mass 200 kg above the proven 80 kg .. 160 kg"),
        (vec!["--mass", "40kg"], "mass 40 kg below the proven 80 kg .. 160 kg"),
        (
            vec!["--scan-time", "10ms"],
            "controller: a 10 ms task period with a 0 s I/O delay closes the valve 0 s .. 10 ms after the crossing, the proof covers 0 s .. 1 ms",
        ),
        (
            vec!["--io-delay", "2ms"],
            "controller: a 1 ms task period with a 2 ms I/O delay",
        ),
        (
            vec!["--target", "300mm"],
            "target 300 mm is not the proven target 420 mm",
        ),
        (
            vec!["--set", "bulk_modulus=1.5GPa"],
            "bulk_modulus 1.5 GPa below the proven 1.653 GPa .. 1.827 GPa",
        ),
        (vec!["--opening", "0.4mm"], "design: opening 0.4 mm (rule's 0.463 mm)"),
    ] {
        let mut args = vec!["simulate", "--rule", rule.as_str()];
        args.extend(&extra);
        let (code, out, err) = run(&args);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(out.contains(&format!("OUTSIDE what the rule was proven for: {words}")), "{extra:?}: {out}");
        assert!(err.contains(words), "{extra:?}: {err}");
    }
    // A faster task than the proven one is within the proof.
    let (code, _, err) = run(&["simulate", "--rule", &rule, "--scan-time", "0.5ms"]);
    assert_eq!(code, 0, "{err}");
}

/// What an edit of a rule file changes, and the words its refusal must hold.
type Edit = (&'static str, fn(&mut Value), &'static str);

#[test]
fn every_edit_of_what_was_proven_is_refused_naming_what_no_longer_matches() {
    let (dir, _, good) = written();
    let edits: Vec<Edit> = vec![
        (
            "proof.feasible",
            |v| v["proof"]["feasible"] = json!(false),
            "proof no longer matches the seal",
        ),
        (
            "proof.worst_error_m = 0",
            |v| v["proof"]["worst_error_m"] = json!(0.0),
            "proof no longer matches",
        ),
        (
            "proof.worst_error_m = 1 m",
            |v| v["proof"]["worst_error_m"] = json!(1.0),
            "proof no longer matches",
        ),
        (
            "proof.physics",
            |v| v["proof"]["physics"] = json!(["fantasy"]),
            "proof.physics: \"fantasy\" is not a physics",
        ),
        (
            "proof.stroke_m",
            |v| v["proof"]["stroke_m"] = json!(100),
            "proof.stroke_m: 100 m is not the stroke",
        ),
        (
            "proof removed",
            |v| {
                v.as_object_mut().unwrap().remove("proof");
            },
            "missing field `proof`",
        ),
        (
            "envelope.mass_max_kg",
            |v| v["envelope"]["mass_max_kg"] = json!(1e6),
            "envelope no longer matches the seal",
        ),
        (
            "an uncertain box beyond the range",
            |v| v["envelope"]["uncertain"]["bulk_modulus"] = json!([1, 1e20]),
            "envelope.uncertain.bulk_modulus",
        ),
        (
            "an unknown uncertain parameter",
            |v| {
                let b = v["envelope"]["uncertain"].as_object_mut().unwrap();
                let span = b.remove("bulk_modulus").unwrap();
                b.insert("bulk_modulos".into(), span);
            },
            "bulk_modulos",
        ),
        (
            "an uncertain box low > high",
            |v| v["envelope"]["uncertain"]["bulk_modulus"] = json!([1.8e9, 1.6e9]),
            "the span must hold the problem's value",
        ),
        (
            "controller misspelled",
            |v| {
                let o = v.as_object_mut().unwrap();
                let c = o.remove("controller").unwrap();
                o.insert("controler".into(), c);
            },
            "missing field `controller`",
        ),
        (
            "controller removed",
            |v| {
                v.as_object_mut().unwrap().remove("controller");
            },
            "missing field `controller`",
        ),
        (
            "scan time 10 ms",
            |v| v["controller"]["scan_time_s"] = json!(0.01),
            "controller no longer matches the seal",
        ),
        (
            "the target moved in both places",
            |v| {
                v["target_m"] = json!(0.41);
                v["rules"][0]["target_m"] = json!(0.41);
            },
            "move and rules no longer match the seal",
        ),
        (
            "pmax",
            |v| v["pmax_pa"] = json!(1e12),
            "move no longer matches the seal",
        ),
        (
            "a lead",
            |v| v["rules"][0]["leads_m"][0] = json!(0.001),
            "rules no longer matches the seal",
        ),
        (
            "the design",
            |v| v["design"]["opening_m"] = json!(0.5e-3),
            "design no longer matches the seal",
        ),
        (
            "the problem",
            |v| v["problem"]["parameters"]["viscous_friction"] = json!(700.0),
            "problem no longer matches the seal",
        ),
        (
            "the seal",
            |v| v["seal"]["proof"] = json!("0".repeat(64)),
            "proof no longer matches the seal",
        ),
        (
            "the seal removed",
            |v| {
                v.as_object_mut().unwrap().remove("seal");
            },
            "missing field `seal`",
        ),
    ];
    let path = dir.path().join("edited.json");
    for (what, edit, needle) in edits {
        let mut v = good.clone();
        edit(&mut v);
        assert_ne!(v, good, "{what}: the edit did not apply");
        std::fs::write(&path, v.to_string()).unwrap();
        let (code, _, err) = run(&["simulate", "--rule", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{what}: {err}");
        assert!(err.contains(needle), "{what}: {needle}\n{err}");
        assert!(
            err.contains(&format!("--rule {}", path.display())),
            "{what}: {err}"
        );
    }
    // The file as written is read back whole.
    std::fs::write(&path, good.to_string()).unwrap();
    let (code, _, err) = run(&["simulate", "--rule", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn the_structured_text_names_the_problem_it_was_proven_on() {
    let file = press_rule();
    let st = control::st::structured_text(&file);
    let fp = press().fingerprint();
    assert!(
        st.contains(&format!("Problem: press.toml, fingerprint {fp}")),
        "{st}"
    );
    assert!(
        st.contains("differs from the paper's in pump_pressure 16 MPa (paper 6.3 MPa), piston_diameter 63 mm"),
        "{st}"
    );
    // The file's problem rebuilds the press.
    assert_eq!(file.problem.problem().unwrap().fingerprint(), fp);
    assert_eq!(FileProblem::of(&press(), "press.toml"), file.problem);
}

#[test]
fn each_throttle_is_stated_once_the_same_in_the_table_the_json_and_the_structured_text() {
    // The control study of results/control (results/control/regenerate.sh). The page shows the
    // JSON's statement (tests/browser/page.test.mjs).
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/results/control");
    let read = |f: &str| std::fs::read_to_string(format!("{dir}/{f}")).unwrap();
    let v: Value = serde_json::from_str(&read("rule.json")).unwrap();
    let (a, b) = (
        v["throttles"]["a"].as_str().unwrap(),
        v["throttles"]["b"].as_str().unwrap(),
    );
    // Each statement is the area simulated (4 significant digits), and says so when that area
    // is the top of its search box.
    for (k, text) in [("a", a), ("b", b)] {
        let area = v["design"][format!("throttle_{k}_m2")].as_f64().unwrap();
        let top = v["design"][format!("throttle_{k}_box_top_m2")]
            .as_f64()
            .unwrap();
        let stated: f64 = text.split_whitespace().next().unwrap().parse().unwrap();
        assert!(
            (stated * 1e-6 / area - 1.0).abs() < 5e-4,
            "{text}: {area} m2"
        );
        assert_eq!(
            text.contains("(the top of its search box"),
            area == top,
            "{text}: {area} m2, box top {top} m2"
        );
    }
    let table = read("control.txt");
    assert!(
        table.contains(&format!("  throttle A / B         {a} / {b}\n")),
        "{table}"
    );
    let st = read("rule.st");
    assert!(
        st.contains(&format!("throttle A {a}, throttle B {b}.")),
        "{st}"
    );
}
