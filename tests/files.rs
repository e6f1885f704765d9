//! Files and streams through the real binary (issue 15, deliverables 3 and 4): outputs are
//! written whole or not at all, an output equal to an input is refused, input files are read
//! with a size limit, a failed write to stdout is an error, the default JSON of every command is
//! the same bytes run to run (wall times only with `--timing`), and errors under `--format json`
//! are a JSON object on stdout too.

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The fixtures every test here needs, in a fresh folder: a measured trace, a sweep CSV, a
/// fitted model and a problem file.
struct Fixture {
    dir: tempfile::TempDir,
}

impl Fixture {
    fn new() -> Self {
        let f = Self {
            dir: tempfile::tempdir().unwrap(),
        };
        advisor()
            .args(["simulate", "--trace", f.s("t.csv"), "--trace-step", "1ms"])
            .assert()
            .success();
        advisor()
            .args([
                "sweep",
                "--mass",
                "27,37,47",
                "--opening",
                "0.22,0.32,0.42mm",
                "--out",
                f.s("data.csv"),
            ])
            .assert()
            .success();
        advisor()
            .args([
                "fit",
                "--data",
                f.s("data.csv"),
                "--response",
                "peak_pressure_pa",
                "--inputs",
                "mass_kg,opening_m",
                "--out",
                f.s("m.json"),
            ])
            .assert()
            .success();
        std::fs::write(f.path("p.toml"), advisor::problem::PAPER_TOML).unwrap();
        f
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// The path as a `&str` that lives as long as the fixture.
    fn s(&self, name: &str) -> &'static str {
        Box::leak(
            self.path(name)
                .to_str()
                .unwrap()
                .to_string()
                .into_boxed_str(),
        )
    }

    fn files(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(args: &[&str]) -> Output {
    advisor().args(args).output().unwrap()
}

/// Every file output refuses to replace an input of the same run (exit 2, both flags named) and
/// leaves it as it was; another name for the same file (`dir/../file`) is the same file.
#[test]
fn an_output_equal_to_an_input_is_refused() {
    let f = Fixture::new();
    let aliased = format!(
        "{}/../{}/data.csv",
        f.s(""),
        f.dir.path().file_name().unwrap().to_str().unwrap()
    );
    let cases: Vec<(Vec<&str>, &str, &str, &str)> = vec![
        (
            vec![
                "fit",
                "--data",
                f.s("data.csv"),
                "--response",
                "peak_pressure_pa",
                "--inputs",
                "mass_kg,opening_m",
                "--out",
                f.s("data.csv"),
            ],
            "--out",
            "--data",
            "data.csv",
        ),
        (
            vec![
                "fit",
                "--data",
                f.s("data.csv"),
                "--response",
                "peak_pressure_pa",
                "--inputs",
                "mass_kg,opening_m",
                "--out",
                Box::leak(aliased.into_boxed_str()),
            ],
            "--out",
            "--data",
            "data.csv",
        ),
        (
            vec![
                "sweep",
                "--problem",
                f.s("p.toml"),
                "--mass",
                "27,37",
                "--out",
                f.s("p.toml"),
            ],
            "--out",
            "--problem",
            "p.toml",
        ),
        (
            vec![
                "validate",
                "--measured",
                f.s("t.csv"),
                "--plot",
                f.s("t.csv"),
            ],
            "--plot",
            "--measured",
            "t.csv",
        ),
        (
            vec![
                "simulate",
                "--problem",
                f.s("p.toml"),
                "--trace",
                f.s("p.toml"),
            ],
            "--trace",
            "--problem",
            "p.toml",
        ),
        (
            vec![
                "plot-sweep",
                "--data",
                f.s("data.csv"),
                "--x",
                "mass_kg",
                "--y",
                "peak_pressure_pa",
                "--out",
                f.s("data.csv"),
            ],
            "--out",
            "--data",
            "data.csv",
        ),
    ];
    for (args, out_flag, in_flag, name) in cases {
        let before = std::fs::read(f.path(name)).unwrap();
        let o = run(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains(out_flag) && e.contains(in_flag) && e.contains("same file"),
            "{args:?}: {e}"
        );
        assert_eq!(
            std::fs::read(f.path(name)).unwrap(),
            before,
            "{args:?} changed {name}"
        );
    }
    // A part of a merge given as its output.
    let part = f.path("s.part");
    advisor()
        .args([
            "sweep",
            "--mass",
            "27,37",
            "--shard",
            "0/1",
            "--out",
            f.s("s.part"),
        ])
        .assert()
        .success();
    let before = std::fs::read(&part).unwrap();
    let o = run(&["merge", f.s("s.part"), "--out", f.s("s.part")]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("PARTS"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&part).unwrap(), before);
    // Nothing was left behind: no temporary files.
    assert!(
        f.files().iter().all(|n| !n.ends_with(".tmp")),
        "{:?}",
        f.files()
    );
}

/// `/dev/zero` as any input file: exit 2 within seconds, naming the flag, the file and the
/// limit (not gigabytes read into memory).
#[test]
fn input_files_are_read_with_a_size_limit_that_names_the_file() {
    let f = Fixture::new();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["simulate", "--problem", "/dev/zero"], "--problem"),
        (vec!["validate", "--measured", "/dev/zero"], "--measured"),
        (
            vec![
                "calibrate",
                "--measured",
                "/dev/zero",
                "--free",
                "bulk_modulus",
            ],
            "--measured",
        ),
        (
            vec![
                "predict",
                "--model",
                "/dev/zero",
                "--at",
                "mass_kg=37,opening_m=0.3e-3",
            ],
            "--model",
        ),
        (
            vec![
                "fit",
                "--data",
                "/dev/zero",
                "--response",
                "peak_pressure_pa",
                "--inputs",
                "mass_kg",
                "--out",
                f.s("z.json"),
            ],
            "--data",
        ),
        (
            vec![
                "plot-sweep",
                "--data",
                "/dev/zero",
                "--x",
                "mass_kg",
                "--y",
                "peak_pressure_pa",
                "--out",
                f.s("z.svg"),
            ],
            "--data",
        ),
    ];
    for (args, flag) in cases {
        let t = std::time::Instant::now();
        let o = run(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains(&format!("{flag} /dev/zero")) && e.contains("64 MiB"),
            "{args:?}: {e}"
        );
        assert!(
            t.elapsed().as_secs_f64() < 30.0,
            "{args:?} took {:?}",
            t.elapsed()
        );
    }
    assert!(!f.path("z.json").exists() && !f.path("z.svg").exists());
}

/// An interrupted sweep leaves the previous `--out` file whole, and a complete one replaces it
/// without leaving a temporary file.
#[test]
fn an_interrupted_sweep_leaves_the_previous_file() {
    let f = Fixture::new();
    let out = f.path("big.csv");
    std::fs::write(&out, "the previous content\n").unwrap();
    let mut child = Command::new(assert_cmd::cargo::cargo_bin("advisor"))
        .args([
            "sweep",
            "--mass",
            "17kg..57kg:200",
            "--opening",
            "0.12mm..0.52mm:50",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the sweep ended before the interrupt"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "the previous content\n"
    );
    // A whole run replaces it; the folder holds only the fixtures and the output.
    let before = f.files();
    advisor()
        .args(["sweep", "--mass", "27,37", "--out", f.s("big.csv")])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 3, "{text}");
    let after: Vec<String> = f
        .files()
        .into_iter()
        .filter(|n| !n.ends_with(".tmp"))
        .collect();
    assert_eq!(
        after,
        before
            .into_iter()
            .filter(|n| !n.ends_with(".tmp"))
            .collect::<Vec<_>>()
    );
    // The killed run's temporary file is the only trace it may leave (a hidden name).
    for n in f.files().iter().filter(|n| n.ends_with(".tmp")) {
        assert!(n.starts_with(".big.csv."), "{n}");
    }
}

/// Run `advisor ARGS > /dev/full`.
fn to_full(args: &[&str]) -> Output {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    Command::new(assert_cmd::cargo::cargo_bin("advisor"))
        .args(args)
        .stdout(Stdio::from(full))
        .output()
        .unwrap()
}

/// Every command and format that prints to stdout reports a failed write with a message and a
/// non-zero exit status.
#[test]
fn a_failed_write_to_stdout_is_an_error_for_every_command() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let f = Fixture::new();
    let m = f.s("m.json");
    let t = f.s("t.csv");
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate"],
        vec!["simulate", "--format", "json"],
        vec!["params"],
        vec!["sweep", "--mass", "27,37"],
        vec!["sweep", "--mass", "27,37", "--format", "json"],
        vec!["validate", "--measured", t],
        vec!["validate", "--measured", t, "--format", "json"],
        vec!["calibrate", "--measured", t, "--free", "bulk_modulus"],
        vec![
            "calibrate",
            "--measured",
            t,
            "--free",
            "bulk_modulus",
            "--format",
            "json",
        ],
        vec![
            "predict",
            "--model",
            m,
            "--at",
            "mass_kg=37,opening_m=0.3e-3",
        ],
        vec![
            "predict",
            "--model",
            m,
            "--at",
            "mass_kg=37,opening_m=0.3e-3",
            "--format",
            "table",
        ],
        vec![
            "fit",
            "--data",
            f.s("data.csv"),
            "--response",
            "peak_pressure_pa",
            "--inputs",
            "mass_kg,opening_m",
            "--out",
            f.s("m2.json"),
        ],
        vec![
            "optimize", "--pmax", "20.63MPa", "--mass", "47", "--free", "opening",
        ],
        vec![
            "optimize", "--pmax", "20.63MPa", "--mass", "47", "--free", "opening", "--format",
            "json",
        ],
        vec!["merge", f.s("s.part")],
    ];
    advisor()
        .args([
            "sweep",
            "--mass",
            "27,37",
            "--shard",
            "0/1",
            "--out",
            f.s("s.part"),
        ])
        .assert()
        .success();
    for args in cases {
        let o = to_full(&args);
        let e = stderr(&o);
        assert!(!o.status.success(), "{args:?} exits 0 on a full stdout");
        assert!(
            e.contains("No space left") && !e.contains("panicked"),
            "{args:?}: {e}"
        );
    }
}

/// The default JSON of every command is the same bytes run to run, without wall times;
/// `--timing` adds them.
#[test]
fn json_is_byte_reproducible_and_times_only_with_timing() {
    let f = Fixture::new();
    let m = f.s("m.json");
    let t = f.s("t.csv");
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate", "--format", "json"],
        vec!["simulate", "--physics", "realistic", "--format", "json"],
        vec![
            "sweep",
            "--mass",
            "27,37",
            "--opening",
            "0.22,0.32mm",
            "--format",
            "json",
        ],
        vec!["validate", "--measured", t, "--format", "json"],
        vec![
            "calibrate",
            "--measured",
            t,
            "--free",
            "bulk_modulus",
            "--format",
            "json",
        ],
        vec![
            "predict",
            "--model",
            m,
            "--at",
            "mass_kg=37,opening_m=0.3e-3",
        ],
        vec![
            "optimize",
            "--pmax",
            "20.63MPa",
            "--mass",
            "47",
            "--free",
            "opening,response_time",
            "--format",
            "json",
        ],
    ];
    for args in cases {
        let a = run(&args);
        let b = run(&args);
        assert!(a.status.success(), "{args:?}: {}", stderr(&a));
        assert_eq!(a.stdout, b.stdout, "{args:?}: not byte-reproducible");
        let text = String::from_utf8_lossy(&a.stdout);
        assert!(
            !text.contains("wall_time") && !text.contains("time_ms"),
            "{args:?}: {text}"
        );
    }
    let v = json_of(&["simulate", "--format", "json", "--timing"]);
    assert!(v["solver"]["wall_time_s"].as_f64().unwrap() > 0.0);
    let v = json_of(&[
        "optimize", "--pmax", "20.63MPa", "--mass", "47", "--free", "opening", "--format", "json",
        "--timing",
    ]);
    assert!(v["wall_time_s"].as_f64().unwrap() > 0.0);
    // The table has the time only with --timing too.
    let solver_line = |args: &[&str]| {
        let table = String::from_utf8(run(args).stdout).unwrap();
        table
            .lines()
            .find(|l| l.starts_with("solver:"))
            .unwrap()
            .to_string()
    };
    assert!(!solver_line(&["simulate"]).ends_with(" ms"));
    assert!(solver_line(&["simulate", "--timing"]).ends_with(" ms"));
}

/// Under `--format json` an error is also `{"error": {message, field, exit_code}}` on stdout
/// (usage errors of the argument parser included); other formats keep stdout empty.
#[test]
fn errors_under_format_json_are_a_json_object_on_stdout() {
    let cases: Vec<(Vec<&str>, i32, Option<&str>)> = vec![
        // End of stroke: a physical failure, exit 1, no field.
        (
            vec!["simulate", "--opening", "3mm", "--format", "json"],
            1,
            None,
        ),
        (
            vec!["simulate", "--pulse", "x", "--format", "json"],
            2,
            Some("--pulse"),
        ),
        (
            vec!["simulate", "--set", "mass=-1", "--format", "json"],
            2,
            Some("--set mass"),
        ),
        (
            vec!["simulate", "--bogus", "--format", "json"],
            2,
            Some("--bogus"),
        ),
        (
            vec!["simulate", "--format=json", "--opening", "1parsec"],
            2,
            Some("--opening"),
        ),
        (
            vec!["sweep", "--mass", "1,x", "--format", "json"],
            2,
            Some("--mass"),
        ),
        (
            vec![
                "validate",
                "--measured",
                "/nonexistent.csv",
                "--format",
                "json",
            ],
            2,
            Some("--measured"),
        ),
        (
            vec![
                "optimize", "--pmax", "5kg", "--mass", "47", "--format", "json",
            ],
            2,
            Some("--pmax"),
        ),
    ];
    for (args, code, field) in cases {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout)
            .unwrap_or_else(|e| panic!("{args:?}: stdout not JSON ({e}): {:?}", o.stdout));
        let err = &v["error"];
        let message = err["message"].as_str().unwrap();
        assert!(
            !message.is_empty() && stderr(&o).contains(message.lines().next().unwrap()),
            "{args:?}: {v}"
        );
        assert_eq!(
            err["exit_code"].as_i64(),
            Some(i64::from(code)),
            "{args:?}: {v}"
        );
        assert_eq!(err["field"].as_str(), field, "{args:?}: {v}");
    }
    let o = run(&["simulate", "--opening", "3mm"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(o.stdout.is_empty());
}
