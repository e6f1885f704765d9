//! Designing from the engineer's measured machine: a calibration (the JSON `calibrate` writes,
//! `calibrate --out calib.json`) read into a request. Its fitted values replace the problem's,
//! and each gets an uncertainty span of ±k standard errors (`calibrated_k`, default
//! [`DEFAULT_K`]) in the envelope, so the design holds over what the measurement leaves
//! open: the estimate-then-optimise loop of a design-optimisation tool, with the estimate's own
//! confidence as the box.
//!
//! The standard errors are the calibration's `s²·(JᵀJ)⁻¹` (module [`crate::calibrate`]); ±2
//! standard errors is about a 95 % interval of each parameter when the residuals are
//! measurement-like noise.

use super::input::{positive, Input, Value};
use crate::optimize::envelope::{CalibratedSpan, Uncertain};
use crate::params::spec;
use crate::problem::{Field, InputError, Problem};
use crate::units::{format_quantity, Dim};

/// Standard errors on either side of a calibrated value, by default.
pub const DEFAULT_K: f64 = 2.0;

/// One calibrated parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibratedValue {
    /// The parameter's name.
    pub name: String,
    /// The fitted value, SI.
    pub value: f64,
    /// Its standard error, SI.
    pub standard_error: f64,
}

/// A calibration as a request reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibrated {
    /// The calibrated values, one per fitted parameter.
    pub values: Vec<CalibratedValue>,
    /// Standard errors on either side of each value in the envelope.
    pub k: f64,
    /// The measured file the calibration was fitted to (as the calibration names it).
    pub measured: String,
}

impl Calibrated {
    /// Take `calibrated` (the calibration's JSON object: `parameters`, `uncertainty`,
    /// `measured.file`) and `calibrated_k` out of `input`; `None` without a calibration. A
    /// calibrated parameter also given a value in `input` is refused: which one counts would
    /// be a guess.
    pub(crate) fn take(input: &mut Input) -> Result<Option<Self>, InputError> {
        let field = Field::option("calibrated");
        let k = input
            .take("calibrated_k")
            .map(|v| positive(&v, Field::option("calibrated_k"), Dim::Dimensionless))
            .transpose()?;
        let Some(v) = input.take("calibrated") else {
            if k.is_some() {
                return Err(InputError::Needs {
                    field: Field::option("calibrated_k"),
                    needs: field,
                    example: "calib.json".into(),
                    why: "it scales the calibration's standard errors".into(),
                });
            }
            return Ok(None);
        };
        let k = k.unwrap_or(DEFAULT_K);
        let bad = |m: String| InputError::bad(field.clone(), m);
        let Value::Object(obj) = &v else {
            return Err(bad(
                "expected the JSON object `advisor calibrate --out FILE` writes".into(),
            ));
        };
        let (Some(Value::Object(params)), Some(Value::Object(errors))) =
            (obj.get("parameters"), obj.get("uncertainty"))
        else {
            return Err(bad(
                "has no `parameters` and `uncertainty`: not a calibration (write one with `advisor calibrate --out FILE`)".into(),
            ));
        };
        let mut values = Vec::new();
        for (name, value) in params {
            let s = spec(name).ok_or_else(|| bad(format!("{name}: not a parameter")))?;
            let value = value
                .as_f64()
                .ok_or_else(|| bad(format!("{name}: the fitted value is not a number")))?;
            let standard_error = errors.get(name).and_then(Value::as_f64).filter(|e| e.is_finite() && *e > 0.0)
                .ok_or_else(|| bad(format!(
                    "{name} {} has no standard error (the measurement does not identify it): calibrate it alone, or give its span yourself with ⟨uncertain⟩",
                    format_quantity(value, s.dim)
                )))?;
            if input.has(name) {
                return Err(InputError::bad(
                    Field::param(name),
                    "is given a value and also calibrated: drop one (the calibration's value is the measured machine's)",
                ));
            }
            values.push(CalibratedValue {
                name: name.clone(),
                value,
                standard_error,
            });
        }
        if values.is_empty() {
            return Err(bad("calibrates no parameter".into()));
        }
        let measured = obj
            .get("measured")
            .and_then(|m| m.get("file"))
            .and_then(Value::as_str)
            .unwrap_or("the measured series")
            .to_string();
        Ok(Some(Self {
            values,
            k,
            measured,
        }))
    }

    /// Set the calibrated values on `problem`.
    pub(crate) fn apply(&self, problem: &mut Problem) -> Result<(), InputError> {
        for c in &self.values {
            problem
                .set_value(&c.name, Some(c.value))
                .map_err(|e| e.for_field(Field::option("calibrated")))?;
        }
        Ok(())
    }

    /// The envelope's uncertain parameters of the calibration: each value ±k standard errors,
    /// cut at the parameter's allowed range (a dead volume stays ≥ 0). A parameter also given
    /// a span by `uncertain` (names in `given`) is refused.
    pub(crate) fn uncertain(&self, given: &[Uncertain]) -> Result<Vec<Uncertain>, InputError> {
        self.values
            .iter()
            .map(|c| {
                if given.iter().any(|u| u.name == c.name) {
                    return Err(InputError::bad(
                        Field::item("uncertain", &c.name),
                        "is calibrated: its span is the calibration's ±k standard errors (set k with ⟨calibrated_k⟩)",
                    ));
                }
                let delta = self.k * c.standard_error;
                let (mut lo, mut hi) = (c.value - delta, c.value + delta);
                if let Some(s) = spec(&c.name) {
                    if !s.bounds.contains(lo) {
                        lo = s.bounds.min.max(c.value - 0.999 * (c.value - s.bounds.min));
                    }
                    if !s.bounds.contains(hi) {
                        hi = s.bounds.max.min(c.value + 0.999 * (s.bounds.max - c.value));
                    }
                }
                Ok(Uncertain {
                    name: c.name.clone(),
                    nominal: c.value,
                    lo,
                    hi,
                    calibrated: Some(CalibratedSpan {
                        standard_error: c.standard_error,
                        k: self.k,
                        measured: self.measured.clone(),
                    }),
                })
            })
            .collect()
    }
}
