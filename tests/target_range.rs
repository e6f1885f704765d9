//! `control --target A..B`: the targets as a dimension of the control envelope (the braking
//! positions of a control program), through the real binary: the rule lands every target of the
//! range at every mass (replayed with `simulate --rule` at the range's ends and middle and at a
//! mass between the envelope's), a replay outside the range exits 1 naming the target, a sealed
//! file with an edited range is refused, the function block accepts the proven targets only,
//! every answer says how the peak moves with the braking position, the report shows the range
//! (its landings at both ends, the error across the loads per target, the targets named in
//! every figure), and `--switch-off-at` is refused with the advice to give a target range.

use crate::common;
use common::st::{Block, Val};
use common::*;
use serde_json::{json, Value};

const PMAX_PA: f64 = 20.63e6;

/// The small target-range case ([`TARGET_RANGE_CASE`]), run once per test process: its
/// directory (rule.json, rule.st, report/) and its JSON.
fn ranged() -> (&'static std::path::Path, &'static Value) {
    static CASE: std::sync::OnceLock<(std::path::PathBuf, Value)> = std::sync::OnceLock::new();
    let (dir, v) = CASE.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("target-range-case");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (out, st, report) = (
            dir.join("rule.json"),
            dir.join("rule.st"),
            dir.join("report"),
        );
        let mut args = vec!["control"];
        args.extend(TARGET_RANGE_CASE);
        args.extend([
            "--out",
            out.to_str().unwrap(),
            "--out-st",
            st.to_str().unwrap(),
            "--report",
            report.to_str().unwrap(),
            "--format",
            "json",
        ]);
        let v = json_of(&args);
        (dir, v)
    });
    (dir.as_path(), v)
}

fn rule_path() -> String {
    ranged().0.join("rule.json").to_str().unwrap().to_string()
}

#[test]
fn a_target_range_is_a_dimension_of_the_envelope_and_the_rule_file_carries_it() {
    let (_, v) = ranged();
    let r = &v["results"];
    assert_eq!(r["feasible"], true, "{v:#}");
    assert_eq!(r["targets_m"], json!([0.3, 0.45, 0.6]));
    assert_eq!(v["target_range_m"], json!([0.3, 0.6]));
    assert_eq!(v["target_m"], 0.6, "the end farthest from the start");
    // Every target at every mass in both directions, and the in-between targets and masses.
    let points = r["points"].as_array().unwrap();
    let at = |dir: &str, target: f64, design: bool| {
        points.iter().any(|p| {
            p["direction"] == dir
                && p["design_point"] == design
                && (p[if dir == "extend" {
                    "target_m"
                } else {
                    "start_m"
                }]
                .as_f64()
                .unwrap()
                    - target)
                    .abs()
                    < 1e-12
        })
    };
    for dir in ["extend", "retract"] {
        for t in [0.3, 0.45, 0.6] {
            assert!(at(dir, t, true), "{dir} {t}");
        }
        for t in [0.375, 0.525] {
            assert!(at(dir, t, false), "{dir} between at {t}");
        }
    }
    assert!(points
        .iter()
        .any(|p| p["mass_kg"] == 37.0 && p["design_point"] == false));
    // The worst cycle time is the worst over every point.
    let worst = points
        .iter()
        .map(|p| p["cycle_time_s"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert_eq!(r["worst_cycle_time_s"].as_f64().unwrap(), worst);
    // How the peak moves with the braking position, counted in the simulations.
    let notes = crate::common::notes_of(r);
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(
        notes.iter().all(|n| n.contains("braking 150 mm")),
        "{notes:?}"
    );
    assert!(notes.iter().any(|n| n.contains("target = ")), "{notes:?}");
    let by_step = &r["simulations_by_step"];
    let position = by_step["position"].as_u64().unwrap();
    assert!((1..=4).contains(&position), "{by_step}");
    let sum: u64 = ["search", "relanding", "proof", "fragility", "position"]
        .iter()
        .map(|k| by_step[k].as_u64().unwrap())
        .sum();
    assert_eq!(r["simulations"].as_u64().unwrap(), sum);
}

#[test]
fn the_report_shows_the_range_in_its_json_and_every_figure() {
    let report = ranged().0.join("report");
    let text = std::fs::read_to_string(report.join("report.json")).unwrap();
    let json: Value = serde_json::from_str(&text).unwrap();
    let sections = json["sections"].as_array().unwrap();
    // Every figure's caption and every figure names the target(s) it shows.
    let figures: Vec<&Value> = sections
        .iter()
        .flat_map(|s| s["blocks"].as_array().unwrap())
        .filter_map(|b| b.get("figure"))
        .collect();
    let names: Vec<&str> = figures
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "rule",
            "landing-nearest",
            "landing-farthest",
            "landing-offsets",
            "error-across-loads",
            "cycle-time-tolerance"
        ]
    );
    let svg = |name: &str| {
        let s = std::fs::read_to_string(report.join(format!("{name}.svg"))).unwrap();
        common::svg::assert_readable(name, &s);
        s
    };
    for f in &figures {
        let (name, caption) = (f["name"].as_str().unwrap(), f["caption"].as_str().unwrap());
        let figure = svg(name);
        let named: &[&str] = match name {
            "landing-nearest" => &["100 mm → 300 mm and back (nearest target)"],
            "landing-farthest" | "landing-offsets" => {
                &["100 mm → 600 mm and back (farthest target)"]
            }
            _ => &["targets 300 mm .. 600 mm"],
        };
        for n in named {
            assert!(caption.contains(n), "{name}: {n} in {caption}");
            assert!(figure.contains(n), "{name}: {n} not in the figure");
        }
    }
    // The landings: the lightest and heaviest load each way at each end.
    for name in ["landing-nearest", "landing-farthest"] {
        let s = svg(name);
        for label in ["17 kg, extend", "57 kg, retract"] {
            assert!(s.contains(label), "{name}: {label}");
        }
    }
    // The error across the loads: a line per target in each direction's panel.
    let error = svg("error-across-loads");
    let texts: Vec<&str> = error.lines().map(str::trim).collect();
    for label in ["300 mm", "450 mm", "600 mm"] {
        assert_eq!(texts.iter().filter(|t| **t == label).count(), 2, "{label}");
    }
    for label in ["extend, targets", "retract, targets"] {
        assert!(error.contains(label), "{label}");
    }
    // The tables: the error across the loads and every point with their target.
    let tables: Vec<&Value> = sections
        .iter()
        .flat_map(|s| s["blocks"].as_array().unwrap())
        .filter_map(|b| b.get("table"))
        .filter(|t| t["header"].as_array().unwrap().contains(&json!("target")))
        .collect();
    assert_eq!(tables.len(), 2, "{text}");
    for t in tables {
        let targets: Vec<&str> = t["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r[1].as_str().unwrap())
            .collect();
        for end in ["300 mm", "450 mm", "600 mm"] {
            assert!(targets.contains(&end), "{end}: {targets:?}");
        }
    }
    assert!(text.contains("Move 100 mm → 300 mm .. 600 mm (3 targets)"));
}

/// `simulate --rule` of the case with `extra`: exit status, the JSON's `rule`, stderr.
fn replay(extra: &[&str]) -> (i32, Value, String) {
    let rule = rule_path();
    let mut args = vec!["simulate", "--rule", rule.as_str()];
    args.extend(extra);
    let (code, v, err) = run_advisor_json(&args);
    (code, v["rule"].clone(), err)
}

#[test]
fn the_rule_lands_every_target_of_the_range_and_names_one_outside_it() {
    // The range's ends and middle, at an envelope mass and at a mass between them.
    for target in ["300mm", "450mm", "600mm"] {
        for mass in ["17kg", "37kg", "57kg"] {
            let (code, r, err) = replay(&["--target", target, "--mass", mass]);
            assert_eq!(code, 0, "{target} {mass}: {err}");
            assert!(r["error_m"].as_f64().unwrap().abs() <= 0.5e-3, "{r:#}");
            assert_eq!(r["within_pmax"], true, "{r:#}");
            assert!(r["pmax_pa"].as_f64().unwrap() == PMAX_PA);
            assert_eq!(r["inside_envelope"], true, "{r:#}");
        }
    }
    // The return from a target of the range back to the start.
    let (code, r, err) = replay(&["--direction", "retract", "--set", "initial_position=450mm"]);
    assert_eq!(code, 0, "{err}");
    assert!(r["error_m"].as_f64().unwrap().abs() <= 0.5e-3, "{r:#}");
    // Outside the range: exit 1, the target (or the return's start) named in words.
    for (extra, words) in [
        (
            &["--target", "650mm"][..],
            "target 650 mm above the proven targets 300 mm .. 600 mm",
        ),
        (
            &["--target", "250mm"][..],
            "target 250 mm below the proven targets 300 mm .. 600 mm",
        ),
        (
            &["--direction", "retract", "--set", "initial_position=650mm"][..],
            "start 650 mm above the proven starts 300 mm .. 600 mm",
        ),
    ] {
        let (code, r, err) = replay(extra);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(words), "{extra:?}: {err}");
        assert_eq!(r["inside_envelope"], false, "{r:#}");
    }
}

#[test]
fn a_sealed_file_with_an_edited_target_range_is_refused() {
    let (dir, _) = ranged();
    let text = std::fs::read_to_string(dir.join("rule.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    for (range, words) in [
        // Consistent, but not what was proven.
        (json!([0.25, 0.6]), "move no longer matches the seal"),
        // Not ending at the target.
        (json!([0.3, 0.7]), "target_range_m"),
        // Straddling the start.
        (json!([0.05, 0.6]), "target_range_m"),
    ] {
        let mut edited = v.clone();
        edited["target_range_m"] = range.clone();
        let path = dir.join("edited.json");
        std::fs::write(&path, edited.to_string()).unwrap();
        let (code, _, err) = run_advisor(&["simulate", "--rule", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{range}: {err}");
        assert!(err.contains(words), "{range}: {err}");
    }
}

#[test]
fn the_block_accepts_the_targets_of_the_proven_range_only() {
    let (dir, _) = ranged();
    let text = std::fs::read_to_string(dir.join("rule.st")).unwrap();
    assert!(
        text.contains("EXT_TARGET_MIN_MM : REAL := 300.0000;")
            && text.contains("EXT_TARGET_MAX_MM : REAL := 600.0000;"),
        "{text}"
    );
    assert!(
        text.contains("every target 300.0 mm .. 600.0 mm and back")
            && text.contains(
                "7 target not proven: the rule was proven for the targets 300.0 mm .. 600.0 mm"
            ),
        "{text}"
    );
    let start = |target: f64, position: f64| {
        let mut b = Block::parse(&text).unwrap();
        for (n, v) in [
            ("Target_mm", Val::Real(target)),
            ("Position_mm", Val::Real(position)),
            ("Speed_mm_s", Val::Real(0.0)),
            ("ScanTime_ms", Val::Real(1.0)),
        ] {
            b.set(n, v);
        }
        b.call();
        b.set("Execute", Val::Bool(true));
        b.call();
        (b.get("ErrorID").int(), b.get("Busy").bool())
    };
    // Inside the range and at its ends; the return to the start from inside it.
    for target in [300.0, 300.0005, 412.5, 450.0, 600.0, 599.9995] {
        assert_eq!(start(target, 100.0), (0, true), "{target} mm");
    }
    assert_eq!(start(100.0, 450.0), (0, true), "the return");
    // Outside it (and a return to another position than the start).
    for (target, position) in [
        (299.99, 100.0),
        (600.01, 100.0),
        (250.0, 100.0),
        (700.0, 100.0),
        (120.0, 450.0),
    ] {
        assert_eq!(
            start(target, position),
            (7, false),
            "{target} mm from {position} mm"
        );
    }
}

#[test]
fn switch_off_at_on_control_is_refused_with_the_advice_to_give_a_target_range() {
    let args = "control --from 100mm --target 600mm --pmax 20.63MPa --switch-off-at 600mm";
    let (code, _, err) = run_advisor(&args.split(' ').collect::<Vec<_>>());
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--switch-off-at")
            && err.contains("give the braking positions as a target range")
            && err.contains("--target 200mm..700mm"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
