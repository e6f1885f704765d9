//! The report's files: the studies of the design (run by the report request) formatted as the design
//! report ([`advisor::report::design`]) and written as `index.html`
//! (self-contained), `report.md` and its SVG figures, and the control-program table as CSV or
//! JSON — for `advisor report` and for `advisor optimize --report DIR --control FILE`. All file
//! writing of the report lives here.

use super::args::OptimizeArgs;
use super::error::CliError;
use super::files::Folder;
use super::spelling::FLAGS;
use advisor::problem::{Field, InputError};
use advisor::report::design;
use advisor::request::report::control_texts;
use advisor::request::report::is_report_file;
use advisor::request::OptimizeAnswer;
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
    Ok(super::files::check_dir("--report", dir, &owned)?)
}

/// Write `report` as the folder `dir` (`--report DIR`: index.html, report.md and its SVG
/// figures, [`advisor::request::report::files`]), written beside the old folder and swapped in
/// whole, with the run's other `outputs` (flag, path, bytes): all or none, those that lie in the
/// folder written into it ([`super::files::write_all`]).
pub(super) fn write_report(
    dir: &Path,
    report: &[(String, String)],
    outputs: Vec<(String, PathBuf, Vec<u8>)>,
) -> Result<(), CliError> {
    let files: Vec<_> = report
        .iter()
        .cloned()
        .map(|(name, text)| (name, text.into_bytes()))
        .collect();
    let figures = files.iter().filter(|(n, _)| n.ends_with(".svg")).count();
    let folder = Folder {
        setting: "--report",
        dir,
        owned: &is_report_file,
        files,
    };
    super::files::write_all(outputs, Some(folder))?;
    announce_report(dir, figures);
    Ok(())
}

fn announce_report(dir: &Path, figures: usize) {
    eprintln!(
        "report written to {}, {} and {} ({figures} figures)",
        dir.join("index.html").display(),
        dir.join("report.md").display(),
        dir.join("report.json").display(),
    );
}

/// The `--control FILE` of a control table (its CSV and JSON texts) as an output (flag, path,
/// bytes), if the flags ask for one.
fn control_output(
    args: &OptimizeArgs,
    (csv, json): (String, String),
) -> Result<Option<(String, PathBuf, Vec<u8>)>, CliError> {
    let (Some(path), Some(format)) = (&args.control, control_format(args)?) else {
        return Ok(None);
    };
    let text = match format {
        ControlFormat::Csv => csv,
        ControlFormat::Json => json,
    };
    Ok(Some(("--control".into(), path.clone(), text.into_bytes())))
}

/// Write the report folder `dir` of `report` with the control file of the flags (all or none).
pub(super) fn write_report_and_control(
    args: &OptimizeArgs,
    dir: &Path,
    report: &design::Report,
) -> Result<(), CliError> {
    let control = control_output(args, control_texts(&report.control))?;
    let announce = control.as_ref().map(|(_, path, _)| path.clone());
    write_report(
        dir,
        &advisor::request::report::files(report),
        control.into_iter().collect(),
    )?;
    announce_control(announce.as_deref());
    Ok(())
}

fn announce_control(path: Option<&Path>) {
    if let Some(path) = path {
        eprintln!("control-program settings written to {}", path.display());
    }
}

/// Write the report directory (`--report DIR`) and/or the control file (`--control FILE`) of
/// an optimize answer if the flags ask for them; a control file in the report folder is written
/// with it.
pub(super) fn write_outputs(args: &OptimizeArgs, answer: &OptimizeAnswer) -> Result<(), CliError> {
    if let Some(dir) = &args.report {
        let report = advisor::request::report::report_of(answer, &FLAGS)?;
        write_report_and_control(args, dir, &report)?;
    } else if args.control.is_some() {
        let table = advisor::request::report::control_table(answer)?;
        if let Some(output) = control_output(args, control_texts(&table))? {
            let path = output.1.clone();
            super::files::write_files(vec![output])?;
            announce_control(Some(&path));
        }
    }
    Ok(())
}
