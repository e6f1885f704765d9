//! Bisection of an interval on a pass/fail test, as an argmin [`Solver`]: the optimizer's
//! baseline (the largest opening whose peak stays within pmax) and the surrogates' inverse
//! questions (the last value of an input at which every limit holds) both bracket the boundary
//! between a passing and a failing point of a monotone test and halve the bracket.
//!
//! The problem is the test itself, `x ↦ (passes, what the test found)`; each iteration
//! evaluates the midpoint and keeps the half that still brackets the boundary, remembering what
//! the test found at the latest passing and the latest failing point. argmin's [`IterState`]
//! holds the passing end as its parameter and the bracket's width as its cost, so argmin stops
//! it when the width reaches a target (`target_cost`), after `max_iters`, or when the midpoint
//! is no longer distinct from the ends in floating point (`SolverConverged`).
//!
//! argmin's own 1-D solvers do not fit: golden-section search and Brent's method minimise a
//! function, and Brent's root finder needs a continuous sign change; here the test is a
//! verdict (a limit holds or not, the first violated limit changes along the way), and the
//! answer must be a point that passes.

use argmin::core::{
    Error, IterState, Problem, Solver, State, TerminationReason, TerminationStatus, KV,
};

/// argmin's state of a bisection: the passing end (parameter) and the bracket's width (cost).
pub(crate) type BisectState = IterState<f64, (), (), (), (), f64>;

/// A test of a point: whether it passes, and what the test found there.
pub(crate) type Verdict<T> = (bool, T);

/// The bisection between a passing and a failing point.
#[derive(Debug, Clone, PartialEq)]
pub struct Bisection<T> {
    pass: f64,
    fail: f64,
    /// What the test found at the latest passing point evaluated (`None`: only the start).
    pub pass_found: Option<T>,
    /// What the test found at the latest failing point.
    pub fail_found: Option<T>,
    exhausted: bool,
}

impl<T> Bisection<T> {
    /// Between `pass` (passes the test) and `fail` (fails it), in either order on the line.
    pub fn new(pass: f64, fail: f64) -> Self {
        Self {
            pass,
            fail,
            pass_found: None,
            fail_found: None,
            exhausted: false,
        }
    }

    /// What the test found at the failing start.
    #[must_use]
    pub fn failing_with(mut self, found: T) -> Self {
        self.fail_found = Some(found);
        self
    }

    /// The state to start from: the passing end, the width, and the target width.
    pub(crate) fn state(&self, target_width: f64, max_iters: u64) -> BisectState {
        BisectState::new()
            .param(self.pass)
            .cost(self.width())
            .target_cost(target_width)
            .max_iters(max_iters)
    }

    /// The bracket's width.
    pub(crate) fn width(&self) -> f64 {
        (self.fail - self.pass).abs()
    }

    /// The passing end.
    pub fn pass(&self) -> f64 {
        self.pass
    }
}

impl<F, T> Solver<F, BisectState> for Bisection<T>
where
    F: Fn(f64) -> Result<Verdict<T>, Error>,
{
    fn name(&self) -> &str {
        "bisection"
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<F>,
        state: BisectState,
    ) -> Result<(BisectState, Option<KV>), Error> {
        let mid = 0.5 * (self.pass + self.fail);
        if mid == self.pass || mid == self.fail {
            self.exhausted = true;
            return Ok((state, None));
        }
        let (passes, found) = problem.problem("test", |test| test(mid))?;
        if passes {
            self.pass = mid;
            self.pass_found = Some(found);
        } else {
            self.fail = mid;
            self.fail_found = Some(found);
        }
        Ok((state.param(self.pass).cost(self.width()), None))
    }

    fn terminate(&mut self, _state: &BisectState) -> TerminationStatus {
        if self.exhausted {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

/// Run a bisection to a target width (and at most `max_iters` halvings); the solver at its end
/// (its passing end, what the test found) and argmin's termination status.
pub fn bisect<F, T>(
    test: F,
    bisection: Bisection<T>,
    target_width: f64,
    max_iters: u64,
) -> Result<(Bisection<T>, TerminationStatus), Error>
where
    F: Fn(f64) -> Result<Verdict<T>, Error>,
{
    let state = bisection.state(target_width, max_iters);
    let res = argmin::core::Executor::new(test, bisection)
        .configure(|_| state)
        .run()?;
    let status = res.state().get_termination_status().clone();
    Ok((res.solver, status))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_to_the_target_width_and_keeps_what_the_test_found() {
        // Passes below √2; the test reports x². From [1, 2]: width 2⁻ᵏ after k halvings, so
        // 1e-6 needs 20 (2⁻²⁰ ≈ 9.5e-7).
        let test = |x: f64| Ok((x * x <= 2.0, x * x));
        let (b, status) = bisect(test, Bisection::new(1.0, 2.0), 1e-6, 100).unwrap();
        assert_eq!(
            status,
            TerminationStatus::Terminated(TerminationReason::TargetCostReached)
        );
        assert!(b.width() <= 1e-6 && b.width() > 5e-7, "{}", b.width());
        assert!(b.pass() <= 2f64.sqrt() && 2f64.sqrt() - b.pass() <= 1e-6);
        assert_eq!(b.pass_found, Some(b.pass() * b.pass()));
        assert!(b.fail_found.unwrap() > 2.0);
    }

    #[test]
    fn runs_down_to_floating_point_or_the_iteration_limit() {
        // Failing end below the passing one: the order does not matter.
        let test = |x: f64| Ok((x >= 0.3, ()));
        let (b, status) = bisect(test, Bisection::new(1.0, 0.0), 0.0, 1000).unwrap();
        assert_eq!(
            status,
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        );
        assert_eq!(b.pass(), 0.3);
        let (b, status) = bisect(test, Bisection::new(1.0, 0.0), 0.0, 3).unwrap();
        assert_eq!(
            status,
            TerminationStatus::Terminated(TerminationReason::MaxItersReached)
        );
        assert_eq!(b.pass(), 0.375);
        assert_eq!(b.width(), 0.125);
    }
}
