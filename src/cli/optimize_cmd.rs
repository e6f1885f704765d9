//! `advisor optimize`: the flags as the library's optimize request
//! ([`advisor::request::OptimizeRequest`]), progress on stderr, the answer as a table or JSON.

use super::args::{print_note_list, Format, ObjectiveArg, OptimizeArgs};
use super::error::CliError;
use super::spelling::FLAGS;
use super::{files, output, report_files};
use advisor::problem::{Field, InputError};
use advisor::progress::{Observer, Phase};
use advisor::report::tables::optimize::{optimize_table, OptimizeView};
use advisor::request::{Input, OptimizeAnswer, OptimizeRequest};
use std::io::IsTerminal;

/// Progress on stderr when it is a terminal, shown once the run has taken a second.
pub(super) struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: std::time::Instant,
    terminal: bool,
}

impl Progress {
    pub(super) fn new() -> Self {
        Self {
            bar: None,
            start: std::time::Instant::now(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    pub(super) fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl<T: ?Sized> Observer<T> for Progress {
    fn progress(&mut self, phase: Phase, done: usize, _total: Option<usize>) {
        if self.bar.is_none() && self.terminal && self.start.elapsed().as_secs_f64() > 1.0 {
            self.bar = Some(indicatif::ProgressBar::new_spinner());
        }
        if let Some(bar) = &self.bar {
            bar.set_message(format!("{phase}: {done} simulations"));
            bar.tick();
        }
    }
}

/// The flags of an optimize question as the library's input: the scenario (whose `--mass` and
/// `--direction` are the envelope's here) and the options, each by the request's name.
pub(super) fn input(args: &OptimizeArgs) -> Result<Input, CliError> {
    let mut input = args.scenario.input()?;
    input.push("pmax", args.pmax.as_str());
    let texts = [
        ("speed", &args.speed),
        ("tmax", &args.tmax),
        ("stroke_margin", &args.stroke_margin),
        ("free", &args.free),
        ("bounds", &args.bounds),
        ("relief_pressure", &args.relief_pressure),
        ("samples", &args.samples),
        ("shard", &args.shard),
        ("seed", &args.seed),
    ];
    for (name, value) in texts {
        if let Some(v) = value {
            input.push(name, v.as_str());
        }
    }
    for u in &args.uncertain {
        input.push("uncertain", u.as_str());
    }
    args.calibrated.push(&mut input)?;
    if args.allow_cavitation {
        input.push("allow_cavitation", true);
    }
    match args.objective {
        ObjectiveArg::BrakingTime => {}
        ObjectiveArg::Speed => {
            input.push("objective", "speed");
        }
        ObjectiveArg::SettlingTime => {
            input.push("objective", "settling-time");
        }
        ObjectiveArg::CycleTime => {
            input.push("objective", "cycle-time");
        }
    }
    // A move's options: the request refuses them (they are the cycle-time objective's).
    for (name, value) in [
        ("from", &args.from),
        ("target", &args.target),
        ("tolerance", &args.tolerance),
    ] {
        if let Some(v) = value {
            input.push(name, v.as_str());
        }
    }
    if let Some(n) = args.mass_points {
        input.push("mass_points", n as u64);
    }
    super::control_cmd::push_timing(&mut input, &args.controller);
    if args.timing {
        input.push("timing", true);
    }
    Ok(input)
}

/// The optimize request of the flags (shared by `optimize` and `report`).
pub(super) fn request(args: &OptimizeArgs) -> Result<OptimizeRequest, CliError> {
    report_files::control_format(args)?;
    if let Some(dir) = &args.report {
        report_files::check_report_dir(
            dir,
            &args.control.as_deref().into_iter().collect::<Vec<_>>(),
        )?;
    }
    if args.part.is_some() && args.shard.is_none() {
        return Err(InputError::Needs {
            field: Field::option("part"),
            needs: Field::option("shard"),
            example: "I/N".into(),
            why: "it is where that shard's samples are written".into(),
        }
        .into());
    }
    let req = OptimizeRequest::from_input(&args.scenario.source()?, input(args)?)?;
    print_note_list(&req.notes());
    Ok(req)
}

/// Run `req` with the progress bar on stderr.
pub(super) fn run_request(req: &OptimizeRequest) -> Result<OptimizeAnswer, CliError> {
    let mut progress = Progress::new();
    let answer = req.run(&mut progress);
    progress.finish();
    Ok(answer?)
}

/// `advisor optimize` but `--objective cycle-time` (`cycle_time_cmd`, dispatched by the caller).
pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    let req = request(args)?;
    let answer = run_request(&req)?;
    if req.shard.is_some() {
        return write_samples_part(args, &answer);
    }
    report_files::write_outputs(args, &answer)?;
    finish(args, &answer)
}

/// `--samples N --shard I/K`: the shard's samples of the recommended design as a part file
/// (`--part FILE` or stdout) for `advisor merge`; an infeasible search writes no part and exits
/// 1 like the unsharded run.
fn write_samples_part(args: &OptimizeArgs, answer: &OptimizeAnswer) -> Result<String, CliError> {
    let (true, Some(part)) = (answer.feasible(), answer.samples_part()) else {
        return finish(args, answer);
    };
    let shard = answer
        .study
        .robust
        .sample_shard
        .expect("a part has a shard");
    match &args.part {
        Some(path) => {
            files::write_file("--part", path, &part)?;
            eprintln!(
                "shard {shard}: {} of {} samples written to {}",
                answer.result.samples.len(),
                answer.study.robust.samples,
                path.display()
            );
            Ok(String::new())
        }
        None => Ok(part),
    }
}

/// Print the answer (table or JSON); exit 1 when it is infeasible.
pub(super) fn finish(args: &OptimizeArgs, answer: &OptimizeAnswer) -> Result<String, CliError> {
    let st = &answer.study;
    let wall = args.timing.then_some(answer.wall_time_s);
    let text = match args.format {
        Format::Json => output::json(answer),
        Format::Table => optimize_table(
            OptimizeView {
                problem: &st.problem,
                identity: &st.identity,
                settings: &st.settings,
                envelope: &st.envelope,
                result: &answer.result,
                wall_time_s: wall,
                optimized: answer.optimized,
                outcome: answer.outcome(),
            },
            &FLAGS,
        ),
    };
    // Exit 1 is a result: print it, then say why.
    output::finish(answer, text, answer.failure_message(&FLAGS))
}
