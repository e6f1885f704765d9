//! The search: a cached, parallel evaluator, the global space-filling phase and the constrained
//! pattern search, plus the speed ↔ braking-time frontier.

use super::{baseline, evaluate, BaselineOutcome, Design, DesignSpace, Evaluation, Var};
use crate::metrics::Metrics;
use crate::problem::Problem;
use crate::simulate::SimError;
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
    /// Smallest distance the rod may come to either end of the stroke, m [2 % of the stroke].
    pub stroke_margin_m: Option<f64>,
    /// Free variables with bounds [all four, default bounds].
    pub space: DesignSpace,
    /// Seed of the space-filling sample [1].
    pub seed: u64,
    /// Points of the global sample per free variable [48].
    pub samples_per_var: usize,
    /// Starting points of the local phase [3].
    pub local_starts: usize,
    /// Smallest pattern step in the unit cube [1e-3].
    pub min_step: f64,
    /// Required speeds of the frontier, as fractions of the required speed [0.5 … 1.0].
    pub frontier_fractions: Vec<f64>,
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
            min_step: 1e-3,
            frontier_fractions: vec![0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
        }
    }
}

/// Progress reporting (drawn by the CLI).
pub trait Observer {
    /// `done` simulations so far in phase `phase`.
    fn progress(&mut self, phase: &str, done: usize);
    /// Each new simulation of the search (cache misses), in evaluation order, after its batch
    /// finished; `n` counts the simulations so far including the baseline bisection's, as
    /// [`OptimizeResult::evaluations`] does. For benchmarks (issue 5 verification). [ignored]
    fn evaluated(&mut self, _n: usize, _e: &Evaluation) {}
}

impl Observer for () {
    fn progress(&mut self, _: &str, _: usize) {}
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
}

/// Cached parallel evaluator.
struct Evaluator<'a, O: Observer> {
    base: &'a Problem,
    cache: HashMap<[u64; 5], Evaluation>,
    order: Vec<[u64; 5]>,
    observer: &'a mut O,
    phase: &'static str,
    /// Simulations before the first batch (the baseline bisection's).
    offset: usize,
}

impl<O: Observer> Evaluator<'_, O> {
    /// Evaluate a batch (in parallel; results in input order).
    fn batch(&mut self, designs: &[Design]) -> Vec<Evaluation> {
        let mut todo: Vec<Design> = Vec::new();
        for d in designs {
            let k = d.key();
            if !self.cache.contains_key(&k) && !todo.iter().any(|t| t.key() == k) {
                todo.push(*d);
            }
        }
        let base = self.base;
        let done: Vec<Evaluation> = todo.par_iter().map(|d| evaluate(base, d)).collect();
        for e in done {
            let k = e.design.key();
            self.order.push(k);
            self.observer.evaluated(self.offset + self.order.len(), &e);
            self.cache.insert(k, e);
        }
        self.observer.progress(self.phase, self.cache.len());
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

/// The constrained problem being solved.
#[derive(Debug, Clone, Copy)]
struct Constraints {
    objective: Objective,
    pmax: f64,
    v_req: f64,
    tmax: f64,
    stroke_margin: f64,
}

impl Constraints {
    fn score(&self, e: &Evaluation) -> Score {
        // A failed run (end of stroke), or one that ends on an end stop (the stop brakes, not
        // the valve), is infeasible with a large fixed violation.
        match e.metrics.filter(|m| m.end_contact_time_s.is_none()) {
            Some(m) => self.score_metrics(&m),
            None => Score {
                violation: 10.0,
                objective: f64::INFINITY,
            },
        }
    }

    fn score_metrics(&self, m: &Metrics) -> Score {
        let peak = (m.peak_pressure_pa / self.pmax - 1.0).max(0.0)
            + (1.0 - m.stroke_margin_m / self.stroke_margin).max(0.0);
        match self.objective {
            Objective::BrakingTime => Score {
                violation: peak + (1.0 - m.steady_speed_m_s.abs() / self.v_req).max(0.0),
                objective: m.braking_time_s,
            },
            Objective::Speed => Score {
                violation: peak + (m.braking_time_s / self.tmax - 1.0).max(0.0),
                objective: -m.steady_speed_m_s.abs(),
            },
        }
    }
}

/// SplitMix64: a small seeded generator for the sample (reproducible, no dependency).
struct SplitMix(u64);
impl SplitMix {
    fn next_f64(&mut self) -> f64 {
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
        match var {
            Var::Opening => d.opening_m = x,
            Var::ResponseTime => d.response_time_s = x,
            Var::ThrottleA => d.throttle_a_m2 = Some(x),
            Var::ThrottleB => d.throttle_b_m2 = Some(x),
            Var::ReliefPressure => d.relief_pressure_pa = Some(x),
        }
    }
    d
}

/// Run the whole optimisation.
pub fn optimize<O: Observer>(
    base: &Problem,
    s: &Settings,
    observer: &mut O,
) -> Result<OptimizeResult, SimError> {
    base.validate()?;
    let opening_bounds = s
        .space
        .vars
        .iter()
        .find(|v| v.0 == Var::Opening)
        .map_or(Var::Opening.default_bounds(), |v| (v.1, v.2));
    observer.progress("baseline", 0);
    let base_out = baseline(base, s.pmax_pa, opening_bounds)?;
    let (baseline_eval, mut evaluations) = match &base_out {
        BaselineOutcome::Found(b) => (Some(b.evaluation.clone()), b.evaluations),
        BaselineOutcome::Infeasible(_) => (None, 0),
    };
    let mut ev = Evaluator {
        base,
        cache: HashMap::new(),
        order: Vec::new(),
        observer,
        phase: "global",
        offset: evaluations,
    };
    if let BaselineOutcome::Infeasible(closest) = &base_out {
        let needs_baseline = match s.objective {
            Objective::BrakingTime => s.speed_m_s.is_none(),
            Objective::Speed => s.tmax_s.is_none(),
        };
        if needs_baseline {
            // No baseline opening keeps the limit, so there is no required speed (or braking
            // time) to design for: report the closest baseline design and its violation.
            let violation = closest
                .metrics
                .map_or(10.0, |m| (m.peak_pressure_pa / s.pmax_pa - 1.0).max(0.0));
            return Ok(OptimizeResult {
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
    let base_metrics = baseline_eval.as_ref().and_then(|e| e.metrics);
    let v_req = s
        .speed_m_s
        .or(base_metrics.map(|m| m.steady_speed_m_s.abs()))
        .unwrap_or(0.0);
    let tmax = s
        .tmax_s
        .or(base_metrics.map(|m| m.braking_time_s))
        .unwrap_or(f64::INFINITY);
    let prob = Constraints {
        objective: s.objective,
        pmax: s.pmax_pa,
        v_req: v_req.max(1e-9),
        tmax,
        stroke_margin: s
            .stroke_margin_m
            .unwrap_or(0.02 * base.params.stroke)
            .max(1e-9),
    };

    // The fixed part of every design: the problem's own values for variables that are not free.
    let mut fixed = Design::of(base);
    if let Some(b) = &baseline_eval {
        if !s.space.vars.iter().any(|v| v.0 == Var::Opening) {
            fixed.opening_m = base.params.opening;
        } else {
            fixed.opening_m = b.design.opening_m;
        }
    }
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
    let mut candidates: Vec<(usize, Vec<f64>)> = Vec::new();
    for (si, sub) in subspaces.iter().enumerate() {
        let n = (s.samples_per_var * sub.vars.len()).max(8);
        for u in latin_hypercube(n, sub.vars.len(), &mut rng) {
            candidates.push((si, u));
        }
        if let Some(b) = &baseline_eval {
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
    let fixed_for = |si: usize| {
        let mut f = fixed;
        if si > 0 {
            f.throttle_a_m2 = None;
            f.throttle_b_m2 = None;
        }
        f
    };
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

    // Local phase: constrained generalised pattern search from the best distinct starts.
    ev.phase = "local";
    let mut best = evals[ranked[0]].clone();
    for &start in ranked.iter().take(s.local_starts) {
        let (si, ref u0) = candidates[start];
        let sub = &subspaces[si];
        let f = fixed_for(si);
        let mut u = u0.clone();
        let mut cur = evals[start].clone();
        let mut step = 0.1;
        while step >= s.min_step {
            let mut polls = Vec::new();
            for j in 0..sub.vars.len() {
                for sign in [1.0, -1.0] {
                    let mut p = u.clone();
                    p[j] = (p[j] + sign * step).clamp(0.0, 1.0);
                    if p[j] != u[j] {
                        polls.push(p);
                    }
                }
            }
            let pd: Vec<Design> = polls.iter().map(|p| design_of(sub, &f, p)).collect();
            let pe = ev.batch(&pd);
            let mut improved = None;
            let mut cs = prob.score(&cur);
            for (k, e) in pe.iter().enumerate() {
                let sc = prob.score(e);
                if sc.better(&cs) {
                    cs = sc;
                    improved = Some(k);
                }
            }
            match improved {
                Some(k) => {
                    u = polls[k].clone();
                    cur = pe[k].clone();
                }
                None => step *= 0.5,
            }
        }
        if prob.score(&cur).better(&prob.score(&best)) {
            best = cur;
        }
    }
    evaluations += ev.cache.len();
    let best_score = prob.score(&best);

    // Frontier from every evaluated design: least braking time at each required speed.
    let frontier = s
        .frontier_fractions
        .iter()
        .map(|&frac| {
            let level = frac * v_req;
            let at_level = Constraints {
                objective: Objective::BrakingTime,
                v_req: level.max(1e-9),
                ..prob
            };
            let pick = ev
                .all()
                .filter(|e| at_level.score(e).violation == 0.0)
                .filter_map(|e| e.metrics.map(|m| (e, m)))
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
        (BaselineOutcome::Infeasible(closest), false) if best_score.violation >= 10.0 => {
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
    })
}
