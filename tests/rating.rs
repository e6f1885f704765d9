//! Numbers a designer rates a cylinder, a valve and a pump on: the peaks per chamber and the
//! rating pressure, the required flow and the pump's limit, the overrunning load and stick-slip,
//! against hand values.

use crate::common::{advisor, json_of, note_of, notes_of};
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

/// Whether a warning of the run is one `f` picks.
fn warned(sim: &Simulation, f: impl Fn(&Warning) -> bool) -> bool {
    sim.warnings.iter().any(f)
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

/// Retracting 17–57 kg at 0.3761 mm and 43.76 ms, the braking peak is the rod end's driving
/// pressure at the falling edge, `ps − (S2·v/k)²`, the same at every mass; the cap end, which
/// the braking compresses, has its own rise; the rating is the supply pressure at a stall.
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
    // The same driving pressure at every mass (5.386 MPa), to 0.1 %.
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
    assert!(!warned(&big, |w| matches!(w, Warning::FlowLimited { .. })));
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
    assert!(!warned(&sim, |w| matches!(
        w,
        Warning::OverrunningLoad { .. }
    )));
}

/// A stick-slip case (realistic, 5 kg, 0.05 mm, 2 MPa: v between −0.003 and 0.147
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
    assert!(!warned(&sim, |w| matches!(
        w,
        Warning::PulseTooShort { .. }
    )));
    // A steady run has none; a pulse of 15 ms is too short, not stick-slip.
    let steady = run(&with(&[("mass", "47kg"), ("opening", "0.42mm")]));
    assert!(!warned(&steady, |w| matches!(
        w,
        Warning::StickSlip { .. } | Warning::PulseTooShort { .. }
    )));
    let short = run(&with(&[("pulse_off", "25ms")]));
    assert!(warned(&short, |w| matches!(
        w,
        Warning::PulseTooShort { .. }
    )));
    assert!(!warned(&short, |w| matches!(w, Warning::StickSlip { .. })));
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

/// The settling time is the last instant the rod is outside the band around its rest position,
/// read off the dense output by hand; on a case with soft bristles the velocity threshold is
/// crossed long after the rod is in position (the braking time more than twice the settling
/// time).
#[test]
fn the_settling_time_is_when_the_rod_stays_in_its_band() {
    let p = with(&[
        ("mass", "57kg"),
        ("opening", "0.12mm"),
        ("response_time", "20ms"),
        ("bristle_stiffness", "1e6"),
    ]);
    let sim = simulate(&p, &Options { keep_steps: true }).unwrap();
    let m = sim.metrics;
    assert_eq!(m.settle_band_m, 0.05e-3, "a tenth of the 0.5 mm tolerance");
    assert!(
        m.braking_time_s > 2.0 * m.settling_time_s,
        "braking {} settling {}",
        m.braking_time_s,
        m.settling_time_s
    );
    // By hand on the dense output: inside the band from the settling instant on, outside just
    // before it.
    let rest = m.final_position_m;
    let t_settle = m.switch_off_time_s + m.settling_time_s;
    let end = sim.end_time_s;
    let n = 20_000;
    for k in 0..=n {
        let t = t_settle + 1e-9 + (end - t_settle - 2e-9) * k as f64 / n as f64;
        let x = sim.state_at(t).unwrap()[advisor::model::actuator::X];
        assert!(
            (x - rest).abs() <= m.settle_band_m * (1.0 + 1e-9),
            "t = {t}: {x} vs {rest}"
        );
    }
    let before = sim.state_at(t_settle - 1e-5).unwrap()[advisor::model::actuator::X];
    assert!(
        (before - rest).abs() > m.settle_band_m,
        "{before} vs {rest}"
    );
    // A wider band settles sooner; the band is an input.
    let mut q = p.clone();
    q.set_text("settle_band", "0.5mm").unwrap();
    let wide = run(&q).metrics;
    assert!(wide.settling_time_s < m.settling_time_s);
    assert_eq!(wide.braking_time_s, m.braking_time_s);
}

/// `--objective settling-time` minimises the settling time at the baseline's speed, and says so.
#[test]
fn the_settling_time_objective_minimises_the_settling_time() {
    let args = [
        "optimize",
        "--pmax",
        "20.63MPa",
        "--mass",
        "47",
        "--objective",
        "settling-time",
        "--free",
        "opening,response_time",
    ];
    let v = json_of(&[&args[..], &["--format", "json"]].concat());
    assert_eq!(v["objective"], "settling-time");
    assert_eq!(v["outcome"], "recommended");
    let m = &v["metrics"];
    let base = &v["baseline"]["metrics"];
    let settle = m["settling_time_s"].as_f64().unwrap();
    assert!(settle < base["settling_time_s"].as_f64().unwrap());
    assert!(m["steady_speed_m_s"].as_f64().unwrap() >= v["required_speed_m_s"].as_f64().unwrap());
    let out = advisor().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("goal: least settling time (into ±0.05 mm of the rest position)"),
        "{text}"
    );
    assert!(text.contains(&format!("-> {settle:.4} s")), "{text}");
}

/// Braking positions as a dimension of the duty: the design keeps pmax at the ends and the middle
/// of the range, re-simulated; the default answer says how its peak moves with the position.
#[test]
fn a_design_over_braking_positions_keeps_pmax_at_every_one() {
    let v = json_of(&[
        "optimize",
        "--pmax",
        "20.63MPa",
        "--mass",
        "47",
        "--switch-off-at",
        "200mm..700mm",
        "--format",
        "json",
    ]);
    assert_eq!(v["outcome"], "recommended");
    let d = &v["design"];
    let mut p = with(&[("mass", "47kg")]);
    p.params.opening = d["opening_m"].as_f64().unwrap();
    p.params.response_time = d["response_time_s"].as_f64().unwrap();
    p.params.throttle_a = d["throttle_a_m2"].as_f64();
    p.params.throttle_b = d["throttle_b_m2"].as_f64();
    for x in [0.2, 0.45, 0.7] {
        let mut q = p.clone();
        q.params.switch_off_position = Some(x);
        let m = run(&q).metrics;
        assert!(
            m.rating_pressure_pa <= 20.63e6,
            "{x}: {}",
            m.rating_pressure_pa
        );
        // It braked there, from a run-up of a quarter of the stroke (less near the cap end).
        let edge = m.final_position_m - m.stopping_distance_m;
        assert!((edge - x).abs() < 1e-6, "{edge} vs {x}");
    }
    // The baseline is set by the position nearest the end: 20.63 MPa at 700 mm.
    let positions: Vec<f64> = v["envelope"]["points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|pt| pt["role"] == "design")
        .map(|pt| pt["switch_off_position_m"].as_f64().unwrap())
        .collect();
    assert_eq!(positions.len(), 3);
    for (x, want) in positions.iter().zip([0.2, 0.45, 0.7]) {
        assert!((x - want).abs() < 1e-12, "{positions:?}");
    }
    // Each point's run is its own: it braked at the point's position (a cache that keyed runs
    // without the position answered every point with the first one's run).
    for pt in v["envelope"]["points"].as_array().unwrap() {
        let (x, m) = (
            pt["switch_off_position_m"].as_f64().unwrap(),
            &pt["metrics"],
        );
        let edge =
            m["final_position_m"].as_f64().unwrap() - m["stopping_distance_m"].as_f64().unwrap();
        assert!(
            (edge - x).abs() < 1e-5,
            "{} braked at {edge}, not {x}",
            pt["physics"]
        );
    }
    let notes = notes_of(&v);
    assert!(
        notes
            .iter()
            .any(|n| n.contains("highest braking peak at the envelope's braking positions")),
        "{notes:?}"
    );
    // The note's peaks are the braking chamber's, which rise towards the end of the stroke (the
    // driving pressure at the falling edge is the same at every position).
    let span = notes
        .iter()
        .find(|n| n.contains("highest braking peak at the envelope's braking positions"))
        .unwrap();
    let mpa: Vec<f64> = span
        .split(" MPa at ")
        .filter_map(|a| a.rsplit(' ').next()?.parse().ok())
        .collect();
    assert_eq!(mpa.len(), 3, "{span}");
    assert!(mpa[0] < mpa[1] && mpa[1] < mpa[2], "{span}");
}

/// Without braking positions the answer keeps the paper's scenario and says with a number how
/// the peak moves with the braking position, and which range to check.
#[test]
fn the_paper_scenario_says_how_the_peak_moves_with_the_braking_position() {
    let v = json_of(&[
        "simulate",
        "--mass",
        "47",
        "--opening",
        "0.42mm",
        "--format",
        "json",
    ]);
    let pos = &v["duty"]["position"];
    let x = pos["braking_position_m"].as_f64().unwrap();
    assert!((x - 0.598).abs() < 1e-3, "{x}");
    let nearer = pos["nearer"]["metrics"]["peak_pressure_pa"]
        .as_f64()
        .unwrap();
    let farther = pos["farther"]["metrics"]["peak_pressure_pa"]
        .as_f64()
        .unwrap();
    // As runs started at 550 mm and 250 mm give them: 46.0 MPa and 13.5 MPa.
    assert!((nearer - 46.0e6).abs() < 0.02 * 46.0e6, "{nearer}");
    assert!((farther - 13.5e6).abs() < 0.02 * 13.5e6, "{farther}");
    let note = note_of(&v, |n| n.starts_with("the braking position sets the peak"));
    assert!(
        note.contains("150 mm nearer the end (748.3 mm) it is 46.0"),
        "{note}"
    );
    assert!(
        note.contains("switch_off_position = 200mm..700mm"),
        "{note}"
    );
}

/// The lines' oil softens the trapped oil: the braking peak of 47 kg at 0.42 mm (instant valve)
/// against the hand estimate of an undamped mass on the two oil springs,
/// `k = E·(S1²/V1 + S2²/V2)`, `Δp2 = E·S2·δ/V2` with `δ = v·√(m/k)`, where each chamber's volume
/// gains the line's oil at the oil's modulus, `V_l·E/E_l`; the no-line run gets the note.
#[test]
fn lines_lower_the_peak_as_the_trapped_oil_stiffness_says() {
    let e = 1.74e9;
    let estimate = |m: &advisor::metrics::Metrics, extra_m3: f64| {
        let edge = m.final_position_m - m.stopping_distance_m;
        let (v1, v2) = (S1 * edge + extra_m3, S2 * (0.8 - edge) + extra_m3);
        let k = e * (S1 * S1 / v1 + S2 * S2 / v2);
        let delta = m.switch_off_speed_m_s * (47.0 / k).sqrt();
        m.chamber_2.falling_edge_pressure_pa + e * S2 * delta / v2
    };
    let base = [("mass", "47kg"), ("opening", "0.42mm")];
    let none = run(&with(&base)).metrics;
    assert!((none.peak_pressure_pa - 20.6e6).abs() < 0.1e6);
    assert!((estimate(&none, 0.0) - none.peak_pressure_pa).abs() < 0.05 * none.peak_pressure_pa);
    let bore = PI * 0.0127 * 0.0127 / 4.0 * 2.0;
    // 2 m of ½" rigid pipe per port (253 cm³): 250 cm³, 11.8 MPa.
    let pipe = [
        ("line_a_length", "2m"),
        ("line_a_diameter", "12.7mm"),
        ("line_b_length", "2m"),
        ("line_b_diameter", "12.7mm"),
    ];
    let m = run(&with(&[&base[..], &pipe[..]].concat())).metrics;
    assert!(
        (m.peak_pressure_pa - 11.8e6).abs() < 0.2e6,
        "{}",
        m.peak_pressure_pa
    );
    let hand = estimate(&m, bore);
    assert!(
        (hand - m.peak_pressure_pa).abs() < 0.05 * m.peak_pressure_pa,
        "{hand} vs {}",
        m.peak_pressure_pa
    );
    // The same hose at 400 MPa effective modulus: as stiff as 1100 cm³ of oil, 6.6 MPa.
    let hose = [
        &pipe[..],
        &[("line_a_modulus", "400MPa"), ("line_b_modulus", "400MPa")][..],
    ]
    .concat();
    let m = run(&with(&[&base[..], &hose[..]].concat())).metrics;
    assert!(
        (m.peak_pressure_pa - 6.6e6).abs() < 0.1e6,
        "{}",
        m.peak_pressure_pa
    );
    let hand = estimate(&m, bore * e / 400e6);
    assert!(
        (hand - m.peak_pressure_pa).abs() < 0.05 * m.peak_pressure_pa,
        "{hand} vs {}",
        m.peak_pressure_pa
    );
    // The line's volume is a dead volume: 253 cm³ of dead volume per side gives the pipe's peak.
    let dead = run(&with(&[
        base[0],
        base[1],
        ("dead_volume_a", &format!("{}m3", bore)),
        ("dead_volume_b", &format!("{}m3", bore)),
    ]))
    .metrics;
    let pipe_peak = run(&with(&[&base[..], &pipe[..]].concat()))
        .metrics
        .peak_pressure_pa;
    assert!((dead.peak_pressure_pa - pipe_peak).abs() < 1e-6 * pipe_peak);
    // Without any line the answer says what a typical one would do, with its numbers.
    let v = json_of(&[
        "simulate",
        "--mass",
        "47",
        "--opening",
        "0.42mm",
        "--format",
        "json",
    ]);
    let line = &v["duty"]["line"];
    let with_lines = line["with_lines"]["peak_pressure_pa"].as_f64().unwrap();
    assert!((with_lines - m.peak_pressure_pa).abs() < 1e-6 * with_lines);
    let note = note_of(&v, |n| n.starts_with("no line volume"));
    assert!(
        note.contains("would be 6.576 MPa instead of 20.64 MPa"),
        "{note}"
    );
    // With a line given, no such note.
    let mut args = vec![
        "simulate",
        "--mass",
        "47",
        "--opening",
        "0.42mm",
        "--format",
        "json",
    ];
    for s in ["line_b_length=1m", "line_b_diameter=10mm"] {
        args.extend(["--set", s]);
    }
    let v = json_of(&args);
    assert!(v["duty"]["line"].is_null());
}

/// Lines are inputs: `advisor params` lists them, a length needs its bore, a wall cannot stiffen
/// the oil, and a line whose wave round trip reaches the peak's rise says the lumped model
/// misses its waves.
#[test]
fn lines_are_parameters_with_their_limits() {
    let out = advisor().arg("params").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for name in [
        "line_a_length",
        "line_a_diameter",
        "line_a_modulus",
        "line_b_length",
        "line_b_diameter",
        "line_b_modulus",
    ] {
        assert!(text.contains(name), "{name}");
    }
    let e = Problem::default();
    let mut p = e.clone();
    p.set_text("line_a_length", "2m").unwrap();
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("line_a_diameter"));
    p.set_text("line_a_diameter", "12.7mm").unwrap();
    p.set_text("line_a_modulus", "3GPa").unwrap();
    assert!(p
        .validate()
        .unwrap_err()
        .to_string()
        .contains("cannot exceed"));
    // 10 m of hose at 400 MPa: c = √(400 MPa / 880 kg/m³) = 674 m/s, round trip 29.7 ms.
    let sim = run(&with(&[
        ("mass", "47kg"),
        ("opening", "0.42mm"),
        ("line_b_length", "10m"),
        ("line_b_diameter", "12.7mm"),
        ("line_b_modulus", "400MPa"),
    ]));
    let trip = sim
        .warnings
        .iter()
        .find_map(|w| match w {
            Warning::LineWaves {
                line: 2,
                round_trip_s,
                rise_time_s,
                ..
            } => Some((*round_trip_s, *rise_time_s)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{:?}", sim.warnings));
    assert!((trip.0 - 2.0 * 10.0 / (400e6f64 / 880.0).sqrt()).abs() < 1e-12);
    assert!(trip.0 >= trip.1);
    // Half a metre is lumped.
    let sim = run(&with(&[
        ("mass", "47kg"),
        ("opening", "0.42mm"),
        ("line_b_length", "0.5m"),
        ("line_b_diameter", "12.7mm"),
    ]));
    assert!(!warned(&sim, |w| matches!(w, Warning::LineWaves { .. })));
}

/// A valve's dead time delays the whole run: an instant valve 10 ms late brakes as the valve on
/// time with its command 10 ms later, the same peak and the braking time 10 ms longer (it counts
/// from the command's falling edge). A positive overlap delays the opening, not the closing: a
/// ramp over twice the opening in 20 ms (half of it overlap) meters in 10 ms, opens 10 ms after
/// the rising edge (the overlap's travel) and starts to close at the falling edge (the metering
/// edge is the first the spool crosses on its way back): the port of a 10 ms ramp commanded on
/// 10 ms later and off on time.
#[test]
fn dead_time_and_overlap_delay_the_opening_by_their_own_times() {
    let base = [("mass", "47kg"), ("opening", "0.42mm")];
    let close = |a: f64, b: f64, rel: f64| (a - b).abs() <= rel * b.abs().max(1e-12);
    // The dead time: the same run shifted in time.
    let on_time = run(&with(&[
        base[0],
        base[1],
        ("pulse_on", "20ms"),
        ("pulse_off", "220ms"),
    ]));
    let late = run(&with(&[base[0], base[1], ("valve_dead_time", "10ms")]));
    let (a, b) = (&on_time.metrics, &late.metrics);
    assert!(
        close(b.peak_pressure_pa, a.peak_pressure_pa, 1e-4),
        "{} vs {}",
        b.peak_pressure_pa,
        a.peak_pressure_pa
    );
    assert!(close(
        b.chamber_2.braking_peak_time_s,
        a.chamber_2.braking_peak_time_s,
        1e-5
    ));
    assert!(
        (b.braking_time_s - (a.braking_time_s + 0.010)).abs() < 2e-4,
        "{} vs {}",
        b.braking_time_s,
        a.braking_time_s
    );
    assert!(close(b.final_position_m, a.final_position_m, 1e-6));
    // The first segment with the port open starts 10 ms after the rising edge.
    let first_open = late
        .segments
        .iter()
        .find(|s| s.phase != advisor::model::valve::SpoolPhase::Closed)
        .unwrap();
    assert!((first_open.t_start - 0.020).abs() < 1e-12, "{first_open:?}");
    // The overlap: 20 ms over 0.42 mm of overlap and 0.42 mm of opening meters in 10 ms, after
    // 10 ms of travel through the overlap on the way out.
    let overlap = with(&[
        base[0],
        base[1],
        ("response_time", "20ms"),
        ("valve_overlap", "0.42mm"),
    ]);
    let dead = with(&[
        base[0],
        base[1],
        ("response_time", "10ms"),
        ("pulse_on", "20ms"),
    ]);
    use advisor::model::valve::SpoolLaw;
    assert!((SpoolLaw::of(&overlap).metering_time_s() - 0.010).abs() < 1e-15);
    assert!((SpoolLaw::of(&dead).metering_time_s() - 0.010).abs() < 1e-15);
    let (o, d) = (run(&overlap), run(&dead));
    for t in [0.015, 0.020, 0.025, 0.1, 0.21, 0.215, 0.220, 0.23] {
        let (xo, xd) = (o.spool_position(t), d.spool_position(t));
        assert!((xo - xd).abs() < 1e-12, "t = {t}: {xo} vs {xd}");
    }
    assert!(
        (o.spool_position(0.025) - 0.21e-3).abs() < 1e-12,
        "half open 15 ms after the edge"
    );
    assert!(close(
        o.metrics.peak_pressure_pa,
        d.metrics.peak_pressure_pa,
        1e-6
    ));
    assert!(close(
        o.metrics.braking_time_s,
        d.metrics.braking_time_s,
        1e-6
    ));
    // Without dead time and overlap the response time is the metering time (SPEC §1), and a
    // first-order spool's metering time is its 95 % time, (t_sp/3)·ln 20.
    let plain = with(&[base[0], base[1], ("response_time", "20ms")]);
    assert_eq!(SpoolLaw::of(&plain).metering_time_s(), 0.020);
    let mut fo = plain.clone();
    fo.set_text("response_model", "first-order").unwrap();
    let m = SpoolLaw::of(&fo).metering_time_s();
    assert!((m - 0.020 / 3.0 * 20f64.ln()).abs() < 1e-15, "{m}");
}

/// Every answer with a response time states the metering time it implies, the valve kind that
/// delivers it, and the other law's run at the same response time (a direct run of that law).
#[test]
fn a_response_time_comes_with_its_metering_time_and_valve_kind() {
    let sim = |extra: &[&str]| {
        let mut args = vec![
            "simulate",
            "--mass",
            "47",
            "--opening",
            "0.42mm",
            "--format",
            "json",
        ];
        args.extend_from_slice(extra);
        json_of(&args)
    };
    for (t_sp, kind) in [
        ("3ms", "on-off"),
        ("35ms", "soft-shift"),
        ("500ms", "proportional-ramp"),
    ] {
        let v = sim(&["--response-time", t_sp]);
        let valve = &v["duty"]["valve"];
        let t = valve["response_time_s"].as_f64().unwrap();
        assert_eq!(valve["metering_time_s"].as_f64().unwrap(), t, "{t_sp}");
        assert_eq!(valve["kind"], kind, "{t_sp}");
        assert_eq!(valve["other_model"], "first-order");
        let note = note_of(&v, |n| n.contains("spool meters the port over"));
        assert!(note.contains("valve_dead_time"), "{note}");
    }
    // The first-order run is the law's own run.
    let v = sim(&["--response-time", "35ms"]);
    let other = v["duty"]["valve"]["other"]["peak_pressure_pa"]
        .as_f64()
        .unwrap();
    let direct = sim(&["--response-time", "35ms", "--response-model", "first-order"]);
    assert_eq!(
        other,
        direct["metrics"]["peak_pressure_pa"].as_f64().unwrap()
    );
    // With an overlap the metering is the last part of the travel: 35 ms over 0.42 mm of
    // overlap and 0.42 mm of opening meters in 17.5 ms.
    let v = sim(&["--response-time", "35ms", "--set", "valve_overlap=0.42mm"]);
    let m = v["duty"]["valve"]["metering_time_s"].as_f64().unwrap();
    assert!((m - 0.0175).abs() < 1e-12, "{m}");
    // An instant valve has no metering to state.
    assert!(sim(&[])["duty"]["valve"].is_null());
    // The recommendation's response time, in optimize's notes.
    let out = advisor()
        .args([
            "optimize",
            "--pmax",
            "20.63MPa",
            "--mass",
            "47",
            "--free",
            "opening,response_time",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    let t_sp = text
        .lines()
        .find(|l| l.trim_start().starts_with("response time"))
        .and_then(|l| l.split_whitespace().nth(4).map(str::to_string))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        text.contains(&format!("ramp spool meters the port over {t_sp} ms")),
        "{t_sp}\n{text}"
    );
}
