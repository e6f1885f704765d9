//! The explorer's views (`advisor serve`'s page): one design's run with its time history drawn
//! against the pressure limit and the design as a problem file (`POST /api/view`), and the
//! design judged across its envelope with the envelope's figure (`POST /api/view/envelope`).
//! The page's trace is sampled at `VIEW_TRACE_STEP` unless the request gives a step.

use super::input::{opt_positive, Input};
use super::report::ReportRequest;
use super::scenario::Source;
use super::simulate::{SimulateAnswer, SimulateRequest};
use super::{Answer, ExitStatus, OptimizeAnswer, OptimizeRequest, RequestError};
use crate::problem::{Field, InputError};
use crate::report::design::envelope_figure_svg;
use crate::report::{time_history_limit_svg, MAX_PLOT_SAMPLES};
use crate::spelling::Spelling;
use crate::units::Dim;

/// Sampling interval of the view's time history: the trace of a run of 0.6 s in 1200 points,
/// finer than a pixel of the figure.
pub(crate) const VIEW_TRACE_STEP: &str = "0.5ms";

/// The pmax a view draws: within the range of a permissible pressure (`permissible_pressure`,
/// the same quantity), so that the figure's axis holds it.
fn drawn_limit(pmax_pa: f64) -> Result<f64, InputError> {
    let spec = crate::params::spec("permissible_pressure").expect("a parameter of the table");
    if spec.bounds.contains(pmax_pa) {
        Ok(pmax_pa)
    } else {
        Err(InputError::out_of_range(
            Field::option("pmax"),
            spec.violation_text(pmax_pa),
            spec.range_text(),
        ))
    }
}

/// One design's view: its run, and the pressure limit drawn on its figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewRequest {
    /// The simulation shown.
    pub simulate: SimulateRequest,
    /// The pressure limit drawn (`None`: none), Pa.
    pub pmax_pa: Option<f64>,
}

impl ViewRequest {
    /// The view a door was given: the simulate request's settings and `pmax`.
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, RequestError> {
        let pmax_pa = opt_positive(input.take("pmax"), Field::option("pmax"), Dim::Pressure)?
            .map(drawn_limit)
            .transpose()?;
        if !input.has("trace_step") {
            input.push("trace_step", VIEW_TRACE_STEP);
        }
        Ok(Self {
            simulate: SimulateRequest::from_input(source, input)?,
            pmax_pa,
        })
    }

    /// Run the design and draw it.
    pub fn run(&self) -> Result<ViewAnswer, RequestError> {
        let answer = self.simulate.run()?;
        // Thinned to the figure's samples as `simulate --plot` does: a step finer than the run
        // allows is drawn at the finest it does, in bounded memory.
        let dt = answer.trace_step_s.unwrap_or(0.0);
        let trace: Vec<_> = answer
            .simulation
            .thinned_trace(dt, MAX_PLOT_SAMPLES)
            .collect();
        let plot_svg =
            time_history_limit_svg(&answer.problem, &answer.simulation, &trace, self.pmax_pa)?;
        Ok(ViewAnswer {
            problem_toml: answer.problem.to_toml(),
            simulate: answer,
            plot_svg,
        })
    }
}

/// A design's view: the simulate answer (without the wall time), its figure and the problem
/// file of the design.
#[derive(Debug, Clone)]
pub struct ViewAnswer {
    /// The simulate answer shown.
    pub simulate: SimulateAnswer,
    /// The figure as SVG.
    pub plot_svg: String,
    /// The problem file to download.
    pub problem_toml: String,
}

impl serde::Serialize for ViewAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde_json::json!({
            "simulate": self.simulate.json(false),
            "plot_svg": self.plot_svg,
            "problem_toml": self.problem_toml,
            // Under a rule file: why the run does not meet it (outside the tolerance or what
            // the rule proves), as `simulate --rule` says.
            "message": self.simulate.failure_message(),
        })
        .serialize(s)
    }
}

impl Answer for ViewAnswer {
    /// The run's: 1 when it does not meet its rule file, as `simulate --rule` exits.
    fn status(&self) -> ExitStatus {
        self.simulate.status()
    }
}

/// The design of `input` judged across its envelope (`advisor report --no-optimize`).
pub fn judge(source: &Source, input: Input) -> Result<OptimizeAnswer, RequestError> {
    let optimize = OptimizeRequest::from_input(source, input)?;
    ReportRequest {
        optimize,
        no_optimize: true,
    }
    .answer(&mut ())
}

/// The envelope's view of a design: the judged design and its envelope figure.
pub fn envelope_view(
    source: &Source,
    input: Input,
    spelling: &dyn Spelling,
) -> Result<EnvelopeViewAnswer, RequestError> {
    let envelope = judge(source, input)?;
    let st = &envelope.study;
    let plot_svg = envelope_figure_svg(&envelope.result, st.problem.physics, st.settings.pmax_pa)?;
    Ok(EnvelopeViewAnswer {
        message: envelope.failure_message(spelling),
        envelope,
        plot_svg,
    })
}

/// The envelope's view: the judged design, its figure, and why it meets no limit (if so).
#[derive(Debug, Clone)]
pub struct EnvelopeViewAnswer {
    /// The envelope answer.
    pub envelope: OptimizeAnswer,
    /// The figure as SVG.
    pub plot_svg: String,
    /// Its error message, if any.
    pub message: Option<String>,
}

impl serde::Serialize for EnvelopeViewAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde_json::json!({
            "envelope": self.envelope.json(false),
            "plot_svg": self.plot_svg,
            "message": self.message,
        })
        .serialize(s)
    }
}

impl Answer for EnvelopeViewAnswer {
    fn status(&self) -> ExitStatus {
        self.envelope.status()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_view_samples_its_trace_and_reads_the_limit() {
        let mut i = Input::new();
        i.push("pmax", "20MPa");
        let v = ViewRequest::from_input(&Source::Default, i).unwrap();
        assert_eq!(v.pmax_pa, Some(20e6));
        assert_eq!(v.simulate.trace_step_s, Some(0.5e-3));
        let mut i = Input::new();
        i.push("pmax", -1);
        assert!(ViewRequest::from_input(&Source::Default, i).is_err());
    }
}
