//! The JSON objects of SPEC §4 — `simulate --format json`, `optimize --format json` — built in
//! one place from the results' serde serialisation, so that every door (the command line, the
//! Python package, anything embedding the library) hands out the same contract: SI values in
//! keys that carry the unit, `null` for an absent throttle, warnings as sentences.

pub mod control;

use crate::calibrate::Calibration;
use crate::metrics::Metrics;
use crate::optimize::envelope::Point;
use crate::optimize::robust::Advice;
use crate::optimize::{Design, Evaluation, OptimizeResult, RobustResult, Settings};
use crate::problem::{Problem, ProblemIdentity};
use crate::simulate::Simulation;
use crate::spelling::{diagnostics, sentences, Describe, Spelling};
use crate::validate::SignalFit;
use serde_json::{json, Value};

/// The design inputs of a problem as JSON (SI keys carrying the unit).
pub(crate) fn design_json(p: &Problem) -> Value {
    let q = &p.params;
    json!({
        "mass_kg": q.mass,
        "opening_m": q.opening,
        "response_time_s": q.response_time,
        "response_model": p.response_model.name(),
        "throttle_a_m2": q.throttle_a,
        "throttle_b_m2": q.throttle_b,
        "pulse_on_s": q.pulse_on,
        // A position-triggered falling edge has no time given in advance.
        "pulse_off_s": q.switch_off_position.is_none().then_some(q.pulse_off),
        "switch_off_position_m": q.switch_off_position,
        "initial_position_m": p.initial_position(),
        "direction": p.direction.name(),
        "pump_pressure_pa": q.pump_pressure,
    })
}

/// The physics in force, named in every output.
pub(crate) fn physics_json(p: &Problem) -> Value {
    let q = &p.params;
    json!({
        "preset": p.physics.name(),
        "summary": p.physics_summary(),
        "cavitation": p.cavitation.name(),
        "vapour_pressure_pa": q.vapour_pressure,
        "air_fraction": q.air_fraction,
        "end_stop_stiffness_n_m": q.end_stop_stiffness,
        "cushion_length_m": q.cushion_length,
        "piston_leakage": q.piston_leakage,
        "valve_leakage": q.valve_leakage,
        "relief_pressure_pa": q.relief_pressure,
    })
}

/// Metrics as JSON.
pub(crate) fn metrics_json(m: &Metrics) -> Value {
    serde_json::to_value(m).unwrap_or(Value::Null)
}

/// `simulate --format json`; warnings worded in `spelling` (the binary's flags, or
/// [`Plain`](crate::spelling::Plain) for an embedder), with their typed `diagnostics` beside them.
/// The same inputs give the same bytes: the wall time (`solver.wall_time_s`) is there only when
/// given (`--timing`).
pub(crate) fn simulation_json(
    p: &Problem,
    sim: &Simulation,
    wall_time_s: Option<f64>,
    spelling: &dyn Spelling,
) -> Value {
    let mut v = json!({
        "inputs": design_json(p),
        "physics": physics_json(p),
        "metrics": metrics_json(&sim.metrics),
        "warnings": sentences(&sim.warnings, spelling),
        "diagnostics": diagnostics(&sim.warnings, spelling),
        "solver": {
            "method": p.method.label(),
            "rtol": p.params.rtol,
            "steps": sim.stats.steps,
            "rejected_steps": sim.stats.rejected_steps,
            "rhs_evaluations": sim.stats.rhs_evaluations,
            "jacobian_evaluations": sim.stats.jacobian_evaluations,
            "lu_decompositions": sim.stats.lu_decompositions,
            "newton_failures": sim.stats.newton_failures,
        },
        "end_time_s": sim.end_time_s,
    });
    if let (Some(t), Some(solver)) = (wall_time_s, v.get_mut("solver")) {
        solver["wall_time_s"] = json!(t);
    }
    v
}

/// The checks of what the scenario fixes ([`crate::duty`]) into an answer's JSON: `duty` (the
/// variants' metrics) and their `notes` as sentences in `spelling` (appended to any notes the
/// answer has).
pub(crate) fn add_duty(v: &mut Value, duty: &crate::duty::DutyChecks, spelling: &dyn Spelling) {
    v["duty"] = serde_json::to_value(duty).unwrap_or(Value::Null);
    let notes = duty.notes(spelling);
    match v.get_mut("notes").and_then(Value::as_array_mut) {
        Some(list) => list.extend(notes.into_iter().map(Value::String)),
        None => v["notes"] = json!(notes),
    }
}

fn optimized_design_json(d: &Design) -> Value {
    serde_json::to_value(d).unwrap_or_default()
}

/// `optimize --format json` (SPEC §4): feasibility, the required speed, the recommended design
/// and its metrics, the baseline, margins, the frontier and the evaluation count; the wall time
/// (`wall_time_s`) only when given (`--timing`), so that the same inputs give the same bytes.
pub(crate) fn optimize_json(
    p: &Problem,
    s: &Settings,
    r: &OptimizeResult,
    wall: Option<f64>,
) -> Value {
    let m = r.best.metrics();
    let b = r.baseline.as_ref();
    let bm = b.and_then(Evaluation::metrics);
    let improvement = match (m, bm) {
        (Some(m), Some(bm)) => json!({
            "braking_time_s": bm.braking_time_s - m.braking_time_s,
            "braking_time_percent": 100.0 * (bm.braking_time_s - m.braking_time_s) / bm.braking_time_s,
            "steady_speed_m_s": m.steady_speed_m_s.abs() - bm.steady_speed_m_s.abs(),
            "peak_pressure_pa": bm.peak_pressure_pa - m.peak_pressure_pa,
        }),
        _ => Value::Null,
    };
    let mut v = json!({
        "feasible": r.feasible,
        "physics": physics_json(p),
        "objective": s.objective.name(),
        "pmax_pa": s.pmax_pa,
        "mass_kg": p.params.mass,
        "required_speed_m_s": r.required_speed_m_s,
        "max_speed_m_s": s.max_speed_m_s,
        "tmax_s": r.tmax_s,
        "free": s.space.vars.iter().map(|v| v.0.name()).collect::<Vec<_>>(),
        "design": optimized_design_json(&r.best.design),
        "metrics": m.map(|m| metrics_json(&m)),
        "failure": r.best.failure().map(ToString::to_string),
        "violation": r.violation,
        "margins": m.map(|m| json!({
            "peak_pressure_pa": s.pmax_pa - m.rating_pressure_pa,
            "steady_speed_m_s": m.steady_speed_m_s.abs() - r.required_speed_m_s,
            "braking_time_s": r.tmax_s.map(|t| t - m.braking_time_s),
        })),
        "baseline": b.map(|e| json!({"design": optimized_design_json(&e.design), "metrics": e.metrics().map(|m| metrics_json(&m))})),
        "improvement": improvement,
        "frontier": r.frontier,
        "evaluations": r.evaluations,
        "seed": s.seed,
    });
    if let Some(t) = wall {
        v["wall_time_s"] = json!(t);
    }
    v
}

/// A scenario of an envelope as JSON: `{mass_kg, direction, parameters {NAME: value}, physics}`.
fn point_json(p: &Point) -> Value {
    let params: serde_json::Map<String, Value> = p
        .parameters
        .iter()
        .map(|(k, v)| (k.clone(), json!(v)))
        .collect();
    json!({
        "mass_kg": p.mass_kg,
        "direction": p.direction.name(),
        "switch_off_position_m": p.switch_off_m,
        "parameters": params,
        "physics": p.physics.name(),
    })
}

/// The envelope of a robust answer: its masses, directions and uncertainty box, every point
/// with its role and metrics, the worst case and how the search covered the envelope.
fn envelope_json(rr: &RobustResult) -> Value {
    let env = &rr.envelope;
    let uncertain: serde_json::Map<String, Value> = env
        .uncertain
        .iter()
        .map(|u| (u.name.clone(), json!([u.lo, u.hi])))
        .collect();
    let points: Vec<Value> = env
        .points
        .iter()
        .zip(&rr.points)
        .map(|(pt, e)| {
            let mut j = point_json(pt);
            j["role"] = json!(pt.role);
            j["metrics"] = e.metrics().map_or(Value::Null, |m| metrics_json(&m));
            j["label"] = json!(pt.label(env));
            j["failure"] = json!(e.failure().map(ToString::to_string));
            j
        })
        .collect();
    let worst_json = |w: &crate::optimize::robust::Worst| -> Value {
        json!({
            "braking_time_s": w.braking_time_s,
            "peak_pressure_pa": w.peak_pressure_pa,
            "at": point_json(&env.points[w.braking_time_at]),
            "peak_at": point_json(&env.points[w.peak_pressure_at]),
        })
    };
    let worst = match &rr.worst {
        Some(w) => worst_json(w),
        None => {
            let m = rr.result.best.metrics();
            json!({
                "braking_time_s": m.map(|m| m.braking_time_s),
                "peak_pressure_pa": m.map(|m| m.peak_pressure_pa),
                "at": env.points.first().map(point_json),
                "peak_at": env.points.first().map(point_json),
            })
        }
    };
    let baseline_worst = rr.baseline_worst.as_ref().map(worst_json);
    let (lo, hi) = env.masses.range();
    json!({
        "masses_kg": rr.coverage.masses_kg,
        "mass_range_kg": [lo, hi],
        "masses": env.masses,
        "directions": env.directions.iter().map(|d| d.name()).collect::<Vec<_>>(),
        "uncertain": uncertain,
        "points": points,
        "worst": worst,
        "baseline_worst": baseline_worst,
        "baseline_metrics": rr.baseline_points.iter().map(|e| e.metrics().map_or(Value::Null, |m| metrics_json(&m))).collect::<Vec<_>>(),
        "coverage": rr.coverage,
        "positions": env.positions,
    })
}

/// `optimize --format json` over an operating envelope: every key of
/// [`optimize_json`] (its `metrics` and `baseline` the worst case over the envelope's design
/// points; for one scenario, that scenario's run), and `envelope`, `realistic`, `robustness`,
/// `reliability` (only with samples), `warnings` and `notes` (sentences in `spelling`, their
/// typed form with its `level` in `diagnostics`), `active_limits` and `violations`. `optimized`: false for a given design.
pub(crate) fn robust_json(
    p: &Problem,
    s: &Settings,
    rr: &RobustResult,
    wall: Option<f64>,
    optimized: bool,
    spelling: &dyn Spelling,
) -> Value {
    let mut v = optimize_json(p, s, &rr.result, wall);
    let env = &rr.envelope;
    let extra = json!({
        "given": !optimized,
        "envelope": envelope_json(rr),
        "realistic": rr.realistic.as_ref().map(|r| json!({
            "metrics": r.evaluation.metrics().map(|m| metrics_json(&m)),
            "failure": r.evaluation.failure().map(ToString::to_string),
            "at": point_json(&r.at),
            "waived": r.waived,
        })),
        // Where the top-level `metrics` and `baseline` are: one point, or each metric at its
        // own point of the envelope (`envelope.worst`, `envelope.baseline_worst`).
        "metrics_point": if env.len() == 1 || rr.worst.is_none() {
            env.points.first().map_or(String::new(), |p| p.label(env))
        } else {
            "worst over the envelope (each metric at its own point: envelope.worst, envelope.baseline_worst)".to_string()
        },
        "robustness": rr.robustness,
        "simulations": rr.simulations,
        "alternatives": alternatives_json(s, rr, spelling),
        "warnings": sentences(&rr.warnings, spelling),
        "notes": sentences(&rr.notes, spelling),
        "diagnostics": advice_diagnostics(rr, spelling),
        "active_limits": rr.active_limits,
        "violations": rr.violations.iter().map(|pv| {
            let mut j = serde_json::to_value(&pv.violation).unwrap_or(Value::Null);
            j["message"] = json!(pv.violation.describe(spelling));
            j["at"] = json!(pv.at);
            j
        }).collect::<Vec<_>>(),
    });
    // Where each frontier row is worst.
    if let Some(rows) = v["frontier"].as_array_mut() {
        for (j, f) in rows.iter_mut().zip(&rr.result.frontier) {
            let (bt, pk) = f.worst_at.map_or((None, None), |(b, p)| {
                (env.points.get(b), env.points.get(p))
            });
            j["braking_time_at"] = bt.map_or(Value::Null, point_json);
            j["peak_pressure_at"] = pk.map_or(Value::Null, point_json);
        }
    }
    if let (Value::Object(o), Value::Object(e)) = (&mut v, extra) {
        o.extend(e);
        if let Some(rel) = &rr.reliability {
            o.insert(
                "reliability".into(),
                serde_json::to_value(rel).unwrap_or(Value::Null),
            );
        }
    }
    v
}

/// The best local answer of each other basin of the landscape (`optimize --format json`'s
/// `alternatives`): `[{design, metrics, active_limits: [{limit…, message}],
/// braking_time_gap_s, beyond_fragility_spread, converged, stopped}]`, best first; empty when the
/// search found one basin.
fn alternatives_json(s: &Settings, rr: &RobustResult, spelling: &dyn Spelling) -> Vec<Value> {
    crate::optimize::robust::alternatives(&rr.result, s, rr.robustness.as_ref())
        .into_iter()
        .map(|a| {
            let limits: Vec<Value> = a
                .active_limits
                .iter()
                .map(|l| {
                    let mut j = serde_json::to_value(l).unwrap_or(Value::Null);
                    j["message"] = json!(l.describe(spelling));
                    j
                })
                .collect();
            json!({
                "design": optimized_design_json(&a.evaluation.design),
                "metrics": a.evaluation.metrics().map(|m| metrics_json(&m)),
                "active_limits": limits,
                "braking_time_gap_s": a.braking_time_gap_s,
                "beyond_fragility_spread": a.beyond_fragility_spread,
                "converged": a.converged,
                "stopped": a.stopped,
            })
        })
        .collect()
}

/// The typed warnings, then the notes, each with its `level` (`warning` or `note`).
fn advice_diagnostics(rr: &RobustResult, spelling: &dyn Spelling) -> Value {
    let all: Vec<&Advice> = rr.warnings.iter().chain(&rr.notes).collect();
    let Value::Array(mut typed) = diagnostics(&all, spelling) else {
        return Value::Null;
    };
    for (d, a) in typed.iter_mut().zip(&all) {
        d["level"] = json!(a.level());
    }
    Value::Array(typed)
}

/// How RRMSE is computed, stated beside every validation and calibration.
pub(crate) const RRMSE_NOTE: &str = "RRMSE = 100·RMSE / mean(|measured|) (paper eq. 14 with |·|: velocity changes sign); rating < 10 % excellent, < 20 % good, < 30 % fair, else poor";

/// `{column: {rmse, rrmse_percent, rating, samples, …}}` of a comparison with measurements.
pub(crate) fn signals_json(fits: &[SignalFit]) -> Value {
    let mut m = serde_json::Map::new();
    for f in fits {
        m.insert(
            f.signal.column().into(),
            serde_json::to_value(f).unwrap_or(Value::Null),
        );
    }
    Value::Object(m)
}

/// The JSON of `validate`: the fit of each signal, the scenario and the measured file.
pub(crate) fn validation_json(
    p: &Problem,
    fits: &[SignalFit],
    measured_file: &str,
    rows: usize,
) -> Value {
    json!({
        "signals": signals_json(fits),
        "problem": design_json(p),
        "physics": physics_json(p),
        "measured": {"file": measured_file, "rows": rows},
        "rrmse_definition": RRMSE_NOTE,
    })
}

/// The JSON of a problem's identity (origin, fingerprint, the parameters that differ from the
/// paper's): the `problem` every answer and every file that leaves the program carries.
pub(crate) fn identity_json(id: &ProblemIdentity) -> Value {
    serde_json::to_value(id).unwrap_or(Value::Null)
}

/// The JSON of `calibrate`: the fitted values with their standard errors, start values and
/// bounds, the fit before and after, and the fitted scenario; its `problem` names the problem
/// the measurement was given on (`identity`: origin, fingerprint, what differs from the paper's)
/// and the fingerprint of the machine as calibrated.
pub(crate) fn calibration_json(
    c: &Calibration,
    identity: &ProblemIdentity,
    measured_file: &str,
    rows: usize,
) -> Value {
    let mut params = serde_json::Map::new();
    let mut unc = serde_json::Map::new();
    let mut start = serde_json::Map::new();
    let mut bnds = serde_json::Map::new();
    for ((f, v), u) in c.free.iter().zip(&c.values).zip(&c.uncertainty) {
        params.insert(f.name.into(), json!(v));
        unc.insert(f.name.into(), json!(u));
        start.insert(f.name.into(), json!(f.start));
        bnds.insert(f.name.into(), json!([f.lo, f.hi]));
    }
    json!({
        "parameters": params,
        "uncertainty": unc,
        "start": start,
        "bounds": bnds,
        "at_bound": c.at_bound,
        "before": signals_json(&c.before),
        "after": signals_json(&c.after),
        "cost_before": c.cost_before,
        "cost_after": c.cost_after,
        "iterations": c.iterations,
        "evaluations": c.evaluations,
        "converged": c.converged,
        "problem": with_identity(design_json(&c.problem), identity)
            .map(|mut p| {
                p["calibrated_fingerprint"] = json!(c.problem.fingerprint());
                p
            })
            .unwrap_or(Value::Null),
        "physics": physics_json(&c.problem),
        "measured": {"file": measured_file, "rows": rows},
        "rrmse_definition": RRMSE_NOTE,
    })
}

/// `object` with the keys of `identity` added.
fn with_identity(mut object: Value, identity: &ProblemIdentity) -> Option<Value> {
    let Value::Object(id) = identity_json(identity) else {
        return None;
    };
    let o = object.as_object_mut()?;
    o.extend(id);
    Some(object)
}
