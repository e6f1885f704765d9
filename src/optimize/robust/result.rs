//! The answer over an envelope and its parts: the worst case and where it is, how the envelope
//! was covered, the real-oil check, fragility and reliability, the violated limits.

use super::Advice;
use crate::metrics::PeakSource;
use crate::numerics::histogram::Histogram;
use crate::optimize::envelope::{Envelope, Point};
use crate::optimize::montecarlo::SampleOutcome;
use crate::optimize::{ActiveLimit, Design, Evaluation, OptimizeResult, Violation};

/// The worst case over the envelope and where it is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Worst {
    /// The longest braking time over the design points, s.
    pub braking_time_s: f64,
    /// The highest rating pressure (the cycle's highest pressure with the supply level at a
    /// stall) over the design points, Pa.
    pub peak_pressure_pa: f64,
    /// Index into the envelope's points of the longest braking time.
    pub braking_time_at: usize,
    /// Index of the highest (design-point) peak.
    pub peak_pressure_at: usize,
    /// Where that peak comes from.
    pub peak_source: PeakSource,
    /// Design points whose peak equals it (to 1e-9): more than one is a tie, which no single
    /// point sets (the supply pressure at a stall is the same at every load).
    pub peak_ties: usize,
}

/// How the envelope was covered.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Coverage {
    /// Points the last search round simulated every design at.
    pub searched_points: usize,
    /// Points the answer was verified at (design points and real-oil checks).
    pub checked_points: usize,
    /// Masses checked, kg.
    pub masses_kg: Vec<f64>,
    /// Masses scanned per direction at the worst parameter set (intervals only), kg.
    pub scanned_masses_kg: Vec<f64>,
    /// Rounds of the outer approximation.
    pub rounds: usize,
}

/// The real-oil check: the design with realistic physics at its worst point.
#[derive(Debug, Clone, PartialEq)]
pub struct Realistic {
    /// The design's evaluation with realistic physics.
    pub evaluation: Evaluation,
    /// The envelope point checked: the design's worst.
    pub at: Point,
    /// The check does not decide feasibility (`allow_cavitation`).
    pub waived: bool,
}

/// Fragility of the recommended design.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Robustness {
    /// Worst-case braking time of the design itself, s.
    pub braking_time_s: f64,
    /// Max − min of the worst-case braking time over the design and its neighbours, s.
    pub braking_time_spread_s: f64,
    /// The worst braking time in the neighbourhood, s.
    pub worst_braking_time_s: f64,
    /// The worst peak in the neighbourhood, Pa.
    pub worst_peak_pressure_pa: f64,
    /// Neighbours simulated (±step of each free variable).
    pub neighbours: usize,
    /// Designs within 1 % of the best compared (the recommended one has the smallest spread).
    pub candidates: usize,
    /// The quantity the spread is measured on, the objective's: `braking_time` or
    /// `steady_speed`.
    pub objective: &'static str,
    /// The objective at the design (s or m/s), its worst in the neighbourhood (the longest
    /// braking time, the slowest speed) and its spread (max − min).
    pub objective_value: f64,
    /// The objective's worst value over the design and its neighbours, s or m/s.
    pub objective_worst: f64,
    /// The objective's spread (max − min) over the design and its neighbours, s or m/s.
    pub objective_spread: f64,
    /// The best design by the objective, when the least fragile one was recommended instead:
    /// its objective and spread on the points searched.
    pub best_by_objective: Option<Alternative>,
}

/// The design the fragility rule passed over: the best by the objective.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Alternative {
    /// The alternative design.
    pub design: Design,
    /// Its objective (s or m/s) and spread, and the recommended design's on the same points.
    pub objective_value: f64,
    /// Its spread (max − min), s or m/s.
    pub objective_spread: f64,
    /// The recommended design's objective, s or m/s.
    pub recommended_value: f64,
    /// The recommended design's spread, s or m/s.
    pub recommended_spread: f64,
    /// The best design sits on the stroke margin (the test scenario sets it).
    pub at_stroke_margin: bool,
}

/// Monte Carlo check of the recommended design.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Reliability {
    /// Monte Carlo draws.
    pub samples: usize,
    /// The fraction of draws whose peak exceeds pmax.
    pub exceedance_probability: f64,
    /// Wilson score interval, 95 %.
    pub exceedance_ci95: [f64; 2],
    /// The braking time's median over the draws, s.
    pub braking_time_p50_s: f64,
    /// The braking time's 95th percentile over the draws, s.
    pub braking_time_p95_s: f64,
    /// Samples whose run failed (counted as exceedances).
    pub failed: usize,
    /// The seed of the space-filling sample and the Monte Carlo draws.
    pub seed: u64,
    /// Histogram of the samples' braking times, s (for the report; failed runs are not in it).
    #[serde(skip)]
    pub braking_time_histogram: Histogram,
    /// Histogram of the samples' peak pressures, Pa.
    #[serde(skip)]
    pub peak_pressure_histogram: Histogram,
}

/// A violated limit and the point where it is worst.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PointViolation {
    /// The summed relative violation of the limits (0: feasible).
    pub violation: Violation,
    /// Label of the point (`None` for a single-point envelope).
    pub at: Option<String>,
}

/// The answer over an envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustResult {
    /// The optimizer's answer, with `best` and `baseline` their worst cases over the envelope's
    /// design points (for one point: that point's run) and the evaluations of every round.
    pub result: OptimizeResult,
    /// Every point checked (design points, then real-oil checks).
    pub envelope: Envelope,
    /// The recommended design at each point of `envelope`.
    pub points: Vec<Evaluation>,
    /// The worst case over the design points (`None`: no design).
    pub worst: Option<Worst>,
    /// The baseline at each point of `envelope` (empty for one point or without a baseline),
    /// and its worst case there: the two designs compared at the same points.
    pub baseline_points: Vec<Evaluation>,
    /// The same for the baseline (`None`: none).
    pub baseline_worst: Option<Worst>,
    /// How the envelope was covered.
    pub coverage: Coverage,
    /// The design with realistic physics at its worst point (`None`: not checked).
    pub realistic: Option<Realistic>,
    /// Fragility at ±1 % of each free variable (±0.5 ms of the response time).
    pub robustness: Option<Robustness>,
    /// With `--samples`: the Monte Carlo check.
    pub reliability: Option<Reliability>,
    /// The Monte Carlo samples' outcomes with their global indices (only the shard's with
    /// [`super::RobustSettings::sample_shard`]; empty without samples).
    pub samples: Vec<(usize, SampleOutcome)>,
    /// What needs the user's attention ([`super::Level::Warning`]).
    pub warnings: Vec<Advice>,
    /// Context and all-clears ([`super::Level::Note`]).
    pub notes: Vec<Advice>,
    /// The limits the answer sits on.
    pub active_limits: Vec<ActiveLimit>,
    /// Every unmet limit (empty when feasible).
    pub violations: Vec<PointViolation>,
    /// The answer at its highest-peak design point again, with the braking position and the
    /// friction changed (`crate::duty`).
    pub duty: crate::duty::DutyChecks,
    /// Where the simulations went.
    pub simulations: Simulations,
}

/// The simulations of an optimisation by step; they add up to
/// [`OptimizeResult::evaluations`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Simulations {
    /// The baseline and the search rounds (each round's check over the envelope included).
    pub search: usize,
    /// The fragility rule: the neighbours of the designs near the best.
    pub fragility: usize,
    /// The frontier's rows searched at their own speed.
    pub frontier: usize,
    /// The proof of the answer: the other basins re-judged, the envelope's worst case, the
    /// real-oil check and the scenario's checks (braking position, friction).
    pub proof: usize,
    /// The Monte Carlo check (`--samples`).
    pub monte_carlo: usize,
    /// All simulations.
    pub total: usize,
}
