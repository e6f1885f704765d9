//! The iso-line z = level on a heat map: marching squares on the cell-centre grid with linear
//! interpolation along the edges (a saddle is decided by the mean of its four corners), drawn
//! red on a white halo, labelled on the segment that hides the fewest cell values, and marked
//! on the colour bar.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{de, text_w, txt, Area, LABEL_SIZE};
use super::heatmap::Layout;
use super::PlotError;

/// The contour's colour.
const CONTOUR: RGBColor = RGBColor(230, 20, 20);

/// A segment of the iso-line, in index coordinates.
type Segment = ((f64, f64), (f64, f64));

/// Segments of the iso-line z = level on the cell-centre grid (index coordinates:
/// cell (ix, iy) has its centre at (ix, iy)). Squares with a missing corner are skipped.
pub(super) fn contour_segments(z: &[Vec<f64>], level: f64) -> Vec<Segment> {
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
            square(c, (i as f64, j as f64), level, &mut out);
        }
    }
    out
}

/// The segments through one square with corner values `c` (bl, br, tr, tl) and its
/// bottom-left corner at `(i, j)`.
fn square(c: [f64; 4], (i, j): (f64, f64), level: f64, out: &mut Vec<Segment>) {
    let p = [(i, j), (i + 1.0, j), (i + 1.0, j + 1.0), (i, j + 1.0)];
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

/// A segment of the iso-line in pixels.
pub(super) type PixelSegment = ((i32, i32), (i32, i32));

/// The iso-line's segments in pixels.
pub(super) fn pixel_segments(layout: &Layout, z: &[Vec<f64>], level: f64) -> Vec<PixelSegment> {
    contour_segments(z, level)
        .iter()
        .map(|(a, b)| (layout.pt(a.0, a.1), layout.pt(b.0, b.1)))
        .collect()
}

/// Does the segment `s` pass through the box `b` (left, top, right, bottom; Liang–Barsky
/// clipping)?
pub(super) fn crosses(s: &PixelSegment, b: [i32; 4]) -> bool {
    let ((ax, ay), (bx, by)) = (
        (f64::from(s.0 .0), f64::from(s.0 .1)),
        (f64::from(s.1 .0), f64::from(s.1 .1)),
    );
    let [l, t, r, btm] = b.map(f64::from);
    let (dx, dy) = (bx - ax, by - ay);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, ax - l), (dx, r - ax), (-dy, ay - t), (dy, btm - ay)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    t0 <= t1
}

/// The iso-line z = `level` of `z` on the heat map laid out by `layout` (red on a white halo).
pub(super) fn draw_line(
    root: &Area,
    layout: &Layout,
    z: &[Vec<f64>],
    level: f64,
) -> Result<(), PlotError> {
    let segs = contour_segments(z, level);
    let line = |(a, b): &Segment| vec![layout.pt(a.0, a.1), layout.pt(b.0, b.1)];
    for s in &segs {
        root.draw(&PathElement::new(line(s), WHITE.stroke_width(5)))
            .map_err(de)?;
    }
    for s in &segs {
        root.draw(&PathElement::new(line(s), CONTOUR.stroke_width(3)))
            .map_err(de)?;
    }
    Ok(())
}

/// The iso-line's `label` in a box on the segment that hides the fewest cell values (nothing
/// when the line does not cross the map).
pub(super) fn draw_label(
    root: &Area,
    layout: &Layout,
    z: &[Vec<f64>],
    level: f64,
    label: &str,
) -> Result<(), PlotError> {
    let segs = contour_segments(z, level);
    if segs.is_empty() || label.is_empty() {
        return Ok(());
    }
    let (nx, ny) = (z[0].len(), z.len());
    let s = label_segment(&segs, layout, (nx, ny));
    let (mx, my) = layout.pt((s.0 .0 + s.1 .0) / 2.0, (s.0 .1 + s.1 .1) / 2.0);
    let tw = text_w(label, LABEL_SIZE);
    let (bx0, by0) = (
        (mx - tw / 2 - 4).max(layout.left),
        (my - 10).max(layout.top),
    );
    let (bx1, by1) = (bx0 + tw + 8, by0 + 20);
    root.draw(&Rectangle::new(
        [(bx0, by0), (bx1, by1)],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(de)?;
    root.draw(&Rectangle::new(
        [(bx0, by0), (bx1, by1)],
        CONTOUR.stroke_width(1),
    ))
    .map_err(de)?;
    txt(
        root,
        label,
        ((bx0 + bx1) / 2, (by0 + by1) / 2),
        LABEL_SIZE,
        CONTOUR,
        HPos::Center,
        VPos::Center,
    )
}

/// Where the label goes: preferably a segment midway between cell rows (so the label does not
/// hide a cell value), then one near the plot centre.
fn label_segment(segs: &[Segment], layout: &Layout, (nx, ny): (usize, usize)) -> Segment {
    let (cx, cy) = ((nx as f64 - 1.0) / 2.0, (ny as f64 - 1.0) / 2.0);
    let score = |s: &Segment| {
        let (mx, my) = ((s.0 .0 + s.1 .0) / 2.0, (s.0 .1 + s.1 .1) / 2.0);
        let dy_px = (my - my.round()).abs() * layout.ch;
        let centre = ((mx - cx) / nx as f64).powi(2) + ((my - cy) / ny as f64).powi(2);
        dy_px.min(layout.cell_font * 0.5 + 11.0) - centre
    };
    segs.iter()
        .max_by(|p, q| score(p).total_cmp(&score(q)))
        .copied()
        .unwrap_or(segs[0])
}

/// The contour level on the colour bar (`x0`..`x1`) at pixel `y`, labelled to its right.
pub(super) fn mark_on_bar(
    root: &Area,
    (x0, x1): (i32, i32),
    y: i32,
    label: &str,
) -> Result<(), PlotError> {
    root.draw(&PathElement::new(
        vec![(x0 - 4, y), (x1 + 4, y)],
        CONTOUR.stroke_width(3),
    ))
    .map_err(de)?;
    txt(
        root,
        label,
        (x1 + 7, y),
        LABEL_SIZE,
        CONTOUR,
        HPos::Left,
        VPos::Center,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn a_segment_crosses_a_box_it_passes_through_only() {
        let b = [10, 10, 20, 20];
        assert!(crosses(&((0, 15), (30, 15)), b));
        assert!(crosses(&((15, 0), (15, 12)), b));
        assert!(!crosses(&((0, 0), (30, 5)), b));
        assert!(!crosses(&((0, 25), (9, 30)), b));
    }
}
