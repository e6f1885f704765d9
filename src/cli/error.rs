//! The errors that end a command, and their exit status (SPEC §4): 0 success; 1 no design meets
//! the limits or the run failed physically (end of stroke); 2 invalid input or usage; 3 the
//! solver failed numerically on valid input (a defect, not a result: issue 15).

use super::spelling::FLAGS;
use advisor::analysis::AnalysisError;
use advisor::calibrate::SetupError;
use advisor::optimize::{OptimizeError, SettingsError};
use advisor::problem::InputError;
use advisor::report::plot::PlotError;
use advisor::simulate::SimError;
use advisor::spelling::Describe;

/// Exit status of a numerical solver failure.
pub const SOLVER_FAILURE_EXIT: u8 = 3;

/// Everything that can end a command unsuccessfully. The library's messages that point to a
/// setting are worded with the flags ([`FLAGS`]).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Input(#[from] InputError),
    // Worded here, so not a `#[source]`: the message would be printed twice by the chain.
    // Boxed, like `Analysis`: the large variants would make every `Result` of the binary large.
    #[error("{}", .0.describe(&FLAGS))]
    Optimize(Box<OptimizeError>),
    #[error("{}", .0.describe(&FLAGS))]
    Calibrate(SetupError),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The path in full (a real path can be long; the binary's catch-all cuts absurd ones).
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error(transparent)]
    Analysis(Box<AnalysisError>),
    #[error(transparent)]
    Report(#[from] PlotError),
    #[error(transparent)]
    Merge(#[from] advisor::study::merge::MergeError),
    /// An input file refused by the library's bounds ([`advisor::limits`]).
    #[error(transparent)]
    Read(#[from] advisor::limits::ReadError),
    /// A trace the library refuses (a step too fine for the run, [`advisor::simulate::trace`]).
    #[error("{}", .0.describe(&FLAGS))]
    Trace(advisor::simulate::TraceError),
    /// A result, not a crash: no design meets the limits.
    #[error("{0}")]
    Infeasible(String),
    /// A result that exits 1 (no design meets the limits) with its output: `output` goes to
    /// stdout as a success's would (under `--format json` it is the JSON answer, so no error
    /// object follows), `message` to stderr.
    #[error("{message}")]
    Unmet { output: String, message: String },
}

impl CliError {
    /// Exit status for this error (SPEC §4).
    pub fn exit_code(&self) -> u8 {
        if self.sim_error().is_some_and(SimError::is_solver) {
            return SOLVER_FAILURE_EXIT;
        }
        match self {
            Self::Input(_)
            | Self::Usage(_)
            | Self::Io { .. }
            | Self::Calibrate(_)
            | Self::Read(_)
            | Self::Trace(_) => 2,
            Self::Optimize(e) => {
                if e.is_input() {
                    2
                } else {
                    1
                }
            }
            Self::Sim(SimError::Input(_)) => 2,
            Self::Sim(_) | Self::Infeasible(_) | Self::Unmet { .. } => 1,
            Self::Analysis(e) => {
                if e.is_input() {
                    2
                } else {
                    1
                }
            }
            Self::Report(_) => 1,
            Self::Merge(e) => e.exit_code(),
        }
    }

    /// The setting the error is about, as the user wrote it (`--opening`, `--set mass`, a
    /// problem-file key), if it names one: the `field` of the JSON error object.
    pub fn field(&self, message: &str) -> Option<String> {
        let input = match self {
            Self::Input(e) | Self::Sim(SimError::Input(e)) => Some(e.field()),
            Self::Optimize(e) => match e.as_ref() {
                OptimizeError::Input(e) | OptimizeError::Sim(SimError::Input(e)) => Some(e.field()),
                _ => None,
            },
            Self::Read(e) => Some(e.setting()),
            _ => None,
        };
        match input {
            Some(f) if !f.is_empty() => Some(f.to_string()),
            // Messages about a flag start with it (`--pulse "x": …`, `--free: …`).
            _ => leading_flag(message),
        }
    }

    /// The simulation error behind this one, if any.
    fn sim_error(&self) -> Option<&SimError> {
        match self {
            Self::Sim(e) => Some(e),
            Self::Optimize(e) => match e.as_ref() {
                OptimizeError::Sim(e) => Some(e),
                _ => None,
            },
            Self::Analysis(e) => match e.as_ref() {
                AnalysisError::Sim(e) | AnalysisError::NoDesign(e) => Some(e),
                AnalysisError::Input(_) => None,
            },
            _ => None,
        }
    }

    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

impl From<OptimizeError> for CliError {
    fn from(e: OptimizeError) -> Self {
        Self::Optimize(Box::new(e))
    }
}

impl From<AnalysisError> for CliError {
    fn from(e: AnalysisError) -> Self {
        Self::Analysis(Box::new(e))
    }
}

impl From<advisor::simulate::TraceError> for CliError {
    fn from(e: advisor::simulate::TraceError) -> Self {
        Self::Trace(e)
    }
}

impl From<SetupError> for CliError {
    fn from(e: SetupError) -> Self {
        Self::Calibrate(e)
    }
}

impl From<SettingsError> for CliError {
    fn from(e: SettingsError) -> Self {
        Self::Optimize(Box::new(OptimizeError::Settings(e)))
    }
}

/// The flag a message starts with (`--trace-step 0s: …` → `--trace-step`).
pub fn leading_flag(message: &str) -> Option<String> {
    let word = message.split_whitespace().next()?;
    let flag = word.trim_end_matches([':', ',']);
    (flag.starts_with("--") && flag.len() > 2).then(|| flag.to_string())
}

/// The JSON object an error is under `--format json`, printed on stdout (stderr has the
/// message too): `{"error": {"message", "field", "exit_code"}}`, `field` null when the error
/// names none.
pub fn error_json(message: &str, field: Option<&str>, exit_code: u8) -> String {
    let v = serde_json::json!({
        "error": {"message": message, "field": field, "exit_code": exit_code}
    });
    format!("{v:#}\n")
}
