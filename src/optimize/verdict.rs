//! The verdict on a design against its [`Limits`]: which limits it violates and by how much
//! (named one by one, so that a failure message says *what* is unmet, not a sum of normalised
//! violations), and which limits are active at an answer (within [`ACTIVE_TOLERANCE`] of their
//! value, or a free variable at a bound of its box): the ones the answer would move with.
//!
//! Each limit is the normalised constraint `g ≤ 0` of [`Limits::values`]: `peak/pmax − 1`
//! (the peak is the cycle's highest pressure with the supply level at a stall,
//! `Metrics::rating_pressure_pa`),
//! `1 − margin/margin_req`, `1 − |v|/v_req`, `t_b/tmax − 1`, `|v|/v_max − 1`.

use super::{DesignSpace, Evaluation, Limits, Var};
use crate::metrics::{Metrics, PeakSource};
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// A limit counts as active when its constraint value is within this fraction of the limit
/// (`g > −0.5 %`), a bound when the variable is within this fraction of its box's width.
pub const ACTIVE_TOLERANCE: f64 = 0.005;

/// One unmet limit, with the amounts (SI).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "limit", rename_all = "snake_case")]
pub enum Violation {
    /// The cycle's highest pressure (with the supply level at a stall) exceeds pmax.
    Pmax {
        /// The braking peak: the highest chamber pressure after the falling edge, Pa.
        peak_pressure_pa: f64,
        /// The pressure limit, Pa.
        pmax_pa: f64,
        /// What set a violating peak (as `peak_source`).
        source: PeakSource,
    },
    /// The peak of the same design with realistic physics (cavitating oil, air, end stops)
    /// exceeds pmax.
    RealisticPeak {
        /// The braking peak with realistic physics, Pa.
        peak_pressure_pa: f64,
        /// The pressure limit, Pa.
        pmax_pa: f64,
        /// What set a violating peak (as `peak_source`).
        source: PeakSource,
    },
    /// The rod comes closer to a stroke end than the margin allows.
    StrokeMargin {
        /// Distance left to the nearer end of the stroke at rest, m.
        stroke_margin_m: f64,
        /// The margin required, m.
        required_m: f64,
    },
    /// The steady speed (magnitude) is below the required one.
    Speed {
        /// The rod's mean speed in the steady window (unsigned), m/s.
        steady_speed_m_s: f64,
        /// The required speed, m/s.
        required_m_s: f64,
    },
    /// The braking time exceeds its limit.
    BrakingTime {
        /// From the falling edge until the speed stays below v_stop, s.
        braking_time_s: f64,
        /// The braking-time limit (`--tmax`), s.
        tmax_s: f64,
    },
    /// The steady speed (magnitude) is above the top of the speed band.
    SpeedCap {
        /// The rod's mean speed in the steady window (unsigned), m/s.
        steady_speed_m_s: f64,
        /// The top of the `--speed` band, m/s.
        max_speed_m_s: f64,
    },
    /// The rod ran into an end stop (the stop brakes, not the valve).
    EndContact {
        /// When the rod touched the end stop, s.
        time_s: f64,
    },
    /// The run failed (the rod left the stroke, the solver gave up).
    RunFailed {
        /// Why the run failed.
        reason: String,
    },
}

impl Describe for Violation {
    fn describe(&self, s: &dyn Spelling) -> String {
        let p = |x: f64| format_quantity(x, Dim::Pressure);
        let pct = |a: f64, b: f64| 100.0 * (a - b).abs() / b;
        match self {
            Self::Pmax {
                peak_pressure_pa: a,
                pmax_pa: b,
                source,
            } => format!(
                "peak pressure {} ({}) exceeds {} {} by {:.1} %{}",
                p(*a),
                source.text(),
                s.spell(Setting::Name("pmax")),
                p(*b),
                pct(*a, *b),
                if *source == PeakSource::Stall {
                    format!(
                        ": the cylinder sees the supply pressure at every stall and end of stroke, and no valve setting changes it (raise {} or lower {})",
                        s.spell(Setting::Name("pmax")),
                        s.spell(Setting::Name("pump_pressure"))
                    )
                } else {
                    String::new()
                }
            ),
            Self::RealisticPeak {
                peak_pressure_pa: a,
                pmax_pa: b,
                source,
            } => format!(
                "with realistic physics (cavitating oil, air, end stops) the peak pressure {} ({}) exceeds {} {} by {:.1} % ({} waives this check)",
                p(*a),
                source.text(),
                s.spell(Setting::Name("pmax")),
                p(*b),
                pct(*a, *b),
                s.spell(Setting::Name("allow_cavitation"))
            ),
            Self::StrokeMargin {
                stroke_margin_m: a,
                required_m: b,
            } => format!(
                "the rod comes within {} of a stroke end, less than the {} {} (short by {:.1} %)",
                format_quantity(*a, Dim::Length),
                s.spell(Setting::Name("stroke_margin")),
                format_quantity(*b, Dim::Length),
                pct(*a, *b)
            ),
            Self::Speed {
                steady_speed_m_s: a,
                required_m_s: b,
            } => format!(
                "steady speed {a:.4} m/s is below the required {} {b:.4} m/s by {:.1} %",
                s.spell(Setting::Name("speed")),
                pct(*a, *b)
            ),
            Self::BrakingTime {
                braking_time_s: a,
                tmax_s: b,
            } => format!(
                "braking time {a:.4} s exceeds {} {b:.4} s by {:.1} %",
                s.spell(Setting::Name("tmax")),
                pct(*a, *b)
            ),
            Self::SpeedCap {
                steady_speed_m_s: a,
                max_speed_m_s: b,
            } => format!(
                "steady speed {a:.4} m/s is above the top of the {} band {b:.4} m/s by {:.1} %",
                s.spell(Setting::Name("speed")),
                pct(*a, *b)
            ),
            Self::EndContact { time_s } => format!(
                "the rod hits a stroke end at t = {time_s:.4} s: the end stop brakes it, not the valve"
            ),
            Self::RunFailed { reason } => format!("the run failed: {reason}"),
        }
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// A limit the answer sits on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "limit", rename_all = "snake_case")]
pub enum ActiveLimit {
    /// The braking peak is at `pmax`.
    Pmax {
        /// The braking peak: the highest chamber pressure after the falling edge, Pa.
        peak_pressure_pa: f64,
        /// The pressure limit, Pa.
        pmax_pa: f64,
        /// What sets the peak (as `peak_source`).
        source: PeakSource,
    },
    /// The stroke margin is at its minimum.
    StrokeMargin {
        /// Distance left to the nearer end of the stroke at rest, m.
        stroke_margin_m: f64,
        /// The margin required, m.
        required_m: f64,
    },
    /// The steady speed is at the required speed.
    Speed {
        /// The rod's mean speed in the steady window (unsigned), m/s.
        steady_speed_m_s: f64,
        /// The required speed, m/s.
        required_m_s: f64,
    },
    /// The braking time is at `tmax`.
    BrakingTime {
        /// From the falling edge until the speed stays below v_stop, s.
        braking_time_s: f64,
        /// The braking-time limit (`--tmax`), s.
        tmax_s: f64,
    },
    /// The top of the speed band.
    SpeedCap {
        /// The rod's mean speed in the steady window (unsigned), m/s.
        steady_speed_m_s: f64,
        /// The top of the `--speed` band, m/s.
        max_speed_m_s: f64,
    },
    /// A free design variable at a bound of the searched box (SI value).
    Bound {
        /// The design variable at a bound of the box.
        variable: &'static str,
        /// Which bound: `min` or `max`.
        side: BoundSide,
        /// The variable's value, SI.
        value: f64,
    },
}

/// Which bound of a box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundSide {
    /// The lower bound.
    Min,
    /// The upper bound.
    Max,
}

impl Describe for ActiveLimit {
    /// The limit in a designer's words, the setting that moves it in brackets.
    fn describe(&self, s: &dyn Spelling) -> String {
        let p = |x: f64| format_quantity(x, Dim::Pressure);
        let name = |n| s.spell(Setting::Name(n));
        match self {
            Self::Pmax {
                peak_pressure_pa: a,
                pmax_pa: b,
                source,
            } => format!(
                "the pressure limit ({}): peak {} ({}) of {}",
                name("pmax"),
                p(*a),
                source.text(),
                p(*b)
            ),
            Self::StrokeMargin {
                stroke_margin_m: a,
                required_m: b,
            } => format!(
                "the stroke margin ({}): the rod comes within {} of a cylinder end, {} required",
                name("stroke_margin"),
                format_quantity(*a, Dim::Length),
                format_quantity(*b, Dim::Length)
            ),
            Self::Speed {
                steady_speed_m_s: a,
                required_m_s: b,
            } => format!(
                "the required speed ({}): steady speed {a:.4} m/s, required {b:.4} m/s",
                name("speed")
            ),
            Self::BrakingTime {
                braking_time_s: a,
                tmax_s: b,
            } => format!(
                "the braking-time limit ({}): {a:.4} s of {b:.4} s",
                name("tmax")
            ),
            Self::SpeedCap {
                steady_speed_m_s: a,
                max_speed_m_s: b,
            } => format!(
                "the top of the speed band ({}): steady speed {a:.4} m/s, at most {b:.4} m/s",
                name("speed")
            ),
            Self::Bound {
                variable,
                side,
                value,
            } => format!(
                "the search box ({}): {} at its {}, {}",
                name("bounds"),
                variable.replace('_', " "),
                match side {
                    BoundSide::Min => "lower bound",
                    BoundSide::Max => "upper bound",
                },
                format_quantity(*value, var_dim_of(variable)),
            ),
        }
    }
}

impl std::fmt::Display for ActiveLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// Active limits in one phrase: each limit its own clause, the free variables at a bound of the
/// box one clause for each side (`the search box (bounds): throttle a and throttle b at their
/// upper bound, 200 mm2 and 200 mm2`).
pub(crate) fn describe_active(limits: &[ActiveLimit], s: &dyn Spelling) -> String {
    let mut parts: Vec<String> = limits
        .iter()
        .filter(|l| !matches!(l, ActiveLimit::Bound { .. }))
        .map(|l| l.describe(s))
        .collect();
    for want in [BoundSide::Min, BoundSide::Max] {
        let at: Vec<(&str, f64)> = limits
            .iter()
            .filter_map(|l| match l {
                ActiveLimit::Bound {
                    variable,
                    side,
                    value,
                } if *side == want => Some((*variable, *value)),
                _ => None,
            })
            .collect();
        match at.len() {
            0 => {}
            1 => parts.push(
                ActiveLimit::Bound {
                    variable: at[0].0,
                    side: want,
                    value: at[0].1,
                }
                .describe(s),
            ),
            _ => {
                let and = |v: Vec<String>| v.join(" and ");
                parts.push(format!(
                    "the search box ({}): {} at their {}, {}",
                    s.spell(Setting::Name("bounds")),
                    and(at.iter().map(|(n, _)| n.replace('_', " ")).collect()),
                    match want {
                        BoundSide::Min => "lower bounds",
                        BoundSide::Max => "upper bounds",
                    },
                    and(at
                        .iter()
                        .map(|(n, v)| format_quantity(*v, var_dim_of(n)))
                        .collect()),
                ));
            }
        }
    }
    parts.join("; ")
}

fn var_dim_of(name: &str) -> Dim {
    Var::from_name(name).map_or(Dim::Length, Var::dim)
}

impl Limits {
    /// Every limit `e` violates, with its amount (empty when it meets them all). A failed run,
    /// or one that ends on an end stop, is named as such.
    pub(crate) fn violations(&self, e: &Evaluation) -> Vec<Violation> {
        let m = match &e.run {
            Err(err) => {
                return vec![Violation::RunFailed {
                    reason: err.to_string(),
                }]
            }
            Ok(m) => m,
        };
        let mut v = Vec::new();
        if let Some(t) = m.end_contact_time_s {
            v.push(Violation::EndContact { time_s: t });
        }
        if m.rating_pressure_pa > self.pmax_pa {
            v.push(Violation::Pmax {
                peak_pressure_pa: m.rating_pressure_pa,
                pmax_pa: self.pmax_pa,
                source: m.rating_source,
            });
        }
        if let Some(r) = self.stroke_margin_m.filter(|&r| m.stroke_margin_m < r) {
            v.push(Violation::StrokeMargin {
                stroke_margin_m: m.stroke_margin_m,
                required_m: r,
            });
        }
        let speed = m.steady_speed_m_s.abs();
        if let Some(r) = self.min_speed_m_s.filter(|&r| speed < r) {
            v.push(Violation::Speed {
                steady_speed_m_s: speed,
                required_m_s: r,
            });
        }
        if let Some(t) = self.max_braking_time_s.filter(|&t| m.braking_time_s > t) {
            v.push(Violation::BrakingTime {
                braking_time_s: m.braking_time_s,
                tmax_s: t,
            });
        }
        if let Some(cap) = self.max_speed_m_s.filter(|&c| speed > c) {
            v.push(Violation::SpeedCap {
                steady_speed_m_s: speed,
                max_speed_m_s: cap,
            });
        }
        v
    }

    /// The limits `m` sits on (within [`ACTIVE_TOLERANCE`]), and the free variables of `space`
    /// at a bound.
    pub(crate) fn active(
        &self,
        m: &Metrics,
        design: &super::Design,
        space: &DesignSpace,
    ) -> Vec<ActiveLimit> {
        let near = |g: f64| g > -ACTIVE_TOLERANCE;
        let mut a = Vec::new();
        if near(m.rating_pressure_pa / self.pmax_pa - 1.0) {
            a.push(ActiveLimit::Pmax {
                peak_pressure_pa: m.rating_pressure_pa,
                pmax_pa: self.pmax_pa,
                source: m.rating_source,
            });
        }
        if let Some(r) = self
            .stroke_margin_m
            .filter(|&r| near(1.0 - m.stroke_margin_m / r))
        {
            a.push(ActiveLimit::StrokeMargin {
                stroke_margin_m: m.stroke_margin_m,
                required_m: r,
            });
        }
        let speed = m.steady_speed_m_s.abs();
        if let Some(r) = self.min_speed_m_s.filter(|&r| near(1.0 - speed / r)) {
            a.push(ActiveLimit::Speed {
                steady_speed_m_s: speed,
                required_m_s: r,
            });
        }
        if let Some(t) = self
            .max_braking_time_s
            .filter(|&t| t.is_finite() && near(m.braking_time_s / t - 1.0))
        {
            a.push(ActiveLimit::BrakingTime {
                braking_time_s: m.braking_time_s,
                tmax_s: t,
            });
        }
        if let Some(cap) = self.max_speed_m_s.filter(|&c| near(speed / c - 1.0)) {
            a.push(ActiveLimit::SpeedCap {
                steady_speed_m_s: speed,
                max_speed_m_s: cap,
            });
        }
        a.extend(bounds_active(design, space));
        a
    }
}

/// The free design variables of `design` at a bound of the searched box (within
/// [`ACTIVE_TOLERANCE`] of its width): the box, not the physics, sets them.
pub fn bounds_active(design: &super::Design, space: &DesignSpace) -> Vec<ActiveLimit> {
    let mut a = Vec::new();
    for &(var, lo, hi) in &space.vars {
        let Some(x) = design.get(var) else { continue };
        let tol = ACTIVE_TOLERANCE * (hi - lo);
        let side = if x <= lo + tol {
            BoundSide::Min
        } else if x >= hi - tol {
            BoundSide::Max
        } else {
            continue;
        };
        a.push(ActiveLimit::Bound {
            variable: var.name(),
            side,
            value: x,
        });
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Design;

    fn metrics(peak: f64, margin: f64, speed: f64, tb: f64) -> Metrics {
        Metrics {
            steady_speed_m_s: speed,
            braking_time_s: tb,
            peak_pressure_pa: peak,
            peak_chamber: 2,
            peak_pressure_run_pa: peak,
            rating_pressure_pa: peak,
            rating_chamber: 2,
            steady_speed_variation: Some(0.0),
            stroke_margin_m: margin,
            switch_off_time_s: 0.21,
            final_position_m: 0.4,
            cycle_time_s: 0.2,
            switch_off_speed_m_s: speed,
            ..Metrics::default()
        }
    }

    const LIMITS: Limits = Limits {
        pmax_pa: 20e6,
        stroke_margin_m: Some(0.016),
        min_speed_m_s: Some(1.0),
        max_braking_time_s: None,
        max_speed_m_s: None,
    };

    fn design() -> Design {
        Design {
            opening_m: 0.5e-3,
            response_time_s: 0.02,
            throttle_a_m2: None,
            throttle_b_m2: None,
            relief_pressure_pa: None,
        }
    }

    #[test]
    fn each_violated_limit_is_named_with_its_amount() {
        // A retracting run (negative speed) under the required magnitude, peak 10 % over.
        let e = Evaluation {
            design: design(),
            run: Ok(metrics(22e6, 0.02, -0.9, 0.1)),
        };
        let v = LIMITS.violations(&e);
        assert_eq!(
            v,
            vec![
                Violation::Pmax {
                    peak_pressure_pa: 22e6,
                    pmax_pa: 20e6,
                    source: PeakSource::Braking,
                },
                Violation::Speed {
                    steady_speed_m_s: 0.9,
                    required_m_s: 1.0
                }
            ]
        );
        assert!(v[0].to_string().contains("by 10.0 %"), "{}", v[0]);
        assert!(v[1].to_string().contains("by 10.0 %"), "{}", v[1]);
        let ok = Evaluation {
            design: design(),
            run: Ok(metrics(19e6, 0.02, 1.1, 0.1)),
        };
        assert!(LIMITS.violations(&ok).is_empty());
    }

    #[test]
    fn active_limits_are_the_ones_within_half_a_percent_and_the_bounds() {
        let space = DesignSpace {
            vars: vec![
                (Var::Opening, 0.1e-3, 0.5e-3),
                (Var::ResponseTime, 0.0, 0.05),
            ],
        };
        // Peak 0.4 % under pmax (active), margin 25 % clear, speed 0.3 % over (active).
        let a = LIMITS.active(&metrics(19.92e6, 0.02, 1.003, 0.1), &design(), &space);
        let names: Vec<String> = a
            .iter()
            .map(|x| {
                serde_json::to_value(x).unwrap()["limit"]
                    .as_str()
                    .unwrap()
                    .to_string()
            })
            .collect();
        assert_eq!(names, ["pmax", "speed", "bound"]);
        assert_eq!(
            a[2],
            ActiveLimit::Bound {
                variable: "opening",
                side: BoundSide::Max,
                value: 0.5e-3
            }
        );
    }
}
