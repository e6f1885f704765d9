//! The operating envelope: the scenarios a design must hold in — the moving masses
//! the machine carries, the directions it moves, and the corners of a box of uncertain
//! parameters — and the evaluation of one design over them.
//!
//! A design is evaluated at every [`Point`] (in parallel, rayon) and the points fold into one
//! worst-case [`Evaluation`] (`worst_case`): the longest braking time, the highest peak, the
//! slowest steady speed (of the speed-defining direction, see `Envelope::speed_direction`), the
//! smallest stroke margin. The optimizer sees only that evaluation (its interface is
//! "design → Evaluation"), so minimising it minimises the worst case and meeting its limits
//! meets them at every point. An envelope of one point evaluates to that point's own run, bit
//! for bit: a single-mass, nominal problem is unchanged.
//!
//! Points: every mass × direction × braking position × parameter set, where the parameter sets
//! are the nominal one and the `2^k` corners of the box of `k` uncertain parameters. A mass
//! interval is checked at its ends and `INTERVAL_INTERIOR_MASSES` interior masses, evenly
//! spaced; the search adds the masses where it finds the worst case (`Envelope::with_mass`).
//!
//! Braking positions ([`Positions`], `Envelope::with_positions`) are the rod positions at the
//! falling edge the design must hold at: a point with one brakes there (position-triggered,
//! from the run-up before it, `Problem::run_up_start`) instead of at the problem's pulse. Without
//! them every point runs the problem's own pulse (the paper's scenario). An interval is checked
//! at its ends and `INTERVAL_INTERIOR_POSITIONS` interior positions: the peak grows towards
//! the end the rod moves to, so the ends bind, and the interior ones catch a position where the
//! run-up or another limit turns.
//!
//! The envelope is a public type so that any study over the same design space (the optimizer,
//! `advisor control`) checks designs over the same scenarios: build it with [`Envelope::new`]
//! from a validated problem, masses, directions and uncertainty.

use super::{evaluate, Design, Evaluation};
use crate::metrics::Metrics;
use crate::params::spec;
use crate::problem::{Direction, Field, InputError, Physics, Problem};
use crate::units::{format_quantity, Dim};
use rayon::prelude::*;

/// Interior masses checked in a mass interval besides its ends.
pub(crate) const INTERVAL_INTERIOR_MASSES: usize = 3;

/// At most this many uncertain parameters (`2^k` corners).
pub(crate) const MAX_UNCERTAIN: usize = 8;

/// Interior braking positions checked in a position interval besides its ends.
pub(crate) const INTERVAL_INTERIOR_POSITIONS: usize = 1;

/// The braking positions of an envelope (rod positions at the falling edge, from the cap end).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Positions {
    /// Exactly these positions, m.
    List {
        /// The braking positions, m.
        positions_m: Vec<f64>,
    },
    /// Every position in `[lo, hi]`, m.
    Interval {
        /// The lowest braking position, m.
        lo_m: f64,
        /// The highest braking position, m.
        hi_m: f64,
    },
}

impl Positions {
    /// The positions checked: the list, or the interval's ends and interior positions.
    pub(crate) fn check_points(&self) -> Vec<f64> {
        match self {
            Self::List { positions_m } => positions_m.clone(),
            Self::Interval { lo_m, hi_m } if lo_m == hi_m => vec![*lo_m],
            Self::Interval { lo_m, hi_m } => {
                let n = INTERVAL_INTERIOR_POSITIONS + 1;
                (0..=n)
                    .map(|i| lo_m + (hi_m - lo_m) * i as f64 / n as f64)
                    .collect()
            }
        }
    }

    /// Nearest and farthest position from the cap end, m.
    pub(crate) fn range(&self) -> (f64, f64) {
        match self {
            Self::List { positions_m } => positions_m
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                }),
            Self::Interval { lo_m, hi_m } => (*lo_m, *hi_m),
        }
    }
}

/// The masses of an envelope.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Masses {
    /// Exactly these masses, kg.
    List {
        /// The masses, kg.
        masses_kg: Vec<f64>,
    },
    /// Every mass in `[lo, hi]`, kg.
    Interval {
        /// The lightest mass, kg.
        lo_kg: f64,
        /// The heaviest mass, kg.
        hi_kg: f64,
    },
}

impl Masses {
    /// The masses checked: the list, or the interval's ends and interior masses.
    pub(crate) fn check_points(&self) -> Vec<f64> {
        match self {
            Self::List { masses_kg } => masses_kg.clone(),
            Self::Interval { lo_kg, hi_kg } if lo_kg == hi_kg => vec![*lo_kg],
            Self::Interval { lo_kg, hi_kg } => {
                let n = INTERVAL_INTERIOR_MASSES + 1;
                (0..=n)
                    .map(|i| lo_kg + (hi_kg - lo_kg) * i as f64 / n as f64)
                    .collect()
            }
        }
    }

    /// Smallest and largest mass, kg.
    pub(crate) fn range(&self) -> (f64, f64) {
        match self {
            Self::List { masses_kg } => masses_kg
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &m| {
                    (a.min(m), b.max(m))
                }),
            Self::Interval { lo_kg, hi_kg } => (*lo_kg, *hi_kg),
        }
    }
}

/// One uncertain parameter: its nominal value and the box `[lo, hi]` it may lie in (SI).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Uncertain {
    /// The parameter's name.
    pub name: String,
    /// Its nominal value, SI.
    pub nominal: f64,
    /// Lower end of its box, SI.
    pub lo: f64,
    /// Upper end of its box, SI.
    pub hi: f64,
    /// Where the span comes from when a calibration set it (`None`: given as `NAME=±X`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibrated: Option<CalibratedSpan>,
}

/// A span taken from a calibration: the fitted value (the nominal) ±k standard errors.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CalibratedSpan {
    /// The calibration's standard error, SI.
    pub standard_error: f64,
    /// Standard errors on either side.
    pub k: f64,
    /// The measured series the calibration was fitted to.
    pub measured: String,
}

impl Uncertain {
    /// Parse `NAME=±15%` (relative to the problem's value) or `NAME=±0.3MPa` (absolute, in the
    /// parameter's unit); `+-` is accepted for `±`. The box must stay within the parameter's
    /// allowed range.
    pub fn parse(text: &str, base: &Problem) -> Result<Self, InputError> {
        let bad = |field: Field, message: String| InputError::bad(field, message);
        let (name, amount) = text
            .split_once('=')
            .map(|(a, b)| (a.trim(), b.trim()))
            .ok_or_else(|| {
                bad(
                    Field::option("uncertain"),
                    format!("'{text}': expected NAME=±AMOUNT, e.g. bulk_modulus=±15%"),
                )
            })?;
        let item = Field::item("uncertain", name);
        let (s, nominal) = Self::nominal(name, base, &item)?;
        let amount = amount
            .strip_prefix('±')
            .or_else(|| amount.strip_prefix("+-"))
            .ok_or_else(|| {
                bad(
                    item.clone(),
                    format!("'{amount}': expected ±AMOUNT (or +-AMOUNT), e.g. ±15% or ±0.3MPa"),
                )
            })?
            .trim();
        let delta = match amount.strip_suffix('%') {
            Some(pct) => {
                let f: f64 = pct
                    .trim()
                    .parse()
                    .map_err(|_| bad(item.clone(), format!("'{amount}': not a percentage")))?;
                f / 100.0 * nominal.abs()
            }
            None => crate::units::parse_quantity(amount, s.dim)
                .map_err(|cause| InputError::unit(item.clone(), cause))?,
        };
        if !(delta.is_finite() && delta > 0.0) {
            return Err(bad(item, format!("±{amount}: the amount must be > 0")));
        }
        Self::spanning(name, nominal - delta, nominal + delta, base, item)
    }

    /// Parameter `name`'s definition and its value in `base`, the nominal a span varies about.
    fn nominal(
        name: &str,
        base: &Problem,
        field: &Field,
    ) -> Result<(&'static crate::params::ParamSpec, f64), InputError> {
        let s = spec(name).ok_or_else(|| {
            crate::problem::unknown(name, &Default::default(), Field::option("uncertain"))
        })?;
        let nominal = s.get(&base.params).ok_or_else(|| {
            InputError::bad(
                field.clone(),
                "has no value in the problem, so it has no nominal to vary about",
            )
        })?;
        Ok((s, nominal))
    }

    /// The span `lo..hi` (SI) of parameter `name` about its value in `base`, checked as
    /// [`Uncertain::parse`] checks a span: a parameter with a value, `lo ≤ value ≤ hi`, both
    /// ends within the parameter's allowed range; `field` names the span in messages (an item
    /// of a rule file's box).
    pub(crate) fn spanning(
        name: &str,
        lo: f64,
        hi: f64,
        base: &Problem,
        field: Field,
    ) -> Result<Self, InputError> {
        let (s, nominal) = Self::nominal(name, base, &field)?;
        let span = || {
            format!(
                "{}..{}",
                format_quantity(lo, s.dim),
                format_quantity(hi, s.dim)
            )
        };
        for v in [lo, hi] {
            if !s.bounds.contains(v) {
                return Err(InputError::out_of_range(
                    field,
                    span(),
                    s.bounds.describe(s.dim),
                ));
            }
        }
        if !(lo <= nominal && nominal <= hi) {
            return Err(InputError::bad(
                field,
                format!(
                    "{}: the span must hold the problem's value {} (low end first)",
                    span(),
                    format_quantity(nominal, s.dim)
                ),
            ));
        }
        Ok(Self {
            name: name.to_string(),
            nominal,
            lo,
            hi,
            calibrated: None,
        })
    }

    /// The span as an output shows it: `bulk_modulus 1.479 GPa..2.001 GPa`, and for a
    /// calibrated one where it comes from (the fitted value ±k standard errors).
    pub(crate) fn span_text(&self) -> String {
        let q = |x: f64| format_quantity(x, self.dim());
        let mut s = format!("{} {}..{}", self.name, q(self.lo), q(self.hi));
        if let Some(c) = &self.calibrated {
            s.push_str(&format!(
                " (calibrated on {}: {} ± {} standard errors of {})",
                c.measured,
                q(self.nominal),
                c.k,
                q(c.standard_error)
            ));
        }
        s
    }

    /// The parameter's dimension.
    pub(crate) fn dim(&self) -> Dim {
        spec(&self.name).map_or(Dim::Length, |s| s.dim)
    }
}

/// What a point checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// The design is optimised here: every limit and the objective.
    Design,
    /// The peak only: the same scenario with realistic physics (the real-oil check).
    PeakCheck,
}

/// One scenario of the envelope.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Point {
    /// The moving mass, kg.
    pub mass_kg: f64,
    /// The stroke: `extend` or `retract`.
    pub direction: Direction,
    /// The braking position (rod position at the falling edge), m; `None`: the problem's pulse.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switch_off_m: Option<f64>,
    /// The uncertain parameters' values here (empty: nominal, no uncertainty given).
    pub parameters: Vec<(String, f64)>,
    /// Which corner: `None` nominal, `Some(bits)` the corner whose parameter `i` is at its high
    /// end when bit `i` is set.
    pub corner: Option<u32>,
    /// The physics the point runs with.
    pub physics: Physics,
    /// Why it is checked.
    pub role: Role,
}

impl Point {
    /// A short label: `57 kg retract, bulk_modulus -15 %, coulomb_friction +30 %`.
    pub(crate) fn label(&self, env: &Envelope) -> String {
        let mut s = format!(
            "{} {}",
            format_quantity(self.mass_kg, Dim::Mass),
            self.direction.name()
        );
        if let Some(x) = self.switch_off_m {
            s.push_str(&format!(" braking at {}", format_quantity(x, Dim::Length)));
        }
        if !self.parameters.is_empty() {
            s.push_str(", ");
            match self.corner {
                None => s.push_str("nominal parameters"),
                Some(_) => s.push_str(&env.parameters_label(&self.parameters)),
            }
        }
        if self.physics == Physics::Realistic {
            s.push_str(", realistic physics");
        }
        s
    }
}

/// The operating envelope of a design: see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// The masses: an interval or a list.
    pub masses: Masses,
    /// The strokes: `extend`, `retract`.
    pub directions: Vec<Direction>,
    /// The braking positions (`None`: the problem's own pulse at every point).
    pub positions: Option<Positions>,
    /// Each uncertain parameter's box.
    pub uncertain: Vec<Uncertain>,
    /// Every scenario, in the order mass × direction × parameter set.
    pub points: Vec<Point>,
    /// Each point's problem (validated when the envelope was built).
    problems: Vec<Problem>,
    /// The runs made so far, shared by the envelope's clones and subsets.
    memo: Memo,
}

/// Runs of designs at the envelope's points, by point (mass, direction, braking position,
/// corner, physics: one problem per point) and design (bit for bit): a design is simulated once at a point whichever
/// step of an optimisation asks again (a round's baseline, the verification of a design the
/// search already ran there), and the count of simulations is the count of runs made.
#[derive(Debug, Clone, Default)]
pub(crate) struct Memo(std::sync::Arc<MemoStore>);

/// A run's key: the point's mass (bits), direction, braking position (bits), corner and
/// physics, and the design's key.
type MemoKey = (u64, u8, Option<u64>, Option<u32>, u8, [u64; 5]);

#[derive(Debug, Default)]
struct MemoStore {
    runs: std::sync::Mutex<std::collections::HashMap<MemoKey, Evaluation>>,
    simulations: std::sync::atomic::AtomicUsize,
}

/// A cache compares equal to any other: it changes no answer.
impl PartialEq for Memo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Memo {
    /// Runs made so far.
    pub(crate) fn simulations(&self) -> usize {
        self.0
            .simulations
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    fn key(p: &Point, d: &Design) -> MemoKey {
        (
            p.mass_kg.to_bits(),
            p.direction as u8,
            p.switch_off_m.map(f64::to_bits),
            p.corner,
            p.physics as u8,
            d.key(),
        )
    }

    fn get(&self, p: &Point, d: &Design) -> Option<Evaluation> {
        let runs = self.0.runs.lock().unwrap_or_else(|e| e.into_inner());
        runs.get(&Self::key(p, d)).cloned()
    }

    fn put(&self, p: &Point, d: &Design, e: &Evaluation) {
        let mut runs = self.0.runs.lock().unwrap_or_else(|e| e.into_inner());
        if runs.insert(Self::key(p, d), e.clone()).is_none() {
            self.0
                .simulations
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

/// One parameter set of the uncertainty box: its corner (bit i set: parameter i at its upper
/// end; `None` for the nominal point) and the parameter values by name.
pub(crate) type ParameterSet = (Option<u32>, Vec<(String, f64)>);

impl Envelope {
    /// The envelope of `base` (which carries every other parameter) over `masses`,
    /// `directions` (not empty; duplicates dropped) and the uncertain parameters. Errors name the
    /// mass or the parameter value out of its allowed range.
    pub fn new(
        base: &Problem,
        masses: Masses,
        directions: &[Direction],
        uncertain: Vec<Uncertain>,
    ) -> Result<Self, InputError> {
        let mut dirs: Vec<Direction> = Vec::new();
        for d in directions {
            if !dirs.contains(d) {
                dirs.push(*d);
            }
        }
        if dirs.is_empty() {
            dirs.push(base.direction);
        }
        if let Masses::List { masses_kg } = &masses {
            if masses_kg.is_empty() {
                return Err(InputError::bad(
                    Field::param("mass"),
                    "name at least one mass",
                ));
            }
        }
        if let Masses::Interval { lo_kg, hi_kg } = masses {
            if lo_kg > hi_kg || lo_kg.is_nan() || hi_kg.is_nan() {
                return Err(InputError::bad(
                    Field::param("mass"),
                    format!(
                        "interval {}..{} is empty: write the smaller mass first",
                        format_quantity(lo_kg, Dim::Mass),
                        format_quantity(hi_kg, Dim::Mass)
                    ),
                ));
            }
        }
        if uncertain.len() > MAX_UNCERTAIN {
            return Err(InputError::bad(
                Field::option("uncertain"),
                format!(
                    "{} parameters: at most {MAX_UNCERTAIN} ({} corners)",
                    uncertain.len(),
                    1u32 << MAX_UNCERTAIN
                ),
            ));
        }
        let mut env = Self {
            masses,
            directions: dirs,
            positions: None,
            uncertain,
            points: Vec::new(),
            problems: Vec::new(),
            memo: Memo::default(),
        };
        let masses = env.masses.check_points();
        for m in masses {
            env.add_mass(base, m)?;
        }
        Ok(env)
    }

    /// One scenario only: the problem as it is (a single-mass, nominal run).
    #[cfg(test)]
    pub(crate) fn single(base: &Problem) -> Self {
        Self {
            masses: Masses::List {
                masses_kg: vec![base.params.mass],
            },
            directions: vec![base.direction],
            positions: None,
            uncertain: Vec::new(),
            points: vec![Point {
                mass_kg: base.params.mass,
                direction: base.direction,
                switch_off_m: None,
                parameters: Vec::new(),
                corner: None,
                physics: base.physics,
                role: Role::Design,
            }],
            problems: vec![base.clone()],
            memo: Memo::default(),
        }
    }

    /// The parameter sets: nominal, then every corner.
    fn parameter_sets(&self) -> Vec<ParameterSet> {
        let k = self.uncertain.len();
        let nominal: Vec<(String, f64)> = self
            .uncertain
            .iter()
            .map(|u| (u.name.clone(), u.nominal))
            .collect();
        let mut sets = vec![(None, nominal)];
        if k > 0 {
            for bits in 0..(1u32 << k) {
                let values = self
                    .uncertain
                    .iter()
                    .enumerate()
                    .map(|(i, u)| {
                        let high = bits & (1 << i) != 0;
                        (u.name.clone(), if high { u.hi } else { u.lo })
                    })
                    .collect();
                sets.push((Some(bits), values));
            }
        }
        sets
    }

    /// The problem of a scenario: `base` at the point's mass, direction, parameters and physics.
    pub(crate) fn scenario(base: &Problem, p: &Point) -> Result<Problem, InputError> {
        let mut q = base.clone();
        if p.physics != q.physics {
            q.apply_physics(p.physics);
        }
        q.set_value("mass", Some(p.mass_kg))?;
        q.direction = p.direction;
        if let Some(x) = p.switch_off_m {
            q.set_value("switch_off_position", Some(x))?;
        }
        for (name, v) in &p.parameters {
            q.set_value(name, Some(*v))?;
        }
        q.validate()?;
        Ok(q)
    }

    /// Add one point (its problem checked).
    pub(crate) fn push(&mut self, base: &Problem, p: Point) -> Result<(), InputError> {
        if self.points.contains(&p) {
            return Ok(());
        }
        self.problems.push(Self::scenario(base, &p)?);
        self.points.push(p);
        Ok(())
    }

    /// Add a mass at every direction, braking position and parameter set (no-op for a mass
    /// already in).
    pub(crate) fn add_mass(&mut self, base: &Problem, mass_kg: f64) -> Result<(), InputError> {
        let positions: Vec<Option<f64>> = match &self.positions {
            None => vec![None],
            Some(p) => p.check_points().into_iter().map(Some).collect(),
        };
        for &direction in &self.directions.clone() {
            for &switch_off_m in &positions {
                for (corner, parameters) in self.parameter_sets() {
                    self.push(
                        base,
                        Point {
                            mass_kg,
                            direction,
                            switch_off_m,
                            parameters,
                            corner,
                            physics: base.physics,
                            role: Role::Design,
                        },
                    )?;
                }
            }
        }
        Ok(())
    }

    /// The same envelope at every braking position of `positions` (errors name the position
    /// that leaves no run-up or lies outside the stroke).
    pub(crate) fn with_positions(
        mut self,
        base: &Problem,
        positions: Positions,
    ) -> Result<Self, InputError> {
        let (lo, hi) = positions.range();
        if positions.check_points().is_empty() || lo > hi || lo.is_nan() || hi.is_nan() {
            return Err(InputError::bad(
                Field::param("switch_off_position"),
                "name at least one braking position, the smaller first",
            ));
        }
        self.positions = Some(positions);
        self.points.clear();
        self.problems.clear();
        for m in self.masses.check_points() {
            self.add_mass(base, m)?;
        }
        Ok(self)
    }

    /// The same envelope with every design point also checked for its peak under realistic
    /// physics (the real-oil check of a paper-physics design).
    pub(crate) fn with_realistic_check(&self, base: &Problem) -> Result<Self, InputError> {
        let mut env = self.clone();
        for p in self.points.iter().filter(|p| p.role == Role::Design) {
            env.push(
                base,
                Point {
                    physics: Physics::Realistic,
                    role: Role::PeakCheck,
                    ..p.clone()
                },
            )?;
        }
        Ok(env)
    }

    /// A sub-envelope of the points `keep` (indices into `points`).
    pub(crate) fn subset(&self, keep: &[usize]) -> Self {
        let mut env = self.clone();
        env.points = keep.iter().map(|&i| self.points[i].clone()).collect();
        env.problems = keep.iter().map(|&i| self.problems[i].clone()).collect();
        env
    }

    /// The direction whose steady speed is the required one: extend when it is in the envelope
    /// ("the extension speed"), else the first one.
    pub(crate) fn speed_direction(&self) -> Direction {
        if self.directions.contains(&Direction::Extend) {
            Direction::Extend
        } else {
            self.directions[0]
        }
    }

    /// The problem of point `i`.
    pub fn problem(&self, i: usize) -> &Problem {
        &self.problems[i]
    }

    /// A design at every point, in parallel, in the order of `points` (each point's run made
    /// once, [`Memo`]).
    pub(crate) fn evaluate_points(&self, d: &Design) -> Vec<Evaluation> {
        self.points
            .par_iter()
            .zip(&self.problems)
            .map(|(pt, p)| {
                self.memo.get(pt, d).unwrap_or_else(|| {
                    let e = evaluate(p, d);
                    self.memo.put(pt, d, &e);
                    e
                })
            })
            .collect()
    }

    /// The envelope's cache of runs (shared with its clones and subsets).
    pub(crate) fn memo(&self) -> Memo {
        self.memo.clone()
    }

    /// The same points with a cache of their own (a fresh count of simulations).
    pub(crate) fn with_fresh_memo(&self) -> Self {
        Self {
            memo: Memo::default(),
            ..self.clone()
        }
    }

    /// A design's worst case over the envelope (`worst_case`).
    pub fn evaluate(&self, d: &Design) -> Evaluation {
        worst_case(self, d, &self.evaluate_points(d))
    }

    /// The uncertain parameters' values as offsets from their nominal values:
    /// `bulk_modulus -15 %, coulomb_friction +30 %` (absolute for a nominal of 0).
    pub(crate) fn parameters_label(&self, parameters: &[(String, f64)]) -> String {
        self.uncertain
            .iter()
            .zip(parameters)
            .map(|(u, (_, v))| {
                let rel = if u.nominal != 0.0 {
                    format!("{:+.0} %", 100.0 * (v - u.nominal) / u.nominal.abs())
                } else {
                    format_quantity(*v, u.dim())
                };
                format!("{} {rel}", u.name)
            })
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Number of scenarios.
    pub(crate) fn len(&self) -> usize {
        self.points.len()
    }
}

/// The worst case of a design's evaluations at the points of `env` (in its order): a failed run
/// anywhere fails the design (the first failure); else the metrics of the point with the
/// longest braking time, with the peak the highest, the minimum pressure the lowest, the steady
/// speed the slowest of the speed-defining direction's points (a magnitude), stopping distance
/// the longest (a magnitude), stroke margin the smallest and the first end contact; the
/// chambers' peaks those of the highest braking peak's point, the rating pressure the highest.
/// Peak-check points count for the peaks only. One point: its evaluation unchanged.
pub(crate) fn worst_case(env: &Envelope, d: &Design, evals: &[Evaluation]) -> Evaluation {
    if evals.len() == 1 {
        return evals[0].clone();
    }
    if let Some(failed) = evals.iter().find(|e| e.run.is_err()) {
        return Evaluation {
            design: *d,
            run: failed.run.clone(),
        };
    }
    let all: Vec<(&Point, Metrics)> = env
        .points
        .iter()
        .zip(evals)
        .filter_map(|(p, e)| e.metrics().map(|m| (p, m)))
        .collect();
    let design_pts: Vec<&(&Point, Metrics)> =
        all.iter().filter(|(p, _)| p.role == Role::Design).collect();
    let Some(worst_bt) = design_pts
        .iter()
        .max_by(|a, b| a.1.braking_time_s.total_cmp(&b.1.braking_time_s))
    else {
        return evals[0].clone();
    };
    let mut m = worst_bt.1;
    worst_peaks(&mut m, &all);
    let fold = |f: &dyn Fn(&Metrics) -> f64, min: bool| {
        design_pts.iter().map(|(_, m)| f(m)).fold(
            if min {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
            |a, b| if min { a.min(b) } else { a.max(b) },
        )
    };
    let dir = env.speed_direction();
    m.steady_speed_m_s = design_pts
        .iter()
        .filter(|(p, _)| p.direction == dir)
        .map(|(_, m)| m.steady_speed_m_s.abs())
        .fold(f64::INFINITY, f64::min);
    m.peak_pressure_run_pa = all
        .iter()
        .map(|(_, m)| m.peak_pressure_run_pa)
        .fold(f64::NEG_INFINITY, f64::max);
    m.min_pressure_pa = fold(&|m| m.min_pressure_pa, true);
    m.stopping_distance_m = fold(&|m| m.stopping_distance_m.abs(), false);
    m.stroke_margin_m = fold(&|m| m.stroke_margin_m, true);
    // The worst point's variation; no steady speed at any point (None) is the worst of all.
    m.steady_speed_variation = design_pts
        .iter()
        .map(|(_, m)| m.steady_speed_variation)
        .try_fold(f64::NEG_INFINITY, |a, v| v.map(|v| a.max(v)));
    m.speed_fluctuations = design_pts
        .iter()
        .map(|(_, m)| m.speed_fluctuations)
        .max()
        .unwrap_or(0);
    m.end_contact_time_s = design_pts.iter().find_map(|(_, m)| m.end_contact_time_s);
    Evaluation {
        design: *d,
        run: Ok(m),
    }
}

/// Into `m`, the peaks of the highest braking peak among `all` (its chamber, time, source and
/// both chambers' peaks) and the highest rating pressure (its chamber and source).
fn worst_peaks(m: &mut Metrics, all: &[(&Point, Metrics)]) {
    if let Some((_, peak)) = all
        .iter()
        .max_by(|a, b| a.1.peak_pressure_pa.total_cmp(&b.1.peak_pressure_pa))
    {
        m.peak_pressure_pa = peak.peak_pressure_pa;
        m.peak_chamber = peak.peak_chamber;
        m.peak_time_s = peak.peak_time_s;
        m.peak_source = peak.peak_source;
        m.chamber_1 = peak.chamber_1;
        m.chamber_2 = peak.chamber_2;
    }
    if let Some((_, r)) = all
        .iter()
        .max_by(|a, b| a.1.rating_pressure_pa.total_cmp(&b.1.rating_pressure_pa))
    {
        m.rating_pressure_pa = r.rating_pressure_pa;
        m.rating_chamber = r.rating_chamber;
        m.rating_source = r.rating_source;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interval_is_checked_at_its_ends_and_three_interior_masses() {
        let m = Masses::Interval {
            lo_kg: 17.0,
            hi_kg: 57.0,
        };
        assert_eq!(m.check_points(), vec![17.0, 27.0, 37.0, 47.0, 57.0]);
    }

    #[test]
    fn uncertainty_parses_relative_and_absolute_amounts_and_checks_the_range() {
        let p = Problem::default();
        let u = Uncertain::parse("bulk_modulus=±15%", &p).unwrap();
        let b = p.params.bulk_modulus;
        assert!((u.lo - 0.85 * b).abs() < 1e-6 * b && (u.hi - 1.15 * b).abs() < 1e-6 * b);
        let u = Uncertain::parse("pump_pressure=+-0.3MPa", &p).unwrap();
        assert!((u.hi - u.lo - 0.6e6).abs() < 1e-3);
        assert!(Uncertain::parse("bulk_modulus=15%", &p).is_err());
        assert!(Uncertain::parse("nonsense=±15%", &p).is_err());
        // Friction cannot go below 0: ±150 % leaves its range.
        let e = Uncertain::parse("coulomb_friction=±150%", &p).unwrap_err();
        assert!(e.to_string().contains("coulomb_friction"), "{e}");
    }

    #[test]
    fn points_span_masses_directions_and_corners_and_one_point_is_the_run_itself() {
        let p = Problem::default();
        let u = vec![
            Uncertain::parse("bulk_modulus=±15%", &p).unwrap(),
            Uncertain::parse("coulomb_friction=±30%", &p).unwrap(),
        ];
        let env = Envelope::new(
            &p,
            Masses::List {
                masses_kg: vec![17.0, 57.0],
            },
            &[Direction::Extend, Direction::Retract],
            u,
        )
        .unwrap();
        // 2 masses x 2 directions x (nominal + 4 corners).
        assert_eq!(env.len(), 20);
        assert_eq!(env.problem(19).direction, Direction::Retract);
        assert_eq!(env.problem(19).params.mass, 57.0);
        let d = Design::of(&p);
        let single = Envelope::single(&p);
        assert_eq!(single.evaluate(&d), evaluate(&p, &d));
    }

    #[test]
    fn the_worst_case_takes_each_metric_from_its_worst_point() {
        let p = Problem::default();
        let env = Envelope::new(
            &p,
            Masses::List {
                masses_kg: vec![17.0, 57.0],
            },
            &[Direction::Extend, Direction::Retract],
            Vec::new(),
        )
        .unwrap();
        let d = Design::of(&p);
        let each = env.evaluate_points(&d);
        let w = worst_case(&env, &d, &each).metrics().unwrap();
        let ms: Vec<Metrics> = each.iter().map(|e| e.metrics().unwrap()).collect();
        let max = |f: fn(&Metrics) -> f64| ms.iter().map(f).fold(f64::MIN, f64::max);
        assert_eq!(w.braking_time_s, max(|m| m.braking_time_s));
        assert_eq!(w.peak_pressure_pa, max(|m| m.peak_pressure_pa));
        assert_eq!(w.rating_pressure_pa, max(|m| m.rating_pressure_pa));
        // The slowest extension (points 0 and 2 extend).
        let v = ms[0]
            .steady_speed_m_s
            .abs()
            .min(ms[2].steady_speed_m_s.abs());
        assert_eq!(w.steady_speed_m_s, v);
        assert!(
            w.stroke_margin_m
                <= ms
                    .iter()
                    .map(|m| m.stroke_margin_m)
                    .fold(f64::MAX, f64::min)
        );
    }
}
