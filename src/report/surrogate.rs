//! Pictures of a fitted surrogate: for one input the fitted curve with the data points; for two
//! inputs a heat map of the fitted surface on a regular grid over the box (optional contour),
//! and slices — the fitted curve against the first input at each distinct value of the second,
//! with the data points on them. Built on [`super::plot`]; SVG text out, no I/O.

use crate::report::plot::{heatmap_svg, panels_svg, Grid, Panel, PlotError, Series};
use crate::report::sweep::{categories, display};
use crate::surrogate::{Dataset, Input, Model};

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

/// One input: the fitted curve and the data.
pub fn curve_svg(model: &Model, data: &Dataset) -> Result<String, PlotError> {
    let dx = display(&model.inputs[0].name);
    let dy = display(&model.response.name);
    let (cx, cy) = curve(model, 0, &[0.0]);
    let fitted = Series {
        label: "fit".into(),
        x: cx.iter().map(|v| v * dx.scale).collect(),
        y: cy.iter().map(|v| v * dy.scale).collect(),
        dashed: false,
        markers: false,
    };
    let xs: Vec<f64> = data.x.iter().map(|r| r[0] * dx.scale).collect();
    let ys: Vec<f64> = data.y.iter().map(|v| v * dy.scale).collect();
    let panel = Panel::new(
        title(model),
        dx.axis(),
        dy.axis(),
        vec![fitted, data_series("data", &xs, &ys)],
    );
    panels_svg(&[panel], 900, 460)
}

/// Two inputs: slices of the fitted surface (curves against input 0, one per distinct value of
/// input 1 in the data) with the data points.
pub fn slices_svg(model: &Model, data: &Dataset) -> Result<String, PlotError> {
    let dx = display(&model.inputs[0].name);
    let dg = display(&model.inputs[1].name);
    let dy = display(&model.response.name);
    let (levels, _) = categories(&data.x.iter().map(|r| r[1]).collect::<Vec<_>>());
    let mut series: Vec<Series> = levels
        .iter()
        .map(|&g| {
            let (cx, cy) = curve(model, 0, &[0.0, g]);
            Series {
                label: format!("fit, {}", dg.legend(g)),
                x: cx.iter().map(|v| v * dx.scale).collect(),
                y: cy.iter().map(|v| v * dy.scale).collect(),
                dashed: false,
                markers: false,
            }
        })
        .collect();
    let xs: Vec<f64> = data.x.iter().map(|r| r[0] * dx.scale).collect();
    let ys: Vec<f64> = data.y.iter().map(|v| v * dy.scale).collect();
    series.push(data_series("data (sweep)", &xs, &ys));
    let panel = Panel::new(title(model), dx.axis(), dy.axis(), series);
    panels_svg(&[panel], 1000, 560)
}

/// Two inputs: heat map of the fitted surface on `cells` × `cells` points spanning the box
/// (values printed in the cells), with the optional contour `level` (SI).
pub fn surface_svg(model: &Model, cells: usize, level: Option<f64>) -> Result<String, PlotError> {
    let (a, b) = (&model.inputs[0], &model.inputs[1]);
    let (dx, dy, dz) = (
        display(&a.name),
        display(&b.name),
        display(&model.response.name),
    );
    let axis = |i: &Input| -> Vec<f64> {
        (0..cells)
            .map(|k| i.min + (i.max - i.min) * k as f64 / (cells - 1).max(1) as f64)
            .collect()
    };
    let (xs, ys) = (axis(a), axis(b));
    let z = ys
        .iter()
        .map(|&y| {
            xs.iter()
                .map(|&x| model.predict(&[x, y]) * dz.scale)
                .collect()
        })
        .collect();
    let value_format: fn(f64) -> String = if dz.unit == "MPa" {
        |v| format!("{v:.1}")
    } else {
        |v| format!("{v:.3}")
    };
    let g = Grid {
        title: format!("fitted surface: {}", title(model)),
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
    };
    heatmap_svg(&g, 1000, 700)
}
