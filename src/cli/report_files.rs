//! The report's files: the studies of the design ([`advisor::analysis`]) formatted as the design
//! report ([`advisor::report::design`]) and written as `index.html`
//! (self-contained), `report.md` and its SVG figures, and the control-program table as CSV or
//! JSON — for `advisor report` and for `advisor optimize --report DIR --control FILE`. All file
//! writing of the report lives here.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::files::Folder;
use super::spelling::FLAGS;
use advisor::analysis::{self, control::ControlTable};
use advisor::optimize::RobustResult;
use advisor::problem::Problem;
use advisor::report::control;
use advisor::report::design::{self, ReportInput};
use advisor::report::{html, markdown};
use std::path::{Path, PathBuf};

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

/// Whether a file of a report folder is one a report writes (`index.html`, `report.md`, the
/// `.svg` figures): the folder is replaced whole, so it may hold nothing else but the run's other
/// outputs written into it.
pub fn is_report_file(name: &str) -> bool {
    name == "index.html" || name == "report.md" || name.ends_with(".svg")
}

/// The names of the run's other outputs that lie in the report folder `dir` (written with the
/// report, in its swap).
fn names_inside(dir: &Path, outputs: &[&Path]) -> Vec<String> {
    outputs
        .iter()
        .filter_map(|o| super::files::name_inside(dir, o))
        .collect()
}

/// Check `--report DIR` before any work ([`super::files::check_dir`]); `outputs` are the run's
/// other output files, which may lie in it.
pub fn check_report_dir(dir: &Path, outputs: &[&Path]) -> Result<(), CliError> {
    let inside = names_inside(dir, outputs);
    let owned = |name: &str| is_report_file(name) || inside.iter().any(|n| n == name);
    super::files::check_dir("--report", dir, &owned)
}

/// The files of `report` as a folder: index.html, report.md and its SVG figures (name, bytes).
fn report_folder(report: &design::Report) -> Vec<(String, Vec<u8>)> {
    let md = markdown::to_markdown(report);
    let mut files = vec![
        ("index.html".to_string(), html::to_html(report).into_bytes()),
        ("report.md".to_string(), md.text.into_bytes()),
    ];
    files.extend(
        md.files
            .into_iter()
            .map(|(name, svg)| (name, svg.into_bytes())),
    );
    files
}

/// Write `report` as the folder `dir` (`--report DIR`), written beside the old folder and
/// swapped in whole, with the run's other `outputs` (flag, path, bytes): all or none, those that
/// lie in the folder written into it ([`super::files::write_all`]).
pub(super) fn write_report(
    dir: &Path,
    report: &design::Report,
    outputs: Vec<(String, PathBuf, Vec<u8>)>,
) -> Result<(), CliError> {
    let files = report_folder(report);
    let figures = files.len() - 2;
    let folder = Folder {
        flag: "--report",
        dir,
        owned: &is_report_file,
        files,
    };
    super::files::write_all(outputs, Some(folder))?;
    announce_report(dir, figures);
    Ok(())
}

/// Say on stderr where the report went.
fn announce_report(dir: &Path, figures: usize) {
    eprintln!(
        "report written to {} and {} ({figures} figures)",
        dir.join("index.html").display(),
        dir.join("report.md").display(),
    );
}

/// Write the report directory and/or the control file if the flags ask for them
/// (`default_dir` is used when no `--report` was given, for `advisor report`); a control file in
/// the report folder is written with it.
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
    let control_text = |table: &ControlTable| match format {
        Some(ControlFormat::Csv) => control::to_csv(table),
        _ => format!("{:#}\n", control::to_json(table)),
    };
    let control_file = args.control.as_deref().filter(|_| format.is_some());
    match dir {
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
            let outputs = control_file
                .map(|path| {
                    let text = control_text(&report.control);
                    (
                        "--control".to_string(),
                        path.to_path_buf(),
                        text.into_bytes(),
                    )
                })
                .into_iter()
                .collect();
            write_report(dir, &report, outputs)?;
        }
        None => {
            if let Some(path) = control_file {
                let table = analysis::control_table(problem, &r.best.design)?;
                write("--control", path, &control_text(&table))?;
            }
        }
    }
    if let Some(path) = control_file {
        eprintln!("control-program settings written to {}", path.display());
    }
    Ok(())
}
