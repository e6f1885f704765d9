//! Heat maps: one coloured cell per (x, y) pair with its value printed in it, category axes
//! labelled at the cell centres, a viridis colour bar with ticks, and optionally the iso-line
//! of one value (`contour`). Drawn in named steps on a [`Layout`] computed once.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{
    self, check_size, de, guarded, nice_ticks, padded_range, text_w, txt, txt_rot, x_desc, x_tick,
    Area, AXIS, DESC_SIZE, LABEL_SIZE, MISSING, TEXT,
};
use super::contour;
use super::PlotError;

/// Data of a heat map. `z[iy][ix]` is the value at (`x[ix]`, `y[iy]`); NaN is
/// "missing" (grey cell, printed as "–"). The x and y values label the cell
/// columns/rows and need not be uniform (cells are equal-sized categories);
/// the first y value is the bottom row.
#[derive(Clone, Debug)]
pub struct CellGrid {
    /// The figure's title.
    pub title: String,
    /// The x axis' label.
    pub x_label: String,
    /// The y axis' label.
    pub y_label: String,
    /// Label of the colour bar, e.g. "peak pressure (MPa)".
    pub value_label: String,
    /// The values labelling the columns.
    pub x: Vec<f64>,
    /// The values labelling the rows (the first is the bottom row).
    pub y: Vec<f64>,
    /// The cell values, `z[row][column]` (NaN: missing).
    pub z: Vec<Vec<f64>>,
    /// Formats a z value for the cells and the colour bar.
    pub value_format: fn(f64) -> String,
    /// Draw the iso-line z = level (linear interpolation between cell centres) and label it.
    pub contour: Option<(f64, String)>,
    /// The x and y values sample a continuous, evenly spaced axis (a fitted surface): the axes
    /// get ticks at round values between the cell centres instead of one label per cell.
    pub continuous: bool,
    /// The range of the colour scale, `(low, high)`, from what the values mean (a peak pressure
    /// from 0 to pmax): values beyond it take its end colours. `None`: the values' own range.
    pub scale: Option<(f64, f64)>,
}

/// The colour scale's range: the grid's own scale where it gives one, else the values' range.
fn colour_range(grid: &CellGrid) -> Option<(f64, f64)> {
    match grid.scale {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && hi > lo => Some((lo, hi)),
        _ => padded_range(grid.z.iter().flatten().copied(), 0.0, false),
    }
}

/// The colour bar's ticks at round values from `zmin` to `zmax`, labelled in one format.
fn colour_bar_labels(zmin: f64, zmax: f64) -> Vec<(f64, String)> {
    let ticks = colour_bar_ticks(zmin, zmax);
    let d = canvas::ticks_decimals(&ticks);
    ticks
        .into_iter()
        .map(|v| (v, canvas::fixed(v, d)))
        .collect()
}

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

/// Black or white text, whichever reads on `c`.
fn text_on(c: RGBColor) -> RGBColor {
    let lum = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
    if lum > 140.0 {
        RGBColor(0, 0, 0)
    } else {
        WHITE
    }
}

/// Draw a heat map of `grid` as an SVG of `width` x `height` pixels: one cell per
/// (x, y) value pair coloured by z (viridis, colour bar on the right), the value
/// printed in each cell with `value_format` (dark text on light cells, white on
/// dark), missing values grey with "–", and the optional contour line.
pub fn heatmap_svg(grid: &CellGrid, width: u32, height: u32) -> Result<String, PlotError> {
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
    guarded(|| {
        let layout = Layout::new(grid, width, height)?;
        canvas::svg_document(width, height, |root| {
            canvas::title(root, &grid.title, 12)?;
            layout.draw_cells(root, grid)?;
            layout.draw_axes(root, grid)?;
            // the values are written over the iso-line (on a patch of their cell's colour), so
            // that the line never makes the numbers near the limit unreadable
            if let Some((level, label)) = &layout.contour {
                contour::draw_line(root, &layout, &grid.z, *level)?;
                let line = contour::pixel_segments(&layout, &grid.z, *level);
                layout.draw_values(root, grid, &line)?;
                contour::draw_label(root, &layout, &grid.z, *level, label)?;
            } else {
                layout.draw_values(root, grid, &[])?;
            }
            layout.draw_colour_bar(root, grid)
        })
    })
}

/// Where everything of a heat map goes, in pixels, and the value scale.
pub(super) struct Layout {
    /// The cell area: `left`..`right` x `top`..`bottom`.
    pub(super) left: i32,
    pub(super) right: i32,
    pub(super) top: i32,
    pub(super) bottom: i32,
    /// Cell width and height.
    pub(super) cw: f64,
    pub(super) ch: f64,
    /// Font size of the cell values.
    pub(super) cell_font: f64,
    /// Left edge of the colour bar.
    cb_x0: i32,
    /// Width of the widest label right of the colour bar (ticks, contour level).
    cb_label_w: i32,
    /// Range of the finite values, `None` when there is none.
    zr: Option<(f64, f64)>,
    /// Colour-bar ticks: value and label.
    ticks: Vec<(f64, String)>,
    /// Ticks of the x and y axes: index coordinate (cell `i` is centred at `i`) and label.
    xt: Vec<(f64, String)>,
    yt: Vec<(f64, String)>,
    /// The finite contour level and its label.
    contour: Option<(f64, String)>,
}

/// The font size of the cells' values: the widest value fits its cell's width, the height
/// takes 42 % of the cell, between 7 and 18 px.
fn cell_font(grid: &CellGrid, cw: f64, ch: f64) -> f64 {
    let fmt = grid.value_format;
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
    (ch * 0.42)
        .min(cw / (max_chars as f64 * 0.56 / 1.24) * 0.85)
        .clamp(7.0, 18.0)
}

impl Layout {
    fn new(grid: &CellGrid, width: u32, height: u32) -> Result<Self, PlotError> {
        let (nx, ny) = (grid.x.len(), grid.y.len());
        let zr = colour_range(grid);
        let (zmin, zmax) = zr.unwrap_or((0.0, 1.0));
        let xt = axis_ticks(&grid.x, grid.continuous);
        let yt = axis_ticks(&grid.y, grid.continuous);
        let (w, h) = (width as i32, height as i32);

        // colour-bar ticks at round values inside the value range
        let ticks = if zr.is_some() {
            colour_bar_labels(zmin, zmax)
        } else {
            Vec::new()
        };
        let contour = grid
            .contour
            .as_ref()
            .filter(|c| c.0.is_finite())
            .map(|(l, s)| (*l, s.clone()));
        // a contour level outside the values is not marked on the bar, so its label takes no
        // room there (the bar's own label stays next to the tick labels)
        let cb_label_w = ticks
            .iter()
            .map(|t| text_w(&t.1, LABEL_SIZE))
            .chain(
                contour
                    .iter()
                    .filter(|c| zr.is_some_and(|(lo, hi)| c.0 >= lo && c.0 <= hi))
                    .map(|c| text_w(&c.1, LABEL_SIZE)),
            )
            .max()
            .unwrap_or(0);

        let top = if grid.title.is_empty() { 15 } else { 45 };
        let bottom = h - 62;
        let y_tick_w = yt
            .iter()
            .map(|t| text_w(&t.1, LABEL_SIZE))
            .max()
            .unwrap_or(0);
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
        let cell_font = cell_font(grid, cw, ch);
        Ok(Self {
            left,
            right,
            top,
            bottom,
            cw,
            ch,
            cell_font,
            cb_x0,
            cb_label_w,
            zr,
            ticks,
            xt,
            yt,
            contour,
        })
    }

    /// Pixel x of index coordinate `i` (cell `i` has its centre at `i`).
    fn px(&self, i: f64) -> f64 {
        self.left as f64 + (i + 0.5) * self.cw
    }

    /// Pixel y of index coordinate `j` (row 0 at the bottom).
    fn py(&self, j: f64) -> f64 {
        self.bottom as f64 - (j + 0.5) * self.ch
    }

    /// The pixel of index coordinates (`i`, `j`).
    pub(super) fn pt(&self, i: f64, j: f64) -> (i32, i32) {
        (self.px(i).round() as i32, self.py(j).round() as i32)
    }

    /// z mapped to [0, 1] over the value range (the scale's ends beyond it).
    fn norm(&self, v: f64) -> f64 {
        let (zmin, zmax) = self.zr.unwrap_or((0.0, 1.0));
        ((v - zmin) / (zmax - zmin)).clamp(0.0, 1.0)
    }

    /// Pixel corners of cell (`i`, `j`): (x0, y0) top left, (x1, y1) bottom right.
    fn cell_box(&self, i: usize, j: usize) -> (i32, i32, i32, i32) {
        let (left, bottom, cw, ch) = (self.left as f64, self.bottom as f64, self.cw, self.ch);
        (
            (left + i as f64 * cw).round() as i32,
            (bottom - (j + 1) as f64 * ch).round() as i32,
            (left + (i + 1) as f64 * cw).round() as i32,
            (bottom - j as f64 * ch).round() as i32,
        )
    }

    /// Fill colour of a cell of value `v`.
    fn fill(&self, v: f64) -> RGBColor {
        if v.is_finite() {
            viridis(self.norm(v))
        } else {
            MISSING
        }
    }

    /// The cells (colour, white border) and the frame around them.
    fn draw_cells(&self, root: &Area, grid: &CellGrid) -> Result<(), PlotError> {
        for (j, row) in grid.z.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let (x0, y0, x1, y1) = self.cell_box(i, j);
                let fill = self.fill(v);
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))
                    .map_err(de)?;
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.stroke_width(1)))
                    .map_err(de)?;
            }
        }
        root.draw(&Rectangle::new(
            [(self.left, self.top), (self.right, self.bottom)],
            AXIS.stroke_width(1),
        ))
        .map_err(de)
    }

    /// The value of every cell at its centre, on a patch of the cell's colour just large
    /// enough for the text (so a line drawn before stays visible around it); where the iso-line
    /// (`line`, pixel segments) passes through that patch, the value moves within
    /// its cell to the nearest place clear of the line (a value with a line through it reads as
    /// crossed out), staying at the centre when no place is clear.
    fn draw_values(
        &self,
        root: &Area,
        grid: &CellGrid,
        line: &[contour::PixelSegment],
    ) -> Result<(), PlotError> {
        for (j, row) in grid.z.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let (x0, y0, x1, y1) = self.cell_box(i, j);
                let fill = self.fill(v);
                let label = if v.is_finite() {
                    (grid.value_format)(v)
                } else {
                    "–".to_string()
                };
                let (hw, hh) = (
                    text_w(&label, self.cell_font) / 2 + 2,
                    (self.cell_font * 0.5).ceil() as i32,
                );
                let centre = ((x0 + x1) / 2, (y0 + y1) / 2);
                let clear = |(cx, cy): (i32, i32)| {
                    let b = [cx - hw - 2, cy - hh - 2, cx + hw + 2, cy + hh + 2];
                    !line.iter().any(|s| contour::crosses(s, b))
                };
                let room = (
                    ((x1 - x0) / 2 - hw - 3).max(0),
                    ((y1 - y0) / 2 - hh - 3).max(0),
                );
                // the nearest clear place: offsets within the cell, nearest first
                let mut offsets: Vec<(i32, i32)> = (-room.0..=room.0)
                    .step_by(3)
                    .flat_map(|dx| (-room.1..=room.1).step_by(3).map(move |dy| (dx, dy)))
                    .collect();
                offsets.sort_by_key(|&(dx, dy)| dx * dx + dy * dy);
                let (cx, cy) = std::iter::once((0, 0))
                    .chain(offsets)
                    .map(|(dx, dy)| (centre.0 + dx, centre.1 + dy))
                    .find(|&p| clear(p))
                    .unwrap_or(centre);
                root.draw(&Rectangle::new(
                    [(cx - hw, cy - hh), (cx + hw, cy + hh)],
                    fill.filled(),
                ))
                .map_err(de)?;
                txt(
                    root,
                    &label,
                    (cx, cy),
                    self.cell_font,
                    text_on(fill),
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }
        Ok(())
    }

    /// Tick labels at the cell centres (thinned when they would overlap) and the axis labels.
    fn draw_axes(&self, root: &Area, grid: &CellGrid) -> Result<(), PlotError> {
        let (left, bottom) = (self.left, self.bottom);
        // thinned so that neighbouring labels do not overlap
        let xw = self
            .xt
            .iter()
            .map(|t| text_w(&t.1, LABEL_SIZE))
            .max()
            .unwrap_or(1)
            + 8;
        let gap = |t: &[(f64, String)]| t.get(1).map_or(1.0, |b| (b.0 - t[0].0).abs());
        let xstep = ((xw as f64 / (self.cw * gap(&self.xt))).ceil() as usize).max(1);
        for (i, s) in self.xt.iter().step_by(xstep) {
            x_tick(root, s, self.px(*i).round() as i32, bottom)?;
        }
        let ystep = ((18.0 / (self.ch * gap(&self.yt))).ceil() as usize).max(1);
        for (j, s) in self.yt.iter().step_by(ystep) {
            let y = self.py(*j).round() as i32;
            root.draw(&PathElement::new(vec![(left - 5, y), (left, y)], AXIS))
                .map_err(de)?;
            txt(
                root,
                s,
                (left - 8, y),
                LABEL_SIZE,
                TEXT,
                HPos::Right,
                VPos::Center,
            )?;
        }
        x_desc(root, &grid.x_label, left, self.right)?;
        txt_rot(
            root,
            &grid.y_label,
            (15, (self.top + bottom) / 2),
            DESC_SIZE,
            TEXT,
        )
    }

    /// The colour bar with its ticks and the contour level marked on it (or "no values"), and
    /// its label.
    fn draw_colour_bar(&self, root: &Area, grid: &CellGrid) -> Result<(), PlotError> {
        let (cb_x0, cb_x1, cb_y0, cb_y1) = (self.cb_x0, self.cb_x0 + 18, self.top, self.bottom);
        if let Some((zmin, zmax)) = self.zr {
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
                AXIS.stroke_width(1),
            ))
            .map_err(de)?;
            let ypix = |v: f64| cb_y1 - ((cb_y1 - cb_y0) as f64 * self.norm(v)).round() as i32;
            let cy = self
                .contour
                .as_ref()
                .filter(|c| c.0 >= zmin && c.0 <= zmax)
                .map(|c| ypix(c.0));
            for (v, s) in &self.ticks {
                let y = ypix(*v);
                root.draw(&PathElement::new(vec![(cb_x1, y), (cb_x1 + 4, y)], AXIS))
                    .map_err(de)?;
                if cy.is_none_or(|cy| (cy - y).abs() > 15) {
                    txt(
                        root,
                        s,
                        (cb_x1 + 7, y),
                        LABEL_SIZE,
                        TEXT,
                        HPos::Left,
                        VPos::Center,
                    )?;
                }
            }
            if let (Some(y), Some((_, label))) = (cy, &self.contour) {
                contour::mark_on_bar(root, (cb_x0, cb_x1), y, label)?;
            }
        } else {
            txt(
                root,
                "no values",
                (cb_x0, self.top),
                LABEL_SIZE,
                TEXT,
                HPos::Left,
                VPos::Top,
            )?;
        }
        txt_rot(
            root,
            &grid.value_label,
            (
                cb_x1 + 7 + self.cb_label_w + 8,
                (self.top + self.bottom) / 2,
            ),
            DESC_SIZE,
            TEXT,
        )
    }
}

/// Most ticks on a continuous heat-map axis.
const AXIS_TICKS: usize = 8;

/// Ticks of a heat-map axis with cell values `v`, as (index coordinate, label): one per cell
/// (the category's value), or for a `continuous` axis of evenly spaced values round values
/// placed by linear interpolation between the cell centres.
fn axis_ticks(v: &[f64], continuous: bool) -> Vec<(f64, String)> {
    // One format for the axis: the decimals that give every cell's value four significant
    // digits.
    let per_cell = || {
        let d = canvas::values_decimals(v, 4);
        v.iter()
            .enumerate()
            .map(|(i, &x)| (i as f64, canvas::fixed(x, d)))
            .collect()
    };
    let (Some(&first), Some(&last)) = (v.first(), v.last()) else {
        return Vec::new();
    };
    let span = last - first;
    if !continuous || v.len() < 2 || !span.is_finite() || span == 0.0 {
        return per_cell();
    }
    let cells = (v.len() - 1) as f64;
    // the cells reach half a cell beyond the first and last centres
    let half = span / cells / 2.0;
    let (lo, hi) = if span > 0.0 {
        (first - half, last + half)
    } else {
        (last + half, first - half)
    };
    let ticks = nice_ticks(lo, hi, AXIS_TICKS);
    let d = canvas::ticks_decimals(&ticks);
    ticks
        .into_iter()
        .map(|t| ((t - first) / span * cells, canvas::fixed(t, d)))
        .collect()
}

/// Most ticks on a colour bar.
const COLOUR_BAR_TICKS: usize = 6;

/// Round tick values (1, 2, 2.5 or 5 × 10ⁿ apart) inside [`zmin`, `zmax`]; when fewer than two
/// round values fall inside (a very narrow range), the two ends.
pub(super) fn colour_bar_ticks(zmin: f64, zmax: f64) -> Vec<f64> {
    let ticks = nice_ticks(zmin, zmax, COLOUR_BAR_TICKS);
    if ticks.len() >= 2 {
        ticks
    } else {
        vec![zmin, zmax]
    }
}

#[cfg(test)]
mod tests {
    use super::super::canvas::fmt_num;
    use super::super::fixtures::{assert_has, grid};
    use super::*;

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
        let g = CellGrid {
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
        let g = CellGrid {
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

    /// `v` is a whole multiple of a 1, 2, 2.5 or 5 × 10ⁿ step of at least `span / 10`.
    fn is_round(v: f64, step: f64) -> bool {
        let mant = step / 10f64.powf(step.log10().floor());
        [1.0, 2.0, 2.5, 5.0, 10.0]
            .iter()
            .any(|m| (mant - m).abs() < 1e-9)
            && ((v / step) - (v / step).round()).abs() < 1e-9
    }

    #[test]
    fn colour_bar_ticks_are_round() {
        // Fig. 6's range, 4.09 … 31.09 MPa: round ticks, not 4.09, 10.84, 17.59, …
        let t = colour_bar_ticks(4.09, 31.09);
        assert_eq!(t, [5.0, 10.0, 15.0, 20.0, 25.0, 30.0]);
        for (lo, hi) in [
            (0.041, 0.221),
            (4.09, 31.09),
            (-3.0, 17.0),
            (1234.0, 1299.0),
        ] {
            let t = colour_bar_ticks(lo, hi);
            assert!(t.len() >= 2, "{lo}..{hi}: {t:?}");
            let step = t[1] - t[0];
            for v in &t {
                assert!(*v >= lo && *v <= hi, "{v} outside {lo}..{hi}");
                assert!(is_round(*v, step), "{v} (step {step}) is not round");
            }
        }
        let labels: Vec<String> = colour_bar_ticks(0.041, 0.221)
            .iter()
            .map(|&v| fmt_num(v))
            .collect();
        assert_eq!(labels, ["0.05", "0.1", "0.15", "0.2"]);
        // no span (nice_ticks gives nothing): the ends
        assert_eq!(colour_bar_ticks(2.0, 2.0), [2.0, 2.0]);
    }

    #[test]
    fn continuous_axes_tick_round_values() {
        // the fit surface's mass axis: 15 points over 17 … 57 kg (54.14 kg was a label)
        let masses: Vec<f64> = (0..15).map(|k| 17.0 + 40.0 * k as f64 / 14.0).collect();
        let t = axis_ticks(&masses, true);
        let labels: Vec<&str> = t.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["20", "30", "40", "50"]);
        // 20 kg lies (20 − 17) / (40 / 14) = 1.05 cells from the first centre
        assert!((t[0].0 - 1.05).abs() < 1e-12);
        // categories keep one label per cell
        let t = axis_ticks(&masses, false);
        assert_eq!(t.len(), 15);
        assert_eq!(t[13].1, "54.14");
        // the SVG carries the round labels and none of the grid values
        let g = CellGrid {
            x: masses.clone(),
            y: masses.clone(),
            z: vec![vec![1.0; 15]; 15],
            continuous: true,
            scale: None,
            ..grid()
        };
        let svg = heatmap_svg(&g, 1000, 700).unwrap();
        assert!(svg.contains("\n50\n") && !svg.contains("54.14"));
    }

    #[test]
    fn values_are_written_over_the_contour() {
        let svg = heatmap_svg(&grid(), 900, 560).unwrap();
        // the contour's segments, then its mark on the colour bar (the last one)
        let red: Vec<usize> = svg
            .match_indices("stroke=\"#E61414\" stroke-width=\"3\"")
            .map(|m| m.0)
            .collect();
        assert!(red.len() >= 3, "contour segments and the bar mark");
        let last_line = red[red.len() - 2];
        for row in &grid().z {
            for v in row.iter().filter(|v| v.is_finite()) {
                let s = format!(">\n{}\n<", (grid().value_format)(*v));
                let at = svg.find(&s).unwrap_or_else(|| panic!("no value {s}"));
                assert!(at > last_line, "value {s} drawn under the contour");
            }
        }
    }

    #[test]
    fn colour_bar_label_sits_next_to_its_labels() {
        // a contour level outside the values (no mark on the bar) takes no room: the bar's
        // label is right of the tick labels, not where a long contour label would end
        let mut g = grid();
        g.contour = Some((1e9, "a very long contour label that is not drawn".into()));
        let l = Layout::new(&g, 900, 560).unwrap();
        let widest_tick = l
            .ticks
            .iter()
            .map(|t| text_w(&t.1, LABEL_SIZE))
            .max()
            .unwrap();
        assert_eq!(l.cb_label_w, widest_tick);
        let svg = heatmap_svg(&g, 900, 560).unwrap();
        assert!(!svg.contains("a very long contour label"));
    }

    #[test]
    fn smooth_heatmap() {
        let x: Vec<f64> = (0..12).map(|i| 1.0 + i as f64 * 0.5).collect();
        let y: Vec<f64> = (0..9).map(|j| 0.1 + j as f64 * 0.1).collect();
        let z = y
            .iter()
            .map(|&v| x.iter().map(|&d| 4e6 + 6e7 * v * v / d).collect())
            .collect();
        let g = CellGrid { x, y, z, ..grid() };
        let svg = heatmap_svg(&g, 900, 600).unwrap();
        assert!(svg.contains("pmax"));
        std::fs::write("/tmp/plot-heatmap2.svg", &svg).unwrap();
    }
}
