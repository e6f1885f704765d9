//! `advisor optimize`: flags → optimizer settings, progress on stderr, table or JSON.

use super::args::{first_given, Format, ObjectiveArg, OptimizeArgs};
use super::error::CliError;
use super::files;
use super::output::metrics_table;
use super::report_files;
use super::spelling::FLAGS;
use advisor::contract::robust_json;
use advisor::metrics::Metrics;
use advisor::optimize::envelope::Role;
use advisor::optimize::montecarlo::{samples_part, MAX_SAMPLES, MAX_SHARDED_SAMPLES};
use advisor::optimize::robust::PointViolation;
use advisor::optimize::{
    optimize_envelope, Design, DesignSpace, Envelope, Evaluation, Masses, Objective, RobustResult,
    RobustSettings, Settings, Uncertain, Var,
};
use advisor::problem::{Direction, InputError, Problem};
use advisor::progress::{Observer, Phase};
use advisor::spelling::Describe;
use advisor::study::shard::Shard;
use advisor::units::{format_quantity, parse_list, parse_quantity, Dim};
use std::fmt::Write;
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
    let names: Vec<String> = match free {
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
        None => Var::DEFAULT_FREE
            .iter()
            .filter(|v| !given.contains(v))
            .map(|v| v.name().to_string())
            .collect(),
    };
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
    let mut vars = Vec::new();
    for n in &names {
        let v = Var::from_name(n).ok_or_else(|| {
            CliError::Usage(format!(
                "--free {}: not a design variable (choose from opening, response_time, throttle_a, throttle_b, relief_pressure)",
                advisor::units::quote(n)
            ))
        })?;
        if vars.iter().any(|(w, _, _)| *w == v) {
            continue;
        }
        let (mut lo, mut hi) = v.default_bounds();
        if let Some((_, text, flag)) = box_of.iter().find(|b| b.0 == v) {
            (lo, hi) = parse_bounds(text, v, flag)?;
        }
        let flag = box_of.iter().find(|b| b.0 == v).map_or("bounds", |b| b.2);
        let spec = advisor::params::spec(v.name()).expect("design variables are parameters");
        let positive = v.log_scale();
        if !(lo < hi && spec.bounds.contains(lo) && spec.bounds.contains(hi))
            || (v == Var::ResponseTime && lo < 0.0)
            || (positive && lo <= 0.0)
        {
            return Err(CliError::Usage(format!(
                "{flag} {}={}..{}: the bounds must be increasing and within {}{}",
                v.name(),
                format_quantity(lo, spec.dim),
                format_quantity(hi, spec.dim),
                spec.bounds.describe(spec.dim),
                if positive { " (and above 0)" } else { "" }
            )));
        }
        vars.push((v, lo, hi));
    }
    for (v, _, flag) in &box_of {
        if *flag == "--bounds" && !vars.iter().any(|w| w.0 == *v) {
            let why = if given.contains(v) {
                "it is fixed by the value given for it; add it to --free to search it from there"
            } else {
                "it is not in --free"
            };
            return Err(CliError::Usage(format!(
                "--bounds {}: not a free variable ({why})",
                v.name()
            )));
        }
    }
    if vars.is_empty() {
        return Err(CliError::Usage(if given.is_empty() {
            "--free: name at least one design variable".into()
        } else {
            "every design variable is fixed by a value given for it: nothing to optimise (use `advisor report --no-optimize` for the given design, or name the variables to search in --free)".into()
        }));
    }
    // A given value of a free variable is a start point, and must lie in its box.
    let mut starts = Vec::new();
    let own = Design::of(problem);
    if given.iter().any(|v| vars.iter().any(|w| w.0 == *v)) {
        for &(v, lo, hi) in &vars {
            if let Some(x) = own.get(v).filter(|_| given.contains(&v)) {
                if !(lo..=hi).contains(&x) {
                    return Err(CliError::Usage(format!(
                        "{}: the given start {} is outside the search box {}..{} (see --bounds)",
                        v.name(),
                        format_quantity(x, v.dim()),
                        format_quantity(lo, v.dim()),
                        format_quantity(hi, v.dim())
                    )));
                }
            }
        }
        starts.push(own);
    }
    Ok((DesignSpace { vars }, starts))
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
    let uncertain = args
        .uncertain
        .iter()
        .flat_map(|u| u.split(','))
        .map(str::trim)
        .filter(|u| !u.is_empty())
        .map(|u| Uncertain::parse(u, &problem))
        .collect::<Result<Vec<_>, _>>()
        .map_err(uncertain_context)?;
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
fn uncertain_context(e: InputError) -> CliError {
    CliError::Usage(format!("--uncertain {e}"))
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
        Format::Table => result_table(st, r, wall, optimized),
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

/// Metrics as the tables show them: speeds and distances as magnitudes (the direction is named
/// in the header).
fn magnitudes(m: &Metrics) -> Metrics {
    let mut m = *m;
    m.steady_speed_m_s = m.steady_speed_m_s.abs();
    m.stopping_distance_m = m.stopping_distance_m.abs();
    m
}

fn design_rows(s: &mut String, b: Option<&Design>, d: &Design) {
    let none = || "none".to_string();
    let area = |x: Option<f64>| x.map_or_else(none, |a| format_quantity(a, Dim::Area));
    type Row<'a> = (&'a str, Box<dyn Fn(&Design) -> String + 'a>);
    let rows: [Row; 4] = [
        (
            "opening",
            Box::new(|d: &Design| format_quantity(d.opening_m, Dim::Length)),
        ),
        (
            "response time",
            Box::new(|d: &Design| format_quantity(d.response_time_s, Dim::Time)),
        ),
        (
            "throttle A",
            Box::new(move |d: &Design| area(d.throttle_a_m2)),
        ),
        (
            "throttle B",
            Box::new(move |d: &Design| area(d.throttle_b_m2)),
        ),
    ];
    let relief = |d: &Design| {
        d.relief_pressure_pa
            .map_or_else(none, |p| format_quantity(p, Dim::Pressure))
    };
    // The relief row only when a relief valve is part of either design (issue 7).
    let with_relief =
        d.relief_pressure_pa.is_some() || b.is_some_and(|b| b.relief_pressure_pa.is_some());
    let relief_row: Row = ("relief valves", Box::new(relief));
    let shown = rows.iter().chain(with_relief.then_some(&relief_row));
    for (label, f) in shown {
        let _ = writeln!(s, "  {label:<22} {:<18} {}", b.map_or("-".into(), f), f(d));
    }
}

fn result_table(st: &Study, rr: &RobustResult, wall: Option<f64>, optimized: bool) -> String {
    let (p, stt, r) = (&st.problem, &st.settings, &rr.result);
    let env = &st.envelope;
    let single = env.len() == 1;
    let mut s = String::new();
    let mass = if single {
        format!("m = {}", format_quantity(p.params.mass, Dim::Mass))
    } else {
        match &env.masses {
            Masses::Interval { lo_kg, hi_kg } => format!(
                "m = {}..{}",
                format_quantity(*lo_kg, Dim::Mass),
                format_quantity(*hi_kg, Dim::Mass)
            ),
            Masses::List { masses_kg } => format!(
                "m = {}",
                masses_kg
                    .iter()
                    .map(|m| format_quantity(*m, Dim::Mass))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    };
    let dirs: Vec<&str> = env.directions.iter().map(|d| d.name()).collect();
    let named_dir = dirs != ["extend"];
    let _ = writeln!(
        s,
        "advisor {}: pmax {}, {mass}{}, pulse {} -> {}, {} spool",
        if optimized {
            "optimize"
        } else {
            "report (given design)"
        },
        format_quantity(stt.pmax_pa, Dim::Pressure),
        if named_dir {
            format!(", {}", dirs.join(" + "))
        } else {
            String::new()
        },
        format_quantity(p.params.pulse_on, Dim::Time),
        format_quantity(p.params.pulse_off, Dim::Time),
        p.response_model.name()
    );
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    if !single {
        let _ = writeln!(s, "envelope: {}", coverage_line(env, rr));
    }
    let worst = if single { "" } else { "worst-case " };
    let speed_dir = if named_dir {
        format!(" ({})", env.speed_direction().name())
    } else {
        String::new()
    };
    let has_baseline = r.baseline.is_some();
    match stt.objective {
        Objective::BrakingTime => {
            let speed = if r.required_speed_m_s > 0.0 || has_baseline || stt.speed_m_s.is_some() {
                format!(
                    "steady speed{speed_dir} >= {:.4} m/s{}",
                    r.required_speed_m_s,
                    if stt.speed_m_s.is_some() {
                        ""
                    } else if optimized {
                        " (the baseline's highest speed under pmax and the stroke margin)"
                    } else {
                        " (the given design's own speed)"
                    }
                )
            } else {
                "a steady speed: none (no baseline, see below)".into()
            };
            let _ = writeln!(
                s,
                "goal: least {worst}braking time with {worst}peak <= {} and {speed}",
                format_quantity(stt.pmax_pa, Dim::Pressure),
            );
        }
        Objective::Speed => {
            let _ = writeln!(
                s,
                "goal: highest steady speed{speed_dir} with {worst}peak <= {} and {worst}braking time <= {:.4} s",
                format_quantity(stt.pmax_pa, Dim::Pressure),
                r.tmax_s.unwrap_or(f64::NAN)
            );
        }
    }
    let answer = match (optimized, r.feasible) {
        (true, true) => "recommended",
        (true, false) => "closest (infeasible)",
        (false, true) => "given",
        (false, false) => "given (infeasible)",
    };
    let _ = writeln!(s, "\n  {:<22} {:<18} {answer}", "", "baseline");
    design_rows(
        &mut s,
        r.baseline.as_ref().map(|e| &e.design),
        &r.best.design,
    );
    let bm = r
        .baseline
        .as_ref()
        .and_then(Evaluation::metrics)
        .map(|m| magnitudes(&m));
    match r.best.metrics().map(|m| magnitudes(&m)) {
        Some(m) => {
            let metric = |x: Option<f64>, f: &dyn Fn(f64) -> String| x.map_or("-".to_string(), f);
            type Row<'a> = (&'a str, Option<f64>, f64, &'a dyn Fn(f64) -> String);
            let rows: [Row; 4] = [
                (
                    "steady speed",
                    bm.map(|b| b.steady_speed_m_s),
                    m.steady_speed_m_s,
                    &|v| format!("{v:.4} m/s"),
                ),
                (
                    "braking time",
                    bm.map(|b| b.braking_time_s),
                    m.braking_time_s,
                    &|v| format!("{v:.4} s"),
                ),
                (
                    "peak pressure",
                    bm.map(|b| b.peak_pressure_pa),
                    m.peak_pressure_pa,
                    &|v| format!("{:.3} MPa", v / 1e6),
                ),
                (
                    "stopping distance",
                    bm.map(|b| b.stopping_distance_m),
                    m.stopping_distance_m,
                    &|v| format!("{:.3} mm", v * 1e3),
                ),
            ];
            for (label, b, v, f) in rows {
                let _ = writeln!(s, "  {label:<22} {:<18} {}", metric(b, f), f(v));
            }
            if let Some(b) = bm {
                // Like with like: the change of braking time is read at equal speed only when
                // the speeds match (a given design may run at another one).
                let same_speed = optimized
                    || (b.steady_speed_m_s - m.steady_speed_m_s).abs()
                        <= 0.01 * b.steady_speed_m_s.max(1e-9);
                let _ = writeln!(
                    s,
                    "\n  braking time {:.4} s -> {:.4} s ({:+.1} %{}), peak-pressure margin {:.2} MPa",
                    b.braking_time_s,
                    m.braking_time_s,
                    100.0 * (m.braking_time_s - b.braking_time_s) / b.braking_time_s,
                    if same_speed {
                        String::new()
                    } else {
                        format!(
                            ", at {:.4} m/s against the baseline's {:.4} m/s: not the same speed",
                            m.steady_speed_m_s, b.steady_speed_m_s
                        )
                    },
                    (stt.pmax_pa - m.peak_pressure_pa) / 1e6
                );
            }
            let _ = writeln!(
                s,
                "\n{} design in detail{}:",
                if optimized { "recommended" } else { "given" },
                if single {
                    ""
                } else {
                    " (worst case over the envelope)"
                }
            );
            metrics_table(&mut s, &m);
        }
        None => {
            let _ = writeln!(
                s,
                "  the closest design failed: {}",
                r.best
                    .failure()
                    .map(ToString::to_string)
                    .unwrap_or_default()
            );
        }
    }
    if let Some(w) = &rr.worst {
        let _ = writeln!(
            s,
            "\nworst case: braking time {:.4} s at {}; peak {} at {}",
            w.braking_time_s,
            rr.envelope.points[w.braking_time_at].label(&rr.envelope),
            format_quantity(w.peak_pressure_pa, Dim::Pressure),
            rr.envelope.points[w.peak_pressure_at].label(&rr.envelope)
        );
        envelope_table(&mut s, rr);
    }
    if let Some(rb) = &rr.robustness {
        let _ = writeln!(
            s,
            "\nfragility (±1 % of each free variable, ±0.5 ms of the response time{}): braking time {:.4} s, worst in the neighbourhood {:.4} s (spread {:.4} s, {:.1} %), worst peak {}{}",
            if single { "" } else { ", over the envelope" },
            rb.braking_time_s,
            rb.worst_braking_time_s,
            rb.braking_time_spread_s,
            100.0 * rb.braking_time_spread_s / rb.braking_time_s,
            format_quantity(rb.worst_peak_pressure_pa, Dim::Pressure),
            if rb.candidates > 1 {
                format!("; the least fragile of {} designs within 1 % of the best", rb.candidates)
            } else {
                String::new()
            }
        );
    }
    if let Some(rel) = &rr.reliability {
        let _ = writeln!(
            s,
            "reliability ({} Monte Carlo samples, seed {}): P(peak > pmax) = {:.4} (95 % interval {:.4}..{:.4}), braking time median {:.4} s, 95th percentile {:.4} s",
            rel.samples,
            rel.seed,
            rel.exceedance_probability,
            rel.exceedance_ci95[0],
            rel.exceedance_ci95[1],
            rel.braking_time_p50_s,
            rel.braking_time_p95_s
        );
    }
    if stt.objective == Objective::BrakingTime && r.feasible && optimized && !r.frontier.is_empty()
    {
        let _ = writeln!(
            s,
            "\nfrontier (least {worst}braking time among the evaluated designs at each required speed{speed_dir}):"
        );
        let _ = writeln!(
            s,
            "  {:<16} {:<14} {:<12} {:<12} {:<12} throttles A/B",
            "speed >= m/s", "braking s", "peak MPa", "opening", "t_sp"
        );
        for f in &r.frontier {
            match (f.braking_time_s, f.design) {
                (Some(t), Some(d)) => {
                    let area = |x: Option<f64>| {
                        x.map_or("none".to_string(), |a| format_quantity(a, Dim::Area))
                    };
                    let _ = writeln!(
                        s,
                        "  {:<16.4} {:<14.4} {:<12.3} {:<12} {:<12} {}/{}",
                        f.required_speed_m_s,
                        t,
                        f.peak_pressure_pa.unwrap_or(f64::NAN) / 1e6,
                        format_quantity(d.opening_m, Dim::Length),
                        format_quantity(d.response_time_s, Dim::Time),
                        area(d.throttle_a_m2),
                        area(d.throttle_b_m2)
                    );
                }
                _ => {
                    let _ = writeln!(s, "  {:<16.4} none found", f.required_speed_m_s);
                }
            }
        }
    }
    if !rr.warnings.is_empty() {
        let _ = writeln!(s, "\nwarnings:");
        for w in &rr.warnings {
            let _ = writeln!(s, "  - {}", w.describe(&FLAGS));
        }
    }
    let _ = writeln!(
        s,
        "\n{} simulations{} (seed {})",
        r.evaluations,
        wall.map_or(String::new(), |t| format!(" in {t:.2} s")),
        stt.seed
    );
    s
}

/// How the envelope was covered, in one line.
fn coverage_line(env: &Envelope, rr: &RobustResult) -> String {
    let c = &rr.coverage;
    let masses: Vec<String> = c
        .masses_kg
        .iter()
        .map(|m| {
            format!("{m:.4}")
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        })
        .collect();
    let mut s = format!(
        "{} x {} direction(s) x {} parameter set(s): checked at {} kg",
        match &env.masses {
            Masses::Interval { lo_kg, hi_kg } => format!(
                "masses {}..{}",
                format_quantity(*lo_kg, Dim::Mass),
                format_quantity(*hi_kg, Dim::Mass)
            ),
            Masses::List { masses_kg } => format!("{} mass(es)", masses_kg.len()),
        },
        env.directions.len(),
        if env.uncertain.is_empty() {
            1
        } else {
            1 + (1usize << env.uncertain.len())
        },
        masses.join(", ")
    );
    if !c.scanned_masses_kg.is_empty() {
        let _ = write!(
            s,
            " and scanned at {} masses between them",
            c.scanned_masses_kg.len()
        );
    }
    if !env.uncertain.is_empty() {
        let u: Vec<String> = env
            .uncertain
            .iter()
            .map(|u| {
                format!(
                    "{} {}..{}",
                    u.name,
                    format_quantity(u.lo, u.dim()),
                    format_quantity(u.hi, u.dim())
                )
            })
            .collect();
        let _ = write!(s, "; uncertain {} (nominal and every corner)", u.join(", "));
    }
    let _ = write!(
        s,
        "; {} points verified ({} real-oil checks), the search ran on the {} that bind, in {} round(s)",
        c.checked_points,
        rr.envelope
            .points
            .iter()
            .filter(|p| p.role == Role::PeakCheck)
            .count(),
        c.searched_points,
        c.rounds
    );
    s
}

/// The recommended design at each design point of the envelope (braking time and peak), the
/// worst marked.
fn envelope_table(s: &mut String, rr: &RobustResult) {
    let Some(w) = &rr.worst else { return };
    let _ = writeln!(
        s,
        "  {:<58} {:<12} {:<12} speed m/s",
        "point", "braking s", "peak MPa"
    );
    for (i, (p, e)) in rr.envelope.points.iter().zip(&rr.points).enumerate() {
        if p.role != Role::Design {
            continue;
        }
        let mark = match (i == w.braking_time_at, i == w.peak_pressure_at) {
            (true, true) => "  <- worst braking time and peak",
            (true, false) => "  <- worst braking time",
            (false, true) => "  <- worst peak",
            _ => "",
        };
        match e.metrics() {
            Some(m) => {
                let _ = writeln!(
                    s,
                    "  {:<58} {:<12.4} {:<12.3} {:.4}{mark}",
                    p.label(&rr.envelope),
                    m.braking_time_s,
                    m.peak_pressure_pa / 1e6,
                    m.steady_speed_m_s.abs()
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "  {:<58} failed: {}",
                    p.label(&rr.envelope),
                    e.failure().map(ToString::to_string).unwrap_or_default()
                );
            }
        }
    }
}
