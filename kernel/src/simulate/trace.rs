//! A run's time history on a fixed grid (SPEC §4 trace columns): the kept steps' Hermite
//! interpolant sampled at t = i·Δt, i = 0, 1, …, ⌊t_end/Δt⌋, plus the end point t_end when it is
//! off the grid.
//!
//! Bounded, so that no step can abort the process: a step must lie in (0, [`MAX_TRACE_STEP_S`]],
//! and the run may give at most [`MAX_TRACE_SAMPLES`] samples (⌊t_end/Δt⌋ + 2 ≤ the limit);
//! a finer step is refused with [`TraceError::TooManySamples`], which names the smallest step
//! this run allows. [`Simulation::trace_rows`] hands the samples out one at a time (a file
//! writer holds one row, whatever the count); [`Simulation::trace`] collects them.

use super::{Simulation, TraceRow};
use crate::limits::MAX_TRACE_SAMPLES;
use crate::spelling::{Describe, Plain, Setting, Spelling};
use crate::units::{format_quantity, Dim};

/// Coarsest trace step, s: a braking run lasts tenths of a second, so a coarser grid would not
/// show it.
pub const MAX_TRACE_STEP_S: f64 = 0.1;

/// Grid times of a trace are whole picoseconds (a trace step is far coarser); dividing the
/// rounded count gives the nearest double to the decimal time.
const TICKS_PER_S: f64 = 1e12;

/// A trace step that is refused. Messages name the setting `trace_step` through a
/// [`Spelling`] (the command line's `--trace-step`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.describe(&Plain))]
pub enum TraceError {
    /// Not in (0, [`MAX_TRACE_STEP_S`]] (zero, negative, NaN, too coarse).
    BadStep {
        /// The step asked for, s.
        step_s: f64,
    },
    /// The step would give more than `max` samples over this run.
    TooManySamples {
        /// The step asked for, s.
        step_s: f64,
        /// Samples the step would give (saturated at `u64::MAX`).
        samples: u64,
        /// The largest number of samples allowed.
        max: usize,
        /// Length of the run, s.
        run_s: f64,
        /// The smallest step this run allows, rounded up to 3 significant digits, s.
        min_step_s: f64,
    },
}

impl Describe for TraceError {
    fn describe(&self, spelling: &dyn Spelling) -> String {
        let step = |s: f64| format_quantity(s, Dim::Time);
        match *self {
            // Worded as every other out-of-range value (`InputError::OutOfRange`).
            Self::BadStep { step_s } => format!(
                "{}: {} is out of range, allowed (0, {}]",
                spelling.spell(Setting::Name("trace_step")),
                step(step_s),
                step(MAX_TRACE_STEP_S)
            ),
            Self::TooManySamples {
                step_s,
                samples,
                max,
                run_s,
                min_step_s,
            } => format!(
                "{}: {samples} samples over this run of {}, more than the {max} a trace may \
                 hold; the smallest step for this run is {}",
                spelling.spell(Setting::Value("trace_step", &step(step_s))),
                step(run_s),
                spelling.spell(Setting::Value("trace_step", &step(min_step_s))),
            ),
        }
    }
}

/// Check a trace step against its range (0, [`MAX_TRACE_STEP_S`]], before any run.
pub fn check_step(step_s: f64) -> Result<f64, TraceError> {
    if step_s > 0.0 && step_s <= MAX_TRACE_STEP_S {
        Ok(step_s)
    } else {
        Err(TraceError::BadStep { step_s })
    }
}

/// `x` rounded up to 3 significant digits.
fn ceil3(x: f64) -> f64 {
    let scale = 10f64.powi(x.log10().floor() as i32 - 2);
    (x / scale).ceil() * scale
}

/// The samples of a trace, one at a time ([`Simulation::trace_rows`]).
#[derive(Debug, Clone)]
pub struct TraceRows<'a> {
    sim: &'a Simulation,
    dt: f64,
    /// Last grid index, ⌊t_end/Δt⌋.
    n: usize,
    /// Next sample index (n + 1 is the end point).
    i: usize,
    /// Step holding the last sample's time (times only grow).
    k: usize,
    t_end: f64,
}

impl Iterator for TraceRows<'_> {
    type Item = TraceRow;

    fn next(&mut self) -> Option<TraceRow> {
        let steps = &self.sim.steps;
        if steps.is_empty() || self.i > self.n.saturating_add(1) {
            return None;
        }
        let i = self.i;
        self.i += 1;
        // On the grid, rounded to whole ticks: 0.344, not 0.34400000000000003.
        let t = if i <= self.n {
            (i as f64 * self.dt * TICKS_PER_S).round() / TICKS_PER_S
        } else {
            self.t_end
        };
        if i == self.n + 1 && (t - self.n as f64 * self.dt).abs() < 1e-12 {
            return None;
        }
        while self.k + 1 < steps.len() && steps[self.k].t1 < t {
            self.k += 1;
        }
        let s = &steps[self.k];
        let y = if t <= s.t0 { s.y0 } else { s.interpolate(t) };
        Some(self.sim.row(t, &y))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.n.saturating_add(2).saturating_sub(self.i);
        (left.saturating_sub(1), Some(left))
    }
}

impl Simulation {
    /// The trace sampled every `dt` seconds (plus the end point), from the kept steps, one
    /// sample at a time; empty when the steps were not kept. Refused when `dt` is outside its
    /// range or would give more than [`MAX_TRACE_SAMPLES`] samples over this run.
    pub fn trace_rows(&self, dt: f64) -> Result<TraceRows<'_>, TraceError> {
        check_step(dt)?;
        let t_end = self.trace_end();
        // `as` saturates: an absurd count stays absurd instead of wrapping.
        let samples = ((t_end / dt).floor() as u64).saturating_add(2);
        if samples > MAX_TRACE_SAMPLES as u64 {
            return Err(TraceError::TooManySamples {
                step_s: dt,
                samples,
                max: MAX_TRACE_SAMPLES,
                run_s: t_end,
                min_step_s: ceil3(self.finest_step(MAX_TRACE_SAMPLES)),
            });
        }
        Ok(self.rows_at(dt))
    }

    /// [`Simulation::trace_rows`] collected: at most [`MAX_TRACE_SAMPLES`] rows.
    pub fn trace(&self, dt: f64) -> Result<Vec<TraceRow>, TraceError> {
        Ok(self.trace_rows(dt)?.collect())
    }

    /// The trace at `dt`, or at the coarser step that gives `max_samples` (at most
    /// [`MAX_TRACE_SAMPLES`]) when `dt` would give more: for a figure, which needs no more
    /// points than it has pixels, and for the library's own fixed-step histories. Never fails;
    /// a `dt` that is not a positive number is taken as the finest step allowed.
    pub fn thinned_trace(&self, dt: f64, max_samples: usize) -> TraceRows<'_> {
        let finest = self.finest_step(max_samples.min(MAX_TRACE_SAMPLES));
        let step = if dt > 0.0 { dt.max(finest) } else { finest };
        self.rows_at(step)
    }

    /// End of the kept steps (0 without them).
    fn trace_end(&self) -> f64 {
        self.steps.last().map_or(0.0, |s| s.t1)
    }

    /// The finest step that gives at most `max_samples` samples over this run, with one sample
    /// of margin so that the rounding of t_end/Δt cannot push a step at or above it over.
    fn finest_step(&self, max_samples: usize) -> f64 {
        self.trace_end() / max_samples.saturating_sub(3).max(1) as f64
    }

    /// The samples at `dt`, unchecked.
    fn rows_at(&self, dt: f64) -> TraceRows<'_> {
        let t_end = self.trace_end();
        let grid = (t_end / dt).floor();
        TraceRows {
            sim: self,
            dt,
            n: if grid.is_finite() { grid as usize } else { 0 },
            i: 0,
            k: 0,
            t_end,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Problem;
    use crate::simulate::{simulate, Options};
    use crate::units::parse_quantity;

    fn kept() -> Simulation {
        simulate(&Problem::default(), &Options { keep_steps: true }).unwrap()
    }

    #[test]
    fn the_grid_holds_every_step_and_the_end() {
        let sim = kept();
        let t_end = sim.steps.last().unwrap().t1;
        // The paper's run ends at 0.61 s, on the millisecond grid: no end point of its own.
        assert_eq!(t_end, 0.61);
        assert_eq!(sim.trace(1e-3).unwrap().len(), 611);
        // Off the grid of 0.7 ms: ⌊0.61 / 0.7 ms⌋ + 1 = 872 grid points and the end point.
        let rows = sim.trace(7e-4).unwrap();
        assert_eq!(rows.len(), 873);
        assert_eq!(rows[1].time_s, 0.0007);
        // 3 × 0.7 ms is 0.0021000000000000003 in doubles; the grid is whole picoseconds.
        assert_eq!(rows[3].time_s, 0.0021);
        assert_eq!(rows.last().unwrap().time_s, t_end);
        assert!(rows.windows(2).all(|w| w[0].time_s < w[1].time_s));
        let it = sim.trace_rows(7e-4).unwrap();
        assert_eq!(it.size_hint().1, Some(rows.len()));
        // Thinned for a figure: 1 ms is coarser than 100 samples need, 1 ns is thinned to them.
        assert_eq!(sim.thinned_trace(7e-4, 100_000).count(), rows.len());
        let thin: Vec<_> = sim.thinned_trace(1e-9, 100).collect();
        assert!(thin.len() <= 100 && thin.len() > 95, "{}", thin.len());
        assert_eq!(thin.last().unwrap().time_s, t_end);
        // No steps kept: no rows.
        let bare = simulate(&Problem::default(), &Options::default()).unwrap();
        assert!(bare.trace(1e-3).unwrap().is_empty());
    }

    #[test]
    fn a_step_too_fine_for_the_run_names_the_smallest_one_that_is_accepted() {
        let sim = kept();
        let t_end = sim.steps.last().unwrap().t1;
        let e = sim.trace_rows(1e-9).unwrap_err();
        let TraceError::TooManySamples {
            samples,
            min_step_s,
            max,
            ..
        } = e
        else {
            panic!("{e}")
        };
        assert_eq!(max, MAX_TRACE_SAMPLES);
        assert_eq!(samples, (t_end / 1e-9).floor() as u64 + 2);
        // The step named, as printed, is accepted; 1 % finer is not.
        let text = format_quantity(min_step_s, Dim::Time);
        let named = parse_quantity(&text, Dim::Time).unwrap();
        assert!(sim.trace_rows(named).is_ok(), "{text}");
        assert!(sim.trace_rows(named * 0.99).is_err(), "{text}");
        let message = e.to_string();
        assert!(
            message.starts_with("trace_step = 0.001 us: ")
                && message.contains(&format!(
                    "the smallest step for this run is trace_step = {text}"
                )),
            "{message}"
        );
        // Far below a double's resolution of the run: a count, not an overflow.
        assert!(matches!(
            sim.trace_rows(5e-324),
            Err(TraceError::TooManySamples {
                samples: u64::MAX,
                ..
            })
        ));
    }

    #[test]
    fn steps_outside_the_range_are_refused_before_any_run() {
        for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY, 0.1000001] {
            assert!(
                matches!(check_step(dt), Err(TraceError::BadStep { .. })),
                "{dt}"
            );
        }
        assert_eq!(check_step(0.1), Ok(0.1));
        assert_eq!(
            TraceError::BadStep { step_s: 0.0 }.to_string(),
            "trace_step: 0 s is out of range, allowed (0, 100 ms]"
        );
    }
}
