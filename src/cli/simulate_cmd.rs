//! `advisor simulate`.

use super::args::{print_notes, Format, SimulateArgs};
use super::control_cmd::push_timing;
use super::error::CliError;
use super::files;
use super::output::{simulation_json, simulation_table};
use super::spelling::FLAGS;
use advisor::control::rule_file::RuleFile;
use advisor::problem::Physics;
use advisor::problem::{Direction, Field, InputError, Problem};
use advisor::report::{time_history_svg, MAX_PLOT_SAMPLES};
use advisor::request::control::controller;
use advisor::request::scenario;
use advisor::request::Input;
use advisor::simulate::{simulate_controlled, Controller, Options, Simulation, SwitchOffRule};
use advisor::units::{format_quantity, parse_quantity, Dim};

/// A run under a rule file: the rule, the file, the target and the direction.
struct RuleRun {
    rule: SwitchOffRule,
    file: RuleFile,
    target_m: f64,
    /// The same run with realistic physics (when the problem's physics is the paper's).
    realistic: Option<Result<Simulation, advisor::SimError>>,
}

/// The problem and the rule of `simulate --rule`: the file's design and move first, the flags
/// on top, `--target` last.
fn rule_problem(
    args: &SimulateArgs,
    path: &std::path::Path,
) -> Result<(Problem, RuleRun), CliError> {
    if args.scenario.pulse.is_some() || args.scenario.switch_off_at.is_some() {
        return Err(CliError::flag(
            "--rule",
            "sets the switch-off: drop --pulse and --switch-off-at",
        ));
    }
    let text = files::read_input("--rule", path)?;
    // Every message on the file names the flag and the file.
    let file = RuleFile::parse(&text, &format!("--rule {}", path.display()))?;
    let base = args.scenario.source()?.problem()?;
    let direction = match &args.scenario.direction {
        Some(d) => Direction::from_name(d).ok_or_else(|| {
            InputError::bad_choice(Field::param("direction"), d, "extend, retract")
        })?,
        None => {
            if file.target_m > file.from_m {
                Direction::Extend
            } else {
                Direction::Retract
            }
        }
    };
    let (with_rule, file_target) = file.apply(&base, direction)?;
    let problem = scenario::apply(with_rule, args.scenario.input()?, &[])?;
    print_notes(&problem);
    let target_m = match &args.target {
        Some(t) => parse_quantity(t, Dim::Length)
            .map_err(|cause| InputError::unit(Field::option("target"), cause))?,
        None => file_target,
    };
    let x0 = problem.initial_position();
    let stroke = problem.params.stroke;
    let ahead = match direction {
        Direction::Extend => target_m > x0,
        Direction::Retract => target_m < x0,
    };
    if !(target_m > 0.0 && target_m < stroke && ahead) {
        return Err(InputError::bad(
            Field::option("target"),
            format!(
                "{} must lie inside the stroke (0, {}) and ahead of the start {} for {}",
                format_quantity(target_m, Dim::Length),
                format_quantity(stroke, Dim::Length),
                format_quantity(x0, Dim::Length),
                direction.name()
            ),
        )
        .into());
    }
    let mut rule = file.rule(direction)?;
    rule.target_m = target_m;
    Ok((
        problem,
        RuleRun {
            rule,
            file,
            target_m,
            realistic: None,
        },
    ))
}

/// The controller of the run: the timing flags over the rule file's (or the ideal one for
/// `--switch-off-at`); refused without a position-triggered switch-off.
fn run_controller(args: &SimulateArgs, rule: Option<&RuleRun>) -> Result<Controller, CliError> {
    let triggered = rule.is_some() || args.scenario.switch_off_at.is_some();
    if !triggered && (args.controller.any() || args.scan_offset.is_some()) {
        return Err(CliError::flag(
            "--scan-time",
            "--scan-time, --io-delay, --switch-by and --scan-offset time a position-triggered switch-off: give --rule FILE or --switch-off-at",
        ));
    }
    let default = rule.map_or(Controller::IDEAL, |r| r.file.controller.controller());
    let mut input = Input::new();
    push_timing(&mut input, &args.controller);
    if let Some(o) = &args.scan_offset {
        input.push("scan_offset", o.as_str());
    }
    Ok(controller(&mut input, default, true)?)
}

/// What a run under a rule says about it: error, tolerance, and whether it is inside what the
/// rule was proven for.
fn rule_json(
    p: &Problem,
    sim: &Simulation,
    r: &RuleRun,
    controller: &Controller,
) -> serde_json::Value {
    let m = &sim.metrics;
    let error = m.final_position_m - r.target_m;
    // The speed the controller read when it decided (the falling edge follows the I/O delay
    // later).
    let speed = sim
        .fired
        .map_or(m.switch_off_speed_m_s, |f| f.velocity_m_s)
        .abs();
    let (vlo, vhi) = (
        r.rule.speeds_m_s.first().copied().unwrap_or(0.0),
        r.rule.speeds_m_s.last().copied().unwrap_or(0.0),
    );
    let inside_file = r.file.inside(p);
    // Table speeds within the resolution of the table's own ends.
    let tol_v = advisor::control::SPEED_RESOLUTION_M_S;
    let inside_speed = speed >= vlo - tol_v && speed <= vhi + tol_v;
    let realistic = r.realistic.as_ref().map(|run| match run {
        Ok(s) => {
            let e = s.metrics.final_position_m - r.target_m;
            serde_json::json!({
                "error_m": e,
                "within_tolerance": e.abs() <= r.file.tolerance_m,
                "peak_pressure_pa": s.metrics.peak_pressure_pa,
                "within_pmax": s.metrics.peak_pressure_pa <= r.file.pmax_pa,
                "cycle_time_s": s.metrics.cycle_time_s,
            })
        }
        Err(e) => serde_json::json!({ "failed": e.to_string() }),
    });
    serde_json::json!({
        "target_m": r.target_m,
        "error_m": error,
        "tolerance_m": r.file.tolerance_m,
        "within_tolerance": error.abs() <= r.file.tolerance_m,
        "pmax_pa": r.file.pmax_pa,
        "within_pmax": m.peak_pressure_pa <= r.file.pmax_pa,
        "lead_m": r.rule.lead(speed),
        "switch_off_speed_m_s": speed,
        "inside_envelope": inside_file && inside_speed,
        "envelope": r.file.envelope,
        "table_speeds_m_s": [vlo, vhi],
        "controller": controller,
        "proven_controller": r.file.controller,
        "realistic": realistic,
    })
}

/// `, NAME lo .. hi` for each parameter of a rule file's uncertainty box (empty without one).
fn uncertainty_box(b: &serde_json::Value) -> String {
    let Some(b) = b.as_object() else {
        return String::new();
    };
    b.iter()
        .map(|(name, ends)| {
            let dim = advisor::params::spec(name).map_or(Dim::Dimensionless, |s| s.dim);
            let end = |i: usize| format_quantity(ends[i].as_f64().unwrap_or(f64::NAN), dim);
            format!(", {name} {} .. {}", end(0), end(1))
        })
        .collect()
}

/// Sentences on a run under a rule.
fn rule_lines(v: &serde_json::Value) -> Vec<String> {
    let f = |k: &str| v[k].as_f64().unwrap_or(f64::NAN);
    let mut out = vec![format!(
        "rule: target {:.3} mm, final error {:+.4} mm ({} the ±{:.3} mm tolerance), lead {:.3} mm at {:.4} m/s",
        f("target_m") * 1e3,
        f("error_m") * 1e3,
        if v["within_tolerance"] == true { "within" } else { "OUTSIDE" },
        f("tolerance_m") * 1e3,
        f("lead_m") * 1e3,
        f("switch_off_speed_m_s"),
    )];
    if v["inside_envelope"] != true {
        let e = &v["envelope"];
        out.push(format!(
            "rule: this run is outside the envelope the rule was proven for ({:.1} kg .. {:.1} kg, {}{}; table speeds {:.4} .. {:.4} m/s): check the result, do not rely on the tolerance",
            e["mass_min_kg"].as_f64().unwrap_or(f64::NAN),
            e["mass_max_kg"].as_f64().unwrap_or(f64::NAN),
            e["directions"],
            uncertainty_box(&e["uncertain"]),
            v["table_speeds_m_s"][0].as_f64().unwrap_or(f64::NAN),
            v["table_speeds_m_s"][1].as_f64().unwrap_or(f64::NAN),
        ));
    }
    if v["within_pmax"] != true {
        out.push(format!(
            "rule: the braking peak exceeds the rule's pmax {:.2} MPa",
            f("pmax_pa") / 1e6
        ));
    }
    let c = &v["controller"];
    let pc = &v["proven_controller"];
    let time = |x: &serde_json::Value| format_quantity(x.as_f64().unwrap_or(f64::NAN), Dim::Time);
    out.push(format!(
        "rule: switched by {}, scan time {}, offset {}, I/O delay {} (proven for {} by {}, I/O delay {}, every offset)",
        c["switch_by"].as_str().unwrap_or("?"),
        time(&c["scan_time_s"]),
        time(&c["scan_offset_s"]),
        time(&c["io_delay_s"]),
        time(&pc["scan_time_s"]),
        pc["switch_by"].as_str().unwrap_or("?"),
        time(&pc["io_delay_s"]),
    ));
    if c["scan_time_s"].as_f64() > pc["scan_time_s"].as_f64()
        || c["io_delay_s"].as_f64() > pc["io_delay_s"].as_f64()
        || c["switch_by"] != pc["switch_by"]
    {
        out.push("rule: this controller is slower than (or switches otherwise than) the one the rule was proven for: do not rely on the tolerance".into());
    }
    let real = &v["realistic"];
    if let Some(e) = real["error_m"].as_f64() {
        out.push(format!(
            "rule: with realistic physics the same run ends {:+.4} mm from the target ({} the tolerance), peak {:.2} MPa ({} pmax), cycle time {:.4} s",
            e * 1e3,
            if real["within_tolerance"] == true { "within" } else { "OUTSIDE" },
            real["peak_pressure_pa"].as_f64().unwrap_or(f64::NAN) / 1e6,
            if real["within_pmax"] == true { "within" } else { "ABOVE" },
            real["cycle_time_s"].as_f64().unwrap_or(f64::NAN),
        ));
    } else if let Some(why) = real["failed"].as_str() {
        out.push(format!(
            "rule: with realistic physics the same run failed: {why}"
        ));
    }
    out
}

pub fn run(args: &SimulateArgs) -> Result<String, CliError> {
    let (problem, mut rule) = match &args.rule {
        Some(path) => {
            let (p, r) = rule_problem(args, path)?;
            (p, Some(r))
        }
        None => (args.scenario.problem()?, None),
    };
    let controller = run_controller(args, rule.as_ref())?;
    let dt = parse_quantity(&args.trace_step, Dim::Time)
        .map_err(|cause| InputError::unit(Field::option("trace_step"), cause))?;
    let dt = advisor::simulate::trace::check_step(dt)?;
    let keep = args.trace.is_some() || args.plot.is_some();
    let start = std::time::Instant::now();
    let mut sim = simulate_controlled(
        &problem,
        &Options { keep_steps: keep },
        rule.as_ref().map(|r| &r.rule),
        &controller,
    )?;
    // The real-oil comparison runs the same switch-off: the rule, the scan and the delay.
    sim.warnings
        .extend(advisor::simulate::realistic_comparison_with(
            &problem,
            &sim,
            rule.as_ref().map(|r| &r.rule),
            &controller,
        ));
    if let Some(r) = rule.as_mut().filter(|_| problem.physics == Physics::Paper) {
        let mut real = problem.clone();
        real.apply_physics(Physics::Realistic);
        r.realistic = Some(simulate_controlled(
            &real,
            &Options::default(),
            Some(&r.rule),
            &controller,
        ));
    }
    let wall = args.timing.then(|| start.elapsed().as_secs_f64());
    if keep {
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
            let svg = time_history_svg(&problem, &sim, &rows).map_err(|e| CliError::io(path, e))?;
            files::write_file("--plot", path, svg)?;
        }
    }
    let verdict = rule
        .as_ref()
        .map(|r| rule_json(&problem, &sim, r, &controller));
    // What the scenario fixes, checked (a rule's run brakes where its rule says).
    let duty = advisor::duty::check(&problem, &sim.metrics, rule.is_none());
    Ok(match args.format {
        Format::Table => {
            let mut t = simulation_table(&problem, &sim, wall);
            let notes = duty.notes(&FLAGS);
            if !notes.is_empty() {
                t.push_str("notes:\n");
                for n in notes {
                    t.push_str(&format!("  - {n}\n"));
                }
            }
            for line in verdict.iter().flat_map(rule_lines) {
                t.push_str(&line);
                t.push('\n');
            }
            t
        }
        Format::Json => {
            let mut v = simulation_json(&problem, &sim, wall);
            advisor::contract::add_duty(&mut v, &duty, &advisor::spelling::Plain);
            if let Some(r) = verdict {
                v["rule"] = r;
            }
            format!("{v:#}\n")
        }
    })
}
