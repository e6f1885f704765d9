//! Line-plot panels: series on a left and an optional right y axis against a linear or
//! logarithmic x axis, with vertical markers (events) and horizontal reference lines (limits),
//! stacked vertically in one SVG. Each panel is drawn in named steps: title, legend rows (when
//! the legend does not fit inside), axes and mesh, reference lines, marker lines with staggered
//! labels, the data, the legend box.

use plotters::chart::DualCoordChartContext;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::canvas::{
    self, area_rel, check_size, checked, de, fmt_num_digits, guarded, padded_range, text_w, Area,
    AXIS, DESC_SIZE, FONT, GREY_REF, GRID_BOLD, GRID_LIGHT, LABEL_SIZE, PALETTE, TEXT,
};
use super::legend;
use super::PlotError;

/// One line (optionally with point markers) of a panel.
#[derive(Clone, Debug)]
pub struct Series {
    /// The series' name in the legend.
    pub label: String,
    /// The x values.
    pub x: Vec<f64>,
    /// The y values.
    pub y: Vec<f64>,
    /// Draw the line dashed.
    pub dashed: bool,
    /// Draw a small circle at every point.
    pub markers: bool,
    /// The palette colour (index) to draw it in, to give related series one colour (the same
    /// direction nominal and worst case, solid and dashed); `None`: the next colour.
    pub colour: Option<usize>,
}

/// A labelled reference line: vertical at `x` in [`Panel::markers`], horizontal at
/// y = `x` in [`Panel::hlines`].
#[derive(Clone, Debug)]
pub struct Marker {
    /// Where the line is drawn, in the axis' units.
    pub x: f64,
    /// Its label.
    pub label: String,
}

/// One line-plot panel.
#[derive(Clone, Debug)]
pub struct Panel {
    /// The panel's title.
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The y axis' label.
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
    /// Marked points (the recommended design, the worst case): each drawn as a black dot with
    /// its own legend entry, apart from the series' palette so that no colour means two things.
    pub marks: Vec<Series>,
    /// The left y axis's range, when several panels must share one scale (`None`: from the
    /// data).
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// A panel with left-axis series only: no right axis, markers, reference lines or log axis
    /// (set those fields with struct-update syntax where needed).
    pub(crate) fn new(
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
            marks: vec![],
            y_range: None,
        }
    }
}

/// The colour of marked points ([`Panel::marks`]).
pub(super) const MARK: RGBColor = RGBColor(0, 0, 0);

/// A series ready to draw: its colour and line style, its axis, and its finite points split
/// into connected pieces.
pub(super) struct Prepared<'a> {
    pub(super) series: &'a Series,
    pub(super) color: RGBColor,
    pub(super) dashed: bool,
    pub(super) right: bool,
    pub(super) segs: Vec<Vec<(f64, f64)>>,
}

/// The finite points of `s` (x > 0 on a log axis), split into pieces at the others.
fn pieces(s: &Series, log_x: bool) -> Vec<Vec<(f64, f64)>> {
    let mut segs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur = Vec::new();
    for (&x, &y) in s.x.iter().zip(&s.y) {
        if x.is_finite() && y.is_finite() && (!log_x || x > 0.0) {
            cur.push((x, y));
        } else if !cur.is_empty() {
            segs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        segs.push(cur);
    }
    segs
}

fn prepare<'a>(panel: &'a Panel) -> Result<Vec<Prepared<'a>>, PlotError> {
    let left = panel.series.iter().map(|s| (s, false));
    let right = panel
        .right
        .iter()
        .flat_map(|(_, v)| v.iter())
        .map(|s| (s, true));
    let mut out = Vec::new();
    let mut palette_used = 0;
    let marks = panel.marks.iter().map(|s| (s, false));
    for (k, (s, is_right)) in left.chain(right).chain(marks).enumerate() {
        let is_mark = k >= panel.series.len() + panel.right.as_ref().map_or(0, |r| r.1.len());
        if s.x.len() != s.y.len() {
            return Err(PlotError::Invalid(format!(
                "series '{}' in panel '{}': x has {} values, y has {}",
                s.label,
                panel.title,
                s.x.len(),
                s.y.len()
            )));
        }
        let segs = pieces(s, panel.log_x);
        if segs.is_empty() {
            continue;
        }
        let color = match (is_mark, s.colour) {
            (true, _) => MARK,
            (false, Some(c)) => PALETTE[c % PALETTE.len()],
            (false, None) => PALETTE[palette_used % PALETTE.len()],
        };
        // after the palette is used up, colours repeat with the other line style
        let dashed = !is_mark && s.dashed ^ ((palette_used / PALETTE.len()) % 2 == 1);
        if !is_mark {
            palette_used += 1;
        }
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
        canvas::svg_document(width, total_h as u32, |root| {
            let areas = root.split_evenly((panels.len(), 1));
            for ((panel, pr), area) in panels.iter().zip(&prepared).zip(&areas) {
                draw_panel(area, panel, pr)?;
            }
            Ok(())
        })
    })
}

/// The axis ranges of a panel: x, left y and (with right-axis series) right y.
type Ranges = ((f64, f64), (f64, f64), Option<(f64, f64)>);

fn ranges(panel: &Panel, pr: &[Prepared]) -> Result<Ranges, PlotError> {
    let log = panel.log_x;
    let xs = pr
        .iter()
        .flat_map(|p| p.segs.iter().flatten().map(|q| q.0))
        .chain(panel.markers.iter().map(|m| m.x));
    let x = padded_range(xs, 0.02, log).ok_or_else(|| PlotError::Empty(panel.title.clone()))?;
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
    let yl = panel
        .y_range
        .or_else(|| padded_range(yl_vals, 0.06, false))
        .or(yr)
        .unwrap_or((0.0, 1.0));
    let what = format!("panel '{}'", panel.title);
    let x = checked(x, log, &what)?;
    let yl = checked(yl, false, &what)?;
    let yr = yr.map(|r| checked(r, false, &what)).transpose()?;
    Ok((x, yl, yr))
}

fn draw_panel(area: &Area, panel: &Panel, pr: &[Prepared]) -> Result<(), PlotError> {
    let ((x0, x1), yl, yr) = ranges(panel, pr)?;
    let (w, h) = area.dim_in_pixel();
    let has_right = yr.is_some();
    let pw = w as i32 - 10 - if has_right { 10 + 78 } else { 25 } - 78;
    let ph = h as i32 - 20 - title_h(panel) - 48;
    let place = legend::choose(panel, pr, (x0, x1), yl, yr, pw, ph);
    let yr = yr.map(|r| (r, panel.right.as_ref().map(|r| r.0.as_str()).unwrap_or("")));
    if panel.log_x {
        draw_panel_x(area, panel, pr, (x0..x1).log_scale(), yl, yr, place)
    } else {
        draw_panel_x(area, panel, pr, x0..x1, yl, yr, place)
    }
}

pub(super) fn title_h(panel: &Panel) -> i32 {
    if panel.title.is_empty() {
        0
    } else {
        30
    }
}

/// A panel's chart: x (linear or log) against the left y axis, with the right y axis as the
/// secondary coordinates.
pub(super) type Chart<'a, 'b, X> = DualCoordChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<X, RangedCoordf64>,
    Cartesian2d<X, RangedCoordf64>,
>;

fn draw_panel_x<XR>(
    area: &Area,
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
    canvas::title(area, &panel.title, 8)?;
    let mut top = 10 + title_h(panel);
    if place.is_none() {
        top += legend::draw_rows(area, pr, top)?;
    }
    let right_label = yr.map(|r| r.1);
    let mut cb = ChartBuilder::on(area);
    cb.margin(10)
        .margin_top(top.max(10) as u32)
        .margin_right(if yr.is_some() { 10 } else { 25 });
    cb.x_label_area_size(48).y_label_area_size(78);
    if yr.is_some() {
        cb.right_y_label_area_size(78);
    }
    let (r0, r1) = yr.map_or((0.0, 1.0), |r| r.0);
    let mut chart = cb
        .build_cartesian_2d(xr.clone(), yl.0..yl.1)
        .map_err(de)?
        .set_secondary_coord(xr, r0..r1);
    let x = chart.x_range();
    // One number format per axis: every tick label with the decimals of the axis's step (a
    // logarithmic x axis keeps the significant digits that tell its decades apart).
    let formats = [
        if panel.log_x {
            Format::Significant(canvas::tick_digits(x.start, x.end, X_LABELS))
        } else {
            Format::Decimals(canvas::axis_decimals(x.start, x.end, X_LABELS))
        },
        Format::Decimals(canvas::axis_decimals(yl.0, yl.1, Y_LABELS)),
        Format::Decimals(canvas::axis_decimals(r0, r1, Y_LABELS)),
    ];
    draw_axes(&mut chart, panel, right_label, formats)?;
    // Reference lines first, so data is drawn over them.
    draw_hlines(area, &mut chart, panel)?;
    draw_markers(area, &mut chart, panel, yl)?;
    for p in pr {
        draw_data(&mut chart, p)?;
    }
    if let Some(pos) = place {
        legend::draw_box(&mut chart, pos)?;
    }
    Ok(())
}

/// Tick labels on a y axis at most: enough that a marked value (a minimum, a worst case) has
/// a tick on either side of it (with 7, a range of 0.06..0.21 got only 0.1, 0.15, 0.2).
const Y_LABELS: usize = 10;

/// Tick labels on an x axis at most.
const X_LABELS: usize = 8;

/// How an axis writes its tick labels.
#[derive(Clone, Copy)]
enum Format {
    /// Every label with this many decimals.
    Decimals(usize),
    /// Each label with this many significant digits (a logarithmic axis).
    Significant(usize),
}

impl Format {
    fn label(self, v: f64) -> String {
        match self {
            Self::Decimals(d) => canvas::fixed(v, d),
            Self::Significant(n) => fmt_num_digits(v, n),
        }
    }
}

/// The mesh, tick labels and axis labels; the right axis when it has a label.
fn draw_axes<X>(
    chart: &mut Chart<'_, '_, X>,
    panel: &Panel,
    right_label: Option<&str>,
    [x_format, y_format, right_format]: [Format; 3],
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let fx = |v: &f64| x_format.label(*v);
    let fy = |v: &f64| y_format.label(*v);
    let fr = |v: &f64| right_format.label(*v);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_labels(X_LABELS)
        .y_labels(Y_LABELS)
        .label_style((FONT, LABEL_SIZE).into_font().color(&TEXT))
        .axis_desc_style((FONT, DESC_SIZE).into_font().color(&TEXT))
        .light_line_style(GRID_LIGHT)
        .bold_line_style(GRID_BOLD)
        .axis_style(AXIS)
        .draw()
        .map_err(de)?;
    if let Some(right_label) = right_label {
        chart
            .configure_secondary_axes()
            .y_desc(right_label)
            .y_label_formatter(&fr)
            .y_labels(Y_LABELS)
            .label_style((FONT, LABEL_SIZE).into_font().color(&TEXT))
            .axis_desc_style((FONT, DESC_SIZE).into_font().color(&TEXT))
            .axis_style(AXIS)
            .draw()
            .map_err(de)?;
    }
    Ok(())
}

fn ref_style() -> ShapeStyle {
    ShapeStyle::from(&GREY_REF).stroke_width(1)
}

fn ref_label_font() -> TextStyle<'static> {
    (FONT, LABEL_SIZE - 1.0)
        .into_font()
        .color(&RGBColor(70, 70, 70))
}

/// A reference line's label: `text` anchored at `at` on a translucent white box from `bg` of
/// `size` (absolute backend coordinates).
fn ref_label(
    area: &Area,
    text: &str,
    at: (i32, i32),
    anchor: Pos,
    bg: (i32, i32),
    size: (i32, i32),
) -> Result<(), PlotError> {
    let bg = area_rel(area, bg);
    area.draw(&Rectangle::new(
        [bg, (bg.0 + size.0, bg.1 + size.1)],
        WHITE.mix(0.8).filled(),
    ))
    .map_err(de)?;
    area.draw(&Text::new(
        text.to_string(),
        area_rel(area, at),
        ref_label_font().pos(anchor),
    ))
    .map_err(de)
}

/// The horizontal reference lines, dashed across the plot, labelled at the right end.
fn draw_hlines<X>(area: &Area, chart: &mut Chart<'_, '_, X>, panel: &Panel) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (px_r, _) = chart.plotting_area().get_pixel_range();
    let x_vis = chart.x_range();
    // the label boxes drawn so far (top, bottom), so that two lines close together get their
    // labels on either side instead of one over the other
    let mut taken: Vec<(i32, i32)> = Vec::new();
    for h in &panel.hlines {
        if !h.x.is_finite() {
            continue;
        }
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(x_vis.start, h.x), (x_vis.end, h.x)],
                6,
                4,
                ref_style(),
            )))
            .map_err(de)?;
        if !h.label.is_empty() {
            let (_, py) = chart.backend_coord(&(x_vis.start, h.x));
            let w = text_w(&h.label, LABEL_SIZE - 1.0);
            let x = px_r.end - 6;
            let free = |top: i32| taken.iter().all(|&(t, b)| top + 15 <= t || top >= b);
            // above the line, else below it, else above the highest label so far
            let top = [py - 17, py + 2]
                .into_iter()
                .find(|&t| free(t))
                .unwrap_or_else(|| taken.iter().map(|t| t.0).min().unwrap_or(py) - 16);
            taken.push((top, top + 15));
            ref_label(
                area,
                &h.label,
                (x, top + 15),
                Pos::new(HPos::Right, VPos::Bottom),
                (x - w - 3, top),
                (w + 6, 15),
            )?;
        }
    }
    Ok(())
}

/// The vertical marker lines in the visible x range, in order of x, labelled at the top: right
/// of the line (left when it would leave the plot), in the first row where the label does not
/// overlap the previous one.
fn draw_markers<X>(
    area: &Area,
    chart: &mut Chart<'_, '_, X>,
    panel: &Panel,
    yl: (f64, f64),
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (px_r, py_r) = chart.plotting_area().get_pixel_range();
    let x_vis = chart.x_range();
    let in_x = |x: f64| {
        x.is_finite() && x >= x_vis.start.min(x_vis.end) && x <= x_vis.start.max(x_vis.end)
    };
    let mut markers: Vec<&Marker> = panel.markers.iter().filter(|m| in_x(m.x)).collect();
    markers.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut row_end: Vec<i32> = Vec::new(); // right end (px) of the last label in each row
    for m in markers {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(m.x, yl.0), (m.x, yl.1)],
                6,
                4,
                ref_style(),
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
        ref_label(
            area,
            &m.label,
            (tx, ty),
            Pos::new(anchor, VPos::Top),
            (x_lo - 2, ty - 1),
            (w + 4, 15),
        )?;
    }
    Ok(())
}

/// Radius of a solid series' point markers (filled), px.
const DOT_RADIUS: i32 = 3;
/// Radius of a dashed series' point markers (rings around where a solid one's dot would be), px.
const RING_RADIUS: i32 = 5;

/// One series: its pieces as lines (dashed or solid, on its axis), its legend entry with the
/// first piece, markers at the points when it has them (or a piece is a single point): dots for
/// a solid series, rings for a dashed one.
fn draw_data<'a, 'b: 'a, X>(chart: &mut Chart<'a, 'b, X>, p: &Prepared) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let style = ShapeStyle::from(&p.color).stroke_width(2);
    let label = legend::label(p);
    let mut first = true;
    for seg in &p.segs {
        let pts = seg.clone();
        let anno = match (p.dashed, p.right) {
            (true, false) => chart.draw_series(DashedLineSeries::new(pts, 8, 5, style)),
            (true, true) => chart.draw_secondary_series(DashedLineSeries::new(pts, 8, 5, style)),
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
                // a dashed series' points are rings, a solid one's dots: where two curves of
                // one colour coincide, both show
                let dot = match (markers, dashed) {
                    (false, _) => c.mix(0.0).filled(),
                    (true, false) => c.filled(),
                    (true, true) => c.stroke_width(2),
                };
                let r = if dashed { RING_RADIUS } else { DOT_RADIUS };
                // dashes short enough that the dot between them leaves the gaps visible
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (5, 0)], st)
                    + PathElement::new(vec![(5, 0), (16, 0)], gap)
                    + PathElement::new(vec![(16, 0), (21, 0)], st)
                    + Circle::new((10, 0), r, dot)
            });
            first = false;
        }
        if p.series.markers || seg.len() == 1 {
            let (r, st) = if p.dashed {
                (RING_RADIUS, style)
            } else {
                (DOT_RADIUS, style.filled())
            };
            let circles = seg.iter().map(|&q| Circle::new(q, r, st));
            if p.right {
                chart.draw_secondary_series(circles).map_err(de)?;
            } else {
                chart.draw_series(circles).map_err(de)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::{assert_has, braking_panels, count_text, panel, s};
    use super::*;
    use crate::report::plot::PlotError;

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
                    colour: None,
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
    fn wrapped_legend() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let series = (0..9)
            .map(|k| Series {
                dashed: k % 2 == 1,
                markers: k == 3,
                colour: None,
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
}
