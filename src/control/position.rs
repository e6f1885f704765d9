//! How the answer's peak moves with where the rod brakes. A control program brakes just before
//! its target, so its braking positions are its targets: with the paper's zero dead volume the
//! trapped oil stiffens as the rod brakes nearer the end, and the peak with it. Per direction,
//! the check with the highest peak (a design point at the nominal parameters, under the
//! problem's physics) is run again braking [`crate::duty::POSITION_SHIFT_FRACTION`] of the
//! stroke nearer the end and as far farther ([`crate::duty::position_check`], the optimizer's
//! note: two runs a direction, a side outside the stroke skipped), and the answer suggests a
//! target range on the move's side of the start ([`suggested_targets`]).

use super::points::point_problem;
use super::verify::Check;
use super::ControlSpec;
use crate::duty::{position_check, suggested_range, PositionCheck};
use crate::optimize::Design;
use crate::problem::{Direction, Problem};

/// The suggested target range keeps this fraction of the stroke from the start, so that every
/// move of it has a run-up.
pub(crate) const SUGGESTED_RUN_UP_FRACTION: f64 = 0.1;

/// The targets to check for `spec`'s move: the braking positions the optimizer suggests
/// ([`suggested_range`]), on the move's side of the start and a run-up away from it (the
/// move's own targets where nothing of it is left).
pub(crate) fn suggested_targets(base: &Problem, spec: &ControlSpec) -> (f64, f64) {
    let (lo, hi) = suggested_range(base);
    let run_up = SUGGESTED_RUN_UP_FRACTION * base.params.stroke;
    let (a, b) = match spec.forward() {
        Direction::Extend => (lo.max(spec.from_m + run_up), hi),
        Direction::Retract => (lo, hi.min(spec.from_m - run_up)),
    };
    if a < b {
        (a, b)
    } else {
        spec.target_range()
    }
}

/// The braking-position check of each direction at its check with the highest peak, and the
/// simulations they ran.
pub(crate) fn position_checks(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    checks: &[Check],
) -> (Vec<(Direction, PositionCheck)>, usize) {
    let mut runs = 0;
    let mut out = Vec::new();
    for &d in &spec.directions {
        let worst = checks
            .iter()
            .filter(|c| c.design_point && c.point.direction == d && c.point.corner.is_none())
            .max_by(|a, b| a.runs.peak_pressure_pa.total_cmp(&b.runs.peak_pressure_pa));
        let Some(c) = worst else { continue };
        let p = point_problem(base, spec, design, &c.point);
        let (mut check, n) = position_check(&p, &c.metrics);
        check.suggested_m = suggested_targets(base, spec);
        check.setting = "target";
        runs += n;
        out.push((d, check));
    }
    (out, runs)
}
