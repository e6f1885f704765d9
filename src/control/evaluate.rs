//! A design evaluated over the envelope: every point landed under every physics, the rules
//! fitted, the rule simulated at every point with the centred delay, and the merit the search
//! ranks by. Objective: the worst cycle time over the envelope. Constraints as normalised values
//! `g ≤ 0`: `peak/(0.998·pmax) − 1` ([`DESIGN_PEAK_FRACTION`]), `(|error| + w)/(0.9·tolerance)
//! − 1` ([`DESIGN_TOLERANCE_FRACTION`]), `1 − margin/margin_required`; a run that fails violates
//! by [`crate::optimize::FAILED_RUN_VIOLATION`].

use super::fit::fit_rule;
use super::landing::{design_points, land_all, Landing, LEAD_ITERATIONS, SEARCH_LEAD_ITERATIONS};
use super::points::{point_problem_under, rule_at, MovePoint};
use super::spec::bad;
use super::timing::{centred_delay_s, scan_spread_m};
use super::ControlSpec;
use crate::metrics::Metrics;
use crate::optimize::{Design, FAILED_RUN_VIOLATION};
use crate::problem::{Direction, Physics, Problem};
use crate::simulate::{simulate_controlled, Controller, Options, SimError, SwitchOffRule};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The search lands the design points within this fraction of the tolerance, so that the
/// rule's own re-simulation (and the masses between them) keep a margin to it.
pub(crate) const DESIGN_TOLERANCE_FRACTION: f64 = 0.9;
/// The search keeps the rule's peaks within this fraction of pmax: it runs the rule with the
/// centred delay, and the checks at every scan offset find peaks a little higher (0.02 % on
/// the guide's move at 1 ms with `--free opening,response_time --tolerance 1mm`, realistic
/// physics, where the search ran up to pmax).
pub(crate) const DESIGN_PEAK_FRACTION: f64 = 0.998;

/// One envelope point of an evaluated design under one physics: its landing and the rule's
/// own run there.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointLanding {
    /// The point's landing.
    pub landing: Landing,
    /// The rule's run at the centred delay (module docs, step 3).
    pub metrics: Metrics,
    /// Its final position − target, m.
    pub error_m: f64,
    /// Half the landing's spread over the scan offsets, m (`scan_spread_m`).
    pub spread_m: f64,
}

/// A design evaluated over the envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    /// The design evaluated.
    pub design: Design,
    /// One rule per direction of the envelope.
    pub rules: Vec<(Direction, SwitchOffRule)>,
    /// Every point under every physics (`physics_sets`).
    pub points: Vec<PointLanding>,
    /// Why a point failed, if one did.
    pub failure: Option<(MovePoint, SimError)>,
    /// Worst cycle time over the envelope under the problem's physics, s (∞ when a point
    /// failed).
    pub worst_cycle_time_s: f64,
    /// Normalised violation of the limits (0: feasible).
    pub violation: f64,
    /// Each normalised limit `g ≤ 0` at its worst over the points (peak, landing error and
    /// spread, stroke margin: [`point_limits`]); the search's models are fitted to them.
    pub limits: [f64; LIMITS],
    /// Some point's run under the rule touched a stroke end.
    pub end_contact: bool,
    /// Simulations run to evaluate it.
    pub simulations: usize,
}

impl Evaluated {
    pub(crate) fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Largest |error| + spread over the envelope, m.
    pub fn worst_error_m(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.error_m.abs() + p.spread_m)
            .fold(0.0, f64::max)
    }

    /// Largest |error| of the rule at the centred delay (without the scan's spread), m.
    pub(crate) fn worst_fit_error_m(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.error_m.abs())
            .fold(0.0, f64::max)
    }

    /// Highest speed at a decision over the envelope, m/s.
    pub(crate) fn top_speed_m_s(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.landing.speed_m_s)
            .fold(0.0, f64::max)
    }

    /// The objective and the limits the search's models are fitted to; `None` for a design
    /// whose runs failed or touched a stroke end (no model can tell why).
    pub(crate) fn model_values(&self) -> Option<(f64, Vec<f64>)> {
        (self.failure.is_none() && !self.end_contact && self.worst_cycle_time_s.is_finite())
            .then(|| (self.worst_cycle_time_s, self.limits.to_vec()))
    }

    /// The rule of `direction`.
    pub(crate) fn rule(&self, direction: Direction) -> Option<&SwitchOffRule> {
        self.rules.iter().find(|r| r.0 == direction).map(|r| &r.1)
    }
}

/// Land every envelope point of `design` under every physics, fit the rules, and measure
/// objective and limits.
pub(crate) fn evaluate(base: &Problem, spec: &ControlSpec, design: &Design) -> Evaluated {
    let points = design_points(base, spec);
    let count = AtomicUsize::new(0);
    let runs = land_all(base, spec, design, &points, SEARCH_LEAD_ITERATIONS, &count);
    assess(base, spec, design, &points, runs, &count)
}

/// `evaluate` with the full lead fixed point: the answer before its checks.
pub fn reland(base: &Problem, spec: &ControlSpec, design: &Design) -> Evaluated {
    let points = design_points(base, spec);
    let count = AtomicUsize::new(0);
    let runs = land_all(base, spec, design, &points, LEAD_ITERATIONS, &count);
    assess(base, spec, design, &points, runs, &count)
}

/// A direction without a table (none of its points landed): a failed run, not a panic.
pub(crate) fn no_rule(direction: Direction) -> SimError {
    SimError::Input(bad(
        "direction",
        format!("no point of {} landed: no table", direction.name()),
    ))
}

/// The rule of each direction fitted to its landings (a direction without any has none).
fn fit_rules(spec: &ControlSpec, landings: &[Landing]) -> Vec<(Direction, SwitchOffRule)> {
    spec.directions
        .iter()
        .filter_map(|&d| {
            let pts: Vec<(f64, f64)> = landings
                .iter()
                .filter(|l| l.point.direction == d)
                .map(|l| (l.speed_m_s, l.lead_m))
                .collect();
            let (_, target) = spec.move_of(d);
            (!pts.is_empty()).then(|| (d, fit_rule(target, &pts, spec.rule)))
        })
        .collect()
}

/// The rule's own run at every landed point, with the centred delay (each counted in `count`).
fn run_rules(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    rules: &[(Direction, SwitchOffRule)],
    landings: Vec<Landing>,
    count: &AtomicUsize,
) -> Vec<(Landing, Result<Metrics, SimError>)> {
    let delay = centred_delay_s(&spec.timing);
    landings
        .into_par_iter()
        .map(|l| {
            count.fetch_add(1, Ordering::Relaxed);
            let run = rules
                .iter()
                .find(|r| r.0 == l.point.direction)
                .ok_or_else(|| no_rule(l.point.direction))
                .and_then(|(_, rule)| {
                    let p = point_problem_under(base, spec, design, &l.point, l.physics);
                    let c = Controller::delayed(delay);
                    let rule = rule_at(spec, rule, &l.point);
                    Ok(simulate_controlled(&p, &Options::default(), Some(&rule), &c)?.metrics)
                });
            (l, run)
        })
        .collect()
}

/// The limits of a design, each normalised as `g ≤ 0`.
pub(crate) const LIMITS: usize = 3;

/// The normalised limits of one point's run under the rule (module docs, step 3): the peak
/// against [`DESIGN_PEAK_FRACTION`] of pmax, the error and the scan's spread against
/// [`DESIGN_TOLERANCE_FRACTION`] of the tolerance, the stroke margin.
fn point_limits(spec: &ControlSpec, m: &Metrics, error_m: f64, spread_m: f64) -> [f64; LIMITS] {
    [
        m.rating_pressure_pa / (DESIGN_PEAK_FRACTION * spec.pmax_pa) - 1.0,
        (error_m.abs() + spread_m) / (DESIGN_TOLERANCE_FRACTION * spec.tolerance_m) - 1.0,
        1.0 - m.stroke_margin_m / spec.stroke_margin_m.max(1e-12),
    ]
}

/// Each limit at its worst over `points` (−∞ without points).
fn worst_limits(spec: &ControlSpec, points: &[PointLanding]) -> [f64; LIMITS] {
    points
        .iter()
        .fold([f64::NEG_INFINITY; LIMITS], |mut worst, p| {
            let g = point_limits(spec, &p.metrics, p.error_m, p.spread_m);
            for (w, g) in worst.iter_mut().zip(g) {
                *w = w.max(g);
            }
            worst
        })
}

/// Fit the rules to the landings, run the rule at every point, and score them (steps 2 and 3
/// of the module docs); `count` holds the simulations so far and counts the rule's runs.
pub(crate) fn assess(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    points: &[(MovePoint, Physics)],
    runs: Vec<Result<Landing, SimError>>,
    count: &AtomicUsize,
) -> Evaluated {
    let mut landings = Vec::new();
    let mut failure = None;
    for ((pt, _), r) in points.iter().zip(runs) {
        match r {
            Ok(l) => landings.push(l),
            Err(e) => {
                failure.get_or_insert((*pt, e));
            }
        }
    }
    let rules = fit_rules(spec, &landings);
    let mut violation = if failure.is_some() {
        FAILED_RUN_VIOLATION
    } else {
        0.0
    };
    let ruled = if failure.is_some() {
        Vec::new()
    } else {
        run_rules(base, spec, design, &rules, landings, count)
    };
    let mut results = Vec::with_capacity(ruled.len());
    let mut worst = 0.0f64;
    let first_physics = points.first().map(|p| p.1);
    for (l, run) in ruled {
        let m = match run {
            Ok(m) => m,
            Err(e) => {
                violation += FAILED_RUN_VIOLATION;
                failure.get_or_insert((l.point, e));
                continue;
            }
        };
        let (_, target) = spec.move_at(&l.point);
        let error_m = m.final_position_m - target;
        let spread_m = scan_spread_m(&spec.timing, l.speed_m_s);
        let g = point_limits(spec, &m, error_m, spread_m);
        violation += g.iter().map(|g| g.max(0.0)).sum::<f64>();
        if m.end_contact_time_s.is_some() {
            violation += FAILED_RUN_VIOLATION;
        }
        if Some(l.physics) == first_physics {
            worst = worst.max(m.cycle_time_s);
        }
        results.push(PointLanding {
            landing: l,
            metrics: m,
            error_m,
            spread_m,
        });
    }
    Evaluated {
        design: *design,
        rules,
        worst_cycle_time_s: if failure.is_some() {
            f64::INFINITY
        } else {
            worst
        },
        failure,
        violation,
        limits: worst_limits(spec, &results),
        end_contact: results
            .iter()
            .any(|p| p.metrics.end_contact_time_s.is_some()),
        simulations: count.load(Ordering::Relaxed),
        points: results,
    }
}
