//! Stiff ODE integration, independent of hydraulics.
//!
//! An [`OdeSystem`] of fixed dimension `N` supplies `y' = f(t, y)`, its analytic Jacobian
//! `∂f/∂y` and its time derivative `∂f/∂t`. `integrate` advances it from `t0` to `t1` with
//! one of two L-stable one-step methods ([`Method`]):
//!
//! * RODAS4 (default; [`rodas`]): the 6-stage, order-4(3), stiffly accurate Rosenbrock method of
//!   Hairer & Wanner, "Solving Ordinary Differential Equations II" (1996), §IV.7. Linearly
//!   implicit: one Jacobian and one inverse of `I − γh·J` per step, no Newton iteration.
//! * TR-BDF2 ([`trbdf2`]): the method of Bank et al. (1985) in the form of Hosea & Shampine,
//!   "Analysis and implementation of TR-BDF2", Appl. Numer. Math. 20 (1996) — the method of
//!   MATLAB's `ode23tb`: a trapezoidal stage to `t + γh` followed by a BDF2 stage to `t + h`,
//!   `γ = 2 − √2`, both with the same iteration matrix `I − d·h·J`, `d = γ/2`, solved by
//!   simplified Newton. Second order; the embedded third-order estimate is filtered through
//!   `(I − d·h·J)⁻¹` as Shampine recommends for stiff problems.
//!
//! Every accepted step is handed to an observer as a [`Step`] (both end points and the end slopes
//! of the method's cubic dense output), which is also the dense output: `Step::interpolate`
//! is that cubic in Hermite form, continuous across steps (TR-BDF2's slopes are the stage
//! derivatives, so its cubic is also continuous in slope; RODAS4's are those of its own
//! continuous extension). The observer can stop the integration (event location is done by the
//! caller on the dense output: see [`Cubic`]).
//!
//! The integrator knows nothing of the model and performs no I/O. Discontinuities of `f` in time
//! must be handled by the caller by integrating piecewise between them (restarting), which is what
//! the simulation driver does at every command edge and spool-ramp end.

mod control;
mod cubic;
mod linalg;
pub mod rodas;
pub mod trbdf2;

pub use control::Outcome;
pub use cubic::Cubic;
pub use linalg::dense_inverse;

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// RODAS4, order 4 (default).
    #[default]
    Rodas4,
    /// TR-BDF2, order 2.
    TrBdf2,
}

impl Method {
    /// Names as written in problem files and `--set method=...`.
    pub(crate) const NAMES: [&'static str; 2] = ["rodas4", "trbdf2"];
    /// The name as written in problem files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rodas4 => "rodas4",
            Self::TrBdf2 => "trbdf2",
        }
    }
    /// The name people read (`RODAS4`, `TR-BDF2`).
    pub fn label(self) -> &'static str {
        match self {
            Self::Rodas4 => "RODAS4",
            Self::TrBdf2 => "TR-BDF2",
        }
    }
    pub(crate) fn from_name(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "rodas4" | "rodas" => Some(Self::Rodas4),
            "trbdf2" | "tr-bdf2" => Some(Self::TrBdf2),
            _ => None,
        }
    }
}

/// Integrate `sys` from `(t0, y0)` to `t_end` with `settings.method`, handing every accepted
/// step to `observer`.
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
    observer: impl FnMut(&Step<N>) -> Control,
) -> Outcome<N> {
    match settings.method {
        Method::Rodas4 => rodas::integrate(sys, t0, y0, t_end, h0, settings, stats, observer),
        Method::TrBdf2 => trbdf2::integrate(sys, t0, y0, t_end, h0, settings, stats, observer),
    }
}

use nalgebra::{SMatrix, SVector};

/// A first-order system `y' = f(t, y)` of dimension `N` with an analytic Jacobian.
pub trait OdeSystem<const N: usize> {
    /// Right-hand side `f(t, y)`.
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;
    /// Jacobian `∂f/∂y` at `(t, y)`.
    fn jacobian(&self, t: f64, y: &SVector<f64, N>) -> SMatrix<f64, N, N>;

    /// `∂f/∂t` at `(t, y)`, needed by Rosenbrock methods for a non-autonomous `f`. The default
    /// is a forward difference with the step `√ε·max(|t|, 1e-5)` of Hairer's `rodas.f` (one
    /// evaluation of `f`); a system that knows its time dependence should supply it exactly.
    fn time_derivative(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        let dt = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
        (self.rhs(t + dt, y) - self.rhs(t, y)) / dt
    }

    /// `(I − c·J)⁻¹`, the inverse of the Newton iteration matrix, `None` if singular. The
    /// default inverts the dense matrix; a system that knows the sparsity of its Jacobian may
    /// eliminate in closed form instead (it is the integrator's largest cost per step).
    fn shifted_inverse(&self, jac: &SMatrix<f64, N, N>, c: f64) -> Option<SMatrix<f64, N, N>> {
        dense_inverse(&(SMatrix::<f64, N, N>::identity() - jac * c))
    }
}

/// Integrator settings. Every field has a documented default; call [`SolverSettings::validate`] before
/// use when the values come from a user.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings<const N: usize> {
    /// Integration method. Default [`Method::Rodas4`].
    pub method: Method,
    /// Relative tolerance. Default `1e-6`.
    pub rtol: f64,
    /// Absolute tolerance per state component, in the component's unit. Default `1e-9` each.
    pub atol: [f64; N],
    /// First step size after a (re)start, s. Default `1e-6`.
    pub initial_step: f64,
    /// Largest step size, s. Default `f64::INFINITY`.
    pub max_step: f64,
    /// Smallest step size relative to the current `|t|` before the run is declared failed
    /// (`h > 0` at `t = 0`). Default `1e-14`: some 45 units of round-off of `t`, so `t + h`
    /// keeps a few digits of `h`.
    pub min_step_relative: f64,
    /// Largest number of accepted plus rejected steps in one call. Default `2_000_000`.
    pub max_steps: usize,
    /// Largest number of Newton iterations per stage (TR-BDF2). Default `5`.
    pub newton_max_iterations: usize,
    /// Newton convergence threshold (TR-BDF2), in units of the error tolerance. Default `0.1`.
    pub newton_tolerance: f64,
    /// Safety factor of the step-size controller. Default `0.9`.
    pub safety: f64,
    /// Largest step growth per step. Default `4`.
    pub max_growth: f64,
}

impl<const N: usize> Default for SolverSettings<N> {
    fn default() -> Self {
        Self {
            method: Method::default(),
            rtol: 1e-6,
            atol: [1e-9; N],
            initial_step: 1e-6,
            max_step: f64::INFINITY,
            min_step_relative: 1e-14,
            max_steps: 2_000_000,
            newton_max_iterations: 5,
            newton_tolerance: 0.1,
            safety: 0.9,
            max_growth: 4.0,
        }
    }
}

/// Why a set of settings is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverSettingsError {
    /// A setting outside its allowed range.
    #[error("solver setting {name} = {value} is out of range ({range})")]
    OutOfRange {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        range: &'static str,
    },
}

impl<const N: usize> SolverSettings<N> {
    /// Check every field against its allowed range.
    pub fn validate(&self) -> Result<(), SolverSettingsError> {
        let check = |name, value: f64, ok: bool, range| {
            if ok {
                Ok(())
            } else {
                Err(SolverSettingsError::OutOfRange { name, value, range })
            }
        };
        check(
            "rtol",
            self.rtol,
            self.rtol > 1e-14 && self.rtol < 0.1,
            "1e-14 < rtol < 0.1",
        )?;
        for &a in &self.atol {
            check("atol", a, a > 0.0 && a.is_finite(), "atol > 0")?;
        }
        check(
            "initial_step",
            self.initial_step,
            self.initial_step > 0.0 && self.initial_step.is_finite(),
            "> 0",
        )?;
        check("max_step", self.max_step, self.max_step > 0.0, "> 0")?;
        check(
            "min_step_relative",
            self.min_step_relative,
            self.min_step_relative >= 1e-15 && self.min_step_relative < 1e-3,
            "1e-15 <= value < 1e-3",
        )?;
        check(
            "max_steps",
            self.max_steps as f64,
            self.max_steps > 0,
            ">= 1",
        )?;
        check(
            "newton_max_iterations",
            self.newton_max_iterations as f64,
            (1..=50).contains(&self.newton_max_iterations),
            "1..=50",
        )?;
        check(
            "newton_tolerance",
            self.newton_tolerance,
            self.newton_tolerance > 0.0 && self.newton_tolerance <= 1.0,
            "0 < value <= 1",
        )?;
        check(
            "safety",
            self.safety,
            self.safety > 0.1 && self.safety <= 1.0,
            "0.1 < value <= 1",
        )?;
        check(
            "max_growth",
            self.max_growth,
            self.max_growth > 1.0 && self.max_growth <= 20.0,
            "1 < value <= 20",
        )
    }
}

/// Work counters, accumulated over every call that shares them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Steps rejected by the error test or by a Newton failure.
    pub rejected_steps: usize,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: usize,
    /// Evaluations of the Jacobian.
    pub jacobian_evaluations: usize,
    /// LU factorisations of the iteration matrix.
    pub lu_decompositions: usize,
    /// Newton iterations that failed to converge (each causes a rejected step).
    pub newton_failures: usize,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Self) {
        self.steps += o.steps;
        self.rejected_steps += o.rejected_steps;
        self.rhs_evaluations += o.rhs_evaluations;
        self.jacobian_evaluations += o.jacobian_evaluations;
        self.lu_decompositions += o.lu_decompositions;
        self.newton_failures += o.newton_failures;
    }
}

/// One accepted step: the dense output between `t0` and `t1`, a cubic given by its end values
/// and end slopes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step<const N: usize> {
    /// Start of the step, s.
    pub t0: f64,
    /// State at the start of the step.
    pub y0: SVector<f64, N>,
    /// Slope of the dense output at `t0`.
    pub f0: SVector<f64, N>,
    /// End of the step, s.
    pub t1: f64,
    /// State at the end of the step.
    pub y1: SVector<f64, N>,
    /// Slope of the dense output at `t1`.
    pub f1: SVector<f64, N>,
}

impl<const N: usize> Step<N> {
    /// The cubic Hermite interpolant of component `i` over this step.
    pub fn component(&self, i: usize) -> Cubic {
        Cubic::hermite(
            self.t0, self.t1, self.y0[i], self.y1[i], self.f0[i], self.f1[i],
        )
    }

    /// Cheap bounds `(lo, hi)` on component `i` of the interpolant over the step: the Hermite
    /// value basis is a convex combination of the end values and each slope basis function is at
    /// most 4/27 in magnitude. They let the extremum search skip steps that cannot matter.
    #[inline]
    pub(crate) fn bounds(&self, i: usize) -> (f64, f64) {
        let slack = 4.0 / 27.0 * (self.t1 - self.t0) * (self.f0[i].abs() + self.f1[i].abs());
        (
            self.y0[i].min(self.y1[i]) - slack,
            self.y0[i].max(self.y1[i]) + slack,
        )
    }

    /// The step cut at `t` (`t0 ≤ t ≤ t1`): the same cubic on `[t0, t]`, since a cubic is fixed by
    /// its values and slopes at two points. A stretch ends with it at an event inside a step.
    pub(crate) fn until(&self, t: f64) -> Self {
        let h = self.t1 - self.t0;
        if h <= 0.0 || t >= self.t1 {
            return *self;
        }
        let s = ((t - self.t0) / h).max(0.0);
        let s2 = s * s;
        // Derivatives of the Hermite basis with respect to t.
        let d00 = (6.0 * s2 - 6.0 * s) / h;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d11 = 3.0 * s2 - 2.0 * s;
        Self {
            t1: t.max(self.t0),
            y1: self.interpolate(t.max(self.t0)),
            f1: self.y0 * d00 + self.f0 * d10 - self.y1 * d00 + self.f1 * d11,
            ..*self
        }
    }

    /// The full state at time `t` (`t0 ≤ t ≤ t1`; outside it extrapolates).
    pub(crate) fn interpolate(&self, t: f64) -> SVector<f64, N> {
        let h = self.t1 - self.t0;
        if h <= 0.0 {
            return self.y1;
        }
        let s = (t - self.t0) / h;
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        self.y0 * h00 + self.f0 * (h10 * h) + self.y1 * h01 + self.f1 * (h11 * h)
    }
}

/// What the observer wants after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Control {
    Continue,
    Stop,
}

/// How an integration call ended. Not an error type: failure is a status the caller maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    /// Reached the requested end time.
    Finished,
    /// The observer asked to stop after the step ending at `t`.
    Stopped {
        /// End of the last step, s.
        t: f64,
    },
    /// The step size fell below the minimum at time `t` (error test or Newton failure).
    StepSizeTooSmall {
        /// Where it happened, s.
        t: f64,
    },
    /// `max_steps` reached at time `t`.
    TooManySteps {
        /// Where it happened, s.
        t: f64,
    },
    /// The right-hand side returned a non-finite value at time `t` that step-size reduction
    /// could not cure.
    NonFinite {
        /// Where it happened, s.
        t: f64,
    },
}
