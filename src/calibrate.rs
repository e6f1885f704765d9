//! Calibration: fit uncertain numeric parameters (dead volumes, friction parameters, bulk
//! modulus, … any numeric parameter of [`crate::params`]) to a measured series by weighted least
//! squares within bounds.
//!
//! **Residuals.** For signal s with n_s samples and measured RMS `R_s = √(Σ y²/n_s)`:
//! `r_i = (Y_model,i − Y_exp,i) / (R_s · √n_s)`, so the cost `½‖r‖² = ½ Σ_s (RMSE_s / R_s)²`
//! weighs every signal equally whatever its unit and sample count (R_s is floored at the
//! signal's resolution, [`crate::validate::Signal::floor`]).
//!
//! **Method.** Levenberg–Marquardt with Marquardt's diagonal scaling,
//! `(JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr`, forward-difference Jacobian (columns computed in parallel
//! with rayon, step `FD_STEP · max(|θ|, 0.01·(hi − lo))` with `FD_STEP` = 1e-2, taken backwards at the upper bound),
//! and projection of every trial point onto the bounds. A parameter sitting on a bound whose
//! gradient points outwards is held there for that iteration (projected LM with an active
//! set), so the step is not wasted against the bound. A trial whose simulation fails (e.g. the
//! rod reaches the end of the stroke) counts as a rejected step. Stops when the relative cost
//! decrease or the scaled step falls below 1e-10, or after `max_iterations`. The method is an
//! argmin `Solver` run by argmin's `Executor` over an `IterState` (θ, residuals, cost); the
//! termination reason is argmin's ([`Calibration::termination`]).
//!
//! **Uncertainty.** Standard error of each parameter from the Jacobian at the optimum:
//! `cov = s²·(JᵀJ)⁻¹`, `s² = ‖r‖² / (N − p)` (N residuals, p parameters); `None` when JᵀJ is
//! singular or N ≤ p. It is the local, linearised figure, meaningful when residuals are
//! noise-like; on noise-free synthetic data it only reflects integration error.
//!
//! **Default bounds.** The parameter's allowed range ([`crate::params`]) intersected with
//! `[θ₀/10, 10·θ₀]` around the start value θ₀ (`[10·θ₀, θ₀/10]` when θ₀ < 0). A dead volume
//! starting at 0 gets `[0, S·L]` (the swept volume of its chamber); any other parameter starting
//! at 0 needs explicit bounds.

use crate::params::{spec, ParamSpec};
use crate::problem::{InputError, Problem};
use crate::simulate::SimError;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::validate::{compare, model_at, Measured, ModelSeries, SignalFit};
use argmin::core::{
    Error as ArgminError, Executor, IterState, Problem as ArgminProblem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Relative forward-difference step of the Jacobian. The adaptive integrator makes the
/// residuals noisy at the rtol level (the step sequence changes with the parameter); at 1e-3 that
/// noise spoilt the Jacobian (40 iterations crawling along the dead-volume valley), 1e-2 to 3e-2
/// converge in 8–10 iterations to 0.02 % (tests/validate.rs).
pub(crate) const FD_STEP: f64 = 1e-2;

/// Parameters that do not shape the time history and cannot be fitted.
pub(crate) const NOT_FITTABLE: [&str; 4] =
    ["rtol", "end_time", "permissible_pressure", "stop_speed"];

/// One parameter to fit and its bounds (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct FreeParam {
    /// The parameter's name.
    pub name: &'static str,
    /// Its start value (the problem's), SI.
    pub start: f64,
    /// Lower bound of the search, SI.
    pub lo: f64,
    /// Upper bound of the search, SI.
    pub hi: f64,
}

/// CalibrateSettings of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CalibrateSettings {
    pub max_iterations: usize,
}

impl Default for CalibrateSettings {
    fn default() -> Self {
        Self { max_iterations: 40 }
    }
}

/// Why the free parameters of a calibration are not usable.
#[derive(Debug, Clone, PartialEq)]
pub enum SetupError {
    /// Not a parameter at all (a name in the free list).
    Unknown(InputError),
    /// A parameter that does not shape the time history (`NOT_FITTABLE`).
    NotFittable {
        /// The parameter's name.
        name: String,
    },
    /// An optional parameter that is absent: there is no start value.
    Absent {
        /// The parameter's name.
        name: String,
    },
    /// A start value of 0 gives no default bounds to scale.
    ZeroStart {
        /// The parameter's name.
        name: String,
    },
    /// A parameter listed twice in the free list.
    ListedTwice {
        /// The parameter's name.
        name: String,
    },
    /// The free list is empty.
    NoneFree,
    /// A bound outside the parameter's allowed range.
    BoundOutOfRange {
        /// The parameter's name.
        name: String,
        /// The bound as given.
        value: String,
        /// The parameter's allowed range.
        range: String,
    },
    /// A lower bound not below the upper one.
    BoundsNotIncreasing {
        /// The parameter's name.
        name: String,
    },
    /// Bounds given for a parameter that is not free.
    BoundsNotFree {
        /// The parameter's name.
        name: String,
    },
}

impl Describe for SetupError {
    fn describe(&self, s: &dyn Spelling) -> String {
        let free = s.spell(Setting::Name("free"));
        let bounds = s.spell(Setting::Name("bounds"));
        match self {
            Self::Unknown(e) => format!("{free}: {e}"),
            Self::NotFittable { name } => {
                format!("{name}: does not shape the time history and cannot be fitted")
            }
            Self::Absent { name } => format!(
                "{name}: is absent (none) in this problem: give it a start value with {}",
                s.spell(Setting::AnyParameter)
            ),
            Self::ZeroStart { name } => format!(
                "{name}: starts at 0, so no default bounds can be scaled from it: give {bounds} {name}=LO..HI"
            ),
            Self::ListedTwice { name } => format!("{free}: {name} is listed twice"),
            Self::NoneFree => format!("{free}: name at least one parameter to fit"),
            Self::BoundOutOfRange { name, value, range } => {
                format!("{bounds} {name} = {value} is out of range: allowed {range}")
            }
            Self::BoundsNotIncreasing { name } => format!("{bounds} {name}: LO must be below HI"),
            Self::BoundsNotFree { name } => {
                format!("{bounds} {name}: is not among the {free} parameters")
            }
        }
    }
}

impl std::fmt::Display for SetupError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

impl std::error::Error for SetupError {}

/// Default bounds of `name` for the problem's start value (rules in the module header).
pub(crate) fn default_bounds(problem: &Problem, name: &str) -> Result<(f64, f64), SetupError> {
    let s = fittable(name)?;
    let start = start_value(problem, s.name)?;
    let (lo, hi) = if start > 0.0 {
        (start / 10.0, start * 10.0)
    } else if start < 0.0 {
        (start * 10.0, start / 10.0)
    } else {
        match name {
            "dead_volume_a" => (0.0, problem.area_a() * problem.params.stroke),
            "dead_volume_b" => (0.0, problem.area_b() * problem.params.stroke),
            _ => return Err(SetupError::ZeroStart { name: name.into() }),
        }
    };
    Ok(clip_to_range(s, lo, hi))
}

fn fittable(name: &str) -> Result<&'static ParamSpec, SetupError> {
    let s = spec(name).ok_or_else(|| {
        SetupError::Unknown(crate::problem::unknown(
            name,
            &Default::default(),
            crate::problem::Field::None,
        ))
    })?;
    if NOT_FITTABLE.contains(&name) {
        return Err(SetupError::NotFittable { name: name.into() });
    }
    Ok(s)
}

fn start_value(problem: &Problem, name: &str) -> Result<f64, SetupError> {
    problem
        .get(name)
        .ok_or_else(|| SetupError::Absent { name: name.into() })
}

/// Clip `[lo, hi]` to the allowed range, stepping just inside an open end.
fn clip_to_range(s: &ParamSpec, lo: f64, hi: f64) -> (f64, f64) {
    let b = s.bounds;
    let inside = |v: f64, toward: f64| {
        if b.contains(v) {
            v
        } else {
            let mut w = v;
            for _ in 0..64 {
                w = w + (toward - w) * 1e-9 + (toward - w).signum() * f64::MIN_POSITIVE;
                if b.contains(w) {
                    break;
                }
            }
            w
        }
    };
    let lo = lo.max(b.min);
    let hi = hi.min(b.max);
    (inside(lo, hi), inside(hi, lo))
}

/// The free parameters: `names` with default bounds, replaced by `bounds` where given.
pub(crate) fn free_params(
    problem: &Problem,
    names: &[String],
    bounds: &[(String, f64, f64)],
) -> Result<Vec<FreeParam>, SetupError> {
    let mut out: Vec<FreeParam> = Vec::new();
    for name in names {
        let s = fittable(name)?;
        if out.iter().any(|f| f.name == s.name) {
            return Err(SetupError::ListedTwice { name: name.clone() });
        }
        let start = start_value(problem, s.name)?;
        let (lo, hi) = match bounds.iter().find(|(n, _, _)| n == name) {
            Some(&(_, lo, hi)) => {
                for v in [lo, hi] {
                    if !s.bounds.contains(v) {
                        return Err(SetupError::BoundOutOfRange {
                            name: name.clone(),
                            value: s.violation_text(v),
                            range: s.range_text(),
                        });
                    }
                }
                if lo >= hi {
                    return Err(SetupError::BoundsNotIncreasing { name: name.clone() });
                }
                (lo, hi)
            }
            None => default_bounds(problem, name)?,
        };
        out.push(FreeParam {
            name: s.name,
            start: start.clamp(lo, hi),
            lo,
            hi,
        });
    }
    for (n, _, _) in bounds {
        if !names.contains(n) {
            return Err(SetupError::BoundsNotFree { name: n.clone() });
        }
    }
    if out.is_empty() {
        return Err(SetupError::NoneFree);
    }
    Ok(out)
}

/// Result of a calibration.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The parameters fitted, with their start values and bounds.
    pub free: Vec<FreeParam>,
    /// Fitted values, in the order of `free`, SI.
    pub values: Vec<f64>,
    /// Standard errors, SI (`None`: not identifiable here).
    pub uncertainty: Vec<Option<f64>>,
    /// The signals' comparison before the fit (as `signals`).
    pub before: Vec<SignalFit>,
    /// The signals' comparison after the fit.
    pub after: Vec<SignalFit>,
    /// Cost ½‖r‖² at the start and at the optimum.
    pub cost_before: f64,
    /// Cost ½‖r‖² at the optimum.
    pub cost_after: f64,
    /// Iterations of the fit.
    pub iterations: usize,
    /// Simulations run.
    pub evaluations: usize,
    /// Whether the fit converged.
    pub converged: bool,
    /// Why the fit stopped (argmin's termination status: `SolverConverged` when `converged`,
    /// `MaxItersReached` after `max_iterations`).
    pub termination: TerminationStatus,
    /// Parameters held on a bound at the optimum.
    pub at_bound: Vec<&'static str>,
    /// The problem with the fitted values.
    pub problem: Problem,
    /// The fitted model at the measured times.
    pub model: ModelSeries,
}

struct Fit<'a> {
    base: &'a Problem,
    measured: &'a Measured,
    free: &'a [FreeParam],
    weights: Vec<f64>,
    evaluations: AtomicUsize,
}

impl Fit<'_> {
    fn problem_at(&self, theta: &[f64]) -> Result<Problem, SimError> {
        let mut p = self.base.clone();
        for (f, &v) in self.free.iter().zip(theta) {
            p.set_value(f.name, Some(v))?;
        }
        Ok(p)
    }

    fn residuals(&self, theta: &[f64]) -> Result<(Vec<f64>, ModelSeries), SimError> {
        let p = self.problem_at(theta)?;
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let model = model_at(&p, self.measured)?;
        let mut r = Vec::new();
        for ((ch, m), w) in self
            .measured
            .channels
            .iter()
            .zip(&model.values)
            .zip(&self.weights)
        {
            r.extend(ch.value.iter().zip(m).map(|(e, m)| (m - e) * w));
        }
        Ok((r, model))
    }

    fn jacobian(&self, theta: &[f64], r: &[f64]) -> Result<DMatrix<f64>, SimError> {
        let cols: Vec<Result<Vec<f64>, SimError>> = (0..self.free.len())
            .into_par_iter()
            .map(|j| {
                let f = &self.free[j];
                let h = FD_STEP * theta[j].abs().max(0.01 * (f.hi - f.lo));
                let forward = theta[j] + h <= f.hi;
                let mut t = theta.to_vec();
                t[j] = if forward { theta[j] + h } else { theta[j] - h };
                let step = t[j] - theta[j];
                let (rp, _) = self.residuals(&t)?;
                Ok(rp.iter().zip(r).map(|(a, b)| (a - b) / step).collect())
            })
            .collect();
        let mut j = DMatrix::zeros(r.len(), self.free.len());
        for (k, c) in cols.into_iter().enumerate() {
            j.set_column(k, &DVector::from_vec(c?));
        }
        Ok(j)
    }
}

fn cost(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|v| v * v).sum::<f64>()
}

/// argmin's state of the fit: parameters θ, residuals r and cost ½‖r‖².
type FitState = IterState<Vec<f64>, (), (), (), Vec<f64>, f64>;

/// The first damping λ of Levenberg–Marquardt.
const LAMBDA_START: f64 = 1e-3;
/// λ at which no downhill step is taken to exist at this resolution.
const LAMBDA_MAX: f64 = 1e12;
/// The fit has converged when a step decreases the cost by less than this fraction, or moves no
/// parameter by more than this fraction of its bounds' span.
const TOLERANCE: f64 = 1e-10;

/// Levenberg–Marquardt with Marquardt's scaling and an active set on the bounds, as an argmin
/// [`Solver`] (module header). One iteration: the Jacobian at θ, then λ raised until a trial
/// lowers the cost (λ ÷ 3 after it) or runs away.
struct LevenbergMarquardt<'a> {
    free: &'a [FreeParam],
    lambda: f64,
    converged: bool,
    /// The model at θ (the fitted series when the fit ends).
    model: ModelSeries,
    /// The Jacobian at θ, when no step has moved θ since it was computed.
    jac: Option<DMatrix<f64>>,
}

impl LevenbergMarquardt<'_> {
    /// The damped step on the parameters `idx` (not held on a bound), `None` when the system
    /// is not positive definite.
    fn step(&self, a: &DMatrix<f64>, g: &DVector<f64>, idx: &[usize]) -> Option<DVector<f64>> {
        let m = idx.len();
        let mut sys = DMatrix::zeros(m, m);
        let mut rhs = DVector::zeros(m);
        for (u, &ku) in idx.iter().enumerate() {
            rhs[u] = -g[ku];
            for (w, &kw) in idx.iter().enumerate() {
                sys[(u, w)] = a[(ku, kw)];
            }
            let d = a[(ku, ku)].max(1e-30);
            sys[(u, u)] += self.lambda * d;
        }
        sys.cholesky().map(|ch| ch.solve(&rhs))
    }
}

impl<'f> Solver<&'f Fit<'f>, FitState> for LevenbergMarquardt<'_> {
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<&'f Fit<'f>>,
        mut state: FitState,
    ) -> Result<(FitState, Option<KV>), ArgminError> {
        let free = self.free;
        let p = free.len();
        let (Some(theta), Some(r)) = (state.take_param(), state.take_residuals()) else {
            return Err(ArgminError::msg("the fit starts without parameters"));
        };
        let c = state.get_cost();
        let j = problem.problem("jacobian", |fit| Ok(fit.jacobian(&theta, &r)))??;
        let g = j.tr_mul(&DVector::from_column_slice(&r));
        let a = j.tr_mul(&j);
        self.jac = Some(j);
        // Active set: on a bound with the descent direction (−g) pointing out of the box.
        let idx: Vec<usize> = (0..p)
            .filter(|&k| {
                let out = (theta[k] <= free[k].lo && g[k] > 0.0)
                    || (theta[k] >= free[k].hi && g[k] < 0.0);
                !out
            })
            .collect();
        let keep = |state: FitState, theta, r| Ok((state.param(theta).residuals(r), None));
        if idx.is_empty() {
            self.converged = true;
            return keep(state, theta, r);
        }
        while self.lambda < LAMBDA_MAX {
            let Some(delta) = self.step(&a, &g, &idx) else {
                self.lambda *= 10.0;
                continue;
            };
            let mut trial = theta.clone();
            for (u, &k) in idx.iter().enumerate() {
                trial[k] = (theta[k] + delta[u]).clamp(free[k].lo, free[k].hi);
            }
            let moved = (0..p)
                .map(|k| (trial[k] - theta[k]).abs() / (free[k].hi - free[k].lo))
                .fold(0.0, f64::max);
            if moved < TOLERANCE {
                self.converged = true;
                return keep(state, theta, r);
            }
            // A trial whose simulation fails counts as a rejected step.
            match problem.problem("residuals", |fit| Ok(fit.residuals(&trial)))? {
                Ok((rt, mt)) if cost(&rt) < c => {
                    let ct = cost(&rt);
                    self.converged = c - ct <= TOLERANCE * c || ct < 1e-30;
                    self.model = mt;
                    self.jac = None;
                    self.lambda = (self.lambda / 3.0).max(1e-9);
                    return Ok((state.param(trial).residuals(rt).cost(ct), None));
                }
                _ => self.lambda *= 4.0,
            }
        }
        // λ ran away: no downhill step exists at this resolution.
        self.converged = true;
        keep(state, theta, r)
    }

    fn terminate(&mut self, _state: &FitState) -> TerminationStatus {
        if self.converged {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// A simulation error raised inside argmin's executor, back as itself. The solver raises no
/// other error of its own but a start without parameters, which `calibrate` rules out.
fn sim_error(e: ArgminError) -> SimError {
    e.downcast::<SimError>()
        .unwrap_or(SimError::solver(0.0, "the calibration's solver failed"))
}

/// Each signal's weight in the residuals: one over its RMS (at least the signal's floor) and
/// the square root of its samples, so that every signal counts alike whatever its unit and rate.
fn weights(measured: &Measured) -> Vec<f64> {
    measured
        .channels
        .iter()
        .map(|ch| {
            let n = ch.value.len().max(1) as f64;
            let rms = (ch.value.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
            1.0 / (rms.max(ch.signal.floor()) * n.sqrt())
        })
        .collect()
}

/// The standard error of each of the `p` parameters, `s²·(JᵀJ)⁻¹` with `s² = 2·cost/(n − p)`
/// over `n` residuals (`None` where it is not defined: too few residuals, a singular `JᵀJ`).
fn standard_errors(j: &DMatrix<f64>, n: usize, p: usize, cost: f64) -> Vec<Option<f64>> {
    if n <= p {
        return vec![None; p];
    }
    let s2 = 2.0 * cost / (n - p) as f64;
    match j.tr_mul(j).try_inverse() {
        Some(inv) => (0..p)
            .map(|k| {
                let v = inv[(k, k)] * s2;
                (v.is_finite() && v >= 0.0).then(|| v.sqrt())
            })
            .collect(),
        None => vec![None; p],
    }
}

/// Fit `free` to `measured`, starting from the problem's values (clamped into the bounds).
pub(crate) fn calibrate(
    problem: &Problem,
    measured: &Measured,
    free: &[FreeParam],
    settings: &CalibrateSettings,
) -> Result<Calibration, SimError> {
    let fit = Fit {
        base: problem,
        measured,
        free,
        weights: weights(measured),
        evaluations: AtomicUsize::new(0),
    };
    let p = free.len();
    let theta0: Vec<f64> = free.iter().map(|f| f.start).collect();
    let (r0, start_model) = fit.residuals(&theta0)?;
    let before = compare(measured, &start_model);
    let cost_before = cost(&r0);
    let solver = LevenbergMarquardt {
        free,
        lambda: LAMBDA_START,
        converged: false,
        model: start_model,
        jac: None,
    };
    let res = Executor::new(&fit, solver)
        .configure(|s| {
            s.param(theta0)
                .residuals(r0)
                .cost(cost_before)
                .max_iters(settings.max_iterations as u64)
        })
        .run()
        .map_err(sim_error)?;
    let state = res.state();
    let (Some(theta), Some(r)) = (state.get_param().cloned(), state.get_residuals().cloned())
    else {
        return Err(sim_error(ArgminError::msg(
            "the fit ended without parameters",
        )));
    };
    let c = state.get_cost();
    let iterations = state.get_iter() as usize;
    let termination = state.get_termination_status().clone();
    let converged =
        termination == TerminationStatus::Terminated(TerminationReason::SolverConverged);
    let LevenbergMarquardt { model, jac, .. } = res.solver;
    let j = match jac {
        Some(j) => j,
        None => fit.jacobian(&theta, &r)?,
    };
    let uncertainty = standard_errors(&j, r.len(), p, c);
    let at_bound = free
        .iter()
        .zip(&theta)
        .filter(|(f, &v)| v <= f.lo || v >= f.hi)
        .map(|(f, _)| f.name)
        .collect();
    let fitted = fit.problem_at(&theta)?;
    Ok(Calibration {
        free: free.to_vec(),
        values: theta,
        uncertainty,
        after: compare(measured, &model),
        before,
        cost_before,
        cost_after: c,
        iterations,
        evaluations: fit.evaluations.load(Ordering::Relaxed),
        converged,
        termination,
        at_bound,
        problem: fitted,
        model,
    })
}
