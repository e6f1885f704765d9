//! `advisor optimize --objective cycle-time`: the optimize flags as the control request's
//! input for the same move with one constant lead per direction
//! ([`advisor::request::ControlRequest::cycle_time`], which refuses the other objectives'
//! options), and its answer as a table or JSON.

use super::args::OptimizeArgs;
use super::control_cmd::{self, MoveFlags};
use super::error::CliError;
use super::output;
use super::spelling::FLAGS;
use advisor::report::tables::control::cycle_time_table;
use advisor::request::control::ControlRequest;

/// `advisor optimize --objective cycle-time`.
pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    let mut input = control_cmd::move_input(&MoveFlags {
        from: args.from.as_deref(),
        target: args.target.as_deref(),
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
    })?;
    // The other objectives' options, refused by the request.
    for (name, value) in [
        ("speed", &args.speed),
        ("tmax", &args.tmax),
        ("samples", &args.samples),
        ("bounds", &args.bounds),
        ("shard", &args.shard),
    ] {
        if let Some(v) = value {
            input.push(name, v.as_str());
        }
    }
    for (name, given) in [
        ("report", args.report.is_some()),
        ("control", args.control.is_some()),
    ] {
        if given {
            input.push(name, true);
        }
    }
    let req = ControlRequest::cycle_time(&args.scenario.source()?, input)?;
    super::args::print_note_list(&req.notes());
    let answer = req.run()?;
    let text = control_cmd::answer_text(&req, &answer, args.format, cycle_time_table);
    output::finish(&answer, text, answer.failure_message(&FLAGS))
}
