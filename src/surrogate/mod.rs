//! Surrogate models of the paper's relationships (braking time and peak pressure against steady
//! speed and mass, Figs. 5–7; braking time against spool response time, Fig. 8): response
//! surfaces fitted to the rows of `advisor sweep`, with cross-validated quality.
//!
//! Families ([`basis`]): polynomials of total degree 1–4 and cubic radial basis functions with a
//! linear tail, in linear or log variables, on inputs scaled to [-1, 1] over the data box.
//! Polynomial coefficients minimise ‖A c − y‖² ([`crate::numerics::qp`]), optionally subject to shape constraints
//! imposed at a grid of points in the box: non-decreasing in named inputs (∂f/∂u_i ≥ 0, analytic
//! derivative of the basis) and positivity (f ≥ 0). The grid has m points per input
//! (m = ⌊2000^{1/d}⌋ clamped to 3…41: 41 in 1-D, 41×41 in 2-D, 12³ in 3-D); between grid points
//! a constrained quantity can dip below zero by O(h²) (h = 2/(m−1)) — in the tests at most
//! ~3e-4 of the largest slope. The RBF model solves the (optionally
//! smoothed) interpolation system
//!
//! ```text
//! [Φ + λI  P] [w]   [y]
//! [Pᵀ      0] [a] = [0],    Φ_jk = ‖u_j − u_k‖³,  P = [1 u]
//! ```
//!
//! RBFs are dense (O(n³) per fit), so the family is offered up to 1000 points only.
//! Family, degree and smoothing λ are chosen by cross-validation (leave-one-out for n ≤ 200,
//! else 10-fold with folds i mod 10), unless given; the chosen candidate's cross-validated
//! figures are its reported quality ([`quality`], paper eqs. 13–14). With `log`, every input and
//! the response are fitted as logarithms (a power-law surface: `ln y = f(ln x)`).
//!
//! Inverse questions ([`solve_inverse`]): the largest/smallest value of one input within the
//! box such that the predicted responses meet limits, the other inputs fixed — by a scan of 401
//! points and bisection on the first violated limit.
//!
//! No I/O: the CLI (`advisor fit`, `advisor predict`) reads and writes the files.

pub mod basis;
pub mod quality;

use crate::numerics::qp;
use crate::numerics::table::{column_dim, Table};
use crate::spelling::{Describe, Plain, Setting, Spelling};
use basis::{exponents, n_terms, Scale, Transform};
use nalgebra::{DMatrix, DVector};
use quality::Quality;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Identifies the file format of a model file.
pub const FORMAT: &str = "advisor-surrogate/1";

/// Errors of fitting and evaluating surrogates; each names the column, row or setting at fault.
#[derive(Debug, Clone, PartialEq)]
pub enum SurrogateError {
    UnknownColumn {
        column: String,
        available: String,
    },
    BadValue {
        row: usize,
        line: usize,
        column: String,
        text: String,
    },
    /// A log fit of a column with a value ≤ 0.
    NonPositive {
        column: String,
        row: usize,
        value: f64,
    },
    /// An input that does not vary over the data.
    Constant {
        column: String,
        value: f64,
    },
    TooFewPoints {
        what: String,
        terms: usize,
        need: usize,
        n: usize,
    },
    NoInputs,
    /// An input given twice, or also the response.
    RepeatedInput {
        column: String,
    },
    /// No row matches the filters (the first filter's column).
    NoRowMatches {
        column: String,
    },
    NoData {
        response: String,
    },
    DegreeOutOfRange {
        degree: usize,
    },
    DegreeWithRbf,
    /// A monotone constraint on a column that is not an input.
    MonotoneNotInput {
        column: String,
        inputs: String,
    },
    /// Shape constraints on more inputs than the grid supports.
    TooManyShapedInputs {
        dim: usize,
    },
    RbfTooManyPoints {
        n: usize,
    },
    ShapedRbf,
    Numerical {
        response: String,
        what: String,
        cause: String,
    },
    NotAModelFile {
        cause: String,
    },
    WrongFormat {
        found: String,
    },
    /// A model whose parts do not fit together.
    Malformed {
        response: String,
        what: &'static str,
    },
    NoLimits,
    NoModelOf {
        response: String,
        available: String,
    },
    NotAnInput {
        var: String,
        response: String,
        inputs: String,
    },
    /// The input solved for is also fixed.
    SolvedForIsFixed {
        var: String,
    },
    MissingInput {
        input: String,
        response: String,
        inputs: String,
    },
    /// A value ≤ 0 for an input of a log model.
    NonPositiveAt {
        input: String,
        value: f64,
    },
    /// An inverse question has no answer inside the box: the models' boxes do not overlap.
    BoxesDisjoint {
        var: String,
    },
    /// An inverse question has no answer inside the box: no value meets the limits.
    NoSolution {
        var: String,
        lo: f64,
        hi: f64,
        limits: String,
    },
}

impl SurrogateError {
    /// True when the question has no answer (a result, not bad input).
    pub fn is_infeasible(&self) -> bool {
        matches!(self, Self::BoxesDisjoint { .. } | Self::NoSolution { .. })
    }
}

impl Describe for SurrogateError {
    fn describe(&self, s: &dyn Spelling) -> String {
        let name = |n| s.spell(Setting::Name(n));
        let value = |n, v: &str| s.spell(Setting::Value(n, v));
        match self {
            Self::UnknownColumn { column, available } => {
                format!("no column '{column}' (columns: {available})")
            }
            Self::BadValue {
                row,
                line,
                column,
                text,
            } => format!(
                "row {row} (line {line}), column '{column}': '{text}' is not a finite number"
            ),
            Self::NonPositive { column, row, value } => format!(
                "column '{column}': {} needs positive values, row {row} has {value}",
                name("log")
            ),
            Self::Constant { column, value } => format!(
                "input '{column}' is constant ({value}) over the data: drop it from {}",
                name("inputs")
            ),
            Self::TooFewPoints { what, terms, need, n } => format!(
                "too few points: {what} has {terms} coefficients and needs at least {need} data points (cross-validation leaves some out), the data has {n}"
            ),
            Self::NoInputs => format!("{}: give at least one column", name("inputs")),
            Self::RepeatedInput { column } => format!(
                "{}: column '{column}' is given twice (or is also the response)",
                name("inputs")
            ),
            Self::NoRowMatches { column } => format!(
                "{}: no row matches (first filter on '{column}')",
                name("filter")
            ),
            Self::NoData { response } => format!("no data rows for '{response}'"),
            Self::DegreeOutOfRange { degree } => {
                format!("{}: must be 1 to 4", value("degree", &degree.to_string()))
            }
            Self::DegreeWithRbf => format!(
                "{} applies to {}, not rbf",
                name("degree"),
                value("family", "poly")
            ),
            Self::MonotoneNotInput { column, inputs } => format!(
                "{}: '{column}' is not one of {} ({inputs})",
                name("monotone"),
                name("inputs")
            ),
            Self::TooManyShapedInputs { dim } => format!(
                "{}/{}: the constraint grid supports up to 8 inputs, not {dim}",
                name("monotone"),
                name("positive")
            ),
            Self::RbfTooManyPoints { n } => format!(
                "{}: {n} points is more than the dense interpolant handles ({RBF_MAX_POINTS}); use {} or thin the data with {}",
                value("family", "rbf"),
                value("family", "poly"),
                name("filter")
            ),
            Self::ShapedRbf => format!(
                "{}/{} constrain polynomial fits: use {} or auto",
                name("monotone"),
                name("positive"),
                value("family", "poly")
            ),
            Self::Numerical {
                response,
                what,
                cause,
            } => format!("fit of '{response}' ({what}) failed: {cause}"),
            Self::NotAModelFile { cause } => format!("not a model file: {cause}"),
            Self::WrongFormat { found } => format!("format '{found}', expected '{FORMAT}'"),
            Self::Malformed { response, what } => format!("model of '{response}': {what}"),
            Self::NoLimits => format!(
                "{}: give at least one limit, e.g. peak_pressure_pa<=20.63MPa",
                name("subject_to")
            ),
            Self::NoModelOf {
                response,
                available,
            } => format!(
                "{}: no model of '{response}' in the model file (responses: {available})",
                name("subject_to")
            ),
            Self::NotAnInput {
                var,
                response,
                inputs,
            } => format!(
                "{}: '{var}' is not an input of the model of '{response}' (inputs: {inputs})",
                name("solve_for")
            ),
            Self::SolvedForIsFixed { var } => format!(
                "{}: '{var}' is the input solved for; do not fix it",
                name("at")
            ),
            Self::MissingInput {
                input,
                response,
                inputs,
            } => format!(
                "{}: no value for input '{input}' of the model of '{response}' (inputs: {inputs})",
                name("at")
            ),
            Self::NonPositiveAt { input, value: v } => format!(
                "{}: the model is in log variables and needs a positive value",
                value("at", &format!("{input}={v}"))
            ),
            Self::BoxesDisjoint { var } => format!("the models' boxes of '{var}' do not overlap"),
            Self::NoSolution { var, lo, hi, limits } => {
                format!("no value of '{var}' in [{lo}, {hi}] meets {limits} at the given point")
            }
        }
    }
}

impl std::fmt::Display for SurrogateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

impl std::error::Error for SurrogateError {}

/// A point outside the box a model was fitted on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extrapolation {
    pub input: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
    pub unit: String,
    pub response: String,
}

impl std::fmt::Display for Extrapolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is outside the fitted box [{}, {}] {}: extrapolation, the model of '{}' may be far off",
            self.input, self.value, self.min, self.max, self.unit, self.response
        )
    }
}

/// Which family to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    Auto,
    Poly,
    Rbf,
}

/// Options of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    pub family: Family,
    /// Polynomial degree (1–4); `None`: chosen by cross-validation.
    pub degree: Option<usize>,
    /// Fit ln y against ln x.
    pub log: bool,
    /// Inputs in which the fit must be non-decreasing.
    pub monotone: Vec<String>,
    /// f ≥ 0 over the box.
    pub positive: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            family: Family::Auto,
            degree: None,
            log: false,
            monotone: vec![],
            positive: false,
        }
    }
}

/// Data to fit: rows of inputs and one response.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub inputs: Vec<String>,
    pub response: String,
    pub x: Vec<Vec<f64>>,
    pub y: Vec<f64>,
    /// Data rows (1-based) left out because the sweep marked them failed (`error` column).
    pub skipped: Vec<usize>,
}

impl Dataset {
    /// Columns `inputs` and `response` of a sweep table. Rows with a non-empty `error` cell
    /// (failed sweep points) are skipped; rows not matching every `filter` (column = value,
    /// relative 1e-9) are dropped; any other non-finite cell is an error naming row and column.
    pub fn from_table(
        t: &Table,
        inputs: &[String],
        response: &str,
        filters: &[(String, f64)],
    ) -> Result<Self, SurrogateError> {
        let col = |name: &str| {
            t.column(name).map_err(|_| SurrogateError::UnknownColumn {
                column: name.into(),
                available: t.columns.join(", "),
            })
        };
        if inputs.is_empty() {
            return Err(SurrogateError::NoInputs);
        }
        for (i, a) in inputs.iter().enumerate() {
            if inputs[..i].contains(a) || a == response {
                return Err(SurrogateError::RepeatedInput { column: a.clone() });
            }
        }
        let ix: Vec<usize> = inputs.iter().map(|c| col(c)).collect::<Result<_, _>>()?;
        let iy = col(response)?;
        let ie = t.columns.iter().position(|c| c == "error");
        let filt: Vec<(usize, f64, &str)> = filters
            .iter()
            .map(|(c, v)| Ok((col(c)?, *v, c.as_str())))
            .collect::<Result<_, SurrogateError>>()?;
        let (mut x, mut y, mut skipped) = (vec![], vec![], vec![]);
        for r in 0..t.rows.len() {
            if ie.is_some_and(|e| t.rows[r].get(e).is_some_and(|s| !s.trim().is_empty())) {
                skipped.push(r + 1);
                continue;
            }
            let keep = filt.iter().all(|&(c, v, _)| {
                let a = t.value(r, c);
                (a - v).abs() <= 1e-9 * v.abs().max(a.abs()).max(1e-300)
            });
            if !keep {
                continue;
            }
            let get = |c: usize, name: &str| {
                let v = t.value(r, c);
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(SurrogateError::BadValue {
                        row: r + 1,
                        line: r + 2,
                        column: name.into(),
                        text: t.rows[r].get(c).cloned().unwrap_or_default(),
                    })
                }
            };
            let row: Vec<f64> = ix
                .iter()
                .zip(inputs)
                .map(|(&c, n)| get(c, n))
                .collect::<Result<_, _>>()?;
            y.push(get(iy, response)?);
            x.push(row);
        }
        if let Some(&(_, _, name)) = filt.first() {
            if x.is_empty() {
                return Err(SurrogateError::NoRowMatches {
                    column: name.into(),
                });
            }
        }
        Ok(Self {
            inputs: inputs.to_vec(),
            response: response.into(),
            x,
            y,
            skipped,
        })
    }
}

/// SI unit of a column from its suffix (`_kg` → kg, `_m_s` → m/s, `_pa` → Pa), "" if none.
pub fn column_unit(column: &str) -> String {
    column_dim(column).si_unit().to_string()
}

/// One input of a model: name, unit, fitted box, transform and scaling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Input {
    pub name: String,
    pub unit: String,
    /// Smallest value in the data (box lower edge).
    pub min: f64,
    /// Largest value in the data (box upper edge).
    pub max: f64,
    pub transform: Transform,
    /// `u = 2 (t − lo)/(hi − lo) − 1` with `t` the transformed value.
    pub scale: Scale,
}

impl Input {
    fn to_unit(&self, x: f64) -> f64 {
        self.scale.to_unit(self.transform.apply(x))
    }
}

/// The response of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Response {
    pub name: String,
    pub unit: String,
    pub transform: Transform,
}

/// The fitted function in scaled variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "family", rename_all = "lowercase")]
pub enum Surface {
    /// `Σ_k c_k Π_i u_i^{e_ki}`.
    Poly {
        degree: usize,
        /// Exponent vector of each term, in the order of `inputs`.
        terms: Vec<Vec<u32>>,
        coefficients: Vec<f64>,
    },
    /// `Σ_j w_j ‖u − u_j‖³ + a_0 + Σ_i a_i u_i`.
    Rbf {
        basis: String,
        smoothing: f64,
        centers: Vec<Vec<f64>>,
        weights: Vec<f64>,
        tail: Vec<f64>,
    },
}

impl Surface {
    fn eval(&self, u: &[f64]) -> f64 {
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
        }
    }

    fn describe(&self) -> String {
        match self {
            Self::Poly { degree, .. } => format!("poly degree {degree}"),
            Self::Rbf { smoothing, .. } => format!("rbf cubic, smoothing {smoothing:e}"),
        }
    }
}

/// Which shape constraint a [`ConstraintReport`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    NonDecreasing,
    Positive,
}

/// A shape constraint and where it is active at the solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintReport {
    pub kind: ConstraintKind,
    /// The input of a `non_decreasing` constraint.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub input: Option<String>,
    /// Grid points per input (the grid is the tensor product, ends included).
    pub grid_per_input: usize,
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
    pub model: String,
    pub cv_rmse: f64,
    pub cv_rrmse_pct: f64,
}

/// A fitted, self-describing surrogate model of one response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub response: Response,
    pub inputs: Vec<Input>,
    pub scaling: String,
    pub surface: Surface,
    pub quality: Quality,
    pub constraints: Vec<ConstraintReport>,
    /// Every candidate of the selection (only the chosen one when family and degree are given).
    pub selection: Vec<Candidate>,
    /// Data rows fitted and sweep rows skipped as failed.
    pub rows: usize,
    pub skipped_rows: Vec<usize>,
}

/// A model file: one or more models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    pub format: String,
    pub source: String,
    pub models: Vec<Model>,
}

impl ModelFile {
    pub fn new(source: &str, models: Vec<Model>) -> Self {
        Self {
            format: FORMAT.into(),
            source: source.into(),
            models,
        }
    }

    /// Parse and check a model file.
    pub fn from_json(text: &str) -> Result<Self, SurrogateError> {
        let f: Self = serde_json::from_str(text).map_err(|e| SurrogateError::NotAModelFile {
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
    pub fn check(&self) -> Result<(), SurrogateError> {
        for (i, m) in self.models.iter().enumerate() {
            m.check()?;
            if self.models[..i].iter().any(|o| o.response.name == m.response.name) {
                return Err(SurrogateError::Malformed {
                    response: m.response.name.clone(),
                    what: "the file holds two models of this response",
                });
            }
        }
        Ok(())
    }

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
        }
        Ok(())
    }

    /// Index of input `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|i| i.name == name)
    }

    /// Prediction at `x` (one value per input, in order).
    pub fn predict(&self, x: &[f64]) -> f64 {
        let u: Vec<f64> = self
            .inputs
            .iter()
            .zip(x)
            .map(|(i, &v)| i.to_unit(v))
            .collect();
        self.response.transform.invert(self.surface.eval(&u))
    }

    /// ∂f/∂u_j of the fitted function in scaled variables (sign = sign of ∂y/∂x_j).
    pub fn scaled_derivative(&self, x: &[f64], j: usize) -> f64 {
        let u: Vec<f64> = self
            .inputs
            .iter()
            .zip(x)
            .map(|(i, &v)| i.to_unit(v))
            .collect();
        self.surface.deriv(&u, j)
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

/// What is fitted, in scaled variables.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Spec {
    Poly(usize),
    Rbf(f64),
}

impl Spec {
    fn name(self) -> String {
        match self {
            Self::Poly(d) => format!("poly degree {d}"),
            Self::Rbf(l) => format!("rbf cubic, smoothing {l:e}"),
        }
    }

    /// Fewest training points the fit needs.
    fn n_coef(self, dim: usize) -> usize {
        match self {
            Self::Poly(d) => n_terms(dim, d),
            Self::Rbf(_) => dim + 2,
        }
    }
}

/// Largest data set the (dense, O(n³)) RBF fit accepts.
pub const RBF_MAX_POINTS: usize = 1000;

/// Smoothing values λ tried for the RBF family.
const RBF_SMOOTHING: [f64; 5] = [0.0, 1e-5, 1e-4, 1e-3, 1e-2];

struct Prepared {
    u: Vec<Vec<f64>>,
    g: Vec<f64>,
    response_tf: Transform,
    /// Constraint rows builders: (kind, input index) and grid in u.
    grid: Vec<Vec<f64>>,
    grid_per_input: usize,
    constraints: Vec<(ConstraintKind, Option<usize>)>,
}

/// Fit one response. The options' family/degree fix the candidates; the rest are chosen by CV.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
pub fn fit(data: &Dataset, opts: &FitOptions) -> Result<Model, SurrogateError> {
    let dim = data.inputs.len();
    let n = data.y.len();
    if let Some(d) = opts.degree {
        if !(1..=4).contains(&d) {
            return Err(SurrogateError::DegreeOutOfRange { degree: d });
        }
        if opts.family == Family::Rbf {
            return Err(SurrogateError::DegreeWithRbf);
        }
    }
    let tf = if opts.log {
        Transform::Log
    } else {
        Transform::Linear
    };
    // inputs, box, scaling
    let mut inputs = Vec::new();
    for (j, name) in data.inputs.iter().enumerate() {
        let col: Vec<f64> = data.x.iter().map(|r| r[j]).collect();
        if opts.log {
            if let Some((r, &v)) = col.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                return Err(SurrogateError::NonPositive {
                    column: name.clone(),
                    row: r + 1,
                    value: v,
                });
            }
        }
        let (min, max) = col
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if n > 0 && !(max > min) {
            return Err(SurrogateError::Constant {
                column: name.clone(),
                value: min,
            });
        }
        inputs.push(Input {
            name: name.clone(),
            unit: column_unit(name),
            min,
            max,
            transform: tf,
            scale: Scale {
                lo: tf.apply(min),
                hi: tf.apply(max),
            },
        });
    }
    if opts.log {
        if let Some((r, &v)) = data.y.iter().enumerate().find(|(_, v)| **v <= 0.0) {
            return Err(SurrogateError::NonPositive {
                column: data.response.clone(),
                row: r + 1,
                value: v,
            });
        }
    }
    let mut constraints = Vec::new();
    for m in &opts.monotone {
        let j = data.inputs.iter().position(|c| c == m).ok_or_else(|| {
            SurrogateError::MonotoneNotInput {
                column: m.clone(),
                inputs: data.inputs.join(", "),
            }
        })?;
        constraints.push((ConstraintKind::NonDecreasing, Some(j)));
    }
    if opts.positive {
        constraints.push((ConstraintKind::Positive, None));
    }
    let shaped = !constraints.is_empty();
    if shaped && dim > 8 {
        return Err(SurrogateError::TooManyShapedInputs { dim });
    }
    if opts.family == Family::Rbf && n > RBF_MAX_POINTS {
        return Err(SurrogateError::RbfTooManyPoints { n });
    }
    if shaped && opts.family == Family::Rbf {
        return Err(SurrogateError::ShapedRbf);
    }
    let u: Vec<Vec<f64>> = data
        .x
        .iter()
        .map(|r| inputs.iter().zip(r).map(|(i, &v)| i.to_unit(v)).collect())
        .collect();
    let g: Vec<f64> = data.y.iter().map(|&v| tf.apply(v)).collect();
    let grid_per_input = ((2000f64).powf(1.0 / dim as f64).floor() as usize).clamp(3, 41);
    let grid = tensor_grid(dim, grid_per_input);
    let prep = Prepared {
        u,
        g,
        response_tf: tf,
        grid,
        grid_per_input,
        constraints,
    };

    let candidates: Vec<Spec> = match (opts.family, opts.degree) {
        (_, Some(d)) => vec![Spec::Poly(d)],
        (Family::Poly, None) => (1..=4).map(Spec::Poly).collect(),
        (Family::Rbf, None) => RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)).collect(),
        (Family::Auto, None) => {
            let mut c: Vec<Spec> = (1..=4).map(Spec::Poly).collect();
            if !shaped && n <= RBF_MAX_POINTS {
                c.extend(RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)));
            }
            c
        }
    };
    let folds = folds(n);
    let train_min = n - folds.iter().map(Vec::len).max().unwrap_or(0);
    let explicit = candidates.len() == 1;
    let mut tried: Vec<(Spec, Vec<f64>)> = Vec::new();
    let mut first_err = None;
    for &spec in &candidates {
        let need = spec.n_coef(dim);
        if train_min < need || n < 2 {
            if explicit || first_err.is_none() {
                let e = SurrogateError::TooFewPoints {
                    what: format!("{} in {dim} input(s)", spec.name()),
                    terms: need,
                    need: need + 1,
                    n,
                };
                if explicit {
                    return Err(e);
                }
                first_err = Some(e);
            }
            continue;
        }
        match cross_validate(&prep, spec, &folds) {
            Ok(cv) => tried.push((spec, cv)),
            Err(cause) => {
                let e = SurrogateError::Numerical {
                    response: data.response.clone(),
                    what: spec.name(),
                    cause,
                };
                if explicit {
                    return Err(e);
                }
                first_err.get_or_insert(e);
            }
        }
    }
    let method = if n <= 200 {
        "leave-one-out".to_string()
    } else {
        format!("k-fold (k = {})", folds.len())
    };
    let score = |cv: &[f64]| quality::rmse(&data.y, cv);
    let best = tried
        .iter()
        .min_by(|a, b| score(&a.1).total_cmp(&score(&b.1)))
        .ok_or_else(|| {
            first_err.clone().unwrap_or_else(|| SurrogateError::NoData {
                response: data.response.clone(),
            })
        })?;
    let all: Vec<usize> = (0..n).collect();
    let (surface, active) =
        fit_spec(&prep, best.0, &all).map_err(|cause| SurrogateError::Numerical {
            response: data.response.clone(),
            what: best.0.name(),
            cause,
        })?;
    let fitted: Vec<f64> = prep.u.iter().map(|u| tf.invert(surface.eval(u))).collect();
    let quality = Quality::new(&data.y, &fitted, &best.1, method);
    let selection = tried
        .iter()
        .map(|(s, cv)| Candidate {
            model: s.name(),
            cv_rmse: quality::rmse(&data.y, cv),
            cv_rrmse_pct: quality::rrmse_pct(&data.y, cv),
        })
        .collect();
    let reports = constraint_reports(&prep, &inputs, &active, opts.log);
    Ok(Model {
        response: Response {
            name: data.response.clone(),
            unit: column_unit(&data.response),
            transform: tf,
        },
        inputs,
        scaling: "u_i = 2 (t_i - scale.lo)/(scale.hi - scale.lo) - 1, t_i = x_i (linear) or ln x_i (log); prediction = f(u) (linear) or exp f(u) (log response)".into(),
        surface,
        quality,
        constraints: reports,
        selection,
        rows: n,
        skipped_rows: data.skipped.clone(),
    })
}

/// Tensor grid of `m` points per axis on [-1, 1]^dim.
fn tensor_grid(dim: usize, m: usize) -> Vec<Vec<f64>> {
    let axis: Vec<f64> = (0..m)
        .map(|k| -1.0 + 2.0 * k as f64 / (m - 1) as f64)
        .collect();
    let mut pts = vec![vec![]];
    for _ in 0..dim {
        pts = pts
            .into_iter()
            .flat_map(|p: Vec<f64>| {
                axis.iter().map(move |&a| {
                    let mut q = p.clone();
                    q.push(a);
                    q
                })
            })
            .collect();
    }
    pts
}

/// Cross-validation folds: leave-one-out for n ≤ 200, else 10 folds of i mod 10.
fn folds(n: usize) -> Vec<Vec<usize>> {
    if n <= 200 {
        (0..n).map(|i| vec![i]).collect()
    } else {
        (0..10).map(|k| (k..n).step_by(10).collect()).collect()
    }
}

/// Cross-validated predictions (response units) of `spec`.
fn cross_validate(p: &Prepared, spec: Spec, folds: &[Vec<usize>]) -> Result<Vec<f64>, String> {
    let n = p.u.len();
    let mut out = vec![f64::NAN; n];
    let mut held = vec![false; n];
    for f in folds {
        for &i in f {
            held[i] = true;
        }
        let train: Vec<usize> = (0..n).filter(|&i| !held[i]).collect();
        let (s, _) = fit_spec(p, spec, &train)?;
        for &i in f {
            out[i] = p.response_tf.invert(s.eval(&p.u[i]));
            held[i] = false;
        }
    }
    Ok(out)
}

/// Fit `spec` on the rows `train`; returns the surface and the active flags of the constraint
/// rows (grid-major per constraint).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
fn fit_spec(p: &Prepared, spec: Spec, train: &[usize]) -> Result<(Surface, Vec<bool>), String> {
    let dim = p.u.first().map_or(0, Vec::len);
    match spec {
        Spec::Poly(degree) => {
            let terms = exponents(dim, degree);
            let a = DMatrix::from_fn(train.len(), terms.len(), |r, c| {
                basis::poly_row(&terms[c..=c], &p.u[train[r]])[0]
            });
            let y: Vec<f64> = train.iter().map(|&i| p.g[i]).collect();
            let mut rows = Vec::new();
            for &(kind, j) in &p.constraints {
                if kind == ConstraintKind::Positive && p.response_tf == Transform::Log {
                    continue; // exp f > 0 always
                }
                for q in &p.grid {
                    rows.push(match (kind, j) {
                        (ConstraintKind::NonDecreasing, Some(j)) => {
                            basis::poly_row_deriv(&terms, q, j)
                        }
                        _ => basis::poly_row(&terms, q),
                    });
                }
            }
            let s = qp::solve(&a, &y, &rows).map_err(|e| e.to_string())?;
            Ok((
                Surface::Poly {
                    degree,
                    terms,
                    coefficients: s.coef,
                },
                s.active,
            ))
        }
        Spec::Rbf(lambda) => {
            let m = train.len();
            let k = m + dim + 1;
            let mut a = DMatrix::zeros(k, k);
            for r in 0..m {
                for c in 0..m {
                    a[(r, c)] = basis::phi(basis::dist(&p.u[train[r]], &p.u[train[c]]));
                }
                a[(r, r)] += lambda;
                a[(r, m)] = 1.0;
                a[(m, r)] = 1.0;
                for d in 0..dim {
                    a[(r, m + 1 + d)] = p.u[train[r]][d];
                    a[(m + 1 + d, r)] = p.u[train[r]][d];
                }
            }
            let mut b = DVector::zeros(k);
            for r in 0..m {
                b[r] = p.g[train[r]];
            }
            let lu = a.clone().lu();
            let sol = lu
                .solve(&b)
                .filter(|s| s.iter().all(|v| v.is_finite()))
                .ok_or("singular interpolation system (repeated points?)")?;
            // residual check: a near-singular system gives garbage silently
            let res = (&a * &sol - &b).norm();
            if !(res <= 1e-6 * b.norm().max(1e-300)) {
                return Err("ill-conditioned interpolation system (repeated points?)".into());
            }
            Ok((
                Surface::Rbf {
                    basis: "cubic r^3 + linear tail".into(),
                    smoothing: lambda,
                    centers: train.iter().map(|&i| p.u[i].clone()).collect(),
                    weights: sol.rows(0, m).iter().copied().collect(),
                    tail: sol.rows(m, dim + 1).iter().copied().collect(),
                },
                vec![],
            ))
        }
    }
}

fn constraint_reports(
    p: &Prepared,
    inputs: &[Input],
    active: &[bool],
    log: bool,
) -> Vec<ConstraintReport> {
    let mut out = Vec::new();
    let mut offset = 0;
    for &(kind, j) in &p.constraints {
        let implied = kind == ConstraintKind::Positive && log;
        let flags: &[bool] = if implied || active.is_empty() {
            &[]
        } else {
            let f = &active[offset..offset + p.grid.len()];
            offset += p.grid.len();
            f
        };
        let points: Vec<BTreeMap<String, f64>> = p
            .grid
            .iter()
            .zip(flags)
            .filter(|(_, a)| **a)
            .take(20)
            .map(|(q, _)| {
                inputs
                    .iter()
                    .zip(q)
                    .map(|(i, &u)| (i.name.clone(), i.transform.invert(i.scale.from_unit(u))))
                    .collect()
            })
            .collect();
        out.push(ConstraintReport {
            kind,
            input: j.map(|j| inputs[j].name.clone()),
            grid_per_input: p.grid_per_input,
            grid_points: p.grid.len(),
            active: flags.iter().filter(|a| **a).count(),
            active_points: points,
            note: implied.then(|| "implied by the log response (exp f > 0)".into()),
        });
    }
    out
}

/// Comparison of a limit on a response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    Le,
    Ge,
}

/// A limit `response <= value` or `response >= value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub response: String,
    pub cmp: Cmp,
    pub value: f64,
}

impl Limit {
    fn holds(&self, v: f64) -> bool {
        match self.cmp {
            Cmp::Le => v <= self.value,
            Cmp::Ge => v >= self.value,
        }
    }

    pub fn describe(&self) -> String {
        let op = match self.cmp {
            Cmp::Le => "<=",
            Cmp::Ge => ">=",
        };
        format!("{} {op} {}", self.response, self.value)
    }
}

/// Answer of an inverse question.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseAnswer {
    /// The value of the solved-for input.
    pub value: f64,
    /// The limit that stops it, or `None` when the box edge does.
    pub binding: Option<String>,
    /// Predictions of every model at the answer.
    pub prediction: BTreeMap<String, f64>,
    pub warnings: Vec<Extrapolation>,
}

/// The largest (`maximise`) or smallest value of input `var` within the box (intersection over
/// the models of the limited responses) such that every limit holds, the other inputs fixed by
/// `at`. Scan of 401 points, then 100 bisections between the last feasible and the first
/// infeasible point.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
pub fn solve_inverse(
    models: &[Model],
    var: &str,
    maximise: bool,
    limits: &[Limit],
    at: &BTreeMap<String, f64>,
) -> Result<InverseAnswer, SurrogateError> {
    if limits.is_empty() {
        return Err(SurrogateError::NoLimits);
    }
    let mut used: Vec<&Model> = Vec::new();
    for l in limits {
        let m = models
            .iter()
            .find(|m| m.response.name == l.response)
            .ok_or_else(|| SurrogateError::NoModelOf {
                response: l.response.clone(),
                available: models
                    .iter()
                    .map(|m| m.response.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        if m.input_index(var).is_none() {
            return Err(SurrogateError::NotAnInput {
                var: var.into(),
                response: m.response.name.clone(),
                inputs: m.input_names().join(", "),
            });
        }
        used.push(m);
    }
    if at.contains_key(var) {
        return Err(SurrogateError::SolvedForIsFixed { var: var.into() });
    }
    let (lo, hi) = used
        .iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), m| {
            let i = &m.inputs[m.input_index(var).expect("checked")];
            (a.max(i.min), b.min(i.max))
        });
    if !(hi >= lo) {
        return Err(SurrogateError::BoxesDisjoint { var: var.into() });
    }
    let mut warnings = Vec::new();
    let eval =
        |v: f64, warn: Option<&mut Vec<Extrapolation>>| -> Result<Vec<f64>, SurrogateError> {
            let mut pt = at.clone();
            pt.insert(var.into(), v);
            let mut out = Vec::new();
            let mut ws = Vec::new();
            for m in &used {
                let (x, w) = m.point(&pt)?;
                ws.extend(w);
                out.push(m.predict(&x));
            }
            if let Some(dst) = warn {
                for w in ws {
                    if !dst.contains(&w) {
                        dst.push(w);
                    }
                }
            }
            Ok(out)
        };
    let first_violated = |vals: &[f64]| limits.iter().zip(vals).position(|(l, &v)| !l.holds(v));
    let steps = 400;
    let xs: Vec<f64> = (0..=steps)
        .map(|k| {
            let t = k as f64 / steps as f64;
            if maximise {
                hi - t * (hi - lo)
            } else {
                lo + t * (hi - lo)
            }
        })
        .collect();
    // scan from the preferred end: the first feasible point bounds the answer
    let mut found = None;
    for (k, &x) in xs.iter().enumerate() {
        let vals = eval(x, if k == 0 { Some(&mut warnings) } else { None })?;
        if first_violated(&vals).is_none() {
            found = Some(k);
            break;
        }
    }
    let k = found.ok_or_else(|| SurrogateError::NoSolution {
        var: var.into(),
        lo,
        hi,
        limits: limits
            .iter()
            .map(Limit::describe)
            .collect::<Vec<_>>()
            .join(" and "),
    })?;
    let (value, binding) = if k == 0 {
        (xs[0], None)
    } else {
        let (mut good, mut bad) = (xs[k], xs[k - 1]);
        let mut which = first_violated(&eval(bad, None)?).expect("infeasible");
        for _ in 0..100 {
            let mid = 0.5 * (good + bad);
            if mid == good || mid == bad {
                break;
            }
            match first_violated(&eval(mid, None)?) {
                None => good = mid,
                Some(w) => {
                    bad = mid;
                    which = w;
                }
            }
        }
        (good, Some(limits[which].describe()))
    };
    let mut pt = at.clone();
    pt.insert(var.into(), value);
    let mut prediction = BTreeMap::new();
    for m in models {
        if let Ok((x, w)) = m.point(&pt) {
            prediction.insert(m.response.name.clone(), m.predict(&x));
            for w in w {
                if !warnings.contains(&w) {
                    warnings.push(w);
                }
            }
        }
    }
    Ok(InverseAnswer {
        value,
        binding,
        prediction,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(f: impl Fn(f64, f64) -> f64) -> Dataset {
        let mut x = vec![];
        let mut y = vec![];
        for i in 0..6 {
            for j in 0..5 {
                let (a, b) = (1.0 + i as f64, 10.0 + 3.0 * j as f64);
                x.push(vec![a, b]);
                y.push(f(a, b));
            }
        }
        Dataset {
            inputs: vec!["a_kg".into(), "b_m_s".into()],
            response: "y_s".into(),
            x,
            y,
            skipped: vec![],
        }
    }

    #[test]
    fn quadratic_is_chosen_and_exact() {
        let d = data(|a, b| 1.0 + 2.0 * a - 0.5 * b + 0.1 * a * b + 0.3 * a * a);
        let m = fit(&d, &FitOptions::default()).unwrap();
        assert!(m.quality.cv_rmse < 1e-8, "{}", m.summary());
        assert!(m.predict(&[2.5, 12.0]) - (1.0 + 5.0 - 6.0 + 3.0 + 0.3 * 6.25) < 1e-9);
        assert_eq!(m.inputs[1].unit, "m/s");
    }

    #[test]
    fn inverse_finds_the_boundary() {
        let d = data(|a, b| a * b);
        let m = fit(
            &d,
            &FitOptions {
                family: Family::Poly,
                degree: Some(2),
                ..FitOptions::default()
            },
        )
        .unwrap();
        let at = BTreeMap::from([("b_m_s".to_string(), 20.0)]);
        let lim = [Limit {
            response: "y_s".into(),
            cmp: Cmp::Le,
            value: 50.0,
        }];
        let r = solve_inverse(std::slice::from_ref(&m), "a_kg", true, &lim, &at).unwrap();
        assert!((r.value - 2.5).abs() < 1e-9, "{r:?}");
        assert!(r.binding.is_some());
        let lim = [Limit {
            response: "y_s".into(),
            cmp: Cmp::Le,
            value: 1e6,
        }];
        let r = solve_inverse(&[m], "a_kg", true, &lim, &at).unwrap();
        assert_eq!((r.value, r.binding), (6.0, None));
    }

    #[test]
    fn grid_and_folds() {
        assert_eq!(tensor_grid(2, 3).len(), 9);
        assert_eq!(folds(5).len(), 5);
        let f = folds(205);
        assert_eq!(f.len(), 10);
        assert_eq!(f.iter().map(Vec::len).sum::<usize>(), 205);
    }
}
