//! `advisor report`: optimise (or take the given design with `--no-optimize`), write the design
//! report (`report_files`) into `--out` (default `report/`) and print the result as `optimize`
//! does.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::{optimize_cmd, report_files};
use advisor::optimize::{self, BaselineOutcome, Design, OptimizeResult};
use advisor::problem::Problem;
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

/// The problem's own design as a result (no search): compared with the baseline.
fn given_design(problem: &Problem, s: &optimize::Settings) -> Result<OptimizeResult, CliError> {
    let design = Design::of(problem);
    let best = optimize::evaluate(problem, &design);
    let bounds = s.space.opening_bounds();
    let (baseline, evaluations) = match optimize::baseline(problem, s.pmax_pa, bounds)? {
        BaselineOutcome::Found(b) => (Some(b.evaluation), b.evaluations),
        BaselineOutcome::Infeasible(_) => (None, 1),
    };
    let own_speed = best.metrics.map(|m| m.steady_speed_m_s.abs());
    // A given design is checked against pmax and, only when --speed is given, a speed.
    let required = s.speed_m_s.or(own_speed).unwrap_or(0.0);
    let violation = best.metrics.map_or(f64::INFINITY, |m| {
        let over = ((m.peak_pressure_pa - s.pmax_pa) / s.pmax_pa).max(0.0);
        let slow = if required > 0.0 {
            ((required - m.steady_speed_m_s.abs()) / required).max(0.0)
        } else {
            0.0
        };
        over + slow
    });
    Ok(OptimizeResult {
        feasible: violation == 0.0,
        required_speed_m_s: required,
        tmax_s: None,
        best,
        violation,
        baseline,
        frontier: Vec::new(),
        evaluations: evaluations + 1,
    })
}

/// `advisor report`.
pub fn run(args: &ReportArgs) -> Result<String, CliError> {
    let o = &args.optimize;
    let problem = args.optimize.scenario.problem()?;
    let s = optimize_cmd::settings(o, &problem)?;
    let start = std::time::Instant::now();
    let r = if args.no_optimize {
        given_design(&problem, &s)?
    } else {
        optimize::optimize(&problem, &s, &mut ())?
    };
    let wall = start.elapsed().as_secs_f64();
    let dir = PathBuf::from(DEFAULT_DIR);
    report_files::write_outputs(o, Some(&dir), &problem, s.pmax_pa, &r, !args.no_optimize)?;
    optimize_cmd::finish(o, &problem, &s, &r, wall)
}
