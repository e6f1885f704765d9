//! The errors that end a command, and their exit status (SPEC §4): 0 success; 1 no design meets
//! the limits or the run failed physically (end of stroke); 2 invalid input or usage.

use super::spelling::FLAGS;
use advisor::analysis::AnalysisError;
use advisor::calibrate::SetupError;
use advisor::optimize::{OptimizeError, SettingsError};
use advisor::problem::InputError;
use advisor::report::plot::PlotError;
use advisor::simulate::SimError;
use advisor::spelling::Describe;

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
    /// A result, not a crash: no design meets the limits.
    #[error("{0}")]
    Infeasible(String),
}

impl CliError {
    /// Exit status for this error (SPEC §4).
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) | Self::Usage(_) | Self::Io { .. } | Self::Calibrate(_) => 2,
            Self::Optimize(e) => {
                if e.is_input() {
                    2
                } else {
                    1
                }
            }
            Self::Sim(SimError::Input(_)) => 2,
            Self::Sim(_) | Self::Infeasible(_) => 1,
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
