//! The plot-sweep request: the CSV of a sweep drawn as SVG (`advisor plot-sweep`): line plots
//! (one panel per `y` column, one curve per value of `group`; `OUTER,INNER` draws a panel per
//! outer value) with reference lines (`vline` at x values, `hline` `COL=Q[,Q]` on a column's
//! panels), or a heat map of one column over `x` and one `y` with its value in each cell and an
//! optional iso-line (`contour`). Values carry the unit of the column they belong to.

use super::fit::Data;
use super::input::{names, text, Input, Value};
use super::{Answer, ExitStatus, RequestError};
use crate::numerics::table::{column_dim, Table};
use crate::problem::{Field, InputError};
use crate::report::sweep::{heatmap, lines_svg_with, ReferenceLines};
use crate::units::parse_quantity;

/// The options of a plot-sweep request.
pub const OPTIONS: &[&str] = &[
    "x", "y", "group", "heatmap", "contour", "vline", "hline", "title",
];

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepFigure {
    /// Line plots: one panel per y column, x along the bottom.
    Lines {
        /// The column whose values split the rows into curves (`None`: one curve).
        group: Option<String>,
        /// Reference lines to draw.
        refs: ReferenceLines,
    },
    /// A heat map of `z` over x and the first y column.
    Heatmap {
        /// The column coloured.
        z: String,
        /// The level of an iso-line to draw (`None`: none).
        contour: Option<f64>,
    },
}

/// A figure of a sweep, typed and SI.
#[derive(Debug, Clone)]
pub struct PlotSweepRequest {
    /// The data's name, for messages.
    pub origin: String,
    /// The rows read.
    pub table: Table,
    /// The figure's title.
    pub title: String,
    /// The x column.
    pub x: String,
    /// The y columns.
    pub y: Vec<String>,
    /// What to draw.
    pub figure: SweepFigure,
}

/// A value of `column` in the unit its name ends in, for option `option`.
fn column_value(q: &str, column: &str, option: &str) -> Result<f64, InputError> {
    parse_quantity(q.trim(), column_dim(column))
        .map_err(|cause| InputError::unit(Field::option(option), cause))
}

/// An optional text option.
fn opt_text(input: &mut Input, option: &str) -> Result<Option<String>, InputError> {
    input
        .take(option)
        .map(|v| text(&v, Field::option(option)))
        .transpose()
}

/// `hline` entries: `COL=Q[,Q]`, each column one of the `y` columns.
fn hlines(values: Vec<Value>, ys: &[String]) -> Result<Vec<(String, f64)>, InputError> {
    let field = || Field::option("hline");
    let mut out = Vec::new();
    for v in values {
        let h = text(&v, field())?;
        let Some((column, qs)) = h.split_once('=') else {
            return Err(InputError::bad(
                field(),
                format!("'{h}': give COL=Q[,Q], e.g. error_m=0.5mm,-0.5mm"),
            ));
        };
        let column = column.trim();
        if !ys.iter().any(|c| c == column) {
            return Err(InputError::bad(
                field(),
                format!("'{column}' is not a ⟨y⟩ column ({})", ys.join(", ")),
            ));
        }
        for q in qs.split(',') {
            out.push((column.to_string(), column_value(q, column, "hline")?));
        }
    }
    Ok(out)
}

impl PlotSweepRequest {
    /// The figure a door was given: the sweep's text, the options by name.
    pub fn from_input(data: &Data, mut input: Input) -> Result<Self, RequestError> {
        let x = opt_text(&mut input, "x")?
            .ok_or_else(|| InputError::bad(Field::option("x"), "give the x column"))?;
        let y = input
            .take("y")
            .map(|v| names(&v, Field::option("y")))
            .transpose()?
            .unwrap_or_default();
        if y.is_empty() {
            return Err(InputError::bad(Field::option("y"), "give at least one column").into());
        }
        let title = opt_text(&mut input, "title")?.unwrap_or_default();
        let group = opt_text(&mut input, "group")?;
        let contour = opt_text(&mut input, "contour")?;
        let vlines = input.take_all("vline");
        let hline_values = input.take_all("hline");
        let figure = match opt_text(&mut input, "heatmap")? {
            Some(z) => {
                if y.len() != 1 {
                    return Err(InputError::bad(
                        Field::option("heatmap"),
                        "takes exactly one ⟨y⟩ column",
                    )
                    .into());
                }
                let contour = contour
                    .map(|q| column_value(&q, &z, "contour"))
                    .transpose()?;
                SweepFigure::Heatmap { z, contour }
            }
            None => {
                let mut xs = Vec::new();
                for v in vlines {
                    for q in names(&v, Field::option("vline"))? {
                        xs.push(column_value(&q, &x, "vline")?);
                    }
                }
                let refs = ReferenceLines {
                    x: xs,
                    y: hlines(hline_values, &y)?,
                };
                SweepFigure::Lines { group, refs }
            }
        };
        let table = Table::from_csv(&data.text).map_err(|e| RequestError::Data {
            origin: data.origin.clone(),
            message: e.to_string(),
        })?;
        Ok(Self {
            origin: data.origin.clone(),
            table,
            title,
            x,
            y,
            figure,
        })
    }

    /// Draw it.
    pub fn run(&self) -> Result<PlotAnswer, RequestError> {
        let usage = |e: crate::report::sweep::SweepPlotError| {
            InputError::bad(Field::option("data"), format!("{}: {e}", self.origin))
        };
        let svg = match &self.figure {
            SweepFigure::Heatmap { z, contour } => {
                heatmap(&self.table, &self.title, &self.x, &self.y[0], z, *contour)
                    .map_err(usage)?
            }
            SweepFigure::Lines { group, refs } => lines_svg_with(
                &self.table,
                &self.title,
                &self.x,
                &self.y,
                group.as_deref(),
                refs,
            )
            .map_err(usage)?,
        };
        Ok(PlotAnswer { svg })
    }
}

/// A drawn figure: its SVG text.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlotAnswer {
    /// The figure as SVG.
    pub svg: String,
}

impl Answer for PlotAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}
