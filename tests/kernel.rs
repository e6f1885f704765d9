//! Physics and numerics integration tests of the simulation kernel (SPEC §1–2).
//!
//! Every test compares the kernel with something it does not compute itself: a closed form
//! derived by hand, the paper's figures, an exact conservation identity of the model evaluated on
//! the dense output, finite differences, or an independent explicit integrator.

use advisor::metrics::Warning;
use advisor::model::actuator::{Actuator, State, P1, P2, V, X, Z};
use advisor::model::valve::SpoolPhase;
use advisor::problem::{Direction, Problem};
use advisor::simulate::{simulate, Options, SimError, Simulation};
use proptest::prelude::*;
use std::f64::consts::PI;

const KEEP: Options = Options { keep_steps: true };

fn run(p: &Problem) -> Simulation {
    simulate(p, &KEEP).expect("simulation failed")
}

fn fig4() -> Problem {
    Problem::default()
}

fn with(pairs: &[(&str, &str)]) -> Problem {
    let mut p = Problem::default();
    for (k, v) in pairs {
        p.set_text(k, v)
            .unwrap_or_else(|e| panic!("{k} = {v}: {e}"));
    }
    p
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------------------------
// 1. Steady speed against the closed form of the steady force balance
// ---------------------------------------------------------------------------------------------

/// Orifice gain `k = Cd·A·√(2/ρ)` of an area.
fn gain(p: &Problem, area: f64) -> f64 {
    p.params.flow_coefficient * area * (2.0 / p.params.density).sqrt()
}

/// Valve port in series with an optional throttle: `k = 1/√(1/kv² + 1/kt²)`.
fn line_gain(p: &Problem, throttle: Option<f64>) -> f64 {
    let kv = gain(p, PI * p.params.spool_diameter * p.params.opening);
    match throttle {
        None => kv,
        Some(a) => {
            let kt = gain(p, a);
            1.0 / (1.0 / (kv * kv) + 1.0 / (kt * kt)).sqrt()
        }
    }
}

/// Steady speed from the hand-derived quadratic (signed).
///
/// Steady state: dz/dt = 0, so `Fr = g(v)·sign(v) + σ2·v`, and constant pressures, so the flows
/// equal the displaced volumes. The Stribeck term `(Fs − Fc)·e^{−|v|/vs}` is at most
/// 440 N · e^{−0.3/0.025} = 440 · 6e-6 = 2.7e-3 N at the slowest speed tested (0.31 m/s), against
/// a driving force of ~7.9 kN: negligible (3e-7 relative), so `g = Fc`. The regularised orifice
/// law differs from the square root by a factor `(1 + Δp_t²/Δp²)^{-1/4} ≈ 1 − Δp_t²/(4Δp²)`; the
/// smallest steady Δp here is ~0.35 MPa (line B at 0.52 mm), i.e. 2e-6 relative: negligible too.
///
/// Extend (xv > 0, supply → 1, 2 → tank, v > 0):
///   `S1·v = kA·√(ps − p1)` → `p1 = ps − S1²v²/kA²`;  `S2·v = kB·√(p2 − pr)` → `p2 = pr + S2²v²/kB²`
///   `p1·S1 − p2·S2 = F + Fc + σ2·v`
///   → `(S1³/kA² + S2³/kB²)·v² + σ2·v − (ps·S1 − pr·S2 − F − Fc) = 0`.
/// Retract (xv < 0, supply → 2, 1 → tank, v = −u < 0, friction −Fc − σ2·u):
///   `S2·u = kB·√(ps − p2)`, `S1·u = kA·√(p1 − pr)`,  `p2·S2 − p1·S1 = Fc + σ2·u − F`
///   → `(S1³/kA² + S2³/kB²)·u² + σ2·u − (ps·S2 − pr·S1 + F − Fc) = 0`.
fn steady_speed_closed_form(p: &Problem) -> f64 {
    let (s1, s2) = (p.area_a(), p.area_b());
    let ka = line_gain(p, p.params.throttle_a);
    let kb = line_gain(p, p.params.throttle_b);
    let pr = &p.params;
    let a = s1.powi(3) / (ka * ka) + s2.powi(3) / (kb * kb);
    let b = pr.viscous_friction;
    let (c, sign) = match p.direction {
        Direction::Extend => (
            pr.pump_pressure * s1 - pr.tank_pressure * s2 - pr.load_force - pr.coulomb_friction,
            1.0,
        ),
        Direction::Retract => (
            pr.pump_pressure * s2 - pr.tank_pressure * s1 + pr.load_force - pr.coulomb_friction,
            -1.0,
        ),
    };
    sign * (-b + (b * b + 4.0 * a * c).sqrt()) / (2.0 * a)
}

#[test]
fn steady_speed_matches_closed_form_and_paper() {
    // Paper (read off its plots; SPEC §2 lists 0.311 / 0.792 / 1.015 / 1.228, and the paper's
    // 0.22 mm curve gives 0.557). Hand values of the quadratic at 0.32 mm:
    // k = 0.62·π·0.016·0.32e-3·√(2/880) = 4.755e-7, a = (S1³ + S2³)/k² = 2.4335e-9/2.261e-13
    // = 10763, c = 6.3e6·1.2566e-3 − 60 = 7856.8 → v = (−1395 + √(1395² + 4·10763·7856.8))/21526
    // = 0.7920 m/s. At 0.12 mm: a = 76549 → v = 0.3114 m/s.
    let cases = [
        (0.12e-3, 0.311),
        (0.22e-3, 0.557),
        (0.32e-3, 0.792),
        (0.42e-3, 1.015),
        (0.52e-3, 1.228),
    ];
    for (opening, paper) in cases {
        let mut p = fig4();
        p.set_value("opening", Some(opening)).unwrap();
        let v_cf = steady_speed_closed_form(&p);
        let sim = run(&p);
        let v = sim.metrics.steady_speed_m_s;
        eprintln!(
            "opening {opening:e}: sim {v:.6} closed {v_cf:.6} paper {paper} (rel {:.2e}, {:.2e})",
            rel(v, v_cf),
            rel(v, paper)
        );
        assert!(
            rel(v, v_cf) < 3e-3,
            "opening {opening}: simulated {v}, closed form {v_cf}"
        );
        assert!(
            rel(v, paper) < 3e-3,
            "opening {opening}: simulated {v}, paper {paper}"
        );
        assert!(
            rel(v_cf, paper) < 3e-3,
            "opening {opening}: closed form {v_cf}, paper {paper}"
        );
        assert!(
            !sim.warnings
                .iter()
                .any(|w| matches!(w, Warning::PulseTooShort { .. })),
            "{:?}",
            sim.warnings
        );
    }
    // Hand check of the formula itself at 0.32 mm and 0.12 mm (guards the helper).
    let mut p = fig4();
    assert!((steady_speed_closed_form(&p) - 0.7920).abs() < 2e-4);
    p.set_value("opening", Some(0.12e-3)).unwrap();
    assert!((steady_speed_closed_form(&p) - 0.3114).abs() < 2e-4);
}

#[test]
fn steady_speed_other_masses_and_loads() {
    // The steady speed does not depend on the mass; a load enters c.
    for (mass, load) in [("17kg", "0N"), ("57kg", "0N"), ("47kg", "1500N")] {
        let p = with(&[("mass", mass), ("load_force", load), ("opening", "0.42mm")]);
        let v_cf = steady_speed_closed_form(&p);
        let v = run(&p).metrics.steady_speed_m_s;
        eprintln!("mass {mass} load {load}: sim {v:.6} closed {v_cf:.6}");
        assert!(
            rel(v, v_cf) < 3e-3,
            "{mass} {load}: simulated {v}, closed form {v_cf}"
        );
    }
}

#[test]
fn steady_speed_with_throttles() {
    // Throttle B = 10 mm²: kt = 0.62·1e-5·√(2/880) = 2.9557e-7 against kv = 4.755e-7 at 0.32 mm:
    // kB² = 1/(1/kv² + 1/kt²) = 6.301e-14, a = S1³/kv² + S2³/kB² = 8777 + 7127 = 15904
    // → v = (−1395 + √(1395² + 4·15904·7856.8))/31808 = 0.6604 m/s.
    let p = with(&[("throttle_b", "10mm2")]);
    let v_cf = steady_speed_closed_form(&p);
    assert!((v_cf - 0.6604).abs() < 3e-4, "{v_cf}");
    let v = run(&p).metrics.steady_speed_m_s;
    eprintln!("throttle B: sim {v:.6} closed {v_cf:.6}");
    assert!(
        rel(v, v_cf) < 3e-3,
        "throttle B: simulated {v}, closed form {v_cf}"
    );
    // Both lines throttled.
    let p = with(&[
        ("throttle_a", "20mm2"),
        ("throttle_b", "12mm2"),
        ("opening", "0.42mm"),
    ]);
    let v_cf = steady_speed_closed_form(&p);
    let v = run(&p).metrics.steady_speed_m_s;
    eprintln!("throttle A+B: sim {v:.6} closed {v_cf:.6}");
    assert!(
        rel(v, v_cf) < 3e-3,
        "throttles A+B: simulated {v}, closed form {v_cf}"
    );
}

#[test]
fn steady_speed_retract() {
    // Retract at 0.32 mm: c = ps·S2 − Fc = 6.3e6·7.658e-4 − 60 = 4764.5, a = 10763 as extending
    // → u = (−1395 + √(1395² + 4·10763·4764.5))/21526 = 0.6037 m/s, v = −0.6037.
    let p = with(&[("direction", "retract")]);
    let v_cf = steady_speed_closed_form(&p);
    assert!((v_cf + 0.6037).abs() < 1e-3, "{v_cf}");
    let sim = run(&p);
    let v = sim.metrics.steady_speed_m_s;
    eprintln!("retract: sim {v:.6} closed {v_cf:.6}");
    assert!(v < 0.0);
    assert!(
        rel(v, v_cf) < 3e-3,
        "retract: simulated {v}, closed form {v_cf}"
    );
    // retract with a throttle in line B (now the supply line)
    let p = with(&[
        ("direction", "retract"),
        ("throttle_b", "10mm2"),
        ("opening", "0.52mm"),
    ]);
    let v_cf = steady_speed_closed_form(&p);
    let v = run(&p).metrics.steady_speed_m_s;
    eprintln!("retract+throttle B: sim {v:.6} closed {v_cf:.6}");
    assert!(
        rel(v, v_cf) < 3e-3,
        "retract + throttle B: simulated {v}, closed form {v_cf}"
    );
}

// ---------------------------------------------------------------------------------------------
// 2. The paper's Fig. 4 case
// ---------------------------------------------------------------------------------------------

#[test]
fn fig4_braking_time_and_peak() {
    let sim = run(&fig4());
    let m = &sim.metrics;
    eprintln!("fig4 {m:?}");
    // Paper Fig. 4: braking time 0.128 s, peak 12.99 MPa in chamber 2 (rod end: the rod keeps
    // moving out against the closed port B and compresses chamber 2).
    assert!(
        rel(m.braking_time_s, 0.128) < 0.03,
        "braking time {}",
        m.braking_time_s
    );
    assert!(
        rel(m.peak_pressure_pa, 12.99e6) < 0.03,
        "peak {}",
        m.peak_pressure_pa
    );
    assert_eq!(m.peak_chamber, 2);
    // The peak follows the falling edge within a quarter period of the pressure-mass
    // oscillation (ω ≈ √(E·S2²/(V2·m)) ≈ 400 rad/s → T/4 ≈ 4 ms).
    assert!(
        m.peak_time_s > 0.21 && m.peak_time_s < 0.22,
        "peak time {}",
        m.peak_time_s
    );
    // The model has no cavitation: the suction side falls to −6.7 MPa and the kernel warns
    // about it (SPEC §2); the run must not warn about anything else.
    assert!(m.min_pressure_pa < -0.1e6);
    assert!(
        sim.warnings
            .iter()
            .all(|w| matches!(w, Warning::Cavitation { .. })),
        "{:?}",
        sim.warnings
    );
}

fn volumes(a: &Actuator, x: f64) -> (f64, f64) {
    let c = &a.cylinder;
    (
        c.dead_volume_a_m3 + c.area_a_m2 * x,
        c.dead_volume_b_m3 + c.area_b_m2 * (c.stroke_m - x),
    )
}

// ---------------------------------------------------------------------------------------------
// 3. Fluid-mass balance
// ---------------------------------------------------------------------------------------------

/// With ρ(p) = ρ0·e^{p/E} (constant bulk modulus), the mass in a chamber is ρ0·V·e^{p/E} and
/// `d/dt[V·e^{p/E}] = V'·e^{p/E} + V·e^{p/E}·p'/E = e^{p/E}·(V' + (q − V')) = q·e^{p/E}`
/// using p' = E/V·(q − V'). This holds exactly for the model, whatever the flows, so the
/// integral of `q·e^{p/E}` over the run must equal the change of `V·e^{p/E}`.
fn check_fluid_balance(p: &Problem) {
    let sim = run(p);
    let a = sim.actuator;
    let e = a.liquid.bulk_modulus_pa;
    let [m1, m2] = sim.integrate(|t, y| {
        let fl = a.flows(sim.spool_position(t), y[P1], y[P2], y[X]);
        [fl.q1 * (y[P1] / e).exp(), fl.q2 * (y[P2] / e).exp()]
    });
    let first = sim.steps.first().unwrap();
    let last = sim.steps.last().unwrap();
    let (v1a, v2a) = volumes(&a, first.y0[X]);
    let (v1b, v2b) = volumes(&a, last.y1[X]);
    let d1 = v1b * (last.y1[P1] / e).exp() - v1a * (first.y0[P1] / e).exp();
    let d2 = v2b * (last.y1[P2] / e).exp() - v2a * (first.y0[P2] / e).exp();
    // Volume swept by the piston over the run.
    let swept = a.cylinder.area_a_m2 * (last.y1[X] - first.y0[X]).abs();
    eprintln!(
        "fluid balance: ∫q1 = {m1:.6e} Δ1 = {d1:.6e} (err {:.2e} of swept), ∫q2 = {m2:.6e} Δ2 = {d2:.6e} (err {:.2e})",
        (m1 - d1).abs() / swept,
        (m2 - d2).abs() / swept
    );
    assert!(swept > 1e-5);
    assert!(
        (m1 - d1).abs() < 1e-4 * swept,
        "chamber 1: ∫q·e^(p/E) = {m1}, Δ(V·e^(p/E)) = {d1}"
    );
    assert!(
        (m2 - d2).abs() < 1e-4 * swept,
        "chamber 2: ∫q·e^(p/E) = {m2}, Δ(V·e^(p/E)) = {d2}"
    );
}

#[test]
fn fluid_volume_balance_fig4() {
    check_fluid_balance(&fig4());
}

#[test]
fn fluid_volume_balance_retract_ramp_throttle_dead_volume() {
    check_fluid_balance(&with(&[
        ("direction", "retract"),
        ("response_time", "15ms"),
        ("throttle_a", "12mm2"),
        ("dead_volume_a", "20cm3"),
        ("dead_volume_b", "5cm3"),
        ("mass", "57kg"),
    ]));
    check_fluid_balance(&with(&[
        ("response_model", "first-order"),
        ("response_time", "20ms"),
        ("opening", "0.52mm"),
    ]));
}

// ---------------------------------------------------------------------------------------------
// 4. Energy balance
// ---------------------------------------------------------------------------------------------

/// Energy identity of the model. From p' = E/V·(q − V'):
///   d/dt[V·p²/(2E)] = V'·p²/(2E) + V·p·p'/E = V'·p²/(2E) + p·q − p·V'
/// so  p·q = d/dt[V·p²/(2E)] − V'·p²/(2E) + p·V'  for each chamber, with V1' = S1·v, V2' = −S2·v.
/// Summing, p1·V1' + p2·V2' = (p1·S1 − p2·S2)·v = m·v·v' + F·v + Fr·v (eq. 9) = d(KE)/dt + F·v + Fr·v:
///   ∫(p1 q1 + p2 q2) dt = ΔKE + Δ(V1 p1²/2E + V2 p2²/2E) − ∫(V1' p1² + V2' p2²)/(2E) dt
///                         + ∫Fr·v dt + ∫F·v dt.
fn check_energy(p: &Problem) {
    let sim = run(p);
    let a = sim.actuator;
    let e = a.liquid.bulk_modulus_pa;
    let (s1, s2) = (a.cylinder.area_a_m2, a.cylinder.area_b_m2);
    let [w_hyd, w_comp, w_fric, w_load] = sim.integrate(|t, y| {
        let fl = a.flows(sim.spool_position(t), y[P1], y[P2], y[X]);
        let v = y[V];
        [
            y[P1] * fl.q1 + y[P2] * fl.q2,
            (s1 * v * y[P1] * y[P1] - s2 * v * y[P2] * y[P2]) / (2.0 * e),
            a.friction_force(y) * v,
            a.load_n * v,
        ]
    });
    let first = sim.steps.first().unwrap();
    let last = sim.steps.last().unwrap();
    let stored = |y: &State| {
        let (v1, v2) = volumes(&a, y[X]);
        0.5 * a.mass_kg * y[V] * y[V] + (v1 * y[P1] * y[P1] + v2 * y[P2] * y[P2]) / (2.0 * e)
    };
    let rhs = stored(&last.y1) - stored(&first.y0) - w_comp + w_fric + w_load;
    eprintln!(
        "energy: W_hyd = {w_hyd:.6} J, rhs = {rhs:.6} J (rel {:.2e}); friction {w_fric:.4} J, compression {w_comp:.4e} J, ΔE {:.4e}",
        (w_hyd - rhs).abs() / w_hyd.abs(),
        stored(&last.y1) - stored(&first.y0)
    );
    assert!(w_hyd > 0.0);
    assert!(w_fric > 0.0, "friction must dissipate: {w_fric} J");
    assert!(
        (w_hyd - rhs).abs() < 1e-3 * w_hyd.abs(),
        "hydraulic work {w_hyd} J, balance {rhs} J"
    );
}

#[test]
fn energy_balance_fig4() {
    check_energy(&fig4());
}

#[test]
fn energy_balance_with_load_and_ramp() {
    check_energy(&with(&[
        ("load_force", "800N"),
        ("response_time", "20ms"),
        ("mass", "47kg"),
        ("opening", "0.42mm"),
    ]));
}

// ---------------------------------------------------------------------------------------------
// 5. Analytic Jacobian against central differences
// ---------------------------------------------------------------------------------------------

fn jacobian_check(a: &Actuator, xv: f64, y: State) -> Result<(), TestCaseError> {
    jacobian_check_of(a, xv, y, &a.jacobian_at(xv, &y))
}

fn jacobian_check_of(
    a: &Actuator,
    xv: f64,
    y: State,
    j: &nalgebra::SMatrix<f64, 5, 5>,
) -> Result<(), TestCaseError> {
    jacobian_check_with_x_step(a, xv, y, j, 1e-7)
}

fn jacobian_check_with_x_step(
    a: &Actuator,
    xv: f64,
    y: State,
    j: &nalgebra::SMatrix<f64, 5, 5>,
    hx: f64,
) -> Result<(), TestCaseError> {
    // Steps: x `hx` (1e-7 m: V changes by 1e-5 relative at the smallest volume); v: small
    // against |v| (|v| kink at 0, Stribeck scale vs = 25 mm/s); p: 1e-7 relative plus 0.05 Pa
    // (orifice transition scale Δp_t = 1 kPa); z: the rhs is affine in z, any step works.
    let h = [
        hx,
        (1e-6 * y[V].abs().max(0.01)).min(0.1 * y[V].abs()),
        1e-7 * y[P1].abs() + 0.05,
        1e-7 * y[P2].abs() + 0.05,
        1e-10,
    ];
    let f0 = a.rhs_at(xv, &y);
    for c in 0..5 {
        let mut yp = y;
        let mut ym = y;
        yp[c] += h[c];
        ym[c] -= h[c];
        let (fp, fm) = (a.rhs_at(xv, &yp), a.rhs_at(xv, &ym));
        for r in 0..5 {
            let fd = (fp[r] - fm[r]) / (2.0 * h[c]);
            // Round-off of the difference quotient plus truncation.
            let scale = f0[r].abs().max(fp[r].abs()).max(fm[r].abs());
            let tol = 1e-5 * j[(r, c)].abs().max(fd.abs()) + 1e-13 * scale / h[c] + 1e-12;
            prop_assert!(
                (j[(r, c)] - fd).abs() <= tol,
                "J[{r}][{c}] = {} vs FD {} (tol {tol:e}) at xv = {xv}, y = {:?}",
                j[(r, c)],
                fd,
                y.as_slice()
            );
        }
    }
    Ok(())
}

fn jac_problems() -> Vec<Actuator> {
    vec![
        Actuator::of(&fig4()),
        Actuator::of(&with(&[
            ("throttle_a", "10mm2"),
            ("throttle_b", "5mm2"),
            ("dead_volume_a", "3cm3"),
            ("tank_pressure", "0.3MPa"),
            ("stribeck_exponent", "2"),
            // A hose on A: its oil and its wall's compliance.
            ("line_a_length", "1m"),
            ("line_a_diameter", "12.7mm"),
            ("line_a_modulus", "500MPa"),
        ])),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: std::env::var("JAC_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(500), failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn jacobian_matches_central_differences(
        which in 0usize..2,
        x in 0.01f64..0.79,
        v_mag in 2e-6f64..2.0,
        v_neg in any::<bool>(),
        p1 in -5e6f64..2e7,
        p2 in -5e6f64..2e7,
        z in -1e-5f64..1e-5,
        xv_i in 0usize..3,
    ) {
        let a = jac_problems()[which];
        let xv = [-3e-4, 0.0, 3e-4][xv_i];
        let v = if v_neg { -v_mag } else { v_mag };
        jacobian_check(&a, xv, State::new(x, v, p1, p2, z))?;
    }
}

#[test]
fn jacobian_check_detects_small_errors() {
    // The comparison must be able to fail: a 1e-3 relative error in any nonzero entry (or a
    // dropped x-dependence of the chamber stiffness) is caught.
    let a = Actuator::of(&fig4());
    let y = State::new(0.3, 0.5, 2e6, 1e6, 3e-7);
    let xv = 3e-4;
    let j = a.jacobian_at(xv, &y);
    assert!(jacobian_check_of(&a, xv, y, &j).is_ok());
    for r in 0..5 {
        for c in 0..5 {
            if j[(r, c)] != 0.0 {
                let mut bad = j;
                bad[(r, c)] *= 1.0 + 1e-3;
                assert!(
                    jacobian_check_of(&a, xv, y, &bad).is_err(),
                    "perturbed J[{r}][{c}] not detected"
                );
            }
        }
    }
    let mut bad = j;
    bad[(P1, X)] = 0.0;
    assert!(jacobian_check_of(&a, xv, y, &bad).is_err());
}

#[test]
fn jacobian_near_orifice_transition_and_low_speed() {
    // Deterministic corners: Δp across an open port within a few Δp_t of zero, slow sliding.
    let a = Actuator::of(&fig4());
    for &(p1, p2) in &[
        (6.3e6 - 300.0, 200.0),
        (6.3e6 + 50.0, -800.0),
        (6.3e6, 0.0),
        (3e3, 6.3e6 - 2e3),
    ] {
        for &xv in &[-3e-4, 3e-4] {
            for &v in &[3e-6, -2e-5, 0.02, -0.3] {
                jacobian_check(&a, xv, State::new(0.3, v, p1, p2, 2e-7)).unwrap();
            }
        }
    }
}

#[test]
fn jacobian_on_the_bend_of_the_volume_floor() {
    // A chamber without dead volume whose volume is on the smooth floor's bend (0 < V < 2·floor):
    // the piston flow V'·v then depends on x through V'' (a dropped term there made the
    // integrator crawl through every run into an end). x steps a thousandth of the bend.
    let p = fig4();
    let a = Actuator::of(&p);
    let (sa, sb, l) = (p.area_a(), p.area_b(), p.params.stroke);
    let (fa, fb) = (a.cylinder.min_volume(sa), a.cylinder.min_volume(sb));
    for (x, hx) in [
        (0.7 * fa / sa, 1e-3 * fa / sa),
        (l - 0.4 * fb / sb, 1e-3 * fb / sb),
        (l - 1.9 * fb / sb, 1e-3 * fb / sb),
    ] {
        for &v in &[1.2, -0.4] {
            for &xv in &[-3e-4, 3e-4] {
                let y = State::new(x, v, 2e6, 1.5e6, 3e-7);
                jacobian_check_with_x_step(&a, xv, y, &a.jacobian_at(xv, &y), hx).unwrap();
            }
        }
    }
}

/// `∂f/∂t` of a spool phase against central differences in time (forward differences at the
/// start of an opening ramp, where the spool sits at the centre and the derivative is
/// one-sided).
fn time_derivative_check(a: &Actuator, phase: SpoolPhase, t: f64, y: State) {
    use advisor::solver::OdeSystem;
    let sys = a.on(phase);
    let exact = sys.time_derivative(t, &y);
    let h = 1e-7;
    let one_sided = phase.position(t) == 0.0;
    let fd = if one_sided {
        (sys.rhs(t + h, &y) - sys.rhs(t, &y)) / h
    } else {
        (sys.rhs(t + h, &y) - sys.rhs(t - h, &y)) / (2.0 * h)
    };
    for r in 0..5 {
        let scale = exact[r].abs().max(fd[r].abs());
        let tol = if one_sided { 1e-4 } else { 1e-6 } * scale + 1e-9 * sys.rhs(t, &y)[r].abs() / h;
        assert!(
            (exact[r] - fd[r]).abs() <= tol,
            "row {r}: ∂f/∂t = {} vs FD {} at {phase:?}, t = {t}, y = {:?}",
            exact[r],
            fd[r],
            y.as_slice()
        );
    }
}

#[test]
fn time_derivative_matches_finite_differences() {
    let cushioned = with(&[
        ("throttle_a", "10mm2"),
        ("throttle_b", "5mm2"),
        ("cushion_length", "30mm"),
        ("piston_leakage", "1e-12"),
    ]);
    let realistic = with(&[("physics", "realistic")]);
    let pumped = with(&[
        ("pump_flow", "40l/min"),
        ("line_b_length", "2m"),
        ("line_b_diameter", "12.7mm"),
        ("line_b_modulus", "400MPa"),
    ]);
    let problems = [fig4(), cushioned, realistic, pumped];
    let phases = [
        // opening and closing ramps, both directions, and a first-order spool
        SpoolPhase::Linear {
            t0: 0.01,
            x0: 0.0,
            rate: 0.016,
        },
        SpoolPhase::Linear {
            t0: 0.21,
            x0: 3.2e-4,
            rate: -0.016,
        },
        SpoolPhase::Linear {
            t0: 0.01,
            x0: 0.0,
            rate: -0.016,
        },
        SpoolPhase::Relax {
            t0: 0.21,
            x0: 3.2e-4,
            target: 0.0,
            tau: 0.007,
        },
    ];
    let states = [
        State::new(0.4, 0.79, 3e6, 1.6e6, 6e-7),
        State::new(0.775, -0.2, -5e4, 8e6, -3e-7),
        State::new(0.02, 0.05, 6.25e6, 2e3, 1e-7),
        State::new(0.3, 1e-4, -2e5, 4e6, 0.0),
    ];
    for p in &problems {
        let a = Actuator::of(p);
        for phase in phases {
            let t0 = match phase {
                SpoolPhase::Linear { t0, .. } | SpoolPhase::Relax { t0, .. } => t0,
                _ => unreachable!(),
            };
            for y in states {
                for dt in [0.0, 0.004, 0.012] {
                    time_derivative_check(&a, phase, t0 + dt, y);
                }
            }
        }
    }
    // A resting spool: no time dependence, and the check must be able to fail.
    let a = Actuator::of(&fig4());
    use advisor::solver::OdeSystem;
    assert_eq!(
        a.on(SpoolPhase::Constant(3.2e-4))
            .time_derivative(0.1, &states[0]),
        State::zeros()
    );
    let d = a.rhs_dxv(3.2e-4, 1.0, &states[0]);
    assert!(d[P1] > 0.0 && d[P2] < 0.0, "{d:?}");
}

// ---------------------------------------------------------------------------------------------
// 6. Insensitivity to the orifice regularisation and to the tolerance
// ---------------------------------------------------------------------------------------------

fn key_metrics(s: &Simulation) -> [f64; 4] {
    let m = &s.metrics;
    [
        m.steady_speed_m_s,
        m.braking_time_s,
        m.peak_pressure_pa,
        m.min_pressure_pa,
    ]
}

fn compare_metrics(what: &str, base: &Simulation, other: &Simulation, limit: f64) {
    let names = [
        "steady speed",
        "braking time",
        "peak pressure",
        "min pressure",
    ];
    let (b, o) = (key_metrics(base), key_metrics(other));
    for k in 0..4 {
        let d = rel(o[k], b[k]);
        eprintln!(
            "{what}: {} {:.9e} vs {:.9e}: rel diff {d:.3e}",
            names[k], o[k], b[k]
        );
        assert!(
            d < limit,
            "{what}: {} changed by {:.4} % ({} vs {})",
            names[k],
            100.0 * d,
            o[k],
            b[k]
        );
    }
}

/// SPEC §1: < 0.1 % change. Measured relative differences against the default (Δp_t = 1 kPa,
/// RODAS4 at rtol = 1e-6), steady speed / braking time / peak / min pressure:
///   Δp_t = 100 Pa: 2.5e-8 / 1.6e-5 / 5.8e-8 / 1.5e-7
///   Δp_t = 10 kPa: 2.6e-6 / 9.8e-6 / 2.5e-6 / 9.5e-6
///   rtol = 1e-8:   1.1e-9 / 5.0e-6 / 2.3e-8 / 1.0e-7   (1046 → 3479 steps)
/// The braking time is the sensitive one: it is the last crossing of |v| = 1 mm/s in a lightly
/// damped oscillation, so it moves with the phase error of the braking transient (with TR-BDF2
/// at rtol 1e-6 the rtol-1e-8 difference was 6.0e-4).
#[test]
fn insensitive_to_transition_pressure_and_rtol() {
    let base = run(&fig4());
    for dpt in ["100Pa", "10kPa"] {
        let other = run(&with(&[("transition_pressure", dpt)]));
        compare_metrics(&format!("transition_pressure {dpt}"), &base, &other, 1e-3);
    }
    let mut tight = fig4();
    tight.set_value("rtol", Some(1e-8)).unwrap();
    let other = run(&tight);
    eprintln!(
        "steps at rtol 1e-6: {:?}; at 1e-8: {:?}",
        base.stats, other.stats
    );
    compare_metrics("rtol 1e-8", &base, &other, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// 7. Independent fixed-step RK4
// ---------------------------------------------------------------------------------------------

fn rk4_step(a: &Actuator, xv: f64, y: &State, h: f64) -> State {
    let k1 = a.rhs_at(xv, y);
    let k2 = a.rhs_at(xv, &(y + k1 * (0.5 * h)));
    let k3 = a.rhs_at(xv, &(y + k2 * (0.5 * h)));
    let k4 = a.rhs_at(xv, &(y + k3 * h));
    y + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Fixed-step RK4 of the Fig. 4 case (instant spool: closed to 10 ms, open to 210 ms, closed
/// after), sampled at 0.2 s and 0.3 s, with the largest pressure after the falling edge.
fn rk4_fig4(a: &Actuator, opening: f64, h: f64) -> (State, State, f64) {
    let mut y = State::new(0.4, 0.0, 0.0, 0.0, 0.0);
    let mut peak = f64::NEG_INFINITY;
    // Each phase has an integer number of steps, so the grid hits the switching times exactly.
    let mut phase = |from: f64, to: f64, xv: f64, y: &mut State, track_peak: bool| {
        let n = ((to - from) / h).round() as usize;
        let hh = (to - from) / n as f64;
        for _ in 0..n {
            *y = rk4_step(a, xv, y, hh);
            if track_peak {
                peak = peak.max(y[P1]).max(y[P2]);
            }
        }
    };
    phase(0.0, 0.010, 0.0, &mut y, false);
    phase(0.010, 0.200, opening, &mut y, false);
    let y200 = y;
    phase(0.200, 0.210, opening, &mut y, false);
    phase(0.210, 0.300, 0.0, &mut y, true);
    (y200, y, peak)
}

#[test]
fn rodas4_agrees_with_fixed_step_rk4() {
    agrees_with_fixed_step_rk4("rodas4");
}

#[test]
fn tr_bdf2_agrees_with_fixed_step_rk4() {
    agrees_with_fixed_step_rk4("trbdf2");
}

/// The tolerances below were measured with TR-BDF2, the less accurate of the two methods;
/// RODAS4 is well inside them (at rtol 1e-6 its braking peak is within 1e-7 of RK4's).
fn agrees_with_fixed_step_rk4(method: &str) {
    let p = with(&[("method", method)]);
    let sim = run(&p);
    let a = sim.actuator;
    // The stiffest mode is the LuGre bristle: λ ≈ σ0·|v|/g = 1e8·0.8/60 ≈ 1.3e6 1/s at the Fig. 4
    // speed (the pressure–mass mode is ~400 rad/s, the orifice mode ≤ E/V·k/√Δp_t ≈ 1e5 1/s).
    // RK4 is stable for |hλ| < 2.78; h = 0.5 µs gives hλ ≈ 0.67. Measured: h = 1 µs, 0.5 µs and
    // 0.25 µs agree to 2e-12 m, 5e-10 m/s and 1e-3 Pa at 0.3 s, so RK4 is the reference.
    let (y200, y300, peak) = rk4_fig4(&a, p.params.opening, 0.5e-6);

    // At rtol = 1e-6 (default). Measured differences TR-BDF2 − RK4:
    //   t = 0.2 s (steady motion): x −1.4e-7 m, v 2.1e-8 m/s, p1 −0.19 Pa, p2 0.09 Pa, z 0
    //   t = 0.3 s (still braking; the rod and bristles oscillate, lightly damped, so phase errors
    //   accumulate over ~26 speed reversals): x −2.3e-7 m, v 4.8e-4 m/s, p1 285 Pa, p2 −665 Pa,
    //   z −2.4e-8 m (2.4 N of bristle force)
    //   braking peak: 13.05249 MPa vs 13.05244 MPa, 4.0e-6 relative.
    // Tolerances: ~5–10× the measured values, still far below what the metrics resolve (1 µm of
    // x, 0.25 % of the steady speed, 5 kPa = 4e-4 of the peak).
    let s200 = sim.state_at(0.2).unwrap();
    let s300 = sim.state_at(0.3).unwrap();
    let d200 = s200 - y200;
    let d300 = s300 - y300;
    eprintln!(
        "rtol 1e-6 − RK4 at 0.2 s: {:?}
                 at 0.3 s: {:?}",
        d200.as_slice(),
        d300.as_slice()
    );
    let tol200 = [1e-6, 1e-6, 20.0, 20.0, 1e-12];
    let tol300 = [2e-6, 2e-3, 5e3, 5e3, 2e-7];
    for i in 0..5 {
        assert!(
            d200[i].abs() <= tol200[i],
            "component {i} at 0.2 s: TR-BDF2 {} RK4 {}",
            s200[i],
            y200[i]
        );
        assert!(
            d300[i].abs() <= tol300[i],
            "component {i} at 0.3 s: TR-BDF2 {} RK4 {}",
            s300[i],
            y300[i]
        );
    }
    // Steady bristle deflection: z = Fc/σ0 = 60/1e8 = 6e-7 m (Stribeck term ~1e-14 at 0.79 m/s).
    assert!((y200[Z] - 6e-7).abs() < 1e-12, "{}", y200[Z]);
    let dpk = rel(sim.metrics.peak_pressure_pa, peak);
    eprintln!(
        "peak: TR-BDF2 {} RK4 {peak} rel {dpk:.2e}",
        sim.metrics.peak_pressure_pa
    );
    assert!(
        dpk < 5e-5,
        "peak TR-BDF2 {} RK4 {peak}",
        sim.metrics.peak_pressure_pa
    );

    // Convergence: at rtol = 1e-9 TR-BDF2 must close in on RK4. Measured: at 0.3 s x 2.3e-9 m,
    // v 4.8e-6 m/s, p1 2.7 Pa, p2 −6.4 Pa, z −2.5e-10 m (100× smaller than at 1e-6).
    let mut tight = p.clone();
    tight.set_value("rtol", Some(1e-9)).unwrap();
    let tight = run(&tight);
    let t200 = tight.state_at(0.2).unwrap() - y200;
    let t300 = tight.state_at(0.3).unwrap() - y300;
    eprintln!(
        "rtol 1e-9 − RK4 at 0.2 s: {:?}
                 at 0.3 s: {:?}",
        t200.as_slice(),
        t300.as_slice()
    );
    let tol_tight = [2e-8, 4e-5, 50.0, 50.0, 2e-9];
    for i in 0..5 {
        assert!(
            t200[i].abs() <= tol_tight[i] && t300[i].abs() <= tol_tight[i],
            "rtol 1e-9, component {i}: {} / {}",
            t200[i],
            t300[i]
        );
    }
    assert!(rel(tight.metrics.peak_pressure_pa, peak) < 1e-6);
}

// ---------------------------------------------------------------------------------------------
// 8. Physical sanity and solver statistics
// ---------------------------------------------------------------------------------------------

#[test]
fn end_of_stroke_is_an_error() {
    // 0.52 mm: 1.228 m/s from x = 0.4 m reaches L = 0.8 m after ≈ 0.33 s + the ~10 ms pressure
    // build-up, i.e. t ≈ 0.34 s.
    let p = with(&[("opening", "0.52mm"), ("pulse_off", "2s")]);
    match simulate(&p, &Options::default()) {
        Err(SimError::EndOfStroke {
            time_s,
            position_m,
            end,
        }) => {
            eprintln!("end of stroke at {time_s} s, {position_m} m, {end}");
            assert_eq!(end, "extended");
            assert_eq!(position_m, 0.8);
            assert!(time_s > 0.33 && time_s < 0.36, "{time_s}");
        }
        other => panic!("expected EndOfStroke, got {other:?}"),
    }
    let p = with(&[
        ("opening", "0.52mm"),
        ("pulse_off", "2s"),
        ("direction", "retract"),
    ]);
    match simulate(&p, &Options::default()) {
        Err(e @ SimError::EndOfStroke { .. }) => {
            assert!(e.is_physical());
            let SimError::EndOfStroke {
                end, position_m, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(end, "retracted");
            assert_eq!(position_m, 0.0);
        }
        other => panic!("expected EndOfStroke, got {other:?}"),
    }
}

#[test]
fn slow_spool_reduces_peak() {
    let instant = run(&fig4()).metrics;
    let ramp = run(&with(&[("response_time", "20ms")])).metrics;
    let lag = run(&with(&[
        ("response_model", "first-order"),
        ("response_time", "20ms"),
    ]))
    .metrics;
    eprintln!(
        "peaks: instant {} ramp {} first-order {}",
        instant.peak_pressure_pa, ramp.peak_pressure_pa, lag.peak_pressure_pa
    );
    eprintln!(
        "braking: instant {} ramp {} first-order {}",
        instant.braking_time_s, ramp.braking_time_s, lag.braking_time_s
    );
    // Measured: instant 13.05 MPa, ramp 2.54 MPa, first-order 3.51 MPa (braking time 0.127 s,
    // 0.056 s, 0.049 s): closing the port over 20 ms lets the pressure–mass system decelerate
    // the rod instead of stopping it against a closed port.
    assert!(ramp.peak_pressure_pa < 0.5 * instant.peak_pressure_pa);
    assert!(lag.peak_pressure_pa < 0.5 * instant.peak_pressure_pa);
    // A first-order spool moves fastest right after the edge (initial slope opening/τ, three
    // times the ramp's opening/t_sp), so it chokes the return flow sooner and the peak is higher
    // than with the ramp of the same t_sp.
    assert!(ramp.peak_pressure_pa < lag.peak_pressure_pa);
}

#[test]
fn retract_moves_backwards() {
    let sim = run(&with(&[("direction", "retract")]));
    assert!(sim.metrics.steady_speed_m_s < 0.0);
    assert!(sim.metrics.stopping_distance_m < 0.0);
}

#[test]
fn solver_statistics_fig4() {
    // Pinned at the current kernel, ±15 %: a change of step control or tolerances shows here.
    //   RODAS4 (default): steps 1046, rejected 185, rhs 7204, Jacobians 1046.
    //   TR-BDF2: steps 2113, rejected 159, rhs 6440, Jacobians 2113.
    // Both refresh the Jacobian after each acceptance and reuse it on rejection.
    for (method, steps) in [("rodas4", 1046.0), ("trbdf2", 2113.0)] {
        let sim = simulate(&with(&[("method", method)]), &Options::default()).unwrap();
        let s = sim.stats;
        eprintln!("{method}: stats {s:?}");
        assert!(
            (s.steps as f64 - steps).abs() <= 0.15 * steps,
            "{method}: steps {} outside {steps} ± 15 %: {s:?}",
            s.steps
        );
        assert!(
            s.jacobian_evaluations <= s.steps + s.rejected_steps,
            "{s:?}"
        );
        assert!(s.rejected_steps as f64 <= 0.25 * s.steps as f64, "{s:?}");
        // SPEC §1: a dedicated kernel must beat diffsol's TR-BDF2 (≈ 11800 steps) severalfold.
        assert!(s.steps < 11800 / 3, "{s:?}");
        if method == "rodas4" {
            // No Newton iteration: five stages per attempt and one evaluation at each accepted
            // point (the next step's first stage), plus one at each of the 3 phase starts.
            assert_eq!(
                s.rhs_evaluations,
                6 * s.steps + 5 * s.rejected_steps + sim.segments.len(),
                "{s:?}"
            );
            assert_eq!(s.jacobian_evaluations, s.steps, "{s:?}");
            assert_eq!(s.newton_failures, 0);
        } else {
            // A converged TR-BDF2 step costs at least two rhs evaluations.
            assert!(
                s.rhs_evaluations >= 2 * s.steps
                    && s.rhs_evaluations <= 6 * (s.steps + s.rejected_steps),
                "{s:?}"
            );
        }
    }
}
