//! Sharded sweeps through the real binary: `advisor sweep --shard I/N` in 4 shards, merged by
//! `advisor merge`, gives the unsharded sweep's bytes (CSV and JSON lines); a missing shard
//! exits 1 naming it; a part of another sweep exits 2; a doubled part and bad `--shard` values
//! are refused with exit 2.

use crate::common;
use common::*;

use predicates::prelude::*;
use std::path::{Path, PathBuf};

/// 3 × 3 = 9 points (not a multiple of 4, so the shards differ in size) with a failing point
/// (0.52 mm for 0.49 s runs into the stroke end: an `error` cell with a quoted comma) and
/// warnings (quoted cells too).
const GRID: [&str; 6] = [
    "--mass",
    "17,37,57kg",
    "--opening",
    "0.12,0.32,0.52mm",
    "--pulse",
    "10ms,500ms",
];

/// `advisor sweep GRID EXTRA --out OUT`, required to succeed; the file's bytes.
fn sweep(extra: &[&str], out: &Path, threads: &str) -> Vec<u8> {
    succeeds(
        advisor()
            .arg("sweep")
            .args(GRID)
            .args(extra)
            .arg("--out")
            .arg(out)
            .env("RAYON_NUM_THREADS", threads),
    );
    std::fs::read(out).unwrap()
}

/// Run `cmd`, required to succeed (its stderr in the failure message); its output.
fn succeeds(cmd: &mut assert_cmd::Command) -> std::process::Output {
    let run = cmd.output().unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    run
}

/// The 4 parts of the grid's sweep in `format`, written into `dir`.
fn write_parts(dir: &Path, format: &str) -> Vec<PathBuf> {
    (0..4)
        .map(|i| {
            let path = dir.join(format!("part-{i}.{format}"));
            // Shards on different thread counts, as on different nodes.
            let threads = if i % 2 == 0 { "1" } else { "2" };
            let shard = format!("{i}/4");
            sweep(&["--format", format, "--shard", &shard], &path, threads);
            path
        })
        .collect()
}

/// `advisor merge PARTS EXTRA` must fail with `code`, print nothing on stdout and name every
/// one of `needles` on stderr.
fn merge_fails(parts: &[PathBuf], extra: &[&std::ffi::OsStr], code: i32, needles: &[&str]) {
    let out = advisor()
        .arg("merge")
        .args(parts)
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    assert!(out.stdout.is_empty());
    for n in needles {
        assert!(stderr.contains(n), "'{n}' not in: {stderr}");
    }
}

#[test]
fn four_shards_merge_to_the_unsharded_bytes() {
    for format in ["csv", "json"] {
        let dir = tempfile::tempdir().unwrap();
        let whole = sweep(&["--format", format], &dir.path().join("all"), "2");
        let mut parts = write_parts(dir.path(), format);
        // Parts in any order (a shell glob sorts part-10 before part-2).
        parts.reverse();
        let merged = dir.path().join("merged");
        advisor()
            .arg("merge")
            .args(&parts)
            .arg("--out")
            .arg(&merged)
            .assert()
            .success()
            .stdout("");
        assert_eq!(std::fs::read(&merged).unwrap(), whole, "{format}");
        // To stdout without --out.
        let out = advisor().arg("merge").args(&parts).output().unwrap();
        assert!(out.status.success());
        assert_eq!(out.stdout, whole, "{format} on stdout");
        // The unsharded output has the failing point and quoted cells that the merge carried.
        let text = String::from_utf8(whole).unwrap();
        assert!(text.contains("end of the stroke"), "{text}");
    }
}

#[test]
fn a_part_starts_with_its_sweeps_id_and_carries_global_row_indices() {
    let dir = tempfile::tempdir().unwrap();
    let csv =
        String::from_utf8(sweep(&["--shard", "1/4"], &dir.path().join("p.csv"), "2")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(
        lines[0].starts_with("#advisor-part v1 kind=sweep id=")
            && lines[0].contains(" shard=1/4 points=9 format=csv version="),
        "{}",
        lines[0]
    );
    assert!(lines[1].starts_with("row,mass_kg,opening_m,steady_speed_m_s,"));
    // Shard 1 of 4 holds rows 1 and 5 (0-based): 17 kg / 0.32 mm and 37 kg / 0.52 mm.
    assert_eq!(lines.len(), 4);
    assert!(lines[2].starts_with("1,17,0.00032,"), "{}", lines[2]);
    assert!(lines[3].starts_with("5,37,0.00052,"), "{}", lines[3]);
    let json = String::from_utf8(sweep(
        &["--shard", "3/4", "--format", "json"],
        &dir.path().join("p.jsonl"),
        "1",
    ))
    .unwrap();
    let lines: Vec<&str> = json.lines().collect();
    assert!(lines[0].contains(" shard=3/4 points=9 format=json "));
    let rows: Vec<serde_json::Value> = lines[1..]
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[0]["row"].as_u64(), rows[1]["row"].as_u64()),
        (Some(3), Some(7))
    );
    assert!(
        lines[1].starts_with("{\"row\":3,\"mass_kg\":37.0,"),
        "{}",
        lines[1]
    );
    // Same sweep in another format: another id.
    let id = |text: &str| text.split_whitespace().nth(3).unwrap().to_string();
    assert_ne!(id(&csv), id(&json));
}

#[test]
fn a_missing_shard_exits_1_and_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut parts = write_parts(dir.path(), "csv");
    parts.remove(2);
    let merged = dir.path().join("merged.csv");
    let out = [std::ffi::OsStr::new("--out"), merged.as_os_str()];
    merge_fails(&parts, &out, 1, &["1 of 4 shards missing", "shard 2 "]);
    assert!(!merged.exists(), "no merged file from an incomplete set");
    // A part cut short (the task killed while writing) names its shard and first missing row.
    let parts = write_parts(dir.path(), "csv");
    let text = std::fs::read(&parts[0]).unwrap();
    std::fs::write(&parts[0], &text[..text.len() - 10]).unwrap(); // into row 8, its 3rd
    merge_fails(
        &parts,
        &[],
        1,
        &[
            "shard 0/4) has 2 of its 3 rows, missing from row 8",
            "cut off",
        ],
    );
}

#[test]
fn a_foreign_part_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let mut parts = write_parts(dir.path(), "csv");
    // The same grid with one parameter changed by --set: another sweep.
    let foreign = dir.path().join("foreign.csv");
    sweep(
        &["--shard", "3/4", "--set", "bulk_modulus=1500MPa"],
        &foreign,
        "2",
    );
    parts[3] = foreign;
    merge_fails(&parts, &[], 2, &["2 different studies", "foreign.csv"]);
    // The unsharded sweep is not a part.
    let all = dir.path().join("all.csv");
    sweep(&[], &all, "2");
    merge_fails(&[all], &[], 2, &["all.csv is not a part file"]);
}

#[test]
fn a_doubled_part_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut parts = write_parts(dir.path(), "json");
    let copy = dir.path().join("copy-of-1.json");
    std::fs::copy(&parts[1], &copy).unwrap();
    parts.push(copy);
    merge_fails(
        &parts,
        &[],
        2,
        &["shard 1/4 is given twice", "copy-of-1.json"],
    );
    // A row doubled inside a part.
    parts.pop();
    let mut text = std::fs::read_to_string(&parts[1]).unwrap();
    let last = text.lines().last().unwrap().to_string();
    text += &format!("{last}\n");
    std::fs::write(&parts[1], text).unwrap();
    merge_fails(&parts, &[], 2, &["row 5 is doubled"]);
}

#[test]
fn bad_shards_exit_2_naming_the_flag() {
    for (bad, why) in [
        ("4/4", "not below the shard count 4"),
        ("0/0", "at least 1"),
        ("1", "is not I/N"),
        ("-1/4", "is not I/N"),
        ("a/4", "is not I/N"),
        ("1/4x", "is not I/N"),
    ] {
        advisor()
            .args(["sweep", "--mass", "17,27kg", "--shard", bad])
            .assert()
            .code(2)
            .stdout("")
            .stderr(predicate::str::contains("--shard").and(predicate::str::contains(why)));
    }
    merge_fails(&[], &[], 2, &["PARTS"]);
}

/// The Monte Carlo check sharded: a small robust problem, 30 samples.
const MONTE_CARLO: [&str; 8] = [
    "optimize",
    "--pmax",
    "20.63MPa",
    "--mass",
    "47kg",
    "--uncertain",
    "bulk_modulus=±10%",
    "--samples",
];
const SAMPLES: &str = "30";

/// `advisor optimize MONTE_CARLO --shard I/4 --part DIR/mc-I.part` for every shard.
fn monte_carlo_parts(dir: &Path) -> Vec<PathBuf> {
    (0..4)
        .map(|i| {
            let path = dir.join(format!("mc-{i}.part"));
            let threads = if i % 2 == 0 { "1" } else { "2" };
            let run = succeeds(
                advisor()
                    .args(MONTE_CARLO)
                    .arg(SAMPLES)
                    .args(["--shard", &format!("{i}/4"), "--part"])
                    .arg(&path)
                    .env("RAYON_NUM_THREADS", threads),
            );
            assert!(run.stdout.is_empty(), "the part goes to --part only");
            path
        })
        .collect()
}

#[test]
fn monte_carlo_shards_merge_to_the_unsharded_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let whole = succeeds(
        advisor()
            .args(MONTE_CARLO)
            .args([SAMPLES, "--format", "json"]),
    );
    let whole: serde_json::Value = serde_json::from_slice(&whole.stdout).unwrap();
    let expected = &whole["reliability"];
    assert_eq!(expected["samples"], 30, "{whole:#}");

    let parts = monte_carlo_parts(dir.path());
    let head = std::fs::read_to_string(&parts[2]).unwrap();
    let mut lines = head.lines();
    let first = lines.next().unwrap();
    assert!(
        first.starts_with("#advisor-part v1 kind=samples id=")
            && first.contains(" shard=2/4 points=30 ")
            && first.ends_with(" seed=1"),
        "{first}"
    );
    assert_eq!(
        lines.next(),
        Some("row,exceeds_pmax,peak_pressure_pa,braking_time_s")
    );
    // Samples 2, 6, …, 26: 7 of the 30.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 7);
    assert!(rows[1].starts_with("6,"), "{}", rows[1]);

    let out = dir.path().join("reliability.json");
    advisor()
        .arg("merge")
        .args(&parts)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let merged: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    // The same numbers, bit for bit (serde_json's float_roundtrip).
    assert_eq!(&merged["reliability"], expected, "{merged:#} vs {whole:#}");

    // A lost shard is named (exit 1); a sweep's part among them is refused (exit 2).
    merge_fails(&parts[..3], &[], 1, &["shard", "3"]);
    let sweep_parts = write_parts(dir.path(), "csv");
    let mixed = [
        parts[0].clone(),
        parts[1].clone(),
        parts[2].clone(),
        sweep_parts[3].clone(),
    ];
    merge_fails(&mixed, &[], 2, &["different studies"]);
}

#[test]
fn shard_of_optimize_needs_samples_and_bounds_its_count() {
    advisor()
        .args(["optimize", "--pmax", "20.63MPa", "--shard", "0/4"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--shard needs --samples"));
    advisor()
        .args(["optimize", "--pmax", "20.63MPa", "--samples", "200000"])
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("--samples: 200000").and(predicate::str::contains("shard")),
        );
    advisor()
        .args([
            "report",
            "--pmax",
            "20.63MPa",
            "--samples",
            "8",
            "--shard",
            "0/2",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--shard"));
    advisor()
        .args(["optimize", "--pmax", "20.63MPa", "--part", "x.part"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--part"));
}
