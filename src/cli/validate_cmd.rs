//! `advisor validate`: simulate the scenario of the `simulate` flags, compare it with a
//! measured series (RMSE, RRMSE and the paper's rating per signal, eqs. 13–14, see
//! [`advisor::validate`]) and optionally plot measurement against model.

use super::args::{Format, ScenarioArgs};
use super::error::CliError;
use super::files;
use super::output::header;
use advisor::contract::{validation_json, RRMSE_NOTE};
use advisor::report::plot::{panels_svg, Panel, Series};
use advisor::units::{format_quantity, Dim};
use advisor::validate::{parse_measured, validate, Measured, Signal, SignalFit, Validation};
use clap::Args;
use std::fmt::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Measured series (CSV): time_s and any of spool_position_m, position_m, velocity_m_s, p1_pa, p2_pa, friction_n.
    #[arg(long, value_name = "FILE.csv")]
    pub measured: PathBuf,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Write an SVG overlaying measurement (markers) and model (line), one panel per signal.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
}

/// Read and check a measured file; errors name the file (exit 2).
pub(super) fn read_measured(path: &Path) -> Result<Measured, CliError> {
    let text = files::read_input("--measured", path)?;
    parse_measured(&text).map_err(|e| CliError::io(path, e))
}

pub fn run(args: &ValidateArgs) -> Result<String, CliError> {
    if let Some(path) = &args.plot {
        files::check_output("--plot", path, &[("--measured", &args.measured)])?;
    }
    let problem = args.scenario.problem()?;
    let measured = read_measured(&args.measured)?;
    let v = validate(&problem, &measured)?;
    if let Some(path) = &args.plot {
        let svg = overlay_svg(&measured, &v).map_err(|e| CliError::io(path, e))?;
        files::write_file("--plot", path, svg)?;
    }
    Ok(match args.format {
        Format::Json => format!(
            "{:#}\n",
            validation_json(
                &problem,
                &v.signals,
                &args.measured.display().to_string(),
                measured.time_s.len()
            )
        ),
        Format::Table => {
            let mut s = String::new();
            header(&mut s, "validate", &problem);
            let _ = writeln!(
                s,
                "measured: {} ({} rows)",
                args.measured.display(),
                measured.time_s.len()
            );
            signals_table(&mut s, &v.signals);
            let _ = writeln!(s, "{RRMSE_NOTE}");
            s
        }
    })
}

/// The dimension of a signal, for showing it in its display unit (MPa, mm).
fn dim(s: Signal) -> Dim {
    match s {
        Signal::SpoolPosition | Signal::Position => Dim::Length,
        Signal::Velocity => Dim::Velocity,
        Signal::P1 | Signal::P2 => Dim::Pressure,
        Signal::Friction => Dim::Force,
    }
}

/// Table of the fit figures.
pub(super) fn signals_table(s: &mut String, fits: &[SignalFit]) {
    let _ = writeln!(
        s,
        "  {:<18} {:>8} {:>16} {:>10}  rating",
        "signal", "samples", "RMSE", "RRMSE %"
    );
    for f in fits {
        let rr = f
            .rrmse_percent
            .map_or("—".to_string(), |r| format!("{r:.4}"));
        let rating = f.rating.map_or("—", |r| r.name());
        let _ = writeln!(
            s,
            "  {:<18} {:>8} {:>16} {:>10}  {}{}",
            f.signal.column(),
            f.samples,
            format_quantity(f.rmse, dim(f.signal)),
            rr,
            rating,
            f.note
                .as_ref()
                .map_or(String::new(), |n| format!("  ({n})")),
        );
    }
}

/// One panel per measured signal: measurement as markers (thinned to ≤ 200 points), model as
/// a line over the measured span.
fn overlay_svg(
    measured: &Measured,
    v: &Validation,
) -> Result<String, advisor::report::plot::PlotError> {
    let t0 = measured.time_s[0];
    let t1 = measured.last_time();
    let dt = ((t1 - t0) / 2000.0).max(1e-6);
    let rows: Vec<_> = v
        .model
        .sim
        .thinned_trace(dt, advisor::limits::MAX_TRACE_SAMPLES)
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
