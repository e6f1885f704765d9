//! The figure of a validation: one panel per measured signal, the measurement as markers
//! (thinned to at most 200 points) and the model as a line over the measured span, each panel
//! titled with its RMSE, RRMSE and rating.

use crate::report::plot::{panels_svg, Panel, PlotError, Series};
use crate::report::tables::measurements::dim;
use crate::units::format_quantity;
use crate::validate::{Measured, Validation};

/// One panel per measured signal: measurement as markers (thinned to ≤ 200 points), model as
/// a line over the measured span.
pub(crate) fn overlay_svg(measured: &Measured, v: &Validation) -> Result<String, PlotError> {
    let t0 = measured.time_s[0];
    let t1 = measured.last_time();
    let dt = ((t1 - t0) / 2000.0).max(1e-6);
    let rows: Vec<_> = v
        .model
        .sim
        .thinned_trace(dt, crate::limits::MAX_TRACE_SAMPLES)
        .filter(|r| r.time_s >= t0 - dt && r.time_s <= t1 + dt)
        .collect();
    let panels: Vec<Panel> = measured
        .channels
        .iter()
        .zip(&v.signals)
        .map(|(ch, f)| {
            let stride = ch.value.len().div_ceil(200).max(1);
            // plotted in the display unit (MPa, mm), not SI with e-notation ticks
            let (shown, scale) = dim(ch.signal).display_unit();
            let rr = f
                .rrmse_percent
                .map_or("RRMSE —".to_string(), |r| format!("RRMSE {r:.2} %"));
            Panel {
                title: format!(
                    "{} — RMSE {}, {}, {}",
                    ch.signal.column(),
                    format_quantity(f.rmse, dim(ch.signal)),
                    rr,
                    f.rating.map_or("unrated", |r| r.name())
                ),
                x_label: "time (s)".into(),
                y_label: format!("{} ({shown})", ch.signal.column()),
                series: vec![
                    Series {
                        label: "model".into(),
                        x: rows.iter().map(|r| r.time_s).collect(),
                        y: rows.iter().map(|r| ch.signal.of(r) * scale).collect(),
                        dashed: false,
                        markers: false,
                        colour: None,
                    },
                    Series {
                        label: "measured".into(),
                        x: ch.time_s.iter().step_by(stride).copied().collect(),
                        y: ch.value.iter().step_by(stride).map(|v| v * scale).collect(),
                        dashed: true,
                        markers: true,
                        colour: None,
                    },
                ],
                right: None,
                markers: vec![],
                hlines: vec![],
                log_x: false,
                marks: vec![],
                y_range: None,
            }
        })
        .collect();
    panels_svg(&panels, 1000, 300)
}
