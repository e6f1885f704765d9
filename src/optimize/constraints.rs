//! The constrained problem the search solves, and how two evaluated designs compare.
//!
//! Objective `f` (braking or settling time, or −|steady speed|) and three normalised limits `g_k ≤ 0`
//! ([`Limits::values`]): peak pressure, stroke margin, and steady speed for the braking-time
//! objective or braking time for the speed one. Designs compare by feasibility rules (Deb 2000):
//! lower violation `Σ max(g_k, 0)` first, then lower objective — no penalty weights. A run that
//! failed or ended on an end stop is infeasible with [`FAILED_RUN_VIOLATION`].

use super::{Evaluation, Limits, Objective, FAILED_RUN_VIOLATION};
use crate::metrics::Metrics;

/// Constraint and objective of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Score {
    pub(super) violation: f64,
    pub(super) objective: f64,
}

impl Score {
    /// Feasibility rules: lower violation first, then lower objective.
    pub(super) fn better(&self, o: &Score) -> bool {
        if self.violation > 0.0 || o.violation > 0.0 {
            self.violation < o.violation
        } else {
            self.objective < o.objective
        }
    }
}

/// Objective and the constraint values `g_k` (feasible when all are ≤ 0): three, and a fourth
/// with a speed cap.
pub(super) type Values = (f64, Vec<f64>);

/// The constrained problem being solved: the objective and three limits (peak pressure, stroke
/// margin, and steady speed for the braking-time objective or braking time for the speed one).
#[derive(Debug, Clone, Copy)]
pub(super) struct Constraints {
    objective: Objective,
    /// The limits the designs are judged against.
    pub limits: Limits,
}

impl Constraints {
    pub(super) fn new(
        objective: Objective,
        pmax: f64,
        v_req: f64,
        tmax: f64,
        stroke_margin: f64,
        max_speed: Option<f64>,
    ) -> Self {
        let (min_speed_m_s, max_braking_time_s) = match objective {
            Objective::BrakingTime | Objective::SettlingTime => (Some(v_req), None),
            Objective::Speed => (None, Some(tmax)),
        };
        Self {
            objective,
            limits: Limits {
                pmax_pa: pmax,
                stroke_margin_m: Some(stroke_margin),
                min_speed_m_s,
                max_braking_time_s,
                max_speed_m_s: max_speed,
            },
        }
    }

    pub(super) fn score(&self, e: &Evaluation) -> Score {
        // A failed run (end of stroke), or one that ends on an end stop, is infeasible with a
        // large fixed violation.
        match self.model_values(e) {
            Some((objective, _)) => Score {
                violation: self.limits.violation(e),
                objective,
            },
            None => Score {
                violation: FAILED_RUN_VIOLATION,
                objective: f64::INFINITY,
            },
        }
    }

    /// Objective and the constraint values `g_k ≤ 0` ([`Limits::values`]).
    pub(super) fn values(&self, m: &Metrics) -> Values {
        let objective = match self.objective {
            Objective::BrakingTime | Objective::SettlingTime => self.objective.time_of(m),
            Objective::Speed => -m.steady_speed_m_s.abs(),
        };
        (objective, self.limits.values(m))
    }

    /// Objective and constraint values of a run the local models may use: one that succeeded
    /// without end contact. The models fit the peak limit on the braking peak, the part of the
    /// rating pressure the design moves smoothly: the rating adds the supply level at a stall, a
    /// constant floor a smooth model cannot fit, and the acceleration's peak, whose chamber
    /// changes across the design space (a run still meets the limit on the rating pressure,
    /// [`Limits::values`]).
    pub(super) fn model_values(&self, e: &Evaluation) -> Option<Values> {
        e.metrics()
            .filter(|m| m.end_contact_time_s.is_none())
            .map(|m| {
                let (f, mut g) = self.values(&m);
                g[0] = m.peak_pressure_pa / self.limits.pmax_pa - 1.0;
                (f, g)
            })
    }
}
