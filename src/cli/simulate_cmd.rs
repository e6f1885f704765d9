//! `advisor simulate`.

use super::args::{Format, SimulateArgs};
use super::error::CliError;
use super::files;
use super::output::{simulation_json, simulation_table};
use advisor::problem::InputError;
use advisor::report::time_history_svg;
use advisor::simulate::{simulate, Options};
use advisor::units::{parse_quantity, Dim};

pub fn run(args: &SimulateArgs) -> Result<String, CliError> {
    let problem = args.scenario.problem()?;
    let dt = parse_quantity(&args.trace_step, Dim::Time).map_err(|cause| InputError::Unit {
        at: String::new(),
        field: "--trace-step".into(),
        cause: Box::new(cause),
    })?;
    if !(dt > 0.0 && dt <= 0.1) {
        return Err(CliError::Usage(format!(
            "--trace-step {}: must be in (0, 100 ms]",
            args.trace_step
        )));
    }
    let keep = args.trace.is_some() || args.plot.is_some();
    let start = std::time::Instant::now();
    let mut sim = simulate(&problem, &Options { keep_steps: keep })?;
    sim.warnings
        .extend(advisor::simulate::realistic_comparison(&problem, &sim));
    let wall = args.timing.then(|| start.elapsed().as_secs_f64());
    if keep {
        let rows = sim.trace(dt);
        if let Some(path) = &args.trace {
            let mut w = csv::Writer::from_writer(files::AtomicFile::create("--trace", path)?);
            for r in &rows {
                w.serialize(r).map_err(|e| CliError::io(path, e))?;
            }
            w.into_inner()
                .map_err(|e| CliError::io(path, e.error()))?
                .commit()?;
        }
        if let Some(path) = &args.plot {
            let svg = time_history_svg(&problem, &sim, &rows).map_err(|e| CliError::io(path, e))?;
            files::write_file("--plot", path, svg)?;
        }
    }
    Ok(match args.format {
        Format::Table => simulation_table(&problem, &sim, wall),
        Format::Json => format!("{:#}\n", simulation_json(&problem, &sim, wall)),
    })
}
