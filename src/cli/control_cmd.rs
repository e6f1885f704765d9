//! `advisor control`: valve settings and a switch-off rule that land the rod on a target for
//! every load of an envelope, asked through the library's control request
//! ([`advisor::request::ControlRequest`]); the answer as a table or JSON, the rule file (`--out`
//! JSON or CSV) and the Structured Text block (`--out-st`).

use super::args::{count, print_note_list, CalibratedArgs, Format, ScenarioArgs, TimingArgs};
use super::error::CliError;
use super::spelling::FLAGS;
use super::{files, report_files};
use advisor::contract::control::{
    active_limits, control_csv, controller_text, corner_label, real_check_text, switching_text,
};
use advisor::control::program::program_study;
use advisor::control::{st, ControlResult, ControlSpec, RuleKind};
use advisor::problem::{Problem, ProblemIdentity};
use advisor::report::design::control_program::{build_program, ProgramInput};
use advisor::request::control::{
    ControlAnswer, ControlRequest, DEFAULT_MASS_POINTS, DEFAULT_MAX_EVALUATIONS, MAX_EVALUATIONS,
    MAX_MASS_POINTS,
};
use advisor::request::Input;
use advisor::units::{format_fixed, format_quantity, Dim};
use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ControlArgs {
    /// Start of the move, from the cap end, e.g. 100mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub from: String,
    /// Target of the move, e.g. 600mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub target: String,
    /// Peak-pressure limit at every envelope point, e.g. 20.63MPa.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub pmax: String,
    /// Positioning tolerance: final position within +/- this of the target.
    #[arg(
        long,
        value_name = "Q",
        default_value = "0.5mm",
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
    /// The envelope: --mass 17kg..57kg (or a list), --direction extend,retract; the rest as in
    /// simulate.
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// The flags that state a move over a load envelope, shared by `control` and
/// `optimize --objective cycle-time` (the same question with another rule), as the library's
/// input.
pub(super) struct MoveFlags<'a> {
    pub from: &'a str,
    pub target: &'a str,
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

/// The control request of a move's flags, for the rule `rule`.
pub(super) fn move_request(f: &MoveFlags, rule: RuleKind) -> Result<ControlRequest, CliError> {
    let mut input = f.scenario.input()?;
    input
        .push("from", f.from)
        .push("target", f.target)
        .push("pmax", f.pmax);
    for (name, v) in [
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
    let req = ControlRequest::from_input(&f.scenario.source()?, input, rule)?;
    print_note_list(&req.notes());
    Ok(req)
}

/// The exit-1 answer of a search that landed no design within the limits: its text on stdout,
/// and in the message what would work at the closest design's speed.
pub(super) fn unmet(answer: &ControlAnswer, output: String) -> CliError {
    CliError::Unmet {
        output,
        message: answer.failure_message(&FLAGS).unwrap_or_default(),
    }
}

pub fn run(args: &ControlArgs) -> Result<String, CliError> {
    // Outputs that name one file are refused before the search.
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
    let req = move_request(
        &MoveFlags {
            from: &args.from,
            target: &args.target,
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
        },
        RuleKind::SpeedTable,
    )?;
    let answer = req.run()?;
    let (problem, spec, r) = (&req.problem, &req.spec, &answer.result);
    // Every output is written, or none.
    let mut outputs: Vec<(String, PathBuf, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.out {
        let text = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        {
            control_csv(spec, r).map_err(|e| CliError::io(path, e))?
        } else {
            format!("{:#}\n", answer.json())
        };
        outputs.push(("--out".into(), path.clone(), text.into_bytes()));
    }
    if let Some(path) = &args.out_st {
        let text = st::structured_text(&answer.file);
        outputs.push(("--out-st".into(), path.clone(), text.into_bytes()));
    }
    match &args.report {
        Some(dir) => {
            let study = program_study(problem, spec, r);
            let report = build_program(ProgramInput {
                problem,
                spec,
                result: r,
                study: &study,
            })?;
            // The report folder swapped in whole, the rule files with it (those in it, in it).
            report_files::write_report(dir, &report, outputs)?;
        }
        None => files::write_files(outputs)?,
    }
    let text = match args.format {
        Format::Json => format!("{:#}\n", answer.json()),
        Format::Table => table(
            problem,
            &answer.identity(),
            spec,
            r,
            &answer.warnings(&FLAGS),
        ),
    };
    if answer.feasible() {
        Ok(text)
    } else {
        Err(unmet(&answer, text))
    }
}

/// The table for people.
fn table(
    p: &Problem,
    id: &ProblemIdentity,
    spec: &ControlSpec,
    r: &ControlResult,
    warnings: &[String],
) -> String {
    let mut s = table_head("advisor control", p, id, spec, r);
    for (dir, rule) in &r.best.rules {
        let _ = writeln!(
            s,
            "switch-off rule, {} (switch off when the distance to go <= lead at the measured speed):",
            dir.name()
        );
        let _ = writeln!(s, "  {:>12}  {:>10}", "speed m/s", "lead mm");
        for (v, l) in rule.speeds_m_s.iter().zip(&rule.leads_m) {
            let _ = writeln!(s, "  {v:>12.4}  {:>10.3}", l * 1e3);
        }
    }
    let _ = writeln!(
        s,
        "a constant lead per direction {} enough",
        if r.constant_lead_enough {
            "would be"
        } else {
            "would not be"
        }
    );
    table_checks(&mut s, spec, r);
    table_warnings(&mut s, warnings);
    s
}

/// The warnings of a move's answer, one a line (nothing without any).
pub(super) fn table_warnings(s: &mut String, warnings: &[String]) {
    if !warnings.is_empty() {
        let _ = writeln!(s, "warnings:");
        for w in warnings {
            let _ = writeln!(s, "  - {w}");
        }
    }
}

/// The first lines of a move's table: the move, the physics and the design.
pub(super) fn table_head(
    title: &str,
    p: &Problem,
    id: &ProblemIdentity,
    spec: &ControlSpec,
    r: &ControlResult,
) -> String {
    let mut s = String::new();
    let len = |x: f64| format_quantity(x, Dim::Length);
    let (lo, hi) = spec.mass_range();
    let _ = writeln!(
        s,
        "{title}: move {} -> {}, tolerance ±{}, pmax {}, masses {} .. {} ({} points), {}",
        len(spec.from_m),
        len(spec.target_m),
        len(spec.tolerance_m),
        format_quantity(spec.pmax_pa, Dim::Pressure),
        format_quantity(lo, Dim::Mass),
        format_quantity(hi, Dim::Mass),
        spec.masses_kg.len(),
        spec.directions
            .iter()
            .map(|d| d.name())
            .collect::<Vec<_>>()
            .join(" + ")
    );
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    let _ = writeln!(s, "{}", id.summary());
    let _ = writeln!(s, "controller: {}", controller_text(&spec.timing));
    if !spec.uncertain.is_empty() {
        let boxes: Vec<String> = spec.uncertain.iter().map(|u| u.span_text()).collect();
        let _ = writeln!(
            s,
            "uncertain: {} (every point at the nominal values and at every corner)",
            boxes.join(", ")
        );
    }
    let d = &r.best.design;
    let area = |var: advisor::optimize::Var, x: Option<f64>| {
        advisor::report::design::fmt_throttle(x, spec.space.box_top(var))
    };
    let _ = writeln!(s, "design:");
    let _ = writeln!(s, "  opening                {}", len(d.opening_m));
    let _ = writeln!(
        s,
        "  response time          {}",
        format_quantity(d.response_time_s, Dim::Time)
    );
    let _ = writeln!(
        s,
        "  throttle A / B         {} / {}",
        area(advisor::optimize::Var::ThrottleA, d.throttle_a_m2),
        area(advisor::optimize::Var::ThrottleB, d.throttle_b_m2)
    );
    let law = advisor::model::valve::SpoolLaw::of(&d.apply(p));
    if let Some(m) = advisor::duty::metering_text(&law) {
        let _ = writeln!(s, "  metering               {m}");
    }
    s
}

/// The last lines of a move's table: every point simulated under the rule, and the summary.
pub(super) fn table_checks(s: &mut String, spec: &ControlSpec, r: &ControlResult) {
    let n = r.offsets();
    let _ = writeln!(
        s,
        "checked under the rule as the PLC applies it, at {n} scan offset{} per point (the landing moves by at most {} between neighbouring offsets; * = a mass between the design points):",
        if n == 1 { "" } else { "s" },
        format_quantity(
            r.checks
                .iter()
                .flat_map(|c| std::iter::once(&c.runs).chain(c.realistic.as_ref()))
                .map(|o| o.largest_gap_m)
                .fold(0.0, f64::max),
            Dim::Length
        )
    );
    let real = r
        .checks
        .iter()
        .any(|c| c.realistic.is_some() || c.real_failure.is_some());
    let _ = write!(
        s,
        "  {:<8} {:>8} {:>10} {:>20} {:>8} {:>9}",
        "dir", "mass kg", "speed m/s", "error mm min..max", "cycle s", "peak MPa"
    );
    if real {
        let _ = write!(
            s,
            " | {:>20} {:>8} {:>9}",
            "real: error mm", "cycle s", "peak MPa"
        );
    }
    s.push('\n');
    let range = |o: &advisor::control::OffsetRuns| {
        format!("{:+.4} .. {:+.4}", o.error_min_m * 1e3, o.error_max_m * 1e3)
    };
    // By direction (in the order asked), then by mass: the checks come design points first.
    let mut rows: Vec<_> = r.checks.iter().collect();
    let dir = |d| spec.directions.iter().position(|x| *x == d);
    rows.sort_by(|a, b| {
        dir(a.point.direction)
            .cmp(&dir(b.point.direction))
            .then(a.point.mass_kg.total_cmp(&b.point.mass_kg))
    });
    for c in rows {
        let _ = write!(
            s,
            "  {:<8} {:>7.1}{} {:>10.4} {:>20} {:>8.4} {:>9.3}",
            c.point.direction.name(),
            c.point.mass_kg,
            if c.design_point { " " } else { "*" },
            c.runs.switch_off_speed_m_s,
            range(&c.runs),
            c.runs.cycle_time_s,
            c.runs.peak_pressure_pa / 1e6,
        );
        if real {
            match (&c.realistic, &c.real_failure) {
                (Some(o), _) => {
                    let _ = write!(
                        s,
                        " | {:>20} {:>8.4} {:>9.3}",
                        range(o),
                        o.cycle_time_s,
                        o.peak_pressure_pa / 1e6
                    );
                }
                (None, _) => s.push_str(" | failed"),
            }
        }
        s.push('\n');
        if !spec.uncertain.is_empty() {
            s.pop();
            let _ = writeln!(s, "  {}", corner_label(spec, c.point.corner));
        }
    }
    let _ = writeln!(s, "real-oil check: {}", real_check_text(spec, r));
    for (pt, e) in &r.check_failures {
        let _ = writeln!(
            s,
            "  {} {:.1} kg failed: {e}",
            pt.direction.name(),
            pt.mass_kg
        );
    }
    let uses: Vec<String> = r
        .limits
        .uses
        .iter()
        .map(|u| format!("{} {:.0} %", u.name, 100.0 * u.used))
        .collect();
    let active = active_limits(spec, r, &FLAGS);
    let _ = writeln!(
        s,
        "limits used: {}; active: {}",
        uses.join(", "),
        if active.is_empty() {
            "none".to_string()
        } else {
            active.join(", ")
        }
    );
    let _ = writeln!(s, "switching: {}", switching_text(spec, r, &FLAGS));
    let worst = r.worst_error_m();
    let real_cycle = r.worst_realistic_cycle_time_s().map_or(String::new(), |c| {
        format!(" ({} with realistic physics)", format_fixed(c, Dim::Time))
    });
    let _ = writeln!(
        s,
        "worst cycle time {}{real_cycle}; worst positioning error {:.4} mm, margin to the tolerance {:.4} mm; {} design evaluations, {} simulations",
        format_fixed(r.worst_cycle_time_s(), Dim::Time),
        worst * 1e3,
        (spec.tolerance_m - worst) * 1e3,
        r.evaluations,
        r.simulations
    );
    if let Some(f) = advisor::contract::control::fragility_text(spec, r) {
        let _ = writeln!(s, "{f}");
    }
}
