//! `advisor calibrate`: fit uncertain parameters of the scenario to a measured series by
//! bounded, weighted least squares (Levenberg–Marquardt, see [`advisor::calibrate`])
//! and report the fitted values, their standard errors and the validation figures before and
//! after.

use super::args::{count, split_assignment, Format, ScenarioArgs};
use super::error::CliError;
use super::output::{design_json, header};
use super::validate_cmd::{read_measured, signals_json, signals_table, RRMSE_NOTE};
use advisor::calibrate::{calibrate, free_params, Settings};
use advisor::contract::physics_json;
use advisor::params::spec;
use advisor::problem::InputError;
use advisor::units::{display_unit, format_in, format_significant, parse_quantity};
use clap::Args;
use serde_json::{json, Map};
use std::fmt::Write;
use std::path::PathBuf;

/// Levenberg–Marquardt iterations at most (`--max-iterations`).
const MAX_ITERATIONS: u64 = 10_000;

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
}

fn parse_bounds(text: &str) -> Result<(String, f64, f64), CliError> {
    let usage = || {
        CliError::Usage(format!(
            "--bounds {}: expected NAME=LO..HI, e.g. --bounds dead_volume_a=0..50cm3",
            advisor::units::quote(text)
        ))
    };
    let (name, range) = split_assignment(text).map_err(|_| usage())?;
    let (lo, hi) = range.split_once("..").ok_or_else(usage)?;
    let s = spec(name).ok_or_else(|| advisor::problem::unknown(name, "--bounds: "))?;
    let q = |t: &str| {
        parse_quantity(t.trim(), s.dim).map_err(|cause| InputError::Unit {
            at: String::new(),
            field: format!("--bounds {name}"),
            cause: Box::new(cause),
        })
    };
    Ok((name.to_string(), q(lo)?, q(hi)?))
}

pub fn run(args: &CalibrateArgs) -> Result<String, CliError> {
    let problem = args.scenario.problem()?;
    let names: Vec<String> = args
        .free
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    let bounds = args
        .bounds
        .iter()
        .map(|b| parse_bounds(b))
        .collect::<Result<Vec<_>, _>>()?;
    let free = free_params(&problem, &names, &bounds)?;
    let measured = read_measured(&args.measured)?;
    let settings = Settings {
        max_iterations: args.max_iterations,
    };
    let c = calibrate(&problem, &measured, &free, &settings)?;
    Ok(match args.format {
        Format::Json => {
            let mut params = Map::new();
            let mut unc = Map::new();
            let mut start = Map::new();
            let mut bnds = Map::new();
            for ((f, v), u) in c.free.iter().zip(&c.values).zip(&c.uncertainty) {
                params.insert(f.name.into(), json!(v));
                unc.insert(f.name.into(), json!(u));
                start.insert(f.name.into(), json!(f.start));
                bnds.insert(f.name.into(), json!([f.lo, f.hi]));
            }
            let out = json!({
                "parameters": params,
                "uncertainty": unc,
                "start": start,
                "bounds": bnds,
                "at_bound": c.at_bound,
                "before": signals_json(&c.before),
                "after": signals_json(&c.after),
                "cost_before": c.cost_before,
                "cost_after": c.cost_after,
                "iterations": c.iterations,
                "evaluations": c.evaluations,
                "converged": c.converged,
                "problem": design_json(&c.problem),
                "physics": physics_json(&c.problem),
                "measured": {"file": args.measured.display().to_string(), "rows": measured.time_s.len()},
                "rrmse_definition": RRMSE_NOTE,
            });
            format!("{out:#}\n")
        }
        Format::Table => {
            let mut s = String::new();
            header(&mut s, "calibrate", &problem);
            let _ = writeln!(
                s,
                "measured: {} ({} rows); {} iterations, {} simulations{}",
                args.measured.display(),
                measured.time_s.len(),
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
