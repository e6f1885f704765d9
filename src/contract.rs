//! The JSON objects of SPEC §4 — `simulate --format json`, `optimize --format json` — built in
//! one place from the results' serde serialisation, so that every door (the command line, the
//! Python package, anything embedding the library) hands out the same contract: SI values in
//! keys that carry the unit, `null` for an absent throttle, warnings as sentences.

use crate::metrics::Metrics;
use crate::optimize::{Design, Evaluation, Objective, OptimizeResult, Settings};
use crate::problem::Problem;
use crate::simulate::Simulation;
use crate::spelling::{diagnostics, sentences, Spelling};
use serde_json::{json, Value};

/// The design inputs of a problem as JSON (SI keys carrying the unit).
pub fn design_json(p: &Problem) -> Value {
    let q = &p.params;
    json!({
        "mass_kg": q.mass,
        "opening_m": q.opening,
        "response_time_s": q.response_time,
        "response_model": p.response_model.name(),
        "throttle_a_m2": q.throttle_a,
        "throttle_b_m2": q.throttle_b,
        "pulse_on_s": q.pulse_on,
        "pulse_off_s": q.pulse_off,
        "direction": p.direction.name(),
        "pump_pressure_pa": q.pump_pressure,
    })
}

/// The physics in force, named in every output.
pub fn physics_json(p: &Problem) -> Value {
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
pub fn metrics_json(m: &Metrics) -> Value {
    serde_json::to_value(m).unwrap_or(Value::Null)
}

/// `simulate --format json`; warnings worded in `spelling` (the binary's flags, or
/// [`Plain`](crate::spelling::Plain) for an embedder), with their typed `diagnostics` beside them.
/// The same inputs give the same bytes: the wall time (`solver.wall_time_s`) is there only when
/// given (`--timing`).
pub fn simulation_json(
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

fn optimized_design_json(d: &Design) -> Value {
    serde_json::to_value(d).unwrap_or_default()
}

/// `optimize --format json` (SPEC §4): feasibility, the required speed, the recommended design
/// and its metrics, the baseline, margins, the frontier and the evaluation count; the wall time
/// (`wall_time_s`) only when given (`--timing`), so that the same inputs give the same bytes.
pub fn optimize_json(p: &Problem, s: &Settings, r: &OptimizeResult, wall: Option<f64>) -> Value {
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
        "objective": match s.objective { Objective::BrakingTime => "braking-time", Objective::Speed => "speed" },
        "pmax_pa": s.pmax_pa,
        "mass_kg": p.params.mass,
        "required_speed_m_s": r.required_speed_m_s,
        "tmax_s": r.tmax_s,
        "free": s.space.vars.iter().map(|v| v.0.name()).collect::<Vec<_>>(),
        "design": optimized_design_json(&r.best.design),
        "metrics": m.map(|m| metrics_json(&m)),
        "failure": r.best.failure().map(ToString::to_string),
        "violation": r.violation,
        "margins": m.map(|m| json!({
            "peak_pressure_pa": s.pmax_pa - m.peak_pressure_pa,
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

