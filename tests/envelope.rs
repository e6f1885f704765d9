//! The operating envelope through the real binary: right answers at the edges, the user's own
//! limits, the real-oil check and the warnings, the operating envelope and its JSON contract.

use crate::common;
use common::*;

#[test]
fn looser_limits_never_turn_feasible_into_infeasible() {
    // At 200 MPa a baseline that ignored the 2 % stroke margin would take an opening whose speed
    // no design that keeps the margin can reach.
    let mut speeds = Vec::new();
    for pmax in ["20.63MPa", "100MPa", "200MPa", "1GPa"] {
        let (code, v, err) = run_advisor_json(&[
            "optimize",
            "--pmax",
            pmax,
            "--mass",
            "47",
            "--free",
            "opening,response_time",
            "--allow-cavitation",
        ]);
        assert_eq!(code, 0, "pmax {pmax}: {err}");
        assert_eq!(v["feasible"], true, "pmax {pmax}");
        let margin = v["metrics"]["stroke_margin_m"].as_f64().unwrap();
        assert!(
            margin >= 0.02 * 0.8 * (1.0 - 1e-9),
            "pmax {pmax}: margin {margin}"
        );
        speeds.push(v["required_speed_m_s"].as_f64().unwrap());
    }
    // A looser limit never asks for less speed.
    assert!(speeds.windows(2).all(|w| w[1] >= w[0] - 1e-9), "{speeds:?}");
}

#[test]
fn an_infeasible_answer_names_each_violated_limit_with_its_amount() {
    // The opening is fixed at the problem's 0.32 mm: too slow for the baseline's speed at
    // 15 MPa; the peak is well within the limit, so the message must blame the speed only.
    let (code, out, err) = run_advisor(&[
        "optimize",
        "--pmax",
        "15MPa",
        "--mass",
        "30",
        "--free",
        "response_time",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("steady speed") && err.contains("below the required --speed"),
        "{err}"
    );
    assert!(!err.contains("exceeds --pmax"), "{err}");
    // A run that reaches the end of the stroke is named as such, not as "1000 %".
    let (code, _, err) = run_advisor(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--set",
        "valve_leakage=1e-7",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(!err.contains("1000"), "{err}");
    assert!(
        err.contains("stroke") || err.contains("run failed"),
        "{err}"
    );
}

#[test]
fn a_failed_baseline_says_why_and_what_to_pass() {
    // Openings from 0.22 mm: the instant spool's peak at the smallest (9.5 MPa at 47 kg) is over
    // 8 MPa, itself above the 6.3 MPa supply.
    let (code, out, err) = run_advisor(&[
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--bounds",
        "opening=0.22mm..1mm",
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.starts_with("error: no baseline") && err.contains("--speed"),
        "{err}"
    );
    assert!(err.contains("exceeds --pmax 8 MPa"), "{err}");
    // The goal line does not pretend a requirement of 0 m/s.
    assert!(!out.contains(">= 0.0000 m/s"), "{out}");
    // With a speed given the search runs and finds the slow-closing design.
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        "8MPa",
        "--mass",
        "47",
        "--speed",
        "1m/s",
        "--free",
        "opening,response_time",
        "--bounds",
        "opening=0.22mm..1mm",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(v["metrics"]["rating_pressure_pa"].as_f64().unwrap() <= 8e6);
}

#[test]
fn retract_shows_magnitudes_with_the_direction_named() {
    let (code, out, err) = run_advisor(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--direction",
        "retract",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("retract"), "{out}");
    let speed_lines: Vec<&str> = out
        .lines()
        .filter(|l| l.contains("steady speed") || l.contains("stopping distance"))
        .collect();
    assert!(!speed_lines.is_empty());
    for l in speed_lines {
        // A minus before a digit (the list bullets "  - " are not numbers).
        let negative = l
            .as_bytes()
            .windows(2)
            .any(|w| w[0] == b'-' && w[1].is_ascii_digit());
        assert!(!negative, "a negative magnitude: {l}");
    }
}

#[test]
fn report_no_optimize_labels_the_given_design() {
    let dir = std::env::temp_dir().join(format!("advisor-env-report-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let (code, out, err) = run_advisor(&[
        "report",
        "--no-optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--opening",
        "0.3mm",
        "--response-time",
        "30ms",
        "--out",
        d,
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 0, "{err}");
    assert!(
        !out.contains("advisor optimize") && !out.contains("recommended"),
        "{out}"
    );
    assert!(out.contains("given"), "{out}");
    // Unlike speeds are said to be unlike.
    assert!(out.contains("not the same speed"), "{out}");
}

#[test]
fn a_value_given_for_a_design_variable_fixes_it_unless_it_is_free() {
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--throttle-b",
        "20mm2",
        "--opening",
        "0.3mm",
        // The baseline's speed needs a larger opening than the one fixed here.
        "--speed",
        "0.7m/s",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["design"]["throttle_b_m2"].as_f64(), Some(20e-6));
    assert_eq!(v["design"]["opening_m"].as_f64(), Some(0.3e-3));
    let free: Vec<&str> = v["free"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    assert_eq!(free, ["response_time", "throttle_a"]);
    // Named in --free, the value is the start point: the opening moves.
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--opening",
        "0.3mm",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        v["design"]["opening_m"].as_f64().unwrap() > 0.35e-3,
        "{}",
        v["design"]
    );
}

#[test]
fn bounds_set_the_search_box_and_bad_bounds_exit_2_naming_the_flag() {
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--free",
        "opening,response_time",
        "--bounds",
        "opening=0.1mm..0.3mm,response_time=10ms..20ms",
    ]);
    assert_eq!(code, 0, "{err}");
    let t = v["design"]["response_time_s"].as_f64().unwrap();
    assert!((0.010..=0.020).contains(&t), "{t}");
    // The baseline's opening is the box's largest (its peak is within pmax), so the answer
    // needs it for the speed: it sits on the opening's upper bound, an active limit.
    assert_eq!(v["design"]["opening_m"].as_f64(), Some(0.3e-3));
    let active = v["active_limits"].as_array().unwrap();
    assert!(
        active
            .iter()
            .any(|a| a["limit"] == "bound" && a["variable"] == "opening" && a["side"] == "max"),
        "{active:?}"
    );
    for bad in [
        "opening=0.5mm..0.1mm",
        "opening=0.1mm..0.1mm",
        "response_time=-5ms..20ms",
        "opening=0.1mm..60mm",
        "throttle_a=0..10mm2",
        "nonsense=1..2",
        "opening",
    ] {
        let (code, _, err) = run_advisor(&[
            "optimize",
            "--pmax",
            PAPER_PMAX,
            "--mass",
            "47",
            "--free",
            "opening,response_time,throttle_a",
            "--bounds",
            bad,
        ]);
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(err.contains("--bounds"), "{bad}: {err}");
    }
}

#[test]
fn the_real_oil_check_is_on_by_default_and_waived_explicitly() {
    // The speed optimum under the ideal liquid cavitates: checked with real oil, its peak must
    // stay within pmax (a 0.899 mm design peaks at 38.6 MPa with real oil).
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--objective",
        "speed",
    ]);
    assert_eq!(code, 0, "{err}");
    let real = v["realistic"]["metrics"]["peak_pressure_pa"]
        .as_f64()
        .unwrap();
    assert!(real <= 20.63e6, "realistic peak {real}");
    let words: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    // The real-oil result within pmax is context: a note; the ideal liquid's cavitation and
    // the extrapolation are warnings.
    let notes = crate::common::notes_of(&v);
    // Within pmax with room it is a note; within 95 % of pmax it needs attention: a warning.
    let real_oil_said = notes
        .iter()
        .any(|w| w.starts_with("real oil") && w.contains("within pmax"))
        || words
            .iter()
            .any(|w| w.starts_with("real oil") && w.contains("little margin left"));
    assert!(real_oil_said, "{notes:?} {words:?}");
    assert!(words.iter().any(|w| w.contains("cavitates")), "{words:?}");
    assert!(
        words
            .iter()
            .any(|w| w.contains("outside the paper's studied range")),
        "{words:?}"
    );
    assert_eq!(
        words.len() + notes.len(),
        v["diagnostics"].as_array().unwrap().len()
    );
    // Waived: the answer is the ideal liquid's, and the output says the check was waived.
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--objective",
        "speed",
        "--allow-cavitation",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(v["realistic"]["waived"], true);
    assert!(
        v["realistic"]["metrics"]["peak_pressure_pa"]
            .as_f64()
            .unwrap()
            > 20.63e6
    );
    let words: Vec<&str> = v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        // The JSON's sentences name settings as the library does (every door returns the
        // same bytes); the table names the flag.
        words.iter().any(|w| w.contains("allow_cavitation")),
        "{words:?}"
    );
}

#[test]
fn single_mass_runs_keep_their_keys_and_gain_the_new_ones() {
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--free",
        "opening,response_time",
    ]);
    assert_eq!(code, 0, "{err}");
    for k in [
        "feasible",
        "required_speed_m_s",
        "design",
        "metrics",
        "baseline",
        "evaluations",
        "envelope",
        "realistic",
        "robustness",
        "warnings",
        "active_limits",
    ] {
        assert!(v.get(k).is_some(), "{k} missing");
    }
    assert!(
        v.get("reliability").is_none(),
        "reliability only with --samples"
    );
    for k in [
        "braking_time_spread_s",
        "worst_braking_time_s",
        "worst_peak_pressure_pa",
    ] {
        assert!(v["robustness"][k].is_number(), "robustness.{k}");
    }
    let m = v["metrics"]["braking_time_s"].as_f64().unwrap();
    let w = v["envelope"]["worst"]["braking_time_s"].as_f64().unwrap();
    assert_eq!(m, w, "one point: its run is the worst case");
}

#[test]
fn the_envelope_holds_at_every_point_and_its_json_says_where_the_worst_is() {
    let (code, v, err) = run_advisor_json(&[
        "optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "17kg..57kg",
        "--direction",
        "extend,retract",
        "--free",
        "opening,response_time",
        "--bounds",
        "opening=0.3mm..0.5mm",
        "--uncertain",
        "bulk_modulus=±15%",
        "--samples",
        "40",
    ]);
    assert_eq!(code, 0, "{err}");
    let e = &v["envelope"];
    assert_eq!(e["directions"], serde_json::json!(["extend", "retract"]));
    let masses: Vec<f64> = e["masses_kg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_f64().unwrap())
        .collect();
    for m in [17.0, 27.0, 37.0, 47.0, 57.0] {
        assert!(masses.contains(&m), "{masses:?}");
    }
    let u = &e["uncertain"]["bulk_modulus"];
    assert!(u[0].as_f64().unwrap() < u[1].as_f64().unwrap());
    let points = e["points"].as_array().unwrap();
    // 5 masses x 2 directions x (nominal + 2 corners), plus the real-oil checks.
    let design: Vec<&serde_json::Value> = points.iter().filter(|p| p["role"] == "design").collect();
    assert!(design.len() >= 30, "{}", design.len());
    let mut worst = 0.0f64;
    for p in &design {
        let m = &p["metrics"];
        assert!(m["peak_pressure_pa"].as_f64().unwrap() <= 20.63e6, "{p}");
        worst = worst.max(m["braking_time_s"].as_f64().unwrap());
        assert!(p["parameters"]["bulk_modulus"].is_number());
    }
    assert_eq!(e["worst"]["braking_time_s"].as_f64().unwrap(), worst);
    assert!(e["worst"]["at"]["mass_kg"].is_number());
    assert_eq!(v["metrics"]["braking_time_s"].as_f64().unwrap(), worst);
    let rel = &v["reliability"];
    assert_eq!(rel["samples"], 40);
    let ci = rel["exceedance_ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= rel["exceedance_probability"].as_f64().unwrap());
    assert!(
        rel["braking_time_p50_s"].as_f64().unwrap() <= rel["braking_time_p95_s"].as_f64().unwrap()
    );
}

#[test]
fn bad_envelope_flags_exit_2_naming_the_flag() {
    for (flag, value) in [
        ("--mass", "57kg..17kg"),
        ("--mass", "0kg..17kg"),
        ("--direction", "sideways"),
        ("--uncertain", "bulk_modulus=15%"),
        ("--uncertain", "coulomb_friction=±150%"),
        ("--uncertain", "nonsense=±1%"),
    ] {
        let (code, _, err) = run_advisor(&["optimize", "--pmax", PAPER_PMAX, flag, value]);
        assert_eq!(code, 2, "{flag} {value}: {err}");
        let name = flag.trim_start_matches("--");
        assert!(
            err.contains(name) || err.contains(flag),
            "{flag} {value}: {err}"
        );
    }
}

#[test]
fn a_design_over_pmax_with_real_oil_is_not_feasible_and_the_message_says_by_how_much() {
    // The given 0.9 mm design, closing in 15 ms: with cavitating oil its peak (35 MPa) is far
    // over pmax, so it is not feasible, and the failure names that limit with its amount.
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = run_advisor(&[
        "report",
        "--no-optimize",
        "--pmax",
        PAPER_PMAX,
        "--mass",
        "47",
        "--opening",
        "0.9mm",
        "--response-time",
        "15ms",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{out}{err}");
    assert!(
        err.contains("with realistic physics") && err.contains("exceeds --pmax 20.63 MPa by"),
        "{err}"
    );
    assert!(err.contains("--allow-cavitation"), "{err}");
    assert!(out.contains("not feasible"), "{out}");
}

/// The guide's envelope run (docs/designing.md) by outer approximation: it searches on the
/// heaviest mass of each direction, then also on the two points where the first answer moves
/// slowest (27 kg, soft oil, high friction) and brakes latest (57 kg, soft oil, low friction).
/// No real-oil twin joins, for no twin's realistic peak comes near pmax, and the lightest mass
/// binds nothing. The second round's trust region starts from the first round's answer. Its
/// simulations by step are pinned (solver statistics; the search's count holds the mass scan's
/// 18 probes, 9 masses per direction, and the first round's check at the 50 design points only,
/// for it finds 2 there: its real-oil twins are not run): a change that moves them says in its
/// note what it bought (docs/numerics.md, "Where the envelope's search starts").
#[test]
fn the_guide_envelope_run_searches_no_real_oil_twin_that_binds_nothing() {
    let mut args = vec!["optimize", "--pmax", PAPER_PMAX];
    args.extend(GUIDE_ENVELOPE);
    let (code, v, err) = run_advisor_json(&args);
    assert_eq!(code, 0, "{err}");
    let c = &v["envelope"]["coverage"];
    assert_eq!(c["rounds"], 2, "{c}");
    assert_eq!(c["searched_points"], 4, "{c}");
    assert_eq!(c["checked_points"], 100, "{c}");
    let points = v["envelope"]["points"].as_array().unwrap();
    let realistic = points.iter().filter(|p| p["role"] != "design");
    for p in realistic {
        let peak = p["metrics"]["rating_pressure_pa"].as_f64().unwrap();
        assert!(peak < 0.5 * 20.63e6, "{}: {peak} Pa", p["label"]);
    }
    let by_step = simulations_by_step(&v);
    assert_eq!(by_step, [671, 312, 350, 102, 0], "{}", v["simulations"]);
    // Each frontier row names the points where it is worst. The recommended row's are the
    // answer's: its braking time's point is the envelope's worst, and its peak is the run at its
    // peak's point (the envelope's points hold the recommended design's runs).
    let rows = v["frontier"].as_array().unwrap();
    for row in rows {
        for key in ["braking_time_at", "peak_pressure_at"] {
            let m = row[key]["mass_kg"].as_f64().unwrap_or(f64::NAN);
            assert!((17.0..=57.0).contains(&m), "{key}: {row}");
        }
    }
    let rec = rows.iter().find(|r| r["recommended"] == true).unwrap();
    assert_eq!(
        rec["braking_time_at"], v["envelope"]["worst"]["at"],
        "{rec}"
    );
    let at_peak = points
        .iter()
        .find(|p| {
            p["role"] == "design"
                && ["mass_kg", "direction", "parameters"]
                    .iter()
                    .all(|k| p[*k] == rec["peak_pressure_at"][*k])
        })
        .unwrap();
    assert_eq!(
        at_peak["metrics"]["peak_pressure_pa"], rec["peak_pressure_pa"],
        "{rec}"
    );
    // Rows share points: 57 kg extend at 15 % soft oil and low friction brakes latest for most.
    assert!(
        rows.iter()
            .filter(|r| r["braking_time_at"] == v["envelope"]["worst"]["at"])
            .count()
            >= 2
    );
    assert_eq!(v["alternatives"].as_array().map(Vec::len), Some(1));
}
