//! Numbers a designer rates a cylinder, a valve and a pump on: the peaks per chamber and the
//! rating pressure, the required flow and the pump's limit, the overrunning load and stick-slip,
//! against hand values.

use crate::common::{advisor, json_of};
use advisor::metrics::{PeakSource, Warning};
use advisor::problem::Problem;
use advisor::simulate::{simulate, Options, Simulation};
use std::f64::consts::PI;

fn with(pairs: &[(&str, &str)]) -> Problem {
    let mut p = Problem::default();
    for (k, v) in pairs {
        p.set_text(k, v).unwrap_or_else(|e| panic!("{k}={v}: {e}"));
    }
    p
}

fn run(p: &Problem) -> Simulation {
    simulate(p, &Options::default()).expect("run")
}

/// The flow gain `Cd·π·d·x_v·√(2/ρ)` of one open port of the paper's valve at opening `xv`.
fn port_gain(xv: f64) -> f64 {
    0.62 * PI * 0.016 * xv * (2.0f64 / 880.0).sqrt()
}

const S1: f64 = PI * 0.040 * 0.040 / 4.0;
const S2: f64 = PI * (0.040 * 0.040 - 0.025 * 0.025) / 4.0;

/// The retract case: the braking peak is the rod end's driving pressure at the falling
/// edge, `ps − (S2·v/k)²`, the same at every mass; the cap end, which the braking compresses,
/// has its own rise; the rating is the supply pressure at a stall.
#[test]
fn retract_names_the_cap_ends_braking_rise_apart_from_the_rod_ends_driving_pressure() {
    let k = port_gain(0.3761e-3);
    let mut driving = Vec::new();
    for mass in ["17kg", "37kg", "57kg"] {
        let p = with(&[
            ("mass", mass),
            ("opening", "0.3761mm"),
            ("response_time", "43.76ms"),
            ("direction", "retract"),
        ]);
        let m = run(&p).metrics;
        let v = m.switch_off_speed_m_s.abs();
        // Hand values at the falling edge: the valve's pressure drops at the steady flow.
        let p2 = 6.3e6 - (S2 * v / k).powi(2);
        let p1 = (S1 * v / k).powi(2);
        let (c1, c2) = (&m.chamber_1, &m.chamber_2);
        assert!(
            (c2.falling_edge_pressure_pa - p2).abs() < 2e-3 * p2,
            "{mass}: p2 at the edge {} vs {p2}",
            c2.falling_edge_pressure_pa
        );
        assert!(
            (c1.falling_edge_pressure_pa - p1).abs() < 5e-3 * p1,
            "{mass}: p1 at the edge {} vs {p1}",
            c1.falling_edge_pressure_pa
        );
        // The braking peak is the rod end's level at the falling edge: no rise.
        assert_eq!(m.peak_chamber, 2, "{mass}");
        assert_eq!(m.peak_source, PeakSource::Driving, "{mass}");
        assert_eq!(m.peak_pressure_pa, c2.falling_edge_pressure_pa, "{mass}");
        assert!(c2.braking_overpressure_pa < 0.01 * 6.3e6, "{mass}: {c2:?}");
        // The cap end rises above its level: a braking overpressure of its own, after the edge.
        assert!(c1.braking_overpressure_pa > 0.3e6, "{mass}: {c1:?}");
        assert_eq!(c1.peak_source, PeakSource::Braking, "{mass}");
        assert!(c1.braking_peak_time_s > m.switch_off_time_s);
        assert_eq!(
            c1.braking_overpressure_pa,
            c1.braking_peak_pa - c1.falling_edge_pressure_pa
        );
        // The rod end sees the supply at every stall: that is the rating.
        assert_eq!(c2.stall_pressure_pa, 6.3e6);
        assert_eq!(c1.stall_pressure_pa, 0.0);
        assert_eq!(m.rating_pressure_pa, 6.3e6, "{mass}");
        assert_eq!((m.rating_chamber, m.rating_source), (2, PeakSource::Stall));
        driving.push(m.peak_pressure_pa);
    }
    // The same driving pressure at every mass (the 5.386 MPa), to 0.1 %.
    let (lo, hi) = driving
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi - lo < 1e-3 * hi, "{driving:?}");
    assert!((hi - 5.386e6).abs() < 0.005e6, "{driving:?}");
    // The table names both, each chamber on its line.
    let out = advisor()
        .args([
            "simulate",
            "--mass",
            "37",
            "--opening",
            "0.3761mm",
            "--response-time",
            "43.76ms",
            "--direction",
            "retract",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let line = |label: &str| {
        text.lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("no {label} line in\n{text}"))
            .to_string()
    };
    assert!(
        line("peak pressure").contains("the driving pressure at the falling edge"),
        "{text}"
    );
    let cap = line("cap end (1)");
    assert!(
        cap.contains("braking +") && cap.contains("peak from braking overpressure"),
        "{cap}"
    );
    let rod = line("rod end (2)");
    assert!(
        rod.contains("braking none") && rod.contains("stall 6.300 MPa (supply)"),
        "{rod}"
    );
    assert!(
        line("rating pressure").contains("6.300 MPa (rod end (2), the supply pressure at a stall)"),
        "{text}"
    );
}

/// Extending, the braking peak is a rise in the rod end; the cycle's highest pressure is that
/// peak where it exceeds the supply, else the supply at a stall.
#[test]
fn extend_peaks_are_braking_rises_and_the_rating_takes_the_higher_of_peak_and_supply() {
    let m = run(&with(&[("mass", "47kg"), ("opening", "0.42mm")])).metrics;
    assert_eq!((m.peak_chamber, m.peak_source), (2, PeakSource::Braking));
    let c2 = &m.chamber_2;
    assert_eq!(c2.braking_peak_pa, m.peak_pressure_pa);
    assert_eq!(m.rating_pressure_pa, m.peak_pressure_pa);
    assert_eq!(
        (m.rating_chamber, m.rating_source),
        (2, PeakSource::Braking)
    );
    // The cap end's stall level is the supply.
    assert_eq!(m.chamber_1.stall_pressure_pa, 6.3e6);
    // A slow-closing spool: the braking peak falls below the supply, the rating does not.
    let m = run(&with(&[
        ("mass", "47kg"),
        ("opening", "0.42mm"),
        ("response_time", "35ms"),
    ]))
    .metrics;
    assert!(m.peak_pressure_pa < 6.3e6, "{}", m.peak_pressure_pa);
    assert_eq!(m.rating_pressure_pa, 6.3e6);
    assert_eq!((m.rating_chamber, m.rating_source), (1, PeakSource::Stall));
    // Every chamber's highest is its cycle peak or its stall level, the rating the higher one.
    for c in [&m.chamber_1, &m.chamber_2] {
        assert!(c.cycle_peak_pa >= c.braking_peak_pa);
        assert!(m.rating_pressure_pa >= c.highest_pa());
    }
}

/// The required flow is the driving chamber's area times the steady speed: 76.5 L/min at the
/// paper's 47 kg / 0.42 mm point (1.0152 m/s × π/4·(40 mm)²).
#[test]
fn the_required_flow_is_the_feed_area_times_the_steady_speed() {
    let m = run(&with(&[("mass", "47kg"), ("opening", "0.42mm")])).metrics;
    let lpm = m.required_flow_m3_s * 6e4;
    assert!((lpm - 76.5).abs() < 0.01 * 76.5, "{lpm} L/min");
    assert!((m.required_flow_m3_s - S1 * m.steady_speed_m_s).abs() < 1e-12);
    // Retracting, the rod end is fed.
    let m = run(&with(&[("opening", "0.32mm"), ("direction", "retract")])).metrics;
    assert!((m.required_flow_m3_s - S2 * m.steady_speed_m_s.abs()).abs() < 1e-12);
}

/// A pump flow below what the valve draws limits the speed to `Q_p/S1` and says so; one above
/// it changes nothing.
#[test]
fn a_pump_flow_limit_sets_the_speed_and_warns() {
    let base = [("mass", "47kg"), ("opening", "0.42mm")];
    let free = run(&with(&base));
    let big = run(&with(&[base[0], base[1], ("pump_flow", "100l/min")]));
    assert!(
        (big.metrics.steady_speed_m_s - free.metrics.steady_speed_m_s).abs()
            < 1e-4 * free.metrics.steady_speed_m_s
    );
    assert!(!big
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::FlowLimited { .. })));
    let lim = run(&with(&[base[0], base[1], ("pump_flow", "60l/min")]));
    let qp = 60e-3 / 60.0;
    let v = lim.metrics.steady_speed_m_s;
    assert!((v - qp / S1).abs() < 2e-3 * qp / S1, "{v} vs {}", qp / S1);
    let w = lim
        .warnings
        .iter()
        .find(|w| matches!(w, Warning::FlowLimited { .. }))
        .expect("flow-limited");
    assert!(w.to_string().contains("60.0 L/min"), "{w}");
    // The slower rod brakes lower.
    assert!(lim.metrics.peak_pressure_pa < free.metrics.peak_pressure_pa);
}

/// An overrunning load pulls the rod: the chamber the valve feeds sits at or below tank
/// pressure (at the vapour pressure with real oil) and the run says so.
#[test]
fn an_overrunning_load_is_named() {
    for physics in ["realistic", "paper"] {
        let sim = run(&with(&[
            ("physics", physics),
            ("mass", "200kg"),
            ("load_force", "-5000N"),
            ("opening", "0.32mm"),
        ]));
        let w = sim
            .warnings
            .iter()
            .find_map(|w| match w {
                Warning::OverrunningLoad {
                    chamber,
                    max_pressure_pa,
                } => Some((*chamber, *max_pressure_pa)),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{physics}: {:?}", sim.warnings));
        assert_eq!(w.0, 1);
        assert!(w.1 < 0.0, "{physics}: {}", w.1);
        if physics == "realistic" {
            assert!((w.1 + 0.1e6).abs() < 1e3, "at the vapour pressure: {}", w.1);
        }
    }
    // A load that opposes the motion is no overrunning load.
    let sim = run(&with(&[("mass", "200kg"), ("load_force", "2000N")]));
    assert!(!sim
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::OverrunningLoad { .. })));
}

/// The stick-slip case (realistic, 5 kg, 0.05 mm, 2 MPa: v between −0.003 and 0.147
/// m/s) is named as such, not as a pulse too short; a pulse that is too short still is.
#[test]
fn stick_slip_is_named_as_such() {
    let sim = run(&with(&[
        ("physics", "realistic"),
        ("mass", "5kg"),
        ("opening", "0.05mm"),
        ("pump_pressure", "2MPa"),
    ]));
    let (lo, hi, sticks) = sim
        .warnings
        .iter()
        .find_map(|w| match w {
            Warning::StickSlip {
                min_speed_m_s,
                max_speed_m_s,
                sticks,
            } => Some((*min_speed_m_s, *max_speed_m_s, *sticks)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{:?}", sim.warnings));
    assert!(lo < 0.01 && hi > 0.1, "{lo} {hi}");
    assert!(sticks >= 5, "{sticks}");
    assert!(!sim
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::PulseTooShort { .. })));
    // A steady run has none; a pulse of 15 ms is too short, not stick-slip.
    let steady = run(&with(&[("mass", "47kg"), ("opening", "0.42mm")]));
    assert!(steady
        .warnings
        .iter()
        .all(|w| !matches!(w, Warning::StickSlip { .. } | Warning::PulseTooShort { .. })));
    let short = run(&with(&[("pulse_off", "25ms")]));
    assert!(short
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::PulseTooShort { .. })));
    assert!(!short
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::StickSlip { .. })));
}

/// The per-chamber peaks are in the JSON under their names.
#[test]
fn the_json_names_every_chamber_peak() {
    let v = json_of(&[
        "simulate",
        "--mass",
        "47",
        "--opening",
        "0.42mm",
        "--format",
        "json",
    ]);
    let m = &v["metrics"];
    for k in [
        "rating_pressure_pa",
        "rating_chamber",
        "rating_source",
        "required_flow_m3_s",
    ] {
        assert!(!m[k].is_null(), "{k}");
    }
    for c in ["chamber_1", "chamber_2"] {
        for k in [
            "falling_edge_pressure_pa",
            "braking_peak_pa",
            "braking_peak_time_s",
            "braking_overpressure_pa",
            "cycle_peak_pa",
            "cycle_peak_time_s",
            "stall_pressure_pa",
            "peak_source",
        ] {
            assert!(!m[c][k].is_null(), "{c}.{k}");
        }
    }
    assert_eq!(m["rating_source"], "braking");
    for c in ["chamber_1", "chamber_2"] {
        let source = m[c]["peak_source"].as_str().unwrap();
        assert!(
            ["braking", "driving", "acceleration", "stall"].contains(&source),
            "{source}"
        );
    }
}
