//! Command-line interface: clap definitions, the mapping from flags to a [`Problem`], and the
//! dispatch of each command. Formatting for people lives in [`output`]; nothing below `cli`
//! prints.
//!
//! Exit status (SPEC §4): 0 success; 1 no design meets the limits or the run failed physically
//! (end of stroke); 2 invalid input or usage.

mod calibrate_cmd;
pub mod fit_cmd;
mod merge_cmd;
pub mod fmu_cmd;
mod optimize_cmd;
pub mod output;
pub mod plot_sweep_cmd;
mod report_cmd;
mod simulate_cmd;
pub mod sweep_cmd;
mod validate_cmd;

use crate::problem::{InputError, Problem, PAPER_TOML};
use crate::simulate::SimError;
use crate::units::{parse_list, quote, Dim};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Design advisor for hydraulic actuators with discrete control.
#[derive(Debug, Parser)]
#[command(name = "advisor", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one design: metrics, time history, plots.
    Simulate(SimulateArgs),
    /// Sweep a cartesian grid of parameters: one row of metrics per point (CSV or JSON lines).
    Sweep(sweep_cmd::SweepArgs),
    /// Merge the part files of a sharded sweep (sweep --shard I/N) into the unsharded sweep's bytes, checked.
    Merge(merge_cmd::MergeArgs),
    /// Draw a sweep CSV as SVG: line plots (one curve per group) or a heat map with values in the cells.
    PlotSweep(plot_sweep_cmd::PlotSweepArgs),
    /// Find the fastest-braking design under a pressure limit.
    Optimize(OptimizeArgs),
    /// Optimise (or take the given design with --no-optimize) and write a design report: HTML + Markdown with SVG figures.
    Report(report_cmd::ReportArgs),
    /// List every parameter with its unit, default and allowed range.
    Params,
    /// Compare the model with a measured time series (RMSE, RRMSE, rating per signal).
    Validate(validate_cmd::ValidateArgs),
    /// Fit uncertain parameters to a measured time series (bounded least squares).
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Fit surrogate models (polynomial / RBF response surfaces) to a sweep CSV.
    Fit(fit_cmd::FitArgs),
    /// Write the actuator as an FMI 3.0 Co-Simulation FMU (Simulink, OpenModelica, Dymola, Hopsan, FMPy).
    Fmu(fmu_cmd::FmuArgs),
    /// Evaluate surrogate models, or answer an inverse question on them.
    Predict(fit_cmd::PredictArgs),
}

/// Output format of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Json,
}

/// Flags that define a scenario (shared by simulate, validate, calibrate).
#[derive(Debug, Clone, Args)]
pub struct ScenarioArgs {
    /// Problem file (TOML); default: the paper's problem (problems/paper.toml).
    #[arg(long, value_name = "FILE")]
    pub problem: Option<PathBuf>,
    /// Moving mass, e.g. 47kg.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub mass: Option<String>,
    /// Spool opening, e.g. 0.32mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub opening: Option<String>,
    /// Spool response time, e.g. 20ms.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub response_time: Option<String>,
    /// Spool response law.
    #[arg(long, value_name = "MODEL", value_parser = ["ramp", "first-order", "instant"], allow_hyphen_values = true)]
    pub response_model: Option<String>,
    /// Throttle area in line A (valve - cap end), e.g. 10mm2, or none.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub throttle_a: Option<String>,
    /// Throttle area in line B (valve - rod end), e.g. 10mm2, or none.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub throttle_b: Option<String>,
    /// Pulse command edges T_ON,T_OFF, e.g. 10ms,210ms.
    #[arg(long, value_name = "T_ON,T_OFF", allow_hyphen_values = true)]
    pub pulse: Option<String>,
    /// Direction of motion.
    #[arg(long, value_parser = ["extend", "retract"], allow_hyphen_values = true)]
    pub direction: Option<String>,
    /// Permissible pressure for the time-over-limit metric, e.g. 16MPa.
    #[arg(long = "p-perm", value_name = "Q", allow_hyphen_values = true)]
    pub p_perm: Option<String>,
    /// Physics preset: paper (the paper's ideal liquid, default) or realistic (vapour
    /// cavitation at -0.1 MPa, 0.5 % entrained air, end stops). Applied before the other flags.
    #[arg(long, value_parser = ["paper", "realistic"], allow_hyphen_values = true)]
    pub physics: Option<String>,
    /// Any parameter, NAME=VALUE (see `advisor params`); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the time history as CSV (time_s, spool_position_m, position_m, velocity_m_s, p1_pa, p2_pa, friction_n).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Sampling interval of --trace and --plot, e.g. 0.1ms.
    #[arg(
        long,
        value_name = "Q",
        default_value = "0.1ms",
        allow_hyphen_values = true
    )]
    pub trace_step: String,
    /// Write the time history as an SVG plot in the style of the paper's Fig. 4.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
}

/// What `optimize` optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// Minimise braking time subject to peak <= pmax and speed >= required.
    BrakingTime,
    /// Maximise steady speed subject to peak <= pmax and braking time <= tmax.
    Speed,
}

#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Peak-pressure limit, with unit, e.g. 20.63MPa.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub pmax: String,
    /// Required steady speed, e.g. 1m/s (default: the baseline's highest speed under pmax).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// What to optimise.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::BrakingTime, allow_hyphen_values = true)]
    pub objective: ObjectiveArg,
    /// Braking-time limit for --objective speed (default: the baseline's braking time).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub tmax: Option<String>,
    /// Smallest distance the rod may come to either stroke end during the run (default 2 % of the stroke).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub stroke_margin: Option<String>,
    /// Free design variables (default all): opening,response_time,throttle_a,throttle_b.
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: Option<String>,
    /// Seed of the space-filling sample (same seed, same answer bit for bit).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Write a design report into DIR: index.html (self-contained), report.md and its SVG figures.
    #[arg(long, value_name = "DIR", visible_alias = "out")]
    pub report: Option<PathBuf>,
    /// Write the control-program settings (switch-off lead over speeds x masses) as CSV or JSON (by extension).
    #[arg(long, value_name = "FILE")]
    pub control: Option<PathBuf>,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// Everything that can end a command unsuccessfully.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The path in full (a real path can be long; the binary's catch-all cuts absurd ones).
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error(transparent)]
    Report(Box<crate::report::design::ReportError>),
    #[error(transparent)]
    Merge(#[from] crate::study::merge::MergeError),
    /// A result, not a crash: no design meets the limits.
    #[error("{0}")]
    Infeasible(String),
}

impl CliError {
    /// Exit status for this error (SPEC §4).
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) | Self::Usage(_) | Self::Io { .. } => 2,
            Self::Sim(SimError::Input(_)) => 2,
            Self::Sim(_) | Self::Infeasible(_) => 1,
            Self::Merge(e) => e.exit_code(),
            Self::Report(e) => match e.as_ref() {
                crate::report::design::ReportError::Input(_) => 2,
                crate::report::design::ReportError::Sim(SimError::Input(_)) => 2,
                _ => 1,
            },
        }
    }

    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

/// Split `NAME=VALUE`.
pub fn split_assignment(text: &str) -> Result<(&str, &str), CliError> {
    text.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| {
            CliError::Usage(format!(
                "--set {}: expected NAME=VALUE, e.g. --set bulk_modulus=1500MPa",
                quote(text)
            ))
        })
}

impl ScenarioArgs {
    /// The problem these flags describe: file (or default), then the flags, then `--set`.
    pub fn problem(&self) -> Result<Problem, CliError> {
        let mut p = match &self.problem {
            Some(path) => {
                let src = std::fs::read_to_string(path).map_err(|e| CliError::io(path, e))?;
                Problem::from_toml(&src, &path.display().to_string())?
            }
            None => Problem::from_toml(PAPER_TOML, "paper.toml")?,
        };
        // (parameter, the flag as the user types it): errors name the flag.
        let flags = [
            ("physics", "--physics", &self.physics),
            ("permissible_pressure", "--p-perm", &self.p_perm),
            ("mass", "--mass", &self.mass),
            ("opening", "--opening", &self.opening),
            ("response_time", "--response-time", &self.response_time),
            ("response_model", "--response-model", &self.response_model),
            ("throttle_a", "--throttle-a", &self.throttle_a),
            ("throttle_b", "--throttle-b", &self.throttle_b),
            ("direction", "--direction", &self.direction),
        ];
        for (name, flag, value) in flags {
            if let Some(v) = value {
                p.set_text(name, v).map_err(|e| e.for_field(flag))?;
            }
        }
        if let Some(pulse) = &self.pulse {
            let edges = parse_list(pulse, Dim::Time).map_err(|cause| InputError::Unit {
                at: String::new(),
                field: "--pulse".into(),
                cause: Box::new(cause),
            })?;
            let [on, off] = edges[..] else {
                return Err(CliError::Usage(format!(
                    "--pulse {}: expected T_ON,T_OFF, e.g. 10ms,210ms",
                    quote(pulse)
                )));
            };
            for (name, edge, v) in [("pulse_on", "T_ON", on), ("pulse_off", "T_OFF", off)] {
                p.set_value(name, Some(v))
                    .map_err(|e| e.for_field(&format!("--pulse {edge}")))?;
            }
        }
        for a in &self.set {
            let (k, v) = split_assignment(a)?;
            p.set_text(k, v)
                .map_err(|e| e.for_field(&format!("--set {k}")))?;
        }
        p.validate()?;
        for note in p.notes() {
            eprintln!("note: {note}");
        }
        Ok(p)
    }
}

/// Run a parsed command line; the returned text goes to stdout.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Simulate(args) => simulate_cmd::run(&args),
        Command::Sweep(args) => sweep_cmd::run(&args),
        Command::Merge(args) => merge_cmd::run(&args),
        Command::PlotSweep(args) => plot_sweep_cmd::run(&args),
        Command::Optimize(args) => optimize_cmd::run(&args),
        Command::Report(args) => report_cmd::run(&args),
        Command::Params => Ok(output::params_table()),
        Command::Validate(args) => validate_cmd::run(&args),
        Command::Calibrate(args) => calibrate_cmd::run(&args),
        Command::Fit(args) => fit_cmd::run_fit(&args),
        Command::Predict(args) => fit_cmd::run_predict(&args),
        Command::Fmu(args) => fmu_cmd::run(&args),
    }
}
