//! `advisor report`: optimise (or take the given design with `--no-optimize`), write the design
//! report (`report_files`) into `--out` (default `report/`) and print the result as `optimize`
//! does.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::optimize_cmd::{self, Progress};
use super::report_files;
use super::spelling::FLAGS;
use advisor::request::ReportRequest;
use clap::Args;
use std::path::PathBuf;

/// Output directory of `advisor report` without `--out`.
pub const DEFAULT_DIR: &str = "report";

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Report the problem's own design (scenario flags: --opening, --response-time, throttles)
    /// without optimising; the baseline is still found for comparison.
    #[arg(long)]
    pub no_optimize: bool,
    #[command(flatten)]
    pub optimize: OptimizeArgs,
}

/// `advisor report`.
pub fn run(args: &ReportArgs) -> Result<String, CliError> {
    let o = &args.optimize;
    let dir = o
        .report
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_DIR));
    // The folder is replaced whole: refused before the search if it holds other files.
    let control: Vec<_> = o.control.as_deref().into_iter().collect();
    report_files::check_report_dir(&dir, &control)?;
    let req = ReportRequest {
        optimize: optimize_cmd::request(o)?,
        no_optimize: args.no_optimize,
    };
    let mut progress = Progress::new();
    let answer = req.run(&mut progress, &FLAGS);
    progress.finish();
    let answer = answer?;
    report_files::write_report_and_control(o, &dir, &answer.report)?;
    optimize_cmd::finish(o, &answer.answer)
}
