//! The FMU request: the problem as an FMI 3.0 Co-Simulation FMU (`advisor fmu`): the FMU's
//! shared library (the `advisor-fmu` workspace member, found by the door) packed with the
//! `modelDescription.xml` and resources generated from the problem, for this machine's
//! platform. A library without the FMI entry points is refused: a cheap guard against packing
//! the wrong file.

use super::input::Input;
use super::scenario::{self, Source};
use super::{Answer, ExitStatus, RequestError};
use crate::fmu::{host_platform, package, FmuError};
use crate::problem::{Field, InputError, Problem, ProblemIdentity};

pub use crate::fmu::built_library_name;
use crate::fmu::MODEL_IDENTIFIER;

/// A symbol every FMI 3.0 Co-Simulation library exports.
const FMI_SYMBOL: &[u8] = b"fmi3DoStep";

/// An FMU to pack, typed.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuRequest {
    /// The problem the FMU simulates.
    pub problem: Problem,
    /// Where the problem came from (the problem file, or `paper.toml`): the FMU names it.
    pub origin: String,
}

impl FmuRequest {
    /// The FMU of the problem of `source` with the parameters of `input`.
    pub fn from_input(source: &Source, input: Input) -> Result<Self, InputError> {
        Ok(Self {
            problem: scenario::problem(source, input, &[])?,
            origin: source.origin().to_string(),
        })
    }

    /// Pack the FMU around `library` (the shared library's bytes, named `origin`).
    pub fn run(&self, library: &[u8], origin: &str) -> Result<FmuAnswer, RequestError> {
        if !library.windows(FMI_SYMBOL.len()).any(|w| w == FMI_SYMBOL) {
            return Err(InputError::bad(
                Field::option("library"),
                format!("{origin}: not the advisor-fmu shared library (no fmi3DoStep symbol)"),
            )
            .into());
        }
        let (platform, ext) = host_platform();
        let bytes =
            package(&self.problem, &self.origin, library, &platform, ext).map_err(|e| match e {
                FmuError::Input(i) => RequestError::Input(i),
                other => RequestError::Data {
                    origin: "the FMU".into(),
                    message: other.to_string(),
                },
            })?;
        Ok(FmuAnswer {
            identity: self.problem.identity(&self.origin),
            problem: self.problem.clone(),
            platform,
            bytes,
        })
    }
}

/// A packed FMU: the archive's bytes, for the platform it was packed for.
#[derive(Debug, Clone)]
pub struct FmuAnswer {
    /// The problem the FMU simulates.
    pub problem: Problem,
    /// The problem's origin and fingerprint, as `resources/problem.json` holds them.
    pub identity: ProblemIdentity,
    /// The FMI 3.0 platform tuple the binary inside is built for (`x86_64-linux`, …).
    pub platform: String,
    /// The FMU's bytes (a zip archive).
    pub bytes: Vec<u8>,
}

impl serde::Serialize for FmuAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        serde_json::json!({
            "platform": self.platform,
            "model_identifier": MODEL_IDENTIFIER,
            "bytes": self.bytes.len(),
            "problem": crate::contract::identity_json(&self.identity),
        })
        .serialize(s)
    }
}

impl Answer for FmuAnswer {
    fn status(&self) -> ExitStatus {
        ExitStatus::Success
    }
}
