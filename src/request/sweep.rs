//! The sweep request: the cartesian grid of named parameters over a problem (`advisor sweep`,
//! `advisor.sweep(...)`), one row of metrics per point. Its rules:
//!
//! * the axes given (each `axes` entry a `[NAME, VALUES]` pair, in order: the last varies
//!   fastest) replace the problem file's `[sweep]` table; without any, that table is the grid
//!   (messages then locate its entries in the file);
//! * a parameter both swept and fixed is refused;
//! * `shard` (`I/N`) runs the rows whose global index is `I mod N`, written as a part file for
//!   `advisor merge`.
//!
//! The rows go to a writer (CSV or JSON lines, a part with its header and end line, through
//! [`crate::study::rows`]) as they finish, or into columns ([`SweepColumns`]: numbers, texts,
//! the error and the warnings of each point).

use super::input::{kind, text, Input, Value};
use super::scenario::{self, Source};
use crate::params::ParamNote;
use crate::problem::{Field, InputError, Problem};
use crate::progress::Observer;
use crate::spelling::{sentences, Plain};
use crate::study::rows::RowWriter;
use crate::study::shard::{PartHeader, Shard};
use crate::study::{self, metric_values, Axis, Grid, InputValue, Origin, Row, Values};
use std::io::Write;

pub use crate::study::rows::RowFormat;
pub use crate::study::Summary as SweepSummary;
pub use crate::study::METRIC_COLUMNS;

/// The options of a sweep request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &["axes", "shard"];

/// A sweep, typed: the base problem (every parameter given but the swept ones), the grid and
/// the shard to run.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    /// The problem swept.
    pub problem: Problem,
    /// The grid of varied inputs.
    pub grid: Grid,
    /// The shard to run, written as a part (`None`: the whole sweep, as plain rows).
    pub shard: Option<Shard>,
    /// Remarks on the axes' values (far outside the paper's range), for the door to show.
    pub notes: Vec<ParamNote>,
}

/// One axis's values as the text an axis is parsed from: a list text (`"0.12mm..0.52mm:5"`)
/// or a list of numbers, quantity strings, `None` (an optional parameter left absent) or names.
fn axis_text(name: &str, v: &Value) -> Result<String, InputError> {
    let item = |i: &Value| -> Result<String, InputError> {
        match i {
            Value::Null => Ok("none".into()),
            Value::String(s) => Ok(s.clone()),
            Value::Number(n) => Ok(n.to_string()),
            other => Err(InputError::bad(
                Field::param(name),
                format!(
                    "expected numbers, quantity strings or names, got {}",
                    kind(other)
                ),
            )),
        }
    };
    match v {
        Value::Array(items) => Ok(items
            .iter()
            .map(item)
            .collect::<Result<Vec<_>, _>>()?
            .join(",")),
        other => item(other),
    }
}

/// The `axes` entries: each a pair `[NAME, VALUES]`.
fn axes_given(input: &mut Input) -> Result<Vec<(String, String)>, InputError> {
    let field = || Field::option("axes");
    let mut out = Vec::new();
    for v in input.take_all("axes") {
        let pair = match &v {
            Value::Array(p) if p.len() == 2 => p,
            other => {
                return Err(InputError::bad(
                    field(),
                    format!(
                        "expected a parameter's name and its values, e.g. [\"mass\", [17, 27, 37]], got {}",
                        kind(other)
                    ),
                ))
            }
        };
        let name = text(&pair[0], field())?;
        out.push((name.clone(), axis_text(&name, &pair[1])?));
    }
    Ok(out)
}

impl SweepRequest {
    /// The sweep a door was given: the problem of `source` with the parameters of `input`, the
    /// axes, the shard.
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, InputError> {
        let given = axes_given(&mut input)?;
        for (name, _) in &given {
            if input.has(name) {
                return Err(InputError::Conflict {
                    first: Field::item("axes", name),
                    second: Field::param(name),
                    why: "both set it: sweep it or fix it, not both".into(),
                });
            }
        }
        let shard = input
            .take("shard")
            .map(|v| {
                let t = text(&v, Field::option("shard"))?;
                Shard::parse(&t).map_err(|e| InputError::bad(Field::option("shard"), e.to_string()))
            })
            .transpose()?;
        let problem = scenario::problem(source, input, OPTIONS)?;
        let table;
        let (entries, origin) = if given.is_empty() {
            table = source.origin().to_string();
            (
                problem.sweep.clone(),
                Origin::Table {
                    file: &table,
                    table: "sweep",
                },
            )
        } else {
            (given, Origin::Given)
        };
        let axes = entries
            .iter()
            .map(|(k, v)| Axis::parse(k, v, &origin))
            .collect::<Result<Vec<_>, _>>()?;
        let notes = axes.iter().filter_map(Axis::note).collect();
        Ok(Self {
            grid: Grid::new(axes)?,
            problem,
            shard,
            notes,
        })
    }

    /// The number of points this request runs (its shard's).
    pub fn points(&self) -> usize {
        self.shard.unwrap_or(Shard::WHOLE).len(self.grid.len())
    }

    /// Run the sweep into `out` as `format` (a part file when sharded), header first (even for
    /// an empty grid), flushed at the end; `observer` sees each row.
    pub fn write<W: Write>(
        &self,
        out: W,
        format: RowFormat,
        observer: &mut dyn Observer<Row>,
    ) -> std::io::Result<SweepSummary> {
        let columns = self.grid.columns();
        let shard = self.shard.unwrap_or(Shard::WHOLE);
        let mut w = match self.shard {
            None => RowWriter::new(out, format, columns, &Plain),
            Some(shard) => {
                let part = PartHeader::sweep(&self.problem, &self.grid, format, shard);
                RowWriter::part(out, columns, part, &Plain)
            }
        };
        let summary = study::run_shard(&self.problem, &self.grid, shard, observer, &mut w)?;
        w.finish()?;
        Ok(summary)
    }

    /// Run the sweep into columns.
    pub fn columns(&self) -> SweepColumns {
        let mut rows: Vec<Row> = Vec::with_capacity(self.points());
        let shard = self.shard.unwrap_or(Shard::WHOLE);
        study::run_shard(&self.problem, &self.grid, shard, &mut (), &mut rows)
            .unwrap_or_else(|never| match never {});
        SweepColumns::of(&self.grid, &rows)
    }
}

/// One column of a sweep.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum Column {
    /// A numeric input or a metric (NaN where a point failed or an optional input is absent).
    Numbers(Vec<f64>),
    /// A choice's names.
    Texts(Vec<String>),
    /// The error of each point (`None`: it ran).
    Errors(Vec<Option<String>>),
    /// The warnings of each point, as sentences.
    Warnings(Vec<Vec<String>>),
}

/// A sweep as columns: the varied inputs by their SI column name (`mass_kg`, …), the metric
/// columns ([`METRIC_COLUMNS`]), `error` and `warnings`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SweepColumns {
    /// Each column by name, in order.
    pub columns: Vec<(String, Column)>,
}

impl SweepColumns {
    fn of(grid: &Grid, rows: &[Row]) -> Self {
        let mut columns = Vec::new();
        for (k, a) in grid.axes().iter().enumerate() {
            let column = match &a.values {
                Values::Numbers(_) => Column::Numbers(
                    rows.iter()
                        .map(|r| match r.inputs[k] {
                            InputValue::Number(x) => x,
                            _ => f64::NAN,
                        })
                        .collect(),
                ),
                Values::Choices(_) => {
                    Column::Texts(rows.iter().map(|r| r.inputs[k].to_string()).collect())
                }
            };
            columns.push((a.column(), column));
        }
        for (j, name) in METRIC_COLUMNS.iter().enumerate() {
            let values = rows
                .iter()
                .map(|r| match &r.result {
                    Ok(pr) => metric_values(&pr.metrics)[j].as_f64().unwrap_or(f64::NAN),
                    Err(_) => f64::NAN,
                })
                .collect();
            columns.push((name.to_string(), Column::Numbers(values)));
        }
        let errors = rows
            .iter()
            .map(|r| r.result.as_ref().err().map(ToString::to_string))
            .collect();
        columns.push(("error".into(), Column::Errors(errors)));
        let warnings = rows
            .iter()
            .map(|r| {
                r.result
                    .as_ref()
                    .map(|p| sentences(&p.warnings, &Plain))
                    .unwrap_or_default()
            })
            .collect();
        columns.push(("warnings".into(), Column::Warnings(warnings)));
        Self { columns }
    }
}

impl serde::Serialize for SweepSummary {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde_json::json!({"points": self.points, "failed": self.failed}).serialize(s)
    }
}

/// A sweep written to its file: a success, its failed points being rows with their error.
impl super::Answer for SweepSummary {
    fn status(&self) -> super::ExitStatus {
        super::ExitStatus::Success
    }
}

impl super::Answer for SweepColumns {
    fn status(&self) -> super::ExitStatus {
        super::ExitStatus::Success
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn given_axes_replace_the_table_and_a_swept_parameter_cannot_be_fixed() {
        let toml = "[sweep]\nmass = \"17,27 kg\"\n";
        let source = Source::Toml {
            text: toml.into(),
            origin: "s.toml".into(),
        };
        let r = SweepRequest::from_input(&source, Input::new()).unwrap();
        assert_eq!(r.grid.len(), 2);
        let mut i = Input::new();
        i.push("axes", json!(["opening", "0.12,0.22,0.32mm"]));
        let r = SweepRequest::from_input(&source, i).unwrap();
        assert_eq!(r.grid.columns(), vec!["opening_m".to_string()]);
        assert_eq!(r.grid.len(), 3);
        let mut i = Input::new();
        i.push("axes", json!(["mass", [17, 27]])).push("mass", 30);
        let e = SweepRequest::from_input(&Source::Default, i).unwrap_err();
        assert!(e.to_string().contains("sweep it or fix it"), "{e}");
        let mut i = Input::new();
        i.push("axes", json!(["mass", [17, 27]]))
            .push("shard", "1/2");
        let r = SweepRequest::from_input(&Source::Default, i).unwrap();
        assert_eq!(r.points(), 1);
    }
}
