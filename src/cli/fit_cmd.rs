//! `advisor fit` and `advisor predict`: the flags, their translation into the fit and predict
//! requests ([`advisor::request::fit`]), and the files: the sweep CSV and the model files read,
//! the model file and the figures written (`--plot FILE.svg`; several responses:
//! `FILE-RESPONSE.svg` each; a surface's slices: `FILE-slices.svg`).

use super::args::{count, Format};
use super::error::CliError;
use super::spelling::FLAGS;
use super::{files, output};
use advisor::report::tables::surrogate::{contour_note, fit_report, predict_table, PredictView};
use advisor::request::fit::{Data, FitRequest, PredictRequest, TREND_NAMES};
use advisor::request::Input;
use clap::builder::PossibleValuesParser;
use clap::{Args, ValueEnum};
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

/// The request's name of a clap value (`squared-exponential`, `quadratic`).
fn value_name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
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
    #[arg(
        long,
        value_parser = PossibleValuesParser::new(TREND_NAMES),
        allow_hyphen_values = true
    )]
    pub trend: Option<String>,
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

/// `FILE-SUFFIX.svg` beside `FILE.svg`.
fn with_suffix(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("fit".into(), |s| s.to_string_lossy());
    path.with_file_name(format!("{stem}-{suffix}.svg"))
}

/// The fit's options as the request's input.
fn fit_input(args: &FitArgs) -> Input {
    let mut input = Input::new();
    input
        .push("response", args.response.clone())
        .push("inputs", args.inputs.clone())
        .push("family", value_name(args.family))
        .push("log", args.log)
        .push("positive", args.positive)
        .push("plot", args.plot.is_some());
    if let Some(d) = args.degree {
        input.push("degree", d);
    }
    if let Some(k) = args.kernel {
        input.push("kernel", value_name(k));
    }
    if let Some(t) = &args.trend {
        input.push("trend", t.as_str());
    }
    if !args.monotone.is_empty() {
        input.push("monotone", args.monotone.clone());
    }
    for f in &args.filter {
        input.push("filter", f.as_str());
    }
    if !args.contour.is_empty() {
        input.push("contour", args.contour.clone());
    }
    input
}

pub fn run_fit(args: &FitArgs) -> Result<String, CliError> {
    files::check_output("--out", &args.out, &[("--data", &args.data)])?;
    let data = Data {
        text: files::read_input("--data", &args.data)?,
        origin: args.data.display().to_string(),
    };
    let answer = FitRequest::from_input(&data, fit_input(args))?.run()?;
    if let Some(plot) = &args.plot {
        for f in &answer.figures {
            let path = match &f.response {
                Some(r) => with_suffix(plot, r),
                None => plot.clone(),
            };
            let path = if f.slices {
                with_suffix(&path, "slices")
            } else {
                path
            };
            if let (Some((level, lo, hi)), Some(r)) = (
                f.contour_outside,
                f.response.as_ref().or(args.response.first()),
            ) {
                let figure = path.display().to_string();
                eprintln!(
                    "note: {}",
                    contour_note((r, level, lo, hi), &figure, &FLAGS)
                );
            }
            files::write_file("--plot", &path, &f.svg)?;
        }
    }
    files::write_file("--out", &args.out, answer.file.to_json())?;
    let text = answer.file.models.iter().map(fit_report).collect();
    output::finish(&answer, text, None)
}

pub fn run_predict(args: &PredictArgs) -> Result<String, CliError> {
    let mut models = Vec::new();
    for path in &args.model {
        models.push(Data {
            text: files::read_input("--model", path)?,
            origin: path.display().to_string(),
        });
    }
    let mut input = Input::new();
    for (name, value) in [
        ("at", &args.at),
        ("solve_for", &args.solve_for),
        ("subject_to", &args.subject_to),
    ] {
        if let Some(v) = value {
            input.push(name, v.as_str());
        }
    }
    if args.min {
        input.push("goal", "min");
    }
    let answer = PredictRequest::from_input(&models, input)?.run()?;
    let text = match args.format {
        Format::Json => format!(
            "{}\n",
            serde_json::to_string_pretty(&serde_json::to_value(&answer).expect("json"))
                .expect("json")
        ),
        Format::Table => {
            let inverse = answer.inverse.as_ref();
            predict_table(&PredictView {
                at: &answer.at,
                solution: inverse.map(|i| &i.solution),
                prediction: &answer.prediction,
                standard_error: answer
                    .errors
                    .as_ref()
                    .map(|e| (&e.standard_error, &e.standard_error_basis)),
                binding: inverse.map(|i| i.binding.as_deref()),
                extrapolation: &answer.extrapolation,
            })
        }
    };
    output::finish(&answer, text, None)
}
