//! The design search of `control` on the unit cube of the optimizer's design space: a batch of
//! candidates, then constrained expected improvement on kriging models, over the whole cube and
//! then in a trust region around the best design. Each phase is an argmin [`Solver`] run by
//! argmin's [`Executor`]; every design is simulated (the models only choose where).
//!
//! The merit of a point is a feasibility-rules merit (Deb 2000) folded into one number: a
//! feasible design costs its worst cycle time (seconds, far below `INFEASIBLE_OFFSET`), an
//! infeasible one `INFEASIBLE_OFFSET + violation`, so every feasible design beats every
//! infeasible one and infeasible ones compare by their violation. The models are fitted to the
//! parts, not to the merit: the worst cycle time, and each normalised limit `g_k ≤ 0` at its
//! worst over the envelope ([`Evaluated::model_values`]); a design that failed enters no model.
//!
//! 1. The candidates, all evaluated in one parallel batch: the pressure edge (for
//!    `EDGE_STARTS` response times across their bounds, the largest opening whose peak stays
//!    within pmax at the heaviest load in the forward direction, throttles open: the fastest
//!    designs that are safe for that response time; at response time 0 this is the
//!    optimizer's baseline), the centre of the cube and a seeded Latin hypercube of
//!    `SAMPLES_PER_VAR` points per free variable (McKay, Beckman & Conover 1979). The feasible
//!    designs form a thin wedge between the pressure limit (too short a response time for the
//!    opening) and the tolerance (too long); the sample alone seldom lands in it, the edge
//!    starts lie on its pressure side by construction.
//! 2. The global phase: `INFILL_PER_VAR` runs per free variable at most, each where the models
//!    expect the largest feasible improvement over the whole cube (the optimizer's acquisition,
//!    [`crate::optimize::propose`]; Schonlau, Welch & Jones 1998), until they expect less than
//!    [`EI_STOP`] of the best cycle time twice running.
//! 3. The local phase: the same acquisition in a box around the best design, which moves to
//!    each improvement, doubles after `SUCCESSES_TO_GROW` improvements running and halves after
//!    `FAILURES_TO_SHRINK` runs without one (TuRBO's trust region: Eriksson et al. 2019,
//!    NeurIPS), until it is narrower than `MIN_STEP` or the evaluation budget is spent. The
//!    wedge's edges are oblique to the axes; a model-placed step runs along them, where a poll
//!    along the axes would leave the wedge. It runs again from the best feasible design at
//!    least `BASIN_DISTANCE` from every start and answer before (`LOCAL_BASINS` in all): the
//!    throttles and the opening meter the same flow, so a throttled design with a wide opening
//!    and an open one with a narrow opening are two basins, and which is faster depends on the
//!    move.
//!
//! The models' hyperparameters are fitted by maximum likelihood in the global phase when the
//! runs have grown by `REFIT_GROWTH` since the last fit, and kept in between and in the local
//! phase (whose runs are close together and say little about the length scales). A limit
//! farther than `FAR_INSIDE` inside its bound at every run (the stroke margin, mostly) gets no
//! model: it would multiply the acquisition by 1. Everything is deterministic: the same inputs
//! give the same design.

use super::{evaluate, ControlError, ControlSpec, Evaluated, MovePoint};
use crate::numerics::foreign::ForeignError;
use crate::numerics::kriging::Hyper;
use crate::optimize::{
    self as optimize, baseline_with, propose, seeded_latin_hypercube, BaselineOutcome, Design,
    Region, Samples, SplitMix, Var, EI_STOP,
};
use crate::problem::Problem;
use argmin::core::{
    CostFunction, Error, Executor, IterState, Problem as ArgminProblem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Infill evaluations per free variable, at most (the expected-improvement phase).
pub(crate) const INFILL_PER_VAR: usize = 8;
/// A limit whose normalised value is below `−FAR_INSIDE` at every run gets no model (module
/// docs): half of its bound away, the probability of meeting it is 1.
pub(crate) const FAR_INSIDE: f64 = 0.5;
/// The models' hyperparameters are fitted again by maximum likelihood when the usable runs
/// have grown by this factor since the last fit (in between they are kept).
pub(crate) const REFIT_GROWTH: f64 = 1.2;
/// The local phase's first trust-region half-width, and its largest, unit cube.
pub(crate) const LOCAL_RADIUS: f64 = 0.05;
pub(crate) const LOCAL_RADIUS_MAX: f64 = 0.2;
/// Basins the local phase searches at most: the best design's, then the best design's at least
/// `BASIN_DISTANCE` (unit cube, in some coordinate) from every start and answer before.
pub(crate) const LOCAL_BASINS: usize = 2;
pub(crate) const BASIN_DISTANCE: f64 = 0.25;
/// Improvements running after which the trust region doubles.
pub(crate) const SUCCESSES_TO_GROW: usize = 3;
/// Runs without improvement after which it halves.
pub(crate) const FAILURES_TO_SHRINK: usize = 2;
/// An improvement of the local phase is at least this fraction of the centre's merit.
pub(crate) const IMPROVEMENT: f64 = 1e-5;

/// Added to the violation of an infeasible design (module docs), s.
pub(crate) const INFEASIBLE_OFFSET: f64 = 1e3;
/// The local phase stops when its trust region is narrower than this, in the unit cube.
pub(crate) const MIN_STEP: f64 = 1e-3;
/// Latin-hypercube candidates per free variable.
pub(crate) const SAMPLES_PER_VAR: usize = 8;
/// Response times of the pressure-edge starts.
pub(crate) const EDGE_STARTS: usize = 8;
/// Seed of the Latin hypercube (any fixed number: the search is reproducible).
pub(crate) const SAMPLE_SEED: u64 = 14;

type Cube = Vec<f64>;

/// The search's first candidates on the pressure edge ([`edge_starts`]) and the simulations
/// that found them. They depend on the move, the load, the space and the limits, not on the
/// timing or the budget: a search of the same move switched otherwise starts from them too.
#[derive(Debug, Clone)]
pub(crate) struct PressureEdge {
    starts: Vec<Cube>,
    runs: usize,
}

type CubeState = IterState<Cube, (), (), (), (), f64>;
/// A phase's best point with its merit, and the models' hyperparameters at its end.
type PhaseEnd = ((Cube, f64), Option<Vec<Hyper>>);

/// The merit of evaluated designs, cached on the exact point.
struct Merit<'a> {
    base: &'a Problem,
    spec: &'a ControlSpec,
    cache: Mutex<HashMap<Vec<u64>, Evaluated>>,
}

impl Merit<'_> {
    fn design(&self, u: &[f64]) -> Design {
        let mut d = Design::of(self.base);
        for (&(var, _, _), x) in self.spec.space.vars.iter().zip(self.spec.space.decode(u)) {
            d.set(var, x);
        }
        d
    }

    fn merit(e: &Evaluated) -> f64 {
        if e.feasible() {
            e.worst_cycle_time_s
        } else {
            INFEASIBLE_OFFSET + e.violation
        }
    }

    fn evaluations(&self) -> usize {
        self.cache.lock().map_or(0, |c| c.len())
    }

    /// `value` of every evaluated design, with its point, in the order of the points (the
    /// cache's own order is not reproducible).
    fn sorted<T>(&self, value: impl Fn(&Evaluated) -> T) -> Vec<(Cube, T)> {
        let mut runs: Vec<(&Vec<u64>, T)> = Vec::new();
        let Ok(cache) = self.cache.lock() else {
            return Vec::new();
        };
        runs.extend(cache.iter().map(|(k, e)| (k, value(e))));
        runs.sort_by(|a, b| a.0.cmp(b.0));
        runs.into_iter()
            .map(|(k, v)| (k.iter().map(|b| f64::from_bits(*b)).collect(), v))
            .collect()
    }

    /// Every evaluated design and its merit, best first (ties in the order of their points).
    fn ranked(&self) -> Vec<(Cube, f64)> {
        let mut runs = self.sorted(Self::merit);
        runs.sort_by(|a, b| a.1.total_cmp(&b.1));
        runs
    }

    /// Every evaluated design as the models' samples, in the order of their points.
    fn samples(&self) -> Samples {
        let runs = self.sorted(Evaluated::model_values);
        // A limit far inside its bound at every run (the stroke margin, mostly) would only
        // multiply the acquisition by 1: it gets no model.
        let width = runs
            .iter()
            .find_map(|r| r.1.as_ref().map(|v| v.1.len()))
            .unwrap_or(0);
        let modelled: Vec<usize> = (0..width)
            .filter(|&k| {
                runs.iter()
                    .filter_map(|r| r.1.as_ref())
                    .any(|v| v.1[k] > -FAR_INSIDE)
            })
            .collect();
        let mut samples = Samples::default();
        for (u, values) in runs {
            let values = values.map(|(f, g)| (f, modelled.iter().map(|&k| g[k]).collect()));
            samples.push(u, values);
        }
        samples
    }
}

impl CostFunction for Merit<'_> {
    type Param = Cube;
    type Output = f64;

    fn cost(&self, u: &Cube) -> Result<f64, Error> {
        let key: Vec<u64> = u.iter().map(|x| x.to_bits()).collect();
        if let Some(e) = self.cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Ok(Self::merit(&e));
        }
        let e = evaluate(self.base, self.spec, &self.design(u));
        let m = Self::merit(&e);
        if let Ok(mut c) = self.cache.lock() {
            c.insert(key, e);
        }
        Ok(m)
    }
}

/// The local searches share one merit (and its cache).
impl CostFunction for &Merit<'_> {
    type Param = Cube;
    type Output = f64;

    fn cost(&self, u: &Cube) -> Result<f64, Error> {
        (**self).cost(u)
    }
}

/// The expected-improvement phases on the unit cube (module docs): each iteration fits kriging
/// models of the worst cycle time and of each limit to every design evaluated so far and
/// evaluates the point of largest constrained expected improvement
/// ([`crate::optimize::propose`]), over the whole cube (the global phase) or over a trust
/// region around the best design (the local phase). The global phase stops when the models
/// expect less than [`EI_STOP`] of the best cycle time twice running. The local phase doubles
/// its region after [`SUCCESSES_TO_GROW`] improvements running and halves it after
/// [`FAILURES_TO_SHRINK`] runs that improve nothing (or that the models expect nothing of),
/// and stops when it is smaller than [`MIN_STEP`] (Eriksson et al. 2019, "Scalable global
/// optimization via local Bayesian optimization", NeurIPS: TuRBO's trust region). Both stop
/// after `budget` evaluations.
struct ExpectedImprovement {
    budget: usize,
    used: usize,
    quiet: usize,
    hyper: Option<Vec<Hyper>>,
    /// Usable runs at the last maximum-likelihood fit.
    fitted_at: usize,
    rng: SplitMix,
    /// The local phase's trust region (`None`: the global phase), its centre's merit, and the
    /// improvements and failures running.
    region: Option<Region>,
    centre_merit: f64,
    successes: usize,
    failures: usize,
    stop: Option<&'static str>,
}

impl ExpectedImprovement {
    fn new(budget: usize, region: Option<Region>) -> Self {
        Self {
            budget,
            used: 0,
            quiet: 0,
            hyper: None,
            fitted_at: 0,
            rng: SplitMix(SAMPLE_SEED),
            region,
            centre_merit: f64::INFINITY,
            successes: 0,
            failures: 0,
            stop: None,
        }
    }

    /// The local phase's bookkeeping after a run of merit `c` at `u` (struct docs).
    fn update_region(&mut self, u: &[f64], c: f64) {
        let Some(region) = self.region.as_mut() else {
            return;
        };
        if c < self.centre_merit - IMPROVEMENT * self.centre_merit.abs() {
            region.centre = u.to_vec();
            self.centre_merit = c;
            self.successes += 1;
            self.failures = 0;
        } else {
            self.failures += 1;
            self.successes = 0;
        }
        if self.successes >= SUCCESSES_TO_GROW {
            region.radius = (2.0 * region.radius).min(LOCAL_RADIUS_MAX);
            self.successes = 0;
        } else if self.failures >= FAILURES_TO_SHRINK {
            region.radius *= 0.5;
            self.failures = 0;
        }
        if region.radius < MIN_STEP {
            self.stop = Some("trust region below its smallest step");
        }
    }
}

impl<'m> Solver<&'m Merit<'m>, CubeState> for ExpectedImprovement {
    fn name(&self) -> &str {
        "constrained expected improvement on kriging models"
    }

    fn init(
        &mut self,
        problem: &mut ArgminProblem<&'m Merit<'m>>,
        mut state: CubeState,
    ) -> Result<(CubeState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("the infill needs the best candidate"))?;
        let c = problem.cost(&x)?;
        self.centre_merit = c;
        Ok((state.param(x).cost(c), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<&'m Merit<'m>>,
        state: CubeState,
    ) -> Result<(CubeState, Option<KV>), Error> {
        let samples = problem
            .problem
            .as_ref()
            .ok_or_else(|| Error::msg("the search's merit is missing"))?
            .samples();
        let refit =
            self.region.is_none() && samples.len() as f64 >= REFIT_GROWTH * self.fitted_at as f64;
        if refit {
            self.fitted_at = samples.len();
        }
        let region = self.region.clone();
        let Some((u, relative)) = propose(
            &samples,
            &mut self.hyper,
            refit,
            region.as_ref(),
            &mut self.rng,
            None,
        ) else {
            self.stop = Some("no model");
            return Ok((state, None));
        };
        let c = problem.cost(&u)?;
        self.used += 1;
        let expected = relative >= EI_STOP;
        self.quiet = if expected { 0 } else { self.quiet + 1 };
        if self.region.is_some() {
            self.update_region(&u, c);
        } else if self.quiet >= 2 {
            self.stop = Some("no improvement expected");
        }
        if self.used >= self.budget {
            self.stop = Some("budget spent");
        }
        let kv = argmin::kv!("expected improvement" => relative;);
        Ok((state.param(u).cost(c), Some(kv)))
    }

    fn terminate(&mut self, _state: &CubeState) -> TerminationStatus {
        match self.stop {
            Some(why) => TerminationStatus::Terminated(TerminationReason::SolverExit(why.into())),
            None => TerminationStatus::NotTerminated,
        }
    }
}

/// The pressure edge of the design space: for each response time of a ladder of
/// [`EDGE_STARTS`] across its bounds (or the problem's response time when it is not free),
/// the largest opening whose peak stays within pmax at the heaviest load in the forward
/// direction (the optimizer's baseline bisection, [`baseline_with`]; with the real-oil check,
/// the higher of the paper and the realistic peak), throttles open (at their upper bounds).
/// The first is the optimizer's baseline itself. The simulations they took.
pub(crate) fn edge_starts(base: &Problem, spec: &ControlSpec) -> PressureEdge {
    let heaviest = MovePoint::nominal(spec.mass_range().1, spec.forward(), spec.target_m());
    let mut p = super::point_problem(base, spec, &Design::of(base), &heaviest);
    p.params.switch_off_position = Some(spec.target_m());
    let real = super::real_check(base, spec);
    let mut p_real = p.clone();
    p_real.apply_physics(crate::problem::Physics::Realistic);
    let rt_bounds = spec.space.bounds(Var::ResponseTime);
    let ladder: Vec<f64> = match rt_bounds {
        Some((lo, hi)) => (0..EDGE_STARTS)
            .map(|i| lo + (hi - lo) * i as f64 / EDGE_STARTS as f64)
            .collect(),
        None => vec![p.params.response_time],
    };
    let runs = AtomicUsize::new(0);
    let starts = ladder
        .par_iter()
        .filter_map(|&rt| {
            let simulate = |d: &Design| {
                let d = Design {
                    response_time_s: rt,
                    ..*d
                };
                runs.fetch_add(1, Ordering::Relaxed);
                let paper = optimize::evaluate(&p, &d);
                if !real {
                    return paper;
                }
                // With the real-oil check the edge is where the higher of the two peaks meets
                // pmax.
                runs.fetch_add(1, Ordering::Relaxed);
                let realistic = optimize::evaluate(&p_real, &d);
                let peak = |e: &optimize::Evaluation| {
                    e.metrics().map_or(f64::INFINITY, |m| m.rating_pressure_pa)
                };
                if peak(&realistic) > peak(&paper) {
                    realistic
                } else {
                    paper
                }
            };
            let margin = spec.stroke_margin_m;
            let found = baseline_with(&simulate, spec.pmax_pa, margin, spec.space.opening_bounds());
            let opening = match found.ok()? {
                BaselineOutcome::Found(b) => b.evaluation.design.opening_m,
                BaselineOutcome::Infeasible(e) => e.design.opening_m,
            };
            let x: Vec<f64> = spec
                .space
                .vars
                .iter()
                .map(|&(var, lo, hi)| match var {
                    Var::Opening => opening,
                    Var::ResponseTime => rt,
                    Var::ThrottleA | Var::ThrottleB => hi,
                    _ => lo,
                })
                .collect();
            Some(spec.space.encode(&x))
        })
        .collect();
    PressureEdge {
        starts,
        runs: runs.into_inner(),
    }
}

/// Search the design (module docs) from the pressure edge `edge` of the move; the best evaluated
/// design, the number of designs evaluated and the simulations they took (the edge's included).
pub(crate) fn run(
    base: &Problem,
    spec: &ControlSpec,
    edge: &PressureEdge,
) -> Result<(Evaluated, usize, usize), ControlError> {
    let merit = Merit {
        base,
        spec,
        cache: Mutex::new(HashMap::new()),
    };
    let dim = spec.space.vars.len();
    let (mut candidates, edge_runs) = (edge.starts.clone(), edge.runs);
    candidates.push(vec![0.5; dim]);
    if dim > 0 {
        candidates.extend(seeded_latin_hypercube(
            SAMPLES_PER_VAR * dim,
            dim,
            SAMPLE_SEED,
        ));
    }
    let costs: Vec<f64> = candidates
        .par_iter()
        .map(|u| merit.cost(u))
        .collect::<Result<_, _>>()
        .map_err(search_error)?;
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    // Stable: ties keep the candidates' order (pressure edge, centre, sample).
    order.sort_by(|&a, &b| costs[a].total_cmp(&costs[b]));
    let mut best = (candidates[order[0]].clone(), costs[order[0]]);
    if dim > 0 {
        let left = |m: &Merit| spec.max_evaluations.saturating_sub(m.evaluations());
        let budget = (INFILL_PER_VAR * dim).min(left(&merit));
        let mut hyper = None;
        if budget > 0 {
            let (found, h) = expected_improvement(&merit, &best.0, budget, None, None)?;
            hyper = h;
            if found.1 < best.1 {
                best = found;
            }
        }
        // The local phase in each basin: from the best design, then from the best one far
        // from every start and answer so far (LOCAL_BASINS at most).
        let mut visited: Vec<Cube> = Vec::new();
        let mut start = Some(best.clone());
        for _ in 0..LOCAL_BASINS {
            let (Some(from), budget) = (start.take(), left(&merit)) else {
                break;
            };
            if budget == 0 {
                break;
            }
            let region = Region {
                centre: from.0.clone(),
                radius: LOCAL_RADIUS,
            };
            let (found, h) =
                expected_improvement(&merit, &from.0, budget, Some(region), hyper.clone())?;
            hyper = h.or(hyper);
            visited.extend([from.0, found.0.clone()]);
            if found.1 < best.1 {
                best = found;
            }
            start = merit.ranked().into_iter().find(|(u, c)| {
                *c < INFEASIBLE_OFFSET
                    && visited
                        .iter()
                        .all(|v| v.iter().zip(u).any(|(a, b)| (a - b).abs() > BASIN_DISTANCE))
            });
        }
    }
    finish(merit, &best.0, edge_runs)
}

/// One expected-improvement phase from `start` (`region`: the local phase's trust region;
/// `hyper`: the models' hyperparameters so far): its best point and merit, and the models'
/// hyperparameters at its end.
fn expected_improvement(
    merit: &Merit,
    start: &Cube,
    budget: usize,
    region: Option<Region>,
    hyper: Option<Vec<Hyper>>,
) -> Result<PhaseEnd, ControlError> {
    // The local phase keeps the hyperparameters it is given (it never refits them).
    let mut solver = ExpectedImprovement::new(budget, region);
    solver.hyper = hyper;
    let result = Executor::new(merit, solver)
        .configure(|s| s.param(start.clone()).max_iters(budget as u64))
        .run()
        .map_err(search_error)?;
    let best = result
        .state
        .get_best_param()
        .cloned()
        .ok_or_else(|| ControlError::Internal("the infill kept no point"))?;
    Ok(((best, result.state.get_best_cost()), result.solver.hyper))
}

fn search_error(e: Error) -> ControlError {
    ControlError::Search(ForeignError::new("the design search", e))
}

/// The evaluated design at `u`, the evaluation count and the simulations.
fn finish(
    merit: Merit,
    u: &Cube,
    other_runs: usize,
) -> Result<(Evaluated, usize, usize), ControlError> {
    merit.cost(&u.to_vec()).map_err(search_error)?;
    let n = merit.evaluations();
    let key: Vec<u64> = u.iter().map(|x| x.to_bits()).collect();
    let cache = merit
        .cache
        .into_inner()
        .map_err(|_| ControlError::Internal("evaluation cache poisoned"))?;
    let simulations = other_runs + cache.values().map(|e| e.simulations).sum::<usize>();
    let e = cache
        .get(&key)
        .cloned()
        .ok_or_else(|| ControlError::Internal("best design not evaluated"))?;
    Ok((e, n, simulations))
}
