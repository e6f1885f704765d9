//! One front door: the library's requests and the command line give the same JSON for the same
//! question (the README's headline and envelope runs, a control program, a calibration), and the exit-status table
//! is the one `--help` prints. Python's side of the same comparison is in python/tests.

use crate::common::advisor;
use advisor::request::calibrate::CalibrateRequest;
use advisor::request::control::ControlRequest;
use advisor::request::{ExitStatus, Input, OptimizeRequest, Source};
use std::path::Path;

/// The CLI's JSON of `args` (`--format json` added) and its exit code.
fn cli(args: &[&str]) -> (i32, serde_json::Value) {
    let out = advisor()
        .args(args)
        .args(["--format", "json"])
        .output()
        .expect("runs");
    let v = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{args:?}: {e}: {}", String::from_utf8_lossy(&out.stderr)));
    (out.status.code().unwrap_or(-1), v)
}

fn input(pairs: &[(&str, &str)]) -> Input {
    let mut i = Input::new();
    for (k, v) in pairs {
        i.push(k, *v);
    }
    i
}

#[test]
fn the_headline_through_the_library_is_the_cli() {
    let (code, cli) = cli(&["optimize", "--pmax", "20.63MPa", "--mass", "47"]);
    assert_eq!(code, 0);
    // The crate root's front door, as an embedder calls it.
    let mut problem = advisor::Problem::default();
    problem.set_text("mass", "47").unwrap();
    let lib = advisor::optimize(&OptimizeRequest::new(problem, 20.63e6)).unwrap();
    assert_eq!(lib.json(false), cli);
    // The same question as a door's input.
    let req = OptimizeRequest::from_input(
        &Source::Default,
        input(&[("pmax", "20.63MPa"), ("mass", "47")]),
    )
    .unwrap();
    assert_eq!(advisor::optimize(&req).unwrap().json(false), cli);
}

#[test]
#[ignore = "long: cargo test --test all -- --ignored"]
fn the_envelope_through_the_library_is_the_cli() {
    let args = [
        ("pmax", "20.63MPa"),
        ("mass", "17kg..57kg"),
        ("direction", "extend,retract"),
        ("uncertain", "bulk_modulus=±15%,coulomb_friction=±30%"),
    ];
    let mut flags = vec!["optimize"];
    for (k, v) in &args {
        flags.push(match *k {
            "pmax" => "--pmax",
            "mass" => "--mass",
            "direction" => "--direction",
            _ => "--uncertain",
        });
        flags.push(v);
    }
    let (code, cli) = cli(&flags);
    assert_eq!(code, 0);
    let req = OptimizeRequest::from_input(&Source::Default, input(&args)).unwrap();
    assert_eq!(advisor::optimize(&req).unwrap().json(false), cli);
}

#[test]
fn a_control_program_through_the_library_is_the_cli() {
    // The README's move over the load range, with a small search budget to keep it short.
    let args = [
        ("from", "100mm"),
        ("target", "600mm"),
        ("pmax", "20.63MPa"),
        ("mass", "17kg..57kg"),
        ("max_evaluations", "30"),
    ];
    let mut flags = vec!["control".to_string()];
    for (k, v) in &args {
        flags.push(format!("--{}", k.replace('_', "-")));
        flags.push(v.to_string());
    }
    let flags: Vec<&str> = flags.iter().map(String::as_str).collect();
    let (code, cli) = cli(&flags);
    assert_eq!(code, 0);
    let req = ControlRequest::from_input(&Source::Default, input(&args)).unwrap();
    assert_eq!(req.run().unwrap().json(), cli);
}

#[test]
fn a_calibration_through_the_library_is_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let measured = dir.path().join("m.csv");
    let out = advisor()
        .args([
            "simulate",
            "--set",
            "dead_volume_a=20ml",
            "--trace-step",
            "1ms",
            "--trace",
        ])
        .arg(&measured)
        .output()
        .unwrap();
    assert!(out.status.success());
    let path = measured.to_str().unwrap();
    let (code, cli) = cli(&[
        "calibrate",
        "--measured",
        path,
        "--free",
        "dead_volume_a",
        "--bounds",
        "dead_volume_a=0..50ml",
    ]);
    assert_eq!(code, 0);
    let text = std::fs::read_to_string(&measured).unwrap();
    let mut i = input(&[
        ("free", "dead_volume_a"),
        ("bounds", "dead_volume_a=0..50ml"),
    ]);
    i.push("max_iterations", 40);
    let req = CalibrateRequest::from_input(&Source::Default, i, &text, path).unwrap();
    assert_eq!(req.run().unwrap().json(), cli);
}

#[test]
fn the_exit_status_table_is_the_one_help_prints() {
    let out = advisor().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for (status, meaning) in ExitStatus::TABLE {
        let line = format!("{}  {meaning}", status.code());
        assert!(help.contains(&line), "--help lacks {line:?}:\n{help}");
    }
    // And each status is what a command of that outcome exits with.
    let code = |args: &[&str]| advisor().args(args).output().unwrap().status.code();
    assert_eq!(code(&["simulate"]), Some(ExitStatus::Success.code() as i32));
    assert_eq!(
        code(&["optimize", "--pmax", "1MPa", "--mass", "47"]),
        Some(ExitStatus::Unmet.code() as i32)
    );
    assert_eq!(
        code(&["simulate", "--mass", "-3"]),
        Some(ExitStatus::Input.code() as i32)
    );
    assert!(Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("README.md")
        .exists());
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    for (status, meaning) in ExitStatus::TABLE {
        assert!(
            readme.contains(&format!("| {} | {meaning} |", status.code())),
            "the README's exit-status table lacks {}",
            status.code()
        );
    }
}
