//! Sharded sweeps through the real binary: `advisor sweep --shard I/N` in 4 shards, merged by
//! `advisor merge`, gives the unsharded sweep's bytes (CSV and JSON lines); a missing shard
//! exits 1 naming it; a part of another sweep exits 2; a doubled part, a damaged part (any
//! edit of its records or headers, a cut, rows in another order), a part of another version or
//! of the layout before checksums, and bad `--shard` values are refused with exit 2. The merge
//! fuzz: random single-byte and single-field edits of valid parts either merge to the unsharded
//! bytes or are refused with exit 2 (300 edits by default, 1000 in the long run).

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
        lines[0].starts_with("#advisor-part v2 kind=sweep id=")
            && lines[0].contains(" shard=1/4 points=9 format=csv version="),
        "{}",
        lines[0]
    );
    assert!(lines[1].starts_with("row,checksum,mass_kg,opening_m,steady_speed_m_s,"));
    // Shard 1 of 4 holds rows 1 and 5 (0-based): 17 kg / 0.32 mm and 37 kg / 0.52 mm, each
    // with its checksum; then the end line.
    assert_eq!(lines.len(), 5);
    let record = |line: &str, g: &str| {
        let (row, rest) = line.split_once(',').unwrap();
        let (sum, data) = rest.split_once(',').unwrap();
        assert_eq!(row, g);
        assert!(
            sum.len() == 16 && sum.bytes().all(|b| b.is_ascii_hexdigit()),
            "{line}"
        );
        // FNV-1a 64 of "row,line\n", by the library's function.
        let expected = advisor::study::shard::fnv1a64(format!("{row},{data}\n").as_bytes());
        assert_eq!(sum, format!("{expected:016x}"));
        data.to_string()
    };
    assert!(
        record(lines[2], "1").starts_with("17,0.00032,"),
        "{}",
        lines[2]
    );
    assert!(
        record(lines[3], "5").starts_with("37,0.00052,"),
        "{}",
        lines[3]
    );
    assert!(
        lines[4].starts_with("#advisor-part-end rows=2 checksum="),
        "{}",
        lines[4]
    );
    let json = String::from_utf8(sweep(
        &["--shard", "3/4", "--format", "json"],
        &dir.path().join("p.jsonl"),
        "1",
    ))
    .unwrap();
    let lines: Vec<&str> = json.lines().collect();
    assert!(lines[0].contains(" shard=3/4 points=9 format=json "));
    assert!(
        lines[3].starts_with("#advisor-part-end rows=2 "),
        "{}",
        lines[3]
    );
    let rows: Vec<serde_json::Value> = lines[1..3]
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(
        (rows[0]["row"].as_u64(), rows[1]["row"].as_u64()),
        (Some(3), Some(7))
    );
    assert!(
        lines[1].starts_with("{\"row\":3,\"checksum\":\"")
            && lines[1][37..].starts_with("\",\"mass_kg\":37.0,"),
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
    // A row doubled inside a part (before its end line, its checksum right).
    parts.pop();
    let text = std::fs::read_to_string(&parts[1]).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let (end, last) = (lines[lines.len() - 1], lines[lines.len() - 2]);
    let doubled = text.replace(end, &format!("{last}\n{end}"));
    std::fs::write(&parts[1], doubled).unwrap();
    merge_fails(
        &parts,
        &[],
        2,
        &["part-1.json (shard 1/4) is damaged at row 5: doubled or out of order (a part holds its rows in ascending order, after row 5)"],
    );
}

#[test]
fn bad_shards_exit_2_naming_the_flag() {
    for (bad, why) in [
        ("4/4", "not below the shard count 4"),
        ("0/0", "at least 1"),
        ("0/100001", "at most 100000"),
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
#[ignore = "long: a sharded Monte Carlo against the unsharded run, ~6 s (cargo test --test all -- --ignored)"]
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
        first.starts_with("#advisor-part v2 kind=samples id=")
            && first.contains(" shard=2/4 points=30 ")
            && first.contains(" seed=1 problem=")
            && first.len() == first.find(" problem=").unwrap() + " problem=".len() + 16,
        "{first}"
    );
    assert_eq!(
        lines.next(),
        Some("row,checksum,exceeds_pmax,peak_pressure_pa,braking_time_s")
    );
    // Samples 2, 6, …, 26: 7 of the 30, and the end line.
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 8);
    assert!(rows[1].starts_with("6,"), "{}", rows[1]);
    assert!(
        rows[7].starts_with("#advisor-part-end rows=7 "),
        "{}",
        rows[7]
    );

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

    // A lost shard is named (exit 1); a sweep's part among them is refused (exit 2); a sample
    // edited is refused (exit 2) naming it.
    merge_fails(&parts[..3], &[], 1, &["shard", "3"]);
    let text = std::fs::read_to_string(&parts[2]).unwrap();
    let edited = dir.path().join("mc-edited.part");
    let sample = text.lines().nth(3).unwrap(); // sample 6
    let flipped = match sample.split(',').nth(2) {
        Some("0") => sample.replacen(",0,", ",1,", 1),
        _ => sample.replacen(",1,", ",0,", 1),
    };
    std::fs::write(&edited, text.replace(sample, &flipped)).unwrap();
    let set = [parts[0].clone(), parts[1].clone(), edited, parts[3].clone()];
    merge_fails(
        &set,
        &[],
        2,
        &["mc-edited.part (shard 2/4) is damaged at row 6"],
    );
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

/// The parts of the grid's sweep in `format` and the unsharded bytes, from the binary.
fn parts_and_whole(dir: &Path, format: &str) -> (Vec<Vec<u8>>, Vec<u8>) {
    let whole = sweep(
        &["--format", format],
        &dir.join(format!("all.{format}")),
        "2",
    );
    let parts = write_parts(dir, format)
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    (parts, whole)
}

/// `advisor merge` of `parts` (written into `dir` as part-I.edited): (exit code, stdout, stderr).
fn merge_bytes(dir: &Path, parts: &[Vec<u8>]) -> (i32, Vec<u8>, String) {
    let paths: Vec<PathBuf> = parts
        .iter()
        .enumerate()
        .map(|(i, bytes)| {
            let path = dir.join(format!("part-{i}.edited"));
            std::fs::write(&path, bytes).unwrap();
            path
        })
        .collect();
    let out = advisor().arg("merge").args(&paths).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.code().unwrap_or(-1), out.stdout, stderr)
}

/// The record lines (not the header lines, not the end line) of a part.
fn records(part: &[u8]) -> Vec<String> {
    let text = String::from_utf8(part.to_vec()).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("row,"))
        .map(str::to_string)
        .collect()
}

#[test]
fn edited_cut_reordered_and_foreign_version_parts_exit_2_naming_the_part_and_row() {
    let dir = tempfile::tempdir().unwrap();
    let (parts, whole) = parts_and_whole(dir.path(), "csv");
    assert_eq!(
        merge_bytes(dir.path(), &parts).1,
        whole,
        "the unedited parts merge"
    );
    // Part 0 holds rows 0, 4, 8: 17 kg / 0.12 mm, 37 kg / 0.32 mm, 57 kg / 0.52 mm.
    let text = String::from_utf8(parts[0].clone()).unwrap();
    let rows = records(&parts[0]);
    let row4 = &rows[1];
    let fields: Vec<&str> = row4.split(',').collect();
    assert_eq!((fields[0], fields[2]), ("4", "37"), "{row4}");
    let with_field = |k: usize, value: &str| {
        let mut f = fields.clone();
        f[k] = value;
        text.replace(row4.as_str(), &f.join(","))
    };
    // Edits of one value, field or character of row 4.
    let edits: Vec<(&str, String)> = vec![
        ("a metric", with_field(6, "44590663.8")),
        ("the input mass_kg", with_field(2, "38")),
        ("NaN", with_field(6, "NaN")),
        ("text", with_field(6, "high")),
        (
            "an extra field",
            text.replace(row4.as_str(), &format!("{row4},x")),
        ),
        (
            "a trailing space",
            text.replace(row4.as_str(), &format!("{row4} ")),
        ),
        ("a CR", text.replace(row4.as_str(), &format!("{row4}\r"))),
        (
            "the warning text",
            text.replacen("below -0.1 MPa", "below -0.2 MPa", 1),
        ),
        (
            "row data swapped between two indices",
            text.replace(row4.as_str(), &rows[2].replacen("8,", "4,", 1)),
        ),
    ];
    for (what, edited) in edits {
        assert_ne!(edited, text, "{what}: no edit");
        let mut set = parts.clone();
        set[0] = edited.into_bytes();
        let (code, out, err) = merge_bytes(dir.path(), &set);
        assert_eq!(code, 2, "{what}: {err}");
        assert!(out.is_empty(), "{what}");
        assert!(
            err.contains("part-0.edited (shard 0/4) is damaged at row 4"),
            "{what}: {err}"
        );
    }
    // Rows of one part in another order (all there): exit 2, not "incomplete".
    let mut set = parts.clone();
    set[0] = text
        .replace(row4.as_str(), "@")
        .replace(rows[2].as_str(), row4)
        .replace('@', &rows[2])
        .into_bytes();
    let (code, _, err) = merge_bytes(dir.path(), &set);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("damaged at row 8: out of order"), "{err}");
    // A part of another version (a header edit alone) and of the layout before checksums.
    let mut set = parts.clone();
    set[0] = text
        .replacen("version=0.1.0", "version=9.9.9", 1)
        .into_bytes();
    let (code, _, err) = merge_bytes(dir.path(), &set);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("part-0.edited was written by advisor 9.9.9; this is advisor 0.1.0"),
        "{err}"
    );
    let v1: String = std::iter::once(text.lines().next().unwrap().replacen(" v2 ", " v1 ", 1))
        .chain(
            text.lines()
                .skip(1)
                .filter(|l| !l.starts_with('#'))
                .map(|l| {
                    // row,checksum,… → row,… as the earlier layout wrote it.
                    let (row, rest) = l.split_once(',').unwrap();
                    let rest = rest.split_once(',').unwrap().1;
                    format!("{row},{rest}")
                }),
        )
        .map(|l| l + "\n")
        .collect();
    let mut set = parts.clone();
    set[0] = v1.into_bytes();
    let (code, _, err) = merge_bytes(dir.path(), &set);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("written by an earlier advisor (part layout v1, without checksums")
            && err.contains("run the shards again"),
        "{err}"
    );
    // A JSON-lines record cut in half in the middle of the file.
    let (parts, _) = parts_and_whole(dir.path(), "json");
    let text = String::from_utf8(parts[0].clone()).unwrap();
    let first = records(&parts[0]).remove(0);
    let mut set = parts.clone();
    set[0] = text.replace(&first, &first[..first.len() / 2]).into_bytes();
    let (code, out, err) = merge_bytes(dir.path(), &set);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty());
    assert!(
        err.contains("part-0.edited (shard 0/4) is damaged at row 0"),
        "{err}"
    );
}

/// SplitMix64: a fixed, seeded stream for the merge fuzz (the same edits in every run).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Bytes an edit puts in: the characters parts are made of, and the ones that break them.
const EDIT_BYTES: &[u8] = b"0123456789abcdef,.-+eE\"\n\r #{}:[]NaIx\\";
/// Values a field edit puts in.
const EDIT_VALUES: [&str; 10] = [
    "NaN", "", "x", "1e308", "-0", "0", "null", "\"\"", "inf", "37",
];

/// One random single-byte or single-field edit of `part`, described.
fn edit(rng: &mut Rng, part: &mut Vec<u8>) -> String {
    let len = part.len();
    let at = rng.below(len);
    let byte = if rng.below(4) == 0 {
        rng.next() as u8
    } else {
        *rng.pick(EDIT_BYTES)
    };
    let mut lines: Vec<Vec<u8>> = part
        .split_inclusive(|&b| b == b'\n')
        .map(<[u8]>::to_vec)
        .collect();
    let n = lines.len();
    let (a, b) = (rng.below(n), rng.below(n));
    let join = |lines: &[Vec<u8>]| lines.concat();
    // The fields of line `a` (split at commas, newline kept on the last).
    let mut fields: Vec<Vec<u8>> = lines[a].split(|&c| c == b',').map(<[u8]>::to_vec).collect();
    let (f, g) = (rng.below(fields.len()), rng.below(fields.len()));
    let kind = rng.below(12);
    let what = match kind {
        0 => {
            part[at] = byte;
            format!("byte {at} := {byte:#04x}")
        }
        1 => {
            part.remove(at);
            format!("byte {at} deleted")
        }
        2 => {
            part.insert(at, byte);
            format!("byte {byte:#04x} inserted at {at}")
        }
        3 => {
            let value = rng.pick(&EDIT_VALUES).as_bytes().to_vec();
            let nl = fields[f].ends_with(b"\n");
            fields[f] = value;
            if nl {
                fields[f].push(b'\n');
            }
            lines[a] = fields.join(&b","[..]);
            *part = join(&lines);
            format!("line {a} field {f} replaced")
        }
        4 if fields.len() > 1 => {
            let nl = fields[f].ends_with(b"\n");
            fields.remove(f);
            if nl {
                if let Some(last) = fields.last_mut() {
                    last.push(b'\n');
                }
            }
            lines[a] = fields.join(&b","[..]);
            *part = join(&lines);
            format!("line {a} field {f} deleted")
        }
        5 => {
            let copy = fields[f].strip_suffix(b"\n").unwrap_or(&fields[f]).to_vec();
            fields.insert(f, copy);
            lines[a] = fields.join(&b","[..]);
            *part = join(&lines);
            format!("line {a} field {f} doubled")
        }
        6 => {
            let strip = |v: &[u8]| v.strip_suffix(b"\n").unwrap_or(v).to_vec();
            let (x, y) = (strip(&fields[f]), strip(&fields[g]));
            let last = fields.len() - 1;
            fields[f] = y;
            fields[g] = x;
            if lines[a].ends_with(b"\n") {
                fields[last].push(b'\n');
            }
            lines[a] = fields.join(&b","[..]);
            *part = join(&lines);
            format!("line {a} fields {f} and {g} swapped")
        }
        7 => {
            lines.swap(a, b);
            *part = join(&lines);
            format!("lines {a} and {b} swapped")
        }
        8 => {
            // The data of two lines swapped behind their first two fields (index, checksum).
            let split = |l: &[u8]| {
                let cut = l
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| c == b',')
                    .nth(1)
                    .map_or(l.len(), |(i, _)| i);
                (l[..cut].to_vec(), l[cut..].to_vec())
            };
            let ((ha, da), (hb, db)) = (split(&lines[a]), split(&lines[b]));
            lines[a] = [ha, db].concat();
            lines[b] = [hb, da].concat();
            *part = join(&lines);
            format!("data of lines {a} and {b} swapped")
        }
        9 => {
            lines.remove(a);
            *part = join(&lines);
            format!("line {a} deleted")
        }
        10 => {
            let copy = lines[a].clone();
            lines.insert(a, copy);
            *part = join(&lines);
            format!("line {a} doubled")
        }
        _ => {
            part.truncate(at);
            format!("cut at byte {at}")
        }
    };
    what
}

/// `edits` random edits of the parts of the grid's sweep (CSV and JSON lines, fixed seed), each
/// changing one part, each merged by the library (every 25th also by the binary, which must
/// agree): the merge must give the unsharded bytes or refuse with exit 2. Returns (merged to
/// the same bytes, refused).
fn merge_fuzz(edits: usize) -> (usize, usize) {
    use advisor::study::merge::{merge, Concat, MemoryPart, PartSource};
    let dir = tempfile::tempdir().unwrap();
    let sets = [
        parts_and_whole(dir.path(), "csv"),
        parts_and_whole(dir.path(), "json"),
    ];
    let mut rng = Rng(0x005e_ed0f_3e26);
    let (mut same, mut refused) = (0, 0);
    for n in 0..edits {
        let (parts, whole) = rng.pick(&sets);
        let i = rng.below(parts.len());
        // Drawn again until it changes the part (a byte replaced by itself, a line swapped
        // with itself would test nothing).
        let mut set = parts.clone();
        let mut what = edit(&mut rng, &mut set[i]);
        while set[i] == parts[i] {
            what = edit(&mut rng, &mut set[i]);
        }
        let memory: Vec<MemoryPart> = set
            .iter()
            .enumerate()
            .map(|(k, bytes)| MemoryPart {
                name: format!("part-{k}"),
                bytes: bytes.clone(),
            })
            .collect();
        let refs: Vec<&dyn PartSource> = memory.iter().map(|p| p as &dyn PartSource).collect();
        let mut out = Concat(Vec::new());
        let code = match merge(&refs, &mut out) {
            Ok(()) => {
                assert!(
                    out.0 == *whole,
                    "edit {n} of part {i} ({what}) merged to other bytes than the unsharded sweep"
                );
                same += 1;
                0
            }
            Err(e) => {
                assert_eq!(e.exit_code(), 2, "edit {n} of part {i} ({what}): {e}");
                assert!(
                    e.to_string().contains("part-"),
                    "edit {n}: the part is named: {e}"
                );
                refused += 1;
                2
            }
        };
        if n % 25 == 0 {
            let (bin, stdout, stderr) = merge_bytes(dir.path(), &set);
            assert_eq!(
                bin, code,
                "edit {n} of part {i} ({what}) through the binary: {stderr}"
            );
            if bin == 0 {
                assert!(stdout == *whole, "edit {n} ({what}) through the binary");
            }
        }
    }
    eprintln!(
        "merge fuzz: {edits} edits that change a part, {same} merged (to the unsharded bytes), \
         {refused} refused with exit 2"
    );
    (same, refused)
}

#[test]
fn fuzz_merge_edits() {
    // Every edit changes a part, and a part that changed does not match its checksums.
    assert_eq!(merge_fuzz(300), (0, 300));
}

#[test]
#[ignore = "long: 1000 random edits of part files (cargo test --test all fuzz_long_merge -- --ignored)"]
fn fuzz_long_merge_edits() {
    // FUZZ_CASES=N runs N edits instead.
    let n = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    assert_eq!(merge_fuzz(n), (0, n));
}
