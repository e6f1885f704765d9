//! Verification: the answer simulated under the rule as the PLC applies it
//! ([`crate::simulate::simulate_controlled`]) at the envelope points and between them (the
//! masses between the envelope's at each target, the targets between its targets at each mass:
//! [`super::in_between`]), under each physics, at every scan offset ([`super::offsets`]). Where an
//! in-between point lands outside the tolerance its own lead becomes a table point
//! ([`MAX_REFINEMENTS`] times at most).

use super::evaluate::{assess, no_rule, Evaluated};
use super::landing::{land, Landing, LEAD_ITERATIONS};
use super::points::{envelope, in_between, physics_sets, point_problem_under, rule_at, MovePoint};
use super::timing::{centred_delay_s, offsets, run_offsets, OffsetRuns};
use super::{ControlSpec, RuleKind};
use crate::metrics::Metrics;
use crate::problem::{Physics, Problem};
use crate::simulate::SimError;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Rounds of table refinement at in-between masses at most.
pub(crate) const MAX_REFINEMENTS: usize = 3;

/// A point simulated under the rule as the PLC applies it, at every scan offset.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    /// The envelope point checked.
    pub point: MovePoint,
    /// Whether the point is one the design was searched on (else a mass or a target between
    /// them).
    pub design_point: bool,
    /// The run with the largest |error| under the problem's physics.
    pub metrics: Metrics,
    /// Its final position − target, m.
    pub error_m: f64,
    /// The runs under the problem's physics.
    pub runs: OffsetRuns,
    /// The same runs with realistic physics (the real-oil check; `None` when it is off or the
    /// runs failed: see `real_failure`).
    pub realistic: Option<OffsetRuns>,
    /// Why the realistic runs failed, if they did.
    #[serde(skip)]
    pub real_failure: Option<SimError>,
}

impl Check {
    /// The highest peak with realistic physics, Pa.
    pub(crate) fn realistic_peak_pa(&self) -> Option<f64> {
        self.realistic.as_ref().map(|r| r.peak_pressure_pa)
    }

    /// The largest |error| under either physics, m.
    pub(crate) fn worst_error_m(&self) -> f64 {
        let real = self
            .realistic
            .as_ref()
            .map_or(0.0, |r| r.worst_error_m().abs());
        self.error_m.abs().max(real)
    }
}

/// Check the rules of `best` at one point: every scan offset under each physics.
fn check_at(
    base: &Problem,
    spec: &ControlSpec,
    best: &Evaluated,
    pt: MovePoint,
    design_point: bool,
    n: usize,
    count: &AtomicUsize,
) -> Result<Check, SimError> {
    let rule = rule_at(
        spec,
        best.rule(pt.direction)
            .ok_or_else(|| no_rule(pt.direction))?,
        &pt,
    );
    let mut physics = physics_sets(base, spec).into_iter();
    let first = physics.next().unwrap_or(base.physics);
    let under = |ph: Physics| {
        let p = point_problem_under(base, spec, &best.design, &pt, ph);
        run_offsets(
            &p,
            &rule,
            &spec.timing,
            n,
            spec.tolerance_m,
            spec.proof,
            count,
        )
    };
    let runs = under(first)?;
    let (realistic, real_failure) = match physics.next().map(under) {
        Some(Ok(r)) => (Some(r), None),
        Some(Err(e)) => (None, Some(e)),
        None => (None, None),
    };
    Ok(Check {
        point: pt,
        design_point,
        metrics: runs.worst,
        error_m: runs.worst_error_m(),
        runs,
        realistic,
        real_failure,
    })
}

/// Check `best`'s rules at the envelope and in between; refine the tables where an in-between
/// point lands outside the tolerance (module docs). The checks, the points whose check failed,
/// the simulations and the approaches the runs shared ([`super::Proof::Branched`]).
pub(crate) fn verify(
    base: &Problem,
    spec: &ControlSpec,
    best: &mut Evaluated,
) -> (Vec<Check>, Vec<(MovePoint, SimError)>, usize, usize) {
    let mids = in_between(spec);
    let count = AtomicUsize::new(0);
    let mut approaches = 0;
    let mut extra: Vec<Landing> = Vec::new();
    let delay = centred_delay_s(&spec.timing);
    for round in 0..=MAX_REFINEMENTS {
        let n = offsets(&spec.timing, best.top_speed_m_s(), spec.tolerance_m);
        let mut at: Vec<(MovePoint, bool)> =
            envelope(spec).into_iter().map(|p| (p, true)).collect();
        at.extend(mids.iter().map(|&p| (p, false)));
        let runs: Vec<(MovePoint, Result<Check, SimError>)> = at
            .par_iter()
            .map(|&(pt, design_point)| {
                (pt, check_at(base, spec, best, pt, design_point, n, &count))
            })
            .collect();
        let mut checks = Vec::new();
        let mut failures = Vec::new();
        let mut outside = Vec::new();
        for (pt, r) in runs {
            match r {
                Ok(c) => {
                    approaches +=
                        c.runs.approaches + c.realistic.as_ref().map_or(0, |r| r.approaches);
                    if !c.design_point && c.worst_error_m() > spec.tolerance_m {
                        outside.push(pt);
                    }
                    checks.push(c);
                }
                Err(e) => failures.push((pt, e)),
            }
        }
        if outside.is_empty() || round == MAX_REFINEMENTS || spec.rule == RuleKind::ConstantLead {
            return (checks, failures, count.load(Ordering::Relaxed), approaches);
        }
        // Their own landings (under each physics) become table points.
        for pt in outside {
            for physics in physics_sets(base, spec) {
                let p = point_problem_under(base, spec, &best.design, &pt, physics);
                let (_, target) = spec.move_at(&pt);
                if let Ok(l) = land(&p, target, spec.tolerance_m, delay, LEAD_ITERATIONS, &count) {
                    extra.push(Landing { point: pt, ..l });
                }
            }
        }
        let mut runs: Vec<Result<Landing, SimError>> =
            best.points.iter().map(|p| Ok(p.landing.clone())).collect();
        let mut points: Vec<(MovePoint, Physics)> = best
            .points
            .iter()
            .map(|p| (p.landing.point, p.landing.physics))
            .collect();
        for l in &extra {
            points.push((l.point, l.physics));
            runs.push(Ok(l.clone()));
        }
        let simulations = AtomicUsize::new(best.simulations);
        *best = assess(base, spec, &best.design, &points, runs, &simulations);
    }
    unreachable!("the loop returns in its last round")
}
