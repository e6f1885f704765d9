//! `optimize`: the fastest-braking design under a pressure limit (SPEC §3).
//!
//! Design variables (each optional, `--free`): spool opening, spool response time, throttle areas
//! in lines A and B. Problems:
//!
//! * braking time: minimise `t_b(d)` subject to `peak(d) ≤ pmax` and `v(d) ≥ v_req`, where
//!   without an explicit speed `v_req` is the highest steady speed of the baseline (t_sp = 0, no
//!   throttles, opening found by bisection: [`baseline`]) — the paper's own reading of Fig. 6;
//! * speed: maximise `v(d)` subject to `peak(d) ≤ pmax` and `t_b(d) ≤ tmax`.
//!
//! A design whose run leaves the stroke is infeasible, not an error. Braking time jumps where one
//! oscillation swing drops below v_stop, so a local method alone gets stuck. The search runs:
//!
//! 1. the baseline bisection (its runs are kept: they are designs like any other);
//! 2. a warm start: the local phase from the baseline, which is feasible and sits on the active
//!    limits (peak at pmax, speed at v_req), so a few steps give a good design. It runs when the
//!    baseline lies in the searched box (not, e.g., with t_sp bounded away from 0 or with the
//!    opening fixed);
//! 3. the global phase (module `infill`): a small seeded Latin hypercube per space (with
//!    throttles over their box, and without throttles), plus the baseline's corner of each space
//!    the warm start did not begin in, then simulations placed where kriging models of the
//!    objective and the limits expect the most feasible improvement, to find other basins;
//! 4. the local phase again from the global phase's best runs that beat the local answers of
//!    their basin, and from the best run of each basin not yet searched.
//!
//! The local phase is a model-based trust region (module `trust`): a quadratic model of the
//! objective and linear models of the constraints, least-squares fitted to the evaluated designs
//! near the centre, and the step from an elastic QP solved by Clarabel. Constraints are handled as
//! constraints: in the QP, and in the acceptance of a step by feasibility rules (Deb 2000): a
//! feasible design beats an infeasible one, two infeasible designs compare by their normalised
//! violation, two feasible ones by the objective — no penalty weights. Evaluations are cached
//! on the exact design, and the sample is drawn from a seeded generator, so a run is
//! reproducible bit for bit whatever the thread count.
//!
//! The search sees one evaluation per design ("design → [`Evaluation`]", [`optimize_with`]).
//! Over an operating envelope (masses × directions × uncertainty corners, module [`envelope`])
//! that evaluation is the worst case over the envelope's points, and [`robust`] runs the search
//! by outer approximation on the points that bind, checks the answer with real oil, and measures
//! its fragility and reliability ([`optimize_envelope`]). Module `verdict` names the violated
//! and the active limits.

mod constraints;
pub mod envelope;
mod evaluator;
mod global;
mod infill;
mod local;
pub mod montecarlo;
mod observe;
pub mod robust;
mod search;
mod space;
mod state;
mod subspace;
mod summary;
mod trust;
mod verdict;

pub use envelope::{Envelope, Masses, Positions, Uncertain};
pub(crate) use global::{seeded_latin_hypercube, SplitMix};
pub(crate) use infill::{propose, Region, Samples, EI_STOP};
pub use robust::{optimize_envelope, RobustResult, RobustSettings};
pub use space::{throttle_brief, throttle_statement, DesignSpace, DesignSpaceError};
pub use summary::{CornerCase, MassCurve};
pub use verdict::{bounds_active, ActiveLimit, BoundSide, Violation, ACTIVE_TOLERANCE};

pub use search::{
    alternatives_of, given_design, optimize, optimize_with, other_basin, FrontierPoint, Objective,
    OptimizeError, OptimizeResult, PhaseRun, Settings, SettingsError, SettingsField,
    BASIN_SPEED_RATIO,
};
pub use state::SearchState;

use crate::metrics::Metrics;
use crate::problem::Problem;
use crate::simulate::{simulate, Options, SimError};
use crate::units::Dim;
use std::cell::RefCell;

/// A design variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// The spool opening.
    Opening,
    /// The spool response time.
    ResponseTime,
    /// The throttle area on port A.
    ThrottleA,
    /// The throttle area on port B.
    ThrottleB,
    /// Cracking pressure of the cross-port relief valves; free only on request.
    ReliefPressure,
}

impl Var {
    /// Every variable `--free` accepts.
    pub(crate) const ALL: [Var; 5] = [
        Var::Opening,
        Var::ResponseTime,
        Var::ThrottleA,
        Var::ThrottleB,
        Var::ReliefPressure,
    ];
    /// Free by default.
    pub const DEFAULT_FREE: [Var; 4] = [
        Var::Opening,
        Var::ResponseTime,
        Var::ThrottleA,
        Var::ThrottleB,
    ];

    /// Parameter name (as in `--free` and problem files).
    pub(crate) fn name(self) -> &'static str {
        match self {
            Var::Opening => "opening",
            Var::ResponseTime => "response_time",
            Var::ThrottleA => "throttle_a",
            Var::ThrottleB => "throttle_b",
            Var::ReliefPressure => "relief_pressure",
        }
    }

    pub(crate) fn from_name(s: &str) -> Option<Var> {
        Var::ALL.into_iter().find(|v| v.name() == s)
    }

    /// Default bounds, SI: opening 0.05–1 mm, response time 0–50 ms, throttles
    /// 1–200 mm²; relief cracking pressure 1–40 MPa.
    pub fn default_bounds(self) -> (f64, f64) {
        match self {
            Var::Opening => (0.05e-3, 1.0e-3),
            Var::ResponseTime => (0.0, 0.050),
            Var::ThrottleA | Var::ThrottleB => (1e-6, 200e-6),
            Var::ReliefPressure => (1e6, 40e6),
        }
    }

    /// The dimension of the variable's values.
    pub(crate) fn dim(self) -> Dim {
        match self {
            Var::Opening => Dim::Length,
            Var::ResponseTime => Dim::Time,
            Var::ThrottleA | Var::ThrottleB => Dim::Area,
            Var::ReliefPressure => Dim::Pressure,
        }
    }

    /// Throttle areas are searched on a log scale (their effect is multiplicative).
    pub(crate) fn log_scale(self) -> bool {
        matches!(self, Var::ThrottleA | Var::ThrottleB)
    }
}

/// A concrete design (SPEC §4 JSON `design`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Design {
    /// The spool's opening, m.
    pub opening_m: f64,
    /// The valve's response time t_sp (0: an instant spool), s.
    pub response_time_s: f64,
    /// Throttle area on port A (null: none), m².
    pub throttle_a_m2: Option<f64>,
    /// Throttle area on port B (null: none), m².
    pub throttle_b_m2: Option<f64>,
    /// Relief-valve cracking pressure (null: no relief valves).
    pub relief_pressure_pa: Option<f64>,
}

impl Design {
    /// The problem's own design.
    pub fn of(p: &Problem) -> Self {
        Self {
            opening_m: p.params.opening,
            response_time_s: p.params.response_time,
            throttle_a_m2: p.params.throttle_a,
            throttle_b_m2: p.params.throttle_b,
            relief_pressure_pa: p.params.relief_pressure,
        }
    }

    /// Apply to a copy of the problem.
    pub fn apply(&self, base: &Problem) -> Problem {
        let mut p = base.clone();
        p.params.opening = self.opening_m;
        p.params.response_time = self.response_time_s;
        p.params.throttle_a = self.throttle_a_m2;
        p.params.throttle_b = self.throttle_b_m2;
        p.params.relief_pressure = self.relief_pressure_pa;
        p
    }

    /// The value of a design variable (`None`: a throttle or relief valve that is absent).
    pub(crate) fn get(&self, var: Var) -> Option<f64> {
        match var {
            Var::Opening => Some(self.opening_m),
            Var::ResponseTime => Some(self.response_time_s),
            Var::ThrottleA => self.throttle_a_m2,
            Var::ThrottleB => self.throttle_b_m2,
            Var::ReliefPressure => self.relief_pressure_pa,
        }
    }

    /// Set a design variable.
    pub(crate) fn set(&mut self, var: Var, x: f64) {
        match var {
            Var::Opening => self.opening_m = x,
            Var::ResponseTime => self.response_time_s = x,
            Var::ThrottleA => self.throttle_a_m2 = Some(x),
            Var::ThrottleB => self.throttle_b_m2 = Some(x),
            Var::ReliefPressure => self.relief_pressure_pa = Some(x),
        }
    }

    /// Bit-exact cache key.
    fn key(&self) -> [u64; 5] {
        let o = |x: Option<f64>| x.map_or(u64::MAX, f64::to_bits);
        [
            self.opening_m.to_bits(),
            self.response_time_s.to_bits(),
            o(self.throttle_a_m2),
            o(self.throttle_b_m2),
            o(self.relief_pressure_pa),
        ]
    }
}

/// A simulated design.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The design evaluated.
    pub design: Design,
    /// The run's metrics, or why it failed (end of stroke, solver failure): then the design is
    /// infeasible.
    pub run: Result<Metrics, SimError>,
}

impl Evaluation {
    /// The metrics of a run that succeeded.
    pub fn metrics(&self) -> Option<Metrics> {
        self.run.as_ref().ok().copied()
    }

    /// Why the run failed, if it did.
    pub(crate) fn failure(&self) -> Option<&SimError> {
        self.run.as_ref().err()
    }
}

/// Simulate one design on the base problem.
pub fn evaluate(base: &Problem, d: &Design) -> Evaluation {
    Evaluation {
        design: *d,
        run: simulate(&d.apply(base), &Options::default()).map(|sim| sim.metrics),
    }
}

/// The stroke margin a design must keep when none is given, as a fraction of the stroke: the rod
/// comes no closer than this to either end during the run.
pub const DEFAULT_STROKE_MARGIN_FRACTION: f64 = 0.02;

/// The normalised violation of a design whose run failed (end of stroke, solver failure) or
/// ended on an end stop (the stop brakes, not the valve): larger than a run that succeeded
/// plausibly has (1000 % over a limit), so that the feasibility rules rank it after every such
/// run, and finite, so that two failed runs compare equal.
pub(crate) const FAILED_RUN_VIOLATION: f64 = 10.0;

/// Relative slack of a steady-speed requirement taken from the baseline: a design with the
/// baseline's opening has the baseline's steady speed to within ~1e-7 relative (integration
/// noise: the speed is read before the falling edge, which the response time does not touch;
/// the converged kernel bounds its error at 1e-4), so requiring the baseline's speed exactly would refuse
/// such a design by a few parts in 10⁸.
pub(crate) const BASELINE_SPEED_SLACK: f64 = 1e-6;

/// The steady speed a design must reach when the requirement is the baseline's `speed_m_s`.
pub fn baseline_speed_requirement(speed_m_s: f64) -> f64 {
    speed_m_s * (1.0 - BASELINE_SPEED_SLACK)
}

/// The limits a design must meet. Each gives a normalised constraint value `g ≤ 0` (a fraction
/// of its limit: `g = 0.05` is 5 % beyond it): peak pressure `peak/pmax − 1` (the cycle's
/// highest pressure with the supply level at a stall, `Metrics::rating_pressure_pa`), stroke margin
/// `1 − margin/margin_req`, steady speed `1 − |v|/v_req`, braking time `t_b/tmax − 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Peak-pressure limit, Pa.
    pub pmax_pa: f64,
    /// Smallest distance to either end of the stroke, m (`None`: not limited).
    pub stroke_margin_m: Option<f64>,
    /// Required steady speed, m/s (`None`: not limited).
    pub min_speed_m_s: Option<f64>,
    /// Braking-time limit, s (`None`: not limited).
    pub max_braking_time_s: Option<f64>,
    /// Highest steady speed allowed, m/s (`None`: not capped): the top of a speed band.
    pub max_speed_m_s: Option<f64>,
}

impl Limits {
    /// The constraint values `g_k` of the limits that are set, in the order peak pressure,
    /// stroke margin, steady speed, braking time, speed cap.
    pub(crate) fn values(&self, m: &Metrics) -> Vec<f64> {
        let mut g = vec![m.rating_pressure_pa / self.pmax_pa - 1.0];
        g.extend(self.stroke_margin_m.map(|r| 1.0 - m.stroke_margin_m / r));
        g.extend(
            self.min_speed_m_s
                .map(|v| 1.0 - m.steady_speed_m_s.abs() / v),
        );
        g.extend(self.max_braking_time_s.map(|t| m.braking_time_s / t - 1.0));
        g.extend(
            self.max_speed_m_s
                .map(|v| m.steady_speed_m_s.abs() / v - 1.0),
        );
        g
    }

    /// The normalised violation `Σ max(g_k, 0)` of a run that succeeded without end contact.
    pub(crate) fn violation_of(&self, m: &Metrics) -> f64 {
        self.values(m).iter().map(|g| g.max(0.0)).sum()
    }

    /// The normalised violation of an evaluated design: 0 when it meets every limit,
    /// `FAILED_RUN_VIOLATION` when its run failed or ended on an end stop.
    pub fn violation(&self, e: &Evaluation) -> f64 {
        e.metrics()
            .filter(|m| m.end_contact_time_s.is_none())
            .map_or(FAILED_RUN_VIOLATION, |m| self.violation_of(&m))
    }
}

/// The baseline: response time 0, no throttles, the largest opening whose braking peak stays
/// within `pmax` (bisection on the opening: the peak grows with it, paper Fig. 6).
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// The baseline design's evaluation.
    pub evaluation: Evaluation,
    /// Simulations used.
    pub evaluations: usize,
    /// Every simulation of the search, in order (the optimizer's models reuse them).
    pub trail: Vec<Evaluation>,
}

/// What an optimize answer is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum OptimizeOutcome {
    /// A design meets every limit: the recommendation.
    Recommended,
    /// No design meets the limits: the closest one and its violations.
    Infeasible,
    /// No instant-spool design meets the limits, so there is no baseline to take the speed
    /// requirement (or the braking-time limit) from: the user must give it.
    NoBaseline,
}

/// Why there is no baseline.
#[derive(Debug, Clone, PartialEq)]
pub enum BaselineOutcome {
    /// A baseline exists.
    Found(Baseline),
    /// Even the smallest opening exceeds the limit (or fails): the closest evaluated design.
    Infeasible(Evaluation),
}

/// The baseline's own limits: the peak within pmax, the run clear of the stroke ends by the
/// required margin (a design that would need more stroke than there is sets no speed: a looser
/// pmax must never make the baseline, and with it the whole problem, infeasible).
fn baseline_ok(e: &Evaluation, pmax: f64, stroke_margin_m: f64) -> bool {
    e.metrics().is_some_and(|m| {
        m.rating_pressure_pa <= pmax
            && m.end_contact_time_s.is_none()
            && m.stroke_margin_m >= stroke_margin_m
    })
}

/// The baseline bisection stops when the opening is known to this fraction of its upper bound.
pub(crate) const BASELINE_OPENING_TOLERANCE: f64 = 1e-6;

/// The stroke margin required when none is given: [`DEFAULT_STROKE_MARGIN_FRACTION`] of the
/// problem's stroke, m.
pub(crate) fn default_stroke_margin(base: &Problem) -> f64 {
    DEFAULT_STROKE_MARGIN_FRACTION * base.params.stroke
}

/// Find the baseline design for a pressure limit, keeping the default stroke margin
/// (`baseline_with` on the plain simulation).
pub fn baseline(
    base: &Problem,
    pmax_pa: f64,
    opening_bounds: (f64, f64),
) -> Result<BaselineOutcome, OptimizeError> {
    let simulate = |d: &Design| evaluate(base, d);
    baseline_with(
        &simulate,
        pmax_pa,
        default_stroke_margin(base),
        opening_bounds,
    )
}

/// The baseline through any evaluation of a design (one scenario, or the worst case over an
/// operating envelope): the largest opening in `opening_bounds` whose peak stays within `pmax`
/// and whose run keeps `stroke_margin_m` from either end (both get tighter as the opening
/// grows). The smallest and the largest opening, then a bisection between them
/// ([`crate::numerics::bisect`], argmin's executor) until the opening is known to
/// [`BASELINE_OPENING_TOLERANCE`] of its upper bound.
pub(crate) fn baseline_with(
    simulate: &(dyn Fn(&Design) -> Evaluation + Sync),
    pmax_pa: f64,
    stroke_margin_m: f64,
    opening_bounds: (f64, f64),
) -> Result<BaselineOutcome, OptimizeError> {
    let peak_ok = |e: &Evaluation, pmax: f64| baseline_ok(e, pmax, stroke_margin_m);
    let (lo, hi) = opening_bounds;
    let design = |o: f64| Design {
        opening_m: o,
        response_time_s: 0.0,
        throttle_a_m2: None,
        throttle_b_m2: None,
        relief_pressure_pa: None,
    };
    let trail = RefCell::new(Vec::new());
    let eval = |o: f64| {
        let e = simulate(&design(o));
        trail.borrow_mut().push(e.clone());
        e
    };
    let found = |evaluation: Evaluation, trail: Vec<Evaluation>| {
        Ok(BaselineOutcome::Found(Baseline {
            evaluation,
            evaluations: trail.len(),
            trail,
        }))
    };
    let low = eval(lo);
    if !peak_ok(&low, pmax_pa) {
        return Ok(BaselineOutcome::Infeasible(low));
    }
    let high = eval(hi);
    if peak_ok(&high, pmax_pa) {
        return found(high, trail.into_inner());
    }
    let tolerance = BASELINE_OPENING_TOLERANCE * hi;
    let pass = boundary(
        lo,
        low,
        hi,
        high,
        tolerance,
        &eval,
        &|e| peak_ok(e, pmax_pa),
        &|e| e.metrics().map(|m| m.peak_pressure_pa - pmax_pa),
    );
    found(pass, trail.into_inner())
}

/// The largest passing point of a monotone test between `a` (passes, evaluated as `ea`) and
/// `b` (fails, `eb`), to `tolerance`, by regula falsi on the signed measure (the peak's excess
/// over pmax), Illinois-modified (Dowell & Jarratt, *BIT* 11, 1971): the end that stays twice
/// has its measure halved, so both ends close in. A step within `tolerance/2` of an end probes
/// 0.9·`tolerance` beyond it instead, which closes the bracket when the estimate is that good;
/// a run without a measure (failed, or short of the stroke margin) and any step that did not
/// halve the bracket in two are bisection steps, so the bracket shrinks at least as fast as by
/// bisection every other step. Returns the passing run at the end.
#[allow(clippy::too_many_arguments)] // the bracket's two ends with their runs, and the test
fn boundary(
    mut a: f64,
    mut ea: Evaluation,
    mut b: f64,
    eb: Evaluation,
    tolerance: f64,
    eval: &dyn Fn(f64) -> Evaluation,
    passes: &dyn Fn(&Evaluation) -> bool,
    measure: &dyn Fn(&Evaluation) -> Option<f64>,
) -> Evaluation {
    let (mut fa, mut fb) = (measure(&ea), measure(&eb));
    let mut side = 0i8;
    let mut width_before = [f64::INFINITY; 2];
    while (b - a).abs() > tolerance {
        let w = (b - a).abs();
        let halving = w <= 0.5 * width_before[0];
        let secant = match (fa, fb) {
            (Some(fa), Some(fb)) if fb > fa && halving => Some(a - fa * (b - a) / (fb - fa)),
            _ => None,
        };
        let dir = (b - a).signum();
        let c = match secant {
            Some(c) if (c - a) * dir < 0.5 * tolerance => a + 0.9 * tolerance * dir,
            Some(c) if (b - c) * dir < 0.5 * tolerance => b - 0.9 * tolerance * dir,
            Some(c) => c,
            None => 0.5 * (a + b),
        };
        width_before = [width_before[1], w];
        let e = eval(c);
        if passes(&e) {
            (a, ea, fa) = (c, e.clone(), measure(&e));
            if side == 1 {
                fb = fb.map(|f| 0.5 * f);
            }
            side = 1;
        } else {
            (b, fb) = (c, measure(&e).filter(|f| *f > 0.0));
            if side == -1 {
                fa = fa.map(|f| 0.5 * f);
            }
            side = -1;
        }
    }
    ea
}
