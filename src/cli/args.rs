//! Flags shared by several commands (the scenario of `simulate`, `validate`, `calibrate`,
//! `sweep`; the limits of `optimize` and `report`) and their mapping to a validated [`Problem`].

use super::error::CliError;
use super::spelling::SCENARIO_FLAGS;
use advisor::problem::{InputError, Problem, PAPER_TOML};
use advisor::problem::{Direction, Physics, ResponseModel};
use advisor::units::{parse_list, quote, Dim};
use clap::builder::PossibleValuesParser;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Output format of `simulate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Table,
    Json,
}

/// Flags that define a scenario (shared by simulate, validate, calibrate).
#[derive(Debug, Clone, Args)]
pub struct ScenarioArgs {
    /// Problem file (TOML); default: the paper's problem (problems/paper.toml).
    #[arg(long, value_name = "FILE")]
    pub problem: Option<PathBuf>,
    /// Moving mass, e.g. 47kg.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub mass: Option<String>,
    /// Spool opening, e.g. 0.32mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub opening: Option<String>,
    /// Spool response time, e.g. 20ms.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub response_time: Option<String>,
    /// Spool response law.
    #[arg(long, value_name = "MODEL", value_parser = PossibleValuesParser::new(ResponseModel::NAMES), allow_hyphen_values = true)]
    pub response_model: Option<String>,
    /// Throttle area in line A (valve - cap end), e.g. 10mm2, or none.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub throttle_a: Option<String>,
    /// Throttle area in line B (valve - rod end), e.g. 10mm2, or none.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub throttle_b: Option<String>,
    /// Pulse command edges T_ON,T_OFF, e.g. 10ms,210ms.
    #[arg(long, value_name = "T_ON,T_OFF", allow_hyphen_values = true)]
    pub pulse: Option<String>,
    /// Direction of motion.
    #[arg(long, value_parser = PossibleValuesParser::new(Direction::NAMES), allow_hyphen_values = true)]
    pub direction: Option<String>,
    /// Permissible pressure for the time-over-limit metric, e.g. 16MPa.
    #[arg(long = "p-perm", value_name = "Q", allow_hyphen_values = true)]
    pub p_perm: Option<String>,
    /// Physics preset: paper (the paper's ideal liquid, default) or realistic (vapour
    /// cavitation at -0.1 MPa, 0.5 % entrained air, end stops). Applied before the other flags.
    #[arg(long, value_parser = PossibleValuesParser::new(Physics::NAMES), allow_hyphen_values = true)]
    pub physics: Option<String>,
    /// Any parameter, NAME=VALUE (see `advisor params`); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the time history as CSV (time_s, spool_position_m, position_m, velocity_m_s, p1_pa, p2_pa, friction_n).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Sampling interval of --trace and --plot, e.g. 0.1ms.
    #[arg(
        long,
        value_name = "Q",
        default_value = "0.1ms",
        allow_hyphen_values = true
    )]
    pub trace_step: String,
    /// Write the time history as an SVG plot in the style of the paper's Fig. 4.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Report the wall-clock time (JSON: solver.wall_time_s). Off by default, so that the same
    /// run prints the same bytes.
    #[arg(long)]
    pub timing: bool,
}

/// What `optimize` optimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// Minimise braking time subject to peak <= pmax and speed >= required.
    BrakingTime,
    /// Maximise steady speed subject to peak <= pmax and braking time <= tmax.
    Speed,
}

#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Peak-pressure limit, with unit, e.g. 20.63MPa.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub pmax: String,
    /// Required steady speed, e.g. 1m/s (default: the baseline's highest speed under pmax).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub speed: Option<String>,
    /// What to optimise.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::BrakingTime, allow_hyphen_values = true)]
    pub objective: ObjectiveArg,
    /// Braking-time limit for --objective speed (default: the baseline's braking time).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub tmax: Option<String>,
    /// Smallest distance the rod may come to either stroke end during the run (default 2 % of the stroke).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub stroke_margin: Option<String>,
    /// Free design variables: opening,response_time,throttle_a,throttle_b (the default) and
    /// relief_pressure (the cracking pressure of the cross-port relief valves).
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: Option<String>,
    /// Seed of the space-filling sample (same seed, same answer bit for bit).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    pub seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Write a design report into DIR: index.html (self-contained), report.md and its SVG figures.
    #[arg(long, value_name = "DIR", visible_alias = "out")]
    pub report: Option<PathBuf>,
    /// Report the wall-clock time (JSON: wall_time_s). Off by default, so that the same run
    /// prints the same bytes.
    #[arg(long)]
    pub timing: bool,
    /// Write the control-program settings (switch-off lead over speeds x masses) as CSV or JSON (by extension).
    #[arg(long, value_name = "FILE")]
    pub control: Option<PathBuf>,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// Split `NAME=VALUE`.
pub fn split_assignment(text: &str) -> Result<(&str, &str), CliError> {
    text.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| {
            CliError::Usage(format!(
                "--set {}: expected NAME=VALUE, e.g. --set bulk_modulus=1500MPa",
                quote(text)
            ))
        })
}

impl ScenarioArgs {
    /// The problem these flags describe: file (or default), then the flags, then `--set`.
    pub fn problem(&self) -> Result<Problem, CliError> {
        let mut p = match &self.problem {
            Some(path) => {
                let src = super::files::read_input("--problem", path)?;
                Problem::from_toml(&src, &path.display().to_string())?
            }
            None => Problem::from_toml(PAPER_TOML, "paper.toml")?,
        };
        // In the order of SCENARIO_FLAGS (the preset first: the other flags refine it).
        let values = [
            &self.physics,
            &self.p_perm,
            &self.mass,
            &self.opening,
            &self.response_time,
            &self.response_model,
            &self.throttle_a,
            &self.throttle_b,
            &self.direction,
        ];
        for (&(name, flag), value) in SCENARIO_FLAGS.iter().zip(values) {
            if let Some(v) = value {
                p.set_text(name, v).map_err(|e| e.for_field(flag))?;
            }
        }
        if let Some(pulse) = &self.pulse {
            let edges = parse_list(pulse, Dim::Time).map_err(|cause| InputError::Unit {
                at: String::new(),
                field: "--pulse".into(),
                cause: Box::new(cause),
            })?;
            let [on, off] = edges[..] else {
                return Err(CliError::Usage(format!(
                    "--pulse {}: expected T_ON,T_OFF, e.g. 10ms,210ms",
                    quote(pulse)
                )));
            };
            for (name, edge, v) in [("pulse_on", "T_ON", on), ("pulse_off", "T_OFF", off)] {
                p.set_value(name, Some(v))
                    .map_err(|e| e.for_field(&format!("--pulse {edge}")))?;
            }
        }
        for a in &self.set {
            let (k, v) = split_assignment(a)?;
            p.set_text(k, v)
                .map_err(|e| e.for_field(&format!("--set {k}")))?;
        }
        p.validate()?;
        for note in p.notes() {
            eprintln!("note: {note}");
        }
        Ok(p)
    }
}
