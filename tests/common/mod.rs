//! Helpers shared by the integration tests that run the real binary.
#![allow(dead_code)] // each test file uses its own subset

use assert_cmd::Command;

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
