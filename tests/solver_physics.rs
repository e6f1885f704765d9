//! The real binary on the "solver and physics" examples of bad designs: each gives a physical answer
//! whose metrics obey their invariants, or a solver failure that says so (exit 3, "solver", what
//! to try); inconsistent cavitation input is refused. The failure rate over the whole range is
//! measured in tests/full_range.rs; a NaN during a run is `Status::NonFinite` (solver unit test
//! in kernel/src/solver/control.rs).

use crate::common;
use common::*;

/// The metrics of a successful `simulate --format json` run with `args`.
fn metrics_of(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["simulate", "--format", "json"];
    all.extend_from_slice(args);
    let v = json_of(&all);
    let m = v["metrics"].clone();
    let num = |k: &str| {
        m[k].as_f64()
            .unwrap_or_else(|| panic!("{args:?}: {k} in {m}"))
    };
    assert!(
        num("peak_pressure_pa") >= num("min_pressure_pa"),
        "{args:?}: peak below min: {m}"
    );
    assert!(num("braking_time_s") >= 0.0, "{args:?}: {m}");
    assert!(
        num("peak_pressure_run_pa") >= num("peak_pressure_pa"),
        "{args:?}: {m}"
    );
    m
}

#[test]
fn leaky_valve_on_realistic_physics_runs() {
    metrics_of(&[
        "--physics",
        "realistic",
        "--set",
        "valve_leakage=1e-7",
        "--pulse",
        "10ms,2s",
    ]);
}

#[test]
fn stiff_stop_with_vapour_runs_over_a_long_pulse() {
    for pulse in ["10ms,10s", "10ms,100s"] {
        metrics_of(&[
            "--set",
            "end_stop_stiffness=9e9",
            "--set",
            "cavitation=vapour",
            "--pulse",
            pulse,
        ]);
    }
}

#[test]
fn a_solver_failure_says_so_with_its_own_exit_status() {
    // An undamped 3e12 N/m stop: the rod bounces at ~45 kHz for a long time. At the default
    // tolerance the integrator runs out of steps; the message says it is the solver's and what
    // to try, and what it suggests works.
    let stiff = [
        "--set",
        "end_stop_stiffness=3e12",
        "--direction",
        "retract",
        "--pulse",
        "10ms,10s",
    ];
    let args = [&["simulate"][..], &stiff].concat();
    let out = advisor().args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(err.contains("the solver failed"), "{err}");
    assert!(err.contains("rtol = 1e-8"), "{err}");
    assert!(!err.contains("reached the"), "not an end of stroke: {err}");
    // Under --format json the error object carries the same exit status.
    let out = advisor()
        .args(&args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["error"]["exit_code"], 3, "{v}");
    metrics_of(&[&stiff[..], &["--set", "rtol=1e-8"]].concat());
    // The rod was on the undamped stop when it failed: the message names the stop and a
    // damping of 1 % of critical, 2·√(k·m)/100 for the paper's mass, and that damping runs.
    assert!(
        err.contains("damp the end stop the rod rings on (undamped)"),
        "{err}"
    );
    let mass_kg = json_of(&["simulate", "--format", "json"])["inputs"]["mass_kg"]
        .as_f64()
        .unwrap();
    let suggested = err
        .split("end_stop_damping = ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .expect("a suggested damping");
    let c: f64 = suggested.parse().unwrap();
    let expect = 0.02 * (3e12 * mass_kg).sqrt();
    assert!((c - expect).abs() <= 0.05 * expect, "{c} vs {expect}");
    let damping = format!("end_stop_damping={suggested}");
    metrics_of(&[&stiff[..], &["--set", &damping]].concat());
}

#[test]
fn a_clamp_floor_bounds_the_peak_as_well_as_the_minimum() {
    let m = metrics_of(&[
        "--opening",
        "1um",
        "--set",
        "cavitation=clamp",
        "--set",
        "vapour_pressure=0.5MPa",
    ]);
    assert!(m["min_pressure_pa"].as_f64().unwrap() >= 0.5e6 - 1.0, "{m}");
}

#[test]
fn a_cavitation_floor_above_the_pump_pressure_is_refused() {
    for cavitation in ["clamp", "vapour"] {
        let out = advisor()
            .args(["simulate", "--set", &format!("cavitation={cavitation}")])
            .args([
                "--set",
                "vapour_pressure=1MPa",
                "--set",
                "pump_pressure=0.8MPa",
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("vapour_pressure") && err.contains("pump pressure"),
            "{err}"
        );
    }
    // Without cavitation the floor is not used, so nothing is inconsistent.
    advisor()
        .args(["simulate", "--set", "vapour_pressure=1MPa"])
        .args(["--set", "pump_pressure=0.8MPa"])
        .assert()
        .success();
}

#[test]
fn a_rod_that_does_not_move_has_no_steady_speed_rather_than_an_infinite_variation() {
    // 1 Pa of supply against stiff bristles: the rod stands still (its velocity is zero to
    // within the integrator's tolerance).
    let still = [
        "--set",
        "pump_pressure=1Pa",
        "--set",
        "bristle_stiffness=1e12",
    ];
    let out = advisor().arg("simulate").args(still).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(!text.contains("inf %"), "{text}");
    assert!(text.contains("no steady speed"), "{text}");
    let v = json_of(&[&["simulate", "--format", "json"][..], &still[..]].concat());
    assert!(v["metrics"]["steady_speed_variation"].is_null(), "{v}");
}
