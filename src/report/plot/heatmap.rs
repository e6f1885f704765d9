//! Heat maps: one coloured cell per (x, y) pair with its value printed in it, category axes
//! labelled at the cell centres, a viridis colour bar with ticks, and optionally the iso-line
//! of one value (`contour`). Drawn in named steps on a [`Layout`] computed once.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::canvas::{
    self, check_size, de, fmt_num, guarded, padded_range, text_w, txt, txt_rot, x_desc, x_tick,
    Area, AXIS, DESC_SIZE, LABEL_SIZE, MISSING, TEXT,
};
use super::contour;
use super::PlotError;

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
    guarded(|| {
        let layout = Layout::new(grid, width, height)?;
        canvas::svg_document(width, height, |root| {
            canvas::title(root, &grid.title, 12)?;
            layout.draw_cells(root, grid)?;
            layout.draw_axes(root, grid)?;
            if let Some((level, label)) = &layout.contour {
                contour::draw(root, &layout, &grid.z, *level, label)?;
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
    /// Range of the finite values, `None` when there is none.
    zr: Option<(f64, f64)>,
    /// Colour-bar ticks: value and label.
    ticks: Vec<(f64, String)>,
    /// Tick labels of the x and y axes.
    xl: Vec<String>,
    yl: Vec<String>,
    /// The finite contour level and its label.
    contour: Option<(f64, String)>,
}

impl Layout {
    fn new(grid: &Grid, width: u32, height: u32) -> Result<Self, PlotError> {
        let (nx, ny) = (grid.x.len(), grid.y.len());
        let fmt = grid.value_format;
        let zr = padded_range(grid.z.iter().flatten().copied(), 0.0, false);
        let (zmin, zmax) = zr.unwrap_or((0.0, 1.0));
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
        let contour = grid
            .contour
            .as_ref()
            .filter(|c| c.0.is_finite())
            .map(|(l, s)| (*l, s.clone()));
        let cb_label_w = ticks
            .iter()
            .map(|t| text_w(&t.1, LABEL_SIZE))
            .chain(contour.iter().map(|c| text_w(&c.1, LABEL_SIZE)))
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
        let cell_font = (ch * 0.42)
            .min(cw / (max_chars as f64 * 0.56 / 1.24) * 0.85)
            .clamp(7.0, 18.0);
        Ok(Self {
            left,
            right,
            top,
            bottom,
            cw,
            ch,
            cell_font,
            cb_x0,
            zr,
            ticks,
            xl,
            yl,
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

    /// z mapped to [0, 1] over the value range.
    fn norm(&self, v: f64) -> f64 {
        let (zmin, zmax) = self.zr.unwrap_or((0.0, 1.0));
        (v - zmin) / (zmax - zmin)
    }

    /// The cells (colour, white border, value) and the frame around them.
    fn draw_cells(&self, root: &Area, grid: &Grid) -> Result<(), PlotError> {
        let (left, bottom, cw, ch) = (self.left as f64, self.bottom as f64, self.cw, self.ch);
        for (j, row) in grid.z.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                let x0 = (left + i as f64 * cw).round() as i32;
                let x1 = (left + (i + 1) as f64 * cw).round() as i32;
                let y1 = (bottom - j as f64 * ch).round() as i32;
                let y0 = (bottom - (j + 1) as f64 * ch).round() as i32;
                let (fill, label) = if v.is_finite() {
                    (viridis(self.norm(v)), (grid.value_format)(v))
                } else {
                    (MISSING, "–".to_string())
                };
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], fill.filled()))
                    .map_err(de)?;
                root.draw(&Rectangle::new([(x0, y0), (x1, y1)], WHITE.stroke_width(1)))
                    .map_err(de)?;
                txt(
                    root,
                    &label,
                    ((x0 + x1) / 2, (y0 + y1) / 2),
                    self.cell_font,
                    text_on(fill),
                    HPos::Center,
                    VPos::Center,
                )?;
            }
        }
        root.draw(&Rectangle::new(
            [(self.left, self.top), (self.right, self.bottom)],
            AXIS.stroke_width(1),
        ))
        .map_err(de)
    }

    /// Tick labels at the cell centres (thinned when they would overlap) and the axis labels.
    fn draw_axes(&self, root: &Area, grid: &Grid) -> Result<(), PlotError> {
        let (left, bottom) = (self.left, self.bottom);
        let xw = self
            .xl
            .iter()
            .map(|s| text_w(s, LABEL_SIZE))
            .max()
            .unwrap_or(1)
            + 8;
        let xstep = ((xw as f64 / self.cw).ceil() as usize).max(1);
        for (i, s) in self.xl.iter().enumerate().step_by(xstep) {
            x_tick(root, s, self.px(i as f64).round() as i32, bottom)?;
        }
        let ystep = ((18.0 / self.ch).ceil() as usize).max(1);
        for (j, s) in self.yl.iter().enumerate().step_by(ystep) {
            let y = self.py(j as f64).round() as i32;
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
    fn draw_colour_bar(&self, root: &Area, grid: &Grid) -> Result<(), PlotError> {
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
        let (w, _) = root.dim_in_pixel();
        txt_rot(
            root,
            &grid.value_label,
            (w as i32 - 15 - 16, (self.top + self.bottom) / 2),
            DESC_SIZE,
            TEXT,
        )
    }
}

#[cfg(test)]
mod tests {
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
    fn smooth_heatmap() {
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
    }
}
