//! The report's files: the studies of the design ([`advisor::analysis`]) formatted as the design
//! report ([`advisor::report::design`]) and written as `index.html`
//! (self-contained), `report.md` and its SVG figures, and the control-program table as CSV or
//! JSON — for `advisor report` and for `advisor optimize --report DIR --control FILE`. All file
//! writing of the report lives here.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::spelling::FLAGS;
use advisor::analysis::control::ControlTable;
use advisor::problem::{Field, InputError};
use advisor::report::control;
use advisor::report::design;
use advisor::request::OptimizeAnswer;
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
        _ => Err(InputError::bad(
            Field::option("control"),
            format!(
                "{}: the file name must end in .csv or .json",
                path.display()
            ),
        )
        .into()),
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
    Ok(advisor::request::report::files(report)
        .into_iter()
        .map(|(name, text)| ("--report".to_string(), dir.join(name), text.into_bytes()))
        .collect())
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

/// Write the control file `--control FILE` of `table` if the flags ask for it.
pub(super) fn write_control(args: &OptimizeArgs, table: &ControlTable) -> Result<(), CliError> {
    let (Some(path), Some(format)) = (&args.control, control_format(args)?) else {
        return Ok(());
    };
    let text = match format {
        ControlFormat::Csv => control::to_csv(table),
        ControlFormat::Json => format!("{:#}\n", control::to_json(table)),
    };
    write("--control", path, &text)?;
    eprintln!("control-program settings written to {}", path.display());
    Ok(())
}

/// Write the report directory (`--report DIR`) and/or the control file (`--control FILE`) of
/// an optimize answer if the flags ask for them.
pub(super) fn write_outputs(args: &OptimizeArgs, answer: &OptimizeAnswer) -> Result<(), CliError> {
    if let Some(dir) = &args.report {
        let report = advisor::request::report::report_of(answer, &FLAGS)?;
        write_report(dir, &report)?;
        write_control(args, &report.control)?;
    } else if args.control.is_some() {
        write_control(args, &advisor::request::report::control_table(answer)?)?;
    }
    Ok(())
}
