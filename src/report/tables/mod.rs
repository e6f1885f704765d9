//! The text tables a person reads at a terminal, one module per command: every table the
//! command line prints is drawn here, from the answers' typed values (never from their JSON),
//! with the settings in messages spelled the door's way ([`crate::spelling::Spelling`]). The
//! pieces several tables share are here: a run's header (the scenario, the physics, what
//! differs from the paper's problem), its metrics, a design in a few words.

pub mod control;
pub mod fmu;
pub mod measurements;
pub mod optimize;
pub mod params;
pub mod simulate;
pub mod surrogate;

use crate::metrics::Metrics;
use crate::optimize::{Design, DesignSpace, Var};
use crate::params::PARAMS;
use crate::problem::Problem;
use crate::units::{format_quantity, Dim};
use std::fmt::Write;

/// One `label  value` line.
pub(crate) fn line(s: &mut String, label: &str, value: String) {
    let _ = writeln!(s, "  {label:<22} {value}");
}

/// A design in a few words: opening, response time, throttles ([`throttles_brief`]).
pub(crate) fn design_brief(d: &Design, space: &DesignSpace) -> String {
    let (a, b) = throttles_brief(d, space);
    format!(
        "opening {}, t_sp {}, throttles A/B {a}/{b}",
        format_quantity(d.opening_m, Dim::Length),
        format_quantity(d.response_time_s, Dim::Time),
    )
}

/// Throttles A and B of a design for a table column: "none" for no throttle and for one at the
/// upper bound of its box in `space`.
pub(crate) fn throttles_brief(d: &Design, space: &DesignSpace) -> (String, String) {
    let throttle = |t: Option<f64>, var| {
        crate::report::design::fmt_throttle_short(t, space.bounds(var).map(|b| b.1))
    };
    (
        throttle(d.throttle_a_m2, Var::ThrottleA),
        throttle(d.throttle_b_m2, Var::ThrottleB),
    )
}

/// Describe the scenario in one line.
pub(crate) fn scenario_line(p: &Problem) -> String {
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
        q.switch_off_position.map_or_else(
            || format_quantity(q.pulse_off, Dim::Time),
            |x| format!("at x = {}", format_quantity(x, Dim::Length))
        ),
    )
}

/// The header of a run's table: `COMMAND: scenario`, the physics, and every parameter the
/// scenario line does not show that differs from the paper's problem (set by `--set`, a
/// problem file or the preset), so that the table says what was run.
pub(crate) fn header(s: &mut String, command: &str, p: &Problem) {
    let _ = writeln!(s, "{command}: {}", scenario_line(p));
    let _ = writeln!(s, "physics: {}", p.physics_summary());
    // Shown by the scenario line (or the physics line) already.
    const SHOWN: [&str; 8] = [
        "mass",
        "opening",
        "response_time",
        "throttle_a",
        "throttle_b",
        "pulse_on",
        "pulse_off",
        "vapour_pressure",
    ];
    let paper = Problem::default();
    let changed: Vec<String> = PARAMS
        .iter()
        .filter(|spec| !SHOWN.contains(&spec.name))
        .filter(|spec| spec.get(&p.params) != spec.get(&paper.params))
        .map(|spec| {
            let v = spec
                .get(&p.params)
                .map_or("none".into(), |v| format_quantity(v, spec.dim));
            format!("{} = {v}", spec.name)
        })
        .collect();
    if !changed.is_empty() {
        let _ = writeln!(
            s,
            "changed from the paper's problem: {}",
            changed.join(", ")
        );
    }
}

/// Metrics table lines.
pub(crate) fn metrics_table(s: &mut String, m: &Metrics) {
    use crate::report::peaks;
    line(s, "steady speed", format!("{:.4} m/s", m.steady_speed_m_s));
    line(
        s,
        "required flow",
        format!(
            "{} (the driving chamber's area times the steady speed)",
            peaks::flow_text(m.required_flow_m3_s)
        ),
    );
    line(s, "braking time", format!("{:.4} s", m.braking_time_s));
    line(
        s,
        "settling time",
        format!(
            "{:.4} s (until the rod stays within ±{} of its rest position)",
            m.settling_time_s,
            format_quantity(m.settle_band_m, Dim::Length)
        ),
    );
    line(
        s,
        "peak pressure",
        format!(
            "{:.3} MPa (chamber {}, t = {:.4} s): {}",
            m.peak_pressure_pa / 1e6,
            m.peak_chamber,
            m.peak_time_s,
            peaks::braking_peak_note(m)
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
        "switch-off time",
        format!("{:.4} s", m.switch_off_time_s),
    );
    line(
        s,
        "final position",
        format!("{:.3} mm", m.final_position_m * 1e3),
    );
    line(s, "cycle time", format!("{:.4} s", m.cycle_time_s));
    line(
        s,
        "peak over whole run",
        format!("{:.3} MPa", m.peak_pressure_run_pa / 1e6),
    );
    for k in [1, 2] {
        line(s, peaks::chamber_label(k), peaks::chamber_line(m, k));
    }
    line(s, "rating pressure", peaks::rating_text(m));
    if let Some(t) = m.time_over_limit_s {
        line(s, "time over p_perm", format!("{:.4} s", t));
    }
}
