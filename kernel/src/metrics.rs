//! Braking metrics of SPEC §2, taken online from the dense output of every accepted step.
//!
//! | metric | definition |
//! |---|---|
//! | `steady_speed_m_s` | mean of v over the 20 ms before the falling edge: `(x(t_off) − x(t_off − 20 ms)) / 20 ms` |
//! | `braking_time_s` | from the falling edge to the last instant `|v| > v_stop` |
//! | `settling_time_s` | from the falling edge to the last instant the rod is farther than the settle band from where it comes to rest (`settle_band_m`: `settle_band`, default a tenth of the positioning tolerance) |
//! | `peak_pressure_pa` | max of p1, p2 from the falling edge on (and over the whole run) |
//! | `min_pressure_pa` | min of p1, p2 from the falling edge on |
//! | `stopping_distance_m` | x at rest − x at the falling edge |
//! | `speed_fluctuations` | sign changes of v during braking, with hysteresis ±v_stop |
//! | `time_over_limit_s` | time max(p1, p2) exceeds the permissible pressure, from the falling edge on |
//! | `switch_off_time_s` | time of the falling edge (`pulse_off`, or where a position trigger fired) |
//! | `final_position_m` | x at rest (the end of the run), from the cap end |
//! | `cycle_time_s` | from the rising edge to the stop: `t_off − t_on + braking_time` |
//! | `switch_off_speed_m_s` | v at the falling edge (what a control rule measures) |
//! | `required_flow_m3_s` | the flow the valve feeds the driving chamber at the steady speed: `S_in·|v|` |
//! | `chamber_1`, `chamber_2` | per chamber: the level at the falling edge, the braking peak and its rise above that level (its time), the cycle's highest pressure (its time), the stall level, and where the chamber's highest pressure comes from ([`ChamberPeaks`]) |
//! | `rating_pressure_pa` | the pressure a rating must cover: the highest of both chambers' cycle peaks and stall levels, with its chamber and source |
//!
//! **What a rating needs.** `peak_pressure_pa` is the braking peak (SPEC §2): the highest
//! pressure from the falling edge on. In retract, and wherever the braking adds little, that
//! maximum is the driving pressure the chamber already had at the falling edge (the rod-end
//! pressure `ps − (S2·v/k)²`), not a braking peak; the chamber that the braking compresses has
//! its own rise. And a cylinder sees more than the braking: the acceleration, meter-out
//! intensification, and at every stall and end of stroke the supply pressure in the chamber the
//! valve feeds (the pump's relief setting). So each chamber reports the level at the falling
//! edge, the rise the braking adds above it, its highest pressure over the whole cycle and its
//! stall level, and says which of them is its peak ([`PeakSource`]); the rating pressure is the
//! highest of them over both chambers. A rise within `DRIVING_RISE_FRACTION` of the supply
//! pressure counts as none (the peak is the driving pressure).
//!
//! **What the braking time measures.** The velocity threshold is crossed for the last time
//! long after the rod has stopped in any sense that matters for positioning: the mass rings on
//! the trapped oil at tens of Hz, and the last few swings above 1 mm/s move it by a few µm. How
//! long that ringing stays above v_stop is set by the damping, that is by the friction
//! parameters, which are the least known inputs; the peak barely moves with them. The settling
//! time asks what a positioning task asks: when does the rod stay within a band around where it
//! comes to rest.
//!
//! Extrema and crossings are exact for the cubic Hermite interpolant of each step
//! ([`crate::solver::Cubic`]), so nothing is missed between step points. No trajectory is kept
//! but the position's cubic of each braking step (for the settling time, whose band is around a
//! rest position known only at the end).

use crate::model::actuator::{State, N, P1, P2, V, X};
use crate::params::VAPOUR_PRESSURE_PA;
use crate::solver::Step;

mod warning;
pub use warning::{chamber_name, litres_per_minute, Warning};

/// Length of the steady-speed window before the falling edge, s.
pub(crate) const STEADY_WINDOW_S: f64 = 0.020;
/// Relative variation of v in the window above which the pulse counts as too short.
pub(crate) const STEADY_VARIATION_LIMIT: f64 = 0.02;
/// Relative distance of a swing's peak |v| from v_stop within which the braking time counts
/// as ill-conditioned: 0.5 %.
pub const STOP_SPEED_MARGIN: f64 = 0.005;
/// Gauge pressure below which a real liquid would cavitate, Pa: the oil's vapour pressure.
pub const CAVITATION_PRESSURE_PA: f64 = VAPOUR_PRESSURE_PA;
/// A pressure rise above the level at the falling edge smaller than this fraction of the supply
/// pressure is no rise: the chamber's peak is the driving pressure it already had (1 %: the
/// level an engineer reads off a gauge).
pub(crate) const DRIVING_RISE_FRACTION: f64 = 0.01;
/// The rod counts as flow-limited by the pump when the required flow reaches this fraction of
/// the pump's flow (the smooth limit of the model bends over the last half per cent).
pub(crate) const FLOW_LIMITED_FRACTION: f64 = 0.98;
/// Stick-slip: the rod sticks when its speed falls below this fraction of the highest speed of
/// the on-phase, and slips again when it rises above [`SLIP_FRACTION`] of it.
pub(crate) const STICK_FRACTION: f64 = 0.1;
/// See [`STICK_FRACTION`].
pub(crate) const SLIP_FRACTION: f64 = 0.5;
/// Speeds below this multiple of v_stop are no slip (a creeping rod does not stick-slip).
pub(crate) const SLIP_MIN_STOP_SPEEDS: f64 = 10.0;
/// A line is lumped while a pressure wave's round trip in it is shorter than this fraction of
/// the braking peak's rise time: once the round trip reaches the rise, the wave has not crossed
/// the line and come back before the peak, and the line's oil is no longer compressed as one
/// volume (2 m of hose at about 700 m/s against a 3 ms rise is past it: 5.7 ms).
pub(crate) const LUMPED_LINE_FRACTION: f64 = 1.0;
/// Braking steps the recorder reserves room for at once (their position cubics).
const BRAKING_STEPS_RESERVED: usize = 1024;
/// The positioning tolerance a settle band defaults to a tenth of, m (±0.5 mm: `advisor
/// control`'s default).
pub const DEFAULT_POSITIONING_TOLERANCE_M: f64 = 0.5e-3;
/// The settle band as a fraction of the positioning tolerance.
pub const SETTLE_BAND_FRACTION: f64 = 0.1;
/// The settle band when none is given, m.
pub const DEFAULT_SETTLE_BAND_M: f64 = SETTLE_BAND_FRACTION * DEFAULT_POSITIONING_TOLERANCE_M;

/// What the recorder needs to know about the scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MetricsConfig {
    /// Rising edge of the command pulse, s.
    pub t_on: f64,
    /// Falling edge of the command pulse (the switch-off), s.
    pub t_off: f64,
    /// v_stop, the braking time's threshold, m/s.
    pub stop_speed_m_s: f64,
    /// The pressure limit for `time_over_limit_s` (`None`: no limit), Pa.
    pub permissible_pressure_pa: Option<f64>,
    /// Cavitation floor (the pressure states may go below it, the pressures do not), Pa.
    pub pressure_floor_pa: Option<f64>,
    /// Stroke L, m (contact with an end is recorded).
    pub stroke_m: f64,
    /// Supply pressure ps, Pa: the stall level of the chamber the valve feeds.
    pub supply_pa: f64,
    /// Tank pressure pr, Pa: the stall level of the other chamber.
    pub tank_pa: f64,
    /// The chamber the valve feeds while the command is on: 1 extending, 2 retracting.
    pub meter_in: u8,
    /// Its piston area, m² (the required flow is this area times the steady speed).
    pub meter_in_area_m2: f64,
    /// The pump's flow, m³/s (`None`: as much as the valve draws).
    pub pump_flow_m3_s: Option<f64>,
    /// Half-width of the band around the rest position the settling time waits for, m.
    pub settle_band_m: f64,
    /// Lines A and B: their length, m, and a pressure wave's round trip in them, s (`None`
    /// without a line).
    pub lines: [Option<(f64, f64)>; 2],
}

/// Where a chamber's highest pressure comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PeakSource {
    /// The braking compresses the chamber above its level at the falling edge.
    #[default]
    Braking,
    /// The chamber's driving pressure (the level it had at the falling edge): no braking rise.
    Driving,
    /// The on-phase before the falling edge, above the falling-edge level: the acceleration (or
    /// meter-out intensification while it lasts).
    Acceleration,
    /// The supply pressure the chamber the valve feeds sees at every stall and end of stroke.
    Stall,
}

impl PeakSource {
    /// The source in words: `braking overpressure`, `the driving pressure at the falling edge`.
    pub fn text(self) -> &'static str {
        match self {
            Self::Braking => "braking overpressure",
            Self::Driving => "the driving pressure at the falling edge",
            Self::Acceleration => "acceleration",
            Self::Stall => "the supply pressure at a stall",
        }
    }
}

/// The pressures of one chamber a rating needs (module docs), Pa and s.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ChamberPeaks {
    /// Pressure at the falling edge, Pa.
    pub falling_edge_pressure_pa: f64,
    /// Highest pressure from the falling edge on, Pa.
    pub braking_peak_pa: f64,
    /// Its time, s.
    pub braking_peak_time_s: f64,
    /// The braking's rise above the falling-edge level, `braking_peak − falling_edge` (≥ 0), Pa.
    pub braking_overpressure_pa: f64,
    /// Highest pressure over the whole run (acceleration, motion, braking), Pa.
    pub cycle_peak_pa: f64,
    /// Its time, s.
    pub cycle_peak_time_s: f64,
    /// The level at a stall: the supply pressure for the chamber the valve feeds, the tank
    /// pressure for the other, Pa.
    pub stall_pressure_pa: f64,
    /// Which of them is the chamber's highest pressure.
    pub peak_source: PeakSource,
}

impl ChamberPeaks {
    /// The chamber's highest pressure: its cycle peak or its stall level, Pa.
    pub fn highest_pa(&self) -> f64 {
        self.cycle_peak_pa.max(self.stall_pressure_pa)
    }
}

/// The metrics of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Metrics {
    /// The rod's mean speed in the steady window before the falling edge (unsigned), m/s.
    pub steady_speed_m_s: f64,
    /// From the falling edge until the speed stays below v_stop, s.
    pub braking_time_s: f64,
    /// The other candidate braking time when the metric is ill-conditioned: a velocity swing
    /// after the falling edge peaks within [`STOP_SPEED_MARGIN`] of v_stop, so a tiny change of
    /// any input moves the braking time by a swing (`null` otherwise), s.
    pub braking_time_alternative_s: Option<f64>,
    /// The braking peak: the highest chamber pressure after the falling edge, Pa.
    pub peak_pressure_pa: f64,
    /// The lowest chamber pressure (gauge; below the vapour pressure is the `cavitation` warning), Pa.
    pub min_pressure_pa: f64,
    /// Travel from the falling edge to rest, m.
    pub stopping_distance_m: f64,
    /// Sign changes of the speed during braking, counting only swings above the threshold (SPEC §4).
    pub speed_fluctuations: u32,
    /// From the falling edge to the last instant the rod is farther than `settle_band_m` from
    /// its rest position, s (0 when it never leaves the band after the edge).
    pub settling_time_s: f64,
    /// The settle band's half-width, m.
    pub settle_band_m: f64,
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
    /// Whether the braking peak is a braking rise or the driving pressure at the falling edge.
    pub peak_source: PeakSource,
    /// The pressure a rating must cover: the highest cycle peak or stall level of either
    /// chamber, Pa (what the pmax checks of the optimizer and control compare with).
    pub rating_pressure_pa: f64,
    /// Its chamber: 1 (cap end) or 2 (rod end).
    pub rating_chamber: u8,
    /// Where it comes from.
    pub rating_source: PeakSource,
    /// Cap-end chamber.
    pub chamber_1: ChamberPeaks,
    /// Rod-end chamber.
    pub chamber_2: ChamberPeaks,
    /// The flow the valve feeds the driving chamber at the steady speed, `S_in·|v|`, m³/s.
    pub required_flow_m3_s: f64,
}

impl Metrics {
    /// The chamber the braking compresses (the larger braking overpressure) and its braking
    /// peak, Pa: the trapped oil's peak, which the braking position and the line volume move,
    /// where the run's peak may be a driving pressure.
    pub fn braking_rise(&self) -> (u8, f64) {
        if self.chamber_1.braking_overpressure_pa > self.chamber_2.braking_overpressure_pa {
            (1, self.chamber_1.braking_peak_pa)
        } else {
            (2, self.chamber_2.braking_peak_pa)
        }
    }

    /// The peaks of chamber `k` (1 or 2).
    pub fn chamber(&self, k: u8) -> &ChamberPeaks {
        if k == 1 {
            &self.chamber_1
        } else {
            &self.chamber_2
        }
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
    /// Per chamber: the highest pressure state over the run and its time.
    run_peak: [(f64, f64); 2],
    /// Per chamber: the highest pressure state from the falling edge on and its time.
    brake_peak: [(f64, f64); 2],
    /// Per chamber: the pressure state at the falling edge.
    p_off: [f64; 2],
    /// Highest pressure state of the chamber the valve feeds in the steady window.
    feed_window_max: f64,
    min_after: f64,
    /// The position's cubic of every braking step and its cheap bounds (`Step::bounds`), for
    /// the settling time.
    braking_x: Vec<(crate::solver::Cubic, (f64, f64))>,
    lobes: Lobes,
    sticks: Sticks,
    sign: i8,
    fluctuations: u32,
    time_over: f64,
    x_last: f64,
    contact: Option<f64>,
    x_range: (f64, f64),
}

/// The on-phase's sticks (module constants [`STICK_FRACTION`], [`SLIP_FRACTION`]): the speed
/// along the motion falls below a tenth of its highest, then rises above half of it, again and
/// again.
#[derive(Debug, Clone, Copy, Default)]
struct Sticks {
    /// Highest speed along the motion so far, m/s.
    top: f64,
    slipping: bool,
    count: u32,
    /// The last two sticks' times.
    last: Option<f64>,
    previous: Option<f64>,
}

impl Sticks {
    /// Take one turn of the speed along the motion (`u`, at `t`) into account.
    fn turn(&mut self, t: f64, u: f64, min_slip: f64) {
        self.top = self.top.max(u);
        if self.top < min_slip {
            return;
        }
        if !self.slipping && u > SLIP_FRACTION * self.top {
            self.slipping = true;
        } else if self.slipping && u < STICK_FRACTION * self.top {
            self.slipping = false;
            self.count += 1;
            self.previous = self.last;
            self.last = Some(t);
        }
    }

    /// A limit cycle: at least two sticks, the last one no longer before the falling edge than
    /// one and a half of the interval before it (the cycle goes on up to the edge; a start-up
    /// ringing that died away does not).
    fn limit_cycle(&self, t_off: f64) -> bool {
        match (self.previous, self.last) {
            (Some(a), Some(b)) => self.count >= 2 && t_off - b <= 1.5 * (b - a),
            _ => false,
        }
    }
}

impl Recorder {
    /// A recorder for a run starting from state `y0`.
    pub fn new(cfg: MetricsConfig, y0: &State) -> Self {
        Self {
            cfg,
            window_start: (cfg.t_off - STEADY_WINDOW_S).max(cfg.t_on),
            x_window_start: None,
            x_off: None,
            v_off: 0.0,
            v_window: (f64::INFINITY, f64::NEG_INFINITY),
            run_peak: [(y0[P1], 0.0), (y0[P2], 0.0)],
            brake_peak: [(f64::NEG_INFINITY, cfg.t_off); 2],
            p_off: [y0[P1], y0[P2]],
            feed_window_max: f64::NEG_INFINITY,
            min_after: f64::INFINITY,
            braking_x: Vec::new(),
            lobes: Lobes::default(),
            sticks: Sticks::default(),
            sign: 0,
            fluctuations: 0,
            time_over: 0.0,
            x_last: y0[X],
            contact: None,
            x_range: (y0[X], y0[X]),
        }
    }

    /// The last instant after the falling edge with `|v| > v_stop`, if any yet.
    pub(crate) fn last_moving(&self) -> Option<f64> {
        self.lobes.last_moving
    }

    /// Take one accepted step into account. Exact cubic extrema and crossings are computed only
    /// where cheap bounds say they can change a metric.
    pub fn observe(&mut self, s: &Step<N>) {
        let (b1, b2) = (s.bounds(P1), s.bounds(P2));
        let bx = self.position(s);
        let t_off = self.cfg.t_off;
        let braking = s.t0 >= t_off;
        self.peaks(s, [b1.1, b2.1], braking);
        if s.t1 > self.window_start && s.t0 < t_off {
            self.steady_window(s);
        }
        if !braking {
            if s.t0 >= self.cfg.t_on {
                self.observe_sticks(s);
            }
            return;
        }
        // Braking phase (steps never straddle the falling edge: the driver restarts there).
        if self.braking_x.is_empty() {
            // A braking phase takes about a thousand steps: one allocation for most runs.
            self.braking_x.reserve(BRAKING_STEPS_RESERVED);
        }
        self.braking_x.push((s.component(X), bx));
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

    /// The rod's position: its range over the run and its first contact with a stroke end;
    /// returns the step's cheap bounds on it.
    fn position(&mut self, s: &Step<N>) -> (f64, f64) {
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
        bx
    }

    /// Per chamber, the peaks over the whole run and (`braking`) after the falling edge, with
    /// their times; `bounds` are the step's upper bounds on the two pressures.
    fn peaks(&mut self, s: &Step<N>, bounds: [f64; 2], braking: bool) {
        for (k, (i, bound)) in [(P1, bounds[0]), (P2, bounds[1])].into_iter().enumerate() {
            if !(bound > self.run_peak[k].0 || (braking && bound > self.brake_peak[k].0)) {
                continue;
            }
            let (m, tm) = s.component(i).max();
            if m > self.run_peak[k].0 {
                self.run_peak[k] = (m, tm);
            }
            if braking && m > self.brake_peak[k].0 {
                self.brake_peak[k] = (m, tm);
            }
        }
    }

    /// The steady-speed window before the falling edge: the position where it starts, the
    /// speed's range over it, the feeding chamber's highest pressure over it, and the position,
    /// speed and pressures at the edge.
    fn steady_window(&mut self, s: &Step<N>) {
        let t_off = self.cfg.t_off;
        let x = s.component(X);
        if s.t0 <= self.window_start && self.x_window_start.is_none() {
            self.x_window_start = Some(x.eval(self.window_start));
        }
        let (a, b) = (self.window_start.max(s.t0), t_off.min(s.t1));
        let (lo, hi) = s.component(V).range_within(a, b);
        self.v_window = (self.v_window.0.min(lo), self.v_window.1.max(hi));
        let feed = if self.cfg.meter_in == 1 { P1 } else { P2 };
        self.feed_window_max = self
            .feed_window_max
            .max(s.component(feed).range_within(a, b).1);
        if s.t1 >= t_off {
            self.x_off = Some(x.eval(t_off));
            self.v_off = s.component(V).eval(t_off);
            self.p_off = [s.component(P1).eval(t_off), s.component(P2).eval(t_off)];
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

    /// The on-phase's sticks and slips: the turns of the speed along the motion (signed by the
    /// direction the valve drives), exact on the step's cubic.
    fn observe_sticks(&mut self, s: &Step<N>) {
        let sense = if self.cfg.meter_in == 1 { 1.0 } else { -1.0 };
        // Cheap bounds first: a step of steady motion can neither set a new top, nor slip, nor
        // stick.
        let (a, b) = s.bounds(V);
        let (lo, hi) = if sense > 0.0 { (a, b) } else { (-b, -a) };
        let st = &self.sticks;
        let quiet = hi <= st.top
            && if st.slipping {
                lo >= STICK_FRACTION * st.top
            } else {
                hi <= SLIP_FRACTION * st.top
            };
        if quiet && st.top >= SLIP_MIN_STOP_SPEEDS * self.cfg.stop_speed_m_s {
            return;
        }
        let v = s.component(V);
        let (ext, ne) = v.extrema();
        let min_slip = SLIP_MIN_STOP_SPEEDS * self.cfg.stop_speed_m_s;
        let turns = std::iter::once((s.t0, s.y0[V]))
            .chain(ext[..ne].iter().copied())
            .chain(std::iter::once((s.t1, s.y1[V])));
        for (t, val) in turns {
            self.sticks.turn(t, sense * val, min_slip);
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
        let mut warnings: Vec<Warning> =
            self.motion_warning(variation, width).into_iter().collect();
        let mut min_after = if self.min_after.is_finite() {
            self.min_after
        } else {
            0.0
        };
        // The pressure states may go below a cavitation floor; the pressures do not
        // (p = max(ψ, p_f) under either model, so the floor bounds each extremum alike).
        let floor = cfg.pressure_floor_pa.unwrap_or(f64::NEG_INFINITY);
        min_after = min_after.max(floor);
        let chambers = [self.chamber_peaks(0, floor), self.chamber_peaks(1, floor)];
        // The braking peak: chamber 2 unless chamber 1's is higher (the rating's alike).
        let braking_chamber = higher(chambers[0].braking_peak_pa, chambers[1].braking_peak_pa);
        let bc = &chambers[braking_chamber];
        let peak = bc.braking_peak_pa;
        let peak_source = if bc.braking_overpressure_pa > self.rise_floor() {
            PeakSource::Braking
        } else {
            PeakSource::Driving
        };
        let rating_chamber = higher(chambers[0].highest_pa(), chambers[1].highest_pa());
        let rc = &chambers[rating_chamber];
        self.supply_warnings(&chambers, steady, floor, &mut warnings);
        self.end_warnings(t_end, min_after, braking, ill, &mut warnings);
        let metrics = Metrics {
            steady_speed_m_s: steady,
            braking_time_s: braking,
            braking_time_alternative_s: ill.map(|w| w.alternative_s),
            peak_pressure_pa: peak,
            min_pressure_pa: min_after,
            stopping_distance_m: self.x_last - self.x_off.unwrap_or(self.x_last),
            speed_fluctuations: self.fluctuations,
            settling_time_s: self.settling_time(),
            settle_band_m: cfg.settle_band_m,
            peak_chamber: braking_chamber as u8 + 1,
            peak_time_s: bc.braking_peak_time_s,
            peak_pressure_run_pa: chambers[0].cycle_peak_pa.max(chambers[1].cycle_peak_pa),
            steady_speed_variation: variation,
            time_over_limit_s: cfg.permissible_pressure_pa.map(|_| self.time_over),
            end_contact_time_s: self.contact,
            stroke_margin_m: self.x_range.0.min(cfg.stroke_m - self.x_range.1),
            switch_off_time_s: cfg.t_off,
            final_position_m: self.x_last,
            cycle_time_s: cfg.t_off - cfg.t_on + braking,
            switch_off_speed_m_s: self.v_off,
            peak_source,
            rating_pressure_pa: rc.highest_pa(),
            rating_chamber: rating_chamber as u8 + 1,
            rating_source: rc.peak_source,
            chamber_1: chambers[0],
            chamber_2: chambers[1],
            required_flow_m3_s: cfg.meter_in_area_m2 * steady.abs(),
        };
        (metrics, warnings)
    }

    /// The warnings of what the supply and the lines do: a flow-limited pump, pressure waves in
    /// a line, an overrunning load (`floor` bounds the pressures below).
    fn supply_warnings(
        &self,
        chambers: &[ChamberPeaks; 2],
        steady: f64,
        floor: f64,
        warnings: &mut Vec<Warning>,
    ) {
        let cfg = &self.cfg;
        let required_flow = cfg.meter_in_area_m2 * steady.abs();
        if let Some(q) = cfg.pump_flow_m3_s {
            if required_flow >= FLOW_LIMITED_FRACTION * q {
                warnings.push(Warning::FlowLimited {
                    required_flow_m3_s: required_flow,
                    pump_flow_m3_s: q,
                    steady_speed_m_s: steady,
                });
            }
        }
        for (k, line) in cfg.lines.iter().enumerate() {
            let c = &chambers[k];
            if let Some((length_m, trip)) = *line {
                let rise = c.braking_peak_time_s - cfg.t_off;
                if c.braking_overpressure_pa > self.rise_floor()
                    && trip >= LUMPED_LINE_FRACTION * rise
                {
                    warnings.push(Warning::LineWaves {
                        line: k as u8 + 1,
                        length_m,
                        round_trip_s: trip,
                        rise_time_s: rise,
                    });
                }
            }
        }
        let feed_max = self.feed_window_max.max(floor);
        if self.feed_window_max.is_finite() && steady != 0.0 && feed_max < cfg.tank_pa {
            warnings.push(Warning::OverrunningLoad {
                chamber: cfg.meter_in,
                max_pressure_pa: feed_max,
            });
        }
    }

    /// The warnings of the braking's end: cavitation (under the ideal liquid), an end stop hit,
    /// a rod not at rest by `t_end`, an ill-conditioned braking time.
    fn end_warnings(
        &self,
        t_end: f64,
        min_after: f64,
        braking: f64,
        ill: Option<IllConditioned>,
        warnings: &mut Vec<Warning>,
    ) {
        let cfg = &self.cfg;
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
    }

    /// The on-phase's warning, if any: a stick-slip limit cycle, else no steady speed over the
    /// window of `width` (its speed's relative `variation`).
    fn motion_warning(&self, variation: Option<f64>, width: f64) -> Option<Warning> {
        if self.sticks.limit_cycle(self.cfg.t_off) {
            Some(Warning::StickSlip {
                min_speed_m_s: self.v_window.0,
                max_speed_m_s: self.v_window.1,
                sticks: self.sticks.count,
            })
        } else if variation.is_none_or(|v| v > STEADY_VARIATION_LIMIT)
            || width < STEADY_WINDOW_S * (1.0 - 1e-9)
        {
            Some(Warning::PulseTooShort { variation })
        } else {
            None
        }
    }

    /// From the falling edge to the last instant the rod is outside the settle band around its
    /// rest position (the position at the end of the run): the braking steps backwards, the
    /// last crossing out of the band on the first one that leaves it.
    fn settling_time(&self) -> f64 {
        let (rest, band) = (self.x_last, self.cfg.settle_band_m);
        let (lo, hi) = (rest - band, rest + band);
        for (c, (ca, cb)) in self.braking_x.iter().rev() {
            if *ca >= lo && *cb <= hi {
                continue;
            }
            let (a, b) = c.range_within(c.t0(), c.t1());
            if a >= lo && b <= hi {
                continue;
            }
            let last = [lo, hi]
                .into_iter()
                .flat_map(|level| {
                    let (t, n) = c.crossings(level);
                    t.into_iter().take(n)
                })
                .fold(f64::NEG_INFINITY, f64::max);
            let out_at_end = !(lo..=hi).contains(&c.eval(c.t1()));
            let t = if last.is_finite() && !out_at_end {
                last
            } else {
                c.t1()
            };
            return (t - self.cfg.t_off).max(0.0);
        }
        0.0
    }

    /// A rise smaller than this is no rise ([`DRIVING_RISE_FRACTION`] of the supply), Pa.
    fn rise_floor(&self) -> f64 {
        DRIVING_RISE_FRACTION * self.cfg.supply_pa
    }

    /// The peaks of chamber `k` (0: cap end) with pressures bounded below by `floor` (the
    /// pressure states may go below a cavitation floor, the pressures do not).
    fn chamber_peaks(&self, k: usize, floor: f64) -> ChamberPeaks {
        let cfg = &self.cfg;
        let edge = self.p_off[k].max(floor);
        let (brake, brake_t) = match self.brake_peak[k] {
            (p, t) if p.is_finite() => (p.max(floor), t),
            _ => (edge, cfg.t_off),
        };
        let (cycle, cycle_t) = (self.run_peak[k].0.max(floor), self.run_peak[k].1);
        let stall = if usize::from(cfg.meter_in) == k + 1 {
            cfg.supply_pa
        } else {
            cfg.tank_pa
        };
        let rise = self.rise_floor();
        let peak_source = if stall >= cycle {
            PeakSource::Stall
        } else if brake >= cycle {
            if brake - edge > rise {
                PeakSource::Braking
            } else {
                PeakSource::Driving
            }
        } else if cycle - edge > rise {
            PeakSource::Acceleration
        } else {
            PeakSource::Driving
        };
        ChamberPeaks {
            falling_edge_pressure_pa: edge,
            braking_peak_pa: brake,
            braking_peak_time_s: brake_t,
            braking_overpressure_pa: (brake - edge).max(0.0),
            cycle_peak_pa: cycle,
            cycle_peak_time_s: cycle_t,
            stall_pressure_pa: stall,
            peak_source,
        }
    }
}

/// Which of two chambers' values is the higher: 0 when the first is, else 1 (ties go to the
/// rod end, chamber 2).
fn higher(first: f64, second: f64) -> usize {
    if first > second {
        0
    } else {
        1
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
