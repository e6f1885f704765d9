//! The design search of `control`: compass search (Kolda, Lewis & Torczon 2003, "Optimization
//! by direct search", §3) on the unit cube of the optimizer's design space, as an argmin
//! [`Solver`] run by argmin's [`Executor`].
//!
//! The cost of a point is a feasibility-rules merit (Deb 2000) folded into one number: a
//! feasible design costs its worst cycle time (seconds, far below [`INFEASIBLE_OFFSET`]), an
//! infeasible one `INFEASIBLE_OFFSET + violation`, so every feasible design beats every
//! infeasible one and infeasible ones compare by their violation. Compass search only compares
//! costs, so the fold changes nothing but the bookkeeping. Each iteration polls the `2·dim`
//! points `x ± Δ·e_i` (clamped to the cube), moves to the best one that improves, else halves
//! `Δ`; it stops when `Δ` falls below [`MIN_STEP`] or the evaluation budget is spent.
//!
//! The search starts from the better of the optimizer's baseline at the heaviest load in the
//! forward direction (response time 0, no throttles, the largest opening within pmax: the
//! fastest design that is safe without tuning) and the centre of the cube.

use super::{evaluate, ControlError, ControlSpec, Evaluated, Point};
use crate::optimize::{baseline, BaselineOutcome, Design, Var};
use crate::problem::Problem;
use argmin::core::{
    CostFunction, Error, Executor, IterState, Problem as ArgminProblem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use std::collections::HashMap;
use std::sync::Mutex;

/// Added to the violation of an infeasible design (module docs), s.
pub const INFEASIBLE_OFFSET: f64 = 1e3;
/// First poll step, in the unit cube.
pub const INITIAL_STEP: f64 = 0.25;
/// The search stops when the poll step falls below this, in the unit cube.
pub const MIN_STEP: f64 = 1e-3;

type Cube = Vec<f64>;
type CubeState = IterState<Cube, (), (), (), (), f64>;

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

/// Compass search on the unit cube (module docs).
#[derive(Debug, Clone)]
pub struct CompassSearch {
    step: f64,
    min_step: f64,
    /// Evaluations allowed (polls beyond it are not made).
    budget: usize,
    used: usize,
}

impl CompassSearch {
    pub fn new(budget: usize) -> Self {
        Self {
            step: INITIAL_STEP,
            min_step: MIN_STEP,
            budget,
            used: 0,
        }
    }
}

impl<O: CostFunction<Param = Cube, Output = f64>> Solver<O, CubeState> for CompassSearch {
    fn name(&self) -> &str {
        "compass search"
    }

    fn init(
        &mut self,
        problem: &mut ArgminProblem<O>,
        mut state: CubeState,
    ) -> Result<(CubeState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("compass search needs a start"))?;
        let c = problem.cost(&x)?;
        self.used += 1;
        Ok((state.param(x).cost(c), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut ArgminProblem<O>,
        mut state: CubeState,
    ) -> Result<(CubeState, Option<KV>), Error> {
        let x = state
            .take_param()
            .ok_or_else(|| Error::msg("no current point"))?;
        let c = state.get_cost();
        let mut best: Option<(Cube, f64)> = None;
        'poll: for i in 0..x.len() {
            for sign in [1.0, -1.0] {
                if self.used >= self.budget {
                    break 'poll;
                }
                let mut y = x.clone();
                y[i] = (y[i] + sign * self.step).clamp(0.0, 1.0);
                if y[i] == x[i] {
                    continue;
                }
                let cy = problem.cost(&y)?;
                self.used += 1;
                if cy < c && best.as_ref().is_none_or(|b| cy < b.1) {
                    best = Some((y, cy));
                }
            }
        }
        let kv = argmin::kv!("step" => self.step;);
        Ok(match best {
            Some((y, cy)) => (state.param(y).cost(cy), Some(kv)),
            None => {
                self.step *= 0.5;
                (state.param(x).cost(c), Some(kv))
            }
        })
    }

    fn terminate(&mut self, _state: &CubeState) -> TerminationStatus {
        if self.step < self.min_step {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else if self.used >= self.budget {
            TerminationStatus::Terminated(TerminationReason::SolverExit(
                "evaluation budget spent".into(),
            ))
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// The start: the optimizer's baseline at the heaviest load in the forward direction, in the
/// cube (its response time and throttles at their lower bounds when free: throttles are then
/// as open as the box allows).
fn baseline_start(base: &Problem, spec: &ControlSpec) -> Option<Cube> {
    let heaviest = Point {
        mass_kg: spec.mass_range().1,
        direction: spec.forward(),
    };
    let mut p = super::point_problem(base, spec, &Design::of(base), &heaviest);
    p.params.switch_off_position = Some(spec.target_m);
    let opening = match baseline(&p, spec.pmax_pa, spec.space.opening_bounds()).ok()? {
        BaselineOutcome::Found(b) => b.evaluation.design.opening_m,
        BaselineOutcome::Infeasible(e) => e.design.opening_m,
    };
    let x: Vec<f64> = spec
        .space
        .vars
        .iter()
        .map(|&(var, lo, hi)| match var {
            Var::Opening => opening,
            Var::ThrottleA | Var::ThrottleB => hi,
            _ => lo,
        })
        .collect();
    Some(spec.space.encode(&x))
}

/// Search the design; the best evaluated design, the number of designs evaluated and the
/// simulations they took.
pub fn run(base: &Problem, spec: &ControlSpec) -> Result<(Evaluated, usize, usize), ControlError> {
    let merit = Merit {
        base,
        spec,
        cache: Mutex::new(HashMap::new()),
    };
    let dim = spec.space.vars.len();
    let centre = vec![0.5; dim];
    let start = match baseline_start(base, spec) {
        Some(b) => {
            let (cb, cc) = (merit.cost(&b), merit.cost(&centre));
            match (cb, cc) {
                (Ok(a), Ok(c)) if c < a => centre,
                _ => b,
            }
        }
        None => centre,
    };
    let best = if dim == 0 {
        start
    } else {
        let used = merit.evaluations();
        let solver = CompassSearch::new(spec.max_evaluations.saturating_sub(used).max(1));
        let result = Executor::new(merit, solver)
            .configure(|s| s.param(start).max_iters(10_000))
            .run()
            .map_err(|e| ControlError::Search(e.to_string()))?;
        let merit = result
            .problem
            .problem
            .ok_or_else(|| ControlError::Search("the problem was not returned".into()))?;
        let best = result.state.get_best_param().cloned().unwrap_or_default();
        return finish(merit, &best);
    };
    finish(merit, &best)
}

/// The evaluated design at `u`, the evaluation count and the simulations.
fn finish(merit: Merit, u: &Cube) -> Result<(Evaluated, usize, usize), ControlError> {
    merit
        .cost(&u.to_vec())
        .map_err(|e| ControlError::Search(e.to_string()))?;
    let n = merit.evaluations();
    let key: Vec<u64> = u.iter().map(|x| x.to_bits()).collect();
    let cache = merit
        .cache
        .into_inner()
        .map_err(|_| ControlError::Search("evaluation cache poisoned".into()))?;
    let simulations = cache.values().map(|e| e.simulations).sum();
    let e = cache
        .get(&key)
        .cloned()
        .ok_or_else(|| ControlError::Search("best design not evaluated".into()))?;
    Ok((e, n, simulations))
}
