//! The search: settings, the answer, and the pipeline of [`optimize`]: baseline, requirements,
//! warm start, global sample, local phase (each phase an argmin solver run by its `Executor`
//! over the cached evaluator, observed by [`super::observe::Forward`]), frontier.

use super::constraints::Constraints;
use super::evaluator::{Evaluator, SIMULATIONS};
use super::global::{candidates, Candidate};
use super::infill::{Infill, Region};
use super::local::TrustRegion;
use super::observe::{forwarding, Forward};
use super::state::SearchState;
use super::subspace::Subspace;
use super::{
    baseline, baseline_speed_requirement, baseline_with, default_stroke_margin, evaluate,
    BaselineOutcome, Design, DesignSpace, Evaluation, Limits, Var, FAILED_RUN_VIOLATION,
};
use crate::numerics::foreign::ForeignError;
use crate::numerics::kriging::Hyper;
use crate::problem::{InputError, Problem};
use crate::progress::{Observer, Phase};
use crate::simulate::SimError;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};
use argmin::core::observers::ObserverMode;
use argmin::core::{Executor, Solver, State, TerminationStatus};

/// What to optimise.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Minimise braking time subject to peak ≤ pmax and speed ≥ required.
    BrakingTime,
    /// Maximise steady speed subject to peak ≤ pmax and braking time ≤ tmax.
    Speed,
    /// Minimise the settling time (into the settle band around the rest position) subject to
    /// peak ≤ pmax and speed ≥ required, as the braking time is.
    SettlingTime,
}

impl Objective {
    /// The objective's name, as `--objective` takes it.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::BrakingTime => "braking-time",
            Self::Speed => "speed",
            Self::SettlingTime => "settling-time",
        }
    }

    /// The time the objective minimises, s (the braking time for the speed objective, whose
    /// limit it is).
    pub(crate) fn time_of(self, m: &crate::metrics::Metrics) -> f64 {
        match self {
            Self::SettlingTime => m.settling_time_s,
            _ => m.braking_time_s,
        }
    }

    /// The time's name in words: `braking time`, `settling time`.
    pub(crate) fn time_name(self) -> &'static str {
        match self {
            Self::SettlingTime => "settling time",
            _ => "braking time",
        }
    }
}

/// Optimizer settings. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Peak-pressure limit, Pa (required).
    pub pmax_pa: f64,
    /// Required steady speed, m/s [baseline's speed].
    pub speed_m_s: Option<f64>,
    /// Highest steady speed allowed, m/s (default: none): with `speed_m_s`, a speed band the answer
    /// stays inside (for a test scenario whose stroke, not its hydraulics, would set the speed).
    pub max_speed_m_s: Option<f64>,
    /// Braking-time limit for the speed objective, s [baseline's braking time].
    pub tmax_s: Option<f64>,
    /// What the search optimises: `braking-time`, `speed` or `settling-time`.
    pub objective: Objective,
    /// Smallest distance the rod may come to either end of the stroke, m
    /// [[`super::DEFAULT_STROKE_MARGIN_FRACTION`] of the stroke].
    pub stroke_margin_m: Option<f64>,
    /// Free variables with bounds [all four, default bounds].
    pub space: DesignSpace,
    /// Seed of the space-filling sample \[1\].
    pub seed: u64,
    /// Points of the global phase's first sample per free variable, per space \[2\] (at least
    /// 2·dim + 1; 1..=10000).
    pub samples_per_var: usize,
    /// Simulations the global phase places by its kriging models after the first sample, per
    /// free variable, per space \[4\] (0..=10000).
    pub infill_per_var: usize,
    /// Starting points of the local phase taken from the global phase, besides the baseline
    /// \[3\]: its best runs that beat every local answer of their basin so far.
    pub local_starts: usize,
    /// First trust-region radius of the local phase, in the unit cube (∞-norm) [0.2].
    pub initial_radius: f64,
    /// The local phase stops when its radius falls below this, in the unit cube [1e-3].
    pub min_step: f64,
    /// Iterations of one local search at most \[200\].
    pub max_local_iterations: usize,
    /// Required speeds of the frontier, as fractions of the required speed [0.5 … 1.0].
    pub frontier_fractions: Vec<f64>,
    /// Designs the user gave as start points (a value given for a free variable) \[none\]: they
    /// join the global sample, so the local phase starts from them when they rank among the best.
    pub starts: Vec<Design>,
    /// The design the local phase refines first instead of the baseline \[none: the
    /// baseline\]: a later round of the envelope's outer approximation gives its last answer,
    /// which sits near the answer of the grown set of points (module `robust::search`).
    pub warm_start: Option<Design>,
}

impl Settings {
    /// Defaults for a pressure limit.
    pub fn new(pmax_pa: f64) -> Self {
        Self {
            pmax_pa,
            speed_m_s: None,
            max_speed_m_s: None,
            tmax_s: None,
            stroke_margin_m: None,
            objective: Objective::BrakingTime,
            space: DesignSpace {
                vars: Var::DEFAULT_FREE
                    .iter()
                    .map(|&v| (v, v.default_bounds().0, v.default_bounds().1))
                    .collect(),
            },
            seed: 1,
            samples_per_var: 2,
            infill_per_var: 4,
            local_starts: 3,
            initial_radius: 0.2,
            min_step: 1e-3,
            max_local_iterations: 200,
            frontier_fractions: vec![0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
            starts: Vec::new(),
            warm_start: None,
        }
    }
}

/// A field of [`Settings`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SettingsField {
    /// The pressure limit `pmax`.
    Pmax,
    /// The required speed.
    Speed,
    /// The braking-time limit `tmax`.
    Tmax,
    /// The stroke margin.
    StrokeMargin,
    /// The free variables (`space.vars`).
    Free,
    /// The bounds of one free variable.
    Bounds(Var),
    /// Space-filling samples per free variable.
    SamplesPerVar,
    /// Infill points per free variable.
    InfillPerVar,
    /// Iterations of the local search.
    MaxLocalIterations,
    /// The local search's initial radius.
    InitialRadius,
    /// The local search's smallest step.
    MinStep,
    /// The required speeds of the frontier, as fractions.
    FrontierFractions,
}

impl SettingsField {
    /// The field as a message names it: the limits and the free variables by the setting a
    /// user gives (`pmax`, `free`), the search's own tuning as `Settings::field`.
    pub(crate) fn describe(self, s: &dyn Spelling) -> String {
        let setting = |name| s.spell(Setting::Name(name));
        match self {
            Self::Pmax => setting("pmax"),
            Self::Speed => setting("speed"),
            Self::Tmax => setting("tmax"),
            Self::StrokeMargin => setting("stroke_margin"),
            Self::Free => setting("free"),
            Self::Bounds(v) => format!("bounds of {}", v.name()),
            Self::SamplesPerVar => "Settings::samples_per_var".into(),
            Self::InfillPerVar => "Settings::infill_per_var".into(),
            Self::MaxLocalIterations => "Settings::max_local_iterations".into(),
            Self::InitialRadius => "Settings::initial_radius".into(),
            Self::MinStep => "Settings::min_step".into(),
            Self::FrontierFractions => "Settings::frontier_fractions".into(),
        }
    }
}

/// A field of [`Settings`] outside its allowed range.
#[derive(Debug, Clone, PartialEq)]
pub struct SettingsError {
    /// The setting at fault.
    pub field: SettingsField,
    /// The value, formatted with its unit.
    pub value: String,
    /// The allowed range, in words.
    pub range: &'static str,
}

impl Describe for SettingsError {
    fn describe(&self, s: &dyn Spelling) -> String {
        format!(
            "{} = {} is out of range: allowed {}",
            self.field.describe(s),
            self.value,
            self.range
        )
    }
}

impl std::fmt::Display for SettingsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe(&Plain))
    }
}

impl std::error::Error for SettingsError {}

/// Why an optimisation could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimizeError {
    /// The base problem is invalid.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A setting is outside its range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// A simulation failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A phase's solver failed: argmin's error, kept as the source.
    #[error("optimizer: {0}")]
    Solver(#[source] ForeignError),
    /// The search ended without evaluating a single design (an empty budget).
    #[error("optimizer: the search evaluated nothing")]
    NothingEvaluated,
}

impl OptimizeError {
    /// True when the input is at fault (a bad problem or setting), not a run.
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Self::Input(_) | Self::Settings(_) | Self::Sim(SimError::Input(_))
        )
    }
}

impl Describe for OptimizeError {
    fn describe(&self, s: &dyn Spelling) -> String {
        match self {
            Self::Settings(e) => e.describe(s),
            other => other.to_string(),
        }
    }
}

impl Settings {
    /// Check every field against its allowed range; [`optimize`] calls it first.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let check = |field: SettingsField, value: String, ok: bool, range: &'static str| {
            if ok {
                Ok(())
            } else {
                Err(SettingsError {
                    field,
                    value,
                    range,
                })
            }
        };
        use SettingsField as F;
        let q = format_quantity;
        let pos = |x: f64| x > 0.0 && x.is_finite();
        check(
            F::Pmax,
            q(self.pmax_pa, Dim::Pressure),
            pos(self.pmax_pa),
            "> 0 Pa",
        )?;
        if let Some(v) = self.speed_m_s {
            check(F::Speed, q(v, Dim::Velocity), pos(v), "> 0 m/s")?;
        }
        if let Some(hi) = self.max_speed_m_s {
            let lo = self.speed_m_s.unwrap_or(0.0);
            let band = format!("{}..{}", q(lo, Dim::Velocity), q(hi, Dim::Velocity));
            let range = "a band MIN..MAX with 0 < MIN < MAX";
            check(F::Speed, band, pos(hi) && hi > lo, range)?;
        }
        if let Some(t) = self.tmax_s {
            check(F::Tmax, q(t, Dim::Time), pos(t), "> 0 s")?;
        }
        if let Some(m) = self.stroke_margin_m {
            let ok = m >= 0.0 && m.is_finite();
            check(F::StrokeMargin, q(m, Dim::Length), ok, ">= 0 m")?;
        }
        let (n, one) = (self.space.vars.len(), "at least one design variable");
        check(F::Free, n.to_string(), n > 0, one)?;
        for &(v, lo, hi) in &self.space.vars {
            let ok = lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi;
            let ok = ok && (lo > 0.0 || !v.log_scale());
            let range = "0 <= min < max (min > 0 for a throttle area)";
            check(F::Bounds(v), format!("{lo}..{hi}"), ok, range)?;
        }
        let count = |field, n: usize| check(field, n.to_string(), n >= 1, ">= 1");
        let n = self.samples_per_var;
        // The cap keeps `n · dim` and the sample's memory sane (5·10⁴ runs at most).
        let ok = (1..=10_000).contains(&n);
        check(F::SamplesPerVar, n.to_string(), ok, "1..=10000")?;
        let n = self.infill_per_var;
        check(F::InfillPerVar, n.to_string(), n <= 10_000, "0..=10000")?;
        count(F::MaxLocalIterations, self.max_local_iterations)?;
        let r = self.initial_radius;
        check(
            F::InitialRadius,
            r.to_string(),
            r > 0.0 && r <= 0.5,
            "0 < value <= 0.5",
        )?;
        let m = self.min_step;
        check(
            F::MinStep,
            m.to_string(),
            m > 0.0 && m <= r,
            "0 < value <= initial_radius",
        )?;
        for &f in &self.frontier_fractions {
            check(
                F::FrontierFractions,
                f.to_string(),
                f > 0.0 && f <= 1.0,
                "0 < value <= 1",
            )?;
        }
        Ok(())
    }
}

/// One frontier point: the least braking time found at a required speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrontierPoint {
    /// The row's speed requirement, m/s.
    pub required_speed_m_s: f64,
    /// Its braking time (`None`: no design meets the row), s.
    pub braking_time_s: Option<f64>,
    /// Its design (`None`: no design meets the row).
    pub design: Option<Design>,
    /// Its braking peak (`None`: no design meets the row), Pa.
    pub peak_pressure_pa: Option<f64>,
    /// The row design's steady speed (`None`: no design meets the row), m/s.
    pub steady_speed_m_s: Option<f64>,
    /// The recommended design is this row's (a plot marks it).
    pub recommended: bool,
    /// This row's design is the one of the row at this faster requirement (m/s): no faster
    /// design was found even when searched for at this row's speed.
    pub same_design_as_m_s: Option<f64>,
    /// The row was searched for at its own required speed (not only among the designs the main
    /// search evaluated); its design may still be a faster row's (`same_design_as_m_s`) when
    /// that one brakes sooner.
    pub searched: bool,
    /// The checked point (an index into [`super::robust::RobustResult::envelope`]'s points)
    /// where the row's design brakes latest, and the one where its pressure peaks highest (at
    /// one design point, that point; `None` without a design).
    /// The JSON states the points themselves (`braking_time_at`, `peak_pressure_at`).
    #[serde(skip)]
    pub worst_at: Option<(usize, usize)>,
}

/// The answer.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimizeResult {
    /// Whether the answer meets every limit.
    pub feasible: bool,
    /// The speed the answer must reach: the baseline's highest under pmax and the stroke margin, or `--speed`, m/s.
    pub required_speed_m_s: f64,
    /// The braking-time limit (`--tmax`; `None`: none), s.
    pub tmax_s: Option<f64>,
    /// Best design (the closest one by constraint violation when infeasible).
    pub best: Evaluation,
    /// Normalised constraint violation of `best` (0 when feasible).
    pub violation: f64,
    /// The instant-spool baseline (`None`: none meets the limits).
    pub baseline: Option<Evaluation>,
    /// The least braking time found at each required speed.
    pub frontier: Vec<FrontierPoint>,
    /// Simulations run (cache hits not counted).
    pub evaluations: usize,
    /// The search's solver runs in order (warm start, global sample, local starts), with
    /// argmin's termination status; empty when nothing was searched.
    pub phases: Vec<PhaseRun>,
    /// The limits `best` was judged against (pmax, the stroke margin, and the required speed or
    /// the braking-time limit): the violated and the active ones are read off them.
    pub limits: Limits,
    /// The best feasible local answer of each other basin of the landscape, best first: local
    /// searches that ended at a steady speed apart from `best`'s (and from each other's) by more
    /// than the factor [`BASIN_SPEED_RATIO`]. Empty when every local search ended in `best`'s
    /// basin, or nothing was searched.
    pub alternatives: Vec<Evaluation>,
    /// The global phase's kriging hyperparameters per searched subspace (the objective's, then
    /// each limit's; `None` where it fitted none): the frontier's row searches start from them
    /// ([`search_at_speed`]) instead of fitting their own.
    pub(crate) hyperparameters: Vec<Option<Vec<Hyper>>>,
}

/// Two designs whose steady speeds differ by more than this factor lie in different basins of
/// the braking-time landscape. Under realistic physics the landscape has one basin near the
/// required speed and one near twice it (set by the stroke margin): a factor of 1.25 keeps the
/// two apart and merges the spread of local answers within one basin (a few per cent).
pub const BASIN_SPEED_RATIO: f64 = 1.25;

/// A local search that does not lead (its start is worse than the best design so far) stops at
/// this trust-region radius (unit cube): it explores its basin for the alternatives, which say
/// what the basin costs to a per cent or so, and the last halvings of the radius below it buy
/// fractions of that for tens of simulations.
pub(crate) const ALTERNATIVE_MIN_STEP: f64 = 1e-2;

/// A frontier row's search: simulations per free variable, placed by constrained expected
/// improvement (module `infill`) in a box around the row's start. Three per variable find the
/// rows of the headline and of the guide's envelope run within 0.4 % of a trust region's that
/// spends 8–13 simulations a row, or faster, and some rows of other runs up to 5 % slower
/// (docs/numerics.md, "The frontier's rows").
pub(crate) const ROW_SIMULATIONS_PER_VAR: usize = 3;

/// The half-width of that box, unit cube: a row's answer lies this near the faster row's (its
/// opening scales with the speed, its response time moves a few ms).
pub(crate) const ROW_RADIUS: f64 = 0.3;

/// Local starts taken from the global sample besides its best ones: the best feasible sample
/// point of each speed band not yet started from, so that each basin gets a local search.
const BASIN_STARTS: usize = 2;

/// The steady speed of an evaluation, m/s (`None` for a failed run).
fn speed_of(e: &Evaluation) -> Option<f64> {
    e.metrics().map(|m| m.steady_speed_m_s.abs())
}

/// True when `a` and `b` lie in different basins by their steady speeds
/// ([`BASIN_SPEED_RATIO`]); false when either run failed.
pub fn other_basin(a: &Evaluation, b: &Evaluation) -> bool {
    match (speed_of(a), speed_of(b)) {
        (Some(x), Some(y)) if x > 0.0 && y > 0.0 => (x / y).ln().abs() > BASIN_SPEED_RATIO.ln(),
        _ => false,
    }
}

/// The best feasible design of each basin among `answers` other than `best`'s, best first by
/// `better` (a strict order: true when its first argument is better).
pub fn alternatives_of(
    best: &Evaluation,
    answers: &[Evaluation],
    feasible: impl Fn(&Evaluation) -> bool,
    better: impl Fn(&Evaluation, &Evaluation) -> bool,
) -> Vec<Evaluation> {
    let mut ranked: Vec<&Evaluation> = answers.iter().filter(|e| feasible(e)).collect();
    ranked.sort_by(|a, b| {
        if better(a, b) {
            std::cmp::Ordering::Less
        } else if better(b, a) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    let mut out: Vec<Evaluation> = Vec::new();
    for e in ranked {
        if other_basin(e, best) && out.iter().all(|o| other_basin(e, o)) {
            out.push(e.clone());
        }
    }
    out
}

/// One run of a phase's argmin solver: what argmin's state says at its end.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseRun {
    /// The search phase.
    pub phase: Phase,
    /// The solver's name (argmin's `Solver::name`).
    pub solver: String,
    /// Iterations run.
    pub iterations: u64,
    /// Simulations this run ran (cache misses).
    pub simulations: u64,
    /// Why it stopped (argmin's termination status).
    pub termination: TerminationStatus,
    /// The phase's best design.
    pub best: Option<Design>,
}

/// What the search is asked for, once the baseline is known: the required speed, the
/// braking-time limit and the stroke margin, and the constrained problem they make.
struct Requirements {
    v_req: f64,
    tmax: f64,
    stroke_margin: f64,
    prob: Constraints,
}

impl Requirements {
    /// The settings' limits, the baseline's speed and braking time where none is given.
    fn of(base: &Problem, s: &Settings, baseline: Option<&Evaluation>) -> Self {
        let base_metrics = baseline.and_then(Evaluation::metrics);
        let v_req = s
            .speed_m_s
            .or(base_metrics.map(|m| baseline_speed_requirement(m.steady_speed_m_s.abs())))
            .unwrap_or(0.0);
        let tmax = s
            .tmax_s
            .or(base_metrics.map(|m| m.braking_time_s))
            .unwrap_or(f64::INFINITY);
        let stroke_margin = stroke_margin_of(base, s);
        let prob = Constraints::new(
            s.objective,
            s.pmax_pa,
            v_req.max(1e-9),
            tmax,
            stroke_margin,
            s.max_speed_m_s,
        );
        Self {
            v_req,
            tmax,
            stroke_margin,
            prob,
        }
    }
}

/// The stroke margin required: the settings' or the default one, m.
fn stroke_margin_of(base: &Problem, s: &Settings) -> f64 {
    s.stroke_margin_m
        .unwrap_or(default_stroke_margin(base))
        .max(1e-9)
}

/// The search's phases over one evaluator: each runs an argmin solver through its `Executor`,
/// observed by a [`Forward`].
struct Search<'a> {
    ev: &'a Evaluator<'a>,
    prob: &'a Constraints,
    subspaces: &'a [Subspace],
    settings: &'a Settings,
    forward: Forward,
    /// The best design so far by the feasibility rules.
    best: Option<Evaluation>,
    /// The answer of each local search.
    answers: Vec<Evaluation>,
    runs: Vec<PhaseRun>,
}

impl Search<'_> {
    /// Run `solver` from `state`, record the run, and keep its best design.
    fn run<S>(&mut self, phase: Phase, solver: S, state: SearchState) -> Result<S, OptimizeError>
    where
        S: for<'e> Solver<&'e Evaluator<'e>, SearchState>,
    {
        let res = Executor::new(self.ev, solver)
            .configure(|_| state)
            .add_observer(self.forward.phase(phase), ObserverMode::Always)
            .run()
            .map_err(|e| OptimizeError::Solver(ForeignError::new(phase.name(), e)))?;
        let st = res.state();
        self.runs.push(PhaseRun {
            phase,
            solver: res.solver().name().to_string(),
            iterations: st.get_iter(),
            simulations: st.get_func_counts().get(SIMULATIONS).copied().unwrap_or(0),
            termination: st.get_termination_status().clone(),
            best: st.centre.as_ref().map(|e| e.design),
        });
        if let Some(e) = &st.centre {
            self.keep(e);
            if phase == Phase::Local {
                self.answers.push(e.clone());
            }
        }
        Ok(res.solver)
    }

    fn keep(&mut self, e: &Evaluation) {
        let better = self
            .best
            .as_ref()
            .is_none_or(|b| self.prob.score(e).better(&self.prob.score(b)));
        if better {
            self.best = Some(e.clone());
        }
    }

    /// The local phase from `u0` (evaluated as `start`) in subspace `si`.
    fn local(&mut self, si: usize, u0: Vec<f64>, start: Evaluation) -> Result<(), OptimizeError> {
        self.local_to(si, u0, start, self.settings.min_step)
    }

    /// [`Self::local`] down to the radius `min_step`.
    fn local_to(
        &mut self,
        si: usize,
        u0: Vec<f64>,
        start: Evaluation,
        min_step: f64,
    ) -> Result<(), OptimizeError> {
        let s = self.settings;
        let solver = TrustRegion::new(self.prob, &self.subspaces[si], min_step)
            .merging(self.answers.clone());
        let score = self.prob.score(&start);
        let state = SearchState::new()
            .centre(u0, start, score)
            .radius(s.initial_radius)
            .max_iters(s.max_local_iterations as u64);
        self.run(Phase::Local, solver, state).map(drop)
    }

    /// Warm start: the baseline is feasible and sits on the active limits (peak at pmax, speed
    /// at v_req), so refining it first gives a good design in a few simulations; the global
    /// phase then guards against a better basin elsewhere. It is refined in the space without
    /// throttles (the last one), when the baseline lies in it. A design given as
    /// [`Settings::warm_start`] is refined instead, in the first space that holds it (on the
    /// guide's envelope run the second round's trust region takes 23 runs from the first
    /// round's answer, 52 from the baseline). The subspace it ran in.
    fn warm_start(
        &mut self,
        baseline: Option<&Evaluation>,
    ) -> Result<Option<usize>, OptimizeError> {
        if let Some(d) = self.settings.warm_start {
            let held = (0..self.subspaces.len())
                .find_map(|si| self.subspaces[si].coords(&d).map(|u| (si, u)));
            if let Some((si, u0)) = held {
                let mut batch = self.ev.batch(&[d]);
                self.forward.finished(&batch.fresh);
                self.local(si, u0, batch.evaluations.remove(0))?;
                return Ok(Some(si));
            }
        }
        let warm = self.subspaces.len() - 1;
        let Some(b) = baseline else { return Ok(None) };
        let Some(u0) = self.subspaces[warm].coords(&b.design) else {
            return Ok(None);
        };
        self.local(warm, u0, b.clone())?;
        Ok(Some(warm))
    }

    /// The global phase (a small sample, then infill by the kriging models), then the local
    /// phase from its best runs that beat every local answer of their basin so far (at most
    /// `local_starts`) and from the best feasible run of each speed band no start or answer
    /// covers yet. Each local search knows the answers before it and stops on entering one's
    /// band without beating it (`local::MERGED`). Returns the global phase's kriging
    /// hyperparameters per subspace ([`OptimizeResult::hyperparameters`]).
    fn global_then_local(
        &mut self,
        baseline: Option<&Evaluation>,
        warm: Option<usize>,
    ) -> Result<Vec<Option<Vec<Hyper>>>, OptimizeError> {
        let s = self.settings;
        let mut candidates = candidates(self.subspaces, s.seed, s.samples_per_var, baseline, warm);
        // The user's start points, in the first space that holds them.
        candidates.extend(s.starts.iter().filter_map(|d| {
            (0..self.subspaces.len()).find_map(|si| self.subspaces[si].coords(d).map(|u| (si, u)))
        }));
        let infill = Infill::new(
            self.prob,
            self.subspaces,
            candidates,
            s.infill_per_var,
            s.seed,
        );
        let infill = self.run(Phase::Global, infill, SearchState::new())?;
        let hyper = (0..self.subspaces.len())
            .map(|si| infill.hyperparameters(si))
            .collect();
        // One start per speed band (basin), its best run, and only where it beats every local
        // answer of that band so far: a run worse than an answer there would end in it.
        let prob = self.prob;
        let mut starts: Vec<(Candidate, Evaluation)> = Vec::new();
        let mut covered: Vec<&Evaluation> = Vec::new();
        for (c, e) in infill.ranked() {
            if starts.len() >= s.local_starts + BASIN_STARTS || prob.score(e).violation > 0.0 {
                break;
            }
            if covered.iter().any(|o| !other_basin(e, o)) {
                continue;
            }
            covered.push(e);
            let improves = self
                .answers
                .iter()
                .filter(|a| !other_basin(e, a))
                .all(|a| prob.score(e).better(&prob.score(a)));
            if improves {
                starts.push((c.clone(), e.clone()));
            }
        }
        // A start that beats the best design so far may give the answer: searched to the full
        // precision; one that does not explores its basin for the alternatives, to the
        // frontier's coarser radius.
        for ((si, u0), e) in starts {
            let leads = self
                .best
                .as_ref()
                .is_none_or(|b| prob.score(&e).better(&prob.score(b)));
            let min_step = if leads {
                s.min_step
            } else {
                s.min_step.max(ALTERNATIVE_MIN_STEP).min(s.initial_radius)
            };
            self.local_to(si, u0, e, min_step)?;
        }
        Ok(hyper)
    }
}

/// The frontier from every evaluated design of the searched subspaces (not the bisection's runs
/// outside them): the least braking time at each required speed `fraction · v_req`.
fn frontier(
    ev: &Evaluator<'_>,
    subspaces: &[Subspace],
    s: &Settings,
    req: &Requirements,
) -> Vec<FrontierPoint> {
    let all = ev.all();
    let in_space: Vec<&Evaluation> = all
        .iter()
        .filter(|e| subspaces.iter().any(|sub| sub.coords(&e.design).is_some()))
        .collect();
    s.frontier_fractions
        .iter()
        .map(|&frac| {
            let level = frac * req.v_req;
            let at_level = Constraints::new(
                Objective::BrakingTime,
                s.pmax_pa,
                level.max(1e-9),
                f64::INFINITY,
                req.stroke_margin,
                s.max_speed_m_s,
            );
            let pick = in_space
                .iter()
                .filter(|e| at_level.score(e).violation == 0.0)
                .filter_map(|e| e.metrics().map(|m| (e, m)))
                .min_by(|a, b| a.1.braking_time_s.total_cmp(&b.1.braking_time_s));
            FrontierPoint {
                required_speed_m_s: level,
                braking_time_s: pick.map(|p| p.1.braking_time_s),
                design: pick.map(|p| p.0.design),
                peak_pressure_pa: pick.map(|p| p.1.peak_pressure_pa),
                steady_speed_m_s: pick.map(|p| p.1.steady_speed_m_s),
                recommended: false,
                same_design_as_m_s: None,
                searched: false,
                worst_at: None,
            }
        })
        .collect()
}

/// The frontier rows' kriging hyperparameters per subspace, carried from one row's search to
/// the next ([`search_at_speed`]): the main search's at first
/// ([`OptimizeResult::hyperparameters`]), fitted again by maximum likelihood from them at the
/// first row searched in a subspace (the rows' data hold the local phase's runs too, which the
/// global phase's fit never saw), then kept. A row's limits differ from another's by an affine
/// map of the speed limit, which leaves the length scales as they are.
#[derive(Debug, Clone, Default)]
pub(crate) struct RowModels {
    hyper: Vec<Option<Vec<Hyper>>>,
    fitted: Vec<bool>,
}

impl RowModels {
    /// The main search's hyperparameters, not yet fitted to the rows' data.
    pub(crate) fn of(r: &OptimizeResult) -> Self {
        Self {
            fitted: vec![false; r.hyperparameters.len()],
            hyper: r.hyperparameters.clone(),
        }
    }

    fn resize(&mut self, n: usize) {
        let n = n.max(self.hyper.len());
        self.hyper.resize(n, None);
        self.fitted.resize(n, false);
    }
}

/// The least braking time at a required speed `level`: from `start` (feasible at that level),
/// [`ROW_SIMULATIONS_PER_VAR`] simulations per free variable placed by the global phase's
/// acquisition (module `infill`) in a box of half-width [`ROW_RADIUS`] around it, with the
/// designs evaluated so far (`known`) as the models' first data. For the frontier's rows below
/// the top: the best feasible design found, `start` when nothing beats it (`None` when `start`
/// lies in no searched subspace). The caller's `simulate` counts the runs. `models` carries the models' hyperparameters from row to row ([`RowModels`]).
pub(crate) fn search_at_speed(
    base: &Problem,
    s: &Settings,
    simulate: &(dyn Fn(&Design) -> Evaluation + Sync),
    known: &[Evaluation],
    start: &Evaluation,
    level: f64,
    models: &mut RowModels,
) -> Result<Option<Evaluation>, OptimizeError> {
    let prob = Constraints::new(
        Objective::BrakingTime,
        s.pmax_pa,
        level.max(1e-9),
        f64::INFINITY,
        stroke_margin_of(base, s),
        s.max_speed_m_s,
    );
    let subspaces = Subspace::of(&s.space, Design::of(base));
    let Some((si, u0)) =
        (0..subspaces.len()).find_map(|i| subspaces[i].coords(&start.design).map(|u| (i, u)))
    else {
        return Ok(None);
    };
    let ev = Evaluator::new(simulate, known, 0);
    let best = forwarding(&mut (), Phase::Local, |forward| {
        let mut search = Search {
            ev: &ev,
            prob: &prob,
            subspaces: &subspaces,
            settings: s,
            forward,
            best: None,
            runs: Vec::new(),
            answers: Vec::new(),
        };
        search.keep(start);
        models.resize(subspaces.len());
        let region = Region {
            centre: row_centre(&s.space, &subspaces[si], start, level).unwrap_or(u0),
            radius: ROW_RADIUS,
        };
        let row = Infill::new(
            &prob,
            &subspaces[si..=si],
            Vec::new(),
            ROW_SIMULATIONS_PER_VAR,
            s.seed,
        )
        .within(region, models.hyper[si].clone(), models.fitted[si]);
        let row = search.run(Phase::Local, row, SearchState::new())?;
        models.hyper[si] = row.hyperparameters(0).or(models.hyper[si].take());
        models.fitted[si] = true;
        Ok::<_, OptimizeError>(search.best)
    })?;
    Ok(best.filter(|e| prob.score(e).violation == 0.0))
}

/// The centre of a row's box (unit cube of `sub`): `start`'s design with its opening scaled by
/// the row's required speed `level` over the start's steady speed, within the opening's bounds.
/// The opening meters the flow, so a row's answer opens about in proportion to its speed (the
/// headline's rows: 0.202 mm at 0.5074 m/s, 0.4199 mm at 1.0148 m/s), where the start is the
/// faster row's design. `None` when the start has no run or the scaled design leaves `sub`.
fn row_centre(
    space: &DesignSpace,
    sub: &Subspace,
    start: &Evaluation,
    level: f64,
) -> Option<Vec<f64>> {
    let speed = start.metrics()?.steady_speed_m_s.abs();
    let (_, lo, hi) = *space.vars.iter().find(|v| v.0 == Var::Opening)?;
    let mut d = start.design;
    d.set(Var::Opening, (d.opening_m * level / speed).clamp(lo, hi));
    sub.coords(&d)
}

/// Without a baseline opening that keeps the limit, and without an explicit speed (or braking
/// time) to design for, there is nothing to search: the closest baseline design and its
/// violation.
fn without_requirement(
    s: &Settings,
    stroke_margin: f64,
    base_out: &BaselineOutcome,
) -> Option<OptimizeResult> {
    let BaselineOutcome::Infeasible(closest) = base_out else {
        return None;
    };
    let needs_baseline = match s.objective {
        Objective::BrakingTime | Objective::SettlingTime => s.speed_m_s.is_none(),
        Objective::Speed => s.tmax_s.is_none(),
    };
    if !needs_baseline {
        return None;
    }
    let limits = Limits {
        pmax_pa: s.pmax_pa,
        stroke_margin_m: Some(stroke_margin),
        min_speed_m_s: None,
        max_braking_time_s: None,
        max_speed_m_s: None,
    };
    let violation = limits.violation(closest);
    Some(OptimizeResult {
        limits,
        feasible: false,
        required_speed_m_s: 0.0,
        tmax_s: None,
        best: closest.clone(),
        violation,
        baseline: None,
        frontier: Vec::new(),
        evaluations: 1,
        phases: Vec::new(),
        alternatives: Vec::new(),
        hyperparameters: Vec::new(),
    })
}

/// Run the whole optimisation, as a pipeline of named steps: check the inputs, the baseline
/// bisection, the requirements it sets, the warm start from it, the global sample and the local
/// phase from its best points (each phase an argmin solver), the frontier.
///
/// The observer sees the phases ([`Phase::Baseline`], [`Phase::Local`], [`Phase::Global`]) with
/// the simulations so far, and each new simulation of the search (cache misses) in evaluation
/// order after its batch finished, numbered after the baseline bisection's as
/// [`OptimizeResult::evaluations`] counts them (for the benchmarks). It is told from
/// a scoped thread (module `observe`), hence `Send`.
pub fn optimize<O: Observer<Evaluation> + Send>(
    base: &Problem,
    s: &Settings,
    observer: &mut O,
) -> Result<OptimizeResult, OptimizeError> {
    let simulate = |d: &Design| evaluate(base, d);
    optimize_with(base, s, &simulate, observer)
}

/// [`optimize`] through any evaluation of a design: `simulate` maps a design to its evaluation
/// (one scenario of `base`, or the worst case over an operating envelope, see
/// [`super::envelope`]); the baseline and the search see nothing else.
pub fn optimize_with<O: Observer<Evaluation> + Send>(
    base: &Problem,
    s: &Settings,
    simulate: &(dyn Fn(&Design) -> Evaluation + Sync),
    observer: &mut O,
) -> Result<OptimizeResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    observer.progress(Phase::Baseline, 0, None);
    let stroke_margin = stroke_margin_of(base, s);
    let base_out = baseline_with(simulate, s.pmax_pa, stroke_margin, s.space.opening_bounds())?;
    if let Some(r) = without_requirement(s, stroke_margin, &base_out) {
        return Ok(r);
    }
    let (baseline_eval, trail, counted) = match &base_out {
        BaselineOutcome::Found(b) => (Some(&b.evaluation), &b.trail[..], b.evaluations),
        // The one run at the smallest opening.
        BaselineOutcome::Infeasible(c) => (None, std::slice::from_ref(c), 1),
    };
    let req = Requirements::of(base, s, baseline_eval);
    let subspaces = Subspace::of(&s.space, Design::of(base));
    // The bisection's runs are designs like any other: the local models reuse them (those that
    // lie in a searched subspace, see `Subspace::coords`).
    let ev = Evaluator::new(simulate, trail, counted);
    let (best, phases, answers, hyperparameters) = forwarding(observer, Phase::Local, |forward| {
        let mut search = Search {
            ev: &ev,
            prob: &req.prob,
            subspaces: &subspaces,
            settings: s,
            forward,
            best: None,
            answers: Vec::new(),
            runs: Vec::new(),
        };
        let warm = search.warm_start(baseline_eval)?;
        let hyper = search.global_then_local(baseline_eval, warm)?;
        Ok::<_, OptimizeError>((search.best, search.runs, search.answers, hyper))
    })?;
    // The global phase always evaluates its sample.
    let best = best.ok_or(OptimizeError::NothingEvaluated)?;
    let frontier = frontier(&ev, &subspaces, s, &req);
    let best_score = req.prob.score(&best);
    let feasible = best_score.violation == 0.0;
    let alternatives = alternatives_of(
        &best,
        &answers,
        |e| req.prob.score(e).violation == 0.0,
        |a, b| req.prob.score(a).better(&req.prob.score(b)),
    );
    let best = match (&base_out, feasible) {
        (BaselineOutcome::Infeasible(closest), false)
            if best_score.violation >= FAILED_RUN_VIOLATION =>
        {
            closest.clone()
        }
        _ => best,
    };
    Ok(OptimizeResult {
        feasible,
        required_speed_m_s: req.v_req,
        tmax_s: (s.objective == Objective::Speed).then_some(req.tmax),
        violation: best_score.violation,
        best,
        baseline: baseline_eval.cloned(),
        frontier,
        evaluations: ev.simulations(),
        phases,
        limits: req.prob.limits,
        alternatives,
        hyperparameters,
    })
}

/// The problem's own design as a result, without a search: simulated and compared with the
/// baseline. It is checked against pmax and, only when `s.speed_m_s` is given, a speed (its own
/// speed is the required one otherwise); the stroke margin is not a limit here.
pub fn given_design(base: &Problem, s: &Settings) -> Result<OptimizeResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    let best = evaluate(base, &Design::of(base));
    let bounds = s.space.opening_bounds();
    let (baseline, evaluations) = match baseline(base, s.pmax_pa, bounds)? {
        BaselineOutcome::Found(b) => (Some(b.evaluation), b.evaluations),
        BaselineOutcome::Infeasible(_) => (None, 1),
    };
    Ok(judge_given(s, best, baseline, evaluations + 1))
}

/// The result of a given design `best` without a search: checked against pmax and, only when
/// `s.speed_m_s` is given, a speed (the design's own speed is the required one otherwise); the
/// stroke margin is not a limit here. `evaluations` counts the simulations it took.
pub(crate) fn judge_given(
    s: &Settings,
    best: Evaluation,
    baseline: Option<Evaluation>,
    evaluations: usize,
) -> OptimizeResult {
    let own_speed = best.metrics().map(|m| m.steady_speed_m_s.abs());
    let required = s.speed_m_s.or(own_speed).unwrap_or(0.0);
    let limits = Limits {
        pmax_pa: s.pmax_pa,
        stroke_margin_m: None,
        min_speed_m_s: (required > 0.0).then_some(required),
        max_braking_time_s: None,
        max_speed_m_s: s.max_speed_m_s,
    };
    let violation = limits.violation(&best);
    OptimizeResult {
        limits,
        feasible: violation == 0.0,
        required_speed_m_s: required,
        tmax_s: None,
        best,
        violation,
        baseline,
        frontier: Vec::new(),
        evaluations,
        phases: Vec::new(),
        alternatives: Vec::new(),
        hyperparameters: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::local::tests::{closed_form, closed_form_subspace};

    /// The closed form's speed is 2500 m/s per metre of opening: a row at half the start's
    /// speed is centred at half its opening, its response time where the start's is.
    #[test]
    fn a_rows_box_is_centred_at_the_opening_scaled_to_its_speed() {
        let sub = &closed_form_subspace();
        let space = &sub.space;
        let start = Design {
            opening_m: 0.5e-3,
            response_time_s: 0.03,
            ..sub.fixed
        };
        let run = closed_form(&start);
        let centre = |level: f64| sub.design(&row_centre(space, sub, &run, level).unwrap());
        let half = centre(0.625);
        approx::assert_relative_eq!(half.opening_m, 0.25e-3, max_relative = 1e-12);
        approx::assert_relative_eq!(half.response_time_s, 0.03, max_relative = 1e-12);
        // Far below the start's speed the centre stops at the opening's lower bound.
        approx::assert_relative_eq!(centre(0.01).opening_m, 0.2e-3, max_relative = 1e-12);
        let failed = Evaluation {
            design: start,
            run: Err(SimError::EndOfStroke {
                time_s: 0.1,
                position_m: 1.0,
                end: "rod",
            }),
        };
        assert_eq!(row_centre(space, sub, &failed, 0.5), None);
    }
}
