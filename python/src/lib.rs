//! `advisor._core`: the library's requests for Python (the package `advisor` in `python/advisor/`
//! wraps these in documented functions). A call turns its keyword arguments into the request's
//! [`Input`] (a Python value as the JSON value it is: a number SI, a string a quantity with its
//! unit or a name, a list, a dict, `None` for an optional setting left at its default or an
//! optional parameter left absent), asks the library's request the command line asks too, with
//! the GIL released, and returns the answer's JSON text: the same bytes the CLI prints.
//!
//! Errors: bad input raises `ValueError` with the library's message, its setting spelled as the
//! keyword (`pmax: ...`); a run that fails physically or numerically `SimulationError`. An
//! answer with no design that meets the limits comes back with its status, and the package
//! raises `InfeasibleError` carrying it.

use advisor::problem::{Field, InputError};
use advisor::request::calibrate::CalibrateRequest;
use advisor::request::control::ControlRequest;
use advisor::request::optimize::OptimizeRequest;
use advisor::request::report::is_report_file;
use advisor::request::scenario::Source;
use advisor::request::simulate::{trace_columns, SimulateRequest};
use advisor::request::sweep::{Column, SweepRequest, METRIC_COLUMNS};
use advisor::request::{Answer, ExitStatus, Input, ReportRequest, RequestError, Value};
use advisor::spelling::{Describe, Plain, Setting, Spelling};
use numpy::IntoPyArray;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "The run failed physically (the rod reached an end of the stroke) or numerically."
);

/// How Python names settings: as the keyword.
struct Keywords;

impl Spelling for Keywords {
    fn spell(&self, setting: Setting<'_>) -> String {
        match setting {
            // `from` is a Python keyword: the argument is `from_`.
            Setting::Name("from") => "from_".into(),
            Setting::Name(n) => n.to_string(),
            Setting::Value(n, v) => format!("{n}=\"{v}\""),
            Setting::AnyParameter => "a keyword argument".into(),
            Setting::ParamList => "advisor.parameters()".into(),
        }
    }

    fn field(&self, field: &Field) -> String {
        match field {
            Field::Item(o, i) => format!("{o}[{i:?}]"),
            Field::Option(o) | Field::Param(o) => self.spell(Setting::Name(o)),
            other => Plain.field(other),
        }
    }
}

fn input_error(e: InputError) -> PyErr {
    PyValueError::new_err(e.describe(&Keywords))
}

fn request_error(e: RequestError) -> PyErr {
    match e.status() {
        ExitStatus::Input => PyValueError::new_err(e.describe(&Keywords)),
        _ => SimulationError::new_err(e.describe(&Keywords)),
    }
}

/// The deepest nesting of lists and dicts a keyword's value may have: the server's (serde_json's
/// limit on a request body), so that a value nested without end is a `ValueError`, not a stack
/// overflow.
pub const MAX_DEPTH: usize = 128;

/// A Python value as the JSON value of setting `name`.
fn value(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    value_at(name, v, 0)
}

/// [`value`] of a value nested `depth` lists or dicts deep.
fn value_at(name: &str, v: &Bound<'_, PyAny>, depth: usize) -> PyResult<Value> {
    let bad = |message: String| input_error(InputError::bad(Field::option(name), message));
    if depth > MAX_DEPTH {
        return Err(bad(format!(
            "nested deeper than {MAX_DEPTH} levels of lists and dicts"
        )));
    }
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        // A whole number beyond 64 bits is kept as its digits: the reader then says which
        // range the setting allows.
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Ok(Value::from(u));
        }
        return Ok(Value::String(v.str()?.to_string()));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(number(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.to_string_lossy().into_owned()));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, item) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| bad("a dict's keys must be names (strings)".into()))?;
            // Two keys that Python holds apart (a str subclass with its own hash) but that name
            // one setting: refused as a JSON object with a key twice is.
            if map.contains_key(&key) {
                return Err(bad(format!("the key {key:?} is given twice")));
            }
            let item = value_at(name, &item, depth + 1)?;
            map.insert(key, item);
        }
        return Ok(Value::Object(map));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Value> = v
            .try_iter()?
            .map(|i| value_at(name, &i?, depth + 1))
            .collect::<PyResult<_>>()?;
        return Ok(Value::Array(items));
    }
    if v.is_instance_of::<PyComplex>() {
        return Err(bad(format!(
            "a complex number ({}) is not a quantity: give a real number or a string with its unit",
            type_name(v)
        )));
    }
    // numpy: a scalar as its Python counterpart (np.bool_ a bool, np.int64 an int, np.float64 a
    // float), an array as a list; any other kind (complex, dates, text) refused.
    if let Ok(kind) = v
        .getattr("dtype")
        .and_then(|d| d.getattr("kind"))
        .and_then(|k| k.extract::<String>())
    {
        let ndim: usize = v.getattr("ndim").and_then(|n| n.extract()).unwrap_or(0);
        if ndim > 0 {
            return value_at(name, &v.call_method0("tolist")?, depth);
        }
        return match kind.as_str() {
            "b" => Ok(Value::Bool(v.is_truthy()?)),
            "i" | "u" => value_at(name, &v.call_method0("item")?, depth),
            "f" => Ok(number(v.extract()?)),
            _ => Err(bad(format!(
                "a numpy {} is not a number this setting takes: give a real number, a string with its unit, a list or a dict",
                type_name(v)
            ))),
        };
    }
    // Other real numbers (Fraction, Decimal): their float value.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(number(x));
    }
    Err(bad(format!(
        "expected a number, a string, a list or a dict, got {}",
        type_name(v)
    )))
}

/// A float as JSON: a number, or its text when it has no JSON form (NaN, infinities), which the
/// reader then refuses naming the setting.
fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or_else(|| Value::String(x.to_string()), Value::Number)
}

/// The keyword arguments as a request's input, in order.
fn input(kwargs: &Bound<'_, PyDict>) -> PyResult<Input> {
    let mut input = Input::new();
    for (k, v) in kwargs.iter() {
        let name: String = k.extract().map_err(|_| {
            input_error(InputError::bad(
                Field::None,
                format!("a keyword must be a name (a string), got {}", type_name(&k)),
            ))
        })?;
        if input.has(&name) {
            return Err(input_error(InputError::bad(
                Field::option(&name),
                "given twice",
            )));
        }
        let v = value(&name, &v)?;
        input.push(&name, v);
    }
    Ok(input)
}

/// The problem source: a problem file's text (read with the command line's size limit), or the
/// embedded default.
fn source(problem: Option<&Bound<'_, PyAny>>) -> PyResult<Source> {
    let Some(p) = problem.filter(|p| !p.is_none()) else {
        return Ok(Source::Default);
    };
    let path: std::path::PathBuf = p.extract().map_err(|_| {
        input_error(InputError::bad(
            Field::option("problem"),
            format!(
                "expected the path of a problem file (a string or a path), got {}",
                p.get_type().name().map_or("?".into(), |n| n.to_string())
            ),
        ))
    })?;
    let text = read_file("problem", &path)?;
    Ok(Source::Toml {
        text,
        origin: path.display().to_string(),
    })
}

/// The text of the file `path` given by keyword `keyword`, within the library's bounds on input
/// files (as on the command line): a `ValueError` naming the keyword and the path otherwise.
fn read_file(keyword: &str, path: &std::path::Path) -> PyResult<String> {
    advisor::limits::read_input(keyword, path).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The path given by keyword `keyword` (a string or a path-like object), a `ValueError` naming
/// it otherwise.
fn path(keyword: &str, v: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    v.extract().map_err(|_| {
        input_error(InputError::bad(
            Field::option(keyword),
            format!(
                "expected a path (a string or a path-like object), got {}",
                type_name(v)
            ),
        ))
    })
}

/// A switch given by keyword `keyword`: `True` or `False` only (not `"yes"`, not 1); absent or
/// `None`, off.
fn switch(keyword: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<bool> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(false);
    };
    match v.cast::<PyBool>() {
        Ok(b) => Ok(b.is_true()),
        Err(_) => Err(input_error(InputError::bad(
            Field::option(keyword),
            format!("expected True or False, got {}", type_name(v)),
        ))),
    }
}

/// The name of a Python value's type, for messages.
fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// A refused output as a `ValueError` (the keyword and the path named, as on the command line).
fn file_error(e: advisor::files::FileError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// How often a long call looks for a signal (Ctrl-C) while the library computes.
const SIGNAL_POLL: std::time::Duration = std::time::Duration::from_millis(50);

/// Run `work` without the GIL (other Python threads run meanwhile) on a thread pool of its own
/// ([`advisor::request::task_pool`]: one thread per core, each carrying this call's stop), while
/// this thread looks for signals every [`SIGNAL_POLL`]. On one (Ctrl-C: `KeyboardInterrupt`)
/// this call is asked to stop ([`advisor::interrupt`]: its simulations fail at once, a sweep
/// stops between chunks; another thread's call runs on), the partial result is discarded, and
/// the signal's exception is raised: within a fraction of a second of the signal, whatever the
/// call's length.
fn interruptible<T: Send>(py: Python<'_>, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    use std::sync::{Arc, Condvar, Mutex};
    let stop = advisor::interrupt::Stop::new();
    let pool = advisor::request::task_pool(&stop, 0)
        .map_err(|e| PyRuntimeError::new_err(format!("advisor: no threads for the call: {e}")))?;
    let done = Arc::new((Mutex::new(false), Condvar::new()));
    std::thread::scope(|scope| {
        let signal = Arc::clone(&done);
        let pool = &pool;
        let worker = scope.spawn(move || {
            // Set even when `work` panics, so the waiting thread never waits in vain.
            struct Finished(Arc<(Mutex<bool>, Condvar)>);
            impl Drop for Finished {
                fn drop(&mut self) {
                    let (flag, cv) = &*self.0;
                    *flag.lock().unwrap_or_else(|e| e.into_inner()) = true;
                    cv.notify_all();
                }
            }
            let _finished = Finished(signal);
            pool.install(work)
        });
        loop {
            let wait = Arc::clone(&done);
            let finished = py.detach(move || {
                let (flag, cv) = &*wait;
                let guard = flag.lock().unwrap_or_else(|e| e.into_inner());
                let (guard, _) = cv
                    .wait_timeout_while(guard, SIGNAL_POLL, |f| !*f)
                    .unwrap_or_else(|e| e.into_inner());
                *guard
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.request();
                let _ = py.detach(|| worker.join());
                return Err(e);
            }
        }
        py.detach(|| worker.join()).map_err(|_| {
            PyRuntimeError::new_err("advisor: internal error (a panic in the library)")
        })
    })
}

/// `(json, trace)`: the `simulate --format json` object and, with `trace_step`, the trace
/// columns sampled at that step.
#[pyfunction]
#[pyo3(signature = (problem, kwargs, timing=None))]
fn simulate<'py>(
    py: Python<'py>,
    problem: Option<&Bound<'py, PyAny>>,
    kwargs: &Bound<'py, PyDict>,
    timing: Option<&Bound<'py, PyAny>>,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    let mut given = input(kwargs)?;
    if switch("timing", timing)? {
        given.push("timing", true);
    }
    let req = SimulateRequest::from_input(&source(problem)?, given).map_err(request_error)?;
    let answer = py.detach(|| req.run()).map_err(request_error)?;
    let json = json_text(&answer);
    if req.trace_step_s.is_none() {
        return Ok((json, None));
    }
    // Refused (a ValueError naming the smallest step) when too fine for the run.
    let rows = answer
        .trace()
        .map_err(|e| request_error(RequestError::from(e)))?;
    let cols = PyDict::new(py);
    for (name, values) in trace_columns(&rows) {
        cols.set_item(name, values.into_pyarray(py))?;
    }
    Ok((json, Some(cols)))
}

/// Columns of a sweep over the cartesian grid of `axes` (name → values, in order; the last
/// varies fastest), every point on top of the problem: the varied inputs by their SI column
/// name (`mass_kg`, …), the metric columns (NaN where a point failed), `error` (None or the
/// reason) and `warnings`. The request refuses a parameter both swept and fixed.
#[pyfunction]
#[pyo3(signature = (problem, axes, kwargs))]
fn sweep<'py>(
    py: Python<'py>,
    problem: Option<&Bound<'py, PyAny>>,
    axes: &Bound<'py, PyAny>,
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let axes = axes.cast::<PyDict>().map_err(|_| {
        input_error(InputError::bad(
            Field::option("axes"),
            "expected a dict of parameter name to values, e.g. {\"mass\": [17, 27, 37]}",
        ))
    })?;
    let mut given = Input::new();
    for (k, v) in axes.iter() {
        let name: String = k.extract().map_err(|_| {
            input_error(InputError::bad(
                Field::option("axes"),
                "names must be strings",
            ))
        })?;
        let values = value(&name, &v)?;
        given.push("axes", Value::Array(vec![Value::String(name), values]));
    }
    for (name, v) in input(kwargs)?.into_entries() {
        given.push(&name, v);
    }
    let req = SweepRequest::from_input(&source(problem)?, given).map_err(input_error)?;
    // Parallel (rayon) and without the GIL: other Python threads run meanwhile.
    let answer = interruptible(py, || req.columns())?;
    let out = PyDict::new(py);
    for (name, column) in answer.columns {
        match column {
            Column::Numbers(v) => out.set_item(name, v.into_pyarray(py))?,
            Column::Texts(v) => out.set_item(name, v)?,
            Column::Errors(v) => out.set_item(name, v)?,
            Column::Warnings(v) => out.set_item(name, v)?,
        }
    }
    Ok(out)
}

/// `(json, status, message)` of an optimize request: the `optimize --format json` object, the
/// exit status the command line would have (1: no design meets the limits) and why.
#[pyfunction]
#[pyo3(signature = (problem, kwargs, timing=None))]
fn optimize(
    py: Python<'_>,
    problem: Option<&Bound<'_, PyAny>>,
    kwargs: &Bound<'_, PyDict>,
    timing: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, u8, String)> {
    let mut given = input(kwargs)?;
    if switch("timing", timing)? {
        given.push("timing", true);
    }
    let req = OptimizeRequest::from_input(&source(problem)?, given).map_err(input_error)?;
    let answer = interruptible(py, || req.run(&mut ()))?.map_err(request_error)?;
    let message = answer.failure_message(&Keywords);
    Ok(answered(&answer, message))
}

/// An answer's JSON text, the command line's.
fn json_text<A: Answer>(answer: &A) -> String {
    serde_json::to_string(answer).expect("an answer serialises")
}

/// The JSON text, exit status and message (why it meets no limit) of an answer.
fn answered<A: Answer>(answer: &A, message: Option<String>) -> (String, u8, String) {
    let status = answer.status();
    let message = match status {
        ExitStatus::Success => String::new(),
        _ => message.unwrap_or_default(),
    };
    (json_text(answer), status.code(), message)
}

/// `(json, status, message)` of a report request; the report's files are written into the
/// folder `out` as `advisor report --out` writes them ([`advisor::files::write_all`]): the folder
/// is named (not `.` or empty), holds nothing but a report's files, is checked before the search
/// and replaced whole.
#[pyfunction]
#[pyo3(signature = (problem, out, kwargs, no_optimize=None, timing=None))]
fn report(
    py: Python<'_>,
    problem: Option<&Bound<'_, PyAny>>,
    out: &Bound<'_, PyAny>,
    kwargs: &Bound<'_, PyDict>,
    no_optimize: Option<&Bound<'_, PyAny>>,
    timing: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, u8, String)> {
    let out = path("out", out)?;
    let no_optimize = switch("no_optimize", no_optimize)?;
    let mut given = input(kwargs)?;
    if switch("timing", timing)? {
        given.push("timing", true);
    }
    advisor::files::check_dir("out", &out, &is_report_file).map_err(file_error)?;
    let req = ReportRequest {
        optimize: OptimizeRequest::from_input(&source(problem)?, given).map_err(input_error)?,
        no_optimize,
    };
    let answer = interruptible(py, || req.run(&mut (), &Keywords))?.map_err(request_error)?;
    let files = answer
        .files()
        .into_iter()
        .map(|(name, text)| (name, text.into_bytes()))
        .collect();
    let write = || {
        let folder = advisor::files::Folder {
            setting: "out",
            dir: &out,
            owned: &is_report_file,
            files,
        };
        advisor::files::write_all(Vec::new(), Some(folder))
    };
    py.detach(write).map_err(file_error)?;
    let message = answer.answer.failure_message(&Keywords);
    Ok(answered(&answer, message))
}

/// `(json, status, message)` of a control request (`constant_lead`: one lead per direction,
/// `optimize --objective cycle-time`).
#[pyfunction]
#[pyo3(signature = (problem, kwargs, constant_lead=None))]
fn control(
    py: Python<'_>,
    problem: Option<&Bound<'_, PyAny>>,
    kwargs: &Bound<'_, PyDict>,
    constant_lead: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, u8, String)> {
    let mut given = input(kwargs)?;
    if switch("constant_lead", constant_lead)? {
        given.push("rule", "constant-lead");
    }
    let req = ControlRequest::from_input(&source(problem)?, given).map_err(input_error)?;
    let answer = interruptible(py, || req.run())?.map_err(request_error)?;
    let message = answer.failure_message(&Keywords);
    Ok(answered(&answer, message))
}

/// The JSON of a calibrate request against the measured series in file `measured`; with `out`,
/// also written to that file as `advisor calibrate --out` writes it (the calibration file
/// `optimize(calibrated=...)` reads), through the library's writer.
#[pyfunction]
#[pyo3(signature = (problem, measured, kwargs, out=None))]
fn calibrate(
    py: Python<'_>,
    problem: Option<&Bound<'_, PyAny>>,
    measured: &Bound<'_, PyAny>,
    kwargs: &Bound<'_, PyDict>,
    out: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let measured = path("measured", measured)?;
    let out = out
        .filter(|o| !o.is_none())
        .map(|o| path("out", o))
        .transpose()?;
    if let Some(out) = &out {
        advisor::files::check_output("out", out, &[("measured", &measured)]).map_err(file_error)?;
    }
    let text = read_file("measured", &measured)?;
    let req = CalibrateRequest::from_input(
        &source(problem)?,
        input(kwargs)?,
        &text,
        &measured.display().to_string(),
    )
    .map_err(input_error)?;
    let answer = interruptible(py, || req.run())?.map_err(request_error)?;
    let json = serde_json::to_value(&answer).expect("an answer serialises");
    if let Some(out) = &out {
        let text = format!("{json:#}\n");
        py.detach(|| advisor::files::write_file("out", out, text))
            .map_err(file_error)?;
    }
    Ok(json.to_string())
}

/// The JSON text of the file `path` given by keyword `keyword` (a calibration file), read within
/// the library's bounds and parsed as every door parses JSON ([`advisor::limits::json`]: a key
/// given twice is refused, naming it), re-serialised for `json.loads`.
#[pyfunction]
fn read_json(keyword: &str, path: &Bound<'_, PyAny>) -> PyResult<String> {
    let path = self::path(keyword, path)?;
    let text = read_file(keyword, &path)?;
    let v = advisor::limits::json(&text).map_err(|e| {
        PyValueError::new_err(format!("{keyword} {}: not JSON ({e})", path.display()))
    })?;
    Ok(v.to_string())
}

/// Every parameter: `(name, SI unit, default or None, allowed range, meaning)`, as `advisor
/// params` lists them.
#[pyfunction]
fn parameters() -> Vec<(String, String, Option<f64>, String, String)> {
    advisor::report::tables::params::param_rows()
        .into_iter()
        .map(|(name, unit, default, allowed, doc)| {
            (name.into(), unit.into(), default, allowed, doc.into())
        })
        .collect()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    m.add_function(wrap_pyfunction!(report, m)?)?;
    m.add_function(wrap_pyfunction!(calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(control, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_function(wrap_pyfunction!(read_json, m)?)?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("METRIC_COLUMNS", METRIC_COLUMNS.to_vec())?;
    // Each request's option names, the package's keywords (python/tests checks its signatures
    // against them), and the defaults its signatures take.
    let options = PyDict::new(m.py());
    options.set_item("simulate", advisor::request::simulate::options())?;
    options.set_item("sweep", advisor::request::sweep::OPTIONS.to_vec())?;
    options.set_item("optimize", advisor::request::optimize::OPTIONS.to_vec())?;
    options.set_item("control", advisor::request::control::OPTIONS.to_vec())?;
    options.set_item("calibrate", advisor::request::calibrate::OPTIONS.to_vec())?;
    options.set_item("scenario", vec!["pulse"])?;
    m.add("OPTIONS", options)?;
    m.add("CHOICES", advisor::request::scenario::CHOICES.to_vec())?;
    m.add(
        "DEFAULT_TRACE_STEP_S",
        advisor::request::simulate::DEFAULT_TRACE_STEP_S,
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
