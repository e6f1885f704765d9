//! Converged metrics at the default settings: designs drawn uniformly from the
//! paper's box agree with the same runs at rtol 1e-10, and an ill-conditioned braking time is
//! flagged with both candidates.

use crate::box_designs;
use crate::common;

use advisor::metrics::{Metrics, Warning, STOP_SPEED_MARGIN};
use advisor::problem::{Physics, Problem};
use advisor::simulate::{simulate, Options};
use box_designs::{designs, errors, Design, REFERENCE_RTOL, SEED};
use rayon::prelude::*;

/// Designs per physics.
const DESIGNS: usize = 120;

/// Converged metrics: braking time within 0.1 % on at least 99 % of the designs and within 1 %
/// on all (a flagged design counts with the closer of its two candidates); peak pressure and
/// steady speed within 0.01 %; stopping distance within 0.1 %. Minimum pressure within
/// 0.01 % of max(|p_min|, 0.1 MPa): a minimum near zero gauge (a ramp spool that barely lets
/// the suction side dip) has no relative accuracy to speak of, so its error is taken relative
/// to the cavitation margin it is compared with (0.1 MPa), i.e. within 10 Pa.
fn check(physics: Physics) {
    let set = designs(DESIGNS, SEED);
    let runs: Vec<(Design, Option<Metrics>, Option<Metrics>)> = set
        .par_iter()
        .map(|d| {
            (
                *d,
                box_designs::metrics(&d.problem(physics, None)),
                box_designs::metrics(&d.problem(physics, Some(REFERENCE_RTOL))),
            )
        })
        .collect();
    let (mut over, mut flagged) = (Vec::new(), 0);
    for (d, run, reference) in &runs {
        let (Some(m), Some(r)) = (run, reference) else {
            panic!("{physics:?} {}: a run failed", d.flags());
        };
        let e = errors(m, r);
        flagged += usize::from(m.braking_time_alternative_s.is_some());
        let min_scale = r.min_pressure_pa.abs().max(0.1e6);
        let e_min = (m.min_pressure_pa - r.min_pressure_pa).abs() / min_scale;
        let what = format!(
            "{physics:?} {}: braking {:.6} s (alternative {:?}) vs {:.6} s",
            d.flags(),
            m.braking_time_s,
            m.braking_time_alternative_s,
            r.braking_time_s
        );
        assert!(
            e.braking_time < 1e-2,
            "{what}: error {:.2e}",
            e.braking_time
        );
        if e.braking_time > 1e-3 {
            over.push(what.clone());
        }
        assert!(
            e.peak_pressure < 1e-4,
            "{what}: peak {:.2e}",
            e.peak_pressure
        );
        assert!(
            e.steady_speed < 1e-4,
            "{what}: speed {:.2e}",
            e.steady_speed
        );
        assert!(
            e.stopping_distance < 1e-3,
            "{what}: distance {:.2e}",
            e.stopping_distance
        );
        assert!(
            e_min < 1e-4,
            "{what}: min pressure {} vs {} Pa",
            m.min_pressure_pa,
            r.min_pressure_pa
        );
    }
    eprintln!(
        "{physics:?}: {} designs, {} flagged, {} over 0.1 %: {over:#?}",
        runs.len(),
        flagged,
        over.len()
    );
    assert!(
        over.len() * 100 <= runs.len(),
        "{physics:?}: braking time off by more than 0.1 % on {} of {} designs: {over:#?}",
        over.len(),
        runs.len()
    );
}

#[test]
fn default_settings_agree_with_rtol_1e10_paper_physics() {
    check(Physics::Paper);
}

#[test]
fn default_settings_agree_with_rtol_1e10_realistic_physics() {
    check(Physics::Realistic);
}

/// A design whose late swing peaks at 0.9994 mm/s in the converged run.
const SWING_FLAGS: [&str; 6] = [
    "--mass",
    "38.727kg",
    "--opening",
    "0.1308mm",
    "--response-time",
    "26.405ms",
];

fn swing_problem() -> Problem {
    let mut p = Problem::default();
    for pair in SWING_FLAGS.chunks(2) {
        let name = pair[0].trim_start_matches("--").replace('-', "_");
        p.set_text(&name, pair[1]).expect("valid");
    }
    p
}

#[test]
fn swing_next_to_the_stop_speed_is_flagged_with_both_candidates() {
    for rtol in [1e-6, 1e-10] {
        let mut p = swing_problem();
        p.set_value("rtol", Some(rtol)).unwrap();
        let sim = simulate(&p, &Options::default()).unwrap();
        let m = sim.metrics;
        let alt = m
            .braking_time_alternative_s
            .unwrap_or_else(|| panic!("rtol {rtol}: not flagged: {:?}", sim.warnings));
        // Converged: 0.0394 s, and 0.0428 s had the swing (one period of the ~290 rad/s
        // pressure–mass oscillation later) counted. At rtol 1e-6 the swing's peak is within the
        // velocity tolerance (1e-6 m/s) of v_stop, so which candidate is the braking time is
        // not decided there: both are reported.
        let (first, second) = if rtol == 1e-10 {
            (m.braking_time_s, alt)
        } else {
            (m.braking_time_s.min(alt), m.braking_time_s.max(alt))
        };
        assert!((first - 0.0394).abs() < 2e-4, "{}", m.braking_time_s);
        assert!((second - 0.0428).abs() < 3e-4, "{alt}");
        let w = sim
            .warnings
            .iter()
            .find_map(|w| match w {
                Warning::BrakingTimeIllConditioned { swing_peak_m_s, .. } => {
                    Some((w.to_string(), *swing_peak_m_s))
                }
                _ => None,
            })
            .expect("the warning");
        let (text, peak) = w;
        assert!(
            (peak / p.params.stop_speed - 1.0).abs() <= STOP_SPEED_MARGIN
                && (peak < 1e-3 || rtol > 1e-10),
            "{peak}"
        );
        for needle in [
            "braking time",
            "stop speed",
            &format!("{:.4} s", m.braking_time_s),
            &format!("{alt:.4} s"),
        ] {
            assert!(text.contains(needle), "'{needle}' missing in: {text}");
        }
    }
    // A design far from the threshold is not flagged.
    let sim = simulate(&Problem::default(), &Options::default()).unwrap();
    assert_eq!(sim.metrics.braking_time_alternative_s, None);
    assert!(!sim
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::BrakingTimeIllConditioned { .. })));
}

#[test]
fn flag_reaches_every_output_format() {
    let mut args = vec!["simulate"];
    args.extend(SWING_FLAGS);
    let json = common::json_of(&[&args[..], &["--format", "json"]].concat());
    let alt = json["metrics"]["braking_time_alternative_s"]
        .as_f64()
        .expect("a number");
    let braking = json["metrics"]["braking_time_s"].as_f64().unwrap();
    // Both candidates, in either order at the default rtol (see above).
    let (lo, hi) = (braking.min(alt), braking.max(alt));
    assert!(
        (lo - 0.0394).abs() < 2e-4 && (hi - 0.0428).abs() < 3e-4,
        "{braking} {alt}"
    );
    let warnings = json["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().any(|w| {
            let w = w.as_str().unwrap();
            w.contains("braking time") && w.contains("stop speed")
        }),
        "{warnings:?}"
    );
    // Not flagged: null.
    let plain = common::json_of(&["simulate", "--format", "json"]);
    assert!(plain["metrics"]["braking_time_alternative_s"].is_null());
    // Table.
    let out = common::advisor().args(&args).output().unwrap();
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("stop speed") && table.contains("0.0428 s") && table.contains("0.0394 s"),
        "{table}"
    );
    // Sweep rows: the column and the warning.
    let out = common::advisor()
        .args([
            "sweep",
            "--mass",
            "38.727kg",
            "--opening",
            "0.1308mm",
            "--response-time",
            "26.405ms,0ms",
        ])
        .output()
        .unwrap();
    let csv = String::from_utf8_lossy(&out.stdout);
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|&c| c == "braking_time_alternative_s")
        .expect("column");
    let rows: Vec<String> = lines.map(str::to_string).collect();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let recs: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(recs.len(), 2, "{rows:?}");
    assert!((recs[0][col].parse::<f64>().unwrap() - alt).abs() < 1e-9);
    assert!(recs[0][header.len() - 2].contains("stop speed"));
    assert_eq!(&recs[1][col], "", "{rows:?}");
}
