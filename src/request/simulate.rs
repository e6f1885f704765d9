//! The simulate request: one design's run (`advisor simulate`, `advisor.simulate(...)`,
//! `POST /api/simulate`). Its answer's [`SimulateAnswer::json`] is the SPEC §4 object every door
//! returns; under the paper's ideal liquid a run that goes below the vapour pressure also carries
//! the realistic-physics peak of the same run as a warning, and every answer carries the
//! scenario's checks ([`crate::duty`]: the braking position, the friction) as notes.

use super::input::{opt_quantity, Input};
use super::scenario::{self, Source};
use super::RequestError;
use crate::contract::simulation_json;
use crate::problem::{Field, Problem};
use crate::simulate::trace::check_step;
use crate::simulate::{realistic_comparison, simulate, Options, Simulation, TraceError, TraceRow};
use crate::spelling::Plain;
use crate::units::Dim;

/// The options of a simulate request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &["trace_step"];

/// One run, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    pub problem: Problem,
    /// Sample the time history every this many seconds (`None`: no trace).
    pub trace_step_s: Option<f64>,
}

impl SimulateRequest {
    /// The request a door was given.
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, RequestError> {
        let field = Field::option("trace_step");
        let trace_step_s = opt_quantity(input.take("trace_step"), field, Dim::Time)?
            .map(check_step)
            .transpose()?;
        Ok(Self {
            problem: scenario::problem(source, input, OPTIONS)?,
            trace_step_s,
        })
    }

    /// Run it.
    pub fn run(&self) -> Result<SimulateAnswer, RequestError> {
        let start = std::time::Instant::now();
        let keep_steps = self.trace_step_s.is_some();
        let mut simulation = simulate(&self.problem, &Options { keep_steps })?;
        simulation
            .warnings
            .extend(realistic_comparison(&self.problem, &simulation));
        let wall_time_s = start.elapsed().as_secs_f64();
        let duty = crate::duty::check(&self.problem, &simulation.metrics, true);
        Ok(SimulateAnswer {
            problem: self.problem.clone(),
            wall_time_s,
            trace_step_s: self.trace_step_s,
            simulation,
            duty,
        })
    }
}

/// The answer of a simulate request.
#[derive(Debug, Clone)]
pub struct SimulateAnswer {
    pub problem: Problem,
    pub simulation: Simulation,
    pub wall_time_s: f64,
    pub trace_step_s: Option<f64>,
    /// The run again with the braking position and the friction changed ([`crate::duty`]).
    pub duty: crate::duty::DutyChecks,
}

impl SimulateAnswer {
    /// The SPEC §4 object (`timing`: with the wall time).
    pub fn json(&self, timing: bool) -> serde_json::Value {
        let mut v = simulation_json(
            &self.problem,
            &self.simulation,
            timing.then_some(self.wall_time_s),
            &Plain,
        );
        crate::contract::add_duty(&mut v, &self.duty, &Plain);
        v
    }

    /// The time history sampled at the request's trace step (empty without one); a step that
    /// would give more samples than a trace may hold over this run is refused.
    pub fn trace(&self) -> Result<Vec<TraceRow>, TraceError> {
        self.trace_step_s
            .map_or_else(|| Ok(Vec::new()), |dt| self.simulation.trace(dt))
    }
}
