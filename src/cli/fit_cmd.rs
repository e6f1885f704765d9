//! `advisor fit` and `advisor predict`: surrogate models of sweep results ([`advisor::surrogate`]).
//!
//! `fit` reads a sweep CSV, fits one model per `--response` and writes them all into one model
//! file (`{"format": "advisor-surrogate/1", "models": [...]}`), printing each model's quality.
//! `predict` evaluates every model of a file at `--at`, or answers an inverse question
//! (`--solve-for COL --max|--min --subject-to RESP<=Q`) by bracketing on the surrogate.

use super::args::{count, Format};
use super::error::CliError;
use super::files;
use super::spelling::FLAGS;
use advisor::numerics::kriging::Kernel;
use advisor::numerics::table::{column_dim, Table};
use advisor::problem::{Field, InputError};
use advisor::report::surrogate as plot;
use advisor::spelling::Describe;
use advisor::surrogate::{
    self, Cmp, Dataset, Family, FitOptions, Limit, Model, ModelFile, SurrogateError,
};
use advisor::units::{format_quantity, parse_quantity};
use advisor::validate::measured::MAX_MEASURED_SI;

/// Cells per side of the fitted-surface heat map (`--plot` of a 2-input fit).
const SURFACE_CELLS: usize = 15;
use clap::{Args, ValueEnum};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `--family`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FamilyArg {
    Auto,
    Poly,
    Rbf,
    Kriging,
}

/// `--kernel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KernelArg {
    /// exp(-s²/2)
    SquaredExponential,
    /// (1 + √5 s + 5 s²/3) exp(-√5 s)
    Matern52,
}

/// `--trend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TrendArg {
    Constant,
    Linear,
    Quadratic,
}

/// `advisor fit` flags.
#[derive(Debug, Args)]
pub struct FitArgs {
    /// CSV written by `advisor sweep` (rows with an `error` are skipped).
    #[arg(long, value_name = "FILE.csv")]
    pub data: PathBuf,
    /// Response column(s), one model each, e.g. peak_pressure_pa,braking_time_s.
    #[arg(
        long,
        value_name = "COL[,COL]",
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub response: Vec<String>,
    /// Input columns, e.g. steady_speed_m_s,mass_kg.
    #[arg(
        long,
        value_name = "COL,...",
        value_delimiter = ',',
        required = true,
        allow_hyphen_values = true
    )]
    pub inputs: Vec<String>,
    /// Model file to write (all responses in one file).
    #[arg(long, value_name = "MODEL.json")]
    pub out: PathBuf,
    /// Model family; auto chooses by cross-validation.
    #[arg(long, value_enum, default_value_t = FamilyArg::Auto, allow_hyphen_values = true)]
    pub family: FamilyArg,
    /// Polynomial total degree 1-4 (implies --family poly); default: chosen by cross-validation.
    #[arg(long, value_name = "N", value_parser = count::<1, 4>, allow_hyphen_values = true)]
    pub degree: Option<usize>,
    /// Kriging's correlation function (implies --family kriging); default: chosen by
    /// cross-validation.
    #[arg(long, value_enum, allow_hyphen_values = true)]
    pub kernel: Option<KernelArg>,
    /// Kriging's trend (implies --family kriging); default: chosen by cross-validation.
    #[arg(long, value_enum, allow_hyphen_values = true)]
    pub trend: Option<TrendArg>,
    /// Fit in log variables: ln y against ln x (a power-law surface).
    #[arg(long)]
    pub log: bool,
    /// Constrain the fit to be non-decreasing in these inputs over the data box.
    #[arg(
        long,
        value_name = "COL,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub monotone: Vec<String>,
    /// Constrain the fit to be >= 0 over the data box.
    #[arg(long)]
    pub positive: bool,
    /// Use only rows where COL equals VALUE, e.g. mass_kg=57; repeatable.
    #[arg(long, value_name = "COL=VALUE", allow_hyphen_values = true)]
    pub filter: Vec<String>,
    /// SVG of the fit: 1 input, curve and data; 2 inputs, heat map of the surface (and
    /// STEM-slices.svg with curves and data). Several responses: STEM-RESPONSE.svg each.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Heat-map plot of a 2-input fit only: draw the iso-line at this value, e.g. 20.63MPa;
    /// one value per --response when there are several (20.63MPa,0.183s).
    #[arg(
        long,
        value_name = "Q[,Q]",
        value_delimiter = ',',
        requires = "plot",
        allow_hyphen_values = true
    )]
    pub contour: Vec<String>,
}

/// `advisor predict` flags.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// Model file written by `advisor fit`; repeatable (the models are pooled).
    #[arg(long, value_name = "MODEL.json", required = true)]
    pub model: Vec<PathBuf>,
    /// Input values, e.g. mass_kg=47,steady_speed_m_s=1.0 (units allowed: mass_kg=47kg).
    #[arg(long, value_name = "COL=VALUE,...", allow_hyphen_values = true)]
    pub at: Option<String>,
    /// Inverse question: the input to solve for (the others are fixed by --at).
    #[arg(
        long,
        value_name = "COL",
        requires = "subject_to",
        allow_hyphen_values = true
    )]
    pub solve_for: Option<String>,
    /// With --solve-for: the largest value meeting the limits (default).
    #[arg(long, conflicts_with = "min")]
    pub max: bool,
    /// With --solve-for: the smallest value meeting the limits.
    #[arg(long)]
    pub min: bool,
    /// Limits on responses, e.g. peak_pressure_pa<=20.63MPa,braking_time_s<=0.1s.
    #[arg(
        long,
        value_name = "RESP<=Q,...",
        requires = "solve_for",
        allow_hyphen_values = true
    )]
    pub subject_to: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json, allow_hyphen_values = true)]
    pub format: Format,
}

fn usage(e: SurrogateError) -> CliError {
    CliError::Surrogate {
        context: String::new(),
        error: e,
    }
}

fn quantity(text: &str, column: &str, field: Field) -> Result<f64, CliError> {
    parse_quantity(text, column_dim(column))
        .map_err(|cause| CliError::from(InputError::unit(field, cause)))
}

/// The `--contour` levels (SI), one per response: refused when no heat map is drawn (a fit of
/// other than 2 inputs) or when several responses do not get one level each, rather than
/// drawing a level on a plot it does not belong to or dropping it silently.
fn contour_levels(args: &FitArgs) -> Result<Vec<f64>, CliError> {
    if args.contour.is_empty() {
        return Ok(Vec::new());
    }
    if args.inputs.len() != 2 {
        return Err(CliError::flag(
            "--contour",
            format!(
                "the iso-line is drawn on the heat map of a fit of 2 inputs; this fit has {} ({})",
                args.inputs.len(),
                args.inputs.join(", ")
            ),
        ));
    }
    if args.contour.len() != args.response.len() {
        return Err(CliError::flag(
            "--contour",
            format!(
                "give one level per --response ({} given for {}: {}), e.g. --contour 20.63MPa,0.183s",
                args.contour.len(),
                args.response.len(),
                args.response.join(", ")
            ),
        ));
    }
    args.contour
        .iter()
        .zip(&args.response)
        .map(|(q, r)| quantity(q, r, Field::option("contour")))
        .collect()
}

/// `COL=VALUE[,COL=VALUE...]` with units from the column suffix.
fn assignments(text: &str, flag: &str) -> Result<BTreeMap<String, f64>, CliError> {
    let mut out = BTreeMap::new();
    for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (k, v) = part
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| {
                CliError::flag(
                    flag,
                    format!(
                        "{}: expected COL=VALUE, e.g. {flag} mass_kg=47",
                        advisor::units::quote(part)
                    ),
                )
            })?;
        let value = quantity(v, k, Field::item(flag.trim_start_matches("--"), k))?;
        if out.insert(k.to_string(), value).is_some() {
            return Err(CliError::flag(
                flag,
                format!("{} given twice", advisor::units::quote(k)),
            ));
        }
    }
    Ok(out)
}

/// `RESP<=Q[,RESP>=Q...]`.
fn limits(text: &str) -> Result<Vec<Limit>, CliError> {
    text.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|part| {
            let (resp, cmp, val) = if let Some((a, b)) = part.split_once("<=") {
                (a, Cmp::Le, b)
            } else if let Some((a, b)) = part.split_once(">=") {
                (a, Cmp::Ge, b)
            } else {
                return Err(CliError::flag(
                    "--subject-to",
                    format!(
                        "{}: expected RESP<=VALUE or RESP>=VALUE, e.g. peak_pressure_pa<=20.63MPa",
                        advisor::units::quote(part)
                    ),
                ));
            };
            let resp = resp.trim();
            Ok(Limit {
                response: resp.into(),
                cmp,
                value: quantity(val.trim(), resp, Field::item("subject_to", resp))?,
            })
        })
        .collect()
}

fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("fit".into(), |s| s.to_string_lossy());
    path.with_file_name(format!("{stem}-{suffix}.svg"))
}

fn write(flag: &str, path: &Path, text: &str) -> Result<(), CliError> {
    Ok(files::write_file(flag, path, text)?)
}

pub fn run_fit(args: &FitArgs) -> Result<String, CliError> {
    files::check_output("--out", &args.out, &[("--data", &args.data)])?;
    let text = files::read_input("--data", &args.data)?;
    let table = Table::from_csv(&text).map_err(|e| CliError::io(&args.data, e))?;
    let filters: Vec<(String, f64)> = args
        .filter
        .iter()
        .map(|f| assignments(f, "--filter"))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    let opts = FitOptions {
        family: match (args.family, args.degree) {
            (FamilyArg::Rbf, _) => Family::Rbf,
            (FamilyArg::Kriging, _) => Family::Kriging,
            (_, Some(_)) | (FamilyArg::Poly, None) => Family::Poly,
            // --kernel or --trend imply kriging, as --degree implies poly.
            (FamilyArg::Auto, None) if args.kernel.is_some() || args.trend.is_some() => {
                Family::Kriging
            }
            (FamilyArg::Auto, None) => Family::Auto,
        },
        degree: args.degree,
        log: args.log,
        monotone: args.monotone.clone(),
        positive: args.positive,
        kernel: args.kernel.map(|k| match k {
            KernelArg::SquaredExponential => Kernel::SquaredExponential,
            KernelArg::Matern52 => Kernel::Matern52,
        }),
        trend: args.trend.map(|t| t as usize),
    };
    let levels = contour_levels(args)?;
    let mut models = Vec::new();
    let mut out = String::new();
    let in_data = |e: SurrogateError| CliError::Surrogate {
        context: format!("{}: ", args.data.display()),
        error: e,
    };
    for (k, response) in args.response.iter().enumerate() {
        let data =
            Dataset::from_table(&table, &args.inputs, response, &filters).map_err(in_data)?;
        let model = surrogate::fit(&data, &opts).map_err(in_data)?;
        out.push_str(&report(&model));
        if let Some(p) = &args.plot {
            let p = if args.response.len() > 1 {
                with_suffix(p, response)
            } else {
                p.clone()
            };
            let draw = |e: advisor::report::plot::PlotError| CliError::io(&p, e);
            match model.inputs.len() {
                1 => write(
                    "--plot",
                    &p,
                    &plot::curve_svg(&model, &data, &filters).map_err(draw)?,
                )?,
                2 => {
                    let level = levels.get(k).copied();
                    write(
                        "--plot",
                        &p,
                        &plot::surface_svg(&model, SURFACE_CELLS, level).map_err(draw)?,
                    )?;
                    if let Some((lo, hi)) =
                        level.and_then(|l| plot::contour_outside(&model, SURFACE_CELLS, l))
                    {
                        let d = column_dim(response);
                        eprintln!(
                            "note: --contour {}: outside the fitted {response} over the data box ({} to {}), so {} has no iso-line",
                            format_quantity(level.unwrap_or_default(), d),
                            format_quantity(lo, d),
                            format_quantity(hi, d),
                            p.display()
                        );
                    }
                    let s = with_suffix(&p, "slices");
                    write(
                        "--plot",
                        &s,
                        &plot::slices_svg(&model, &data).map_err(draw)?,
                    )?;
                }
                n => {
                    return Err(CliError::flag(
                        "--plot",
                        format!("draws fits of 1 or 2 inputs, not {n}"),
                    ))
                }
            }
        }
        models.push(model);
    }
    let file = ModelFile::new(&args.data.display().to_string(), models);
    // Data of absurd magnitude (1e200) can give coefficients that are not finite: no such file
    // is written (predict could not read it back).
    file.check().map_err(|e| {
        CliError::flag(
            "--data",
            format!(
                "{}: the fit is not usable: {} (are the values of a sensible magnitude?)",
                args.data.display(),
                e.describe(&FLAGS)
            ),
        )
    })?;
    write("--out", &args.out, &file.to_json())?;
    Ok(out)
}

/// Quality report of one model for people.
fn report(m: &Model) -> String {
    let mut s = format!("{}\n", m.summary());
    for c in &m.constraints {
        s.push_str(&format!(
            "  constraint {}{}: active at {} of {} grid points{}\n",
            match c.kind {
                surrogate::ConstraintKind::NonDecreasing => "non-decreasing",
                surrogate::ConstraintKind::Positive => "f >= 0",
            },
            c.input
                .as_deref()
                .map_or(String::new(), |i| format!(" in {i}")),
            c.active,
            c.grid_points,
            c.note
                .as_deref()
                .map_or(String::new(), |n| format!(" ({n})"))
        ));
    }
    if m.selection.len() > 1 {
        s.push_str("  candidates (CV RRMSE): ");
        let parts: Vec<String> = m
            .selection
            .iter()
            .map(|c| {
                let note = c
                    .note
                    .as_deref()
                    .map_or(String::new(), |n| format!(" ({n})"));
                format!("{} {:.2} %{note}", c.model, c.cv_rrmse_pct)
            })
            .collect();
        s.push_str(&parts.join(", "));
        s.push('\n');
        // The best of each family, so that the choice between families is visible at a glance.
        let mut best: Vec<&surrogate::Candidate> = Vec::new();
        for c in &m.selection {
            let family = c.model.split(' ').next().unwrap_or_default();
            match best.iter_mut().find(|b| b.model.starts_with(family)) {
                Some(b) if c.cv_rmse < b.cv_rmse => *b = c,
                Some(_) => {}
                None => best.push(c),
            }
        }
        if best.len() > 1 {
            let parts: Vec<String> = best
                .iter()
                .map(|c| format!("{} {:.2} %", c.model, c.cv_rrmse_pct))
                .collect();
            s.push_str(&format!(
                "  best of each family (CV RRMSE): {}\n",
                parts.join(", ")
            ));
        }
    }
    if !m.skipped_rows.is_empty() {
        s.push_str(&format!(
            "  skipped {} failed sweep row(s): {:?}\n",
            m.skipped_rows.len(),
            m.skipped_rows
        ));
    }
    s
}

pub fn run_predict(args: &PredictArgs) -> Result<String, CliError> {
    let mut models = Vec::new();
    for path in &args.model {
        let text = files::read_input("--model", path)?;
        let f = ModelFile::from_json(&text).map_err(|e| CliError::io(path, e))?;
        models.extend(f.models);
    }
    let at = match &args.at {
        Some(a) => assignments(a, "--at")?,
        None => BTreeMap::new(),
    };
    let json = match (&args.solve_for, &args.subject_to) {
        (Some(var), Some(lim)) => {
            let limits = limits(lim)?;
            let ans =
                surrogate::solve_inverse(&models, var, !args.min, &limits, &at).map_err(usage)?;
            serde_json::json!({
                "solve_for": var,
                "goal": if args.min { "min" } else { "max" },
                "subject_to": limits.iter().map(Limit::describe).collect::<Vec<_>>(),
                "at": at,
                "solution": { var.as_str(): ans.value },
                "binding": ans.binding,
                "prediction": ans.prediction,
                "extrapolation": ans.warnings.iter().map(ToString::to_string).collect::<Vec<_>>(),
            })
        }
        _ => {
            if at.is_empty() {
                return Err(CliError::flag(
                    "--at",
                    "give the input values, e.g. --at mass_kg=47,steady_speed_m_s=1.0",
                ));
            }
            for k in at.keys() {
                if !models.iter().any(|m| m.input_index(k).is_some()) {
                    return Err(CliError::flag(
                        "--at",
                        format!(
                            "'{k}' is not an input of any model (inputs: {})",
                            models
                                .iter()
                                .flat_map(Model::input_names)
                                .collect::<std::collections::BTreeSet<_>>()
                                .into_iter()
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
            let mut prediction = BTreeMap::new();
            let mut standard_error = BTreeMap::new();
            let mut error_basis = BTreeMap::new();
            let mut warnings: Vec<String> = Vec::new();
            // Each extrapolation once, in the models' order.
            for m in &models {
                let (x, w) = m.point(&at).map_err(usage)?;
                let y = m.predict(&x);
                if !(y.is_finite() && y.abs() <= MAX_MEASURED_SI) {
                    // A hand-edited or damaged model (huge coefficients): no number to give, as
                    // nothing fitted to measurable data predicts beyond what can be measured.
                    return Err(CliError::flag("--model", format!(
                        "{}: the model of '{}' gives {y:e} at this point, beyond any measurable \
                         value (at most {MAX_MEASURED_SI:e} in SI units): the model file is damaged, fit it again",
                        args.model
                            .iter()
                            .map(|p| p.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", "),
                        m.response.name
                    )));
                }
                prediction.insert(m.response.name.clone(), y);
                let (se, basis) = m.standard_error(&x);
                standard_error.insert(m.response.name.clone(), se);
                error_basis.insert(m.response.name.clone(), basis);
                for w in w.iter().map(ToString::to_string) {
                    if !warnings.contains(&w) {
                        warnings.push(w);
                    }
                }
            }
            serde_json::json!({
                "at": at,
                "prediction": prediction,
                "standard_error": standard_error,
                "standard_error_basis": error_basis,
                "extrapolation": warnings,
            })
        }
    };
    Ok(match args.format {
        Format::Json => format!("{}\n", serde_json::to_string_pretty(&json).expect("json")),
        Format::Table => table(&json),
    })
}

fn table(j: &serde_json::Value) -> String {
    let mut s = String::new();
    // A number in the unit its column names (`peak_pressure_pa` in MPa), not 17 digits.
    let shown = |k: &str, v: &serde_json::Value| {
        v.as_f64()
            .map_or_else(|| v.to_string(), |x| format_quantity(x, column_dim(k)))
    };
    for key in ["at", "solution", "prediction"] {
        if let Some(obj) = j.get(key).and_then(|v| v.as_object()) {
            for (k, v) in obj {
                s.push_str(&format!("{key:<11} {k:<24} {}\n", shown(k, v)));
            }
        }
    }
    // The standard error of each prediction on a line of its own, with where it comes from.
    if let Some(obj) = j.get("standard_error").and_then(|v| v.as_object()) {
        for (k, se) in obj {
            let basis = match j["standard_error_basis"][k].as_str() {
                Some("kriging") => "kriging's error at the point",
                _ => "the fit's cross-validated RMSE",
            };
            s.push_str(&format!(
                "{:<11} {k:<24} {} ({basis})\n",
                "± std error",
                shown(k, se)
            ));
        }
    }
    if let Some(b) = j.get("binding") {
        s.push_str(&format!(
            "{:<11} {}\n",
            "binding",
            b.as_str().unwrap_or("none (the box edge)")
        ));
    }
    for w in j["extrapolation"].as_array().into_iter().flatten() {
        s.push_str(&format!("warning: {}\n", w.as_str().unwrap_or_default()));
    }
    s
}
