//! `advisor control`: valve settings and a switch-off rule that land the rod on a target for
//! every load of an envelope, asked through the library's control request
//! ([`advisor::request::ControlRequest`]); the answer as a table or JSON, the rule file (`--out`
//! JSON or CSV) and the Structured Text block (`--out-st`).

use super::args::{count, print_note_list, CalibratedArgs, Format, ScenarioArgs, TimingArgs};
use super::error::CliError;
use super::spelling::FLAGS;
use super::{files, output, report_files};
use advisor::report::tables::control::{move_table, MoveView};
use advisor::request::control::{
    ControlAnswer, ControlRequest, DEFAULT_MASS_POINTS, DEFAULT_MAX_EVALUATIONS, DEFAULT_TOLERANCE,
    MAX_EVALUATIONS, MAX_MASS_POINTS,
};
use advisor::request::Input;
use clap::builder::PossibleValuesParser;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ControlArgs {
    /// Start of the move, from the cap end, e.g. 100mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub from: String,
    /// Target of the move, e.g. 600mm; or a target range, e.g. 200mm..700mm (its ends and
    /// middle; 200mm..700mm:5 or a list for others): the rule is proven at every target of it
    /// and the return from each, so it is the program's range of braking positions.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub target: String,
    /// Peak-pressure limit at every envelope point, e.g. 20.63MPa.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub pmax: String,
    /// Positioning tolerance: final position within +/- this of the target.
    #[arg(
        long,
        value_name = "Q",
        default_value = DEFAULT_TOLERANCE,
        allow_hyphen_values = true
    )]
    pub tolerance: String,
    /// Smallest distance the rod may come to either stroke end (default 2 % of the stroke).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub stroke_margin: Option<String>,
    /// Free design variables (default all): opening,response_time,throttle_a,throttle_b.
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: Option<String>,
    /// Masses of the envelope when --mass is a range without :COUNT.
    #[arg(long, default_value_t = DEFAULT_MASS_POINTS, value_parser = count::<2, MAX_MASS_POINTS>, allow_hyphen_values = true)]
    pub mass_points: usize,
    /// Design evaluations of the search at most (each simulates every envelope point).
    #[arg(long, default_value_t = DEFAULT_MAX_EVALUATIONS, value_parser = count::<1, MAX_EVALUATIONS>, allow_hyphen_values = true)]
    pub max_evaluations: usize,
    /// Do not reject a design whose peak under the rule with realistic physics (cavitating oil,
    /// air, end stops) exceeds pmax (under --physics paper it is checked by default, as in
    /// optimize).
    #[arg(long)]
    pub allow_cavitation: bool,
    /// Uncertain parameters: the rule must land every load within the tolerance at every corner
    /// of the box too, e.g. pump_pressure=±5% or bulk_modulus=±15%,coulomb_friction=±30%
    /// (+- for ±), as in optimize.
    #[arg(long, value_name = "NAME=±X,...", allow_hyphen_values = true)]
    pub uncertain: Vec<String>,
    #[command(flatten)]
    pub calibrated: CalibratedArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    /// Write the design, the rule tables and the per-point results: FILE.json (read back by
    /// `simulate --rule`) or FILE.csv.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Write the rule as an IEC 61131-3 Structured Text FUNCTION_BLOCK.
    #[arg(long, value_name = "FILE.st")]
    pub out_st: Option<PathBuf>,
    /// Write the control-program report into DIR: index.html, report.md and its SVG figures
    /// (landing of the lightest and heaviest load, the rule, the error across the loads, the
    /// cycle time against the tolerance; the last one runs the search again at 3 more
    /// tolerances).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// The PLC's timing.
    #[command(flatten)]
    pub controller: TimingArgs,
    /// How the proof runs the scan offsets: bounded (a few offsets per point and physics
    /// simulated, more where the landing bends and where the delay wraps, the others bounded
    /// from the chord between their neighbours; default), branched (every offset's run branched
    /// from one approach per point and physics at its falling edge) or exhaustive (every
    /// offset's run from the start). Branched and exhaustive give the same runs, bit for bit.
    #[arg(long, value_name = "MODE", value_parser = PossibleValuesParser::new(["bounded", "branched", "exhaustive"]))]
    pub proof: Option<String>,
    /// The envelope: --mass 17kg..57kg (or a list), --direction extend,retract; the rest as in
    /// simulate.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// The flags that state a move over a load envelope, shared by `control` and
/// `optimize --objective cycle-time` (the same question with another rule), as the library's
/// input.
pub(super) struct MoveFlags<'a> {
    pub from: Option<&'a str>,
    pub target: Option<&'a str>,
    pub pmax: &'a str,
    pub tolerance: Option<&'a str>,
    pub stroke_margin: Option<&'a str>,
    pub free: Option<&'a str>,
    pub mass_points: Option<usize>,
    pub max_evaluations: Option<usize>,
    pub allow_cavitation: bool,
    pub uncertain: &'a [String],
    pub calibrated: &'a CalibratedArgs,
    pub scenario: &'a ScenarioArgs,
    pub timing: &'a TimingArgs,
}

/// The flags of `control` alone (not `optimize --objective cycle-time`'s) into `input`.
fn push_control_only(input: &mut Input, args: &ControlArgs) {
    input.push("report", args.report.is_some());
    if let Some(p) = &args.proof {
        input.push("proof", p.as_str());
    }
}

/// The timing flags into `input`, by the request's names.
pub(super) fn push_timing(input: &mut Input, t: &TimingArgs) {
    for (name, v) in [
        ("scan_time", &t.scan_time),
        ("io_delay", &t.io_delay),
        ("switch_by", &t.switch_by),
    ] {
        if let Some(v) = v {
            input.push(name, v.as_str());
        }
    }
}

/// The request's input of a move's flags.
pub(super) fn move_input(f: &MoveFlags) -> Result<Input, CliError> {
    let mut input = f.scenario.input()?;
    input.push("pmax", f.pmax);
    for (name, v) in [
        ("from", f.from),
        ("target", f.target),
        ("tolerance", f.tolerance),
        ("stroke_margin", f.stroke_margin),
        ("free", f.free),
    ] {
        if let Some(v) = v {
            input.push(name, v);
        }
    }
    if let Some(n) = f.mass_points {
        input.push("mass_points", n as u64);
    }
    if let Some(n) = f.max_evaluations {
        input.push("max_evaluations", n as u64);
    }
    if f.allow_cavitation {
        input.push("allow_cavitation", true);
    }
    for u in f.uncertain {
        input.push("uncertain", u.as_str());
    }
    f.calibrated.push(&mut input)?;
    push_timing(&mut input, f.timing);
    Ok(input)
}

/// The files of `--out`, `--out-st` and `--report`, refused before the search when two name one
/// file or one cannot be written.
fn check_outputs(args: &ControlArgs) -> Result<(), CliError> {
    let mut named: Vec<(&str, &std::path::Path)> = Vec::new();
    if let Some(p) = &args.out {
        named.push(("--out", p));
    }
    if let Some(p) = &args.out_st {
        named.push(("--out-st", p));
    }
    let report_files: Vec<PathBuf> = args
        .report
        .iter()
        .flat_map(|d| [d.join("index.html"), d.join("report.md")])
        .collect();
    for p in &report_files {
        named.push(("--report", p));
    }
    files::check_distinct(&named)?;
    for (flag, path) in &named {
        files::check_output(flag, path, &[])?;
    }
    if let Some(dir) = &args.report {
        // Replaced whole: refused now if it holds other files than the run writes.
        let outputs: Vec<&std::path::Path> = [&args.out, &args.out_st]
            .into_iter()
            .flatten()
            .map(|p| p.as_path())
            .collect();
        report_files::check_report_dir(dir, &outputs)?;
    }
    Ok(())
}

/// Every output the flags ask for is written, or none.
fn write_outputs(args: &ControlArgs, answer: &ControlAnswer) -> Result<(), CliError> {
    let mut outputs: Vec<(String, PathBuf, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.out {
        let text = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        {
            answer.csv().map_err(|e| CliError::io(path, e))?
        } else {
            output::json(answer)
        };
        outputs.push(("--out".into(), path.clone(), text.into_bytes()));
    }
    if let Some(path) = &args.out_st {
        outputs.push((
            "--out-st".into(),
            path.clone(),
            answer.structured_text().into_bytes(),
        ));
    }
    match &args.report {
        // The report folder swapped in whole, the rule files with it (those in it, in it).
        Some(dir) => report_files::write_report(dir, &answer.report_files(), outputs)?,
        None => files::write_files(outputs)?,
    }
    Ok(())
}

pub fn run(args: &ControlArgs) -> Result<String, CliError> {
    check_outputs(args)?;
    let mut input = move_input(&MoveFlags {
        from: Some(&args.from),
        target: Some(&args.target),
        pmax: &args.pmax,
        tolerance: Some(&args.tolerance),
        stroke_margin: args.stroke_margin.as_deref(),
        free: args.free.as_deref(),
        mass_points: Some(args.mass_points),
        max_evaluations: Some(args.max_evaluations),
        allow_cavitation: args.allow_cavitation,
        uncertain: &args.uncertain,
        calibrated: &args.calibrated,
        scenario: &args.scenario,
        timing: &args.controller,
    })?;
    push_control_only(&mut input, args);
    let req = ControlRequest::from_input(&args.scenario.source()?, input)?;
    print_note_list(&req.notes());
    let answer = req.run()?;
    write_outputs(args, &answer)?;
    let text = answer_text(&req, &answer, args.format, move_table);
    output::finish(&answer, text, answer.failure_message(&FLAGS))
}

/// A move's answer as JSON, or as the table `table` draws of it (`control`'s or `optimize
/// --objective cycle-time`'s).
pub(super) fn answer_text(
    req: &ControlRequest,
    answer: &ControlAnswer,
    format: Format,
    table: fn(&MoveView, &dyn advisor::spelling::Spelling) -> String,
) -> String {
    match format {
        Format::Json => output::json(answer),
        Format::Table => table(
            &MoveView {
                problem: &req.problem,
                identity: &answer.identity(),
                spec: &req.spec,
                result: &answer.result,
                warnings: &answer.warnings(&FLAGS),
                notes: &answer.notes(&FLAGS),
            },
            &FLAGS,
        ),
    }
}
