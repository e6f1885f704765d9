//! Beyond the ideal liquid: cavitation, entrained air, end stops, leakage, relief
//! valves and the physics presets, against references and conservation laws.

use advisor::metrics::Warning;
use advisor::model::actuator::{Actuator, State, P1, P2, V, X, Z};
use advisor::problem::{Physics, Problem};
use advisor::simulate::{simulate, Options, SimError, Simulation};
use assert_cmd::Command;
use nalgebra::SMatrix;

fn with(pairs: &[(&str, &str)]) -> Problem {
    let mut p = Problem::default();
    for (k, v) in pairs {
        p.set_text(k, v).unwrap_or_else(|e| panic!("{k}={v}: {e}"));
    }
    p
}

fn run(p: &Problem) -> Simulation {
    simulate(p, &Options { keep_steps: true }).expect("run")
}

#[test]
fn clamp_at_zero_reproduces_hopsans_fig4_peak() {
    // Hopsan (chambers clamped at 0 Pa gauge) gives 14.27 MPa in the Fig. 4 case.
    let sim = run(&with(&[
        ("cavitation", "clamp"),
        ("vapour_pressure", "0MPa"),
    ]));
    let peak = sim.metrics.peak_pressure_pa;
    assert!((peak - 14.27e6).abs() < 0.015 * 14.27e6, "peak {peak}");
    assert!(sim.metrics.min_pressure_pa >= 0.0);
    // The ideal liquid's peak is ~9 % lower.
    let ideal = run(&Problem::default()).metrics.peak_pressure_pa;
    assert!(peak > 1.05 * ideal, "{peak} vs {ideal}");
}

/// With cavitation = vapour the liquid content `V·e^{ψ/E}` changes only by the inflow
/// `q·e^{p/E}` at the chamber pressure `p = max(ψ, p_f)` (kernel/src/model/liquid.rs): exact.
#[test]
fn vapour_cavitation_conserves_fluid_volume() {
    let p = with(&[("cavitation", "vapour")]);
    let sim = run(&p);
    let a = sim.actuator;
    let e = a.liquid.bulk_modulus_pa;
    let [m1, m2] = sim.integrate(|t, y| {
        let (p1, p2) = a.pressures(y);
        let fl = a.flows(sim.spool_position(t), p1, p2, y[X]);
        [fl.q1 * (p1 / e).exp(), fl.q2 * (p2 / e).exp()]
    });
    let (first, last) = (sim.steps.first().unwrap(), sim.steps.last().unwrap());
    let content = |y: &State| {
        let c = &a.cylinder;
        (
            c.volume_a(y[X]).0 * (y[P1] / e).exp(),
            c.volume_b(y[X]).0 * (y[P2] / e).exp(),
        )
    };
    let (a0, b0) = content(&first.y0);
    let (a1, b1) = content(&last.y1);
    let swept = a.cylinder.area_a_m2 * (last.y1[X] - first.y0[X]).abs();
    assert!(
        (m1 - (a1 - a0)).abs() < 1e-4 * swept,
        "chamber 1: {m1} vs {}",
        a1 - a0
    );
    assert!(
        (m2 - (b1 - b0)).abs() < 1e-4 * swept,
        "chamber 2: {m2} vs {}",
        b1 - b0
    );
    // Cavitation really happened (a void formed in chamber 1 during braking), and the pressure
    // never went below the floor.
    let max_void = sim
        .steps
        .iter()
        .map(|s| {
            a.liquid
                .void_volume(s.y1[P1], a.cylinder.volume_a(s.y1[X]).0)
        })
        .fold(0.0, f64::max);
    assert!(max_void > 1e-8, "void {max_void}");
    assert!(sim.metrics.min_pressure_pa >= -0.1e6 - 1.0);
    // The vapour void removes the cap end's pull-back: the peak rises.
    let ideal = run(&Problem::default()).metrics.peak_pressure_pa;
    assert!(sim.metrics.peak_pressure_pa > 1.05 * ideal);
}

#[test]
fn zero_air_fraction_is_exactly_constant_modulus() {
    let base = run(&Problem::default());
    let zero = run(&with(&[("air_fraction", "0"), ("polytropic_index", "1.1")]));
    assert_eq!(base.metrics, zero.metrics);
    assert_eq!(base.stats, zero.stats);
    // A little air makes the expanding (low-pressure) chamber soft, so, like cavitation, it
    // stops pulling the rod back: the rod-end peak rises, and comes later.
    let air = run(&with(&[("air_fraction", "0.01")])).metrics;
    assert!(
        air.peak_pressure_pa > 1.05 * base.metrics.peak_pressure_pa,
        "{}",
        air.peak_pressure_pa
    );
    assert!(air.peak_time_s > base.metrics.peak_time_s);
}

#[test]
fn end_stops_catch_a_run_into_the_end_without_chattering() {
    // 0.52 mm for 3 s reaches the extended end at ~0.34 s (an error without stops).
    let long = [("opening", "0.52mm"), ("pulse_off", "1s")];
    assert!(matches!(
        simulate(&with(&long), &Options::default()),
        Err(SimError::EndOfStroke { .. })
    ));
    let mut p = with(&long);
    p.set_text("end_stop_stiffness", "1e9 N/m").unwrap();
    p.set_text("end_stop_damping", "1e5 N*s/m").unwrap();
    let sim = run(&p);
    let contact = sim.metrics.end_contact_time_s.expect("contact recorded");
    assert!((contact - 0.34).abs() < 0.01, "contact at {contact}");
    assert!(sim
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::EndContact { .. })));
    // At rest against the stop: pressed in by the pump force over the stiffness.
    let last = sim.steps.last().unwrap().y1;
    let s1 = p.area_a();
    let squeeze = 6.3e6 * s1 / 1e9;
    assert!(
        last[X] > 0.8 && last[X] < 0.8 + 3.0 * squeeze,
        "x = {}",
        last[X]
    );
    // No chattering: few separations from the stop, and no step-size collapse.
    let mut bounces = 0;
    let mut inside = false;
    for s in &sim.steps {
        let now = s.y1[X] > 0.8;
        if inside && !now {
            bounces += 1;
        }
        inside = now;
    }
    assert!(bounces <= 5, "{bounces} separations");
    assert!(sim.stats.steps < 20_000, "{:?}", sim.stats);
}

#[test]
fn relief_valves_cap_the_braking_peak() {
    let sim = run(&with(&[
        ("relief_pressure", "8MPa"),
        ("relief_gain", "3e-10"),
    ]));
    // The rod-end peak is limited to about the cracking difference above the other chamber.
    assert!(
        sim.metrics.peak_pressure_pa < 10e6,
        "{}",
        sim.metrics.peak_pressure_pa
    );
    assert!(sim.metrics.peak_pressure_pa > 7e6);
}

#[test]
fn leakage_slows_the_rod_and_cushions_soften_the_end() {
    let base = run(&Problem::default()).metrics.steady_speed_m_s;
    let leaky = run(&with(&[("piston_leakage", "2e-11")]))
        .metrics
        .steady_speed_m_s;
    // Leakage q = k·(p1 − p2) ≈ 2e-11·0.3 MPa ≈ 6e-6 m³/s bypasses the piston: ~0.5 % slower.
    assert!(leaky < base && leaky > 0.98 * base, "{leaky} vs {base}");
    let valve = run(&with(&[("valve_leakage", "1e-12")])).metrics;
    assert!(valve.braking_time_s > 0.0);
    // A cushion over the last 50 mm, with end stops, slows a run into the end before contact.
    let long = [
        ("opening", "0.52mm"),
        ("pulse_off", "1s"),
        ("end_stop_stiffness", "1e9 N/m"),
    ];
    let mut cushioned = with(&long);
    cushioned.set_text("cushion_length", "50mm").unwrap();
    cushioned.set_text("cushion_area", "2mm2").unwrap();
    cushioned.set_text("dead_volume_b", "5cm3").unwrap();
    let hard = run(&with(&long));
    let soft = run(&cushioned);
    let impact = |s: &Simulation| {
        let t = s.metrics.end_contact_time_s.unwrap();
        s.state_at(t).unwrap()[V]
    };
    assert!(
        impact(&soft) < 0.5 * impact(&hard),
        "impact speeds {} {}",
        impact(&soft),
        impact(&hard)
    );
}

/// Analytic Jacobian with every extension switched on, against central differences.
#[test]
fn extended_jacobian_matches_finite_differences() {
    let mut p = with(&[
        ("cavitation", "vapour"),
        ("air_fraction", "0.01"),
        ("piston_leakage", "1e-11"),
        ("valve_leakage", "1e-12"),
        ("relief_pressure", "5MPa"),
        ("end_stop_stiffness", "1e9 N/m"),
        ("end_stop_damping", "1e5 N*s/m"),
        ("cushion_length", "50mm"),
        ("throttle_b", "8mm2"),
        // At the bend of the pump's bound in state 0 (the valve draws 59 L/min there).
        ("pump_flow", "59l/min"),
        // A rigid pipe on A, a hose (its wall's compliance) on B.
        ("line_a_length", "1.5m"),
        ("line_a_diameter", "10mm"),
        ("line_b_length", "2m"),
        ("line_b_diameter", "12.7mm"),
        ("line_b_modulus", "400MPa"),
    ]);
    p.apply_physics(Physics::Paper);
    p.set_text("cavitation", "vapour").unwrap();
    p.set_text("air_fraction", "0.01").unwrap();
    p.set_text("end_stop_stiffness", "1e9 N/m").unwrap();
    p.set_text("end_stop_damping", "1e5 N*s/m").unwrap();
    let a = Actuator::of(&p);
    let states = [
        (3.2e-4, State::new(0.78, 0.6, 2e6, 9e6, 3e-7)), // cushion engaged (outlet B), relief open
        (-3.2e-4, State::new(0.02, -0.4, -3e6, 4e6, -2e-7)), // retract into the cap-end cushion, void in 1
        (0.0, State::new(0.801, 0.2, 1e7, 2e6, 5e-7)),       // in contact with the stop
        (0.0, State::new(0.4, -0.05, 5e5, -1e6, 1e-7)),      // void in chamber 2
    ];
    for (k, (xv, y)) in states.iter().enumerate() {
        let j = a.jacobian_at(*xv, y);
        let steps = [1e-9, 1e-6, 1.0, 1.0, 1e-12];
        let mut fd = SMatrix::<f64, 5, 5>::zeros();
        for c in 0..5 {
            let (mut yp, mut ym) = (*y, *y);
            yp[c] += steps[c];
            ym[c] -= steps[c];
            let d = (a.rhs_at(*xv, &yp) - a.rhs_at(*xv, &ym)) / (2.0 * steps[c]);
            fd.set_column(c, &d);
        }
        for r in 0..5 {
            for c in 0..5 {
                let (an, num) = (j[(r, c)], fd[(r, c)]);
                let scale = an.abs().max(num.abs());
                let row_scale = j.row(r).abs().max().max(fd.row(r).abs().max());
                assert!(
                    (an - num).abs() <= 1e-4 * scale + 1e-7 * row_scale,
                    "state {k}, J[{r},{c}]: analytic {an:e}, finite difference {num:e}"
                );
            }
        }
    }
    let _ = (P2, Z);
}

#[test]
fn every_output_names_the_physics_and_paper_runs_warn_with_the_realistic_peak() {
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args(["simulate", "--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["physics"]["preset"], "paper");
    let w = v["warnings"].as_array().unwrap();
    let realistic = w
        .iter()
        .find_map(|w| {
            w.as_str()
                .filter(|s| s.starts_with("with realistic physics"))
        })
        .expect("warning");
    assert!(
        realistic.contains("MPa") && realistic.contains('%'),
        "{realistic}"
    );
    let out = Command::cargo_bin("advisor")
        .unwrap()
        .args(["simulate", "--physics", "realistic", "--format", "json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["physics"]["preset"], "realistic");
    assert_eq!(v["physics"]["cavitation"], "vapour");
    assert!(v["metrics"]["min_pressure_pa"].as_f64().unwrap() >= -0.1e6 - 1.0);
    let table = Command::cargo_bin("advisor")
        .unwrap()
        .args(["simulate", "--physics", "realistic"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&table.stdout).contains("physics: realistic"));
}

#[test]
fn the_librarys_warnings_name_settings_not_flags() {
    // The realistic-peak warning of the Fig. 4 case, as an embedder sees it.
    let p = Problem::default();
    let sim = run(&p);
    let w = advisor::simulate::realistic_comparison(&p, &sim).expect("below the vapour pressure");
    assert!(matches!(
        w,
        Warning::RealisticPeak {
            realistic_peak_pa: Some(_),
            ..
        }
    ));
    let text = w.to_string();
    assert!(
        text.ends_with("design against that with physics = realistic"),
        "{text}"
    );
    assert!(!text.contains("--"), "{text}");
    // Its numbers are named, and so are the preset's.
    assert!(
        text.contains("vapour cavitation at -0.1 MPa, 0.5 % air"),
        "{text}"
    );
    let all = sim.warnings.iter().map(ToString::to_string);
    assert!(all.into_iter().all(|t| !t.contains("--")));
}

/// Work–energy consistency with cavitation, air and end stops: the kinetic energy the rod
/// gains equals the work of the actual chamber pressures (not the states below the floor), the
/// load, friction and the stops.
#[test]
fn realistic_physics_is_energy_consistent() {
    let mut p = Problem::default();
    p.apply_physics(Physics::Realistic);
    p.set_text("load_force", "300N").unwrap();
    let sim = run(&p);
    let a = sim.actuator;
    let (s1, s2) = (a.cylinder.area_a_m2, a.cylinder.area_b_m2);
    let [work, scale] = sim.integrate(|_, y| {
        let (p1, p2) = a.pressures(y);
        let fr = a.friction_force(y);
        let force = p1 * s1 - p2 * s2 - a.load_n - fr;
        [force * y[V], (force * y[V]).abs()]
    });
    let (first, last) = (sim.steps.first().unwrap(), sim.steps.last().unwrap());
    let dke = 0.5 * a.mass_kg * (last.y1[V].powi(2) - first.y0[V].powi(2));
    assert!(
        (work - dke).abs() < 1e-4 * scale,
        "work {work} J, ΔKE {dke} J, scale {scale} J"
    );
    // With the floor the pressures the force sees never go below it.
    assert!(sim
        .steps
        .iter()
        .all(|s| a.pressures(&s.y1).0 >= -0.1e6 && a.pressures(&s.y1).1 >= -0.1e6));
}
