//! Files and streams through the real binary: outputs are
//! written whole or not at all, an output equal to an input is refused, input files are read
//! with a size limit, a failed write to stdout is an error, the default JSON of every command is
//! the same bytes run to run (wall times only with `--timing`), and errors under `--format json`
//! are a JSON object on stdout too.

use crate::common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The fixtures every test here needs, in a fresh folder: a measured trace, a sweep CSV, a
/// fitted model, a problem file and the part file of a one-shard sweep.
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
            .arg("sweep")
            .args(SMALL_GRID)
            .args(["--out", f.s("data.csv")])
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

    /// A run of every command that prints to stdout, in its default or JSON format (`json`);
    /// the fixtures as `{name}` ([`Fixture::args`]).
    fn printing_commands(&self, json: bool) -> Vec<Vec<&'static str>> {
        let fmt = if json { "--format json" } else { "" };
        // predict prints JSON by default.
        let predict_fmt = if json { "" } else { "--format table" };
        let mut lines = vec![
            format!("simulate {fmt}"),
            format!("sweep --mass 27,37 --opening 0.22,0.32mm {fmt}"),
            format!("validate --measured {{t.csv}} {fmt}"),
            format!("calibrate --measured {{t.csv}} --free bulk_modulus {fmt}"),
            format!("predict --model {{m.json}} --at mass_kg=37,opening_m=0.3e-3 {predict_fmt}"),
            format!("optimize --pmax 20.63MPa --mass 47 --free opening,response_time {fmt}"),
        ];
        if !json {
            // Commands with text output only.
            lines.push("params".into());
            lines.push(
                "fit --data {data.csv} --response peak_pressure_pa --inputs mass_kg,opening_m --out {m2.json}"
                    .into(),
            );
        }
        lines.iter().map(|line| self.args(line)).collect()
    }

    /// A command line split at blanks, each `{name}` replaced by the fixture's file `name`.
    fn args(&self, line: &str) -> Vec<&'static str> {
        line.split_whitespace()
            .map(
                |w| match w.strip_prefix('{').and_then(|w| w.strip_suffix('}')) {
                    Some(name) => self.s(name),
                    None => Box::leak(w.to_string().into_boxed_str()) as &'static str,
                },
            )
            .collect()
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
    let fit = "fit --data {data.csv} --response peak_pressure_pa --inputs mass_kg,opening_m";
    let cases = [
        (
            format!("{fit} --out {{data.csv}}"),
            "--out",
            "--data",
            "data.csv",
        ),
        (
            format!("{fit} --out {aliased}"),
            "--out",
            "--data",
            "data.csv",
        ),
        (
            "sweep --problem {p.toml} --mass 27,37 --out {p.toml}".into(),
            "--out",
            "--problem",
            "p.toml",
        ),
        (
            "validate --measured {t.csv} --plot {t.csv}".into(),
            "--plot",
            "--measured",
            "t.csv",
        ),
        (
            "simulate --problem {p.toml} --trace {p.toml}".into(),
            "--trace",
            "--problem",
            "p.toml",
        ),
        (
            "plot-sweep --data {data.csv} --x mass_kg --y peak_pressure_pa --out {data.csv}".into(),
            "--out",
            "--data",
            "data.csv",
        ),
        (
            "merge {s.part} --out {s.part}".into(),
            "--out",
            "PARTS",
            "s.part",
        ),
    ];
    for (line, out_flag, in_flag, name) in cases {
        let args = f.args(&line);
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
    let cases = [
        ("simulate --problem /dev/zero", "--problem"),
        ("validate --measured /dev/zero", "--measured"),
        (
            "calibrate --measured /dev/zero --free bulk_modulus",
            "--measured",
        ),
        (
            "predict --model /dev/zero --at mass_kg=37,opening_m=0.3e-3",
            "--model",
        ),
        (
            "fit --data /dev/zero --response peak_pressure_pa --inputs mass_kg --out {z.json}",
            "--data",
        ),
        (
            "plot-sweep --data /dev/zero --x mass_kg --y peak_pressure_pa --out {z.svg}",
            "--data",
        ),
    ];
    for (line, flag) in cases {
        let args = f.args(line);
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
    let mut cases = f.printing_commands(false);
    cases.extend(f.printing_commands(true));
    cases.push(vec!["merge", f.s("s.part")]);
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
    let mut cases = f.printing_commands(true);
    cases.push(vec![
        "simulate",
        "--physics",
        "realistic",
        "--format",
        "json",
    ]);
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
        "optimize",
        "--pmax",
        "20.63MPa",
        "--mass",
        "47",
        "--free",
        "opening,response_time",
        "--format",
        "json",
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
