//! `advisor report` and the `--report DIR` / `--control FILE` outputs of `advisor optimize`:
//! build the design report ([`crate::report::design`]) and write it — `index.html`
//! (self-contained), `report.md` and its SVG figures — and the control-program table as CSV or
//! JSON. All file writing of the report lives here.

use super::optimize_cmd;
use super::{CliError, OptimizeArgs};
use crate::optimize::{self, BaselineOutcome, Design, OptimizeResult};
use crate::problem::Problem;
use crate::report::control::ControlTable;
use crate::report::design::{self, ReportInput};
use crate::report::{html, markdown};
use clap::Args;
use std::path::{Path, PathBuf};

impl From<design::ReportError> for CliError {
    fn from(e: design::ReportError) -> Self {
        Self::Report(Box::new(e))
    }
}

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

/// Format of the `--control` file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlFormat {
    Csv,
    Json,
}

/// Check `--control FILE` before any work is done.
pub fn control_format(args: &OptimizeArgs) -> Result<Option<ControlFormat>, CliError> {
    let Some(path) = &args.control else {
        return Ok(None);
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("csv") => Ok(Some(ControlFormat::Csv)),
        Some("json") => Ok(Some(ControlFormat::Json)),
        _ => Err(CliError::Usage(format!(
            "--control {}: the file name must end in .csv or .json",
            path.display()
        ))),
    }
}

fn write(path: &Path, text: &str) -> Result<(), CliError> {
    std::fs::write(path, text).map_err(|e| CliError::io(path, e))
}

/// Write the report directory and/or the control file if the flags ask for them
/// (`default_dir` is used when no `--report` was given, for `advisor report`).
pub(super) fn write_outputs_in(
    args: &OptimizeArgs,
    default_dir: Option<&Path>,
    problem: &Problem,
    pmax_pa: f64,
    r: &OptimizeResult,
    optimized: bool,
) -> Result<(), CliError> {
    let format = control_format(args)?;
    let dir = args.report.as_deref().or(default_dir);
    let control: Option<ControlTable> = match dir {
        Some(dir) => {
            let report = design::build(ReportInput {
                problem,
                pmax_pa,
                result: r,
                optimized,
            })?;
            std::fs::create_dir_all(dir).map_err(|e| CliError::io(dir, e))?;
            write(&dir.join("index.html"), &html::to_html(&report))?;
            let md = markdown::to_markdown(&report);
            write(&dir.join("report.md"), &md.text)?;
            for (name, svg) in &md.files {
                write(&dir.join(name), svg)?;
            }
            eprintln!(
                "report written to {} and {} ({} figures)",
                dir.join("index.html").display(),
                dir.join("report.md").display(),
                md.files.len()
            );
            Some(report.control)
        }
        None if format.is_some() => Some(design::control_table(problem, &r.best.design)?),
        None => None,
    };
    if let (Some(path), Some(format), Some(table)) = (&args.control, format, control) {
        let text = match format {
            ControlFormat::Csv => table.to_csv(),
            ControlFormat::Json => format!("{:#}\n", table.to_json()),
        };
        write(path, &text)?;
        eprintln!("control-program settings written to {}", path.display());
    }
    Ok(())
}

/// `optimize --report DIR --control FILE`.
pub(super) fn write_outputs(
    args: &OptimizeArgs,
    problem: &Problem,
    pmax_pa: f64,
    r: &OptimizeResult,
    optimized: bool,
) -> Result<(), CliError> {
    write_outputs_in(args, None, problem, pmax_pa, r, optimized)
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
    write_outputs_in(o, Some(&dir), &problem, s.pmax_pa, &r, !args.no_optimize)?;
    optimize_cmd::finish(o, &problem, &s, &r, wall)
}
