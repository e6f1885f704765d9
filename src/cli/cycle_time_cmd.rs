//! `advisor optimize --objective cycle-time` (issue 14, item 4): the problem of `advisor control`
//! (a move `--from → --target` for every load of the `--mass` envelope, peak ≤ pmax, final
//! position within ±tolerance, stroke margin; least worst cycle time) with the switch-off rule
//! fixed to one constant lead per direction: the rule of a controller that measures the position
//! only. Its cycle time against `control`'s shows what the speed → lead table buys.

use super::args::{first_given, Format, OptimizeArgs};
use super::control_cmd::{self, MoveFlags, DEFAULT_MASS_POINTS, DEFAULT_MAX_EVALUATIONS};
use super::error::CliError;
use advisor::control::rule_file::RuleFile;
use advisor::control::{ControlResult, ControlSpec, RuleKind, DEFAULT_TOLERANCE_M};
use advisor::problem::Problem;
use advisor::units::{format_fixed, format_quantity, Dim};
use serde_json::{json, Value};
use std::fmt::Write;

/// `optimize` flags that belong to the other objectives, refused with cycle-time.
fn refuse_other_flags(args: &OptimizeArgs) -> Result<(), CliError> {
    match first_given(&[
        ("--speed", args.speed.is_some()),
        ("--tmax", args.tmax.is_some()),
        ("--report", args.report.is_some()),
        ("--control", args.control.is_some()),
    ]) {
        Some(flag) => Err(CliError::Usage(format!(
            "{flag} is not used by --objective cycle-time (the move and the envelope are: --from, --target, --tolerance, --mass; `advisor control --report DIR` reports a control program)"
        ))),
        None => Ok(()),
    }
}

/// `advisor optimize --objective cycle-time`.
pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    refuse_other_flags(args)?;
    let (Some(from), Some(target)) = (&args.from, &args.target) else {
        return Err(CliError::Usage(
            "--objective cycle-time needs the move: --from and --target, e.g. --from 100mm --target 600mm".into(),
        ));
    };
    let default_tolerance = format_quantity(DEFAULT_TOLERANCE_M, Dim::Length);
    let (problem, spec) = control_cmd::move_spec(&MoveFlags {
        from,
        target,
        pmax: &args.pmax,
        tolerance: args.tolerance.as_deref().unwrap_or(&default_tolerance),
        stroke_margin: args.stroke_margin.as_deref(),
        free: args.free.as_deref(),
        mass_points: args.mass_points.unwrap_or(DEFAULT_MASS_POINTS),
        max_evaluations: DEFAULT_MAX_EVALUATIONS,
        allow_cavitation: args.allow_cavitation,
        uncertain: &args.uncertain,
        scenario: &args.scenario,
        rule: RuleKind::ConstantLead,
        timing: &args.controller,
    })?;
    let r = control_cmd::solve(&problem, &spec)?;
    let text = match args.format {
        Format::Json => format!("{:#}\n", result_json(&problem, &spec, &r)),
        Format::Table => table(&problem, &spec, &r),
    };
    if r.feasible {
        Ok(text)
    } else {
        Err(control_cmd::unmet(&spec, &r, text))
    }
}

/// The constant lead of each direction, m (the rule's one table point).
fn constant_leads(r: &ControlResult) -> Vec<(advisor::problem::Direction, f64)> {
    r.best
        .rules
        .iter()
        .map(|(d, rule)| (*d, rule.leads_m.first().copied().unwrap_or(0.0)))
        .collect()
}

/// The `advisor control` command line of the same problem: what to run to compare.
pub fn control_command(spec: &ControlSpec) -> String {
    let len = |x: f64| format_quantity(x, Dim::Length).replace(' ', "");
    let masses: Vec<String> = spec
        .masses_kg
        .iter()
        .map(|m| format_quantity(*m, Dim::Mass).replace(' ', ""))
        .collect();
    let directions: Vec<&str> = spec.directions.iter().map(|d| d.name()).collect();
    let time = |x: f64| format_quantity(x, Dim::Time).replace(' ', "");
    let t = &spec.timing;
    let delay = if t.io_delay_s > 0.0 {
        format!(" --io-delay {}", time(t.io_delay_s))
    } else {
        String::new()
    };
    format!(
        "advisor control --from {} --target {} --pmax {} --tolerance {} --mass {} --direction {} --scan-time {}{delay} --switch-by {}",
        len(spec.from_m),
        len(spec.target_m),
        format_quantity(spec.pmax_pa, Dim::Pressure).replace(' ', ""),
        len(spec.tolerance_m),
        masses.join(","),
        directions.join(","),
        time(t.scan_time_s),
        t.switch_by.name()
    )
}

/// What the comparison with `control` says.
const COMPARE_WHY: &str = "designs a speed -> lead table for the same move and envelope: the table follows the run-out as it changes with the load, so it may allow a faster design than one lead";

/// The JSON of cycle-time: `control`'s keys (design, rule, per-point results) and the constant
/// leads, the objective and the comparison.
fn result_json(p: &Problem, spec: &ControlSpec, r: &ControlResult) -> Value {
    let mut v = control_cmd::result_json(spec, r, &RuleFile::of(p, spec, r));
    v["objective"] = json!("cycle-time");
    v["constant_leads"] = constant_leads(r)
        .into_iter()
        .map(|(d, lead_m)| json!({"direction": d, "lead_m": lead_m}))
        .collect();
    v["compare"] = json!({"command": control_command(spec), "why": COMPARE_WHY});
    v
}

fn table(p: &Problem, spec: &ControlSpec, r: &ControlResult) -> String {
    let mut s = control_cmd::table_head("advisor optimize --objective cycle-time", p, spec, r);
    let _ = writeln!(
        s,
        "switch-off rule: one constant lead per direction (switch off when the distance to go <= lead, whatever the speed):"
    );
    for (d, lead) in constant_leads(r) {
        let _ = writeln!(s, "  {:<8} {}", d.name(), format_fixed(lead, Dim::Length));
    }
    control_cmd::table_checks(&mut s, spec, r);
    let _ = writeln!(s, "compare: `{}` {COMPARE_WHY}", control_command(spec));
    s
}
