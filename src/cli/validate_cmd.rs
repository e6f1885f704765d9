//! `advisor validate`: the flags, their translation into the validate request
//! ([`advisor::request::validate`]), the measured file read and the overlay written.

use super::args::{Format, ScenarioArgs};
use super::error::CliError;
use super::{files, output};
use advisor::report::tables::measurements::validation_table;
use advisor::request::validate::ValidateRequest;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Measured series (CSV): time_s and any of spool_position_m, position_m, velocity_m_s, p1_pa, p2_pa, friction_n.
    #[arg(long, value_name = "FILE.csv")]
    pub measured: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Write an SVG overlaying measurement (markers) and model (line), one panel per signal.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

pub fn run(args: &ValidateArgs) -> Result<String, CliError> {
    if let Some(path) = &args.plot {
        files::check_output("--plot", path, &[("--measured", &args.measured)])?;
    }
    let mut input = args.scenario.input()?;
    input.push("plot", args.plot.is_some());
    let text = files::read_input("--measured", &args.measured)?;
    let origin = args.measured.display().to_string();
    let req = ValidateRequest::from_input(&args.scenario.source()?, input, &text, &origin)?;
    super::args::print_notes(&req.problem);
    let answer = req.run()?;
    if let (Some(path), Some(svg)) = (&args.plot, &answer.figure) {
        files::write_file("--plot", path, svg)?;
    }
    let text = match args.format {
        Format::Json => output::json(&answer),
        Format::Table => validation_table(
            &answer.problem,
            &answer.measured_origin,
            answer.measured_rows,
            &answer.validation.signals,
        ),
    };
    output::finish(&answer, text, None)
}
