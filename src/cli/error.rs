//! The errors that end a command, and their exit status: the library's one table
//! ([`ExitStatus`]: 0 success; 1 no design meets the limits or the run failed physically; 2
//! invalid input or usage; 3 the solver failed numerically on valid input). The library's
//! errors name the setting they are about as a typed field; the binary spells it as a flag
//! ([`FLAGS`]) from that field.

use super::spelling::FLAGS;
use advisor::problem::InputError;
use advisor::report::plot::PlotError;
use advisor::request::{ExitStatus, RequestError};
use advisor::simulate::{SimError, TraceError};
use advisor::spelling::Describe;

/// Everything that can end a command unsuccessfully.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// An error of the library's: bad input (its field spelled as a flag), a run that failed,
    /// a search that could not run.
    #[error("{}", .0.describe(&FLAGS))]
    Request(Box<RequestError>),
    /// A flag of the binary's own (a file to write, a shared library to pack) that cannot be
    /// used: `flag` is the flag as typed.
    #[error("{flag}: {message}")]
    Flag { flag: String, message: String },
    /// An input file refused by the library's bounds ([`advisor::limits`]): unreadable, too
    /// large, not text.
    #[error(transparent)]
    Read(#[from] advisor::limits::ReadError),
    /// A path given by `flag` that cannot be used as asked (not a file name, a folder that
    /// holds other files).
    #[error("{flag} {path}: {message}")]
    Path {
        flag: String,
        path: String,
        message: String,
    },
    /// The path in full (a real path can be long; the binary's catch-all cuts absurd ones).
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    /// A result that exits 1 (no design meets the limits) with its output: `output` goes to
    /// stdout as a success's would (under `--format json` it is the JSON answer, so no error
    /// object follows), `message` to stderr.
    #[error("{message}")]
    Unmet {
        output: String,
        message: String,
        status: ExitStatus,
    },
}

impl CliError {
    /// A flag of the binary's own that cannot be used.
    pub fn flag(flag: &str, message: impl Into<String>) -> Self {
        Self::Flag {
            flag: flag.into(),
            message: message.into(),
        }
    }

    /// Exit status for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Request(e) => e.status(),
            Self::Flag { .. } | Self::Read(_) | Self::Path { .. } | Self::Io { .. } => {
                ExitStatus::Input
            }
            Self::Unmet { status, .. } => *status,
        }
        .code()
    }

    /// The setting the error is about, as the user wrote it (`--opening`, `--set mass`, a
    /// problem-file key), if it names one: the `field` of the JSON error object.
    pub fn field(&self) -> Option<String> {
        match self {
            Self::Request(e) => e.field(&FLAGS),
            Self::Flag { flag, .. } | Self::Path { flag, .. } => Some(flag.clone()),
            Self::Read(e) => Some(e.setting().to_string()),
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

/// The library's errors a command meets, through [`RequestError`].
macro_rules! from_library {
    ($($t:ty),+) => {
        $(impl From<$t> for CliError {
            fn from(e: $t) -> Self {
                Self::Request(Box::new(e.into()))
            }
        })+
    };
}
from_library!(InputError, SimError, PlotError, TraceError);

/// The library's writer names the flag it was given; its errors are the binary's own kinds.
impl From<advisor::files::FileError> for CliError {
    fn from(e: advisor::files::FileError) -> Self {
        use advisor::files::FileError;
        match e {
            FileError::Setting { setting, message } => Self::Flag {
                flag: setting,
                message,
            },
            FileError::Path {
                setting,
                path,
                message,
            } => Self::Path {
                flag: setting,
                path,
                message,
            },
            FileError::Io { path, message } => Self::Io { path, message },
        }
    }
}

impl From<RequestError> for CliError {
    fn from(e: RequestError) -> Self {
        Self::Request(Box::new(e))
    }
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
