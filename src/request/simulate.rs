//! The simulate request: one design's run (`advisor simulate`, `advisor.simulate(...)`,
//! `POST /api/simulate`). Its answer's [`SimulateAnswer::json`] is the SPEC §4 object every door
//! returns; under the paper's ideal liquid a run that goes below the vapour pressure also carries
//! the realistic-physics peak of the same run as a warning.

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
pub const OPTIONS: &[&str] = &["trace_step", "timing"];

/// The trace step of a door that samples every run's time history (Python's trace, the
/// explorer's figure), s: 0.1 ms, finer than the braking's oscillations resolve.
pub const DEFAULT_TRACE_STEP_S: f64 = 1e-4;
/// The same step as the command line's `--trace-step` default writes it.
pub const DEFAULT_TRACE_STEP: &str = "0.1ms";

/// One run, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulateRequest {
    pub problem: Problem,
    /// Sample the time history every this many seconds (`None`: no trace).
    pub trace_step_s: Option<f64>,
    /// Report the wall-clock time in the answer's JSON.
    pub timing: bool,
}

impl SimulateRequest {
    /// The request a door was given.
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, RequestError> {
        let field = Field::option("trace_step");
        let trace_step_s = opt_quantity(input.take("trace_step"), field, Dim::Time)?
            .map(check_step)
            .transpose()?;
        let timing = super::optimize::timing(&mut input)?;
        Ok(Self {
            problem: scenario::problem(source, input, OPTIONS)?,
            trace_step_s,
            timing,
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
        Ok(SimulateAnswer {
            timing: self.timing,
            problem: self.problem.clone(),
            wall_time_s: start.elapsed().as_secs_f64(),
            trace_step_s: self.trace_step_s,
            simulation,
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
    pub timing: bool,
}

impl serde::Serialize for SimulateAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.json(self.timing).serialize(s)
    }
}

impl super::Answer for SimulateAnswer {
    fn status(&self) -> super::ExitStatus {
        super::ExitStatus::Success
    }
}

impl SimulateAnswer {
    /// The SPEC §4 object (`timing`: with the wall time).
    pub fn json(&self, timing: bool) -> serde_json::Value {
        simulation_json(
            &self.problem,
            &self.simulation,
            timing.then_some(self.wall_time_s),
            &Plain,
        )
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
