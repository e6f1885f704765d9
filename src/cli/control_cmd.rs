//! `advisor control`: valve settings and a switch-off rule that land the rod on a target for
//! every load of an envelope (issue 14); table or JSON, the rule file (`--out` JSON or CSV) and
//! the Structured Text block (`--out-st`).

use super::args::{count, Format, ScenarioArgs, TimingArgs, MAX_MASS_POINTS};
use super::error::CliError;
use super::optimize_cmd::{design_space_of, uncertain_box};
use super::{files, report_files};
use advisor::control::program::program_study;
use advisor::control::rule_file::RuleFile;
use advisor::control::{self, st, ControlResult, ControlSpec, RuleKind, DEFAULT_SCAN_TIME_S};
use advisor::optimize::DEFAULT_STROKE_MARGIN_FRACTION;
use advisor::problem::{Direction, InputError, Problem};
use advisor::report::design::control_program::{build_program, ProgramInput};
use advisor::simulate::{Controller, SwitchBy};
use advisor::units::{format_fixed, format_quantity, parse_list, parse_quantity, Dim};
use clap::Args;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::PathBuf;

/// Masses of the design envelope when `--mass` is a range without a count.
pub const DEFAULT_MASS_POINTS: usize = 3;
/// Design evaluations of the search by default.
pub const DEFAULT_MAX_EVALUATIONS: usize = 600;
/// Design evaluations of the search at most (`--max-evaluations`).
pub const MAX_EVALUATIONS: u64 = 100_000;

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

/// The controller of the timing flags, each flag not given taken from `default`; a value out
/// of range names its flag.
pub(super) fn controller_of(
    t: &TimingArgs,
    scan_offset: Option<&str>,
    default: Controller,
) -> Result<Controller, CliError> {
    let time = |text: Option<&String>, flag: &str, default: f64| {
        text.map_or(Ok(default), |t| quantity(t, Dim::Time, flag))
    };
    let c = Controller {
        scan_time_s: time(t.scan_time.as_ref(), "--scan-time", default.scan_time_s)?,
        io_delay_s: time(t.io_delay.as_ref(), "--io-delay", default.io_delay_s)?,
        scan_offset_s: time(
            scan_offset.map(str::to_string).as_ref(),
            "--scan-offset",
            0.0,
        )?,
        switch_by: t
            .switch_by
            .as_deref()
            .and_then(SwitchBy::from_name)
            .unwrap_or(default.switch_by),
    };
    c.validate().map_err(flagged)?;
    Ok(c)
}

/// The controller `control` designs for when no timing flag says otherwise.
pub const DEFAULT_CONTROLLER: Controller = Controller {
    scan_time_s: DEFAULT_SCAN_TIME_S,
    ..Controller::IDEAL
};

fn quantity(text: &str, dim: Dim, flag: &str) -> Result<f64, CliError> {
    parse_quantity(text, dim).map_err(|cause| {
        CliError::Input(InputError::Unit {
            at: String::new(),
            field: flag.into(),
            cause: Box::new(cause),
        })
    })
}

/// `--mass`: a list, or a range with or without `:COUNT`.
fn masses(text: &str, points: usize) -> Result<Vec<f64>, CliError> {
    let text = text.trim();
    let full = if text.contains("..") && !text.contains(':') {
        format!("{text}:{}", points.max(2))
    } else {
        text.to_string()
    };
    let mut m = parse_list(&full, Dim::Mass).map_err(|cause| InputError::Unit {
        at: String::new(),
        field: "--mass".into(),
        cause: Box::new(cause),
    })?;
    m.sort_by(f64::total_cmp);
    m.dedup();
    Ok(m)
}

fn directions(text: &str) -> Result<Vec<Direction>, CliError> {
    let mut out = Vec::new();
    for name in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let d = Direction::from_name(name).ok_or_else(|| {
            CliError::Usage(format!(
                "--direction {name}: not a direction (extend, retract)"
            ))
        })?;
        if !out.contains(&d) {
            out.push(d);
        }
    }
    Ok(out)
}

/// The flags that state a move over a load envelope, shared by `control` and
/// `optimize --objective cycle-time` (the same problem with another rule).
pub(super) struct MoveFlags<'a> {
    pub from: &'a str,
    pub target: &'a str,
    pub pmax: &'a str,
    pub tolerance: &'a str,
    pub stroke_margin: Option<&'a str>,
    pub free: Option<&'a str>,
    pub mass_points: usize,
    pub max_evaluations: usize,
    pub allow_cavitation: bool,
    pub uncertain: &'a [String],
    pub scenario: &'a ScenarioArgs,
    pub rule: RuleKind,
    pub timing: &'a TimingArgs,
}

/// The flags' problem and control specification.
fn spec(args: &ControlArgs) -> Result<(Problem, ControlSpec), CliError> {
    move_spec(&MoveFlags {
        from: &args.from,
        target: &args.target,
        pmax: &args.pmax,
        tolerance: &args.tolerance,
        stroke_margin: args.stroke_margin.as_deref(),
        free: args.free.as_deref(),
        mass_points: args.mass_points,
        max_evaluations: args.max_evaluations,
        allow_cavitation: args.allow_cavitation,
        uncertain: &args.uncertain,
        scenario: &args.scenario,
        rule: RuleKind::SpeedTable,
        timing: &args.controller,
    })
}

/// The problem and control specification of a move's flags.
pub(super) fn move_spec(f: &MoveFlags) -> Result<(Problem, ControlSpec), CliError> {
    if f.scenario.pulse.is_some() || f.scenario.switch_off_at.is_some() {
        return Err(CliError::Usage(
            "the switch-off is what is designed here: drop --pulse and --switch-off-at".into(),
        ));
    }
    // --mass and --direction name the envelope here, not one scenario.
    let mut scenario = f.scenario.clone();
    scenario.mass = None;
    scenario.direction = None;
    let problem = scenario.problem()?;
    let from_m = quantity(f.from, Dim::Length, "--from")?;
    let target_m = quantity(f.target, Dim::Length, "--target")?;
    let masses_kg = match &f.scenario.mass {
        Some(m) => masses(m, f.mass_points)?,
        None => vec![problem.params.mass],
    };
    let forward = if target_m >= from_m {
        Direction::Extend
    } else {
        Direction::Retract
    };
    let directions = match &f.scenario.direction {
        Some(d) => directions(d)?,
        None => vec![forward],
    };
    let stroke_margin_m = match f.stroke_margin {
        Some(t) => quantity(t, Dim::Length, "--stroke-margin")?,
        None => DEFAULT_STROKE_MARGIN_FRACTION * problem.params.stroke,
    };
    let spec = ControlSpec {
        from_m,
        target_m,
        pmax_pa: quantity(f.pmax, Dim::Pressure, "--pmax")?,
        masses_kg,
        directions,
        tolerance_m: quantity(f.tolerance, Dim::Length, "--tolerance")?,
        stroke_margin_m,
        space: design_space_of(f.free, None, &[], &problem)?.0,
        rule: f.rule,
        max_evaluations: f.max_evaluations.max(1),
        realistic_check: !f.allow_cavitation,
        uncertain: uncertain_box(f.uncertain, &problem)?,
        timing: controller_of(f.timing, None, DEFAULT_CONTROLLER)?,
    };
    spec.validate(&problem).map_err(flagged)?;
    Ok((problem, spec))
}

/// Run the search of `spec`; a specification error names its flag, no design is exit 1.
pub(super) fn solve(problem: &Problem, spec: &ControlSpec) -> Result<ControlResult, CliError> {
    control::control(problem, spec).map_err(|e| match e {
        control::ControlError::Input(i) => flagged(i),
        other => CliError::Infeasible(other.to_string()),
    })
}

/// The exit-1 answer of a search that landed no design within the limits: its text on stdout,
/// and in the message what would work at the closest design's speed (the largest scan time,
/// the tolerance, compare switching).
pub(super) fn unmet(spec: &ControlSpec, r: &ControlResult, output: String) -> CliError {
    CliError::Unmet {
        output,
        message: format!(
            "no design lands every envelope point within ±{} under pmax {}: the closest is shown above; {}",
            format_quantity(spec.tolerance_m, Dim::Length),
            format_quantity(spec.pmax_pa, Dim::Pressure),
            switching_text(spec, r)
        ),
    }
}

/// A specification error names its flag.
fn flagged(e: InputError) -> CliError {
    CliError::Input(match e {
        InputError::BadValue { at, field, message } => InputError::BadValue {
            at,
            field: format!("--{}", field.replace('_', "-")),
            message,
        },
        other => other,
    })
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
    let (problem, spec) = spec(args)?;
    let r = solve(&problem, &spec)?;
    let file = RuleFile::of(&problem, &spec, &r);
    // Every output is written, or none.
    let mut outputs: Vec<(String, PathBuf, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.out {
        let text = if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
        {
            csv_text(&spec, &r).map_err(|e| CliError::io(path, e))?
        } else {
            format!("{:#}\n", result_json(&spec, &r, &file))
        };
        outputs.push(("--out".into(), path.clone(), text.into_bytes()));
    }
    if let Some(path) = &args.out_st {
        let text = st::structured_text(&file);
        outputs.push(("--out-st".into(), path.clone(), text.into_bytes()));
    }
    match &args.report {
        Some(dir) => {
            let study = program_study(&problem, &spec, &r);
            let report = build_program(ProgramInput {
                problem: &problem,
                spec: &spec,
                result: &r,
                study: &study,
            })?;
            // The report folder swapped in whole, the rule files with it (those in it, in it).
            report_files::write_report(dir, &report, outputs)?;
        }
        None => files::write_files(outputs)?,
    }
    let text = match args.format {
        Format::Json => format!("{:#}\n", result_json(&spec, &r, &file)),
        Format::Table => table(&problem, &spec, &r),
    };
    if r.feasible {
        Ok(text)
    } else {
        Err(unmet(&spec, &r, text))
    }
}

/// The JSON of one physics' runs over the scan offsets.
fn offset_json(r: &control::OffsetRuns) -> Value {
    json!({
        "physics": r.physics.name(),
        "offsets": r.offsets,
        "error_min_m": r.error_min_m,
        "error_max_m": r.error_max_m,
        "largest_gap_m": r.largest_gap_m,
        "cycle_time_s": r.cycle_time_s,
        "peak_pressure_pa": r.peak_pressure_pa,
        "switch_off_speed_m_s": r.switch_off_speed_m_s,
    })
}

/// The JSON of `control`: the rule file's keys, then the results.
pub fn result_json(spec: &ControlSpec, r: &ControlResult, file: &RuleFile) -> Value {
    let mut v = serde_json::to_value(file).unwrap_or(Value::Null);
    let checks: Vec<Value> = r
        .checks
        .iter()
        .map(|c| {
            json!({
                "mass_kg": c.point.mass_kg,
                "direction": c.point.direction,
                "parameters": control::corner_values(spec, c.point.corner)
                    .into_iter()
                    .map(|(k, v)| (k, json!(v)))
                    .collect::<serde_json::Map<String, Value>>(),
                "design_point": c.design_point,
                "switch_off_speed_m_s": c.metrics.switch_off_speed_m_s.abs(),
                "switch_off_time_s": c.metrics.switch_off_time_s,
                "final_position_m": c.metrics.final_position_m,
                "error_m": c.error_m,
                "error_min_m": c.runs.error_min_m,
                "error_max_m": c.runs.error_max_m,
                "offsets": c.runs.offsets,
                "largest_gap_m": c.runs.largest_gap_m,
                "cycle_time_s": c.runs.cycle_time_s,
                "peak_pressure_pa": c.runs.peak_pressure_pa,
                "realistic_peak_pressure_pa": c.realistic_peak_pa(),
                "realistic": c.realistic.as_ref().map(offset_json),
                "stroke_margin_m": c.metrics.stroke_margin_m,
            })
        })
        .collect();
    let worst = r.worst_error_m();
    v["results"] = json!({
        "feasible": r.feasible,
        "worst_cycle_time_s": r.worst_cycle_time_s(),
        "worst_realistic_cycle_time_s": r.worst_realistic_cycle_time_s(),
        "worst_error_m": worst,
        "tolerance_margin_m": spec.tolerance_m - worst,
        "constant_lead_enough": r.constant_lead_enough,
        "realistic_check": real_check_text(spec, r),
        "offsets": r.offsets(),
        "limits": r.limits,
        "active_limits": active_limits(spec, r),
        "switching": switching_text(spec, r),
        "evaluations": r.evaluations,
        "simulations": r.simulations,
        "points": checks,
        "failures": r.check_failures.iter().map(|(p, e)| json!({
            "mass_kg": p.mass_kg, "direction": p.direction, "error": e.to_string()
        })).collect::<Vec<_>>(),
    });
    v
}

/// The controller in words: `1 ms scan, I/O delay 0 s, switched by scan`.
pub(super) fn controller_text(t: &Controller) -> String {
    let time = |x: f64| format_quantity(x, Dim::Time);
    let task = if t.scan_time_s > 0.0 {
        format!("PLC task {}", time(t.scan_time_s))
    } else {
        "ideal controller (no scan)".into()
    };
    let how = match t.switch_by {
        SwitchBy::Scan => "switched by the block's output at the first scan where the rule holds",
        SwitchBy::Compare => {
            "switched by a compare output at the position the block wrote, independent of the scan"
        }
    };
    format!("{task}, I/O delay {}, {how}", time(t.io_delay_s))
}

/// The active limits in words (those used to [`control::ACTIVE_LIMIT_USE`] or more).
fn active_limits(spec: &ControlSpec, r: &ControlResult) -> Vec<String> {
    let len = |x: f64| format_quantity(x, Dim::Length);
    r.limits
        .uses
        .iter()
        .filter(|u| u.active)
        .map(|u| match u.name {
            "tolerance" => {
                let scan = if r.limits.scan_spread_m > 0.0 {
                    format!(
                        " at this scan time (the scan spreads the landing by ±{} of the ±{})",
                        len(r.limits.scan_spread_m),
                        len(spec.tolerance_m)
                    )
                } else {
                    String::new()
                };
                let oil = if r.limits.tolerance_binds_realistic {
                    ", through real oil (the landing with realistic physics)"
                } else {
                    ""
                };
                format!("the tolerance{scan}{oil}")
            }
            "pmax" => "pmax".into(),
            "stroke margin" => "the stroke margin".into(),
            "real-oil peak" => "real oil (the peak with realistic physics)".into(),
            other => other.into(),
        })
        .collect()
}

/// Whether scan switching suffices for this tolerance, or what would: the largest scan time at
/// the answer's speed, the tolerance needed at this scan time, compare switching.
pub(super) fn switching_text(spec: &ControlSpec, r: &ControlResult) -> String {
    let l = &r.limits;
    let len = |x: f64| format_quantity(x, Dim::Length);
    let time = |x: f64| format_quantity(x, Dim::Time);
    let t = &spec.timing;
    if t.switch_by == SwitchBy::Compare {
        return format!(
            "compare switching: the landing does not spread with the scan; the rule's own error is ±{} at {:.4} m/s; switched by the scan of {} this design would need a tolerance of ±{}",
            len(l.fit_error_m),
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.tolerance_needed_m)
        );
    }
    let largest = l.largest_scan_time_s.map_or("no scan time".into(), |s| {
        format!("a task of up to {}", time(s))
    });
    if r.feasible && l.scan_suffices {
        format!(
            "scan switching suffices: at {:.4} m/s the {} scan spreads the landing by ±{}, the rule's own error is ±{} (tolerance ±{}); this design would take {}; --switch-by compare removes the scan's spread",
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.scan_spread_m),
            len(l.fit_error_m),
            len(spec.tolerance_m),
            largest
        )
    } else {
        format!(
            "at the closest design's {:.4} m/s the {} scan spreads the landing by ±{} beside the rule's own error ±{}: scan switching needs a tolerance of ±{} at this scan time, or {} for ±{}; or switch by compare (--switch-by compare)",
            l.speed_m_s,
            time(t.scan_time_s),
            len(l.scan_spread_m),
            len(l.fit_error_m),
            len(l.tolerance_needed_m),
            largest,
            len(spec.tolerance_m)
        )
    }
}

/// The CSV of `--out FILE.csv`: one row per design value, table point and checked point.
fn csv_text(spec: &ControlSpec, r: &ControlResult) -> Result<String, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "kind",
        "direction",
        "mass_kg",
        "speed_m_s",
        "lead_m",
        "final_position_m",
        "error_m",
        "cycle_time_s",
        "peak_pressure_pa",
        "realistic_peak_pressure_pa",
        "name",
        "value",
    ])?;
    let d = &r.best.design;
    let opt = |x: Option<f64>| x.map_or("none".to_string(), |x| x.to_string());
    for (name, value) in [
        ("opening_m", d.opening_m.to_string()),
        ("response_time_s", d.response_time_s.to_string()),
        ("throttle_a_m2", opt(d.throttle_a_m2)),
        ("throttle_b_m2", opt(d.throttle_b_m2)),
        ("from_m", spec.from_m.to_string()),
        ("target_m", spec.target_m.to_string()),
        ("tolerance_m", spec.tolerance_m.to_string()),
    ] {
        w.write_record(["design", "", "", "", "", "", "", "", "", "", name, &value])?;
    }
    for (dir, rule) in &r.best.rules {
        for (v, l) in rule.speeds_m_s.iter().zip(&rule.leads_m) {
            w.write_record([
                "rule",
                dir.name(),
                "",
                &v.to_string(),
                &l.to_string(),
                "",
                "",
                "",
                "",
                "",
                "",
                "",
            ])?;
        }
    }
    for c in &r.checks {
        let rule = r.best.rule(c.point.direction);
        let speed = c.metrics.switch_off_speed_m_s.abs();
        w.write_record([
            "point",
            c.point.direction.name(),
            &c.point.mass_kg.to_string(),
            &speed.to_string(),
            &rule.map_or(String::new(), |r| r.lead(speed).to_string()),
            &c.metrics.final_position_m.to_string(),
            &c.error_m.to_string(),
            &c.metrics.cycle_time_s.to_string(),
            &c.metrics.peak_pressure_pa.to_string(),
            &c.realistic_peak_pa()
                .map_or(String::new(), |p| p.to_string()),
            "",
            "",
        ])?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// The table for people.
fn table(p: &Problem, spec: &ControlSpec, r: &ControlResult) -> String {
    let mut s = table_head("advisor control", p, spec, r);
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
    s
}

/// The first lines of a move's table: the move, the physics and the design.
pub(super) fn table_head(
    title: &str,
    p: &Problem,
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
    let _ = writeln!(s, "controller: {}", controller_text(&spec.timing));
    if !spec.uncertain.is_empty() {
        let boxes: Vec<String> = spec
            .uncertain
            .iter()
            .map(|u| {
                let q = |x: f64| format_quantity(x, u.dim());
                format!("{} {} .. {}", u.name, q(u.lo), q(u.hi))
            })
            .collect();
        let _ = writeln!(
            s,
            "uncertain: {} (every point at the nominal values and at every corner)",
            boxes.join(", ")
        );
    }
    let d = &r.best.design;
    let area = |x: Option<f64>| x.map_or("none".into(), |a| format_quantity(a, Dim::Area));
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
        area(d.throttle_a_m2),
        area(d.throttle_b_m2)
    );
    s
}

/// Which parameter set a point is at: `nominal`, or each uncertain parameter's end
/// (`pump_pressure 6.615 MPa`).
fn corner_label(spec: &ControlSpec, corner: Option<u32>) -> String {
    if corner.is_none() {
        return "nominal".into();
    }
    control::corner_values(spec, corner)
        .iter()
        .zip(&spec.uncertain)
        .map(|((name, v), u)| format!("{name} {}", format_quantity(*v, u.dim())))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What the real-oil check did: on (and whether every realistic peak met pmax and every
/// realistic landing the tolerance), waived, or not applicable (the physics is realistic
/// already).
fn real_check_text(spec: &ControlSpec, r: &ControlResult) -> String {
    let pmax = format_quantity(spec.pmax_pa, Dim::Pressure);
    if !spec.realistic_check {
        return "waived (--allow-cavitation): realistic-physics peaks and landings not checked"
            .into();
    }
    let real: Vec<&control::OffsetRuns> = r
        .checks
        .iter()
        .filter_map(|c| c.realistic.as_ref())
        .collect();
    if real.is_empty() && r.checks.iter().all(|c| c.real_failure.is_none()) {
        return "not needed (the physics is realistic already)".into();
    }
    let peak = real.iter().map(|o| o.peak_pressure_pa).fold(0.0, f64::max);
    let error = real
        .iter()
        .map(|o| o.worst_error_m().abs())
        .fold(0.0, f64::max);
    let failed = r.checks.iter().any(|c| c.real_failure.is_some());
    format!(
        "on: with realistic physics (cavitating oil, air, end stops) the highest peak is {} {} pmax {}, the largest landing error {} {} the tolerance ±{}{}",
        format_quantity(peak, Dim::Pressure),
        if peak <= spec.pmax_pa { "<=" } else { ">" },
        pmax,
        format_quantity(error, Dim::Length),
        if error <= spec.tolerance_m { "within" } else { "OUTSIDE" },
        format_quantity(spec.tolerance_m, Dim::Length),
        if failed {
            "; a realistic run failed"
        } else {
            ""
        }
    )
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
    let range = |o: &control::OffsetRuns| {
        format!("{:+.4} .. {:+.4}", o.error_min_m * 1e3, o.error_max_m * 1e3)
    };
    for c in &r.checks {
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
    let active = active_limits(spec, r);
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
    let _ = writeln!(s, "switching: {}", switching_text(spec, r));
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
}
