//! The fragility of a control answer, measured on its objective: the answer's design and its
//! neighbours run at every envelope point under the answer's rule (one scan offset, the
//! problem's physics), so the spread is the design's, not the scan's.

use super::evaluate::{no_rule, Evaluated};
use super::points::{envelope, point_problem_under, rule_at};
use super::timing::{run_offsets, OffsetRuns};
use super::ControlSpec;
use crate::optimize::Design;
use crate::problem::Problem;
use crate::simulate::SimError;
use rayon::prelude::*;
use std::sync::atomic::AtomicUsize;

/// The fragility of a control answer, measured on its objective: the answer's design and its
/// neighbours (±1 % of each free variable, ±0.5 ms of the response time,
/// [`crate::optimize::robust::fragility_neighbours`]) run at every envelope point under the
/// answer's rule (one scan offset, the problem's physics), so the spread is the design's, not
/// the scan's.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fragility {
    /// The design's worst cycle time at those runs, s.
    pub cycle_time_s: f64,
    /// The neighbours' worst, s, and the spread (max − min over the design and its
    /// neighbours), s.
    pub worst_cycle_time_s: f64,
    /// The worst cycle time among the neighbours minus the design's, s.
    pub cycle_time_spread_s: f64,
    /// The largest |landing error| of the neighbours under the same rule, m.
    pub worst_error_m: f64,
    /// Designs simulated around the answer.
    pub neighbours: usize,
    /// Neighbour runs that failed (counted in the worst as infinite).
    pub failed: usize,
}

/// The fragility of `best` (see [`Fragility`]); the simulations it ran are added to `count`.
pub(crate) fn fragility(
    base: &Problem,
    spec: &ControlSpec,
    best: &Evaluated,
    count: &AtomicUsize,
) -> Option<Fragility> {
    let points = envelope(spec);
    let worst = |d: &Design| -> Result<(f64, f64), SimError> {
        let runs: Vec<Result<OffsetRuns, SimError>> = points
            .par_iter()
            .map(|pt| {
                let rule = rule_at(
                    spec,
                    best.rule(pt.direction)
                        .ok_or_else(|| no_rule(pt.direction))?,
                    pt,
                );
                let p = point_problem_under(base, spec, d, pt, base.physics);
                run_offsets(
                    &p,
                    &rule,
                    &spec.timing,
                    1,
                    spec.tolerance_m,
                    spec.proof,
                    count,
                )
            })
            .collect();
        runs.into_iter().try_fold((0.0f64, 0.0f64), |(c, e), r| {
            let r = r?;
            Ok((c.max(r.cycle_time_s), e.max(r.worst_error_m())))
        })
    };
    let (c0, e0) = worst(&best.design).ok()?;
    let neighbours = crate::optimize::robust::fragility_neighbours(&spec.space, &best.design);
    let (mut lo, mut hi, mut err, mut failed) = (c0, c0, e0, 0);
    for n in &neighbours {
        match worst(n) {
            Ok((c, e)) => {
                lo = lo.min(c);
                hi = hi.max(c);
                err = err.max(e);
            }
            Err(_) => {
                failed += 1;
                hi = f64::INFINITY;
            }
        }
    }
    Some(Fragility {
        cycle_time_s: c0,
        worst_cycle_time_s: hi,
        cycle_time_spread_s: hi - lo,
        worst_error_m: err,
        neighbours: neighbours.len(),
        failed,
    })
}
