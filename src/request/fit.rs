//! The fit and predict requests: surrogate models of a sweep's rows (`advisor fit`) and what
//! they answer (`advisor predict`: predictions at a point, or the largest or smallest value of
//! one input whose predicted responses meet limits).
//!
//! A fit takes the text of a sweep CSV and one model per response; its rules: a degree implies
//! the polynomial family (unless the RBF is asked for), a contour is drawn on the heat map of a
//! fit of two inputs only and takes one level per response, `COL=VALUE` and `RESP<=Q` carry
//! the unit of the column their name ends in (`mass_kg=47kg`, `peak_pressure_pa<=20.63MPa`).
//! Its figures: one input, the fitted curve with the data; two inputs, the heat map of the
//! surface (with the contour) and the slices with the data. A model whose coefficients are not
//! finite is refused (predict could not read it back).

use super::input::{flag, names, text, whole, Input, Value};
use super::{Answer, ExitStatus, RequestError};
use crate::numerics::kriging::Kernel;
use crate::numerics::table::{column_dim, Table};
use crate::problem::{Field, InputError};
use crate::report::surrogate as plot;
use crate::surrogate::{
    self, Cmp, Dataset, ErrorBasis, Extrapolation, Family, FitOptions, Limit, Model, ModelFile,
    SurrogateError,
};
use crate::units::{parse_quantity, quote};
use crate::validate::measured::MAX_MEASURED_SI;
use std::collections::BTreeMap;

/// The options of a fit request.
pub const FIT_OPTIONS: &[&str] = &[
    "response", "inputs", "family", "degree", "kernel", "trend", "log", "monotone", "positive",
    "filter", "plot", "contour",
];
/// The options of a predict request.
pub const PREDICT_OPTIONS: &[&str] = &["at", "solve_for", "goal", "subject_to"];
/// The model families by name (`auto` chooses by cross-validation).
pub(crate) const FAMILIES: [&str; 4] = ["auto", "poly", "rbf", "kriging"];
/// Kriging's trends by name, constant to cubic (the degree is the index): the choices of the
/// `trend` option.
pub use crate::numerics::kriging::TREND_NAMES;
/// Kriging's correlation functions by name.
pub(crate) const KERNELS: [&str; 2] = ["squared-exponential", "matern52"];
/// The polynomial degrees a fit may be given.
pub(crate) const DEGREES: (u64, u64) = (1, 4);
/// What an inverse question asks for: the largest value (default) or the smallest.
pub(crate) const GOALS: [&str; 2] = ["max", "min"];
/// Cells per side of the fitted-surface heat map of a fit of two inputs.
pub(crate) const SURFACE_CELLS: usize = 15;

/// Where the rows of a fit come from: the text of a sweep CSV and its name for messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// The CSV text.
    pub text: String,
    /// Its name, for messages.
    pub origin: String,
}

/// A surrogate fit, typed and SI.
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// The data's name, for messages.
    pub origin: String,
    /// The rows read.
    pub table: Table,
    /// The columns to fit.
    pub responses: Vec<String>,
    /// The columns they are fitted on.
    pub inputs: Vec<String>,
    /// How to fit.
    pub options: FitOptions,
    /// `(column, SI value)` the rows must match.
    pub filters: Vec<(String, f64)>,
    /// Draw the figures.
    pub plot: bool,
    /// The heat map's iso-line of each response (SI), empty for none.
    pub contour: Vec<f64>,
}

/// A value of `column` in the unit its name ends in (`_kg`, `_pa`, ...).
fn column_value(v: &str, column: &str, field: Field) -> Result<f64, InputError> {
    parse_quantity(v, column_dim(column)).map_err(|cause| InputError::unit(field, cause))
}

/// `COL=VALUE` items (a text `a=1,b=2` or a list of them), each in its column's unit; a column
/// given twice is refused.
fn column_values(v: &Value, option: &str) -> Result<BTreeMap<String, f64>, InputError> {
    let field = || Field::option(option);
    let mut out = BTreeMap::new();
    for item in names(v, field())? {
        let (k, x) = item
            .split_once('=')
            .map(|(k, x)| (k.trim(), x.trim()))
            .filter(|(k, x)| !k.is_empty() && !x.is_empty())
            .ok_or_else(|| {
                InputError::bad(
                    field(),
                    format!(
                        "{}: expected COL=VALUE, e.g. ⟨{option}=mass_kg=47⟩",
                        quote(&item)
                    ),
                )
            })?;
        let value = column_value(x, k, Field::item(option, k))?;
        if out.insert(k.to_string(), value).is_some() {
            return Err(InputError::bad(
                field(),
                format!("{} given twice", quote(k)),
            ));
        }
    }
    Ok(out)
}

/// `RESP<=Q` and `RESP>=Q` items (a text or a list).
fn limits(v: &Value) -> Result<Vec<Limit>, InputError> {
    names(v, Field::option("subject_to"))?
        .iter()
        .map(|part| {
            let (resp, cmp, val) = if let Some((a, b)) = part.split_once("<=") {
                (a, Cmp::Le, b)
            } else if let Some((a, b)) = part.split_once(">=") {
                (a, Cmp::Ge, b)
            } else {
                return Err(InputError::bad(
                    Field::option("subject_to"),
                    format!(
                        "{}: expected RESP<=VALUE or RESP>=VALUE, e.g. peak_pressure_pa<=20.63MPa",
                        quote(part)
                    ),
                ));
            };
            let resp = resp.trim();
            Ok(Limit {
                response: resp.into(),
                cmp,
                value: column_value(val.trim(), resp, Field::item("subject_to", resp))?,
            })
        })
        .collect()
}

/// A required list of names.
fn required_names(input: &mut Input, option: &str) -> Result<Vec<String>, InputError> {
    let list = input
        .take(option)
        .map(|v| names(&v, Field::option(option)))
        .transpose()?
        .unwrap_or_default();
    if list.is_empty() {
        return Err(InputError::bad(
            Field::option(option),
            "name at least one column",
        ));
    }
    Ok(list)
}

/// A yes/no option, false when absent.
fn yes(input: &mut Input, option: &str) -> Result<bool, InputError> {
    Ok(input
        .take(option)
        .map(|v| flag(&v, Field::option(option)))
        .transpose()?
        .unwrap_or(false))
}

/// The family: a degree implies the polynomial, a kernel or a trend kriging, unless another
/// family is asked for.
fn family(
    name: Option<String>,
    degree: Option<usize>,
    kriging: bool,
) -> Result<Family, InputError> {
    Ok(match (name.as_deref(), degree) {
        (Some("rbf"), _) => Family::Rbf,
        (Some("kriging"), _) => Family::Kriging,
        (Some("poly"), _) | (None | Some("auto"), Some(_)) => Family::Poly,
        (None | Some("auto"), None) if kriging => Family::Kriging,
        (None | Some("auto"), None) => Family::Auto,
        (Some(other), _) => {
            return Err(InputError::bad_choice(
                Field::option("family"),
                other,
                &FAMILIES.join(", "),
            ))
        }
    })
}

/// The index of an option's name among `names` (`None` when absent).
fn choice(input: &mut Input, option: &str, names: &[&str]) -> Result<Option<usize>, InputError> {
    let Some(v) = input.take(option) else {
        return Ok(None);
    };
    let t = text(&v, Field::option(option))?;
    names
        .iter()
        .position(|n| *n == t)
        .map(Some)
        .ok_or_else(|| InputError::bad_choice(Field::option(option), &t, &names.join(", ")))
}

/// The contour levels, one per response, on the heat map of a fit of two inputs only: refused
/// rather than drawn on a plot it does not belong to or dropped silently.
fn contour_levels(
    v: Option<Value>,
    plot: bool,
    inputs: &[String],
    responses: &[String],
) -> Result<Vec<f64>, InputError> {
    let field = || Field::option("contour");
    let Some(v) = v else {
        return Ok(Vec::new());
    };
    let levels = names(&v, field())?;
    if levels.is_empty() {
        return Ok(Vec::new());
    }
    if !plot {
        return Err(InputError::bad(
            field(),
            "draws on the figure of ⟨plot⟩: give it",
        ));
    }
    if inputs.len() != 2 {
        return Err(InputError::bad(
            field(),
            format!(
                "the iso-line is drawn on the heat map of a fit of 2 inputs; this fit has {} ({})",
                inputs.len(),
                inputs.join(", ")
            ),
        ));
    }
    if levels.len() != responses.len() {
        return Err(InputError::bad(
            field(),
            format!(
                "give one level per ⟨response⟩ ({} given for {}: {}), e.g. ⟨contour=20.63MPa,0.183s⟩",
                levels.len(),
                responses.len(),
                responses.join(", ")
            ),
        ));
    }
    levels
        .iter()
        .zip(responses)
        .map(|(q, r)| column_value(q, r, field()))
        .collect()
}

impl FitRequest {
    /// The fit a door was given: the data's text, the options by name.
    pub fn from_input(data: &Data, mut input: Input) -> Result<Self, RequestError> {
        let responses = required_names(&mut input, "response")?;
        let inputs = required_names(&mut input, "inputs")?;
        let degree = input
            .take("degree")
            .map(|v| whole(&v, Field::option("degree"), DEGREES.0, DEGREES.1))
            .transpose()?
            .map(|d| d as usize);
        let family_name = input
            .take("family")
            .map(|v| text(&v, Field::option("family")))
            .transpose()?;
        let kernel = match choice(&mut input, "kernel", &KERNELS)? {
            Some(0) => Some(Kernel::SquaredExponential),
            Some(_) => Some(Kernel::Matern52),
            None => None,
        };
        let trend = choice(&mut input, "trend", &TREND_NAMES)?;
        let options = FitOptions {
            family: family(family_name, degree, kernel.is_some() || trend.is_some())?,
            degree,
            kernel,
            trend,
            log: yes(&mut input, "log")?,
            monotone: input
                .take("monotone")
                .map(|v| names(&v, Field::option("monotone")))
                .transpose()?
                .unwrap_or_default(),
            positive: yes(&mut input, "positive")?,
        };
        let mut filters = Vec::new();
        for v in input.take_all("filter") {
            filters.extend(column_values(&v, "filter")?);
        }
        let plot = yes(&mut input, "plot")?;
        let contour = contour_levels(input.take("contour"), plot, &inputs, &responses)?;
        unknown_options(input, FIT_OPTIONS)?;
        let table = Table::from_csv(&data.text).map_err(|e| RequestError::Data {
            origin: data.origin.clone(),
            message: e.to_string(),
        })?;
        Ok(Self {
            origin: data.origin.clone(),
            table,
            responses,
            inputs,
            options,
            filters,
            plot,
            contour,
        })
    }

    /// Fit every response, and draw the figures when asked.
    pub fn run(&self) -> Result<FitAnswer, RequestError> {
        let in_data = |e: SurrogateError| surrogate_error(&self.origin, e);
        let mut models = Vec::new();
        let mut figures = Vec::new();
        for (k, response) in self.responses.iter().enumerate() {
            let data = Dataset::from_table(&self.table, &self.inputs, response, &self.filters)
                .map_err(in_data)?;
            let model = surrogate::fit(&data, &self.options).map_err(in_data)?;
            if self.plot {
                let several = self.responses.len() > 1;
                let name = several.then(|| response.clone());
                figures.extend(self.figures(&model, &data, name, self.contour.get(k).copied())?);
            }
            models.push(model);
        }
        let file = ModelFile::new(&self.origin, models);
        // Data of absurd magnitude (1e200) can give coefficients that are not finite: no such
        // file is written.
        file.check().map_err(|e| {
            InputError::bad(
                Field::option("data"),
                format!(
                    "{}: the fit is not usable: {} (are the values of a sensible magnitude?)",
                    self.origin,
                    crate::spelling::Describe::describe(&e, &crate::spelling::Plain)
                ),
            )
        })?;
        Ok(FitAnswer { file, figures })
    }

    /// The figures of one model (`response`: its name when the fit has several).
    fn figures(
        &self,
        model: &Model,
        data: &Dataset,
        response: Option<String>,
        level: Option<f64>,
    ) -> Result<Vec<FitFigure>, RequestError> {
        let figure = |slices: bool, svg: String, outside| FitFigure {
            response: response.clone(),
            slices,
            svg,
            contour_outside: outside,
        };
        Ok(match model.inputs.len() {
            1 => vec![figure(
                false,
                plot::curve_svg(model, data, &self.filters)?,
                None,
            )],
            2 => {
                let outside = level
                    .and_then(|l| plot::contour_outside(model, SURFACE_CELLS, l))
                    .map(|(lo, hi)| (level.unwrap_or_default(), lo, hi));
                vec![
                    figure(
                        false,
                        plot::surface_svg(model, SURFACE_CELLS, level)?,
                        outside,
                    ),
                    figure(true, plot::slices_svg(model, data)?, None),
                ]
            }
            n => {
                return Err(InputError::bad(
                    Field::option("plot"),
                    format!("draws fits of 1 or 2 inputs, not {n}"),
                )
                .into())
            }
        })
    }
}

/// A surrogate error about the file named `origin`.
fn surrogate_error(origin: &str, error: SurrogateError) -> RequestError {
    RequestError::Surrogate {
        context: format!("{origin}: "),
        error,
    }
}

/// Refuse the options left in `input` (a fit or a prediction has no problem parameters).
fn unknown_options(input: Input, options: &[&'static str]) -> Result<(), InputError> {
    match input.names().first() {
        Some(name) => Err(InputError::bad(
            Field::None,
            format!(
                "unknown option {} (options: {})",
                quote(name),
                options.join(", ")
            ),
        )),
        None => Ok(()),
    }
}

/// A figure of a fit: of one response (`response`: its name when the fit has several), the
/// surface or curve, or the slices; `contour_outside`: the level asked and the fitted range
/// over the data box when the level lies outside it (the heat map then has no iso-line).
#[derive(Debug, Clone, PartialEq)]
pub struct FitFigure {
    /// The response drawn (`None`: every response).
    pub response: Option<String>,
    /// Whether the figure shows slices rather than a surface or curve.
    pub slices: bool,
    /// The figure as SVG.
    pub svg: String,
    /// The level asked and the fitted range `(level, lo, hi)`, when the level lies outside it.
    pub contour_outside: Option<(f64, f64, f64)>,
}

/// The answer of a fit: the model file and the figures.
#[derive(Debug, Clone)]
pub struct FitAnswer {
    /// The model file.
    pub file: ModelFile,
    /// The figures.
    pub figures: Vec<FitFigure>,
}

impl serde::Serialize for FitAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.file.serialize(s)
    }
}

impl Answer for FitAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}

/// A prediction, typed and SI.
#[derive(Debug, Clone)]
pub struct PredictRequest {
    /// One model per response.
    pub models: Vec<Model>,
    /// The files the models came from, for messages.
    pub origins: Vec<String>,
    /// The inputs given, SI, by name.
    pub at: BTreeMap<String, f64>,
    /// An inverse question: the input solved for, the largest value (else the smallest), the
    /// limits on the responses.
    pub inverse: Option<(String, bool, Vec<Limit>)>,
}

impl PredictRequest {
    /// The prediction a door was given: the model files' texts with their names, the options
    /// by name.
    pub fn from_input(files: &[Data], mut input: Input) -> Result<Self, RequestError> {
        let mut models = Vec::new();
        for f in files {
            let file = ModelFile::from_json(&f.text).map_err(|e| surrogate_error(&f.origin, e))?;
            models.extend(file.models);
        }
        let mut at = BTreeMap::new();
        for v in input.take_all("at") {
            at.extend(column_values(&v, "at")?);
        }
        let solve_for = input
            .take("solve_for")
            .map(|v| text(&v, Field::option("solve_for")))
            .transpose()?;
        let goal = input
            .take("goal")
            .map(|v| text(&v, Field::option("goal")))
            .transpose()?;
        let maximise = match goal.as_deref() {
            None | Some("max") => true,
            Some("min") => false,
            Some(other) => {
                return Err(
                    InputError::bad_choice(Field::option("goal"), other, &GOALS.join(", ")).into(),
                )
            }
        };
        let subject_to = input.take("subject_to").map(|v| limits(&v)).transpose()?;
        unknown_options(input, PREDICT_OPTIONS)?;
        let inverse = match (solve_for, subject_to) {
            (Some(var), Some(limits)) => Some((var, maximise, limits)),
            (Some(_), None) => return Err(InputError::bad(
                Field::option("solve_for"),
                "needs the limits of ⟨subject_to⟩, e.g. ⟨subject_to=peak_pressure_pa<=20.63MPa⟩",
            )
            .into()),
            (None, Some(_)) => {
                return Err(InputError::bad(
                    Field::option("subject_to"),
                    "limits the input of ⟨solve_for⟩: give it",
                )
                .into())
            }
            (None, None) => None,
        };
        Ok(Self {
            models,
            origins: files.iter().map(|f| f.origin.clone()).collect(),
            at,
            inverse,
        })
    }

    /// Evaluate every model at the point, or answer the inverse question.
    pub fn run(&self) -> Result<PredictAnswer, RequestError> {
        let usage = |e: SurrogateError| RequestError::Surrogate {
            context: String::new(),
            error: e,
        };
        if let Some((var, maximise, limits)) = &self.inverse {
            let ans = surrogate::solve_inverse(&self.models, var, *maximise, limits, &self.at)
                .map_err(usage)?;
            return Ok(PredictAnswer {
                inverse: Some(Inverse {
                    solve_for: var.clone(),
                    goal: if *maximise { "max" } else { "min" },
                    subject_to: limits.iter().map(Limit::describe).collect(),
                    solution: BTreeMap::from([(var.clone(), ans.value)]),
                    binding: ans.binding,
                }),
                at: self.at.clone(),
                prediction: ans.prediction,
                errors: None,
                extrapolation: texts(&ans.warnings),
            });
        }
        self.check_point()?;
        let mut prediction = BTreeMap::new();
        let mut errors = Errors::default();
        let mut warnings: Vec<Extrapolation> = Vec::new();
        for m in &self.models {
            let (x, w) = m.point(&self.at).map_err(usage)?;
            let y = m.predict(&x);
            if !(y.is_finite() && y.abs() <= MAX_MEASURED_SI) {
                // A hand-edited or damaged model (huge coefficients): no number to give, as
                // nothing fitted to measurable data predicts beyond what can be measured.
                return Err(InputError::bad(
                    Field::option("model"),
                    format!(
                        "{}: the model of '{}' gives {y:e} at this point, beyond any measurable \
                         value (at most {MAX_MEASURED_SI:e} in SI units): the model file is damaged, fit it again",
                        self.origins.join(", "),
                        m.response.name
                    ),
                )
                .into());
            }
            prediction.insert(m.response.name.clone(), y);
            let (se, basis) = m.standard_error(&x);
            errors.standard_error.insert(m.response.name.clone(), se);
            errors
                .standard_error_basis
                .insert(m.response.name.clone(), basis);
            // Each extrapolation once, in the models' order.
            surrogate::extend_once(&mut warnings, w);
        }
        Ok(PredictAnswer {
            inverse: None,
            at: self.at.clone(),
            prediction,
            errors: Some(errors),
            extrapolation: texts(&warnings),
        })
    }

    /// A prediction needs a point, every input of which some model takes.
    fn check_point(&self) -> Result<(), InputError> {
        if self.at.is_empty() {
            return Err(InputError::bad(
                Field::option("at"),
                "give the input values, e.g. ⟨at=mass_kg=47,steady_speed_m_s=1.0⟩",
            ));
        }
        for k in self.at.keys() {
            if !self.models.iter().any(|m| m.input_index(k).is_some()) {
                let inputs: std::collections::BTreeSet<String> =
                    self.models.iter().flat_map(Model::input_names).collect();
                return Err(InputError::bad(
                    Field::option("at"),
                    format!(
                        "'{k}' is not an input of any model (inputs: {})",
                        inputs.into_iter().collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Each extrapolation once, as its sentence.
fn texts(warnings: &[Extrapolation]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    surrogate::extend_once(&mut out, warnings.iter().map(ToString::to_string));
    out
}

/// The inverse question of a prediction and its answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Inverse {
    /// The input solved for (`--solve-for`).
    pub solve_for: String,
    /// `max` or `min`.
    pub goal: &'static str,
    /// The constraints, as given.
    pub subject_to: Vec<String>,
    /// The solved-for input's value.
    pub solution: BTreeMap<String, f64>,
    /// The limit that stops it (`None`: the box edge does).
    pub binding: Option<String>,
}

/// The answer of a prediction: the point, each response predicted there with its standard
/// error, the extrapolation warnings; for an inverse question, the question and its solution (the point then is the
/// fixed inputs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PredictAnswer {
    /// The inverse problem solved (`None`: a forward prediction).
    #[serde(flatten)]
    pub inverse: Option<Inverse>,
    /// The inputs, SI, by name.
    pub at: BTreeMap<String, f64>,
    /// Each response's value at `at`, SI, by name.
    pub prediction: BTreeMap<String, f64>,
    /// The standard errors (`None`: the model gives none).
    #[serde(flatten)]
    pub errors: Option<Errors>,
    /// Inputs outside the data's box.
    pub extrapolation: Vec<String>,
}

/// The standard error of each prediction, and where it comes from (kriging's error at the
/// point, or the fit's cross-validated RMSE).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Errors {
    /// Each response's standard error there (kriging).
    pub standard_error: BTreeMap<String, f64>,
    /// How each error is estimated (`kriging`, `cross_validated`).
    pub standard_error_basis: BTreeMap<String, ErrorBasis>,
}

impl Answer for PredictAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn column_values_carry_their_columns_unit() {
        let v = column_values(&json!("mass_kg=47,peak_pressure_pa=20.63MPa"), "at").unwrap();
        assert_eq!(v["mass_kg"], 47.0);
        assert_eq!(v["peak_pressure_pa"], 20.63e6);
        let e = column_values(&json!("mass_kg=1,mass_kg=2"), "at").unwrap_err();
        assert!(e.to_string().ends_with("\"mass_kg\" given twice"), "{e}");
        let l = limits(&json!("braking_time_s<=0.1s,steady_speed_m_s>=1")).unwrap();
        assert_eq!((l[0].cmp, l[0].value, l[1].cmp), (Cmp::Le, 0.1, Cmp::Ge));
        assert!(limits(&json!("braking_time_s=0.1")).is_err());
    }

    #[test]
    fn a_degree_implies_the_polynomial_unless_the_rbf_is_asked() {
        assert_eq!(family(None, Some(2), false), Ok(Family::Poly));
        assert_eq!(family(Some("rbf".into()), Some(2), false), Ok(Family::Rbf));
        assert_eq!(family(None, None, false), Ok(Family::Auto));
        assert_eq!(family(None, None, true), Ok(Family::Kriging));
        assert!(family(Some("spline".into()), None, false).is_err());
    }

    #[test]
    fn a_contour_needs_a_heat_map_and_one_level_per_response() {
        let two = ["a_kg".to_string(), "b_m_s".to_string()];
        let r = ["y_s".to_string()];
        assert_eq!(
            contour_levels(Some(json!("0.2s")), true, &two, &r),
            Ok(vec![0.2])
        );
        let e = contour_levels(Some(json!("0.2s")), true, &two[..1], &r).unwrap_err();
        assert!(e.to_string().contains("a fit of 2 inputs"), "{e}");
        let e = contour_levels(Some(json!("0.2s,0.3s")), true, &two, &r).unwrap_err();
        assert!(e.to_string().contains("one level per"), "{e}");
    }
}
