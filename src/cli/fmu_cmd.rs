//! `advisor fmu`: the problem as an FMI 3.0 Co-Simulation FMU. The shared library inside is the
//! `advisor-fmu` workspace member (built with the binary by `cargo build --release`); this command finds it, generates
//! `modelDescription.xml` and the resources from the problem, and packs the archive.

use super::args::ScenarioArgs;
use super::error::CliError;
use super::files;
use advisor::fmu::{built_library_name, host_platform, output_names, package, MODEL_IDENTIFIER};
use advisor::params::PARAMS;
use advisor::units::{format_quantity, Dim};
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
    let problem = args.scenario.problem()?;
    let lib_path = locate(args)?;
    let library = std::fs::read(&lib_path).map_err(|e| CliError::io(&lib_path, e))?;
    // A cheap guard against packing the wrong file: the FMI entry points must be in it.
    if !library.windows(10).any(|w| w == b"fmi3DoStep") {
        return Err(CliError::flag(
            "--library",
            format!(
                "{}: not the advisor-fmu shared library (no fmi3DoStep symbol)",
                lib_path.display()
            ),
        ));
    }
    let (platform, ext) = host_platform();
    let origin = args.scenario.source()?.origin().to_string();
    let bytes = package(&problem, &origin, &library, &platform, ext).map_err(|e| match e {
        advisor::fmu::FmuError::Input(i) => CliError::from(i),
        other => CliError::io(&args.out, other),
    })?;
    files::write_file("--out", &args.out, &bytes)?;
    let p = &problem.params;
    Ok(format!(
        "wrote {}: FMI 3.0 Co-Simulation FMU '{MODEL_IDENTIFIER}' for {platform} ({} kB)\n  \
         inputs: spool_command (-1..1 x opening {}), external_force_n (N, added to load_force)\n  \
         outputs: {}\n  \
         parameters: {} numeric (start values from the problem: m = {}, t_sp = {}, {}), response_model, direction, cavitation\n  \
         default experiment: 0 -> {} s at a {} communication step; the pulse {} -> {} is resources/pulse-command.csv\n  \
         {} (resources/problem.json)\n",
        args.out.display(),
        bytes.len().div_ceil(1024),
        format_quantity(p.opening, Dim::Length),
        output_names().join(", "),
        PARAMS.len(),
        format_quantity(p.mass, Dim::Mass),
        format_quantity(p.response_time, Dim::Time),
        problem.physics_summary(),
        problem.end_time(),
        format_quantity(advisor::fmu::DEFAULT_STEP_S, Dim::Time),
        format_quantity(p.pulse_on, Dim::Time),
        format_quantity(p.pulse_off, Dim::Time),
        problem.identity(&origin).summary(),
    ))
}
