//! The studies of a control program's report, simulated here so that the
//! report layer only draws them:
//!
//! * **Landing**: position and speed against time near the target for the lightest and the
//!   heaviest load of each direction at the target nearest to and farthest from the start (the
//!   ends of a target range, `landing_targets`), under the rule with the centred delay (the
//!   middle of the scan's window, `super::centred_delay_s`;
//!   [`crate::simulate::simulate_controlled`]), sampled every `TRACE_STEP_S` from
//!   `WINDOW_BEFORE_S` before the falling edge to the stop.
//! * **Landing against the scan offset**: the final position − target of the lightest and the
//!   heaviest load at the farthest target at every scan offset the checks ran, under each
//!   physics (taken from the checks: nothing is simulated again).
//! * **Error across the loads**: the final position − target under the rule (centred delay) at
//!   `LOAD_SCAN_POINTS` masses across the envelope's range (and as far again as
//!   `LOAD_SCAN_OVERHANG` of it beyond each end, where the rule was not proven), at each of
//!   the envelope's targets (at most `LOAD_SCAN_TARGETS` of them, `scan_targets`).
//! * **Cycle time against the tolerance**: the whole `control` search again at the tolerance
//!   asked times each of `TOLERANCE_FACTORS`: the worst cycle time each search reaches (NaN
//!   where no design lands within it), and the best one known at each tolerance: a design that
//!   lands within a tighter tolerance lands within a looser one too, at the same cycle time, so
//!   the best known is the running minimum over the tighter ones. The search (its
//!   runs placed by kriging models) is global enough that the two agree in the studies we ran,
//!   but not proven global: where they differ, the search at that tolerance stopped in a slower design than
//!   one found at a tighter tolerance.

use super::{
    centred_delay_s, control, point_problem, rule_at, ControlResult, ControlSpec, MovePoint,
};
use crate::limits::MAX_TRACE_SAMPLES;
use crate::problem::{Direction, Physics, Problem};
use crate::simulate::{simulate_controlled, Controller, Options, Simulation};
use rayon::prelude::*;

/// Sampling interval of the landing traces, s.
pub(crate) const TRACE_STEP_S: f64 = 5e-4;
/// The landing traces start this long before the falling edge, s.
pub(crate) const WINDOW_BEFORE_S: f64 = 0.05;
/// Masses of the error scan.
pub(crate) const LOAD_SCAN_POINTS: usize = 13;
/// The error scan reaches this fraction of the envelope's mass range beyond each end.
pub(crate) const LOAD_SCAN_OVERHANG: f64 = 0.25;
/// The error scan runs at most this many of the envelope's targets (a figure's legend stays
/// readable).
pub(crate) const LOAD_SCAN_TARGETS: usize = 5;
/// Tolerances of the cycle-time study, as multiples of the one asked.
pub(crate) const TOLERANCE_FACTORS: [f64; 4] = [0.5, 1.0, 2.0, 4.0];

/// Position and speed near the target of one load under the rule.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LandingTrace {
    pub point: MovePoint,
    pub time_s: Vec<f64>,
    pub position_m: Vec<f64>,
    /// |v|, m/s.
    pub speed_m_s: Vec<f64>,
    pub switch_off_time_s: f64,
    /// Rising edge plus the cycle time: where the rod stopped, s.
    pub stop_time_s: f64,
}

/// Final position − target under the rule across the loads, one direction and target.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LoadScan {
    pub direction: Direction,
    /// The envelope's target the move goes to (or, returning, comes back from), m.
    pub target_m: f64,
    pub mass_kg: Vec<f64>,
    /// m; NaN where the run failed.
    pub error_m: Vec<f64>,
}

/// The worst cycle time `control` reaches at each tolerance (ascending).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ToleranceScan {
    pub tolerance_m: Vec<f64>,
    /// The search at this tolerance, s; NaN where no design lands every point within it.
    pub searched_s: Vec<f64>,
    /// The best known at this tolerance (module docs), s; NaN where none is.
    pub best_known_s: Vec<f64>,
}

/// The landing of one load under one physics at every scan offset of its check.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct OffsetScan {
    pub point: MovePoint,
    pub physics: Physics,
    /// Offsets of the first scan after the rising edge, s (evenly over one period).
    pub offset_s: Vec<f64>,
    /// Final position − target, m.
    pub error_m: Vec<f64>,
}

/// Everything the control-program report shows besides the `control` answer itself.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProgramStudy {
    pub landings: Vec<LandingTrace>,
    pub offsets: Vec<OffsetScan>,
    pub scans: Vec<LoadScan>,
    pub tolerance: ToleranceScan,
}

/// The targets the landing figures show: the nearest to the start and the farthest (the one
/// target when there is one).
pub(crate) fn landing_targets(spec: &ControlSpec) -> Vec<f64> {
    let far = spec.target_m();
    let (lo, hi) = spec.target_range();
    let near = if (lo - spec.from_m).abs() < (hi - spec.from_m).abs() {
        lo
    } else {
        hi
    };
    if near == far {
        vec![far]
    } else {
        vec![near, far]
    }
}

/// The targets of the error scan: every target of the envelope, or `LOAD_SCAN_TARGETS` of
/// them evenly by rank, the ends included.
pub(crate) fn scan_targets(spec: &ControlSpec) -> Vec<f64> {
    let (t, k) = (&spec.targets_m, LOAD_SCAN_TARGETS);
    if t.len() <= k {
        return t.clone();
    }
    (0..k).map(|i| t[i * (t.len() - 1) / (k - 1)]).collect()
}

/// The run of `pt` under the rule re-targeted to its move, with the centred delay: its problem
/// and the simulation (`None` without a rule for its direction).
fn run_at(
    base: &Problem,
    spec: &ControlSpec,
    r: &ControlResult,
    pt: &MovePoint,
    options: &Options,
) -> Option<(Problem, Result<Simulation, crate::simulate::SimError>)> {
    let rule = rule_at(spec, r.best.rule(pt.direction)?, pt);
    let p = point_problem(base, spec, &r.best.design, pt);
    let c = Controller::delayed(centred_delay_s(&spec.timing));
    let sim = simulate_controlled(&p, options, Some(&rule), &c);
    Some((p, sim))
}

/// The lightest and the heaviest load of each direction at each landing target under the rule.
fn landings(base: &Problem, spec: &ControlSpec, r: &ControlResult) -> Vec<LandingTrace> {
    let (lo, hi) = spec.mass_range();
    let masses = if lo == hi { vec![lo] } else { vec![lo, hi] };
    let targets = landing_targets(spec);
    let points: Vec<MovePoint> = spec
        .directions
        .iter()
        .flat_map(|&direction| {
            targets.iter().flat_map({
                let masses = &masses;
                move |&t| {
                    masses
                        .iter()
                        .map(move |&mass_kg| MovePoint::nominal(mass_kg, direction, t))
                }
            })
        })
        .collect();
    points
        .par_iter()
        .filter_map(|pt| {
            let (p, sim) = run_at(base, spec, r, pt, &Options { keep_steps: true })?;
            let sim = sim.ok()?;
            let m = &sim.metrics;
            let from = m.switch_off_time_s - WINDOW_BEFORE_S;
            let stop = p.params.pulse_on + m.cycle_time_s;
            let rows: Vec<_> = sim
                .thinned_trace(TRACE_STEP_S, MAX_TRACE_SAMPLES)
                .filter(|row| row.time_s >= from && row.time_s <= stop + WINDOW_BEFORE_S)
                .collect();
            Some(LandingTrace {
                point: *pt,
                time_s: rows.iter().map(|r| r.time_s).collect(),
                position_m: rows.iter().map(|r| r.position_m).collect(),
                speed_m_s: rows.iter().map(|r| r.velocity_m_s.abs()).collect(),
                switch_off_time_s: m.switch_off_time_s,
                stop_time_s: stop,
            })
        })
        .collect()
}

/// The error scan of each direction and target (module docs).
fn scans(base: &Problem, spec: &ControlSpec, r: &ControlResult) -> Vec<LoadScan> {
    let (lo, hi) = spec.mass_range();
    let over = LOAD_SCAN_OVERHANG * (hi - lo).max(0.2 * hi);
    let (a, b) = ((lo - over).max(0.5 * lo), hi + over);
    let n = LOAD_SCAN_POINTS;
    let masses: Vec<f64> = (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect();
    let targets = scan_targets(spec);
    spec.directions
        .iter()
        .flat_map(|&direction| targets.iter().map(move |&t| (direction, t)))
        .filter_map(|(direction, target_m)| {
            r.best.rule(direction)?;
            let error_m = masses
                .par_iter()
                .map(|&mass_kg| {
                    let pt = MovePoint::nominal(mass_kg, direction, target_m);
                    let (_, target) = spec.move_at(&pt);
                    match run_at(base, spec, r, &pt, &Options::default()) {
                        Some((_, Ok(s))) => s.metrics.final_position_m - target,
                        _ => f64::NAN,
                    }
                })
                .collect();
            Some(LoadScan {
                direction,
                target_m,
                mass_kg: masses.clone(),
                error_m,
            })
        })
        .collect()
}

/// The cycle-time study (module docs); the tolerance asked reuses `r`.
fn tolerance_scan(base: &Problem, spec: &ControlSpec, r: &ControlResult) -> ToleranceScan {
    let tolerance_m: Vec<f64> = TOLERANCE_FACTORS
        .iter()
        .map(|f| f * spec.tolerance_m)
        .collect();
    let searched_s: Vec<f64> = TOLERANCE_FACTORS
        .iter()
        .zip(&tolerance_m)
        .map(|(&f, &tol)| {
            let answer = if f == 1.0 {
                Some(r.clone())
            } else {
                let mut s = spec.clone();
                s.tolerance_m = tol;
                control(base, &s).ok()
            };
            answer
                .filter(|a| a.feasible)
                .map_or(f64::NAN, |a| a.worst_cycle_time_s())
        })
        .collect();
    let mut best = f64::INFINITY;
    let best_known_s = searched_s
        .iter()
        .map(|&c| {
            best = best.min(if c.is_nan() { f64::INFINITY } else { c });
            if best.is_finite() {
                best
            } else {
                f64::NAN
            }
        })
        .collect();
    ToleranceScan {
        tolerance_m,
        searched_s,
        best_known_s,
    }
}

/// The lightest and the heaviest nominal load's landings at the farthest target at every
/// offset, each physics.
pub(crate) fn offset_scans(spec: &ControlSpec, r: &ControlResult) -> Vec<OffsetScan> {
    let (lo, hi) = spec.mass_range();
    let scan = spec.timing.scan_time_s;
    r.checks
        .iter()
        .filter(|c| {
            c.point.corner.is_none()
                && c.point.target_m == spec.target_m()
                && (c.point.mass_kg == lo || c.point.mass_kg == hi)
        })
        .flat_map(|c| {
            std::iter::once(&c.runs)
                .chain(c.realistic.as_ref())
                .map(move |o| (c, o))
        })
        .map(|(c, o)| {
            let n = o.offsets.max(1);
            OffsetScan {
                point: c.point,
                physics: o.physics,
                offset_s: o
                    .offset_indices
                    .iter()
                    .map(|&i| scan * i as f64 / n as f64)
                    .collect(),
                error_m: o.errors_m.clone(),
            }
        })
        .collect()
}

/// The studies of the report of `r`, the answer of `control` for `spec`.
pub(crate) fn program_study(base: &Problem, spec: &ControlSpec, r: &ControlResult) -> ProgramStudy {
    ProgramStudy {
        landings: landings(base, spec, r),
        offsets: offset_scans(spec, r),
        scans: scans(base, spec, r),
        tolerance: tolerance_scan(base, spec, r),
    }
}
