//! Plots and reports for people: SVG charts ([`plot`]), plots of sweep results ([`sweep`]) and of
//! surrogate fits ([`surrogate`]), the time-history figure in the style of the paper's Fig. 4; the
//! design report ([`design`], rendered by [`html`], [`markdown`] and [`json`]) and the control-program
//! settings as files ([`control`]). This layer formats what the layers below computed: it runs
//! no simulation, study or search (`tests/layers.rs` checks it).

pub mod control;
pub mod design;
pub mod html;
pub mod json;
pub mod markdown;
pub mod peaks;
pub mod plot;
pub mod surrogate;
pub mod sweep;
pub mod tables;
pub mod validation;

use crate::problem::Problem;
use crate::simulate::{Simulation, TraceRow};
use plot::{panels_svg, Marker, Panel, PlotError, Series};

/// Most samples a time-history figure draws per curve: more points than a figure has pixels
/// show nothing more and only make the SVG large (`Simulation::thinned_trace` thins to this).
pub const MAX_PLOT_SAMPLES: usize = 20_000;

fn series(label: &str, rows: &[TraceRow], f: impl Fn(&TraceRow) -> f64) -> Series {
    Series {
        label: label.into(),
        x: rows.iter().map(|r| r.time_s).collect(),
        y: rows.iter().map(f).collect(),
        dashed: false,
        markers: false,
        colour: None,
    }
}

/// Fig. 4 style: (a) spool position and rod velocity, (b) spool position and both chamber
/// pressures, with the falling edge and the end of braking marked.
pub fn time_history_svg(
    problem: &Problem,
    sim: &Simulation,
    rows: &[TraceRow],
) -> Result<String, PlotError> {
    time_history_limit_svg(problem, sim, rows, None)
}

/// The events a time history marks: the falling edge where the run had it (the pulse's, or
/// where a position trigger or a rule switched the valve off: a move's switch-off lies far past
/// `pulse_off`) and the end of braking after it.
pub fn time_history_markers(problem: &Problem, sim: &Simulation) -> Vec<Marker> {
    let t_off = Some(sim.metrics.switch_off_time_s)
        .filter(|t| t.is_finite())
        .unwrap_or(problem.params.pulse_off);
    let mut markers = vec![Marker {
        x: t_off,
        label: "valve closes (falling edge)".into(),
    }];
    if sim.metrics.braking_time_s > 0.0 {
        markers.push(Marker {
            x: t_off + sim.metrics.braking_time_s,
            label: format!("rod stopped (t_b = {:.3} s)", sim.metrics.braking_time_s),
        });
    }
    markers
}

/// [`time_history_svg`] with the pressure limit `pmax_pa` drawn across the pressure panel (the
/// live view of `advisor serve`, where the limit is a setting of the page).
pub(crate) fn time_history_limit_svg(
    problem: &Problem,
    sim: &Simulation,
    rows: &[TraceRow],
    pmax_pa: Option<f64>,
) -> Result<String, PlotError> {
    let markers = time_history_markers(problem, sim);
    let mut spool = series("spool position x_v", rows, |r| r.spool_position_m * 1e3);
    spool.dashed = true;
    let a = Panel {
        title: format!(
            "(a) spool position and rod velocity — m = {} kg, {}, x_v = {:.2} mm, t_sp = {:.0} ms",
            problem.params.mass,
            problem.direction.name(),
            problem.params.opening * 1e3,
            problem.params.response_time * 1e3
        ),
        x_label: "time (s)".into(),
        y_label: "rod velocity v (m/s)".into(),
        series: vec![series("rod velocity v", rows, |r| r.velocity_m_s)],
        right: Some(("spool position x_v (mm)".into(), vec![spool.clone()])),
        markers: markers.clone(),
        hlines: vec![],
        log_x: false,
        marks: vec![],
        y_range: None,
    };
    let b = Panel {
        title: format!(
            "(b) chamber pressures — peak {:.2} MPa in chamber {} — physics: {}",
            sim.metrics.peak_pressure_pa / 1e6,
            sim.metrics.peak_chamber,
            problem.physics_summary()
        ),
        x_label: "time (s)".into(),
        y_label: "pressure (MPa)".into(),
        series: vec![
            series("p1 cap end", rows, |r| r.p1_pa / 1e6),
            series("p2 rod end", rows, |r| r.p2_pa / 1e6),
        ],
        right: Some(("spool position x_v (mm)".into(), vec![spool])),
        markers,
        hlines: pmax_pa
            .map(|p| Marker {
                x: p / 1e6,
                label: format!("pmax {} MPa", plot::fmt_num(p / 1e6)),
            })
            .into_iter()
            .collect(),
        log_x: false,
        marks: vec![],
        y_range: None,
    };
    panels_svg(&[a, b], 1000, 380)
}
