//! What the tables and files say (issue 15, "Messages"), through the real binary: `params`
//! lists every choice, `validate` and `calibrate` name the physics, the header echoes the
//! parameters changed from the paper's problem, `--free` lists every design variable, trace
//! times are the grid's decimal times.

mod common;
use common::*;

fn stdout(args: &[&str]) -> String {
    let o = advisor().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn params_lists_every_choice_with_its_names() {
    let text = stdout(&["params"]);
    for (key, names) in [
        ("physics", "paper | realistic"),
        ("cavitation", "none | clamp | vapour"),
        ("response_model", "ramp | first-order | instant"),
        ("direction", "extend | retract"),
        ("method", "rodas4 | trbdf2"),
    ] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{key} ")))
            .unwrap_or_else(|| panic!("no {key} in params:\n{text}"));
        assert!(line.contains(names), "{line}");
    }
}

#[test]
fn the_header_echoes_what_was_changed_and_validate_names_the_physics() {
    let text = stdout(&[
        "simulate",
        "--set",
        "pump_pressure=10MPa",
        "--set",
        "cavitation=clamp",
    ]);
    let head: Vec<&str> = text.lines().take(3).collect();
    assert!(
        head[1].starts_with("physics: paper (cavitation clamp"),
        "{head:?}"
    );
    assert!(head[2].contains("pump_pressure = 10 MPa"), "{head:?}");
    // The paper's problem changes nothing.
    assert!(!stdout(&["simulate"]).contains("changed from"));
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.csv");
    let t = t.to_str().unwrap();
    stdout(&["simulate", "--trace", t, "--trace-step", "1ms"]);
    let table = stdout(&["validate", "--measured", t, "--physics", "realistic"]);
    assert!(
        table.lines().any(|l| l.starts_with("physics: realistic")),
        "{table}"
    );
    let v = json_of(&["validate", "--measured", t, "--format", "json"]);
    assert_eq!(v["physics"]["preset"], "paper", "{}", v["physics"]);
    // Trace times are the grid's: 0.344, not 0.34400000000000003.
    let csv = std::fs::read_to_string(t).unwrap();
    for line in csv.lines().skip(1).take(400) {
        let time = line.split(',').next().unwrap();
        assert!(time.len() <= 6, "{time}");
    }
}

#[test]
fn free_help_lists_every_design_variable() {
    let help = stdout(&["optimize", "--help"]);
    for v in [
        "opening",
        "response_time",
        "throttle_a",
        "throttle_b",
        "relief_pressure",
    ] {
        assert!(help.contains(v), "{v} missing from optimize --help");
    }
}
