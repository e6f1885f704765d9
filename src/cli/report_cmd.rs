//! `advisor report`: optimise (or take the given design with `--no-optimize`), write the design
//! report (`report_files`) into `--out` (default `report/`) and print the result as `optimize`
//! does.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::{optimize_cmd, report_files};
use advisor::optimize::RobustSettings;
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
    if o.shard.is_some() {
        return Err(CliError::Usage(
            "--shard runs one shard of optimize's Monte Carlo samples; a report needs them all: run `advisor optimize --samples N --shard I/K` per shard and `advisor merge` for the statistics".into(),
        ));
    }
    let dir = PathBuf::from(DEFAULT_DIR);
    // The folder is replaced whole: refused before the search if it holds other files.
    let control: Vec<_> = o.control.as_deref().into_iter().collect();
    report_files::check_report_dir(o.report.as_deref().unwrap_or(&dir), &control)?;
    let mut st = optimize_cmd::study(o)?;
    if args.no_optimize {
        // The given design: every variable fixed at its value, checked over the envelope.
        st.robust = RobustSettings {
            given: true,
            ..st.robust.clone()
        };
    }
    let (r, wall) = optimize_cmd::run_study(o, &st)?;
    report_files::write_outputs(
        o,
        Some(&dir),
        &st.problem,
        st.settings.pmax_pa,
        &r,
        !args.no_optimize,
    )?;
    optimize_cmd::finish(o, &st, &r, wall, !args.no_optimize)
}
