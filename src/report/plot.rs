//! SVG plots for the advisor report.
//!
//! This module draws three kinds of figures and returns each as an SVG
//! document in a `String` (it never touches the file system):
//!
//! * [`panels_svg`]: one or more line-plot panels stacked vertically (e.g.
//!   pressure, velocity and position against time). Each panel has a left
//!   y axis, an optional secondary right y axis, vertical marker lines
//!   (events such as "valve closes") and horizontal reference lines (limits
//!   such as "pmax").
//! * [`heatmap_svg`]: a parameter map, one coloured cell per (x, y) pair, the
//!   value printed in each cell, a colour bar, and optionally the iso-line of
//!   one value (e.g. the pressure limit).
//! * [`bar_chart_svg`]: a horizontal tornado chart of sensitivities.
//!
//! Conventions:
//! * Values are plotted as given: the caller converts to display units and
//!   puts the unit in the axis label, e.g. `"pressure (MPa)"`.
//! * Non-finite values (NaN, ±inf) are never plotted: a line series is broken
//!   into separate pieces at such points; on a log x axis, x ≤ 0 is treated the
//!   same way. Empty series (or series with no finite point) are skipped and
//!   get no legend entry. A panel with nothing to draw is
//!   [`PlotError::Empty`]; x/y (or z) arrays of different lengths are
//!   [`PlotError::Invalid`].
//! * Axis ranges come from the data (plus marker / reference-line positions)
//!   with a small margin; constant data gets a non-zero range.
//! * Colours come from a fixed palette of 8; within a panel every series
//!   (left and right axis together) gets the next colour (series 9-16 reuse
//!   the colours with the opposite solid/dashed style). Right-axis series are
//!   marked "(right axis)" in the legend.
//! * Legend: inside the plot, in the corner where it hides no data; when every
//!   corner would hide data it is drawn in rows above the plot instead.
//! * Markers (vertical) and hlines (horizontal) are dashed grey; marker labels
//!   sit at the top of the plot (staggered when they would overlap), hline
//!   labels at the right end above the line.
//! * Text is emitted as SVG `<text>` elements (sans-serif); plotters is used
//!   without its `ttf` feature, so text widths are only estimated for layout.
//! * No function panics on any input; as a last resort, a panic inside
//!   plotters is caught and reported as [`PlotError::Draw`].

use std::panic::{catch_unwind, AssertUnwindSafe};

use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Errors of this module.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (or plotters panicked).
    #[error("plot: {0}")]
    Draw(String),
    /// Nothing to draw: the argument names what was empty.
    #[error("plot: no data for {0}")]
    Empty(String),
    /// Inconsistent input, e.g. x and y of different lengths, or a size too small to draw.
    #[error("plot: invalid input: {0}")]
    Invalid(String),
}

/// One line (optionally with point markers) of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Draw the line dashed.
    pub dashed: bool,
    /// Draw a small circle at every point.
    pub markers: bool,
}

/// A labelled reference line: vertical at `x` in [`Panel::markers`], horizontal at
/// y = `x` in [`Panel::hlines`].
#[derive(Clone, Debug)]
pub struct Marker {
    pub x: f64,
    pub label: String,
}

/// One line-plot panel.
#[derive(Clone, Debug)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Series on the left axis.
    pub series: Vec<Series>,
    /// Optional secondary y axis: (axis label, series).
    pub right: Option<(String, Vec<Series>)>,
    /// Vertical lines (dashed grey, label near the top).
    pub markers: Vec<Marker>,
    /// Horizontal reference lines on the left axis; `x` holds the y value.
    pub hlines: Vec<Marker>,
    /// Logarithmic x axis (points with x ≤ 0 are skipped).
    pub log_x: bool,
}

impl Panel {
    /// A panel with left-axis series only: no right axis, markers, reference lines or log axis
    /// (set those fields with struct-update syntax where needed).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            right: None,
            markers: vec![],
            hlines: vec![],
            log_x: false,
        }
    }
}

/// Data of a heat map. `z[iy][ix]` is the value at (`x[ix]`, `y[iy]`); NaN is
/// "missing" (grey cell, printed as "–"). The x and y values label the cell
/// columns/rows and need not be uniform (cells are equal-sized categories);
/// the first y value is the bottom row.
#[derive(Clone, Debug)]
pub struct Grid {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Label of the colour bar, e.g. "peak pressure (MPa)".
    pub value_label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<Vec<f64>>,
    /// Formats a z value for the cells and the colour bar.
    pub value_format: fn(f64) -> String,
    /// Draw the iso-line z = level (linear interpolation between cell centres) and label it.
    pub contour: Option<(f64, String)>,
}

// ---------------------------------------------------------------------------
// shared style

const FONT: &str = "sans-serif";
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),  // blue
    RGBColor(214, 39, 40),   // red
    RGBColor(44, 160, 44),   // green
    RGBColor(255, 127, 14),  // orange
    RGBColor(148, 103, 189), // purple
    RGBColor(140, 86, 75),   // brown
    RGBColor(227, 119, 194), // pink
    RGBColor(23, 190, 207),  // cyan
];
const GREY_REF: RGBColor = RGBColor(110, 110, 110);
const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
const GRID_BOLD: RGBColor = RGBColor(212, 212, 212);
const MISSING: RGBColor = RGBColor(205, 205, 205);
const TEXT: RGBColor = RGBColor(30, 30, 30);

const TITLE_SIZE: f64 = 20.0;
const DESC_SIZE: f64 = 16.0;
const LABEL_SIZE: f64 = 14.0;

/// Rough pixel width of `text` drawn with plotters font size `size`
/// (the SVG backend writes font-size = size / 1.24; sans-serif averages ~0.55 em).
fn text_w(text: &str, size: f64) -> i32 {
    (text.chars().count() as f64 * size / 1.24 * 0.56).ceil() as i32
}

fn de<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

fn guarded<T>(f: impl FnOnce() -> Result<T, PlotError>) -> Result<T, PlotError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic in plotting library".into());
            Err(PlotError::Draw(msg))
        }
    }
}

fn check_size(w: u32, h: u32, min_w: u32, min_h: u32) -> Result<(), PlotError> {
    if w < min_w || h < min_h {
        return Err(PlotError::Invalid(format!(
            "size {w}x{h} too small (at least {min_w}x{min_h})"
        )));
    }
    if w > 20_000 || h > 200_000 {
        return Err(PlotError::Invalid(format!("size {w}x{h} too large")));
    }
    Ok(())
}

/// Compact number for tick labels: up to 4 significant digits, no trailing
/// zeros, scientific notation for very large or small magnitudes.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a < 1e-12 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.3e}");
        // trim mantissa zeros: 2.500e6 -> 2.5e6
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        return s;
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 8) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Whether plotters can compute ticks for this axis range (it loops forever on
/// ranges that underflow, e.g. spans near 1e-320, so stay well inside f64).
fn range_ok((lo, hi): (f64, f64), log: bool) -> bool {
    let span = hi - lo;
    if log {
        lo > 0.0 && lo.log10() > -250.0 && hi.log10() < 250.0 && hi > lo
    } else {
        lo.abs().max(hi.abs()) < 1e250 && span > 1e-250 && span > 1e-10 * lo.abs().max(hi.abs())
    }
}

fn checked(r: (f64, f64), log: bool, what: &str) -> Result<(f64, f64), PlotError> {
    if range_ok(r, log) {
        Ok(r)
    } else {
        Err(PlotError::Invalid(format!(
            "{what}: data range {:e} .. {:e} cannot be plotted",
            r.0, r.1
        )))
    }
}

/// Range of finite values with a relative margin; never of zero width.
fn padded_range(vals: impl Iterator<Item = f64>, margin: f64, log: bool) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in vals {
        if !v.is_finite() || (log && v <= 0.0) {
            continue;
        }
        let v = if log { v.log10() } else { v };
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return None;
    }
    let span = hi - lo;
    let (lo, hi) = if !span.is_finite() {
        return None;
    } else if span <= 1e-9 * lo.abs().max(hi.abs()) {
        let pad = if log {
            0.5
        } else if lo.abs() > 0.0 {
            lo.abs() * 0.1
        } else {
            1.0
        };
        (lo - pad, hi + pad)
    } else {
        (lo - span * margin, hi + span * margin)
    };
    if log {
        Some((10f64.powf(lo), 10f64.powf(hi)))
    } else if lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() {
        Some((lo, hi))
    } else {
        None
    }
}

// ---------------------------------------------------------------------------
// line panels

struct Prepared<'a> {
    series: &'a Series,
    color: RGBColor,
    dashed: bool,
    right: bool,
    segs: Vec<Vec<(f64, f64)>>,
}

fn prepare<'a>(panel: &'a Panel) -> Result<Vec<Prepared<'a>>, PlotError> {
    let left = panel.series.iter().map(|s| (s, false));
    let right = panel
        .right
        .iter()
        .flat_map(|(_, v)| v.iter())
        .map(|s| (s, true));
    let mut out = Vec::new();
    for (s, is_right) in left.chain(right) {
        if s.x.len() != s.y.len() {
            return Err(PlotError::Invalid(format!(
                "series '{}' in panel '{}': x has {} values, y has {}",
                s.label,
                panel.title,
                s.x.len(),
                s.y.len()
            )));
        }
        let mut segs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut cur = Vec::new();
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() && (!panel.log_x || x > 0.0) {
                cur.push((x, y));
            } else if !cur.is_empty() {
                segs.push(std::mem::take(&mut cur));
            }
        }
        if !cur.is_empty() {
            segs.push(cur);
        }
        if segs.is_empty() {
            continue;
        }
        let color = PALETTE[out.len() % PALETTE.len()];
        // after the palette is used up, colours repeat with the other line style
        let dashed = s.dashed ^ ((out.len() / PALETTE.len()) % 2 == 1);
        out.push(Prepared {
            series: s,
            color,
            dashed,
            right: is_right,
            segs,
        });
    }
    Ok(out)
}

/// Draw `panels` stacked vertically into one SVG of `width` x
/// (`panels.len()` * `height_per_panel`) pixels. All panels share the style;
/// each has its own axes and legend (placed in the corner of the plot that
/// covers the fewest data points).
pub fn panels_svg(
    panels: &[Panel],
    width: u32,
    height_per_panel: u32,
) -> Result<String, PlotError> {
    if panels.is_empty() {
        return Err(PlotError::Empty("panels (none given)".into()));
    }
    check_size(width, height_per_panel, 250, 150)?;
    let total_h = (panels.len() as u64) * height_per_panel as u64;
    if total_h > 200_000 {
        return Err(PlotError::Invalid(format!(
            "total height {total_h} too large"
        )));
    }
    let prepared: Vec<Vec<Prepared>> = panels.iter().map(prepare).collect::<Result<_, _>>()?;
    for (p, pr) in panels.iter().zip(&prepared) {
        if pr.is_empty() {
            let name = if p.title.is_empty() {
                "untitled panel".to_string()
            } else {
                format!("panel '{}'", p.title)
            };
            return Err(PlotError::Empty(name));
        }
    }
    guarded(|| {
        let mut buf = String::new();
        {
            let root =
                SVGBackend::with_string(&mut buf, (width, total_h as u32)).into_drawing_area();
            root.fill(&WHITE).map_err(de)?;
            let areas = root.split_evenly((panels.len(), 1));
            for ((panel, pr), area) in panels.iter().zip(&prepared).zip(&areas) {
                draw_panel(area, panel, pr)?;
            }
            root.present().map_err(de)?;
        }
        Ok(buf)
    })
}

fn draw_panel(
    area: &DrawingArea<SVGBackend, Shift>,
    panel: &Panel,
    pr: &[Prepared],
) -> Result<(), PlotError> {
    let log = panel.log_x;
    let xs = pr
        .iter()
        .flat_map(|p| p.segs.iter().flatten().map(|q| q.0))
        .chain(panel.markers.iter().map(|m| m.x));
    let (x0, x1) =
        padded_range(xs, 0.02, log).ok_or_else(|| PlotError::Empty(panel.title.clone()))?;
    let yl_vals = pr
        .iter()
        .filter(|p| !p.right)
        .flat_map(|p| p.segs.iter().flatten().map(|q| q.1))
        .chain(panel.hlines.iter().map(|m| m.x));
    let yr_vals = pr
        .iter()
        .filter(|p| p.right)
        .flat_map(|p| p.segs.iter().flatten().map(|q| q.1));
    let yr = padded_range(yr_vals, 0.06, false);
    let yl = padded_range(yl_vals, 0.06, false)
        .or(yr)
        .unwrap_or((0.0, 1.0));
    let what = format!("panel '{}'", panel.title);
    let (x0, x1) = checked((x0, x1), log, &what)?;
    let yl = checked(yl, false, &what)?;
    let yr = yr.map(|r| checked(r, false, &what)).transpose()?;
    let (w, h) = area.dim_in_pixel();
    let has_right = yr.is_some();
    let pw = w as i32 - 10 - if has_right { 10 + 78 } else { 25 } - 78;
    let ph = h as i32 - 20 - title_h(panel) - 48;
    let place = choose_legend(panel, pr, (x0, x1), yl, yr, pw, ph);
    let yr = yr.map(|r| (r, panel.right.as_ref().map(|r| r.0.as_str()).unwrap_or("")));
    if log {
        draw_panel_x(area, panel, pr, (x0..x1).log_scale(), yl, yr, place)
    } else {
        draw_panel_x(area, panel, pr, x0..x1, yl, yr, place)
    }
}

fn title_h(panel: &Panel) -> i32 {
    if panel.title.is_empty() {
        0
    } else {
        30
    }
}

fn legend_label(p: &Prepared) -> String {
    if p.right {
        format!("{} (right axis)", p.series.label)
    } else {
        p.series.label.clone()
    }
}

/// Estimated pixel size of plotters' series-label box.
fn legend_size(pr: &[Prepared]) -> (i32, i32) {
    let max_label = pr
        .iter()
        .map(|p| text_w(&legend_label(p), LABEL_SIZE))
        .max()
        .unwrap_or(0);
    (max_label + 30 + 16 + 10, pr.len() as i32 * 19 + 18)
}

/// The corner of the plotting area where the legend hides no data (and the
/// fewest reference lines / labels), or `None` when every corner hides data:
/// then the legend goes above the plot.
fn choose_legend(
    panel: &Panel,
    pr: &[Prepared],
    (x0, x1): (f64, f64),
    yl: (f64, f64),
    yr: Option<(f64, f64)>,
    pw: i32,
    ph: i32,
) -> Option<SeriesLabelPosition> {
    if pw <= 40 || ph <= 40 {
        return None;
    }
    let (lw, lh) = legend_size(pr);
    let (bw, bh) = ((lw + 8) as f64 / pw as f64, (lh + 8) as f64 / ph as f64);
    if bw > 0.6 || bh > 0.8 {
        return None;
    }
    let log = panel.log_x;
    let fx = |x: f64| {
        if log {
            (x.log10() - x0.log10()) / (x1.log10() - x0.log10())
        } else {
            (x - x0) / (x1 - x0)
        }
    };
    let fy = |y: f64, (a, b): (f64, f64)| (y - a) / (b - a);
    // corners: (u0, u1, v0, v1), v upwards
    let boxes = [
        (
            SeriesLabelPosition::UpperRight,
            1.0 - bw,
            1.0,
            1.0 - bh,
            1.0,
        ),
        (SeriesLabelPosition::UpperLeft, 0.0, bw, 1.0 - bh, 1.0),
        (SeriesLabelPosition::LowerRight, 1.0 - bw, 1.0, 0.0, bh),
        (SeriesLabelPosition::LowerLeft, 0.0, bw, 0.0, bh),
    ];
    let mut data_hits = [0usize; 4];
    let mut ref_hits = [0usize; 4];
    let hit = |u: f64, v: f64, counts: &mut [usize; 4]| {
        for (k, b) in boxes.iter().enumerate() {
            if u >= b.1 && u <= b.2 && v >= b.3 && v <= b.4 {
                counts[k] += 1;
            }
        }
    };
    for p in pr {
        let yrng = if p.right { yr.unwrap_or(yl) } else { yl };
        for seg in &p.segs {
            let mut prev: Option<(f64, f64)> = None;
            for q in seg {
                let cur = (fx(q.0), fy(q.1, yrng));
                if let Some(a) = prev {
                    // sample the line between points
                    let n = (((cur.0 - a.0).abs() + (cur.1 - a.1).abs()) / 0.004)
                        .ceil()
                        .clamp(1.0, 200.0) as usize;
                    for k in 1..n {
                        let t = k as f64 / n as f64;
                        hit(
                            a.0 + t * (cur.0 - a.0),
                            a.1 + t * (cur.1 - a.1),
                            &mut data_hits,
                        );
                    }
                }
                hit(cur.0, cur.1, &mut data_hits);
                prev = Some(cur);
            }
        }
    }
    for m in &panel.markers {
        if !m.x.is_finite() || (log && m.x <= 0.0) {
            continue;
        }
        let u = fx(m.x);
        for k in 0..=50 {
            hit(u, k as f64 / 50.0, &mut ref_hits);
        }
        if !m.label.is_empty() {
            let uw = (text_w(&m.label, LABEL_SIZE - 1.0) + 10) as f64 / pw as f64;
            for k in 0..=10 {
                hit(
                    u + uw * k as f64 / 10.0,
                    1.0 - 10.0 / ph as f64,
                    &mut data_hits,
                );
            }
        }
    }
    for hl in &panel.hlines {
        if !hl.x.is_finite() {
            continue;
        }
        let v = fy(hl.x, yl);
        for k in 0..=50 {
            hit(k as f64 / 50.0, v, &mut ref_hits);
        }
        if !hl.label.is_empty() {
            let uw = (text_w(&hl.label, LABEL_SIZE - 1.0) + 10) as f64 / pw as f64;
            for k in 0..=10 {
                hit(
                    1.0 - uw * k as f64 / 10.0,
                    v + 9.0 / ph as f64,
                    &mut data_hits,
                );
            }
        }
    }
    (0..4)
        .filter(|&k| data_hits[k] == 0)
        .min_by_key(|&k| ref_hits[k])
        .map(|k| boxes[k].0.clone())
}

fn draw_panel_x<XR>(
    area: &DrawingArea<SVGBackend, Shift>,
    panel: &Panel,
    pr: &[Prepared],
    xr: XR,
    yl: (f64, f64),
    yr: Option<((f64, f64), &str)>,
    place: Option<SeriesLabelPosition>,
) -> Result<(), PlotError>
where
    XR: AsRangedCoord<Value = f64> + Clone,
    XR::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let has_right = yr.is_some();
    let ((r0, r1), right_label) = yr.unwrap_or(((0.0, 1.0), ""));
    let (aw, _) = area.dim_in_pixel();
    let aw = aw as i32;
    if !panel.title.is_empty() {
        txt(
            area,
            &panel.title,
            (aw / 2, 8),
            TITLE_SIZE,
            TEXT,
            HPos::Center,
            VPos::Top,
        )?;
    }
    let mut top = 10 + title_h(panel);
    if place.is_none() {
        // legend above the plot, in rows centred on the panel
        let items: Vec<(String, &Prepared)> = pr.iter().map(|p| (legend_label(p), p)).collect();
        let item_w = |s: &str| 27 + text_w(s, LABEL_SIZE) + 18;
        let mut rows: Vec<Vec<usize>> = vec![vec![]];
        let mut row_w = 0;
        for (i, (s, _)) in items.iter().enumerate() {
            let iw = item_w(s);
            if row_w + iw > aw - 40 && !rows.last().is_some_and(|r| r.is_empty()) {
                rows.push(vec![]);
                row_w = 0;
            }
            row_w += iw;
            if let Some(r) = rows.last_mut() {
                r.push(i);
            }
        }
        for (r, row) in rows.iter().enumerate() {
            let total: i32 = row.iter().map(|&i| item_w(&items[i].0)).sum::<i32>() - 18;
            let mut x = (aw - total) / 2;
            let y = top + 10 + r as i32 * 20;
            for &i in row {
                let (label, p) = &items[i];
                let st = ShapeStyle::from(&p.color).stroke_width(2);
                if p.dashed {
                    area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], st))
                        .map_err(de)?;
                    area.draw(&PathElement::new(vec![(x + 13, y), (x + 21, y)], st))
                        .map_err(de)?;
                } else {
                    area.draw(&PathElement::new(vec![(x, y), (x + 21, y)], st))
                        .map_err(de)?;
                }
                if p.series.markers {
                    area.draw(&Circle::new((x + 10, y), 3, p.color.filled()))
                        .map_err(de)?;
                }
                txt(
                    area,
                    label,
                    (x + 27, y),
                    LABEL_SIZE,
                    TEXT,
                    HPos::Left,
                    VPos::Center,
                )?;
                x += item_w(label);
            }
        }
        top += rows.len() as i32 * 20 + 6;
    }
    let mut cb = ChartBuilder::on(area);
    cb.margin(10)
        .margin_top(top.max(10) as u32)
        .margin_right(if has_right { 10 } else { 25 });
    cb.x_label_area_size(48).y_label_area_size(78);
    if has_right {
        cb.right_y_label_area_size(78);
    }
    let mut chart = cb
        .build_cartesian_2d(xr.clone(), yl.0..yl.1)
        .map_err(de)?
        .set_secondary_coord(xr, r0..r1);

    let fmt = |v: &f64| fmt_num(*v);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&fmt)
        .y_label_formatter(&fmt)
        .x_labels(8)
        .y_labels(7)
        .label_style((FONT, LABEL_SIZE).into_font().color(&TEXT))
        .axis_desc_style((FONT, DESC_SIZE).into_font().color(&TEXT))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .axis_style(RGBColor(80, 80, 80))
        .draw()
        .map_err(de)?;
    if has_right {
        chart
            .configure_secondary_axes()
            .y_desc(right_label)
            .y_label_formatter(&fmt)
            .y_labels(7)
            .label_style((FONT, LABEL_SIZE).into_font().color(&TEXT))
            .axis_desc_style((FONT, DESC_SIZE).into_font().color(&TEXT))
            .axis_style(RGBColor(80, 80, 80))
            .draw()
            .map_err(de)?;
    }

    // Pixel extent of the plotting area (absolute backend coordinates).
    let (px_r, py_r) = chart.plotting_area().get_pixel_range();
    let x_vis = chart.x_range();
    let in_x = |x: f64| {
        x.is_finite() && x >= x_vis.start.min(x_vis.end) && x <= x_vis.start.max(x_vis.end)
    };

    // Reference lines first, so data is drawn over them.
    let ref_style = ShapeStyle::from(&GREY_REF).stroke_width(1);
    let label_font = (FONT, LABEL_SIZE - 1.0)
        .into_font()
        .color(&RGBColor(70, 70, 70));
    let mut occupied: Vec<(i32, i32, i32, i32)> = Vec::new(); // label boxes, for legend placement
    for h in &panel.hlines {
        if !h.x.is_finite() {
            continue;
        }
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(x_vis.start, h.x), (x_vis.end, h.x)],
                6,
                4,
                ref_style,
            )))
            .map_err(de)?;
        if !h.label.is_empty() {
            let (_, py) = chart.backend_coord(&(x_vis.start, h.x));
            let w = text_w(&h.label, LABEL_SIZE - 1.0);
            let x = px_r.end - 6;
            let style = label_font.clone().pos(Pos::new(HPos::Right, VPos::Bottom));
            let bg = area_rel(area, (x - w - 3, py - 17));
            area.draw(&Rectangle::new(
                [bg, (bg.0 + w + 6, bg.1 + 15)],
                WHITE.mix(0.8).filled(),
            ))
            .map_err(de)?;
            area.draw(&Text::new(
                h.label.clone(),
                area_rel(area, (x, py - 2)),
                style,
            ))
            .map_err(de)?;
            occupied.push((x - w, py - 18, x, py));
        }
    }
    let mut markers: Vec<&Marker> = panel.markers.iter().filter(|m| in_x(m.x)).collect();
    markers.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut row_end: Vec<i32> = Vec::new(); // right end (px) of the last label in each row
    for m in markers {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(m.x, yl.0), (m.x, yl.1)],
                6,
                4,
                ref_style,
            )))
            .map_err(de)?;
        if m.label.is_empty() {
            continue;
        }
        let (px, _) = chart.backend_coord(&(m.x, yl.1));
        let w = text_w(&m.label, LABEL_SIZE - 1.0);
        // Place right of the line, or left of it when it would leave the plot.
        let (tx, anchor, x_lo, x_hi) = if px + 4 + w <= px_r.end {
            (px + 4, HPos::Left, px + 4, px + 4 + w)
        } else {
            (px - 4, HPos::Right, px - 4 - w, px - 4)
        };
        let row = row_end
            .iter()
            .position(|&e| e + 6 < x_lo)
            .unwrap_or(row_end.len());
        if row == row_end.len() {
            row_end.push(x_hi);
        } else {
            row_end[row] = x_hi;
        }
        let ty = py_r.start + 4 + row as i32 * 16;
        let style = label_font.clone().pos(Pos::new(anchor, VPos::Top));
        let bg = area_rel(area, (x_lo - 2, ty - 1));
        area.draw(&Rectangle::new(
            [bg, (bg.0 + w + 4, bg.1 + 15)],
            WHITE.mix(0.8).filled(),
        ))
        .map_err(de)?;
        area.draw(&Text::new(m.label.clone(), area_rel(area, (tx, ty)), style))
            .map_err(de)?;
        occupied.push((x_lo, ty, x_hi, ty + 16));
    }

    // Data.
    let mut all_px: Vec<(i32, i32)> = Vec::new();
    for p in pr {
        let style = ShapeStyle::from(&p.color).stroke_width(2);
        let label = legend_label(p);
        let mut first = true;
        for seg in &p.segs {
            for q in seg {
                all_px.push(if p.right {
                    chart.borrow_secondary().backend_coord(q)
                } else {
                    chart.backend_coord(q)
                });
            }
            let pts = seg.clone();
            let anno = match (p.dashed, p.right) {
                (true, false) => chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)),
                (true, true) => {
                    chart.draw_secondary_series(DashedLineSeries::new(pts, 8, 5, style))
                }
                (false, false) => chart.draw_series(LineSeries::new(pts, style)),
                (false, true) => chart.draw_secondary_series(LineSeries::new(pts, style)),
            }
            .map_err(de)?;
            if first {
                let (dashed, markers, c) = (p.dashed, p.series.markers, p.color);
                anno.label(label.clone()).legend(move |(x, y)| {
                    // one concrete element type for all variants (unused parts invisible)
                    let st = ShapeStyle::from(&c).stroke_width(2);
                    let gap = if dashed {
                        c.mix(0.0).stroke_width(2)
                    } else {
                        st
                    };
                    let dot = if markers {
                        c.filled()
                    } else {
                        c.mix(0.0).filled()
                    };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (8, 0)], st)
                        + PathElement::new(vec![(8, 0), (13, 0)], gap)
                        + PathElement::new(vec![(13, 0), (21, 0)], st)
                        + Circle::new((10, 0), 3, dot)
                });
                first = false;
            }
            if p.series.markers || seg.len() == 1 {
                let circles = seg.iter().map(|&q| Circle::new(q, 3, style.filled()));
                if p.right {
                    chart.draw_secondary_series(circles).map_err(de)?;
                } else {
                    chart.draw_series(circles).map_err(de)?;
                }
            }
        }
    }

    if let Some(pos) = place {
        chart
            .configure_series_labels()
            .position(pos)
            .margin(8)
            .legend_area_size(30)
            .label_font((FONT, LABEL_SIZE).into_font().color(&TEXT))
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(150, 150, 150))
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

/// Convert an absolute backend coordinate to one relative to `area`.
fn area_rel(area: &DrawingArea<SVGBackend, Shift>, (x, y): (i32, i32)) -> (i32, i32) {
    let (xr, yr) = area.get_pixel_range();
    (x - xr.start, y - yr.start)
}

// ---------------------------------------------------------------------------
// heat map

/// Viridis colour map, t in [0, 1].
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (72, 40, 120),
        (62, 73, 137),
        (49, 104, 142),
        (38, 130, 142),
        (31, 158, 137),
        (53, 183, 121),
        (110, 206, 88),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let u = f - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| {
        (p as f64 + (q as f64 - p as f64) * u)
            .round()
            .clamp(0.0, 255.0) as u8
    };
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn text_on(c: RGBColor) -> RGBColor {
    let lum = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
    if lum > 140.0 {
        RGBColor(0, 0, 0)
    } else {
        WHITE
    }
}

fn txt(
    area: &DrawingArea<SVGBackend, Shift>,
    s: &str,
    at: (i32, i32),
    size: f64,
    c: RGBColor,
    h: HPos,
    v: VPos,
) -> Result<(), PlotError> {
    let style = (FONT, size).into_font().color(&c).pos(Pos::new(h, v));
    area.draw(&Text::new(s.to_string(), at, style)).map_err(de)
}

fn txt_rot(
    area: &DrawingArea<SVGBackend, Shift>,
    s: &str,
    at: (i32, i32),
    size: f64,
    c: RGBColor,
) -> Result<(), PlotError> {
    let style = (FONT, size)
        .into_font()
        .transform(FontTransform::Rotate270)
        .color(&c)
        .pos(Pos::new(HPos::Center, VPos::Top));
    area.draw(&Text::new(s.to_string(), at, style)).map_err(de)
}

/// Segments of the iso-line z = level on the cell-centre grid (index coordinates:
/// cell (ix, iy) has its centre at (ix, iy)). Squares with a missing corner are skipped.
fn contour_segments(z: &[Vec<f64>], level: f64) -> Vec<((f64, f64), (f64, f64))> {
    let mut out = Vec::new();
    let ny = z.len();
    if ny < 2 || !level.is_finite() {
        return out;
    }
    let nx = z[0].len();
    for j in 0..ny - 1 {
        for i in 0..nx.saturating_sub(1) {
            let c = [z[j][i], z[j][i + 1], z[j + 1][i + 1], z[j + 1][i]]; // bl, br, tr, tl
            if c.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let p = [
                (i as f64, j as f64),
                (i as f64 + 1.0, j as f64),
                (i as f64 + 1.0, j as f64 + 1.0),
                (i as f64, j as f64 + 1.0),
            ];
            let above: Vec<bool> = c.iter().map(|&v| v >= level).collect();
            // crossings on edges 0:bl-br 1:br-tr 2:tr-tl 3:tl-bl
            let mut cross: Vec<(usize, (f64, f64))> = Vec::new();
            for e in 0..4 {
                let (a, b) = (e, (e + 1) % 4);
                if above[a] != above[b] {
                    let t = ((level - c[a]) / (c[b] - c[a])).clamp(0.0, 1.0);
                    let t = if t.is_finite() { t } else { 0.5 };
                    cross.push((
                        e,
                        (
                            p[a].0 + t * (p[b].0 - p[a].0),
                            p[a].1 + t * (p[b].1 - p[a].1),
                        ),
                    ));
                }
            }
            match cross.len() {
                2 => out.push((cross[0].1, cross[1].1)),
                4 => {
                    // saddle: decide by the centre value
                    let centre_above = (c.iter().sum::<f64>() / 4.0) >= level;
                    if centre_above == above[0] {
                        // bl's region connects through the centre: pair edges 0-1 and 2-3
                        out.push((cross[0].1, cross[1].1));
                        out.push((cross[2].1, cross[3].1));
                    } else {
                        out.push((cross[0].1, cross[3].1));
                        out.push((cross[1].1, cross[2].1));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

/// Draw a heat map of `grid` as an SVG of `width` x `height` pixels: one cell per
/// (x, y) value pair coloured by z (viridis, colour bar on the right), the value
/// printed in each cell with `value_format` (dark text on light cells, white on
/// dark), missing values grey with "–", and the optional contour line.
pub fn heatmap_svg(grid: &Grid, width: u32, height: u32) -> Result<String, PlotError> {
    let (nx, ny) = (grid.x.len(), grid.y.len());
    if nx == 0 || ny == 0 {
        return Err(PlotError::Empty(format!(
            "heat map '{}' (empty x or y)",
            grid.title
        )));
    }
    if grid.z.len() != ny {
        return Err(PlotError::Invalid(format!(
            "heat map '{}': z has {} rows, y has {} values",
            grid.title,
            grid.z.len(),
            ny
        )));
    }
    if let Some((iy, row)) = grid.z.iter().enumerate().find(|(_, r)| r.len() != nx) {
        return Err(PlotError::Invalid(format!(
            "heat map '{}': z row {} has {} values, x has {}",
            grid.title,
            iy,
            row.len(),
            nx
        )));
    }
    check_size(width, height, 250, 200)?;
    guarded(|| heatmap_inner(grid, width, height))
}

fn heatmap_inner(grid: &Grid, width: u32, height: u32) -> Result<String, PlotError> {
    let (nx, ny) = (grid.x.len(), grid.y.len());
    let fmt = grid.value_format;
    let zr = padded_range(grid.z.iter().flatten().copied(), 0.0, false);
    let (zmin, zmax) = zr.unwrap_or((0.0, 1.0));
    let norm = |v: f64| (v - zmin) / (zmax - zmin);

    let xl: Vec<String> = grid.x.iter().map(|&v| fmt_num(v)).collect();
    let yl: Vec<String> = grid.y.iter().map(|&v| fmt_num(v)).collect();
    let (w, h) = (width as i32, height as i32);

    // colour-bar tick labels
    let nticks = 5;
    let ticks: Vec<(f64, String)> = if zr.is_some() {
        (0..nticks)
            .map(|k| zmin + (zmax - zmin) * k as f64 / (nticks - 1) as f64)
            .map(|v| (v, fmt(v)))
            .collect()
    } else {
        Vec::new()
    };
    let contour_label = grid
        .contour
        .as_ref()
        .filter(|c| c.0.is_finite())
        .map(|(l, s)| (*l, s.clone()));
    let cb_label_w = ticks
        .iter()
        .map(|t| text_w(&t.1, LABEL_SIZE))
        .chain(contour_label.iter().map(|c| text_w(&c.1, LABEL_SIZE)))
        .max()
        .unwrap_or(0);

    let top = if grid.title.is_empty() { 15 } else { 45 };
    let bottom = h - 62;
    let y_tick_w = yl.iter().map(|s| text_w(s, LABEL_SIZE)).max().unwrap_or(0);
    let left = 15 + 22 + y_tick_w + 10;
    let cb_x0 = w - (15 + 22 + cb_label_w + 10 + 18);
    let right = cb_x0 - 22;
    if right - left < 40 || bottom - top < 40 {
        return Err(PlotError::Invalid(format!(
            "heat map size {width}x{height} too small for the labels"
        )));
    }
    let cw = (right - left) as f64 / nx as f64;
    let ch = (bottom - top) as f64 / ny as f64;
    // index coords -> pixel; cell (i, j) has centre (i, j); row 0 at the bottom
    let px = |i: f64| left as f64 + (i + 0.5) * cw;
    let py = |j: f64| bottom as f64 - (j + 0.5) * ch;
    let pt = |i: f64, j: f64| (px(i).round() as i32, py(j).round() as i32);

    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        if !grid.title.is_empty() {
            txt(
                &root,
                &grid.title,
                (w / 2, 12),
                TITLE_SIZE,
                TEXT,
                HPos::Center,
                VPos::Top,
            )?;
        }

        // cells
        let max_chars = grid
            .z
            .iter()
            .flatten()
            .map(|&v| {
                if v.is_finite() {
                    fmt(v).chars().count()
                } else {
                    1
                }
            })
            .max()
            .unwrap_or(1)
            .max(1);
        let size = (ch * 0.42)
            .min(cw / (max_chars as f64 * 0.56 / 1.24) * 0.85)
            .clamp(7.0, 18.0);
        for (j, row) in grid.z.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let x0 = (left as f64 + i as f64 * cw).round() as i32;
                let x1 = (left as f64 + (i + 1) as f64 * cw).round() as i32;
                let y1 = (bottom as f64 - j as f64 * ch).round() as i32;
                let y0 = (bottom as f64 - (j + 1) as f64 * ch).round() as i32;
                let (fill, label) = if v.is_finite() {
                    (viridis(norm(v)), fmt(v))
                } else {
                    (MISSING, "–".to_string())
                };
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))
                    .map_err(de)?;
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.stroke_width(1)))
                    .map_err(de)?;
                txt(
                    &root,
                    &label,
                    ((x0 + x1) / 2, (y0 + y1) / 2),
                    size,
                    text_on(fill),
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }
        root.draw(&Rectangle::new(
            [(left, top), (right, bottom)],
            RGBColor(80, 80, 80).stroke_width(1),
        ))
        .map_err(de)?;

        // axes: tick labels at cell centres (thinned when they would overlap)
        let axis = RGBColor(80, 80, 80);
        let xw = xl.iter().map(|s| text_w(s, LABEL_SIZE)).max().unwrap_or(1) + 8;
        let xstep = ((xw as f64 / cw).ceil() as usize).max(1);
        for (i, s) in xl.iter().enumerate().step_by(xstep) {
            let x = px(i as f64).round() as i32;
            root.draw(&PathElement::new(vec![(x, bottom), (x, bottom + 5)], axis))
                .map_err(de)?;
            txt(
                &root,
                s,
                (x, bottom + 8),
                LABEL_SIZE,
                TEXT,
                HPos::Center,
                VPos::Top,
            )?;
        }
        let ystep = ((18.0 / ch).ceil() as usize).max(1);
        for (j, s) in yl.iter().enumerate().step_by(ystep) {
            let y = py(j as f64).round() as i32;
            root.draw(&PathElement::new(vec![(left - 5, y), (left, y)], axis))
                .map_err(de)?;
            txt(
                &root,
                s,
                (left - 8, y),
                LABEL_SIZE,
                TEXT,
                HPos::Right,
                VPos::Center,
            )?;
        }
        txt(
            &root,
            &grid.x_label,
            ((left + right) / 2, h - 24),
            DESC_SIZE,
            TEXT,
            HPos::Center,
            VPos::Center,
        )?;
        txt_rot(
            &root,
            &grid.y_label,
            (15, (top + bottom) / 2),
            DESC_SIZE,
            TEXT,
        )?;

        // contour
        let contour_color = RGBColor(230, 20, 20);
        if let Some((level, label)) = &contour_label {
            let segs = contour_segments(&grid.z, *level);
            for (a, b) in &segs {
                root.draw(&PathElement::new(
                    vec![pt(a.0, a.1), pt(b.0, b.1)],
                    WHITE.stroke_width(5),
                ))
                .map_err(de)?;
            }
            for (a, b) in &segs {
                root.draw(&PathElement::new(
                    vec![pt(a.0, a.1), pt(b.0, b.1)],
                    contour_color.stroke_width(3),
                ))
                .map_err(de)?;
            }
            if !segs.is_empty() && !label.is_empty() {
                // label at the segment nearest the plot centre, on a white box
                let (cx, cy) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
                // prefer a segment midway between cell rows (so the label does not
                // hide a cell value), then one near the plot centre
                let score = |s: &((f64, f64), (f64, f64))| {
                    let (mx, my) = ((s.0 .0 + s.1 .0) / 2.0, (s.0 .1 + s.1 .1) / 2.0);
                    let dy_px = (my - my.round()).abs() * ch;
                    let centre = ((mx - cx) / nx as f64).powi(2) + ((my - cy) / ny as f64).powi(2);
                    dy_px.min(size * 0.5 + 11.0) - centre
                };
                let s = segs
                    .iter()
                    .max_by(|p, q| score(p).total_cmp(&score(q)))
                    .copied()
                    .unwrap_or(segs[0]);
                let (mx, my) = pt((s.0 .0 + s.1 .0) / 2.0, (s.0 .1 + s.1 .1) / 2.0);
                let tw = text_w(label, LABEL_SIZE);
                let (bx0, by0) = ((mx - tw / 2 - 4).max(left), (my - 10).max(top));
                let (bx1, by1) = (bx0 + tw + 8, by0 + 20);
                root.draw(&Rectangle::new(
                    [(bx0, by0), (bx1, by1)],
                    WHITE.mix(0.9).filled(),
                ))
                .map_err(de)?;
                root.draw(&Rectangle::new(
                    [(bx0, by0), (bx1, by1)],
                    contour_color.stroke_width(1),
                ))
                .map_err(de)?;
                txt(
                    &root,
                    label,
                    ((bx0 + bx1) / 2, (by0 + by1) / 2),
                    LABEL_SIZE,
                    contour_color,
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }

        // colour bar
        let (cb_x1, cb_y0, cb_y1) = (cb_x0 + 18, top, bottom);
        if zr.is_some() {
            let steps = 64;
            for k in 0..steps {
                let ya = cb_y1 - ((cb_y1 - cb_y0) as f64 * k as f64 / steps as f64).round() as i32;
                let yb =
                    cb_y1 - ((cb_y1 - cb_y0) as f64 * (k + 1) as f64 / steps as f64).round() as i32;
                let c = viridis((k as f64 + 0.5) / steps as f64);
                root.draw(&Rectangle::new([(cb_x0, yb), (cb_x1, ya)], c.filled()))
                    .map_err(de)?;
            }
            root.draw(&Rectangle::new(
                [(cb_x0, cb_y0), (cb_x1, cb_y1)],
                axis.stroke_width(1),
            ))
            .map_err(de)?;
            let ypix = |v: f64| cb_y1 - ((cb_y1 - cb_y0) as f64 * norm(v)).round() as i32;
            let cy = contour_label
                .as_ref()
                .filter(|c| c.0 >= zmin && c.0 <= zmax)
                .map(|c| ypix(c.0));
            for (v, s) in &ticks {
                let y = ypix(*v);
                root.draw(&PathElement::new(vec![(cb_x1, y), (cb_x1 + 4, y)], axis))
                    .map_err(de)?;
                if cy.is_none_or(|cy| (cy - y).abs() > 15) {
                    txt(
                        &root,
                        s,
                        (cb_x1 + 7, y),
                        LABEL_SIZE,
                        TEXT,
                        HPos::Left,
                        VPos::Center,
                    )?;
                }
            }
            if let (Some(y), Some((_, label))) = (cy, &contour_label) {
                root.draw(&PathElement::new(
                    vec![(cb_x0 - 4, y), (cb_x1 + 4, y)],
                    contour_color.stroke_width(3),
                ))
                .map_err(de)?;
                txt(
                    &root,
                    label,
                    (cb_x1 + 7, y),
                    LABEL_SIZE,
                    contour_color,
                    HPos::Left,
                    VPos::Center,
                )?;
            }
        } else {
            txt(
                &root,
                "no values",
                (cb_x0, top),
                LABEL_SIZE,
                TEXT,
                HPos::Left,
                VPos::Top,
            )?;
        }
        txt_rot(
            &root,
            &grid.value_label,
            (w - 15 - 16, (top + bottom) / 2),
            DESC_SIZE,
            TEXT,
        )?;
        root.present().map_err(de)?;
    }
    Ok(buf)
}

// ---------------------------------------------------------------------------
// tornado chart

/// "Nice" tick values covering [lo, hi].
#[allow(clippy::neg_cmp_op_on_partial_ord)] // written so that NaN is rejected
fn nice_ticks(lo: f64, hi: f64, max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span > 0.0) || !span.is_finite() {
        return vec![];
    }
    let raw = span / max_n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= max_n as f64)
        .unwrap_or(10.0 * mag);
    if !(step > 0.0) || !step.is_finite() {
        return vec![];
    }
    let mut out = Vec::new();
    let mut v = (lo / step).ceil() * step;
    while v <= hi + step * 1e-9 && out.len() < 100 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

/// Horizontal tornado chart, 900 px wide and 110 + 34 px per bar high. See [`bar_chart_svg_sized`].
pub fn bar_chart_svg(
    title: &str,
    labels: &[String],
    low: &[f64],
    high: &[f64],
    x_label: &str,
) -> Result<String, PlotError> {
    let h = 120u32.saturating_add(34u32.saturating_mul(labels.len().min(5000) as u32));
    bar_chart_svg_sized(title, labels, low, high, x_label, 900, h)
}

/// Horizontal tornado chart: one row per label (first label at the top), a bar
/// from 0 to `low[i]` (blue, "low value of parameter") and from 0 to `high[i]`
/// (red, "high value of parameter"); the values are changes relative to a
/// baseline, so the axis is symmetric around 0. When both have the same sign the
/// smaller one is drawn narrower on top. Values are printed at the bar ends;
/// NaN values are drawn as nothing and printed "–".
pub fn bar_chart_svg_sized(
    title: &str,
    labels: &[String],
    low: &[f64],
    high: &[f64],
    x_label: &str,
    width: u32,
    height: u32,
) -> Result<String, PlotError> {
    if labels.len() != low.len() || labels.len() != high.len() {
        return Err(PlotError::Invalid(format!(
            "bar chart '{title}': {} labels, {} low values, {} high values",
            labels.len(),
            low.len(),
            high.len()
        )));
    }
    if labels.is_empty() {
        return Err(PlotError::Empty(format!("bar chart '{title}'")));
    }
    let m = low
        .iter()
        .chain(high)
        .filter(|v| v.is_finite())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    if !low.iter().chain(high).any(|v| v.is_finite()) {
        return Err(PlotError::Empty(format!(
            "bar chart '{title}' (no finite value)"
        )));
    }
    check_size(width, height, 300, 150)?;
    let m = if m > 0.0 && m.is_finite() { m } else { 1.0 };
    guarded(|| tornado_inner(title, labels, low, high, x_label, width, height, m))
}

#[allow(clippy::too_many_arguments)]
fn tornado_inner(
    title: &str,
    labels: &[String],
    low: &[f64],
    high: &[f64],
    x_label: &str,
    width: u32,
    height: u32,
    m: f64,
) -> Result<String, PlotError> {
    let n = labels.len();
    let (w, h) = (width as i32, height as i32);
    let c_low = PALETTE[0];
    let c_high = PALETTE[1];
    let label_w = labels
        .iter()
        .map(|s| text_w(s, LABEL_SIZE))
        .max()
        .unwrap_or(0)
        .min(w * 2 / 5);
    let top = if title.is_empty() { 15 } else { 45 } + 28; // + legend row
    let bottom = h - 62;
    let left = 15 + label_w + 10;
    let right = w - 20;
    if right - left < 100 || bottom - top < 20 {
        return Err(PlotError::Invalid(format!(
            "bar chart size {width}x{height} too small for the labels"
        )));
    }
    // value-label room on each side
    let vals_w = low
        .iter()
        .zip(high)
        .map(|(a, b)| {
            text_w(&fmt_num(*a), LABEL_SIZE - 1.0)
                + text_w(&format!("({})", fmt_num(*b)), LABEL_SIZE - 1.0)
                + 12
        })
        .max()
        .unwrap_or(40)
        .min((right - left) / 4);
    let (ax0, ax1) = (left + vals_w, right - vals_w);
    let xpix =
        |v: f64| ((ax0 + ax1) as f64 / 2.0 + v / m * (ax1 - ax0) as f64 / 2.0).round() as i32;
    let vis = m * (right - left) as f64 / (ax1 - ax0) as f64; // visible half-range
    let row_h = (bottom - top) as f64 / n as f64;
    let bar_h = (row_h * 0.62).min(30.0);

    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(de)?;
        if !title.is_empty() {
            txt(
                &root,
                title,
                (w / 2, 12),
                TITLE_SIZE,
                TEXT,
                HPos::Center,
                VPos::Top,
            )?;
        }
        // legend row
        let ly = top - 16;
        let l1 = "low value of parameter";
        let l2 = "high value of parameter";
        let total = 14 + 6 + text_w(l1, LABEL_SIZE) + 24 + 14 + 6 + text_w(l2, LABEL_SIZE);
        let mut lx = (left + right) / 2 - total / 2;
        root.draw(&Rectangle::new(
            [(lx, ly - 6), (lx + 14, ly + 6)],
            c_low.filled(),
        ))
        .map_err(de)?;
        txt(
            &root,
            l1,
            (lx + 20, ly),
            LABEL_SIZE,
            TEXT,
            HPos::Left,
            VPos::Center,
        )?;
        lx += 14 + 6 + text_w(l1, LABEL_SIZE) + 24;
        root.draw(&Rectangle::new(
            [(lx, ly - 6), (lx + 14, ly + 6)],
            c_high.filled(),
        ))
        .map_err(de)?;
        txt(
            &root,
            l2,
            (lx + 20, ly),
            LABEL_SIZE,
            TEXT,
            HPos::Left,
            VPos::Center,
        )?;

        // grid + x ticks
        let axis = RGBColor(80, 80, 80);
        for t in nice_ticks(-vis, vis, 8) {
            let x = xpix(t);
            if x < left || x > right {
                continue;
            }
            root.draw(&PathElement::new(vec![(x, top), (x, bottom)], GRID_BOLD))
                .map_err(de)?;
            root.draw(&PathElement::new(vec![(x, bottom), (x, bottom + 5)], axis))
                .map_err(de)?;
            txt(
                &root,
                &fmt_num(t),
                (x, bottom + 8),
                LABEL_SIZE,
                TEXT,
                HPos::Center,
                VPos::Top,
            )?;
        }
        root.draw(&Rectangle::new(
            [(left, top), (right, bottom)],
            axis.stroke_width(1),
        ))
        .map_err(de)?;
        txt(
            &root,
            x_label,
            ((left + right) / 2, h - 24),
            DESC_SIZE,
            TEXT,
            HPos::Center,
            VPos::Center,
        )?;

        let vfont = LABEL_SIZE - 1.0;
        for i in 0..n {
            let yc = top as f64 + (i as f64 + 0.5) * row_h;
            let yc_i = yc.round() as i32;
            txt(
                &root,
                &labels[i],
                (left - 8, yc_i),
                LABEL_SIZE,
                TEXT,
                HPos::Right,
                VPos::Center,
            )?;
            let (a, b) = (low[i], high[i]);
            let bar = |v: f64, frac: f64, c: RGBColor| -> Result<(), PlotError> {
                if !v.is_finite() {
                    return Ok(());
                }
                let (x0, x1) = (xpix(0.0).min(xpix(v)), xpix(0.0).max(xpix(v)));
                let hh = bar_h * frac / 2.0;
                root.draw(&Rectangle::new(
                    [
                        (x0, (yc - hh).round() as i32),
                        (x1.max(x0 + 1), (yc + hh).round() as i32),
                    ],
                    c.filled(),
                ))
                .map_err(de)
            };
            let same_side = a.is_finite() && b.is_finite() && a.signum() == b.signum();
            // order: larger magnitude first (full height), smaller on top (narrower when same side)
            let (big, small) = if a.abs() >= b.abs() || !b.is_finite() {
                ((a, c_low), (b, c_high))
            } else {
                ((b, c_high), (a, c_low))
            };
            bar(big.0, 1.0, big.1)?;
            bar(small.0, if same_side { 0.55 } else { 1.0 }, small.1)?;
            // value labels
            let put = |v: f64, x: i32, c: RGBColor, paren: bool| -> Result<i32, PlotError> {
                let s = if paren {
                    format!("({})", fmt_num(v))
                } else {
                    fmt_num(v)
                };
                let neg = v < 0.0;
                txt(
                    &root,
                    &s,
                    (x, yc_i),
                    vfont,
                    c,
                    if neg { HPos::Right } else { HPos::Left },
                    VPos::Center,
                )?;
                Ok(text_w(&s, vfont))
            };
            let end = |v: f64| if v < 0.0 { xpix(v) - 4 } else { xpix(v) + 4 };
            if same_side {
                let wb = put(big.0, end(big.0), big.1, false)?;
                let x2 = if big.0 < 0.0 {
                    end(big.0) - wb - 5
                } else {
                    end(big.0) + wb + 5
                };
                put(small.0, x2, small.1, true)?;
            } else {
                for (v, c, other) in [(a, c_low, b), (b, c_high, a)] {
                    if v.is_finite() {
                        put(v, end(v), c, false)?;
                    } else if other >= 0.0 || !other.is_finite() {
                        // missing value: "–" on the side opposite the other bar
                        txt(
                            &root,
                            "–",
                            (xpix(0.0) - 4, yc_i),
                            vfont,
                            c,
                            HPos::Right,
                            VPos::Center,
                        )?;
                    } else {
                        txt(
                            &root,
                            "–",
                            (xpix(0.0) + 4, yc_i),
                            vfont,
                            c,
                            HPos::Left,
                            VPos::Center,
                        )?;
                    }
                }
            }
        }
        // zero line on top
        let x0 = xpix(0.0);
        root.draw(&PathElement::new(
            vec![(x0, top), (x0, bottom)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)?;
        root.present().map_err(de)?;
    }
    Ok(buf)
}

// ---------------------------------------------------------------------------

#[cfg(test)]
#[allow(clippy::manual_is_multiple_of)]
mod tests {
    use super::*;

    /// Every needle occurs in the SVG text.
    fn assert_has(svg: &str, needles: &[&str]) {
        for needle in needles {
            assert!(svg.contains(needle), "missing {needle}");
        }
    }

    fn s(label: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
            markers: false,
        }
    }

    fn panel(title: &str, series: Vec<Series>) -> Panel {
        Panel {
            title: title.into(),
            x_label: "time (s)".into(),
            y_label: "pressure (MPa)".into(),
            series,
            right: None,
            markers: vec![],
            hlines: vec![],
            log_x: false,
        }
    }

    fn braking_panels() -> Vec<Panel> {
        let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.001).collect();
        let p: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    2.0
                } else {
                    2.0 + 16.0 * (1.0 - (-(t - 0.1) * 30.0).exp()) * (-(t - 0.1) * 4.0).exp()
                        + 3.0 * ((t - 0.1) * 60.0).sin() * (-(t - 0.1) * 15.0).exp()
                }
            })
            .collect();
        let p_rod: Vec<f64> = p.iter().map(|v| v * 0.4 + 0.5).collect();
        let v: Vec<f64> = t
            .iter()
            .map(|&t| {
                if t < 0.1 {
                    0.5
                } else {
                    0.5 * (-(t - 0.1) * 12.0).exp()
                }
            })
            .collect();
        let x: Vec<f64> = v
            .iter()
            .scan(0.0, |acc, v| {
                *acc += v * 0.001 * 1000.0;
                Some(*acc)
            })
            .collect();
        let mut p1 = panel(
            "Cylinder pressures",
            vec![
                s("cap side", t.clone(), p),
                Series {
                    dashed: true,
                    ..s("rod side", t.clone(), p_rod)
                },
            ],
        );
        p1.markers = vec![
            Marker {
                x: 0.1,
                label: "valve closes".into(),
            },
            Marker {
                x: 0.115,
                label: "peak".into(),
            },
        ];
        p1.hlines = vec![Marker {
            x: 20.63,
            label: "pmax 20.63 MPa".into(),
        }];
        let mut p2 = panel("Piston motion", vec![s("velocity", t.clone(), v)]);
        p2.y_label = "velocity (m/s)".into();
        p2.right = Some((
            "position (mm)".into(),
            vec![Series {
                markers: false,
                dashed: true,
                ..s("position", t.clone(), x)
            }],
        ));
        p2.markers = vec![Marker {
            x: 0.1,
            label: "valve closes".into(),
        }];
        vec![p1, p2]
    }

    fn grid() -> Grid {
        let x = vec![2.0, 3.0, 4.0, 6.0, 8.0];
        let y = vec![0.2, 0.3, 0.5, 0.8];
        let z = y
            .iter()
            .map(|&v| {
                x.iter()
                    .map(|&d| {
                        if d == 2.0 && v == 0.8 {
                            f64::NAN
                        } else {
                            8.0e6 + 3.0e7 * v / d * 2.0
                        }
                    })
                    .collect()
            })
            .collect();
        Grid {
            title: "Peak pressure vs orifice and speed".into(),
            x_label: "orifice diameter (mm)".into(),
            y_label: "piston speed (m/s)".into(),
            value_label: "peak pressure (MPa)".into(),
            x,
            y,
            z,
            value_format: |v| format!("{:.1}", v / 1e6),
            contour: Some((20.63e6, "pmax".into())),
        }
    }

    fn count_text(svg: &str) -> usize {
        svg.matches("<text").count()
    }

    #[test]
    fn panels_contain_labels() {
        let svg = panels_svg(&braking_panels(), 900, 380).unwrap();
        assert!(svg.contains("<svg"));
        assert!(count_text(&svg) > 20);
        assert_has(
            &svg,
            &[
                "time (s)",
                "pressure (MPa)",
                "velocity (m/s)",
                "position (mm)",
                "cap side",
                "rod side",
                "velocity",
                "position (right axis)",
                "valve closes",
                "peak",
                "pmax 20.63 MPa",
                "Cylinder pressures",
                "Piston motion",
            ],
        );
        std::fs::write("/tmp/plot-panels.svg", &svg).unwrap();
    }

    #[test]
    fn panels_log_x() {
        let f: Vec<f64> = (0..50).map(|i| 10f64.powf(i as f64 / 10.0)).collect();
        let a: Vec<f64> = f
            .iter()
            .map(|f| 1.0 / (1.0 + (f / 30.0).powi(2)).sqrt())
            .collect();
        let mut p = panel(
            "Bode",
            vec![
                Series {
                    markers: true,
                    ..s("gain", f.clone(), a)
                },
                s("neg x ignored", vec![-1.0, 0.0], vec![1.0, 2.0]),
            ],
        );
        p.log_x = true;
        p.x_label = "frequency (Hz)".into();
        p.y_label = "gain (-)".into();
        p.markers = vec![
            Marker {
                x: 30.0,
                label: "corner".into(),
            },
            Marker {
                x: -5.0,
                label: "invisible".into(),
            },
        ];
        let svg = panels_svg(&[p], 800, 350).unwrap();
        assert_has(&svg, &["frequency (Hz)", "gain (-)", "gain", "corner"]);
        assert!(
            !svg.contains("neg x ignored"),
            "all-invalid series must be skipped"
        );
        std::fs::write("/tmp/plot-log.svg", &svg).unwrap();
    }

    #[test]
    fn panels_errors_and_edge_cases() {
        // mismatched lengths
        let p = panel("bad", vec![s("a", vec![1.0, 2.0], vec![1.0])]);
        assert!(matches!(
            panels_svg(&[p], 800, 300),
            Err(PlotError::Invalid(_))
        ));
        // all empty
        let p = panel(
            "empty",
            vec![s("a", vec![], vec![]), s("b", vec![f64::NAN], vec![1.0])],
        );
        assert!(matches!(
            panels_svg(&[p], 800, 300),
            Err(PlotError::Empty(_))
        ));
        assert!(matches!(
            panels_svg(&[], 800, 300),
            Err(PlotError::Empty(_))
        ));
        // too small
        let p = panel("ok", vec![s("a", vec![1.0, 2.0], vec![1.0, 2.0])]);
        assert!(panels_svg(std::slice::from_ref(&p), 10, 10).is_err());
        assert!(panels_svg(std::slice::from_ref(&p), 0, 0).is_err());
        // NaN / inf in the middle, constant data, single point, huge values
        let nan = f64::NAN;
        let p = panel(
            "nan",
            vec![
                s(
                    "gappy",
                    vec![0.0, 1.0, 2.0, 3.0, 4.0],
                    vec![1.0, nan, 3.0, f64::INFINITY, 5.0],
                ),
                s("const", vec![0.0, 4.0], vec![2.0, 2.0]),
                s("single", vec![2.0], vec![2.5]),
            ],
        );
        let svg = panels_svg(&[p], 800, 300).unwrap();
        assert!(svg.contains("gappy") && svg.contains("const") && svg.contains("single"));
        let p = panel(
            "const only",
            vec![s("zero", vec![1.0, 1.0], vec![0.0, 0.0])],
        );
        assert!(panels_svg(&[p], 800, 300).is_ok());
        let p = panel(
            "huge",
            vec![s("h", vec![-1e308, 1e308], vec![-1e308, 1e308])],
        );
        let _ = panels_svg(&[p], 800, 300); // must not panic
        let p = panel(
            "tiny",
            vec![s("h", vec![0.0, 1e-300], vec![1e-300, 2e-300])],
        );
        let _ = panels_svg(&[p], 800, 300);
        // right axis only, NaN markers / hlines, empty labels
        let mut p = panel("", vec![]);
        p.right = Some((
            "force (kN)".into(),
            vec![s("force", vec![0.0, 1.0], vec![3.0, 4.0])],
        ));
        p.markers = vec![
            Marker {
                x: nan,
                label: "nan marker".into(),
            },
            Marker {
                x: 0.5,
                label: String::new(),
            },
        ];
        p.hlines = vec![Marker {
            x: nan,
            label: "nan".into(),
        }];
        let svg = panels_svg(&[p], 800, 300).unwrap();
        assert!(svg.contains("force (kN)") && svg.contains("force (right axis)"));
        // text is escaped
        let p = panel("a < b & c", vec![s("x<y>", vec![0.0, 1.0], vec![0.0, 1.0])]);
        let svg = panels_svg(&[p], 800, 300).unwrap();
        assert!(svg.contains("a &lt; b &amp; c"));
    }

    #[test]
    fn heatmap_contains_values() {
        let g = grid();
        let svg = heatmap_svg(&g, 900, 560).unwrap();
        assert!(svg.contains("<svg"));
        assert_has(
            &svg,
            &[
                "orifice diameter (mm)",
                "piston speed (m/s)",
                "peak pressure (MPa)",
                "pmax",
                "Peak pressure vs orifice and speed",
                "–",
            ],
        );
        for row in &g.z {
            for &v in row {
                if v.is_finite() {
                    let s = (g.value_format)(v);
                    assert!(
                        svg.contains(&format!(">\n{s}\n<")) || svg.contains(&s),
                        "missing cell value {s}"
                    );
                }
            }
        }
        for v in ["2", "3", "4", "6", "8", "0.2", "0.3", "0.5", "0.8"] {
            assert!(svg.contains(&format!("\n{v}\n")), "missing tick {v}");
        }
        std::fs::write("/tmp/plot-heatmap.svg", &svg).unwrap();
    }

    #[test]
    fn heatmap_errors_and_edge_cases() {
        let mut g = grid();
        g.z[1].pop();
        assert!(matches!(
            heatmap_svg(&g, 800, 500),
            Err(PlotError::Invalid(_))
        ));
        let mut g = grid();
        g.z.pop();
        assert!(matches!(
            heatmap_svg(&g, 800, 500),
            Err(PlotError::Invalid(_))
        ));
        let mut g = grid();
        g.x.clear();
        g.z = vec![vec![]; g.y.len()];
        assert!(matches!(
            heatmap_svg(&g, 800, 500),
            Err(PlotError::Empty(_))
        ));
        // all NaN, constant, single cell, NaN contour level, NaN axis values
        let mut g = grid();
        g.z = vec![vec![f64::NAN; 5]; 4];
        assert!(heatmap_svg(&g, 800, 500).unwrap().contains("–"));
        let mut g = grid();
        g.z = vec![vec![1e7; 5]; 4];
        g.contour = Some((f64::NAN, "x".into()));
        assert!(heatmap_svg(&g, 800, 500).is_ok());
        let g = Grid {
            x: vec![f64::NAN],
            y: vec![1.0],
            z: vec![vec![3e6]],
            contour: Some((3e6, "eq".into())),
            ..grid()
        };
        assert!(heatmap_svg(&g, 300, 200).unwrap().contains("3.0"));
        assert!(heatmap_svg(&grid(), 10, 10).is_err());
        // many cells, tiny size: must not panic
        let n = 60;
        let g = Grid {
            x: (0..n).map(|i| i as f64).collect(),
            y: (0..n).map(|i| i as f64 * 0.1).collect(),
            z: (0..n)
                .map(|j| (0..n).map(|i| (i * j) as f64).collect())
                .collect(),
            contour: Some((100.0, "c".into())),
            ..grid()
        };
        let _ = heatmap_svg(&g, 300, 200);
    }

    #[test]
    fn contour_is_interpolated() {
        let z = vec![vec![0.0, 10.0], vec![0.0, 10.0]];
        let segs = contour_segments(&z, 2.5);
        assert_eq!(segs.len(), 1);
        let ((x0, _), (x1, _)) = segs[0];
        assert!((x0 - 0.25).abs() < 1e-12 && (x1 - 0.25).abs() < 1e-12);
        // saddle
        let z = vec![vec![10.0, 0.0], vec![0.0, 10.0]];
        assert_eq!(contour_segments(&z, 5.0).len(), 2);
    }

    #[test]
    fn tornado() {
        let labels: Vec<String> = [
            "orifice diameter",
            "bulk modulus",
            "moving mass",
            "supply pressure",
            "seal friction",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let low = [-3.2, -1.5, 0.8, -0.4, f64::NAN];
        let high = [4.1, 1.2, 2.3, 0.5, 0.1];
        let svg = bar_chart_svg(
            "Sensitivity of peak pressure",
            &labels,
            &low,
            &high,
            "change of peak pressure (MPa)",
        )
        .unwrap();
        assert!(svg.contains("<svg"));
        for l in &labels {
            assert!(svg.contains(l.as_str()));
        }
        assert_has(
            &svg,
            &[
                "change of peak pressure (MPa)",
                "Sensitivity of peak pressure",
                "low value of parameter",
                "high value of parameter",
                "-3.2",
                "4.1",
                "(0.8)",
            ],
        );
        std::fs::write("/tmp/plot-tornado.svg", &svg).unwrap();
        assert!(matches!(
            bar_chart_svg("t", &labels, &low[..2], &high, "x"),
            Err(PlotError::Invalid(_))
        ));
        assert!(matches!(
            bar_chart_svg("t", &[], &[], &[], "x"),
            Err(PlotError::Empty(_))
        ));
        let nan = [f64::NAN; 5];
        assert!(matches!(
            bar_chart_svg("t", &labels, &nan, &nan, "x"),
            Err(PlotError::Empty(_))
        ));
        let zero = [0.0; 5];
        assert!(bar_chart_svg("t", &labels, &zero, &zero, "x").is_ok());
        let inf = [f64::INFINITY, 1.0, 2.0, 3.0, 4.0];
        assert!(bar_chart_svg("", &labels, &inf, &zero, "").is_ok());
    }

    #[test]
    fn smooth_heatmap_and_wrapped_legend() {
        let x: Vec<f64> = (0..12).map(|i| 1.0 + i as f64 * 0.5).collect();
        let y: Vec<f64> = (0..9).map(|j| 0.1 + j as f64 * 0.1).collect();
        let z = y
            .iter()
            .map(|&v| x.iter().map(|&d| 4e6 + 6e7 * v * v / d).collect())
            .collect();
        let g = Grid { x, y, z, ..grid() };
        let svg = heatmap_svg(&g, 900, 600).unwrap();
        assert!(svg.contains("pmax"));
        std::fs::write("/tmp/plot-heatmap2.svg", &svg).unwrap();
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let series = (0..9)
            .map(|k| Series {
                dashed: k % 2 == 1,
                markers: k == 3,
                ..s(
                    &format!("chamber {k} pressure"),
                    t.clone(),
                    t.iter()
                        .map(|t| (t * 6.0 + k as f64).sin() + k as f64 * 0.3)
                        .collect(),
                )
            })
            .collect();
        let svg = panels_svg(&[panel("Many series", series)], 600, 360).unwrap();
        for k in 0..9 {
            assert!(svg.contains(&format!("chamber {k} pressure")));
        }
        std::fs::write("/tmp/plot-many.svg", &svg).unwrap();
    }

    #[test]
    fn fuzz_never_panics() {
        let mut st = 0x2545F4914F6CDD1Du64;
        let mut rnd = move || {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st
        };
        let specials = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            1e-300,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
            1.0,
        ];
        let mut val = |r: u64| {
            if r % 4 == 0 {
                specials[(r / 4 % 10) as usize]
            } else {
                (r % 2000) as f64 / 100.0 - 10.0
            }
        };
        for _ in 0..150 {
            let n = (rnd() % 6) as usize;
            let mk = |rnd: &mut dyn FnMut() -> u64, val: &mut dyn FnMut(u64) -> f64| -> Series {
                let nx = (rnd() % 5) as usize;
                let ny = if rnd() % 5 == 0 { nx + 1 } else { nx };
                Series {
                    label: "s".into(),
                    x: (0..nx).map(|_| val(rnd())).collect(),
                    y: (0..ny).map(|_| val(rnd())).collect(),
                    dashed: rnd() % 2 == 0,
                    markers: rnd() % 2 == 0,
                }
            };
            let series: Vec<Series> = (0..n).map(|_| mk(&mut rnd, &mut val)).collect();
            let right: Vec<Series> = (0..(rnd() % 3)).map(|_| mk(&mut rnd, &mut val)).collect();
            let mut p = panel("fuzz", series);
            p.right = if right.is_empty() {
                None
            } else {
                Some(("r".into(), right))
            };
            p.log_x = rnd() % 2 == 0;
            p.markers = (0..(rnd() % 3))
                .map(|_| Marker {
                    x: val(rnd()),
                    label: "m".into(),
                })
                .collect();
            p.hlines = (0..(rnd() % 3))
                .map(|_| Marker {
                    x: val(rnd()),
                    label: "h".into(),
                })
                .collect();
            let _ = panels_svg(&[p], 250 + (rnd() % 900) as u32, 150 + (rnd() % 400) as u32);
            let nx = (rnd() % 4) as usize + 1;
            let ny = (rnd() % 4) as usize + 1;
            let g = Grid {
                x: (0..nx).map(|_| val(rnd())).collect(),
                y: (0..ny).map(|_| val(rnd())).collect(),
                z: (0..ny)
                    .map(|_| (0..nx).map(|_| val(rnd())).collect())
                    .collect(),
                contour: Some((val(rnd()), "c".into())),
                ..grid()
            };
            let _ = heatmap_svg(&g, 250 + (rnd() % 900) as u32, 200 + (rnd() % 400) as u32);
            let k = (rnd() % 4) as usize;
            let labels: Vec<String> = (0..k).map(|i| "p".repeat(i * 30)).collect();
            let lo: Vec<f64> = (0..k).map(|_| val(rnd())).collect();
            let hi: Vec<f64> = (0..k).map(|_| val(rnd())).collect();
            let _ = bar_chart_svg("t", &labels, &lo, &hi, "x");
        }
    }

    #[test]
    fn number_format() {
        assert_eq!(fmt_num(0.30000000000000004), "0.3");
        assert_eq!(fmt_num(20.63), "20.63");
        assert_eq!(fmt_num(2.5e6), "2.5e6");
        assert_eq!(fmt_num(-0.0), "0");
        assert_eq!(fmt_num(1234.5678), "1235");
        assert_eq!(fmt_num(f64::NAN), "–");
    }
}
