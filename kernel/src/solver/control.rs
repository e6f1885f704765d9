//! What both integrators share: the weighted error norm, the error scale and the outcome of a
//! call.

use super::{OdeSystem, SolverSettings, Stats, Status};
use nalgebra::SVector;

/// Weighted root-mean-square norm; `inv_scale` holds `1/(atol + rtol·|y|)`.
#[inline]
pub(super) fn wrms<const N: usize>(e: &SVector<f64, N>, inv_scale: &SVector<f64, N>) -> f64 {
    (e.component_mul(inv_scale).norm_squared() / N as f64).sqrt()
}

/// `1/(atol + rtol·max(|a|, |b|))` per component.
pub(super) fn inv_scale_of<const N: usize>(
    settings: &SolverSettings<N>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| {
        1.0 / (settings.atol[i] + settings.rtol * a[i].abs().max(b[i].abs()))
    })
}

/// Where an integration call ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome<const N: usize> {
    /// How the integration ended.
    pub status: Status,
    /// Time reached.
    pub t: f64,
    /// State at `t`.
    pub y: SVector<f64, N>,
    /// Step size proposed for a continuation.
    pub next_step: f64,
}

impl<const N: usize> Outcome<N> {
    pub(super) fn new(status: Status, t: f64, y: SVector<f64, N>, next_step: f64) -> Self {
        Self {
            status,
            t,
            y,
            next_step,
        }
    }
}

/// The bookkeeping of one integration call: the interval, the attempt budget and the smallest
/// step.
pub(super) struct Interval {
    t_end: f64,
    span: f64,
    min_step_relative: f64,
    attempts: usize,
    max_steps: usize,
    /// The last attempt was rejected for a value that is not finite (NaN or inf in a stage or
    /// its error): when the step size then runs out, the cause is the right-hand side.
    non_finite: bool,
}

impl Interval {
    pub(super) fn new<const N: usize>(t0: f64, t_end: f64, settings: &SolverSettings<N>) -> Self {
        Self {
            t_end,
            span: t_end - t0,
            min_step_relative: settings.min_step_relative,
            attempts: 0,
            max_steps: settings.max_steps,
            non_finite: false,
        }
    }

    /// `t` has reached the end (to round-off).
    pub(super) fn finished(&self, t: f64) -> bool {
        self.t_end - t <= 1e-14 * self.span.abs().max(1e-300)
    }

    /// Before an attempt from `t`: stretch `h` to the end rather than leave a sliver, and say
    /// why the call must end, if it must.
    ///
    /// The smallest step is relative to the current `|t|`, not to the interval: a fast transient
    /// right after a restart at `t = 0` (a tiny chamber filling through a leak in picoseconds)
    /// may need steps far below `1e-12·t_end`, which `t` itself resolves; at large `|t|` the
    /// floor keeps `t + h` distinct from `t` with digits to spare. At `t = 0` only `h > 0` is
    /// required (each rejection shrinks `h` at least fivefold, so that ends too).
    pub(super) fn attempt(&mut self, t: f64, h: &mut f64) -> Option<Status> {
        if self.attempts >= self.max_steps {
            return Some(Status::TooManySteps { t });
        }
        self.attempts += 1;
        let remaining = self.t_end - t;
        if *h * 1.05 >= remaining {
            *h = remaining;
        }
        #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN step is too small as well
        let too_small = !(*h > self.min_step_relative * t.abs());
        too_small.then_some(if self.non_finite {
            Status::NonFinite { t }
        } else {
            Status::StepSizeTooSmall { t }
        })
    }

    /// A rejected attempt, and whether what rejected it was finite.
    pub(super) fn rejected(&mut self, finite: bool) {
        self.non_finite = !finite;
    }

    /// The time reached by an accepted step ending at `t1` (the end itself when within
    /// round-off of it).
    pub(super) fn reached(&mut self, t1: f64) -> f64 {
        self.non_finite = false;
        if self.t_end - t1 <= 1e-14 * self.span.abs() {
            self.t_end
        } else {
            t1
        }
    }
}

/// The start of a call: `f(t0, y0)` and the first step size, or the outcome when `f` is not
/// finite there.
pub(super) fn start<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    t0: f64,
    y0: &SVector<f64, N>,
    h0: f64,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
) -> Result<(SVector<f64, N>, f64), Outcome<N>> {
    let f = sys.rhs(t0, y0);
    stats.rhs_evaluations += 1;
    let h = h0.min(settings.max_step).max(0.0);
    if f.iter().all(|v| v.is_finite()) {
        Ok((f, h))
    } else {
        Err(Outcome::new(Status::NonFinite { t: t0 }, t0, *y0, h))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{integrate, Control, Method};
    use super::*;
    use nalgebra::{Matrix1, Vector1};

    /// `y' = −y` until `t = 0.5`, NaN from then on (a model that breaks down mid-run).
    struct BreaksAtHalf;
    impl OdeSystem<1> for BreaksAtHalf {
        fn rhs(&self, t: f64, y: &Vector1<f64>) -> Vector1<f64> {
            Vector1::new(if t < 0.5 { -y[0] } else { f64::NAN })
        }
        fn jacobian(&self, _t: f64, _y: &Vector1<f64>) -> Matrix1<f64> {
            Matrix1::new(-1.0)
        }
    }

    #[test]
    fn a_nan_during_the_run_is_reported_as_non_finite() {
        for method in [Method::Rodas4, Method::TrBdf2] {
            let settings = SolverSettings {
                method,
                ..SolverSettings::default()
            };
            let mut stats = Stats::default();
            let out = integrate(
                &BreaksAtHalf,
                0.0,
                Vector1::new(1.0),
                1.0,
                1e-3,
                &settings,
                &mut stats,
                |_| Control::Continue,
            );
            match out.status {
                Status::NonFinite { t } => assert!((0.4..0.5).contains(&t), "{method:?}: {t}"),
                other => panic!("{method:?}: {other:?}"),
            }
        }
    }
}
