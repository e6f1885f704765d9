//! Command-line interface: the clap command tree and the dispatch of each command. The flags
//! shared by several commands and their mapping to a `Problem` are in `args`, the errors and
//! their exit codes in `error`, formatting for people in [`output`]; nothing below `cli`
//! prints.
//!
//! Exit status: the library's one table ([`advisor::request::ExitStatus`]), printed by
//! `advisor --help`: 0 success; 1 no design meets the limits or the run failed physically (end
//! of stroke); 2 invalid input or usage; 3 the solver failed numerically on valid input.

mod args;
mod calibrate_cmd;
mod control_cmd;
mod cycle_time_cmd;
mod error;
mod files;
pub mod fit_cmd;
pub mod fmu_cmd;
pub mod interrupt;
mod merge_cmd;
mod optimize_cmd;
pub mod output;
pub mod plot_sweep_cmd;
mod report_cmd;
mod report_files;
mod serve;
mod simulate_cmd;
mod spelling;
pub mod sweep_cmd;
mod validate_cmd;

use args::{OptimizeArgs, SimulateArgs};
use clap::{Parser, Subcommand};
use error::CliError;

/// The command line parsed, with the exit-status table under `advisor --help`.
pub fn parse() -> Result<Cli, clap::Error> {
    use clap::{CommandFactory, FromArgMatches};
    let matches = Cli::command()
        .after_help(exit_status_help())
        .try_get_matches()?;
    Cli::from_arg_matches(&matches)
}

/// `Exit status:` and a line per status of [`advisor::request::ExitStatus::TABLE`].
fn exit_status_help() -> String {
    let mut s = String::from("Exit status:");
    for (status, meaning) in advisor::request::ExitStatus::TABLE {
        s.push_str(&format!("\n  {}  {meaning}", status.code()));
    }
    s
}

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
    #[command(
        after_help = "Examples:\n  advisor simulate --mass 47kg --opening 0.42mm --response-time 20ms\n  advisor simulate --physics realistic --trace run.csv --plot run.svg --format json"
    )]
    Simulate(SimulateArgs),
    /// Sweep a cartesian grid of parameters: one row of metrics per point (CSV or JSON lines).
    #[command(
        after_help = "Examples:\n  advisor sweep --mass 17,37,57kg --opening 0.12mm..0.52mm:5 --out sweep.csv\n  advisor sweep --set response_time=0ms..50ms:6 --format json"
    )]
    Sweep(sweep_cmd::SweepArgs),
    /// Merge the part files of a sharded sweep (sweep --shard I/N) into the unsharded sweep's bytes, checked.
    #[command(
        after_help = "Examples:\n  advisor sweep --mass 17kg..57kg:9 --shard 0/2 --out p0.part\n  advisor sweep --mass 17kg..57kg:9 --shard 1/2 --out p1.part\n  advisor merge p0.part p1.part --out merged.csv"
    )]
    Merge(merge_cmd::MergeArgs),
    /// Draw a sweep CSV as SVG: line plots (one curve per group) or a heat map with values in the cells.
    #[command(
        after_help = "Examples:\n  advisor plot-sweep --data sweep.csv --x opening_m --y peak_pressure_pa --group mass_kg --out peak.svg"
    )]
    PlotSweep(plot_sweep_cmd::PlotSweepArgs),
    /// Find the fastest-braking design under a pressure limit (or, with --objective cycle-time, the
    /// least cycle time of a move with one constant switch-off lead).
    #[command(
        after_help = "Examples:\n  advisor optimize --pmax 20.63MPa --mass 47kg\n  advisor optimize --pmax 20.63MPa --mass 47kg --free opening,response_time,throttle_b --format json"
    )]
    Optimize(OptimizeArgs),
    /// Design valve settings and a switch-off rule (speed -> lead) that stop the rod on a target for every load of an envelope, in the least cycle time; Structured Text for the PLC.
    #[command(
        after_help = "Examples:\n  advisor control --from 100mm --target 600mm --pmax 20.63MPa --mass 17kg..57kg --out rule.json --out-st rule.st\n  advisor simulate --rule rule.json --mass 40kg"
    )]
    Control(control_cmd::ControlArgs),
    /// Optimise (or take the given design with --no-optimize) and write a design report: HTML + Markdown with SVG figures.
    #[command(after_help = "Examples:\n  advisor report --pmax 20.63MPa --mass 47kg --out report")]
    Report(report_cmd::ReportArgs),
    /// List every parameter with its unit, default and allowed range.
    #[command(after_help = "Examples:\n  advisor params")]
    Params,
    /// Compare the model with a measured time series (RMSE, RRMSE, rating per signal).
    #[command(
        after_help = "Examples:\n  advisor simulate --trace run.csv\n  advisor validate --measured run.csv --mass 40kg --plot overlay.svg"
    )]
    Validate(validate_cmd::ValidateArgs),
    /// Fit uncertain parameters to a measured time series (bounded least squares).
    #[command(
        after_help = "Examples:\n  advisor calibrate --measured run.csv --free dead_volume_a,dead_volume_b\n  advisor calibrate --measured run.csv --free bulk_modulus --bounds bulk_modulus=1000MPa..2000MPa"
    )]
    Calibrate(calibrate_cmd::CalibrateArgs),
    /// Fit surrogate models (polynomial / RBF response surfaces) to a sweep CSV.
    #[command(
        after_help = "Examples:\n  advisor fit --data sweep.csv --response peak_pressure_pa --inputs mass_kg,opening_m --out model.json"
    )]
    Fit(fit_cmd::FitArgs),
    /// Write the actuator as an FMI 3.0 Co-Simulation FMU (Simulink, OpenModelica, Dymola, Hopsan, FMPy).
    #[command(after_help = "Examples:\n  advisor fmu --out actuator.fmu --mass 47kg")]
    Fmu(fmu_cmd::FmuArgs),
    /// Serve the live design explorer and the HTTP API (the page: sliders, time history, envelope,
    /// optimize and control; the API: the requests and JSON answers of simulate, optimize,
    /// control and the envelope).
    #[command(
        after_help = "Examples:\n  advisor serve --open\n  advisor serve --problem my.toml --port 8081\n  curl -s localhost:8080/api/simulate -H 'content-type: application/json' -d '{\"mass\": \"47kg\"}'"
    )]
    Serve(serve::ServeArgs),
    /// Evaluate surrogate models, or answer an inverse question on them.
    #[command(
        after_help = "Examples:\n  advisor predict --model model.json --at mass_kg=47,opening_m=0.42mm"
    )]
    Predict(fit_cmd::PredictArgs),
}

impl Cli {
    /// Whether the command prints JSON (`--format json`): an error is then also a JSON object on
    /// stdout ([`error::error_json`]).
    pub fn json_output(&self) -> bool {
        match &self.command {
            Command::Simulate(a) => a.format == args::Format::Json,
            Command::Optimize(a) => a.format == args::Format::Json,
            Command::Control(a) => a.format == args::Format::Json,
            Command::Validate(a) => a.format == args::Format::Json,
            Command::Calibrate(a) => a.format == args::Format::Json,
            Command::Predict(a) => a.format == args::Format::Json,
            Command::Sweep(a) => a.format == sweep_cmd::SweepFormat::Json,
            _ => false,
        }
    }
}

/// [`Cli::json_output`] for a command line clap refused: whether it asks for `--format json`.
pub fn json_requested(args: &[String]) -> bool {
    args.windows(2)
        .any(|w| w[0] == "--format" && w[1] == "json")
        || args.iter().any(|a| a == "--format=json")
}

/// End the run: print the command's output, or its error on stderr (and as JSON on stdout when
/// `json`), and give the exit status. A failed write to stdout is an error (exit 2) with a
/// message; a closed pipe (`| head`) is not.
pub fn finish(result: Result<String, CliError>, json: bool) -> std::process::ExitCode {
    use std::process::ExitCode;
    match result {
        Ok(text) => match files::write_stdout(&text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => fail(&e.to_string(), None, e.exit_code(), false),
        },
        Err(CliError::Unmet {
            output,
            message,
            status,
        }) => match files::write_stdout(&output) {
            Ok(()) => fail(&message, None, status.code(), false),
            Err(e) => fail(&e.to_string(), None, e.exit_code(), false),
        },
        Err(e) => {
            let code = e.exit_code();
            let field = e.field();
            // The whole chain of causes, `message: cause: cause`.
            let message = format!("{:#}", anyhow::Error::new(e));
            fail(&message, field, code, json)
        }
    }
}

/// Report an error `message` about `field`: on stderr, and as JSON on stdout when `json`.
pub fn fail(message: &str, field: Option<String>, code: u8, json: bool) -> std::process::ExitCode {
    let message = advisor::units::shorten_words(message);
    eprintln!("error: {message}");
    if json {
        print_error_json(&message, field.as_deref(), code);
    }
    std::process::ExitCode::from(code)
}

/// The JSON error object ([`error::error_json`]) on stdout; a failure to write it is ignored
/// (the message is on stderr already).
pub fn print_error_json(message: &str, field: Option<&str>, code: u8) {
    let _ = files::write_stdout(&error::error_json(message, field, code));
}

/// Run a parsed command line; the returned text goes to stdout.
pub fn run(cli: Cli) -> Result<String, CliError> {
    match cli.command {
        Command::Simulate(args) => simulate_cmd::run(&args),
        Command::Sweep(args) => sweep_cmd::run(&args),
        Command::Merge(args) => merge_cmd::run(&args),
        Command::PlotSweep(args) => plot_sweep_cmd::run(&args),
        Command::Optimize(args) if args.objective == args::ObjectiveArg::CycleTime => {
            cycle_time_cmd::run(&args)
        }
        Command::Optimize(args) => optimize_cmd::run(&args),
        Command::Control(args) => control_cmd::run(&args),
        Command::Report(args) => report_cmd::run(&args),
        Command::Params => Ok(advisor::report::tables::params::params_table()),
        Command::Validate(args) => validate_cmd::run(&args),
        Command::Calibrate(args) => calibrate_cmd::run(&args),
        Command::Fit(args) => fit_cmd::run_fit(&args),
        Command::Predict(args) => fit_cmd::run_predict(&args),
        Command::Fmu(args) => fmu_cmd::run(&args),
        Command::Serve(args) => serve::run(&args),
    }
}
