//! Recommendations safe to build (issue 13): the optimisation over an operating [`Envelope`],
//! checked with real oil, with its fragility and (optionally) its reliability measured.
//!
//! The search drivers optimise one evaluation per design; here that evaluation is the worst case
//! over a set of envelope points ([`super::envelope::worst_case`]), and the set grows by outer
//! approximation (the cutting-plane method of semi-infinite programming, Blankenship & Falk
//! 1976): search on the *active* points, verify the answer at every point, add the points where
//! it is worst or violates a limit, search again (warm-started from the last answer) until the
//! verification finds nothing new. So the answer meets every limit at every point while the
//! search simulates only the few points that bind (typically the heaviest mass in each
//! direction at one or two corners of the uncertainty box). A mass interval is then scanned
//! between its check points at the worst parameter set of each direction, and a mass worse
//! than the check points joins the envelope (another round).
//!
//! * Baseline (instant spool, no throttles, opening by bisection): the same outer approximation,
//!   so that the worst envelope peak is at pmax and every point keeps the stroke margin; its
//!   slowest extension speed is the required speed, its worst braking time the speed
//!   objective's limit.
//! * Real oil: under paper physics every design point has a peak check with realistic physics
//!   (cavitating oil, entrained air, end stops); a design whose realistic peak exceeds pmax is
//!   infeasible unless the check is waived ([`RobustSettings::realistic_check`]).
//! * Fragility ([`Robustness`]): braking time and peak over the envelope at ±1 % of each free
//!   variable (±0.5 ms of the response time). Among the designs found within
//!   [`NEAR_BEST_FRACTION`] of the best worst-case braking time, the one with the smallest spread
//!   is recommended.
//! * Reliability ([`Reliability`], with samples): a Monte Carlo check of the recommended design,
//!   uniform over the masses, directions and uncertainty box; the probability that the peak
//!   exceeds pmax with its Wilson 95 % interval, and the braking-time median and 95th percentile.

use super::envelope::{worst_case, Envelope, Masses, Point, Role};
use super::montecarlo::{reliability_from, run_samples, SampleOutcome};
use super::{
    baseline_speed_requirement, baseline_with, default_stroke_margin, optimize_with, ActiveLimit,
    BaselineOutcome, Design, Evaluation, Limits, Objective, OptimizeError, OptimizeResult,
    Settings, Var, Violation,
};
use crate::metrics::{Metrics, CAVITATION_PRESSURE_PA};
use crate::numerics::histogram::Histogram;
use crate::problem::{Physics, Problem};
use crate::progress::{Observer, Phase};
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::study::shard::Shard;
use crate::units::{format_quantity, Dim};
use rayon::prelude::*;

/// The ranges the paper studied (§5): masses, openings, response times. A design or mass outside
/// them is an extrapolation of the model's validation.
pub const PAPER_MASS_KG: (f64, f64) = (17.0, 57.0);
pub const PAPER_OPENING_M: (f64, f64) = (0.12e-3, 0.52e-3);
pub const PAPER_RESPONSE_TIME_S: (f64, f64) = (0.0, 0.050);

/// Designs within this fraction of the best worst-case braking time compete on fragility.
pub const NEAR_BEST_FRACTION: f64 = 0.01;
/// Relative step of a free design variable in the fragility check.
pub const FRAGILITY_STEP: f64 = 0.01;
/// Step of the response time in the fragility check, s.
pub const FRAGILITY_RESPONSE_TIME_STEP_S: f64 = 0.5e-3;
/// A braking-time spread above this fraction of the braking time is a fragile answer.
pub const FRAGILE_SPREAD_FRACTION: f64 = 0.05;
/// Masses scanned per direction between an interval's ends after the search.
pub const INTERVAL_SCAN_MASSES: usize = 9;

/// Settings of [`optimize_envelope`] beyond the optimizer's. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSettings {
    /// Check the peak with realistic physics at every design point (under paper physics)
    /// [true]; false waives it (`allow_cavitation`), and the answer says so.
    pub realistic_check: bool,
    /// Monte Carlo samples of the recommended design \[0: none\] (at most
    /// [`MAX_SAMPLES`](super::montecarlo::MAX_SAMPLES) in one run).
    pub samples: usize,
    /// Simulate only this shard's samples \[None: all\]: the statistics are then left to the
    /// merge of the shards' parts ([`super::montecarlo`]); `reliability` is `None`.
    pub sample_shard: Option<Shard>,
    /// Search rounds of the outer approximation at most \[4\].
    pub max_rounds: usize,
    /// Designs near the best compared by fragility, the best included \[3\].
    pub fragility_candidates: usize,
    /// No search: judge the problem's own design over the envelope (`report --no-optimize`)
    /// [false]. Its limits are pmax and, only when a speed is given, that speed.
    pub given: bool,
}

impl Default for RobustSettings {
    fn default() -> Self {
        Self {
            realistic_check: true,
            samples: 0,
            sample_shard: None,
            max_rounds: 4,
            fragility_candidates: 3,
            given: false,
        }
    }
}

/// The worst case over the envelope and where it is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Worst {
    pub braking_time_s: f64,
    pub peak_pressure_pa: f64,
    /// Index into the envelope's points of the longest braking time.
    pub braking_time_at: usize,
    /// Index of the highest (design-point) peak.
    pub peak_pressure_at: usize,
}

/// How the envelope was covered.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Coverage {
    /// Points the last search round simulated every design at.
    pub searched_points: usize,
    /// Points the answer was verified at (design points and real-oil checks).
    pub checked_points: usize,
    /// Masses checked, kg.
    pub masses_kg: Vec<f64>,
    /// Masses scanned per direction at the worst parameter set (intervals only), kg.
    pub scanned_masses_kg: Vec<f64>,
    pub rounds: usize,
}

/// The real-oil check: the design with realistic physics at its worst point.
#[derive(Debug, Clone, PartialEq)]
pub struct Realistic {
    pub evaluation: Evaluation,
    pub at: Point,
    /// The check does not decide feasibility (`allow_cavitation`).
    pub waived: bool,
}

/// Fragility of the recommended design (issue 13, item 4).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Robustness {
    /// Worst-case braking time of the design itself, s.
    pub braking_time_s: f64,
    /// Max − min of the worst-case braking time over the design and its neighbours, s.
    pub braking_time_spread_s: f64,
    pub worst_braking_time_s: f64,
    pub worst_peak_pressure_pa: f64,
    /// Neighbours simulated (±step of each free variable).
    pub neighbours: usize,
    /// Designs within 1 % of the best compared (the recommended one has the smallest spread).
    pub candidates: usize,
}

/// Monte Carlo check of the recommended design.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reliability {
    pub samples: usize,
    pub exceedance_probability: f64,
    /// Wilson score interval, 95 %.
    pub exceedance_ci95: [f64; 2],
    pub braking_time_p50_s: f64,
    pub braking_time_p95_s: f64,
    /// Samples whose run failed (counted as exceedances).
    pub failed: usize,
    pub seed: u64,
    /// Histogram of the samples' braking times, s (for the report; failed runs are not in it).
    #[serde(skip)]
    pub braking_time_histogram: Histogram,
    /// Histogram of the samples' peak pressures, Pa.
    #[serde(skip)]
    pub peak_pressure_histogram: Histogram,
}

/// What the user should know about the answer (the `warnings` of the output).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Advice {
    /// The ideal liquid goes below the vapour pressure.
    Cavitation { min_pressure_pa: f64, at: String },
    /// The same design with realistic physics.
    RealisticPeak {
        peak_pressure_pa: f64,
        braking_time_s: Option<f64>,
        pmax_pa: f64,
        at: String,
        waived: bool,
    },
    /// The real-oil check was waived.
    CavitationAllowed,
    /// A design variable or mass outside the paper's studied range.
    Extrapolation {
        name: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
    /// Limits the answer sits on.
    ActiveLimits { limits: Vec<String> },
    /// Braking time spread at ±1 % of the design.
    Fragile {
        braking_time_s: f64,
        braking_time_spread_s: f64,
    },
}

impl Describe for Advice {
    fn describe(&self, s: &dyn Spelling) -> String {
        let p = |x: f64| format_quantity(x, Dim::Pressure);
        match self {
            Self::Cavitation { min_pressure_pa, at } => format!(
                "pressure falls to {} at {at}, below the vapour pressure {}: a real oil cavitates there (the real-oil check below simulates it)",
                p(*min_pressure_pa),
                p(CAVITATION_PRESSURE_PA)
            ),
            Self::RealisticPeak {
                peak_pressure_pa,
                braking_time_s,
                pmax_pa,
                at,
                waived,
            } => {
                let bt = braking_time_s.map_or("failed".into(), |t| format!("{t:.4} s"));
                let verdict = if peak_pressure_pa > pmax_pa {
                    if *waived {
                        format!("over pmax {} (waived by {})", p(*pmax_pa), s.spell(Setting::Name("allow_cavitation")))
                    } else {
                        format!("over pmax {}: not feasible", p(*pmax_pa))
                    }
                } else {
                    format!("within pmax {}", p(*pmax_pa))
                };
                format!(
                    "with realistic physics (cavitating oil, air, end stops) at {at}: peak {}, braking time {bt}, {verdict}",
                    p(*peak_pressure_pa)
                )
            }
            Self::CavitationAllowed => format!(
                "the real-oil check is waived ({}): the design is judged with the ideal liquid only",
                s.spell(Setting::Name("allow_cavitation"))
            ),
            Self::Extrapolation { name, value, lo, hi } => {
                let dim = match *name {
                    "mass" => Dim::Mass,
                    n => Var::from_name(n).map_or(Dim::Length, Var::dim),
                };
                let f = |x: f64| format_quantity(x, dim);
                format!(
                    "{name} {} is outside the paper's studied range {}..{}: the model is extrapolated there",
                    f(*value),
                    f(*lo),
                    f(*hi)
                )
            }
            Self::ActiveLimits { limits } => {
                format!("active limits at the answer: {}", limits.join("; "))
            }
            Self::Fragile {
                braking_time_s,
                braking_time_spread_s,
            } => format!(
                "fragile: ±1 % of a design variable (±0.5 ms of the response time) changes the worst braking time by up to {:.4} s ({:.1} % of {:.4} s); build with margin",
                braking_time_spread_s,
                100.0 * braking_time_spread_s / braking_time_s,
                braking_time_s
            ),
        }
    }
}

impl std::fmt::Display for Advice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// A violated limit and the point where it is worst.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointViolation {
    pub violation: Violation,
    /// Label of the point (`None` for a single-point envelope).
    pub at: Option<String>,
}

/// The answer over an envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustResult {
    /// The optimizer's answer, with `best` and `baseline` their worst cases over the envelope's
    /// design points (for one point: that point's run) and the evaluations of every round.
    pub result: OptimizeResult,
    /// Every point checked (design points, then real-oil checks).
    pub envelope: Envelope,
    /// The recommended design at each point of `envelope`.
    pub points: Vec<Evaluation>,
    pub worst: Option<Worst>,
    pub coverage: Coverage,
    pub realistic: Option<Realistic>,
    pub robustness: Option<Robustness>,
    pub reliability: Option<Reliability>,
    /// The Monte Carlo samples' outcomes with their global indices (only the shard's with
    /// [`RobustSettings::sample_shard`]; empty without samples).
    pub samples: Vec<(usize, SampleOutcome)>,
    pub warnings: Vec<Advice>,
    pub active_limits: Vec<ActiveLimit>,
    /// Every unmet limit (empty when feasible).
    pub violations: Vec<PointViolation>,
}

/// Observer that keeps every evaluation of a round and passes the rest on.
struct Collect<'a, O> {
    inner: &'a mut O,
    offset: usize,
    seen: Vec<Evaluation>,
}

impl<O: Observer<Evaluation> + Send> Observer<Evaluation> for Collect<'_, O> {
    fn progress(&mut self, phase: Phase, done: usize, total: Option<usize>) {
        self.inner.progress(phase, self.offset + done, total);
    }
    fn finished(&mut self, n: usize, e: &Evaluation) {
        self.seen.push(e.clone());
        self.inner.finished(self.offset + n, e);
    }
}

/// Indices of design points to start from: the lightest and heaviest mass of each direction at
/// the nominal parameters.
fn initial_points(env: &Envelope) -> Vec<usize> {
    let (lo, hi) = env.masses.range();
    let mut v: Vec<usize> = env
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.role == Role::Design && p.corner.is_none())
        .filter(|(_, p)| p.mass_kg == lo || p.mass_kg == hi)
        .map(|(i, _)| i)
        .collect();
    if v.is_empty() {
        v.push(0);
    }
    v
}

/// The real-oil twin of each design point in `idx` (same scenario, peak check).
fn with_twins(env: &Envelope, idx: &[usize]) -> Vec<usize> {
    let mut out = idx.to_vec();
    for &i in idx {
        let p = &env.points[i];
        if let Some(j) = env.points.iter().position(|q| {
            q.role == Role::PeakCheck
                && q.mass_kg == p.mass_kg
                && q.direction == p.direction
                && q.corner == p.corner
        }) {
            if !out.contains(&j) {
                out.push(j);
            }
        }
    }
    out
}

/// Worst-case evaluation over the design points only (the paper-physics answer).
fn design_worst(env: &Envelope, d: &Design, evals: &[Evaluation]) -> Evaluation {
    let keep: Vec<usize> = (0..env.len())
        .filter(|&i| env.points[i].role == Role::Design)
        .collect();
    let sub = env.subset(&keep);
    let e: Vec<Evaluation> = keep.iter().map(|&i| evals[i].clone()).collect();
    worst_case(&sub, d, &e)
}

/// Points where `evals` (of one design at every point of `env`) breaks `limits` or is worse
/// than `bound` in braking time: for each limit the worst point.
fn offenders(env: &Envelope, evals: &[Evaluation], limits: &Limits, bound_s: f64) -> Vec<usize> {
    let mut out = Vec::new();
    if let Some(i) = evals.iter().position(|e| e.run.is_err()) {
        out.push(i);
    }
    let ms: Vec<(usize, Metrics)> = evals
        .iter()
        .enumerate()
        .filter_map(|(i, e)| e.metrics().map(|m| (i, m)))
        .collect();
    let design = |i: &usize| env.points[*i].role == Role::Design;
    let arg = |f: &dyn Fn(&Metrics) -> f64, only_design: bool| {
        ms.iter()
            .filter(|(i, _)| !only_design || design(i))
            .max_by(|a, b| f(&a.1).total_cmp(&f(&b.1)))
            .map(|(i, m)| (*i, f(m)))
    };
    if let Some((i, v)) = arg(&|m| m.peak_pressure_pa, false) {
        if v > limits.pmax_pa {
            out.push(i);
        }
    }
    // Realistic peaks separately (their own worst), so both kinds join.
    if let Some((i, v)) = ms
        .iter()
        .filter(|(i, _)| !design(i))
        .map(|(i, m)| (*i, m.peak_pressure_pa))
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        if v > limits.pmax_pa {
            out.push(i);
        }
    }
    if let Some(r) = limits.stroke_margin_m {
        if let Some((i, v)) = arg(&|m| -m.stroke_margin_m, true) {
            if -v < r {
                out.push(i);
            }
        }
    }
    if let Some(r) = limits.min_speed_m_s {
        let dir = env.speed_direction();
        if let Some((i, v)) = ms
            .iter()
            .filter(|(i, _)| design(i) && env.points[*i].direction == dir)
            .map(|(i, m)| (*i, m.steady_speed_m_s.abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        {
            if v < r {
                out.push(i);
            }
        }
    }
    if let Some((i, v)) = arg(&|m| m.braking_time_s, true) {
        if v > bound_s || limits.max_braking_time_s.is_some_and(|t| v > t) {
            out.push(i);
        }
    }
    if let Some((i, _)) = ms
        .iter()
        .find(|(i, m)| design(i) && m.end_contact_time_s.is_some())
    {
        out.push(*i);
    }
    out
}

fn add_new(active: &mut Vec<usize>, new: &[usize]) -> bool {
    let mut grew = false;
    for &i in new {
        if !active.contains(&i) {
            active.push(i);
            grew = true;
        }
    }
    grew
}

/// The baseline over the design points of `env` by outer approximation.
fn envelope_baseline(
    env: &Envelope,
    s: &Settings,
    stroke_margin: f64,
    observer: &mut dyn FnMut(usize),
) -> Result<(BaselineOutcome, usize), OptimizeError> {
    let mut active = initial_points(env);
    let mut sims = 0;
    loop {
        let sub = env.subset(&active);
        let f = |d: &Design| sub.evaluate(d);
        let out = baseline_with(&f, s.pmax_pa, stroke_margin, s.space.opening_bounds())?;
        sims += match &out {
            BaselineOutcome::Found(b) => b.evaluations * sub.len(),
            BaselineOutcome::Infeasible(_) => 2 * sub.len(),
        };
        observer(sims);
        let BaselineOutcome::Found(b) = &out else {
            return Ok((out, sims));
        };
        if env.len() == sub.len() {
            return Ok((out, sims));
        }
        let all = env.evaluate_points(&b.evaluation.design);
        sims += env.len();
        let limits = Limits {
            pmax_pa: s.pmax_pa,
            stroke_margin_m: Some(stroke_margin),
            min_speed_m_s: None,
            max_braking_time_s: None,
        };
        let new = offenders(env, &all, &limits, f64::INFINITY);
        if !add_new(&mut active, &new) {
            let mut b = b.clone();
            b.evaluation = worst_case(env, &b.evaluation.design, &all);
            return Ok((BaselineOutcome::Found(b), sims));
        }
    }
}

/// The fragility of `d` over `env`'s points: ±step of each free variable.
fn robustness_of(env: &Envelope, s: &Settings, center: &Evaluation) -> Option<Robustness> {
    let m0 = center.metrics()?;
    let d = center.design;
    let mut neighbours = Vec::new();
    for &(var, lo, _) in &s.space.vars {
        let Some(x) = d.get(var) else { continue };
        let step = if var == Var::ResponseTime {
            FRAGILITY_RESPONSE_TIME_STEP_S
        } else {
            FRAGILITY_STEP * x
        };
        for sign in [-1.0, 1.0] {
            let mut n = d;
            let v = x + sign * step;
            n.set(
                var,
                if var == Var::ResponseTime {
                    v.max(0.0)
                } else {
                    v.max(lo.min(x) * 0.5)
                },
            );
            neighbours.push(n);
        }
    }
    let evals: Vec<Evaluation> = neighbours.par_iter().map(|n| env.evaluate(n)).collect();
    let mut lo = m0.braking_time_s;
    let mut hi = m0.braking_time_s;
    let mut peak = m0.peak_pressure_pa;
    for e in &evals {
        match e.metrics() {
            Some(m) => {
                lo = lo.min(m.braking_time_s);
                hi = hi.max(m.braking_time_s);
                peak = peak.max(m.peak_pressure_pa);
            }
            None => hi = f64::INFINITY,
        }
    }
    Some(Robustness {
        braking_time_s: m0.braking_time_s,
        braking_time_spread_s: hi - lo,
        worst_braking_time_s: hi,
        worst_peak_pressure_pa: peak,
        neighbours: evals.len(),
        candidates: 1,
    })
}

/// Wilson score interval for `k` successes of `n` at 95 %.
pub fn wilson95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / den;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    [(c - h).max(0.0), (c + h).min(1.0)]
}

/// The `q` quantile (0..1) of sorted values, linear interpolation.
pub(super) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// The optimisation over `env` (its design points): see the module docs. The observer sees
/// every round's progress.
pub fn optimize_envelope<O: Observer<Evaluation> + Send>(
    base: &Problem,
    s: &Settings,
    env: &Envelope,
    rs: &RobustSettings,
    observer: &mut O,
) -> Result<RobustResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    let stroke_margin = s
        .stroke_margin_m
        .unwrap_or(default_stroke_margin(base))
        .max(1e-9);
    let realistic_check = rs.realistic_check && base.physics == Physics::Paper;
    let mut design_env = env.clone();
    let mut check_env = if realistic_check {
        design_env.with_realistic_check(base)?
    } else {
        design_env.clone()
    };

    // 1. The baseline over the whole envelope.
    observer.progress(Phase::Baseline, 0, None);
    let (base_out, mut sims) = envelope_baseline(&design_env, s, stroke_margin, &mut |n| {
        observer.progress(Phase::Baseline, n, None)
    })?;
    let base_metrics = match &base_out {
        BaselineOutcome::Found(b) => b.evaluation.metrics(),
        BaselineOutcome::Infeasible(_) => None,
    };
    let mut round_settings = s.clone();
    match s.objective {
        Objective::BrakingTime => {
            round_settings.speed_m_s = s
                .speed_m_s
                .or(base_metrics.map(|m| baseline_speed_requirement(m.steady_speed_m_s.abs())))
        }
        Objective::Speed => {
            round_settings.tmax_s = s.tmax_s.or(base_metrics.map(|m| m.braking_time_s))
        }
    }

    // 2. Rounds of search on the active points, verification on all of them.
    // Real-oil twins join only where verification finds them binding.
    let mut active = initial_points(&check_env);
    let mut rounds = 0;
    let mut scanned: Vec<f64> = Vec::new();
    let mut last: Option<(OptimizeResult, Vec<Evaluation>, Vec<Evaluation>)> = None;
    let mut scanned_once = false;
    if rs.given {
        let d = Design::of(base);
        let all = check_env.evaluate_points(&d);
        sims += check_env.len();
        let best = design_worst(&check_env, &d, &all);
        let own = best.metrics().map(|m| m.steady_speed_m_s.abs());
        let required = s.speed_m_s.or(own).unwrap_or(0.0);
        let limits = Limits {
            pmax_pa: s.pmax_pa,
            stroke_margin_m: None,
            min_speed_m_s: (required > 0.0).then_some(required),
            max_braking_time_s: None,
        };
        let violation = limits.violation(&best);
        let r = OptimizeResult {
            feasible: violation == 0.0,
            required_speed_m_s: required,
            tmax_s: None,
            best,
            violation,
            baseline: None,
            frontier: Vec::new(),
            evaluations: sims,
            phases: Vec::new(),
            limits,
        };
        last = Some((r, all, Vec::new()));
        rounds = rs.max_rounds;
    }
    while rounds < rs.max_rounds.max(1) {
        rounds += 1;
        let sub = check_env.subset(&active);
        let f = |d: &Design| sub.evaluate(d);
        let mut collect = Collect {
            inner: observer,
            offset: sims,
            seen: Vec::new(),
        };
        let mut r = optimize_with(base, &round_settings, &f, &mut collect)?;
        let seen = collect.seen;
        sims += r.evaluations * sub.len();
        let all = check_env.evaluate_points(&r.best.design);
        sims += check_env.len();
        let active_bt = r.best.metrics().map_or(f64::INFINITY, |m| m.braking_time_s);
        let new = if r.feasible || sub.len() == check_env.len() {
            offenders(&check_env, &all, &r.limits, active_bt * (1.0 + 1e-9))
        } else {
            Vec::new()
        };
        r.evaluations = sims;
        let grew = add_new(&mut active, &with_twins(&check_env, &new));
        last = Some((r, all, seen));
        if grew && rounds < rs.max_rounds {
            // Warm start from the last answer; a small fresh sample guards the basin.
            round_settings.starts = vec![last
                .as_ref()
                .map(|l| l.0.best.design)
                .unwrap_or(Design::of(base))];
            round_settings.samples_per_var = 4;
            round_settings.local_starts = 2;
            continue;
        }
        // 3. A mass interval: scan between the check points at each direction's worst set.
        if let (Masses::Interval { lo_kg, hi_kg }, false, Some((r, all, _))) =
            (&design_env.masses, scanned_once, &last)
        {
            scanned_once = true;
            if r.feasible && lo_kg < hi_kg {
                let (lo, hi) = (*lo_kg, *hi_kg);
                let n = INTERVAL_SCAN_MASSES;
                let masses: Vec<f64> = (0..n)
                    .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
                    .collect();
                let mut probes = Vec::new();
                for &dir in &design_env.directions {
                    let worst = (0..check_env.len())
                        .filter(|&i| {
                            check_env.points[i].role == Role::Design
                                && check_env.points[i].direction == dir
                        })
                        .max_by(|&a, &b| {
                            let t = |i: usize| {
                                all[i].metrics().map_or(f64::INFINITY, |m| m.braking_time_s)
                            };
                            t(a).total_cmp(&t(b))
                        });
                    if let Some(w) = worst {
                        for &m in &masses {
                            probes.push(Point {
                                mass_kg: m,
                                ..check_env.points[w].clone()
                            });
                        }
                    }
                }
                scanned = masses.clone();
                let d = r.best.design;
                let evals: Vec<(f64, Option<Metrics>)> = probes
                    .par_iter()
                    .map(|p| {
                        let m = Envelope::scenario(base, p)
                            .ok()
                            .and_then(|q| super::evaluate(&q, &d).metrics());
                        (p.mass_kg, m)
                    })
                    .collect();
                sims += evals.len();
                let wm = design_worst(&check_env, &d, all).metrics();
                let worse: Vec<f64> = evals
                    .iter()
                    .filter(|(_, m)| match (m, wm) {
                        (None, _) => true,
                        (Some(m), Some(w)) => {
                            m.braking_time_s > w.braking_time_s * (1.0 + 1e-3)
                                || m.peak_pressure_pa > s.pmax_pa
                                || m.stroke_margin_m < stroke_margin
                        }
                        (Some(_), None) => false,
                    })
                    .map(|(m, _)| *m)
                    .collect();
                if let Some(&m) = worse.first() {
                    design_env.add_mass(base, m)?;
                    check_env = if realistic_check {
                        design_env.with_realistic_check(base)?
                    } else {
                        design_env.clone()
                    };
                    // Indices shift: restart the active set from the worst points of the last
                    // answer on the grown envelope.
                    let all2 = check_env.evaluate_points(&d);
                    sims += check_env.len();
                    active = initial_points(&check_env);
                    let off = offenders(&check_env, &all2, &r.limits, 0.0);
                    add_new(&mut active, &with_twins(&check_env, &off));
                    if rounds < rs.max_rounds {
                        continue;
                    }
                }
            }
        }
        break;
    }
    let Some((mut r, mut all, seen)) = last else {
        unreachable!("at least one round runs")
    };

    // 4. Fragility: among the designs within 1 % of the best, the least fragile.
    let sub_active = check_env.subset(&active);
    let mut robustness = None;
    if r.feasible && !rs.given {
        let best_bt = r.best.metrics().map_or(f64::INFINITY, |m| m.braking_time_s);
        let best_speed = r.best.metrics().map_or(0.0, |m| m.steady_speed_m_s.abs());
        let mut cands: Vec<Evaluation> = vec![sub_active.evaluate(&r.best.design)];
        for e in &seen {
            if cands.len() >= rs.fragility_candidates {
                break;
            }
            // Near the best by the objective: braking time, or speed for the speed objective.
            let near = |m: Metrics| match s.objective {
                Objective::BrakingTime => m.braking_time_s <= best_bt * (1.0 + NEAR_BEST_FRACTION),
                Objective::Speed => {
                    m.steady_speed_m_s.abs() >= best_speed * (1.0 - NEAR_BEST_FRACTION)
                }
            };
            let ok = r.limits.violation(e) == 0.0 && e.metrics().is_some_and(near);
            let distinct = cands.iter().all(|c| {
                let (u, v) = (
                    s.space.encode(&vals(&c.design, s)),
                    s.space.encode(&vals(&e.design, s)),
                );
                u.iter().zip(&v).any(|(a, b)| (a - b).abs() > 0.02)
            });
            if ok && distinct {
                cands.push(e.clone());
            }
        }
        let n_cands = cands.len();
        let mut scored: Vec<(Evaluation, Robustness)> = cands
            .iter()
            .filter_map(|c| robustness_of(&sub_active, s, c).map(|rb| (c.clone(), rb)))
            .collect();
        sims += scored
            .iter()
            .map(|(_, rb)| rb.neighbours * sub_active.len())
            .sum::<usize>();
        scored.sort_by(|a, b| {
            a.1.braking_time_spread_s
                .total_cmp(&b.1.braking_time_spread_s)
        });
        if let Some((pick, _)) = scored.first() {
            if pick.design != r.best.design {
                let all2 = check_env.evaluate_points(&pick.design);
                sims += check_env.len();
                let w = design_worst(&check_env, &pick.design, &all2);
                let real_ok = offenders(&check_env, &all2, &r.limits, f64::INFINITY).is_empty();
                if real_ok && r.limits.violation(&w) == 0.0 {
                    r.best = w;
                    all = all2;
                }
            }
        }
        // The recommended design's fragility over every point.
        let design_only: Vec<usize> = (0..check_env.len())
            .filter(|&i| check_env.points[i].role == Role::Design)
            .collect();
        let denv = check_env.subset(&design_only);
        let center = design_worst(&check_env, &r.best.design, &all);
        robustness = robustness_of(&denv, s, &center).map(|mut rb| {
            rb.candidates = n_cands;
            rb
        });
        sims += robustness
            .as_ref()
            .map_or(0, |rb| rb.neighbours * denv.len());
    }

    // The frontier's designs were judged on the searched points: re-judge them on every one.
    if design_env.len() > 1 {
        for f in &mut r.frontier {
            let Some(d) = f.design else { continue };
            let each = check_env.evaluate_points(&d);
            sims += check_env.len();
            let w = design_worst(&check_env, &d, &each).metrics();
            f.braking_time_s = w.map(|m| m.braking_time_s);
            f.peak_pressure_pa = w.map(|m| m.peak_pressure_pa);
            f.steady_speed_m_s = w.map(|m| m.steady_speed_m_s);
        }
    }

    // 5. The answer: the paper-physics worst case, the real-oil check, the verdict.
    let best_design = r.best.design;
    r.best = design_worst(&check_env, &best_design, &all);
    if let BaselineOutcome::Found(b) = &base_out {
        r.baseline = Some(b.evaluation.clone());
    }
    let single = design_env.len() == 1;
    let label = |i: usize| check_env.points[i].label(&check_env);
    let mut violations: Vec<PointViolation> = Vec::new();
    let design_idx: Vec<usize> = (0..check_env.len())
        .filter(|&i| check_env.points[i].role == Role::Design)
        .collect();
    for v in r.limits.violations(&r.best) {
        let at = (!single).then(|| {
            let pick = |f: &dyn Fn(&Metrics) -> f64| {
                design_idx
                    .iter()
                    .copied()
                    .filter(|&i| all[i].metrics().is_some())
                    .max_by(|&a, &b| {
                        let (x, y) = (
                            all[a].metrics().map(|m| f(&m)),
                            all[b].metrics().map(|m| f(&m)),
                        );
                        x.unwrap_or(f64::MIN).total_cmp(&y.unwrap_or(f64::MIN))
                    })
            };
            let i = match &v {
                Violation::Pmax { .. } => pick(&|m| m.peak_pressure_pa),
                Violation::StrokeMargin { .. } => pick(&|m| -m.stroke_margin_m),
                Violation::Speed { .. } => pick(&|m| -m.steady_speed_m_s.abs()),
                Violation::BrakingTime { .. } => pick(&|m| m.braking_time_s),
                Violation::EndContact { .. } => design_idx.iter().copied().find(|&i| {
                    all[i]
                        .metrics()
                        .is_some_and(|m| m.end_contact_time_s.is_some())
                }),
                _ => design_idx.iter().copied().find(|&i| all[i].run.is_err()),
            };
            i.map(label).unwrap_or_default()
        });
        violations.push(PointViolation { violation: v, at });
    }
    // The real-oil check at its worst point.
    let realistic = {
        let checks: Vec<usize> = (0..check_env.len())
            .filter(|&i| check_env.points[i].role == Role::PeakCheck)
            .collect();
        let worst_check = checks.iter().copied().max_by(|&a, &b| {
            let p = |i: usize| {
                all[i]
                    .metrics()
                    .map_or(f64::INFINITY, |m| m.peak_pressure_pa)
            };
            p(a).total_cmp(&p(b))
        });
        match worst_check {
            Some(i) => Some(Realistic {
                evaluation: all[i].clone(),
                at: check_env.points[i].clone(),
                waived: false,
            }),
            None if base.physics == Physics::Paper => {
                // Waived: still simulated at the worst design point, to say what it would be.
                let i = design_idx
                    .iter()
                    .copied()
                    .max_by(|&a, &b| {
                        let p = |i: usize| {
                            all[i]
                                .metrics()
                                .map_or(f64::INFINITY, |m| m.peak_pressure_pa)
                        };
                        p(a).total_cmp(&p(b))
                    })
                    .unwrap_or(0);
                let at = Point {
                    physics: Physics::Realistic,
                    role: Role::PeakCheck,
                    ..check_env.points[i].clone()
                };
                let q = Envelope::scenario(base, &at)?;
                sims += 1;
                Some(Realistic {
                    evaluation: super::evaluate(&q, &best_design),
                    at,
                    waived: true,
                })
            }
            None => None,
        }
    };
    if let Some(rc) = &realistic {
        let over = rc
            .evaluation
            .metrics()
            .is_none_or(|m| m.peak_pressure_pa > s.pmax_pa || m.end_contact_time_s.is_some());
        if over && !rc.waived {
            violations.push(PointViolation {
                violation: match rc.evaluation.metrics() {
                    Some(m) => Violation::RealisticPeak {
                        peak_pressure_pa: m.peak_pressure_pa,
                        pmax_pa: s.pmax_pa,
                    },
                    None => Violation::RunFailed {
                        reason: format!(
                            "with realistic physics: {}",
                            rc.evaluation
                                .failure()
                                .map(ToString::to_string)
                                .unwrap_or_default()
                        ),
                    },
                },
                at: Some(rc.at.label(&check_env)),
            });
        }
    }
    r.feasible = violations.is_empty() && r.feasible;
    if !r.feasible && r.violation == 0.0 {
        r.violation = violations.len() as f64 * 1e-3;
    }

    let worst = (!single).then(|| {
        let arg = |f: &dyn Fn(&Metrics) -> f64| {
            design_idx
                .iter()
                .copied()
                .max_by(|&a, &b| {
                    let v = |i: usize| all[i].metrics().map_or(f64::INFINITY, |m| f(&m));
                    v(a).total_cmp(&v(b))
                })
                .unwrap_or(0)
        };
        let (bi, pi) = (arg(&|m| m.braking_time_s), arg(&|m| m.peak_pressure_pa));
        Worst {
            braking_time_s: all[bi].metrics().map_or(f64::NAN, |m| m.braking_time_s),
            peak_pressure_pa: all[pi].metrics().map_or(f64::NAN, |m| m.peak_pressure_pa),
            braking_time_at: bi,
            peak_pressure_at: pi,
        }
    });

    // The Monte Carlo check: every sample, or a shard's (then the statistics are the merge's).
    let samples = if rs.samples > 0 {
        run_samples(
            base,
            &design_env,
            &best_design,
            s.pmax_pa,
            (rs.samples, s.seed),
            rs.sample_shard,
        )
    } else {
        Vec::new()
    };
    sims += samples.len();
    let reliability = (rs.samples > 0 && rs.sample_shard.is_none())
        .then(|| reliability_from(samples.iter().map(|(_, o)| o), s.seed));

    // Warnings.
    let mut warnings = Vec::new();
    if let Some(m) = r.best.metrics() {
        if base.physics == Physics::Paper && m.min_pressure_pa < CAVITATION_PRESSURE_PA {
            let i = design_idx
                .iter()
                .copied()
                .min_by(|&a, &b| {
                    let v = |i: usize| {
                        all[i]
                            .metrics()
                            .map_or(f64::INFINITY, |m| m.min_pressure_pa)
                    };
                    v(a).total_cmp(&v(b))
                })
                .unwrap_or(0);
            warnings.push(Advice::Cavitation {
                min_pressure_pa: m.min_pressure_pa,
                at: label(i),
            });
        }
    }
    if let Some(rc) = &realistic {
        if rc.waived {
            warnings.push(Advice::CavitationAllowed);
        }
        warnings.push(Advice::RealisticPeak {
            peak_pressure_pa: rc
                .evaluation
                .metrics()
                .map_or(f64::NAN, |m| m.peak_pressure_pa),
            braking_time_s: rc.evaluation.metrics().map(|m| m.braking_time_s),
            pmax_pa: s.pmax_pa,
            at: rc.at.label(&check_env),
            waived: rc.waived,
        });
    }
    let d = &r.best.design;
    let ranges: [(&'static str, Option<f64>, (f64, f64)); 2] = [
        ("opening", Some(d.opening_m), PAPER_OPENING_M),
        (
            "response_time",
            Some(d.response_time_s),
            PAPER_RESPONSE_TIME_S,
        ),
    ];
    for (name, v, (lo, hi)) in ranges {
        if let Some(v) = v.filter(|v| *v < lo * (1.0 - 1e-9) || *v > hi * (1.0 + 1e-9)) {
            warnings.push(Advice::Extrapolation {
                name,
                value: v,
                lo,
                hi,
            });
        }
    }
    let (mlo, mhi) = design_env.masses.range();
    for m in [mlo, mhi] {
        if m < PAPER_MASS_KG.0 || m > PAPER_MASS_KG.1 {
            warnings.push(Advice::Extrapolation {
                name: "mass",
                value: m,
                lo: PAPER_MASS_KG.0,
                hi: PAPER_MASS_KG.1,
            });
        }
    }
    let active_limits = match r.best.metrics() {
        Some(m) if r.feasible => r.limits.active(&m, d, &s.space),
        _ => Vec::new(),
    };
    if !active_limits.is_empty() {
        warnings.push(Advice::ActiveLimits {
            limits: active_limits.iter().map(ToString::to_string).collect(),
        });
    }
    if let Some(rb) = &robustness {
        if rb.braking_time_spread_s > FRAGILE_SPREAD_FRACTION * rb.braking_time_s {
            warnings.push(Advice::Fragile {
                braking_time_s: rb.braking_time_s,
                braking_time_spread_s: rb.braking_time_spread_s,
            });
        }
    }
    r.evaluations = sims;
    let coverage = Coverage {
        searched_points: active.len(),
        checked_points: check_env.len(),
        masses_kg: {
            let mut v: Vec<f64> = design_env.points.iter().map(|p| p.mass_kg).collect();
            v.sort_by(f64::total_cmp);
            v.dedup();
            v
        },
        scanned_masses_kg: scanned,
        rounds,
    };
    Ok(RobustResult {
        result: r,
        envelope: check_env,
        points: all,
        worst,
        coverage,
        realistic,
        robustness,
        reliability,
        samples,
        warnings,
        active_limits,
        violations,
    })
}

/// The values of the free variables of `s` in `d` (an absent throttle at its lower bound).
fn vals(d: &Design, s: &Settings) -> Vec<f64> {
    s.space
        .vars
        .iter()
        .map(|&(v, lo, _)| d.get(v).unwrap_or(lo))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_hand_values() {
        // 0 of 100: [0, 3.70 %]; 5 of 100: [2.15 %, 11.2 %] (z = 1.96).
        let [a, b] = wilson95(0, 100);
        assert!(a.abs() < 1e-9 && (b - 0.0370).abs() < 1e-4, "{a} {b}");
        let [a, b] = wilson95(5, 100);
        assert!(
            (a - 0.0215).abs() < 1e-4 && (b - 0.1118).abs() < 1e-4,
            "{a} {b}"
        );
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert!((quantile(&v, 0.95) - 4.8).abs() < 1e-12);
    }
}
