//! The search over the envelope by outer approximation (steps 1 to 3 of [`super`]): the
//! baseline, then rounds of search on the active points, each verified at every point (an answer
//! superseded by a next round at the design points only), the points it breaks joining the
//! active set; and the scan of a mass interval between its check points, a worse mass joining
//! the envelope.

use super::points::{add_new, design_points, design_worst, initial_points, offenders, worst_at};
use super::{Ctx, Envelopes, INTERVAL_SCAN_MASSES};
use crate::metrics::Metrics;
use crate::optimize::envelope::{worst_case, Envelope, Masses, Point, Role};
use crate::optimize::{
    baseline_with, optimize_with, BaselineOutcome, Design, Evaluation, Limits, OptimizeError,
    OptimizeResult, Settings,
};
use crate::progress::{Observer, Phase};
use rayon::prelude::*;

/// Local starts of a warm-started round.
const WARM_LOCAL_STARTS: usize = 2;

/// Observer that keeps every evaluation of a round and passes the rest on.
struct Collect<'a, O> {
    inner: &'a mut O,
    offset: usize,
    seen: Vec<Evaluation>,
}

impl<O: Observer<Evaluation> + Send> Observer<Evaluation> for Collect<'_, O> {
    fn progress(&mut self, phase: Phase, done: usize, total: Option<usize>) {
        self.inner.progress(phase, self.offset + done, total);
    }
    fn finished(&mut self, n: usize, e: &Evaluation) {
        self.seen.push(e.clone());
        self.inner.finished(self.offset + n, e);
    }
}

/// A round's answer: the optimizer's result, its design at every checked point, and every
/// design the round evaluated.
pub(super) struct Round {
    pub(super) result: OptimizeResult,
    pub(super) points: Vec<Evaluation>,
    pub(super) seen: Vec<Evaluation>,
}

/// What the search ends with.
pub(super) struct Searched {
    pub(super) last: Round,
    /// Indices of the checked points the last round searched on.
    pub(super) active: Vec<usize>,
    pub(super) rounds: usize,
    /// Masses scanned per direction (intervals only), kg.
    pub(super) scanned_masses_kg: Vec<f64>,
}

/// Step 1: the baseline over the design points of `env` by outer approximation.
pub(super) fn envelope_baseline<O: Observer<Evaluation> + Send>(
    ctx: &mut Ctx,
    env: &Envelope,
    observer: &mut O,
) -> Result<BaselineOutcome, OptimizeError> {
    observer.progress(Phase::Baseline, 0, None);
    let s = ctx.s;
    let mut active = initial_points(env);
    loop {
        let sub = env.subset(&active);
        let f = |d: &Design| sub.evaluate(d);
        let out = baseline_with(&f, s.pmax_pa, ctx.stroke_margin_m, s.space.opening_bounds())?;
        observer.progress(Phase::Baseline, ctx.sims(), None);
        let BaselineOutcome::Found(b) = &out else {
            return Ok(out);
        };
        if env.len() == sub.len() {
            return Ok(out);
        }
        let all = env.evaluate_points(&b.evaluation.design);
        let limits = Limits {
            pmax_pa: s.pmax_pa,
            stroke_margin_m: Some(ctx.stroke_margin_m),
            min_speed_m_s: None,
            max_braking_time_s: None,
            max_speed_m_s: None,
        };
        let new = offenders(env, &all, &limits, f64::INFINITY);
        if !add_new(&mut active, &new) {
            let mut b = b.clone();
            b.evaluation = worst_case(env, &b.evaluation.design, &all);
            return Ok(BaselineOutcome::Found(b));
        }
    }
}

/// Steps 2 and 3: rounds of search with `settings` (the first round's), until the verification
/// finds no new point or the rounds run out; with [`super::RobustSettings::given`], the
/// problem's own design judged instead.
pub(super) fn search<O: Observer<Evaluation> + Send>(
    ctx: &mut Ctx,
    envs: &mut Envelopes,
    mut settings: Settings,
    observer: &mut O,
) -> Result<Searched, OptimizeError> {
    let max_rounds = ctx.rs.max_rounds;
    // Real-oil twins join only where verification finds them binding.
    let mut active = initial_points(&envs.check);
    let mut rounds = 0;
    let mut scanned_masses_kg = Vec::new();
    let mut last = None;
    if ctx.rs.given {
        last = Some(judge_given(ctx, &envs.check));
        rounds = max_rounds;
    }
    let mut scanned_once = false;
    while rounds < max_rounds.max(1) {
        rounds += 1;
        let more = rounds < max_rounds;
        let round = match search_round(ctx, &envs.check, &mut active, &settings, more, observer)? {
            Verified::Superseded(d) => {
                warm_from(&mut settings, d);
                continue;
            }
            Verified::Judged(round, grew) => {
                let round = last.insert(*round);
                if grew && more {
                    warm_from(&mut settings, round.result.best.design);
                    continue;
                }
                round
            }
        };
        // A mass interval: scan between the check points at each direction's worst set.
        if let (Masses::Interval { lo_kg, hi_kg }, false) = (&envs.design.masses, scanned_once) {
            scanned_once = true;
            let (lo, hi) = (*lo_kg, *hi_kg);
            if round.result.feasible && lo < hi {
                let masses = scan_masses(lo, hi);
                scanned_masses_kg = masses.clone();
                if let Some(m) = first_worse_mass(ctx, envs, round, &masses) {
                    let all = grow(ctx, envs, &mut active, &round.result, m)?;
                    if rounds < max_rounds {
                        continue;
                    }
                    // No round left to answer the new mass: the answer stands judged on the
                    // grown envelope (its points line up with it, and the verdict sees the
                    // mass where it fails).
                    round.points = all;
                }
            }
        }
        break;
    }
    let Some(last) = last else {
        unreachable!("at least one round runs")
    };
    Ok(Searched {
        last,
        active,
        rounds,
        scanned_masses_kg,
    })
}

/// A later round's settings: a warm start from the last answer `d`; a fresh sample of the first
/// round's size guards the basin (twice that size took 136 more simulations on the guide's
/// envelope run for the same answer and alternative, docs/numerics.md).
fn warm_from(settings: &mut Settings, d: Design) {
    settings.starts = vec![d];
    settings.warm_start = Some(d);
    settings.local_starts = WARM_LOCAL_STARTS;
}

/// No search (`report --no-optimize`): the problem's own design over every checked point. Its
/// limits are pmax and, only when a speed is given (or the design has one), that speed.
fn judge_given(ctx: &mut Ctx, check: &Envelope) -> Round {
    let s = ctx.s;
    let d = Design::of(ctx.base);
    let all = check.evaluate_points(&d);
    let best = design_worst(check, &d, &all);
    let result = crate::optimize::search::judge_given(s, best, None, ctx.sims());
    Round {
        result,
        points: all,
        seen: Vec::new(),
    }
}

/// How a round's answer was verified.
enum Verified {
    /// At every checked point; and whether points joined `active`.
    Judged(Box<Round>, bool),
    /// It breaks a limit at a design point and another round follows (`more`): those points
    /// joined `active`, and its real-oil twins were not run (the last round's answer is checked
    /// at them). Its design, the next round's warm start.
    Superseded(Design),
}

/// One round: the search on the `active` points, its answer verified at every checked point;
/// the points it breaks join `active`. A real-oil twin joins only as an offender of its own
/// (its realistic peak above pmax, [`offenders`]), not with the design point it shadows: a point
/// that joins for its braking time or speed says nothing about its twin's realistic peak, and
/// every point searched on costs a simulation per design. With `more` rounds to come, the
/// design points are verified first: an answer that breaks a limit there is superseded without
/// its twins (on the guide's envelope run, 50 runs of the first round's check).
fn search_round<O: Observer<Evaluation> + Send>(
    ctx: &mut Ctx,
    check: &Envelope,
    active: &mut Vec<usize>,
    settings: &Settings,
    more: bool,
    observer: &mut O,
) -> Result<Verified, OptimizeError> {
    let sub = check.subset(active);
    let f = |d: &Design| sub.evaluate(d);
    let mut collect = Collect {
        inner: observer,
        offset: ctx.sims(),
        seen: Vec::new(),
    };
    let mut r = optimize_with(ctx.base, settings, &f, &mut collect)?;
    let seen = collect.seen;
    let active_bt = r.best.metrics().map_or(f64::INFINITY, |m| m.braking_time_s);
    let bound = active_bt * (1.0 + 1e-9);
    let judged = r.feasible || sub.len() == check.len();
    if judged && more {
        let idx = design_points(check);
        let designs = check.subset(&idx);
        let at = designs.evaluate_points(&r.best.design);
        let new: Vec<usize> = offenders(&designs, &at, &r.limits, bound)
            .into_iter()
            .map(|i| idx[i])
            .collect();
        if add_new(active, &new) {
            return Ok(Verified::Superseded(r.best.design));
        }
    }
    let all = check.evaluate_points(&r.best.design);
    let new = if judged {
        offenders(check, &all, &r.limits, bound)
    } else {
        Vec::new()
    };
    r.evaluations = ctx.sims();
    let grew = add_new(active, &new);
    let round = Round {
        result: r,
        points: all,
        seen,
    };
    Ok(Verified::Judged(Box::new(round), grew))
}

/// The masses scanned between an interval's ends: the midpoints of
/// [`INTERVAL_SCAN_MASSES`] equal parts.
fn scan_masses(lo: f64, hi: f64) -> Vec<f64> {
    let n = INTERVAL_SCAN_MASSES;
    (0..n)
        .map(|i| lo + (hi - lo) * (i as f64 + 0.5) / n as f64)
        .collect()
}

/// The first of `masses` at which the round's design, at each direction's worst point, brakes
/// later than its worst case, exceeds pmax, keeps less than the stroke margin or fails.
fn first_worse_mass(ctx: &mut Ctx, envs: &Envelopes, round: &Round, masses: &[f64]) -> Option<f64> {
    let check = &envs.check;
    let mut probes = Vec::new();
    for &dir in &envs.design.directions {
        let of_direction = (0..check.len())
            .filter(|&i| check.points[i].role == Role::Design && check.points[i].direction == dir);
        if let Some(w) = worst_at(of_direction, &round.points, |m| m.braking_time_s) {
            for &m in masses {
                probes.push(Point {
                    mass_kg: m,
                    ..check.points[w].clone()
                });
            }
        }
    }
    let d = round.result.best.design;
    let evals: Vec<(f64, Option<Metrics>)> = probes
        .par_iter()
        .map(|p| {
            let m = Envelope::scenario(ctx.base, p)
                .ok()
                .and_then(|q| crate::optimize::evaluate(&q, &d).metrics());
            (p.mass_kg, m)
        })
        .collect();
    ctx.other_sims += probes.len();
    let wm = design_worst(check, &d, &round.points).metrics();
    let worse = evals.iter().find(|(_, m)| match (m, wm) {
        (None, _) => true,
        (Some(m), Some(w)) => {
            m.braking_time_s > w.braking_time_s * (1.0 + 1e-3)
                || m.rating_pressure_pa > ctx.s.pmax_pa
                || m.stroke_margin_m < ctx.stroke_margin_m
        }
        (Some(_), None) => false,
    });
    worse.map(|(m, _)| *m)
}

/// The mass `m` joins the envelope; the active set restarts from the worst points of `r`'s
/// design on the grown envelope (the indices shift). Returns that design's evaluations at
/// every point of the grown envelope.
fn grow(
    ctx: &mut Ctx,
    envs: &mut Envelopes,
    active: &mut Vec<usize>,
    r: &OptimizeResult,
    m: f64,
) -> Result<Vec<Evaluation>, OptimizeError> {
    envs.add_mass(ctx.base, m)?;
    let all = envs.check.evaluate_points(&r.best.design);
    *active = initial_points(&envs.check);
    let off = offenders(&envs.check, &all, &r.limits, 0.0);
    add_new(active, &off);
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::envelope::Uncertain;
    use crate::optimize::RobustSettings;
    use crate::problem::{Direction, Problem};

    /// The guide's envelope (17–57 kg both ways, bulk modulus ±15 %, Coulomb friction ±30 %) at
    /// 20.63 MPa.
    fn guide() -> (Problem, Settings, Envelope) {
        let p = Problem::default();
        let u = ["bulk_modulus=±15%", "coulomb_friction=±30%"]
            .map(|t| Uncertain::parse(t, &p).unwrap())
            .to_vec();
        let masses = Masses::Interval {
            lo_kg: 17.0,
            hi_kg: 57.0,
        };
        let env = Envelope::new(&p, masses, &[Direction::Extend, Direction::Retract], u).unwrap();
        (p, Settings::new(20.63e6), env)
    }

    #[test]
    fn the_envelope_baseline_is_the_largest_opening_within_pmax_at_every_point() {
        let (p, s, env) = guide();
        let rs = RobustSettings::default();
        let mut ctx = Ctx::new(&p, &s, &rs, env.memo());
        let BaselineOutcome::Found(b) = envelope_baseline(&mut ctx, &env, &mut ()).unwrap() else {
            panic!("no baseline");
        };
        let sims = ctx.sims();
        let d = b.evaluation.design;
        let peak = |d: &Design| {
            env.evaluate_points(d)
                .iter()
                .map(|e| e.metrics().map_or(f64::INFINITY, |m| m.peak_pressure_pa))
                .fold(0.0, f64::max)
        };
        assert!(peak(&d) <= s.pmax_pa, "{} Pa", peak(&d));
        let wider = Design {
            opening_m: d.opening_m * (1.0 + 1e-4),
            ..d
        };
        assert!(peak(&wider) > s.pmax_pa, "{} Pa", peak(&wider));
        // The bisection on the 2 heaviest nominal points (24), its check at the other 48 design
        // points, a bisection on those and the point where the first answer breaks pmax (32),
        // and its check (47).
        assert_eq!(sims, 151);
    }
}
