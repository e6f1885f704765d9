//! One simulation of the pulse scenario (SPEC §2): build the spool phases, integrate the
//! actuator phase by phase with the problem's method (RODAS4 by default; restarting at every command edge and ramp end), watch
//! for the stroke ends, and take the braking metrics from the dense output.
//!
//! The run lasts to `t_off + 0.4 s` (or `end_time`) and is extended in 0.4 s chunks while the
//! rod still moved (|v| > v_stop) in the last [`SETTLE_S`], up to [`MAX_EXTENSION_S`].
//!
//! **Position-triggered switch-off**. With `switch_off_position` (or a
//! [`SwitchOffRule`]) the falling edge is not at `pulse_off` but at the first instant `t_off`
//! where the event function
//!
//! ```text
//! g(t) = s·(x_target − x(t)) − lead(|v(t)|),   s = +1 extending, −1 retracting
//! ```
//!
//! reaches 0 (`lead ≡ 0` and `x_target = switch_off_position` for a plain position trigger).
//! The on-phase is integrated with the command held on; in the step where `g` changes sign the
//! root is located on the step's dense output (the exact cubic crossing for a plain position,
//! Illinois regula falsi otherwise), that step is discarded and re-integrated from its start to
//! `t_off` exactly, and from there the run is the time-triggered run with `pulse_off = t_off`:
//! the same phases, restart and metrics. The on-phase waits at most [`MAX_TRAVEL_S`]; a rod that
//! never gets there is a [`SimError::SwitchOffNotReached`] naming the position it reached.
//!
//! **The controller** ([`Controller`], [`simulate_controlled`]) applies the trigger as a PLC
//! does: it evaluates `g` only at its scan instants `t_on + offset + k·T` (the first one where
//! `g ≤ 0` decides), or, switching by a compare output, freezes the compare position
//! `x_target − s·lead(|v|)` a few scans ahead ([`COMPARE_ARM_SCANS`]) and decides at its exact
//! crossing; the falling edge follows the decision by the I/O delay `D`. The on-phase is
//! integrated on to the step that holds `t_off = decision + D`, which is discarded and
//! re-integrated to `t_off` exactly, as above. `T = 0` with `D = 0` is the plain trigger, bit for
//! bit.

use crate::metrics::{Metrics, MetricsConfig, Recorder, Warning};
use crate::model::actuator::{Actuator, State, Switches, N, P1, P2, V, X};
use crate::model::end_stop::Contact;
use crate::model::valve::{pulse_segments, Segment, SpoolLaw};
use crate::problem::{Direction, Field, InputError, Problem};
use crate::solver::{self, Control, Outcome, Settings, Stats, Status, Step};
use std::borrow::Cow;

pub mod trace;
pub use trace::{TraceError, TraceRows, MAX_TRACE_STEP_S};

/// The rod counts as at rest when it has not exceeded v_stop for this long before the end, s.
pub const SETTLE_S: f64 = 0.1;
/// Extension chunk, s.
pub const EXTENSION_S: f64 = 0.4;
/// Largest run extension beyond the nominal end, s.
pub const MAX_EXTENSION_S: f64 = 20.0;
/// Longest time the command stays on waiting for a position-triggered switch-off, s.
pub const MAX_TRAVEL_S: f64 = 20.0;
/// Penetration into an end stop, as a fraction of the stroke, beyond which the stop counts as
/// having given way (the run fails as without stops).
pub const END_STOP_GIVE: f64 = 0.01;
/// Absolute tolerances at rtol = 1e-6: x, v, p1, p2, z. They scale with rtol, so `rtol` is the
/// one accuracy knob. SPEC §1 quotes 1e-9 m, 1e-9 m/s, 1 Pa, 1e-12 m as known to work; these
/// are looser where it costs steps and buys nothing measurable: 1e-6 m/s is 0.1 % of v_stop,
/// 1e-9 m of bristle deflection is 0.1 N of friction (Fc = 60 N), 3 Pa is 3e-5 of the
/// cavitation margin of 0.1 MPa that the minimum pressure is compared with. With RODAS4 at
/// rtol 1e-6 they give, on 300 designs drawn from the paper's box against rtol 1e-10 (paper /
/// realistic physics): braking time within 7.7e-4 / 8.3e-4 (99th percentile 4.2e-4 / 2.9e-4),
/// peak pressure within 3.4e-6, steady speed within 1.4e-7, stopping distance within 1.6e-4,
/// minimum pressure within 7.6e-5 of max(|p_min|, 0.1 MPa) (`tests/convergence.rs`).
/// Measured trade-offs on the Fig. 4 case (992 steps with 10 Pa, 1046 with 3 Pa): 10 Pa for
/// the pressures misses the minimum by 1.2e-4 of 0.1 MPa on one design in 120; 3e-9 m for z
/// saves 12 % of the steps but lets the worst braking-time error reach 1.4e-3; rtol 1e-5
/// halves the steps but misjudges swings next to v_stop (braking-time errors of 6 %).
pub const ATOL_AT_1E6: [f64; N] = [1e-8, 1e-6, 3.0, 3.0, 1e-9];

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("the rod reached the {end} end of the stroke at t = {time_s:.4} s (x = {position_m:.4} m); use a shorter pulse, a smaller opening or a start position farther from that end")]
    EndOfStroke {
        time_s: f64,
        position_m: f64,
        end: &'static str,
    },
    #[error("the rod never reached the switch-off position x = {position_m:.4} m: {why}; it got to x = {reached_m:.4} m by t = {time_s:.3} s")]
    SwitchOffNotReached {
        /// Where the command should have been switched off (for a rule: the target), m.
        position_m: f64,
        /// The farthest position reached in the direction of motion, m.
        reached_m: f64,
        time_s: f64,
        why: &'static str,
    },
    /// A numerical failure of the integrator on valid input: a defect of the solver, not a
    /// property of the design (rare: tests/full_range.rs measures how rare).
    #[error("the solver failed at t = {time_s:.6} s ({reason}): a numerical failure, not a result for this design; try a tighter tolerance (rtol = 1e-8) or the other method (method = trbdf2, or rodas4){}", stop_advice(*on_stop_damping_ratio, *stop_damping_n_s_m))]
    Solver {
        time_s: f64,
        reason: &'static str,
        /// The damping ratio `c/(2·√(k·m))` of the end stop the rod was pressed on when the
        /// integrator failed, when below [`LIGHT_STOP_DAMPING_RATIO`]: an almost undamped stiff
        /// contact rings at `√(k/m)` and the integrator must follow every cycle.
        on_stop_damping_ratio: Option<f64>,
        /// The stop damping that gives [`SUGGESTED_STOP_DAMPING_RATIO`], N·s/m (with the above).
        stop_damping_n_s_m: f64,
    },
    #[error(transparent)]
    Input(#[from] InputError),
    /// The run was not made: a door asked the library to stop ([`crate::interrupt`]).
    #[error("interrupted")]
    Interrupted,
}

/// Below this damping ratio an end stop the solver failed on is named in the message: its
/// contact rings for many cycles (measured: a 3e12 N/m stop on 47 kg, undamped, exhausts the
/// step budget at rtol 1e-6; 1e4 N·s/m, ratio 4e-4, runs in 25 000 steps).
pub const LIGHT_STOP_DAMPING_RATIO: f64 = 1e-3;

/// The damping ratio the message suggests for such a stop (1 % of critical).
pub const SUGGESTED_STOP_DAMPING_RATIO: f64 = 0.01;

/// The advice of a solver failure on an almost undamped end stop (empty otherwise).
fn stop_advice(ratio: Option<f64>, suggested_n_s_m: f64) -> String {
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

/// A switch-off rule of a control program: switch the command off when the distance
/// still to go to `target_m` falls to `lead(|v|)`, the lead read by linear interpolation from a
/// monotone table of speeds (constant beyond its ends). Built by `control` and read from rule
/// files; checked once by [`SwitchOffRule::new`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SwitchOffRule {
    /// Target position, measured like `initial_position` from the cap end, m.
    pub target_m: f64,
    /// Table speeds |v|, strictly increasing, m/s.
    pub speeds_m_s: Vec<f64>,
    /// Switch-off leads at those speeds, non-decreasing and ≥ 0, m.
    pub leads_m: Vec<f64>,
}

impl SwitchOffRule {
    /// A checked rule: `field` names the table in messages (e.g. `rule.table`).
    pub fn new(
        target_m: f64,
        speeds_m_s: Vec<f64>,
        leads_m: Vec<f64>,
        field: &str,
    ) -> Result<Self, InputError> {
        let bad = |message: String| InputError::bad(Field::key(field), message);
        if speeds_m_s.is_empty() || speeds_m_s.len() != leads_m.len() {
            return Err(bad(format!(
                "needs at least one point and as many speeds as leads ({} speeds, {} leads)",
                speeds_m_s.len(),
                leads_m.len()
            )));
        }
        if !target_m.is_finite() {
            return Err(bad("the target must be a finite position".into()));
        }
        if let Some(w) = speeds_m_s.windows(2).find(|w| {
            w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)
                || !w[0].is_finite()
                || !w[1].is_finite()
        }) {
            return Err(bad(format!(
                "speeds must increase strictly (m/s): {} then {}",
                w[0], w[1]
            )));
        }
        if let Some(&v) = speeds_m_s.iter().find(|v| !(**v >= 0.0 && v.is_finite())) {
            return Err(bad(format!("speed {v} m/s: speeds are magnitudes, >= 0")));
        }
        if let Some(&l) = leads_m.iter().find(|l| !(**l >= 0.0 && l.is_finite())) {
            return Err(bad(format!("lead {l} m: leads must be >= 0")));
        }
        if let Some(w) = leads_m.windows(2).find(|w| w[1] < w[0]) {
            return Err(bad(format!(
                "the table is not monotone: the lead falls from {} mm to {} mm as the speed rises",
                w[0] * 1e3,
                w[1] * 1e3
            )));
        }
        Ok(Self {
            target_m,
            speeds_m_s,
            leads_m,
        })
    }

    /// The lead at speed `|v|`, m: linear between table points, constant beyond the ends.
    pub fn lead(&self, speed_m_s: f64) -> f64 {
        crate::numerics::interpolate_clamped(&self.speeds_m_s, &self.leads_m, speed_m_s.abs())
    }
}

/// The falling edge's trigger: `s·(target − x) − lead(|v|) ≤ 0`.
#[derive(Debug, Clone, Copy)]
struct Trigger<'a> {
    target_m: f64,
    /// +1 extending, −1 retracting.
    sense: f64,
    rule: Option<&'a SwitchOffRule>,
}

impl Trigger<'_> {
    fn g(&self, y: &State) -> f64 {
        let lead = self.rule.map_or(0.0, |r| r.lead(y[V]));
        self.sense * (self.target_m - y[X]) - lead
    }

    /// The first time in the step where `g` reaches 0, if it does by the step's end.
    fn locate(&self, s: &Step<N>) -> Option<f64> {
        if self.g(&s.y1) > 0.0 {
            return None;
        }
        if self.rule.is_none() {
            let (c, n) = s.component(X).crossings(self.target_m);
            return Some(if n > 0 { c[0] } else { s.t1 });
        }
        // Illinois regula falsi on the dense output: g is continuous (the table is).
        let (mut a, mut b) = (s.t0, s.t1);
        let (mut ga, mut gb) = (self.g(&s.y0), self.g(&s.y1));
        if ga <= 0.0 {
            return Some(a);
        }
        let mut side = 0;
        for _ in 0..60 {
            let c = (a * gb - b * ga) / (gb - ga);
            let c = if c > a && c < b { c } else { 0.5 * (a + b) };
            let gc = self.g(&s.interpolate(c));
            if gc > 0.0 {
                (a, ga) = (c, gc);
                if side == -1 {
                    gb *= 0.5;
                }
                side = -1;
            } else {
                (b, gb) = (c, gc);
                if side == 1 {
                    ga *= 0.5;
                }
                side = 1;
            }
            if b - a <= 1e-12 * b.abs().max(1e-3) {
                break;
            }
        }
        Some(b)
    }
}

/// Scans of travel before the switch point at which a compare-mode block writes the compare
/// register ([`SwitchBy::Compare`]): early enough that the rod cannot pass the compare position
/// before the register is set even if the speed rises a little, late enough that the speed read
/// at that scan is the approach speed.
pub const COMPARE_ARM_SCANS: f64 = 3.0;

/// How the controller switches the valve off once its rule says so.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SwitchBy {
    /// The cyclic program evaluates the rule at each scan and writes the valve output.
    #[default]
    Scan,
    /// A high-speed counter's compare output (or a hardware cam) switches the valve at the
    /// position the program wrote into its register, independent of the scan.
    Compare,
}

impl SwitchBy {
    pub fn name(self) -> &'static str {
        match self {
            Self::Scan => "scan",
            Self::Compare => "compare",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "scan" => Some(Self::Scan),
            "compare" => Some(Self::Compare),
            _ => None,
        }
    }
}

/// The timing of the controller that applies a switch-off trigger.
///
/// Scan instants are `t_on + scan_offset + k·scan_time`, `k = 0, 1, …`. [`SwitchBy::Scan`]: the
/// trigger's condition `g ≤ 0` is evaluated on the dense output at each scan instant; the first
/// one where it holds fires. [`SwitchBy::Compare`]: at the first scan where
/// `g ≤ COMPARE_ARM_SCANS·|v|·scan_time` the compare position `x_target − s·lead(|v|)` is
/// frozen from that scan's speed, and the trigger fires at the exact crossing of it (at that
/// scan if the rod is already past it). Either way the valve goes to centre `io_delay` after
/// the firing. `scan_time = 0` is the ideal controller: it fires at the exact instant `g`
/// reaches 0 (with `io_delay = 0`, today's position trigger).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Controller {
    /// PLC task period, s (0: fires at the exact crossing).
    pub scan_time_s: f64,
    /// Input filtering plus output delay: from the firing to the valve's falling edge, s.
    pub io_delay_s: f64,
    /// First scan instant after the rising edge, s, in `[0, scan_time)`.
    pub scan_offset_s: f64,
    pub switch_by: SwitchBy,
}

impl Default for Controller {
    fn default() -> Self {
        Self::IDEAL
    }
}

impl Controller {
    /// The ideal controller: the valve switches at the exact crossing.
    pub const IDEAL: Self = Self {
        scan_time_s: 0.0,
        io_delay_s: 0.0,
        scan_offset_s: 0.0,
        switch_by: SwitchBy::Scan,
    };

    /// A continuous trigger whose valve switches `delay_s` after the exact crossing.
    pub fn delayed(delay_s: f64) -> Self {
        Self {
            io_delay_s: delay_s,
            ..Self::IDEAL
        }
    }

    /// Check the timing: `scan_time` and `io_delay` in `[0, MAX_SCAN_TIME_S]`, `scan_offset`
    /// in `[0, scan_time)` (0 when the scan time is); the field is named in the error.
    pub fn validate(&self) -> Result<(), InputError> {
        let bad = |field: &str, value: f64, range: &str| {
            InputError::bad(
                Field::option(field),
                format!("{value} s is out of range, allowed {range}"),
            )
        };
        let max = format!("[0, {MAX_SCAN_TIME_S}] s");
        if !(self.scan_time_s >= 0.0 && self.scan_time_s <= MAX_SCAN_TIME_S) {
            return Err(bad("scan_time", self.scan_time_s, &max));
        }
        if !(self.io_delay_s >= 0.0 && self.io_delay_s <= MAX_SCAN_TIME_S) {
            return Err(bad("io_delay", self.io_delay_s, &max));
        }
        let offset_ok = if self.scan_time_s > 0.0 {
            self.scan_offset_s >= 0.0 && self.scan_offset_s < self.scan_time_s
        } else {
            self.scan_offset_s == 0.0
        };
        if !offset_ok {
            return Err(bad(
                "scan_offset",
                self.scan_offset_s,
                "[0, scan time) (0 without a scan time)",
            ));
        }
        Ok(())
    }
}

/// Longest scan time and I/O delay a controller may have, s (far beyond any positioning task).
pub const MAX_SCAN_TIME_S: f64 = 1.0;

/// Where and when the controller fired (its decision; the valve follows `io_delay` later).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fired {
    pub time_s: f64,
    /// Rod position at the firing, m.
    pub position_m: f64,
    /// Rod velocity at the firing, m/s (signed).
    pub velocity_m_s: f64,
    /// The compare position written into the register (compare mode), m.
    pub compare_position_m: Option<f64>,
}

/// A trigger applied by a controller: the on-phase observer that decides the falling edge.
struct Decider<'a> {
    trigger: Trigger<'a>,
    controller: Controller,
    t_on: f64,
    /// Index of the next scan instant.
    scan: u64,
    /// Compare mode: the frozen compare position and the scan it was written at.
    compare: Option<(f64, f64)>,
    fired: Option<f64>,
}

impl<'a> Decider<'a> {
    fn new(trigger: Trigger<'a>, controller: Controller, t_on: f64) -> Self {
        Self {
            trigger,
            controller,
            t_on,
            scan: 0,
            compare: None,
            fired: None,
        }
    }

    /// The falling edge, once it lies within the steps seen so far (`t_off ≤ s.t1`).
    fn observe(&mut self, s: &Step<N>) -> Option<f64> {
        if self.fired.is_none() {
            self.fired = self.fire_in(s);
        }
        let t_off = self.fired? + self.controller.io_delay_s;
        (t_off <= s.t1).then_some(t_off)
    }

    /// The firing instant within step `s`, if it is there.
    fn fire_in(&mut self, s: &Step<N>) -> Option<f64> {
        let c = self.controller;
        if c.scan_time_s == 0.0 {
            return self.trigger.locate(s);
        }
        loop {
            if let Some(t) = self.compare_crossing(s) {
                return Some(t);
            }
            let tk = self.t_on + c.scan_offset_s + self.scan as f64 * c.scan_time_s;
            if tk > s.t1 {
                return None;
            }
            self.scan += 1;
            if tk < s.t0 || self.compare.is_some() {
                continue;
            }
            let y = s.interpolate(tk);
            let g = self.trigger.g(&y);
            match c.switch_by {
                SwitchBy::Scan if g <= 0.0 => return Some(tk),
                SwitchBy::Compare if g <= COMPARE_ARM_SCANS * y[V].abs() * c.scan_time_s => {
                    let lead = self.trigger.rule.map_or(0.0, |r| r.lead(y[V]));
                    self.compare = Some((self.trigger.target_m - self.trigger.sense * lead, tk));
                }
                _ => {}
            }
        }
    }

    /// Compare mode, once armed: the first instant in `s` from the arming scan on where the rod
    /// is at or past the compare position.
    fn compare_crossing(&self, s: &Step<N>) -> Option<f64> {
        let (x_c, armed) = self.compare?;
        let from = armed.max(s.t0);
        if from > s.t1 {
            return None;
        }
        let past = |x: f64| self.trigger.sense * (x_c - x) <= 0.0;
        if past(s.interpolate(from)[X]) {
            return Some(from);
        }
        let (c, n) = s.component(X).crossings(x_c);
        c[..n].iter().copied().find(|&t| t > from)
    }
}

/// The on-phase of a position-triggered run: where it ended and its steps.
struct OnPhase {
    t_off: f64,
    y_off: State,
    next_step: f64,
    fired: Fired,
    steps: Vec<Step<N>>,
}

/// The state at the firing `t` from the on-phase's kept steps: on the first step that reaches
/// `t`, evaluated as the metrics evaluate the falling edge (so that without an I/O delay the
/// firing's position and speed are those of the edge, to the bit).
fn fired_state(steps: &[Step<N>], t: f64, compare_position_m: Option<f64>) -> Fired {
    let k = steps.partition_point(|s| s.t1 < t);
    let (position_m, velocity_m_s) = match steps.get(k) {
        Some(s) => (s.component(X).eval(t), s.component(V).eval(t)),
        None => (f64::NAN, f64::NAN),
    };
    Fired {
        time_s: t,
        position_m,
        velocity_m_s,
        compare_position_m,
    }
}

/// Integrate with the command on until the trigger fires (module docs).
fn switch_on(
    problem: &Problem,
    actuator: &Actuator,
    settings: &Settings<N>,
    decider: &mut Decider,
    stats: &mut Stats,
) -> Result<OnPhase, SimError> {
    let trigger = decider.trigger;
    let p = &problem.params;
    let horizon = p.pulse_on + MAX_TRAVEL_S;
    let segs = pulse_segments(
        &SpoolLaw::of(problem),
        problem.spool_amplitude().signum(),
        p.pulse_on,
        horizon,
        horizon,
    );
    let mut y = initial_state(problem);
    if trigger.g(&y) <= 0.0 {
        return Err(InputError::Inconsistent {
            at: Default::default(),
            fields: vec![Field::option("rule"), Field::param("initial_position")],
            message: format!(
                "the rule switches off before the rod moves: the lead at rest ({:.3} mm) is at least the distance to the target ({:.3} mm)",
                trigger.rule.map_or(0.0, |r| r.lead(0.0)) * 1e3,
                trigger.sense * (trigger.target_m - y[X]) * 1e3
            ),
        }
        .into());
    }
    let (mut t, mut h) = (0.0, settings.initial_step);
    let mut steps = Vec::new();
    let mut farthest = y[X];
    let not_reached = |reached_m: f64, time_s: f64, why| SimError::SwitchOffNotReached {
        position_m: trigger.target_m,
        reached_m,
        time_s,
        why,
    };
    for seg in &segs {
        let h0 = h.min(1e-5).max(settings.initial_step);
        let mut hit: Option<(Step<N>, f64)> = None;
        let out = integrate_phase_until(actuator, seg, t, y, h0, settings, stats, |s| {
            if let Some(te) = decider.observe(s) {
                hit = Some((*s, te));
                return Control::Stop;
            }
            let far = s.component(X);
            farthest = if trigger.sense > 0.0 {
                farthest.max(far.max().0)
            } else {
                farthest.min(far.min().0)
            };
            steps.push(*s);
            Control::Continue
        })
        .map_err(|e| match e {
            SimError::EndOfStroke { time_s, .. } => not_reached(
                farthest,
                time_s,
                "the rod ran back to the end of the stroke",
            ),
            other => other,
        })?;
        if let Some((s, te)) = hit {
            // Discard the step that crossed and integrate from its start to the event exactly.
            let part = Segment {
                t_start: s.t0,
                t_end: te,
                phase: seg.phase,
            };
            let mut y_off = s.y0;
            let mut next_step = out.next_step;
            if te > s.t0 {
                let end = integrate_phase(
                    actuator,
                    &part,
                    s.t0,
                    s.y0,
                    te - s.t0,
                    settings,
                    stats,
                    |s| steps.push(*s),
                )?;
                y_off = end.y;
                next_step = end.next_step;
            }
            let fired = decider.fired.unwrap_or(te);
            return Ok(OnPhase {
                t_off: te,
                y_off,
                next_step,
                fired: fired_state(&steps, fired, decider.compare.map(|c| c.0)),
                steps,
            });
        }
        t = out.t;
        y = out.y;
        h = out.next_step;
    }
    Err(not_reached(
        farthest,
        horizon,
        "the command stayed on for the longest allowed travel time",
    ))
}

/// Most integrator steps a run keeps for its trace ([`Options::keep_steps`]): 168 MB of them.
/// A braking run takes a few thousand (40 000 at rtol 1e-12); one that takes more than this is
/// pathological (it ends at the integrator's budget, a solver failure), and its trace is refused
/// (exit 2) rather than held in memory.
pub const MAX_KEPT_STEPS: usize = 1_000_000;

/// What to keep of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Keep every accepted step (dense output) for traces and plots.
    pub keep_steps: bool,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub metrics: Metrics,
    /// Where a triggered switch-off fired (`None` for a time-triggered run).
    pub fired: Option<Fired>,
    pub warnings: Vec<Warning>,
    pub stats: Stats,
    /// Time the run ended, s.
    pub end_time_s: f64,
    /// Accepted steps (empty unless [`Options::keep_steps`]).
    pub steps: Vec<Step<N>>,
    /// Spool phases of the run.
    pub segments: Vec<Segment>,
    pub actuator: Actuator,
}

/// One row of a time-series trace (SPEC §4 columns).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceRow {
    pub time_s: f64,
    pub spool_position_m: f64,
    pub position_m: f64,
    pub velocity_m_s: f64,
    pub p1_pa: f64,
    pub p2_pa: f64,
    pub friction_n: f64,
}

impl TraceRow {
    /// The row of state `y` at time `t` with the spool at `spool_position_m`: actual pressures,
    /// not the states below a cavitation floor.
    pub fn of(actuator: &Actuator, t: f64, spool_position_m: f64, y: &State) -> Self {
        Self {
            time_s: t,
            spool_position_m,
            position_m: y[X],
            velocity_m_s: y[V],
            p1_pa: actuator.liquid.pressure(y[P1]),
            p2_pa: actuator.liquid.pressure(y[P2]),
            friction_n: actuator.friction_force(y),
        }
    }
}

/// Trace column names, in order.
pub const TRACE_COLUMNS: [&str; 7] = [
    "time_s",
    "spool_position_m",
    "position_m",
    "velocity_m_s",
    "p1_pa",
    "p2_pa",
    "friction_n",
];

/// Integrator settings for a problem.
pub fn solver_settings(problem: &Problem) -> Settings<N> {
    let rtol = problem.params.rtol;
    let scale = rtol / 1e-6;
    Settings {
        method: problem.method,
        rtol,
        atol: ATOL_AT_1E6.map(|a| a * scale),
        ..Settings::default()
    }
}

/// The spool phases of a problem's pulse scenario up to `horizon`.
pub fn segments(problem: &Problem, horizon: f64) -> Vec<Segment> {
    let p = &problem.params;
    pulse_segments(
        &SpoolLaw::of(problem),
        problem.spool_amplitude().signum(),
        p.pulse_on,
        p.pulse_off,
        horizon,
    )
}

/// The state at t = 0: the rod at its start position, at rest, both chambers at tank pressure
/// (gauge 0), bristles relaxed.
pub fn initial_state(problem: &Problem) -> State {
    State::new(problem.initial_position(), 0.0, 0.0, 0.0, 0.0)
}

/// What the metrics recorder needs to know of the problem's pulse scenario.
pub fn metrics_config(problem: &Problem) -> MetricsConfig {
    let p = &problem.params;
    MetricsConfig {
        t_on: p.pulse_on,
        t_off: p.pulse_off,
        stop_speed_m_s: p.stop_speed,
        permissible_pressure_pa: p.permissible_pressure,
        stroke_m: p.stroke,
        pressure_floor_pa: (problem.cavitation != crate::problem::CavitationModel::None)
            .then_some(p.vapour_pressure),
        supply_pa: p.pump_pressure,
        tank_pa: p.tank_pressure,
        meter_in: match problem.direction {
            Direction::Extend => 1,
            Direction::Retract => 2,
        },
        meter_in_area_m2: match problem.direction {
            Direction::Extend => problem.area_a(),
            Direction::Retract => problem.area_b(),
        },
        pump_flow_m3_s: p.pump_flow,
        settle_band_m: p
            .settle_band
            .unwrap_or(crate::metrics::DEFAULT_SETTLE_BAND_M),
        lines: {
            let trips = problem.line_round_trips();
            [
                trips[0].map(|t| (p.line_a_length, t)),
                trips[1].map(|t| (p.line_b_length, t)),
            ]
        },
    }
}

/// Simulate the problem's pulse scenario (switched off at `pulse_off`, or where the rod reaches
/// `switch_off_position`).
pub fn simulate(problem: &Problem, options: &Options) -> Result<Simulation, SimError> {
    simulate_with(problem, options, None)
}

/// Simulate the problem's scenario with the falling edge set by a switch-off `rule` (the
/// problem's `switch_off_position` and `pulse_off` are then not used); [`simulate`] without.
/// The ideal controller applies it ([`simulate_controlled`] with [`Controller::IDEAL`]).
pub fn simulate_with(
    problem: &Problem,
    options: &Options,
    rule: Option<&SwitchOffRule>,
) -> Result<Simulation, SimError> {
    simulate_controlled(problem, options, rule, &Controller::IDEAL)
}

/// [`simulate_with`] with the switch-off (a `rule`, or the problem's `switch_off_position`)
/// applied by `controller`: at its scan instants or by its compare output, and `io_delay`
/// later (module docs). A time-triggered run (neither) ignores the controller.
pub fn simulate_controlled(
    problem: &Problem,
    options: &Options,
    rule: Option<&SwitchOffRule>,
    controller: &Controller,
) -> Result<Simulation, SimError> {
    if crate::interrupt::requested() {
        return Err(SimError::Interrupted);
    }
    problem.validate()?;
    controller.validate()?;
    let actuator = Actuator::of(problem);
    let settings = solver_settings(problem);
    // The problem's ranges imply the solver's; checked again here because the settings are
    // what the integrator relies on.
    settings.validate().map_err(|e| match e {
        solver::SettingsError::OutOfRange { name, value, range } => {
            InputError::out_of_range(Field::param(name), value.to_string(), range)
        }
    })?;
    let sense = match problem.direction {
        Direction::Extend => 1.0,
        Direction::Retract => -1.0,
    };
    let trigger = match (rule, problem.params.switch_off_position) {
        (Some(r), _) => Some(Trigger {
            target_m: r.target_m,
            sense,
            rule: Some(r),
        }),
        (None, Some(x)) => Some(Trigger {
            target_m: x,
            sense,
            rule: None,
        }),
        (None, None) => None,
    };
    let mut y = initial_state(problem);
    let mut stats = Stats::default();
    let mut t = 0.0;
    let mut h = settings.initial_step;
    let mut on_steps = Vec::new();
    let mut fired = None;
    // A triggered run goes on as the time-triggered run with the falling edge where it fired.
    let problem: Cow<Problem> = match trigger {
        None => Cow::Borrowed(problem),
        Some(trigger) => {
            let mut decider = Decider::new(trigger, *controller, problem.params.pulse_on);
            let on = switch_on(problem, &actuator, &settings, &mut decider, &mut stats)?;
            (t, y, h, on_steps) = (on.t_off, on.y_off, on.next_step, on.steps);
            fired = Some(on.fired);
            let mut timed = problem.clone();
            timed.params.pulse_off = on.t_off;
            timed.params.switch_off_position = None;
            timed.params.end_time = timed.params.end_time.filter(|&e| e > on.t_off);
            Cow::Owned(timed)
        }
    };
    let problem = problem.as_ref();
    let mut recorder = Recorder::new(metrics_config(problem), &initial_state(problem));
    for s in &on_steps {
        recorder.observe(s);
    }
    let mut steps = if options.keep_steps {
        on_steps
    } else {
        Vec::new()
    };
    // More kept steps than the limit: the run goes on (its metrics need no steps), its trace
    // is refused after it.
    let mut kept_over = false;
    let mut horizon = problem.end_time();
    let nominal_end = horizon;
    let segments = loop {
        let segments = segments(problem, horizon);
        for seg in segments.iter() {
            if seg.t_end <= t {
                continue;
            }
            // Restart small at each phase change: the flow laws change abruptly there.
            let h0 = h.min(1e-5).max(settings.initial_step);
            let out = integrate_phase(
                &actuator,
                seg,
                t.max(seg.t_start),
                y,
                h0,
                &settings,
                &mut stats,
                |s| {
                    recorder.observe(s);
                    if options.keep_steps {
                        if steps.len() < MAX_KEPT_STEPS {
                            steps.push(*s);
                        } else {
                            kept_over = true;
                        }
                    }
                },
            )?;
            t = out.t;
            y = out.y;
            h = out.next_step;
        }
        let still_moving = recorder
            .last_moving()
            .is_some_and(|tm| tm > horizon - SETTLE_S);
        if !still_moving || horizon >= nominal_end + MAX_EXTENSION_S {
            break segments;
        }
        horizon += EXTENSION_S;
    };
    if kept_over {
        return Err(InputError::bad(
            Field::option("trace_step"),
            format!(
                "the run takes more than {MAX_KEPT_STEPS} integrator steps ({} MB of them), too many to keep for its trace or figure: ask without one",
                (MAX_KEPT_STEPS * std::mem::size_of::<Step<N>>()) >> 20
            ),
        )
        .into());
    }
    let (metrics, warnings) = recorder.finish(horizon);
    Ok(Simulation {
        metrics,
        fired,
        warnings,
        stats,
        end_time_s: t,
        steps,
        segments,
        actuator,
    })
}

/// Largest number of switch events (end-stop contact, landing on a `clamp` floor) per spool
/// phase before the switches are left to the state again: a rod that chatters on a stop must
/// not restart the integrator without end.
pub const MAX_SWITCH_EVENTS: usize = 10_000;

/// Integrate the actuator over one spool phase `seg` from `(t, y)` to `seg.t_end` with first
/// step `h0`, handing every accepted step to `observe`; an error when the rod leaves the stroke
/// (widened by the allowed stop penetration when end stops are modelled) or the integrator fails.
/// The pulse run and co-simulation stepping ([`crate::cosim`]) both advance through here.
///
/// The model's switches (end-stop contact, `clamp` floor) are held between events: a step that
/// crosses one is cut at the crossing (on its dense output), and the integration restarts there
/// on the other side, as at a command edge (see [`crate::model::actuator::Switches`]).
#[allow(clippy::too_many_arguments)] // the integrator's own arguments, plus the phase
pub fn integrate_phase(
    actuator: &Actuator,
    seg: &Segment,
    t: f64,
    y: State,
    h0: f64,
    settings: &Settings<N>,
    stats: &mut Stats,
    mut observe: impl FnMut(&Step<N>),
) -> Result<Outcome<N>, SimError> {
    integrate_phase_until(actuator, seg, t, y, h0, settings, stats, |s| {
        observe(s);
        Control::Continue
    })
}

/// [`integrate_phase`] with an observer that may stop the integration (an event): the outcome
/// then has [`Status::Stopped`].
#[allow(clippy::too_many_arguments)] // as integrate_phase
fn integrate_phase_until(
    actuator: &Actuator,
    seg: &Segment,
    t: f64,
    y: State,
    h0: f64,
    settings: &Settings<N>,
    stats: &mut Stats,
    mut observe: impl FnMut(&Step<N>) -> Control,
) -> Result<Outcome<N>, SimError> {
    let stroke = actuator.cylinder.stroke_m;
    // With end stops the rod may press into them; only a stop that gives way is an error.
    let (lo, hi) = match actuator.end_stops {
        None => (0.0, stroke),
        Some(_) => (-END_STOP_GIVE * stroke, (1.0 + END_STOP_GIVE) * stroke),
    };
    let (mut t, mut y, mut h) = (t, y, h0);
    let mut switches = actuator.switches_of(&y);
    let mut events = 0;
    loop {
        let mut stroke_hit: Option<SimError> = None;
        let mut event = None;
        // The caller's observer asked to stop (a switch-off event located in this step).
        let mut observer_stop = false;
        // The task was asked to stop ([`crate::interrupt`]): checked at every step, so that a
        // long run ends within one step of it.
        let mut interrupted = false;
        let out = solver::integrate(
            &actuator.on_held(seg.phase, switches),
            t,
            y,
            seg.t_end,
            h,
            settings,
            stats,
            |s| {
                if crate::interrupt::requested() {
                    interrupted = true;
                    return Control::Stop;
                }
                let next = actuator.next_switch(&switches, s, &settings.atol);
                let s = match next {
                    Some((te, ..)) => s.until(te),
                    None => *s,
                };
                if let Some(err) = stroke_exit(&s, lo, hi) {
                    stroke_hit = Some(err);
                    return Control::Stop;
                }
                if s.t1 > s.t0 && observe(&s) == Control::Stop {
                    observer_stop = true;
                    return Control::Stop;
                }
                match next {
                    Some((_, after, (i, level))) => {
                        let mut y1 = s.y1;
                        y1[i] = level;
                        event = Some((s.t1, y1, after));
                        Control::Stop
                    }
                    None => Control::Continue,
                }
            },
        );
        if interrupted {
            return Err(SimError::Interrupted);
        }
        let failed = |time_s, reason| Err(solver_failure(actuator, &switches, time_s, reason));
        match out.status {
            Status::Finished => return Ok(out),
            Status::Stopped { .. } => match (stroke_hit, event) {
                (Some(err), _) => return Err(err),
                (None, _) if observer_stop => return Ok(out),
                (None, Some((te, ye, after))) => {
                    (t, y) = (te, ye);
                    h = out.next_step.min(settings.initial_step);
                    events += 1;
                    switches = if events < MAX_SWITCH_EVENTS {
                        after
                    } else {
                        Switches::AUTO
                    };
                }
                (None, None) => return failed(out.t, "stopped"),
            },
            Status::StepSizeTooSmall { t } => return failed(t, "step size too small"),
            Status::TooManySteps { t } => return failed(t, "too many steps"),
            Status::NonFinite { t } => return failed(t, "non-finite right-hand side"),
        }
    }
}

/// A solver failure at `time_s` on the switches `sw`, naming the end stop the rod was on when
/// that stop is almost undamped.
fn solver_failure(
    actuator: &Actuator,
    sw: &Switches,
    time_s: f64,
    reason: &'static str,
) -> SimError {
    let on_stop = matches!(sw.contact, Contact::Retracted | Contact::Extended);
    match actuator.end_stops {
        Some(s) if on_stop => {
            let critical = 2.0 * (s.stiffness_n_m * actuator.mass_kg).sqrt();
            let ratio = s.damping_n_s_m / critical;
            SimError::Solver {
                time_s,
                reason,
                on_stop_damping_ratio: (ratio < LIGHT_STOP_DAMPING_RATIO).then_some(ratio),
                stop_damping_n_s_m: SUGGESTED_STOP_DAMPING_RATIO * critical,
            }
        }
        _ => SimError::solver(time_s, reason),
    }
}

/// The stroke-end event: the first time within the step where x leaves `[lo, hi]` (the stroke
/// `[0, L]`, widened by the allowed stop penetration when end stops are modelled).
fn stroke_exit(s: &Step<N>, lo: f64, hi: f64) -> Option<SimError> {
    let x = s.y1[X];
    if (lo..=hi).contains(&x) {
        return None;
    }
    let (level, end) = if x < lo {
        (lo, "retracted")
    } else {
        (hi, "extended")
    };
    let (c, n) = s.component(X).crossings(level);
    let time_s = if n > 0 { c[0] } else { s.t1 };
    Some(SimError::EndOfStroke {
        time_s,
        position_m: level,
        end,
    })
}

impl Simulation {
    /// Spool position at `t` (signed, m).
    pub fn spool_position(&self, t: f64) -> f64 {
        self.segments
            .iter()
            .find(|s| t >= s.t_start && t < s.t_end)
            .map_or(0.0, |s| s.phase.position(t))
    }

    /// State at `t` from the kept steps (None when steps were not kept or `t` is outside).
    pub fn state_at(&self, t: f64) -> Option<State> {
        let k = self.steps.partition_point(|s| s.t1 < t);
        self.steps
            .get(k)
            .filter(|s| s.t0 <= t)
            .map(|s| s.interpolate(t))
    }

    /// `∫ f(t, y(t)) dt` over the kept steps: 5-point Gauss–Legendre per step on the Hermite
    /// interpolant (steps never straddle a spool phase boundary, so the integrand is smooth
    /// within each step unless `f` itself has kinks). Used for balances and validation.
    pub fn integrate<const K: usize>(&self, f: impl Fn(f64, &State) -> [f64; K]) -> [f64; K] {
        /// Nodes and weights on [0, 1].
        const GL5: [(f64, f64); 5] = [
            (0.046_910_077_030_668_0, 0.118_463_442_528_094_5),
            (0.230_765_344_947_158_5, 0.239_314_335_249_683_2),
            (0.5, 0.284_444_444_444_444_4),
            (0.769_234_655_052_841_5, 0.239_314_335_249_683_2),
            (0.953_089_922_969_332, 0.118_463_442_528_094_5),
        ];
        let mut acc = [0.0; K];
        for s in &self.steps {
            let h = s.t1 - s.t0;
            for &(u, w) in &GL5 {
                let t = s.t0 + u * h;
                let vals = f(t, &s.interpolate(t));
                for k in 0..K {
                    acc[k] += w * h * vals[k];
                }
            }
        }
        acc
    }

    /// The trace row of state `y` at time `t` (actual pressures, not the states below a
    /// cavitation floor).
    pub fn row(&self, t: f64, y: &State) -> TraceRow {
        TraceRow::of(&self.actuator, t, self.spool_position(t), y)
    }
}

/// When a run with the paper's ideal liquid goes below the vapour pressure, run the same
/// problem with realistic physics and say how much the braking peak differs. The run the
/// warning quotes is the same scenario: the same trigger, so a run under a switch-off rule needs
/// [`realistic_comparison_with`].
pub fn realistic_comparison(problem: &Problem, sim: &Simulation) -> Option<Warning> {
    realistic_comparison_with(problem, sim, None, &Controller::IDEAL)
}

/// [`realistic_comparison`] of a run under `rule` applied by `controller`: the realistic run
/// switches off where the rule says, scanned and delayed alike.
pub fn realistic_comparison_with(
    problem: &Problem,
    sim: &Simulation,
    rule: Option<&SwitchOffRule>,
    controller: &Controller,
) -> Option<Warning> {
    use crate::problem::{CavitationModel, Physics};
    if problem.cavitation != CavitationModel::None
        || sim.metrics.min_pressure_pa >= problem.params.vapour_pressure
    {
        return None;
    }
    let mut real = problem.clone();
    real.apply_physics(Physics::Realistic);
    let realistic_peak_pa = simulate_controlled(&real, &Options::default(), rule, controller)
        .ok()
        .map(|s| s.metrics.peak_pressure_pa);
    Some(Warning::RealisticPeak {
        ideal_peak_pa: sim.metrics.peak_pressure_pa,
        realistic_peak_pa,
    })
}
