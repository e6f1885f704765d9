//! The real binary: JSON contract of SPEC §4, files written, and every error path's exit
//! status and message.

use crate::common;
use common::*;

use predicates::prelude::*;
use std::io::Write;

#[test]
fn simulate_json_has_the_spec_keys() {
    let v = json_of(&["simulate", "--format", "json"]);
    for k in SPEC_METRIC_KEYS {
        assert!(v["metrics"][k].is_number(), "metrics.{k} missing: {v}");
    }
    assert!(v["warnings"].is_array());
    for k in ["steps", "rhs_evaluations", "jacobian_evaluations"] {
        assert!(v["solver"][k].as_u64().is_some_and(|n| n > 0), "solver.{k}");
    }
    // Fig. 4 figures (SPEC §2): 0.792 m/s, 0.128 s, 12.99 MPa (ours 13.05, see README).
    let m = &v["metrics"];
    assert!((m["steady_speed_m_s"].as_f64().unwrap() - 0.792).abs() < 0.003);
    assert!((m["braking_time_s"].as_f64().unwrap() - 0.128).abs() < 0.128 * 0.03);
    assert!((m["peak_pressure_pa"].as_f64().unwrap() - 12.99e6).abs() < 12.99e6 * 0.03);
    // The ideal liquid goes below -0.1 MPa in this case: the cavitation warning must say so.
    assert!(v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("cavitate")));
}

#[test]
fn diagnostics_are_the_warnings_typed() {
    // Beside the sentences of `warnings` (SPEC §4), each warning as {kind, its numbers, message}.
    let check = |v: &serde_json::Value| {
        let words = v["warnings"].as_array().expect("warnings");
        let typed = v["diagnostics"].as_array().expect("diagnostics");
        assert_eq!(words.len(), typed.len(), "{v}");
        for (w, d) in words.iter().zip(typed) {
            assert_eq!(&d["message"], w, "{v}");
            assert!(d["kind"].is_string(), "{v}");
        }
        typed.clone()
    };
    let sim = json_of(&["simulate", "--format", "json"]);
    let d = check(&sim);
    let cav = d
        .iter()
        .find(|d| d["kind"] == "cavitation")
        .expect("cavitation");
    assert_eq!(cav["min_pressure_pa"], sim["metrics"]["min_pressure_pa"]);
    let peak = d
        .iter()
        .find(|d| d["kind"] == "realistic_peak")
        .expect("realistic_peak");
    assert_eq!(peak["ideal_peak_pa"], sim["metrics"]["peak_pressure_pa"]);
    assert!(peak["realistic_peak_pa"].as_f64().unwrap() > 13e6);
    // The JSON names settings as the library does, so that every door returns the same
    // bytes; the table for people names the flag.
    assert!(peak["message"]
        .as_str()
        .unwrap()
        .ends_with("with physics = realistic"));
    let table = advisor().args(["simulate"]).output().unwrap();
    assert!(String::from_utf8_lossy(&table.stdout).contains("with --physics realistic"));
    let out = advisor()
        .args(["sweep", "--mass", "17,57kg", "--format", "json"])
        .output()
        .unwrap();
    let rows: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert!(!check(r).is_empty(), "{r}");
    }
}

#[test]
fn flags_change_the_scenario() {
    let v = json_of(&[
        "simulate",
        "--format",
        "json",
        "--mass",
        "57kg",
        "--opening",
        "0.12mm",
        "--response-time",
        "20ms",
    ]);
    assert_eq!(v["inputs"]["mass_kg"], 57.0);
    assert!((v["metrics"]["steady_speed_m_s"].as_f64().unwrap() - 0.311).abs() < 0.001);
    let r = json_of(&[
        "simulate",
        "--format",
        "json",
        "--direction",
        "retract",
        "--set",
        "throttle_b=20mm2",
    ]);
    assert!(r["metrics"]["steady_speed_m_s"].as_f64().unwrap() < 0.0);
    assert!((r["inputs"]["throttle_b_m2"].as_f64().unwrap() - 20e-6).abs() < 1e-15);
}

#[test]
fn table_output_is_readable() {
    advisor()
        .arg("simulate")
        .assert()
        .success()
        .stdout(predicate::str::contains("braking time").and(predicate::str::contains("MPa")));
}

#[test]
fn trace_and_plot_files() {
    let dir = tempfile::tempdir().unwrap();
    let trace = dir.path().join("t.csv");
    let plot = dir.path().join("t.svg");
    advisor()
        .args([
            "simulate",
            "--trace",
            trace.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ])
        .assert()
        .success();
    let csv = std::fs::read_to_string(&trace).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "time_s,spool_position_m,position_m,velocity_m_s,p1_pa,p2_pa,friction_n"
    );
    // 0.61 s at 0.1 ms + header
    assert_eq!(csv.lines().count(), 6102);
    let svg = std::fs::read_to_string(&plot).unwrap();
    for label in [
        "<svg",
        "time (s)",
        "pressure (MPa)",
        "rod velocity v (m/s)",
        "valve closes",
        "p2 rod end",
    ] {
        assert!(svg.contains(label), "plot lacks {label}");
    }
}

#[test]
fn problem_file_is_read_and_equals_the_default() {
    let a = json_of(&["simulate", "--format", "json"]);
    let b = json_of(&[
        "simulate",
        "--format",
        "json",
        "--problem",
        concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper.toml"),
    ]);
    assert_eq!(a["metrics"], b["metrics"]);
}

fn fails(args: &[&str], code: i32, needles: &[&str]) {
    let out = advisor().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "args {args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "args {args:?}: '{n}' not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

fn problem_file(body: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    f.write_all(body.as_bytes()).unwrap();
    f
}

#[test]
fn invalid_values_exit_2_naming_field_and_range() {
    fails(
        &["simulate", "--mass", "-3kg"],
        2,
        &["--mass", "out of range", "allowed [0.001, 1e6 kg]"],
    );
    fails(&["simulate", "--mass", "0"], 2, &["mass", "out of range"]);
    fails(
        &["simulate", "--set", "piston_diameter=0"],
        2,
        &["piston_diameter", "out of range"],
    );
    fails(
        &["simulate", "--set", "spool_diameter=0mm"],
        2,
        &["spool_diameter"],
    );
    fails(
        &["simulate", "--set", "rod_diameter=40mm"],
        2,
        &["rod_diameter", "narrower"],
    );
    fails(
        &["simulate", "--set", "mass=NaN"],
        2,
        &["mass", "not a finite number"],
    );
    fails(
        &["simulate", "--opening", "0.3furlong"],
        2,
        &["--opening", "furlong"],
    );
    fails(
        &["simulate", "--set", "pump_pressure=6.3"],
        2,
        &["did you mean 6.3MPa?"],
    );
    fails(
        &["simulate", "--set", "mas=3"],
        2,
        &["unknown parameter 'mas'", "did you mean 'mass'"],
    );
    fails(&["simulate", "--set", "mass"], 2, &["NAME=VALUE"]);
    fails(&["simulate", "--pulse", "10ms"], 2, &["T_ON,T_OFF"]);
    fails(
        &["simulate", "--pulse", "210ms,10ms"],
        2,
        &["pulse_on", "before"],
    );
    fails(&["simulate", "--response-model", "bang"], 2, &["bang"]);
    fails(&["simulate", "--trace-step", "0s"], 2, &["--trace-step"]);
    fails(
        &["simulate", "--problem", "/no/such/file.toml"],
        2,
        &["/no/such/file.toml"],
    );
    fails(&["nonsense"], 2, &[]);
}

#[test]
fn bad_problem_files_exit_2_with_line() {
    let f = problem_file("mass = \"47 kg\"\nopening = \"0.3 mm\"\nmas = 3\n");
    fails(
        &["simulate", "--problem", f.path().to_str().unwrap()],
        2,
        &["line 3", "unknown parameter 'mas'"],
    );
    let f = problem_file("mass = = 3\n");
    fails(
        &["simulate", "--problem", f.path().to_str().unwrap()],
        2,
        &["line 1"],
    );
    let f = problem_file("bulk_modulus = \"1740 MPa\"\nstroke = \"-1 m\"\n");
    fails(
        &["simulate", "--problem", f.path().to_str().unwrap()],
        2,
        &["line 2", "stroke", "out of range"],
    );
    let f = problem_file("response_model = \"bang\"\n");
    fails(
        &["simulate", "--problem", f.path().to_str().unwrap()],
        2,
        &["response_model", "ramp | first-order | instant"],
    );
}

#[test]
fn end_of_stroke_exits_1_naming_time_and_position() {
    fails(
        &["simulate", "--opening", "0.52mm", "--pulse", "10ms,3s"],
        1,
        &["end of the stroke", "t = 0.3", "x = 0.8000 m"],
    );
    fails(
        &[
            "simulate",
            "--opening",
            "0.52mm",
            "--pulse",
            "10ms,3s",
            "--direction",
            "retract",
        ],
        1,
        &["retracted end", "x = 0.0000 m"],
    );
}

#[test]
fn params_lists_every_name_of_the_spec() {
    let out = advisor().arg("params").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for name in "pump_pressure tank_pressure spool_diameter piston_diameter rod_diameter stroke flow_coefficient bulk_modulus density coulomb_friction stiction_friction stribeck_velocity stribeck_exponent bristle_stiffness bristle_damping viscous_friction dead_volume_a dead_volume_b initial_position mass load_force opening response_time throttle_a throttle_b transition_pressure stop_speed".split(' ') {
        assert!(text.contains(name), "{name}");
    }
}

#[test]
fn time_over_a_permissible_pressure() {
    let v = json_of(&["simulate", "--format", "json", "--p-perm", "10MPa"]);
    let t = v["metrics"]["time_over_limit_s"].as_f64().unwrap();
    // The Fig. 4 peaks above 10 MPa are the first few swings of p2 (13.05 MPa peak): a few ms.
    assert!(t > 1e-3 && t < 0.02, "{t}");
    let none = json_of(&["simulate", "--format", "json", "--p-perm", "14MPa"]);
    assert_eq!(none["metrics"]["time_over_limit_s"].as_f64(), Some(0.0));
    let absent = json_of(&["simulate", "--format", "json"]);
    assert!(absent["metrics"]["time_over_limit_s"].is_null());
}
