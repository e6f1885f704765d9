//! The validate request: the model of the scenario against a measured series (`advisor
//! validate`): RMSE, RRMSE and the paper's rating per signal (eqs. 13–14), and, when asked, the
//! figure overlaying measurement and model. The measured series is read from its text, as
//! the calibrate request reads it.

use super::input::{flag, Input};
use super::scenario::{self, Source};
use super::{Answer, ExitStatus, RequestError};
use crate::contract::validation_json;
use crate::problem::{Field, InputError, Problem};
use crate::report::validation::overlay_svg;
use crate::validate::{parse_measured, validate, Measured, Validation};

/// The options of a validate request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &["plot"];

/// A measured series from its text; an error names the file (`origin`).
pub(crate) fn measured(text: &str, origin: &str) -> Result<Measured, InputError> {
    parse_measured(text)
        .map_err(|e| InputError::bad(Field::None, e.to_string()).in_file(origin, None))
}

/// A validation, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateRequest {
    /// The problem to validate.
    pub problem: Problem,
    /// The measured signals.
    pub measured: Measured,
    /// The measured file's name, for the output.
    pub measured_origin: String,
    /// Draw the overlay of measurement and model.
    pub plot: bool,
}

impl ValidateRequest {
    /// The request a door was given: the problem of `source` with the parameters of `input`,
    /// the measured series' text (`measured`, named `measured_origin`), and the options.
    pub fn from_input(
        source: &Source,
        mut input: Input,
        measured_text: &str,
        measured_origin: &str,
    ) -> Result<Self, InputError> {
        let plot = input
            .take("plot")
            .map(|v| flag(&v, Field::option("plot")))
            .transpose()?
            .unwrap_or(false);
        let problem = scenario::problem(source, input, OPTIONS)?;
        Ok(Self {
            problem,
            measured: measured(measured_text, measured_origin)?,
            measured_origin: measured_origin.into(),
            plot,
        })
    }

    /// Simulate the scenario and compare it with the measurement.
    pub fn run(&self) -> Result<ValidateAnswer, RequestError> {
        let validation = validate(&self.problem, &self.measured)?;
        let figure = self
            .plot
            .then(|| overlay_svg(&self.measured, &validation))
            .transpose()?;
        Ok(ValidateAnswer {
            problem: self.problem.clone(),
            validation,
            measured_origin: self.measured_origin.clone(),
            measured_rows: self.measured.time_s.len(),
            figure,
        })
    }
}

/// The answer of a validation: the figures of each signal, and the overlay when asked.
#[derive(Debug, Clone)]
pub struct ValidateAnswer {
    /// The problem validated.
    pub problem: Problem,
    /// The comparison with the measurement.
    pub validation: Validation,
    /// The measured file's name.
    pub measured_origin: String,
    /// Rows read from it.
    pub measured_rows: usize,
    /// The overlay figure as SVG, when asked.
    pub figure: Option<String>,
}

impl serde::Serialize for ValidateAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        validation_json(
            &self.problem,
            &self.validation.signals,
            &self.measured_origin,
            self.measured_rows,
        )
        .serialize(s)
    }
}

impl Answer for ValidateAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}
