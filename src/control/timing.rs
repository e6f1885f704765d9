//! The controller's timing: a PLC sees the rod at scan instants `t_on + offset + k·T` and the
//! valve follows its decision `D` later. By scan the landing over all offsets is that of a
//! continuous trigger delayed by `δ ∈ [D, D + T)`, so it spreads over `|v|·T`; by compare the
//! hardware switches at the crossing, `δ = D`. The centred delay the leads are fitted with, the
//! scan's spread, how many offsets a check runs, and the rule's runs at every offset
//! ([`run_offsets`], refined halfway between neighbours that land too far apart).
//!
//! **The proof follows the scan** ([`Proof::Branched`], the default): the offsets' runs are
//! the same until the first falling edge (the command is on, the rod approaches the same way),
//! so the approach is simulated once per point and physics and each offset's run branches from
//! it at its own edge ([`ScanBranches`]): the edge's step is integrated again to the edge
//! exactly and the braking simulated from there, as a single run does, so every offset's
//! landing is that of its own run, bit for bit (the kernel's tests compare them), and the
//! verdict is that of [`Proof::Exhaustive`] (every offset simulated from the start), which
//! stays as an option (`control --proof exhaustive`) and in the tests, where both must agree.
//!
//! **The proof bounds what it does not run** ([`Proof::Bounded`], the default): of the
//! offsets' grid it simulates [`BOUNDED_START`] evenly (branched as above) and then only where
//! the landing is not yet known well enough. Ordered by the falling edge's time `τ` (the
//! delay from the crossing, which the offset sets up to one wrap per period), the landing
//! `e(τ)` is smooth: the run-out barely changes within one period. Between two runs neighbouring
//! in `τ` with grid offsets between them, the landing of those offsets lies within the chord
//! plus the allowance `h·min(|s − s₋|, |s₊ − s|)` (`h` the interval, `s` its chord's slope,
//! `s₋`, `s₊` its neighbours': a bend inside the interval changes the slope on both sides, one
//! at a run on one side only; for a kink at a fraction `α` of the interval, with straight
//! neighbours, the landing lies `2α(1 − α)·h·|Δslope|` off the chord, and the smaller change
//! is `2·min(α, 1 − α)·|Δslope|`, so the allowance covers it; for a curvature `M` it is about
//! `M·h²`, eight times the `M·h²/8` the chord can miss). An interval whose allowance exceeds half of
//! [`OFFSET_GAP_FRACTION`] of the tolerance is halved by a run at its middle offset, and so is
//! the interval where `τ` wraps (the largest and the smallest delays lie on either side of it)
//! until its two offsets are neighbours on the grid: so the extreme landings are simulated,
//! not bounded. The verdict adds the largest remaining allowance to the worst landing.

use crate::metrics::Metrics;
use crate::problem::{Physics, Problem};
use crate::simulate::{
    simulate_controlled, Controller, Options, ScanBranches, SimError, SwitchBy, SwitchOffRule,
};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Default PLC task period, s: the fast cyclic task a positioning program runs in (motion
/// tasks run at 0.25 to 4 ms; a rule proven for one period holds on any shorter one).
pub(crate) const DEFAULT_SCAN_TIME_S: f64 = 1e-3;
/// The checks' scan offsets are fine enough that the landing moves by at most this fraction
/// of the tolerance from one offset to the next.
pub(crate) const OFFSET_GAP_FRACTION: f64 = 0.01;
/// Scan offsets of a check at least (with a scan time).
pub(crate) const MIN_OFFSETS: usize = 8;
/// Offsets of the grid the bounded proof simulates first, evenly spread ([`Proof::Bounded`]).
pub(crate) const BOUNDED_START: usize = 16;
/// Rounds of the bounded proof's refinement at most (each halves the intervals it refines: the
/// grid has at most [`MAX_OFFSETS`] = 2¹² offsets, so a few more than 12 reach every one).
const BOUNDED_ROUNDS: usize = 24;
/// Scan offsets of a check at most (a tolerance far below the scan's spread needs more, but is
/// out of reach by the scan anyway).
pub(crate) const MAX_OFFSETS: usize = 4096;

/// The delay from the rule's continuous crossing to the falling edge that the leads are fitted
/// with, s: the middle of the window `[D, D + T)` by scan (so that the scan's spread is centred
/// on the target), `D` by compare.
pub(crate) fn centred_delay_s(timing: &Controller) -> f64 {
    match timing.switch_by {
        SwitchBy::Scan => timing.io_delay_s + 0.5 * timing.scan_time_s,
        SwitchBy::Compare => timing.io_delay_s,
    }
}

/// Half the spread of the landing over the scan offsets at speed `|v|`, m: `|v|·T/2` by scan,
/// 0 by compare.
pub(crate) fn scan_spread_m(timing: &Controller, speed_m_s: f64) -> f64 {
    match timing.switch_by {
        SwitchBy::Scan => 0.5 * speed_m_s.abs() * timing.scan_time_s,
        SwitchBy::Compare => 0.0,
    }
}

/// The number of scan offsets of a check at speed `|v|`: the landing spreads over `|v|·T` by
/// scan, so `⌈|v|·T / (OFFSET_GAP_FRACTION·tolerance)⌉ + 1` of them are
/// [`OFFSET_GAP_FRACTION`] of the tolerance apart; at least [`MIN_OFFSETS`] (compare mode's
/// landing barely moves with the offset), one without a scan time.
pub(crate) fn offsets(timing: &Controller, speed_m_s: f64, tolerance_m: f64) -> usize {
    if timing.scan_time_s == 0.0 {
        return 1;
    }
    let spread = 2.0 * scan_spread_m(timing, speed_m_s);
    let n = (spread / (OFFSET_GAP_FRACTION * tolerance_m)).ceil() + 1.0;
    (n.min(MAX_OFFSETS as f64) as usize).max(MIN_OFFSETS)
}

/// How a check runs its scan offsets (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Proof {
    /// A few offsets per point and physics run (branched), the others bounded from them
    /// (module docs).
    #[default]
    Bounded,
    /// One approach per point and physics, every offset's run branched from it at its edge.
    Branched,
    /// Every offset's run simulated from the start.
    Exhaustive,
}

impl Proof {
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "bounded" => Some(Self::Bounded),
            "branched" => Some(Self::Branched),
            "exhaustive" => Some(Self::Exhaustive),
            _ => None,
        }
    }
}

/// The controller at the `i`-th of `n` offsets spread evenly over one scan period.
pub(crate) fn at_offset(timing: &Controller, i: usize, n: usize) -> Controller {
    Controller {
        scan_offset_s: timing.scan_time_s * i as f64 / n as f64,
        ..*timing
    }
}

/// The runs of one point under one physics at every scan offset of a check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct OffsetRuns {
    /// The physics the runs used.
    pub physics: Physics,
    /// Scan offsets checked (a grid evenly over one period): simulated, or bounded from the
    /// simulated ones ([`Proof::Bounded`]).
    pub offsets: usize,
    /// Of them, the offsets simulated.
    pub simulated: usize,
    /// How far the landing of an offset not simulated may lie beyond the chord between its
    /// neighbouring runs, m (0 when every offset was simulated).
    pub bound_m: f64,
    /// Smallest and largest final position − target over the offsets, m.
    pub error_min_m: f64,
    /// The largest landing error over the offsets, m.
    pub error_max_m: f64,
    /// Largest step of the landing between neighbouring offsets of the grid (by delay), m:
    /// between offsets not simulated, their chord's step plus its bound.
    pub largest_gap_m: f64,
    /// Highest peak (the cycle's highest pressure with the supply level at a stall, what pmax
    /// checks), longest cycle time, highest speed at the decision over the offsets.
    pub peak_pressure_pa: f64,
    /// Start of the run to the end of braking (switch-off time plus braking time), s.
    pub cycle_time_s: f64,
    /// The rod's speed at the falling edge, m/s.
    pub switch_off_speed_m_s: f64,
    /// Smallest distance to a stroke end over the offsets, m.
    pub stroke_margin_m: f64,
    /// Whether the rod touched an end stop at some offset.
    pub end_contact: bool,
    /// The run with the largest |error|.
    pub worst: Metrics,
    /// Final position − target at each offset simulated, in the order of the grid, m.
    pub errors_m: Vec<f64>,
    /// The grid index `i` (offset `i·T/offsets`) of each of `errors_m`.
    pub offset_indices: Vec<usize>,
    /// Approaches simulated for these runs and shared by them ([`Proof::Branched`]; 0 when
    /// each run was simulated from the start).
    pub approaches: usize,
}

impl OffsetRuns {
    /// The largest |landing error| over every offset of the grid, simulated or bounded, m:
    /// what the verdict checks against the tolerance.
    pub(crate) fn worst_bound_m(&self) -> f64 {
        self.error_min_m.abs().max(self.error_max_m.abs()) + self.bound_m
    }

    /// The error of the largest magnitude (signed), m.
    pub(crate) fn worst_error_m(&self) -> f64 {
        if self.error_max_m.abs() >= self.error_min_m.abs() {
            self.error_max_m
        } else {
            self.error_min_m
        }
    }
}

/// The rule's runs of `problem` at the scan offsets `T·i/n` of `indices`, as `proof` says; the
/// runs and the approaches they shared.
fn offset_runs(
    problem: &Problem,
    rule: &SwitchOffRule,
    timing: &Controller,
    indices: Vec<usize>,
    n: usize,
    proof: Proof,
) -> Result<(Vec<Metrics>, usize), SimError> {
    let controllers: Vec<Controller> = indices.iter().map(|&i| at_offset(timing, i, n)).collect();
    let options = Options::default();
    match proof {
        Proof::Exhaustive => {
            let runs = controllers
                .into_par_iter()
                .map(|c| Ok(simulate_controlled(problem, &options, Some(rule), &c)?.metrics))
                .collect::<Result<_, SimError>>()?;
            Ok((runs, 0))
        }
        Proof::Branched | Proof::Bounded => {
            let b = ScanBranches::new(problem, rule, &controllers);
            let runs = (0..b.len())
                .into_par_iter()
                .map(|i| Ok(b.run(i, &options)?.metrics))
                .collect::<Result<_, SimError>>()?;
            Ok((runs, usize::from(b.shared())))
        }
    }
}

/// The summary of the runs `runs` (grid index and metrics, in grid order) on a grid of `n`
/// offsets, which shared `approaches` approaches; `bound_m` and `largest_gap_m` as the proof
/// measured them.
fn summarise(
    physics: Physics,
    target_m: f64,
    n: usize,
    runs: &[(usize, Metrics)],
    approaches: usize,
    bound_m: f64,
    largest_gap_m: f64,
) -> OffsetRuns {
    let errors: Vec<f64> = runs
        .iter()
        .map(|(_, m)| m.final_position_m - target_m)
        .collect();
    let k = (0..runs.len())
        .max_by(|&a, &b| errors[a].abs().total_cmp(&errors[b].abs()))
        .unwrap_or(0);
    let max = |f: fn(&Metrics) -> f64| runs.iter().map(|(_, m)| f(m)).fold(0.0, f64::max);
    OffsetRuns {
        physics,
        offsets: n,
        simulated: runs.len(),
        bound_m,
        error_min_m: errors.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
        error_max_m: errors.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
        largest_gap_m,
        peak_pressure_pa: max(|m| m.rating_pressure_pa),
        cycle_time_s: max(|m| m.cycle_time_s),
        switch_off_speed_m_s: max(|m| m.switch_off_speed_m_s.abs()),
        stroke_margin_m: runs
            .iter()
            .map(|(_, m)| m.stroke_margin_m)
            .fold(f64::INFINITY, f64::min),
        end_contact: runs.iter().any(|(_, m)| m.end_contact_time_s.is_some()),
        worst: runs[k].1,
        offset_indices: runs.iter().map(|r| r.0).collect(),
        errors_m: errors,
        approaches,
    }
}

/// The largest step between the landings of `runs` sorted by value, m: with every offset of
/// the grid run, no landing between lies farther from a run than this.
fn sorted_gap_m(runs: &[Metrics]) -> f64 {
    let mut sorted: Vec<f64> = runs.iter().map(|m| m.final_position_m).collect();
    sorted.sort_by(f64::total_cmp);
    sorted.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max)
}

/// Simulate `rule` at the scan offsets of `problem` (the point's move and physics): a grid of
/// `n` evenly over one period, all of them ([`Proof::Branched`], [`Proof::Exhaustive`]: while
/// neighbouring offsets' landings are more than [`OFFSET_GAP_FRACTION`] of the tolerance
/// apart, at the offsets halfway between them too, twice at most) or a few, bounding the rest
/// ([`Proof::Bounded`], module docs); the summary, or the first failure. Every run is counted
/// in `count`.
pub(crate) fn run_offsets(
    problem: &Problem,
    rule: &SwitchOffRule,
    timing: &Controller,
    n: usize,
    tolerance_m: f64,
    proof: Proof,
    count: &AtomicUsize,
) -> Result<OffsetRuns, SimError> {
    let n = n.max(1);
    if proof == Proof::Bounded && timing.scan_time_s > 0.0 && n > BOUNDED_START {
        return bounded_offsets(problem, rule, timing, n, tolerance_m, count);
    }
    count.fetch_add(n, Ordering::Relaxed);
    let (mut runs, mut approaches) =
        offset_runs(problem, rule, timing, (0..n).collect(), n, proof)?;
    for _ in 0..2 {
        let n = runs.len();
        if timing.scan_time_s == 0.0
            || sorted_gap_m(&runs) <= OFFSET_GAP_FRACTION * tolerance_m
            || 2 * n > MAX_OFFSETS
        {
            break;
        }
        count.fetch_add(n, Ordering::Relaxed);
        let (mid, shared) = offset_runs(
            problem,
            rule,
            timing,
            (0..n).map(|i| 2 * i + 1).collect(),
            2 * n,
            proof,
        )?;
        approaches += shared;
        runs = runs
            .into_iter()
            .zip(mid)
            .flat_map(|(a, b)| [a, b])
            .collect();
    }
    let gap = sorted_gap_m(&runs);
    let indexed: Vec<(usize, Metrics)> = runs.into_iter().enumerate().collect();
    Ok(summarise(
        problem.physics,
        rule.target_m,
        indexed.len(),
        &indexed,
        approaches,
        0.0,
        gap,
    ))
}

/// What the bounded proof knows of a grid from its runs (module docs): the largest allowance
/// left, the largest step between neighbouring grid offsets, and the offsets to run next.
struct Chords {
    bound_m: f64,
    gap_m: f64,
    refine: Vec<usize>,
}

impl Chords {
    /// From `runs` (grid index → metrics) on a grid of `n`, against `target_m`; an allowance
    /// above `half_gap_m` is refined.
    fn of(runs: &BTreeMap<usize, Metrics>, n: usize, target_m: f64, half_gap_m: f64) -> Self {
        // (grid index, edge time τ, landing error), in grid order.
        let pts: Vec<(usize, f64, f64)> = runs
            .iter()
            .map(|(&i, m)| (i, m.switch_off_time_s, m.final_position_m - target_m))
            .collect();
        let forward = |a: usize, b: usize| if b > a { b - a } else { b + n - a };
        let mut refine = Vec::new();
        // The wrap of the delay: neighbours in grid order whose edge time falls.
        for (j, a) in pts.iter().enumerate() {
            let b = pts[(j + 1) % pts.len()];
            let w = forward(a.0, b.0);
            if b.1 < a.1 && w >= 2 {
                refine.push((a.0 + w / 2) % n);
            }
        }
        // The chords in delay order.
        let mut order = pts.clone();
        order.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        let slope = |p: (usize, f64, f64), q: (usize, f64, f64)| {
            if q.1 > p.1 {
                (q.2 - p.2) / (q.1 - p.1)
            } else {
                0.0
            }
        };
        let (mut bound_m, mut gap_m) = (0.0f64, 0.0f64);
        for j in 0..order.len().saturating_sub(1) {
            let (p, q) = (order[j], order[j + 1]);
            let w = forward(p.0, q.0);
            let s = slope(p, q);
            let before = (j > 0).then(|| (s - slope(order[j - 1], p)).abs());
            let after = order.get(j + 2).map(|&r| (slope(q, r) - s).abs());
            let change = match (before, after) {
                (Some(a), Some(b)) => a.min(b),
                (Some(c), None) | (None, Some(c)) => c,
                (None, None) => f64::INFINITY,
            };
            let allowance = if w >= 2 { (q.1 - p.1) * change } else { 0.0 };
            if allowance > half_gap_m {
                refine.push((p.0 + w / 2) % n);
            }
            bound_m = bound_m.max(allowance);
            gap_m = gap_m.max((q.2 - p.2).abs() / w as f64 + allowance);
        }
        refine.sort_unstable();
        refine.dedup();
        Self {
            bound_m,
            gap_m,
            refine,
        }
    }
}

/// The bounded proof ([`Proof::Bounded`], module docs) on a grid of `n` offsets at first
/// (doubled while neighbouring offsets land more than [`OFFSET_GAP_FRACTION`] of the tolerance
/// apart).
fn bounded_offsets(
    problem: &Problem,
    rule: &SwitchOffRule,
    timing: &Controller,
    n: usize,
    tolerance_m: f64,
    count: &AtomicUsize,
) -> Result<OffsetRuns, SimError> {
    let gap = OFFSET_GAP_FRACTION * tolerance_m;
    let target = rule.target_m;
    let mut n = n;
    let mut runs: BTreeMap<usize, Metrics> = BTreeMap::new();
    let mut approaches = 0;
    let mut todo: Vec<usize> = (0..BOUNDED_START).map(|j| j * n / BOUNDED_START).collect();
    let mut chords = Chords {
        bound_m: f64::INFINITY,
        gap_m: f64::INFINITY,
        refine: Vec::new(),
    };
    for _ in 0..BOUNDED_ROUNDS {
        todo.retain(|i| !runs.contains_key(i));
        if !todo.is_empty() {
            count.fetch_add(todo.len(), Ordering::Relaxed);
            let (new, shared) =
                offset_runs(problem, rule, timing, todo.clone(), n, Proof::Bounded)?;
            approaches += shared;
            runs.extend(todo.drain(..).zip(new));
        }
        chords = Chords::of(&runs, n, target, 0.5 * gap);
        if !chords.refine.is_empty() {
            todo = std::mem::take(&mut chords.refine);
        } else if chords.gap_m > gap && 2 * n <= MAX_OFFSETS {
            runs = runs.into_iter().map(|(i, m)| (2 * i, m)).collect();
            n *= 2;
            todo = Chords::of(&runs, n, target, 0.5 * gap).refine;
        } else {
            break;
        }
    }
    let runs: Vec<(usize, Metrics)> = runs.into_iter().collect();
    Ok(summarise(
        problem.physics,
        target,
        n,
        &runs,
        approaches,
        chords.bound_m,
        chords.gap_m,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs at the grid indices `at` of a grid of `n`, whose edge falls at `tau(i)` and lands at
    /// `e(τ)` beyond a target at 0.
    fn runs(
        at: &[usize],
        tau: impl Fn(usize) -> f64,
        e: impl Fn(f64) -> f64,
    ) -> BTreeMap<usize, Metrics> {
        at.iter()
            .map(|&i| {
                let t = tau(i);
                let m = Metrics {
                    switch_off_time_s: t,
                    final_position_m: e(t),
                    ..Metrics::default()
                };
                (i, m)
            })
            .collect()
    }

    /// The delay of a 1 ms scan over a grid of 64 offsets, wrapping after offset 43.
    fn sawtooth(i: usize) -> f64 {
        1e-3 * ((i + 20) % 64) as f64 / 64.0
    }

    #[test]
    fn a_linear_landing_is_refined_at_the_wrap_only_and_bounded_by_nothing() {
        let every_fourth: Vec<usize> = (0..16).map(|j| 4 * j).collect();
        // 0.8 m/s: the landing moves 12.5 um per offset.
        let c = Chords::of(&runs(&every_fourth, sawtooth, |t| 0.8 * t), 64, 0.0, 1e-6);
        // Offsets 40 and 44 hold the wrap (44 + 20 = 64): its middle, 42, is run next.
        assert_eq!(c.refine, vec![42]);
        assert!(c.bound_m < 1e-15, "{}", c.bound_m);
        assert!((c.gap_m - 0.8e-3 / 64.0).abs() < 1e-12, "{}", c.gap_m);
    }

    #[test]
    fn a_bend_between_two_runs_is_refined_and_its_allowance_is_the_bound() {
        let every_fourth: Vec<usize> = (0..16).map(|j| 4 * j).collect();
        // The landing turns at τ = 0.51 ms (offset 12.64), between the runs at offsets 12 and
        // 16 (0.5 and 0.5625 ms)...
        let bend = |t: f64| (t - 0.51e-3).abs();
        let c = Chords::of(&runs(&every_fourth, sawtooth, bend), 64, 0.0, 1e-9);
        // ...so their middle, 14, is run next, with the wrap's; nowhere else the slope changes.
        assert_eq!(c.refine, vec![14, 42]);
        // The chord there misses the landing by 16.8 um (its value 16.8 um at the turn, where
        // the landing is 0); the allowance h·min(|Δs|) = 0.0625 ms × 0.32 m/s covers it.
        let (chord_at_turn, h) = (0.01e-3 + 0.68 * 0.01e-3, 0.0625e-3);
        assert!((c.bound_m - h * 0.32).abs() < 1e-12, "{}", c.bound_m);
        assert!(
            c.bound_m >= chord_at_turn,
            "{} < {chord_at_turn}",
            c.bound_m
        );
    }
}
