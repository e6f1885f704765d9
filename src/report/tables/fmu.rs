//! `advisor fmu`: what the packed FMU holds: its inputs, outputs, parameters and default
//! experiment.

use crate::fmu::{output_names, DEFAULT_STEP_S, MODEL_IDENTIFIER};
use crate::params::PARAMS;
use crate::problem::{Problem, ProblemIdentity};
use crate::units::{format_quantity, Dim};

/// The summary of an FMU written to `out` (`size` bytes) for `platform`.
pub fn fmu_summary(
    out: &str,
    problem: &Problem,
    identity: &ProblemIdentity,
    platform: &str,
    size: usize,
) -> String {
    let p = &problem.params;
    format!(
        "wrote {out}: FMI 3.0 Co-Simulation FMU '{MODEL_IDENTIFIER}' for {platform} ({} kB)\n  \
         inputs: spool_command (-1..1 x opening {}), external_force_n (N, added to load_force)\n  \
         outputs: {}\n  \
         parameters: {} numeric (start values from the problem: m = {}, t_sp = {}, {}), response_model, direction, cavitation\n  \
         default experiment: 0 -> {} s at a {} communication step; the pulse {} -> {} is resources/pulse-command.csv\n  \
         {} (resources/problem.json)\n",
        size.div_ceil(1024),
        format_quantity(p.opening, Dim::Length),
        output_names().join(", "),
        PARAMS.len(),
        format_quantity(p.mass, Dim::Mass),
        format_quantity(p.response_time, Dim::Time),
        problem.physics_summary(),
        problem.end_time(),
        format_quantity(DEFAULT_STEP_S, Dim::Time),
        format_quantity(p.pulse_on, Dim::Time),
        format_quantity(p.pulse_off, Dim::Time),
        identity.summary(),
    )
}
