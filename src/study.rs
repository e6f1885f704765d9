//! Parameter studies (sweeps): a cartesian [`Grid`] over named parameters, evaluated in
//! parallel with rayon, one [`Row`] of metrics per point delivered **in grid order** to a
//! [`RowSink`] as the points finish.
//!
//! * Point order is fixed: the last axis varies fastest, whatever the thread count.
//! * Memory stays flat: points are evaluated in chunks of `chunk_size` (2 × threads × 8); a
//!   chunk's rows are handed to the sink in order and dropped before the next chunk starts. No
//!   trajectory is ever kept ([`Options::default`] keeps no steps).
//! * A point that fails (end of stroke, solver failure, inconsistent parameters) becomes a row
//!   whose result is the [`PointError`]; the study goes on.
//!
//! * A study can run one shard of its rows (`run_shard`, [`shard::Shard`]: the rows `≡ I mod
//!   N`), for a cluster's job array; [`merge::merge`] puts the parts back together.
//!
//! No printing here: [`rows`] gives the rows their bytes (CSV, JSON lines) for any `Write`, the
//! CLI (`advisor sweep`) chooses where they go and draws the progress bar through an
//! [`Observer`].

pub mod merge;
pub mod rows;
pub mod shard;

use crate::metrics::{Metrics, Warning};
use crate::params::{spec, ParamNote};
use crate::problem::{Field, InputError, Location, Problem};
use crate::progress::{Observer, Phase};
use crate::simulate::{simulate, Options, SimError};
use rayon::prelude::*;
use shard::Shard;
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Largest number of points a grid may have.
pub(crate) const MAX_POINTS: usize = 100_000_000;

/// The metric columns of a sweep row, in order (SPEC §4). The names are the serde keys of
/// [`Metrics`]; `metric_values` looks the values up by these names, so a renamed field
/// fails the unit test instead of silently producing an empty column.
pub const METRIC_COLUMNS: [&str; 15] = [
    "steady_speed_m_s",
    "braking_time_s",
    "peak_pressure_pa",
    "min_pressure_pa",
    "stopping_distance_m",
    "speed_fluctuations",
    "peak_chamber",
    "time_over_limit_s",
    // Added later, at the end, so that the columns before keep their positions.
    "braking_time_alternative_s",
    "switch_off_time_s",
    "final_position_m",
    "cycle_time_s",
    "settling_time_s",
    "rating_pressure_pa",
    "required_flow_m3_s",
];

/// The values of [`METRIC_COLUMNS`] for `m` (`Null` for an absent value).
pub(crate) fn metric_values(m: &Metrics) -> Vec<serde_json::Value> {
    let v = serde_json::to_value(m).unwrap_or(serde_json::Value::Null);
    METRIC_COLUMNS
        .iter()
        .map(|k| v.get(k).cloned().unwrap_or(serde_json::Value::Null))
        .collect()
}

/// The values an axis takes.
pub use crate::problem::Values;

/// How many decades `x` lies outside the paper's range of `s` (0 inside, or without one).
fn far(s: &crate::params::ParamSpec, x: f64) -> f64 {
    match s.paper_range {
        Some((_, hi)) if x > hi => (x / hi).log10(),
        Some((lo, _)) if x < lo && x > 0.0 => (lo / x).log10(),
        _ => 0.0,
    }
}

/// One value of a varied input.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum InputValue {
    /// A number, SI.
    Number(f64),
    /// A choice's name.
    Choice(String),
    /// An optional parameter left absent (`none`): JSON null, `none` in CSV.
    Absent,
}

impl std::fmt::Display for InputValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Number(x) => write!(f, "{x}"),
            Self::Choice(s) => f.write_str(s),
            Self::Absent => f.write_str("none"),
        }
    }
}

/// Where the values of an axis were given, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin<'a> {
    /// Through the door (a flag, `--set NAME`, a keyword): the parameter names itself, spelled
    /// by the door.
    Given,
    /// By an entry of table `table` of problem file `file` (`[sweep] mass` of
    /// `problems/figs5-7.toml`): messages locate it.
    Table {
        /// The problem file.
        file: &'a str,
        /// The table in it.
        table: &'a str,
    },
}

/// One named axis of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Parameter name (`mass`, `opening`, …) or choice key.
    pub name: String,
    /// The values it takes.
    pub values: Values,
}

impl Axis {
    /// A numeric axis; the values are checked against the parameter's range.
    pub fn numbers(name: &str, values: Vec<f64>) -> Result<Self, InputError> {
        Self::optional_numbers(name, values.into_iter().map(Some).collect())
    }

    /// A numeric axis whose `None` values leave an optional parameter absent.
    pub(crate) fn optional_numbers(
        name: &str,
        values: Vec<Option<f64>>,
    ) -> Result<Self, InputError> {
        let mut probe = Problem::default();
        for &v in &values {
            probe.set_value(name, v)?;
        }
        Self::non_empty(Self {
            name: name.into(),
            values: Values::Numbers(values),
        })
    }

    /// Parse a list (`0.12,0.22mm`, `0ms..50ms:11`, or `ramp,first-order` for a choice) for
    /// parameter `name`, given at `origin` (named in messages) ([`Problem::parse_values`]). An
    /// optional parameter also takes `none` elements (`none,5,10mm2`); a unit written on the last
    /// element then applies back to the nearest `none`.
    pub(crate) fn parse(name: &str, text: &str, origin: &Origin) -> Result<Self, InputError> {
        let (field, at) = match origin {
            Origin::Given => (Field::param(name), Location::Given),
            Origin::Table { file, table } => (
                Field::key(format!("[{table}] {name}")),
                Location::file(file),
            ),
        };
        let values = Problem::parse_values(name, text, &field, &at).map_err(|e| match e {
            InputError::UnknownParameter {
                at, name, closest, ..
            } => InputError::UnknownParameter {
                at,
                within: match origin {
                    Origin::Given => Field::None,
                    Origin::Table { table, .. } => Field::key(format!("[{table}]")),
                },
                name,
                closest,
            },
            other => other,
        })?;
        Self::non_empty(Self {
            name: name.into(),
            values,
        })
    }

    /// The note the axis's values earn (the one farthest outside the paper's range), if any.
    pub(crate) fn note(&self) -> Option<ParamNote> {
        let s = spec(&self.name)?;
        let Values::Numbers(v) = &self.values else {
            return None;
        };
        v.iter()
            .flatten()
            .filter_map(|&x| s.note(x, None).map(|n| (n, x)))
            .max_by(|a, b| far(s, a.1).total_cmp(&far(s, b.1)))
            .map(|(n, _)| n)
    }

    fn non_empty(self) -> Result<Self, InputError> {
        if self.is_empty() {
            return Err(InputError::bad(
                Field::Param(self.name),
                "the list is empty",
            ));
        }
        Ok(self)
    }

    pub(crate) fn len(&self) -> usize {
        match &self.values {
            Values::Numbers(v) => v.len(),
            Values::Choices(v) => v.len(),
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Column / JSON key: `mass_kg`, `opening_m`, … (from the parameter table), or the
    /// choice key itself.
    pub(crate) fn column(&self) -> String {
        spec(&self.name).map_or_else(|| self.name.clone(), |s| s.column())
    }

    fn value(&self, k: usize) -> InputValue {
        match &self.values {
            Values::Numbers(v) => v[k].map_or(InputValue::Absent, InputValue::Number),
            Values::Choices(v) => InputValue::Choice(v[k].clone()),
        }
    }

    fn apply(&self, p: &mut Problem, k: usize) -> Result<(), InputError> {
        match &self.values {
            Values::Numbers(v) => p.set_value(&self.name, v[k]),
            Values::Choices(v) => p.set_text(&self.name, &v[k]),
        }
    }
}

/// A cartesian grid of named axes. Zero axes is one point (the base problem).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Grid {
    axes: Vec<Axis>,
    len: usize,
}

impl Grid {
    /// A grid over `axes` (in this order; the last varies fastest). Names must be distinct.
    pub fn new(axes: Vec<Axis>) -> Result<Self, InputError> {
        let mut len: usize = 1;
        for (i, a) in axes.iter().enumerate() {
            if axes[..i].iter().any(|b| b.name == a.name) {
                return Err(InputError::bad(Field::param(&a.name), "is swept twice"));
            }
            len = len
                .checked_mul(a.len())
                .filter(|&n| n <= MAX_POINTS)
                .ok_or_else(|| {
                    InputError::bad(
                        Field::option("sweep"),
                        format!("more than {MAX_POINTS} points"),
                    )
                })?;
        }
        Ok(Self { axes, len })
    }

    /// Parse `(name, list text)` pairs given at `origin` (e.g. a problem file's `[sweep]`
    /// table).
    pub fn parse(entries: &[(String, String)], origin: &Origin) -> Result<Self, InputError> {
        let axes = entries
            .iter()
            .map(|(k, v)| Axis::parse(k, v, origin))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(axes)
    }

    pub(crate) fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len.max(1)
    }

    /// Never: a grid has at least one point.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Input columns, one per axis.
    pub(crate) fn columns(&self) -> Vec<String> {
        self.axes.iter().map(Axis::column).collect()
    }

    /// Index into each axis of point `point` (last axis fastest).
    pub fn indices(&self, point: usize) -> Vec<usize> {
        let mut rest = point;
        let mut idx = vec![0; self.axes.len()];
        for (slot, a) in idx.iter_mut().zip(&self.axes).rev() {
            *slot = rest % a.len();
            rest /= a.len();
        }
        idx
    }

    /// The varied inputs of point `point`.
    pub(crate) fn inputs(&self, point: usize) -> Vec<InputValue> {
        self.axes
            .iter()
            .zip(self.indices(point))
            .map(|(a, k)| a.value(k))
            .collect()
    }

    /// The base problem with point `point`'s values applied and validated.
    pub(crate) fn problem_at(&self, base: &Problem, point: usize) -> Result<Problem, InputError> {
        let mut p = base.clone();
        for (a, k) in self.axes.iter().zip(self.indices(point)) {
            a.apply(&mut p, k)?;
        }
        p.validate()?;
        Ok(p)
    }
}

/// The metrics and warnings of a point that ran.
#[derive(Debug, Clone, PartialEq)]
pub struct PointResult {
    /// The run's metrics.
    pub metrics: Metrics,
    /// The run's warnings.
    pub warnings: Vec<Warning>,
}

/// Why a point of a study has no metrics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointError {
    /// The point's parameters are out of range or inconsistent (a rod wider than the piston).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The run failed (end of stroke, solver failure).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The simulation panicked: a bug, but it must not take a long study down with it.
    #[error("internal error: the simulation panicked")]
    Panicked,
}

/// One row of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Global point index in grid order (also in a shard's run).
    pub point: usize,
    /// Values of the varied inputs, one per axis.
    pub inputs: Vec<InputValue>,
    /// Metrics, or why the point failed.
    pub result: Result<PointResult, PointError>,
}

impl Row {
    /// The metrics of a point that ran.
    pub fn metrics(&self) -> Option<Metrics> {
        self.result.as_ref().ok().map(|p| p.metrics)
    }
}

/// Evaluate one point.
pub(crate) fn evaluate(base: &Problem, grid: &Grid, point: usize) -> Row {
    let result = match grid.problem_at(base, point) {
        Err(e) => Err(PointError::Input(e)),
        Ok(p) => match catch_unwind(AssertUnwindSafe(|| simulate(&p, &Options::default()))) {
            Ok(Ok(sim)) => Ok(PointResult {
                metrics: sim.metrics,
                warnings: sim.warnings,
            }),
            Ok(Err(e)) => Err(PointError::Sim(e)),
            Err(_) => Err(PointError::Panicked),
        },
    };
    Row {
        point,
        inputs: grid.inputs(point),
        result,
    }
}

/// Receiver of the rows, in grid order.
pub trait RowSink {
    /// What a failed row delivery is.
    type Error;
    /// Take the next row.
    fn row(&mut self, row: Row) -> Result<(), Self::Error>;
    /// Called after each chunk of rows (a writer flushes here).
    fn end_chunk(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

/// Collect every row (for tests and small studies; a large study should stream).
impl RowSink for Vec<Row> {
    type Error = std::convert::Infallible;
    fn row(&mut self, row: Row) -> Result<(), Self::Error> {
        self.push(row);
        Ok(())
    }
}

/// Points evaluated together before their rows go to the sink: 2 × threads × 8.
pub(crate) fn chunk_size() -> usize {
    2 * rayon::current_num_threads().max(1) * 8
}

/// A thread pool for one task that a door may stop ([`crate::interrupt`]): `threads` threads
/// (0: one per core), each carrying `stop`, so that every simulation the task runs in parallel
/// on it (`pool.install(...)`, a sweep's points, an envelope's) sees the stop. A door that runs
/// a computation on it runs the calling part [`crate::interrupt::within`] the same stop.
pub fn task_pool(
    stop: &crate::interrupt::Stop,
    threads: usize,
) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    let stop = stop.clone();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("advisor-task-{i}"))
        .start_handler(move |_| crate::interrupt::adopt(stop.clone()))
        .build()
}

/// Outcome of a study.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Summary {
    /// Points run.
    pub points: usize,
    /// Points whose run failed.
    pub failed: usize,
}

/// Evaluate every point of `grid` on top of `base` in parallel (rayon's current pool) and
/// hand the rows to `sink` in grid order. The observer sees each row before the sink and the
/// count of rows delivered after it ([`Phase::Sweep`], of the grid's points). Stops early only
/// when the sink fails.
pub fn run<S: RowSink>(
    base: &Problem,
    grid: &Grid,
    observer: &mut dyn Observer<Row>,
    sink: &mut S,
) -> Result<Summary, S::Error> {
    run_shard(base, grid, Shard::WHOLE, observer, sink)
}

/// [`run`] for the points of one shard only (global index `≡ shard.index() mod
/// shard.count()`), in grid order; each [`Row::point`] is the global index. Progress and the
/// summary count the shard's points.
pub(crate) fn run_shard<S: RowSink>(
    base: &Problem,
    grid: &Grid,
    shard: Shard,
    observer: &mut dyn Observer<Row>,
    sink: &mut S,
) -> Result<Summary, S::Error> {
    let total = shard.len(grid.len());
    let chunk = chunk_size();
    let mut summary = Summary {
        points: 0,
        failed: 0,
    };
    let mut start = 0;
    // An interrupt stops the sweep between chunks (its points fail at once within one).
    while start < total && !crate::interrupt::requested() {
        let end = (start + chunk).min(total);
        let rows: Vec<Row> = (start..end)
            .into_par_iter()
            .map(|k| evaluate(base, grid, shard.point(k)))
            .collect();
        for row in rows {
            summary.points += 1;
            summary.failed += usize::from(row.result.is_err());
            observer.finished(summary.points, &row);
            sink.row(row)?;
            observer.progress(Phase::Sweep, summary.points, Some(total));
        }
        sink.end_chunk()?;
        start = end;
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_columns_are_metrics_fields() {
        let p = Problem::default();
        let sim = simulate(&p, &Options::default()).unwrap();
        let v = serde_json::to_value(sim.metrics).unwrap();
        for k in METRIC_COLUMNS {
            assert!(v.get(k).is_some(), "{k} is not a field of Metrics");
        }
        let vals = metric_values(&sim.metrics);
        assert_eq!(vals[1].as_f64(), Some(sim.metrics.braking_time_s));
        assert!(vals[7].is_null());
        assert!(
            vals[8].is_null(),
            "the Fig. 4 braking time is well-conditioned"
        );
    }

    #[test]
    fn order_is_last_axis_fastest() {
        let g = Grid::parse(
            &[
                ("mass".into(), "17,27,37kg".into()),
                ("opening".into(), "0.12,0.22mm".into()),
            ],
            &Origin::Table {
                file: "f.toml",
                table: "sweep",
            },
        )
        .unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g.columns(), ["mass_kg", "opening_m"]);
        assert_eq!(g.indices(0), [0, 0]);
        assert_eq!(g.indices(1), [0, 1]);
        assert_eq!(g.indices(2), [1, 0]);
        assert_eq!(g.indices(5), [2, 1]);
        assert_eq!(g.inputs(3)[0], InputValue::Number(27.0));
        let p = g.problem_at(&Problem::default(), 5).unwrap();
        assert_eq!(p.params.mass, 37.0);
        assert!((p.params.opening - 0.22e-3).abs() < 1e-15);
    }

    #[test]
    fn empty_grid_is_one_point() {
        let g = Grid::new(vec![]).unwrap();
        assert_eq!(g.len(), 1);
        assert!(g.inputs(0).is_empty());
    }

    #[test]
    fn bad_input_is_named() {
        let e = Grid::parse(&[("mas".into(), "1,2".into())], &Origin::Given)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'mas'") && e.contains("mass"), "{e}");
        let e = Grid::parse(&[("mass".into(), "1,2parsec".into())], &Origin::Given)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("mass: ") && e.contains("parsec"), "{e}");
        let e = Grid::parse(&[("mass".into(), "-1,2".into())], &Origin::Given)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mass") && e.contains("out of range"), "{e}");
        let e = Grid::parse(&[("direction".into(), "extend,up".into())], &Origin::Given)
            .unwrap_err()
            .to_string();
        assert!(e.contains("up"), "{e}");
        let g = Grid::parse(&[("mass".into(), "1..2:20000".into())], &Origin::Given).unwrap();
        let mut other = g.axes()[0].clone();
        other.name = "load_force".into();
        let e = Grid::new(vec![g.axes()[0].clone(), other]).unwrap_err();
        assert!(e.to_string().contains("more than"), "{e}");
        let e = Grid::new(vec![g.axes()[0].clone(), g.axes()[0].clone()]).unwrap_err();
        assert!(e.to_string().contains("twice"), "{e}");
    }

    #[test]
    fn optional_parameters_take_none() {
        let g = Grid::parse(
            &[("throttle_b".into(), "none,5,10mm2".into())],
            &Origin::Given,
        )
        .unwrap();
        assert_eq!(g.len(), 3);
        assert_eq!(g.inputs(0)[0], InputValue::Absent);
        assert_eq!(g.inputs(0)[0].to_string(), "none");
        assert_eq!(serde_json::to_string(&g.inputs(0)[0]).unwrap(), "null");
        let p = g.problem_at(&Problem::default(), 2).unwrap();
        assert!((p.params.throttle_b.unwrap() - 10e-6).abs() < 1e-15);
        assert_eq!(
            g.problem_at(&Problem::default(), 0)
                .unwrap()
                .params
                .throttle_b,
            None
        );
        assert!(Grid::parse(&[("mass".into(), "none,17kg".into())], &Origin::Given).is_err());
    }

    #[test]
    fn choice_axes_apply() {
        let g = Grid::parse(
            &[("response_model".into(), "ramp,first-order".into())],
            &Origin::Given,
        )
        .unwrap();
        let p = g.problem_at(&Problem::default(), 1).unwrap();
        assert_eq!(p.response_model.name(), "first-order");
        assert_eq!(g.columns(), ["response_model"]);
    }
}
