//! RODAS4: the 6-stage, order-4(3), L-stable, stiffly accurate Rosenbrock method of Hairer &
//! Wanner, "Solving Ordinary Differential Equations II", 2nd ed., Springer 1996, §IV.7
//! (Table 7.3 lists its properties; the coefficients are those of Hairer's `rodas.f`, METH = 1,
//! in the transformed form of eq. (7.25)).
//!
//! With `W = I/(γh) − J`, `J = ∂f/∂y(t, y)` and `f_t = ∂f/∂t(t, y)`, a step from `(t, y)`
//! of size `h` solves six linear systems with the one matrix `W`:
//!
//! ```text
//! W·u_i = f(t + α_i·h, y + Σ_{j<i} a_ij·u_j) + Σ_{j<i} (c_ij/h)·u_j + γ_i·h·f_t,   i = 1…6
//! y₁ = y + Σ_{j<5} a_5j·u_j + u_5 + u_6,    error estimate u_6
//! ```
//!
//! (α_5 = α_6 = 1, γ_5 = γ_6 = 0: the last two stages are the solution itself, which makes the
//! method stiffly accurate.) No Newton iteration: the cost of a step is one Jacobian, one
//! `f_t`, one inverse of `I − γh·J` through [`OdeSystem::shifted_inverse`] (`W⁻¹ = γh·(I −
//! γh·J)⁻¹`) and five evaluations of `f` plus one at the accepted point, which is also the
//! first stage of the next step. The dense output is the method's own continuous extension
//! (`rodas.f`'s `CONTRO`), `y(t + θh) = (1−θ)·y + θ·(y₁ + (1−θ)·(k₁ + θ·k₂))` with `k₁`, `k₂`
//! fixed combinations of the stage increments: third order, and bounded in stiff components,
//! where a Hermite cubic through `f(y₁)` is not (a stiff component a few tolerances off its
//! slow manifold has a huge `f`, and the cubic would swing by `h·f`). It is a cubic, handed
//! on as a [`Step`] in Hermite form by its end slopes (not `f` itself, so not `C¹` across steps).
//! The method needs the exact Jacobian for its order; the caller provides it analytically.
//!
//! Step size: `h_new = h·min(6, max(0.2, 0.9/err^{1/4}))`, with Gustafsson's predictive
//! controller after accepted steps, as `rodas.f` does.

use super::control::{inv_scale_of, start, wrms, Interval, Outcome};
use super::{Control, OdeSystem, SolverSettings, Stats, Status, Step};
use nalgebra::SVector;

const GAMMA: f64 = 0.25;
const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.104_3;
const D3: f64 = 0.103_5;
const D4: f64 = -0.036_200_000_000_000_23;
const A21: f64 = 1.544;
const A31: f64 = 0.946_678_528_081_582_6;
const A32: f64 = 0.255_701_169_898_328_4;
const A41: f64 = 3.314_825_187_068_521;
const A42: f64 = 2.896_124_015_972_201;
const A43: f64 = 0.998_641_913_997_781_7;
const A51: f64 = 1.221_224_509_226_641;
const A52: f64 = 6.019_134_481_288_629;
const A53: f64 = 12.537_083_329_320_87;
const A54: f64 = -0.687_886_036_105_895;
const C21: f64 = -5.668_8;
const C31: f64 = -2.430_093_356_833_875;
const C32: f64 = -0.206_359_915_709_191_5;
const C41: f64 = -0.107_352_905_815_137_5;
const C42: f64 = -9.594_562_251_023_355;
const C43: f64 = -20.470_286_148_096_16;
const C51: f64 = 7.496_443_313_967_647;
const C52: f64 = -10.246_804_314_643_52;
const C53: f64 = -33.999_903_528_199_05;
const C54: f64 = 11.708_908_932_061_6;
const C61: f64 = 8.083_246_795_921_522;
const C62: f64 = -7.981_132_988_064_893;
const C63: f64 = -31.521_594_328_743_71;
const C64: f64 = 16.319_305_431_231_36;
const C65: f64 = -6.058_818_238_834_054;
// The continuous extension of `rodas.f` (its D2j, D3j): stage combinations of order 3 that
// stay bounded in stiff components, unlike a Hermite cubic through f(y₁).
const H21: f64 = 10.126_235_083_445_86;
const H22: f64 = -7.487_995_877_610_167;
const H23: f64 = -34.800_918_615_557_47;
const H24: f64 = -7.992_771_707_568_823;
const H25: f64 = 1.025_137_723_295_662;
const H31: f64 = -0.676_280_339_280_125_3;
const H32: f64 = 6.087_714_651_680_015;
const H33: f64 = 16.430_843_208_924_78;
const H34: f64 = 24.767_225_114_183_86;
const H35: f64 = -6.594_389_125_716_872;

/// Smallest and largest step-size ratio after a step (`rodas.f`: 0.2 and 6).
const SHRINK_LIMIT: f64 = 0.2;
const GROWTH_LIMIT: f64 = 6.0;

/// Fourth root for the controller (positive, finite input).
#[inline]
fn root4(x: f64) -> f64 {
    x.sqrt().sqrt()
}

/// The six stages of one step from `(t, y)` with `f = f(t, y)`, `ft = ∂f/∂t` and
/// `winv = γh·(I − γh·J)⁻¹`: the stage increments `u1 … u6` and the solution `y1` at `t + h`.
struct Stages<const N: usize> {
    u: [SVector<f64, N>; 6],
    y1: SVector<f64, N>,
}

#[inline]
fn stages<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t: f64,
    y: &SVector<f64, N>,
    f: &SVector<f64, N>,
    ft: &SVector<f64, N>,
    winv: &nalgebra::SMatrix<f64, N, N>,
    h: f64,
) -> Stages<N> {
    let solve = |r: SVector<f64, N>| winv * r;
    let rh = 1.0 / h;
    let y = *y;
    let u1 = solve(f + ft * (D1 * h));
    let f2 = sys.rhs(t + C2 * h, &(y + u1 * A21));
    let u2 = solve(f2 + u1 * (C21 * rh) + ft * (D2 * h));
    let f3 = sys.rhs(t + C3 * h, &(y + u1 * A31 + u2 * A32));
    let u3 = solve(f3 + (u1 * C31 + u2 * C32) * rh + ft * (D3 * h));
    let f4 = sys.rhs(t + C4 * h, &(y + u1 * A41 + u2 * A42 + u3 * A43));
    let u4 = solve(f4 + (u1 * C41 + u2 * C42 + u3 * C43) * rh + ft * (D4 * h));
    let t1 = t + h;
    let y5 = y + u1 * A51 + u2 * A52 + u3 * A53 + u4 * A54;
    let f5 = sys.rhs(t1, &y5);
    let u5 = solve(f5 + (u1 * C51 + u2 * C52 + u3 * C53 + u4 * C54) * rh);
    let y6 = y5 + u5;
    let f6 = sys.rhs(t1, &y6);
    let u6 = solve(f6 + (u1 * C61 + u2 * C62 + u3 * C63 + u4 * C64 + u5 * C65) * rh);
    Stages {
        u: [u1, u2, u3, u4, u5, u6],
        y1: y6 + u6,
    }
}

/// The accepted step `(t, y) → (t1, y1)` with its dense output
/// `y(t + θh) = (1−θ)·y + θ·(y₁ + (1−θ)·(k₁ + θ·k₂))`: a cubic, handed on in Hermite form by its
/// end slopes.
#[inline]
fn dense_step<const N: usize>(
    (t, y): (f64, SVector<f64, N>),
    (t1, y1): (f64, SVector<f64, N>),
    h: f64,
    u: &[SVector<f64, N>; 6],
) -> Step<N> {
    let rh = 1.0 / h;
    let [u1, u2, u3, u4, u5, _] = *u;
    let k1 = u1 * H21 + u2 * H22 + u3 * H23 + u4 * H24 + u5 * H25;
    let k2 = u1 * H31 + u2 * H32 + u3 * H33 + u4 * H34 + u5 * H35;
    let dy = y1 - y;
    Step {
        t0: t,
        y0: y,
        f0: (dy + k1) * rh,
        t1,
        y1,
        f1: (dy - k1 - k2) * rh,
    }
}

/// The factor of the next step after an accepted one of size `h` and error `err`: the
/// elementary controller, bounded by Gustafsson's (from the `previous` accepted step and its
/// error), by the largest growth, and at most 1 after a rejection.
#[inline]
fn growth<const N: usize>(
    settings: &SolverSettings<N>,
    h: f64,
    err: f64,
    previous: Option<(f64, f64)>,
    last_rejected: bool,
) -> f64 {
    let e = err.max(1e-10);
    let mut fac = (settings.safety / root4(e)).clamp(SHRINK_LIMIT, GROWTH_LIMIT);
    if let Some((h_prev, e_prev)) = previous {
        let gus = (h / h_prev) * settings.safety / root4(e * e / e_prev);
        fac = fac.min(gus.clamp(SHRINK_LIMIT, GROWTH_LIMIT));
    }
    fac = fac.min(settings.max_growth);
    if last_rejected {
        fac = fac.min(1.0);
    }
    fac
}

/// Integrate `sys` from `(t0, y0)` to `t_end` with RODAS4, handing every accepted step to
/// `observer`. Same contract as [`super::trbdf2::integrate`].
#[allow(clippy::too_many_arguments)] // each is a distinct input of one integration call
pub(crate) fn integrate<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    h0: f64,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
    mut observer: impl FnMut(&Step<N>) -> Control,
) -> Outcome<N> {
    let (mut f, mut h) = match start(sys, t0, &y0, h0, settings, stats) {
        Ok(first) => first,
        Err(outcome) => return outcome,
    };
    let (mut t, mut y) = (t0, y0);
    let mut last_rejected = false;
    let mut interval = Interval::new(t0, t_end, settings);
    // Gustafsson's controller: the previous accepted step and its error.
    let mut previous: Option<(f64, f64)> = None;
    let mut fresh = None;

    while !interval.finished(t) {
        if let Some(status) = interval.attempt(t, &mut h) {
            return Outcome::new(status, t, y, h);
        }
        // Jacobian and f_t at the step start, kept across rejections.
        let (jac, ft) = *fresh.get_or_insert_with(|| {
            stats.jacobian_evaluations += 1;
            (sys.jacobian(t, &y), sys.time_derivative(t, &y))
        });
        let gh = GAMMA * h;
        stats.lu_decompositions += 1;
        let Some(minv) = sys.shifted_inverse(&jac, gh) else {
            stats.rejected_steps += 1;
            h *= 0.25;
            last_rejected = true;
            continue;
        };
        // W⁻¹·r = γh·(I − γh·J)⁻¹·r
        let st = stages(sys, t, &y, &f, &ft, &(minv * gh), h);
        stats.rhs_evaluations += 5;
        let (t1, y1, u6) = (t + h, st.y1, st.u[5]);
        let err = wrms(&u6, &inv_scale_of(settings, &y, &y1));
        // The end slope of the dense output, and the next step's first stage.
        let f1 = if err.is_finite() && err <= 1.0 {
            stats.rhs_evaluations += 1;
            Some(sys.rhs(t1, &y1)).filter(|f1| f1.iter().all(|v| v.is_finite()))
        } else {
            None
        };
        let Some(f1) = f1 else {
            stats.rejected_steps += 1;
            last_rejected = true;
            interval.rejected(err.is_finite() && err > 1.0);
            h *= if err.is_finite() && err > 1.0 {
                (settings.safety / root4(err)).clamp(SHRINK_LIMIT, 1.0)
            } else {
                0.1
            };
            continue;
        };
        let step = dense_step((t, y), (t1, y1), h, &st.u);
        stats.steps += 1;
        t = interval.reached(t1);
        y = y1;
        f = f1;
        fresh = None;
        let fac = growth(settings, h, err, previous, last_rejected);
        previous = Some((h, err.max(1e-2)));
        h = (h * fac).min(settings.max_step);
        last_rejected = false;
        if observer(&step) == Control::Stop {
            return Outcome::new(Status::Stopped { t }, t, y, h);
        }
    }
    Outcome::new(Status::Finished, t, y, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix1, Matrix2, Vector1, Vector2};

    /// Harmonic oscillator `y'' = −ω²y`, ω = 2π: linear, exact `cos ωt`, `−ω sin ωt`.
    struct Oscillator;
    const OMEGA: f64 = 2.0 * std::f64::consts::PI;
    impl OdeSystem<2> for Oscillator {
        fn rhs(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(y[1], -OMEGA * OMEGA * y[0])
        }
        fn jacobian(&self, _t: f64, _y: &Vector2<f64>) -> Matrix2<f64> {
            Matrix2::new(0.0, 1.0, -OMEGA * OMEGA, 0.0)
        }
    }

    /// How [`Decay`] provides `∂f/∂t`.
    #[derive(Clone, Copy, PartialEq)]
    enum Ft {
        Exact,
        /// The trait's finite-difference default.
        Default,
        /// Left out, as an autonomous-only implementation would.
        Zero,
    }

    /// `y' = −2t·y²`, `y(0) = 1`: nonlinear and non-autonomous, exact `1/(1 + t²)`.
    struct Decay {
        ft: Ft,
    }
    impl OdeSystem<1> for Decay {
        fn rhs(&self, t: f64, y: &Vector1<f64>) -> Vector1<f64> {
            Vector1::new(-2.0 * t * y[0] * y[0])
        }
        fn jacobian(&self, t: f64, y: &Vector1<f64>) -> Matrix1<f64> {
            Matrix1::new(-4.0 * t * y[0])
        }
        fn time_derivative(&self, t: f64, y: &Vector1<f64>) -> Vector1<f64> {
            match self.ft {
                Ft::Exact => Vector1::new(-2.0 * y[0] * y[0]),
                Ft::Default => {
                    let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
                    (self.rhs(t + dt, y) - self.rhs(t, y)) / dt
                }
                Ft::Zero => Vector1::zeros(),
            }
        }
    }

    /// Error at t = 2 of [`Decay`] integrated with `n` fixed steps.
    fn decay_error(n: usize, ft: Ft) -> f64 {
        let h = 2.0 / n as f64;
        let mut stats = Stats::default();
        let out = integrate(
            &Decay { ft },
            0.0,
            Vector1::new(1.0),
            2.0,
            h,
            &fixed(h),
            &mut stats,
            |_| Control::Continue,
        );
        assert_eq!(out.status, Status::Finished);
        (out.y[0] - 0.2).abs()
    }

    /// Stiff linear problem with a slow mode (as for TR-BDF2): `y0 → y1 = e^{−t}`.
    struct Stiff;
    impl OdeSystem<2> for Stiff {
        fn rhs(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(-1e6 * (y[0] - y[1]), -y[1])
        }
        fn jacobian(&self, _t: f64, _y: &Vector2<f64>) -> Matrix2<f64> {
            Matrix2::new(-1e6, 1e6, 0.0, -1.0)
        }
    }

    /// SolverSettings that accept every step of size `h` (fixed-step runs for order tests).
    fn fixed(h: f64) -> SolverSettings<1> {
        SolverSettings {
            rtol: 0.09,
            atol: [1e6],
            max_step: h,
            ..SolverSettings::default()
        }
    }

    fn fixed2(h: f64) -> SolverSettings<2> {
        SolverSettings {
            rtol: 0.09,
            atol: [1e6; 2],
            max_step: h,
            ..SolverSettings::default()
        }
    }

    /// Observed order from the errors at step sizes h and h/2.
    fn order(e_h: f64, e_half: f64) -> f64 {
        (e_h / e_half).log2()
    }

    #[test]
    fn fourth_order_on_a_linear_problem() {
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut stats = Stats::default();
            let y0 = Vector2::new(1.0, 0.0);
            let out = integrate(&Oscillator, 0.0, y0, 1.0, h, &fixed2(h), &mut stats, |_| {
                Control::Continue
            });
            assert_eq!(out.status, Status::Finished);
            assert_eq!(stats.steps, n, "{stats:?}");
            ((out.y[0] - 1.0).abs()).max(out.y[1].abs() / OMEGA)
        };
        let (e1, e2, e3) = (err(20), err(40), err(80));
        eprintln!("oscillator: errors {e1:e} {e2:e} {e3:e}");
        for p in [order(e1, e2), order(e2, e3)] {
            assert!((3.7..4.5).contains(&p), "observed order {p}");
        }
    }

    #[test]
    fn fourth_order_on_a_nonlinear_non_autonomous_problem() {
        let (e1, e2, e3) = (
            decay_error(20, Ft::Exact),
            decay_error(40, Ft::Exact),
            decay_error(80, Ft::Exact),
        );
        eprintln!("1/(1+t²): errors {e1:e} {e2:e} {e3:e}");
        for p in [order(e1, e2), order(e2, e3)] {
            assert!((3.7..4.6).contains(&p), "observed order {p}");
        }
        // The finite-difference default for ∂f/∂t gives the same answer to its own accuracy.
        assert!((decay_error(40, Ft::Default) - e2).abs() < 1e-3 * e2.max(1e-12) + 1e-9);
    }

    #[test]
    fn time_derivative_matters_for_the_order() {
        // Dropping ∂f/∂t (an autonomous-only implementation) breaks the order conditions: the
        // error then falls only linearly with h. Guards the γ_i·h·f_t terms.
        let p = order(decay_error(40, Ft::Zero), decay_error(80, Ft::Zero));
        assert!(p < 3.0, "order without f_t {p}");
    }

    #[test]
    fn stiff_problem_is_stable_with_few_steps() {
        let settings = SolverSettings {
            rtol: 1e-8,
            atol: [1e-12; 2],
            ..SolverSettings::default()
        };
        let mut stats = Stats::default();
        let out = integrate(
            &Stiff,
            0.0,
            Vector2::new(0.0, 1.0),
            2.0,
            1e-8,
            &settings,
            &mut stats,
            |_| Control::Continue,
        );
        assert_eq!(out.status, Status::Finished);
        let e = (-2.0f64).exp();
        assert!((out.y[1] - e).abs() < 1e-7 * e, "{}", out.y[1]);
        assert!((out.y[0] - e * 1e6 / (1e6 - 1.0)).abs() < 1e-7 * e);
        // L-stable: once the 1e-6 s boundary layer has decayed the steps follow the slow mode.
        assert!(stats.steps < 300, "{stats:?}");
    }

    /// `y' = λ·(y − cos t) − sin t`, λ = −1e9: the solution `cos t` is the slow manifold of a
    /// very stiff mode.
    struct StiffTracking;
    const LAMBDA: f64 = -1e9;
    impl OdeSystem<1> for StiffTracking {
        fn rhs(&self, t: f64, y: &Vector1<f64>) -> Vector1<f64> {
            Vector1::new(LAMBDA * (y[0] - t.cos()) - t.sin())
        }
        fn jacobian(&self, _t: f64, _y: &Vector1<f64>) -> Matrix1<f64> {
            Matrix1::new(LAMBDA)
        }
        fn time_derivative(&self, t: f64, _y: &Vector1<f64>) -> Vector1<f64> {
            Vector1::new(-LAMBDA * -t.sin() - t.cos())
        }
    }

    #[test]
    fn dense_output_is_bounded_where_f_is_huge() {
        // A start 1e-3 off the manifold (as at a restart after an event): |f(y₀)| = 1e6, and a
        // Hermite cubic through it would swing by ~h·f/7 over the first step. The method's own
        // continuous extension stays within the range of the step's end values, give or take
        // the offset.
        let offset = 1e-3;
        let settings = SolverSettings {
            rtol: 1e-6,
            atol: [1e-9],
            ..SolverSettings::default()
        };
        let mut stats = Stats::default();
        let (mut outside, mut hermite_outside): (f64, f64) = (0.0, 0.0);
        let out = integrate(
            &StiffTracking,
            0.0,
            Vector1::new(1.0 + offset),
            0.1,
            1e-4,
            &settings,
            &mut stats,
            |s| {
                let (lo, hi) = (s.y0[0].min(s.y1[0]), s.y0[0].max(s.y1[0]));
                let beyond = |v: f64| (lo - v).max(v - hi).max(0.0);
                let through_f = Step {
                    f0: StiffTracking.rhs(s.t0, &s.y0),
                    f1: StiffTracking.rhs(s.t1, &s.y1),
                    ..*s
                };
                for k in 1..20 {
                    let t = s.t0 + (s.t1 - s.t0) * k as f64 / 20.0;
                    outside = outside.max(beyond(s.interpolate(t)[0]));
                    hermite_outside = hermite_outside.max(beyond(through_f.interpolate(t)[0]));
                }
                Control::Continue
            },
        );
        assert_eq!(out.status, Status::Finished);
        assert!((out.y[0] - 0.1f64.cos()).abs() < 1e-8, "{}", out.y[0]);
        assert!(
            outside <= offset,
            "dense output leaves the step's range by {outside:e}"
        );
        // What this guards against.
        assert!(hermite_outside > 100.0 * offset, "{hermite_outside:e}");
    }

    #[test]
    fn dense_output_is_third_order_accurate() {
        // Midpoint error of the Hermite interpolant at fixed steps: O(h⁴).
        let worst = |n: usize| {
            let h = 1.0 / n as f64;
            let mut stats = Stats::default();
            let mut w: f64 = 0.0;
            integrate(
                &Oscillator,
                0.0,
                Vector2::new(1.0, 0.0),
                1.0,
                h,
                &fixed2(h),
                &mut stats,
                |s| {
                    let tm = 0.5 * (s.t0 + s.t1);
                    w = w.max((s.interpolate(tm)[0] - (OMEGA * tm).cos()).abs());
                    Control::Continue
                },
            );
            w
        };
        let p = order(worst(40), worst(80));
        assert!(p > 3.5, "dense-output order {p}");
    }
}
