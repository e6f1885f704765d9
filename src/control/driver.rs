//! The driver of `control`: validate, refuse a move no rule can land, search the design, land the
//! answer again with the full lead fixed point, verify it at every scan offset and physics, and
//! measure its limits, its fragility and how its peak moves with the braking position.

use super::evaluate::{reland, Evaluated};
use super::fit::constant_lead_enough;
use super::fragility::{fragility, Fragility};
use super::limits::{limits, LimitsUsed};
use super::points::{physics_sets, real_check, MovePoint};
use super::position::position_checks;
use super::spec::{bad, shortest_move_m};
use super::timing::OffsetRuns;
use super::verify::{verify, Check};
use super::{search, ControlSpec, RuleKind, MAX_TOLERANCE_MOVE_FRACTION};
use crate::duty::PositionCheck;
use crate::numerics::foreign::ForeignError;
use crate::problem::{Direction, InputError, Physics, Problem};
use crate::simulate::SimError;
use crate::units::{format_quantity, Dim};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Simulations of `control` by step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Counts {
    /// The design search's: every landing and rule run of every design it evaluated.
    pub search: usize,
    /// The answer landed again with the full lead fixed point.
    pub relanding: usize,
    /// The checks at every scan offset and physics (the proof), with the landings of its table
    /// refinements: one per offset's run.
    pub proof: usize,
    /// Approaches the proof's runs branched from (one per point, physics and refinement of the
    /// offsets; 0 with [`super::Proof::Exhaustive`]).
    pub proof_approaches: usize,
    /// Simulations of the fragility check.
    pub fragility: usize,
    /// The braking-position check's runs (`position_checks`).
    pub position: usize,
}

/// The answer of `control`.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlResult {
    /// The design and its rules, as searched (and refined by the checks).
    pub best: Evaluated,
    /// The rule simulated at the envelope points and the masses between them.
    pub checks: Vec<Check>,
    /// Points whose check failed to run.
    pub check_failures: Vec<(MovePoint, SimError)>,
    /// A constant lead per direction would keep every landing within the tolerance.
    pub constant_lead_enough: bool,
    /// Design evaluations of the search.
    pub evaluations: usize,
    /// Simulations run: the search's and the checks' (with the refinements' landings).
    pub simulations: usize,
    /// The same by step.
    pub counts: Counts,
    /// Peak and tolerance met at every check, and the search's design feasible.
    pub feasible: bool,
    /// How much of each limit the answer uses, and what would change it.
    pub limits: LimitsUsed,
    /// The physics every point was checked under (`physics_sets`).
    pub physics: Vec<Physics>,
    /// How the objective (the worst cycle time) and the landing move at ±1 % of each free
    /// design variable under the same rule (the cycle-time objective's, one constant lead;
    /// `None` for a speed table or an infeasible answer).
    pub fragility: Option<Fragility>,
    /// How the peak moves with the braking position, per direction (`position_checks`).
    pub positions: Vec<(Direction, PositionCheck)>,
}

impl ControlResult {
    /// Largest |error| over the checks and physics, m.
    pub(crate) fn worst_error_m(&self) -> f64 {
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
    pub(crate) fn worst_realistic_cycle_time_s(&self) -> Option<f64> {
        self.checks
            .iter()
            .filter_map(|c| c.realistic.as_ref().map(|r| r.cycle_time_s))
            .reduce(f64::max)
    }

    /// Every check's runs under each physics.
    fn offset_runs(&self) -> impl Iterator<Item = &OffsetRuns> {
        self.checks
            .iter()
            .flat_map(|c| std::iter::once(&c.runs).chain(c.realistic.as_ref()))
    }

    /// How the checks covered their offsets, in words, when not every offset was simulated
    /// ([`super::Proof::Bounded`]): how many were, and how far the others may lie; `None` when
    /// all were.
    pub(crate) fn bounded_text(&self) -> Option<String> {
        let (fewest, most) = self.offset_runs().fold((usize::MAX, 0), |(a, b), o| {
            (a.min(o.simulated), b.max(o.simulated))
        });
        if most >= self.offsets() {
            return None;
        }
        let simulated = if fewest == most {
            format!("{most}")
        } else {
            format!("{fewest} to {most}")
        };
        let bound = self.offset_runs().map(|o| o.bound_m).fold(0.0, f64::max);
        Some(format!(
            "{simulated} of them simulated, the others within {} of the chord between their neighbours",
            format_quantity(bound, Dim::Length)
        ))
    }

    /// The largest step of the landing between neighbouring offsets over the checks, m.
    pub(crate) fn largest_gap_m(&self) -> f64 {
        self.offset_runs()
            .map(|o| o.largest_gap_m)
            .fold(0.0, f64::max)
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

/// Why `control` could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// The input is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// argmin's executor failed; its error is kept as the source.
    #[error("the search failed: {0}")]
    Search(#[source] ForeignError),
    /// The search broke one of its own invariants (a defect, not an input).
    #[error("the search failed: {0}")]
    Internal(&'static str),
}

/// A move no rule can land is refused: shorter than twice the tolerance, or than the run-out
/// of the least-moving designs (its shortest move, for a target range).
fn check_move(base: &Problem, spec: &ControlSpec) -> Result<(), ControlError> {
    let distance = spec.shortest_distance_m();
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
    Ok(())
}

/// Design the valve settings and the switch-off rule (module docs).
pub fn control(base: &Problem, spec: &ControlSpec) -> Result<ControlResult, ControlError> {
    let edge = pressure_edge(base, spec)?;
    control_from(base, spec, &edge)
}

/// The pressure edge the search of `spec`'s move starts from ([`search::PressureEdge`]),
/// after the inputs are checked: found once for searches of the same move switched otherwise.
pub(crate) fn pressure_edge(
    base: &Problem,
    spec: &ControlSpec,
) -> Result<search::PressureEdge, ControlError> {
    check_inputs(base, spec)?;
    Ok(search::edge_starts(base, spec))
}

/// The problem, the spec and the move they make, checked (the edge's spec and a search's may
/// differ, so each is checked).
fn check_inputs(base: &Problem, spec: &ControlSpec) -> Result<(), ControlError> {
    base.validate()?;
    spec.validate(base)?;
    check_move(base, spec)
}

/// [`control`] from a pressure edge found for the same move ([`pressure_edge`]; `spec` may
/// differ from the edge's in its timing and its evaluation budget).
pub(crate) fn control_from(
    base: &Problem,
    spec: &ControlSpec,
    edge: &search::PressureEdge,
) -> Result<ControlResult, ControlError> {
    check_inputs(base, spec)?;
    let (found, evaluations, searched) = search::run(base, spec, edge)?;
    // Landed again with the full fixed point (the search lands each point with one run).
    let mut best = reland(base, spec, &found.design);
    let relanded = best.simulations;
    if !best.feasible() && found.feasible() {
        best = found;
    }
    let (checks, check_failures, checked, approaches) = verify(base, spec, &mut best);
    let real = real_check(base, spec);
    // The answer is judged on its checks (the search's margins, DESIGN_TOLERANCE_FRACTION,
    // are the search's): every offset, every physics.
    let holds = |o: &OffsetRuns| {
        o.worst_bound_m() <= spec.tolerance_m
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
    let (positions, position_runs) = position_checks(base, spec, &best.design, &checks);
    Ok(ControlResult {
        best,
        checks,
        check_failures,
        constant_lead_enough,
        evaluations,
        simulations: searched + relanded + checked + count.load(Ordering::Relaxed) + position_runs,
        counts: Counts {
            search: searched,
            relanding: relanded,
            proof: checked,
            proof_approaches: approaches,
            fragility: count.load(Ordering::Relaxed),
            position: position_runs,
        },
        feasible,
        limits,
        physics: physics_sets(base, spec),
        fragility,
        positions,
    })
}
