//! `advisor._core`: the library's doors for Python (the package `advisor` in `python/advisor/`
//! wraps these in documented functions). Each call builds a [`Problem`] from the embedded
//! default or a problem file plus keyword parameters, runs the library with the GIL released,
//! and returns the SPEC §4 objects as the JSON text of [`advisor::contract`] (the same bytes the
//! CLI prints, so the contract is one piece of code) plus numpy columns.
//!
//! Values: a Python number is SI (with the CLI's rule that a bare pressure below 1000 Pa is
//! refused with a hint), a string is a quantity with its unit as on the command line
//! (`"47 kg"`, `"0.32mm"`, `"20.63MPa"`) or a choice, `None` is `none` for an optional
//! parameter. Errors: bad input raises `ValueError` naming the parameter; a run that fails
//! physically (end of stroke) or numerically raises `SimulationError`.

use advisor::contract::{robust_json, simulation_json};
use advisor::optimize::{
    optimize_envelope, Design, DesignSpace, DesignSpaceError, Envelope, Masses, Objective,
    OptimizeError, RobustSettings, Settings, Var,
};
use advisor::params::spec;
use advisor::problem::{InputError, Problem, CHOICE_KEYS};
use advisor::simulate::{realistic_comparison, simulate as run_simulate, Options, SimError};
use advisor::spelling::{sentences, Plain};
use advisor::study::{self, Axis, Grid, InputValue, Origin, Values, METRIC_COLUMNS};
use advisor::units::{check_bare_si, format_quantity, parse_quantity, Dim};
use numpy::IntoPyArray;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};

create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "The run failed physically (the rod reached an end of the stroke) or numerically."
);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    // Core messages name the CLI's flags (`--pmax`); a Python caller knows them as keywords.
    let text = e.to_string();
    let text = match text.strip_prefix("--") {
        Some(rest) => {
            let (flag, tail) = rest.split_at(rest.find([' ', ':']).unwrap_or(rest.len()));
            format!("{}{tail}", flag.replace('-', "_"))
        }
        None => text,
    };
    PyValueError::new_err(text)
}

fn sim_error(e: SimError) -> PyErr {
    match e {
        SimError::Input(i) => value_error(i),
        other => SimulationError::new_err(other.to_string()),
    }
}

fn optimize_error(e: OptimizeError) -> PyErr {
    match e {
        OptimizeError::Sim(e) => sim_error(e),
        other => value_error(other),
    }
}

/// A Python value as an SI quantity of dimension `dim` for `name`: number (SI) or text.
fn quantity(name: &str, dim: Dim, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    let unit_error = |cause| InputError::Unit {
        at: String::new(),
        field: name.into(),
        cause: Box::new(cause),
    };
    if v.is_instance_of::<PyBool>() {
        return Err(value_error(format!(
            "{name}: expected a number or a quantity string, got a bool"
        )));
    }
    if let Ok(s) = v.extract::<String>() {
        return parse_quantity(&s, dim).map_err(|c| value_error(unit_error(c)));
    }
    let x: f64 = v.extract().map_err(|_| {
        value_error(format!(
            "{name}: expected a number (SI) or a quantity string such as \"47 kg\""
        ))
    })?;
    check_bare_si(x, dim, &x.to_string()).map_err(|c| value_error(unit_error(c)))
}

/// Set parameter `name` of `p` from a Python value.
fn set_param(p: &mut Problem, name: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    if v.is_none() {
        return p.set_text(name, "none").map_err(value_error);
    }
    if let Ok(s) = v.extract::<String>() {
        return p.set_text(name, &s).map_err(value_error);
    }
    if CHOICE_KEYS.contains(&name) {
        return Err(value_error(format!("{name}: expected a name (string)")));
    }
    let s = spec(name).ok_or_else(|| value_error(p.set_value(name, None).unwrap_err()))?;
    let x = quantity(name, s.dim, v)?;
    p.set_value(name, Some(x)).map_err(value_error)
}

/// The problem: a problem file (or the embedded default), then the keyword parameters in order.
fn problem(path: Option<&str>, params: &Bound<'_, PyDict>) -> PyResult<Problem> {
    let mut p = match path {
        Some(path) => {
            // The library's bounds on input files, as on the command line.
            let src = advisor::limits::read_input("problem", std::path::Path::new(path))
                .map_err(value_error)?;
            Problem::from_toml(&src, path).map_err(value_error)?
        }
        None => Problem::default(),
    };
    // A preset first, as in a problem file, so that the other keywords refine it.
    if let Some(preset) = params.get_item("physics")? {
        set_param(&mut p, "physics", &preset)?;
    }
    for (k, v) in params.iter() {
        let name: String = k.extract()?;
        if name != "physics" {
            set_param(&mut p, &name, &v)?;
        }
    }
    p.validate().map_err(value_error)?;
    Ok(p)
}

/// `(json, trace)`: the `simulate --format json` object and, when `trace_step` is given, the
/// trace columns sampled at that step.
#[pyfunction]
#[pyo3(signature = (params, problem_file=None, trace_step=None, timing=false))]
fn simulate<'py>(
    py: Python<'py>,
    params: &Bound<'py, PyDict>,
    problem_file: Option<&str>,
    trace_step: Option<f64>,
    timing: bool,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    let p = problem(problem_file, params)?;
    if let Some(dt) = trace_step {
        advisor::simulate::trace::check_step(dt).map_err(value_error)?;
    }
    let keep = trace_step.is_some();
    let (sim, wall) = py
        .detach(|| {
            let start = std::time::Instant::now();
            let mut sim = run_simulate(&p, &Options { keep_steps: keep })?;
            sim.warnings.extend(realistic_comparison(&p, &sim));
            Ok::<_, SimError>((sim, start.elapsed().as_secs_f64()))
        })
        .map_err(sim_error)?;
    // As the command line: the wall time only when asked, so that the same call gives the
    // same JSON.
    let json = simulation_json(&p, &sim, timing.then_some(wall), &Plain).to_string();
    let trace = match trace_step {
        None => None,
        Some(dt) => {
            // Refused (ValueError naming the smallest step) when too fine for the run.
            let rows = sim.trace(dt).map_err(value_error)?;
            let cols = PyDict::new(py);
            let col = |f: fn(&advisor::simulate::TraceRow) -> f64| {
                rows.iter().map(f).collect::<Vec<f64>>().into_pyarray(py)
            };
            cols.set_item("time_s", col(|r| r.time_s))?;
            cols.set_item("spool_position_m", col(|r| r.spool_position_m))?;
            cols.set_item("position_m", col(|r| r.position_m))?;
            cols.set_item("velocity_m_s", col(|r| r.velocity_m_s))?;
            cols.set_item("p1_pa", col(|r| r.p1_pa))?;
            cols.set_item("p2_pa", col(|r| r.p2_pa))?;
            cols.set_item("friction_n", col(|r| r.friction_n))?;
            Some(cols)
        }
    };
    Ok((json, trace))
}

/// One axis of a sweep from a Python value: a list text (`"0.12mm..0.52mm:5"`) or a sequence
/// of values (numbers, quantity strings, `None`, or names for a choice).
fn axis(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Axis> {
    if let Ok(text) = v.extract::<String>() {
        return Axis::parse(name, &text, Origin::Setting(name)).map_err(value_error);
    }
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map_err(|_| value_error(format!("{name}: expected a list of values or a list text")))?
        .collect::<PyResult<_>>()?;
    if CHOICE_KEYS.contains(&name) {
        let names: Vec<String> = items
            .iter()
            .map(|i| i.extract::<String>())
            .collect::<PyResult<_>>()
            .map_err(|_| value_error(format!("{name}: expected names")))?;
        return Axis::parse(name, &names.join(","), Origin::Setting(name)).map_err(value_error);
    }
    let s = spec(name)
        .ok_or_else(|| value_error(Problem::default().set_value(name, None).unwrap_err()))?;
    let mut values = Vec::with_capacity(items.len());
    for item in &items {
        let none = item.is_none()
            || item
                .extract::<String>()
                .is_ok_and(|t| t.trim().eq_ignore_ascii_case("none"));
        values.push(if none {
            None
        } else {
            Some(quantity(name, s.dim, item)?)
        });
    }
    Axis::optional_numbers(name, values).map_err(value_error)
}

/// Columns of a sweep over the cartesian grid of `axes` (name → values, in order; the last
/// varies fastest), every point on top of the problem: the varied inputs by their SI column
/// name (`mass_kg`, …), the metric columns (NaN where a point failed), `error` (None or the
/// reason) and `warnings`.
#[pyfunction]
#[pyo3(signature = (axes, params, problem_file=None))]
fn sweep<'py>(
    py: Python<'py>,
    axes: &Bound<'py, PyList>,
    params: &Bound<'py, PyDict>,
    problem_file: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = problem(problem_file, params)?;
    let mut list = Vec::new();
    for item in axes.iter() {
        let (name, values): (String, Bound<'_, PyAny>) = item.extract()?;
        list.push(axis(&name, &values)?);
    }
    let grid = Grid::new(list).map_err(value_error)?;
    let mut rows: Vec<study::Row> = Vec::with_capacity(grid.len());
    // Parallel (rayon) and without the GIL: other Python threads run meanwhile.
    py.detach(|| study::run(&base, &grid, &mut (), &mut rows))
        .unwrap_or_else(|never| match never {});
    let out = PyDict::new(py);
    for (k, a) in grid.axes().iter().enumerate() {
        let column = a.column();
        match &a.values {
            Values::Numbers(_) => {
                let v: Vec<f64> = rows
                    .iter()
                    .map(|r| match r.inputs[k] {
                        InputValue::Number(x) => x,
                        _ => f64::NAN,
                    })
                    .collect();
                out.set_item(column, v.into_pyarray(py))?;
            }
            Values::Choices(_) => {
                let v: Vec<String> = rows.iter().map(|r| r.inputs[k].to_string()).collect();
                out.set_item(column, v)?;
            }
        }
    }
    for (j, name) in METRIC_COLUMNS.iter().enumerate() {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| match &r.result {
                Ok(pr) => study::metric_values(&pr.metrics)[j]
                    .as_f64()
                    .unwrap_or(f64::NAN),
                Err(_) => f64::NAN,
            })
            .collect();
        out.set_item(*name, v.into_pyarray(py))?;
    }
    let errors: Vec<Option<String>> = rows
        .iter()
        .map(|r| r.result.as_ref().err().map(ToString::to_string))
        .collect();
    let warnings: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            r.result
                .as_ref()
                .map(|p| sentences(&p.warnings, &Plain))
                .unwrap_or_default()
        })
        .collect();
    out.set_item("error", errors)?;
    out.set_item("warnings", warnings)?;
    Ok(out)
}

/// The searched box from `free` (names; default: the four of the command line) and `bounds`
/// (name → `(low, high)`, each a number in SI or a quantity string; bounds of a variable not
/// free are not used), built by the library's constructor the command line uses too.
fn design_space(
    p: &Problem,
    free: Option<Vec<String>>,
    bounds: Option<&Bound<'_, PyDict>>,
) -> PyResult<DesignSpace> {
    let bounds_of = |v: Var| -> PyResult<Option<(f64, f64)>> {
        let n = v.name();
        let Some(b) = bounds.map(|b| b.get_item(n)).transpose()?.flatten() else {
            return Ok(None);
        };
        let (a, z): (Bound<'_, PyAny>, Bound<'_, PyAny>) = b
            .extract()
            .map_err(|_| value_error(format!("bounds[{n}]: expected (low, high)")))?;
        Ok(Some((quantity(n, v.dim(), &a)?, quantity(n, v.dim(), &z)?)))
    };
    // No variable is given a value here: every named one is free, and none starts a search.
    let (space, _) = DesignSpace::from_names(free.as_deref(), bounds_of, &[], &[], &Design::of(p))
        .map_err(|e| match e {
            DesignSpaceError::Read(e) => e,
            DesignSpaceError::UnknownVar { name } => value_error(format!(
                "free: '{name}' is not a design variable (opening, response_time, throttle_a, throttle_b, relief_pressure)"
            )),
            DesignSpaceError::Bounds { var, lo, hi } => {
                let (n, dim) = (var.name(), var.dim());
                let range = spec(n).map_or(String::new(), |sp| sp.bounds.describe(dim));
                value_error(format!(
                    "bounds[{n}]: {}..{} must be increasing and within {range}",
                    format_quantity(lo, dim),
                    format_quantity(hi, dim),
                ))
            }
            DesignSpaceError::NoFree { .. } => {
                value_error("free: name at least one design variable")
            }
            other => value_error(other),
        })?;
    Ok(space)
}

/// `(json, feasible, message)`: the `optimize --format json` object, whether a design meets the
/// limits, and when not, why (the CLI's exit-1 message).
#[pyfunction]
#[pyo3(signature = (pmax, params, problem_file=None, speed=None, objective="braking-time", tmax=None, stroke_margin=None, free=None, bounds=None, seed=1, timing=false))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    pmax: &Bound<'py, PyAny>,
    params: &Bound<'py, PyDict>,
    problem_file: Option<&str>,
    speed: Option<&Bound<'py, PyAny>>,
    objective: &str,
    tmax: Option<&Bound<'py, PyAny>>,
    stroke_margin: Option<&Bound<'py, PyAny>>,
    free: Option<Vec<String>>,
    bounds: Option<&Bound<'py, PyDict>>,
    seed: u64,
    timing: bool,
) -> PyResult<(String, bool, String)> {
    let p = problem(problem_file, params)?;
    let mut s = Settings::new(quantity("pmax", Dim::Pressure, pmax)?);
    let opt = |name: &str, dim, v: Option<&Bound<'py, PyAny>>| {
        v.filter(|v| !v.is_none())
            .map(|v| quantity(name, dim, v))
            .transpose()
    };
    s.speed_m_s = opt("speed", Dim::Velocity, speed)?;
    s.tmax_s = opt("tmax", Dim::Time, tmax)?;
    s.stroke_margin_m = opt("stroke_margin", Dim::Length, stroke_margin)?;
    s.seed = seed;
    s.objective = match objective {
        "braking-time" | "braking_time" => Objective::BrakingTime,
        "speed" => Objective::Speed,
        other => {
            return Err(value_error(format!(
                "objective: '{other}' is not one of braking-time | speed"
            )))
        }
    };
    s.space = design_space(&p, free, bounds)?;
    s.validate().map_err(value_error)?;
    // The command line's search: over the envelope of the problem's own mass and direction,
    // with the real-oil check and the fragility choice (issue 13), so that both doors give the
    // same answer.
    let env = Envelope::new(
        &p,
        Masses::List {
            masses_kg: vec![p.params.mass],
        },
        &[p.direction],
        Vec::new(),
    )
    .map_err(value_error)?;
    let robust = RobustSettings::default();
    let (rr, wall) = py
        .detach(|| {
            let start = std::time::Instant::now();
            optimize_envelope(&p, &s, &env, &robust, &mut ())
                .map(|r| (r, start.elapsed().as_secs_f64()))
        })
        .map_err(optimize_error)?;
    let r = &rr.result;
    let message = if r.feasible {
        String::new()
    } else {
        format!(
            "no design meets the limits (pmax {}): the closest design violates them by {:.1} %",
            format_quantity(s.pmax_pa, Dim::Pressure),
            r.violation * 100.0
        )
    };
    Ok((
        robust_json(&p, &s, &rr, timing.then_some(wall), true, &Plain).to_string(),
        r.feasible,
        message,
    ))
}

/// Every parameter: `(name, SI unit, default or None, allowed range, meaning)`, as `advisor
/// params` lists them.
#[pyfunction]
fn parameters() -> Vec<(String, String, Option<f64>, String, String)> {
    advisor::params::PARAMS
        .iter()
        .map(|s| {
            (
                s.name.to_string(),
                s.dim.si_unit().to_string(),
                s.default,
                s.bounds.describe(s.dim),
                s.doc.to_string(),
            )
        })
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("METRIC_COLUMNS", METRIC_COLUMNS.to_vec())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
