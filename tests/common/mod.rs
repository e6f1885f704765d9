//! Helpers shared by the integration tests that run the real binary.
#![allow(dead_code)] // each test file uses its own subset

pub mod box_designs;
pub mod brute;
pub mod st;
pub mod svg;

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

/// The sentences of a JSON array of strings (an answer's `notes` or `warnings`); the test fails
/// on anything else.
pub fn strings_of(v: &serde_json::Value) -> Vec<&str> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|s| s.as_str().expect("a sentence"))
        .collect()
}

/// The notes of a JSON answer.
pub fn notes_of(v: &serde_json::Value) -> Vec<&str> {
    strings_of(&v["notes"])
}

/// The first note of a JSON answer that `which` picks; the test fails listing the notes when
/// none does.
pub fn note_of(v: &serde_json::Value, which: impl Fn(&str) -> bool) -> &str {
    let notes = notes_of(v);
    notes
        .iter()
        .copied()
        .find(|n| which(n))
        .unwrap_or_else(|| panic!("no such note among {notes:?}"))
}

/// The permissible pressure of the paper's Figs. 5-7 (and of the headline command), as a flag
/// value: the limit most tests design for.
pub const PAPER_PMAX: &str = "20.63MPa";

/// The guide's envelope run (docs/designing.md) after `optimize --pmax`: 17–57 kg, both
/// directions, soft/stiff oil and low/high friction.
pub const GUIDE_ENVELOPE: [&str; 6] = [
    "--mass",
    "17kg..57kg",
    "--direction",
    "extend,retract",
    "--uncertain",
    "bulk_modulus=±15%,coulomb_friction=±30%",
];

/// An answer's simulations by step (`simulations` of its JSON): search, fragility, frontier,
/// proof, Monte Carlo; and their total, which must be their sum.
pub fn simulations_by_step(v: &serde_json::Value) -> [u64; 5] {
    let sims = &v["simulations"];
    let count = |k: &str| sims[k].as_u64().unwrap();
    let by_step = [
        count("search"),
        count("fragility"),
        count("frontier"),
        count("proof"),
        count("monte_carlo"),
    ];
    assert_eq!(count("total"), by_step.iter().sum::<u64>(), "{sims}");
    by_step
}

/// A small target-range control case (two masses, two free variables, a short search, both
/// directions): `control`'s options after the command's name.
pub const TARGET_RANGE_CASE: [&str; 16] = [
    "--from",
    "100mm",
    "--target",
    "300mm..600mm",
    "--pmax",
    PAPER_PMAX,
    "--mass",
    "17kg..57kg",
    "--mass-points",
    "2",
    "--direction",
    "extend,retract",
    "--free",
    "opening,response_time",
    "--max-evaluations",
    "30",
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

/// The commands whose flags the CLI tests walk (all but `merge` and `params`).
pub const COMMANDS: [&str; 9] = [
    "simulate",
    "sweep",
    "optimize",
    "report",
    "validate",
    "calibrate",
    "fit",
    "predict",
    "plot-sweep",
];

/// Options of `advisor CMD --help`: (flag, value name) for each one that takes a value.
pub fn value_flags(cmd: &str) -> Vec<(String, String)> {
    let o = advisor().args([cmd, "--help"]).output().expect("runs");
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut out = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        let Some(rest) = t.strip_prefix("--").or_else(|| {
            // `-h, --help` style
            t.split_once(", --").map(|(_, r)| r)
        }) else {
            continue;
        };
        let mut words = rest.split_whitespace();
        let (Some(flag), Some(value)) = (words.next(), words.next()) else {
            continue;
        };
        if let Some(v) = value.strip_prefix('<').and_then(|v| v.strip_suffix('>')) {
            out.push((format!("--{flag}"), v.to_string()));
        }
    }
    out
}

/// The input files the CLI walks use, copied into `dir` (never the repository's own: a
/// generated command line may name one as its output): (measured series, sweep CSV, model
/// file, problem file).
pub const FIXTURES: [&str; 4] = [
    "results/fig4.csv",
    "results/figs5-7.csv",
    "results/fig6-fit.json",
    "problems/fig4.toml",
];

/// Copy [`FIXTURES`] into `dir`; their paths there, in that order.
pub fn fixtures(dir: &std::path::Path) -> Vec<String> {
    FIXTURES
        .iter()
        .map(|f| {
            let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(f);
            let dst = dir.join(src.file_name().expect("file name"));
            std::fs::copy(&src, &dst).expect("fixture copied");
            dst.display().to_string()
        })
        .collect()
}

/// Arguments that make `cmd` otherwise valid (required flags, with the fixtures in `dir`:
/// call [`fixtures`] first). Run such commands with `dir` as the working directory, so that
/// default outputs (`report/`) land there too.
pub fn required(cmd: &str, dir: &std::path::Path) -> Vec<String> {
    let at = |f: &str| {
        let name = std::path::Path::new(f).file_name().expect("file name");
        dir.join(name).display().to_string()
    };
    let (measured, sweep, model) = (at(FIXTURES[0]), at(FIXTURES[1]), at(FIXTURES[2]));
    let out = |n: &str| dir.join(n).display().to_string();
    match cmd {
        "optimize" | "report" => vec!["--pmax".into(), PAPER_PMAX.into()],
        "validate" => vec!["--measured".into(), measured],
        "calibrate" => vec![
            "--measured".into(),
            measured,
            "--free".into(),
            "mass".into(),
        ],
        "fit" => vec![
            "--data".into(),
            sweep,
            "--response".into(),
            "peak_pressure_pa".into(),
            "--inputs".into(),
            "mass_kg,steady_speed_m_s".into(),
            "--out".into(),
            out("m.json"),
        ],
        "predict" => vec!["--model".into(), model],
        "plot-sweep" => vec![
            "--data".into(),
            sweep,
            "--x".into(),
            "mass_kg".into(),
            "--y".into(),
            "peak_pressure_pa".into(),
            "--out".into(),
            out("p.svg"),
        ],
        _ => vec![],
    }
}

/// Value names of flags that take a path or free text: a leading hyphen there would more
/// likely be a forgotten value than input (`--trace --plot x.svg`).
pub fn takes_a_path_or_text(value: &str) -> bool {
    value.contains("FILE") || value.contains("DIR") || value.contains(".json") || value == "TITLE"
}

/// The flags of a small 3 × 3 sweep over mass and opening (the paper's masses around 37 kg and
/// openings around 0.32 mm): data for `fit`, `predict` and `plot-sweep` tests.
pub const SMALL_GRID: [&str; 4] = ["--mass", "27,37,47", "--opening", "0.22,0.32,0.42mm"];

/// Run `advisor ARGS`: exit code, stdout, stderr (whatever the outcome).
pub fn run_advisor(args: &[&str]) -> (i32, String, String) {
    let out = advisor().args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run `advisor ARGS --format json`: exit code, stdout as JSON (also of an exit 1), stderr.
pub fn run_advisor_json(args: &[&str]) -> (i32, serde_json::Value, String) {
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let (code, out, err) = run_advisor(&a);
    let v = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out} {err}"));
    (code, v, err)
}
