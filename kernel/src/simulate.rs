//! One simulation of the pulse scenario (SPEC §2): build the spool phases, integrate the
//! actuator phase by phase with the problem's method (RODAS4 by default; restarting at every command edge and ramp end), watch
//! for the stroke ends, and take the braking metrics from the dense output.
//!
//! The run lasts to `t_off + 0.4 s` (or `end_time`) and is extended in 0.4 s chunks while the
//! rod still moved (|v| > v_stop) in the last [`SETTLE_S`], up to `MAX_EXTENSION_S`.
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
//! the same phases, restart and metrics. The on-phase waits at most `MAX_TRAVEL_S`; a rod that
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
use crate::solver::{self, Control, Outcome, SolverSettings, Stats, Status, Step};
use std::borrow::Cow;

mod branches;
mod controller;
mod error;
pub mod trace;
pub use branches::ScanBranches;
pub use controller::*;
pub use error::*;
pub use trace::{TraceError, TraceRows, MAX_TRACE_STEP_S};

/// The rod counts as at rest when it has not exceeded v_stop for this long before the end, s.
pub const SETTLE_S: f64 = 0.1;
/// Extension chunk, s.
pub(crate) const EXTENSION_S: f64 = 0.4;
/// Largest run extension beyond the nominal end, s.
pub(crate) const MAX_EXTENSION_S: f64 = 20.0;
/// Longest time the command stays on waiting for a position-triggered switch-off, s.
pub(crate) const MAX_TRAVEL_S: f64 = 20.0;
/// Penetration into an end stop, as a fraction of the stroke, beyond which the stop counts as
/// having given way (the run fails as without stops).
pub(crate) const END_STOP_GIVE: f64 = 0.01;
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
pub(crate) const ATOL_AT_1E6: [f64; N] = [1e-8, 1e-6, 3.0, 3.0, 1e-9];

/// Most integrator steps a run keeps for its trace ([`Options::keep_steps`]): 168 MB of them.
/// A braking run takes a few thousand (40 000 at rtol 1e-12); one that takes more than this is
/// pathological (it ends at the integrator's budget, a solver failure), and its trace is refused
/// (exit 2) rather than held in memory.
pub(crate) const MAX_KEPT_STEPS: usize = 1_000_000;

/// What to keep of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Keep every accepted step (dense output) for traces and plots.
    pub keep_steps: bool,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The braking metrics of the run.
    pub metrics: Metrics,
    /// Where a triggered switch-off fired (`None` for a time-triggered run).
    pub fired: Option<Fired>,
    /// What needs attention in the run.
    pub warnings: Vec<Warning>,
    /// The integrator's work (steps, evaluations, decompositions).
    pub stats: Stats,
    /// Time the run ended, s.
    pub end_time_s: f64,
    /// Accepted steps (empty unless [`Options::keep_steps`]).
    pub steps: Vec<Step<N>>,
    /// Spool phases of the run.
    pub segments: Vec<Segment>,
    /// The actuator that was simulated.
    pub actuator: Actuator,
}

/// One row of a time-series trace (SPEC §4 columns).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceRow {
    /// Time, s.
    pub time_s: f64,
    /// Spool position, m.
    pub spool_position_m: f64,
    /// Rod position from the cap end, m.
    pub position_m: f64,
    /// Rod velocity, m/s.
    pub velocity_m_s: f64,
    /// Chamber 1 (cap end) pressure, Pa.
    pub p1_pa: f64,
    /// Chamber 2 (rod end) pressure, Pa.
    pub p2_pa: f64,
    /// Friction force, N.
    pub friction_n: f64,
}

impl TraceRow {
    /// The row of state `y` at time `t` with the spool at `spool_position_m`: actual pressures,
    /// not the states below a cavitation floor.
    pub(crate) fn of(actuator: &Actuator, t: f64, spool_position_m: f64, y: &State) -> Self {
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
pub fn solver_settings(problem: &Problem) -> SolverSettings<N> {
    let rtol = problem.params.rtol;
    let scale = rtol / 1e-6;
    SolverSettings {
        method: problem.method,
        rtol,
        atol: ATOL_AT_1E6.map(|a| a * scale),
        ..SolverSettings::default()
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
pub(crate) fn initial_state(problem: &Problem) -> State {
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

/// The solver's settings of `problem`: its ranges imply them, checked again here because they
/// are what the integrator relies on.
fn checked_settings(problem: &Problem) -> Result<SolverSettings<N>, SimError> {
    let settings = solver_settings(problem);
    settings.validate().map_err(|e| match e {
        solver::SolverSettingsError::OutOfRange { name, value, range } => {
            InputError::out_of_range(Field::param(name), value.to_string(), range)
        }
    })?;
    Ok(settings)
}

/// The position trigger of a run: the rule's target, or the problem's switch-off position.
fn trigger_of<'a>(problem: &Problem, rule: Option<&'a SwitchOffRule>) -> Option<Trigger<'a>> {
    let sense = match problem.direction {
        Direction::Extend => 1.0,
        Direction::Retract => -1.0,
    };
    match (rule, problem.params.switch_off_position) {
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
    }
}

/// Where a run is: the time, the state and the next step size.
struct Position {
    t: f64,
    y: State,
    h: f64,
}

/// The steps a run keeps for its trace: at most [`MAX_KEPT_STEPS`] (`over`: more were taken).
struct Kept {
    steps: Vec<Step<N>>,
    keep: bool,
    over: bool,
}

/// Integrate the spool phases of `problem` from `at` to the end of the run, extended in
/// [`EXTENSION_S`] chunks while the rod still moved in the last [`SETTLE_S`] (up to
/// [`MAX_EXTENSION_S`]); every step is observed by `recorder` and kept in `kept`. The phases of
/// the last horizon and the horizon. More kept steps than the limit is refused after the run
/// (its metrics need no steps).
fn run_phases(
    problem: &Problem,
    actuator: &Actuator,
    settings: &SolverSettings<N>,
    at: &mut Position,
    stats: &mut Stats,
    recorder: &mut Recorder,
    kept: &mut Kept,
) -> Result<(Vec<Segment>, f64), SimError> {
    let mut horizon = problem.end_time();
    let nominal_end = horizon;
    let segments = loop {
        let segments = segments(problem, horizon);
        for seg in segments.iter() {
            if seg.t_end <= at.t {
                continue;
            }
            // Restart small at each phase change: the flow laws change abruptly there.
            let h0 = at.h.min(1e-5).max(settings.initial_step);
            let out = integrate_phase(
                actuator,
                seg,
                at.t.max(seg.t_start),
                at.y,
                h0,
                settings,
                stats,
                |s| {
                    recorder.observe(s);
                    if kept.keep {
                        if kept.steps.len() < MAX_KEPT_STEPS {
                            kept.steps.push(*s);
                        } else {
                            kept.over = true;
                        }
                    }
                },
            )?;
            *at = Position {
                t: out.t,
                y: out.y,
                h: out.next_step,
            };
        }
        let still_moving = recorder
            .last_moving()
            .is_some_and(|tm| tm > horizon - SETTLE_S);
        if !still_moving || horizon >= nominal_end + MAX_EXTENSION_S {
            break segments;
        }
        horizon += EXTENSION_S;
    };
    if kept.over {
        return Err(InputError::bad(
            Field::option("trace_step"),
            format!(
                "the run takes more than {MAX_KEPT_STEPS} integrator steps ({} MB of them), too many to keep for its trace or figure: ask without one",
                (MAX_KEPT_STEPS * std::mem::size_of::<Step<N>>()) >> 20
            ),
        )
        .into());
    }
    Ok((segments, horizon))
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
    let run = Run::new(problem, rule, controller)?;
    let mut stats = Stats::default();
    let on = match run.trigger {
        None => None,
        Some(trigger) => {
            let mut decider = Decider::new(trigger, *controller, problem.params.pulse_on);
            Some(switch_on(
                problem,
                &run.actuator,
                &run.settings,
                &mut decider,
                &mut stats,
            )?)
        }
    };
    finish(problem, options, run.actuator, &run.settings, stats, on)
}

/// What every run of a problem needs: the actuator of the checked problem, the integrator's
/// settings and the switch-off trigger (`None`: time-triggered).
struct Run<'a> {
    actuator: Actuator,
    settings: SolverSettings<N>,
    trigger: Option<Trigger<'a>>,
}

impl<'a> Run<'a> {
    /// Check the problem and the controller and derive what the runs need.
    fn new(
        problem: &Problem,
        rule: Option<&'a SwitchOffRule>,
        controller: &Controller,
    ) -> Result<Self, SimError> {
        if crate::interrupt::requested() {
            return Err(SimError::Interrupted);
        }
        problem.validate()?;
        controller.validate()?;
        Ok(Self {
            actuator: Actuator::of(problem),
            settings: checked_settings(problem)?,
            trigger: trigger_of(problem, rule),
        })
    }
}

/// A run from its on-phase (`None`: time-triggered, from the start) to its end: a triggered run
/// goes on as the time-triggered run with the falling edge where it fired.
fn finish(
    problem: &Problem,
    options: &Options,
    actuator: Actuator,
    settings: &SolverSettings<N>,
    mut stats: Stats,
    on: Option<OnPhase>,
) -> Result<Simulation, SimError> {
    let mut at = Position {
        t: 0.0,
        y: initial_state(problem),
        h: settings.initial_step,
    };
    let mut on_steps = Vec::new();
    let mut fired = None;
    let problem: Cow<Problem> = match on {
        None => Cow::Borrowed(problem),
        Some(on) => {
            at = Position {
                t: on.t_off,
                y: on.y_off,
                h: on.next_step,
            };
            on_steps = on.steps;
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
    let mut kept = Kept {
        steps: if options.keep_steps {
            on_steps
        } else {
            Vec::new()
        },
        keep: options.keep_steps,
        over: false,
    };
    let (segments, horizon) = run_phases(
        problem,
        &actuator,
        settings,
        &mut at,
        &mut stats,
        &mut recorder,
        &mut kept,
    )?;
    let t = at.t;
    let steps = kept.steps;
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
pub(crate) const MAX_SWITCH_EVENTS: usize = 10_000;

/// Integrate the actuator over one spool phase `seg` from `(t, y)` to `seg.t_end` with first
/// step `h0`, handing every accepted step to `observe`; an error when the rod leaves the stroke
/// (widened by the allowed stop penetration when end stops are modelled) or the integrator fails.
/// The pulse run and co-simulation stepping ([`crate::cosim`]) both advance through here.
///
/// The model's switches (end-stop contact, `clamp` floor) are held between events: a step that
/// crosses one is cut at the crossing (on its dense output), and the integration restarts there
/// on the other side, as at a command edge (see [`crate::model::actuator::Switches`]).
#[allow(clippy::too_many_arguments)] // the integrator's own arguments, plus the phase
pub(crate) fn integrate_phase(
    actuator: &Actuator,
    seg: &Segment,
    t: f64,
    y: State,
    h0: f64,
    settings: &SolverSettings<N>,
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
pub(crate) fn integrate_phase_until(
    actuator: &Actuator,
    seg: &Segment,
    t: f64,
    y: State,
    h0: f64,
    settings: &SolverSettings<N>,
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
        let mut halt = Halt::default();
        let out = solver::integrate(
            &actuator.on_held(seg.phase, switches),
            t,
            y,
            seg.t_end,
            h,
            settings,
            stats,
            |s| {
                halt.watch(
                    actuator,
                    &switches,
                    &settings.atol,
                    (lo, hi),
                    s,
                    &mut observe,
                )
            },
        );
        if halt.interrupted {
            return Err(SimError::Interrupted);
        }
        let failed = |time_s, reason| Err(solver_failure(actuator, &switches, time_s, reason));
        match out.status {
            Status::Finished => return Ok(out),
            Status::Stopped { .. } => match (halt.stroke, halt.event) {
                (Some(err), _) => return Err(err),
                (None, _) if halt.observer => return Ok(out),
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

/// What stopped a phase's integration before the phase's end.
#[derive(Default)]
struct Halt {
    /// The rod left the stroke (or gave way into an end stop).
    stroke: Option<SimError>,
    /// A switch of the model crossed: its time, the state there and the switches after it.
    event: Option<(f64, State, Switches)>,
    /// The caller's observer asked to stop (a switch-off event located in this step).
    observer: bool,
    /// The task was asked to stop ([`crate::interrupt`]): checked at every step, so that a long
    /// run ends within one step of it.
    interrupted: bool,
}

impl Halt {
    /// Watch one step `s` on `switches`: cut at the next switch crossing, stopped at a stroke
    /// exit (outside `lo..hi`), handed to `observe`.
    fn watch(
        &mut self,
        actuator: &Actuator,
        switches: &Switches,
        atol: &[f64; N],
        (lo, hi): (f64, f64),
        s: &Step<N>,
        observe: &mut impl FnMut(&Step<N>) -> Control,
    ) -> Control {
        if crate::interrupt::requested() {
            self.interrupted = true;
            return Control::Stop;
        }
        let next = actuator.next_switch(switches, s, atol);
        let s = match next {
            Some((te, ..)) => s.until(te),
            None => *s,
        };
        if let Some(err) = stroke_exit(&s, lo, hi) {
            self.stroke = Some(err);
            return Control::Stop;
        }
        if s.t1 > s.t0 && observe(&s) == Control::Stop {
            self.observer = true;
            return Control::Stop;
        }
        match next {
            Some((_, after, (i, level))) => {
                let mut y1 = s.y1;
                y1[i] = level;
                self.event = Some((s.t1, y1, after));
                Control::Stop
            }
            None => Control::Continue,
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
    pub(crate) fn row(&self, t: f64, y: &State) -> TraceRow {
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
