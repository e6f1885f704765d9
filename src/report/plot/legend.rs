//! A panel's legend: which corner of the plot it hides no data in (and the fewest reference
//! lines), estimated from the series' points and lines sampled in the plot's unit square; when
//! every corner would hide data, rows of entries above the plot instead.

use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{de, text_w, txt, Area, FONT, LABEL_SIZE, TEXT};
use super::panels::{Chart, Panel, Prepared};
use super::PlotError;

/// The legend text of a series.
pub(super) fn label(p: &Prepared) -> String {
    if p.right {
        format!("{} (right axis)", p.series.label)
    } else {
        p.series.label.clone()
    }
}

/// Estimated pixel size of plotters' series-label box.
fn size(pr: &[Prepared]) -> (i32, i32) {
    let max_label = pr
        .iter()
        .map(|p| text_w(&label(p), LABEL_SIZE))
        .max()
        .unwrap_or(0);
    (max_label + 30 + 16 + 10, pr.len() as i32 * 19 + 18)
}

/// A candidate corner: its position and its box (u0, u1, v0, v1) in the unit square, v upwards.
type Corner = (SeriesLabelPosition, f64, f64, f64, f64);

/// How many sampled points fall into each corner's box.
struct Hits<'a> {
    boxes: &'a [Corner; 4],
    data: [usize; 4],
    refs: [usize; 4],
}

impl Hits<'_> {
    fn count(boxes: &[Corner; 4], u: f64, v: f64, counts: &mut [usize; 4]) {
        for (k, b) in boxes.iter().enumerate() {
            if u >= b.1 && u <= b.2 && v >= b.3 && v <= b.4 {
                counts[k] += 1;
            }
        }
    }
    fn data(&mut self, u: f64, v: f64) {
        Self::count(self.boxes, u, v, &mut self.data);
    }
    fn reference(&mut self, u: f64, v: f64) {
        Self::count(self.boxes, u, v, &mut self.refs);
    }
}

/// The corner of the plotting area where the legend hides no data (and the
/// fewest reference lines / labels), or `None` when every corner hides data:
/// then the legend goes above the plot.
pub(super) fn choose(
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
    let (lw, lh) = size(pr);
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
    let boxes: [Corner; 4] = [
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
    let mut hits = Hits {
        boxes: &boxes,
        data: [0; 4],
        refs: [0; 4],
    };
    for p in pr {
        let yrng = if p.right { yr.unwrap_or(yl) } else { yl };
        for seg in &p.segs {
            sample_line(seg.iter().map(|q| (fx(q.0), fy(q.1, yrng))), &mut hits);
        }
    }
    let fy_left = |y: f64| fy(y, yl);
    reference_hits(panel, &mut hits, &fx, &fy_left, (pw, ph));
    (0..4)
        .filter(|&k| hits.data[k] == 0)
        .min_by_key(|&k| hits.refs[k])
        .map(|k| boxes[k].0.clone())
}

/// The reference lines' samples (the vertical markers, the horizontal lines, and their labels
/// along the top or above the line) into `hits`; `fx`, `fy` map data to the unit box.
fn reference_hits(
    panel: &Panel,
    hits: &mut Hits,
    fx: &dyn Fn(f64) -> f64,
    fy: &dyn Fn(f64) -> f64,
    (pw, ph): (i32, i32),
) {
    let log = panel.log_x;
    let label_w = |s: &str| (text_w(s, LABEL_SIZE - 1.0) + 10) as f64 / pw as f64;
    for m in &panel.markers {
        if !m.x.is_finite() || (log && m.x <= 0.0) {
            continue;
        }
        let u = fx(m.x);
        for k in 0..=50 {
            hits.reference(u, k as f64 / 50.0);
        }
        if !m.label.is_empty() {
            let uw = label_w(&m.label);
            for k in 0..=10 {
                hits.data(u + uw * k as f64 / 10.0, 1.0 - 10.0 / ph as f64);
            }
        }
    }
    for hl in &panel.hlines {
        if !hl.x.is_finite() {
            continue;
        }
        let v = fy(hl.x);
        for k in 0..=50 {
            hits.reference(k as f64 / 50.0, v);
        }
        if !hl.label.is_empty() {
            let uw = label_w(&hl.label);
            for k in 0..=10 {
                hits.data(1.0 - uw * k as f64 / 10.0, v + 9.0 / ph as f64);
            }
        }
    }
}

/// Count the points of a polyline (unit-square coordinates) and points sampled every ~0.004
/// along its pieces as data.
fn sample_line(points: impl Iterator<Item = (f64, f64)>, hits: &mut Hits) {
    let mut prev: Option<(f64, f64)> = None;
    for cur in points {
        if let Some(a) = prev {
            let n = (((cur.0 - a.0).abs() + (cur.1 - a.1).abs()) / 0.004)
                .ceil()
                .clamp(1.0, 200.0) as usize;
            for k in 1..n {
                let t = k as f64 / n as f64;
                hits.data(a.0 + t * (cur.0 - a.0), a.1 + t * (cur.1 - a.1));
            }
        }
        hits.data(cur.0, cur.1);
        prev = Some(cur);
    }
}

/// The legend above the plot, in rows centred on the panel, starting `top` pixels down;
/// returns the height it takes.
pub(super) fn draw_rows(area: &Area, pr: &[Prepared], top: i32) -> Result<i32, PlotError> {
    let (aw, _) = area.dim_in_pixel();
    let aw = aw as i32;
    let items: Vec<(String, &Prepared)> = pr.iter().map(|p| (label(p), p)).collect();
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
            draw_entry(area, label, p, (x, y))?;
            x += item_w(label);
        }
    }
    Ok(rows.len() as i32 * 20 + 6)
}

/// One legend entry at `(x, y)`: the line sample (with a dot for a series with markers) and
/// the label.
fn draw_entry(area: &Area, label: &str, p: &Prepared, (x, y): (i32, i32)) -> Result<(), PlotError> {
    let st = ShapeStyle::from(&p.color).stroke_width(2);
    if p.dashed {
        // dashes short enough that a marker's dot between them leaves the gaps visible
        area.draw(&PathElement::new(vec![(x, y), (x + 5, y)], st))
            .map_err(de)?;
        area.draw(&PathElement::new(vec![(x + 16, y), (x + 21, y)], st))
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
    )
}

/// plotters' legend box in the corner `pos` of the plot.
pub(super) fn draw_box<'a, 'b: 'a, X>(
    chart: &mut Chart<'a, 'b, X>,
    pos: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_series_labels()
        .position(pos)
        .margin(8)
        .legend_area_size(30)
        .label_font((FONT, LABEL_SIZE).into_font().color(&TEXT))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(150, 150, 150))
        .draw()
        .map_err(de)
}
