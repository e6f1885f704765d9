//! Fragility (step 4 of [`super`]): braking time and peak over the envelope at ±1 % of each
//! free variable (±0.5 ms of the response time); among the designs found near the best, the one
//! with the smallest spread is recommended. A candidate after the first is measured one variable
//! at a time and dropped once its spread reaches the least so far: the spread only grows with
//! more neighbours, so the pick is the one measuring every candidate in full would make.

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

/// The ranges the fragility measures over a centre and the neighbours evaluated so far: braking
/// time, the objective's time, the steady speed, and the highest rating pressure.
struct Ranges {
    objective: Objective,
    braking: (f64, f64),
    time: (f64, f64),
    speed: (f64, f64),
    peak: f64,
    neighbours: usize,
}

impl Ranges {
    fn new(s: &Settings, m0: &Metrics) -> Self {
        let (bt, t, v) = (m0.braking_time_s, s.objective.time_of(m0), speed(m0));
        Self {
            objective: s.objective,
            braking: (bt, bt),
            time: (t, t),
            speed: (v, v),
            peak: m0.rating_pressure_pa,
            neighbours: 0,
        }
    }

    /// A neighbour's run joins the ranges; a failed run counts as never braking and standing still.
    fn add(&mut self, e: &Evaluation) {
        self.neighbours += 1;
        let widen = |r: &mut (f64, f64), x: f64| *r = (r.0.min(x), r.1.max(x));
        match e.metrics() {
            Some(m) => {
                widen(&mut self.braking, m.braking_time_s);
                widen(&mut self.time, self.objective.time_of(&m));
                widen(&mut self.speed, speed(&m));
                self.peak = self.peak.max(m.rating_pressure_pa);
            }
            None => {
                self.braking.1 = f64::INFINITY;
                self.time.1 = f64::INFINITY;
                self.speed.0 = 0.0;
            }
        }
    }

    /// The objective's spread so far: it only grows as neighbours join.
    fn objective_spread(&self) -> f64 {
        let r = match self.objective {
            Objective::BrakingTime => self.braking,
            Objective::SettlingTime => self.time,
            Objective::Speed => self.speed,
        };
        r.1 - r.0
    }
}

fn speed(m: &Metrics) -> f64 {
    m.steady_speed_m_s.abs()
}

/// The fragility of `center` over `env`'s points: ±step of each free variable, measured on the
/// braking time and on the objective. With `beaten`, the spread of a design already compared:
/// the neighbours are run one variable at a time, and `None` once the objective's spread reaches
/// it (the spread only grows, so such a design cannot be the least fragile; on the headline this
/// skips one candidate's second variable, 2 of 13 runs).
fn robustness_of(
    env: &Envelope,
    s: &Settings,
    center: &Evaluation,
    beaten: Option<f64>,
) -> Option<Robustness> {
    let m0 = center.metrics()?;
    let neighbours = neighbours(&s.space, &center.design);
    let mut ranges = Ranges::new(s, &m0);
    // `neighbours` holds each variable's two steps side by side.
    let chunk = if beaten.is_some() {
        2
    } else {
        neighbours.len().max(1)
    };
    for batch in neighbours.chunks(chunk) {
        let evals: Vec<Evaluation> = batch.par_iter().map(|n| env.evaluate(n)).collect();
        for e in &evals {
            ranges.add(e);
        }
        if beaten.is_some_and(|b| ranges.objective_spread() >= b) {
            return None;
        }
    }
    let (lo, hi) = ranges.braking;
    let (objective, objective_value, objective_worst) = match s.objective {
        Objective::BrakingTime => ("braking_time", m0.braking_time_s, hi),
        Objective::SettlingTime => ("settling_time", s.objective.time_of(&m0), ranges.time.1),
        Objective::Speed => ("steady_speed", speed(&m0), ranges.speed.0),
    };
    Some(Robustness {
        braking_time_s: m0.braking_time_s,
        braking_time_spread_s: hi - lo,
        worst_braking_time_s: hi,
        worst_peak_pressure_pa: ranges.peak,
        neighbours: ranges.neighbours,
        candidates: 1,
        objective,
        objective_value,
        objective_worst,
        objective_spread: ranges.objective_spread(),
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
    // Each candidate after the first only as far as it can still be the least fragile: the
    // first, by the objective's order, wins a tie. A candidate measured in full has a smaller
    // spread than `least`, so its spread is the new least.
    let mut scored: Vec<(Evaluation, Robustness)> = Vec::new();
    let mut least: Option<f64> = None;
    for c in &cands {
        if let Some(rb) = robustness_of(&sub_active, s, c, least) {
            least = Some(rb.objective_spread);
            scored.push((c.clone(), rb));
        }
    }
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
    robustness_of(&denv, s, &center, None).map(|mut rb| {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::evaluate;
    use crate::problem::Problem;

    /// The paper's problem at its own design, the settings of the headline (pmax 20.63 MPa).
    fn paper() -> (Envelope, Settings, Evaluation) {
        let p = Problem::default();
        let env = Envelope::single(&p).with_fresh_memo();
        let s = Settings::new(20.63e6);
        let centre = evaluate(&p, &Design::of(&p));
        (env, s, centre)
    }

    #[test]
    fn a_candidate_is_measured_only_as_far_as_it_can_still_be_the_least_fragile() {
        let (env, s, centre) = paper();
        let full = robustness_of(&env, &s, &centre, None).unwrap();
        let all = env.memo().simulations();
        // ±step of the opening and of the response time (the paper's design has no throttle).
        assert_eq!(full.neighbours, 4);
        assert_eq!(neighbours(&s.space, &centre.design).len(), 4);
        assert_eq!(all, full.neighbours);
        assert!(full.objective_spread > 0.0);
        // A spread above the full one to beat: every neighbour runs, the same measure.
        let (env2, _, _) = paper();
        let loose = robustness_of(&env2, &s, &centre, Some(2.0 * full.objective_spread));
        assert_eq!(
            loose.as_ref().map(|r| r.objective_spread),
            Some(full.objective_spread)
        );
        assert_eq!(
            loose.map(|r| r.worst_peak_pressure_pa),
            Some(full.worst_peak_pressure_pa)
        );
        // A spread of zero to beat: beaten after the first variable's two steps.
        let (env3, _, _) = paper();
        assert!(robustness_of(&env3, &s, &centre, Some(0.0)).is_none());
        assert_eq!(env3.memo().simulations(), 2);
    }
}
