//! The report's figures of the studies around the design: the peak-pressure and braking-time
//! maps over speed × mass (paper Figs. 6–7 read as maps, with the pmax and braking-time
//! contours), the sensitivity tornado charts with their table and the braking time against the
//! spool response time.

use super::SECTIONS;
use super::{curve_point, figure_at, fmt_speed, Ctx};
use super::{
    dash, figure, fmt_distance, fmt_pressure, fmt_time, section, table, Block, ReportError, Section,
};
use crate::analysis::control::Cell;
use crate::analysis::ResponseTimeStudy;
use crate::analysis::{SensitivityRun, ZERO_VOLUME_STEP_M3};
use crate::metrics::{Metrics, CAVITATION_PRESSURE_PA};
use crate::optimize::Design;
use crate::params::spec;
use crate::report::plot::{bar_chart_svg, heatmap_svg, CellGrid as HeatGrid};
use crate::report::plot::{panels_svg, Marker, Panel, Series};
use crate::units::{display_unit, format_quantity, Dim};

/// Why the peak map has no pmax contour when every cell (`peaks`, MPa) stays below pmax
/// (empty when the contour crosses the grid).
fn pmax_contour_note(peaks: &[Vec<f64>], pmax_pa: f64) -> String {
    let peak_max = peaks
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold(f64::NAN, |a, &b| a.max(b));
    if peak_max < pmax_pa / 1e6 {
        format!(" The pmax contour does not cross this grid: every cell stays below pmax (highest {peak_max:.2} MPa).")
    } else {
        String::new()
    }
}

/// The peak-pressure and braking-time maps of one design's opening × mass cells.
pub(super) fn map_figures(
    name: &str,
    file: &str,
    design: &Design,
    cells: &[Cell],
    pmax_pa: f64,
    tb_level: f64,
    warnings: &mut Vec<String>,
) -> Result<Vec<Block>, ReportError> {
    let Axes {
        openings,
        masses,
        speeds,
    } = axes(cells);
    let no = openings.len().max(1);
    let z = |f: fn(&Metrics) -> f64| -> Vec<Vec<f64>> {
        cells
            .chunks(no)
            .map(|row| {
                row.iter()
                    .map(|c| c.nominal().map_or(f64::NAN, f))
                    .collect()
            })
            .collect()
    };
    let x_label = format!(
        "steady speed (m/s) — openings {} … {}",
        format_quantity(openings.first().copied().unwrap_or(f64::NAN), Dim::Length),
        format_quantity(openings.last().copied().unwrap_or(f64::NAN), Dim::Length)
    );
    let tsp = format_quantity(design.response_time_s, Dim::Time);
    let peaks = z(|m| m.peak_pressure_pa / 1e6);
    let contour_note = pmax_contour_note(&peaks, pmax_pa);
    let peak_map = HeatGrid {
        title: format!("{name} design (t_sp = {tsp}): peak pressure (MPa)"),
        x_label: x_label.clone(),
        y_label: "moving mass (kg)".into(),
        value_label: "peak pressure (MPa)".into(),
        x: speeds.clone(),
        y: masses.clone(),
        z: peaks,
        value_format: |v| format!("{v:.2}"),
        contour: Some((pmax_pa / 1e6, format!("pmax {:.2} MPa", pmax_pa / 1e6))),
        continuous: false,
        // From 0 to pmax: a colour says how much of the limit a cell uses, whatever the spread
        // of the cells (cells beyond pmax take the top colour, and the contour bounds them).
        scale: Some((0.0, pmax_pa / 1e6)),
    };
    let tb_map = HeatGrid {
        title: format!("{name} design (t_sp = {tsp}): braking time (s)"),
        x_label,
        y_label: "moving mass (kg)".into(),
        value_label: "braking time (s)".into(),
        x: speeds,
        y: masses,
        z: z(|m| m.braking_time_s),
        value_format: |v| format!("{v:.3}"),
        contour: Some((tb_level, format!("t_b {tb_level:.3} s"))),
        continuous: false,
        scale: None,
    };
    let (tb_map, tb_note) = braking_scale_and_note(tb_map, tb_level);
    map_warnings(name, cells, warnings);
    Ok(vec![
        figure(
            &format!("map-peak-pressure-{file}"),
            format!("Peak pressure of the {name} design over steady speed × mass, with the pmax contour.{contour_note}"),
            heatmap_svg(&peak_map, 900, 520)?,
        ),
        figure(
            &format!("map-braking-time-{file}"),
            format!("Braking time of the {name} design over steady speed × mass; {tb_note}"),
            heatmap_svg(&tb_map, 900, 520)?,
        ),
    ])
}

/// The axes of a map: openings (columns) and masses (rows) in order of appearance, and each
/// opening's steady speed at the first mass where it ran.
struct Axes {
    openings: Vec<f64>,
    masses: Vec<f64>,
    speeds: Vec<f64>,
}

fn axes(cells: &[Cell]) -> Axes {
    let mut openings: Vec<f64> = Vec::new();
    let mut masses: Vec<f64> = Vec::new();
    for c in cells {
        if !openings.contains(&c.opening_m) {
            openings.push(c.opening_m);
        }
        if !masses.contains(&c.mass_kg) {
            masses.push(c.mass_kg);
        }
    }
    let no = openings.len().max(1);
    let speeds: Vec<f64> = (0..no)
        .map(|io| {
            cells
                .iter()
                .skip(io)
                .step_by(no)
                .find_map(|c| c.nominal().map(|m| m.steady_speed_m_s.abs()))
                .unwrap_or(f64::NAN)
        })
        .collect();
    Axes {
        openings,
        masses,
        speeds,
    }
}

/// Warnings of a map: cavitating cells and failed runs.
fn map_warnings(name: &str, cells: &[Cell], warnings: &mut Vec<String>) {
    let cavitating = cells
        .iter()
        .filter(|c| {
            c.nominal()
                .is_some_and(|m| m.min_pressure_pa < CAVITATION_PRESSURE_PA)
        })
        .count();
    if cavitating > 0 {
        warnings.push(format!(
            "cavitation: {cavitating} of {} cells of the {name} speed × mass map fall below {} during braking (ideal-liquid model outside its validity there)",
            cells.len(),
            fmt_pressure(CAVITATION_PRESSURE_PA)
        ));
    }
    for c in cells.iter().filter(|c| c.nominal().is_none()) {
        warnings.push(format!(
            "{name} map cell opening {}, mass {} failed: {}",
            format_quantity(c.opening_m, Dim::Length),
            format_quantity(c.mass_kg, Dim::Mass),
            c.failure
                .as_ref()
                .map_or(String::new(), ToString::to_string)
        ));
    }
}

/// What the sensitivity charts show: the design at `point`, the ±10 % steps, the dead volumes raised
/// instead (`zero_note`).
fn sensitivity_intro(label: &str, point: &str, best: &Metrics, zero_note: bool) -> Block {
    Block::Text(format!(
        "The {label} design at {point} (braking time {}, peak {} there) with one parameter changed at a time by −10 % (blue) and +10 % (red).{} A change of the pump pressure also changes the steady speed.",
        fmt_time(best.braking_time_s),
        fmt_pressure(best.peak_pressure_pa),
        if zero_note {
            format!(" Parameters whose value is 0 (dead volumes) cannot change by a percentage: they are raised by {} instead, and have no low value.", format_quantity(ZERO_VOLUME_STEP_M3, Dim::Volume))
        } else {
            String::new()
        }
    ))
}

/// The sensitivity runs as a table: each parameter's values and the braking time and peak at
/// its low and high value.
fn sensitivity_table(rows: Vec<Vec<String>>) -> Block {
    table(
        &[
            "parameter",
            "nominal",
            "low",
            "high",
            "braking time (low)",
            "braking time (high)",
            "settling time (low)",
            "settling time (high)",
            "peak (low)",
            "peak (high)",
        ],
        rows,
    )
}

/// The friction parameters of the sensitivity study.
const FRICTION_PARAMS: [&str; 3] = ["coulomb_friction", "stiction_friction", "viscous_friction"];
/// A relative change of the braking time beyond this for ±10 % of a friction parameter is said
/// (an elasticity above one).
const FRICTION_LARGE_CHANGE: f64 = 0.10;

/// The relative change of `f` at the low and high runs (`res`) against `best` (NaN where a run
/// is missing).
fn relative(res: &[Option<Metrics>; 2], best: &Metrics, f: fn(&Metrics) -> f64) -> [f64; 2] {
    let rel = |k: usize| res[k].map_or(f64::NAN, |m| (f(&m) - f(best)) / f(best).max(1e-12));
    [rel(0), rel(1)]
}

/// The larger of a low and a high change, as magnitudes.
fn size(x: [f64; 2]) -> f64 {
    x[0].abs().max(x[1].abs())
}

/// The settling time of a run, s.
fn settling(m: &Metrics) -> f64 {
    m.settling_time_s
}

/// The paragraph on the friction parameter `name` that moves the braking time most (`bt`, the
/// settling time `st`: relative changes low and high), when it moves it by more than
/// [`FRICTION_LARGE_CHANGE`].
fn friction_note(name: &str, bt: [f64; 2], st: [f64; 2], best: &Metrics) -> Option<Block> {
    if size(bt) <= FRICTION_LARGE_CHANGE {
        return None;
    }
    let pct = |x: f64| format!("{:+.0} %", 100.0 * x);
    Some(Block::Text(format!(
        "The braking time (the last instant |v| exceeds v_stop) hangs on the friction, the least known parameters: {name} −10 % / +10 % moves it by {} / {}, the settling time (into ±{}) by {} / {}, while the peak barely moves. The braking time measures how long the ringing of the mass on the trapped oil stays above v_stop, not when the rod is in position; a positioning design is better judged by the settling time (optimize --objective settling-time).",
        pct(bt[0]),
        pct(bt[1]),
        fmt_distance(best.settle_band_m),
        pct(st[0]),
        pct(st[1]),
    )))
}

/// The sensitivity's two bar charts at `point`: the braking time's changes (low and high: `tb`)
/// and the peak's (`pk`) for each parameter of `labels`, SI.
fn sensitivity_figures(
    labels: &[String],
    tb: [&[f64]; 2],
    pk: [&[f64]; 2],
    point: &str,
) -> Result<[Block; 2], ReportError> {
    let [tb, pk] = [tb, pk].map(|[lo, hi]| Bars { labels, lo, hi });
    Ok([
        sensitivity_figure("braking-time", "braking time", Dim::Time, &tb, point)?,
        sensitivity_figure("peak-pressure", "peak pressure", Dim::Pressure, &pk, point)?,
    ])
}

/// A parameter's label in the tornado charts: its change, and which side lies beyond the
/// envelope.
fn sensitivity_label(run: &SensitivityRun, dim: Dim) -> String {
    let values = run.values;
    if run.nominal == 0.0 {
        format!(
            "{} (0 → +{})",
            run.label,
            format_quantity(ZERO_VOLUME_STEP_M3, dim)
        )
    } else if values[1].is_none() {
        format!("{} −10 % (+10 % beyond the envelope)", run.label)
    } else if values[0].is_none() {
        format!("{} +10 % (−10 % beyond the envelope)", run.label)
    } else {
        format!("{} ±10 %", run.label)
    }
}

/// Section 7: the tornado charts and the table of one-at-a-time ±10 % changes.
pub(super) fn sensitivity(
    runs: &[SensitivityRun],
    best: &Metrics,
    label: &str,
    point: &str,
) -> Result<Section, ReportError> {
    let mut labels = Vec::new();
    let (mut tb_lo, mut tb_hi, mut pk_lo, mut pk_hi) = (vec![], vec![], vec![], vec![]);
    let mut rows = Vec::new();
    let mut zero_note = false;
    // The friction parameter that moves the braking time most, and by how much (relative, low
    // and high), with the settling time's change beside it.
    let mut friction: Option<(&str, [f64; 2], [f64; 2])> = None;
    for run in runs {
        let Some(s) = spec(run.name) else { continue };
        let (v, values, res) = (run.nominal, run.values, run.runs);
        zero_note |= v == 0.0;
        let d = |k: usize, f: fn(&Metrics) -> f64| res[k].map_or(f64::NAN, |m| f(&m) - f(best));
        let tb = |m: &Metrics| m.braking_time_s;
        let pk = |m: &Metrics| m.peak_pressure_pa;
        tb_lo.push(d(0, tb));
        tb_hi.push(d(1, tb));
        pk_lo.push(d(0, pk));
        pk_hi.push(d(1, pk));
        let fmtv = |x: Option<f64>| x.map_or_else(dash, |x| format_quantity(x, s.dim));
        labels.push(sensitivity_label(run, s.dim));
        if FRICTION_PARAMS.contains(&run.name) {
            let (bt, st) = (relative(&res, best, tb), relative(&res, best, settling));
            if friction.is_none_or(|f| size(bt) > size(f.1)) && size(bt).is_finite() {
                friction = Some((run.label, bt, st));
            }
        }
        let fm = |k: usize, f: fn(&Metrics) -> String| res[k].as_ref().map_or_else(dash, f);
        rows.push(vec![
            run.label.to_string(),
            format_quantity(v, s.dim),
            fmtv(values[0]),
            fmtv(values[1]),
            fm(0, |m| fmt_time(m.braking_time_s)),
            fm(1, |m| fmt_time(m.braking_time_s)),
            fm(0, |m| fmt_time(m.settling_time_s)),
            fm(1, |m| fmt_time(m.settling_time_s)),
            fm(0, |m| fmt_pressure(m.peak_pressure_pa)),
            fm(1, |m| fmt_pressure(m.peak_pressure_pa)),
        ]);
    }
    let mut blocks = vec![sensitivity_intro(label, point, best, zero_note)];
    blocks.extend(friction.and_then(|(name, bt, st)| friction_note(name, bt, st, best)));
    if !labels.is_empty() {
        blocks.extend(sensitivity_figures(
            &labels,
            [&tb_lo, &tb_hi],
            [&pk_lo, &pk_hi],
            point,
        )?);
    }
    blocks.push(sensitivity_table(rows));
    Ok(section(SECTIONS[7], blocks))
}

/// The braking-time map with its colour scale from 0 to the longer of the contour's braking
/// time and the longest cell's (a colour says how a cell compares with the contour, from a
/// standstill up), and the caption's words on where the contour `tb_level` lies.
fn braking_scale_and_note(tb_map: HeatGrid, tb_level: f64) -> (HeatGrid, String) {
    let (tb_min, tb_max) = tb_map
        .z
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let note = if tb_max < tb_level {
        format!("every cell brakes faster than t_b = {tb_level:.3} s, so there is no line.")
    } else if tb_min > tb_level {
        format!("every cell brakes slower than t_b = {tb_level:.3} s, so there is no line.")
    } else {
        format!("the line is t_b = {tb_level:.3} s.")
    };
    let map = HeatGrid {
        scale: Some((0.0, tb_max.max(tb_level))),
        ..tb_map
    };
    (map, note)
}

/// The bars of a sensitivity figure: each parameter's label and its changes for −10 % / +10 %.
struct Bars<'a> {
    labels: &'a [String],
    lo: &'a [f64],
    hi: &'a [f64],
}

/// The sensitivity figure of `what` (`sensitivity-NAME`) at `point`, in the unit that keeps the
/// largest change between 1 and 1000: no label needs an exponent.
fn sensitivity_figure(
    name: &str,
    what: &str,
    dim: Dim,
    bars: &Bars,
    point: &str,
) -> Result<Block, ReportError> {
    let Bars { labels, lo, hi } = *bars;
    let largest = lo
        .iter()
        .chain(hi.iter())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let (unit, factor) = display_unit(largest, dim);
    let scale = |v: &[f64]| v.iter().map(|x| x / factor).collect::<Vec<f64>>();
    let values: Vec<(String, f64)> = labels
        .iter()
        .zip(lo.iter().zip(hi.iter()))
        .flat_map(|(l, (a, b))| [(format!("{l}: low"), *a), (format!("{l}: high"), *b)])
        .collect();
    Ok(Block::Figure(super::Figure {
        name: format!("sensitivity-{name}"),
        caption: format!(
            "Change of the {what} at {point} for −10 % / +10 % in each parameter, in {unit}."
        ),
        svg: bar_chart_svg(
            &format!("Sensitivity of the {what}"),
            labels,
            &scale(lo),
            &scale(hi),
            &format!("change in {what} ({unit})"),
        )?,
        point: point.to_string(),
        values,
    }))
}

/// Section 5: Braking time against the spool response time (Fig. 8 style), for the design mass and
/// ±20 %.
pub(super) fn response_time_section(c: &Ctx) -> Result<Section, ReportError> {
    let Ctx {
        q,
        a,
        design,
        best,
        label,
        ..
    } = *c;
    let rt = &a.response_time;
    let series = response_time_series(rt, q.mass, &design, &best);
    let marks = vec![Series {
        label: format!(
            "{label}: t_sp = {}, t_b = {}",
            format_quantity(design.response_time_s, Dim::Time),
            fmt_time(best.braking_time_s)
        ),
        x: vec![design.response_time_s * 1e3],
        y: vec![best.braking_time_s],
        dashed: false,
        markers: true,
        colour: None,
    }];
    let panel = Panel {
        title: format!(
            "Braking time vs spool response time at opening {} (steady speed {}), {}",
            format_quantity(design.opening_m, Dim::Length),
            fmt_speed(best.steady_speed_m_s),
            curve_point(c)
        ),
        x_label: "spool response time t_sp (ms)".into(),
        y_label: "braking time (s)".into(),
        series,
        right: None,
        markers: vec![Marker {
            x: design.response_time_s * 1e3,
            label: format!(
                "chosen t_sp = {}",
                format_quantity(design.response_time_s, Dim::Time)
            ),
        }],
        hlines: vec![],
        log_x: false,
        marks,
        y_range: None,
    };
    Ok(section(
        SECTIONS[5],
        vec![figure_at(
            "response-time",
            response_time_caption(c, &rt.masses_kg, label),
            panels_svg(&[panel], 1000, 440)?,
            c.reference.clone(),
            vec![
                ("braking_time_s", best.braking_time_s),
                ("response_time_s", design.response_time_s),
            ],
        )],
    ))
}

/// The response-time figure's curves, one per mass; the design mass's passes through the design.
fn response_time_series(
    rt: &ResponseTimeStudy,
    mass_kg: f64,
    design: &Design,
    best: &Metrics,
) -> Vec<Series> {
    rt.masses_kg
        .iter()
        .zip(&rt.metrics)
        .map(|(m, runs)| {
            let mut pts: Vec<(f64, f64)> = rt
                .response_times_s
                .iter()
                .zip(runs)
                .map(|(t, r)| (t * 1e3, r.map_or(f64::NAN, |m| m.braking_time_s)))
                .collect();
            let design_mass = (m - mass_kg).abs() <= 1e-12;
            if design_mass {
                // the chosen design is a run of this curve too: on a stretch where t_b jumps by
                // an oscillation period between samples, the curve passes through it
                pts.push((design.response_time_s * 1e3, best.braking_time_s));
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            }
            Series {
                label: format!("m = {}", format_quantity(*m, Dim::Mass)),
                x: pts.iter().map(|p| p.0).collect(),
                y: pts.iter().map(|p| p.1).collect(),
                dashed: !design_mass,
                markers: false,
                colour: None,
            }
        })
        .collect()
}

/// The caption of the response-time figure: where its curves are and for which masses.
fn response_time_caption(c: &Ctx, masses_kg: &[f64], label: &str) -> String {
    let masses: Vec<String> = masses_kg
        .iter()
        .map(|m| format_quantity(*m, Dim::Mass))
        .collect();
    format!(
        "Braking time against the spool response time (paper Fig. 8 style) at the {label} opening and throttles, {}, for {} ({}); the chosen point is marked (at {}).",
        curve_point(c),
        if masses_kg.len() > 1 && c.robust.envelope.masses.range().0 < c.robust.envelope.masses.range().1 {
            "the envelope's lightest, middle and heaviest mass"
        } else {
            "the design mass and ±20 %"
        },
        masses.join(", "),
        c.reference
    )
}
