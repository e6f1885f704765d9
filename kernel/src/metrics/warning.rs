//! The warnings of a run that did not fail ([`Warning`]), and how they are worded.

use super::{CAVITATION_PRESSURE_PA, STEADY_VARIATION_LIMIT, STEADY_WINDOW_S};
use crate::params::VAPOUR_PRESSURE_PA;
use crate::problem::REALISTIC_AIR_FRACTION;
use crate::spelling::{Describe, Plain, Setting, Spelling};

/// Something the user should know about a run that did not fail. Serialised with its kind and
/// numbers (`{"kind": "cavitation", "min_pressure_pa": -6.7e6}`); worded by [`Describe`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// v varied by more than 2 % in the steady window (`None`: the rod had no mean speed
    /// there, so it did not reach one).
    PulseTooShort {
        /// Relative variation of the speed in the steady window (fraction).
        variation: Option<f64>,
    },
    /// Pressure fell below the cavitation limit.
    Cavitation {
        /// The lowest chamber pressure (gauge), Pa.
        min_pressure_pa: f64,
    },
    /// The rod had not come to rest by the end of the run.
    NotStopped {
        /// The end of the simulated run, s.
        end_time_s: f64,
    },
    /// The rod ran into an end stop: the braking is the stop's, not the valve's.
    EndContact {
        /// When the rod first touched the end stop, s.
        time_s: f64,
    },
    /// A swing after the falling edge peaks within [`super::STOP_SPEED_MARGIN`] of v_stop: the braking
    /// time jumps by a swing for a tiny change of any input.
    BrakingTimeIllConditioned {
        /// The braking time as measured, s.
        braking_time_s: f64,
        /// The braking time if the swing fell on the other side of v_stop, s.
        alternative_s: f64,
        /// Peak |v| of the swing, m/s.
        swing_peak_m_s: f64,
        /// v_stop, the braking time's threshold, m/s.
        stop_speed_m_s: f64,
    },
    /// Paper physics went below the vapour pressure; the same run with realistic physics.
    RealisticPeak {
        /// The braking peak with the paper's ideal liquid, Pa.
        ideal_peak_pa: f64,
        /// The braking peak of the same run with realistic physics (`None`: that run failed), Pa.
        realistic_peak_pa: Option<f64>,
    },
    /// The rod sticks and slips in the on-phase: a friction limit cycle, not a steady motion.
    StickSlip {
        /// Slowest and fastest signed speed in the steady window, m/s.
        min_speed_m_s: f64,
        /// Fastest signed speed in the steady window, m/s.
        max_speed_m_s: f64,
        /// Times the rod stuck after slipping during the on-phase.
        sticks: u32,
    },
    /// The chamber the valve feeds stays at or below tank pressure while the rod moves: the load
    /// drives the rod (an overrunning load), the outlet side alone holds it.
    OverrunningLoad {
        /// 1 (cap end) or 2 (rod end).
        chamber: u8,
        /// Its highest pressure in the steady window, Pa.
        max_pressure_pa: f64,
    },
    /// A line's pressure-wave round trip is as long as the braking peak's rise: the lumped
    /// line misses the waves (water hammer) that then shape the peak.
    LineWaves {
        /// 1 for line A (chamber 1), 2 for line B.
        line: u8,
        /// The line's length, m.
        length_m: f64,
        /// The pressure wave's round trip along the line, s.
        round_trip_s: f64,
        /// From the falling edge to the chamber's braking peak, s.
        rise_time_s: f64,
    },
    /// The required flow reaches the pump's flow: the supply pressure sags and the pump sets
    /// the speed.
    FlowLimited {
        /// The driving chamber's area times the steady speed: the flow the valve must pass, m³/s.
        required_flow_m3_s: f64,
        /// The pump's flow, m³/s.
        pump_flow_m3_s: f64,
        /// The rod's mean speed in the steady window (unsigned), m/s.
        steady_speed_m_s: f64,
    },
}

/// A flow in L/min, the unit pumps and valves are rated in.
pub fn litres_per_minute(q_m3_s: f64) -> f64 {
    q_m3_s * 60_000.0
}

/// The chamber's name in messages: `cap-end chamber (1)`.
pub fn chamber_name(k: u8) -> &'static str {
    if k == 1 {
        "cap-end chamber (1)"
    } else {
        "rod-end chamber (2)"
    }
}

impl Describe for Warning {
    fn describe(&self, spelling: &dyn Spelling) -> String {
        let realistic = spelling.spell(Setting::Value("physics", "realistic"));
        match self {
            Self::PulseTooShort { variation: Some(variation) } => format!(
                "pulse too short for a steady speed: v varies by {:.1} % in the {:.0} ms before the falling edge (limit {:.0} %)",
                variation * 100.0,
                STEADY_WINDOW_S * 1e3,
                STEADY_VARIATION_LIMIT * 100.0
            ),
            Self::PulseTooShort { variation: None } => format!(
                "no steady speed: the rod does not move in the {:.0} ms before the falling edge",
                STEADY_WINDOW_S * 1e3
            ),
            Self::Cavitation { min_pressure_pa } => format!(
                "pressure falls to {:.2} MPa, below {:.1} MPa: a real liquid would cavitate there and the ideal-liquid model is outside its validity",
                min_pressure_pa / 1e6,
                CAVITATION_PRESSURE_PA / 1e6
            ),
            Self::RealisticPeak { ideal_peak_pa, realistic_peak_pa: Some(r) } => format!(
                "with realistic physics (vapour cavitation at {:.1} MPa, {:.1} % air, end stops) the braking peak is {:.2} MPa instead of {:.2} MPa ({:+.1} %): design against that with {realistic}",
                VAPOUR_PRESSURE_PA / 1e6,
                REALISTIC_AIR_FRACTION * 100.0,
                r / 1e6,
                ideal_peak_pa / 1e6,
                100.0 * (r - ideal_peak_pa) / ideal_peak_pa
            ),
            Self::RealisticPeak { realistic_peak_pa: None, .. } => {
                format!("the same run with realistic physics failed; check it with {realistic}")
            }
            Self::EndContact { time_s } => format!(
                "the rod hit an end stop at t = {time_s:.4} s: the braking metrics describe the impact, not the valve"
            ),
            Self::BrakingTimeIllConditioned {
                braking_time_s,
                alternative_s,
                swing_peak_m_s,
                stop_speed_m_s,
            } => ill_conditioned(*braking_time_s, *alternative_s, *swing_peak_m_s, *stop_speed_m_s),
            Self::NotStopped { end_time_s } => {
                format!("the rod had not stopped by t = {end_time_s:.3} s (|v| > v_stop near the end)")
            }
            Self::StickSlip { min_speed_m_s, max_speed_m_s, sticks } => format!(
                "stick-slip: the rod sticks and slips ({sticks} sticks after it first moved; v between {min_speed_m_s:.3} and {max_speed_m_s:.3} m/s in the {:.0} ms before the falling edge): the friction's drop from stiction to Coulomb friction at this low speed makes the motion a limit cycle, so the steady speed is its mean; a larger opening or pump pressure (a higher speed) or less stiction removes it",
                STEADY_WINDOW_S * 1e3
            ),
            Self::OverrunningLoad { chamber, max_pressure_pa } => format!(
                "overrunning load: the {} the valve feeds stays at or below tank pressure while the rod moves (at most {:.3} MPa in the {:.0} ms before the falling edge): the load drives the rod, the outlet side alone holds it and the feed side cavitates; a counterbalance valve or a throttle on the outlet side holds such a load",
                chamber_name(*chamber),
                max_pressure_pa / 1e6,
                STEADY_WINDOW_S * 1e3
            ),
            Self::LineWaves { line, length_m, round_trip_s, rise_time_s } => format!(
                "line {} ({:.2} m) is long for a lumped model: a pressure wave's round trip, {:.2} ms, reaches the {:.2} ms the braking peak takes to rise, so the waves in the line (water hammer) shape the peak and this model does not resolve them",
                if *line == 1 { "A" } else { "B" },
                length_m,
                round_trip_s * 1e3,
                rise_time_s * 1e3
            ),
            Self::FlowLimited { required_flow_m3_s, pump_flow_m3_s, steady_speed_m_s } => format!(
                "flow-limited: the rod draws {:.1} L/min, the pump's {:.1} L/min: the supply pressure sags below its setting while the rod moves and the pump, not the valve, sets the steady speed {:.4} m/s",
                litres_per_minute(*required_flow_m3_s),
                litres_per_minute(*pump_flow_m3_s),
                steady_speed_m_s
            ),
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// The sentence of an ill-conditioned braking time: the swing near v_stop and the braking time
/// a little more or less stop speed or damping gives.
fn ill_conditioned(
    braking_time_s: f64,
    alternative_s: f64,
    swing_peak_m_s: f64,
    stop_speed_m_s: f64,
) -> String {
    let off = swing_peak_m_s / stop_speed_m_s - 1.0;
    // A swing just above v_stop drops out with a little more stop speed or damping; one just
    // below joins with a little less.
    let (more_less, damping) = if off > 0.0 {
        ("more", "more")
    } else {
        ("less", "less")
    };
    format!(
        "braking time {braking_time_s:.4} s is ill-conditioned: a swing at {:.4} mm/s is within {:.2} % of the stop speed ({:.4} mm/s): {:.2} % {more_less} stop speed or a little {damping} damping gives {alternative_s:.4} s",
        swing_peak_m_s * 1e3,
        100.0 * off.abs(),
        stop_speed_m_s * 1e3,
        100.0 * off.abs().max(1e-4) * 1.01,
    )
}
