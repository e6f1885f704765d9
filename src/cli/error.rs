//! The errors that end a command, and their exit status (SPEC §4): 0 success; 1 no design meets
//! the limits or the run failed physically (end of stroke); 2 invalid input or usage.

use advisor::problem::InputError;
use advisor::simulate::SimError;

/// Everything that can end a command unsuccessfully.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Input(#[from] InputError),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error(transparent)]
    Report(Box<advisor::report::design::ReportError>),
    /// A result, not a crash: no design meets the limits.
    #[error("{0}")]
    Infeasible(String),
}

impl CliError {
    /// Exit status for this error (SPEC §4).
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Input(_) | Self::Usage(_) | Self::Io { .. } => 2,
            Self::Sim(SimError::Input(_)) => 2,
            Self::Sim(_) | Self::Infeasible(_) => 1,
            Self::Report(e) => match e.as_ref() {
                advisor::report::design::ReportError::Input(_) => 2,
                advisor::report::design::ReportError::Sim(SimError::Input(_)) => 2,
                _ => 1,
            },
        }
    }

    pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}

impl From<advisor::report::design::ReportError> for CliError {
    fn from(e: advisor::report::design::ReportError) -> Self {
        Self::Report(Box::new(e))
    }
}
