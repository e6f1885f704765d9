//! The switch-off as a control program applies it: a position trigger or a switch-off rule
//! (a speed → lead table, [`SwitchOffRule`]), decided by a controller ([`Controller`]) at its
//! scan instants or by a compare output, the valve following the decision by the I/O delay; and
//! the on-phase that runs until the decision (the step holding the falling edge re-integrated
//! to it exactly). The equations are in the module docs of [`super`].

use super::{initial_state, integrate_phase, integrate_phase_until, SimError, MAX_TRAVEL_S};
use crate::model::actuator::{Actuator, State, N, V, X};
use crate::model::valve::{pulse_segments, Segment, SpoolLaw};
use crate::problem::{Field, InputError, Problem};
use crate::solver::{Control, SolverSettings, Stats, Step};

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
pub(super) struct Trigger<'a> {
    pub(super) target_m: f64,
    /// +1 extending, −1 retracting.
    pub(super) sense: f64,
    pub(super) rule: Option<&'a SwitchOffRule>,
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
    /// The name as written in rule files and options.
    pub fn name(self) -> &'static str {
        match self {
            Self::Scan => "scan",
            Self::Compare => "compare",
        }
    }

    /// The switching named `name` (`scan`, `compare`; any case), if any.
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
    /// How the switch-off is decided: by the task's scan or by a compare output.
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
pub(crate) const MAX_SCAN_TIME_S: f64 = 1.0;

/// Where and when the controller fired (its decision; the valve follows `io_delay` later).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Fired {
    /// When the controller switched the valve off, s.
    pub time_s: f64,
    /// Rod position at the firing, m.
    pub position_m: f64,
    /// Rod velocity at the firing, m/s (signed).
    pub velocity_m_s: f64,
    /// The compare position written into the register (compare mode), m.
    pub compare_position_m: Option<f64>,
}

/// A trigger applied by a controller: the on-phase observer that decides the falling edge.
pub(super) struct Decider<'a> {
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
    pub(super) fn new(trigger: Trigger<'a>, controller: Controller, t_on: f64) -> Self {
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
pub(super) struct OnPhase {
    pub(super) t_off: f64,
    pub(super) y_off: State,
    pub(super) next_step: f64,
    pub(super) fired: Fired,
    pub(super) steps: Vec<Step<N>>,
}

/// The state at the firing `t` from the on-phase's kept steps: on the first step that reaches
/// `t`, evaluated as the metrics evaluate the falling edge (so that without an I/O delay the
/// firing's position and speed are those of the edge, to the bit). The last step when none
/// reaches `t`: the step integrated again to the edge may end an ulp before it (`t0 + (te −
/// t0)` rounds).
pub(super) fn fired_state(steps: &[Step<N>], t: f64, compare_position_m: Option<f64>) -> Fired {
    let k = steps.partition_point(|s| s.t1 < t);
    let (position_m, velocity_m_s) = match steps.get(k).or(steps.last()) {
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

/// A rule that would switch off before the rod moves is refused: the lead at rest is at least
/// the distance to the target.
fn refuse_at_rest(trigger: &Trigger, y: &State) -> Result<(), SimError> {
    if trigger.g(y) > 0.0 {
        return Ok(());
    }
    Err(InputError::Inconsistent {
        at: Default::default(),
        fields: vec![Field::option("rule"), Field::param("initial_position")],
        message: format!(
            "the rule switches off before the rod moves: the lead at rest ({:.3} mm) is at least the distance to the target ({:.3} mm)",
            trigger.rule.map_or(0.0, |r| r.lead(0.0)) * 1e3,
            trigger.sense * (trigger.target_m - y[X]) * 1e3
        ),
    }
    .into())
}

/// The step `s` of phase `seg` that crossed the event at `te`, discarded and integrated again
/// from its start to `te` exactly (its steps kept in `steps`): the state at `te` and the next
/// step size.
#[allow(clippy::too_many_arguments)]
fn land_on_event(
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
    seg: &Segment,
    s: &Step<N>,
    te: f64,
    next_step: f64,
    steps: &mut Vec<Step<N>>,
) -> Result<(State, f64), SimError> {
    if te <= s.t0 {
        return Ok((s.y0, next_step));
    }
    let part = Segment {
        t_start: s.t0,
        t_end: te,
        phase: seg.phase,
    };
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
    Ok((end.y, end.next_step))
}

/// The spool phases with the command held on from the rising edge for the longest allowed
/// travel ([`MAX_TRAVEL_S`]), and that horizon.
fn on_segments(problem: &Problem) -> (Vec<Segment>, f64) {
    let p = &problem.params;
    let horizon = p.pulse_on + MAX_TRAVEL_S;
    let segs = pulse_segments(
        &SpoolLaw::of(problem),
        problem.spool_amplitude().signum(),
        p.pulse_on,
        horizon,
        horizon,
    );
    (segs, horizon)
}

/// The approach: the on-phase integrated with the command held on, every accepted step kept
/// with its spool phase, until `stop` says the falling edge lies in the step it was handed
/// (that step is the last one kept); with the integrator's proposal for the step after it. An
/// error when the rod never gets there.
fn approach(
    problem: &Problem,
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    trigger: &Trigger,
    stats: &mut Stats,
    mut stop: impl FnMut(&Step<N>) -> bool,
) -> Result<(Vec<(Step<N>, Segment)>, f64), SimError> {
    let (segs, horizon) = on_segments(problem);
    let mut y = initial_state(problem);
    refuse_at_rest(trigger, &y)?;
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
        let mut hit = false;
        let out = integrate_phase_until(actuator, seg, t, y, h0, settings, stats, |s| {
            steps.push((*s, *seg));
            if stop(s) {
                hit = true;
                return Control::Stop;
            }
            let far = s.component(X);
            farthest = if trigger.sense > 0.0 {
                farthest.max(far.max().0)
            } else {
                farthest.min(far.min().0)
            };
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
        if hit {
            return Ok((steps, out.next_step));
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

/// Where a run's falling edge lies on an approach: the step that holds it, the edge `t_off`,
/// the decision (the firing) and the compare position written, if any.
#[derive(Debug, Clone, Copy)]
pub(super) struct Edge {
    step: usize,
    t_off: f64,
    fired: f64,
    compare_position_m: Option<f64>,
}

impl Edge {
    /// The edge `decider` placed in step `step` at `t_off`.
    fn of(decider: &Decider, step: usize, t_off: f64) -> Self {
        Self {
            step,
            t_off,
            fired: decider.fired.unwrap_or(t_off),
            compare_position_m: decider.compare.map(|c| c.0),
        }
    }
}

/// An approach shared by runs under several controllers: integrated until every controller's
/// decider has placed its edge, each decider watching the steps its own run would see.
pub(super) struct Shared {
    pub(super) steps: Vec<(Step<N>, Segment)>,
    /// The integrator's proposal after the last step.
    pub(super) next_step: f64,
    /// Each controller's edge, in their order.
    pub(super) edges: Vec<Edge>,
}

/// The approach of `trigger` shared by the runs under `controllers` ([`Shared`]).
pub(super) fn shared_approach(
    problem: &Problem,
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    trigger: Trigger,
    controllers: &[Controller],
    stats: &mut Stats,
) -> Result<Shared, SimError> {
    let t_on = problem.params.pulse_on;
    let mut deciders: Vec<Decider> = controllers
        .iter()
        .map(|c| Decider::new(trigger, *c, t_on))
        .collect();
    let mut edges: Vec<Option<Edge>> = vec![None; controllers.len()];
    let (mut left, mut index) = (controllers.len(), 0);
    let (steps, next_step) = approach(problem, actuator, settings, &trigger, stats, |s| {
        for (d, e) in deciders.iter_mut().zip(edges.iter_mut()) {
            if e.is_none() {
                if let Some(te) = d.observe(s) {
                    *e = Some(Edge::of(d, index, te));
                    left -= 1;
                }
            }
        }
        index += 1;
        left == 0
    })?;
    Ok(Shared {
        steps,
        next_step,
        edges: edges.into_iter().flatten().collect(),
    })
}

/// The on-phase of the run whose falling edge is `edge` on the approach `steps`: the steps
/// before the one that holds it, and that one discarded and integrated again from its start to
/// the edge exactly (module docs). `next_step`: the integrator's proposal after the edge's
/// step, used when the edge is at that step's start.
pub(super) fn on_phase(
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    stats: &mut Stats,
    steps: &[(Step<N>, Segment)],
    edge: Edge,
    next_step: f64,
) -> Result<OnPhase, SimError> {
    let (s, seg) = steps[edge.step];
    let mut kept: Vec<Step<N>> = steps[..edge.step].iter().map(|(s, _)| *s).collect();
    let (y_off, next_step) = land_on_event(
        actuator, settings, stats, &seg, &s, edge.t_off, next_step, &mut kept,
    )?;
    Ok(OnPhase {
        t_off: edge.t_off,
        y_off,
        next_step,
        fired: fired_state(&kept, edge.fired, edge.compare_position_m),
        steps: kept,
    })
}

impl Shared {
    /// The on-phase of the `i`-th controller's run.
    pub(super) fn on_phase(
        &self,
        i: usize,
        actuator: &Actuator,
        settings: &SolverSettings<N>,
        stats: &mut Stats,
    ) -> Result<OnPhase, SimError> {
        let edge = self.edges[i];
        // The proposal after the edge's step: the integrator's after the last one, else the
        // step that followed it (used for an edge exactly at a step's start only).
        let next_step = match self.steps.get(edge.step + 1) {
            Some((s, _)) => s.t1 - s.t0,
            None => self.next_step,
        };
        on_phase(actuator, settings, stats, &self.steps, edge, next_step)
    }
}

/// Integrate with the command on until the trigger fires (module docs).
pub(super) fn switch_on(
    problem: &Problem,
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    decider: &mut Decider,
    stats: &mut Stats,
) -> Result<OnPhase, SimError> {
    let trigger = decider.trigger;
    let mut t_off = f64::NAN;
    let (steps, next_step) = approach(problem, actuator, settings, &trigger, stats, |s| {
        decider.observe(s).map(|te| t_off = te).is_some()
    })?;
    let edge = Edge::of(decider, steps.len() - 1, t_off);
    on_phase(actuator, settings, stats, &steps, edge, next_step)
}
