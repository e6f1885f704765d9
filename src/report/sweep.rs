//! Plots of sweep results (the CSV of `advisor sweep`, read as a [`Table`]): line plots with one
//! curve per value of a grouping column, and heat maps with the value printed in each cell. Text
//! in, SVG out; no I/O. Columns are shown in readable units (MPa, mm, ms) chosen from their SI
//! suffix.

use super::plot::{fmt_num, heatmap_svg, panels_svg, Grid, Panel, PlotError, Series};
use crate::numerics::table::{column_suffix, Table, TableError};

/// Why a sweep plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum SweepPlotError {
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Plot(#[from] PlotError),
}

/// How a column is shown: axis label, legend symbol, unit and the factor from SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Display {
    pub label: String,
    pub symbol: String,
    pub unit: &'static str,
    pub scale: f64,
}

impl Display {
    /// `label (unit)`.
    pub fn axis(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }

    /// `symbol = value unit` for a legend.
    pub fn legend(&self, si: f64) -> String {
        format!(
            "{} = {} {}",
            self.symbol,
            fmt_num(si * self.scale),
            self.unit
        )
        .trim_end()
        .to_string()
    }
}

/// Readable units for a sweep column.
pub fn display(column: &str) -> Display {
    let known: &[(&str, &str, &str, &'static str, f64)] = &[
        ("mass_kg", "mass m", "m", "kg", 1.0),
        ("opening_m", "spool opening x_v", "x_v", "mm", 1e3),
        (
            "response_time_s",
            "spool response time t_sp",
            "t_sp",
            "ms",
            1e3,
        ),
        ("pump_pressure_pa", "pump pressure p_s", "p_s", "MPa", 1e-6),
        ("area_a_m2", "cap-end area S1", "S1", "mm²", 1e6),
        ("area_b_m2", "rod-end area S2", "S2", "mm²", 1e6),
        ("steady_speed_m_s", "steady speed v", "v", "m/s", 1.0),
        ("braking_time_s", "braking time t_b", "t_b", "s", 1.0),
        ("peak_pressure_pa", "peak pressure", "p_max", "MPa", 1e-6),
        ("min_pressure_pa", "minimum pressure", "p_min", "MPa", 1e-6),
        ("stopping_distance_m", "stopping distance", "s", "mm", 1e3),
        ("speed_fluctuations", "speed fluctuations", "n", "", 1.0),
    ];
    if let Some(&(_, label, symbol, unit, scale)) = known.iter().find(|k| k.0 == column) {
        return Display {
            label: label.into(),
            symbol: symbol.into(),
            unit,
            scale,
        };
    }
    let (unit, scale, stem) = column_suffix(column)
        .and_then(|(suffix, dim)| {
            let (unit, scale) = dim.display_unit();
            column
                .strip_suffix(suffix)
                .map(|stem| (unit, scale, stem.to_string()))
        })
        .unwrap_or(("", 1.0, column.to_string()));
    let label = stem.replace('_', " ");
    Display {
        symbol: label.clone(),
        label,
        unit,
        scale,
    }
}

/// One line-plot panel per `ys` column: `y` against `x`, one curve per distinct value of
/// `group` (in order of appearance), points sorted by x; failed points are left out.
pub fn line_panels(
    t: &Table,
    title: &str,
    x: &str,
    ys: &[String],
    group: Option<&str>,
) -> Result<Vec<Panel>, TableError> {
    let ix = t.column(x)?;
    let ig = group.map(|g| t.column(g)).transpose()?;
    let dx = display(x);
    let dg = group.map(display);
    let mut panels = Vec::new();
    for (k, y) in ys.iter().enumerate() {
        let iy = t.column(y)?;
        let dy = display(y);
        let mut groups: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for r in 0..t.rows.len() {
            let key = ig.map_or(String::new(), |g| t.rows[r][g].clone());
            let (xv, yv) = (t.value(r, ix) * dx.scale, t.value(r, iy) * dy.scale);
            let pts = match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => &mut g.1,
                None => {
                    groups.push((key, Vec::new()));
                    &mut groups.last_mut().expect("just pushed").1
                }
            };
            if xv.is_finite() && yv.is_finite() {
                pts.push((xv, yv));
            }
        }
        let series = groups
            .into_iter()
            .filter(|g| !g.1.is_empty())
            .map(|(key, mut pts)| {
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let label = match (&dg, key.parse::<f64>()) {
                    (Some(d), Ok(v)) => d.legend(v),
                    (Some(d), Err(_)) => format!("{} = {key}", d.symbol),
                    (None, _) => dy.label.clone(),
                };
                Series {
                    label,
                    x: pts.iter().map(|p| p.0).collect(),
                    y: pts.iter().map(|p| p.1).collect(),
                    dashed: false,
                    markers: true,
                }
            })
            .collect();
        let letter = if ys.len() > 1 {
            format!("({}) ", (b'a' + k as u8) as char)
        } else {
            String::new()
        };
        panels.push(Panel::new(
            format!(
                "{letter}{title}{}{}",
                if title.is_empty() { "" } else { ": " },
                dy.label
            ),
            dx.axis(),
            dy.axis(),
            series,
        ));
    }
    Ok(panels)
}

/// Line plots as SVG.
pub fn lines_svg(
    t: &Table,
    title: &str,
    x: &str,
    ys: &[String],
    group: Option<&str>,
) -> Result<String, SweepPlotError> {
    let panels = line_panels(t, title, x, ys, group)?;
    Ok(panels_svg(&panels, 900, 420)?)
}

/// Distinct values of `v` after merging those within a relative 1e-4 of each other (a steady
/// speed is a function of the opening alone, up to solver noise), ascending, with each
/// input's category index.
pub fn categories(v: &[f64]) -> (Vec<f64>, Vec<Option<usize>>) {
    let mut sorted: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1e-300);
    let mut cats: Vec<Vec<f64>> = Vec::new();
    for x in sorted {
        match cats.last_mut() {
            Some(c) if close(c[0], x) => c.push(x),
            _ => cats.push(vec![x]),
        }
    }
    let reps: Vec<f64> = cats
        .iter()
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    let idx = v
        .iter()
        .map(|&x| {
            x.is_finite()
                .then(|| reps.iter().position(|&r| close(r, x)))
                .flatten()
        })
        .collect();
    (reps, idx)
}

/// Heat map of `z` over the categories of `x` (columns) and `y` (rows), value in each cell,
/// optional contour at `contour` (SI, same column as z).
pub fn heatmap(
    t: &Table,
    title: &str,
    x: &str,
    y: &str,
    z: &str,
    contour: Option<f64>,
) -> Result<String, SweepPlotError> {
    let (ix, iy, iz) = (t.column(x)?, t.column(y)?, t.column(z)?);
    let col = |i: usize| (0..t.rows.len()).map(|r| t.value(r, i)).collect::<Vec<_>>();
    let (xs, xi) = categories(&col(ix));
    let (ys, yi) = categories(&col(iy));
    let (dx, dy, dz) = (display(x), display(y), display(z));
    let mut grid = vec![vec![f64::NAN; xs.len()]; ys.len()];
    for r in 0..t.rows.len() {
        if let (Some(a), Some(b)) = (xi[r], yi[r]) {
            grid[b][a] = t.value(r, iz) * dz.scale;
        }
    }
    let value_format: fn(f64) -> String = if dz.unit == "MPa" {
        |v| format!("{v:.2}")
    } else {
        |v| format!("{v:.3}")
    };
    let g = Grid {
        title: title.into(),
        x_label: dx.axis(),
        y_label: dy.axis(),
        value_label: dz.axis(),
        x: xs.iter().map(|v| v * dx.scale).collect(),
        y: ys.iter().map(|v| v * dy.scale).collect(),
        z: grid,
        value_format,
        contour: contour.map(|c| {
            let level = c * dz.scale;
            (level, format!("{} = {}", dz.symbol, value_format(level)))
        }),
    };
    Ok(heatmap_svg(&g, 900, 560)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "mass_kg,opening_m,steady_speed_m_s,braking_time_s,error\n\
        17,0.00012,0.31137,0.04,\n17,0.00022,0.55749,0.05,\n\
        57,0.00012,0.311370001,0.12,\n57,0.00022,,,\"end of stroke\"\n";

    #[test]
    fn categories_merge_solver_noise() {
        let (c, i) = categories(&[0.31137, 0.55749, 0.311370001, f64::NAN]);
        assert_eq!(c.len(), 2);
        assert_eq!(i, [Some(0), Some(1), Some(0), None]);
    }

    #[test]
    fn lines_and_heatmaps_draw() {
        let t = Table::from_csv(CSV).unwrap();
        let p = line_panels(
            &t,
            "Fig. 5",
            "steady_speed_m_s",
            &["braking_time_s".into()],
            Some("mass_kg"),
        )
        .unwrap();
        assert_eq!(p[0].series.len(), 2);
        assert_eq!(p[0].series[0].label, "m = 17 kg");
        assert_eq!(p[0].series[1].x.len(), 1, "the failed point is left out");
        let svg = heatmap(
            &t,
            "Fig. 7",
            "steady_speed_m_s",
            "mass_kg",
            "braking_time_s",
            Some(0.1),
        )
        .unwrap();
        assert!(svg.contains("0.120") && svg.starts_with("<svg"));
        assert!(t
            .column("nope")
            .unwrap_err()
            .to_string()
            .contains("mass_kg"));
        assert_eq!(display("opening_m").legend(0.00012), "x_v = 0.12 mm");
    }
}
