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

use crate::metrics::Metrics;
use crate::problem::{Physics, Problem};
use crate::simulate::{
    simulate_controlled, Controller, Options, ScanBranches, SimError, SwitchBy, SwitchOffRule,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Default PLC task period, s: the fast cyclic task a positioning program runs in (motion
/// tasks run at 0.25 to 4 ms; a rule proven for one period holds on any shorter one).
pub(crate) const DEFAULT_SCAN_TIME_S: f64 = 1e-3;
/// The checks' scan offsets are fine enough that the landing moves by at most this fraction
/// of the tolerance from one offset to the next.
pub(crate) const OFFSET_GAP_FRACTION: f64 = 0.01;
/// Scan offsets of a check at least (with a scan time).
pub(crate) const MIN_OFFSETS: usize = 8;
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
    /// One approach per point and physics, every offset's run branched from it at its edge.
    #[default]
    Branched,
    /// Every offset's run simulated from the start.
    Exhaustive,
}

impl Proof {
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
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
    /// Scan offsets run (evenly over one period).
    pub offsets: usize,
    /// Smallest and largest final position − target over the offsets, m.
    pub error_min_m: f64,
    /// The largest landing error over the offsets, m.
    pub error_max_m: f64,
    /// Largest step of the landing between neighbouring offsets (by delay), m: the worst case
    /// over every offset lies at most this beyond the ones run.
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
    /// Final position − target at each offset, in the order run (offset `i·T/n`), m.
    pub errors_m: Vec<f64>,
    /// Approaches simulated for these runs and shared by them ([`Proof::Branched`]; 0 when
    /// each run was simulated from the start).
    pub approaches: usize,
}

impl OffsetRuns {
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
        Proof::Branched => {
            let b = ScanBranches::new(problem, rule, &controllers);
            let runs = (0..b.len())
                .into_par_iter()
                .map(|i| Ok(b.run(i, &options)?.metrics))
                .collect::<Result<_, SimError>>()?;
            Ok((runs, usize::from(b.shared())))
        }
    }
}

/// The summary of runs at the offsets `T·i/n`, `i = 0..n` (in that order), which shared
/// `approaches` approaches.
fn summarise(physics: Physics, target_m: f64, runs: &[Metrics], approaches: usize) -> OffsetRuns {
    let errors: Vec<f64> = runs.iter().map(|m| m.final_position_m - target_m).collect();
    let mut sorted = errors.clone();
    sorted.sort_by(f64::total_cmp);
    let gap = sorted.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    let k = (0..runs.len())
        .max_by(|&a, &b| errors[a].abs().total_cmp(&errors[b].abs()))
        .unwrap_or(0);
    let max = |f: fn(&Metrics) -> f64| runs.iter().map(f).fold(0.0, f64::max);
    OffsetRuns {
        physics,
        offsets: runs.len(),
        error_min_m: sorted.first().copied().unwrap_or(f64::NAN),
        error_max_m: sorted.last().copied().unwrap_or(f64::NAN),
        largest_gap_m: gap,
        peak_pressure_pa: max(|m| m.rating_pressure_pa),
        cycle_time_s: max(|m| m.cycle_time_s),
        switch_off_speed_m_s: max(|m| m.switch_off_speed_m_s.abs()),
        stroke_margin_m: runs
            .iter()
            .map(|m| m.stroke_margin_m)
            .fold(f64::INFINITY, f64::min),
        end_contact: runs.iter().any(|m| m.end_contact_time_s.is_some()),
        worst: runs[k],
        errors_m: errors,
        approaches,
    }
}

/// Simulate `rule` at `n` scan offsets of `problem` (the point's move and physics), evenly
/// over one period, and while neighbouring offsets' landings are more than
/// [`OFFSET_GAP_FRACTION`] of the tolerance apart, at the offsets halfway between them too
/// (twice at most); the summary, or the first failure. The runs follow `proof`; every run is
/// counted in `count`.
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
    count.fetch_add(n, Ordering::Relaxed);
    let (mut runs, mut approaches) =
        offset_runs(problem, rule, timing, (0..n).collect(), n, proof)?;
    for _ in 0..2 {
        let r = summarise(problem.physics, rule.target_m, &runs, approaches);
        let n = runs.len();
        if timing.scan_time_s == 0.0
            || r.largest_gap_m <= OFFSET_GAP_FRACTION * tolerance_m
            || 2 * n > MAX_OFFSETS
        {
            return Ok(r);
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
    Ok(summarise(problem.physics, rule.target_m, &runs, approaches))
}
