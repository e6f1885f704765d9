//! Braking metrics of SPEC §2, taken online from the dense output of every accepted step.
//!
//! | metric | definition |
//! |---|---|
//! | `steady_speed_m_s` | mean of v over the 20 ms before the falling edge: `(x(t_off) − x(t_off − 20 ms)) / 20 ms` |
//! | `braking_time_s` | from the falling edge to the last instant `|v| > v_stop` |
//! | `peak_pressure_pa` | max of p1, p2 from the falling edge on (and over the whole run) |
//! | `min_pressure_pa` | min of p1, p2 from the falling edge on |
//! | `stopping_distance_m` | x at rest − x at the falling edge |
//! | `speed_fluctuations` | sign changes of v during braking, with hysteresis ±v_stop |
//! | `time_over_limit_s` | time max(p1, p2) exceeds the permissible pressure, from the falling edge on |
//!
//! Extrema and crossings are exact for the cubic Hermite interpolant of each step
//! ([`crate::solver::Cubic`]), so nothing is missed between step points. No trajectory is kept.

use crate::model::actuator::{State, N, P1, P2, V, X};
use crate::params::VAPOUR_PRESSURE_PA;
use crate::problem::REALISTIC_AIR_FRACTION;
use crate::solver::Step;
use crate::spelling::{Describe, Plain, Setting, Spelling};

/// Length of the steady-speed window before the falling edge, s.
pub const STEADY_WINDOW_S: f64 = 0.020;
/// Relative variation of v in the window above which the pulse counts as too short.
pub const STEADY_VARIATION_LIMIT: f64 = 0.02;
/// Gauge pressure below which a real liquid would cavitate, Pa: the oil's vapour pressure.
pub const CAVITATION_PRESSURE_PA: f64 = VAPOUR_PRESSURE_PA;

/// What the recorder needs to know about the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsConfig {
    pub t_on: f64,
    pub t_off: f64,
    pub stop_speed_m_s: f64,
    pub permissible_pressure_pa: Option<f64>,
    /// Cavitation floor (the pressure states may go below it, the pressures do not), Pa.
    pub pressure_floor_pa: Option<f64>,
    /// Stroke L, m (contact with an end is recorded).
    pub stroke_m: f64,
}

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Metrics {
    pub steady_speed_m_s: f64,
    pub braking_time_s: f64,
    pub peak_pressure_pa: f64,
    pub min_pressure_pa: f64,
    pub stopping_distance_m: f64,
    pub speed_fluctuations: u32,
    /// Chamber of the braking peak: 1 (cap end) or 2 (rod end).
    pub peak_chamber: u8,
    /// Time of the braking peak, s.
    pub peak_time_s: f64,
    /// Maximum of p1, p2 over the whole run, Pa.
    pub peak_pressure_run_pa: f64,
    /// `(max − min)/|mean|` of v in the steady window.
    pub steady_speed_variation: f64,
    /// Time above the permissible pressure (null when none was given), s.
    pub time_over_limit_s: Option<f64>,
    /// First time the rod touched an end stop (only possible with end stops modelled), s.
    pub end_contact_time_s: Option<f64>,
    /// Smallest distance between the rod and either end of the stroke over the run, m.
    pub stroke_margin_m: f64,
}

/// Something the user should know about a run that did not fail. Serialised with its kind and
/// numbers (`{"kind": "cavitation", "min_pressure_pa": -6.7e6}`); worded by [`Describe`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// v varied by more than 2 % in the steady window.
    PulseTooShort { variation: f64 },
    /// Pressure fell below the cavitation limit.
    Cavitation { min_pressure_pa: f64 },
    /// The rod had not come to rest by the end of the run.
    NotStopped { end_time_s: f64 },
    /// The rod ran into an end stop: the braking is the stop's, not the valve's.
    EndContact { time_s: f64 },
    /// Paper physics went below the vapour pressure; the same run with realistic physics.
    RealisticPeak {
        ideal_peak_pa: f64,
        realistic_peak_pa: Option<f64>,
    },
}

impl Describe for Warning {
    fn describe(&self, spelling: &dyn Spelling) -> String {
        let realistic = spelling.spell(Setting::Value("physics", "realistic"));
        match self {
            Self::PulseTooShort { variation } => format!(
                "pulse too short for a steady speed: v varies by {:.1} % in the {:.0} ms before the falling edge (limit {:.0} %)",
                variation * 100.0,
                STEADY_WINDOW_S * 1e3,
                STEADY_VARIATION_LIMIT * 100.0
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
            Self::NotStopped { end_time_s } => {
                format!("the rod had not stopped by t = {end_time_s:.3} s (|v| > v_stop near the end)")
            }
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

/// Accumulates the metrics step by step.
#[derive(Debug, Clone)]
pub struct Recorder {
    cfg: MetricsConfig,
    window_start: f64,
    x_window_start: Option<f64>,
    x_off: Option<f64>,
    v_window: (f64, f64),
    peak: (f64, f64, u8),
    peak_run: f64,
    min_after: f64,
    last_moving: Option<f64>,
    sign: i8,
    fluctuations: u32,
    time_over: f64,
    x_last: f64,
    contact: Option<f64>,
    x_range: (f64, f64),
}

impl Recorder {
    pub fn new(cfg: MetricsConfig, y0: &State) -> Self {
        Self {
            cfg,
            window_start: (cfg.t_off - STEADY_WINDOW_S).max(cfg.t_on),
            x_window_start: None,
            x_off: None,
            v_window: (f64::INFINITY, f64::NEG_INFINITY),
            peak: (f64::NEG_INFINITY, cfg.t_off, 2),
            peak_run: y0[P1].max(y0[P2]),
            min_after: f64::INFINITY,
            last_moving: None,
            sign: 0,
            fluctuations: 0,
            time_over: 0.0,
            x_last: y0[X],
            contact: None,
            x_range: (y0[X], y0[X]),
        }
    }

    /// The last instant after the falling edge with `|v| > v_stop`, if any yet.
    pub fn last_moving(&self) -> Option<f64> {
        self.last_moving
    }

    /// Take one accepted step into account. Exact cubic extrema and crossings are computed only
    /// where cheap bounds say they can change a metric.
    pub fn observe(&mut self, s: &Step<N>) {
        let (b1, b2) = (s.bounds(P1), s.bounds(P2));
        self.x_last = s.y1[X];
        let bx = s.bounds(X);
        if bx.0 < self.x_range.0 || bx.1 > self.x_range.1 {
            let x = s.component(X);
            self.x_range = (self.x_range.0.min(x.min().0), self.x_range.1.max(x.max().0));
        }
        if self.contact.is_none() && (s.y1[X] < 0.0 || s.y1[X] > self.cfg.stroke_m) {
            let level = if s.y1[X] < 0.0 {
                0.0
            } else {
                self.cfg.stroke_m
            };
            let (c, n) = s.component(X).crossings(level);
            self.contact = Some(if n > 0 { c[0] } else { s.t1 });
        }
        let t_off = self.cfg.t_off;
        let braking = s.t0 >= t_off;
        let peak_candidate =
            b1.1.max(b2.1) > self.peak_run || (braking && b1.1.max(b2.1) > self.peak.0);
        if peak_candidate {
            let (m1, m2) = (s.component(P1).max(), s.component(P2).max());
            self.peak_run = self.peak_run.max(m1.0).max(m2.0);
            if braking {
                for (m, chamber) in [(m1, 1u8), (m2, 2u8)] {
                    if m.0 > self.peak.0 {
                        self.peak = (m.0, m.1, chamber);
                    }
                }
            }
        }

        if s.t1 > self.window_start && s.t0 < t_off {
            let x = s.component(X);
            if s.t0 <= self.window_start && self.x_window_start.is_none() {
                self.x_window_start = Some(x.eval(self.window_start));
            }
            let (lo, hi) = s
                .component(V)
                .range_within(self.window_start.max(s.t0), t_off.min(s.t1));
            self.v_window = (self.v_window.0.min(lo), self.v_window.1.max(hi));
            if s.t1 >= t_off {
                self.x_off = Some(x.eval(t_off));
            }
        }
        if !braking {
            return;
        }
        // Braking phase (steps never straddle the falling edge: the driver restarts there).
        if b1.0.min(b2.0) < self.min_after {
            self.min_after = self
                .min_after
                .min(s.component(P1).min().0)
                .min(s.component(P2).min().0);
        }

        let vs = self.cfg.stop_speed_m_s;
        let bv = s.bounds(V);
        if bv.1 > vs || bv.0 < -vs {
            let v = s.component(V);
            if s.y1[V].abs() > vs {
                self.last_moving = Some(s.t1);
            } else {
                let (a, na) = v.crossings(vs);
                let (b, nb) = v.crossings(-vs);
                let last = a[..na]
                    .iter()
                    .chain(&b[..nb])
                    .fold(f64::NEG_INFINITY, |m, &t| m.max(t));
                if last.is_finite() {
                    self.last_moving = Some(last);
                }
            }
            let (turns, n) = v.turning_values();
            for &val in &turns[..n] {
                let now = if val > vs {
                    1
                } else if val < -vs {
                    -1
                } else {
                    0
                };
                if now != 0 {
                    if self.sign != 0 && now != self.sign {
                        self.fluctuations += 1;
                    }
                    self.sign = now;
                }
            }
        }
        if let Some(level) = self.cfg.permissible_pressure_pa {
            if b1.1.max(b2.1) > level {
                self.time_over += time_max_above(s, level);
            }
        }
    }

    /// The metrics and warnings of the finished run ending at `t_end`.
    pub fn finish(&self, t_end: f64) -> (Metrics, Vec<Warning>) {
        let cfg = &self.cfg;
        let width = cfg.t_off - self.window_start;
        let steady = match (self.x_window_start, self.x_off) {
            (Some(a), Some(b)) if width > 0.0 => (b - a) / width,
            _ => 0.0,
        };
        let variation = if steady != 0.0 {
            (self.v_window.1 - self.v_window.0) / steady.abs()
        } else {
            f64::INFINITY
        };
        let braking = self.last_moving.map_or(0.0, |t| t - cfg.t_off);
        let mut warnings = Vec::new();
        if variation > STEADY_VARIATION_LIMIT || width < STEADY_WINDOW_S * (1.0 - 1e-9) {
            warnings.push(Warning::PulseTooShort { variation });
        }
        let mut min_after = if self.min_after.is_finite() {
            self.min_after
        } else {
            0.0
        };
        // The pressure states may go below a cavitation floor; the pressures do not.
        if let Some(floor) = cfg.pressure_floor_pa {
            min_after = min_after.max(floor);
        }
        if min_after < CAVITATION_PRESSURE_PA && cfg.pressure_floor_pa.is_none() {
            warnings.push(Warning::Cavitation {
                min_pressure_pa: min_after,
            });
        }
        if let Some(t) = self.contact {
            warnings.push(Warning::EndContact { time_s: t });
        }
        if self.last_moving.is_some_and(|t| t >= t_end) {
            warnings.push(Warning::NotStopped { end_time_s: t_end });
        }
        let metrics = Metrics {
            steady_speed_m_s: steady,
            braking_time_s: braking,
            peak_pressure_pa: if self.peak.0.is_finite() {
                self.peak.0
            } else {
                0.0
            },
            min_pressure_pa: min_after,
            stopping_distance_m: self.x_last - self.x_off.unwrap_or(self.x_last),
            speed_fluctuations: self.fluctuations,
            peak_chamber: self.peak.2,
            peak_time_s: self.peak.1,
            peak_pressure_run_pa: self.peak_run,
            steady_speed_variation: variation,
            time_over_limit_s: cfg.permissible_pressure_pa.map(|_| self.time_over),
            end_contact_time_s: self.contact,
            stroke_margin_m: self.x_range.0.min(cfg.stroke_m - self.x_range.1),
        };
        (metrics, warnings)
    }
}

/// Time within the step where `max(p1, p2) > level`: the measure of the union of the two sets.
fn time_max_above(s: &Step<N>, level: f64) -> f64 {
    let (p1, p2) = (s.component(P1), s.component(P2));
    let (c1, n1) = p1.crossings(level);
    let (c2, n2) = p2.crossings(level);
    let mut edges = [0.0; 8];
    edges[0] = s.t0;
    let mut n = 1;
    for &t in c1[..n1].iter().chain(&c2[..n2]) {
        edges[n] = t;
        n += 1;
    }
    edges[n] = s.t1;
    n += 1;
    edges[..n].sort_by(f64::total_cmp);
    let mut total = 0.0;
    for k in 0..n - 1 {
        let (a, b) = (edges[k], edges[k + 1]);
        let m = 0.5 * (a + b);
        if b > a && p1.eval(m).max(p2.eval(m)) > level {
            total += b - a;
        }
    }
    total
}
