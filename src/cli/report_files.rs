//! The report's files: the studies of the design ([`advisor::analysis`]) formatted as the design
//! report ([`advisor::report::design`]) and written as `index.html`
//! (self-contained), `report.md` and its SVG figures, and the control-program table as CSV or
//! JSON — for `advisor report` and for `advisor optimize --report DIR --control FILE`. All file
//! writing of the report lives here.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::spelling::FLAGS;
use advisor::analysis::{self, control::ControlTable};
use advisor::optimize::RobustResult;
use advisor::problem::Problem;
use advisor::report::control;
use advisor::report::design::{self, ReportInput};
use advisor::report::{html, markdown};
use std::path::Path;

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

fn write(flag: &str, path: &Path, text: &str) -> Result<(), CliError> {
    super::files::write_file(flag, path, text)
}

/// The files of `report` in `dir` (`--report DIR`): index.html, report.md and its SVG
/// figures, for [`super::files::write_files`] with the run's other outputs; the folder is
/// created.
pub(super) fn report_outputs(
    dir: &Path,
    report: &design::Report,
) -> Result<Vec<(String, std::path::PathBuf, Vec<u8>)>, CliError> {
    std::fs::create_dir_all(dir).map_err(|e| CliError::io(dir, e))?;
    let md = markdown::to_markdown(report);
    let mut out = vec![
        (
            "--report".to_string(),
            dir.join("index.html"),
            html::to_html(report).into_bytes(),
        ),
        (
            "--report".to_string(),
            dir.join("report.md"),
            md.text.into_bytes(),
        ),
    ];
    for (name, svg) in md.files {
        out.push(("--report".to_string(), dir.join(name), svg.into_bytes()));
    }
    Ok(out)
}

/// Write `report` into `dir` (`--report DIR`): index.html, report.md and its SVG figures.
pub(super) fn write_report(dir: &Path, report: &design::Report) -> Result<(), CliError> {
    let outputs = report_outputs(dir, report)?;
    let figures = outputs.len() - 2;
    super::files::write_files(outputs)?;
    announce_report(dir, figures);
    Ok(())
}

/// Say on stderr where the report went.
pub(super) fn announce_report(dir: &Path, figures: usize) {
    eprintln!(
        "report written to {} and {} ({figures} figures)",
        dir.join("index.html").display(),
        dir.join("report.md").display(),
    );
}

/// Write the report directory and/or the control file if the flags ask for them
/// (`default_dir` is used when no `--report` was given, for `advisor report`).
pub(super) fn write_outputs(
    args: &OptimizeArgs,
    default_dir: Option<&Path>,
    problem: &Problem,
    pmax_pa: f64,
    rr: &RobustResult,
    optimized: bool,
) -> Result<(), CliError> {
    let r = &rr.result;
    let format = control_format(args)?;
    let dir = args.report.as_deref().or(default_dir);
    let control: Option<ControlTable> = match dir {
        Some(dir) => {
            let analysis = analysis::analyse(problem, r)?;
            let report = design::build(ReportInput {
                problem,
                pmax_pa,
                result: r,
                optimized,
                spelling: &FLAGS,
                analysis: &analysis,
                robust: rr,
            })?;
            write_report(dir, &report)?;
            Some(report.control)
        }
        None if format.is_some() => Some(analysis::control_table(problem, &r.best.design)?),
        None => None,
    };
    if let (Some(path), Some(format), Some(table)) = (&args.control, format, control) {
        let text = match format {
            ControlFormat::Csv => control::to_csv(&table),
            ControlFormat::Json => format!("{:#}\n", control::to_json(&table)),
        };
        write("--control", path, &text)?;
        eprintln!("control-program settings written to {}", path.display());
    }
    Ok(())
}
