//! Plots of sweep results (the CSV of `advisor sweep`, read as a [`Table`]): line plots with one
//! curve per value of a grouping column, and heat maps with the value printed in each cell. Text
//! in, SVG out; no I/O. Columns are shown in readable units (MPa, mm, ms) chosen from their SI
//! suffix.

use super::plot::{fmt_num, heatmap_svg, panels_svg, CellGrid, Panel, PlotError, Series};
use crate::numerics::table::{column_suffix, Table, TableError};

/// Why a sweep plot could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum SweepPlotError {
    /// The CSV cannot be read as a table.
    #[error(transparent)]
    Table(#[from] TableError),
    /// The figure cannot be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A cell of a plotted column that is not a finite number, in a row the sweep did not mark
    /// failed (an `error` cell); 1-based data row and file line.
    #[error("row {row} (line {line}), column '{column}': '{text}' is not a finite number")]
    BadValue {
        /// The data row (1-based).
        row: usize,
        /// The line in the file.
        line: usize,
        /// The column.
        column: String,
        /// The cell as given.
        text: String,
    },
    /// A grouping column with numbers in some rows and text in others (`27kg` beside `17`).
    #[error("row {row} (line {line}), column '{column}': '{text}' is not a number like the column's other values (write SI numbers, as sweep does)")]
    MixedGroup {
        /// The data row (1-based).
        row: usize,
        /// The line in the file.
        line: usize,
        /// The column.
        column: String,
        /// The cell as given.
        text: String,
    },
    /// Rows of one curve share an x value: the sweep varies another column, and one line
    /// through them would zig-zag.
    #[error("--x {x}: rows {first} and {second} of one curve have the same x ({value}); the sweep varies more than x: give --group with the column that varies ({candidates})")]
    RepeatedX {
        /// The x column.
        x: String,
        /// The repeated x value.
        value: String,
        /// The first row with it.
        first: usize,
        /// The second row with it.
        second: usize,
        /// The columns that vary, the candidates for `--group`.
        candidates: String,
    },
}

/// Whether row `r` is a failed sweep point (a non-empty `error` cell): its empty values are
/// left out of plots.
fn failed(t: &Table, r: usize) -> bool {
    t.column("error")
        .ok()
        .and_then(|e| t.rows[r].get(e))
        .is_some_and(|s| !s.trim().is_empty())
}

/// The value of cell (`r`, `c`): `None` for a failed row's non-number, an error for any other.
fn cell(t: &Table, r: usize, c: usize) -> Result<Option<f64>, SweepPlotError> {
    let v = t.value(r, c);
    if v.is_finite() {
        Ok(Some(v))
    } else if failed(t, r) {
        Ok(None)
    } else {
        Err(SweepPlotError::BadValue {
            row: r + 1,
            line: r + 2,
            column: t.columns[c].clone(),
            text: t.rows[r].get(c).cloned().unwrap_or_default(),
        })
    }
}

/// The group key of every row: the cell's text for a text column (`physics`); for a column of
/// numbers, the number (so `17` and `17.0` are one group), every cell being one.
fn group_keys(t: &Table, g: usize) -> Result<Vec<String>, SweepPlotError> {
    let numeric = (0..t.rows.len()).any(|r| t.value(r, g).is_finite());
    (0..t.rows.len())
        .map(|r| {
            let text = t.rows[r].get(g).cloned().unwrap_or_default();
            if !numeric {
                return Ok(text);
            }
            let v = t.value(r, g);
            if v.is_finite() {
                Ok(format!("{v:e}"))
            } else {
                Err(SweepPlotError::MixedGroup {
                    row: r + 1,
                    line: r + 2,
                    column: t.columns[g].clone(),
                    text,
                })
            }
        })
        .collect()
}

/// Refuses a curve whose points (data row, x) share an x value (within the solver noise
/// [`categories`] merges), naming the columns that vary between those rows.
fn check_distinct_x(t: &Table, x: &str, pts: &[(usize, f64)]) -> Result<(), SweepPlotError> {
    let xs: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (_, cat) = categories(&xs);
    for (k, c) in cat.iter().enumerate() {
        if let Some(j) = cat[..k].iter().position(|d| d == c) {
            let (ra, rb) = (pts[j].0, pts[k].0);
            let candidates: Vec<&str> = t
                .columns
                .iter()
                .enumerate()
                .filter(|(i, name)| {
                    name.as_str() != x
                        && name.as_str() != "error"
                        && t.rows[ra].get(*i) != t.rows[rb].get(*i)
                        && t.value(ra, *i).is_finite()
                })
                .map(|(_, n)| n.as_str())
                .collect();
            return Err(SweepPlotError::RepeatedX {
                x: x.into(),
                value: fmt_num(pts[j].1),
                first: ra + 1,
                second: rb + 1,
                candidates: candidates.join(", "),
            });
        }
    }
    Ok(())
}

/// How a column is shown: axis label, legend symbol, unit and the factor from SI.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Display {
    pub label: String,
    pub symbol: String,
    pub unit: &'static str,
    pub scale: f64,
}

impl Display {
    /// `label (unit)`.
    pub(crate) fn axis(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} ({})", self.label, self.unit)
        }
    }

    /// `symbol = value unit` for a legend.
    pub(crate) fn legend(&self, si: f64) -> String {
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
pub(crate) fn display(column: &str) -> Display {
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
        // The offset of the PLC's scan in `simulate --rule` runs (a fraction of a 1 ms task).
        ("scan_offset_s", "scan offset", "scan offset", "ms", 1e3),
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

/// `--group` as its columns: none, `INNER`, or `OUTER,INNER`.
fn group_columns(group: Option<&str>) -> Result<(Option<&str>, Option<&str>), SweepPlotError> {
    let names: Vec<&str> = group.map_or(Vec::new(), |g| g.split(',').map(str::trim).collect());
    match names[..] {
        [] => Ok((None, None)),
        [g] => Ok((None, Some(g))),
        [o, g] => Ok((Some(o), Some(g))),
        _ => Err(TableError::UnknownColumn {
            column: group.unwrap_or_default().into(),
            available: "one column, or two as OUTER,INNER".into(),
        }
        .into()),
    }
}

/// The OUTER values in order of appearance, each with its first row's cell text (column `io`).
fn outer_values(t: &Table, io: Option<usize>, outer_keys: &[String]) -> Vec<(String, String)> {
    let mut outers: Vec<(String, String)> = Vec::new();
    for (r, k) in outer_keys.iter().enumerate() {
        if !outers.iter().any(|o| &o.0 == k) {
            let text = io
                .and_then(|c| t.rows[r].get(c))
                .cloned()
                .unwrap_or_default();
            outers.push((k.clone(), text));
        }
    }
    outers
}

/// One series per group with points, sorted by x (two rows of one group at one x refused).
fn curves_series(
    t: &Table,
    x: &str,
    groups: Vec<Curve>,
    dg: Option<&Display>,
    dy: &Display,
) -> Result<Vec<Series>, SweepPlotError> {
    let mut series = Vec::new();
    for (_, text, mut pts) in groups.into_iter().filter(|g| !g.2.is_empty()) {
        check_distinct_x(t, x, &pts.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>())?;
        pts.sort_by(|a, b| a.1.total_cmp(&b.1));
        series.push(Series {
            label: group_label(dg, &text, dy),
            x: pts.iter().map(|p| p.1).collect(),
            y: pts.iter().map(|p| p.2).collect(),
            dashed: false,
            markers: true,
            colour: None,
        });
    }
    Ok(series)
}

/// One line-plot panel per `ys` column: `y` against `x`, one curve per distinct value of
/// `group` (in order of appearance), points sorted by x. `group` may name two columns,
/// `OUTER,INNER` (e.g. `physics,mass_kg`): then each `ys` column gets one panel per value of
/// OUTER, with one curve per value of INNER (the same colour for the same INNER value in every
/// panel). Failed points (rows with an `error` cell) are left out; any other cell that is not
/// a number is an error naming its row and column, and so are a grouping column mixing numbers
/// and text and a curve whose rows share an x value (a sweep of more than x drawn without
/// `group`).
pub(crate) fn line_panels(
    t: &Table,
    title: &str,
    x: &str,
    ys: &[String],
    group: Option<&str>,
) -> Result<Vec<Panel>, SweepPlotError> {
    let ix = t.column(x)?;
    let (outer, inner) = group_columns(group)?;
    let keyed = |name: Option<&str>| -> Result<(Option<usize>, Vec<String>), SweepPlotError> {
        match name {
            Some(n) => {
                let c = t.column(n)?;
                Ok((Some(c), group_keys(t, c)?))
            }
            None => Ok((None, vec![String::new(); t.rows.len()])),
        }
    };
    let (io, outer_keys) = keyed(outer)?;
    let (ig, keys) = keyed(inner)?;
    let dx = display(x);
    let dg = inner.map(display);
    let outers = outer_values(t, io, &outer_keys);
    let n_panels = ys.len() * outers.len();
    let mut panels = Vec::new();
    for y in ys {
        let iy = t.column(y)?;
        let dy = display(y);
        for (okey, otext) in &outers {
            let mut groups: Vec<Curve> = Vec::new();
            for (r, key) in keys.iter().enumerate() {
                if &outer_keys[r] != okey {
                    continue;
                }
                let pts = match groups.iter_mut().find(|g| &g.0 == key) {
                    Some(g) => &mut g.2,
                    None => {
                        let text = ig
                            .and_then(|g| t.rows[r].get(g))
                            .cloned()
                            .unwrap_or_default();
                        groups.push((key.clone(), text, Vec::new()));
                        &mut groups.last_mut().expect("just pushed").2
                    }
                };
                if let (Some(xv), Some(yv)) = (cell(t, r, ix)?, cell(t, r, iy)?) {
                    pts.push((r, xv * dx.scale, yv * dy.scale));
                }
            }
            let series = curves_series(t, x, groups, dg.as_ref(), &dy)?;
            let letter = if n_panels > 1 {
                format!("({}) ", (b'a' + (panels.len() % 26) as u8) as char)
            } else {
                String::new()
            };
            let of_outer = outer.map_or(String::new(), |o| {
                format!(", {}", group_label(Some(&display(o)), otext, &dy))
            });
            panels.push(Panel::new(
                format!(
                    "{letter}{title}{}{}{of_outer}",
                    if title.is_empty() { "" } else { ": " },
                    dy.label
                ),
                dx.axis(),
                dy.axis(),
                series,
            ));
        }
        // The panels of one quantity (one per OUTER value) share its scale, so that they
        // compare by eye.
        if outers.len() > 1 {
            let first = panels.len() - outers.len();
            share_y_range(&mut panels[first..]);
        }
    }
    Ok(panels)
}

/// Margin of a shared y range, as a fraction of its span (as the panels pad their own).
const SHARED_RANGE_MARGIN: f64 = 0.06;

/// Give `panels` one y range: the span of all their finite values, padded.
fn share_y_range(panels: &mut [Panel]) {
    let ys = panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.y.iter().copied()))
        .filter(|v| v.is_finite());
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if lo < hi {
        let pad = SHARED_RANGE_MARGIN * (hi - lo);
        for p in panels {
            p.y_range = Some((lo - pad, hi + pad));
        }
    }
}

/// Reference lines of a line plot, in SI units: vertical at values of the x column, horizontal
/// at values of a y column (drawn on that column's panels), each labelled with its value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReferenceLines {
    /// Values of the x column for vertical lines, SI.
    pub x: Vec<f64>,
    /// (y column, value).
    pub y: Vec<(String, f64)>,
}

/// [`lines_svg`] with reference lines.
pub(crate) fn lines_svg_with(
    t: &Table,
    title: &str,
    x: &str,
    ys: &[String],
    group: Option<&str>,
    refs: &ReferenceLines,
) -> Result<String, SweepPlotError> {
    let mut panels = line_panels(t, title, x, ys, group)?;
    let per_y = panels.len() / ys.len().max(1);
    let dx = display(x);
    let label = |column: &str, v: f64| {
        crate::units::format_quantity(v, crate::numerics::table::column_dim(column))
    };
    for (k, p) in panels.iter_mut().enumerate() {
        let y = &ys[k / per_y.max(1)];
        let dy = display(y);
        p.markers = refs
            .x
            .iter()
            .map(|&v| super::plot::Marker {
                x: v * dx.scale,
                label: label(x, v),
            })
            .collect();
        p.hlines = refs
            .y
            .iter()
            .filter(|(c, _)| c == y)
            .map(|&(_, v)| super::plot::Marker {
                x: v * dy.scale,
                label: label(y, v),
            })
            .collect();
        if let Some((lo, hi)) = p.y_range {
            // a shared range holds the reference lines too
            let (a, b) = p
                .hlines
                .iter()
                .fold((lo, hi), |(a, b), h| (a.min(h.x), b.max(h.x)));
            p.y_range = Some((a, b));
        }
    }
    Ok(panels_svg(&panels, 900, 420)?)
}

/// A curve being collected: its group key, its first row's grouping cell (the legend) and its
/// points (data row, x, y).
type Curve = (String, String, Vec<(usize, f64, f64)>);

/// The legend of a curve whose grouping cell reads `text`: `m = 17 kg`, `physics = paper`, or
/// the y column's label without a group.
fn group_label(dg: Option<&Display>, text: &str, dy: &Display) -> String {
    match (dg, text.trim().parse::<f64>()) {
        (Some(d), Ok(v)) => d.legend(v),
        (Some(d), Err(_)) => format!("{} = {text}", d.symbol),
        (None, _) => dy.label.clone(),
    }
}

/// Line plots as SVG.
pub fn lines_svg(
    t: &Table,
    title: &str,
    x: &str,
    ys: &[String],
    group: Option<&str>,
) -> Result<String, SweepPlotError> {
    lines_svg_with(t, title, x, ys, group, &ReferenceLines::default())
}

/// Distinct values of `v` after merging those within a relative 1e-4 of each other (a steady
/// speed is a function of the opening alone, up to solver noise), ascending, with each
/// input's category index.
pub(crate) fn categories(v: &[f64]) -> (Vec<f64>, Vec<Option<usize>>) {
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
    let g = CellGrid {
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
        continuous: false,
        scale: None,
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

    fn panels_of(csv: &str, group: Option<&str>) -> Result<Vec<Panel>, SweepPlotError> {
        let t = Table::from_csv(csv).unwrap();
        line_panels(
            &t,
            "",
            "steady_speed_m_s",
            &["braking_time_s".into()],
            group,
        )
    }

    #[test]
    fn bad_cells_are_refused_with_row_and_column() {
        let head = "mass_kg,steady_speed_m_s,braking_time_s,error\n";
        // a unit in a group cell is not a new group
        let e = panels_of(
            &format!("{head}17,0.3,0.04,\n27kg,0.3,0.06,\n"),
            Some("mass_kg"),
        );
        let msg = e.unwrap_err().to_string();
        assert!(
            msg.contains("row 2 (line 3)") && msg.contains("'mass_kg'") && msg.contains("27kg"),
            "{msg}"
        );
        // text, NaN or empty in a plotted column of a row that did not fail
        for bad in ["abc", "NaN", ""] {
            let e = panels_of(
                &format!("{head}17,0.3,0.04,\n17,0.5,{bad},\n"),
                Some("mass_kg"),
            );
            let msg = e.unwrap_err().to_string();
            assert!(
                msg.contains("row 2") && msg.contains("'braking_time_s'"),
                "{bad}: {msg}"
            );
        }
        // ... but a failed row's empty cells are left out
        let p = panels_of(
            &format!("{head}17,0.3,0.04,\n17,0.5,,\"end of stroke\"\n"),
            Some("mass_kg"),
        )
        .unwrap();
        assert_eq!(p[0].series[0].x.len(), 1);
        // a text column groups by its text
        let p = panels_of(
            "physics,steady_speed_m_s,braking_time_s\npaper,0.3,0.04\nrealistic,0.3,0.05\n",
            Some("physics"),
        )
        .unwrap();
        assert_eq!(p[0].series[1].label, "physics = realistic");
        // 17 and 17.0 are one group
        let p = panels_of(
            &format!("{head}17,0.3,0.04,\n17.0,0.5,0.05,\n"),
            Some("mass_kg"),
        )
        .unwrap();
        assert_eq!(p[0].series.len(), 1);
    }

    #[test]
    fn two_group_columns_give_a_panel_per_outer_value() {
        let csv = "physics,mass_kg,steady_speed_m_s,braking_time_s\n\
            paper,17,0.3,0.04\nrealistic,17,0.3,0.05\npaper,57,0.3,0.12\nrealistic,57,0.3,0.13\n\
            paper,17,0.5,0.05\nrealistic,17,0.5,0.06\npaper,57,0.5,0.16\nrealistic,57,0.5,0.17\n";
        let p = panels_of(csv, Some("physics,mass_kg")).unwrap();
        assert_eq!(p.len(), 2);
        assert!(
            p[0].title.ends_with("physics = paper") && p[1].title.ends_with("physics = realistic")
        );
        for panel in &p {
            let labels: Vec<&str> = panel.series.iter().map(|s| s.label.as_str()).collect();
            assert_eq!(labels, ["m = 17 kg", "m = 57 kg"]);
            assert!(panel.series.iter().all(|s| s.x == [0.3, 0.5]));
        }
        assert_eq!(p[1].series[1].y, [0.13, 0.17]);
        // one group column alone leaves two points per x: refused
        assert!(panels_of(csv, Some("mass_kg")).is_err());
    }

    #[test]
    fn a_2d_sweep_without_group_is_refused() {
        let csv = "mass_kg,opening_m,steady_speed_m_s,braking_time_s\n\
            17,0.00012,0.31137,0.04\n17,0.00022,0.55749,0.05\n\
            57,0.00012,0.311370001,0.12\n57,0.00022,0.5575,0.16\n";
        let msg = panels_of(csv, None).unwrap_err().to_string();
        assert!(
            msg.contains("rows 1 and 3") && msg.contains("--group") && msg.contains("mass_kg"),
            "{msg}"
        );
        assert!(
            !msg.contains("opening_m"),
            "the opening is the same in rows 1 and 3: {msg}"
        );
        assert_eq!(panels_of(csv, Some("mass_kg")).unwrap()[0].series.len(), 2);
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
