//! The TR-BDF2 step, its Newton iterations, error control and step-size selection.
//!
//! With `d = 1 − √2/2`, `γ = 2d`, `w = √2/4` a step from `(t, y, f)` of size `h` solves
//!
//! ```text
//! y_γ = y + d·h·(f + f(t + γh, y_γ))                       (trapezoidal rule to t + γh)
//! y₁  = y + w·h·(f + f_γ) + d·h·f(t + h, y₁)               (BDF2 through y, y_γ, y₁)
//! ```
//!
//! by simplified Newton with the matrix `M = I − d·h·J(t, y)`, factored once per attempt. The
//! stage derivatives are recovered from the stage equations (`f_γ = (y_γ − y)/(d·h) − f`), so a
//! converged step costs two evaluations of `f`. The local error estimate is
//! `M⁻¹ · h·(e₁ f + e₂ f_γ + e₃ f₁)` with the weights of Hosea & Shampine (1996).

use super::control::{inv_scale_of, start, wrms, Interval, Outcome};
use super::{Control, OdeSystem, SolverSettings, Stats, Status, Step};
use nalgebra::{SMatrix, SVector};

const D: f64 = 1.0 - std::f64::consts::SQRT_2 / 2.0;
const GAMMA: f64 = 2.0 * D;
const W: f64 = std::f64::consts::SQRT_2 / 4.0;
const E1: f64 = (1.0 - W) / 3.0 - W;
const E2: f64 = (3.0 * W + 1.0) / 3.0 - W;
const E3: f64 = D / 3.0 - D;

/// Cube root for the step-size controller (positive, finite input): a bit-level first guess
/// refined by two Newton steps, ~1e-7 relative — the controller needs a few digits, and the
/// library `cbrt` is a visible share of a 5-state step.
#[inline]
fn cbrt_fast(x: f64) -> f64 {
    let mut y = f64::from_bits(x.to_bits() / 3 + 0x2A9F_7893_782D_A1CE);
    y = (2.0 * y + x / (y * y)) / 3.0;
    y = (2.0 * y + x / (y * y)) / 3.0;
    (2.0 * y + x / (y * y)) / 3.0
}

enum Newton<const N: usize> {
    Converged(SVector<f64, N>),
    /// Diverged, too slow, or (`finite: false`) a correction that is not finite.
    Failed {
        finite: bool,
    },
}

/// Simplified Newton for `z − base − d·h·f(tz, z) = 0`, starting from `z`.
#[allow(clippy::too_many_arguments)]
fn newton<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    minv: &SMatrix<f64, N, N>,
    tz: f64,
    mut z: SVector<f64, N>,
    base: &SVector<f64, N>,
    dh: f64,
    scale: &SVector<f64, N>,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
    eta: &mut f64,
) -> Newton<N> {
    let mut previous = f64::INFINITY;
    // Convergence-rate estimate carried over from the previous solve (Hairer & Wanner's
    // Radau5 heuristic): a small first correction ends the iteration when the recent rate
    // says the next one would be negligible.
    for k in 0..settings.newton_max_iterations {
        let fz = sys.rhs(tz, &z);
        stats.rhs_evaluations += 1;
        let delta = minv * (base + fz * dh - z);
        z += delta;
        let norm = wrms(&delta, scale);
        if !norm.is_finite() {
            return Newton::Failed { finite: false };
        }
        if k > 0 {
            let theta = norm / previous;
            if theta >= 0.9 {
                return Newton::Failed { finite: true };
            }
            *eta = theta / (1.0 - theta);
        }
        if norm * *eta <= settings.newton_tolerance || norm <= 1e-3 * settings.newton_tolerance {
            return Newton::Converged(z);
        }
        previous = norm;
    }
    Newton::Failed { finite: true }
}

/// Bookkeeping of a Newton failure: the step is rejected and retried four times smaller (the
/// Jacobian at the step start stays valid).
fn newton_failed(stats: &mut Stats, h: &mut f64, last_rejected: &mut bool) {
    stats.newton_failures += 1;
    stats.rejected_steps += 1;
    *h *= 0.25;
    *last_rejected = true;
}

/// The factor of the next step after an accepted one of error `err` (at most 1 after a
/// rejection, at least 0.2).
fn accepted_growth<const N: usize>(
    settings: &SolverSettings<N>,
    err: f64,
    last_rejected: bool,
) -> f64 {
    let mut fac = settings.safety / cbrt_fast(err.max(1e-10));
    fac = fac.min(settings.max_growth);
    if last_rejected {
        fac = fac.min(1.0);
    }
    fac.max(0.2)
}

/// The factor of a step retried after a rejected one of error `err`.
fn rejected_shrink<const N: usize>(settings: &SolverSettings<N>, err: f64) -> f64 {
    if err.is_finite() {
        (settings.safety / cbrt_fast(err.max(1e-10))).clamp(0.1, 0.9)
    } else {
        0.1
    }
}

/// The two stages of one step from `(t, y)` with `f = f(t, y)` and `minv = (I − dh·J)⁻¹`: the
/// trapezoidal rule to `t + γh`, then BDF2 to `t + h`; `(f(t + γh), t + h, y₁, f₁)`, or whether
/// the failed Newton iteration stayed finite.
#[allow(clippy::type_complexity)]
fn stages<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    minv: &SMatrix<f64, N, N>,
    (t, y, f): (f64, &SVector<f64, N>, &SVector<f64, N>),
    h: f64,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
    eta: &mut f64,
) -> Result<(SVector<f64, N>, f64, SVector<f64, N>, SVector<f64, N>), bool> {
    let (y, f) = (*y, *f);
    let dh = D * h;
    let scale0 = inv_scale_of(settings, &y, &y);
    // Stage 1: trapezoidal rule to t + γh.
    let tg = t + GAMMA * h;
    let base_g = y + f * dh;
    let start = y + f * (GAMMA * h);
    let yg = match newton(
        sys, minv, tg, start, &base_g, dh, &scale0, settings, stats, eta,
    ) {
        Newton::Converged(z) => z,
        Newton::Failed { finite } => return Err(finite),
    };
    let fg = (yg - base_g) / dh;
    // Stage 2: BDF2 to t + h.
    let t1 = t + h;
    let base_1 = y + (f + fg) * (W * h);
    let predictor = y + (f * (1.0 - 0.5 / GAMMA) + fg * (0.5 / GAMMA)) * h;
    let y1 = match newton(
        sys, minv, t1, predictor, &base_1, dh, &scale0, settings, stats, eta,
    ) {
        Newton::Converged(z) => z,
        Newton::Failed { finite } => return Err(finite),
    };
    Ok((fg, t1, y1, (y1 - base_1) / dh))
}

/// Integrate `sys` from `(t0, y0)` to `t_end`, handing every accepted step to `observer`.
///
/// `h0` is the first step size to try (use the previous call's `next_step` to continue across a
/// restart). `stats` is accumulated, not reset.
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
    let mut jac_fresh = false;
    let mut eta = 1.0f64;
    let mut jac = SMatrix::<f64, N, N>::zeros();

    while !interval.finished(t) {
        if let Some(status) = interval.attempt(t, &mut h) {
            return Outcome::new(status, t, y, h);
        }
        if !jac_fresh {
            jac = sys.jacobian(t, &y);
            stats.jacobian_evaluations += 1;
            jac_fresh = true;
        }
        let dh = D * h;
        eta = eta.max(1e-6).sqrt();
        stats.lu_decompositions += 1;
        let Some(minv) = sys.shifted_inverse(&jac, dh) else {
            stats.rejected_steps += 1;
            h *= 0.25;
            continue;
        };
        let (fg, t1, y1, f1) = match stages(sys, &minv, (t, &y, &f), h, settings, stats, &mut eta) {
            Ok(st) => st,
            Err(finite) => {
                newton_failed(stats, &mut h, &mut last_rejected);
                interval.rejected(finite);
                continue;
            }
        };

        // Error estimate, filtered through M⁻¹ for stiff components.
        let est = minv * ((f * E1 + fg * E2 + f1 * E3) * h);
        let err = wrms(&est, &inv_scale_of(settings, &y, &y1));

        if err.is_finite() && err <= 1.0 {
            let step = Step {
                t0: t,
                y0: y,
                f0: f,
                t1,
                y1,
                f1,
            };
            stats.steps += 1;
            t = interval.reached(t1);
            y = y1;
            f = f1;
            jac_fresh = false;
            h = (h * accepted_growth(settings, err, last_rejected)).min(settings.max_step);
            last_rejected = false;
            if observer(&step) == Control::Stop {
                return Outcome::new(Status::Stopped { t }, t, y, h);
            }
        } else {
            stats.rejected_steps += 1;
            last_rejected = true;
            interval.rejected(err.is_finite());
            h *= rejected_shrink(settings, err);
        }
    }
    Outcome::new(Status::Finished, t, y, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix2, Vector2};

    /// Linear test problem y' = A y with a stiff and a slow mode; exact solution known.
    struct Linear;
    impl OdeSystem<2> for Linear {
        fn rhs(&self, _t: f64, y: &Vector2<f64>) -> Vector2<f64> {
            Vector2::new(-1e6 * (y[0] - y[1]), -y[1])
        }
        fn jacobian(&self, _t: f64, _y: &Vector2<f64>) -> Matrix2<f64> {
            Matrix2::new(-1e6, 1e6, 0.0, -1.0)
        }
    }

    /// Integrate [`Linear`] from `(0, y0)` to `t_end` with first step `h0`.
    fn run_linear(
        y0: [f64; 2],
        t_end: f64,
        h0: f64,
        settings: &SolverSettings<2>,
        observer: impl FnMut(&Step<2>) -> Control,
    ) -> (Outcome<2>, Stats) {
        let mut stats = Stats::default();
        let y0 = Vector2::new(y0[0], y0[1]);
        let out = integrate(&Linear, 0.0, y0, t_end, h0, settings, &mut stats, observer);
        (out, stats)
    }

    /// Tolerances tight enough to compare with the exact solution.
    fn tight() -> SolverSettings<2> {
        SolverSettings {
            rtol: 1e-8,
            atol: [1e-12; 2],
            ..SolverSettings::default()
        }
    }

    #[test]
    fn stiff_linear_problem_matches_exact_solution() {
        let (out, stats) = run_linear([0.0, 1.0], 2.0, 1e-8, &tight(), |_| Control::Continue);
        assert_eq!(out.status, Status::Finished);
        assert_relative_eq!(out.t, 2.0);
        // y1 = e^{-t}; y0 follows it after a 1e-6 s boundary layer: y0 = e^{-t}·1e6/(1e6-1) - c e^{-1e6 t}
        let e = (-2.0f64).exp();
        // Error per step is controlled, so the global error is the per-step tolerance times the
        // number of steps (~300 here).
        assert_relative_eq!(out.y[1], e, max_relative = 1e-5);
        assert_relative_eq!(out.y[0], e * 1e6 / (1e6 - 1.0), max_relative = 1e-5);
        // L-stability: the stiff mode must not force tiny steps once it has decayed.
        assert!(stats.steps < 2000, "{stats:?}");
    }

    #[test]
    fn dense_output_is_accurate_between_steps() {
        let mut worst: f64 = 0.0;
        run_linear([1.0, 1.0], 1.0, 1e-6, &tight(), |s| {
            let tm = 0.5 * (s.t0 + s.t1);
            worst = worst.max((s.interpolate(tm)[1] - (-tm).exp()).abs());
            Control::Continue
        });
        assert!(worst < 2e-6, "dense-output error {worst}");
    }

    #[test]
    fn observer_can_stop() {
        let (out, _) = run_linear([1.0, 1.0], 1.0, 1e-6, &SolverSettings::default(), |s| {
            if s.t1 > 0.3 {
                Control::Stop
            } else {
                Control::Continue
            }
        });
        assert!(matches!(out.status, Status::Stopped { t } if t > 0.3 && t < 1.0));
    }

    #[test]
    fn fast_cube_root() {
        for &x in &[1e-10, 1e-3, 0.5, 1.0, 7.0, 1e6] {
            assert_relative_eq!(cbrt_fast(x), f64::cbrt(x), max_relative = 1e-9);
        }
    }

    #[test]
    fn second_order_convergence() {
        // Halving the tolerance-driven step should reduce the global error ~ rtol^(2/3)..rtol.
        let run = |rtol: f64| {
            let settings = SolverSettings {
                rtol,
                atol: [rtol * 1e-3; 2],
                ..SolverSettings::default()
            };
            let (out, stats) = run_linear([1.0, 1.0], 1.0, 1e-6, &settings, |_| Control::Continue);
            ((out.y[1] - (-1.0f64).exp()).abs(), stats.steps)
        };
        let (e1, n1) = run(1e-5);
        let (e2, n2) = run(1e-8);
        assert!(e2 < e1 / 50.0, "errors {e1} {e2}");
        // second order: steps grow like tol^(-1/3): 1000^(1/3) = 10
        let ratio = n2 as f64 / n1 as f64;
        assert!(ratio > 4.0 && ratio < 20.0, "step ratio {ratio}");
    }
}
