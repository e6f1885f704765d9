//! The other basins of the landscape (step 5 of [`super`]): the local answers the search found
//! in a basin other than the recommended design's (a steady speed apart by more than
//! [`BASIN_SPEED_RATIO`]), re-judged on every checked point, and what a reader needs to choose
//! between them: each one's braking time, what limits it, and whether the gap to the
//! recommendation exceeds the recommendation's fragility spread (beyond it the two are different
//! answers, not one answer blurred by the build tolerance).
//!
//! Why it matters: under realistic physics the braking time over the design space has one basin
//! near the required speed and one near twice it, the latter bounded by the stroke margin (the
//! test pulse's length and the start position, not the hydraulics); the engineer picks with a
//! speed requirement.

use super::points::design_points;
use super::{Ctx, Envelopes, Robustness};
use crate::optimize::envelope::worst_case;
use crate::optimize::local::MERGED;
use crate::optimize::{
    alternatives_of, ActiveLimit, Design, Evaluation, Objective, OptimizeResult, Settings,
};
use crate::progress::Phase;
use argmin::core::{TerminationReason, TerminationStatus};

/// The alternatives were judged on the searched points: re-judge them on every checked design
/// point (for one point the search's own runs stand) and keep the best feasible one of each
/// basin other than the recommended design's. The fragility step may have moved the
/// recommendation to another basin (a design within 1 % of the best but less fragile): then the
/// search's own best, `searched_best`, is the other basin's answer.
pub(super) fn rejudge_alternatives(
    ctx: &mut Ctx,
    envs: &Envelopes,
    r: &mut OptimizeResult,
    searched_best: Evaluation,
) {
    let check = &envs.check;
    let whole = check.len() > 1;
    let mut candidates = std::mem::take(&mut r.alternatives);
    if searched_best.design != r.best.design {
        candidates.push(searched_best);
    }
    let judged: Vec<Evaluation> = candidates
        .into_iter()
        .map(|a| {
            if !whole {
                return a;
            }
            let designs = check.subset(&design_points(check));
            let each = designs.evaluate_points(&a.design);
            worst_case(&designs, &a.design, &each)
        })
        .collect();
    let objective = ctx.s.objective;
    let better = |a: &Evaluation, b: &Evaluation| match (a.metrics(), b.metrics()) {
        (Some(x), Some(y)) => match objective {
            Objective::BrakingTime | Objective::SettlingTime => {
                objective.time_of(&x) < objective.time_of(&y)
            }
            Objective::Speed => x.steady_speed_m_s.abs() > y.steady_speed_m_s.abs(),
        },
        (a, _) => a.is_some(),
    };
    r.alternatives = alternatives_of(&r.best, &judged, |a| r.limits.violation(a) == 0.0, better);
}

/// An alternative answer as the outputs show it.
#[derive(Debug, Clone, PartialEq)]
pub struct BasinAnswer<'a> {
    /// The alternative design's evaluation.
    pub evaluation: &'a Evaluation,
    /// The limits it sits on (the words of [`ActiveLimit`]).
    pub active_limits: Vec<ActiveLimit>,
    /// Its braking time minus the recommended design's, s (positive: it brakes later).
    pub braking_time_gap_s: f64,
    /// True when the gap exceeds the recommended design's fragility spread (`None` when the
    /// fragility was not measured).
    pub beyond_fragility_spread: Option<bool>,
    /// Whether the local search that found it converged (its trust region shrank below the
    /// minimum step): only then is it a local optimum. `None` when no search of the result
    /// ended at it.
    pub converged: Option<bool>,
    /// Why that search stopped before converging, in words (`None` when it converged).
    pub stopped: Option<String>,
}

/// Why a search stopped that entered the speed band of an earlier answer it did not beat
/// (`local::MERGED`), in a reader's words.
pub(crate) const ENTERED_A_BETTER_BAND: &str =
    "it entered the speed band of a better design found before it";

/// How the local search of `r` that ended at `design` ended: converged, or stopped and why.
fn search_end(r: &OptimizeResult, design: &Design) -> (Option<bool>, Option<String>) {
    let run = r
        .phases
        .iter()
        .rev()
        .find(|p| p.phase == Phase::Local && p.best.as_ref() == Some(design));
    match run.map(|p| &p.termination) {
        None => (None, None),
        Some(TerminationStatus::Terminated(TerminationReason::SolverConverged)) => {
            (Some(true), None)
        }
        Some(TerminationStatus::Terminated(TerminationReason::MaxItersReached)) => {
            (Some(false), Some("its iteration limit".into()))
        }
        Some(TerminationStatus::Terminated(TerminationReason::SolverExit(why)))
            if why.as_str() == MERGED =>
        {
            (Some(false), Some(ENTERED_A_BETTER_BAND.into()))
        }
        Some(TerminationStatus::Terminated(why)) => (Some(false), Some(why.text().to_string())),
        Some(TerminationStatus::NotTerminated) => (Some(false), Some("not terminated".into())),
    }
}

/// The alternatives of `r` (see [`OptimizeResult::alternatives`]), with `robustness` the
/// recommended design's fragility.
pub fn alternatives<'a>(
    r: &'a OptimizeResult,
    s: &Settings,
    robustness: Option<&Robustness>,
) -> Vec<BasinAnswer<'a>> {
    let Some(best) = r.best.metrics() else {
        return Vec::new();
    };
    r.alternatives
        .iter()
        .filter_map(|e| {
            let m = e.metrics()?;
            let gap = m.braking_time_s - best.braking_time_s;
            let (converged, stopped) = search_end(r, &e.design);
            Some(BasinAnswer {
                converged,
                stopped,
                evaluation: e,
                active_limits: r.limits.active(&m, &e.design, &s.space),
                braking_time_gap_s: gap,
                beyond_fragility_spread: robustness.map(|rb| gap.abs() > rb.braking_time_spread_s),
            })
        })
        .collect()
}
