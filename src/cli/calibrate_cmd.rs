//! `advisor calibrate`: the flags, their translation into the calibrate request
//! ([`advisor::request::calibrate`]: bounded, weighted least squares), the measured file read
//! and the calibration written (`--out`).

use super::args::{count, print_notes, Format, ScenarioArgs};
use super::error::CliError;
use super::{files, output};
use advisor::report::tables::measurements::calibration_table;
use advisor::request::calibrate::{CalibrateRequest, DEFAULT_ITERATIONS, MAX_ITERATIONS};
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Measured series (CSV), as for `validate`.
    #[arg(long, value_name = "FILE.csv")]
    pub measured: PathBuf,
    /// Parameters to fit, e.g. dead_volume_a,dead_volume_b (any numeric parameter, see `advisor params`).
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: String,
    /// Bounds of a free parameter, NAME=LO..HI with units, e.g. bulk_modulus=1000MPa..2000MPa; repeatable.
    /// Default: its allowed range within x0.1..x10 of the start value ([0, swept volume] for a dead volume starting at 0).
    #[arg(
        long = "bounds",
        value_name = "NAME=LO..HI",
        allow_hyphen_values = true
    )]
    pub bounds: Vec<String>,
    /// Largest number of Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = DEFAULT_ITERATIONS, value_parser = count::<1, MAX_ITERATIONS>, allow_hyphen_values = true)]
    pub max_iterations: usize,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Also write the calibration (the `--format json` object) to this file, for
    /// `optimize --calibrated FILE` (and control, report).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &CalibrateArgs) -> Result<String, CliError> {
    let mut input = args.scenario.input()?;
    input.push("free", args.free.as_str());
    for b in &args.bounds {
        input.push("bounds", b.as_str());
    }
    input.push("max_iterations", args.max_iterations as u64);
    let measured = files::read_input("--measured", &args.measured)?;
    let origin = args.measured.display().to_string();
    let req = CalibrateRequest::from_input(&args.scenario.source()?, input, &measured, &origin)?;
    print_notes(&req.problem);
    let answer = req.run()?;
    if let Some(path) = &args.out {
        files::write_file("--out", path, output::json(&answer))?;
    }
    let text = match args.format {
        Format::Json => output::json(&answer),
        Format::Table => calibration_table(
            &req.problem,
            &answer.measured_origin,
            answer.measured_rows,
            &answer.calibration,
        ),
    };
    output::finish(&answer, text, None)
}
