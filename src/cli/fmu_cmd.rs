//! `advisor fmu`: the problem as an FMI 3.0 Co-Simulation FMU. The shared library inside is the
//! `advisor-fmu` workspace member (built with the binary by `cargo build --release`); this command finds it, generates
//! `modelDescription.xml` and the resources from the problem, and packs the archive.

use super::args::{print_notes, ScenarioArgs};
use super::error::CliError;
use super::{files, output};
use advisor::report::tables::fmu::fmu_summary;
use advisor::request::fmu::{built_library_name, FmuRequest};
use clap::Args;
use std::path::PathBuf;

/// Environment variable naming the FMU's shared library.
pub const LIBRARY_ENV: &str = "ADVISOR_FMU_LIBRARY";

#[derive(Debug, Args)]
pub struct FmuArgs {
    /// Where to write the FMU, e.g. actuator.fmu.
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
    /// The FMU's shared library (built by `cargo build --release`); default: $ADVISOR_FMU_LIBRARY, else
    /// libadvisor_fmu.so next to this executable.
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// The shared library to pack: the flag, the environment, or the file beside the executable.
fn locate(args: &FmuArgs) -> Result<PathBuf, CliError> {
    let beside_exe = std::env::current_exe()
        .ok()
        .and_then(|exe| exe.parent().map(|d| d.join(built_library_name())));
    let candidates: Vec<PathBuf> = [
        args.library.clone(),
        std::env::var_os(LIBRARY_ENV).map(PathBuf::from),
        beside_exe,
    ]
    .into_iter()
    .flatten()
    .collect();
    // An explicit choice is used or refused, never skipped for a later candidate.
    let explicit = args.library.is_some() || std::env::var_os(LIBRARY_ENV).is_some();
    match candidates.first() {
        Some(path) if explicit => Ok(path.clone()),
        _ => candidates.into_iter().find(|p| p.is_file()).ok_or_else(|| {
            CliError::flag(
                "--library",
                format!(
                "the FMU's shared library {} was not found next to this executable: `cargo build \
                 --release` builds it beside target/release/advisor (an installed advisor needs it \
                 copied beside it: fmu/build.sh --install DIR), or give --library FILE or \
                 {LIBRARY_ENV}=FILE",
                built_library_name()
            ),
            )
        }),
    }
}

pub fn run(args: &FmuArgs) -> Result<String, CliError> {
    let req = FmuRequest::from_input(&args.scenario.source()?, args.scenario.input()?)?;
    print_notes(&req.problem);
    let lib_path = locate(args)?;
    let library = std::fs::read(&lib_path).map_err(|e| CliError::io(&lib_path, e))?;
    let answer = req.run(&library, &lib_path.display().to_string())?;
    files::write_file("--out", &args.out, &answer.bytes)?;
    let text = fmu_summary(
        &args.out.display().to_string(),
        &answer.problem,
        &answer.identity,
        &answer.platform,
        answer.bytes.len(),
    );
    output::finish(&answer, text, None)
}
