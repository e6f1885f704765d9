//! A fitted surrogate model: its inputs (box and scaling), response, surface (polynomial or
//! cubic RBF or kriging in scaled variables), quality, shape constraints and selection; predictions and
//! derivatives, standard errors, points checked against the box (extrapolation warnings), and the model file.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::basis::{self, Scale, Transform};
use super::quality::Quality;
use super::{Extrapolation, SurrogateError, FORMAT};
use crate::numerics::kriging::Kriging;

/// One input of a model: name, unit, fitted box, transform and scaling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInput {
    /// The input's name.
    pub name: String,
    /// Its SI unit, from the column name.
    pub unit: String,
    /// Smallest value in the data (box lower edge).
    pub min: f64,
    /// Largest value in the data (box upper edge).
    pub max: f64,
    /// `linear` or `log`.
    pub transform: Transform,
    /// `u = 2 (t − lo)/(hi − lo) − 1` with `t` the transformed value.
    pub scale: Scale,
}

impl ModelInput {
    pub(super) fn to_unit(&self, x: f64) -> f64 {
        self.scale.to_unit(self.transform.apply(x))
    }
}

/// The response of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Response {
    /// The response's name.
    pub name: String,
    /// Its SI unit, from the column name.
    pub unit: String,
    /// `linear` or `log`.
    pub transform: Transform,
}

/// The fitted function in scaled variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "family", rename_all = "lowercase")]
pub enum Surface {
    /// `Σ_k c_k Π_i u_i^{e_ki}`.
    Poly {
        /// The polynomial's degree.
        degree: usize,
        /// Exponent vector of each term, in the order of `inputs`.
        terms: Vec<Vec<u32>>,
        /// The coefficients, one per term.
        coefficients: Vec<f64>,
    },
    /// `Σ_j w_j ‖u − u_j‖³ + a_0 + Σ_i a_i u_i`.
    Rbf {
        /// The radial basis function (`cubic`).
        basis: String,
        /// The smoothing (0: interpolation).
        smoothing: f64,
        /// The basis functions' centres (scaled inputs).
        centers: Vec<Vec<f64>>,
        /// Their weights.
        weights: Vec<f64>,
        /// The linear tail's coefficients `a_0, a_i`.
        tail: Vec<f64>,
    },
    /// `f(u)ᵀβ + Σ_j w_j r(u − u_j)` with a standard error ([`crate::numerics::kriging`]).
    Kriging(Box<Kriging>),
}

impl Surface {
    pub(super) fn eval(&self, u: &[f64]) -> f64 {
        self.value_or_slope(u, None)
    }

    fn deriv(&self, u: &[f64], j: usize) -> f64 {
        self.value_or_slope(u, Some(j))
    }

    /// The surface at `u` (`None`) or its slope along `u_j` (`Some(j)`).
    fn value_or_slope(&self, u: &[f64], j: Option<usize>) -> f64 {
        match self {
            Self::Poly {
                terms,
                coefficients,
                ..
            } => {
                let row = match j {
                    None => basis::poly_row(terms, u),
                    Some(j) => basis::poly_row_deriv(terms, u, j),
                };
                row.iter().zip(coefficients).map(|(a, b)| a * b).sum()
            }
            Self::Rbf {
                centers,
                weights,
                tail,
                ..
            } => match j {
                None => basis::rbf_eval(centers, weights, tail, u),
                Some(j) => basis::rbf_deriv(centers, weights, tail, u, j),
            },
            Self::Kriging(k) => match j {
                None => k.mean(u),
                Some(j) => k.slope(u, j),
            },
        }
    }

    fn describe(&self) -> String {
        match self {
            Self::Poly { degree, .. } => format!("poly degree {degree}"),
            Self::Rbf { smoothing, .. } => format!("rbf cubic, smoothing {smoothing:e}"),
            Self::Kriging(k) => k.describe(),
        }
    }
}

/// Which shape constraint a [`ConstraintReport`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    /// The response does not decrease along an input.
    NonDecreasing,
    /// The response is positive.
    Positive,
}

/// A shape constraint and where it is active at the solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintReport {
    /// Which constraint.
    pub kind: ConstraintKind,
    /// The input of a `non_decreasing` constraint.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub input: Option<String>,
    /// Grid points per input (the grid is the tensor product, ends included).
    pub grid_per_input: usize,
    /// Grid points in all.
    pub grid_points: usize,
    /// Number of grid points where the constraint is active (multiplier > tol or tight).
    pub active: usize,
    /// The first active points (up to 20), in input units.
    pub active_points: Vec<BTreeMap<String, f64>>,
    /// Note, e.g. "implied by the log response".
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub note: Option<String>,
}

/// One candidate tried in the selection, with its cross-validated figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The candidate's description.
    pub model: String,
    /// Cross-validated RMSE.
    pub cv_rmse: f64,
    /// Cross-validated relative RMSE, %.
    pub cv_rrmse_pct: f64,
    /// Why a candidate with a better score was not chosen (a kriging surface that breaks a
    /// shape constraint at the grid).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub note: Option<String>,
}

/// A candidate of the selection that could not be cross-validated, and why (too few points for
/// its coefficients, or a fit that failed in some fold, e.g. a trend a level left out leaves
/// undetermined).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NotFitted {
    /// The candidate's description.
    pub model: String,
    /// Why, in words.
    pub reason: String,
}

/// Where a prediction's standard error comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorBasis {
    /// The kriging model's error at the point (its mean squared error).
    Kriging,
    /// The model's cross-validated RMSE: a polynomial or RBF fit gives no error of its own at a
    /// point, and this is the typical error of a point it was not fitted on.
    CrossValidated,
}

/// A fitted, self-describing surrogate model of one response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    /// The response fitted.
    pub response: Response,
    /// The inputs.
    pub inputs: Vec<ModelInput>,
    /// How the inputs are scaled and the prediction is formed, as a formula.
    pub scaling: String,
    /// The fitted surface.
    pub surface: Surface,
    /// Fit quality.
    pub quality: Quality,
    /// The shape constraints imposed (`--monotone`, `--positive`) and where they are active.
    pub constraints: Vec<ConstraintReport>,
    /// Every candidate of the selection (only the chosen one when family and degree are given).
    pub selection: Vec<Candidate>,
    /// The candidates that could not be cross-validated, and why (none: absent).
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub not_fitted: Vec<NotFitted>,
    /// Data rows fitted and sweep rows skipped as failed.
    pub rows: usize,
    /// Rows left out (failed points).
    pub skipped_rows: Vec<usize>,
}

/// A model file: one or more models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// The model file's format name and version (`advisor-surrogate/1`).
    pub format: String,
    /// The data file fitted.
    pub source: String,
    /// One model per response.
    pub models: Vec<Model>,
}

impl ModelFile {
    /// A model file of `models` fitted to the data `source`.
    pub fn new(source: &str, models: Vec<Model>) -> Self {
        Self {
            format: FORMAT.into(),
            source: source.into(),
            models,
        }
    }

    /// Parse and check a model file.
    pub fn from_json(text: &str) -> Result<Self, SurrogateError> {
        let f: Self = crate::limits::json_as(text).map_err(|e| SurrogateError::NotAModelFile {
            cause: e.to_string(),
        })?;
        if f.format != FORMAT {
            return Err(SurrogateError::WrongFormat { found: f.format });
        }
        f.check()?;
        Ok(f)
    }

    /// Every model well formed and finite ([`Model`]'s checks), one model per response: what
    /// [`ModelFile::from_json`] requires of a file, and `fit` of what it writes.
    pub(crate) fn check(&self) -> Result<(), SurrogateError> {
        for (i, m) in self.models.iter().enumerate() {
            m.check()?;
            if self.models[..i]
                .iter()
                .any(|o| o.response.name == m.response.name)
            {
                return Err(SurrogateError::Malformed {
                    response: m.response.name.clone(),
                    what: "the file holds two models of this response",
                });
            }
        }
        Ok(())
    }

    /// The file's JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("model serialises")
    }
}

impl Model {
    fn check(&self) -> Result<(), SurrogateError> {
        let d = self.inputs.len();
        let bad = |what: &'static str| SurrogateError::Malformed {
            response: self.response.name.clone(),
            what,
        };
        // What a hand edit can break beyond the shapes: the scaling of each input, names given
        // twice, numbers that are not finite.
        for (j, input) in self.inputs.iter().enumerate() {
            if self.inputs[..j].iter().any(|o| o.name == input.name) {
                return Err(bad("an input is listed twice"));
            }
            let s = &input.scale;
            if !(s.lo.is_finite() && s.hi.is_finite() && s.lo < s.hi) {
                return Err(bad("an input's scale needs finite lo < hi"));
            }
            if !(input.min.is_finite() && input.max.is_finite() && input.min <= input.max) {
                return Err(bad("an input's box needs finite min <= max"));
            }
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let numbers_ok = match &self.surface {
            Surface::Poly { coefficients, .. } => finite(coefficients),
            Surface::Rbf {
                centers,
                weights,
                tail,
                ..
            } => finite(weights) && finite(tail) && centers.iter().all(|c| finite(c)),
            // Checked when read: the factorisation is rebuilt from finite values.
            Surface::Kriging(k) => k.hyper.length_scales.len() == d,
        };
        if !numbers_ok {
            return Err(bad("a coefficient is not a finite number"));
        }
        // The errors in response units overflow only for absurd data (1e200); R² and the
        // relative error may be infinite for a constant response and are not checked.
        let q = &self.quality;
        if !finite(&[q.rmse, q.cv_rmse]) {
            return Err(bad("its errors (RMSE) are not finite numbers"));
        }
        match &self.surface {
            Surface::Poly {
                terms,
                coefficients,
                ..
            } => {
                if terms.len() != coefficients.len() || terms.iter().any(|t| t.len() != d) {
                    return Err(bad("terms and coefficients do not match the inputs"));
                }
            }
            Surface::Rbf {
                centers,
                weights,
                tail,
                ..
            } => {
                if centers.len() != weights.len()
                    || tail.len() != d + 1
                    || centers.iter().any(|c| c.len() != d)
                {
                    return Err(bad("centers, weights and tail do not match the inputs"));
                }
            }
            Surface::Kriging(_) => {}
        }
        Ok(())
    }

    /// Index of input `name`.
    pub(crate) fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|i| i.name == name)
    }

    /// Prediction at `x` (one value per input, in order).
    pub fn predict(&self, x: &[f64]) -> f64 {
        self.response
            .transform
            .invert(self.surface.eval(&self.scaled(x)))
    }

    /// The standard error of the prediction at `x` (response units) and where it comes from:
    /// a kriging model's own error at the point (in a log model `ŷ·s`, to first order), else the
    /// cross-validated RMSE.
    pub fn standard_error(&self, x: &[f64]) -> (f64, ErrorBasis) {
        match &self.surface {
            Surface::Kriging(k) => {
                let (g, s2) = k.mean_and_variance(&self.scaled(x));
                let s = s2.sqrt();
                let se = match self.response.transform {
                    Transform::Linear => s,
                    Transform::Log => g.exp() * s,
                };
                (se, ErrorBasis::Kriging)
            }
            _ => (self.quality.cv_rmse, ErrorBasis::CrossValidated),
        }
    }

    /// `x` in the scaled variables of the surface.
    fn scaled(&self, x: &[f64]) -> Vec<f64> {
        self.inputs
            .iter()
            .zip(x)
            .map(|(i, &v)| i.to_unit(v))
            .collect()
    }

    /// ∂f/∂u_j of the fitted function in scaled variables (sign = sign of ∂y/∂x_j).
    pub fn scaled_derivative(&self, x: &[f64], j: usize) -> f64 {
        self.surface.deriv(&self.scaled(x), j)
    }

    /// Values of the inputs from `at` (by name), and a warning per input outside the box.
    pub fn point(
        &self,
        at: &BTreeMap<String, f64>,
    ) -> Result<(Vec<f64>, Vec<Extrapolation>), SurrogateError> {
        let mut x = Vec::new();
        let mut warnings = Vec::new();
        for i in &self.inputs {
            let v = *at
                .get(&i.name)
                .ok_or_else(|| SurrogateError::MissingInput {
                    input: i.name.clone(),
                    response: self.response.name.clone(),
                    inputs: self.input_names().join(", "),
                })?;
            if !v.is_finite() || (i.transform == Transform::Log && v <= 0.0) {
                return Err(SurrogateError::NonPositiveAt {
                    input: i.name.clone(),
                    value: v,
                });
            }
            if v < i.min || v > i.max {
                warnings.push(Extrapolation {
                    input: i.name.clone(),
                    value: v,
                    min: i.min,
                    max: i.max,
                    unit: i.unit.clone(),
                    response: self.response.name.clone(),
                });
            }
            x.push(v);
        }
        Ok((x, warnings))
    }

    /// The inputs' names, as the models take them.
    pub fn input_names(&self) -> Vec<String> {
        self.inputs.iter().map(|i| i.name.clone()).collect()
    }

    /// The model in words, e.g. "poly degree 2" or "log-log poly degree 2".
    pub fn describe(&self) -> String {
        let log = if self.response.transform == Transform::Log {
            "log-log "
        } else {
            ""
        };
        format!("{log}{}", self.surface.describe())
    }

    /// One-line summary: response, model, quality.
    pub fn summary(&self) -> String {
        let q = &self.quality;
        format!(
            "{}: {} in {} ({} points): R² = {:.5}, CV ({}) RRMSE = {:.2} % ({}), CV RMSE = {:.4e}, CV max |error| = {:.4e} {}",
            self.response.name,
            self.describe(),
            self.input_names().join(", "),
            q.n,
            q.r2,
            q.cv,
            q.cv_rrmse_pct,
            q.rating.name(),
            q.cv_rmse,
            q.cv_max_abs_error,
            self.response.unit
        )
    }
}
