//! `advisor report`: optimise (or take the given design with `--no-optimize`), write the design
//! report (`report_files`) into `--out` (default `report/`) and print the result as `optimize`
//! does.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::{optimize_cmd, report_files};
use advisor::optimize;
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
    let problem = args.optimize.scenario.problem()?;
    let s = optimize_cmd::settings(o, &problem)?;
    let start = std::time::Instant::now();
    let r = if args.no_optimize {
        optimize::given_design(&problem, &s)?
    } else {
        optimize::optimize(&problem, &s, &mut ())?
    };
    let wall = o.timing.then(|| start.elapsed().as_secs_f64());
    let dir = PathBuf::from(DEFAULT_DIR);
    report_files::write_outputs(o, Some(&dir), &problem, s.pmax_pa, &r, !args.no_optimize)?;
    optimize_cmd::finish(o, &problem, &s, &r, wall)
}
