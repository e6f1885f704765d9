//! `docs/reference.md` explains every key of the JSON answers: `simulate` (also with a rule
//! file), `optimize` (one mass, an envelope with an uncertain parameter and Monte Carlo, an
//! infeasible limit), `control` and `optimize --objective cycle-time` run through the real
//! binary with `--format json` (and `sweep`, `fit`'s model file, `predict`, `validate` and
//! `calibrate`), and every key of their answers must be named in the page as a
//! code span (`` `key` ``), so that a new key cannot go undocumented.

use crate::common;
use common::*;
use serde_json::Value;
use std::collections::BTreeSet;

/// Objects whose keys are data, not names of the answer: parameter names (an envelope point's
/// values, the uncertain box, a calibration's values, start, bounds and standard errors).
const DATA_KEYED: [&str; 5] = ["parameters", "uncertain", "uncertainty", "start", "bounds"];

/// Every key of `v`, nested objects and arrays included, except inside [`DATA_KEYED`] objects.
fn keys(v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                out.insert(k.clone());
                if !DATA_KEYED.contains(&k.as_str()) {
                    keys(x, out);
                }
            }
        }
        Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
        _ => {}
    }
}

/// The keys of `answers` that `doc` does not name as a code span.
fn undocumented(answers: &[&Value], doc: &str) -> Vec<String> {
    let mut all = BTreeSet::new();
    for a in answers {
        keys(a, &mut all);
    }
    all.into_iter()
        .filter(|k| !doc.contains(&format!("`{k}`")))
        .collect()
}

fn reference() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/reference.md");
    std::fs::read_to_string(path).expect("docs/reference.md")
}

/// Run `advisor ARGS --format json` expecting exit `code`: its answer.
fn answer(args: &[&str], code: i32) -> Value {
    let (got, v, err) = run_advisor_json(args);
    assert_eq!(got, code, "{args:?}: {err}");
    v
}

/// Fail naming every key of `answers` that `docs/reference.md` does not explain.
fn assert_documented(answers: &[Value]) {
    let missing = undocumented(&answers.iter().collect::<Vec<_>>(), &reference());
    assert!(
        missing.is_empty(),
        "keys of the JSON answers not explained in docs/reference.md (add each to its object's \
         table: key, unit, meaning): {missing:?}"
    );
}

#[test]
fn every_key_of_the_answers_is_in_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let rule = dir.path().join("rule.json");
    let rule = rule.to_str().unwrap();
    let mv = ["--from", "100mm", "--target", "600mm", "--pmax", PAPER_PMAX];
    let control = answer(
        &[&["control"], &mv[..], &["--mass", "47kg", "--out", rule]].concat(),
        0,
    );
    let answers = [
        answer(&["simulate"], 0),
        answer(&["simulate", "--rule", rule, "--mass", "47kg"], 0),
        answer(&["simulate", "--rule", rule], 1),
        answer(&["optimize", "--pmax", PAPER_PMAX, "--mass", "47"], 0),
        answer(
            &[
                "optimize",
                "--pmax",
                PAPER_PMAX,
                "--mass",
                "37kg..47kg",
                "--uncertain",
                "bulk_modulus=±15%",
                "--samples",
                "8",
            ],
            0,
        ),
        answer(&["optimize", "--pmax", "2MPa", "--mass", "47"], 1),
        answer(
            &[
                &["optimize", "--objective", "cycle-time"],
                &mv[..],
                &["--mass", "47kg"],
            ]
            .concat(),
            0,
        ),
        control,
    ];
    assert_documented(&answers);
}

#[test]
fn every_key_of_the_data_answers_is_in_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let (grid, model, trace) = (path("grid.csv"), path("model.json"), path("trace.csv"));
    let (code, rows, err) =
        run_advisor(&[&["sweep"], &SMALL_GRID[..], &["--format", "json"]].concat());
    assert_eq!(code, 0, "{err}");
    let mut answers: Vec<Value> = rows
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    let (code, _, err) = run_advisor(&[&["sweep"], &SMALL_GRID[..], &["--out", &grid]].concat());
    assert_eq!(code, 0, "{err}");
    let fit = [
        "fit",
        "--data",
        &grid,
        "--response",
        "peak_pressure_pa,braking_time_s",
        "--inputs",
        "mass_kg,opening_m",
        "--out",
        &model,
    ];
    assert_eq!(run_advisor(&fit).0, 0);
    answers.push(serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap());
    answers.push(answer(
        &[
            "predict",
            "--model",
            &model,
            "--at",
            "mass_kg=37,opening_m=0.3mm",
        ],
        0,
    ));
    let inverse = [
        "predict",
        "--model",
        &model,
        "--solve-for",
        "opening_m",
        "--max",
        "--subject-to",
        "peak_pressure_pa<=20.63MPa",
        "--at",
        "mass_kg=37",
    ];
    answers.push(answer(&inverse, 0));
    assert_eq!(run_advisor(&["simulate", "--trace", &trace]).0, 0);
    answers.push(answer(&["validate", "--measured", &trace], 0));
    answers.push(answer(
        &["calibrate", "--measured", &trace, "--free", "dead_volume_a"],
        0,
    ));
    assert_documented(&answers);
}

#[test]
fn a_key_missing_from_the_reference_is_found() {
    let answer: Value = serde_json::from_str(
        r#"{"metrics": {"braking_time_s": 0.1, "brand_new_s": 1},
            "points": [{"parameters": {"bulk_modulus": 1e9}, "later_key": null}]}"#,
    )
    .unwrap();
    let doc =
        "| `metrics` | | |\n| `braking_time_s` | s | |\n| `points` | | |\n| `parameters` | | |";
    assert_eq!(undocumented(&[&answer], doc), ["brand_new_s", "later_key"]);
    assert!(undocumented(&[&answer], &reference()).contains(&"brand_new_s".to_string()));
}
