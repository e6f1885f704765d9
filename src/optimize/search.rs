//! The search: a cached, parallel evaluator, the warm start from the baseline, the global
//! space-filling phase, the model-based trust-region local phase ([`super::trust`]), and the
//! speed ↔ braking-time frontier.

use super::{
    baseline, baseline_with, default_stroke_margin, evaluate, trust, BaselineOutcome, Design,
    DesignSpace, Evaluation, Limits, Var, FAILED_RUN_VIOLATION,
};
use crate::metrics::Metrics;
use crate::problem::{InputError, Problem};
use crate::progress::{Observer, Phase};
use crate::simulate::SimError;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};
use rayon::prelude::*;
use std::collections::HashMap;

/// What to optimise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Objective {
    /// Minimise braking time subject to peak ≤ pmax and speed ≥ required.
    BrakingTime,
    /// Maximise steady speed subject to peak ≤ pmax and braking time ≤ tmax.
    Speed,
}

/// Optimizer settings. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Peak-pressure limit, Pa (required).
    pub pmax_pa: f64,
    /// Required steady speed, m/s [baseline's speed].
    pub speed_m_s: Option<f64>,
    /// Braking-time limit for the speed objective, s [baseline's braking time].
    pub tmax_s: Option<f64>,
    pub objective: Objective,
    /// Smallest distance the rod may come to either end of the stroke, m
    /// [[`DEFAULT_STROKE_MARGIN_FRACTION`] of the stroke].
    pub stroke_margin_m: Option<f64>,
    /// Free variables with bounds [all four, default bounds].
    pub space: DesignSpace,
    /// Seed of the space-filling sample \[1\].
    pub seed: u64,
    /// Points of the global sample per free variable, per space \[48\] (at least 2·dim + 1;
    /// 1..=10000).
    pub samples_per_var: usize,
    /// Starting points of the local phase taken from the sample, besides the baseline \[3\].
    pub local_starts: usize,
    /// First trust-region radius of the local phase, in the unit cube (∞-norm) [0.2].
    pub initial_radius: f64,
    /// The local phase stops when its radius falls below this, in the unit cube [1e-3].
    pub min_step: f64,
    /// Iterations of one local search at most \[200\].
    pub max_local_iterations: usize,
    /// Required speeds of the frontier, as fractions of the required speed [0.5 … 1.0].
    pub frontier_fractions: Vec<f64>,
    /// Designs the user gave as start points (a value given for a free variable) [none]: they
    /// join the global sample, so the local phase starts from them when they rank among the best.
    pub starts: Vec<Design>,
}

impl Settings {
    /// Defaults for a pressure limit.
    pub fn new(pmax_pa: f64) -> Self {
        Self {
            pmax_pa,
            speed_m_s: None,
            tmax_s: None,
            stroke_margin_m: None,
            objective: Objective::BrakingTime,
            space: DesignSpace {
                vars: Var::DEFAULT_FREE
                    .iter()
                    .map(|&v| (v, v.default_bounds().0, v.default_bounds().1))
                    .collect(),
            },
            seed: 1,
            samples_per_var: 48,
            local_starts: 3,
            initial_radius: 0.2,
            min_step: 1e-3,
            max_local_iterations: 200,
            frontier_fractions: vec![0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
            starts: Vec::new(),
        }
    }
}

/// A field of [`Settings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SettingsField {
    Pmax,
    Speed,
    Tmax,
    StrokeMargin,
    /// The free variables (`space.vars`).
    Free,
    /// The bounds of one free variable.
    Bounds(Var),
    SamplesPerVar,
    MaxLocalIterations,
    InitialRadius,
    MinStep,
    FrontierFractions,
}

impl SettingsField {
    /// The field as a message names it: the limits and the free variables by the setting a
    /// user gives (`pmax`, `free`), the search's own tuning as `Settings::field`.
    fn describe(self, s: &dyn Spelling) -> String {
        let setting = |name| s.spell(Setting::Name(name));
        match self {
            Self::Pmax => setting("pmax"),
            Self::Speed => setting("speed"),
            Self::Tmax => setting("tmax"),
            Self::StrokeMargin => setting("stroke_margin"),
            Self::Free => setting("free"),
            Self::Bounds(v) => format!("bounds of {}", v.name()),
            Self::SamplesPerVar => "Settings::samples_per_var".into(),
            Self::MaxLocalIterations => "Settings::max_local_iterations".into(),
            Self::InitialRadius => "Settings::initial_radius".into(),
            Self::MinStep => "Settings::min_step".into(),
            Self::FrontierFractions => "Settings::frontier_fractions".into(),
        }
    }
}

/// A field of [`Settings`] outside its allowed range.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingsError {
    pub field: SettingsField,
    /// The value, formatted with its unit.
    pub value: String,
    /// The allowed range, in words.
    pub range: &'static str,
}

impl Describe for SettingsError {
    fn describe(&self, s: &dyn Spelling) -> String {
        format!(
            "{} = {} is out of range: allowed {}",
            self.field.describe(s),
            self.value,
            self.range
        )
    }
}

impl std::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

impl std::error::Error for SettingsError {}

/// Why an optimisation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeError {
    /// The base problem is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A setting is outside its range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl OptimizeError {
    /// True when the input is at fault (a bad problem or setting), not a run.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::Input(_) | Self::Settings(_) | Self::Sim(SimError::Input(_))
        )
    }
}

impl Describe for OptimizeError {
    fn describe(&self, s: &dyn Spelling) -> String {
        match self {
            Self::Settings(e) => e.describe(s),
            other => other.to_string(),
        }
    }
}

impl Settings {
    /// Check every field against its allowed range; [`optimize`] calls it first.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let check = |field: SettingsField, value: String, ok: bool, range: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(SettingsError {
                    field,
                    value,
                    range,
                })
            }
        };
        use SettingsField as F;
        let q = format_quantity;
        let pos = |x: f64| x > 0.0 && x.is_finite();
        check(
            F::Pmax,
            q(self.pmax_pa, Dim::Pressure),
            pos(self.pmax_pa),
            "> 0 Pa",
        )?;
        if let Some(v) = self.speed_m_s {
            check(F::Speed, q(v, Dim::Velocity), pos(v), "> 0 m/s")?;
        }
        if let Some(t) = self.tmax_s {
            check(F::Tmax, q(t, Dim::Time), pos(t), "> 0 s")?;
        }
        if let Some(m) = self.stroke_margin_m {
            let ok = m >= 0.0 && m.is_finite();
            check(F::StrokeMargin, q(m, Dim::Length), ok, ">= 0 m")?;
        }
        let n = self.space.vars.len();
        check(
            F::Free,
            n.to_string(),
            n > 0,
            "at least one design variable",
        )?;
        for &(v, lo, hi) in &self.space.vars {
            let ok = lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi;
            let ok = ok && (lo > 0.0 || !v.log_scale());
            let range = "0 <= min < max (min > 0 for a throttle area)";
            check(F::Bounds(v), format!("{lo}..{hi}"), ok, range)?;
        }
        let count = |field, n: usize| check(field, n.to_string(), n >= 1, ">= 1");
        let n = self.samples_per_var;
        // The cap keeps `n · dim` and the sample's memory sane (5·10⁴ runs at most).
        let ok = (1..=10_000).contains(&n);
        check(F::SamplesPerVar, n.to_string(), ok, "1..=10000")?;
        count(F::MaxLocalIterations, self.max_local_iterations)?;
        let r = self.initial_radius;
        check(
            F::InitialRadius,
            r.to_string(),
            r > 0.0 && r <= 0.5,
            "0 < value <= 0.5",
        )?;
        let m = self.min_step;
        check(
            F::MinStep,
            m.to_string(),
            m > 0.0 && m <= r,
            "0 < value <= initial_radius",
        )?;
        for &f in &self.frontier_fractions {
            check(
                F::FrontierFractions,
                f.to_string(),
                f > 0.0 && f <= 1.0,
                "0 < value <= 1",
            )?;
        }
        Ok(())
    }
}

/// One frontier point: the least braking time found at a required speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrontierPoint {
    pub required_speed_m_s: f64,
    pub braking_time_s: Option<f64>,
    pub design: Option<Design>,
    pub peak_pressure_pa: Option<f64>,
    pub steady_speed_m_s: Option<f64>,
}

/// The answer.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeResult {
    pub feasible: bool,
    pub required_speed_m_s: f64,
    pub tmax_s: Option<f64>,
    /// Best design (the closest one by constraint violation when infeasible).
    pub best: Evaluation,
    /// Normalised constraint violation of `best` (0 when feasible).
    pub violation: f64,
    pub baseline: Option<Evaluation>,
    pub frontier: Vec<FrontierPoint>,
    /// Simulations run (cache hits not counted).
    pub evaluations: usize,
    /// The limits `best` was judged against (pmax, the stroke margin, and the required speed or
    /// the braking-time limit): the violated and the active ones are read off them.
    pub limits: Limits,
}

/// Cached parallel evaluator.
struct Evaluator<'a, O: Observer<Evaluation>> {
    /// One design → one evaluation (the simulation; a closed form in the unit tests).
    simulate: &'a (dyn Fn(&Design) -> Evaluation + Sync),
    cache: HashMap<[u64; 5], Evaluation>,
    order: Vec<[u64; 5]>,
    observer: &'a mut O,
    phase: Phase,
    /// Simulations counted before the first batch and not in the cache.
    offset: usize,
}

impl<O: Observer<Evaluation>> Evaluator<'_, O> {
    /// Evaluate a batch (in parallel; results in input order).
    fn batch(&mut self, designs: &[Design]) -> Vec<Evaluation> {
        let mut todo: Vec<Design> = Vec::new();
        for d in designs {
            let k = d.key();
            if !self.cache.contains_key(&k) && !todo.iter().any(|t| t.key() == k) {
                todo.push(*d);
            }
        }
        let simulate = self.simulate;
        let done: Vec<Evaluation> = todo.par_iter().map(simulate).collect();
        for e in done {
            let k = e.design.key();
            self.order.push(k);
            self.observer.finished(self.offset + self.order.len(), &e);
            self.cache.insert(k, e);
        }
        self.observer.progress(self.phase, self.cache.len(), None);
        designs
            .iter()
            .map(|d| self.cache[&d.key()].clone())
            .collect()
    }

    fn all(&self) -> impl Iterator<Item = &Evaluation> {
        self.order.iter().map(|k| &self.cache[k])
    }
}

/// Constraint and objective of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    violation: f64,
    objective: f64,
}

impl Score {
    /// Feasibility rules: lower violation first, then lower objective.
    fn better(&self, o: &Score) -> bool {
        if self.violation > 0.0 || o.violation > 0.0 {
            self.violation < o.violation
        } else {
            self.objective < o.objective
        }
    }
}

/// Objective and the constraint values `g_k` (feasible when all are ≤ 0).
type Values = (f64, [f64; 3]);

/// The constrained problem being solved: the objective and three limits (peak pressure, stroke
/// margin, and steady speed for the braking-time objective or braking time for the speed one).
#[derive(Debug, Clone, Copy)]
struct Constraints {
    objective: Objective,
    limits: Limits,
}

impl Constraints {
    fn new(objective: Objective, pmax: f64, v_req: f64, tmax: f64, stroke_margin: f64) -> Self {
        let (min_speed_m_s, max_braking_time_s) = match objective {
            Objective::BrakingTime => (Some(v_req), None),
            Objective::Speed => (None, Some(tmax)),
        };
        Self {
            objective,
            limits: Limits {
                pmax_pa: pmax,
                stroke_margin_m: Some(stroke_margin),
                min_speed_m_s,
                max_braking_time_s,
            },
        }
    }

    fn score(&self, e: &Evaluation) -> Score {
        // A failed run (end of stroke), or one that ends on an end stop, is infeasible with a
        // large fixed violation.
        match self.model_values(e) {
            Some((objective, _)) => Score {
                violation: self.limits.violation(e),
                objective,
            },
            None => Score {
                violation: FAILED_RUN_VIOLATION,
                objective: f64::INFINITY,
            },
        }
    }

    /// Objective and the three constraint values `g_k ≤ 0` ([`Limits::values`]).
    fn values(&self, m: &Metrics) -> Values {
        let objective = match self.objective {
            Objective::BrakingTime => m.braking_time_s,
            Objective::Speed => -m.steady_speed_m_s.abs(),
        };
        let g = self.limits.values(m);
        (objective, [g[0], g[1], g[2]])
    }

    /// Objective and constraint values of a run the local models may use: one that succeeded
    /// without end contact.
    fn model_values(&self, e: &Evaluation) -> Option<Values> {
        e.metrics()
            .filter(|m| m.end_contact_time_s.is_none())
            .map(|m| self.values(&m))
    }
}

/// SplitMix64: a small seeded generator for the sample (reproducible, no dependency).
pub(super) struct SplitMix(pub(super) u64);
impl SplitMix {
    /// The next number, uniform in [0, 1).
    pub(super) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Latin hypercube sample of `n` points in `dim` dimensions.
fn latin_hypercube(n: usize, dim: usize, rng: &mut SplitMix) -> Vec<Vec<f64>> {
    let mut pts = vec![vec![0.0; dim]; n];
    for j in 0..dim {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let k = (rng.next_f64() * (i + 1) as f64) as usize;
            perm.swap(i, k.min(i));
        }
        for (i, p) in pts.iter_mut().enumerate() {
            p[j] = (perm[i] as f64 + rng.next_f64()) / n as f64;
        }
    }
    pts
}

fn design_of(space: &DesignSpace, fixed: &Design, u: &[f64]) -> Design {
    let mut d = *fixed;
    for (&(var, _, _), x) in space.vars.iter().zip(space.decode(u)) {
        d.set(var, x);
    }
    d
}

/// Unit-cube coordinates of an evaluated design in a (sub)space whose other variables are
/// `fixed`'s; `None` when the design lies outside it: a fixed value differs, a free throttle is
/// absent, or a free value is outside its bounds (the bisection's runs, at t_sp = 0, are not in
/// a box whose response time starts above 0).
fn coords_of(space: &DesignSpace, fixed: &Design, d: &Design) -> Option<Vec<f64>> {
    let (mut probe, mut reference) = (*d, *fixed);
    let mut x = Vec::with_capacity(space.vars.len());
    for &(var, lo, hi) in &space.vars {
        let v = d.get(var)?;
        // Decoding from the unit cube may round by an ulp or so.
        let tol = 1e-9 * (hi - lo);
        if !(lo - tol..=hi + tol).contains(&v) {
            return None;
        }
        x.push(v);
        // Free variables take part in the comparison with a common value.
        probe.set(var, 0.0);
        reference.set(var, 0.0);
    }
    (probe.key() == reference.key()).then(|| space.encode(&x))
}

/// One local search: a model-based trust region ([`super::trust`]) in one (sub)space.
struct Local<'a> {
    prob: &'a Constraints,
    space: &'a DesignSpace,
    fixed: Design,
    settings: &'a Settings,
}

impl Local<'_> {
    /// From `u` (evaluated as `cur`) until the radius falls below `min_step`: each iteration fits
    /// the models to the evaluated designs within 2Δ, takes the QP step and keeps it when the
    /// simulated design is better by the feasibility rules (Δ doubles, up to 0.5, when the step
    /// used at least half of it), else halves Δ. A coordinate no evaluated design in the window spans
    /// by Δ/2 first gets a point at ±Δ along it (all such points in one parallel batch).
    fn search<O: Observer<Evaluation>>(
        &self,
        ev: &mut Evaluator<O>,
        mut u: Vec<f64>,
        mut cur: Evaluation,
    ) -> Evaluation {
        let s = self.settings;
        let dim = u.len();
        let mut delta = s.initial_radius;
        let mut iterations = 0;
        while delta >= s.min_step && iterations < s.max_local_iterations {
            iterations += 1;
            let Some((f_c, g_c)) = self.prob.model_values(&cur) else {
                // A failed centre has no values to anchor the models to.
                break;
            };
            let window: Vec<(Vec<f64>, Option<Values>)> = ev
                .all()
                .filter_map(|e| {
                    let p = coords_of(self.space, &self.fixed, &e.design)?;
                    let near = p.iter().zip(&u).all(|(a, b)| (a - b).abs() <= 2.0 * delta);
                    near.then(|| (p, self.prob.model_values(e)))
                })
                .collect();
            let poised: Vec<Vec<f64>> = (0..dim)
                .filter(|&j| {
                    // Only runs the models can use count (a failed run spans nothing).
                    window
                        .iter()
                        .filter(|(_, v)| v.is_some())
                        .all(|(p, _)| (p[j] - u[j]).abs() < 0.5 * delta)
                })
                .map(|j| {
                    let mut p = u.clone();
                    p[j] = if u[j] + delta <= 1.0 {
                        u[j] + delta
                    } else {
                        (u[j] - delta).max(0.0)
                    };
                    p
                })
                .collect();
            if !poised.is_empty() {
                let designs: Vec<Design> = poised
                    .iter()
                    .map(|p| design_of(self.space, &self.fixed, p))
                    .collect();
                for (p, e) in poised.iter().zip(ev.batch(&designs)) {
                    if self.prob.score(&e).better(&self.prob.score(&cur)) {
                        u = p.clone();
                        cur = e;
                    }
                }
                continue;
            }
            let usable: Vec<(&[f64], f64, [f64; 3])> = window
                .iter()
                .filter_map(|(p, v)| v.map(|(f, g)| (p.as_slice(), f, g)))
                .collect();
            let obj: Vec<(&[f64], f64)> = usable.iter().map(|(p, f, _)| (*p, *f)).collect();
            let models = trust::fit(&obj, &u, f_c, delta, true).and_then(|m_f| {
                let cons = (0..3)
                    .map(|k| {
                        let g: Vec<(&[f64], f64)> =
                            usable.iter().map(|(p, _, g)| (*p, g[k])).collect();
                        trust::fit(&g, &u, g_c[k], delta, false)
                    })
                    .collect::<Option<Vec<_>>>()?;
                Some((m_f, cons))
            });
            let step = models.and_then(|(m_f, cons)| trust::step(&m_f, &cons, &u, delta));
            let Some(step) = step else {
                delta *= 0.5;
                continue;
            };
            let len = step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // The interior-point QP stops 1e-10 or so short of an active bound; snap to it, so
            // that a design at its bound is exactly there (t_sp = 0, not 4e-13 s).
            let trial: Vec<f64> = u
                .iter()
                .zip(&step)
                .map(|(a, b)| match (a + b).clamp(0.0, 1.0) {
                    x if x < 1e-8 => 0.0,
                    x if x > 1.0 - 1e-8 => 1.0,
                    x => x,
                })
                .collect();
            let te = if len < 0.5 * s.min_step {
                None
            } else {
                let d = design_of(self.space, &self.fixed, &trial);
                Some(ev.batch(&[d]).remove(0))
            };
            match te {
                Some(e) if self.prob.score(&e).better(&self.prob.score(&cur)) => {
                    u = trial;
                    cur = e;
                    if len >= 0.5 * delta {
                        delta = (2.0 * delta).min(0.5);
                    }
                }
                _ => delta *= 0.5,
            }
        }
        cur
    }
}

/// Run the whole optimisation. The observer sees the phases ([`Phase::Baseline`],
/// [`Phase::Local`], [`Phase::Global`]) with the simulations so far, and each new simulation of
/// the search (cache misses) in evaluation order after its batch finished, numbered after the
/// baseline bisection's as [`OptimizeResult::evaluations`] counts them (for the benchmarks of
/// issue 5).
pub fn optimize<O: Observer<Evaluation>>(
    base: &Problem,
    s: &Settings,
    observer: &mut O,
) -> Result<OptimizeResult, OptimizeError> {
    let simulate = |d: &Design| evaluate(base, d);
    optimize_with(base, s, &simulate, observer)
}

/// [`optimize`] through any evaluation of a design: `simulate` maps a design to its evaluation
/// (one scenario of `base`, or the worst case over an operating envelope, see
/// [`super::envelope`]); the baseline and the search see nothing else.
pub fn optimize_with<O: Observer<Evaluation>>(
    base: &Problem,
    s: &Settings,
    simulate: &(dyn Fn(&Design) -> Evaluation + Sync),
    observer: &mut O,
) -> Result<OptimizeResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    let stroke_margin = s
        .stroke_margin_m
        .unwrap_or(default_stroke_margin(base))
        .max(1e-9);
    observer.progress(Phase::Baseline, 0, None);
    let base_out = baseline_with(simulate, s.pmax_pa, stroke_margin, s.space.opening_bounds());
    let (baseline_eval, trail, mut evaluations) = match &base_out {
        BaselineOutcome::Found(b) => (Some(b.evaluation.clone()), &b.trail[..], b.evaluations),
        // The one run at the smallest opening.
        BaselineOutcome::Infeasible(c) => (None, std::slice::from_ref(c), 1),
    };
    let mut ev = Evaluator {
        simulate,
        cache: HashMap::new(),
        order: Vec::new(),
        observer,
        phase: Phase::Global,
        offset: 0,
    };
    // The bisection's runs are designs like any other: the local models reuse them (those that
    // lie in a searched space, see `coords_of`).
    for e in trail {
        if ev.cache.insert(e.design.key(), e.clone()).is_none() {
            ev.order.push(e.design.key());
        }
    }
    ev.offset = evaluations - ev.order.len();
    if let BaselineOutcome::Infeasible(closest) = &base_out {
        let needs_baseline = match s.objective {
            Objective::BrakingTime => s.speed_m_s.is_none(),
            Objective::Speed => s.tmax_s.is_none(),
        };
        if needs_baseline {
            // No baseline opening keeps the limit, so there is no required speed (or braking
            // time) to design for: report the closest baseline design and its violation.
            let limits = Limits {
                pmax_pa: s.pmax_pa,
                stroke_margin_m: Some(stroke_margin),
                min_speed_m_s: None,
                max_braking_time_s: None,
            };
            let violation = limits.violation(closest);
            return Ok(OptimizeResult {
                limits,
                feasible: false,
                required_speed_m_s: 0.0,
                tmax_s: None,
                best: closest.clone(),
                violation,
                baseline: None,
                frontier: Vec::new(),
                evaluations: 1,
            });
        }
    }
    let base_metrics = baseline_eval.as_ref().and_then(Evaluation::metrics);
    let v_req = s
        .speed_m_s
        .or(base_metrics.map(|m| m.steady_speed_m_s.abs()))
        .unwrap_or(0.0);
    let tmax = s
        .tmax_s
        .or(base_metrics.map(|m| m.braking_time_s))
        .unwrap_or(f64::INFINITY);
    let prob = Constraints::new(s.objective, s.pmax_pa, v_req.max(1e-9), tmax, stroke_margin);

    // The fixed part of every design: the problem's own values for variables that are not free
    // (a free variable's value here is never read: `design_of` sets it, `coords_of` ignores it).
    let fixed = Design::of(base);
    // Global phase: Latin hypercube, plus the baseline itself (throttles free are searched both
    // present, over their box, and absent, in a sub-space without them).
    let dim = s.space.vars.len();
    let mut rng = SplitMix(s.seed);
    let subspaces: Vec<DesignSpace> = {
        let mut v = vec![s.space.clone()];
        let no_throttles: Vec<_> = s
            .space
            .vars
            .iter()
            .copied()
            .filter(|x| !matches!(x.0, Var::ThrottleA | Var::ThrottleB))
            .collect();
        if no_throttles.len() < dim && !no_throttles.is_empty() {
            v.push(DesignSpace { vars: no_throttles });
        }
        v
    };
    let fixed_for = |si: usize| {
        // The sub-space without throttles drops the free ones; a throttle the user fixed stays.
        let mut f = fixed;
        let free = |v: Var| s.space.bounds(v).is_some();
        if si > 0 && free(Var::ThrottleA) {
            f.throttle_a_m2 = None;
        }
        if si > 0 && free(Var::ThrottleB) {
            f.throttle_b_m2 = None;
        }
        f
    };
    let local = |si: usize| Local {
        prob: &prob,
        space: &subspaces[si],
        fixed: fixed_for(si),
        settings: s,
    };
    let mut best: Option<Evaluation> = None;
    let keep = |best: &mut Option<Evaluation>, e: Evaluation| {
        if best
            .as_ref()
            .is_none_or(|b| prob.score(&e).better(&prob.score(b)))
        {
            *best = Some(e);
        }
    };

    // Warm start: the baseline is feasible and sits on the active limits (peak at pmax, speed at
    // v_req), so refining it first gives a good design in a few simulations; the global phase
    // then guards against a better basin elsewhere. It is refined in the space without
    // throttles (the last one), when the baseline lies in it.
    ev.phase = Phase::Local;
    let warm = subspaces.len() - 1;
    let mut warm_ran = false;
    if let Some(b) = &baseline_eval {
        if let Some(u0) = coords_of(&subspaces[warm], &fixed_for(warm), &b.design) {
            warm_ran = true;
            let e = local(warm).search(&mut ev, u0, b.clone());
            keep(&mut best, e);
        }
    }

    // Global phase: a Latin hypercube per space, plus the baseline's corner of the throttle box.
    ev.phase = Phase::Global;
    let mut candidates: Vec<(usize, Vec<f64>)> = Vec::new();
    for (si, sub) in subspaces.iter().enumerate() {
        let n = (s.samples_per_var * sub.vars.len()).max(2 * sub.vars.len() + 1);
        for u in latin_hypercube(n, sub.vars.len(), &mut rng) {
            candidates.push((si, u));
        }
        // The baseline's corner of each space (where the warm start did not already begin).
        if let (Some(b), true) = (&baseline_eval, si != warm || !warm_ran) {
            let x: Vec<f64> = sub
                .vars
                .iter()
                .map(|&(var, lo, _)| match var {
                    Var::Opening => b.design.opening_m,
                    Var::ResponseTime => 0.0,
                    _ => lo,
                })
                .collect();
            candidates.push((si, sub.encode(&x)));
        }
    }
    // The user's start points, in the first space that holds them.
    for d in &s.starts {
        if let Some((si, u)) = (0..subspaces.len())
            .find_map(|si| coords_of(&subspaces[si], &fixed_for(si), d).map(|u| (si, u)))
        {
            candidates.push((si, u));
        }
    }
    let designs: Vec<Design> = candidates
        .iter()
        .map(|(si, u)| design_of(&subspaces[*si], &fixed_for(*si), u))
        .collect();
    let evals = ev.batch(&designs);
    let mut ranked: Vec<usize> = (0..evals.len()).collect();
    ranked.sort_by(|&a, &b| {
        let (sa, sb) = (prob.score(&evals[a]), prob.score(&evals[b]));
        if sa.better(&sb) {
            std::cmp::Ordering::Less
        } else if sb.better(&sa) {
            std::cmp::Ordering::Greater
        } else {
            a.cmp(&b)
        }
    });

    keep(&mut best, evals[ranked[0]].clone());

    // Local phase: the same trust region from the best starts of the sample.
    ev.phase = Phase::Local;
    for &start in ranked.iter().take(s.local_starts) {
        let (si, ref u0) = candidates[start];
        let e = local(si).search(&mut ev, u0.clone(), evals[start].clone());
        keep(&mut best, e);
    }
    let best = best.unwrap_or_else(|| evals[ranked[0]].clone());
    evaluations = ev.offset + ev.cache.len();
    let best_score = prob.score(&best);

    // Frontier from every evaluated design of the searched spaces (not the bisection's runs
    // outside them): least braking time at each required speed.
    let in_space = |d: &Design| {
        (0..subspaces.len()).any(|si| coords_of(&subspaces[si], &fixed_for(si), d).is_some())
    };
    let frontier = s
        .frontier_fractions
        .iter()
        .map(|&frac| {
            let level = frac * v_req;
            let at_level = Constraints::new(
                Objective::BrakingTime,
                s.pmax_pa,
                level.max(1e-9),
                f64::INFINITY,
                stroke_margin,
            );
            let pick = ev
                .all()
                .filter(|e| in_space(&e.design))
                .filter(|e| at_level.score(e).violation == 0.0)
                .filter_map(|e| e.metrics().map(|m| (e, m)))
                .min_by(|a, b| a.1.braking_time_s.total_cmp(&b.1.braking_time_s));
            FrontierPoint {
                required_speed_m_s: level,
                braking_time_s: pick.map(|p| p.1.braking_time_s),
                design: pick.map(|p| p.0.design),
                peak_pressure_pa: pick.map(|p| p.1.peak_pressure_pa),
                steady_speed_m_s: pick.map(|p| p.1.steady_speed_m_s),
            }
        })
        .collect();

    let feasible = best_score.violation == 0.0;
    let best = match (&base_out, feasible) {
        (BaselineOutcome::Infeasible(closest), false)
            if best_score.violation >= FAILED_RUN_VIOLATION =>
        {
            closest.clone()
        }
        _ => best,
    };
    Ok(OptimizeResult {
        feasible,
        required_speed_m_s: v_req,
        tmax_s: if s.objective == Objective::Speed {
            Some(tmax)
        } else {
            None
        },
        violation: best_score.violation,
        best,
        baseline: baseline_eval,
        frontier,
        evaluations,
        limits: prob.limits,
    })
}

/// The problem's own design as a result, without a search: simulated and compared with the
/// baseline. It is checked against pmax and, only when `s.speed_m_s` is given, a speed (its own
/// speed is the required one otherwise); the stroke margin is not a limit here.
pub fn given_design(base: &Problem, s: &Settings) -> Result<OptimizeResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    let best = evaluate(base, &Design::of(base));
    let bounds = s.space.opening_bounds();
    let (baseline, evaluations) = match baseline(base, s.pmax_pa, bounds)? {
        BaselineOutcome::Found(b) => (Some(b.evaluation), b.evaluations),
        BaselineOutcome::Infeasible(_) => (None, 1),
    };
    let own_speed = best.metrics().map(|m| m.steady_speed_m_s.abs());
    let required = s.speed_m_s.or(own_speed).unwrap_or(0.0);
    let limits = Limits {
        pmax_pa: s.pmax_pa,
        stroke_margin_m: None,
        min_speed_m_s: (required > 0.0).then_some(required),
        max_braking_time_s: None,
    };
    let limits_used = limits;
    let violation = limits.violation(&best);
    Ok(OptimizeResult {
        feasible: violation == 0.0,
        required_speed_m_s: required,
        tmax_s: None,
        best,
        violation,
        baseline,
        frontier: Vec::new(),
        evaluations: evaluations + 1,
        limits: limits_used,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed-form stand-in for the simulation: steady speed 2500 s⁻¹ × opening, braking time
    /// `0.05 + 40 (t_sp − 0.03)² + 100 (opening − 0.3 mm)`, peak 5 MPa. With v_req = 1 m/s the
    /// optimum is on the speed limit: opening 0.4 mm, t_sp 30 ms, t_b = 0.06 s; in the box below
    /// that is u* = (0.5, 0.6).
    fn closed_form(d: &Design) -> Evaluation {
        let m = Metrics {
            steady_speed_m_s: 2500.0 * d.opening_m,
            braking_time_s: 0.05
                + 40.0 * (d.response_time_s - 0.03).powi(2)
                + 100.0 * (d.opening_m - 0.3e-3),
            braking_time_alternative_s: None,
            peak_pressure_pa: 5e6,
            min_pressure_pa: 0.0,
            stopping_distance_m: 0.0,
            speed_fluctuations: 0,
            peak_chamber: 2,
            peak_time_s: 0.0,
            peak_pressure_run_pa: 5e6,
            steady_speed_variation: 0.0,
            time_over_limit_s: None,
            end_contact_time_s: None,
            stroke_margin_m: 0.1,
        };
        Evaluation {
            design: *d,
            run: Ok(m),
        }
    }

    /// Run one local search from `u0`; the result's design and the simulations used.
    fn local_from(u0: [f64; 2]) -> (Design, usize) {
        let space = DesignSpace {
            vars: vec![
                (Var::Opening, 0.2e-3, 0.6e-3),
                (Var::ResponseTime, 0.0, 0.05),
            ],
        };
        let prob = Constraints::new(Objective::BrakingTime, 20e6, 1.0, f64::INFINITY, 0.01);
        let fixed = Design {
            opening_m: 0.4e-3,
            response_time_s: 0.0,
            throttle_a_m2: None,
            throttle_b_m2: None,
            relief_pressure_pa: None,
        };
        let settings = Settings::new(20e6);
        let mut observer = ();
        let mut ev = Evaluator {
            simulate: &closed_form,
            cache: HashMap::new(),
            order: Vec::new(),
            observer: &mut observer,
            phase: Phase::Local,
            offset: 0,
        };
        let local = Local {
            prob: &prob,
            space: &space,
            fixed,
            settings: &settings,
        };
        let start = ev.batch(&[design_of(&space, &fixed, &u0)]).remove(0);
        let best = local.search(&mut ev, u0.to_vec(), start);
        (best.design, ev.cache.len())
    }

    #[test]
    fn trust_region_finds_the_optimum_on_the_active_limit_from_either_side() {
        // From a feasible start (1.4 m/s) and from an infeasible one (0.6 m/s, t_sp 45 ms).
        for u0 in [[0.9, 0.1], [0.1, 0.9]] {
            let (d, sims) = local_from(u0);
            assert!(
                (d.opening_m - 0.4e-3).abs() < 1e-7,
                "from {u0:?}: opening {} mm",
                d.opening_m * 1e3
            );
            // The search stops at a radius of 1e-3 of the box: 0.05 ms of t_sp.
            assert!(
                (d.response_time_s - 0.03).abs() < 1e-4,
                "from {u0:?}: t_sp {} ms",
                d.response_time_s * 1e3
            );
            // Feasible, on the limit, within the back-off of the QP (1e-5 of v_req).
            let v = 2500.0 * d.opening_m;
            assert!((1.0..1.0 + 2e-5).contains(&v), "from {u0:?}: v {v}");
            // Measured 26 and 29 (the start included).
            assert!(sims <= 35, "from {u0:?}: {sims} simulations");
        }
    }
}
