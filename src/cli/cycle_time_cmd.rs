//! `advisor optimize --objective cycle-time`: the problem of `advisor control`
//! (a move `--from → --target` for every load of the `--mass` envelope, peak ≤ pmax, final
//! position within ±tolerance, stroke margin; least worst cycle time) with the switch-off rule
//! fixed to one constant lead per direction: the rule of a controller that measures the position
//! only. Its cycle time against `control`'s shows what the speed → lead table buys.

use super::args::{first_given, Format, OptimizeArgs};
use super::control_cmd::{self, MoveFlags};
use super::error::CliError;
use super::spelling::FLAGS;
use advisor::contract::control::{constant_leads, control_command, COMPARE_WHY};
use advisor::control::{ControlResult, ControlSpec, RuleKind};
use advisor::problem::{Problem, ProblemIdentity};
use advisor::units::{format_fixed, Dim};
use std::fmt::Write;

/// `optimize` flags that belong to the other objectives, refused with cycle-time.
fn refuse_other_flags(args: &OptimizeArgs) -> Result<(), CliError> {
    match first_given(&[
        ("--speed", args.speed.is_some()),
        ("--tmax", args.tmax.is_some()),
        ("--report", args.report.is_some()),
        ("--control", args.control.is_some()),
        ("--samples", args.samples.is_some()),
        ("--bounds", args.bounds.is_some()),
    ]) {
        Some(flag) => Err(CliError::flag(
            flag,
            "is not used by --objective cycle-time (the move and the envelope are: --from, --target, --tolerance, --mass; `advisor control --report DIR` reports a control program)",
        )),
        None => Ok(()),
    }
}

/// `advisor optimize --objective cycle-time`.
pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    refuse_other_flags(args)?;
    let (Some(from), Some(target)) = (&args.from, &args.target) else {
        return Err(CliError::flag(
            "--objective",
            "cycle-time needs the move: --from and --target, e.g. --from 100mm --target 600mm",
        ));
    };
    let req = control_cmd::move_request(
        &MoveFlags {
            from,
            target,
            pmax: &args.pmax,
            tolerance: args.tolerance.as_deref(),
            stroke_margin: args.stroke_margin.as_deref(),
            free: args.free.as_deref(),
            mass_points: args.mass_points,
            max_evaluations: None,
            allow_cavitation: args.allow_cavitation,
            uncertain: &args.uncertain,
            calibrated: &args.calibrated,
            scenario: &args.scenario,
            timing: &args.controller,
        },
        RuleKind::ConstantLead,
    )?;
    let answer = req.run()?;
    let text = match args.format {
        Format::Json => format!("{:#}\n", answer.json()),
        Format::Table => table(
            &req.problem,
            &answer.identity(),
            &req.spec,
            &answer.result,
            &answer.warnings(&FLAGS),
        ),
    };
    if answer.feasible() {
        Ok(text)
    } else {
        Err(control_cmd::unmet(&answer, text))
    }
}

fn table(
    p: &Problem,
    id: &ProblemIdentity,
    spec: &ControlSpec,
    r: &ControlResult,
    warnings: &[String],
) -> String {
    let mut s = control_cmd::table_head("advisor optimize --objective cycle-time", p, id, spec, r);
    let _ = writeln!(
        s,
        "switch-off rule: one constant lead per direction (switch off when the distance to go <= lead, whatever the speed):"
    );
    for (d, lead) in constant_leads(r) {
        let _ = writeln!(s, "  {:<8} {}", d.name(), format_fixed(lead, Dim::Length));
    }
    control_cmd::table_checks(&mut s, spec, r);
    let _ = writeln!(s, "compare: `{}` {COMPARE_WHY}", control_command(spec));
    control_cmd::table_warnings(&mut s, warnings);
    s
}
