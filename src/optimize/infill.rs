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
//! stroke) enters no model; candidates near one are not proposed. A subspace stops when, two
//! iterations running, its models expect at their next point less than [`EI_STOP`] of `|f*|`
//! of improvement over `f*` taken as the best feasible run of every subspace (a design of the
//! space with throttles counts only if it beats the best without them too, so the subspace
//! whose best lies far behind stops early), or when its budget is spent; the phase stops when
//! every subspace has. The first quiet point is simulated (its run refines the models that
//! judge the next), the second is not: its run is expected to improve by less than the
//! threshold. The ranking of every run it made gives the local phase its starts.
//!
//! In a box ([`Infill::within`]) the same phase searches near a known design: the frontier's
//! rows, each a few runs around the faster row's design, on models whose hyperparameters are
//! fitted once and then kept.

use super::constraints::Constraints;
use super::evaluator::{evaluate_batch, Evaluator};
use super::global::{Candidate, SplitMix};
use super::state::SearchState;
use super::subspace::Subspace;
use super::Evaluation;
use crate::numerics::kriging::{self, Hyper, Kernel, Kriging, Start};
use argmin::core::{Error, Problem, Solver, TerminationReason, TerminationStatus, KV};
use rayon::prelude::*;

/// Why the phase stops: the models expect no further improvement.
pub(super) const NO_IMPROVEMENT_EXPECTED: &str = "no improvement expected";
/// Why the phase stops: its simulations are spent.
pub(super) const BUDGET_SPENT: &str = "budget spent";

/// A subspace stops when its largest constrained expected improvement is below this fraction of
/// the best objective, twice running.
pub(crate) const EI_STOP: f64 = 1e-3;
/// Random points per free variable the acquisition is maximised over, besides perturbations.
const ACQUISITION_POINTS_PER_VAR: usize = 400;
/// The same inside a trust region, a box a fraction of the cube's width.
const REGION_POINTS_PER_VAR: usize = 100;
/// Perturbations of each of the best runs, at each of two scales (unit cube).
const PERTURBATIONS: usize = 60;
const PERTURBATION_SCALES: [f64; 2] = [0.05, 0.01];
/// Runs whose neighbourhoods are searched by perturbation.
const PERTURBED_RUNS: usize = 4;
/// A candidate this close (∞-norm, unit cube) to a run already made, or to a failed run, is not
/// proposed: the models know it already, or cannot tell why it failed.
const MIN_DISTANCE: f64 = 0.01;
const FAILED_RUN_DISTANCE: f64 = 0.05;
/// Inside a trust region the least distance to a run is this fraction of its half-width, when
/// that is smaller than [`MIN_DISTANCE`].
const REGION_MIN_DISTANCE: f64 = 0.25;
/// Iterations running that expect less than [`EI_STOP`] after which a subspace stops; the
/// last one's point is not simulated, the earlier ones' are (each refines the models that judge
/// the next).
const QUIET_ITERATIONS: usize = 2;
/// Restarts of the likelihood's maximisation at a model's first fit.
const RESTARTS: usize = 3;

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
    /// Iterations in a row each subspace expected no improvement (it stops at
    /// [`QUIET_ITERATIONS`]).
    quiet: Vec<usize>,
    /// Every point the phase evaluated, and its run.
    evaluated: Vec<(Candidate, Evaluation)>,
    ranked: Vec<usize>,
    stop: Option<&'static str>,
    /// The box the acquisition is maximised over (the unit cube when `None`).
    region: Option<Region>,
    /// Refit the hyperparameters by maximum likelihood at every iteration (the global phase), or
    /// keep them once fitted (a search in a box).
    refit: bool,
    /// Whether each subspace's models were fitted once by this phase.
    fitted: Vec<bool>,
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
            quiet: vec![0; subspaces.len()],
            evaluated: Vec::new(),
            ranked: Vec::new(),
            stop: None,
            region: None,
            refit: true,
            fitted: vec![false; subspaces.len()],
        }
    }

    /// The same phase as a search near a known design (the frontier's rows,
    /// [`super::search::search_at_speed`]): the acquisition maximised over `region` only, the
    /// models' hyperparameters `hyper` as they are when `fitted`, else fitted by maximum
    /// likelihood at the first iteration (from `hyper` when given, from several starts
    /// otherwise), and kept from then on. The runs of a small box say little about the length
    /// scales, and a fit is most of an iteration's cost.
    pub(crate) fn within(
        mut self,
        region: Region,
        hyper: Option<Vec<Hyper>>,
        fitted: bool,
    ) -> Self {
        self.region = Some(region);
        self.hyper = vec![hyper; self.subspaces.len()];
        self.refit = false;
        self.fitted = vec![fitted; self.subspaces.len()];
        self
    }

    /// The hyperparameters of subspace `si`'s models at the last iteration (`None` before a
    /// fit).
    pub(crate) fn hyperparameters(&self, si: usize) -> Option<Vec<Hyper>> {
        self.hyper.get(si).cloned().flatten()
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

    /// The runs `ev` holds in subspace `si`, as the models' samples.
    fn samples(&self, ev: &Evaluator<'_>, si: usize) -> Samples {
        let sub = &self.subspaces[si];
        let mut samples = Samples::default();
        for e in ev.all().iter() {
            let Some(p) = sub.coords(&e.design) else {
                continue;
            };
            samples.push(p, self.prob.model_values(e));
        }
        samples
    }

    /// The next point of subspace `si` (its runs `samples`) and its expected improvement over
    /// `against` (relative to it; see [`propose`]), or `None` without models.
    fn propose(
        &mut self,
        samples: &Samples,
        si: usize,
        against: Option<f64>,
    ) -> Option<(Vec<f64>, f64)> {
        let refit = self.refit || !self.fitted[si];
        self.fitted[si] = true;
        propose(
            samples,
            &mut self.hyper[si],
            refit,
            self.region.as_ref(),
            &mut self.rng,
            against,
        )
    }

    /// Whether subspace `si` still proposes: budget left, and not quiet.
    fn open(&self, si: usize) -> bool {
        self.spent[si] < self.budget[si] && self.quiet[si] < QUIET_ITERATIONS
    }
}

/// What the models are fitted to: every usable run's unit-cube coordinates, objective and
/// normalised limits, the failed runs' coordinates, and the best feasible objective.
#[derive(Debug, Clone, Default)]
pub(crate) struct Samples {
    u: Vec<Vec<f64>>,
    f: Vec<f64>,
    g: Vec<Vec<f64>>,
    failed: Vec<Vec<f64>>,
    best: Option<f64>,
}

impl Samples {
    /// Usable runs.
    pub(crate) fn len(&self) -> usize {
        self.u.len()
    }

    /// Add the run at `p`: its objective and limits, or `None` for a failed run.
    pub(crate) fn push(&mut self, p: Vec<f64>, values: Option<(f64, Vec<f64>)>) {
        let Some((obj, lim)) = values else {
            self.failed.push(p);
            return;
        };
        if self.g.is_empty() {
            self.g = vec![Vec::new(); lim.len()];
        }
        if lim.iter().all(|v| *v <= 0.0) {
            self.best = Some(self.best.map_or(obj, |b: f64| b.min(obj)));
        }
        for (k, v) in lim.iter().enumerate() {
            if let Some(gk) = self.g.get_mut(k) {
                gk.push(*v);
            }
        }
        self.f.push(obj);
        self.u.push(p);
    }
}

/// A box of the unit cube the acquisition is maximised over: `centre ± radius` in every
/// coordinate, cut to the cube (a trust region).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Region {
    /// Its centre, unit cube.
    pub(crate) centre: Vec<f64>,
    /// Its half-width, unit cube.
    pub(crate) radius: f64,
}

impl Region {
    fn bounds(&self, j: usize) -> (f64, f64) {
        let c = self.centre.get(j).copied().unwrap_or(0.5);
        ((c - self.radius).max(0.0), (c + self.radius).min(1.0))
    }
}

/// The kriging models of the samples: the objective's, then each limit's.
struct Models {
    f: Kriging,
    g: Vec<Kriging>,
}

/// The models of `s` (warm-started from `hyper`, which receives the new hyperparameters; with
/// `refit == false`, at `hyper` itself when it holds them); `None` with too few usable runs
/// (fewer than the dimension plus two) or a fit that fails.
fn models(s: &Samples, hyper: &mut Option<Vec<Hyper>>, refit: bool) -> Option<Models> {
    let dim = s.u.first().map_or(0, Vec::len);
    if s.u.len() < dim + 2 {
        return None;
    }
    // Hyperparameters of another set of models (a limit added or dropped) start nothing.
    let prev = hyper.take().filter(|h| h.len() == 1 + s.g.len());
    let start = |k: usize| match prev.as_ref().and_then(|h| h.get(k)) {
        Some(h) if refit => Start::From(h.clone()),
        Some(h) => Start::Fixed(h.clone()),
        None => Start::Restarts(RESTARTS),
    };
    let fit = |k: usize, y: &[f64]| Kriging::fit(Kernel::Matern52, 0, &s.u, y, &start(k)).ok();
    // The objective's model, then each limit's. The fits are independent and most of an
    // iteration's cost (the likelihood's factorisations): they run in parallel, each the same
    // fit as alone.
    let responses: Vec<&[f64]> = std::iter::once(&s.f)
        .chain(&s.g)
        .map(Vec::as_slice)
        .collect();
    let mut fitted: Vec<Kriging> = responses
        .par_iter()
        .enumerate()
        .map(|(k, y)| fit(k, y))
        .collect::<Option<_>>()?;
    *hyper = Some(fitted.iter().map(|m| m.hyper.clone()).collect());
    let f = fitted.remove(0);
    Some(Models { f, g: fitted })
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

/// The point of `region` (the unit cube when `None`) that maximises the acquisition of the
/// samples' models (module docs), and that maximum relative to `|f*|` (1 without a feasible
/// run); `None` without models. With `against`, a best objective of more runs than the
/// samples' (the global phase's best feasible run of every subspace), the second value is the
/// acquisition at that point over `against` instead, relative to it. `hyper` warm-starts the
/// fits and receives their hyperparameters; with `refit == false` the models keep the hyperparameters `hyper` holds (a
/// fit is most of an iteration's cost, and they move little from one run to the next).
pub(crate) fn propose(
    s: &Samples,
    hyper: &mut Option<Vec<Hyper>>,
    refit: bool,
    region: Option<&Region>,
    rng: &mut SplitMix,
    against: Option<f64>,
) -> Option<(Vec<f64>, f64)> {
    let models = models(s, hyper, refit)?;
    let known = &s.u;
    let dim = known.first().map_or(0, Vec::len);
    let bounds: Vec<(f64, f64)> = (0..dim)
        .map(|j| region.map_or((0.0, 1.0), |r| r.bounds(j)))
        .collect();
    let per_var = if region.is_some() {
        REGION_POINTS_PER_VAR
    } else {
        ACQUISITION_POINTS_PER_VAR
    };
    let mut cands: Vec<Vec<f64>> = (0..per_var * dim)
        .map(|_| {
            bounds
                .iter()
                .map(|(lo, hi)| lo + (hi - lo) * rng.next_f64())
                .collect()
        })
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
                    .zip(&bounds)
                    .map(|(&x, &(lo, hi))| (x + scale * (2.0 * rng.next_f64() - 1.0)).clamp(lo, hi))
                    .collect();
                cands.push(p);
            }
        }
    }
    // Inside a trust region, a quarter of its half-width: the region must keep room for a run.
    let min_distance = region.map_or(MIN_DISTANCE, |r| {
        MIN_DISTANCE.min(REGION_MIN_DISTANCE * r.radius)
    });
    let far = |p: &[f64], set: &[Vec<f64>], d: f64| {
        set.iter()
            .all(|q| p.iter().zip(q).any(|(a, b)| (a - b).abs() > d))
    };
    // Scored in parallel, the maximum taken in the candidates' order: the same point as a
    // sequential pass.
    let scored: Vec<(Vec<f64>, f64)> = cands
        .into_par_iter()
        .filter(|p| far(p, known, min_distance) && far(p, &s.failed, FAILED_RUN_DISTANCE))
        .map(|p| {
            let a = acquisition(&models, &p, s.best);
            (p, a)
        })
        .collect();
    let (p, a) = scored.into_iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let relative = match (against, s.best) {
        (Some(g), _) => acquisition(&models, &p, Some(g)) / g.abs().max(1e-300),
        (None, Some(b)) => a / b.abs().max(1e-300),
        (None, None) => 1.0,
    };
    Some((p, relative))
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
            let samples: Vec<Samples> = (0..self.subspaces.len())
                .map(|si| self.samples(ev, si))
                .collect();
            // The global phase judges every subspace against the best run of all; a search in
            // a box has one subspace.
            let against = self
                .region
                .is_none()
                .then(|| samples.iter().filter_map(|s| s.best).reduce(f64::min))
                .flatten();
            for (si, samples) in samples.iter().enumerate() {
                if !self.open(si) {
                    continue;
                }
                if let Some((p, relative)) = self.propose(samples, si, against) {
                    self.quiet[si] = if relative >= EI_STOP {
                        0
                    } else {
                        self.quiet[si] + 1
                    };
                    if self.quiet[si] < QUIET_ITERATIONS {
                        batch_points.push((si, p));
                        self.spent[si] += 1;
                    }
                }
            }
            // Empty when every subspace fell quiet (its last point not simulated) or had no
            // candidate left.
            if batch_points.is_empty() || (0..self.subspaces.len()).all(|si| !self.open(si)) {
                // Quiet wherever the budget was not spent.
                let quiet = (0..self.subspaces.len())
                    .all(|si| self.quiet[si] >= QUIET_ITERATIONS || self.budget[si] == 0);
                self.stop = Some(if quiet {
                    NO_IMPROVEMENT_EXPECTED
                } else {
                    BUDGET_SPENT
                });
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::global::candidates;
    use crate::optimize::local::tests::{closed_form, closed_form_subspace};
    use crate::optimize::{Design, Objective};
    use argmin::core::{Executor, State};

    /// The closed-form stand-in of module `local` (optimum 0.06 s at 0.4 mm and 30 ms), 0.05 s
    /// later with a throttle A: the space with the throttle holds no design within 0.05 s of the
    /// best without it.
    fn throttle_costs_time(d: &Design) -> Evaluation {
        let mut e = closed_form(d);
        if let (Ok(m), Some(_)) = (&mut e.run, d.throttle_a_m2) {
            m.braking_time_s += 0.05;
        }
        e
    }

    #[test]
    fn a_subspace_whose_best_lies_far_behind_the_best_of_all_stops_before_its_budget() {
        let open = closed_form_subspace();
        let subspaces = [
            Subspace {
                fixed: Design {
                    throttle_a_m2: Some(1e-6),
                    ..open.fixed
                },
                ..open.clone()
            },
            open,
        ];
        let prob = Constraints::new(Objective::BrakingTime, 20e6, 1.0, f64::INFINITY, 0.01, None);
        let ev = Evaluator::new(&throttle_costs_time, &[], 0);
        let sample = candidates(&subspaces, 1, 2, None, None);
        let per_space = sample.iter().filter(|c| c.0 == 0).count();
        let infill = Infill::new(&prob, &subspaces, sample, 8, 1);
        let res = Executor::new(&ev, infill)
            .configure(|_| SearchState::new())
            .run()
            .unwrap();
        let runs = |si: usize| {
            res.solver
                .evaluated
                .iter()
                .filter(|(c, _)| c.0 == si)
                .count()
        };
        // Budgets of 16 infill runs each. The throttled space stops after its first two
        // proposals, both quiet: its models expect next to nothing below the unthrottled best
        // (judged against its own best it makes 5). The first is simulated, the second is not.
        // The other goes on until it has converged.
        let (throttled, open) = (runs(0) - per_space, runs(1) - per_space);
        assert_eq!(
            throttled,
            QUIET_ITERATIONS - 1,
            "infill runs with the throttle"
        );
        assert!(
            open > throttled,
            "{open} without, {throttled} with the throttle"
        );
        // The best run is the unthrottled space's, near the optimum.
        let best = res.state().centre.as_ref().unwrap();
        assert_eq!(best.design.throttle_a_m2, None);
        let t = best.metrics().unwrap().braking_time_s;
        assert!(t < 0.065, "best {t} s");
    }
}
