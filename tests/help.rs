//! Every command's `--help` ends with examples, and every example runs as written (in a fresh
//! folder, in the order of the commands, so that the files one example writes are there for
//! the next: `simulate` writes run.csv for `validate`, `sweep` sweep.csv for `fit`, …).

use crate::common;
use common::*;

/// The commands in the order their examples build on each other.
const ORDER: [&str; 13] = [
    "params",
    "simulate",
    "sweep",
    "merge",
    "plot-sweep",
    "validate",
    "calibrate",
    "fit",
    "predict",
    "optimize",
    "control",
    "report",
    "fmu",
];

#[test]
#[ignore = "long: runs every example of every --help through the binary, ~17 s (cargo test --test all -- --ignored)"]
fn every_help_has_examples_that_run() {
    let dir = tempfile::tempdir().unwrap();
    for cmd in ORDER {
        let o = advisor().args([cmd, "--help"]).output().unwrap();
        assert!(o.status.success());
        let help = String::from_utf8(o.stdout).unwrap();
        let (_, examples) = help
            .split_once("\nExamples:\n")
            .unwrap_or_else(|| panic!("advisor {cmd} --help has no examples:\n{help}"));
        let lines: Vec<&str> = examples
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        assert!(!lines.is_empty(), "{cmd}");
        for line in lines {
            let words: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(words[0], "advisor", "{cmd}: {line}");
            let o = advisor()
                .current_dir(dir.path())
                .args(&words[1..])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            if words[1] == "fmu" && !o.status.success() {
                // Needs the FMU's shared library (fmu/build.sh): the example must at least parse
                // and ask for it.
                assert!(err.contains("shared library"), "{line}: {err}");
                continue;
            }
            assert!(o.status.success(), "example `{line}` fails: {err}");
        }
    }
}
