//! The argmin [`State`] of the search's phases: the current centre (unit-cube coordinates and
//! its evaluated design), the trust-region radius, and the simulations of the last iteration
//! (the evaluation trace the observers forward, [`super::observe`]).
//!
//! The centre is always the best design of its phase by the feasibility rules (Deb 2000: a
//! feasible design beats an infeasible one, two infeasible ones compare by their normalised
//! violation, two feasible ones by the objective), which a scalar cost cannot express; so the
//! state keeps the [`Score`] and argmin's cost is the centre's objective, for display only.

use super::constraints::Score;
use super::Evaluation;
use argmin::core::{Problem, State, TerminationReason, TerminationStatus};
use std::collections::HashMap;
use std::time::Duration;

/// State of one phase of the search (a trust-region run, the global sample).
#[derive(Debug, Clone, PartialEq)]
pub struct SearchState {
    /// Unit-cube coordinates of the centre.
    pub param: Option<Vec<f64>>,
    /// The centre's evaluation.
    pub centre: Option<Evaluation>,
    /// The centre's violation and objective.
    pub(super) score: Option<Score>,
    /// Trust-region radius, unit cube (∞-norm); unused by the global phase.
    pub radius: f64,
    /// Simulations of the last iteration (cache misses), numbered as
    /// [`crate::progress::Observer::finished`] counts them.
    pub trace: Vec<(usize, Evaluation)>,
    /// Simulations of the whole optimisation so far (the baseline bisection's included).
    pub simulations: usize,
    iter: u64,
    max_iters: u64,
    last_best_iter: u64,
    counts: HashMap<String, u64>,
    time: Option<Duration>,
    status: TerminationStatus,
}

impl SearchState {
    /// Start from an evaluated centre.
    #[must_use]
    pub(super) fn centre(mut self, u: Vec<f64>, e: Evaluation, score: Score) -> Self {
        self.param = Some(u);
        self.centre = Some(e);
        self.score = Some(score);
        self
    }

    /// The first trust-region radius.
    #[must_use]
    pub(crate) fn radius(mut self, radius: f64) -> Self {
        self.radius = radius;
        self
    }

    /// At most this many iterations.
    #[must_use]
    pub(crate) fn max_iters(mut self, iters: u64) -> Self {
        self.max_iters = iters;
        self
    }

    /// Move the centre to a better design (the caller has compared them).
    pub(super) fn accept(&mut self, u: Vec<f64>, e: Evaluation, score: Score) {
        self.param = Some(u);
        self.centre = Some(e);
        self.score = Some(score);
        self.last_best_iter = self.iter;
    }
}

impl State for SearchState {
    type Param = Vec<f64>;
    type Float = f64;

    fn new() -> Self {
        Self {
            param: None,
            centre: None,
            score: None,
            radius: 0.0,
            trace: Vec::new(),
            simulations: 0,
            iter: 0,
            max_iters: u64::MAX,
            last_best_iter: 0,
            counts: HashMap::new(),
            time: Some(Duration::ZERO),
            status: TerminationStatus::NotTerminated,
        }
    }

    /// Nothing to do: the solvers only ever move the centre to a better design.
    fn update(&mut self) {}

    fn get_param(&self) -> Option<&Vec<f64>> {
        self.param.as_ref()
    }

    fn get_best_param(&self) -> Option<&Vec<f64>> {
        self.param.as_ref()
    }

    fn get_max_iters(&self) -> u64 {
        self.max_iters
    }

    fn increment_iter(&mut self) {
        self.iter += 1;
    }

    fn get_iter(&self) -> u64 {
        self.iter
    }

    fn get_cost(&self) -> f64 {
        self.score.map_or(f64::INFINITY, |s| s.objective)
    }

    fn get_best_cost(&self) -> f64 {
        self.get_cost()
    }

    /// No target: a phase ends on its own criteria (radius, iterations, a pass of the sample).
    fn get_target_cost(&self) -> f64 {
        f64::NEG_INFINITY
    }

    fn func_counts<O>(&mut self, problem: &Problem<O>) {
        for (k, &v) in &problem.counts {
            self.counts.insert(k.to_string(), v);
        }
    }

    fn get_func_counts(&self) -> &HashMap<String, u64> {
        &self.counts
    }

    fn time(&mut self, time: Option<Duration>) -> &mut Self {
        self.time = time;
        self
    }

    fn get_time(&self) -> Option<Duration> {
        self.time
    }

    fn get_last_best_iter(&self) -> u64 {
        self.last_best_iter
    }

    fn is_best(&self) -> bool {
        self.last_best_iter == self.iter
    }

    fn terminate_with(mut self, reason: TerminationReason) -> Self {
        self.status = TerminationStatus::Terminated(reason);
        self
    }

    fn get_termination_status(&self) -> &TerminationStatus {
        &self.status
    }

    fn get_termination_reason(&self) -> Option<&TerminationReason> {
        match &self.status {
            TerminationStatus::Terminated(r) => Some(r),
            TerminationStatus::NotTerminated => None,
        }
    }
}
