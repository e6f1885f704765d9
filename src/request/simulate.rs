//! The simulate request: one design's run (`advisor simulate`, `advisor.simulate(...)`,
//! `POST /api/simulate`), time-triggered, position-triggered (`switch_off_position`, timed by a
//! controller) or under a rule file's switch-off rule ([`super::replay`]). Its answer's
//! `SimulateAnswer::json` is the SPEC §4 object every door returns, with the rule's verdict
//! under `rule`; its status (`Answer::status`) is the exit status at every door (1 when a rule's
//! run lands outside its tolerance or outside what the rule proves). Under the paper's ideal
//! liquid a run that goes below the vapour pressure also carries the realistic-physics peak of
//! the same run as a warning, and a rule's run is also replayed with realistic physics. Every
//! answer carries the scenario's checks ([`crate::duty`]: the braking position, the friction)
//! as notes.

use super::control::controller;
use super::input::{flag, opt_quantity, Input};
use super::replay::{self, RuleReplay, RuleSource};
use super::scenario::{self, Source};
use super::{ExitStatus, RequestError};
use crate::contract::simulation_json;
use crate::control::replay::RuleVerdict;
use crate::problem::{Field, InputError, Physics, Problem};
use crate::simulate::trace::check_step;
use crate::simulate::{
    realistic_comparison_with, simulate_controlled, Controller, Options, SimError, Simulation,
    TraceError, TraceRow,
};
use crate::spelling::{Describe, Plain};
use crate::units::Dim;

/// The options of a simulate request (besides the problem's parameters and a rule's:
/// [`replay::OPTIONS`]): `trace_step` samples the time history, kept unless `trace` is false
/// (the step is checked either way).
pub(crate) const OPTIONS: &[&str] = &["trace_step", "trace", "timing"];

/// The trace step of a door that samples every run's time history (Python's trace, the
/// explorer's figure), s: 0.1 ms, finer than the braking's oscillations resolve.
pub const DEFAULT_TRACE_STEP_S: f64 = 1e-4;
/// The same step as the command line's `--trace-step` default writes it.
pub const DEFAULT_TRACE_STEP: &str = "0.1ms";

/// Every name a simulate request knows besides the problem's parameters: `OPTIONS` and a
/// rule's (the command line's flags, Python's keywords and the server's keys are these).
pub fn options() -> Vec<&'static str> {
    OPTIONS.iter().chain(replay::OPTIONS).copied().collect()
}

/// One run, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    /// The problem to simulate.
    pub problem: Problem,
    /// Sample the time history every this many seconds (`None`: no trace).
    pub trace_step_s: Option<f64>,
    /// The controller of a position-triggered switch-off (the ideal one without).
    pub controller: Controller,
    /// The rule file the run applies (`None`: the problem's own switch-off).
    pub rule: Option<RuleReplay>,
    /// Report the wall-clock time in the answer's JSON.
    pub timing: bool,
}

impl SimulateRequest {
    /// The request a door was given; a rule file comes as `rule` (a JSON object, the file's
    /// content, or its text).
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, RequestError> {
        let rule = input.take("rule").map(RuleSource::of_request);
        Self::with_rule(source, input, rule.as_ref())
    }

    /// [`SimulateRequest::from_input`] with the rule file handed over apart (the command line's
    /// `--rule FILE`, whose messages name the file).
    pub fn with_rule(
        source: &Source,
        mut input: Input,
        rule: Option<&RuleSource>,
    ) -> Result<Self, RequestError> {
        let field = Field::option("trace_step");
        let trace_step_s = opt_quantity(input.take("trace_step"), field, Dim::Time)?
            .map(check_step)
            .transpose()?;
        let keep = input
            .take("trace")
            .map(|v| flag(&v, Field::option("trace")))
            .transpose()?
            .unwrap_or(true);
        let trace_step_s = trace_step_s.filter(|_| keep);
        let timing = super::optimize::timing(&mut input)?;
        if let Some(rule) = rule {
            let (problem, rule, controller) =
                replay::rule_problem(source, input, rule, &options())?;
            return Ok(Self {
                problem,
                trace_step_s,
                controller,
                rule: Some(rule),
                timing,
            });
        }
        if input.has("target") || input.has("other_problem") {
            return Err(InputError::Needs {
                field: Field::option(if input.has("target") {
                    "target"
                } else {
                    "other_problem"
                }),
                needs: Field::option("rule"),
                example: "FILE.json".into(),
                why: "it belongs to the move of a rule file".into(),
            }
            .into());
        }
        let timing_given = ["scan_time", "io_delay", "switch_by", "scan_offset"]
            .into_iter()
            .find(|k| input.has(k));
        let controller = controller(&mut input, Controller::IDEAL, true)?;
        let problem = scenario::problem(source, input, &options())?;
        if let Some(k) = timing_given {
            if problem.params.switch_off_position.is_none() {
                return Err(InputError::Needs {
                    field: Field::option(k),
                    needs: Field::param("switch_off_position"),
                    example: "600mm".into(),
                    why: "the controller's timing applies to a position-triggered switch-off (or a rule file's)".into(),
                }
                .into());
            }
        }
        Ok(Self {
            problem,
            trace_step_s,
            controller,
            rule: None,
            timing,
        })
    }

    /// Run it.
    pub fn run(&self) -> Result<SimulateAnswer, RequestError> {
        let start = std::time::Instant::now();
        let keep_steps = self.trace_step_s.is_some();
        let table = self.rule.as_ref().map(|r| &r.rule);
        let mut simulation = simulate_controlled(
            &self.problem,
            &Options { keep_steps },
            table,
            &self.controller,
        )?;
        // The real-oil comparison runs the same switch-off: the rule, the scan and the delay.
        simulation.warnings.extend(realistic_comparison_with(
            &self.problem,
            &simulation,
            table,
            &self.controller,
        ));
        let verdict = self.rule.as_ref().map(|r| {
            let realistic: Option<Result<Simulation, SimError>> =
                (self.problem.physics == Physics::Paper).then(|| {
                    let mut real = self.problem.clone();
                    real.apply_physics(Physics::Realistic);
                    simulate_controlled(&real, &Options::default(), table, &self.controller)
                });
            r.replay(&self.problem, &self.controller)
                .verdict(&simulation, realistic.as_ref())
        });
        let wall_time_s = start.elapsed().as_secs_f64();
        // What the scenario fixes, checked (a rule's run brakes where its rule says).
        let duty = crate::duty::check(&self.problem, &simulation.metrics, self.rule.is_none());
        Ok(SimulateAnswer {
            timing: self.timing,
            problem: self.problem.clone(),
            wall_time_s,
            trace_step_s: self.trace_step_s,
            simulation,
            verdict,
            duty,
        })
    }
}

/// The answer of a simulate request.
#[derive(Debug, Clone)]
pub struct SimulateAnswer {
    /// The problem simulated.
    pub problem: Problem,
    /// The run.
    pub simulation: Simulation,
    /// The run's wall time (not reproducible), s.
    pub wall_time_s: f64,
    /// The trace's sample step, when a trace was asked for, s.
    pub trace_step_s: Option<f64>,
    /// The run judged against its rule file (`None` without one).
    pub verdict: Option<RuleVerdict>,
    /// The run again with the braking position and the friction changed ([`crate::duty`]).
    pub duty: crate::duty::DutyChecks,
    /// Report the wall-clock time in the answer's JSON.
    pub timing: bool,
}

impl serde::Serialize for SimulateAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.json(self.timing).serialize(s)
    }
}

impl super::Answer for SimulateAnswer {
    /// 1 when the run does not meet its rule (outside the tolerance, above pmax, or outside
    /// what the rule proves), else 0.
    fn status(&self) -> ExitStatus {
        match &self.verdict {
            Some(v) if !v.met() => ExitStatus::Unmet,
            _ => ExitStatus::Success,
        }
    }
}

impl SimulateAnswer {
    /// The SPEC §4 object (`timing`: with the wall time), and a rule's verdict under `rule`.
    pub(crate) fn json(&self, timing: bool) -> serde_json::Value {
        let mut v = simulation_json(
            &self.problem,
            &self.simulation,
            timing.then_some(self.wall_time_s),
            &Plain,
        );
        crate::contract::add_duty(&mut v, &self.duty, &Plain);
        if let Some(r) = &self.verdict {
            v["rule"] = serde_json::to_value(r).unwrap_or_default();
        }
        v
    }

    /// Why the run does not meet its rule (`None` when it does or has none), every quantity
    /// outside in words.
    pub fn failure_message(&self) -> Option<String> {
        self.verdict
            .as_ref()
            .filter(|v| !v.met())
            .map(|v| v.describe(&Plain))
    }

    /// The time history sampled at the request's trace step (empty without one); a step that
    /// would give more samples than a trace may hold over this run is refused.
    pub fn trace(&self) -> Result<Vec<TraceRow>, TraceError> {
        self.trace_step_s
            .map_or_else(|| Ok(Vec::new()), |dt| self.simulation.trace(dt))
    }
}

/// A trace as columns, named as the trace file's (`time_s`, `spool_position_m`, `position_m`,
/// `velocity_m_s`, `p1_pa`, `p2_pa`, `friction_n`).
pub fn trace_columns(rows: &[TraceRow]) -> Vec<(&'static str, Vec<f64>)> {
    let col = |f: fn(&TraceRow) -> f64| rows.iter().map(f).collect::<Vec<f64>>();
    vec![
        ("time_s", col(|r| r.time_s)),
        ("spool_position_m", col(|r| r.spool_position_m)),
        ("position_m", col(|r| r.position_m)),
        ("velocity_m_s", col(|r| r.velocity_m_s)),
        ("p1_pa", col(|r| r.p1_pa)),
        ("p2_pa", col(|r| r.p2_pa)),
        ("friction_n", col(|r| r.friction_n)),
    ]
}
