//! Recommendations safe to build: the optimisation over an operating [`Envelope`],
//! checked with real oil, with its fragility and (optionally) its reliability measured.
//!
//! The search drivers optimise one evaluation per design; here that evaluation is the worst case
//! over a set of envelope points (`crate::optimize::envelope::worst_case`), and the set grows by outer
//! approximation (the cutting-plane method of semi-infinite programming, Blankenship & Falk
//! 1976): search on the *active* points, verify the answer at every point, add the points where
//! it is worst or violates a limit, search again (warm-started from the last answer) until the
//! verification finds nothing new. So the answer meets every limit at every point while the
//! search simulates only the few points that bind (typically the heaviest mass in each
//! direction at one or two corners of the uncertainty box). A mass interval is then scanned
//! between its check points at the worst parameter set of each direction, and a mass worse
//! than the check points joins the envelope (another round).
//!
//! * Baseline (instant spool, no throttles, opening by bisection): the same outer approximation,
//!   so that the worst envelope peak is at pmax and every point keeps the stroke margin; its
//!   slowest extension speed is the required speed, its worst braking time the speed
//!   objective's limit.
//! * Real oil: under paper physics every design point has a peak check with realistic physics
//!   (cavitating oil, entrained air, end stops); a design whose realistic peak exceeds pmax is
//!   infeasible unless the check is waived ([`RobustSettings::realistic_check`]). A round's
//!   answer runs these twins once it holds at every design point, or in the last round: an
//!   answer that breaks a limit at a design point is superseded by the next round's.
//! * Fragility ([`Robustness`]): braking time and peak over the envelope at ±1 % of each free
//!   variable (±0.5 ms of the response time). Among the designs found within
//!   `NEAR_BEST_FRACTION` of the best worst-case braking time, the one with the smallest spread
//!   is recommended.
//! * Reliability ([`Reliability`], with samples): a Monte Carlo check of the recommended design,
//!   uniform over the masses, directions and uncertainty box; the probability that the peak
//!   exceeds pmax with its Wilson 95 % interval, and the braking-time median and 95th percentile.
//!
//! The method, step by step ([`optimize_envelope`]), one submodule a concept: `points` (the
//! envelope's points, the worst case over them and the points that break a limit: the outer
//! approximation's cuts), `search` (the baseline and the search rounds, with the scan of a mass
//! interval), `fragility`, `frontier` (the rows searched at their own speed, the recommended
//! design marked), `verdict` (the violated limits where they are worst, the real-oil
//! check, the worst case), `advice` (the warnings and notes), `result` (the answer's types) and `stats`
//! (the Monte Carlo statistics' interval and quantiles).

mod advice;
mod basins;
mod fragility;
mod frontier;
mod points;
mod result;
mod search;
mod stats;
mod verdict;

pub use advice::{extrapolations, Advice, Level};
pub use basins::{alternatives, BasinAnswer};
pub use fragility::neighbours as fragility_neighbours;
pub use result::{
    Alternative, Coverage, PointViolation, Realistic, Reliability, RobustResult, Robustness,
    Simulations, Worst,
};
pub(super) use stats::quantile;
pub use stats::wilson95;

use crate::optimize::envelope::{Envelope, Memo};
use crate::optimize::montecarlo::{reliability_from, run_samples, SampleOutcome};
use crate::optimize::{
    baseline_speed_requirement, default_stroke_margin, ActiveLimit, BaselineOutcome, Design,
    Evaluation, Objective, OptimizeError, OptimizeResult, Settings,
};
use crate::problem::{Physics, Problem};
use crate::progress::Observer;
use crate::study::shard::Shard;

/// The ranges the paper studied (§5): masses, openings, response times. A design or mass outside
/// them is an extrapolation of the model's validation.
pub const PAPER_MASS_KG: (f64, f64) = (17.0, 57.0);
/// The openings the paper studied, m (see [`PAPER_MASS_KG`]).
pub const PAPER_OPENING_M: (f64, f64) = (0.12e-3, 0.52e-3);
/// The response times the paper studied, s (see [`PAPER_MASS_KG`]).
pub const PAPER_RESPONSE_TIME_S: (f64, f64) = (0.0, 0.050);

/// Designs within this fraction of the best worst-case braking time compete on fragility.
pub(crate) const NEAR_BEST_FRACTION: f64 = 0.01;
/// Relative step of a free design variable in the fragility check.
pub(crate) const FRAGILITY_STEP: f64 = 0.01;
/// Step of the response time in the fragility check, s.
pub(crate) const FRAGILITY_RESPONSE_TIME_STEP_S: f64 = 0.5e-3;
/// The fragility's steps in words, from [`FRAGILITY_STEP`] and
/// [`FRAGILITY_RESPONSE_TIME_STEP_S`]: `("±1 %", "±0.5 ms")`, so that every sentence about the
/// fragility says what the check does.
pub(crate) fn fragility_steps() -> (String, String) {
    (
        format!("±{} %", 100.0 * FRAGILITY_STEP),
        format!(
            "±{}",
            crate::units::format_quantity(FRAGILITY_RESPONSE_TIME_STEP_S, crate::units::Dim::Time)
        ),
    )
}

/// The fragility's neighbourhood in words: `±1 % of each free variable, ±0.5 ms of the response
/// time`.
pub(crate) fn fragility_neighbourhood() -> String {
    let (step, time) = fragility_steps();
    format!("{step} of each free variable, {time} of the response time")
}

/// A braking-time spread above this fraction of the braking time is a fragile answer.
pub(crate) const FRAGILE_SPREAD_FRACTION: f64 = 0.05;
/// Masses scanned per direction between an interval's ends after the search.
pub(crate) const INTERVAL_SCAN_MASSES: usize = 9;

/// Settings of [`optimize_envelope`] beyond the optimizer's. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSettings {
    /// Check the peak with realistic physics at every design point (under paper physics)
    /// [true]; false waives it (`allow_cavitation`), and the answer says so.
    pub realistic_check: bool,
    /// Monte Carlo samples of the recommended design \[0: none\] (at most
    /// `MAX_SAMPLES` in one run).
    pub samples: usize,
    /// Simulate only this shard's samples \[None: all\]: the statistics are then left to the
    /// merge of the shards' parts ([`crate::optimize::montecarlo`]); `reliability` is `None`.
    pub sample_shard: Option<Shard>,
    /// Search rounds of the outer approximation at most \[4\].
    pub max_rounds: usize,
    /// Designs near the best compared by fragility, the best included \[3\].
    pub fragility_candidates: usize,
    /// No search: judge the problem's own design over the envelope (`report --no-optimize`)
    /// [false]. Its limits are pmax and, only when a speed is given, that speed.
    pub given: bool,
}

impl Default for RobustSettings {
    fn default() -> Self {
        Self {
            realistic_check: true,
            samples: 0,
            sample_shard: None,
            max_rounds: 4,
            fragility_candidates: 3,
            given: false,
        }
    }
}

/// What every step reads: the problem and the settings; and the simulations run so far.
struct Ctx<'a> {
    base: &'a Problem,
    s: &'a Settings,
    rs: &'a RobustSettings,
    /// The stroke margin the baseline keeps, m.
    stroke_margin_m: f64,
    /// The envelope's runs (every step simulates through it, once per design and point).
    memo: Memo,
    /// Simulations outside the envelope's points (the Monte Carlo samples, a real-oil check at
    /// a point of its own, the mass scan's probes).
    other_sims: usize,
}

impl Ctx<'_> {
    /// Simulations run so far.
    fn sims(&self) -> usize {
        self.memo.simulations() + self.other_sims
    }
}

/// The envelope as the search grows it: its design points, and the points checked (the design
/// points and, with the real-oil check, their realistic twins).
struct Envelopes {
    design: Envelope,
    check: Envelope,
    realistic_check: bool,
}

impl Envelopes {
    fn new(base: &Problem, env: &Envelope, realistic_check: bool) -> Result<Self, OptimizeError> {
        // A cache of its own: the runs of this optimisation's problem only.
        let design = env.with_fresh_memo();
        let check = Self::checked(base, &design, realistic_check)?;
        Ok(Self {
            design,
            check,
            realistic_check,
        })
    }

    fn checked(
        base: &Problem,
        design: &Envelope,
        realistic_check: bool,
    ) -> Result<Envelope, OptimizeError> {
        Ok(if realistic_check {
            design.with_realistic_check(base)?
        } else {
            design.clone()
        })
    }

    /// A mass joins the design points (and its real-oil twins the checks).
    fn add_mass(&mut self, base: &Problem, mass_kg: f64) -> Result<(), OptimizeError> {
        self.design.add_mass(base, mass_kg)?;
        self.check = Self::checked(base, &self.design, self.realistic_check)?;
        Ok(())
    }
}

impl<'a> Ctx<'a> {
    /// The search's context: its runs in `memo`, the stroke margin the settings give (the
    /// problem's default without one).
    fn new(base: &'a Problem, s: &'a Settings, rs: &'a RobustSettings, memo: Memo) -> Self {
        Ctx {
            base,
            s,
            rs,
            stroke_margin_m: s
                .stroke_margin_m
                .unwrap_or(default_stroke_margin(base))
                .max(1e-9),
            memo,
            other_sims: 0,
        }
    }
}

/// The optimisation over `env` (its design points): see the module docs. The observer sees
/// every round's progress.
pub fn optimize_envelope<O: Observer<Evaluation> + Send>(
    base: &Problem,
    s: &Settings,
    env: &Envelope,
    rs: &RobustSettings,
    observer: &mut O,
) -> Result<RobustResult, OptimizeError> {
    base.validate()?;
    s.validate()?;
    let realistic_check = rs.realistic_check && base.physics == Physics::Paper;
    let mut envs = Envelopes::new(base, env, realistic_check)?;
    let mut ctx = Ctx::new(base, s, rs, envs.design.memo());

    // 1. The baseline over the whole envelope; it sets the limit the search keeps.
    let baseline = search::envelope_baseline(&mut ctx, &envs.design, observer)?;
    // 2. and 3. Rounds of search on the active points, verified on all of them, and the scan of
    // a mass interval.
    let searched = search::search(&mut ctx, &mut envs, round_settings(s, &baseline), observer)?;
    let mut sims = result::Simulations {
        search: ctx.sims(),
        ..Default::default()
    };
    let coverage = coverage(&envs, &searched);
    let mut round = searched.last;
    // 4. The least fragile design, the frontier completed, the alternatives judged again.
    let robustness = refine(&mut ctx, &envs, &searched.active, &mut round, &mut sims)?;
    let search::Round {
        result: mut r,
        points: all,
        ..
    } = round;
    // 5. The answer: the paper-physics worst case, the real-oil check, the verdict.
    let best_design = r.best.design;
    r.best = points::design_worst(&envs.check, &best_design, &all);
    if let BaselineOutcome::Found(b) = &baseline {
        r.baseline = Some(b.evaluation.clone());
    }
    let (violations, realistic) = verdict::verdict(&mut ctx, &envs, &mut r, &all, &best_design)?;
    let worst = (envs.design.len() != 1).then(|| verdict::worst_of(&envs.check, &all));
    let (baseline_points, baseline_worst) = baseline_at_the_points(&envs, &r);
    let duty = duty_checks(&mut ctx, &envs.check, &all, &best_design);
    frontier::mark(&mut r);
    verdict::locate_frontier(&envs, &mut r);
    sims.proof = ctx.sims() - sims.search - sims.fragility - sims.frontier;
    // 6. The Monte Carlo check of the recommended design (with samples).
    let (samples_skipped, samples, reliability) = sampled(&mut ctx, &envs.design, &best_design);
    // 7. What the user should know: the limits the answer sits on, the warnings and notes.
    let (active_limits, warnings, notes) = what_to_know(
        &ctx,
        &envs,
        &r,
        &all,
        (realistic.as_ref(), robustness.as_ref()),
        samples_skipped,
        &duty,
    );
    r.evaluations = ctx.sims();
    sims.total = ctx.sims();
    sims.monte_carlo = ctx.sims() - sims.search - sims.fragility - sims.frontier - sims.proof;
    Ok(RobustResult {
        result: r,
        envelope: envs.check,
        points: all,
        worst,
        baseline_points,
        baseline_worst,
        coverage,
        realistic,
        robustness,
        reliability,
        samples,
        warnings,
        notes,
        active_limits,
        violations,
        duty,
        simulations: sims,
    })
}

/// The searched answer refined on the checked points (`active` the ones searched on): among
/// the designs near the best the least fragile, the frontier's rows the evaluated designs do not
/// cover searched at their speed, the alternatives judged again; the simulations of each step
/// counted in `sims`.
fn refine(
    ctx: &mut Ctx,
    envs: &Envelopes,
    active: &[usize],
    round: &mut search::Round,
    sims: &mut Simulations,
) -> Result<Option<Robustness>, OptimizeError> {
    let (r, all, seen) = (&mut round.result, &mut round.points, &round.seen);
    let searched_best = r.best.clone();
    let robustness = if r.feasible && !ctx.rs.given {
        fragility::least_fragile(ctx, &envs.check, active, r, all, seen)
    } else {
        None
    };
    sims.fragility = ctx.sims() - sims.search;
    frontier::complete(ctx, &envs.check, active, r, seen)?;
    verdict::rejudge_frontier(envs, r);
    frontier::dominated(&mut r.frontier);
    sims.frontier = ctx.sims() - sims.search - sims.fragility;
    basins::rejudge_alternatives(ctx, envs, r, searched_best);
    Ok(robustness)
}

/// What the user should know of the answer `r`: the limits it sits on, the warnings and the
/// notes (with the scenario's checks `duty`).
fn what_to_know(
    ctx: &Ctx,
    envs: &Envelopes,
    r: &OptimizeResult,
    all: &[Evaluation],
    (realistic, robustness): (Option<&Realistic>, Option<&Robustness>),
    samples_skipped: bool,
    duty: &crate::duty::DutyChecks,
) -> (Vec<ActiveLimit>, Vec<Advice>, Vec<Advice>) {
    let active_limits = match r.best.metrics() {
        Some(m) if r.feasible => r.limits.active(&m, &r.best.design, &ctx.s.space),
        _ => Vec::new(),
    };
    let findings = advice::Findings {
        best: &r.best,
        all,
        realistic,
        robustness,
        active_limits: &active_limits,
        samples_skipped,
        required_speed_m_s: r.required_speed_m_s,
    };
    let (warnings, notes) = warnings_and_notes(ctx, envs, &findings, duty);
    (active_limits, warnings, notes)
}

/// Whether the Monte Carlo check is skipped, its samples and the reliability: over one scenario
/// every draw is the same run, so none is drawn.
fn sampled(
    ctx: &mut Ctx,
    env: &Envelope,
    design: &Design,
) -> (bool, Vec<(usize, SampleOutcome)>, Option<Reliability>) {
    let rs = ctx.rs;
    if rs.samples > 0 && rs.sample_shard.is_none() && env.len() == 1 {
        return (true, Vec::new(), None);
    }
    let (samples, reliability) = monte_carlo(ctx, env, design);
    (false, samples, reliability)
}

/// The baseline at every checked point of an envelope of more than one design point, so that
/// both designs are compared at the same points: its evaluations and its worst (none for one
/// point or without a baseline). The runs are the memo's (counted there, most made already by
/// the baseline's step).
fn baseline_at_the_points(
    envs: &Envelopes,
    r: &crate::optimize::OptimizeResult,
) -> (Vec<Evaluation>, Option<Worst>) {
    let points = match &r.baseline {
        Some(b) if envs.design.len() != 1 => envs.check.evaluate_points(&b.design),
        _ => Vec::new(),
    };
    let worst = (!points.is_empty()).then(|| verdict::worst_of(&envs.check, &points));
    (points, worst)
}

/// The answer's warnings and notes: the advice on the findings, and the scenario's checks'.
fn warnings_and_notes(
    ctx: &Ctx,
    envs: &Envelopes,
    findings: &advice::Findings,
    duty: &crate::duty::DutyChecks,
) -> (Vec<Advice>, Vec<Advice>) {
    advice::advice(ctx, envs, findings)
        .into_iter()
        .chain(advice::duty_advice(duty))
        .partition(|a| a.level() == Level::Warning)
}

/// The scenario's checks ([`crate::duty`], counted with the proof's runs) of `design` at the design point with the highest
/// braking peak (the nominal parameters where that point has a corner): the braking position
/// unless the envelope spans braking positions already.
fn duty_checks(
    ctx: &mut Ctx,
    check: &Envelope,
    all: &[Evaluation],
    design: &Design,
) -> crate::duty::DutyChecks {
    let design_pts = points::design_points(check);
    let i = design_pts
        .iter()
        .copied()
        .filter(|&i| check.points[i].corner.is_none())
        .filter_map(|i| all[i].metrics().map(|m| (i, m)))
        .max_by(|a, b| a.1.peak_pressure_pa.total_cmp(&b.1.peak_pressure_pa));
    let Some((i, m)) = i else {
        return Default::default();
    };
    let positioned = check.points.iter().any(|p| p.switch_off_m.is_some());
    let d = crate::duty::check(&design.apply(check.problem(i)), &m, !positioned);
    ctx.other_sims += d.runs;
    d
}

/// The Monte Carlo check of `design` over the envelope's design points: every sample, or a
/// shard's (then the statistics are left to the merge of the shards' parts).
fn monte_carlo(
    ctx: &mut Ctx,
    env: &Envelope,
    design: &Design,
) -> (Vec<(usize, SampleOutcome)>, Option<Reliability>) {
    let (s, rs) = (ctx.s, ctx.rs);
    if rs.samples == 0 {
        return (Vec::new(), None);
    }
    let samples = run_samples(
        ctx.base,
        env,
        design,
        s.pmax_pa,
        (rs.samples, s.seed),
        rs.sample_shard,
    );
    ctx.other_sims += samples.len();
    let reliability = rs
        .sample_shard
        .is_none()
        .then(|| reliability_from(samples.iter().map(|(_, o)| o), s.seed));
    (samples, reliability)
}

/// How the envelope was covered: the points searched on and checked, the masses checked and
/// scanned, the rounds.
fn coverage(envs: &Envelopes, searched: &search::Searched) -> Coverage {
    let mut masses_kg: Vec<f64> = envs.design.points.iter().map(|p| p.mass_kg).collect();
    masses_kg.sort_by(f64::total_cmp);
    masses_kg.dedup();
    Coverage {
        searched_points: searched.active.len(),
        checked_points: envs.check.len(),
        masses_kg,
        scanned_masses_kg: searched.scanned_masses_kg.clone(),
        rounds: searched.rounds,
    }
}

/// The search's settings: the baseline's speed is the required speed of the braking-time
/// objective, its braking time the speed objective's limit (unless given).
fn round_settings(s: &Settings, baseline: &BaselineOutcome) -> Settings {
    let base_metrics = match baseline {
        BaselineOutcome::Found(b) => b.evaluation.metrics(),
        BaselineOutcome::Infeasible(_) => None,
    };
    let mut round_settings = s.clone();
    match s.objective {
        Objective::BrakingTime | Objective::SettlingTime => {
            round_settings.speed_m_s = s
                .speed_m_s
                .or(base_metrics.map(|m| baseline_speed_requirement(m.steady_speed_m_s.abs())))
        }
        Objective::Speed => {
            round_settings.tmax_s = s.tmax_s.or(base_metrics.map(|m| m.braking_time_s))
        }
    }
    round_settings
}
