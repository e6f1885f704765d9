//! Answers an engineer reads once, through the real binary: what set the answer (the active
//! limits, the test-scenario note, the speed band), honest frontiers (each row searched, the
//! recommended design marked, the fragility rule's choice with both numbers), Monte Carlo and
//! infeasibility said plainly, warnings and notes apart, the speed objective's own summary and
//! fragility, and the design from a calibration's values and standard errors.

use crate::common;
use crate::common::PAPER_PMAX;
use serde_json::Value;

use common::{run_advisor as run, run_advisor_json as json, strings_of};

/// A phrase of two words (letters only, four or more each) said twice in `s`: the output's
/// "realistic physics ... realistic physics".
fn repeated_phrase(s: &str) -> Option<String> {
    let words: Vec<&str> = s
        .split(|c: char| c.is_whitespace() || ",;:()".contains(c))
        .filter(|w| !w.is_empty())
        .collect();
    let mut seen = Vec::new();
    for pair in words.windows(2) {
        let long = |w: &str| w.len() >= 4 && w.chars().all(|c| c.is_alphabetic());
        if long(pair[0]) && long(pair[1]) {
            let p = format!("{} {}", pair[0], pair[1]);
            if seen.contains(&p) {
                return Some(p);
            }
            seen.push(p);
        }
    }
    None
}

/// Each item one sentence (no ". " inside), no phrase said twice.
fn check_items(items: &[&str]) {
    for w in items {
        assert!(!w.contains(". "), "more than one sentence: {w}");
        assert!(
            repeated_phrase(w).is_none(),
            "{:?} twice in: {w}",
            repeated_phrase(w)
        );
    }
}

const REALISTIC_57: [&str; 7] = [
    "optimize",
    "--pmax",
    PAPER_PMAX,
    "--mass",
    "57",
    "--physics",
    "realistic",
];

#[test]
fn an_answer_set_by_the_stroke_margin_says_the_test_scenario_set_it() {
    for extra in [&[][..], &["--objective", "speed"][..]] {
        let mut args = REALISTIC_57.to_vec();
        args.extend(extra);
        let (code, v, err) = json(&args);
        assert_eq!(code, 0, "{err}");
        let notes = strings_of(&v["notes"]);
        let note = notes
            .iter()
            .find(|n| n.contains("test scenario, not the hydraulics"))
            .unwrap_or_else(|| panic!("{extra:?}: no test-scenario note in {notes:?}"));
        // What to give instead: a band, a longer stroke or an earlier start, a real move.
        for what in ["speed = ", "stroke", "initial_position", "advisor control"] {
            assert!(note.contains(what), "{what} missing: {note}");
        }
        assert!(
            !strings_of(&v["warnings"])
                .iter()
                .any(|w| w.contains("test scenario")),
            "a note, not a warning"
        );
        let typed = v["diagnostics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|d| d["kind"] == "test_scenario")
            .expect("typed");
        assert_eq!(typed["level"], "note");
        check_items(&notes);
    }
    // The table names the flags.
    let (code, out, err) = run(&REALISTIC_57);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("--speed 0.89m/s..0.98m/s"), "{out}");
    assert!(out.contains("the stroke margin (--stroke-margin)"), "{out}");
}

#[test]
fn a_speed_band_keeps_the_answer_inside_it() {
    let mut args = REALISTIC_57.to_vec();
    args.extend(["--speed", "0.9m/s..1.1m/s"]);
    let (code, v, err) = json(&args);
    assert_eq!(code, 0, "{err}");
    let speed = v["metrics"]["steady_speed_m_s"].as_f64().unwrap().abs();
    assert!((0.9..=1.1).contains(&speed), "{speed}");
    assert_eq!(v["max_speed_m_s"], 1.1);
    assert_eq!(v["required_speed_m_s"], 0.9);
    // The unbanded answer runs at twice the required speed: the band is what moved it.
    let (_, free, _) = json(&REALISTIC_57);
    assert!(free["metrics"]["steady_speed_m_s"].as_f64().unwrap() > 1.5);
    // A band's unit on its upper end alone applies to both; a reversed band is refused.
    let mut args = REALISTIC_57.to_vec();
    args.extend(["--speed", "1.2..1.5m/s", "--free", "opening,response_time"]);
    let (code, v, err) = json(&args);
    assert_eq!(code, 0, "{err}");
    let speed = v["metrics"]["steady_speed_m_s"].as_f64().unwrap().abs();
    assert!((1.2..=1.5).contains(&speed), "{speed}");
    for bad in ["1.1m/s..0.9m/s", "0.9m/s..", "fast..1m/s"] {
        let (code, _, err) = run(&["optimize", "--pmax", PAPER_PMAX, "--speed", bad]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--speed"), "{bad}: {err}");
    }
}

/// The frontier's rows: no design twice unless the slower row says so, exactly one row marked
/// recommended, holding the answer's design.
fn check_frontier(v: &Value) {
    let rows = v["frontier"].as_array().expect("frontier");
    let recommended: Vec<&Value> = rows.iter().filter(|r| r["recommended"] == true).collect();
    assert_eq!(recommended.len(), 1, "{rows:#?}");
    assert_eq!(recommended[0]["design"], v["design"]);
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            if a["design"] == b["design"] && !a["design"].is_null() {
                assert_eq!(
                    a["same_design_as_m_s"], b["required_speed_m_s"],
                    "unmarked repeat: {a} / {b}"
                );
            }
        }
    }
    // Each row meets its own requirement and the limit.
    let pmax = v["pmax_pa"].as_f64().unwrap();
    for r in rows {
        if let (Some(s), Some(p)) = (
            r["steady_speed_m_s"].as_f64(),
            r["peak_pressure_pa"].as_f64(),
        ) {
            assert!(s.abs() >= r["required_speed_m_s"].as_f64().unwrap() * (1.0 - 1e-5));
            assert!(p <= pmax, "{r}");
        }
    }
}

#[test]
fn frontiers_are_one_design_per_row_or_say_so_and_mark_the_recommended_design() {
    // The headline run: the recommended design is not the least braking time, and the note
    // gives the fragility rule with both numbers.
    let (code, v, err) = json(&["optimize", "--pmax", PAPER_PMAX, "--mass", "47"]);
    assert_eq!(code, 0, "{err}");
    // The margin is on the cycle's highest pressure, the 6.3 MPa supply at a stall included:
    // at most pmax − ps = 14.33 MPa, whatever the braking peak.
    let margin = v["margins"]["peak_pressure_pa"].as_f64().unwrap();
    let rating = v["metrics"]["rating_pressure_pa"].as_f64().unwrap();
    assert!(margin <= 20.63e6 - 6.3e6 + 1e-6, "{margin}");
    assert_eq!(margin, 20.63e6 - rating);
    assert!(rating >= v["metrics"]["peak_pressure_pa"].as_f64().unwrap());
    // The required flow: 1.0152 m/s × π/4·(40 mm)² = 76.5 L/min, to 1 %.
    let lpm = v["metrics"]["required_flow_m3_s"].as_f64().unwrap() * 6e4;
    assert!((lpm - 76.5).abs() < 0.765, "{lpm} L/min");
    check_frontier(&v);
    let rows = v["frontier"].as_array().unwrap();
    let least = rows
        .iter()
        .filter_map(|r| r["braking_time_s"].as_f64())
        .filter(|_| true)
        .fold(f64::INFINITY, f64::min);
    let answer = v["metrics"]["braking_time_s"].as_f64().unwrap();
    let top = v["required_speed_m_s"].as_f64().unwrap();
    let best_at_top = rows
        .iter()
        .filter(|r| r["required_speed_m_s"].as_f64() == Some(top))
        .filter_map(|r| r["braking_time_s"].as_f64())
        .fold(f64::INFINITY, f64::min);
    assert!(least <= best_at_top);
    if best_at_top < answer {
        let rule = strings_of(&v["notes"])
            .into_iter()
            .find(|n| n.contains("fragility rule"))
            .expect("the fragility rule's note");
        assert!(rule.contains(&format!("{answer:.4} s")), "{rule}");
        assert!(rule.contains(&format!("{best_at_top:.4} s")), "{rule}");
    }
    // Slower requirements brake sooner: the rows are searched, not the top design repeated.
    let times: Vec<f64> = rows
        .iter()
        .filter_map(|r| r["braking_time_s"].as_f64())
        .collect();
    assert!(times[0] < times[times.len() - 1], "{times:?}");
    // The table marks it too.
    let (_, out, _) = run(&["optimize", "--pmax", PAPER_PMAX, "--mass", "47"]);
    assert_eq!(out.matches("<- recommended").count(), 1, "{out}");
    // With an uncertain bulk modulus the rows are distinct designs, not one design repeated.
    let (code, v, err) = json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--uncertain",
        "bulk_modulus=±15%",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    check_frontier(&v);
    let designs: Vec<&Value> = v["frontier"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| &r["design"])
        .collect();
    assert!(
        designs.windows(2).filter(|w| w[0] != w[1]).count() >= 3,
        "{designs:?}"
    );
}

#[test]
fn the_headline_warns_of_nothing_and_notes_the_context() {
    let (code, v, err) = json(&["optimize", "--pmax", PAPER_PMAX, "--mass", "47"]);
    assert_eq!(code, 0, "{err}");
    // The margin is on the cycle's highest pressure, the 6.3 MPa supply at a stall included:
    // at most pmax − ps = 14.33 MPa, whatever the braking peak.
    let margin = v["margins"]["peak_pressure_pa"].as_f64().unwrap();
    let rating = v["metrics"]["rating_pressure_pa"].as_f64().unwrap();
    assert!(margin <= 20.63e6 - 6.3e6 + 1e-6, "{margin}");
    assert_eq!(margin, 20.63e6 - rating);
    assert!(rating >= v["metrics"]["peak_pressure_pa"].as_f64().unwrap());
    // The required flow: 1.0152 m/s × π/4·(40 mm)² = 76.5 L/min, to 1 %.
    let lpm = v["metrics"]["required_flow_m3_s"].as_f64().unwrap() * 6e4;
    assert!((lpm - 76.5).abs() < 0.765, "{lpm} L/min");
    let warnings = strings_of(&v["warnings"]);
    assert!(
        warnings.iter().all(|w| !w.contains("within pmax")),
        "{warnings:?}"
    );
    assert!(warnings.is_empty(), "{warnings:?}");
    let notes = strings_of(&v["notes"]);
    assert!(notes.iter().any(|n| n.contains("within pmax")), "{notes:?}");
    assert!(
        notes.iter().any(|n| n.contains("the required speed")),
        "{notes:?}"
    );
    check_items(&notes);
    let diagnostics = v["diagnostics"].as_array().unwrap();
    assert_eq!(diagnostics.len(), warnings.len() + notes.len());
    assert!(diagnostics.iter().all(|d| d["level"] == "note"));
    // An answer that does warn: extrapolated, fragile (the realistic run), each warning typed.
    let (_, v, _) = json(&REALISTIC_57);
    let warnings = strings_of(&v["warnings"]);
    assert!(warnings
        .iter()
        .any(|w| w.contains("outside the paper's studied range")));
    check_items(&warnings);
    let typed = v["diagnostics"].as_array().unwrap();
    assert_eq!(
        typed.iter().filter(|d| d["level"] == "warning").count(),
        warnings.len()
    );
}

#[test]
fn the_suspicious_unit_note_comes_once_in_every_command_that_takes_a_mass() {
    let note = "note: mass = 47 g is far outside";
    let runs: [&[&str]; 3] = [
        &["simulate", "--mass", "47g"],
        &[
            "optimize", "--pmax", PAPER_PMAX, "--mass", "47g", "--free", "opening",
        ],
        &[
            "control",
            "--from",
            "100mm",
            "--target",
            "600mm",
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "47g",
            "--max-evaluations",
            "3",
        ],
    ];
    for args in runs {
        let (_, out, err) = run(args);
        assert_eq!(err.matches(note).count(), 1, "{args:?}: {err}");
        // The table says the extrapolation once too.
        assert!(out.matches("mass 47 g lies outside").count() <= 1, "{out}");
    }
}

#[test]
fn monte_carlo_over_one_scenario_is_skipped_and_says_what_to_add() {
    let (code, v, err) = json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--samples",
        "2000",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(v.get("reliability").is_none(), "no draws, no statistics");
    assert!(v["evaluations"].as_u64().unwrap() < 2000);
    let notes = strings_of(&v["notes"]);
    let skipped = notes
        .iter()
        .find(|n| n.contains("no Monte Carlo draws"))
        .expect("said");
    assert!(
        skipped.contains("mass") && skipped.contains("uncertain"),
        "{skipped}"
    );
    // Over a mass range the draws are made.
    let (code, v, err) = json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "17kg..57kg",
        "--samples",
        "20",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["reliability"]["samples"], 20);
}

#[test]
fn no_baseline_is_its_own_answer_and_an_infeasible_one_recommends_nothing() {
    // Openings from 0.22 mm: no instant spool keeps 8 MPa (9.5 MPa at the smallest), a slow
    // one does (the 6.3 MPa supply is then the highest pressure).
    let (code, out, err) = run(&[
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--bounds",
        "opening=0.22mm..1mm",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("error: no baseline"), "{err}");
    assert!(!err.contains("no design meets the limits"), "{err}");
    assert!(err.contains("--speed"), "{err}");
    assert!(!out.contains("recommended"), "{out}");
    let (_, v, _) = json(&[
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--bounds",
        "opening=0.22mm..1mm",
    ]);
    assert_eq!(v["outcome"], "no_baseline");
    // The speed the message suggests finds a design.
    let (code, v, err) = json(&[
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--bounds",
        "opening=0.22mm..1mm",
        "--speed",
        "0.5m/s",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["outcome"], "recommended");
    // A speed no design reaches: infeasible, the closest design, no recommendation.
    let args = [
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--bounds",
        "opening=0.22mm..1mm",
        "--speed",
        "3m/s",
        "--free",
        "opening,response_time",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("no design meets the limits"), "{err}");
    assert!(!out.contains("recommended"), "{out}");
    assert!(
        out.contains("closest design (infeasible) in detail"),
        "{out}"
    );
    let (_, v, _) = json(&args);
    assert_eq!(v["outcome"], "infeasible");
}

#[test]
fn the_speed_objective_has_its_own_summary_and_fragility() {
    let args = [
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--objective",
        "speed",
        "--free",
        "opening,response_time",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let (_, v, _) = json(&args);
    let base = v["baseline"]["metrics"]["steady_speed_m_s"]
        .as_f64()
        .unwrap();
    let speed = v["metrics"]["steady_speed_m_s"].as_f64().unwrap();
    assert!(
        out.contains(&format!("steady speed {base:.4} m/s -> {speed:.4} m/s")),
        "{out}"
    );
    let rb = &v["robustness"];
    assert_eq!(rb["objective"], "steady_speed");
    assert_eq!(rb["objective_value"].as_f64().unwrap(), speed.abs());
    assert!(rb["objective_worst"].as_f64().unwrap() <= speed.abs());
    let spread = rb["objective_spread"].as_f64().unwrap();
    assert!(spread >= 0.0 && spread < 0.5 * speed, "{spread}");
    assert!(
        out.contains("fragility") && out.contains("slowest in the neighbourhood"),
        "{out}"
    );
}

/// A measured trace of the 20/10 ml machine, calibrated: the calibration file's path.
fn calibration(dir: &std::path::Path) -> std::path::PathBuf {
    let trace = dir.join("dv.csv");
    let (code, _, err) = run(&[
        "simulate",
        "--set",
        "dead_volume_a=20ml",
        "--set",
        "dead_volume_b=10ml",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let calib = dir.join("calib.json");
    let (code, _, err) = run(&[
        "calibrate",
        "--measured",
        trace.to_str().unwrap(),
        "--free",
        "dead_volume_a,dead_volume_b",
        "--out",
        calib.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    calib
}

#[test]
fn the_envelope_box_is_the_calibrations_k_standard_errors() {
    let dir = tempfile_dir("calibrated");
    let calib = calibration(&dir);
    let c: Value = serde_json::from_str(&std::fs::read_to_string(&calib).unwrap()).unwrap();
    let k = 3.0;
    let path = calib.to_str().unwrap();
    let question = [
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--free",
        "opening,response_time",
        "--calibrated",
        path,
    ];
    let mut with_k = question.to_vec();
    with_k.extend(["--calibrated-k", "3"]);
    let (code, v, err) = json(&with_k);
    assert_eq!(code, 0, "{err}");
    let unc = &v["envelope"]["uncertain"];
    for name in ["dead_volume_a", "dead_volume_b"] {
        let value = c["parameters"][name].as_f64().unwrap();
        let se = c["uncertainty"][name].as_f64().unwrap();
        let [lo, hi] = [0, 1].map(|i| unc[name][i].as_f64().unwrap());
        assert!(
            (lo - (value - k * se)).abs() <= 1e-12 * value,
            "{name}: {lo}"
        );
        assert!(
            (hi - (value + k * se)).abs() <= 1e-12 * value,
            "{name}: {hi}"
        );
        // The nominal point carries the calibrated value, not the problem's 0 ml.
        let nominal = v["envelope"]["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["role"] == "design")
            .unwrap();
        let at = nominal["parameters"][name].as_f64().unwrap();
        assert!(
            [value, lo, hi]
                .iter()
                .any(|x| (x - at).abs() <= 1e-12 * value),
            "{at}"
        );
    }
    // The table says where the span comes from.
    let (_, out, _) = run(&question);
    assert!(out.contains("calibrated on"), "{out}");
    assert!(out.contains("± 2 standard errors"), "{out}");
    // Refused: k without a calibration, a value given twice, a file that is not one.
    let bad: [&[&str]; 3] = [
        &["--calibrated-k", "2"],
        &[
            "--calibrated",
            calib.to_str().unwrap(),
            "--set",
            "dead_volume_a=1ml",
        ],
        &["--calibrated", "Cargo.toml"],
    ];
    for extra in bad {
        let mut args = vec!["optimize", "--pmax", PAPER_PMAX];
        args.extend(extra);
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(
            err.contains("calibrat") || err.contains("dead_volume_a"),
            "{err}"
        );
    }
}

/// A fresh directory under the target's tmp.
fn tempfile_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("answers-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
