//! Control programs: the valve settings and the switch-off rule that stop the rod on a target,
//! for every load of an envelope, in the least cycle time, as a PLC applies them.
//!
//! A control program switches the valve on, watches the rod and switches off when the distance
//! still to go falls to a lead. The lead is the rod's run-out after the decision (the travel
//! while the I/O delay passes and the spool closes, plus the braking), which grows with the
//! speed and the mass. The controller can measure the speed but not the load, so the rule is a
//! table speed → lead ([`SwitchOffRule`], linear between points, monotone).
//!
//! **The controller** ([`ControlSpec::timing`], a [`Controller`] without its offset) sees the
//! rod at scan instants `t_on + offset + k·T` (task period `T`, offset unknown) and the valve
//! follows its decision `D` later (input filtering plus output delay). With
//! [`SwitchBy::Scan`] the decision is the first scan at which the rule holds: if the continuous
//! crossing of the rule is at `t*`, every offset decides in `[t*, t* + T)`, so the landing over
//! all offsets is that of a continuous trigger delayed by `δ ∈ [D, D + T)`; at a steady approach
//! the landing grows monotonically with `δ` (by about `|v|·dδ`), so it spreads over `|v|·T`
//! and its ends are those of `δ = D` and `δ = D + T`. With [`SwitchBy::Compare`] the block
//! writes the compare position once per move and the hardware switches at the crossing
//! itself: `δ = D` whatever the offset.
//!
//! For one design:
//!
//! 1. **Leads.** At each envelope point (a mass and a direction; [`envelope`]) the lead that
//!    lands exactly on target with the centred delay ([`centred_delay_s`]: `D + T/2` by scan,
//!    `D` by compare) is found by the fixed point `lead ← lead + s·(x_final − x_target)` on
//!    position-triggered runs (`s = ±1` by direction); the run-out barely depends on where the
//!    decision falls, so two or three runs settle it to [`LEAD_SETTLE_FRACTION`] of the
//!    tolerance. When the real-oil check applies ([`real_check`]) every point is landed under
//!    realistic physics too, and both landings enter the fit: the rule must hold with either.
//! 2. **Rule.** Per direction, the points are grouped by speed at the decision (points closer
//!    than [`SPEED_RESOLUTION_M_S`] are one table point: a controller cannot tell them apart)
//!    and the leads fitted by the minimax isotonic regression
//!    `f_i = (max_{j≤i} L_j + min_{j≥i} L_j)/2`, the monotone table whose largest error
//!    `max |f(v_k) − L_k|` is least. A point's positioning error under the rule is
//!    `s·(L_k − f(v_k)) ± w_k`, `w_k = |v_k|·T/2` by scan ([`scan_spread_m`]), 0 by compare.
//! 3. **Merit.** Objective: the worst cycle time (rising edge to the stop) over the envelope.
//!    Constraints as normalised values `g ≤ 0`: `peak/(0.998·pmax) − 1`
//!    ([`DESIGN_PEAK_FRACTION`]: a margin for the scan offsets the search does not run),
//!    `(|error| + w)/(0.9·tolerance) − 1` ([`DESIGN_TOLERANCE_FRACTION`]: a margin for the
//!    masses between the design points), `1 − margin/margin_required` at every point and
//!    physics; a run that fails (end of stroke, target never reached) violates by
//!    [`crate::optimize::FAILED_RUN_VIOLATION`]. The rule itself is then simulated at every
//!    design point and physics with the centred delay, and its peak and its error (plus `w`)
//!    must meet pmax and the tolerance too: it decides up to the tolerance away from the
//!    landing run, and the fastest designs lie on the pressure limit, where that moves the peak.
//!
//! The design search ([`search`]) is a multi-start compass search with feasibility rules (each
//! local search an argmin `Solver`) over the optimizer's design space and bounds
//! ([`crate::optimize::DesignSpace`]), started from the pressure edge (the optimizer's
//! baseline bisection, [`crate::optimize::baseline_with`], at several response times), the
//! centre and a Latin hypercube.
//!
//! **Checks.** The answer is then simulated under the rule as the PLC applies it
//! ([`crate::simulate::simulate_controlled`]) at the envelope points and at the masses between
//! them, under each physics, at [`offsets`] scan offsets spread evenly over one period: enough
//! that the landing moves by at most [`OFFSET_GAP_FRACTION`] of the tolerance from one offset
//! to the next (measured on the runs and doubled where it is not). Where an in-between mass
//! lands outside the tolerance its own lead becomes a table point ([`MAX_REFINEMENTS`] times at
//! most).

pub mod program;
pub mod rule_file;
pub mod search;
pub mod st;

use crate::metrics::Metrics;
use crate::numerics::foreign::ForeignError;
use crate::optimize::{Design, DesignSpace, Uncertain, FAILED_RUN_VIOLATION};
use crate::problem::{Direction, Field, InputError, Physics, Problem};
use crate::simulate::{
    simulate_controlled, Controller, Options, SimError, Simulation, SwitchBy, SwitchOffRule,
};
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
/// Landing runs per point in the search: one, the run switched at the target. At a steady
/// approach the run-out does not depend on where the decision falls, so its run-out is the
/// lead; the rule's own run at every point (which decides near the right place) measures the
/// error that remains, and the answer is landed again with the full fixed point
/// ([`LEAD_ITERATIONS`]) before its checks.
pub const SEARCH_LEAD_ITERATIONS: usize = 1;
/// Rounds of table refinement at in-between masses at most.
pub const MAX_REFINEMENTS: usize = 3;
/// The search lands the design points within this fraction of the tolerance, so that the
/// rule's own re-simulation (and the masses between them) keep a margin to it.
pub const DESIGN_TOLERANCE_FRACTION: f64 = 0.9;
/// The search keeps the rule's peaks within this fraction of pmax: it runs the rule with the
/// centred delay, and the checks at every scan offset find peaks a little higher (0.02 % on
/// the README's move at 1 ms with `--free opening,response_time --tolerance 1mm`, realistic
/// physics, where the search ran up to pmax).
pub const DESIGN_PEAK_FRACTION: f64 = 0.998;
/// Default positioning tolerance, m (±0.5 mm).
pub const DEFAULT_TOLERANCE_M: f64 = crate::metrics::DEFAULT_POSITIONING_TOLERANCE_M;
/// Default PLC task period, s: the fast cyclic task a positioning program runs in (motion
/// tasks run at 0.25 to 4 ms; a rule proven for one period holds on any shorter one).
pub const DEFAULT_SCAN_TIME_S: f64 = 1e-3;
/// The checks' scan offsets are fine enough that the landing moves by at most this fraction
/// of the tolerance from one offset to the next.
pub const OFFSET_GAP_FRACTION: f64 = 0.01;
/// Scan offsets of a check at least (with a scan time).
pub const MIN_OFFSETS: usize = 8;
/// Scan offsets of a check at most (a tolerance far below the scan's spread needs more, but is
/// out of reach by the scan anyway).
pub const MAX_OFFSETS: usize = 4096;
/// How far the final position of a run is resolved by the solver at rtol 1e-6, m: the largest
/// change of the final position from rtol 1e-6 to 1e-10 measured on the control case (17 and
/// 57 kg, paper and realistic physics, two designs: 4.2e-8 m and 5.8e-8 m;
/// `tests/control.rs` measures it again), rounded up. It scales with rtol.
pub const FINAL_POSITION_RESOLUTION_M: f64 = 1e-7;
/// The largest tolerance, as a fraction of the move: at half the move the rod may stop
/// anywhere in its second half, which is no positioning task.
pub const MAX_TOLERANCE_MOVE_FRACTION: f64 = 0.5;
/// The tolerance is reported as active when the answer uses this fraction of it or more (the
/// search keeps the design points within [`DESIGN_TOLERANCE_FRACTION`] of it, the masses in
/// between may come closer).
pub const ACTIVE_TOLERANCE_USE: f64 = 0.85;
/// The other limits (pmax, the real-oil peak, the stroke margin) are reported as active when
/// used to this fraction or more: the search runs up to them.
pub const ACTIVE_LIMIT_USE: f64 = 0.97;

/// The smallest tolerance allowed at the problem's `rtol`, m: the lead fixed point settles to
/// [`LEAD_SETTLE_FRACTION`] of the tolerance, which must not be below the solver's resolution
/// of the final position ([`FINAL_POSITION_RESOLUTION_M`], scaled with rtol, never below its
/// value at 1e-6).
pub fn min_tolerance_m(rtol: f64) -> f64 {
    FINAL_POSITION_RESOLUTION_M * (rtol / 1e-6).max(1.0) / LEAD_SETTLE_FRACTION
}

/// Check a tolerance against its one allowed range (control and the rule file alike): at least
/// [`min_tolerance_m`], at most [`MAX_TOLERANCE_MOVE_FRACTION`] of the move (`None`: checked
/// later, against the shortest move, by [`control`]). The message.
pub fn check_tolerance(tolerance_m: f64, move_m: Option<f64>, rtol: f64) -> Result<(), String> {
    let len = |x: f64| format_quantity(x, Dim::Length);
    let lo = min_tolerance_m(rtol);
    let hi = move_m.map_or(f64::INFINITY, |m| MAX_TOLERANCE_MOVE_FRACTION * m.abs());
    let range = if hi.is_finite() {
        format!("allowed {} .. {} (half the move)", len(lo), len(hi))
    } else {
        format!("allowed {} .. half the move", len(lo))
    };
    if !tolerance_m.is_finite() || tolerance_m > hi || tolerance_m <= 0.0 {
        return Err(format!("{} is out of range, {range}", len(tolerance_m)));
    }
    if tolerance_m < lo {
        return Err(format!(
            "{} is below the solver's resolution of the final position ({} at rtol {rtol:e}, a hundredth of the smallest tolerance): {range}",
            len(tolerance_m),
            len(lo * LEAD_SETTLE_FRACTION)
        ));
    }
    Ok(())
}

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
    /// Under paper physics, the rule must also land within the tolerance, and its peak stay
    /// within pmax, with realistic physics (cavitating oil, air, end stops), as in `optimize`
    /// (its real-oil check).
    pub realistic_check: bool,
    /// Uncertain parameters (`optimize --uncertain`): every point is also checked at every
    /// corner of their box, as in the optimizer's envelope.
    pub uncertain: Vec<Uncertain>,
    /// The PLC's timing: scan time, I/O delay and how it switches (the offset is not used: the
    /// checks run over every offset).
    pub timing: Controller,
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
        check_tolerance(self.tolerance_m, None, base.params.rtol)
            .map_err(|m| bad("tolerance", m))?;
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
        self.timing.validate()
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

/// The delay from the rule's continuous crossing to the falling edge that the leads are fitted
/// with, s: the middle of the window `[D, D + T)` by scan (so that the scan's spread is centred
/// on the target), `D` by compare.
pub fn centred_delay_s(timing: &Controller) -> f64 {
    match timing.switch_by {
        SwitchBy::Scan => timing.io_delay_s + 0.5 * timing.scan_time_s,
        SwitchBy::Compare => timing.io_delay_s,
    }
}

/// Half the spread of the landing over the scan offsets at speed `|v|`, m: `|v|·T/2` by scan,
/// 0 by compare.
pub fn scan_spread_m(timing: &Controller, speed_m_s: f64) -> f64 {
    match timing.switch_by {
        SwitchBy::Scan => 0.5 * speed_m_s.abs() * timing.scan_time_s,
        SwitchBy::Compare => 0.0,
    }
}

/// The number of scan offsets of a check at speed `|v|`: the landing spreads over `|v|·T` by
/// scan, so `⌈|v|·T / (OFFSET_GAP_FRACTION·tolerance)⌉ + 1` of them are
/// [`OFFSET_GAP_FRACTION`] of the tolerance apart; at least [`MIN_OFFSETS`] (compare mode's
/// landing barely moves with the offset), one without a scan time.
pub fn offsets(timing: &Controller, speed_m_s: f64, tolerance_m: f64) -> usize {
    if timing.scan_time_s == 0.0 {
        return 1;
    }
    let spread = 2.0 * scan_spread_m(timing, speed_m_s);
    let n = (spread / (OFFSET_GAP_FRACTION * tolerance_m)).ceil() + 1.0;
    (n.min(MAX_OFFSETS as f64) as usize).max(MIN_OFFSETS)
}

/// The controller at the `i`-th of `n` offsets spread evenly over one scan period.
pub fn at_offset(timing: &Controller, i: usize, n: usize) -> Controller {
    Controller {
        scan_offset_s: timing.scan_time_s * i as f64 / n as f64,
        ..*timing
    }
}

/// The physics every point is landed and checked under: the problem's, and realistic physics
/// when the real-oil check applies.
pub fn physics_sets(base: &Problem, spec: &ControlSpec) -> Vec<Physics> {
    if real_check(base, spec) {
        vec![base.physics, Physics::Realistic]
    } else {
        vec![base.physics]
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

/// The problem of one envelope point under `physics`.
pub fn point_problem_under(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    at: &Point,
    physics: Physics,
) -> Problem {
    let mut p = point_problem(base, spec, design, at);
    if physics != p.physics {
        p.apply_physics(physics);
    }
    p
}

/// The lead that lands one envelope point on target, and the run that does.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Landing {
    pub point: Point,
    /// The physics it was landed under.
    pub physics: Physics,
    /// |v| at the decision (what the controller measures), m/s.
    pub speed_m_s: f64,
    /// Switch-off lead that lands on target, m: the distance from the decision to rest.
    pub lead_m: f64,
    pub metrics: Metrics,
}

/// Find the landing lead of `p` (a [`point_problem`]) on `target_m` by the fixed point of the
/// module docs (`iterations` runs at most), the valve switching `delay_s` after the crossing;
/// every simulation run is counted in `runs`. With one iteration the lead is the run-out of the
/// run switched at the target itself ([`SEARCH_LEAD_ITERATIONS`]).
pub fn land(
    p: &Problem,
    target_m: f64,
    tolerance_m: f64,
    delay_s: f64,
    iterations: usize,
    runs: &AtomicUsize,
) -> Result<Landing, SimError> {
    let s = sense(p.direction);
    let controller = Controller::delayed(delay_s);
    let mut lead = 0.0;
    let mut q = p.clone();
    let mut last: Option<Simulation> = None;
    for _ in 0..iterations.max(1) {
        q.params.switch_off_position = Some(target_m - s * lead);
        runs.fetch_add(1, Ordering::Relaxed);
        let sim = simulate_controlled(&q, &Options::default(), None, &controller)?;
        let error = sim.metrics.final_position_m - target_m;
        last = Some(sim);
        if error.abs() <= LEAD_SETTLE_FRACTION * tolerance_m {
            break;
        }
        lead += s * error;
    }
    let sim = last.expect("LEAD_ITERATIONS > 0");
    let metrics = sim.metrics;
    // A triggered run always fired; the edge is the decision without a delay.
    let (x_fire, v_fire) = sim.fired.map_or(
        (
            metrics.final_position_m - metrics.stopping_distance_m,
            metrics.switch_off_speed_m_s,
        ),
        |f| (f.position_m, f.velocity_m_s),
    );
    Ok(Landing {
        point: Point::nominal(p.params.mass, p.direction),
        physics: p.physics,
        speed_m_s: v_fire.abs(),
        // The run-out of the run kept (from its decision to rest): the lead that lands it.
        lead_m: s * (metrics.final_position_m - x_fire),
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

/// One envelope point of an evaluated design under one physics: its landing and the rule's
/// own run there.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointResult {
    pub landing: Landing,
    /// The rule's run at the centred delay (module docs, step 3).
    pub metrics: Metrics,
    /// Its final position − target, m.
    pub error_m: f64,
    /// Half the landing's spread over the scan offsets, m ([`scan_spread_m`]).
    pub spread_m: f64,
}

/// A design evaluated over the envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    pub design: Design,
    /// One rule per direction of the envelope.
    pub rules: Vec<(Direction, SwitchOffRule)>,
    /// Every point under every physics ([`physics_sets`]).
    pub points: Vec<PointResult>,
    /// Why a point failed, if one did.
    pub failure: Option<(Point, SimError)>,
    /// Worst cycle time over the envelope under the problem's physics, s (∞ when a point
    /// failed).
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

    /// Largest |error| + spread over the envelope, m.
    pub fn worst_error_m(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.error_m.abs() + p.spread_m)
            .fold(0.0, f64::max)
    }

    /// Largest |error| of the rule at the centred delay (without the scan's spread), m.
    pub fn worst_fit_error_m(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.error_m.abs())
            .fold(0.0, f64::max)
    }

    /// Highest speed at a decision over the envelope, m/s.
    pub fn top_speed_m_s(&self) -> f64 {
        self.points
            .iter()
            .map(|p| p.landing.speed_m_s)
            .fold(0.0, f64::max)
    }

    /// The rule of `direction`.
    pub fn rule(&self, direction: Direction) -> Option<&SwitchOffRule> {
        self.rules.iter().find(|r| r.0 == direction).map(|r| &r.1)
    }
}

/// Every envelope point under every physics.
fn design_points(base: &Problem, spec: &ControlSpec) -> Vec<(Point, Physics)> {
    let mut points = Vec::new();
    for physics in physics_sets(base, spec) {
        points.extend(envelope(spec).into_iter().map(|pt| (pt, physics)));
    }
    points
}

/// Land `points` of `design` (`iterations` fixed-point runs at most), counting the runs.
fn land_all(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    points: &[(Point, Physics)],
    iterations: usize,
    count: &AtomicUsize,
) -> Vec<Result<Landing, SimError>> {
    let delay = centred_delay_s(&spec.timing);
    points
        .par_iter()
        .map(|(pt, physics)| {
            let p = point_problem_under(base, spec, design, pt, *physics);
            let (_, target) = spec.move_of(pt.direction);
            land(&p, target, spec.tolerance_m, delay, iterations, count)
                .map(|l| Landing { point: *pt, ..l })
        })
        .collect()
}

/// Land every envelope point of `design` under every physics, fit the rules, and measure
/// objective and limits.
pub fn evaluate(base: &Problem, spec: &ControlSpec, design: &Design) -> Evaluated {
    let points = design_points(base, spec);
    let count = AtomicUsize::new(0);
    let runs = land_all(base, spec, design, &points, SEARCH_LEAD_ITERATIONS, &count);
    assess(base, spec, design, &points, runs, &count)
}

/// [`evaluate`] with the full lead fixed point: the answer before its checks.
pub fn reland(base: &Problem, spec: &ControlSpec, design: &Design) -> Evaluated {
    let points = design_points(base, spec);
    let count = AtomicUsize::new(0);
    let runs = land_all(base, spec, design, &points, LEAD_ITERATIONS, &count);
    assess(base, spec, design, &points, runs, &count)
}

/// A direction without a table (none of its points landed): a failed run, not a panic.
fn no_rule(direction: Direction) -> SimError {
    SimError::Input(bad(
        "direction",
        format!("no point of {} landed: no table", direction.name()),
    ))
}

/// Fit the rules to the landings, run the rule at every point, and score them (steps 2 and 3
/// of the module docs); `count` holds the simulations so far and counts the rule's runs.
fn assess(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    points: &[(Point, Physics)],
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
    let delay = centred_delay_s(&spec.timing);
    let ruled: Vec<(Landing, Result<Metrics, SimError>)> = if failure.is_some() {
        Vec::new()
    } else {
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
                        Ok(simulate_controlled(&p, &Options::default(), Some(rule), &c)?.metrics)
                    });
                (l, run)
            })
            .collect()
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
        let (_, target) = spec.move_of(l.point.direction);
        let error_m = m.final_position_m - target;
        let spread_m = scan_spread_m(&spec.timing, l.speed_m_s);
        let g = [
            m.rating_pressure_pa / (DESIGN_PEAK_FRACTION * spec.pmax_pa) - 1.0,
            (error_m.abs() + spread_m) / (DESIGN_TOLERANCE_FRACTION * spec.tolerance_m) - 1.0,
            1.0 - m.stroke_margin_m / spec.stroke_margin_m.max(1e-12),
        ];
        violation += g.iter().map(|g| g.max(0.0)).sum::<f64>();
        if m.end_contact_time_s.is_some() {
            violation += FAILED_RUN_VIOLATION;
        }
        if Some(l.physics) == first_physics {
            worst = worst.max(m.cycle_time_s);
        }
        results.push(PointResult {
            landing: l,
            metrics: m,
            error_m,
            spread_m,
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
        simulations: count.load(Ordering::Relaxed),
    }
}

/// The runs of one point under one physics at every scan offset of a check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OffsetRuns {
    pub physics: Physics,
    /// Scan offsets run (evenly over one period).
    pub offsets: usize,
    /// Smallest and largest final position − target over the offsets, m.
    pub error_min_m: f64,
    pub error_max_m: f64,
    /// Largest step of the landing between neighbouring offsets (by delay), m: the worst case
    /// over every offset lies at most this beyond the ones run.
    pub largest_gap_m: f64,
    /// Highest peak (the cycle's highest pressure with the supply level at a stall, what pmax
    /// checks), longest cycle time, highest speed at the decision over the offsets.
    pub peak_pressure_pa: f64,
    pub cycle_time_s: f64,
    pub switch_off_speed_m_s: f64,
    /// Smallest distance to a stroke end over the offsets, m.
    pub stroke_margin_m: f64,
    /// Whether the rod touched an end stop at some offset.
    pub end_contact: bool,
    /// The run with the largest |error|.
    pub worst: Metrics,
    /// Final position − target at each offset, in the order run (offset `i·T/n`), m.
    pub errors_m: Vec<f64>,
}

impl OffsetRuns {
    /// The error of the largest magnitude (signed), m.
    pub fn worst_error_m(&self) -> f64 {
        if self.error_max_m.abs() >= self.error_min_m.abs() {
            self.error_max_m
        } else {
            self.error_min_m
        }
    }
}

/// The rule's runs of `problem` at the scan offsets `T·i/n` of `indices`.
fn offset_runs(
    problem: &Problem,
    rule: &SwitchOffRule,
    timing: &Controller,
    indices: Vec<usize>,
    n: usize,
) -> Result<Vec<Metrics>, SimError> {
    indices
        .into_par_iter()
        .map(|i| {
            let c = at_offset(timing, i, n);
            Ok(simulate_controlled(problem, &Options::default(), Some(rule), &c)?.metrics)
        })
        .collect()
}

/// The summary of runs at the offsets `T·i/n`, `i = 0..n` (in that order).
fn summarise(physics: Physics, target_m: f64, runs: &[Metrics]) -> OffsetRuns {
    let errors: Vec<f64> = runs.iter().map(|m| m.final_position_m - target_m).collect();
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    let gap = sorted.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let k = (0..runs.len())
        .max_by(|&a, &b| errors[a].abs().total_cmp(&errors[b].abs()))
        .unwrap_or(0);
    let max = |f: fn(&Metrics) -> f64| runs.iter().map(f).fold(0.0, f64::max);
    OffsetRuns {
        physics,
        offsets: runs.len(),
        error_min_m: sorted.first().copied().unwrap_or(f64::NAN),
        error_max_m: sorted.last().copied().unwrap_or(f64::NAN),
        largest_gap_m: gap,
        peak_pressure_pa: max(|m| m.rating_pressure_pa),
        cycle_time_s: max(|m| m.cycle_time_s),
        switch_off_speed_m_s: max(|m| m.switch_off_speed_m_s.abs()),
        stroke_margin_m: runs
            .iter()
            .map(|m| m.stroke_margin_m)
            .fold(f64::INFINITY, f64::min),
        end_contact: runs.iter().any(|m| m.end_contact_time_s.is_some()),
        worst: runs[k],
        errors_m: errors,
    }
}

/// Simulate `rule` at `n` scan offsets of `problem` (the point's move and physics), evenly
/// over one period, and while neighbouring offsets' landings are more than
/// [`OFFSET_GAP_FRACTION`] of the tolerance apart, at the offsets halfway between them too
/// (twice at most); the summary, or the first failure. Every run is counted in `count`.
pub fn run_offsets(
    problem: &Problem,
    rule: &SwitchOffRule,
    timing: &Controller,
    n: usize,
    tolerance_m: f64,
    count: &AtomicUsize,
) -> Result<OffsetRuns, SimError> {
    let n = n.max(1);
    count.fetch_add(n, Ordering::Relaxed);
    let mut runs = offset_runs(problem, rule, timing, (0..n).collect(), n)?;
    for _ in 0..2 {
        let r = summarise(problem.physics, rule.target_m, &runs);
        let n = runs.len();
        if timing.scan_time_s == 0.0
            || r.largest_gap_m <= OFFSET_GAP_FRACTION * tolerance_m
            || 2 * n > MAX_OFFSETS
        {
            return Ok(r);
        }
        count.fetch_add(n, Ordering::Relaxed);
        let mid = offset_runs(
            problem,
            rule,
            timing,
            (0..n).map(|i| 2 * i + 1).collect(),
            2 * n,
        )?;
        runs = runs
            .into_iter()
            .zip(mid)
            .flat_map(|(a, b)| [a, b])
            .collect();
    }
    Ok(summarise(problem.physics, rule.target_m, &runs))
}

/// A point simulated under the rule as the PLC applies it, at every scan offset.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Check {
    pub point: Point,
    /// Whether the point is one the design was searched on (else a mass between them).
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
    pub fn realistic_peak_pa(&self) -> Option<f64> {
        self.realistic.as_ref().map(|r| r.peak_pressure_pa)
    }

    /// The largest |error| under either physics, m.
    pub fn worst_error_m(&self) -> f64 {
        let real = self
            .realistic
            .as_ref()
            .map_or(0.0, |r| r.worst_error_m().abs());
        self.error_m.abs().max(real)
    }
}

/// Whether the real-oil check applies: asked for, and the problem's physics is the paper's.
pub fn real_check(base: &Problem, spec: &ControlSpec) -> bool {
    spec.realistic_check && base.physics == Physics::Paper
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
    /// How much of each limit the answer uses, and what would change it.
    pub limits: Limits,
    /// The physics every point was checked under ([`physics_sets`]).
    pub physics: Vec<Physics>,
    /// How the objective (the worst cycle time) and the landing move at ±1 % of each free
    /// design variable under the same rule (the cycle-time objective's, one constant lead;
    /// `None` for a speed table or an infeasible answer).
    pub fragility: Option<Fragility>,
}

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
    pub cycle_time_spread_s: f64,
    /// The largest |landing error| of the neighbours under the same rule, m.
    pub worst_error_m: f64,
    pub neighbours: usize,
    /// Neighbour runs that failed (counted in the worst as infinite).
    pub failed: usize,
}

/// The fragility of `best` (see [`Fragility`]); the simulations it ran are added to `count`.
pub fn fragility(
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
                let rule = best
                    .rule(pt.direction)
                    .ok_or_else(|| no_rule(pt.direction))?;
                let p = point_problem_under(base, spec, d, pt, base.physics);
                run_offsets(&p, rule, &spec.timing, 1, spec.tolerance_m, count)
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

impl ControlResult {
    /// Largest |error| over the checks and physics, m.
    pub fn worst_error_m(&self) -> f64 {
        self.checks
            .iter()
            .map(Check::worst_error_m)
            .fold(0.0, f64::max)
    }

    /// Worst cycle time over the checks under the problem's physics, s.
    pub fn worst_cycle_time_s(&self) -> f64 {
        self.checks
            .iter()
            .map(|c| c.runs.cycle_time_s)
            .fold(0.0, f64::max)
    }

    /// Worst cycle time over the checks with realistic physics, s (`None` without the check).
    pub fn worst_realistic_cycle_time_s(&self) -> Option<f64> {
        self.checks
            .iter()
            .filter_map(|c| c.realistic.as_ref().map(|r| r.cycle_time_s))
            .reduce(f64::max)
    }

    /// Scan offsets per check (the largest count run).
    pub fn offsets(&self) -> usize {
        self.checks
            .iter()
            .map(|c| c.runs.offsets)
            .max()
            .unwrap_or(0)
    }
}

/// Masses between the envelope's masses (midpoints), where the rule is checked besides them.
pub fn between(masses: &[f64]) -> Vec<f64> {
    let mut m = masses.to_vec();
    m.sort_by(f64::total_cmp);
    m.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect()
}

/// Check the rules of `best` at one point: every scan offset under each physics.
fn check_at(
    base: &Problem,
    spec: &ControlSpec,
    best: &Evaluated,
    pt: Point,
    design_point: bool,
    n: usize,
    count: &AtomicUsize,
) -> Result<Check, SimError> {
    let rule = best
        .rule(pt.direction)
        .ok_or_else(|| no_rule(pt.direction))?;
    let mut physics = physics_sets(base, spec).into_iter();
    let first = physics.next().unwrap_or(base.physics);
    let under = |ph: Physics| {
        let p = point_problem_under(base, spec, &best.design, &pt, ph);
        run_offsets(&p, rule, &spec.timing, n, spec.tolerance_m, count)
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
/// mass lands outside the tolerance (module docs).
pub fn verify(
    base: &Problem,
    spec: &ControlSpec,
    best: &mut Evaluated,
) -> (Vec<Check>, Vec<(Point, SimError)>, usize) {
    let mids = between(&spec.masses_kg);
    let count = AtomicUsize::new(0);
    let mut extra: Vec<Landing> = Vec::new();
    let delay = centred_delay_s(&spec.timing);
    for round in 0..=MAX_REFINEMENTS {
        let n = offsets(&spec.timing, best.top_speed_m_s(), spec.tolerance_m);
        let mut at: Vec<(Point, bool)> = envelope(spec).into_iter().map(|p| (p, true)).collect();
        at.extend(at_masses(spec, &mids).into_iter().map(|p| (p, false)));
        let runs: Vec<(Point, Result<Check, SimError>)> = at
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
                    if !c.design_point && c.worst_error_m() > spec.tolerance_m {
                        outside.push(pt);
                    }
                    checks.push(c);
                }
                Err(e) => failures.push((pt, e)),
            }
        }
        if outside.is_empty() || round == MAX_REFINEMENTS || spec.rule == RuleKind::ConstantLead {
            return (checks, failures, count.load(Ordering::Relaxed));
        }
        // Their own landings (under each physics) become table points.
        for pt in outside {
            for physics in physics_sets(base, spec) {
                let p = point_problem_under(base, spec, &best.design, &pt, physics);
                let (_, target) = spec.move_of(pt.direction);
                if let Ok(l) = land(&p, target, spec.tolerance_m, delay, LEAD_ITERATIONS, &count) {
                    extra.push(Landing { point: pt, ..l });
                }
            }
        }
        let mut runs: Vec<Result<Landing, SimError>> =
            best.points.iter().map(|p| Ok(p.landing.clone())).collect();
        let mut points: Vec<(Point, Physics)> = best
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

/// Would one lead per direction (the midrange of the landing leads) keep every landing within
/// the tolerance?
pub fn constant_lead_enough(spec: &ControlSpec, e: &Evaluated) -> bool {
    spec.directions.iter().all(|&d| {
        let leads: Vec<(f64, f64)> = e
            .points
            .iter()
            .filter(|p| p.landing.point.direction == d)
            .map(|p| (p.landing.lead_m, p.spread_m))
            .collect();
        let lo = leads.iter().map(|l| l.0).fold(f64::INFINITY, f64::min);
        let hi = leads.iter().map(|l| l.0).fold(f64::NEG_INFINITY, f64::max);
        let spread = leads.iter().map(|l| l.1).fold(0.0, f64::max);
        leads.is_empty() || 0.5 * (hi - lo) + spread <= spec.tolerance_m
    })
}

/// One limit of the answer and how much of it is used.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LimitUse {
    /// `tolerance` (the landing under either physics), `pmax`, `real-oil peak`,
    /// `stroke margin`.
    pub name: &'static str,
    /// Fraction of the limit used at the worst point (1: on it).
    pub used: f64,
    pub active: bool,
}

/// How far the answer is from each limit, and the advice on the scan: what the scan costs of
/// the tolerance, the largest scan time that would do at the answer's speed, the tolerance the
/// scan needs, and whether compare switching is needed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Limits {
    pub uses: Vec<LimitUse>,
    /// The landing error with realistic physics is the larger one (the tolerance binds through
    /// real oil).
    pub tolerance_binds_realistic: bool,
    /// Half the scan's spread at the answer's top speed, m (0 by compare or without a scan).
    pub scan_spread_m: f64,
    /// The rule's own largest error (the fit, without the scan's spread), m.
    pub fit_error_m: f64,
    /// The answer's top speed at a decision, m/s.
    pub speed_m_s: f64,
    /// The longest scan time with which scan switching lands this design within the
    /// tolerance, s (`None` when even the ideal controller does not: the fit alone is too
    /// coarse).
    pub largest_scan_time_s: Option<f64>,
    /// The tolerance scan switching needs at this scan time for this design, m.
    pub tolerance_needed_m: f64,
    /// Scan switching suffices at this scan time and tolerance (else `--switch-by compare`,
    /// a shorter task or a looser tolerance is needed).
    pub scan_suffices: bool,
}

/// The limits of the answer (see [`Limits`]).
pub fn limits(spec: &ControlSpec, best: &Evaluated, checks: &[Check], real: bool) -> Limits {
    let worst = |f: &dyn Fn(&Check) -> f64| checks.iter().map(f).fold(0.0, f64::max);
    let paper_land = worst(&|c| c.error_m.abs()) / spec.tolerance_m;
    let real_land = worst(&|c| {
        c.realistic
            .as_ref()
            .map_or(0.0, |r| r.worst_error_m().abs())
    }) / spec.tolerance_m;
    let pmax_use = worst(&|c| c.runs.peak_pressure_pa) / spec.pmax_pa;
    let margin_use = worst(&|c| spec.stroke_margin_m / c.runs.stroke_margin_m.max(1e-12));
    let mut uses = vec![
        ("tolerance", paper_land.max(real_land)),
        ("pmax", pmax_use),
        ("stroke margin", margin_use),
    ];
    if real {
        let peak = worst(&|c| c.realistic_peak_pa().unwrap_or(f64::INFINITY)) / spec.pmax_pa;
        uses.push(("real-oil peak", peak));
    }
    let speed = best.top_speed_m_s();
    let fit = best.worst_fit_error_m();
    let t = &spec.timing;
    let spread = scan_spread_m(t, speed);
    let room = spec.tolerance_m - fit;
    let needed = fit
        + scan_spread_m(
            &Controller {
                switch_by: SwitchBy::Scan,
                ..*t
            },
            speed,
        );
    Limits {
        uses: uses
            .into_iter()
            .map(|(name, used)| LimitUse {
                name,
                used,
                active: used
                    >= if name == "tolerance" {
                        ACTIVE_TOLERANCE_USE
                    } else {
                        ACTIVE_LIMIT_USE
                    },
            })
            .collect(),
        tolerance_binds_realistic: real_land > paper_land,
        scan_spread_m: spread,
        fit_error_m: fit,
        speed_m_s: speed,
        largest_scan_time_s: (room > 0.0 && speed > 0.0).then(|| 2.0 * room / speed),
        tolerance_needed_m: needed,
        scan_suffices: needed <= spec.tolerance_m,
    }
}

/// Why `control` could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    #[error(transparent)]
    Input(#[from] InputError),
    /// argmin's executor failed; its error is kept as the source.
    #[error("the search failed: {0}")]
    Search(#[source] ForeignError),
    /// The search broke one of its own invariants (a defect, not an input).
    #[error("the search failed: {0}")]
    Internal(&'static str),
}

/// The shortest move a rule can land at any design of the space, m: a rule's lead at rest must
/// be shorter than the move (else it switches off before the rod moves), and no lead is shorter
/// than the run-out of the smallest pulse a rule can give (the decision as soon as the rod has
/// moved, the valve `D` later) at the designs that move the least (opening and throttles at
/// their lower bounds, the response time at either bound). The largest over the envelope.
pub fn shortest_move_m(base: &Problem, spec: &ControlSpec) -> f64 {
    use crate::optimize::Var;
    let soonest = Controller::delayed(spec.timing.io_delay_s);
    let mut designs = Vec::new();
    let rt = spec.space.bounds(Var::ResponseTime);
    for rt in rt.map_or(vec![None], |(lo, hi)| vec![Some(lo), Some(hi)]) {
        let mut d = Design::of(base);
        for &(var, lo, _) in &spec.space.vars {
            if var != Var::ResponseTime {
                d.set(var, lo);
            }
        }
        if let Some(rt) = rt {
            d.set(Var::ResponseTime, rt);
        }
        designs.push(d);
    }
    let travel = |d: &Design| -> f64 {
        envelope(spec)
            .iter()
            .map(|pt| {
                let mut p = point_problem(base, spec, d, pt);
                let s = sense(pt.direction);
                let x0 = p.initial_position();
                // The decision at the first micrometre of travel.
                p.params.switch_off_position = Some(x0 + s * 1e-6);
                simulate_controlled(&p, &Options::default(), None, &soonest)
                    .map_or(f64::INFINITY, |r| s * (r.metrics.final_position_m - x0))
            })
            .fold(0.0, f64::max)
    };
    let least = designs
        .par_iter()
        .map(travel)
        .reduce(|| f64::INFINITY, f64::min);
    least
}

/// Design the valve settings and the switch-off rule (module docs).
pub fn control(base: &Problem, spec: &ControlSpec) -> Result<ControlResult, ControlError> {
    base.validate()?;
    spec.validate(base)?;
    let distance = (spec.target_m - spec.from_m).abs();
    let len = |x: f64| format_quantity(x, Dim::Length);
    // The tolerance is at most half the move (its one range, as in the rule file).
    let by_tolerance = spec.tolerance_m / MAX_TOLERANCE_MOVE_FRACTION;
    if distance < by_tolerance {
        return Err(bad(
            "target",
            format!(
                "the move of {} is shorter than twice the tolerance ±{}: the shortest move at this tolerance is {}",
                len(distance),
                len(spec.tolerance_m),
                len(by_tolerance)
            ),
        )
        .into());
    }
    let shortest = shortest_move_m(base, spec);
    if distance <= shortest {
        return Err(bad(
            "target",
            format!(
                "the move of {} is shorter than a rule can land: switched off as soon as the rod moves, at the least-moving designs of the space, the rod still travels {}, and a rule's lead must be shorter than the move; the shortest move that can work is {}",
                len(distance),
                len(shortest),
                len(shortest.max(by_tolerance))
            ),
        )
        .into());
    }
    let (found, evaluations, searched) = search::run(base, spec)?;
    // Landed again with the full fixed point (the search lands each point with one run).
    let mut best = reland(base, spec, &found.design);
    let relanded = best.simulations;
    if !best.feasible() && found.feasible() {
        best = found;
    }
    let (checks, check_failures, checked) = verify(base, spec, &mut best);
    let real = real_check(base, spec);
    // The answer is judged on its checks (the search's margins, DESIGN_TOLERANCE_FRACTION,
    // are the search's): every offset, every physics.
    let holds = |o: &OffsetRuns| {
        o.error_min_m.abs().max(o.error_max_m.abs()) <= spec.tolerance_m
            && o.peak_pressure_pa <= spec.pmax_pa
            && o.stroke_margin_m >= spec.stroke_margin_m
            && !o.end_contact
    };
    let within = checks
        .iter()
        .all(|c| holds(&c.runs) && (!real || c.realistic.as_ref().is_some_and(&holds)));
    let constant_lead_enough = constant_lead_enough(spec, &best);
    let feasible = within && check_failures.is_empty() && !checks.is_empty();
    let limits = limits(spec, &best, &checks, real);
    let count = AtomicUsize::new(0);
    // Measured for the cycle-time objective (one constant lead), whose output reports it.
    let fragility = (feasible && spec.rule == RuleKind::ConstantLead)
        .then(|| fragility(base, spec, &best, &count))
        .flatten();
    Ok(ControlResult {
        best,
        checks,
        check_failures,
        constant_lead_enough,
        evaluations,
        simulations: searched + relanded + checked + count.load(Ordering::Relaxed),
        feasible,
        limits,
        physics: physics_sets(base, spec),
        fragility,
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
            timing: Controller::IDEAL,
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
