//! `advisor-fmu`: the FMI 3.0 C API of the actuator FMU, Co-Simulation only.
//!
//! Written by hand rather than with `fmi-export`: that crate declares the variables as fields of
//! a struct with compile-time start values and generates `modelDescription.xml` from them, while
//! this FMU's variables are the rows of `advisor::params::PARAMS` with start values from the
//! user's problem at `advisor fmu` time; it also needs libclang (bindgen) to build. The C API is
//! plain data and function pointers, so the declarations below are all it takes.
//!
//! Each instance starts from `resources/problem.toml` (checked against the instantiation token
//! of its `modelDescription.xml`), takes parameter values and the inputs `spool_command`,
//! `external_force_n` through `fmi3SetFloat64` / `fmi3SetInt64` (enumerations), and advances an
//! [`advisor::cosim::Stepper`] in `fmi3DoStep`. Variables and value references come from
//! [`advisor::fmu`], the same table the description is generated from. Model Exchange and
//! Scheduled Execution are not offered (their instantiate functions return NULL); the other
//! functions of the standard are exported and answer `fmi3Error` where they do not apply.
//! FMU states (get/set, not serialised) are supported: the stepper is a plain value.
//!
//! **Misuse that costs nothing to detect is an error, not a crash.** The instance handed to the
//! importer is not a pointer to memory but a number from a registry of live instances, never
//! reused: a second `fmi3FreeInstance` is ignored, and any call on a freed (or never issued)
//! handle returns `fmi3Error` instead of touching freed memory. FMU states are numbered the same
//! way within their instance (a state freed twice, or used after it was freed, is an error), and
//! are freed with it. A call on an instance that is already inside a call (from another thread,
//! or from the importer's logger) returns `fmi3Error` instead of aliasing it. Null pointers the
//! standard allows (a null instance to free, no logger, no categories, empty value arrays) are
//! accepted; a null resource path is refused at instantiation (the FMU needs its resources), and
//! the resources' problem file is read within the library's bounds (`advisor::limits`).

#![allow(clippy::missing_safety_doc)] // the FMI standard is the contract of every function

use advisor::cosim::{CosimInput, Stepper};
use advisor::fmu::{load_resources, output_value, ResourceError, Variable};
use advisor::problem::Problem;
use std::collections::BTreeMap;
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

pub type Fmi3Status = i32;
pub const OK: Fmi3Status = 0;
pub const WARNING: Fmi3Status = 1;
pub const ERROR: Fmi3Status = 3;
pub const FATAL: Fmi3Status = 4;

type Vr = u32;
type LogCallback = unsafe extern "C" fn(*mut c_void, Fmi3Status, *const c_char, *const c_char);

/// Where an instance is in the FMI state machine (the parts this FMU distinguishes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Instantiated,
    Initialization,
    Step,
    Terminated,
    /// After an error: only reset, terminate or free.
    Failed,
}

/// Everything an instance holds; also its FMU state.
#[derive(Clone)]
struct Snapshot {
    mode: Mode,
    problem: Problem,
    input: CosimInput,
    start_time: f64,
    /// The importer's stop time (`fmi3EnterInitializationMode`), if it gave one: no step may go
    /// past it.
    stop_time: Option<f64>,
    stepper: Option<Stepper>,
    /// A tunable parameter changed in step mode: the next step takes it.
    retune: bool,
}

pub struct Instance {
    name: String,
    environment: *mut c_void,
    log: Option<LogCallback>,
    logging_on: bool,
    /// The problem of the resources, for `fmi3Reset`.
    initial: Problem,
    now: Snapshot,
    /// FMU states handed out (`fmi3GetFMUState`), by number.
    states: BTreeMap<usize, Snapshot>,
}

// SAFETY: the raw pointer is the importer's environment, only handed back to its own logger;
// FMI lets an importer call an instance from any thread, one call at a time, which the
// registry's per-instance lock enforces.
unsafe impl Send for Instance {}

/// Live instances by handle. Handles are numbers from [`NEXT_HANDLE`], never reused, so a freed
/// handle is never mistaken for a newer instance.
static INSTANCES: Mutex<BTreeMap<usize, Arc<Mutex<Instance>>>> = Mutex::new(BTreeMap::new());
/// The next instance handle, and the next FMU state number (both from 1: 0 is NULL).
static NEXT_HANDLE: AtomicUsize = AtomicUsize::new(1);

fn instances() -> MutexGuard<'static, BTreeMap<usize, Arc<Mutex<Instance>>>> {
    INSTANCES.lock().unwrap_or_else(|e| e.into_inner())
}

/// A fresh handle (or FMU state number).
fn next_handle() -> usize {
    NEXT_HANDLE.fetch_add(1, Ordering::Relaxed)
}

impl Instance {
    fn log(&self, status: Fmi3Status, message: &str) {
        let Some(cb) = self.log else { return };
        if status == OK && !self.logging_on {
            return;
        }
        let category = if status >= ERROR {
            "logStatusError"
        } else {
            "logEvents"
        };
        let text = format!("{}: {message}", self.name).replace('\0', " ");
        if let (Ok(c), Ok(m)) = (CString::new(category), CString::new(text)) {
            // SAFETY: the importer's callback with its own environment, strings valid for the call.
            unsafe { cb(self.environment, status, c.as_ptr(), m.as_ptr()) };
        }
    }

    fn fail(&mut self, message: &str) -> Fmi3Status {
        self.log(ERROR, message);
        ERROR
    }

    /// Outputs at the current point: from the stepper, or from the initial state before it runs.
    fn outputs(&self) -> Result<advisor::simulate::TraceRow, String> {
        match &self.now.stepper {
            Some(s) => Ok(s.outputs()),
            None => Stepper::new(&self.now.problem, self.now.start_time)
                .map(|s| s.outputs())
                .map_err(|e| e.to_string()),
        }
    }

    fn get_f64(&self, vr: Vr) -> Result<f64, String> {
        match Variable::of(vr) {
            Some(Variable::Time) => Ok(self
                .now
                .stepper
                .as_ref()
                .map_or(self.now.start_time, |s| s.time())),
            Some(Variable::SpoolCommand) => Ok(self.now.input.spool_command),
            Some(Variable::ExternalForce) => Ok(self.now.input.external_force_n),
            Some(Variable::Output(k)) => {
                let row = self.outputs()?;
                output_value(&row, k).ok_or_else(|| format!("no output {k}"))
            }
            Some(Variable::Param(s)) => Ok(Variable::param_value(s, &self.now.problem)),
            _ => Err(format!("value reference {vr} is not a Float64 variable")),
        }
    }

    fn set_f64(&mut self, vr: Vr, value: f64) -> Result<(), String> {
        let mode = self.now.mode;
        match Variable::of(vr) {
            Some(Variable::SpoolCommand) => self.now.input.spool_command = value,
            Some(Variable::ExternalForce) => self.now.input.external_force_n = value,
            Some(Variable::Param(s)) => {
                let stepping = mode == Mode::Step;
                if stepping && !Variable::tunable(s) {
                    return Err(format!(
                        "{} is a fixed parameter: it can be set before initialisation ends, not while stepping",
                        s.name
                    ));
                }
                Variable::set_param(s, &mut self.now.problem, value).map_err(|e| e.to_string())?;
                self.now.retune |= stepping;
            }
            _ => return Err(format!("value reference {vr} cannot be set as Float64")),
        }
        Ok(())
    }

    fn get_i64(&self, vr: Vr) -> Result<i64, String> {
        match Variable::of(vr) {
            Some(Variable::Choice(c)) => Ok(c.value(&self.now.problem)),
            _ => Err(format!(
                "value reference {vr} is not an Enumeration variable"
            )),
        }
    }

    fn set_i64(&mut self, vr: Vr, value: i64) -> Result<(), String> {
        match Variable::of(vr) {
            Some(Variable::Choice(c)) => {
                if self.now.mode == Mode::Step {
                    return Err(format!(
                        "{} is fixed: set it before initialisation ends",
                        c.name()
                    ));
                }
                c.set(&mut self.now.problem, value)
                    .map_err(|e| e.to_string())
            }
            _ => Err(format!(
                "value reference {vr} is not an Enumeration variable"
            )),
        }
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<f64, String> {
        if self.now.mode != Mode::Step {
            return Err(format!(
                "fmi3DoStep in mode {:?}: not in step mode",
                self.now.mode
            ));
        }
        let problem = &self.now.problem;
        let stepper = self
            .now
            .stepper
            .as_mut()
            .ok_or("fmi3DoStep before fmi3ExitInitializationMode")?;
        let now = stepper.time();
        if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(format!(
                "communication point {t} s does not continue the last one ({now} s)"
            ));
        }
        // The same rounding allowance as for the communication point: steps that add up to
        // the stop time in floating point may pass it by an ulp or so.
        if let Some(stop) = self.now.stop_time {
            if t + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!(
                    "a step from {t} s of {h} s goes past the stop time {stop} s"
                ));
            }
        }
        if self.now.retune {
            stepper.retune(problem).map_err(|e| e.to_string())?;
            self.now.retune = false;
        }
        stepper
            .advance(self.now.input, t + h)
            .map_err(|e| e.to_string())?;
        Ok(stepper.time())
    }
}

/// Run `f` on the live instance `instance`, turning a panic (a bug: the kernel does not panic on
/// input) into `fmi3Fatal` instead of unwinding into the importer. A null, freed or unknown
/// handle, or an instance already inside a call, is `fmi3Error` (logged when the instance is
/// known).
unsafe fn with(instance: *mut c_void, f: impl FnOnce(&mut Instance) -> Fmi3Status) -> Fmi3Status {
    let Some(inst) = instances().get(&(instance as usize)).cloned() else {
        return ERROR;
    };
    let mut guard = match inst.try_lock() {
        Ok(g) => g,
        Err(std::sync::TryLockError::Poisoned(e)) => e.into_inner(),
        Err(std::sync::TryLockError::WouldBlock) => return ERROR,
    };
    let inst = &mut *guard;
    match catch_unwind(AssertUnwindSafe(|| f(inst))) {
        Ok(s) => s,
        Err(_) => {
            inst.now.mode = Mode::Failed;
            inst.log(FATAL, "internal error (panic) in advisor-fmu");
            FATAL
        }
    }
}

unsafe fn text(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        // SAFETY: a NUL-terminated string from the importer.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// `(slice of value references, slice of values)` after checking the counts agree.
unsafe fn slices<'a, T>(
    vrs: *const Vr,
    n_vr: usize,
    values: *const T,
    n_values: usize,
) -> Option<(&'a [Vr], &'a [T])> {
    if n_vr != n_values || (n_vr > 0 && (vrs.is_null() || values.is_null())) {
        return None;
    }
    if n_vr == 0 {
        return Some((&[], &[]));
    }
    // SAFETY: arrays of the given lengths from the importer.
    unsafe {
        Some((
            std::slice::from_raw_parts(vrs, n_vr),
            std::slice::from_raw_parts(values, n_values),
        ))
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            i.logging_on = logging_on;
            OK
        })
    }
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const Vr,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: Option<LogCallback>,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let mut inst = Instance {
        name: unsafe { text(instance_name) },
        environment: instance_environment,
        log: log_message,
        logging_on,
        initial: Problem::default(),
        now: Snapshot {
            mode: Mode::Instantiated,
            problem: Problem::default(),
            input: CosimInput::default(),
            start_time: 0.0,
            stop_time: None,
            stepper: None,
            retune: false,
        },
        states: BTreeMap::new(),
    };
    let token = unsafe { text(instantiation_token) };
    let loaded = if resource_path.is_null() {
        Err(ResourceError::NoResources)
    } else {
        let path = std::path::Path::new(&unsafe { text(resource_path) }).join("problem.toml");
        advisor::limits::read_input("resource", &path)
            .map_err(ResourceError::from)
            .and_then(|src| load_resources(&src, &token))
    };
    match loaded {
        Ok(p) => {
            inst.initial = p.clone();
            inst.now.problem = p;
            let handle = next_handle();
            instances().insert(handle, Arc::new(Mutex::new(inst)));
            handle as *mut c_void
        }
        Err(e) => {
            inst.log(ERROR, &format!("cannot instantiate: {e}"));
            std::ptr::null_mut()
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log_message: Option<LogCallback>,
) -> *mut c_void {
    std::ptr::null_mut()
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    _environment: *mut c_void,
    _log_message: Option<LogCallback>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> *mut c_void {
    std::ptr::null_mut()
}

/// Frees a live instance (and its FMU states); a null, freed or unknown handle is ignored. An
/// instance inside a call on another thread is freed when that call returns.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    let removed = instances().remove(&(instance as usize));
    drop(removed);
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: bool,
    stop_time: f64,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            if i.now.mode != Mode::Instantiated {
                return i.fail("fmi3EnterInitializationMode: not in the instantiated state");
            }
            if !start_time.is_finite() {
                return i.fail("start time must be finite");
            }
            // FMI 3.0 §3.2.4: a defined stop time bounds every step; one before the start
            // (or not a number) leaves no step to take.
            if stop_time_defined && (stop_time.is_nan() || stop_time < start_time) {
                return i.fail(&format!(
                    "stop time {stop_time} s is before the start time {start_time} s"
                ));
            }
            i.now.stop_time = stop_time_defined.then_some(stop_time);
            // The integrator's accuracy is the rtol parameter, not the importer's tolerance.
            i.now.start_time = start_time;
            i.now.mode = Mode::Initialization;
            OK
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            if i.now.mode != Mode::Initialization {
                return i.fail("fmi3ExitInitializationMode: not in initialization mode");
            }
            match Stepper::new(&i.now.problem, i.now.start_time) {
                Ok(s) => {
                    i.now.stepper = Some(s);
                    i.now.mode = Mode::Step;
                    OK
                }
                Err(e) => {
                    i.now.mode = Mode::Failed;
                    i.fail(&e.to_string())
                }
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> Fmi3Status {
    // Only reachable from event mode, which this FMU does not have.
    unsafe { with(instance, |i| i.fail("fmi3EnterStepMode: no event mode")) }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            i.now.mode = Mode::Terminated;
            OK
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            i.now = Snapshot {
                mode: Mode::Instantiated,
                problem: i.initial.clone(),
                input: CosimInput::default(),
                start_time: 0.0,
                stop_time: None,
                stepper: None,
                retune: false,
            };
            OK
        })
    }
}

#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            let flags = [event_handling_needed, terminate_simulation, early_return];
            for f in flags.into_iter().filter(|f| !f.is_null()) {
                // SAFETY: out-parameters from the importer.
                *f = false;
            }
            match i.do_step(current_communication_point, communication_step_size) {
                Ok(t) => {
                    if !last_successful_time.is_null() {
                        *last_successful_time = t;
                    }
                    OK
                }
                Err(e) => {
                    if !last_successful_time.is_null() {
                        *last_successful_time = current_communication_point;
                    }
                    i.now.mode = Mode::Failed;
                    i.fail(&e)
                }
            }
        })
    }
}

/// `values[k] = get(vrs[k])` for every value reference: the body of the typed getters.
unsafe fn get_all<T>(
    instance: *mut c_void,
    (vrs, n_vr, values, n_values): (*const Vr, usize, *mut T, usize),
    what: &str,
    get: fn(&Instance, Vr) -> Result<T, String>,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            let Some((vrs, _)) = slices(vrs, n_vr, values as *const T, n_values) else {
                return i.fail(&format!(
                    "{what}: value references and values differ in number"
                ));
            };
            for (k, &vr) in vrs.iter().enumerate() {
                match get(i, vr) {
                    Ok(v) => *values.add(k) = v,
                    Err(e) => return i.fail(&e),
                }
            }
            OK
        })
    }
}

/// `set(vrs[k], values[k])` for every value reference: the body of the typed setters.
unsafe fn set_all<T: Copy>(
    instance: *mut c_void,
    (vrs, n_vr, values, n_values): (*const Vr, usize, *const T, usize),
    what: &str,
    set: fn(&mut Instance, Vr, T) -> Result<(), String>,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            let Some((vrs, values)) = slices(vrs, n_vr, values, n_values) else {
                return i.fail(&format!(
                    "{what}: value references and values differ in number"
                ));
            };
            for (&vr, &v) in vrs.iter().zip(values) {
                if let Err(e) = set(i, vr, v) {
                    return i.fail(&e);
                }
            }
            OK
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vrs: *const Vr,
    n_vr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    unsafe {
        get_all(
            instance,
            (vrs, n_vr, values, n_values),
            "fmi3GetFloat64",
            Instance::get_f64,
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vrs: *const Vr,
    n_vr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    unsafe {
        set_all(
            instance,
            (vrs, n_vr, values, n_values),
            "fmi3SetFloat64",
            Instance::set_f64,
        )
    }
}

/// Enumerations are read and written as Int64 (FMI 3.0).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetInt64(
    instance: *mut c_void,
    vrs: *const Vr,
    n_vr: usize,
    values: *mut i64,
    n_values: usize,
) -> Fmi3Status {
    unsafe {
        get_all(
            instance,
            (vrs, n_vr, values, n_values),
            "fmi3GetInt64",
            Instance::get_i64,
        )
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt64(
    instance: *mut c_void,
    vrs: *const Vr,
    n_vr: usize,
    values: *const i64,
    n_values: usize,
) -> Fmi3Status {
    unsafe {
        set_all(
            instance,
            (vrs, n_vr, values, n_values),
            "fmi3SetInt64",
            Instance::set_i64,
        )
    }
}

/// Getters and setters of the types this FMU has no variables of: fine for zero value
/// references, an error naming the function otherwise.
macro_rules! no_variables_of_type {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            instance: *mut c_void, _vrs: *const Vr, n_vr: usize, $($arg: $t),*
        ) -> Fmi3Status {
            $(let _ = $arg;)*
            unsafe { with(instance, |i| if n_vr == 0 { OK } else {
                i.fail(concat!(stringify!($name), ": the FMU has no variables of this type"))
            }) }
        }
    )*};
}

no_variables_of_type! {
    fmi3GetFloat32(values: *mut f32, n: usize);
    fmi3SetFloat32(values: *const f32, n: usize);
    fmi3GetInt8(values: *mut i8, n: usize);
    fmi3SetInt8(values: *const i8, n: usize);
    fmi3GetUInt8(values: *mut u8, n: usize);
    fmi3SetUInt8(values: *const u8, n: usize);
    fmi3GetInt16(values: *mut i16, n: usize);
    fmi3SetInt16(values: *const i16, n: usize);
    fmi3GetUInt16(values: *mut u16, n: usize);
    fmi3SetUInt16(values: *const u16, n: usize);
    fmi3GetInt32(values: *mut i32, n: usize);
    fmi3SetInt32(values: *const i32, n: usize);
    fmi3GetUInt32(values: *mut u32, n: usize);
    fmi3SetUInt32(values: *const u32, n: usize);
    fmi3GetUInt64(values: *mut u64, n: usize);
    fmi3SetUInt64(values: *const u64, n: usize);
    fmi3GetBoolean(values: *mut bool, n: usize);
    fmi3SetBoolean(values: *const bool, n: usize);
    fmi3GetString(values: *mut *const c_char, n: usize);
    fmi3SetString(values: *const *const c_char, n: usize);
    fmi3GetBinary(sizes: *mut usize, values: *mut *const u8, n: usize);
    fmi3SetBinary(sizes: *const usize, values: *const *const u8, n: usize);
    fmi3GetClock(values: *mut bool);
    fmi3SetClock(values: *const bool);
}

/// FMU states are numbers within their instance (as instances are): `*state` null asks for a
/// new one, a number of this instance's states is overwritten (FMI 3.0 allows reuse).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: *mut c_void,
    state: *mut *mut c_void,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            if state.is_null() {
                return i.fail("fmi3GetFMUState: null state pointer");
            }
            let snap = i.now.clone();
            let id = *state as usize;
            if id == 0 {
                let id = next_handle();
                i.states.insert(id, snap);
                *state = id as *mut c_void;
            } else if let Some(slot) = i.states.get_mut(&id) {
                *slot = snap;
            } else {
                return i.fail("fmi3GetFMUState: not an FMU state of this instance (freed, or another instance's)");
            }
            OK
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: *mut c_void, state: *mut c_void) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            if state.is_null() {
                return i.fail("fmi3SetFMUState: null state");
            }
            match i.states.get(&(state as usize)) {
                Some(snap) => {
                    i.now = snap.clone();
                    OK
                }
                None => i.fail("fmi3SetFMUState: not an FMU state of this instance (freed, or another instance's)"),
            }
        })
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: *mut c_void,
    state: *mut *mut c_void,
) -> Fmi3Status {
    unsafe {
        with(instance, |i| {
            // A null pointer, or a null state: nothing to free (FMI 3.0).
            if state.is_null() || (*state).is_null() {
                return OK;
            }
            if i.states.remove(&(*state as usize)).is_none() {
                return i.fail("fmi3FreeFMUState: not an FMU state of this instance (freed already, or another instance's)");
            }
            *state = std::ptr::null_mut();
            OK
        })
    }
}

/// Functions of the standard that do not apply to this FMU (serialisation, derivatives,
/// dependencies, configuration, clocks, events, Model Exchange): exported, answering
/// `fmi3Error` with a message.
macro_rules! not_supported {
    ($($name:ident($($arg:ident: $t:ty),*);)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: *mut c_void, $($arg: $t),*) -> Fmi3Status {
            $(let _ = $arg;)*
            unsafe { with(instance, |i| i.fail(concat!(stringify!($name), " is not supported by this Co-Simulation FMU"))) }
        }
    )*};
}

not_supported! {
    fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize);
    fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize);
    fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void);
    fmi3GetNumberOfVariableDependencies(vr: Vr, n: *mut usize);
    fmi3GetVariableDependencies(dependent: Vr, a: *mut usize, b: *mut Vr, c: *mut usize, d: *mut i32, n: usize);
    fmi3GetDirectionalDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, s: *const f64, ns: usize, d: *mut f64, nd: usize);
    fmi3GetAdjointDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, s: *const f64, ns: usize, d: *mut f64, nd: usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(v: *const Vr, n: usize, x: *mut f64, q: *mut i32);
    fmi3GetIntervalFraction(v: *const Vr, n: usize, c: *mut u64, r: *mut u64, q: *mut i32);
    fmi3GetShiftDecimal(v: *const Vr, n: usize, x: *mut f64);
    fmi3GetShiftFraction(v: *const Vr, n: usize, c: *mut u64, r: *mut u64);
    fmi3SetIntervalDecimal(v: *const Vr, n: usize, x: *const f64);
    fmi3SetIntervalFraction(v: *const Vr, n: usize, c: *const u64, r: *const u64);
    fmi3SetShiftDecimal(v: *const Vr, n: usize, x: *const f64);
    fmi3SetShiftFraction(v: *const Vr, n: usize, c: *const u64, r: *const u64);
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64);
    fmi3EnterEventMode();
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(no_set: bool, enter: *mut bool, term: *mut bool);
    fmi3SetTime(t: f64);
    fmi3SetContinuousStates(x: *const f64, n: usize);
    fmi3GetContinuousStateDerivatives(x: *mut f64, n: usize);
    fmi3GetEventIndicators(x: *mut f64, n: usize);
    fmi3GetContinuousStates(x: *mut f64, n: usize);
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize);
    fmi3GetNumberOfEventIndicators(n: *mut usize);
    fmi3GetNumberOfContinuousStates(n: *mut usize);
    fmi3GetOutputDerivatives(v: *const Vr, n: usize, o: *const i32, x: *mut f64, nx: usize);
    fmi3ActivateModelPartition(clock: Vr, t: f64);
}

#[cfg(test)]
mod tests {
    //! The API driven from Rust as an importer would (the FMPy check in `fmu/check.sh` drives
    //! the packed FMU from Python).
    use super::*;
    use advisor::fmu::{instantiation_token, VR_OUTPUTS, VR_PARAMS, VR_SPOOL_COMMAND};

    struct Fmu(*mut c_void);

    impl Drop for Fmu {
        fn drop(&mut self) {
            unsafe { fmi3FreeInstance(self.0) };
        }
    }

    fn instantiate(problem: &Problem, dir: &std::path::Path, token: &str) -> Fmu {
        std::fs::write(dir.join("problem.toml"), problem.to_toml()).unwrap();
        let name = CString::new("test").unwrap();
        let token = CString::new(token).unwrap();
        let path = CString::new(format!("{}/", dir.display())).unwrap();
        let ptr = unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                path.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                std::ptr::null(),
            )
        };
        Fmu(ptr)
    }

    fn scratch(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("advisor-fmu-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn get(f: &Fmu, vr: Vr) -> f64 {
        let mut v = f64::NAN;
        assert_eq!(unsafe { fmi3GetFloat64(f.0, &vr, 1, &mut v, 1) }, OK);
        v
    }

    fn set(f: &Fmu, vr: Vr, v: f64) -> Fmi3Status {
        unsafe { fmi3SetFloat64(f.0, &vr, 1, &v, 1) }
    }

    #[test]
    fn a_pulse_through_the_c_api_matches_the_stepper() {
        let p = Problem::default();
        let dir = scratch("pulse");
        let f = instantiate(&p, &dir, &instantiation_token(&p.to_toml()));
        assert!(!f.0.is_null());
        let mass_vr = VR_PARAMS + 21;
        assert_eq!(set(&f, mass_vr, 47.0), OK);
        assert_eq!(set(&f, mass_vr, -1.0), ERROR, "out of range is refused");
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(f.0, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(fmi3ExitInitializationMode(f.0), OK);
        }
        let mut reference = p.clone();
        reference.set_value("mass", Some(47.0)).unwrap();
        let mut s = Stepper::new(&reference, 0.0).unwrap();
        let dt = 1e-4;
        for k in 0..3000 {
            let t = k as f64 * dt;
            let u = if (0.01..0.21).contains(&t) { 1.0 } else { 0.0 };
            assert_eq!(set(&f, VR_SPOOL_COMMAND, u), OK);
            let (mut a, mut b, mut c, mut last) = (true, true, true, 0.0);
            let status = unsafe { fmi3DoStep(f.0, t, dt, true, &mut a, &mut b, &mut c, &mut last) };
            assert_eq!(status, OK, "step {k}");
            s.advance(
                CosimInput {
                    spool_command: u,
                    external_force_n: 0.0,
                },
                t + dt,
            )
            .unwrap();
        }
        let row = s.outputs();
        assert_eq!(get(&f, VR_OUTPUTS + 1), row.position_m);
        assert_eq!(get(&f, VR_OUTPUTS + 3), row.p1_pa);
        // A fixed parameter cannot change while stepping; a tunable one can.
        assert_eq!(set(&f, mass_vr, 50.0), ERROR);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn the_stop_time_bounds_every_step_and_may_not_precede_the_start() {
        let p = Problem::default();
        let dir = scratch("stop");
        let token = instantiation_token(&p.to_toml());
        let step = |f: &Fmu, t: f64, h: f64| {
            let (mut a, mut b, mut c, mut last) = (false, false, false, f64::NAN);
            let status = unsafe { fmi3DoStep(f.0, t, h, true, &mut a, &mut b, &mut c, &mut last) };
            (status, last)
        };
        let f = instantiate(&p, &dir, &token);
        assert_eq!(
            unsafe { fmi3EnterInitializationMode(f.0, false, 0.0, 1.0, true, 0.5) },
            ERROR,
            "stop time before the start time"
        );
        let f = instantiate(&p, &dir, &token);
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(f.0, false, 0.0, 0.0, true, 0.003),
                OK
            );
            assert_eq!(fmi3ExitInitializationMode(f.0), OK);
        }
        // Three steps of 1 ms reach the stop time (their sum rounds past it by an ulp)...
        let mut t = 0.0;
        for _ in 0..3 {
            assert_eq!(step(&f, t, 0.001).0, OK, "at {t}");
            t += 0.001;
        }
        // ...and one more is an error that leaves the last good time.
        assert_eq!(step(&f, t, 0.001), (ERROR, t));
        // Without a stop time, steps go on.
        let g = instantiate(&p, &dir, &token);
        unsafe {
            fmi3EnterInitializationMode(g.0, false, 0.0, 0.0, false, 0.0);
            fmi3ExitInitializationMode(g.0);
        }
        assert_eq!(step(&g, 0.0, 0.01).0, OK);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_wrong_token_is_refused() {
        let p = Problem::default();
        let dir = scratch("token");
        let f = instantiate(&p, &dir, "{00000000-0000-0000-0000-000000000000}");
        assert!(f.0.is_null());
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn fmu_states_rewind_the_run() {
        let p = Problem::default();
        let dir = scratch("state");
        let f = instantiate(&p, &dir, &instantiation_token(&p.to_toml()));
        unsafe {
            fmi3EnterInitializationMode(f.0, false, 0.0, 0.0, false, 0.0);
            fmi3ExitInitializationMode(f.0);
        }
        set(&f, VR_SPOOL_COMMAND, 1.0);
        let step = |t: f64| {
            let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
            unsafe { fmi3DoStep(f.0, t, 1e-3, true, &mut a, &mut b, &mut c, &mut last) }
        };
        for k in 0..20 {
            assert_eq!(step(k as f64 * 1e-3), OK);
        }
        let mut state: *mut c_void = std::ptr::null_mut();
        assert_eq!(unsafe { fmi3GetFMUState(f.0, &mut state) }, OK);
        let x20 = get(&f, VR_OUTPUTS + 1);
        for k in 20..40 {
            assert_eq!(step(k as f64 * 1e-3), OK);
        }
        assert!(get(&f, VR_OUTPUTS + 1) > x20);
        assert_eq!(unsafe { fmi3SetFMUState(f.0, state) }, OK);
        assert_eq!(get(&f, VR_OUTPUTS + 1), x20);
        assert_eq!(unsafe { fmi3FreeFMUState(f.0, &mut state) }, OK);
        assert!(state.is_null());
        let _ = std::fs::remove_dir_all(dir);
    }

    /// One DoStep of 1 ms at `t`.
    fn step(f: &Fmu, t: f64) -> Fmi3Status {
        let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
        unsafe { fmi3DoStep(f.0, t, 1e-3, true, &mut a, &mut b, &mut c, &mut last) }
    }

    #[test]
    fn freeing_twice_and_calls_after_free_are_errors_not_crashes() {
        let p = Problem::default();
        let dir = scratch("free");
        let f = instantiate(&p, &dir, &instantiation_token(&p.to_toml()));
        unsafe {
            assert_eq!(
                fmi3EnterInitializationMode(f.0, false, 0.0, 0.0, false, 0.0),
                OK
            );
            assert_eq!(fmi3ExitInitializationMode(f.0), OK);
        }
        assert_eq!(step(&f, 0.0), OK);
        // Misuse: terminate, free, free (and Drop frees a third time).
        unsafe {
            assert_eq!(fmi3Terminate(f.0), OK);
            fmi3FreeInstance(f.0);
            fmi3FreeInstance(f.0);
        }
        // Every kind of call on the freed handle answers fmi3Error.
        let mut v = 0.0;
        let vr = VR_OUTPUTS + 1;
        unsafe {
            assert_eq!(fmi3GetFloat64(f.0, &vr, 1, &mut v, 1), ERROR);
            assert_eq!(fmi3SetFloat64(f.0, &vr, 1, &v, 1), ERROR);
            assert_eq!(fmi3Terminate(f.0), ERROR);
            assert_eq!(fmi3Reset(f.0), ERROR);
            assert_eq!(fmi3SetDebugLogging(f.0, true, 0, std::ptr::null()), ERROR);
            assert_eq!(
                fmi3GetInt32(f.0, std::ptr::null(), 0, std::ptr::null_mut(), 0),
                ERROR
            );
            assert_eq!(fmi3EnterEventMode(f.0), ERROR);
        }
        assert_eq!(step(&f, 1e-3), ERROR);
        // A handle that was never issued, and null.
        let stray = Fmu(0xdead_beef as *mut c_void);
        assert_eq!(step(&stray, 0.0), ERROR);
        unsafe {
            assert_eq!(fmi3Terminate(std::ptr::null_mut()), ERROR);
            fmi3FreeInstance(std::ptr::null_mut());
        }
        // A new instance gets a new handle: the freed one stays dead.
        let g = instantiate(&p, &dir, &instantiation_token(&p.to_toml()));
        assert!(!g.0.is_null() && g.0 != f.0);
        assert_eq!(unsafe { fmi3Terminate(f.0) }, ERROR);
        assert_eq!(unsafe { fmi3Terminate(g.0) }, OK);
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn fmu_states_freed_twice_or_used_after_free_are_errors() {
        let p = Problem::default();
        let dir = scratch("states");
        let token = instantiation_token(&p.to_toml());
        let f = instantiate(&p, &dir, &token);
        let g = instantiate(&p, &dir, &token);
        let mut state: *mut c_void = std::ptr::null_mut();
        unsafe {
            assert_eq!(fmi3GetFMUState(f.0, &mut state), OK);
            assert!(!state.is_null());
            // Another instance's state is not this one's.
            assert_eq!(fmi3SetFMUState(g.0, state), ERROR);
            let mut copy = state;
            assert_eq!(fmi3FreeFMUState(g.0, &mut copy), ERROR);
            // Reuse overwrites; free once; then it is gone.
            assert_eq!(fmi3GetFMUState(f.0, &mut state), OK);
            let kept = state;
            assert_eq!(fmi3FreeFMUState(f.0, &mut state), OK);
            assert!(state.is_null());
            let mut again = kept;
            assert_eq!(fmi3FreeFMUState(f.0, &mut again), ERROR);
            assert_eq!(fmi3SetFMUState(f.0, kept), ERROR);
            let mut stale = kept;
            assert_eq!(fmi3GetFMUState(f.0, &mut stale), ERROR);
            // Null where the standard allows it: nothing to free.
            assert_eq!(fmi3FreeFMUState(f.0, std::ptr::null_mut()), OK);
            assert_eq!(fmi3FreeFMUState(f.0, &mut state), OK);
            // A state not freed goes with its instance.
            assert_eq!(fmi3GetFMUState(f.0, &mut state), OK);
            fmi3FreeInstance(f.0);
            assert_eq!(fmi3SetFMUState(f.0, state), ERROR);
        }
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn a_null_resource_path_is_refused_and_the_resources_are_read_within_bounds() {
        let p = Problem::default();
        let token = CString::new(instantiation_token(&p.to_toml())).unwrap();
        let name = CString::new("test").unwrap();
        let at = |path: *const c_char| unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                path,
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                std::ptr::null(),
            )
        };
        assert!(at(std::ptr::null()).is_null());
        // A resources folder whose problem.toml never ends (a link to /dev/zero): refused at
        // the input limit, not read forever.
        let dir = scratch("zero");
        let _ = std::fs::remove_file(dir.join("problem.toml"));
        std::os::unix::fs::symlink("/dev/zero", dir.join("problem.toml")).unwrap();
        let path = CString::new(format!("{}/", dir.display())).unwrap();
        assert!(at(path.as_ptr()).is_null());
        let _ = std::fs::remove_dir_all(dir);
    }
}
