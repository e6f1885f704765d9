//! Helpers shared by the integration tests that run the real binary.
#![allow(dead_code)] // each test file uses its own subset

use assert_cmd::Command;

/// The metric keys SPEC §4 names for every run (written from the spec, not taken from the
/// library, so that a renamed field fails the tests).
pub const SPEC_METRIC_KEYS: [&str; 7] = [
    "steady_speed_m_s",
    "braking_time_s",
    "peak_pressure_pa",
    "min_pressure_pa",
    "stopping_distance_m",
    "speed_fluctuations",
    "peak_chamber",
];

/// The `advisor` binary of this build.
pub fn advisor() -> Command {
    Command::cargo_bin("advisor").expect("binary built")
}

/// Run `advisor ARGS`, require success, parse stdout as JSON.
pub fn json_of(args: &[&str]) -> serde_json::Value {
    let out = advisor().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}
