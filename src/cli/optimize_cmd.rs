//! `advisor optimize`: flags → optimizer settings, progress on stderr, table or JSON.

use super::args::{Format, ObjectiveArg, OptimizeArgs};
use super::error::CliError;
use super::output::metrics_table;
use super::report_files;
use advisor::contract::optimize_json;
use advisor::optimize::{
    optimize, Design, DesignSpace, Evaluation, Objective, OptimizeResult, Settings, Var,
};
use advisor::problem::{InputError, Problem};
use advisor::progress::{Observer, Phase};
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

fn var_dim(v: Var) -> Dim {
    match v {
        Var::Opening => Dim::Length,
        Var::ResponseTime => Dim::Time,
        Var::ThrottleA | Var::ThrottleB => Dim::Area,
        Var::ReliefPressure => Dim::Pressure,
    }
}

/// Free variables from `--free` and bounds from the problem's `[optimize]` table
/// (`opening = "0.05mm,1mm"`).
fn design_space(args: &OptimizeArgs, problem: &Problem) -> Result<DesignSpace, CliError> {
    let names: Vec<String> = match &args.free {
        Some(list) => list
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect(),
        None => Var::DEFAULT_FREE
            .iter()
            .map(|v| v.name().to_string())
            .collect(),
    };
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
        if let Some((_, text)) = problem.optimize.iter().find(|(k, _)| k == v.name()) {
            let b = parse_list(text, var_dim(v)).map_err(|cause| InputError::Unit {
                at: String::new(),
                field: format!("optimize.{}", v.name()),
                cause: Box::new(cause),
            })?;
            let [a, z] = b[..] else {
                return Err(CliError::Usage(format!(
                    "optimize.{}: expected \"MIN,MAX\"",
                    v.name()
                )));
            };
            (lo, hi) = (a, z);
        }
        let spec = advisor::params::spec(v.name()).expect("design variables are parameters");
        if !(lo < hi && spec.bounds.contains(lo) && spec.bounds.contains(hi))
            || (v == Var::ResponseTime && lo < 0.0)
        {
            return Err(CliError::Usage(format!(
                "optimize.{}: bounds {}..{} must be increasing and within {}",
                v.name(),
                format_quantity(lo, spec.dim),
                format_quantity(hi, spec.dim),
                spec.bounds.describe(spec.dim)
            )));
        }
        vars.push((v, lo, hi));
    }
    if vars.is_empty() {
        return Err(CliError::Usage(
            "--free: name at least one design variable".into(),
        ));
    }
    for (k, _) in &problem.optimize {
        if Var::from_name(k).is_none() {
            return Err(CliError::Usage(format!("[optimize] {k}: unknown key (bounds of opening, response_time, throttle_a, throttle_b)")));
        }
    }
    Ok(DesignSpace { vars })
}

/// Spinner on stderr when it is a terminal; silent otherwise.
struct Progress(Option<indicatif::ProgressBar>);

impl Observer<Evaluation> for Progress {
    fn progress(&mut self, phase: Phase, done: usize, _total: Option<usize>) {
        if let Some(bar) = &self.0 {
            bar.set_message(format!("{phase}: {done} simulations"));
            bar.tick();
        }
    }
}

/// The optimizer settings the flags describe.
pub(super) fn settings(args: &OptimizeArgs, problem: &Problem) -> Result<Settings, CliError> {
    report_files::control_format(args)?;
    let pmax = quantity(&args.pmax, Dim::Pressure, "--pmax")?;
    let mut s = Settings::new(pmax);
    s.space = design_space(args, problem)?;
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
    };
    s.validate()?;
    Ok(s)
}

pub fn run(args: &OptimizeArgs) -> Result<String, CliError> {
    let problem = args.scenario.problem()?;
    let s = settings(args, &problem)?;
    let mut progress = Progress(std::io::stderr().is_terminal().then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.set_message("baseline");
        bar
    }));
    let start = std::time::Instant::now();
    let r = optimize(&problem, &s, &mut progress)?;
    let wall = args.timing.then(|| start.elapsed().as_secs_f64());
    if let Some(bar) = &progress.0 {
        bar.finish_and_clear();
    }
    report_files::write_outputs(args, None, &problem, s.pmax_pa, &r, true)?;
    finish(args, &problem, &s, &r, wall)
}

/// Print the result (table or JSON); exit 1 when it is infeasible.
pub(super) fn finish(
    args: &OptimizeArgs,
    problem: &Problem,
    s: &Settings,
    r: &OptimizeResult,
    wall: Option<f64>,
) -> Result<String, CliError> {
    let pmax = s.pmax_pa;
    let text = match args.format {
        Format::Json => format!("{:#}\n", optimize_json(problem, s, r, wall)),
        Format::Table => result_table(problem, s, r, wall),
    };
    if r.feasible {
        Ok(text)
    } else {
        // Exit 1 is a result: print it, then say why.
        let why = if r.baseline.is_none() {
            format!(
                "even the baseline at the smallest opening ({}, t_sp = 0, no throttles) exceeds pmax, so there is no speed to design for; give --speed to search anyway",
                format_quantity(r.best.design.opening_m, Dim::Length)
            )
        } else {
            "the closest design found is shown above".to_string()
        };
        Err(CliError::Unmet {
            output: text,
            message: format!(
                "no design meets the limits (pmax {}): the closest design violates them by {:.1} % ({why})",
                format_quantity(pmax, Dim::Pressure),
                r.violation * 100.0
            ),
        })
    }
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

fn result_table(p: &Problem, st: &Settings, r: &OptimizeResult, wall: Option<f64>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "advisor optimize: pmax {}, m = {}, pulse {} -> {}, {} spool",
        format_quantity(st.pmax_pa, Dim::Pressure),
        format_quantity(p.params.mass, Dim::Mass),
        format_quantity(p.params.pulse_on, Dim::Time),
        format_quantity(p.params.pulse_off, Dim::Time),
        p.response_model.name()
    );
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    match st.objective {
        Objective::BrakingTime => {
            let _ = writeln!(
                s,
                "goal: least braking time with peak <= {} and steady speed >= {:.4} m/s{}",
                format_quantity(st.pmax_pa, Dim::Pressure),
                r.required_speed_m_s,
                if st.speed_m_s.is_none() {
                    " (the baseline's highest speed under pmax)"
                } else {
                    ""
                }
            );
        }
        Objective::Speed => {
            let _ = writeln!(
                s,
                "goal: highest steady speed with peak <= {} and braking time <= {:.4} s",
                format_quantity(st.pmax_pa, Dim::Pressure),
                r.tmax_s.unwrap_or(f64::NAN)
            );
        }
    }
    let _ = writeln!(
        s,
        "\n  {:<22} {:<18} {}",
        "",
        "baseline",
        if r.feasible {
            "recommended"
        } else {
            "closest (infeasible)"
        }
    );
    design_rows(
        &mut s,
        r.baseline.as_ref().map(|e| &e.design),
        &r.best.design,
    );
    let bm = r.baseline.as_ref().and_then(Evaluation::metrics);
    match r.best.metrics() {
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
                let _ = writeln!(
                    s,
                    "\n  braking time {:.4} s -> {:.4} s ({:+.1} %), peak-pressure margin {:.2} MPa",
                    b.braking_time_s,
                    m.braking_time_s,
                    100.0 * (m.braking_time_s - b.braking_time_s) / b.braking_time_s,
                    (st.pmax_pa - m.peak_pressure_pa) / 1e6
                );
            }
            let _ = writeln!(s, "\nrecommended design in detail:");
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
    if st.objective == Objective::BrakingTime && r.feasible {
        let _ = writeln!(
            s,
            "\nfrontier (least braking time among the evaluated designs at each required speed):"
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
    let _ = writeln!(
        s,
        "\n{} simulations{} (seed {})",
        r.evaluations,
        wall.map_or(String::new(), |t| format!(" in {t:.2} s")),
        st.seed
    );
    s
}
