//! What a control program must achieve ([`ControlSpec`]: the move, the envelope's masses,
//! directions and targets, the limits, the design space, the PLC's timing) and its validation
//! against the problem: the moves inside the stroke and away from its ends, every target on the
//! same side of the start, the tolerance within its one range (above the solver's resolution of
//! the final position, at most half the move), and the shortest move a rule can land at any
//! design of the space.

use super::points::{envelope, point_problem, sense, MovePoint};
use super::{Proof, LEAD_SETTLE_FRACTION};
use crate::optimize::{Design, DesignSpace, Uncertain};
use crate::problem::{Direction, Field, InputError, Problem};
use crate::simulate::{simulate_controlled, Controller, Options};
use crate::units::{format_quantity, Dim};
use rayon::prelude::*;

/// How far the final position of a run is resolved by the solver at rtol 1e-6, m: the largest
/// change of the final position from rtol 1e-6 to 1e-10 measured on the control case (17 and
/// 57 kg, paper and realistic physics, two designs: 4.2e-8 m and 5.8e-8 m;
/// `tests/control.rs` measures it again), rounded up. It scales with rtol.
pub const FINAL_POSITION_RESOLUTION_M: f64 = 1e-7;
/// The largest tolerance, as a fraction of the move: at half the move the rod may stop
/// anywhere in its second half, which is no positioning task.
pub(crate) const MAX_TOLERANCE_MOVE_FRACTION: f64 = 0.5;

/// The smallest tolerance allowed at the problem's `rtol`, m: the lead fixed point settles to
/// `LEAD_SETTLE_FRACTION` of the tolerance, which must not be below the solver's resolution
/// of the final position ([`FINAL_POSITION_RESOLUTION_M`], scaled with rtol, never below its
/// value at 1e-6).
pub fn min_tolerance_m(rtol: f64) -> f64 {
    FINAL_POSITION_RESOLUTION_M * (rtol / 1e-6).max(1.0) / LEAD_SETTLE_FRACTION
}

/// Check a tolerance against its one allowed range (control and the rule file alike): at least
/// [`min_tolerance_m`], at most [`MAX_TOLERANCE_MOVE_FRACTION`] of the move (`None`: checked
/// later, against the shortest move, by [`control`](super::control())). The message.
pub(crate) fn check_tolerance(
    tolerance_m: f64,
    move_m: Option<f64>,
    rtol: f64,
) -> Result<(), String> {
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
    /// Targets of the move, m (ascending, each once; one for a single target): a dimension of
    /// the envelope like the masses. Where the rod brakes is set by the target, so a target
    /// range is the control program's range of braking positions. The return move of each
    /// goes back to `from_m`.
    pub targets_m: Vec<f64>,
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
    /// The switch-off rule to prove.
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
    /// How the checks run the scan offsets: a few of them, the others bounded (default), all
    /// branched from one approach per point, or all from the start (the same runs as branched).
    pub proof: Proof,
}

/// An input error of `field` (a control option).
pub(crate) fn bad(field: &str, message: String) -> InputError {
    InputError::bad(Field::option(field), message)
}

impl ControlSpec {
    /// Check the move against the stroke and the start, and the other inputs' ranges.
    pub fn validate(&self, base: &Problem) -> Result<(), InputError> {
        self.validate_positions(base)?;
        let len = |x: f64| format_quantity(x, Dim::Length);
        let forward = self.forward();
        if !self.directions.contains(&forward) {
            return Err(bad(
                "target",
                format!(
                    "the target {} lies behind the start {} for {}",
                    len(self.target_m()),
                    len(self.from_m),
                    self.directions
                        .iter()
                        .map(|d| d.name())
                        .collect::<Vec<_>>()
                        .join(",")
                ),
            ));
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

    /// The start and the targets: inside the stroke and out of its margin, no target at the
    /// start, every target on one side of it.
    fn validate_positions(&self, base: &Problem) -> Result<(), InputError> {
        let stroke = base.params.stroke;
        let len = |x: f64| format_quantity(x, Dim::Length);
        if self.targets_m.is_empty() {
            return Err(bad("target", "needs at least one target".into()));
        }
        let positions = std::iter::once(("from", self.from_m))
            .chain(self.targets_m.iter().map(|&t| ("target", t)));
        for (field, x) in positions.clone() {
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
        if self.targets_m.contains(&self.from_m) {
            return Err(bad(
                "target",
                "the target equals the start: nothing to move".into(),
            ));
        }
        let (lo, hi) = self.target_range();
        if lo < self.from_m && hi > self.from_m {
            return Err(bad(
                "target",
                format!(
                    "the targets {} .. {} lie on both sides of the start {}: a target range lies on one side of it (the return moves go back to the start)",
                    len(lo),
                    len(hi),
                    len(self.from_m)
                ),
            ));
        }
        let margin = self.stroke_margin_m;
        for (_, x) in positions {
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
        Ok(())
    }

    /// The move's target: the one farthest from the start (the longest move, braking nearest
    /// the end it moves towards), the only one for a single target. The rule's tables are
    /// written for it, and it is the default target of a replay.
    pub(crate) fn target_m(&self) -> f64 {
        self.targets_m
            .iter()
            .copied()
            .max_by(|a, b| (a - self.from_m).abs().total_cmp(&(b - self.from_m).abs()))
            .unwrap_or(self.from_m)
    }

    /// Nearest and farthest target from the cap end, m.
    pub(crate) fn target_range(&self) -> (f64, f64) {
        ends(&self.targets_m)
    }

    /// The targets in words: `600 mm`, or `200 mm .. 700 mm (3 targets)` for a range.
    pub(crate) fn targets_text(&self) -> String {
        let len = |x: f64| format_quantity(x, Dim::Length);
        if !self.has_target_range() {
            return len(self.target_m());
        }
        let (lo, hi) = self.target_range();
        format!(
            "{} .. {} ({} targets)",
            len(lo),
            len(hi),
            self.targets_m.len()
        )
    }

    /// Whether the targets are a range (more than one).
    pub(crate) fn has_target_range(&self) -> bool {
        self.targets_m.len() > 1
    }

    /// The direction of the move `from → target`.
    pub(crate) fn forward(&self) -> Direction {
        if self.target_m() > self.from_m {
            Direction::Extend
        } else {
            Direction::Retract
        }
    }

    /// Start and target of the move in `direction` to (and back from) [`Self::target_m`].
    pub(crate) fn move_of(&self, direction: Direction) -> (f64, f64) {
        self.move_to(direction, self.target_m())
    }

    /// Start and target of the move of an envelope point: to its target, or back from it.
    pub(crate) fn move_at(&self, pt: &MovePoint) -> (f64, f64) {
        self.move_to(pt.direction, pt.target_m)
    }

    /// Start and target of the move in `direction` to (and back from) `target_m`.
    fn move_to(&self, direction: Direction, target_m: f64) -> (f64, f64) {
        if direction == self.forward() {
            (self.from_m, target_m)
        } else {
            (target_m, self.from_m)
        }
    }

    /// The shortest of the envelope's moves, m.
    pub(crate) fn shortest_distance_m(&self) -> f64 {
        self.targets_m
            .iter()
            .map(|t| (t - self.from_m).abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Lightest and heaviest mass of the envelope, kg.
    pub(crate) fn mass_range(&self) -> (f64, f64) {
        ends(&self.masses_kg)
    }
}

/// The smallest and the largest of `values`.
fn ends(values: &[f64]) -> (f64, f64) {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, hi)
}

/// The shortest move a rule can land at any design of the space, m: a rule's lead at rest must
/// be shorter than the move (else it switches off before the rod moves), and no lead is shorter
/// than the run-out of the smallest pulse a rule can give (the decision as soon as the rod has
/// moved, the valve `D` later) at the designs that move the least (opening and throttles at
/// their lower bounds, the response time at either bound). The largest over the envelope.
pub(crate) fn shortest_move_m(base: &Problem, spec: &ControlSpec) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{between, envelope};
    use crate::simulate::Controller;

    #[test]
    fn the_return_move_goes_back_to_the_start() {
        let spec = ControlSpec {
            from_m: 0.1,
            targets_m: vec![0.6],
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
            proof: Proof::default(),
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
        s.targets_m = vec![0.9];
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
