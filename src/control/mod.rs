//! Control programs (issue 14): the valve settings and the switch-off rule that stop the rod on
//! a target, for every load of an envelope, in the least cycle time.
//!
//! A control program switches the valve on, watches the rod and switches off when the distance
//! still to go falls to a lead. The lead is the rod's run-out after the falling edge (the
//! travel while the spool closes plus the braking), which grows with the speed and the mass. The
//! controller can measure the speed but not the load, so the rule is a table speed → lead
//! ([`SwitchOffRule`], linear between points, monotone). For one design:
//!
//! 1. **Leads.** At each envelope point (a mass and a direction; [`envelope`]) the lead that
//!    lands exactly on target is found by the fixed point `lead ← lead + s·(x_final − x_target)`
//!    on position-triggered runs (`s = ±1` by direction); the run-out barely depends on where
//!    the edge falls, so two or three runs settle it to [`LEAD_SETTLE_FRACTION`] of the
//!    tolerance.
//! 2. **Rule.** Per direction, the points are grouped by switch-off speed (points closer than
//!    [`SPEED_RESOLUTION_M_S`] are one table point: a controller cannot tell them apart) and the
//!    leads fitted by the minimax isotonic regression `f_i = (max_{j≤i} L_j + min_{j≥i} L_j)/2`,
//!    the monotone table whose largest error `max |f(v_k) − L_k|` is least. A point's positioning
//!    error under the rule is `s·(L_k − f(v_k))`.
//! 3. **Merit.** Objective: the worst cycle time (rising edge to the stop) over the envelope.
//!    Constraints as normalised values `g ≤ 0`: `peak/pmax − 1`, `|error|/(0.9·tolerance) − 1`
//!    ([`DESIGN_TOLERANCE_FRACTION`]: a margin for the masses between the design points),
//!    `1 − margin/margin_required` at every point; a run that fails (end of stroke, target
//!    never reached) violates by [`crate::optimize::FAILED_RUN_VIOLATION`]. The rule itself is
//!    then simulated at every design point and its peak and final error must meet pmax and the
//!    tolerance too: it switches off up to the tolerance away from the landing run, and the
//!    fastest designs lie on the pressure limit, where that moves the peak (by 0.13 % in one
//!    case we saw, enough to fail the check). Under paper physics the rule is also simulated
//!    with realistic physics (the optimizer's real-oil check, [`ControlSpec::realistic_check`]):
//!    its peak must meet pmax as well.
//!
//! The design search ([`search`]) is a multi-start compass search with feasibility rules (each
//! local search an argmin `Solver`) over the optimizer's design space and bounds
//! ([`crate::optimize::DesignSpace`]), started from the pressure edge (the optimizer's
//! baseline bisection, [`crate::optimize::baseline_with`], at several response times), the
//! centre and a Latin hypercube.
//! The answer is then checked by simulating the rule itself ([`crate::simulate::simulate_with`])
//! at the envelope points and at the masses between them; where an in-between mass lands
//! outside the tolerance its own lead becomes a table point ([`MAX_REFINEMENTS`] times at most).

pub mod program;
pub mod rule_file;
pub mod search;
pub mod st;

use crate::metrics::Metrics;
use crate::optimize::{Design, DesignSpace, Uncertain, FAILED_RUN_VIOLATION};
use crate::problem::{Direction, Field, InputError, Physics, Problem};
use crate::simulate::{simulate, simulate_with, Options, SimError, SwitchOffRule};
use crate::units::{format_quantity, Dim};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Switch-off speeds closer than this share one table point, m/s (a speed measurement on a
/// PLC resolves a few mm/s at best).
pub const SPEED_RESOLUTION_M_S: f64 = 0.005;
/// The lead fixed point stops when the landing error is below this fraction of the tolerance.
pub const LEAD_SETTLE_FRACTION: f64 = 0.01;
/// Fixed-point iterations of the lead at most.
pub const LEAD_ITERATIONS: usize = 8;
/// Rounds of table refinement at in-between masses at most.
pub const MAX_REFINEMENTS: usize = 3;
/// The search lands the design points within this fraction of the tolerance, so that the
/// rule's own re-simulation (and the masses between them) keep a margin to it.
pub const DESIGN_TOLERANCE_FRACTION: f64 = 0.9;
/// Default positioning tolerance, m (±0.5 mm).
pub const DEFAULT_TOLERANCE_M: f64 = 0.5e-3;

/// The shape of the switch-off rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RuleKind {
    /// A monotone table speed → lead.
    SpeedTable,
    /// One lead per direction, whatever the speed (`optimize --objective cycle-time`).
    ConstantLead,
}

/// What a control program must achieve. Inputs are SI; [`ControlSpec::validate`] checks them
/// against the problem, naming the field (`from`, `target`, `tolerance`, `mass`).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlSpec {
    /// Start of the move, from the cap end, m.
    pub from_m: f64,
    /// Target of the move, m.
    pub target_m: f64,
    /// Peak-pressure limit, Pa.
    pub pmax_pa: f64,
    /// Masses of the envelope, kg (ascending; the ends are the lightest and heaviest load).
    pub masses_kg: Vec<f64>,
    /// Directions of the envelope: extend moves `from → target` when `target > from`, the other
    /// direction is the return move `target → from`.
    pub directions: Vec<Direction>,
    /// Final position within ± this of the target, m.
    pub tolerance_m: f64,
    /// Smallest distance the rod may come to either stroke end, m.
    pub stroke_margin_m: f64,
    /// Design variables and bounds (the optimizer's).
    pub space: DesignSpace,
    pub rule: RuleKind,
    /// Design evaluations of the search at most.
    pub max_evaluations: usize,
    /// Under paper physics, the rule's peak with realistic physics (cavitating oil, air, end
    /// stops) must stay within pmax too at every point, as in `optimize` (its real-oil check).
    pub realistic_check: bool,
    /// Uncertain parameters (`optimize --uncertain`): every point is also checked at every
    /// corner of their box, as in the optimizer's envelope.
    pub uncertain: Vec<Uncertain>,
}

fn bad(field: &str, message: String) -> InputError {
    InputError::bad(Field::option(field), message)
}

impl ControlSpec {
    /// Check the move against the stroke and the start, and the other inputs' ranges.
    pub fn validate(&self, base: &Problem) -> Result<(), InputError> {
        let stroke = base.params.stroke;
        let len = |x: f64| format_quantity(x, Dim::Length);
        for (field, x) in [("from", self.from_m), ("target", self.target_m)] {
            if !(x > 0.0 && x < stroke) {
                return Err(bad(
                    field,
                    format!(
                        "{} is outside the stroke: allowed (0 mm, {})",
                        len(x),
                        len(stroke)
                    ),
                ));
            }
        }
        let forward = self.forward();
        if self.target_m == self.from_m {
            return Err(bad(
                "target",
                "the target equals the start: nothing to move".into(),
            ));
        }
        if !self.directions.contains(&forward) {
            return Err(bad(
                "target",
                format!(
                    "the target {} lies behind the start {} for {}",
                    len(self.target_m),
                    len(self.from_m),
                    self.directions
                        .iter()
                        .map(|d| d.name())
                        .collect::<Vec<_>>()
                        .join(",")
                ),
            ));
        }
        let margin = self.stroke_margin_m;
        for x in [self.from_m, self.target_m] {
            if x < margin || stroke - x < margin {
                return Err(bad(
                    "target",
                    format!(
                        "{} is within the stroke margin {} of an end",
                        len(x),
                        len(margin)
                    ),
                ));
            }
        }
        if !(self.tolerance_m > 0.0 && self.tolerance_m.is_finite()) {
            return Err(bad(
                "tolerance",
                format!("{} must be > 0", len(self.tolerance_m)),
            ));
        }
        if !(self.pmax_pa > 0.0 && self.pmax_pa.is_finite()) {
            return Err(bad("pmax", "must be > 0".into()));
        }
        if self.masses_kg.is_empty() || self.masses_kg.iter().any(|m| !(*m > 0.0 && m.is_finite()))
        {
            return Err(bad("mass", "needs at least one mass > 0".into()));
        }
        if self.directions.is_empty() {
            return Err(bad("direction", "needs at least one direction".into()));
        }
        Ok(())
    }

    /// The direction of the move `from → target`.
    pub fn forward(&self) -> Direction {
        if self.target_m > self.from_m {
            Direction::Extend
        } else {
            Direction::Retract
        }
    }

    /// Start and target of the move in `direction`.
    pub fn move_of(&self, direction: Direction) -> (f64, f64) {
        if direction == self.forward() {
            (self.from_m, self.target_m)
        } else {
            (self.target_m, self.from_m)
        }
    }

    /// Lightest and heaviest mass of the envelope, kg.
    pub fn mass_range(&self) -> (f64, f64) {
        let lo = self.masses_kg.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = self
            .masses_kg
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    }
}

/// `+1` extending, `−1` retracting.
pub fn sense(d: Direction) -> f64 {
    match d {
        Direction::Extend => 1.0,
        Direction::Retract => -1.0,
    }
}

/// One point of the envelope: a load, a direction and a parameter set.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Point {
    pub mass_kg: f64,
    pub direction: Direction,
    /// The corner of the uncertainty box (bit `i` set: parameter `i` at its upper end), `None`
    /// for the nominal parameters (the optimizer's `Point::corner`).
    pub corner: Option<u32>,
}

impl Point {
    /// A nominal point.
    pub fn nominal(mass_kg: f64, direction: Direction) -> Self {
        Self {
            mass_kg,
            direction,
            corner: None,
        }
    }
}

/// The parameter sets of the envelope: the nominal one, then every corner of the uncertainty
/// box.
pub fn parameter_sets(spec: &ControlSpec) -> Vec<Option<u32>> {
    let k = spec.uncertain.len() as u32;
    let corners = if k == 0 { 0 } else { 1u32 << k };
    std::iter::once(None)
        .chain((0..corners).map(Some))
        .collect()
}

/// The uncertain parameters' values at `corner` (nominal values for `None`).
pub fn corner_values(spec: &ControlSpec, corner: Option<u32>) -> Vec<(String, f64)> {
    spec.uncertain
        .iter()
        .enumerate()
        .map(|(i, u)| {
            let v = match corner {
                None => u.nominal,
                Some(bits) if bits & (1 << i) != 0 => u.hi,
                Some(_) => u.lo,
            };
            (u.name.clone(), v)
        })
        .collect()
}

/// The envelope's points: every mass in every direction at every parameter set. The one place
/// that says what the envelope is (the optimizer's masses × directions × uncertainty).
pub fn envelope(spec: &ControlSpec) -> Vec<Point> {
    at_masses(spec, &spec.masses_kg)
}

/// `masses` in every direction at every parameter set.
pub fn at_masses(spec: &ControlSpec, masses: &[f64]) -> Vec<Point> {
    let sets = parameter_sets(spec);
    let mut out = Vec::new();
    for &direction in &spec.directions {
        for &mass_kg in masses {
            for &corner in &sets {
                out.push(Point {
                    mass_kg,
                    direction,
                    corner,
                });
            }
        }
    }
    out
}

/// The problem of one envelope point for a design: the move's start, direction and mass.
pub fn point_problem(base: &Problem, spec: &ControlSpec, design: &Design, at: &Point) -> Problem {
    let mut p = design.apply(base);
    let (start, _) = spec.move_of(at.direction);
    p.params.mass = at.mass_kg;
    p.params.initial_position = Some(start);
    p.direction = at.direction;
    p.params.switch_off_position = None;
    for (name, v) in corner_values(spec, at.corner) {
        // Uncertain::parse checked the name and that the box lies within the allowed range.
        let _ = p.set_value(&name, Some(v));
    }
    p
}

/// The lead that lands one envelope point on target, and the run that does.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Landing {
    pub point: Point,
    /// |v| at the falling edge, m/s.
    pub speed_m_s: f64,
    /// Switch-off lead that lands on target, m.
    pub lead_m: f64,
    pub metrics: Metrics,
}

/// Find the landing lead of `p` (a [`point_problem`]) on `target_m` by the fixed point of the
/// module docs; every simulation run is counted in `runs`.
pub fn land(
    p: &Problem,
    target_m: f64,
    tolerance_m: f64,
    runs: &AtomicUsize,
) -> Result<Landing, SimError> {
    let s = sense(p.direction);
    let mut lead = 0.0;
    let mut q = p.clone();
    let mut last: Option<Metrics> = None;
    for _ in 0..LEAD_ITERATIONS {
        q.params.switch_off_position = Some(target_m - s * lead);
        runs.fetch_add(1, Ordering::Relaxed);
        let m = simulate(&q, &Options::default())?.metrics;
        let error = m.final_position_m - target_m;
        last = Some(m);
        if error.abs() <= LEAD_SETTLE_FRACTION * tolerance_m {
            break;
        }
        lead += s * error;
    }
    let metrics = last.expect("LEAD_ITERATIONS > 0");
    Ok(Landing {
        point: Point::nominal(p.params.mass, p.direction),
        speed_m_s: metrics.switch_off_speed_m_s.abs(),
        // The run-out of the run kept (from its falling edge to rest): the lead that lands it.
        lead_m: s * metrics.stopping_distance_m,
        metrics,
    })
}

/// Fit the rule of one direction to its landings (module docs, step 2).
pub fn fit_rule(target_m: f64, landings: &[(f64, f64)], kind: RuleKind) -> SwitchOffRule {
    let mut pts: Vec<(f64, f64)> = landings.to_vec();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Group by speed: (mean speed, min lead, max lead).
    let mut groups: Vec<(f64, f64, f64, usize)> = Vec::new();
    for &(v, l) in &pts {
        let join = kind == RuleKind::ConstantLead
            || groups
                .last()
                .is_some_and(|g| v - g.0 / g.3 as f64 <= SPEED_RESOLUTION_M_S);
        match groups.last_mut() {
            Some(g) if join => {
                g.0 += v;
                g.1 = g.1.min(l);
                g.2 = g.2.max(l);
                g.3 += 1;
            }
            _ => groups.push((v, l, l, 1)),
        }
    }
    let n = groups.len();
    // Minimax isotonic fit: midpoint of the running max of minima... of the prefix max of the
    // highest leads and the suffix min of the lowest.
    let mut prefix_max = vec![0.0; n];
    let mut acc = f64::NEG_INFINITY;
    for (i, g) in groups.iter().enumerate() {
        acc = acc.max(g.2);
        prefix_max[i] = acc;
    }
    let mut suffix_min = vec![0.0; n];
    let mut acc = f64::INFINITY;
    for i in (0..n).rev() {
        acc = acc.min(groups[i].1);
        suffix_min[i] = acc;
    }
    let speeds: Vec<f64> = groups.iter().map(|g| g.0 / g.3 as f64).collect();
    let leads: Vec<f64> = (0..n)
        .map(|i| (0.5 * (prefix_max[i] + suffix_min[i])).max(0.0))
        .collect();
    SwitchOffRule {
        target_m,
        speeds_m_s: speeds,
        leads_m: leads,
    }
}

/// One envelope point of an evaluated design: its landing and its error under the rule.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointResult {
    pub landing: Landing,
    /// Final position − target under the rule (predicted from the landing lead), m.
    pub error_m: f64,
}

/// A design evaluated over the envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    pub design: Design,
    /// One rule per direction of the envelope.
    pub rules: Vec<(Direction, SwitchOffRule)>,
    pub points: Vec<PointResult>,
    /// Why a point failed, if one did.
    pub failure: Option<(Point, SimError)>,
    /// Worst cycle time over the envelope, s (∞ when a point failed).
    pub worst_cycle_time_s: f64,
    /// Normalised violation of the limits (0: feasible).
    pub violation: f64,
    /// Simulations run to evaluate it.
    pub simulations: usize,
}

impl Evaluated {
    pub fn feasible(&self) -> bool {
        self.violation == 0.0
    }

    /// Largest |error| over the envelope, m.
    pub fn worst_error_m(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.error_m.abs())
            .fold(0.0, f64::max)
    }

    /// The rule of `direction`.
    pub fn rule(&self, direction: Direction) -> Option<&SwitchOffRule> {
        self.rules.iter().find(|r| r.0 == direction).map(|r| &r.1)
    }
}

/// Land every envelope point of `design`, fit the rules, and measure objective and limits.
pub fn evaluate(base: &Problem, spec: &ControlSpec, design: &Design) -> Evaluated {
    let points = envelope(spec);
    let count = AtomicUsize::new(0);
    let runs: Vec<Result<Landing, SimError>> = points
        .par_iter()
        .map(|pt| {
            let p = point_problem(base, spec, design, pt);
            let (_, target) = spec.move_of(pt.direction);
            land(&p, target, spec.tolerance_m, &count).map(|l| Landing { point: *pt, ..l })
        })
        .collect();
    let mut e = assess(spec, design, &points, runs, count.load(Ordering::Relaxed));
    if e.failure.is_none() {
        let rule_runs: Vec<(Result<Metrics, SimError>, Option<RealPeak>)> = e
            .points
            .par_iter()
            .map(|r| {
                let at = r.landing.point;
                let rule = e.rule(at.direction).expect("a rule per landed direction");
                count.fetch_add(1 + usize::from(real_check(base, spec)), Ordering::Relaxed);
                (
                    check_point(base, spec, design, rule, &at),
                    real_peak(base, spec, design, rule, &at),
                )
            })
            .collect();
        for (r, (run, real)) in e.points.iter().zip(rule_runs) {
            e.violation += match run {
                Ok(m) => {
                    let (_, target) = spec.move_of(r.landing.point.direction);
                    let error = (m.final_position_m - target).abs();
                    (m.peak_pressure_pa / spec.pmax_pa - 1.0).max(0.0)
                        + (error / spec.tolerance_m - 1.0).max(0.0)
                }
                Err(_) => FAILED_RUN_VIOLATION,
            };
            e.violation += match real {
                Some(Ok(peak)) => (peak / spec.pmax_pa - 1.0).max(0.0),
                Some(Err(_)) => FAILED_RUN_VIOLATION,
                None => 0.0,
            };
        }
        e.simulations = count.into_inner();
    }
    e
}

/// Fit the rules to the landings and score them (steps 2 and 3 of the module docs).
fn assess(
    spec: &ControlSpec,
    design: &Design,
    points: &[Point],
    runs: Vec<Result<Landing, SimError>>,
    simulations: usize,
) -> Evaluated {
    let mut landings = Vec::new();
    let mut failure = None;
    for (pt, r) in points.iter().zip(runs) {
        match r {
            Ok(l) => landings.push(l),
            Err(e) => {
                failure.get_or_insert((*pt, e));
            }
        }
    }
    let rules: Vec<(Direction, SwitchOffRule)> = spec
        .directions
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
        .collect();
    let mut violation = if failure.is_some() {
        FAILED_RUN_VIOLATION
    } else {
        0.0
    };
    let mut results = Vec::with_capacity(landings.len());
    let mut worst = 0.0f64;
    for l in landings {
        let rule = &rules
            .iter()
            .find(|r| r.0 == l.point.direction)
            .expect("a rule per landed direction")
            .1;
        let error_m = sense(l.point.direction) * (l.lead_m - rule.lead(l.speed_m_s));
        let m = &l.metrics;
        let g = [
            m.peak_pressure_pa / spec.pmax_pa - 1.0,
            error_m.abs() / (DESIGN_TOLERANCE_FRACTION * spec.tolerance_m) - 1.0,
            1.0 - m.stroke_margin_m / spec.stroke_margin_m.max(1e-12),
        ];
        violation += g.iter().map(|g| g.max(0.0)).sum::<f64>();
        if m.end_contact_time_s.is_some() {
            violation += FAILED_RUN_VIOLATION;
        }
        worst = worst.max(m.cycle_time_s);
        results.push(PointResult {
            landing: l,
            error_m,
        });
    }
    Evaluated {
        design: *design,
        rules,
        points: results,
        worst_cycle_time_s: if failure.is_some() {
            f64::INFINITY
        } else {
            worst
        },
        failure,
        violation,
        simulations,
    }
}

/// A point simulated under the rule itself.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    pub point: Point,
    /// Whether the point is one the design was searched on (else a mass between them).
    pub design_point: bool,
    pub metrics: Metrics,
    /// Final position − target, m.
    pub error_m: f64,
    /// Peak pressure of the same run with realistic physics, Pa (the real-oil check; `None`
    /// when it is off or the run failed: see `real_failure`).
    pub realistic_peak_pa: Option<f64>,
    /// Why the realistic run failed, if it did.
    #[serde(skip)]
    pub real_failure: Option<SimError>,
}

/// The peak of a realistic-physics run and why it could not be had.
pub type RealPeak = Result<f64, SimError>;

/// Whether the real-oil check applies: asked for, and the problem's physics is the paper's.
pub fn real_check(base: &Problem, spec: &ControlSpec) -> bool {
    spec.realistic_check && base.physics == Physics::Paper
}

/// The peak of `design` under `rule` at `at` with realistic physics, when the check applies.
pub fn real_peak(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    rule: &SwitchOffRule,
    at: &Point,
) -> Option<RealPeak> {
    real_check(base, spec).then(|| {
        let mut p = point_problem(base, spec, design, at);
        p.apply_physics(Physics::Realistic);
        Ok(simulate_with(&p, &Options::default(), Some(rule))?
            .metrics
            .peak_pressure_pa)
    })
}

/// Simulate `design` under `rule` at one point of the move in `rule`'s direction.
pub fn check_point(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    rule: &SwitchOffRule,
    at: &Point,
) -> Result<Metrics, SimError> {
    let p = point_problem(base, spec, design, at);
    Ok(simulate_with(&p, &Options::default(), Some(rule))?.metrics)
}

/// The answer of `control`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlResult {
    /// The design and its rules, as searched (and refined by the checks).
    pub best: Evaluated,
    /// The rule simulated at the envelope points and the masses between them.
    pub checks: Vec<Check>,
    /// Points whose check failed to run.
    pub check_failures: Vec<(Point, SimError)>,
    /// A constant lead per direction would keep every landing within the tolerance.
    pub constant_lead_enough: bool,
    /// Design evaluations of the search.
    pub evaluations: usize,
    /// Simulations run: the search's and the checks' (with the refinements' landings).
    pub simulations: usize,
    /// Peak and tolerance met at every check, and the search's design feasible.
    pub feasible: bool,
}

impl ControlResult {
    /// Largest |error| over the checks, m.
    pub fn worst_error_m(&self) -> f64 {
        self.checks
            .iter()
            .map(|c| c.error_m.abs())
            .fold(0.0, f64::max)
    }

    /// Worst cycle time over the checks, s.
    pub fn worst_cycle_time_s(&self) -> f64 {
        self.checks
            .iter()
            .map(|c| c.metrics.cycle_time_s)
            .fold(0.0, f64::max)
    }
}

/// Masses between the envelope's masses (midpoints), where the rule is checked besides them.
pub fn between(masses: &[f64]) -> Vec<f64> {
    let mut m = masses.to_vec();
    m.sort_by(f64::total_cmp);
    m.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}

/// Check `best`'s rules at the envelope and in between; refine the tables where an in-between
/// mass lands outside the tolerance (module docs).
pub fn verify(
    base: &Problem,
    spec: &ControlSpec,
    best: &mut Evaluated,
) -> (Vec<Check>, Vec<(Point, SimError)>, usize) {
    let mids = between(&spec.masses_kg);
    let count = AtomicUsize::new(0);
    let mut extra: Vec<Landing> = Vec::new();
    for round in 0..=MAX_REFINEMENTS {
        let mut at: Vec<(Point, bool)> = envelope(spec).into_iter().map(|p| (p, true)).collect();
        at.extend(at_masses(spec, &mids).into_iter().map(|p| (p, false)));
        type Run = (Point, bool, Result<Metrics, SimError>, Option<RealPeak>);
        let runs: Vec<Run> = at
            .par_iter()
            .map(|&(pt, design_point)| {
                let rule = best.rule(pt.direction).expect("a rule per direction");
                count.fetch_add(1 + usize::from(real_check(base, spec)), Ordering::Relaxed);
                (
                    pt,
                    design_point,
                    check_point(base, spec, &best.design, rule, &pt),
                    real_peak(base, spec, &best.design, rule, &pt),
                )
            })
            .collect();
        let mut checks = Vec::new();
        let mut failures = Vec::new();
        let mut outside = Vec::new();
        for (pt, design_point, r, real) in runs {
            let (realistic_peak_pa, real_failure) = match real {
                Some(Ok(p)) => (Some(p), None),
                Some(Err(e)) => (None, Some(e)),
                None => (None, None),
            };
            match r {
                Ok(m) => {
                    let (_, target) = spec.move_of(pt.direction);
                    let error_m = m.final_position_m - target;
                    if !design_point && error_m.abs() > spec.tolerance_m {
                        outside.push(pt);
                    }
                    checks.push(Check {
                        point: pt,
                        design_point,
                        metrics: m,
                        error_m,
                        realistic_peak_pa,
                        real_failure,
                    });
                }
                Err(e) => failures.push((pt, e)),
            }
        }
        if outside.is_empty() || round == MAX_REFINEMENTS || spec.rule == RuleKind::ConstantLead {
            return (checks, failures, count.load(Ordering::Relaxed));
        }
        // Their own landings become table points.
        for pt in outside {
            let p = point_problem(base, spec, &best.design, &pt);
            let (_, target) = spec.move_of(pt.direction);
            if let Ok(l) = land(&p, target, spec.tolerance_m, &count) {
                extra.push(Landing { point: pt, ..l });
            }
        }
        let mut runs: Vec<Result<Landing, SimError>> =
            best.points.iter().map(|p| Ok(p.landing.clone())).collect();
        let mut points: Vec<Point> = best.points.iter().map(|p| p.landing.point).collect();
        for l in &extra {
            points.push(l.point);
            runs.push(Ok(l.clone()));
        }
        let searched = best.simulations;
        *best = assess(spec, &best.design, &points, runs, searched);
    }
    unreachable!("the loop returns in its last round")
}

/// Would one lead per direction (the midrange of the landing leads) keep every landing within
/// the tolerance?
pub fn constant_lead_enough(spec: &ControlSpec, e: &Evaluated) -> bool {
    spec.directions.iter().all(|&d| {
        let leads: Vec<f64> = e
            .points
            .iter()
            .filter(|p| p.landing.point.direction == d)
            .map(|p| p.landing.lead_m)
            .collect();
        let lo = leads.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = leads.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        leads.is_empty() || 0.5 * (hi - lo) <= spec.tolerance_m
    })
}

/// Why `control` could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("the search failed: {0}")]
    Search(String),
}

/// Design the valve settings and the switch-off rule (module docs).
pub fn control(base: &Problem, spec: &ControlSpec) -> Result<ControlResult, ControlError> {
    base.validate()?;
    spec.validate(base)?;
    let (mut best, evaluations, searched) = search::run(base, spec)?;
    let (checks, check_failures, checked) = verify(base, spec, &mut best);
    let real = real_check(base, spec);
    let within = checks.iter().all(|c| {
        c.error_m.abs() <= spec.tolerance_m
            && c.metrics.peak_pressure_pa <= spec.pmax_pa
            && (!real || c.realistic_peak_pa.is_some_and(|p| p <= spec.pmax_pa))
    });
    let constant_lead_enough = constant_lead_enough(spec, &best);
    let feasible = best.feasible() && within && check_failures.is_empty();
    Ok(ControlResult {
        best,
        checks,
        check_failures,
        constant_lead_enough,
        evaluations,
        simulations: searched + checked,
        feasible,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimax_isotonic_fit_halves_the_largest_violation() {
        // Leads fall from 3 to 1 mm between two speeds: the monotone fit with the least largest
        // error is flat at 2 mm there (error 1 mm each); the last point keeps its own lead.
        let r = fit_rule(
            0.6,
            &[(0.5, 3e-3), (0.6, 1e-3), (0.9, 5e-3)],
            RuleKind::SpeedTable,
        );
        assert_eq!(r.speeds_m_s, vec![0.5, 0.6, 0.9]);
        for (a, b) in r.leads_m.iter().zip([2e-3, 2e-3, 5e-3]) {
            assert!((a - b).abs() < 1e-15, "{:?}", r.leads_m);
        }
        // Speeds within the resolution are one point at their mean speed, midrange lead.
        let r = fit_rule(0.6, &[(0.8, 1e-3), (0.802, 2e-3)], RuleKind::SpeedTable);
        assert_eq!(r.speeds_m_s.len(), 1);
        assert!((r.speeds_m_s[0] - 0.801).abs() < 1e-12);
        assert!((r.leads_m[0] - 1.5e-3).abs() < 1e-15);
        // A constant lead is one point whatever the speeds.
        let r = fit_rule(0.6, &[(0.5, 1e-3), (0.9, 4e-3)], RuleKind::ConstantLead);
        assert_eq!(r.leads_m, vec![2.5e-3]);
    }

    #[test]
    fn the_return_move_goes_back_to_the_start() {
        let spec = ControlSpec {
            from_m: 0.1,
            target_m: 0.6,
            pmax_pa: 20e6,
            masses_kg: vec![17.0, 57.0],
            directions: vec![Direction::Extend, Direction::Retract],
            tolerance_m: 5e-4,
            stroke_margin_m: 0.016,
            space: DesignSpace { vars: vec![] },
            rule: RuleKind::SpeedTable,
            max_evaluations: 10,
            realistic_check: true,
            uncertain: vec![],
        };
        assert_eq!(spec.move_of(Direction::Extend), (0.1, 0.6));
        assert_eq!(spec.move_of(Direction::Retract), (0.6, 0.1));
        assert_eq!(envelope(&spec).len(), 4);
        assert_eq!(between(&[57.0, 17.0, 37.0]), vec![27.0, 47.0]);
        let base = Problem::default();
        spec.validate(&base).unwrap();
        let mut s = spec.clone();
        s.directions = vec![Direction::Retract];
        assert!(s
            .validate(&base)
            .unwrap_err()
            .to_string()
            .contains("behind the start"));
        s = spec.clone();
        s.target_m = 0.9;
        assert!(s
            .validate(&base)
            .unwrap_err()
            .to_string()
            .contains("outside the stroke"));
        s = spec;
        s.tolerance_m = 0.0;
        assert!(s
            .validate(&base)
            .unwrap_err()
            .to_string()
            .starts_with("tolerance"));
    }
}
