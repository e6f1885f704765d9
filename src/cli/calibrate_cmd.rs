//! `advisor calibrate`: fit uncertain parameters of the scenario to a measured series by
//! bounded, weighted least squares (Levenberg–Marquardt, see [`advisor::calibrate`])
//! and report the fitted values, their standard errors and the validation figures before and
//! after.

use super::args::{count, print_notes, Format, ScenarioArgs};
use super::error::CliError;
use super::files;
use super::output::header;
use super::validate_cmd::signals_table;
use advisor::contract::RRMSE_NOTE;
use advisor::params::spec;
use advisor::request::calibrate::{CalibrateRequest, MAX_ITERATIONS};
use advisor::units::{display_unit, format_in, format_significant};
use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Measured series (CSV), as for `validate`.
    #[arg(long, value_name = "FILE.csv")]
    pub measured: PathBuf,
    /// Parameters to fit, e.g. dead_volume_a,dead_volume_b (any numeric parameter, see `advisor params`).
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: String,
    /// Bounds of a free parameter, NAME=LO..HI with units, e.g. bulk_modulus=1000MPa..2000MPa; repeatable.
    /// Default: its allowed range within x0.1..x10 of the start value ([0, swept volume] for a dead volume starting at 0).
    #[arg(
        long = "bounds",
        value_name = "NAME=LO..HI",
        allow_hyphen_values = true
    )]
    pub bounds: Vec<String>,
    /// Largest number of Levenberg–Marquardt iterations.
    #[arg(long, default_value_t = 40, value_parser = count::<1, MAX_ITERATIONS>, allow_hyphen_values = true)]
    pub max_iterations: usize,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Also write the calibration (the `--format json` object) to this file, for
    /// `optimize --calibrated FILE` (and control, report).
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

pub fn run(args: &CalibrateArgs) -> Result<String, CliError> {
    let mut input = args.scenario.input()?;
    input.push("free", args.free.as_str());
    for b in &args.bounds {
        input.push("bounds", b.as_str());
    }
    input.push("max_iterations", args.max_iterations as u64);
    let measured = files::read_input("--measured", &args.measured)?;
    let origin = args.measured.display().to_string();
    let req = CalibrateRequest::from_input(&args.scenario.source()?, input, &measured, &origin)?;
    print_notes(&req.problem);
    let answer = req.run()?;
    if let Some(path) = &args.out {
        files::write_file("--out", path, format!("{:#}\n", answer.json()))?;
    }
    let (problem, c) = (&req.problem, &answer.calibration);
    Ok(match args.format {
        Format::Json => format!("{:#}\n", answer.json()),
        Format::Table => {
            let mut s = String::new();
            header(&mut s, "calibrate", problem);
            let _ = writeln!(
                s,
                "measured: {} ({} rows); {} iterations, {} simulations{}",
                args.measured.display(),
                answer.measured_rows,
                c.iterations,
                c.evaluations,
                if c.converged {
                    ""
                } else {
                    " (iteration limit reached)"
                }
            );
            let _ = writeln!(
                s,
                "  {:<22} {:>16} {:>16} {:>16}   bounds",
                "parameter", "start", "fitted", "std. error"
            );
            for ((f, v), u) in c.free.iter().zip(&c.values).zip(&c.uncertainty) {
                // One unit per row, the fitted value's (not m3 beside ml and mm3).
                let dim = spec(f.name).map(|s| s.dim);
                let unit = dim.map(|d| display_unit(*v, d));
                let fq = |x: f64| unit.map_or(format_significant(x, 4, 4), |u| format_in(x, u, 4));
                let _ = writeln!(
                    s,
                    "  {:<22} {:>16} {:>16} {:>16}   {} .. {}{}",
                    f.name,
                    fq(f.start),
                    fq(*v),
                    u.map_or("—".to_string(), fq),
                    fq(f.lo),
                    fq(f.hi),
                    if c.at_bound.contains(&f.name) {
                        "  (at bound)"
                    } else {
                        ""
                    }
                );
            }
            let _ = writeln!(s, "before (cost {:.4e}):", c.cost_before);
            signals_table(&mut s, &c.before);
            let _ = writeln!(s, "after (cost {:.4e}):", c.cost_after);
            signals_table(&mut s, &c.after);
            let _ = writeln!(s, "{RRMSE_NOTE}");
            s
        }
    })
}
