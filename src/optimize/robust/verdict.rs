//! The verdict over the envelope (step 5 of [`super`]): the frontier re-judged on every point,
//! each violated limit with the point where it is worst, the real-oil check at its worst point,
//! and the worst case of the answer.

use super::points::{design_points, design_worst, worst_at};
use super::{Ctx, Envelopes, PointViolation, Realistic, Worst};
use crate::metrics::Metrics;
use crate::optimize::envelope::{Envelope, Point, Role};
use crate::optimize::{Design, Evaluation, OptimizeError, OptimizeResult, Violation};
use crate::problem::Physics;

/// The frontier's designs were judged on the searched points: re-judge them on every design
/// point (the paper-physics worst case a row states; the real-oil twins judge the answer only).
pub(super) fn rejudge_frontier(envs: &Envelopes, r: &mut OptimizeResult) {
    if envs.design.len() <= 1 {
        return;
    }
    let design = envs.check.subset(&design_points(&envs.check));
    for f in &mut r.frontier {
        let Some(d) = f.design else { continue };
        let each = design.evaluate_points(&d);
        let w = design_worst(&design, &d, &each).metrics();
        f.braking_time_s = w.map(|m| m.braking_time_s);
        f.peak_pressure_pa = w.map(|m| m.peak_pressure_pa);
        f.steady_speed_m_s = w.map(|m| m.steady_speed_m_s);
    }
}

/// Where each row of the frontier is worst: its design's latest braking and highest braking
/// peak (the row's `peak_pressure_pa`) among the design points, as indices into `envs.check`
/// (at one design point, that point). The runs are the memo's, made by [`rejudge_frontier`]
/// or the search.
pub(super) fn locate_frontier(envs: &Envelopes, r: &mut OptimizeResult) {
    let idx = design_points(&envs.check);
    let design = envs.check.subset(&idx);
    for f in &mut r.frontier {
        let Some(d) = f.design else { continue };
        let each = design.evaluate_points(&d);
        let at = |m: fn(&Metrics) -> f64| worst_at(0..each.len(), &each, m).map(|k| idx[k]);
        f.worst_at = at(|m| m.braking_time_s).zip(at(|m| m.peak_pressure_pa));
    }
}

/// The violation given per unmet limit to an answer the search found feasible and the verdict
/// does not (an infeasible answer keeps the search's own, larger, violation).
const VERDICT_VIOLATION: f64 = 1e-3;

/// The verdict on `r.best` (`all`: `best_design` at every checked point): the violated limits
/// where they are worst, and the real-oil check, its violation among them unless waived; `r`
/// turns infeasible when any is found.
pub(super) fn verdict(
    ctx: &mut Ctx,
    envs: &Envelopes,
    r: &mut OptimizeResult,
    all: &[Evaluation],
    best_design: &Design,
) -> Result<(Vec<PointViolation>, Option<Realistic>), OptimizeError> {
    let mut violations = located_violations(envs, r, all);
    let realistic = realistic_at_worst(ctx, &envs.check, all, best_design)?;
    violations.extend(
        realistic
            .as_ref()
            .and_then(|rc| realistic_violation(rc, ctx.s.pmax_pa, &envs.check)),
    );
    r.feasible = violations.is_empty() && r.feasible;
    if !r.feasible && r.violation == 0.0 {
        r.violation = violations.len() as f64 * VERDICT_VIOLATION;
    }
    Ok((violations, realistic))
}

/// Every limit `r.best` breaks, with the label of the design point where it is worst (`None`
/// for a single-point envelope); `all` is the design at every checked point.
fn located_violations(
    envs: &Envelopes,
    r: &OptimizeResult,
    all: &[Evaluation],
) -> Vec<PointViolation> {
    let single = envs.design.len() == 1;
    let check = &envs.check;
    let design_idx = design_points(check);
    r.limits
        .violations(&r.best)
        .into_iter()
        .map(|v| {
            let at = (!single).then(|| {
                worst_point_of(&v, &design_idx, all)
                    .map(|i| check.points[i].label(check))
                    .unwrap_or_default()
            });
            PointViolation { violation: v, at }
        })
        .collect()
}

/// The design point (of `design_idx`) where violation `v` is worst.
fn worst_point_of(v: &Violation, design_idx: &[usize], all: &[Evaluation]) -> Option<usize> {
    let pick = |f: &dyn Fn(&Metrics) -> f64| {
        design_idx
            .iter()
            .copied()
            .filter(|&i| all[i].metrics().is_some())
            .max_by(|&a, &b| {
                let (x, y) = (
                    all[a].metrics().map(|m| f(&m)),
                    all[b].metrics().map(|m| f(&m)),
                );
                x.unwrap_or(f64::MIN).total_cmp(&y.unwrap_or(f64::MIN))
            })
    };
    match v {
        Violation::Pmax { .. } => pick(&|m| m.rating_pressure_pa),
        Violation::StrokeMargin { .. } => pick(&|m| -m.stroke_margin_m),
        Violation::Speed { .. } => pick(&|m| -m.steady_speed_m_s.abs()),
        Violation::BrakingTime { .. } => pick(&|m| m.braking_time_s),
        Violation::SpeedCap { .. } => pick(&|m| m.steady_speed_m_s.abs()),
        Violation::EndContact { .. } => design_idx.iter().copied().find(|&i| {
            all[i]
                .metrics()
                .is_some_and(|m| m.end_contact_time_s.is_some())
        }),
        _ => design_idx.iter().copied().find(|&i| all[i].run.is_err()),
    }
}

/// The real-oil check at its worst point (the highest realistic peak); when it is waived under
/// paper physics, still simulated at the worst design point, to say what it would be.
fn realistic_at_worst(
    ctx: &mut Ctx,
    check: &Envelope,
    all: &[Evaluation],
    best_design: &Design,
) -> Result<Option<Realistic>, OptimizeError> {
    let checks = (0..check.len()).filter(|&i| check.points[i].role == Role::PeakCheck);
    Ok(match worst_at(checks, all, |m| m.rating_pressure_pa) {
        Some(i) => Some(Realistic {
            evaluation: all[i].clone(),
            at: check.points[i].clone(),
            waived: false,
        }),
        None if ctx.base.physics == Physics::Paper => {
            let i = worst_at(design_points(check), all, |m| m.rating_pressure_pa).unwrap_or(0);
            let at = Point {
                physics: Physics::Realistic,
                role: Role::PeakCheck,
                ..check.points[i].clone()
            };
            let q = Envelope::scenario(ctx.base, &at)?;
            ctx.other_sims += 1;
            Some(Realistic {
                evaluation: crate::optimize::evaluate(&q, best_design),
                at,
                waived: true,
            })
        }
        None => None,
    })
}

/// The real-oil check's violation, unless it is waived: a peak over `pmax_pa`, an end-stop
/// contact or a failed run.
fn realistic_violation(rc: &Realistic, pmax_pa: f64, check: &Envelope) -> Option<PointViolation> {
    let over = rc
        .evaluation
        .metrics()
        .is_none_or(|m| m.rating_pressure_pa > pmax_pa || m.end_contact_time_s.is_some());
    if !over || rc.waived {
        return None;
    }
    Some(PointViolation {
        violation: match rc.evaluation.metrics() {
            Some(m) => Violation::RealisticPeak {
                peak_pressure_pa: m.rating_pressure_pa,
                pmax_pa,
                source: m.rating_source,
            },
            None => Violation::RunFailed {
                reason: format!(
                    "with realistic physics: {}",
                    rc.evaluation
                        .failure()
                        .map(ToString::to_string)
                        .unwrap_or_default()
                ),
            },
        },
        at: Some(rc.at.label(check)),
    })
}

/// The longest braking time and the highest peak over the design points, and where they are.
pub(super) fn worst_of(check: &Envelope, all: &[Evaluation]) -> Worst {
    let design_idx = design_points(check);
    let arg = |f: fn(&Metrics) -> f64| worst_at(design_idx.iter().copied(), all, f).unwrap_or(0);
    let (bi, pi) = (arg(|m| m.braking_time_s), arg(|m| m.rating_pressure_pa));
    let peak = all[pi].metrics().map_or(f64::NAN, |m| m.rating_pressure_pa);
    let peak_ties = design_idx
        .iter()
        .filter(|&&i| {
            all[i]
                .metrics()
                .is_some_and(|m| (m.rating_pressure_pa - peak).abs() <= 1e-9 * peak.abs())
        })
        .count();
    Worst {
        braking_time_s: all[bi].metrics().map_or(f64::NAN, |m| m.braking_time_s),
        peak_pressure_pa: peak,
        braking_time_at: bi,
        peak_pressure_at: pi,
        peak_source: all[pi]
            .metrics()
            .map_or(crate::metrics::PeakSource::Braking, |m| m.rating_source),
        peak_ties,
    }
}
