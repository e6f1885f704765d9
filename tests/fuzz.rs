//! The fuzz suite: property tests over every reader of user input.
//!
//! | target | through | property |
//! |---|---|---|
//! | unit parser | `units::parse_quantity`, `parse_list` | no panic; values finite; an error quotes the text (cut) and names the dimension |
//! | unit hints | `Problem::set_text`, `Problem::parse_values` | a hint, typed back, is accepted and earns no note; an error names the parameter |
//! | TOML loader | `Problem::from_toml` | no panic; an error names the file and the line, and a key of the file unless the line has none |
//! | measured CSV | `validate::measured::parse_measured` (+ `validate` on short files) | no panic; an error names a row, a column or what the file lacks |
//! | sweep CSV | `numerics::table::Table::from_csv`, `surrogate::Dataset::from_table`, `fit`, `lines_svg`, `heatmap` | no panic; a data error names the column or the row |
//! | model file | `surrogate::ModelFile::from_json` on mutated real model files, then `point`/`predict` | no panic |
//! | command line | the real binary, arguments drawn from each command's `--help` flags | exit 0, 1 or 2 only (3 for a solver failure that says so), no panic, no hang; exit 2 names a flag, key, column or file |
//!
//! `cargo test --test all fuzz::` runs a few hundred cases per target (deterministic seed, a few
//! seconds); `cargo test --test all fuzz_long -- --ignored` runs 10 000 per target (random seed, printed;
//! `FUZZ_SEED=N` repeats a run, `FUZZ_CASES=N` changes the count). A failure prints the
//! smallest failing input proptest found.

use crate::common;
use common::*;

use advisor::params::PARAMS;
use advisor::problem::{Field, Location, Problem, CHOICE_KEYS, TABLE_KEYS};
use advisor::units::{parse_list, parse_quantity, Dim};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// Runner

/// Cases of the default run and of the long (`--ignored`) run, per target.
const QUICK: u32 = 300;
const LONG: u32 = 10_000;

fn runner(cases: u32, long: bool) -> TestRunner {
    let cases = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(cases);
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 2000,
        ..Config::default()
    };
    let rng = if long {
        let seed: u64 = std::env::var("FUZZ_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map_or(1, |d| d.as_nanos() as u64)
            });
        eprintln!("fuzz: {cases} cases, FUZZ_SEED={seed}");
        let mut bytes = [0u8; 32];
        bytes[..8].copy_from_slice(&seed.to_le_bytes());
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes)
    } else {
        TestRng::deterministic_rng(RngAlgorithm::ChaCha)
    };
    TestRunner::new_with_rng(config, rng)
}

/// Run `prop` on `strategy` and report how long it took.
fn check<S: Strategy>(
    name: &str,
    cases: u32,
    long: bool,
    strategy: S,
    prop: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let t = Instant::now();
    let mut r = runner(cases, long);
    ACCEPTED.store(0, Ordering::Relaxed);
    RUN.store(0, Ordering::Relaxed);
    let counted = |v: S::Value| {
        RUN.fetch_add(1, Ordering::Relaxed);
        prop(v)
    };
    if let Err(e) = r.run(&strategy, counted) {
        panic!("{name}: {e}");
    }
    eprintln!(
        "fuzz {name}: {} cases, {} accepted as valid, {:.2} s",
        RUN.load(Ordering::Relaxed),
        ACCEPTED.load(Ordering::Relaxed),
        t.elapsed().as_secs_f64()
    );
}

/// Cases run and inputs the reader accepted, of the current target (the share of valid input
/// shows how deep the fuzzer gets past the first check).
static RUN: AtomicUsize = AtomicUsize::new(0);
static ACCEPTED: AtomicUsize = AtomicUsize::new(0);

fn accepted() {
    ACCEPTED.fetch_add(1, Ordering::Relaxed);
}

fn ensure(ok: bool, what: impl FnOnce() -> String) -> Result<(), TestCaseError> {
    if ok {
        Ok(())
    } else {
        Err(TestCaseError::fail(what()))
    }
}

// ---------------------------------------------------------------------------------------------
// Generators

const UNIT_SYMBOLS: &[&str] = &[
    "%",
    "kg",
    "g",
    "t",
    "m",
    "mm",
    "cm",
    "um",
    "µm",
    "m2",
    "mm2",
    "cm^2",
    "mm²",
    "m3",
    "l",
    "L",
    "ml",
    "cc",
    "mm3",
    "s",
    "ms",
    "us",
    "µs",
    "min",
    "Pa",
    "kPa",
    "MPa",
    "GPa",
    "bar",
    "mbar",
    "psi",
    "atm",
    "N",
    "kN",
    "m/s",
    "mm/s",
    "kg/m3",
    "g/cm3",
    "N/m",
    "N/mm",
    "MN/m",
    "N*s/m",
    "N·s/m",
    "m3/(s*Pa)",
    "l/min/bar",
    "mpa",
    "furlong",
    "",
    "",
    "",
];

/// Numbers as people (and fuzzers) type them.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e3f64..1e3).prop_map(|x| format!("{x}")),
        2 => (-300i32..300, 1u32..99).prop_map(|(e, m)| format!("{}.{}e{e}", m / 10, m % 10)),
        2 => any::<i64>().prop_map(|i| i.to_string()),
        1 => any::<f64>().prop_map(|x| format!("{x:e}")),
        1 => prop::sample::select(vec![
            "0", "-0", ".5", "5.", "+3", "1e999", "-1e999", "nan", "NaN", "inf", "-inf",
            "1e-320", "99999999999999999999999", "0x10", "1_000", "", "-", "e5", "1e", "١٢",
        ])
        .prop_map(str::to_string),
    ]
}

/// One quantity: number, optional blank, optional unit.
fn quantity() -> impl Strategy<Value = String> {
    (
        number(),
        prop::bool::ANY,
        prop::sample::select(UNIT_SYMBOLS),
    )
        .prop_map(|(n, sp, u)| format!("{n}{}{u}", if sp { " " } else { "" }))
}

/// Text for a quantity or a list: well formed most of the time, junk otherwise.
fn quantity_text() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => quantity(),
        3 => prop::collection::vec(quantity(), 1..5).prop_map(|v| v.join(",")),
        2 => (quantity(), quantity(), 0u32..30, prop::sample::select(UNIT_SYMBOLS))
            .prop_map(|(a, b, n, u)| format!("{a}..{b}:{n}{u}")),
        1 => "none|NONE|none,1,2mm2|1,none",
        2 => "\\PC{0,24}",
        1 => "[0-9.,:eE+\\- a-zA-Zµ%/*^²]{0,30}",
        1 => (1usize..3000).prop_map(|n| "7".repeat(n)),
    ]
}

fn param_name() -> impl Strategy<Value = String> {
    let mut names: Vec<&'static str> = PARAMS.iter().map(|s| s.name).collect();
    names.extend(CHOICE_KEYS);
    prop::sample::select(names).prop_map(str::to_string)
}

fn key() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => param_name(),
        1 => prop::sample::select(TABLE_KEYS.to_vec()).prop_map(str::to_string),
        2 => "[a-z_]{1,14}",
        1 => "[a-z]{1,5}(\\.[a-z]{1,5}){1,3}",
        1 => "\"[ -~]{0,12}\"",
        1 => (param_name(), "[a-z]{1,4}").prop_map(|(p, s)| format!("{p}.{s}")),
    ]
}

/// A TOML value, well formed or not.
fn toml_value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        3 => number(),
        4 => quantity_text().prop_map(|s| toml::Value::String(s).to_string()),
        1 => prop::sample::select(vec!["true", "false", "1979-05-27", "07:32:00", "1979-05-27T07:32:00Z", "nan", "+inf", "1e400", "0x1F", "0o17", "1_000", "''", "\"\"\"a\nb\"\"\""]).prop_map(str::to_string),
        1 => prop::sample::select(vec!["ramp", "first-order", "vapour", "realistic", "retract", "bang"]).prop_map(|s| format!("\"{s}\"")),
    ];
    scalar.prop_recursive(2, 12, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec(("[a-z]{1,6}", inner), 0..3).prop_map(|v| {
                let parts: Vec<String> = v.into_iter().map(|(k, x)| format!("{k} = {x}")).collect();
                format!("{{{}}}", parts.join(", "))
            }),
        ]
    })
}

/// `name = "v unit"` with `v` inside the parameter's allowed range (log-uniform between its
/// ends, or near its reference): a line the loader should accept on its own.
/// A parameter and an SI value inside its allowed range (near its reference), with its
/// unit: an assignment the readers should accept on its own.
fn good_value() -> impl Strategy<Value = (&'static str, f64, &'static str)> {
    (prop::sample::select(PARAMS.to_vec()), 0.0f64..1.0).prop_map(|(s, u)| {
        let b = s.bounds;
        let r = s.reference().unwrap_or(1.0);
        let (lo, hi) = (b.min.max(r / 3.0), b.max.min(r * 3.0));
        (s.name, lo + (hi - lo) * u, s.dim.si_unit())
    })
}

fn good_line() -> impl Strategy<Value = String> {
    (good_value(), prop::bool::ANY).prop_map(|((name, v, unit), quoted)| {
        if quoted || unit.is_empty() {
            format!("{name} = \"{v:e} {unit}\"")
        } else {
            format!("{name} = {v:e}")
        }
    })
}

fn toml_line() -> impl Strategy<Value = String> {
    prop_oneof![
        20 => good_line(),
        10 => (key(), toml_value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => prop::sample::select(vec!["[sweep]", "[optimize]", "[foo]", "[[sweep]]", "[mass]", "[a.b]", "", "# comment", "[sweep", "= 3", "mass = = 3", "mass"]).prop_map(str::to_string),
        1 => "\\PC{0,30}",
    ]
}

fn toml_doc() -> impl Strategy<Value = String> {
    prop::collection::vec(toml_line(), 0..12).prop_map(|l| l.join("\n"))
}

// ---------------------------------------------------------------------------------------------
// Properties: the library readers

fn unit_parser(long: bool, cases: u32) {
    check("unit parser", cases, long, quantity_text(), |text| {
        for dim in Dim::ALL {
            for (what, r) in [
                ("quantity", parse_quantity(&text, dim).map(|v| vec![v])),
                ("list", parse_list(&text, dim)),
            ] {
                match r {
                    Ok(v) => ensure(
                        v.iter().all(|x| x.is_finite()) && {
                            accepted();
                            true
                        },
                        || format!("{what} {text:?} as {dim}: non-finite {v:?}"),
                    )?,
                    Err(e) => {
                        let msg = e.to_string();
                        ensure(msg.starts_with('"'), || {
                            format!("{text:?}: unquoted: {msg}")
                        })?;
                        ensure(msg.contains(dim.name()), || {
                            format!("{text:?} as {dim}: dimension not named: {msg}")
                        })?;
                        ensure(msg.chars().count() < 400, || {
                            format!("{text:?}: message not cut ({} chars)", msg.len())
                        })?;
                    }
                }
            }
        }
        Ok(())
    });
}

/// A value hint (`did you mean 0.32mm?`) of a message; not a unit's spelling
/// (`did you mean "MPa"?`) nor a name (`did you mean 'mass'?`).
fn hint_of(msg: &str) -> Option<String> {
    let rest = msg.split("did you mean ").nth(1)?;
    rest.split('?')
        .next()
        .filter(|h| !h.starts_with(['"', '\'']) && !h.contains(" or "))
        .map(str::to_string)
}

fn unit_hints(long: bool, cases: u32) {
    let bare = (-30.0f64..30.0, prop::bool::ANY, 1u32..4).prop_map(|(e, neg, digits)| {
        let x = 10f64.powf(e) * if neg { -1.0 } else { 1.0 };
        format!("{:.*e}", digits as usize, x)
    });
    let text = prop_oneof![3 => bare, 1 => quantity_text()];
    check(
        "unit hints",
        cases,
        long,
        (param_name(), text),
        |(name, text)| {
            let mut p = Problem::default();
            match p.set_text(&name, &text) {
                Ok(()) => {
                    accepted();
                    if let Some(h) = p.notes().iter().find_map(|n| hint_of(&n.to_string())) {
                        let mut q = Problem::default();
                        ensure(q.set_text(&name, &h).is_ok(), || {
                            format!("{name}={text}: the note's hint {h} is refused")
                        })?;
                        ensure(q.notes().is_empty(), || {
                            format!("{name}={text}: the note's hint {h} earns a note again")
                        })?;
                    }
                }
                Err(e) => {
                    let msg = e.to_string();
                    ensure(msg.contains(&name), || format!("{name}={text}: {msg}"))?;
                    if let Some(h) = hint_of(&msg) {
                        let mut q = Problem::default();
                        let again = q.set_text(&name, &h);
                        ensure(again.is_ok(), || {
                            format!("{name}={text}: hint {h} is refused: {:?}", again.err())
                        })?;
                    }
                }
            }
            // The same text as a sweep list.
            match Problem::parse_values(&name, &text, &Field::param("x"), &Location::Given) {
                Ok(_) => {}
                Err(e) => {
                    let msg = e.to_string();
                    ensure(msg.starts_with("x: ") || msg.contains(&name), || {
                        format!("list {name}={text}: field not named: {msg}")
                    })?;
                    if let Some(h) = hint_of(&msg) {
                        ensure(
                            Problem::parse_values(&name, &h, &Field::param("x"), &Location::Given)
                                .is_ok(),
                            || format!("list {name}={text}: hint {h} is refused"),
                        )?;
                    }
                }
            }
            Ok(())
        },
    );
}

/// Every key of a document that parses (raw, and quoted as TOML writes it), for "names the
/// key"; the parser is only the oracle of what the keys are.
fn keys_of(doc: &str) -> Vec<String> {
    fn walk(t: &dyn toml_edit::TableLike, out: &mut Vec<String>) {
        for (k, item) in t.iter() {
            if !k.is_empty() {
                out.push(k.to_string());
            }
            out.push(toml::Value::String(k.to_string()).to_string());
            if let Some(inner) = item.as_table_like() {
                walk(inner, out);
            }
        }
    }
    let mut keys = Vec::new();
    if let Ok(d) = toml_edit::ImDocument::parse(doc) {
        walk(d.as_table(), &mut keys);
    }
    keys
}

fn toml_loader(long: bool, cases: u32) {
    check(
        "TOML loader",
        cases,
        long,
        toml_doc(),
        |doc| match Problem::from_toml(&doc, "fuzz.toml") {
            Ok(p) => {
                accepted();
                ensure(p.validate().is_ok(), || {
                    format!("{doc:?}: loaded but invalid")
                })?;
                for n in p.notes() {
                    let _ = n.to_string();
                }
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                ensure(msg.starts_with("fuzz.toml"), || {
                    format!("{doc:?}: file not named: {msg}")
                })?;
                let syntax = matches!(e, advisor::problem::InputError::Toml { .. });
                ensure(msg.contains(" line "), || {
                    format!("{doc:?}: no line: {msg}")
                })?;
                let keys = keys_of(&doc);
                let named = keys.iter().any(|k| msg.contains(k.as_str()));
                ensure(named || syntax, || format!("{doc:?}: no key named: {msg}"))?;
                ensure(msg.chars().count() < 600, || {
                    format!("{doc:?}: long message: {msg}")
                })
            }
        },
    );
}

use advisor::simulate::TRACE_COLUMNS;

fn junk_cell() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => number(),
        1 => Just(String::new()),
        1 => "\\PC{0,8}",
        1 => Just("\"1,5\"".to_string()),
        1 => Just("27kg".to_string()),
    ]
}

/// A CSV that is valid most of the time, then corrupted in 0–3 places: `columns[0]` (when
/// `first` holds) leads with increasing values, the other columns are a random subset with
/// finite numbers; corruptions replace a cell, drop or add a field, repeat or rename a column,
/// swap two rows.
fn csv_text(columns: Vec<&'static str>, first: bool) -> impl Strategy<Value = String> {
    let n = columns.len();
    (
        prop::collection::vec(prop::bool::weighted(0.6), n),
        1usize..30,
        prop::collection::vec(-1e3f64..1e7, 30 * n),
        prop::collection::vec((0u8..7, any::<usize>(), any::<usize>(), junk_cell()), 0..3),
    )
        .prop_map(move |(keep, rows, values, corruptions)| {
            let mut header: Vec<String> = columns
                .iter()
                .zip(&keep)
                .enumerate()
                .filter(|(i, (_, k))| **k || (first && *i == 0))
                .map(|(_, (c, _))| c.to_string())
                .collect();
            let mut table: Vec<Vec<String>> = (0..rows)
                .map(|r| {
                    (0..header.len())
                        .map(|c| {
                            if first && c == 0 {
                                format!("{}", r as f64 * 0.01)
                            } else {
                                format!("{}", values[(r * n + c) % values.len()])
                            }
                        })
                        .collect()
                })
                .collect();
            for (op, r, c, cell) in corruptions {
                let r = r % table.len().max(1);
                let c = c % header.len().max(1);
                match op {
                    0 | 1 => {
                        if let Some(x) = table.get_mut(r).and_then(|row| row.get_mut(c)) {
                            *x = cell;
                        }
                    }
                    2 => {
                        if let Some(row) = table.get_mut(r) {
                            row.pop();
                        }
                    }
                    3 => {
                        if let Some(row) = table.get_mut(r) {
                            row.push(cell);
                        }
                    }
                    4 => {
                        if let Some(h) = header.get(c).cloned() {
                            header.push(h);
                            for row in &mut table {
                                row.push(cell.clone());
                            }
                        }
                    }
                    5 => {
                        if let Some(h) = header.get_mut(c) {
                            *h = cell;
                        }
                    }
                    _ => {
                        let k = (r + 1) % table.len().max(1);
                        table.swap(r, k);
                    }
                }
            }
            let mut out = header.join(",");
            for row in table {
                out.push('\n');
                out.push_str(&row.join(","));
            }
            out
        })
}

fn measured_csv(long: bool, cases: u32) {
    check(
        "measured CSV",
        cases,
        long,
        csv_text(TRACE_COLUMNS.to_vec(), true),
        |text| {
            match advisor::validate::measured::parse_measured(&text) {
                Ok(m) => {
                    accepted();
                    ensure(m.last_time().is_finite(), || format!("{text:?}: last time"))?;
                    if m.last_time() <= 0.3 {
                        // The comparison itself on what was read: no panic.
                        let _ = advisor::validate::validate(&Problem::default(), &m);
                    }
                    Ok(())
                }
                Err(e) => {
                    let msg = e.to_string();
                    let names = [
                        "row", "column", "time_s", "header", "empty", "CSV", "samples",
                    ]
                    .iter()
                    .any(|w| msg.contains(w));
                    ensure(names, || format!("{text:?}: field not named: {msg}"))
                }
            }
        },
    );
}

const SWEEP_COLUMNS: [&str; 9] = [
    "mass_kg",
    "opening_m",
    "response_time_s",
    "steady_speed_m_s",
    "braking_time_s",
    "peak_pressure_pa",
    "speed_fluctuations",
    "warnings",
    "error",
];

fn sweep_csv(long: bool, cases: u32) {
    let pick = prop::sample::select(SWEEP_COLUMNS.to_vec());
    let strategy = (
        csv_text(SWEEP_COLUMNS.to_vec(), false),
        prop::collection::vec(pick.clone(), 1..3),
        pick.clone(),
        pick,
        prop::option::of(-1e7f64..1e8),
    );
    check(
        "sweep CSV",
        cases,
        long,
        strategy,
        |(text, inputs, response, z, contour)| {
            use advisor::numerics::table::Table;
            use advisor::report::sweep::{heatmap, lines_svg};
            use advisor::surrogate::{fit, Dataset, FitOptions};
            let Ok(table) = Table::from_csv(&text) else {
                return Ok(());
            };
            let inputs: Vec<String> = inputs.iter().map(|s| s.to_string()).collect();
            match Dataset::from_table(&table, &inputs, response, &[]) {
                Ok(data) => {
                    accepted();
                    let _ = fit(&data, &FitOptions::default());
                }
                Err(e) => {
                    let msg = e.to_string();
                    let names =
                        msg.contains("column") || msg.contains("row") || msg.contains("input");
                    ensure(names, || format!("{text:?}: field not named: {msg}"))?;
                }
            }
            let _ = lines_svg(
                &table,
                "t",
                &inputs[0],
                &[response.to_string()],
                inputs.get(1).map(String::as_str),
            );
            let _ = heatmap(&table, "t", &inputs[0], response, z, contour);
            Ok(())
        },
    );
}

/// Real model files, mutated: a leaf replaced, a key dropped, the text cut.
fn model_file(long: bool, cases: u32) {
    let root = env!("CARGO_MANIFEST_DIR");
    let bases: Vec<serde_json::Value> = ["fig6-fit.json", "fig8-fit.json", "fig8-fit-2d.json"]
        .iter()
        .map(|f| {
            let text = std::fs::read_to_string(format!("{root}/results/{f}")).expect("fixture");
            serde_json::from_str(&text).expect("fixture is JSON")
        })
        .collect();
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::from),
        prop::sample::select(vec![0.0, -1.0, 1e308, -1e308, 5e-324, 1e15, 0.5])
            .prop_map(serde_json::Value::from),
        any::<i64>().prop_map(serde_json::Value::from),
        "\\PC{0,10}".prop_map(serde_json::Value::from),
        Just(serde_json::json!([])),
        Just(serde_json::json!({})),
        Just(serde_json::json!([1.0, 2.0, 3.0])),
    ];
    let strategy = (
        0..bases.len(),
        prop::collection::vec((any::<u64>(), leaf, 0u8..4), 0..3),
        prop::option::weighted(0.1, any::<u16>()),
        prop::collection::vec(-1e6f64..1e6, 4),
    );
    check(
        "model file",
        cases,
        long,
        strategy,
        |(which, edits, cut, point)| {
            let mut v = bases[which].clone();
            for (path, leaf, op) in edits {
                mutate(&mut v, path, leaf, op);
            }
            let mut text = v.to_string();
            if let Some(c) = cut {
                let at = c as usize % (text.len() + 1);
                text = text.chars().take(at).collect();
            }
            if let Ok(f) = advisor::surrogate::ModelFile::from_json(&text) {
                accepted();
                for m in &f.models {
                    let at: std::collections::BTreeMap<String, f64> = m
                        .input_names()
                        .into_iter()
                        .zip(point.iter().copied())
                        .collect();
                    if let Ok((x, _)) = m.point(&at) {
                        let _ = m.predict(&x);
                    }
                }
            }
            Ok(())
        },
    );
}

/// Walk `v` by the digits of `path` and replace (op 0, 1), delete (2) or duplicate (3) there.
fn mutate(v: &mut serde_json::Value, path: u64, leaf: serde_json::Value, op: u8) {
    let stop = path.is_multiple_of(4);
    let path = path / 4;
    match v {
        serde_json::Value::Object(map) if !map.is_empty() && !stop => {
            let keys: Vec<String> = map.keys().cloned().collect();
            let k = keys[(path % keys.len() as u64) as usize].clone();
            let path = path / keys.len() as u64;
            if op == 2 && path.is_multiple_of(3) {
                map.remove(&k);
            } else if let Some(next) = map.get_mut(&k) {
                mutate(next, path, leaf, op);
            }
        }
        serde_json::Value::Array(items) if !items.is_empty() && !stop => {
            let i = (path % items.len() as u64) as usize;
            let path = path / items.len() as u64;
            if op == 3 && path.is_multiple_of(3) {
                let dup = items[i].clone();
                items.push(dup);
            } else {
                mutate(&mut items[i], path, leaf, op);
            }
        }
        other => *other = leaf,
    }
}

// ---------------------------------------------------------------------------------------------
// Property: the command line

/// A run that exceeds this is a hang (the generated scenarios simulate at most a few seconds
/// of a small problem; optimize and calibrate runs take well under this).
const HANG: Duration = Duration::from_secs(120);

/// A value for a flag, by its value name; paths are in `dir` (the fixtures' copies, new
/// files, or none), never in the repository.
fn flag_value(value: String, dir: String) -> BoxedStrategy<String> {
    match value.as_str() {
        v if v.contains("FILE") || v.contains("DIR") || v.ends_with(".json") || v == "PARTS" => {
            let mut paths: Vec<String> = FIXTURES
                .iter()
                .map(|f| format!("{dir}/{}", f.rsplit('/').next().unwrap_or(f)))
                .collect();
            paths.extend([
                format!("{dir}/out.csv"),
                format!("{dir}/out.svg"),
                format!("{dir}/out.json"),
                format!("{dir}/sub"),
                format!("{dir}/none/x.csv"),
                String::new(),
            ]);
            prop::sample::select(paths).boxed()
        }
        "NAME=VALUE" | "NAME=LIST" => prop_oneof![
            (param_name(), quantity_text()).prop_map(|(k, v)| format!("{k}={v}")),
            good_value().prop_map(|(k, v, u)| format!("{k}={v:e}{u}")),
        ]
        .boxed(),
        "NAME=LO..HI" => (param_name(), quantity(), quantity())
            .prop_map(|(k, a, b)| format!("{k}={a}..{b}"))
            .boxed(),
        v if v.starts_with("NAME") => prop::collection::vec(param_name(), 1..3)
            .prop_map(|v| v.join(","))
            .boxed(),
        v if v.starts_with("COL") || v.starts_with("RESP") => {
            let col = prop::sample::select(SWEEP_COLUMNS.to_vec()).prop_map(str::to_string);
            prop_oneof![
                2 => col.clone(),
                2 => (col.clone(), quantity()).prop_map(|(c, q)| format!("{c}={q}")),
                1 => (col, quantity()).prop_map(|(c, q)| format!("{c}<={q}")),
                1 => "\\PC{0,12}",
            ]
            .boxed()
        }
        "T_ON,T_OFF" => prop_oneof![
            3 => (0u32..100, 100u32..1500).prop_map(|(a, b)| format!("{a}ms,{b}ms")),
            1 => quantity_text(),
        ]
        .boxed(),
        _ => prop_oneof![4 => quantity_text(), 1 => "[a-z\\-]{1,12}"].boxed(),
    }
}

/// A command with its value flags (flag, value name) and its required arguments.
type Command = (String, Vec<(String, String)>, Vec<String>);

/// An argument list for a command: some of its value flags, its required flags most of the
/// time, and now and then a stray token.
fn command_line(dir: String) -> BoxedStrategy<Vec<String>> {
    let commands: Vec<Command> = COMMANDS
        .iter()
        .map(|c| {
            (
                c.to_string(),
                value_flags(c),
                required(c, std::path::Path::new(&dir)),
            )
        })
        .collect();
    prop::sample::select(commands)
        .prop_flat_map(move |(cmd, flags, req)| {
            let flag = prop::sample::select(flags).prop_flat_map({
                let dir = dir.clone();
                move |(f, v)| flag_value(v, dir.clone()).prop_map(move |x| (f.clone(), x))
            });
            (
                Just(cmd),
                Just(req),
                prop::bool::weighted(0.8),
                prop::collection::vec(flag, 0..4),
                prop::option::weighted(0.05, "\\PC{0,12}"),
            )
        })
        .prop_map(|(cmd, req, with_req, flags, stray)| {
            let mut args = vec![cmd];
            if with_req {
                args.extend(req);
            }
            for (f, v) in flags {
                args.push(f);
                args.push(v);
            }
            args.extend(stray);
            args
        })
        .boxed()
}

/// Keep generated runs short: a long pulse or run means a long simulation, not more coverage.
fn too_long(args: &[String]) -> bool {
    args.iter().any(|a| {
        a.contains("end_time")
            || a.contains("pulse_off")
            || a.contains("stop_speed")
            || a.contains("rtol")
    }) || args
        .first()
        .is_some_and(|c| c == "calibrate" || c == "report")
        && args.len() > 6
}

fn command_line_runs(long: bool, cases: u32) {
    let dir = tempfile::tempdir().expect("temp dir");
    fixtures(dir.path());
    let d = dir.path().display().to_string();
    check("command line", cases, long, command_line(d), |args| {
        if too_long(&args) {
            return Ok(());
        }
        let t = Instant::now();
        let out = advisor()
            .current_dir(dir.path())
            .args(&args)
            .timeout(HANG)
            .output()
            .map_err(|e| TestCaseError::fail(format!("{args:?}: {e}")))?;
        let err = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        ensure(code.is_some(), || {
            format!(
                "{args:?}: killed (hang over {} s?) after {:.1} s: {err}",
                HANG.as_secs(),
                t.elapsed().as_secs_f64()
            )
        })?;
        // Exit 3 is a solver failure on valid input: rare (tests/full_range.rs), and then it
        // must say so.
        let solver = code == Some(3) && err.contains("the solver failed");
        ensure(matches!(code, Some(0..=2)) || solver, || {
            format!("{args:?}: exit {code:?}: {err}")
        })?;
        ensure(!err.contains("panicked"), || {
            format!("{args:?}: panic: {err}")
        })?;
        if code != Some(2) {
            accepted();
        }
        if code == Some(2) {
            // The field: a flag given, a parameter of --set, a file given (with a line for a
            // problem file), a column or a row; or clap's own usage message, which names it.
            let given = |a: &String| {
                let name = a.split('=').next().unwrap_or("");
                (a.starts_with("--") && err.contains(a.as_str()))
                    || (name.len() > 1 && !name.starts_with('-') && err.contains(name))
            };
            let names_a_flag = err
                .match_indices("--")
                .any(|(i, _)| err[i + 2..].starts_with(|c: char| c.is_ascii_lowercase()));
            let named = names_a_flag
                || args.iter().skip(1).any(given)
                || [
                    "line ",
                    "column",
                    "row ",
                    "required arguments",
                    "unrecognized subcommand",
                    "unexpected argument",
                ]
                .iter()
                .any(|w| err.contains(w));
            ensure(named, || format!("{args:?}: exit 2 names no field: {err}"))?;
            ensure(err.len() < 4000, || {
                format!("{args:?}: {} bytes of error", err.len())
            })?;
        }
        Ok(())
    });
}

// ---------------------------------------------------------------------------------------------
// The runs

#[test]
fn fuzz_unit_parser() {
    unit_parser(false, QUICK);
}

#[test]
fn fuzz_unit_hints() {
    unit_hints(false, QUICK);
}

#[test]
fn fuzz_toml_loader() {
    toml_loader(false, QUICK);
}

#[test]
fn fuzz_measured_csv() {
    measured_csv(false, QUICK);
}

#[test]
fn fuzz_sweep_csv() {
    sweep_csv(false, QUICK);
}

#[test]
fn fuzz_model_file() {
    model_file(false, QUICK);
}

#[test]
#[ignore = "long: 200 fuzzed command lines through the binary, ~9 s (cargo test --test all -- --ignored)"]
fn fuzz_command_line() {
    command_line_runs(false, 200);
}

#[test]
#[ignore = "long: 10 000 cases per target (cargo test --test all fuzz_long -- --ignored)"]
fn fuzz_long_library_readers() {
    unit_parser(true, LONG);
    unit_hints(true, LONG);
    toml_loader(true, LONG);
    measured_csv(true, LONG);
    sweep_csv(true, LONG);
    model_file(true, LONG);
}

#[test]
#[ignore = "long: 10 000 command lines through the binary (cargo test --test all fuzz_long -- --ignored)"]
fn fuzz_long_command_line() {
    command_line_runs(true, LONG);
}

// ---------------------------------------------------------------------------------------------
// Range edges

/// The values of a parameter's allowed range a fuzz of its edges tries: each end where it is
/// allowed, and one ulp inside each end.
fn edge_values(b: &advisor::params::Bounds) -> Vec<f64> {
    let mut v = vec![b.min.next_up(), b.max.next_down()];
    if b.min_inclusive {
        v.push(b.min);
    }
    if b.max_inclusive {
        v.push(b.max);
    }
    v.retain(|x| b.contains(*x));
    v
}

/// Every parameter at each edge of its allowed range (both ends, and one ulp inside), the others
/// at the paper's values, simulated as `advisor simulate` does: a result, an input error (a
/// rule between parameters, exit 2) or a physical failure (exit 1), never a solver failure
/// (exit 3, documented as a defect). The run's time is printed per case, the slowest named.
#[test]
fn range_edges_never_reach_a_solver_failure() {
    use advisor::request::simulate::SimulateRequest;
    use advisor::request::{ExitStatus, Input, Source};
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    for spec in PARAMS {
        for x in edge_values(&spec.bounds) {
            let case = format!("{} = {x:e}", spec.name);
            let mut input = Input::new();
            input.push(spec.name, serde_json::json!(x));
            let start = Instant::now();
            let status = match SimulateRequest::from_input(&Source::Default, input) {
                Err(e) => e.status(),
                Ok(req) => match req.run() {
                    Ok(_) => ExitStatus::Success,
                    Err(e) => {
                        if e.status() == ExitStatus::Solver {
                            failures.push(format!("{case}: {e}"));
                        }
                        e.status()
                    }
                },
            };
            let took = start.elapsed();
            eprintln!("{case}: exit {} in {took:.2?}", status.code());
            if took > slowest.0 {
                slowest = (took, case);
            }
        }
    }
    eprintln!("slowest: {} in {:.2?}", slowest.1, slowest.0);
    assert!(
        failures.is_empty(),
        "exit 3 at a range edge:\n{}",
        failures.join("\n")
    );
}
