//! The optimize request: the question of `advisor optimize`, `advisor.optimize(...)` and
//! `POST /api/optimize`, put together once.
//!
//! It owns the rules of the question: the envelope (the masses, as a list or an interval, and
//! the directions; the problem carries the heaviest mass and the first direction, so that every
//! output of a single-mass run is that run's own), the uncertainty box, the design space (the
//! free variables, default all four but those given a value; bounds from the problem file's
//! `[optimize]` table, then the request's), the limits and the objective, the Monte Carlo
//! samples and their shards, and the real-oil check. [`OptimizeRequest::run`] gives an
//! [`OptimizeAnswer`], whose [`OptimizeAnswer::json`] is the SPEC §4 object every door returns.

use super::calibrated::Calibrated;
use super::envelope::{self, directions, real_oil_check, required, uncertain_box, uncertain_texts};
use super::input::{
    assignments, names, opt_positive, opt_quantity, positive, positive_band, quantities, text,
    whole, Input,
};
use super::scenario::{self, Source};
use super::RequestError;
use crate::contract::robust_json;
use crate::optimize::montecarlo::{samples_part, MAX_SAMPLES, MAX_SHARDED_SAMPLES};
use crate::optimize::robust::PointViolation;
use crate::optimize::Violation;
use crate::optimize::{
    optimize_envelope, Design, DesignSpace, DesignSpaceError, Envelope, Evaluation, Masses,
    Objective, OptimizeOutcome, Positions, RobustResult, RobustSettings, Settings, Var,
};
use crate::problem::{Direction, Field, InputError, Location, Problem, ProblemIdentity};
use crate::progress::Observer;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::study::shard::Shard;
use crate::units::{format_quantity, parse_list, quote, Dim};

/// The options of an optimize request (besides the problem's parameters).
pub const OPTIONS: &[&str] = &[
    "pmax",
    "speed",
    "objective",
    "tmax",
    "stroke_margin",
    "free",
    "bounds",
    "uncertain",
    "samples",
    "shard",
    "seed",
    "allow_cavitation",
    "mass",
    "direction",
    "calibrated",
    "calibrated_k",
    "switch_off_position",
    "timing",
];

/// The design-variable names, as a message lists them.
const VAR_NAMES: &str = "opening, response_time, throttle_a, throttle_b, relief_pressure";

/// The question of an optimisation, typed and SI.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeRequest {
    /// The problem: its parameters and choices (its mass and direction are replaced by the
    /// envelope's heaviest mass and first direction), its `[optimize]` table.
    pub problem: Problem,
    /// Where the problem came from, for messages about its `[optimize]` table.
    pub origin: String,
    /// Peak-pressure limit at every envelope point, Pa.
    pub pmax_pa: f64,
    /// The envelope's masses (default: the problem's own mass).
    pub masses: Option<Masses>,
    /// The envelope's directions (default: the problem's own direction).
    pub directions: Vec<Direction>,
    /// The braking positions the design must hold at (`switch_off_position` as a list or an
    /// interval; default: none, the problem's own pulse: the paper's scenario).
    pub positions: Option<Positions>,
    /// Uncertain parameters, `NAME=±X` (relative `±15%` or absolute `±0.3MPa`) (default: none).
    pub uncertain: Vec<String>,
    /// Free design variables by name (default: all four, less those given a value).
    pub free: Option<Vec<String>>,
    /// Search box of free variables, SI [the `[optimize]` table, else the defaults].
    pub bounds: Vec<(Var, f64, f64)>,
    /// Design variables given a value: fixed unless free (then their value is a start point).
    pub given: Vec<Var>,
    /// Required steady speed, m/s (default: the baseline's).
    pub speed_m_s: Option<f64>,
    /// Highest steady speed allowed, m/s (the top of a band `speed = MIN..MAX`; default: none).
    pub max_speed_m_s: Option<f64>,
    /// Braking-time limit of the speed objective, s (default: the baseline's).
    pub tmax_s: Option<f64>,
    /// Smallest distance to either stroke end, m (default: 2 % of the stroke).
    pub stroke_margin_m: Option<f64>,
    /// What the search optimises: `braking-time`, `speed` or `settling-time`.
    pub objective: Objective,
    /// Seed of the space-filling sample and of the Monte Carlo draws \[1\].
    pub seed: u64,
    /// Monte Carlo samples of the recommended design \[0\].
    pub samples: usize,
    /// Simulate only this shard of the samples (a part for `advisor merge`) (default: all).
    pub shard: Option<Shard>,
    /// The real-oil check: under paper physics the design's peak with realistic physics must
    /// meet pmax too [true]; false is `allow_cavitation`.
    pub realistic_check: bool,
    /// The engineer's measured machine: calibrated values (already set on `problem`) and their
    /// spans of ±k standard errors in the envelope (default: none).
    pub calibrated: Option<Calibrated>,
    /// Report the wall-clock time in the answer's JSON (off by default: the same question gives
    /// the same bytes).
    pub timing: bool,
}

/// What an optimize request resolves to: the problem as the envelope's carrier, the envelope,
/// the optimizer's and the robust search's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// The problem to optimise.
    pub problem: Problem,
    /// The problem the study runs on: where it came from, its fingerprint and what differs
    /// from the paper's (with the envelope's heaviest mass and first direction, as `problem`).
    pub identity: ProblemIdentity,
    /// The load range, directions and uncertainty to hold over.
    pub envelope: Envelope,
    /// The search's settings.
    pub settings: Settings,
    /// The robust checks' settings.
    pub robust: RobustSettings,
    /// The answer's JSON reports the wall time.
    pub timing: bool,
}

impl OptimizeRequest {
    /// The request for `problem` under `pmax_pa`, every other option at its default.
    pub fn new(problem: Problem, pmax_pa: f64) -> Self {
        Self {
            problem,
            origin: "paper.toml".into(),
            pmax_pa,
            masses: None,
            directions: Vec::new(),
            positions: None,
            uncertain: Vec::new(),
            free: None,
            bounds: Vec::new(),
            given: Vec::new(),
            speed_m_s: None,
            max_speed_m_s: None,
            tmax_s: None,
            stroke_margin_m: None,
            objective: Objective::BrakingTime,
            seed: 1,
            samples: 0,
            shard: None,
            realistic_check: true,
            calibrated: None,
            timing: false,
        }
    }

    /// The request a door was given: the problem of `source` with the parameters of `input`,
    /// and the options ([`OPTIONS`]) read from it. `objective` `cycle-time` is the control
    /// request's (a move over a load envelope, [`super::ControlRequest::cycle_time`]), and the
    /// options of a move are refused here.
    pub fn from_input(source: &Source, mut input: Input) -> Result<Self, InputError> {
        refuse_move(&input)?;
        let pmax_pa = positive(
            &required(&mut input, "pmax", "20.63MPa (the peak-pressure limit)")?,
            Field::option("pmax"),
            Dim::Pressure,
        )?;
        let (speed_m_s, max_speed_m_s) = match input.take("speed") {
            None => (None, None),
            Some(v) => {
                let (lo, hi) = positive_band(&v, Field::option("speed"), Dim::Velocity)?;
                (Some(lo), hi)
            }
        };
        let tmax_s = opt_positive(input.take("tmax"), Field::option("tmax"), Dim::Time)?;
        let stroke_margin_m = opt_quantity(
            input.take("stroke_margin"),
            Field::option("stroke_margin"),
            Dim::Length,
        )?;
        let objective = objective(&mut input)?;
        let free = input
            .take("free")
            .map(|v| names(&v, Field::option("free")))
            .transpose()?;
        let bounds = bounds(&mut input)?;
        let uncertain = uncertain_texts(&mut input)?;
        let (samples, shard) = samples(&mut input)?;
        let seed = input
            .take("seed")
            .map(|v| whole(&v, Field::option("seed"), 0, u64::MAX))
            .transpose()?
            .unwrap_or(DEFAULT_SEED);
        let realistic_check = real_oil_check(&mut input)?;
        let timing = timing(&mut input)?;
        let masses = input.take("mass").map(|v| masses(&v)).transpose()?;
        let positions = braking_positions(&mut input)?;
        let directions = directions(&mut input)?.unwrap_or_default();
        let given: Vec<Var> = Var::ALL
            .into_iter()
            .filter(|v| input.has(v.name()))
            .collect();
        let calibrated = Calibrated::take(&mut input)?;
        let origin = source.origin().to_string();
        let problem = envelope::calibrated(
            scenario::problem(source, input, OPTIONS)?,
            calibrated.as_ref(),
        )?;
        Ok(Self {
            problem,
            origin,
            pmax_pa,
            masses,
            directions,
            positions,
            uncertain,
            free,
            bounds,
            given,
            speed_m_s,
            max_speed_m_s,
            tmax_s,
            stroke_margin_m,
            objective,
            seed,
            samples,
            shard,
            realistic_check,
            calibrated,
            timing,
        })
    }

    /// The remarks about the request's values the user should see (a unit slip such as
    /// `47g`): the problem's, and the envelope's masses (an interval's two ends).
    pub fn notes(&self) -> Vec<crate::params::ParamNote> {
        let masses = match &self.masses {
            None => Vec::new(),
            Some(Masses::Interval { lo_kg, hi_kg }) => vec![*lo_kg, *hi_kg],
            Some(Masses::List { masses_kg }) => masses_kg.clone(),
        };
        scenario::envelope_notes(&self.problem, &masses)
    }

    /// Check the request and resolve it into the study the optimizer runs.
    pub fn validate(&self) -> Result<Study, RequestError> {
        if self.shard.is_some() && self.samples == 0 {
            return Err(InputError::Needs {
                field: Field::option("shard"),
                needs: Field::option("samples"),
                example: "N".into(),
                why: "it shards the Monte Carlo samples (a sweep shards with its own ⟨shard⟩)"
                    .into(),
            }
            .into());
        }
        let mut problem = self.problem.clone();
        let masses = self.masses.clone().unwrap_or(Masses::List {
            masses_kg: vec![problem.params.mass],
        });
        let directions = if self.directions.is_empty() {
            vec![problem.direction]
        } else {
            self.directions.clone()
        };
        // The problem carries the heaviest mass and the first direction, so that every output
        // of one scenario is that scenario's own.
        let (_, heaviest) = masses.range();
        problem
            .set_value("mass", Some(heaviest))
            .map_err(|e| e.for_field(Field::param("mass")))?;
        problem.direction = directions[0];
        // With braking positions it carries the one nearest the end the first direction moves
        // to, where the peak is highest.
        if let Some(p) = &self.positions {
            let (lo, hi) = p.range();
            let worst = match directions[0] {
                Direction::Extend => hi,
                Direction::Retract => lo,
            };
            problem
                .set_value("switch_off_position", Some(worst))
                .map_err(|e| e.for_field(Field::param("switch_off_position")))?;
        }
        problem.validate()?;
        let uncertain = uncertain_box(&self.uncertain, &problem, self.calibrated.as_ref())?;
        let mut envelope = Envelope::new(&problem, masses, &directions, uncertain)?;
        if let Some(p) = &self.positions {
            envelope = envelope.with_positions(&problem, p.clone())?;
        }
        let mut settings = Settings::new(self.pmax_pa);
        (settings.space, settings.starts) = design_space(
            self.free.as_deref(),
            &self.bounds,
            &self.given,
            &problem,
            &self.origin,
        )?;
        settings.seed = self.seed;
        settings.speed_m_s = self.speed_m_s;
        settings.max_speed_m_s = self.max_speed_m_s;
        settings.tmax_s = self.tmax_s;
        settings.stroke_margin_m = self.stroke_margin_m;
        settings.objective = self.objective;
        settings.validate()?;
        let robust = RobustSettings {
            realistic_check: self.realistic_check,
            samples: self.samples,
            sample_shard: self.shard,
            ..RobustSettings::default()
        };
        Ok(Study {
            identity: problem.identity(&self.origin),
            problem,
            envelope,
            settings,
            robust,
            timing: self.timing,
        })
    }

    /// Run the optimisation, reporting progress to `observer`.
    pub fn run<O: Observer<Evaluation> + Send>(
        &self,
        observer: &mut O,
    ) -> Result<OptimizeAnswer, RequestError> {
        let study = self.validate()?;
        study.run(observer)
    }
}

impl Study {
    /// Run the optimisation of the study (the robust search over its envelope).
    pub fn run<O: Observer<Evaluation> + Send>(
        self,
        observer: &mut O,
    ) -> Result<OptimizeAnswer, RequestError> {
        let start = std::time::Instant::now();
        let result = optimize_envelope(
            &self.problem,
            &self.settings,
            &self.envelope,
            &self.robust,
            observer,
        )?;
        Ok(OptimizeAnswer {
            wall_time_s: start.elapsed().as_secs_f64(),
            study: self,
            result,
            optimized: true,
        })
    }
}

/// The answer of an optimize request (or of the given design judged over the envelope: the
/// report's `no_optimize`).
#[derive(Debug, Clone)]
pub struct OptimizeAnswer {
    /// The study answered.
    pub study: Study,
    /// The robust result.
    pub result: RobustResult,
    /// Wall-clock time of the run, s (in the JSON only when asked: the same question gives the
    /// same bytes).
    pub wall_time_s: f64,
    /// False for a given design judged without a search.
    pub optimized: bool,
}

impl serde::Serialize for OptimizeAnswer {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.json(self.study.timing).serialize(s)
    }
}

impl super::Answer for OptimizeAnswer {
    fn status(&self) -> super::ExitStatus {
        match self.outcome() {
            OptimizeOutcome::Recommended => super::ExitStatus::Success,
            OptimizeOutcome::Infeasible | OptimizeOutcome::NoBaseline => super::ExitStatus::Unmet,
        }
    }
}

impl OptimizeAnswer {
    /// Whether a design meets every limit.
    pub fn feasible(&self) -> bool {
        self.result.result.feasible
    }

    /// The SPEC §4 object (`timing`: with the wall time), the same for every door, with the
    /// `outcome` (`recommended`, `infeasible` or `no_baseline`).
    pub fn json(&self, timing: bool) -> serde_json::Value {
        let mut v = robust_json(
            &self.study.problem,
            &self.study.settings,
            &self.result,
            timing.then_some(self.wall_time_s),
            self.optimized,
            &Plain,
        );
        v["outcome"] = serde_json::json!(self.outcome());
        v["problem"] = crate::contract::identity_json(&self.study.identity);
        let (d, space) = (&self.result.result.best.design, &self.study.settings.space);
        v["throttles"] = serde_json::json!({
            "a": crate::optimize::throttle_statement(d.throttle_a_m2, space.box_top(Var::ThrottleA)),
            "b": crate::optimize::throttle_statement(d.throttle_b_m2, space.box_top(Var::ThrottleB)),
        });
        v
    }

    /// What the answer is: a recommendation, the closest design when none meets the limits,
    /// or no baseline to take the requirement from.
    pub fn outcome(&self) -> OptimizeOutcome {
        let r = &self.result;
        let s = &self.study.settings;
        let needs_baseline = match s.objective {
            Objective::BrakingTime | Objective::SettlingTime => s.speed_m_s.is_none(),
            Objective::Speed => s.tmax_s.is_none(),
        };
        if self.feasible() {
            OptimizeOutcome::Recommended
        } else if r.result.baseline.is_none() && needs_baseline && self.optimized {
            OptimizeOutcome::NoBaseline
        } else {
            OptimizeOutcome::Infeasible
        }
    }

    /// Why there is no answer (`None` when there is one), worded in `spelling`: each violated
    /// limit with its amount; or, without a baseline, why the requirement cannot be derived and
    /// what to give instead.
    pub fn failure_message(&self, spelling: &dyn Spelling) -> Option<String> {
        let r = &self.result;
        let list = |v: &[PointViolation]| {
            v.iter()
                .map(|p| match &p.at {
                    Some(at) if !at.is_empty() => {
                        format!("{} (at {at})", p.violation.describe(spelling))
                    }
                    _ => p.violation.describe(spelling),
                })
                .collect::<Vec<_>>()
                .join("; ")
        };
        match self.outcome() {
            OptimizeOutcome::Recommended => None,
            OptimizeOutcome::NoBaseline => {
                let (setting, what, example) = match self.study.settings.objective {
                    Objective::BrakingTime | Objective::SettlingTime => {
                        ("speed", "speed requirement", "0.5m/s")
                    }
                    Objective::Speed => ("tmax", "braking-time limit", "0.1s"),
                };
                // Only the peak decides the baseline: the real-oil twin is a check of designs.
                let own: Vec<PointViolation> = r
                    .violations
                    .iter()
                    .filter(|v| !matches!(v.violation, Violation::RealisticPeak { .. }))
                    .cloned()
                    .collect();
                let supply = self.study.problem.params.pump_pressure;
                let remedy = if supply > self.study.settings.pmax_pa {
                    "and no other design meets it either".to_string()
                } else {
                    format!(
                        "give it yourself with {} (e.g. {}): a slower-closing spool may still meet {}",
                        spelling.spell(Setting::Name(setting)),
                        spelling.spell(Setting::Value(setting, example)),
                        spelling.spell(Setting::Name("pmax")),
                    )
                };
                Some(format!(
                    "no baseline: no instant-spool design (response time 0, no throttles) meets the limits, not even the smallest opening {} ({}), so the {what} cannot be derived from one; {remedy}",
                    format_quantity(r.result.best.design.opening_m, Dim::Length),
                    list(if own.is_empty() { &r.violations } else { &own }),
                ))
            }
            OptimizeOutcome::Infeasible => {
                let what = if self.optimized {
                    "no design meets the limits: the closest design found (shown above)"
                } else {
                    "the given design does not meet the limits"
                };
                Some(format!("{what}: {}", list(&r.violations)))
            }
        }
    }

    /// The shard's Monte Carlo samples of the recommended design as a part file for
    /// `advisor merge` (`None` without a shard). The search runs in every shard (it is
    /// deterministic: the same request gives every shard the same design, and the part's id
    /// covers it).
    pub fn samples_part(&self) -> Option<String> {
        let shard = self.study.robust.sample_shard?;
        let st = &self.study;
        let definition = format!(
            "{}\n{:?}\n{:?}\n{:?}\n{:?}",
            st.problem.to_toml(),
            st.settings,
            st.envelope,
            st.robust.realistic_check,
            self.result.result.best.design
        );
        Some(samples_part(
            &definition,
            &st.problem.fingerprint(),
            (st.robust.samples, st.settings.seed),
            shard,
            &self.result.samples,
        ))
    }
}

/// The `timing` option: whether the answer reports the wall time (default no).
pub(crate) fn timing(input: &mut Input) -> Result<bool, InputError> {
    Ok(input
        .take("timing")
        .map(|v| super::input::flag(&v, Field::option("timing")))
        .transpose()?
        .unwrap_or(false))
}

/// The options of a move (`control`'s, `optimize --objective cycle-time`'s), which the other
/// objectives do not read.
pub const MOVE_OPTIONS: [&str; 7] = [
    "from",
    "target",
    "tolerance",
    "mass_points",
    "scan_time",
    "io_delay",
    "switch_by",
];

/// The seed of the space-filling sample and of the Monte Carlo draws, by default.
pub const DEFAULT_SEED: u64 = 1;

/// A move's options refused: they are read by the cycle-time objective only.
fn refuse_move(input: &Input) -> Result<(), InputError> {
    match MOVE_OPTIONS.iter().find(|name| input.has(name)) {
        Some(name) => Err(InputError::bad(
            Field::option(name),
            "states a move: it is read by ⟨objective=cycle-time⟩ only",
        )),
        None => Ok(()),
    }
}

/// The objective: the least braking time (default) or the highest speed; the cycle time of a
/// move is the control request's.
fn objective(input: &mut Input) -> Result<Objective, InputError> {
    let field = || Field::option("objective");
    let Some(v) = input.take("objective") else {
        return Ok(Objective::BrakingTime);
    };
    match text(&v, field())?.as_str() {
        "braking-time" | "braking_time" => Ok(Objective::BrakingTime),
        "settling-time" | "settling_time" => Ok(Objective::SettlingTime),
        "speed" => Ok(Objective::Speed),
        "cycle-time" | "cycle_time" => Err(InputError::bad(
            field(),
            "cycle-time is a move over a load envelope: ⟨objective=cycle-time⟩ of optimize with ⟨from⟩ and ⟨target⟩ designs it (control's ⟨report⟩ reports it)",
        )),
        other => Err(InputError::bad_choice(
            field(),
            other,
            "braking-time, settling-time, speed (cycle-time is a move: see control)",
        )),
    }
}

/// The `switch_off_position` entry, braking positions like the masses: refused beside a time
/// that sets the falling edge (`pulse`, `pulse_off`).
fn braking_positions(input: &mut Input) -> Result<Option<Positions>, InputError> {
    let Some(v) = input.take("switch_off_position") else {
        return Ok(None);
    };
    for time in ["pulse", "pulse_off"] {
        if input.has(time) {
            return Err(InputError::Conflict {
                first: if time == "pulse" {
                    Field::option("pulse")
                } else {
                    Field::param("pulse_off")
                },
                second: Field::param("switch_off_position"),
                why: "both set the falling edge of the command: give a time or the braking positions, not both".into(),
            });
        }
    }
    positions(&v).map(Some)
}

/// The `bounds` entries: `NAME=MIN..MAX` of design variables, a later one of a variable
/// replacing an earlier one.
fn bounds(input: &mut Input) -> Result<Vec<(Var, f64, f64)>, InputError> {
    let mut bounds: Vec<(Var, f64, f64)> = Vec::new();
    for v in input.take_all("bounds") {
        for (name, range) in assignments(&v, Field::option("bounds"))? {
            let var = Var::from_name(&name).ok_or_else(|| {
                InputError::bad(
                    Field::item("bounds", &name),
                    format!("not a design variable (choose from {VAR_NAMES})"),
                )
            })?;
            let (lo, hi) = parse_bounds(
                &range,
                var,
                Field::item("bounds", var.name()),
                &Location::Given,
            )?;
            bounds.retain(|b| b.0 != var);
            bounds.push((var, lo, hi));
        }
    }
    Ok(bounds)
}

/// The Monte Carlo samples and their shard: at most [`MAX_SAMPLES`] unsharded,
/// [`MAX_SHARDED_SAMPLES`] with a shard.
fn samples(input: &mut Input) -> Result<(usize, Option<Shard>), InputError> {
    let opt = Field::option;
    let shard = input
        .take("shard")
        .map(|v| {
            let t = text(&v, opt("shard"))?;
            Shard::parse(&t).map_err(|e| InputError::bad(opt("shard"), e.to_string()))
        })
        .transpose()?;
    let most = if shard.is_some() {
        MAX_SHARDED_SAMPLES
    } else {
        MAX_SAMPLES
    };
    let Some(v) = input.take("samples") else {
        return Ok((0, shard));
    };
    let n = whole(&v, opt("samples"), 0, MAX_SHARDED_SAMPLES as u64)? as usize;
    if n > most {
        return Err(InputError::out_of_range(
            opt("samples"),
            n.to_string(),
            format!("0..={most} (more with a shard I/N on a cluster)"),
        ));
    }
    Ok((n, shard))
}

/// The masses of an envelope: an interval `17kg..57kg` (no count), else a list or a counted
/// range (`17,37,57kg`, `17kg..57kg:5`), one mass, or a list of masses.
pub(crate) fn masses(v: &serde_json::Value) -> Result<Masses, InputError> {
    let field = Field::param("mass");
    if let Some(t) = v.as_str() {
        if let Some((a, b)) = t.split_once("..") {
            if !t.contains(':') && !t.contains(',') {
                let ends = parse_list(&format!("{},{}", a.trim(), b.trim()), Dim::Mass)
                    .map_err(|c| InputError::unit(field, c))?;
                return Ok(Masses::Interval {
                    lo_kg: ends[0],
                    hi_kg: ends[1],
                });
            }
        }
    }
    Ok(Masses::List {
        masses_kg: quantities(v, field, Dim::Mass)?,
    })
}

/// The braking positions of an envelope: an interval `200mm..700mm` (no count), else a list or a
/// counted range (`200,450,700mm`, `200mm..700mm:6`), or one position.
pub(crate) fn positions(v: &serde_json::Value) -> Result<Positions, InputError> {
    let field = Field::param("switch_off_position");
    if let Some(t) = v.as_str() {
        if let Some((a, b)) = t.split_once("..") {
            if !t.contains(':') && !t.contains(',') {
                let ends = parse_list(&format!("{},{}", a.trim(), b.trim()), Dim::Length)
                    .map_err(|c| InputError::unit(field, c))?;
                return Ok(Positions::Interval {
                    lo_m: ends[0],
                    hi_m: ends[1],
                });
            }
        }
    }
    Ok(Positions::List {
        positions_m: quantities(v, field, Dim::Length)?,
    })
}

/// Bounds `MIN..MAX` (or `MIN,MAX`) of `var`; a unit written only on the last end applies to
/// both.
pub(crate) fn parse_bounds(
    text: &str,
    var: Var,
    field: Field,
    at: &Location,
) -> Result<(f64, f64), InputError> {
    let (a, b) = text
        .split_once("..")
        .or_else(|| text.split_once(','))
        .ok_or_else(|| {
            InputError::bad(
                field.clone(),
                format!(
                    "{}: expected MIN..MAX, e.g. opening=0.1mm..0.5mm",
                    quote(text)
                ),
            )
            .in_file_if(at)
        })?;
    let b = parse_list(&format!("{},{}", a.trim(), b.trim()), var.dim())
        .map_err(|c| InputError::unit(field, c).in_file_if(at))?;
    Ok((b[0], b[1]))
}

/// The free variables, their box and start points: `free` (default all four, less those in
/// `given`), bounds from the problem's `[optimize]` table then `bounds`.
pub(crate) fn design_space(
    free: Option<&[String]>,
    bounds: &[(Var, f64, f64)],
    given: &[Var],
    problem: &Problem,
    origin: &str,
) -> Result<(DesignSpace, Vec<Design>), InputError> {
    // The problem file's table first; the request's bounds replace its entries.
    let mut table: Vec<(Var, f64, f64, Field)> = Vec::new();
    for (k, text) in &problem.optimize {
        let field = Field::key(format!("[optimize] {k}"));
        let v = Var::from_name(k).ok_or_else(|| {
            InputError::bad(
                field.clone(),
                format!("unknown key (bounds of {VAR_NAMES})"),
            )
            .in_file(origin, None)
        })?;
        let (lo, hi) = parse_bounds(text, v, field.clone(), &Location::file(origin))?;
        table.push((v, lo, hi, field));
    }
    for &(v, lo, hi) in bounds {
        table.retain(|b| b.0 != v);
        table.push((v, lo, hi, Field::item("bounds", v.name())));
    }
    let bounded: Vec<Var> = bounds.iter().map(|b| b.0).collect();
    let of = |v: Var| table.iter().find(|b| b.0 == v);
    let space = DesignSpace::from_names(
        free,
        |v| Ok::<_, InputError>(of(v).map(|b| (b.1, b.2))),
        &bounded,
        given,
        &Design::of(problem),
    );
    space.map_err(|e| match e {
        DesignSpaceError::Read(e) => e,
        DesignSpaceError::UnknownVar { name } => InputError::bad(
            Field::option("free"),
            format!("{}: not a design variable (choose from {VAR_NAMES})", quote(&name)),
        ),
        e @ DesignSpaceError::Bounds { var, .. } => {
            let field = of(var).map_or(Field::option("bounds"), |b| b.3.clone());
            let message = e.to_string();
            let err = InputError::bad(field, message);
            if problem.optimize.iter().any(|(k, _)| k == var.name()) && !bounded.contains(&var) {
                err.in_file(origin, None)
            } else {
                err
            }
        }
        DesignSpaceError::NotFree { var, given } => InputError::bad(
            Field::item("bounds", var.name()),
            if given {
                "not a free variable (it is fixed by the value given for it; add it to ⟨free⟩ to search it from there)"
            } else {
                "not a free variable (it is not in ⟨free⟩)"
            },
        ),
        DesignSpaceError::NoFree { given: false } => {
            InputError::bad(Field::option("free"), "name at least one design variable")
        }
        DesignSpaceError::NoFree { given: true } => InputError::bad(
            Field::option("free"),
            "every design variable is fixed by a value given for it: nothing to optimise (judge the given design with a report's ⟨no_optimize⟩, or name the variables to search in ⟨free⟩)",
        ),
        e @ DesignSpaceError::StartOutside { var, .. } => {
            InputError::bad(Field::item("bounds", var.name()), e.to_string())
        }
    })
}
