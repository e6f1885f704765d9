//! Landing one envelope point on target: the lead `L` that stops the rod exactly on target with
//! the centred delay, by the fixed point `lead ← lead + s·(x_final − x_target)` on
//! position-triggered runs (`s = ±1` by direction). The run-out barely depends on where the
//! decision falls, so two or three runs settle it to [`LEAD_SETTLE_FRACTION`] of the
//! tolerance; the search takes one ([`SEARCH_LEAD_ITERATIONS`]).

use super::points::{envelope, physics_sets, point_problem_under, sense, MovePoint};
use super::timing::centred_delay_s;
use super::ControlSpec;
use crate::metrics::Metrics;
use crate::optimize::Design;
use crate::problem::{Physics, Problem};
use crate::simulate::{simulate_controlled, Controller, Options, SimError, Simulation};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The lead fixed point stops when the landing error is below this fraction of the tolerance.
pub(crate) const LEAD_SETTLE_FRACTION: f64 = 0.01;
/// Fixed-point iterations of the lead at most.
pub(crate) const LEAD_ITERATIONS: usize = 8;
/// Landing runs per point in the search: one, the run switched at the target. At a steady
/// approach the run-out does not depend on where the decision falls, so its run-out is the
/// lead; the rule's own run at every point (which decides near the right place) measures the
/// error that remains, and the answer is landed again with the full fixed point
/// ([`LEAD_ITERATIONS`]) before its checks.
pub(crate) const SEARCH_LEAD_ITERATIONS: usize = 1;

/// The lead that lands one envelope point on target, and the run that does.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Landing {
    /// The envelope point of the move.
    pub point: MovePoint,
    /// The physics it was landed under.
    pub physics: Physics,
    /// |v| at the decision (what the controller measures), m/s.
    pub speed_m_s: f64,
    /// Switch-off lead that lands on target, m: the distance from the decision to rest.
    pub lead_m: f64,
    /// The run's metrics.
    pub metrics: Metrics,
}

/// Find the landing lead of `p` (a [`point_problem`](super::point_problem)) on `target_m` by the fixed point of the
/// module docs (`iterations` runs at most), the valve switching `delay_s` after the crossing;
/// every simulation run is counted in `runs`. With one iteration the lead is the run-out of the
/// run switched at the target itself ([`SEARCH_LEAD_ITERATIONS`]).
pub(crate) fn land(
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
        point: MovePoint::nominal(p.params.mass, p.direction, target_m),
        physics: p.physics,
        speed_m_s: v_fire.abs(),
        // The run-out of the run kept (from its decision to rest): the lead that lands it.
        lead_m: s * (metrics.final_position_m - x_fire),
        metrics,
    })
}

/// Every envelope point under every physics.
pub(crate) fn design_points(base: &Problem, spec: &ControlSpec) -> Vec<(MovePoint, Physics)> {
    let mut points = Vec::new();
    for physics in physics_sets(base, spec) {
        points.extend(envelope(spec).into_iter().map(|pt| (pt, physics)));
    }
    points
}

/// Land `points` of `design` (`iterations` fixed-point runs at most), counting the runs.
pub(crate) fn land_all(
    base: &Problem,
    spec: &ControlSpec,
    design: &Design,
    points: &[(MovePoint, Physics)],
    iterations: usize,
    count: &AtomicUsize,
) -> Vec<Result<Landing, SimError>> {
    let delay = centred_delay_s(&spec.timing);
    points
        .par_iter()
        .map(|(pt, physics)| {
            let p = point_problem_under(base, spec, design, pt, *physics);
            let (_, target) = spec.move_at(pt);
            land(&p, target, spec.tolerance_m, delay, iterations, count)
                .map(|l| Landing { point: *pt, ..l })
        })
        .collect()
}
