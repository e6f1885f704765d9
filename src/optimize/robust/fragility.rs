//! Fragility (step 4 of [`super`]): braking time and peak over the envelope at ±1 % of each
//! free variable (±0.5 ms of the response time); among the designs found near the best, the one
//! with the smallest spread is recommended.

use super::points::{design_points, design_worst, offenders};
use super::{Alternative, Ctx, Robustness};
use super::{FRAGILITY_RESPONSE_TIME_STEP_S, FRAGILITY_STEP, NEAR_BEST_FRACTION};
use crate::metrics::Metrics;
use crate::optimize::envelope::Envelope;
use crate::optimize::{
    ActiveLimit, Design, DesignSpace, Evaluation, Objective, OptimizeResult, Settings, Var,
};
use rayon::prelude::*;

/// Encoded (unit-box) distance in some variable above which two designs are distinct
/// candidates.
const DISTINCT_CANDIDATE: f64 = 0.02;

/// The fragility of `d` over `env`'s points: ±step of each free variable, measured on the
/// braking time and on the objective.
fn robustness_of(env: &Envelope, s: &Settings, center: &Evaluation) -> Option<Robustness> {
    let m0 = center.metrics()?;
    let neighbours = neighbours(&s.space, &center.design);
    let evals: Vec<Evaluation> = neighbours.par_iter().map(|n| env.evaluate(n)).collect();
    let speed = |m: &Metrics| m.steady_speed_m_s.abs();
    let (mut lo, mut hi) = (m0.braking_time_s, m0.braking_time_s);
    let (mut vlo, mut vhi) = (speed(&m0), speed(&m0));
    let mut peak = m0.rating_pressure_pa;
    let time = |m: &Metrics| s.objective.time_of(m);
    let (mut tlo, mut thi) = (time(&m0), time(&m0));
    for e in &evals {
        match e.metrics() {
            Some(m) => {
                lo = lo.min(m.braking_time_s);
                hi = hi.max(m.braking_time_s);
                tlo = tlo.min(time(&m));
                thi = thi.max(time(&m));
                vlo = vlo.min(speed(&m));
                vhi = vhi.max(speed(&m));
                peak = peak.max(m.rating_pressure_pa);
            }
            None => {
                hi = f64::INFINITY;
                thi = f64::INFINITY;
                vlo = 0.0;
            }
        }
    }
    let (objective, objective_value, objective_worst, objective_spread) = match s.objective {
        Objective::BrakingTime => ("braking_time", m0.braking_time_s, hi, hi - lo),
        Objective::SettlingTime => ("settling_time", time(&m0), thi, thi - tlo),
        Objective::Speed => ("steady_speed", speed(&m0), vlo, vhi - vlo),
    };
    Some(Robustness {
        braking_time_s: m0.braking_time_s,
        braking_time_spread_s: hi - lo,
        worst_braking_time_s: hi,
        worst_peak_pressure_pa: peak,
        neighbours: evals.len(),
        candidates: 1,
        objective,
        objective_value,
        objective_worst,
        objective_spread,
        best_by_objective: None,
    })
}

/// The neighbours of `d` the fragility is measured at: ±`FRAGILITY_STEP` of each free
/// variable of `space` (±`FRAGILITY_RESPONSE_TIME_STEP_S` of the response time), kept
/// positive. Shared with the control search's fragility ([`crate::control`]).
pub fn neighbours(space: &DesignSpace, d: &Design) -> Vec<Design> {
    let mut out = Vec::new();
    for &(var, lo, _) in &space.vars {
        let Some(x) = d.get(var) else { continue };
        let step = if var == Var::ResponseTime {
            FRAGILITY_RESPONSE_TIME_STEP_S
        } else {
            FRAGILITY_STEP * x
        };
        for sign in [-1.0, 1.0] {
            let mut n = *d;
            let v = x + sign * step;
            n.set(
                var,
                if var == Var::ResponseTime {
                    v.max(0.0)
                } else {
                    v.max(lo.min(x) * 0.5)
                },
            );
            out.push(n);
        }
    }
    out
}

/// The designs the search found near the best (within [`NEAR_BEST_FRACTION`] by the
/// objective, feasible and distinct), the best first, at most
/// [`super::RobustSettings::fragility_candidates`]; `active` holds the points searched on.
fn candidates(
    ctx: &Ctx,
    active: &Envelope,
    r: &OptimizeResult,
    seen: &[Evaluation],
) -> Vec<Evaluation> {
    let s = ctx.s;
    let best_bt = r
        .best
        .metrics()
        .map_or(f64::INFINITY, |m| s.objective.time_of(&m));
    let best_speed = r.best.metrics().map_or(0.0, |m| m.steady_speed_m_s.abs());
    let mut cands: Vec<Evaluation> = vec![active.evaluate(&r.best.design)];
    for e in seen {
        if cands.len() >= ctx.rs.fragility_candidates {
            break;
        }
        // Near the best by the objective: braking time, or speed for the speed objective.
        let near = |m: Metrics| match s.objective {
            Objective::BrakingTime | Objective::SettlingTime => {
                s.objective.time_of(&m) <= best_bt * (1.0 + NEAR_BEST_FRACTION)
            }
            Objective::Speed => m.steady_speed_m_s.abs() >= best_speed * (1.0 - NEAR_BEST_FRACTION),
        };
        let ok = r.limits.violation(e) == 0.0 && e.metrics().is_some_and(near);
        let distinct = cands.iter().all(|c| {
            let (u, v) = (
                s.space.encode(&vals(&c.design, s)),
                s.space.encode(&vals(&e.design, s)),
            );
            u.iter()
                .zip(&v)
                .any(|(a, b)| (a - b).abs() > DISTINCT_CANDIDATE)
        });
        if ok && distinct {
            cands.push(e.clone());
        }
    }
    cands
}

/// Step 4: the least fragile of the candidates (on the `active` points of `check`) replaces
/// `r`'s best when it meets every limit at every checked point (`all` then its evaluations);
/// returns the recommended design's fragility over every design point.
pub(super) fn least_fragile(
    ctx: &mut Ctx,
    check: &Envelope,
    active: &[usize],
    r: &mut OptimizeResult,
    all: &mut Vec<Evaluation>,
    seen: &[Evaluation],
) -> Option<Robustness> {
    let s = ctx.s;
    let sub_active = check.subset(active);
    let cands = candidates(ctx, &sub_active, r, seen);
    let n_cands = cands.len();
    let mut scored: Vec<(Evaluation, Robustness)> = cands
        .iter()
        .filter_map(|c| robustness_of(&sub_active, s, c).map(|rb| (c.clone(), rb)))
        .collect();
    // The best by the objective is the first candidate; the least fragile is recommended.
    let best = scored.first().map(|(e, rb)| {
        let at_margin = e.metrics().is_some_and(|m| {
            r.limits
                .active(&m, &e.design, &s.space)
                .iter()
                .any(|l| matches!(l, ActiveLimit::StrokeMargin { .. }))
        });
        (e.design, rb.clone(), at_margin)
    });
    scored.sort_by(|a, b| a.1.objective_spread.total_cmp(&b.1.objective_spread));
    let mut passed_over = None;
    if let Some((pick, pick_rb)) = scored.first() {
        if pick.design != r.best.design {
            let all2 = check.evaluate_points(&pick.design);
            let w = design_worst(check, &pick.design, &all2);
            let real_ok = offenders(check, &all2, &r.limits, f64::INFINITY).is_empty();
            if real_ok && r.limits.violation(&w) == 0.0 {
                r.best = w;
                *all = all2;
                passed_over = best.map(|(design, rb, at_stroke_margin)| Alternative {
                    design,
                    objective_value: rb.objective_value,
                    objective_spread: rb.objective_spread,
                    recommended_value: pick_rb.objective_value,
                    recommended_spread: pick_rb.objective_spread,
                    at_stroke_margin,
                });
            }
        }
    }
    // The recommended design's fragility over every point.
    let denv = check.subset(&design_points(check));
    let center = design_worst(check, &r.best.design, all);
    robustness_of(&denv, s, &center).map(|mut rb| {
        rb.candidates = n_cands;
        rb.best_by_objective = passed_over;
        rb
    })
}

/// The values of the free variables of `s` in `d` (an absent throttle at its lower bound).
fn vals(d: &Design, s: &Settings) -> Vec<f64> {
    s.space
        .vars
        .iter()
        .map(|&(v, lo, _)| d.get(v).unwrap_or(lo))
        .collect()
}
