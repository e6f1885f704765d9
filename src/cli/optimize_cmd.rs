//! `advisor optimize`: flags → optimizer settings, progress on stderr, table or JSON.

use super::args::{first_given, Format, ObjectiveArg, OptimizeArgs};
use super::error::CliError;
use super::files;
use super::optimize_table::result_table;
use super::report_files;
use super::spelling::FLAGS;
use advisor::contract::robust_json;
use advisor::optimize::montecarlo::{samples_part, MAX_SAMPLES, MAX_SHARDED_SAMPLES};
use advisor::optimize::robust::PointViolation;
use advisor::optimize::{
    optimize_envelope, Design, DesignSpace, DesignSpaceError, Envelope, Evaluation, Masses,
    Objective, RobustResult, RobustSettings, Settings, Uncertain, Var,
};
use advisor::problem::{Direction, InputError, Problem};
use advisor::progress::{Observer, Phase};
use advisor::spelling::Describe;
use advisor::study::shard::Shard;
use advisor::units::{format_quantity, parse_list, parse_quantity, Dim};
use std::io::IsTerminal;

fn quantity(text: &str, dim: Dim, flag: &str) -> Result<f64, CliError> {
    parse_quantity(text, dim).map_err(|cause| {
        CliError::Input(InputError::Unit {
            at: String::new(),
            field: flag.into(),
            cause: Box::new(cause),
        })
    })
}

/// The design variables a flag gave a value to (`--opening`, `--response-time`, `--throttle-a`,
/// `--throttle-b`, `--relief-pressure`, or `--set NAME=…`).
fn given_vars(args: &OptimizeArgs) -> Vec<Var> {
    let sc = &args.scenario;
    let flags = [
        (Var::Opening, sc.opening.is_some()),
        (Var::ResponseTime, sc.response_time.is_some()),
        (Var::ThrottleA, sc.throttle_a.is_some()),
        (Var::ThrottleB, sc.throttle_b.is_some()),
        (Var::ReliefPressure, args.relief_pressure.is_some()),
    ];
    let set = |v: Var| {
        sc.set
            .iter()
            .any(|a| a.split_once('=').is_some_and(|(k, _)| k.trim() == v.name()))
    };
    flags
        .into_iter()
        .filter(|&(v, given)| given || set(v))
        .map(|(v, _)| v)
        .collect()
}

/// `NAME=MIN..MAX` bounds of `--bounds` (or of the problem's `[optimize]` table, `MIN,MAX`).
fn parse_bounds(text: &str, v: Var, flag: &str) -> Result<(f64, f64), CliError> {
    let (a, b) = text
        .split_once("..")
        .or_else(|| text.split_once(','))
        .ok_or_else(|| {
            CliError::Usage(format!(
                "{flag} {}={text}: expected MIN..MAX, e.g. {}=0.1mm..0.5mm",
                v.name(),
                Var::Opening.name()
            ))
        })?;
    // A unit written only on the last end applies to both (SPEC §4 lists).
    let b = parse_list(&format!("{},{}", a.trim(), b.trim()), v.dim()).map_err(|cause| {
        InputError::Unit {
            at: String::new(),
            field: format!("{flag} {}", v.name()),
            cause: Box::new(cause),
        }
    })?;
    Ok((b[0], b[1]))
}

/// Free variables, their bounds and start points: `--free` (default: all four but those given a
/// value), bounds from the problem's `[optimize]` table then `--bounds`.
fn design_space(
    args: &OptimizeArgs,
    problem: &Problem,
) -> Result<(DesignSpace, Vec<Design>), CliError> {
    design_space_of(
        args.free.as_deref(),
        args.bounds.as_deref(),
        &given_vars(args),
        problem,
    )
}

/// [`design_space`] from the text of `--free` and `--bounds` and the variables given a value
/// (shared with `control`).
pub(super) fn design_space_of(
    free: Option<&str>,
    bounds: Option<&str>,
    given: &[Var],
    problem: &Problem,
) -> Result<(DesignSpace, Vec<Design>), CliError> {
    let names: Option<Vec<String>> = free.map(|list| {
        list.split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()
    });
    let mut box_of: Vec<(Var, String, &str)> = Vec::new();
    for (k, text) in &problem.optimize {
        let v = Var::from_name(k).ok_or_else(|| {
            CliError::Usage(format!(
                "[optimize] {k}: unknown key (bounds of opening, response_time, throttle_a, throttle_b, relief_pressure)"
            ))
        })?;
        box_of.push((v, text.clone(), "[optimize]"));
    }
    for item in bounds.iter().flat_map(|b| b.split(',')) {
        let item = item.trim();
        if item.is_empty() {
            continue;
        }
        let (k, text) = item.split_once('=').ok_or_else(|| {
            CliError::Usage(format!(
                "--bounds '{item}': expected NAME=MIN..MAX, e.g. opening=0.1mm..0.5mm"
            ))
        })?;
        let v = Var::from_name(k.trim()).ok_or_else(|| {
            CliError::Usage(format!(
                "--bounds {k}: not a design variable (choose from opening, response_time, throttle_a, throttle_b, relief_pressure)"
            ))
        })?;
        box_of.retain(|b| b.0 != v);
        box_of.push((v, text.trim().to_string(), "--bounds"));
    }
    let box_for = |v: Var| box_of.iter().find(|b| b.0 == v);
    let bounded: Vec<Var> = box_of
        .iter()
        .filter(|b| b.2 == "--bounds")
        .map(|b| b.0)
        .collect();
    let bounds_of = |v: Var| {
        box_for(v)
            .map(|(_, text, flag)| parse_bounds(text, v, flag))
            .transpose()
    };
    let space = DesignSpace::from_names(
        names.as_deref(),
        bounds_of,
        &bounded,
        given,
        &Design::of(problem),
    );
    space.map_err(|e| match e {
        DesignSpaceError::Read(e) => e,
        DesignSpaceError::UnknownVar { name } => CliError::Usage(format!(
            "--free {}: not a design variable (choose from opening, response_time, throttle_a, throttle_b, relief_pressure)",
            advisor::units::quote(&name)
        )),
        e @ DesignSpaceError::Bounds { var, .. } => {
            CliError::Usage(format!("{} {e}", box_for(var).map_or("bounds", |b| b.2)))
        }
        DesignSpaceError::NotFree { var, given } => {
            let why = if given {
                "it is fixed by the value given for it; add it to --free to search it from there"
            } else {
                "it is not in --free"
            };
            CliError::Usage(format!(
                "--bounds {}: not a free variable ({why})",
                var.name()
            ))
        }
        DesignSpaceError::NoFree { given: false } => {
            CliError::Usage("--free: name at least one design variable".into())
        }
        DesignSpaceError::NoFree { given: true } => CliError::Usage(
            "every design variable is fixed by a value given for it: nothing to optimise (use `advisor report --no-optimize` for the given design, or name the variables to search in --free)".into(),
        ),
        e @ DesignSpaceError::StartOutside { .. } => {
            CliError::Usage(format!("{e} (see --bounds)"))
        }
    })
}

/// Progress on stderr when it is a terminal, shown once the run has taken a second.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    start: std::time::Instant,
    terminal: bool,
}

impl Progress {
    fn new() -> Self {
        Self {
            bar: None,
            start: std::time::Instant::now(),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Observer<Evaluation> for Progress {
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

/// The flags only cycle-time reads, refused with the other objectives.
fn check_move_flags(args: &OptimizeArgs) -> Result<(), CliError> {
    if args.objective == ObjectiveArg::CycleTime {
        return Ok(());
    }
    match first_given(&[
        ("--from", args.from.is_some()),
        ("--target", args.target.is_some()),
        ("--tolerance", args.tolerance.is_some()),
        ("--mass-points", args.mass_points.is_some()),
        ("--scan-time", args.controller.scan_time.is_some()),
        ("--io-delay", args.controller.io_delay.is_some()),
        ("--switch-by", args.controller.switch_by.is_some()),
    ]) {
        Some(flag) => Err(CliError::Usage(format!(
            "{flag} states a move: it is read by --objective cycle-time only"
        ))),
        None => Ok(()),
    }
}

/// The optimizer settings the flags describe.
pub(super) fn settings(args: &OptimizeArgs, problem: &Problem) -> Result<Settings, CliError> {
    check_move_flags(args)?;
    report_files::control_format(args)?;
    if let Some(dir) = &args.report {
        report_files::check_report_dir(
            dir,
            &args.control.as_deref().into_iter().collect::<Vec<_>>(),
        )?;
    }
    let pmax = quantity(&args.pmax, Dim::Pressure, "--pmax")?;
    let mut s = Settings::new(pmax);
    (s.space, s.starts) = design_space(args, problem)?;
    s.seed = args.seed;
    s.speed_m_s = args
        .speed
        .as_deref()
        .map(|t| quantity(t, Dim::Velocity, "--speed"))
        .transpose()?;
    s.stroke_margin_m = args
        .stroke_margin
        .as_deref()
        .map(|t| quantity(t, Dim::Length, "--stroke-margin"))
        .transpose()?;
    s.tmax_s = args
        .tmax
        .as_deref()
        .map(|t| quantity(t, Dim::Time, "--tmax"))
        .transpose()?;
    s.objective = match args.objective {
        ObjectiveArg::BrakingTime => Objective::BrakingTime,
        ObjectiveArg::Speed => Objective::Speed,
        // `optimize` runs it before settings are made; `report` reports one design.
        ObjectiveArg::CycleTime => {
            return Err(CliError::Usage(
                "--objective cycle-time is a move over a load envelope: run `advisor optimize --objective cycle-time` (or `advisor control --report DIR` for its report)".into(),
            ))
        }
    };
    s.validate()?;
    Ok(s)
}

/// The masses of `--mass`: an interval `17kg..57kg` (no count), else a list or counted range.
fn masses(text: &str) -> Result<Masses, CliError> {
    let unit_error = |cause| {
        CliError::Input(InputError::Unit {
            at: String::new(),
            field: "--mass".into(),
            cause: Box::new(cause),
        })
    };
    match text.split_once("..") {
        Some((a, b)) if !text.contains(':') && !text.contains(',') => {
            let v =
                parse_list(&format!("{},{}", a.trim(), b.trim()), Dim::Mass).map_err(unit_error)?;
            Ok(Masses::Interval {
                lo_kg: v[0],
                hi_kg: v[1],
            })
        }
        _ => Ok(Masses::List {
            masses_kg: parse_list(text, Dim::Mass).map_err(unit_error)?,
        }),
    }
}

/// The problem, envelope and settings the flags describe (shared by `optimize` and `report`).
pub(super) struct Study {
    pub problem: Problem,
    pub envelope: Envelope,
    pub settings: Settings,
    pub robust: RobustSettings,
}

pub(super) fn study(args: &OptimizeArgs) -> Result<Study, CliError> {
    // The envelope's masses and directions are read here; the rest of the scenario as usual.
    let mut scenario = args.scenario.clone();
    let mass_text = scenario.mass.take();
    let dir_text = scenario.direction.take();
    let mut problem = scenario.problem()?;
    if let Some(r) = &args.relief_pressure {
        problem
            .set_text("relief_pressure", r)
            .map_err(|e| CliError::Input(e.for_field("--relief-pressure")))?;
    }
    let masses = match &mass_text {
        Some(t) => masses(t)?,
        None => Masses::List {
            masses_kg: vec![problem.params.mass],
        },
    };
    let mut directions = Vec::new();
    if let Some(t) = &dir_text {
        for d in t.split(',').map(str::trim) {
            directions.push(Direction::from_name(d).ok_or_else(|| {
                CliError::Usage(format!(
                    "--direction {d}: not a direction (extend, retract, or a list extend,retract)"
                ))
            })?);
        }
    } else {
        directions.push(problem.direction);
    }
    // The problem carries the heaviest mass and the first direction (a single-mass run: its
    // own), so that every output of one scenario is unchanged.
    let (_, heaviest) = masses.range();
    problem
        .set_value("mass", Some(heaviest))
        .map_err(|e| CliError::Input(e.for_field("--mass")))?;
    problem.direction = directions[0];
    problem.validate()?;
    let uncertain = uncertain_box(&args.uncertain, &problem)?;
    let envelope =
        Envelope::new(&problem, masses, &directions, uncertain).map_err(|e| match e {
            InputError::BadValue { field, message, .. } if field == "mass" => {
                CliError::Usage(format!("--mass: {message}"))
            }
            InputError::OutOfRange { ref field, .. } if field == "mass" => {
                CliError::Input(e.for_field("--mass"))
            }
            other => CliError::Input(other),
        })?;
    let settings = settings(args, &problem)?;
    let most = if args.shard.is_some() {
        MAX_SHARDED_SAMPLES
    } else {
        MAX_SAMPLES
    };
    if args.samples > most {
        return Err(CliError::Usage(format!(
            "--samples {}: allowed 0..={most}{}",
            args.samples,
            if args.shard.is_some() {
                ""
            } else {
                " (more with --shard I/N on a cluster)"
            }
        )));
    }
    if args.shard.is_some() && args.samples == 0 {
        return Err(CliError::Usage(
            "--shard needs --samples N: it shards the Monte Carlo samples (shard a sweep with advisor sweep --shard)".into(),
        ));
    }
    if args.part.is_some() && args.shard.is_none() {
        return Err(CliError::Usage(
            "--part FILE is where --shard I/N writes its samples: give --shard too".into(),
        ));
    }
    let robust = RobustSettings {
        realistic_check: !args.allow_cavitation,
        samples: args.samples,
        sample_shard: args.shard,
        ..RobustSettings::default()
    };
    Ok(Study {
        problem,
        envelope,
        settings,
        robust,
    })
}

/// An `--uncertain` error names the flag.
/// The `--uncertain` box (repeatable, comma-separated `NAME=±X` items) around `problem`'s
/// values; `optimize` and `control` read it alike.
pub(super) fn uncertain_box(
    texts: &[String],
    problem: &Problem,
) -> Result<Vec<Uncertain>, CliError> {
    texts
        .iter()
        .flat_map(|u| u.split(','))
        .map(str::trim)
        .filter(|u| !u.is_empty())
        .map(|u| Uncertain::parse(u, problem))
        .collect::<Result<Vec<_>, _>>()
        .map_err(uncertain_context)
}

/// An `--uncertain` error about the flag: the library names the field `uncertain` or
/// `uncertain NAME` (or the parameter), the message names `--uncertain` once.
fn uncertain_context(e: InputError) -> CliError {
    let flag = match e.field().strip_prefix("uncertain") {
        Some(rest) => format!("--uncertain{rest}"),
        None => format!("--uncertain {}", e.field()),
    };
    match e {
        InputError::UnknownParameter { .. } | InputError::Inconsistent { .. } => {
            CliError::Usage(format!("--uncertain {e}"))
        }
        e => CliError::Input(e.for_field(&flag)),
    }
}

/// Run the optimisation of `st` with the progress bar on stderr; the wall time with `--timing`.
pub(super) fn run_study(
    args: &OptimizeArgs,
    st: &Study,
) -> Result<(RobustResult, Option<f64>), CliError> {
    let mut progress = Progress::new();
    let start = std::time::Instant::now();
    let r = optimize_envelope(
        &st.problem,
        &st.settings,
        &st.envelope,
        &st.robust,
        &mut progress,
    );
    progress.finish();
    let wall = args.timing.then(|| start.elapsed().as_secs_f64());
    Ok((r?, wall))
}

/// `advisor optimize` but `--objective cycle-time` (`cycle_time_cmd`, dispatched by the caller).
pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    let st = study(args)?;
    let (r, wall) = run_study(args, &st)?;
    if let Some(shard) = args.shard {
        return write_samples_part(args, &st, &r, shard);
    }
    report_files::write_outputs(args, None, &st.problem, st.settings.pmax_pa, &r, true)?;
    finish(args, &st, &r, wall, true)
}

/// `--samples N --shard I/K`: the shard's samples of the recommended design as a part file
/// (`--part FILE` or stdout) for `advisor merge`. The search runs in every shard (it is
/// deterministic: the same flags give every shard the same design, and the part's id covers
/// it); an infeasible search writes no part and exits 1 like the unsharded run.
fn write_samples_part(
    args: &OptimizeArgs,
    st: &Study,
    r: &RobustResult,
    shard: Shard,
) -> Result<String, CliError> {
    if !r.result.feasible {
        return finish(args, st, r, None, true);
    }
    let definition = format!(
        "{}\n{:?}\n{:?}\n{:?}\n{:?}",
        st.problem.to_toml(),
        st.settings,
        st.envelope,
        st.robust.realistic_check,
        r.result.best.design
    );
    let part = samples_part(&definition, (args.samples, args.seed), shard, &r.samples);
    match &args.part {
        Some(path) => {
            files::write_file("--part", path, &part)?;
            eprintln!(
                "shard {shard}: {} of {} samples written to {}",
                r.samples.len(),
                args.samples,
                path.display()
            );
            Ok(String::new())
        }
        None => Ok(part),
    }
}

/// Print the result (table or JSON); exit 1 when it is infeasible. `optimized`: false for a
/// given design (`report --no-optimize`).
pub(super) fn finish(
    args: &OptimizeArgs,
    st: &Study,
    r: &RobustResult,
    wall: Option<f64>,
    optimized: bool,
) -> Result<String, CliError> {
    let (problem, s) = (&st.problem, &st.settings);
    let text = match args.format {
        Format::Json => format!(
            "{:#}\n",
            robust_json(problem, s, r, wall, optimized, &FLAGS)
        ),
        Format::Table => result_table(problem, s, &st.envelope, r, wall, optimized),
    };
    if r.result.feasible {
        Ok(text)
    } else {
        // Exit 1 is a result: print it, then say why.
        Err(CliError::Unmet {
            output: text,
            message: failure_message(st, r, optimized),
        })
    }
}

/// Why no design meets the limits: each violated limit with its amount, or why the baseline
/// bisection failed and what to pass.
fn failure_message(st: &Study, r: &RobustResult, optimized: bool) -> String {
    let list = |v: &[PointViolation]| {
        v.iter()
            .map(|p| match &p.at {
                Some(at) if !at.is_empty() => format!("{} (at {at})", p.violation.describe(&FLAGS)),
                _ => p.violation.describe(&FLAGS),
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let needs_baseline = match st.settings.objective {
        Objective::BrakingTime => st.settings.speed_m_s.is_none(),
        Objective::Speed => st.settings.tmax_s.is_none(),
    };
    if r.result.baseline.is_none() && needs_baseline && optimized {
        let flag = match st.settings.objective {
            Objective::BrakingTime => "--speed",
            Objective::Speed => "--tmax",
        };
        return format!(
            "no design meets the limits: there is no baseline: the bisection on the opening (instant spool, no throttles) found no opening that meets the limits, even the smallest, {}: {}; so there is no baseline {} to design for: pass {flag} to set the requirement yourself (e.g. {flag} {})",
            format_quantity(r.result.best.design.opening_m, Dim::Length),
            list(&r.violations),
            if flag == "--speed" { "speed" } else { "braking time" },
            if flag == "--speed" { "0.5m/s" } else { "0.1s" }
        );
    }
    let what = if optimized {
        "no design meets the limits: the closest design found (shown above)"
    } else {
        "the given design does not meet the limits"
    };
    format!("{what}: {}", list(&r.violations))
}
