//! Why a run fails: the stroke's end reached, a switch-off position never reached, a solver
//! failure (a defect, exit 3), an input the run cannot use; each names the time and place, and
//! for a rod stopped hard by an end stop what damping would soften it.

use crate::problem::InputError;

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The rod reached an end of the stroke (no end stops modelled).
    #[error("the rod reached the {end} end of the stroke at t = {time_s:.4} s (x = {position_m:.4} m); use a shorter pulse, a smaller opening or a start position farther from that end")]
    EndOfStroke {
        /// When the rod reached the end, s.
        time_s: f64,
        /// Rod position then, m.
        position_m: f64,
        /// Which end: cap or rod.
        end: &'static str,
    },
    /// The rod never reached the switch-off position.
    #[error("the rod never reached the switch-off position x = {position_m:.4} m: {why}; it got to x = {reached_m:.4} m by t = {time_s:.3} s")]
    SwitchOffNotReached {
        /// Where the command should have been switched off (for a rule: the target), m.
        position_m: f64,
        /// The farthest position reached in the direction of motion, m.
        reached_m: f64,
        /// End of the run, s.
        time_s: f64,
        /// Why the position was not reached.
        why: &'static str,
    },
    /// A numerical failure of the integrator on valid input: a defect of the solver, not a
    /// property of the design (rare: tests/full_range.rs measures how rare).
    #[error("the solver failed at t = {time_s:.6} s ({reason}): a numerical failure, not a result for this design; try a tighter tolerance (rtol = 1e-8) or the other method (method = trbdf2, or rodas4){}", stop_advice(*on_stop_damping_ratio, *stop_damping_n_s_m))]
    Solver {
        /// When the solver failed, s.
        time_s: f64,
        /// Why it failed.
        reason: &'static str,
        /// The damping ratio `c/(2·√(k·m))` of the end stop the rod was pressed on when the
        /// integrator failed, when below `LIGHT_STOP_DAMPING_RATIO`: an almost undamped stiff
        /// contact rings at `√(k/m)` and the integrator must follow every cycle.
        on_stop_damping_ratio: Option<f64>,
        /// The stop damping that gives `SUGGESTED_STOP_DAMPING_RATIO`, N·s/m (with the above).
        stop_damping_n_s_m: f64,
    },
    /// The input is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The run was not made: a door asked the library to stop ([`crate::interrupt`]).
    #[error("interrupted")]
    Interrupted,
}

/// Below this damping ratio an end stop the solver failed on is named in the message: its
/// contact rings for many cycles (measured: a 3e12 N/m stop on 47 kg, undamped, exhausts the
/// step budget at rtol 1e-6; 1e4 N·s/m, ratio 4e-4, runs in 25 000 steps).
pub(crate) const LIGHT_STOP_DAMPING_RATIO: f64 = 1e-3;

/// The damping ratio the message suggests for such a stop (1 % of critical).
pub(crate) const SUGGESTED_STOP_DAMPING_RATIO: f64 = 0.01;

/// The advice of a solver failure on an almost undamped end stop (empty otherwise).
pub(super) fn stop_advice(ratio: Option<f64>, suggested_n_s_m: f64) -> String {
    ratio.map_or_else(String::new, |r| {
        let how = if r > 0.0 {
            format!("damping ratio {r:.1e}")
        } else {
            "undamped".into()
        };
        format!(
            ", or damp the end stop the rod rings on ({how}): end_stop_damping = {} N*s/m is 1 % of critical",
            crate::units::format_significant(suggested_n_s_m, 2, 4)
        )
    })
}

impl SimError {
    /// A solver failure at `time_s` with no end stop to blame.
    pub fn solver(time_s: f64, reason: &'static str) -> Self {
        Self::Solver {
            time_s,
            reason,
            on_stop_damping_ratio: None,
            stop_damping_n_s_m: 0.0,
        }
    }

    /// True when the run failed physically (end of stroke) rather than numerically.
    pub fn is_physical(&self) -> bool {
        matches!(
            self,
            Self::EndOfStroke { .. } | Self::SwitchOffNotReached { .. }
        )
    }

    /// True when the integrator failed numerically.
    pub fn is_solver(&self) -> bool {
        matches!(self, Self::Solver { .. })
    }
}
