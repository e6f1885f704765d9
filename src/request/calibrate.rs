//! The calibrate request: fit parameters of the scenario to a measured series (`advisor
//! calibrate`, `advisor.calibrate(...)`). It owns the free parameters and their bounds, reads
//! the measured series from its text, and its answer's [`CalibrateAnswer::json`] is the JSON
//! every door returns.

use super::input::{assignments, names, whole, Input};
use super::scenario::{self, Source};
use super::RequestError;
use crate::calibrate::{calibrate, free_params, CalibrateSettings, Calibration};
use crate::contract::calibration_json;
use crate::params::spec;
use crate::problem::{unknown, Field, InputError, Location, Problem};
use crate::units::{parse_quantity, quote};
use crate::validate::Measured;

/// The options of a calibrate request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &["free", "bounds", "max_iterations"];

/// Levenberg–Marquardt iterations at most.
pub const MAX_ITERATIONS: u64 = 10_000;
/// Levenberg–Marquardt iterations by default.
pub const DEFAULT_ITERATIONS: usize = 40;

/// The question of a calibration, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrateRequest {
    /// The scenario the measurement was taken in (the start values of the free parameters).
    pub problem: Problem,
    /// The measured series.
    pub measured: Measured,
    /// The measured file's name, for the output.
    pub measured_origin: String,
    /// Where the problem came from (the problem file, or `paper.toml`).
    pub origin: String,
    /// Parameters to fit.
    pub free: Vec<String>,
    /// Bounds of free parameters, SI (default: their allowed range within ×0.1..×10 of the start).
    pub bounds: Vec<(String, f64, f64)>,
    /// Levenberg–Marquardt iterations at most \[40\].
    pub max_iterations: usize,
}

impl CalibrateRequest {
    /// The request a door was given: the problem of `source` with the parameters of `input`,
    /// the measured series' text (`measured`, named `measured_origin`), and the options.
    pub fn from_input(
        source: &Source,
        mut input: Input,
        measured: &str,
        measured_origin: &str,
    ) -> Result<Self, InputError> {
        let opt = Field::option;
        let free = match input.take("free") {
            Some(v) => names(&v, opt("free"))?,
            None => {
                return Err(InputError::bad(
                    opt("free"),
                    "is required: the parameters to fit, e.g. dead_volume_a,dead_volume_b",
                ))
            }
        };
        let mut bounds = Vec::new();
        for v in input.take_all("bounds") {
            for (name, range) in assignments(&v, opt("bounds"))? {
                let field = Field::item("bounds", &name);
                let s =
                    spec(&name).ok_or_else(|| unknown(&name, &Location::Given, opt("bounds")))?;
                let (lo, hi) = range.split_once("..").ok_or_else(|| {
                    InputError::bad(
                        field.clone(),
                        format!(
                            "{}: expected LO..HI, e.g. dead_volume_a=0..50cm3",
                            quote(&range)
                        ),
                    )
                })?;
                let q = |t: &str| {
                    parse_quantity(t.trim(), s.dim).map_err(|c| InputError::unit(field.clone(), c))
                };
                bounds.push((name.clone(), q(lo)?, q(hi)?));
            }
        }
        let max_iterations = input
            .take("max_iterations")
            .map(|v| whole(&v, opt("max_iterations"), 1, MAX_ITERATIONS))
            .transpose()?
            .map_or(DEFAULT_ITERATIONS, |n| n as usize);
        let origin = source.origin().to_string();
        let problem = scenario::problem(source, input, OPTIONS)?;
        let measured = super::validate::measured(measured, measured_origin)?;
        Ok(Self {
            problem,
            measured,
            measured_origin: measured_origin.into(),
            origin,
            free,
            bounds,
            max_iterations,
        })
    }

    /// Fit the free parameters.
    pub fn run(&self) -> Result<CalibrateAnswer, RequestError> {
        let free = free_params(&self.problem, &self.free, &self.bounds)?;
        let settings = CalibrateSettings {
            max_iterations: self.max_iterations,
        };
        let calibration = calibrate(&self.problem, &self.measured, &free, &settings)?;
        Ok(CalibrateAnswer {
            calibration,
            identity: self.problem.identity(&self.origin),
            measured_origin: self.measured_origin.clone(),
            measured_rows: self.measured.time_s.len(),
        })
    }
}

/// The answer of a calibrate request.
#[derive(Debug, Clone)]
pub struct CalibrateAnswer {
    /// The calibration.
    pub calibration: Calibration,
    /// The problem the measurement was given on.
    pub identity: crate::problem::ProblemIdentity,
    /// The measured file's name.
    pub measured_origin: String,
    /// Rows read from it.
    pub measured_rows: usize,
}

impl CalibrateAnswer {
    /// The JSON of the calibration, the same for every door.
    pub fn json(&self) -> serde_json::Value {
        calibration_json(
            &self.calibration,
            &self.identity,
            &self.measured_origin,
            self.measured_rows,
        )
    }
}

impl serde::Serialize for CalibrateAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.json().serialize(s)
    }
}

impl super::Answer for CalibrateAnswer {
    fn status(&self) -> super::ExitStatus {
        super::ExitStatus::Success
    }
}
