//! Text and JSON renderings of results for people and scripts.

use super::spelling::FLAGS;
pub use advisor::contract::design_json;
use advisor::metrics::Metrics;
use advisor::params::PARAMS;
use advisor::problem::Problem;
use advisor::simulate::Simulation;
use advisor::spelling::sentences;
use advisor::units::{format_quantity, Dim};
use serde_json::Value;
use std::fmt::Write;

/// `advisor params`: every parameter with unit, default and range.
pub fn params_table() -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<22} {:<10} {:<14} {:<34} meaning",
        "name", "unit", "default", "allowed"
    );
    for p in PARAMS {
        let default = p
            .default
            .map_or("none".to_string(), |v| format_quantity(v, p.dim));
        let _ = writeln!(
            s,
            "{:<22} {:<10} {:<14} {:<34} {}",
            p.name,
            p.dim.si_unit(),
            default,
            p.bounds.describe(p.dim),
            p.doc
        );
    }
    let _ = writeln!(
        s,
        "{:<22} {:<10} {:<14} {:<34} spool response law",
        "response_model", "", "ramp", "ramp | first-order | instant"
    );
    let _ = writeln!(
        s,
        "{:<22} {:<10} {:<14} {:<34} direction of motion",
        "direction", "", "extend", "extend | retract"
    );
    let _ = writeln!(
        s,
        "{:<22} {:<10} {:<14} {:<34} integration method (rtol sets its accuracy)",
        "method",
        "",
        advisor::solver::Method::default().name(),
        advisor::solver::Method::NAMES.join(" | ")
    );
    s
}

/// `simulate --format json`, with the warnings spelled as flags.
pub fn simulation_json(p: &Problem, sim: &Simulation, wall_time_s: Option<f64>) -> Value {
    advisor::contract::simulation_json(p, sim, wall_time_s, &FLAGS)
}

/// One `label  value` line.
fn line(s: &mut String, label: &str, value: String) {
    let _ = writeln!(s, "  {label:<22} {value}");
}

/// Describe the scenario in one line.
pub fn scenario_line(p: &Problem) -> String {
    let q = &p.params;
    let throttle = |t: Option<f64>| t.map_or("none".to_string(), |a| format_quantity(a, Dim::Area));
    format!(
        "m = {}, opening = {}, t_sp = {} ({}), throttles A/B = {}/{}, {}, pulse {} → {}",
        format_quantity(q.mass, Dim::Mass),
        format_quantity(q.opening, Dim::Length),
        format_quantity(q.response_time, Dim::Time),
        p.response_model.name(),
        throttle(q.throttle_a),
        throttle(q.throttle_b),
        p.direction.name(),
        format_quantity(q.pulse_on, Dim::Time),
        format_quantity(q.pulse_off, Dim::Time),
    )
}

/// Metrics table lines.
pub fn metrics_table(s: &mut String, m: &Metrics) {
    line(s, "steady speed", format!("{:.4} m/s", m.steady_speed_m_s));
    line(s, "braking time", format!("{:.4} s", m.braking_time_s));
    line(
        s,
        "peak pressure",
        format!(
            "{:.3} MPa (chamber {}, t = {:.4} s)",
            m.peak_pressure_pa / 1e6,
            m.peak_chamber,
            m.peak_time_s
        ),
    );
    line(
        s,
        "min pressure",
        format!("{:.3} MPa", m.min_pressure_pa / 1e6),
    );
    line(
        s,
        "stopping distance",
        format!("{:.3} mm", m.stopping_distance_m * 1e3),
    );
    line(s, "speed fluctuations", m.speed_fluctuations.to_string());
    line(
        s,
        "peak over whole run",
        format!("{:.3} MPa", m.peak_pressure_run_pa / 1e6),
    );
    if let Some(t) = m.time_over_limit_s {
        line(s, "time over p_perm", format!("{:.4} s", t));
    }
}

/// `simulate` table.
/// `simulate` table; the wall time only with `--timing` (`wall_time_s`).
pub fn simulation_table(p: &Problem, sim: &Simulation, wall_time_s: Option<f64>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "advisor simulate: {}", scenario_line(p));
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    metrics_table(&mut s, &sim.metrics);
    if !sim.warnings.is_empty() {
        let _ = writeln!(s, "warnings:");
        for w in sentences(&sim.warnings, &FLAGS) {
            let _ = writeln!(s, "  - {w}");
        }
    }
    let st = &sim.stats;
    let _ = writeln!(
        s,
        "solver: {}, rtol {:e}: {} steps ({} rejected), {} rhs and {} Jacobian evaluations{}",
        p.method.label(),
        p.params.rtol,
        st.steps,
        st.rejected_steps,
        st.rhs_evaluations,
        st.jacobian_evaluations,
        wall_time_s.map_or(String::new(), |t| format!(", {:.2} ms", t * 1e3))
    );
    s
}
