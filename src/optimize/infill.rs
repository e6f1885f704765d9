//! The global phase as an argmin [`Solver`]: a small space-filling sample per searched subspace,
//! then simulations placed where kriging models of the objective and the limits expect the most
//! feasible improvement, until the expectation is small or the budget is spent. Every design it
//! proposes is simulated; the models only choose where.
//!
//! Each iteration, per subspace, from every usable run the evaluator holds there (coordinates in
//! the unit cube, [`super::subspace`]): a kriging model ([`crate::numerics::kriging`], Matérn 5/2,
//! constant trend, hyperparameters by restricted maximum likelihood, warm-started from the last
//! iteration's) of the objective `f` and of each normalised limit `g_k ≤ 0`
//! ([`Constraints::values`]). The next design maximises the constrained expected improvement
//!
//! ```text
//! EI(u) · Π_k P(g_k(u) ≤ 0),   EI(u) = (f* − μ) Φ(z) + σ φ(z),   z = (f* − μ)/σ,
//! P(g_k ≤ 0) = Φ(−μ_k/σ_k)
//! ```
//!
//! with `f*` the best feasible objective so far (Schonlau, Welch & Jones 1998; Jones, Schonlau &
//! Welch, *J. Global Optim.* 13, 1998, 455–492, for EI); while no run is feasible, the
//! probability of feasibility alone. The maximum is taken over a seeded random set of points and
//! perturbations of the best runs (cheap: the models are closed forms). A failed run (end of
//! stroke) enters no model; candidates near one are not proposed. The phase stops when no
//! subspace expects an improvement above [`EI_STOP`] of `|f*|` for two iterations running, or
//! after its budget. The ranking of every run it made gives the local phase its starts.

use super::constraints::Constraints;
use super::evaluator::{evaluate_batch, Evaluator};
use super::global::{Candidate, SplitMix};
use super::state::SearchState;
use super::subspace::Subspace;
use super::Evaluation;
use crate::numerics::kriging::{self, Hyper, Kernel, Kriging, Start};
use argmin::core::{Error, Problem, Solver, TerminationReason, TerminationStatus, KV};

/// Why the phase stops: the models expect no further improvement.
pub(super) const NO_IMPROVEMENT_EXPECTED: &str = "no improvement expected";
/// Why the phase stops: its simulations are spent.
pub(super) const BUDGET_SPENT: &str = "budget spent";

/// The phase stops when the largest constrained expected improvement of every subspace is below
/// this fraction of the best objective, twice running.
pub(super) const EI_STOP: f64 = 1e-3;
/// Random points per free variable the acquisition is maximised over, besides perturbations.
const ACQUISITION_POINTS_PER_VAR: usize = 400;
/// Perturbations of each of the best runs, at each of two scales (unit cube).
const PERTURBATIONS: usize = 60;
const PERTURBATION_SCALES: [f64; 2] = [0.05, 0.01];
/// Runs whose neighbourhoods are searched by perturbation.
const PERTURBED_RUNS: usize = 4;
/// A candidate this close (∞-norm, unit cube) to a run already made, or to a failed run, is not
/// proposed: the models know it already, or cannot tell why it failed.
const MIN_DISTANCE: f64 = 0.01;
const FAILED_RUN_DISTANCE: f64 = 0.05;
/// Restarts of the likelihood's maximisation at a model's first fit.
const RESTARTS: usize = 3;

/// The kriging models of one subspace: the objective's, then each limit's.
struct Models {
    f: Kriging,
    g: Vec<Kriging>,
}

/// The phase: the initial sample, then infill.
pub(super) struct Infill<'a> {
    prob: &'a Constraints,
    subspaces: &'a [Subspace],
    initial: Vec<Candidate>,
    /// Infill simulations allowed, per subspace.
    budget: Vec<usize>,
    spent: Vec<usize>,
    rng: SplitMix,
    /// Last iteration's hyperparameters per subspace (objective, then limits).
    hyper: Vec<Option<Vec<Hyper>>>,
    /// Iterations in a row that expected no improvement.
    quiet: usize,
    /// Every point the phase evaluated, and its run.
    evaluated: Vec<(Candidate, Evaluation)>,
    ranked: Vec<usize>,
    stop: Option<&'static str>,
}

impl<'a> Infill<'a> {
    /// `initial`: the sample simulated first; `budget_per_var`: infill simulations per free
    /// variable of each subspace.
    pub(crate) fn new(
        prob: &'a Constraints,
        subspaces: &'a [Subspace],
        initial: Vec<Candidate>,
        budget_per_var: usize,
        seed: u64,
    ) -> Self {
        Self {
            prob,
            subspaces,
            initial,
            budget: subspaces.iter().map(|s| budget_per_var * s.dim()).collect(),
            spent: vec![0; subspaces.len()],
            rng: SplitMix(seed ^ 0x1F11_1F11),
            hyper: vec![None; subspaces.len()],
            quiet: 0,
            evaluated: Vec::new(),
            ranked: Vec::new(),
            stop: None,
        }
    }

    /// The evaluated points, best first by the feasibility rules (ties in evaluation order).
    pub(crate) fn ranked(&self) -> impl Iterator<Item = (&Candidate, &Evaluation)> {
        self.ranked
            .iter()
            .map(|&k| (&self.evaluated[k].0, &self.evaluated[k].1))
    }

    fn rank(&mut self) {
        let scores: Vec<_> = self
            .evaluated
            .iter()
            .map(|(_, e)| self.prob.score(e))
            .collect();
        let mut ranked: Vec<usize> = (0..scores.len()).collect();
        ranked.sort_by(|&a, &b| {
            if scores[a].better(&scores[b]) {
                std::cmp::Ordering::Less
            } else if scores[b].better(&scores[a]) {
                std::cmp::Ordering::Greater
            } else {
                a.cmp(&b)
            }
        });
        self.ranked = ranked;
    }

    /// The models of subspace `si` from the runs `ev` holds there; `None` with too few usable
    /// runs (fewer than the dimension plus two) or a fit that fails.
    fn models(
        &mut self,
        ev: &Evaluator<'_>,
        si: usize,
    ) -> Option<(Models, Vec<Vec<f64>>, Vec<Vec<f64>>, Option<f64>)> {
        let sub = &self.subspaces[si];
        let mut u = Vec::new();
        let mut f = Vec::new();
        let mut g: Vec<Vec<f64>> = Vec::new();
        let mut failed = Vec::new();
        let mut best: Option<f64> = None;
        for e in ev.all().iter() {
            let Some(p) = sub.coords(&e.design) else {
                continue;
            };
            match self.prob.model_values(e) {
                Some((obj, lim)) => {
                    if g.is_empty() {
                        g = vec![Vec::new(); lim.len()];
                    }
                    if lim.iter().all(|v| *v <= 0.0) {
                        best = Some(best.map_or(obj, |b: f64| b.min(obj)));
                    }
                    for (k, v) in lim.iter().enumerate() {
                        g[k].push(*v);
                    }
                    f.push(obj);
                    u.push(p);
                }
                None => failed.push(p),
            }
        }
        if u.len() < sub.dim() + 2 {
            return None;
        }
        let prev = self.hyper[si].take();
        let start = |k: usize| match &prev {
            Some(h) => Start::From(h[k].clone()),
            None => Start::Restarts(RESTARTS),
        };
        let fit = |k: usize, y: &[f64]| Kriging::fit(Kernel::Matern52, 0, &u, y, &start(k)).ok();
        let fm = fit(0, &f)?;
        let gm: Vec<Kriging> = g
            .iter()
            .enumerate()
            .map(|(k, y)| fit(k + 1, y))
            .collect::<Option<_>>()?;
        let mut h = vec![fm.hyper.clone()];
        h.extend(gm.iter().map(|m| m.hyper.clone()));
        self.hyper[si] = Some(h);
        Some((Models { f: fm, g: gm }, u, failed, best))
    }

    /// The acquisition at `p`: the constrained expected improvement over `best`, or the
    /// probability of feasibility without a feasible run.
    fn acquisition(m: &Models, p: &[f64], best: Option<f64>) -> f64 {
        let feasible: f64 =
            m.g.iter()
                .map(|g| {
                    let (mu, s2) = g.mean_and_variance(p);
                    kriging::probability_below(0.0, mu, s2.sqrt())
                })
                .product();
        match best {
            Some(b) => {
                let (mu, s2) = m.f.mean_and_variance(p);
                kriging::expected_improvement(b, mu, s2.sqrt()) * feasible
            }
            None => feasible,
        }
    }

    /// The next point of subspace `si` and its acquisition (relative to `|f*|` when a feasible
    /// run exists), or `None` without models.
    fn propose(&mut self, ev: &Evaluator<'_>, si: usize) -> Option<(Vec<f64>, f64, bool)> {
        let (models, known, failed, best) = self.models(ev, si)?;
        let dim = self.subspaces[si].dim();
        let mut cands: Vec<Vec<f64>> = (0..ACQUISITION_POINTS_PER_VAR * dim)
            .map(|_| (0..dim).map(|_| self.rng.next_f64()).collect())
            .collect();
        // The best runs' neighbourhoods: where a basin's bottom is refined.
        let mut order: Vec<usize> = (0..known.len()).collect();
        let mean_at = |k: usize| models.f.mean(&known[k]);
        order.sort_by(|&a, &b| mean_at(a).total_cmp(&mean_at(b)));
        for &k in order.iter().take(PERTURBED_RUNS) {
            for scale in PERTURBATION_SCALES {
                for _ in 0..PERTURBATIONS {
                    let p: Vec<f64> = known[k]
                        .iter()
                        .map(|&x| (x + scale * (2.0 * self.rng.next_f64() - 1.0)).clamp(0.0, 1.0))
                        .collect();
                    cands.push(p);
                }
            }
        }
        let far = |p: &[f64], set: &[Vec<f64>], d: f64| {
            set.iter()
                .all(|q| p.iter().zip(q).any(|(a, b)| (a - b).abs() > d))
        };
        let (p, a) = cands
            .into_iter()
            .filter(|p| far(p, &known, MIN_DISTANCE) && far(p, &failed, FAILED_RUN_DISTANCE))
            .map(|p| {
                let a = Self::acquisition(&models, &p, best);
                (p, a)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))?;
        let relative = match best {
            Some(b) => a / b.abs().max(1e-300),
            None => 1.0,
        };
        Some((p, relative, best.is_some()))
    }
}

impl<'e> Solver<&'e Evaluator<'e>, SearchState> for Infill<'_> {
    fn name(&self) -> &str {
        "constrained expected improvement on kriging models"
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<&'e Evaluator<'e>>,
        mut state: SearchState,
    ) -> Result<(SearchState, Option<KV>), Error> {
        let mut batch_points: Vec<Candidate> = Vec::new();
        if !self.initial.is_empty() {
            batch_points = std::mem::take(&mut self.initial);
        } else {
            let ev: &Evaluator<'_> = problem
                .problem
                .as_ref()
                .ok_or_else(|| Error::msg("the search's evaluator is missing"))?;
            let mut expects = false;
            for si in 0..self.subspaces.len() {
                if self.spent[si] >= self.budget[si] {
                    continue;
                }
                if let Some((p, relative, _)) = self.propose(ev, si) {
                    if relative >= EI_STOP {
                        expects = true;
                    }
                    batch_points.push((si, p));
                    self.spent[si] += 1;
                }
            }
            self.quiet = if expects { 0 } else { self.quiet + 1 };
            if batch_points.is_empty() {
                self.stop = Some(BUDGET_SPENT);
            } else if self.quiet >= 2 {
                self.stop = Some(NO_IMPROVEMENT_EXPECTED);
            }
        }
        let designs: Vec<_> = batch_points
            .iter()
            .map(|(si, u)| self.subspaces[*si].design(u))
            .collect();
        let batch = evaluate_batch(problem, &designs)?;
        self.evaluated
            .extend(batch_points.into_iter().zip(batch.evaluations));
        self.rank();
        if self.stop.is_none() && self.spent.iter().zip(&self.budget).all(|(s, b)| s >= b) {
            self.stop = Some(BUDGET_SPENT);
        }
        if let Some(&k) = self.ranked.first() {
            let (c, e) = &self.evaluated[k];
            let score = self.prob.score(e);
            let better = state.score.is_none_or(|s| score.better(&s));
            if better {
                state.accept(c.1.clone(), e.clone(), score);
            }
        }
        state.trace = batch.fresh;
        state.simulations = batch.simulations;
        Ok((state, None))
    }

    fn terminate(&mut self, _state: &SearchState) -> TerminationStatus {
        match self.stop {
            Some(why) => TerminationStatus::Terminated(TerminationReason::SolverExit(why.into())),
            None => TerminationStatus::NotTerminated,
        }
    }
}
