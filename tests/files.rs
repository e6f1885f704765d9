//! Files and streams through the real binary: outputs are written whole or not at all (also on
//! SIGINT, SIGTERM and SIGHUP, which remove the temporary files; a report folder is swapped in
//! whole), an output equal to an input is refused, input files are read with a size limit, a
//! trace step too fine for the run is refused, a failed write to stdout is an error, the default
//! JSON of every command is the same bytes run to run (wall times only with `--timing`), and
//! errors under `--format json` are a JSON object on stdout too.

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

/// Wait (at most 60 s) until a file whose name starts with `prefix` is in `dir`.
fn wait_for(dir: &Path, prefix: &str) -> bool {
    let start = std::time::Instant::now();
    while start.elapsed().as_secs() < 60 {
        let found = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(prefix));
        if found {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    false
}

/// Send signal `name` (INT, TERM, HUP) to `child`.
fn signal(child: &std::process::Child, name: &str) {
    let ok = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

/// The names in `dir` that start with `.` (the temporary files and folders of outputs).
fn hidden(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

/// Each signal that ends a program and may be caught (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1,
/// SIGUSR2, SIGALRM) while `sweep --out big.csv` writes: the hidden temporary file is removed,
/// the previous big.csv is whole, and the process ends by that signal (the shell's 130, 143,
/// 129, …). SIGKILL, which no program can catch, is the test above.
#[test]
fn a_signal_during_a_sweep_removes_its_temporary_file_and_ends_the_run_by_that_signal() {
    use std::os::unix::process::ExitStatusExt;
    let f = Fixture::new();
    let out = f.path("big.csv");
    for (name, number) in [
        ("INT", 2),
        ("TERM", 15),
        ("HUP", 1),
        ("QUIT", 3),
        ("USR1", 10),
        ("USR2", 12),
        ("ALRM", 14),
    ] {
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
        assert!(
            wait_for(f.dir.path(), ".big.csv."),
            "no temporary file appeared"
        );
        signal(&child, name);
        let status = child.wait().unwrap();
        assert_eq!(status.signal(), Some(number), "SIG{name}: {status:?}");
        assert_eq!(
            std::fs::read_to_string(&out).unwrap(),
            "the previous content\n"
        );
        assert_eq!(
            hidden(f.dir.path()),
            Vec::<String>::new(),
            "SIG{name} left them"
        );
    }
}

/// The files of a folder: name → bytes.
fn folder(dir: &Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

/// `report --out rep` over an older report, ended by SIGTERM at several points of its run:
/// `rep` is always wholly the old report or wholly the new one (it is written beside the old one
/// and swapped in whole), and nothing is left beside it. A folder holding a file a report does
/// not write is refused before the search (exit 2), and left as it was.
#[test]
fn an_interrupted_report_leaves_one_whole_report_and_nothing_beside_it() {
    let f = Fixture::new();
    let root = f.dir.path();
    let report = |mass: &str, dir: &str| {
        let mut cmd = Command::new(assert_cmd::cargo::cargo_bin("advisor"));
        cmd.args(["report", "--pmax", "20.63MPa", "--mass", mass, "--out", dir])
            .current_dir(root)
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        cmd
    };
    assert!(report("47kg", "old").status().unwrap().success());
    let start = std::time::Instant::now();
    assert!(report("40kg", "new").status().unwrap().success());
    let full = start.elapsed();
    let (old, new) = (folder(&root.join("old")), folder(&root.join("new")));
    assert_ne!(old, new);
    assert!(old.contains_key("index.html") && old.keys().any(|k| k.ends_with(".svg")));
    let mut interrupted = 0;
    for tenth in [3, 6, 9, 12] {
        std::fs::remove_dir_all(root.join("rep")).ok();
        std::fs::create_dir(root.join("rep")).unwrap();
        for (name, bytes) in &old {
            std::fs::write(root.join("rep").join(name), bytes).unwrap();
        }
        let mut child = report("40kg", "rep").spawn().unwrap();
        std::thread::sleep(full * tenth / 10);
        signal(&child, "TERM");
        let status = child.wait().unwrap();
        interrupted += usize::from(!status.success());
        let now = folder(&root.join("rep"));
        assert!(
            now == old || now == new,
            "after {tenth}/10 of a run: a mix of two reports"
        );
        assert_eq!(
            hidden(root),
            Vec::<String>::new(),
            "after {tenth}/10 of a run"
        );
    }
    assert!(interrupted > 0, "no run was interrupted");
    // A foreign file: refused at once, nothing changed.
    std::fs::write(root.join("rep/notes.txt"), "mine").unwrap();
    let before = folder(&root.join("rep"));
    let o = run(&[
        "report",
        "--pmax",
        "20.63MPa",
        "--mass",
        "40kg",
        "--out",
        root.join("rep").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("holds notes.txt, which this command does not write"),
        "{}",
        stderr(&o)
    );
    assert_eq!(folder(&root.join("rep")), before);
}

/// A trace step too fine: `--trace-step 1e-9` (with `--trace` or `--plot`) is refused
/// (exit 2) naming the smallest step this run allows, before any file is written; a fine step
/// that is allowed streams every sample to the file.
#[test]
fn a_trace_step_too_fine_is_refused_naming_the_smallest_one_and_a_fine_one_is_streamed() {
    let f = Fixture::new();
    for output in ["--trace", "--plot"] {
        let target = f.path("fine.out");
        let o = run(&[
            "simulate",
            "--trace-step",
            "1e-9",
            output,
            target.to_str().unwrap(),
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("--trace-step 0.001 us: 610000002 samples over this run of 610 ms, more than the 10000000 a trace may hold; the smallest step for this run is --trace-step 0.0611 us"),
            "{e}"
        );
        assert!(!target.exists());
        assert_eq!(hidden(f.dir.path()), Vec::<String>::new());
    }
    // 10 µs over the 0.61 s run: 61 001 samples (the end, 0.61 s, is on the grid), one a line.
    let o = run(&[
        "simulate",
        "--trace-step",
        "10us",
        "--trace",
        f.s("fine.csv"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(f.path("fine.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + 61_001);
    assert!(
        text.lines().nth(2).unwrap().starts_with("0.00001,"),
        "{text:.200}"
    );
    assert!(text.lines().last().unwrap().starts_with("0.61,"));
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

/// The outputs of the issue's four commands, each onto a regular file (the reference bytes),
/// onto a named pipe with a reader, a pipe without one, a link to a file, and (as root, which
/// CI is) onto device nodes made for the test: a copy of `/dev/null` and one of `/dev/full`.
/// The pipe gets the file's bytes and stays a pipe; without a reader it is refused (exit 2,
/// saying so) at once; the link stays a link, its target gets the bytes; the nodes stay nodes
/// (the full one's write fails, exit 2, instead of the node being replaced by a file).
#[test]
fn outputs_onto_a_device_a_pipe_and_a_link_keep_the_node_and_the_link() {
    use std::os::unix::fs::FileTypeExt;
    let f = Fixture::new();
    let d = f.dir.path();
    let commands: [(&str, Vec<&str>); 4] = [
        (
            "control --out-st",
            vec![
                "control",
                "--from",
                "100mm",
                "--target",
                "600mm",
                "--pmax",
                "20.63MPa",
                "--mass",
                "47",
                "--max-evaluations",
                "8",
                "--out-st",
            ],
        ),
        ("sweep --out", vec!["sweep", "--mass", "27,37", "--out"]),
        (
            "simulate --trace",
            vec!["simulate", "--trace-step", "5ms", "--trace"],
        ),
        ("merge --out", vec!["merge", f.s("s.part"), "--out"]),
    ];
    let kind = |p: &Path| std::fs::symlink_metadata(p).unwrap().file_type();
    let root = Command::new("id").arg("-u").output().unwrap().stdout == b"0\n";
    if !root {
        eprintln!("skipped: the device-node cases need root (mknod); CI runs them as root");
    }
    for (name, args) in &commands {
        let out = |path: &Path| advisor().args(args).arg(path).output().unwrap();
        let plain = d.join("plain");
        assert!(out(&plain).status.success(), "{name}");
        let reference = std::fs::read(&plain).unwrap();
        // A pipe with a reader.
        let fifo = d.join("fifo");
        let _ = std::fs::remove_file(&fifo);
        assert!(Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let o = out(&fifo);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("is a named pipe with no reader"),
            "{name}: {}",
            stderr(&o)
        );
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        let start = std::time::Instant::now();
        let o = loop {
            let o = out(&fifo);
            // The reader opens the pipe when its thread runs: until then the pipe has none.
            if o.status.code() != Some(2) || start.elapsed().as_secs() > 20 {
                break o;
            }
        };
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(reader.join().unwrap(), reference, "{name} through a pipe");
        assert!(kind(&fifo).is_fifo(), "{name}: the pipe was replaced");
        // A link to a file.
        let (link, target) = (d.join("link"), d.join("target"));
        let _ = std::fs::remove_file(&link);
        std::fs::write(&target, "the previous content").unwrap();
        std::os::unix::fs::symlink("target", &link).unwrap();
        assert!(out(&link).status.success(), "{name}");
        assert!(kind(&link).is_symlink(), "{name}: the link was replaced");
        assert_eq!(
            std::fs::read(&target).unwrap(),
            reference,
            "{name} through a link"
        );
        if root {
            for (node, minor, ok) in [("null", "3", true), ("full", "7", false)] {
                let path = d.join(node);
                let _ = std::fs::remove_file(&path);
                let made = Command::new("mknod")
                    .arg(&path)
                    .args(["c", "1", minor])
                    .status();
                assert!(made.unwrap().success(), "mknod {node}");
                let o = out(&path);
                if ok {
                    assert!(o.status.success(), "{name} {node}: {}", stderr(&o));
                } else {
                    assert_eq!(o.status.code(), Some(2), "{name} {node}: {}", stderr(&o));
                    assert!(
                        stderr(&o).contains("No space left"),
                        "{name}: {}",
                        stderr(&o)
                    );
                }
                assert!(
                    kind(&path).is_char_device(),
                    "{name}: the node {node} was replaced"
                );
            }
        }
        assert_eq!(hidden(d), Vec::<String>::new(), "{name} left temporaries");
    }
}

/// Every JSON file the command line reads refuses a key given twice, naming it (serde alone
/// keeps the last one silently): a model file (`predict --model`), a calibration file
/// (`optimize --calibrated`) and a rule file (`simulate --rule`).
#[test]
fn json_files_with_a_key_twice_are_refused_naming_the_key() {
    let f = Fixture::new();
    let doubled = |from: &str, to: &str, key: &str| {
        let text = std::fs::read_to_string(f.path(from)).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let again = format!("{{{:?}: {}, ", key, v[key]);
        std::fs::write(f.path(to), text.replacen('{', &again, 1)).unwrap();
    };
    doubled("m.json", "m2.json", "source");
    std::fs::write(f.path("cal.json"), r#"{"free": [], "free": ["x"]}"#).unwrap();
    advisor()
        .args([
            "control", "--from", "100mm", "--target", "600mm", "--pmax", "20.63MPa",
        ])
        .args([
            "--mass",
            "47",
            "--max-evaluations",
            "8",
            "--out",
            f.s("rule.json"),
        ])
        .assert()
        .success();
    doubled("rule.json", "rule2.json", "advisor_rule_version");
    for (args, key) in [
        (
            vec![
                "predict",
                "--model",
                f.s("m2.json"),
                "--at",
                "mass_kg=37,opening_m=0.3e-3",
            ],
            "source",
        ),
        (
            vec![
                "optimize",
                "--pmax",
                "20.63MPa",
                "--mass",
                "47",
                "--calibrated",
                f.s("cal.json"),
            ],
            "free",
        ),
        (
            vec!["simulate", "--rule", f.s("rule2.json")],
            "advisor_rule_version",
        ),
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("duplicate key \"{key}\"")),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}
