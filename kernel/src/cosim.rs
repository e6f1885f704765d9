//! Co-simulation stepping: the actuator advanced from one communication point to the next with
//! its inputs held over each step, as an FMI Co-Simulation importer (Simulink, OpenModelica,
//! FMPy, …) drives it. The `advisor-fmu` cdylib wraps exactly this; [`crate::simulate()`] runs the
//! precomputed pulse instead.
//!
//! Inputs, constant over a communication step `[t_k, t_{k+1}]` (zero-order hold):
//!
//! * `spool_command` `u ∈ [−1, 1]`: the spool's target is `u · (overlap + opening)`, the port
//!   opening `u · opening` (the sign is the direction: `u > 0` supplies chamber 1 and extends).
//!   The spool follows the target through the problem's response law
//!   (`crate::model::valve::follow`): a ramp at `(overlap + opening) / t_sp`, a first-order lag
//!   with `t_sp / 3`, or instantly. The spool position is carried across steps, so a ramp
//!   interrupted by a new command goes on from where it was. The valve's dead time is the
//!   importer's to model (a transport delay before the input): a problem with one is refused.
//! * `external_force_n` `F_ext`: added to the problem's `load_force`, `F = load_force + F_ext`
//!   (positive opposes extension, paper eq. 9).
//!
//! Within a step the spool law is split where it is not smooth (ramp end, zero crossing,
//! first-order closing) and the integrator restarts there, as in [`crate::simulate()`]: the same
//! `crate::simulate::integrate_phase`, the same solver settings
//! ([`crate::simulate::solver_settings`]), the same stroke-end checks. A step whose inputs and
//! spool law continue those of the previous one carries the integrator's step size over; any
//! change restarts it small. Driven with the pulse command at communication points that include
//! the command edges, the stepper therefore reproduces `simulate` bit for bit (tested below).

use crate::model::actuator::{Actuator, State, N};
use crate::model::valve::{follow, Segment, SpoolLaw, SpoolPhase};
use crate::problem::ResponseModel;
use crate::problem::{Field, InputError, Problem};
use crate::simulate::{initial_state, integrate_phase, solver_settings, SimError, TraceRow};
use crate::solver::{SolverSettings, Stats, Step};

/// Inputs held over one communication step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CosimInput {
    /// Normalised valve command, −1 … 1 (× opening; sign = direction).
    pub spool_command: f64,
    /// External force added to `load_force`, N (positive opposes extension).
    pub external_force_n: f64,
}

/// Restarts after a change start with at most this step, s (as `simulate` does).
const RESTART_STEP_S: f64 = 1e-5;

/// The actuator between communication points.
#[derive(Debug, Clone)]
pub struct Stepper {
    actuator: Actuator,
    load_force_n: f64,
    settings: SolverSettings<N>,
    /// The spool's law (overlap included; the importer delays the command for a dead time).
    law: SpoolLaw,
    t: f64,
    y: State,
    /// Signed spool position (the port opening plus the overlap on its side), m.
    spool_m: f64,
    h: f64,
    /// Inputs and spool law at the end of the last step (None: restart small).
    last: Option<(CosimInput, SpoolPhase)>,
    stats: Stats,
    segments: Vec<Segment>,
}

/// True when phase `b` continues phase `a` smoothly (same law, possibly re-anchored).
fn same_law(a: SpoolPhase, b: SpoolPhase) -> bool {
    use SpoolPhase::*;
    match (a, b) {
        (Closed, Closed) => true,
        (Constant(x), Constant(y)) => x == y,
        (Linear { rate: r, .. }, Linear { rate: s, .. }) => r == s,
        (
            Relax {
                target: x, tau: ta, ..
            },
            Relax {
                target: y, tau: tb, ..
            },
        ) => x == y && ta == tb,
        _ => false,
    }
}

fn out_of_range(field: &str, value: f64, range: &str) -> SimError {
    SimError::Input(InputError::out_of_range(
        Field::option(field),
        value.to_string(),
        range,
    ))
}

impl Stepper {
    /// A stepper at `start_time_s` in the problem's initial state (rod at its start position,
    /// at rest, chambers at 0 gauge, spool closed).
    pub fn new(problem: &Problem, start_time_s: f64) -> Result<Self, SimError> {
        problem.validate()?;
        if !start_time_s.is_finite() {
            return Err(out_of_range("start time", start_time_s, "finite"));
        }
        let settings = solver_settings(problem);
        let mut s = Self {
            actuator: Actuator::of(problem),
            load_force_n: 0.0,
            h: settings.initial_step,
            settings,
            law: SpoolLaw::plain(ResponseModel::Instant, 0.0, 0.0),
            t: start_time_s,
            y: initial_state(problem),
            spool_m: 0.0,
            last: None,
            stats: Stats::default(),
            segments: Vec::with_capacity(4),
        };
        s.retune(problem)?;
        Ok(s)
    }

    /// Take new parameter values (e.g. tuned by the importer between steps) and keep the state;
    /// the next step restarts the integrator small.
    pub fn retune(&mut self, problem: &Problem) -> Result<(), SimError> {
        problem.validate()?;
        let p = &problem.params;
        self.actuator = Actuator::of(problem);
        self.load_force_n = p.load_force;
        if p.valve_dead_time > 0.0 {
            return Err(SimError::Input(InputError::bad(
                Field::param("valve_dead_time"),
                "a co-simulation takes the command as the spool sees it: model the valve's dead time in the importer (a transport delay before spool_command), and set valve_dead_time = 0",
            )));
        }
        self.settings = solver_settings(problem);
        self.law = SpoolLaw::of(problem);
        self.last = None;
        Ok(())
    }

    /// Advance to `t1` with `input` held; see [`Stepper::advance_observed`].
    pub fn advance(&mut self, input: CosimInput, t1: f64) -> Result<(), SimError> {
        self.advance_observed(input, t1, |_| {})
    }

    /// Advance from the current time to `t1` with `input` held, handing every accepted
    /// integrator step (the dense output) to `observe`. On an error (bad input, end of stroke,
    /// solver failure) the stepper must not be advanced further.
    pub fn advance_observed(
        &mut self,
        input: CosimInput,
        t1: f64,
        mut observe: impl FnMut(&Step<N>),
    ) -> Result<(), SimError> {
        let u = input.spool_command;
        if !(-1.0..=1.0).contains(&u) {
            return Err(out_of_range("spool_command", u, "[-1, 1]"));
        }
        if !input.external_force_n.is_finite() {
            return Err(out_of_range(
                "external_force_n",
                input.external_force_n,
                "finite",
            ));
        }
        if !(t1 > self.t && t1.is_finite()) {
            return Err(out_of_range(
                "communication point",
                t1,
                &format!("after the current time {} s", self.t),
            ));
        }
        let mut segments = std::mem::take(&mut self.segments);
        segments.clear();
        let x1 = follow(
            &self.law,
            self.spool_m,
            u * self.law.travel_m(),
            self.t,
            t1,
            &mut segments,
        );
        let mut actuator = self.actuator;
        actuator.load_n = self.load_force_n + input.external_force_n;
        let mut result = Ok(());
        for (k, seg) in segments.iter().enumerate() {
            let carries_on = k == 0
                && self
                    .last
                    .is_some_and(|(i, phase)| i == input && same_law(phase, seg.phase));
            let h0 = if carries_on {
                self.h
            } else {
                self.h.min(RESTART_STEP_S).max(self.settings.initial_step)
            };
            match integrate_phase(
                &actuator,
                seg,
                self.t,
                self.y,
                h0,
                &self.settings,
                &mut self.stats,
                &mut observe,
            ) {
                Ok(out) => {
                    self.y = out.y;
                    self.h = out.next_step;
                    self.t = seg.t_end;
                }
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        if result.is_ok() {
            self.t = t1;
            self.spool_m = x1;
            self.last = segments.last().map(|s| (input, s.phase));
        }
        self.segments = segments;
        result
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Current state `[x, v, ψ1, ψ2, z]`.
    pub fn state(&self) -> &State {
        &self.y
    }

    /// Signed port opening (the spool position less the overlap), m: the trace's
    /// `spool_position_m`.
    pub(crate) fn spool_position(&self) -> f64 {
        self.law.port(self.spool_m)
    }

    /// The outputs at the current time, named as the trace columns (SPEC §4).
    pub fn outputs(&self) -> TraceRow {
        TraceRow::of(&self.actuator, self.t, self.spool_position(), &self.y)
    }

    /// Integrator work so far.
    #[cfg(test)]
    pub(crate) fn stats(&self) -> Stats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{Metrics, Recorder};
    use crate::model::actuator::{P1, P2, V, X};
    use crate::simulate::{metrics_config, simulate, Options};

    /// The pulse command at time `t` (the value held over the step that starts there).
    fn pulse(p: &Problem, t: f64) -> f64 {
        let q = &p.params;
        let sign = p.spool_amplitude().signum();
        if t >= q.pulse_on && t < q.pulse_off {
            sign
        } else {
            0.0
        }
    }

    /// Drive the pulse through the stepper at the communication points `points` and take the
    /// metrics from its dense output with the same recorder `simulate` uses.
    fn driven(p: &Problem, points: &[f64]) -> (Metrics, Stats, TraceRow) {
        let mut s = Stepper::new(p, 0.0).unwrap();
        let mut rec = Recorder::new(metrics_config(p), s.state());
        for &t1 in points {
            let u = pulse(p, s.time());
            let input = CosimInput {
                spool_command: u,
                external_force_n: 0.0,
            };
            s.advance_observed(input, t1, |st| rec.observe(st)).unwrap();
        }
        (rec.finish(s.time()).0, s.stats(), s.outputs())
    }

    fn fig4(model: &str, t_sp: &str) -> Problem {
        let mut p = Problem::default();
        if model == "realistic" {
            p.set_text("physics", "realistic").unwrap();
            return p;
        }
        p.set_text("response_model", model).unwrap();
        p.set_text("response_time", t_sp).unwrap();
        p
    }

    #[test]
    fn steps_at_the_command_edges_reproduce_simulate_bit_for_bit() {
        for (model, t_sp) in [("ramp", "0"), ("ramp", "20ms"), ("first-order", "20ms")] {
            let p = fig4(model, t_sp);
            let sim = simulate(&p, &Options::default()).unwrap();
            let q = &p.params;
            let (m, stats, _) = driven(&p, &[q.pulse_on, q.pulse_off, sim.end_time_s]);
            assert_eq!(m, sim.metrics, "{model} {t_sp}");
            assert_eq!(stats, sim.stats, "{model} {t_sp}");
        }
    }

    #[test]
    fn fig4_pulse_at_a_0_02_ms_communication_step_agrees_with_simulate() {
        let cases = [
            ("ramp", "0"),
            ("ramp", "20ms"),
            ("first-order", "30ms"),
            ("realistic", "0"),
        ];
        for (model, t_sp) in cases {
            let p = fig4(model, t_sp);
            let sim = simulate(&p, &Options { keep_steps: true }).unwrap();
            let dt = 2e-5;
            let n = (sim.end_time_s / dt).round() as usize;
            let points: Vec<f64> = (1..=n).map(|k| k as f64 * dt).collect();
            let (m, stats, last) = driven(&p, &points);
            let r = &sim.metrics;
            let rel = |a: f64, b: f64| ((a - b) / b).abs();
            let end = sim.state_at(last.time_s.min(sim.end_time_s)).unwrap();
            assert!(
                rel(m.peak_pressure_pa, r.peak_pressure_pa) < 5e-3,
                "{model} {t_sp}: peak {} vs {}",
                m.peak_pressure_pa,
                r.peak_pressure_pa
            );
            assert!(
                rel(m.steady_speed_m_s, r.steady_speed_m_s) < 1e-3,
                "{model} {t_sp}: speed {} vs {}",
                m.steady_speed_m_s,
                r.steady_speed_m_s
            );
            assert!(
                (last.position_m - end[X]).abs() < 1e-4,
                "{model} {t_sp}: final position {} vs {}",
                last.position_m,
                end[X]
            );
            // One integrator call per communication step at least: the step is the limit.
            assert!(stats.steps >= n, "{} steps for {n} points", stats.steps);
        }
    }

    #[test]
    fn external_force_adds_to_the_load_force() {
        let mut with_load = Problem::default();
        with_load.set_text("load_force", "1500N").unwrap();
        let run = |p: &Problem, f: f64| {
            let mut s = Stepper::new(p, 0.0).unwrap();
            for k in 1..=200 {
                let u = if k > 10 { 1.0 } else { 0.0 };
                s.advance(
                    CosimInput {
                        spool_command: u,
                        external_force_n: f,
                    },
                    k as f64 * 1e-3,
                )
                .unwrap();
            }
            s.outputs()
        };
        let a = run(&with_load, 0.0);
        let b = run(&Problem::default(), 1500.0);
        assert_eq!(a, b);
        // And it acts: the loaded rod is slower.
        let free = run(&Problem::default(), 0.0);
        assert!(a.velocity_m_s < free.velocity_m_s - 0.01, "{a:?} {free:?}");
    }

    #[test]
    fn sealed_chambers_conserve_liquid_mass_under_an_external_force() {
        // Valve closed, no leakage, ideal liquid: dp/dt = −E/V·dV/dt, so V·exp(p/E) is constant
        // in each chamber while the force compresses chamber 1 and the rod settles.
        let p = Problem::default();
        let a = Actuator::of(&p);
        let e = p.params.bulk_modulus;
        let mut s = Stepper::new(&p, 0.0).unwrap();
        let invariant = |y: &State| {
            (
                a.cylinder.volume_a(y[X]).0 * (y[P1] / e).exp(),
                a.cylinder.volume_b(y[X]).0 * (y[P2] / e).exp(),
            )
        };
        let (m1, m2) = invariant(s.state());
        let x0 = s.state()[X];
        for k in 1..=300 {
            let input = CosimInput {
                spool_command: 0.0,
                external_force_n: 5000.0,
            };
            s.advance(input, k as f64 * 1e-3).unwrap();
            let (n1, n2) = invariant(s.state());
            assert!(((n1 - m1) / m1).abs() < 1e-7, "chamber 1 at step {k}");
            assert!(((n2 - m2) / m2).abs() < 1e-7, "chamber 2 at step {k}");
        }
        let y = s.state();
        assert!(y[X] < x0, "the force pushes the rod in");
        assert!(y[V].abs() < 1e-3, "it settles: v = {}", y[V]);
        // Static balance: the chambers carry the force up to what friction holds.
        let c = &a.cylinder;
        let net = y[P1] * c.area_a_m2 - y[P2] * c.area_b_m2 - 5000.0;
        assert!(net.abs() <= p.params.stiction_friction, "net {net} N");
    }

    #[test]
    fn a_reversed_command_ramps_through_zero_and_restarts_there() {
        let mut p = Problem::default();
        p.set_text("response_time", "20ms").unwrap();
        let a = p.params.opening;
        let mut s = Stepper::new(&p, 0.0).unwrap();
        let mut straddling = 0;
        let t_cross = 0.05 + 0.02;
        let mut at = Vec::new();
        for k in 1..=100 {
            let u = if k <= 50 { 1.0 } else { -1.0 };
            let input = CosimInput {
                spool_command: u,
                external_force_n: 0.0,
            };
            // Coarse steps of 1 ms: the crossing at 70 ms is inside no step boundary but one.
            s.advance_observed(input, k as f64 * 1e-3, |st| {
                straddling += usize::from(st.t0 < t_cross - 1e-12 && st.t1 > t_cross + 1e-12);
            })
            .unwrap();
            at.push(s.spool_position());
        }
        // Full open at 20 ms, reversal at 50 ms, zero at 70 ms, full reverse at 90 ms.
        assert!((at[29] - a).abs() < 1e-15);
        assert!((at[59] - 0.5 * a).abs() < 1e-12 * a.max(1.0), "{}", at[59]);
        assert!(at[69].abs() < 1e-12, "{}", at[69]);
        assert!((at[79] + 0.5 * a).abs() < 1e-12, "{}", at[79]);
        assert!((at[99] + a).abs() < 1e-15);
        assert_eq!(
            straddling, 0,
            "an integrator step straddles the zero crossing"
        );
    }

    #[test]
    fn bad_inputs_are_errors_naming_the_input() {
        let mut s = Stepper::new(&Problem::default(), 0.0).unwrap();
        let e = s
            .advance(
                CosimInput {
                    spool_command: 1.5,
                    external_force_n: 0.0,
                },
                1e-3,
            )
            .unwrap_err();
        assert!(e.to_string().contains("spool_command"), "{e}");
        let e = s
            .advance(
                CosimInput {
                    spool_command: 0.0,
                    external_force_n: f64::NAN,
                },
                1e-3,
            )
            .unwrap_err();
        assert!(e.to_string().contains("external_force_n"), "{e}");
        let e = s.advance(CosimInput::default(), 0.0).unwrap_err();
        assert!(e.to_string().contains("communication point"), "{e}");
        assert_eq!(s.time(), 0.0, "a refused step leaves the time alone");
    }
}
