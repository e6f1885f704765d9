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
//! Kriging ([`crate::numerics::kriging`]): Gaussian-process regression with a squared-exponential or Matérn 5/2
//! correlation and a constant, linear, quadratic or cubic trend, hyperparameters by maximum likelihood
//! with restarts, and a standard error at every point; offered up to 400 points. Under shape
//! constraints a kriging surface is checked at the constraint grid, not constrained: one that
//! breaks them there is not chosen.
//! Family, degree, smoothing λ, kernel and trend are chosen by cross-validation (leave-one-out for n ≤ 200,
//! else 10-fold with folds i mod 10; on a grid also each inner level of an input left out, the
//! rows at one value together: `cross_validation`), unless given; the chosen candidate's cross-validated
//! figures are its reported quality ([`quality`], paper eqs. 13–14). With `log`, every input and
//! the response are fitted as logarithms (a power-law surface: `ln y = f(ln x)`).
//!
//! Inverse questions ([`solve_inverse`]): the largest/smallest value of one input within the
//! box such that the predicted responses meet limits, the other inputs fixed — by a scan of 401
//! points and bisection on the first violated limit.
//!
//! No I/O: the CLI (`advisor fit`, `advisor predict`) reads and writes the files.
//!
//! Files by concept: `data` (the rows fitted), `model` (the fitted model and its file), `fit`
//! (scaling, constraints, candidates, the fits themselves), `cross_validation` (folds and the
//! selection), `inverse` (questions answered with a model), [`basis`] and [`quality`].

pub mod basis;
mod cross_validation;
mod data;
mod fit;
mod inverse;
mod model;
pub mod quality;

pub use data::{column_unit, Dataset};
pub use fit::{fit, Family, FitOptions, KRIGING_MAX_POINTS, RBF_MAX_POINTS};
pub use inverse::{solve_inverse, Cmp, InverseAnswer, Limit};
pub use model::{
    Candidate, ConstraintKind, ConstraintReport, ErrorBasis, Model, ModelFile, ModelInput,
    NotFitted, Response, Surface,
};

use crate::spelling::{Describe, Plain, Setting, Spelling};

/// Identifies the file format of a model file.
pub(crate) const FORMAT: &str = "advisor-surrogate/1";

/// Errors of fitting and evaluating surrogates; each names the column, row or setting at fault.
#[derive(Debug, Clone, PartialEq)]
pub enum SurrogateError {
    /// A column the data does not have.
    UnknownColumn {
        /// The column asked for.
        column: String,
        /// The data's columns, listed.
        available: String,
    },
    /// A cell that is not a finite number.
    BadValue {
        /// The data row (1-based).
        row: usize,
        /// The line in the file.
        line: usize,
        /// The column.
        column: String,
        /// The cell as given.
        text: String,
    },
    /// A log fit of a column with a value ≤ 0.
    NonPositive {
        /// The column.
        column: String,
        /// The row with the value.
        row: usize,
        /// The value.
        value: f64,
    },
    /// An input that does not vary over the data.
    Constant {
        /// The input's column.
        column: String,
        /// Its one value.
        value: f64,
    },
    /// Fewer data points than the model's coefficients need.
    TooFewPoints {
        /// The model (family and degree).
        what: String,
        /// Its coefficients.
        terms: usize,
        /// Data points it needs (cross-validation leaves some out).
        need: usize,
        /// Data points given.
        n: usize,
    },
    /// No input column given.
    NoInputs,
    /// An input given twice, or also the response.
    RepeatedInput {
        /// The column.
        column: String,
    },
    /// No row matches the filters (the first filter's column).
    NoRowMatches {
        /// The first filter's column.
        column: String,
    },
    /// No data rows for a response.
    NoData {
        /// The response.
        response: String,
    },
    /// A polynomial degree outside 1 to 4.
    DegreeOutOfRange {
        /// The degree given.
        degree: usize,
    },
    /// `degree` with a family other than poly.
    DegreeWithFamily {
        /// The family given.
        family: Family,
    },
    /// A monotone constraint on a column that is not an input.
    MonotoneNotInput {
        /// The column.
        column: String,
        /// The inputs, listed.
        inputs: String,
    },
    /// Shape constraints on more inputs than the grid supports.
    TooManyShapedInputs {
        /// The number of shaped inputs.
        dim: usize,
    },
    /// More points than the dense RBF interpolant handles.
    RbfTooManyPoints {
        /// Data points given.
        n: usize,
    },
    /// More points than the kriging likelihood search handles.
    KrigingTooManyPoints {
        /// Data points given.
        n: usize,
    },
    /// `kernel` or `trend` without `family kriging`.
    KrigingOptionWithFamily,
    /// A kriging trend degree outside 0 to 3.
    TrendOutOfRange {
        /// The degree given.
        degree: usize,
    },
    /// No candidate meets the shape constraints (every one was a kriging surface that breaks
    /// them at the grid).
    ShapeNotMet {
        /// The response.
        response: String,
    },
    /// Shape constraints asked of an RBF fit (they constrain polynomial fits).
    ShapedRbf,
    /// A fit failed numerically.
    Numerical {
        /// The response.
        response: String,
        /// The model being fitted.
        what: String,
        /// The numerical failure.
        cause: String,
    },
    /// A file that is not a model file.
    NotAModelFile {
        /// Why it is not.
        cause: String,
    },
    /// A model file of another format.
    WrongFormat {
        /// The format found.
        found: String,
    },
    /// A model whose parts do not fit together.
    Malformed {
        /// The response of the model.
        response: String,
        /// Which part does not fit.
        what: &'static str,
    },
    /// An inverse question without a limit (`subject_to`).
    NoLimits,
    /// A limit on a response the model file has no model of.
    NoModelOf {
        /// The response.
        response: String,
        /// The responses the file has, listed.
        available: String,
    },
    /// The input solved for is not an input of a model.
    NotAnInput {
        /// The input solved for.
        var: String,
        /// The model's response.
        response: String,
        /// The model's inputs, listed.
        inputs: String,
    },
    /// The input solved for is also fixed.
    SolvedForIsFixed {
        /// The input.
        var: String,
    },
    /// No value given for an input of a model.
    MissingInput {
        /// The input.
        input: String,
        /// The model's response.
        response: String,
        /// The model's inputs, listed.
        inputs: String,
    },
    /// A value ≤ 0 for an input of a log model.
    NonPositiveAt {
        /// The input.
        input: String,
        /// The value given.
        value: f64,
    },
    /// An inverse question has no answer inside the box: the models' boxes do not overlap.
    BoxesDisjoint {
        /// The input solved for.
        var: String,
    },
    /// An inverse question has no answer inside the box: no value meets the limits.
    NoSolution {
        /// The input solved for.
        var: String,
        /// Lower end of the box searched.
        lo: f64,
        /// Upper end of the box searched.
        hi: f64,
        /// The limits, as given.
        limits: String,
    },
}

impl SurrogateError {
    /// True when the question has no answer (a result, not bad input).
    pub(crate) fn is_infeasible(&self) -> bool {
        matches!(self, Self::BoxesDisjoint { .. } | Self::NoSolution { .. })
    }
}

impl Describe for SurrogateError {
    fn describe(&self, s: &dyn Spelling) -> String {
        // The messages by what they are about, each group a function of its own.
        self.data_message(s)
            .or_else(|| self.fit_message(s))
            .or_else(|| self.model_message(s))
            .unwrap_or_else(|| format!("{self:?}"))
    }
}

impl SurrogateError {
    /// The message of an error about the data and the columns (the table read, the inputs and
    /// filters chosen); `None` for the others.
    fn data_message(&self, s: &dyn Spelling) -> Option<String> {
        let name = |n| s.spell(Setting::Name(n));
        Some(match self {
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
            _ => return None,
        })
    }

    /// The message of an error about the fit's settings (family, degree, kernel, trend, shape
    /// constraints) or the fit itself; `None` for the others.
    fn fit_message(&self, s: &dyn Spelling) -> Option<String> {
        let name = |n| s.spell(Setting::Name(n));
        let value = |n, v: &str| s.spell(Setting::Value(n, v));
        Some(match self {
            Self::DegreeOutOfRange { degree } => {
                format!("{}: must be 1 to 4", value("degree", &degree.to_string()))
            }
            Self::DegreeWithFamily { family } => format!(
                "{} applies to {}, not {}",
                name("degree"),
                value("family", "poly"),
                match family {
                    Family::Rbf => "rbf",
                    Family::Kriging => "kriging",
                    Family::Auto | Family::Poly => "this family",
                }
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
            Self::KrigingTooManyPoints { n } => format!(
                "{}: {n} points is more than its likelihood search handles ({KRIGING_MAX_POINTS}); use {} or thin the data with {}",
                value("family", "kriging"),
                value("family", "poly"),
                name("filter")
            ),
            Self::KrigingOptionWithFamily => format!(
                "{} and {} apply to {} only",
                name("kernel"),
                name("trend"),
                value("family", "kriging")
            ),
            Self::TrendOutOfRange { degree } => format!(
                "{}: the trend's degree is {}",
                value("trend", &degree.to_string()),
                crate::numerics::kriging::trend_degrees_in_words()
            ),
            Self::ShapeNotMet { response } => format!(
                "no candidate model of '{response}' meets the shape constraints ({}/{}): use {}",
                name("monotone"),
                name("positive"),
                value("family", "poly")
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
            _ => return None,
        })
    }

    /// The message of an error about a model file or the inverse question asked of it
    /// (`subject_to`, `solve_for`, `at`); `None` for the others.
    fn model_message(&self, s: &dyn Spelling) -> Option<String> {
        let name = |n| s.spell(Setting::Name(n));
        let value = |n, v: &str| s.spell(Setting::Value(n, v));
        Some(match self {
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
            Self::NoSolution {
                var,
                lo,
                hi,
                limits,
            } => {
                format!("no value of '{var}' in [{lo}, {hi}] meets {limits} at the given point")
            }
            _ => return None,
        })
    }
}

impl std::fmt::Display for SurrogateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

impl std::error::Error for SurrogateError {}

/// Append each of `items` that `dst` does not hold yet, in order: every warning said once,
/// however many models or points raise it.
pub(crate) fn extend_once<T: PartialEq>(dst: &mut Vec<T>, items: impl IntoIterator<Item = T>) {
    for item in items {
        if !dst.contains(&item) {
            dst.push(item);
        }
    }
}

/// A point outside the box a model was fitted on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Extrapolation {
    /// The input outside the box.
    pub input: String,
    /// Its value, in `unit`.
    pub value: f64,
    /// The smallest value of the input in the data, in `unit`.
    pub min: f64,
    /// The largest value of the input in the data, in `unit`.
    pub max: f64,
    /// The input's SI unit, from its column name.
    pub unit: String,
    /// The response whose model it is.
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

/// Test data: y = f(a, b) on a 6 × 5 grid, a = 1…6 kg, b = 10…22 m/s.
#[cfg(test)]
fn test_data(f: impl Fn(f64, f64) -> f64) -> Dataset {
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
