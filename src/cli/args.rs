//! Flags shared by several commands (the scenario of `simulate`, `validate`, `calibrate`,
//! `sweep`; the limits of `optimize` and `report`) and their mapping to a validated [`Problem`].

use super::error::CliError;
use super::spelling::SCENARIO_FLAGS;
use advisor::problem::{Direction, Field, InputError, Problem};
use advisor::problem::{Physics, ResponseModel};
use advisor::request::calibrated::DEFAULT_K;
use advisor::request::control::{DEFAULT_MASS_POINTS, DEFAULT_TOLERANCE, MAX_MASS_POINTS};
use advisor::request::optimize::DEFAULT_SEED;
use advisor::request::scenario::Source;
use advisor::request::simulate::DEFAULT_TRACE_STEP;
use advisor::request::Input;
use advisor::units::quote;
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
    /// Moving mass, e.g. 47kg (optimize and report: a list 17,37,57kg, or an interval
    /// 17kg..57kg the design must hold over).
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
    /// Switch the command off when the rod reaches this position (from the cap end, like
    /// initial_position), e.g. 600mm, instead of at T_OFF; not together with --pulse T_ON,T_OFF.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub switch_off_at: Option<String>,
    /// Direction of motion: extend or retract (optimize and report: a list, extend,retract, the
    /// directions the design must hold in; `control` and `optimize --objective cycle-time`: the
    /// move and the return move).
    #[arg(long, value_parser = direction_names, allow_hyphen_values = true)]
    pub direction: Option<String>,
    /// Permissible pressure for the time-over-limit metric, e.g. 16MPa.
    #[arg(long = "p-perm", value_name = "Q", allow_hyphen_values = true)]
    pub p_perm: Option<String>,
    /// Half-width of the band around the rest position that the settling time waits for, e.g.
    /// 0.1mm (default a tenth of the positioning tolerance: 0.05 mm; control: its --tolerance
    /// over 10).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub settle_band: Option<String>,
    /// Physics preset: paper (the paper's ideal liquid, default) or realistic (vapour
    /// cavitation at -0.1 MPa, 0.5 % entrained air, end stops). Applied before the other flags.
    #[arg(long, value_parser = PossibleValuesParser::new(Physics::NAMES), allow_hyphen_values = true)]
    pub physics: Option<String>,
    /// Any parameter, NAME=VALUE (see `advisor params`); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    pub set: Vec<String>,
}

/// How the switch-off rule is applied by the PLC (`control`, `optimize --objective cycle-time`,
/// `simulate --rule`).
#[derive(Debug, Clone, Default, Args)]
pub struct TimingArgs {
    /// PLC task period the rule runs in, e.g. 1ms. The default for control is 1 ms, the fast
    /// cyclic task positioning programs run in (motion tasks run at 0.25 to 4 ms; a 10 ms
    /// general task is far too slow at these speeds). The rule is proven for every offset of
    /// the scan against the move, and holds on any shorter period; 0 is the ideal controller
    /// that switches at the exact crossing. simulate --rule: the rule file's.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub scan_time: Option<String>,
    /// Input filtering plus output delay, from the PLC's decision to the valve's falling edge,
    /// e.g. 0.5ms (default 0; simulate --rule: the rule file's).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub io_delay: Option<String>,
    /// How the valve is switched: scan (the block's output, at the first scan where the rule
    /// holds; default) or compare (a high-speed counter's compare output or a hardware cam at
    /// the position the block wrote, independent of the scan; simulate --rule: the rule
    /// file's).
    #[arg(long, value_name = "MODE", value_parser = PossibleValuesParser::new(["scan", "compare"]), allow_hyphen_values = true)]
    pub switch_by: Option<String>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Write the time history as CSV (time_s, spool_position_m, position_m, velocity_m_s, p1_pa, p2_pa, friction_n).
    #[arg(long, value_name = "FILE.csv")]
    pub trace: Option<PathBuf>,
    /// Sampling interval of --trace and --plot, e.g. 0.1ms: in (0, 100ms], at most 10 000 000
    /// samples over the run (a finer step is refused, naming the finest the run allows); the
    /// plot draws at most 20 000 points a curve.
    #[arg(
        long,
        value_name = "Q",
        default_value = DEFAULT_TRACE_STEP,
        allow_hyphen_values = true
    )]
    pub trace_step: String,
    /// Write the time history as an SVG plot in the style of the paper's Fig. 4.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table, allow_hyphen_values = true)]
    pub format: Format,
    /// Run the design of a rule file (`control --out FILE.json`) under its switch-off rule; the
    /// file's design, start and target apply first, the flags on top.
    #[arg(long, value_name = "FILE.json")]
    pub rule: Option<PathBuf>,
    /// Target of the rule's move (with --rule), e.g. 550mm: any target of the proven range (the
    /// proven target itself for a rule of one target); another is run and reported as outside
    /// what the rule proves.
    #[arg(long, value_name = "Q", requires = "rule", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Replay the rule file (with --rule) on the problem given (--problem, --set) although its
    /// machine is not the rule's: the output says so, and the run is outside what was proven.
    /// Without it such a replay is refused, naming the parameters that differ.
    #[arg(long, requires = "rule")]
    pub other_problem: bool,
    #[command(flatten)]
    pub controller: TimingArgs,
    /// The first scan instant after the rising edge, e.g. 0.3ms, in [0, scan time) (with --rule
    /// or --switch-off-at and a scan time; default 0). control checks every offset; this runs
    /// one.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub scan_offset: Option<String>,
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
    /// Minimise the settling time (until the rod stays within --settle-band of its rest
    /// position) subject to peak <= pmax and speed >= required.
    SettlingTime,
    /// Minimise the worst cycle time of the move --from -> --target over the --mass envelope,
    /// switching off at one constant lead per direction (`advisor control` designs a speed ->
    /// lead table for the same problem).
    CycleTime,
}

#[derive(Debug, Args)]
pub struct OptimizeArgs {
    /// Peak-pressure limit, with unit, e.g. 20.63MPa.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub pmax: String,
    /// Required steady speed, e.g. 1m/s (default: the baseline's highest speed under pmax), or
    /// a band the answer stays inside, e.g. 0.9m/s..1.1m/s.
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
    /// Free design variables: opening,response_time,throttle_a,throttle_b (the default, less those
    /// given a value by --opening, --response-time, --throttle-a, --throttle-b) and
    /// relief_pressure (the cracking pressure of the cross-port relief valves); a given value of a
    /// variable named here is its start point.
    #[arg(long, value_name = "NAME,NAME...", allow_hyphen_values = true)]
    pub free: Option<String>,
    /// Search box of free variables, e.g. opening=0.1mm..0.5mm,response_time=10ms..40ms.
    #[arg(long, value_name = "NAME=MIN..MAX,...", allow_hyphen_values = true)]
    pub bounds: Option<String>,
    /// Cracking pressure of cross-port relief valves (fixed unless relief_pressure is in --free).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub relief_pressure: Option<String>,
    /// Uncertain parameters: the design must hold at every corner of the box, e.g.
    /// bulk_modulus=±15%,coulomb_friction=±30% or pump_pressure=±0.3MPa (+- for ±).
    #[arg(long, value_name = "NAME=±X,...", allow_hyphen_values = true)]
    pub uncertain: Vec<String>,
    #[command(flatten)]
    pub calibrated: CalibratedArgs,
    /// Monte Carlo check of the recommended design: N samples uniform over the masses,
    /// directions and uncertainty box (seeded by --seed) [default: 0].
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub samples: Option<String>,
    /// With --samples: simulate only shard I of N of the samples (0-based, global index I mod
    /// N) and write them as a part file for `advisor merge`, which computes the statistics.
    /// For job arrays: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// With --shard: write the part to this file instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub part: Option<PathBuf>,
    /// Do not reject a design whose peak with realistic physics (cavitating oil, air, end stops)
    /// exceeds pmax (under --physics paper it is checked by default).
    #[arg(long)]
    pub allow_cavitation: bool,
    /// Seed of the space-filling sample (same seed, same answer bit for bit).
    #[arg(
        long,
        value_name = "N",
        allow_hyphen_values = true,
        help = format!("Seed of the space-filling sample (same seed, same answer bit for bit) [default: {DEFAULT_SEED}].")
    )]
    pub seed: Option<String>,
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
    /// Start of the move of --objective cycle-time, from the cap end, e.g. 100mm.
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub from: Option<String>,
    /// Target of the move of --objective cycle-time, e.g. 600mm, or a target range 200mm..700mm
    /// (as control's).
    #[arg(long, value_name = "Q", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Positioning tolerance of --objective cycle-time.
    #[arg(
        long,
        value_name = "Q",
        allow_hyphen_values = true,
        help = format!("Positioning tolerance of --objective cycle-time (default {DEFAULT_TOLERANCE}).")
    )]
    pub tolerance: Option<String>,
    /// Masses of the --objective cycle-time envelope when --mass is a range without :COUNT.
    #[arg(
        long,
        value_parser = count::<2, MAX_MASS_POINTS>,
        allow_hyphen_values = true,
        help = format!("Masses of the --objective cycle-time envelope when --mass is a range without :COUNT (default {DEFAULT_MASS_POINTS}).")
    )]
    pub mass_points: Option<usize>,
    /// --scan-time, --io-delay, --switch-by of --objective cycle-time, as in control.
    #[command(flatten)]
    pub controller: TimingArgs,
    #[command(flatten)]
    pub scenario: ScenarioArgs,
}

/// `--direction`: a direction's name, or a comma-separated list of them (an envelope's
/// directions); a list where one direction is expected is refused where it is read.
fn direction_names(text: &str) -> Result<String, String> {
    for name in text.split(',').map(str::trim) {
        if !Direction::NAMES.contains(&name) {
            return Err(format!(
                "{} is not a direction (possible values: {})",
                quote(name),
                Direction::NAMES.join(", ")
            ));
        }
    }
    Ok(text.to_string())
}

/// A whole number in `lo..=hi`, or a message with the range (clap adds the flag; exit 2).
/// clap's own `usize` parser says only "invalid digit found in string" for `-5`.
fn whole(text: &str, lo: u64, hi: u64) -> Result<u64, String> {
    match text.trim().parse::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(format!("expected a whole number in {lo}..={hi}")),
    }
}

/// A count flag (`--samples`, `--mass-points`, ...) in `LO..=HI`.
pub(super) fn count<const LO: u64, const HI: u64>(text: &str) -> Result<usize, String> {
    // usize is 64 bits on every target the crate builds for (an FMU's linux64 among them).
    whole(text, LO, HI).map(|n| n as usize)
}

/// Split `NAME=VALUE` (of `--set`).
pub fn split_assignment(text: &str) -> Result<(&str, &str), CliError> {
    text.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .filter(|(k, _)| !k.is_empty())
        .ok_or_else(|| {
            InputError::bad(
                Field::option("set"),
                format!(
                    "{}: expected NAME=VALUE, e.g. --set bulk_modulus=1500MPa",
                    quote(text)
                ),
            )
            .into()
        })
}

impl ScenarioArgs {
    /// Where the problem comes from: `--problem FILE` (read with the input size limit), or the
    /// embedded default.
    pub fn source(&self) -> Result<Source, CliError> {
        Ok(match &self.problem {
            Some(path) => Source::Toml {
                text: super::files::read_input("--problem", path)?,
                origin: path.display().to_string(),
            },
            None => Source::Default,
        })
    }

    /// The scenario's parameters as a request's input: each flag by the parameter it sets (in
    /// the order of [`SCENARIO_FLAGS`]), `--pulse`, then every `--set NAME=VALUE` in order.
    pub fn input(&self) -> Result<Input, CliError> {
        let mut input = Input::new();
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
            &self.switch_off_at,
            &self.settle_band,
        ];
        for (&(name, _), value) in SCENARIO_FLAGS.iter().zip(values) {
            if let Some(v) = value {
                input.push(name, v.as_str());
            }
        }
        if let Some(p) = &self.pulse {
            input.push("pulse", p.as_str());
        }
        for a in &self.set {
            let (k, v) = split_assignment(a)?;
            super::spelling::given_by_set(k);
            input.push(k, v);
        }
        Ok(input)
    }
}

/// A problem's notes on stderr, once each.
pub fn print_notes(p: &Problem) {
    print_note_list(p.notes());
}

/// Print remarks about the values given (each once), on stderr.
pub fn print_note_list(notes: &[advisor::params::ParamNote]) {
    for note in notes {
        eprintln!("note: {note}");
    }
}

/// The engineer's measured machine: a calibration and the width of its spans (shared by
/// optimize, report and control).
#[derive(Debug, Clone, Args)]
pub struct CalibratedArgs {
    /// A calibration written by `advisor calibrate --out FILE.json`: its fitted values replace
    /// the problem's, and each spans ±k standard errors in the envelope (--calibrated-k).
    #[arg(long, value_name = "FILE.json")]
    pub calibrated: Option<PathBuf>,
    /// Standard errors on either side of each calibrated value in the envelope.
    #[arg(
        long,
        value_name = "K",
        requires = "calibrated",
        allow_hyphen_values = true,
        help = format!("Standard errors on either side of each calibrated value in the envelope [default: {DEFAULT_K}].")
    )]
    pub calibrated_k: Option<String>,
}

impl CalibratedArgs {
    /// The calibration (read and parsed here: the library takes its JSON object) and k into
    /// `input`.
    pub fn push(&self, input: &mut Input) -> Result<(), CliError> {
        let Some(path) = &self.calibrated else {
            return Ok(());
        };
        let text = super::files::read_input("--calibrated", path)?;
        let v = advisor::limits::json(&text).map_err(|e| {
            InputError::bad(
                Field::option("calibrated"),
                format!(
                    "{}: not JSON ({e}): expected the file `advisor calibrate --out FILE` writes",
                    path.display()
                ),
            )
        })?;
        input.push("calibrated", v);
        if let Some(k) = &self.calibrated_k {
            input.push("calibrated_k", k.as_str());
        }
        Ok(())
    }
}
