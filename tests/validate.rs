//! `advisor validate` and `advisor calibrate` through the real binary: a trace written by
//! `simulate --trace` validates with RRMSE ≈ 0, calibration recovers known dead volumes and
//! bulk modulus, malformed measured files exit 2 naming the problem, and the JSON keys.

use crate::common;
use common::*;

use advisor::simulate::TRACE_COLUMNS;
use predicates::prelude::*;
use std::path::{Path, PathBuf};

/// Write a trace with `simulate --trace` and the extra flags.
fn trace(dir: &Path, name: &str, flags: &[&str]) -> PathBuf {
    let path = dir.join(name);
    let p = path.to_str().unwrap();
    let mut args = vec!["simulate", "--trace", p];
    args.extend_from_slice(flags);
    advisor().args(&args).assert().success();
    path
}

/// The trace's signals: every column after time.
const SIGNALS: &[&str] = TRACE_COLUMNS.split_first().unwrap().1;

#[test]
fn validate_on_own_trace_is_exact_and_has_the_keys() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(
        dir.path(),
        "t.csv",
        &["--mass", "47kg", "--opening", "0.42mm"],
    );
    let svg = dir.path().join("v.svg");
    let v = json_of(&[
        "validate",
        "--measured",
        t.to_str().unwrap(),
        "--mass",
        "47kg",
        "--opening",
        "0.42mm",
        "--format",
        "json",
        "--plot",
        svg.to_str().unwrap(),
    ]);
    for s in SIGNALS {
        let f = &v["signals"][s];
        assert!(f["rmse"].is_number(), "{s}: {v}");
        let rr = f["rrmse_percent"].as_f64().unwrap();
        assert!(rr < 1e-3, "{s}: RRMSE {rr} %");
        assert_eq!(f["rating"], "excellent");
        assert!(f["samples"].as_u64().unwrap() > 1000);
    }
    assert_eq!(v["problem"]["mass_kg"], 47.0);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("velocity_m_s"));
    // pressures in MPa and lengths in mm, not SI with e-notation ticks
    for label in [
        "p1_pa (MPa)",
        "p2_pa (MPa)",
        "position_m (mm)",
        "spool_position_m (mm)",
    ] {
        assert!(text.contains(label), "no axis {label}");
    }
    assert!(!text.contains("(Pa)") && !text.contains("e6\n") && !text.contains("e-4\n"));
}

#[test]
fn validate_interpolates_a_coarse_time_base_and_rates_a_mismatch() {
    // Every 7th row of the trace, a subset of columns: still exact at those instants.
    let dir = tempfile::tempdir().unwrap();
    let t = trace(dir.path(), "t.csv", &[]);
    let text = std::fs::read_to_string(&t).unwrap();
    let mut out = String::from("velocity_m_s,time_s\n");
    for (i, line) in text.lines().skip(1).enumerate() {
        if i % 7 == 3 {
            let f: Vec<&str> = line.split(',').collect();
            out.push_str(&format!("{},{}\n", f[3], f[0]));
        }
    }
    let sub = dir.path().join("sub.csv");
    std::fs::write(&sub, out).unwrap();
    let m = sub.to_str().unwrap();
    let v = json_of(&["validate", "--measured", m, "--format", "json"]);
    assert!(
        v["signals"]["velocity_m_s"]["rrmse_percent"]
            .as_f64()
            .unwrap()
            < 1e-3
    );
    assert!(v["signals"].get("position_m").is_none());
    // A heavier mass than measured: a worse, but finite, rating.
    let v = json_of(&[
        "validate",
        "--measured",
        m,
        "--mass",
        "57kg",
        "--format",
        "json",
    ]);
    let rr = v["signals"]["velocity_m_s"]["rrmse_percent"]
        .as_f64()
        .unwrap();
    assert!(rr > 1.0, "{rr}");
}

#[test]
fn calibrate_recovers_dead_volumes() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(
        dir.path(),
        "dv.csv",
        &["--set", "dead_volume_a=2e-5", "--set", "dead_volume_b=1e-5"],
    );
    let v = json_of(&[
        "calibrate",
        "--measured",
        t.to_str().unwrap(),
        "--free",
        "dead_volume_a,dead_volume_b",
        "--format",
        "json",
    ]);
    let a = v["parameters"]["dead_volume_a"].as_f64().unwrap();
    let b = v["parameters"]["dead_volume_b"].as_f64().unwrap();
    assert!((a / 2e-5 - 1.0).abs() < 0.02, "dead_volume_a {a}");
    assert!((b / 1e-5 - 1.0).abs() < 0.02, "dead_volume_b {b}");
    for k in ["dead_volume_a", "dead_volume_b"] {
        let u = v["uncertainty"][k].as_f64().unwrap();
        assert!((0.0..1e-6).contains(&u), "{k} ± {u}");
    }
    for s in SIGNALS {
        assert!(v["before"][s]["rmse"].is_number(), "before.{s}");
        assert!(v["after"][s]["rmse"].is_number(), "after.{s}");
    }
    let before = v["before"]["p2_pa"]["rrmse_percent"].as_f64().unwrap();
    let after = v["after"]["p2_pa"]["rrmse_percent"].as_f64().unwrap();
    assert!(after < before / 10.0, "{before} -> {after}");
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    assert!(v["evaluations"].as_u64().unwrap() > v["iterations"].as_u64().unwrap());
    // The file names the machine it was measured on (the paper's here) and the machine as
    // calibrated: another fingerprint, since the dead volumes are the machine's.
    let paper = advisor::Problem::default();
    assert_eq!(v["problem"]["fingerprint"], paper.fingerprint());
    let mut calibrated = paper.clone();
    calibrated.params.dead_volume_a = a;
    calibrated.params.dead_volume_b = b;
    assert_eq!(
        v["problem"]["calibrated_fingerprint"],
        calibrated.fingerprint()
    );
    assert_ne!(v["problem"]["calibrated_fingerprint"], paper.fingerprint());
}

#[test]
fn calibrate_recovers_bulk_modulus_within_explicit_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let t = trace(dir.path(), "e.csv", &["--set", "bulk_modulus=1500MPa"]);
    let v = json_of(&[
        "calibrate",
        "--measured",
        t.to_str().unwrap(),
        "--free",
        "bulk_modulus",
        "--bounds",
        "bulk_modulus=1000MPa..2500MPa",
        "--format",
        "json",
    ]);
    let e = v["parameters"]["bulk_modulus"].as_f64().unwrap();
    assert!((e / 1.5e9 - 1.0).abs() < 0.01, "bulk_modulus {e}");
    assert_eq!(v["bounds"]["bulk_modulus"][0], 1e9);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn malformed_measured_files_exit_2_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        ("empty.csv", "", "empty"),
        (
            "notime.csv",
            "t,position_m\n0,0.4\n0.1,0.41\n",
            "no time_s column",
        ),
        (
            "unsorted.csv",
            "time_s,position_m\n0,0.4\n0.2,0.41\n0.1,0.42\n",
            "row 4",
        ),
        ("dup.csv", "time_s,position_m\n0,0.4\n0,0.41\n", "row 3"),
        (
            "nan.csv",
            "time_s,position_m\n0,0.4\n0.1,NaN\n",
            "row 3, column position_m",
        ),
        ("text.csv", "time_s,p1_pa\n0,1e5\n0.1,abc\n", "column p1_pa"),
        ("unknown.csv", "time_s,speed\n0,1\n0.1,1\n", "'speed'"),
        ("short.csv", "time_s,position_m\n0,0.4\n", "at least 2"),
    ];
    for (name, text, needle) in cases {
        let p = write(d, name, text);
        for cmd in [
            vec!["validate", "--measured", p.as_str()],
            vec![
                "calibrate",
                "--measured",
                p.as_str(),
                "--free",
                "bulk_modulus",
            ],
        ] {
            advisor()
                .args(&cmd)
                .assert()
                .code(2)
                .stderr(predicate::str::contains(needle).and(predicate::str::contains(name)));
        }
    }
    advisor()
        .args(["validate", "--measured", "/nonexistent/m.csv"])
        .assert()
        .code(2);
}

#[test]
fn calibrate_rejects_bad_free_and_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "m.csv", "time_s,position_m\n0,0.4\n0.1,0.41\n");
    for (args, needle) in [
        (vec!["--free", "bulk_modulu"], "bulk_modulus"),
        (vec!["--free", "rtol"], "cannot be fitted"),
        (vec!["--free", "load_force"], "--bounds load_force"),
        (
            vec![
                "--free",
                "bulk_modulus",
                "--bounds",
                "bulk_modulus=2GPa..1GPa",
            ],
            "LO must be below HI",
        ),
        (
            vec!["--free", "bulk_modulus", "--bounds", "mass=1..2"],
            "not among the --free",
        ),
        (vec!["--free", "mass", "--bounds", "mass=1kg"], "LO..HI"),
    ] {
        let mut a = vec!["calibrate", "--measured", p.as_str()];
        a.extend(args);
        advisor()
            .args(&a)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(needle));
    }
}
