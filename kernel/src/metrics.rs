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
//! | `switch_off_time_s` | time of the falling edge (`pulse_off`, or where a position trigger fired) |
//! | `final_position_m` | x at rest (the end of the run), from the cap end |
//! | `cycle_time_s` | from the rising edge to the stop: `t_off − t_on + braking_time` |
//! | `switch_off_speed_m_s` | v at the falling edge (what a control rule measures) |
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
/// Relative distance of a swing's peak |v| from v_stop within which the braking time counts
/// as ill-conditioned: 0.5 %.
pub const STOP_SPEED_MARGIN: f64 = 0.005;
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
    /// The other candidate braking time when the metric is ill-conditioned: a velocity swing
    /// after the falling edge peaks within [`STOP_SPEED_MARGIN`] of v_stop, so a tiny change of
    /// any input moves the braking time by a swing (`null` otherwise), s.
    pub braking_time_alternative_s: Option<f64>,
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
    /// `(max − min)/|mean|` of v in the steady window (null when the mean is 0: the rod does
    /// not move before the falling edge).
    pub steady_speed_variation: Option<f64>,
    /// Time above the permissible pressure (null when none was given), s.
    pub time_over_limit_s: Option<f64>,
    /// First time the rod touched an end stop (only possible with end stops modelled), s.
    pub end_contact_time_s: Option<f64>,
    /// Smallest distance between the rod and either end of the stroke over the run, m.
    pub stroke_margin_m: f64,
    /// Time of the falling edge of the command, s.
    pub switch_off_time_s: f64,
    /// Rod position at rest, from the cap end, m.
    pub final_position_m: f64,
    /// From the rising edge of the command to the stop (the last instant |v| > v_stop), s.
    pub cycle_time_s: f64,
    /// Rod speed at the falling edge (signed), m/s.
    pub switch_off_speed_m_s: f64,
}

/// Something the user should know about a run that did not fail. Serialised with its kind and
/// numbers (`{"kind": "cavitation", "min_pressure_pa": -6.7e6}`); worded by [`Describe`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// v varied by more than 2 % in the steady window (`None`: the rod had no mean speed
    /// there, so it did not reach one).
    PulseTooShort { variation: Option<f64> },
    /// Pressure fell below the cavitation limit.
    Cavitation { min_pressure_pa: f64 },
    /// The rod had not come to rest by the end of the run.
    NotStopped { end_time_s: f64 },
    /// The rod ran into an end stop: the braking is the stop's, not the valve's.
    EndContact { time_s: f64 },
    /// A swing after the falling edge peaks within [`STOP_SPEED_MARGIN`] of v_stop: the braking
    /// time jumps by a swing for a tiny change of any input.
    BrakingTimeIllConditioned {
        braking_time_s: f64,
        /// The braking time if the swing fell on the other side of v_stop, s.
        alternative_s: f64,
        /// Peak |v| of the swing, m/s.
        swing_peak_m_s: f64,
        stop_speed_m_s: f64,
    },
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
            } => {
                let off = swing_peak_m_s / stop_speed_m_s - 1.0;
                // A swing just above v_stop drops out with a little more stop speed or
                // damping; one just below joins with a little less.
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
    v_off: f64,
    v_window: (f64, f64),
    peak: (f64, f64, u8),
    peak_run: f64,
    min_after: f64,
    lobes: Lobes,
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
            v_off: 0.0,
            v_window: (f64::INFINITY, f64::NEG_INFINITY),
            peak: (f64::NEG_INFINITY, cfg.t_off, 2),
            peak_run: y0[P1].max(y0[P2]),
            min_after: f64::INFINITY,
            lobes: Lobes::default(),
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
        self.lobes.last_moving
    }

    /// Take one accepted step into account. Exact cubic extrema and crossings are computed only
    /// where cheap bounds say they can change a metric.
    pub fn observe(&mut self, s: &Step<N>) {
        let (b1, b2) = (s.bounds(P1), s.bounds(P2));
        self.position(s);
        let t_off = self.cfg.t_off;
        let braking = s.t0 >= t_off;
        self.peaks(s, b1.1.max(b2.1), braking);
        if s.t1 > self.window_start && s.t0 < t_off {
            self.steady_window(s);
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
        self.swings(s);
        if let Some(level) = self.cfg.permissible_pressure_pa {
            if b1.1.max(b2.1) > level {
                self.time_over += time_max_above(s, level);
            }
        }
    }

    /// The rod's position: its range over the run and its first contact with a stroke end.
    fn position(&mut self, s: &Step<N>) {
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
    }

    /// The peaks over the whole run and (`braking`) after the falling edge, with the chamber
    /// and time; `bound` is the step's bound on both pressures.
    fn peaks(&mut self, s: &Step<N>, bound: f64, braking: bool) {
        if !(bound > self.peak_run || (braking && bound > self.peak.0)) {
            return;
        }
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

    /// The steady-speed window before the falling edge: the position where it starts, the
    /// speed's range over it, and the position and speed at the edge.
    fn steady_window(&mut self, s: &Step<N>) {
        let t_off = self.cfg.t_off;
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
            self.v_off = s.component(V).eval(t_off);
        }
    }

    /// The swings of the speed while braking: its lobes above the stop speed (the braking
    /// time) and its sign changes beyond it (the speed fluctuations).
    fn swings(&mut self, s: &Step<N>) {
        let vs = self.cfg.stop_speed_m_s;
        let bv = s.bounds(V);
        let near = vs * (1.0 - STOP_SPEED_MARGIN);
        if !(bv.1 > near || bv.0 < -near) {
            return;
        }
        let v = s.component(V);
        let (ext, ne) = v.extrema();
        let ext = &ext[..ne];
        self.lobes.observe(&v, ext, bv, vs, near);
        let turns = std::iter::once(s.y0[V])
            .chain(ext.iter().map(|e| e.1))
            .chain(std::iter::once(s.y1[V]));
        for val in turns {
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

    /// The metrics and warnings of the finished run ending at `t_end`.
    pub fn finish(&self, t_end: f64) -> (Metrics, Vec<Warning>) {
        let cfg = &self.cfg;
        let width = cfg.t_off - self.window_start;
        let steady = match (self.x_window_start, self.x_off) {
            (Some(a), Some(b)) if width > 0.0 => (b - a) / width,
            _ => 0.0,
        };
        // A relative variation that overflows (a mean speed of 1e-300 m/s) is no mean speed.
        let variation = Some((self.v_window.1 - self.v_window.0) / steady.abs())
            .filter(|v| v.is_finite() && steady != 0.0);
        let braking = self.lobes.last_moving.map_or(0.0, |t| t - cfg.t_off);
        let ill = self.lobes.ill_conditioned(cfg.stop_speed_m_s, cfg.t_off);
        let mut warnings = Vec::new();
        if variation.is_none_or(|v| v > STEADY_VARIATION_LIMIT)
            || width < STEADY_WINDOW_S * (1.0 - 1e-9)
        {
            warnings.push(Warning::PulseTooShort { variation });
        }
        let mut min_after = if self.min_after.is_finite() {
            self.min_after
        } else {
            0.0
        };
        // The pressure states may go below a cavitation floor; the pressures do not
        // (p = max(ψ, p_f) under either model, so the floor bounds each extremum alike).
        let floor = cfg.pressure_floor_pa.unwrap_or(f64::NEG_INFINITY);
        min_after = min_after.max(floor);
        let peak = if self.peak.0.is_finite() {
            self.peak.0
        } else {
            0.0
        }
        .max(floor);
        if min_after < CAVITATION_PRESSURE_PA && cfg.pressure_floor_pa.is_none() {
            warnings.push(Warning::Cavitation {
                min_pressure_pa: min_after,
            });
        }
        if let Some(t) = self.contact {
            warnings.push(Warning::EndContact { time_s: t });
        }
        if self.lobes.last_moving.is_some_and(|t| t >= t_end) {
            warnings.push(Warning::NotStopped { end_time_s: t_end });
        }
        if let Some(w) = ill {
            warnings.push(Warning::BrakingTimeIllConditioned {
                braking_time_s: braking,
                alternative_s: w.alternative_s,
                swing_peak_m_s: w.swing_peak_m_s,
                stop_speed_m_s: cfg.stop_speed_m_s,
            });
        }
        let metrics = Metrics {
            steady_speed_m_s: steady,
            braking_time_s: braking,
            braking_time_alternative_s: ill.map(|w| w.alternative_s),
            peak_pressure_pa: peak,
            min_pressure_pa: min_after,
            stopping_distance_m: self.x_last - self.x_off.unwrap_or(self.x_last),
            speed_fluctuations: self.fluctuations,
            peak_chamber: self.peak.2,
            peak_time_s: self.peak.1,
            peak_pressure_run_pa: self.peak_run.max(floor),
            steady_speed_variation: variation,
            time_over_limit_s: cfg.permissible_pressure_pa.map(|_| self.time_over),
            end_contact_time_s: self.contact,
            stroke_margin_m: self.x_range.0.min(cfg.stroke_m - self.x_range.1),
            switch_off_time_s: cfg.t_off,
            final_position_m: self.x_last,
            cycle_time_s: cfg.t_off - cfg.t_on + braking,
            switch_off_speed_m_s: self.v_off,
        };
        (metrics, warnings)
    }
}

/// The lobes of |v| above v_stop after the falling edge, tracked step by step: the braking time
/// is the end of the last one, and a lobe (or a swing below) whose peak is within
/// [`STOP_SPEED_MARGIN`] of v_stop makes it ill-conditioned.
#[derive(Debug, Clone, Copy, Default)]
struct Lobes {
    /// |v| > v_stop at the end of the last step seen.
    above: bool,
    /// The last instant with |v| > v_stop.
    last_moving: Option<f64>,
    /// Peak |v| of the current or last lobe.
    peak: f64,
    /// End of the lobe before the current or last one.
    previous_end: Option<f64>,
    /// The latest swing below v_stop but within the margin after the last lobe: (time, peak).
    near_below: Option<(f64, f64)>,
    /// Any lobe seen yet.
    any: bool,
}

/// An ill-conditioned braking time: the other candidate and the swing that decides.
#[derive(Debug, Clone, Copy)]
struct IllConditioned {
    alternative_s: f64,
    swing_peak_m_s: f64,
}

impl Lobes {
    fn start_lobe(&mut self, t: f64) {
        self.previous_end = self.last_moving.filter(|_| self.any);
        self.any = true;
        self.above = true;
        self.peak = 0.0;
        self.near_below = None;
        self.last_moving = Some(t);
    }

    fn end_lobe(&mut self, t: f64) {
        self.above = false;
        self.last_moving = Some(t);
    }

    /// Take the velocity cubic of one braking step into account, with its interior extrema
    /// `ext` and cheap bounds `bounds` (`near` = v_stop·(1 − margin)).
    fn observe(
        &mut self,
        v: &crate::solver::Cubic,
        ext: &[(f64, f64)],
        bounds: (f64, f64),
        vs: f64,
        near: f64,
    ) {
        let (t0, t1) = (v.t0(), v.t1());
        if (bounds.0 > vs || bounds.1 < -vs) && self.above {
            // Above v_stop on one side throughout: the lobe goes on (most braking steps).
            let ends = v.eval(t0).abs().max(v.eval(t1).abs());
            self.peak = ext
                .iter()
                .fold(self.peak.max(ends), |m, e| m.max(e.1.abs()));
            self.last_moving = Some(t1);
            return;
        }
        // Cut the step where |v| crosses v_stop; between cuts the side is constant.
        let mut cuts = [0.0; 8];
        cuts[0] = t0;
        let mut n = 1;
        for level in [vs, -vs] {
            if level <= bounds.0 || level >= bounds.1 {
                continue;
            }
            let (c, m) = v.crossings(level);
            for &t in &c[..m] {
                cuts[n] = t;
                n += 1;
            }
        }
        cuts[n] = t1;
        n += 1;
        cuts[1..n - 1].sort_by(f64::total_cmp);
        for k in 0..n - 1 {
            let (a, b) = (cuts[k], cuts[k + 1]);
            if b <= a && n > 2 {
                continue;
            }
            let above = v.eval(0.5 * (a + b)).abs() > vs;
            if above && !self.above {
                self.start_lobe(a);
            } else if !above && self.above {
                self.end_lobe(a);
            }
            if above {
                self.peak = self.peak.max(v.eval(a).abs()).max(v.eval(b).abs());
                self.last_moving = Some(b);
            }
            for &(te, ve) in ext {
                if te >= a && te <= b {
                    let m = ve.abs();
                    if above {
                        self.peak = self.peak.max(m);
                    } else if m >= near && m <= vs {
                        self.near_below = Some((te, m));
                    }
                }
            }
        }
    }

    /// The alternative braking time when the decision hangs on one swing near v_stop: a swing
    /// below v_stop after the last lobe (it would extend the braking to its peak), or a last
    /// lobe that only just exceeds v_stop (without it the braking ends with the lobe before).
    fn ill_conditioned(&self, vs: f64, t_off: f64) -> Option<IllConditioned> {
        let below = self.near_below;
        let above = (self.any && !self.above && self.peak <= vs * (1.0 + STOP_SPEED_MARGIN))
            .then(|| (self.previous_end.unwrap_or(t_off), self.peak));
        let pick = match (below, above) {
            (Some(b), Some(a)) => Some(if (vs - b.1) <= (a.1 - vs) { b } else { a }),
            (b, a) => b.or(a),
        };
        pick.map(|(t, m)| IllConditioned {
            alternative_s: t - t_off,
            swing_peak_m_s: m,
        })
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
