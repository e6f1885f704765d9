//! Pictures of a fitted surrogate: for one input the fitted curve with the data points; for two
//! inputs a heat map of the fitted surface on a regular grid over the box (optional contour),
//! and slices — the fitted curve against the first input at each distinct value of the second,
//! with the data points on them. Built on [`super::plot`]; SVG text out, no I/O.

use crate::report::plot::{heatmap_svg, panels_svg, CellGrid, Panel, PlotError, Series};
use crate::report::sweep::{categories, display};
use crate::surrogate::{Dataset, Model, ModelInput};

/// Points of a dense curve over the box.
const CURVE_POINTS: usize = 301;

fn data_series(label: &str, x: &[f64], y: &[f64]) -> Series {
    // markers only: a NaN between points breaks the line, single points get a dot
    let (mut sx, mut sy) = (vec![], vec![]);
    for (a, b) in x.iter().zip(y) {
        sx.extend([*a, f64::NAN]);
        sy.extend([*b, f64::NAN]);
    }
    Series {
        label: label.into(),
        x: sx,
        y: sy,
        dashed: false,
        markers: true,
        colour: None,
    }
}

fn title(model: &Model) -> String {
    let q = &model.quality;
    format!(
        "{} — {}, CV RRMSE {:.2} % ({}), R² {:.4}",
        display(&model.response.name).label,
        model.describe(),
        q.cv_rrmse_pct,
        q.rating.name(),
        q.r2
    )
}

/// Fitted curve against input `j` at fixed other inputs `base`, sampled over the box.
fn curve(model: &Model, j: usize, base: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let i = &model.inputs[j];
    (0..CURVE_POINTS)
        .map(|k| {
            let x = i.min + (i.max - i.min) * k as f64 / (CURVE_POINTS - 1) as f64;
            let mut p = base.to_vec();
            p[j] = x;
            (x, model.predict(&p))
        })
        .unzip()
}

/// One input: the fitted curve and the data; the title names the `filters` (column, SI value)
/// the data was selected with, e.g. "at m = 57 kg".
pub(crate) fn curve_svg(
    model: &Model,
    data: &Dataset,
    filters: &[(String, f64)],
) -> Result<String, PlotError> {
    let dx = display(&model.inputs[0].name);
    let dy = display(&model.response.name);
    let (cx, cy) = curve(model, 0, &[0.0]);
    let fitted = Series {
        label: "fit".into(),
        x: cx.iter().map(|v| v * dx.scale).collect(),
        y: cy.iter().map(|v| v * dy.scale).collect(),
        dashed: false,
        markers: false,
        colour: None,
    };
    let xs: Vec<f64> = data.x.iter().map(|r| r[0] * dx.scale).collect();
    let ys: Vec<f64> = data.y.iter().map(|v| v * dy.scale).collect();
    let at: Vec<String> = filters.iter().map(|(c, v)| display(c).legend(*v)).collect();
    let title = if at.is_empty() {
        title(model)
    } else {
        format!("{} — at {}", title(model), at.join(", "))
    };
    let panel = Panel::new(
        title,
        dx.axis(),
        dy.axis(),
        vec![fitted, data_series("data", &xs, &ys)],
    );
    panels_svg(&[panel], 900, 460)
}

/// Two inputs: slices of the fitted surface (curves against input 0, one per distinct value of
/// input 1 in the data), each with its data points as dots in the slice's colour (one series:
/// the curve, then every point as a piece of its own, which the plot draws as a dot).
pub(crate) fn slices_svg(model: &Model, data: &Dataset) -> Result<String, PlotError> {
    let dx = display(&model.inputs[0].name);
    let dg = display(&model.inputs[1].name);
    let dy = display(&model.response.name);
    let (levels, slice_of) = categories(&data.x.iter().map(|r| r[1]).collect::<Vec<_>>());
    let series: Vec<Series> = levels
        .iter()
        .enumerate()
        .map(|(k, &g)| {
            let (cx, cy) = curve(model, 0, &[0.0, g]);
            let mut x: Vec<f64> = cx.iter().map(|v| v * dx.scale).collect();
            let mut y: Vec<f64> = cy.iter().map(|v| v * dy.scale).collect();
            for (r, _) in slice_of.iter().enumerate().filter(|(_, s)| **s == Some(k)) {
                x.extend([f64::NAN, data.x[r][0] * dx.scale]);
                y.extend([f64::NAN, data.y[r] * dy.scale]);
            }
            Series {
                label: format!("{}: fit, dots data", dg.legend(g)),
                x,
                y,
                dashed: false,
                markers: false,
                colour: None,
            }
        })
        .collect();
    let panel = Panel::new(title(model), dx.axis(), dy.axis(), series);
    panels_svg(&[panel], 1000, 560)
}

/// The fitted surface on `cells` × `cells` points spanning the box: both axes and the
/// predictions (SI), one row per value of the second input.
fn surface_grid(model: &Model, cells: usize) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let axis = |i: &ModelInput| -> Vec<f64> {
        (0..cells)
            .map(|k| i.min + (i.max - i.min) * k as f64 / (cells - 1).max(1) as f64)
            .collect()
    };
    let (xs, ys) = (axis(&model.inputs[0]), axis(&model.inputs[1]));
    let z = ys
        .iter()
        .map(|&y| xs.iter().map(|&x| model.predict(&[x, y])).collect())
        .collect();
    (xs, ys, z)
}

/// The range `(min, max)` (SI) of the surface [`surface_svg`] draws on `cells` × `cells`
/// points, when the contour `level` lies outside it, so that no iso-line can be drawn.
pub(crate) fn contour_outside(model: &Model, cells: usize, level: f64) -> Option<(f64, f64)> {
    let (_, _, z) = surface_grid(model, cells);
    let (lo, hi) = z
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    (!(lo..=hi).contains(&level)).then_some((lo, hi))
}

/// Two inputs: heat map of the fitted surface on `cells` × `cells` points spanning the box
/// (values printed in the cells), with the optional contour `level` (SI); a level outside the
/// surface's range is named in the title, as no iso-line shows it.
pub(crate) fn surface_svg(
    model: &Model,
    cells: usize,
    level: Option<f64>,
) -> Result<String, PlotError> {
    let (a, b) = (&model.inputs[0], &model.inputs[1]);
    let (dx, dy, dz) = (
        display(&a.name),
        display(&b.name),
        display(&model.response.name),
    );
    let (xs, ys, z) = surface_grid(model, cells);
    let z: Vec<Vec<f64>> = z
        .into_iter()
        .map(|row| row.into_iter().map(|v| v * dz.scale).collect())
        .collect();
    let value_format: fn(f64) -> String = if dz.unit == "MPa" {
        |v| format!("{v:.1}")
    } else {
        |v| format!("{v:.3}")
    };
    let outside = level.filter(|&l| contour_outside(model, cells, l).is_some());
    let g = CellGrid {
        title: match outside {
            None => format!("fitted surface: {}", title(model)),
            Some(l) => format!(
                "fitted surface: {} (no iso-line: {} is outside it)",
                title(model),
                dz.legend(l)
            ),
        },
        x_label: dx.axis(),
        y_label: dy.axis(),
        value_label: dz.axis(),
        x: xs.iter().map(|v| v * dx.scale).collect(),
        y: ys.iter().map(|v| v * dy.scale).collect(),
        z,
        value_format,
        contour: level.map(|c| {
            let l = c * dz.scale;
            (l, format!("{} = {}", dz.symbol, value_format(l)))
        }),
        // a regular grid over the box: round ticks, not the sampled values
        continuous: true,
        scale: None,
    };
    heatmap_svg(&g, 1000, 700)
}
