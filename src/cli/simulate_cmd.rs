//! `advisor simulate`: the flags as a simulate request (the rule file read here, its verdict
//! the request's), the answer as a table or JSON, the trace and the plot as files.

use super::args::{print_notes, Format, SimulateArgs};
use super::control_cmd::push_timing;
use super::error::CliError;
use super::spelling::FLAGS;
use super::{files, output};
use advisor::report::tables::simulate::simulation_table;
use advisor::report::{time_history_svg, MAX_PLOT_SAMPLES};
use advisor::request::replay::RuleSource;
use advisor::request::SimulateRequest;

pub fn run(args: &SimulateArgs) -> Result<String, CliError> {
    let mut input = args.scenario.input()?;
    push_timing(&mut input, &args.controller);
    if let Some(o) = &args.scan_offset {
        input.push("scan_offset", o.as_str());
    }
    if let Some(t) = &args.target {
        input.push("target", t.as_str());
    }
    if args.other_problem {
        input.push("other_problem", true);
    }
    if args.timing {
        input.push("timing", true);
    }
    input
        .push("trace_step", args.trace_step.as_str())
        .push("trace", args.trace.is_some() || args.plot.is_some());
    let rule = match &args.rule {
        Some(path) => Some(RuleSource {
            text: files::read_input("--rule", path)?,
            origin: format!("--rule {}", path.display()),
        }),
        None => None,
    };
    let request = SimulateRequest::with_rule(&args.scenario.source()?, input, rule.as_ref())?;
    print_notes(&request.problem);
    let answer = request.run()?;
    let (problem, sim) = (&answer.problem, &answer.simulation);
    if let Some(dt) = answer.trace_step_s {
        // Checked before anything is written: a step too fine for this run is refused (exit 2)
        // naming the smallest one it allows.
        let rows = sim.trace_rows(dt)?;
        if let Some(path) = &args.trace {
            // Streamed: one row in memory, whatever the number of samples.
            let mut w = csv::Writer::from_writer(files::AtomicFile::create("--trace", path)?);
            for r in rows {
                w.serialize(r).map_err(|e| CliError::io(path, e))?;
            }
            w.into_inner()
                .map_err(|e| CliError::io(path, e.error()))?
                .commit()?;
        }
        if let Some(path) = &args.plot {
            let rows: Vec<_> = sim.thinned_trace(dt, MAX_PLOT_SAMPLES).collect();
            let svg = time_history_svg(problem, sim, &rows).map_err(|e| CliError::io(path, e))?;
            files::write_file("--plot", path, svg)?;
        }
    }
    let wall = args.timing.then_some(answer.wall_time_s);
    let text = match args.format {
        Format::Table => {
            let mut t = simulation_table(problem, sim, wall, &FLAGS);
            let notes = answer.duty.notes(&FLAGS);
            if !notes.is_empty() {
                t.push_str("notes:\n");
                for n in notes {
                    t.push_str(&format!("  - {n}\n"));
                }
            }
            for line in answer.verdict.iter().flat_map(|v| v.lines(&FLAGS)) {
                t.push_str(&line);
                t.push('\n');
            }
            t
        }
        Format::Json => output::json(&answer),
    };
    output::finish(&answer, text, answer.failure_message())
}
