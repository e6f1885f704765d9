//! Requests: the library's one front door. Every question a door asks (the command line, the
//! Python package, the FMU's packing, the server) is put together here, once: a request is
//! built from a [`Source`] (the problem file or the embedded default) and an [`Input`] (named
//! values, as each door has them), owns its defaults and domain rules, validates to typed
//! errors, and runs to an answer whose `json()` is the SPEC §4 object every door returns. A door
//! only translates its own input form into an [`Input`] and the answer (or the error, spelled
//! its way: [`crate::spelling::Spelling`]) into its own output form.
//!
//! Requests: [`SimulateRequest`], [`OptimizeRequest`] (and the report's, which judges or
//! optimises the same question: [`ReportRequest`]), [`CalibrateRequest`]. The exit status a
//! door reports for an outcome is [`ExitStatus`], one table for every door.

pub mod calibrate;
pub mod calibrated;
pub mod control;
pub mod envelope;
pub mod explorer;
pub mod fit;
pub mod fmu;
pub mod input;
pub mod merge;
pub mod optimize;
pub mod plot_sweep;
pub mod replay;
pub mod report;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod validate;
pub mod view;

pub use crate::optimize::OptimizeOutcome;
/// The thread pool a door runs a call on, each thread carrying the call's stop (Ctrl-C).
pub use crate::study::task_pool;
pub use calibrate::CalibrateRequest;
pub use calibrated::Calibrated;
pub use control::ControlRequest;
pub use input::{Input, Value};
pub use optimize::{OptimizeAnswer, OptimizeRequest, Study};
pub use report::ReportRequest;
pub use scenario::Source;
pub use simulate::SimulateRequest;

use crate::analysis::AnalysisError;
use crate::calibrate::SetupError;
use crate::optimize::{OptimizeError, SettingsError};
use crate::problem::{Field, InputError};
use crate::report::plot::PlotError;
use crate::simulate::SimError;
use crate::spelling::{Describe, Spelling};

/// Answer an optimize request: the call `advisor optimize` makes (the robust search over the
/// request's envelope, with the real-oil check and the least-fragile choice), without progress
/// reports (`advisor::optimize` at the crate root). `advisor::optimize(&OptimizeRequest::new(problem,
/// 20.63e6))` at 47 kg gives the
/// command line's recommendation.
pub fn run_optimize(request: &OptimizeRequest) -> Result<OptimizeAnswer, RequestError> {
    request.run(&mut ())
}

/// The outcome of a command as an exit status: one table for every door (the command line
/// exits with it; Python raises `ValueError` for 2, `InfeasibleError` or `SimulationError` for
/// 1, `SimulationError` for 3; the server answers 400, 200 with the result, 500).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitStatus {
    /// 0: the answer.
    Success = 0,
    /// 1: no design meets the limits, or the run failed physically (the rod reached an end of
    /// the stroke): a result, with its output.
    Unmet = 1,
    /// 2: invalid input or usage; nothing was run.
    Input = 2,
    /// 3: the solver failed numerically on valid input: a defect of the integrator, not a
    /// property of the design.
    Solver = 3,
}

impl ExitStatus {
    /// Every status, in order, with what it means (for `--help` and the README).
    pub const TABLE: [(ExitStatus, &'static str); 4] = [
        (Self::Success, "success"),
        (
            Self::Unmet,
            "no design meets the limits, or the run failed physically (the rod reached an end of the stroke)",
        ),
        (Self::Input, "invalid input or usage"),
        (
            Self::Solver,
            "the solver failed numerically on valid input (a defect, not a result)",
        ),
    ];

    /// The process exit code.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The status of a run's failure.
    pub(crate) fn of_sim(e: &SimError) -> Self {
        if e.is_solver() {
            Self::Solver
        } else if matches!(e, SimError::Input(_)) {
            Self::Input
        } else {
            Self::Unmet
        }
    }
}

/// The order in which a command line states a question's settings for a person to read it:
/// the move, the limit, the physics, the envelope, the design, the uncertainty box; the other
/// settings follow (the server's reproducing command lines).
pub const READING_ORDER: &[&str] = &[
    "from",
    "target",
    "tolerance",
    "pmax",
    "physics",
    "mass",
    "direction",
    "opening",
    "response_time",
    "response_model",
    "throttle_a",
    "throttle_b",
    "pump_pressure",
    "uncertain",
];

/// What every request answers: a typed value that serialises (serde) to the JSON object every
/// door returns, and the exit status of that outcome, which every door reports its own way
/// (the command line's exit code, Python's exception, the server's HTTP status).
pub trait Answer: serde::Serialize {
    /// The exit status of this answer: success, or a result that meets no limit.
    fn status(&self) -> ExitStatus;
}

/// Why a request could not be answered.
#[derive(Debug, thiserror::Error)]
pub enum RequestError {
    /// The input is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// An optimizer setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The optimization failed.
    #[error(transparent)]
    Optimize(Box<OptimizeError>),
    /// The calibration cannot be set up.
    #[error(transparent)]
    Calibrate(#[from] SetupError),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(Box<AnalysisError>),
    /// A figure cannot be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The control search failed.
    #[error(transparent)]
    Control(Box<crate::control::ControlError>),
    /// A trace step that is refused (before the run, or for this run's length).
    #[error(transparent)]
    Trace(#[from] crate::simulate::TraceError),
    /// A surrogate fit or prediction that cannot be made (`context` names the file).
    #[error("{context}{error}")]
    Surrogate {
        /// The file it concerns, as a prefix of the message.
        context: String,
        /// Why it failed.
        error: crate::surrogate::SurrogateError,
    },
    /// A data file that cannot be read as its kind (`origin` names it).
    #[error("{origin}: {message}")]
    Data {
        /// The data file's name.
        origin: String,
        /// Why it cannot be read.
        message: String,
    },
    /// Part files that cannot be merged.
    #[error(transparent)]
    Merge(#[from] crate::study::merge::MergeError),
}

impl From<OptimizeError> for RequestError {
    fn from(e: OptimizeError) -> Self {
        match e {
            OptimizeError::Input(i) => Self::Input(i),
            OptimizeError::Settings(s) => Self::Settings(s),
            OptimizeError::Sim(s) => Self::Sim(s),
            other => Self::Optimize(Box::new(other)),
        }
    }
}

impl From<AnalysisError> for RequestError {
    fn from(e: AnalysisError) -> Self {
        match e {
            AnalysisError::Input(i) => Self::Input(i),
            AnalysisError::Sim(s) => Self::Sim(s),
            other => Self::Analysis(Box::new(other)),
        }
    }
}

impl RequestError {
    /// The exit status of the error.
    pub fn status(&self) -> ExitStatus {
        match self {
            Self::Input(_) | Self::Settings(_) | Self::Calibrate(_) | Self::Trace(_) => {
                ExitStatus::Input
            }
            Self::Sim(e) => ExitStatus::of_sim(e),
            Self::Analysis(e) => match e.as_ref() {
                AnalysisError::NoDesign(s) => ExitStatus::of_sim(s),
                _ => ExitStatus::Unmet,
            },
            Self::Optimize(_) | Self::Plot(_) | Self::Control(_) => ExitStatus::Unmet,
            Self::Surrogate { error, .. } if error.is_infeasible() => ExitStatus::Unmet,
            Self::Surrogate { .. } | Self::Data { .. } => ExitStatus::Input,
            Self::Merge(crate::study::merge::MergeError::Incomplete { .. }) => ExitStatus::Unmet,
            Self::Merge(_) => ExitStatus::Input,
        }
    }

    /// The input error behind this one, if any.
    pub fn input(&self) -> Option<&InputError> {
        match self {
            Self::Input(e) | Self::Sim(SimError::Input(e)) => Some(e),
            _ => None,
        }
    }

    /// The setting the error is about, as `spelling` writes it, if it names one.
    pub fn field(&self, spelling: &dyn Spelling) -> Option<String> {
        match self {
            Self::Settings(e) => Some(e.field.describe(spelling)),
            Self::Trace(_) => Some(Field::option("trace_step").spell(spelling)),
            _ => self
                .input()
                .map(|e| e.spelled_field(spelling))
                .filter(|f| !f.is_empty()),
        }
    }

    /// The library's name of the setting the error is about.
    pub fn setting(&self) -> Option<Field> {
        self.input().map(InputError::field)
    }
}

impl Describe for RequestError {
    fn describe(&self, spelling: &dyn Spelling) -> String {
        match self {
            Self::Input(e) | Self::Sim(SimError::Input(e)) => e.describe(spelling),
            Self::Settings(e) => e.describe(spelling),
            Self::Optimize(e) => e.describe(spelling),
            Self::Calibrate(e) => e.describe(spelling),
            Self::Trace(e) => e.describe(spelling),
            Self::Surrogate { context, error } => format!("{context}{}", error.describe(spelling)),
            other => other.to_string(),
        }
    }
}
