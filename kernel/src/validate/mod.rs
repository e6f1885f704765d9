//! Validation of the model against a measured time series (paper §4, SPEC §3
//! "validate / calibrate"); calibration of uncertain parameters against the same figures is
//! `advisor::calibrate` (a layer above this crate).
//!
//! The scenario is simulated once with dense output kept; the model is evaluated at the
//! measured instants by the integrator's own interpolant ([`Simulation::state_at`]), so the
//! measured time base need not match the solver's. Per measured signal (paper eqs. 13–14):
//!
//! ```text
//! RMSE  = √( Σᵢ (Y_exp,i − Y_model,i)² / n )                         (13)
//! RRMSE = 100 · RMSE / ( Σᵢ |Y_exp,i| / n )    [%]                    (14)
//! ```
//!
//! The paper divides by the plain mean of the measured values; we divide by the mean of
//! their **absolute** values, because velocity, friction and spool position change sign and
//! their plain mean can be ~0 however good the fit. When the mean |measured| is at or below the
//! signal's resolution floor ([`Signal::floor`]) RRMSE is not defined and reported as `None`
//! with a note. Rating bands (paper §4, after its ref. \[32\]): RRMSE < 10 % excellent, < 20 %
//! good, < 30 % fair, else poor.
//!
//! If the measured file runs past the simulated run, the run is repeated with `end_time` set to
//! the last measured time. No I/O here: the measured text is parsed by [`measured`].

pub mod measured;

use crate::model::actuator::State;
use crate::problem::{Field, InputError, Problem};
use crate::simulate::{simulate, Options, SimError, Simulation};
pub use measured::{parse_measured, Channel, Measured, MeasuredError, Signal};

pub use crate::numerics::accuracy::Rating;

/// Goodness of fit of one signal.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SignalFit {
    /// The measured signal compared.
    #[serde(skip)]
    pub signal: Signal,
    /// Eq. 13, SI unit of the signal.
    pub rmse: f64,
    /// Eq. 14 with mean |measured|, %; `None` when that mean is ~0.
    pub rrmse_percent: Option<f64>,
    /// The quality in words (RRMSE below 10, 20, 30 %; `None`: no samples).
    pub rating: Option<Rating>,
    /// Measured samples compared.
    pub samples: usize,
    /// Mean |measured|, the RRMSE denominator.
    pub mean_abs_measured: f64,
    /// Why the comparison is limited, if it is.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// The model sampled at the measured instants: one vector per measured channel, same order.
#[derive(Debug, Clone)]
pub struct ModelSeries {
    /// The model's values at the measured times, one series per signal.
    pub values: Vec<Vec<f64>>,
    /// The model's run.
    pub sim: Simulation,
}

/// Simulate `problem` and evaluate the model at every measured sample time.
pub fn model_at(problem: &Problem, measured: &Measured) -> Result<ModelSeries, SimError> {
    let opts = Options { keep_steps: true };
    let mut sim = simulate(problem, &opts)?;
    let t_last = measured.last_time();
    if t_last > sim.end_time_s + time_slack(sim.end_time_s) {
        let mut longer = problem.clone();
        longer.set_value("end_time", Some(t_last)).map_err(|e| {
            InputError::bad(
                Field::key("time_s"),
                format!("the measured series runs to {t_last} s, longer than a run can be ({e})"),
            )
        })?;
        sim = simulate(&longer, &opts)?;
    }
    let end = sim.end_time_s;
    let mut values = Vec::with_capacity(measured.channels.len());
    for ch in &measured.channels {
        let mut v = Vec::with_capacity(ch.time_s.len());
        for &t in &ch.time_s {
            let te = if t > end && t <= end + time_slack(end) {
                end
            } else {
                t
            };
            let y: State = sim.state_at(te).ok_or_else(|| {
                SimError::Input(InputError::bad(
                    Field::key("time_s"),
                    format!("{t} s lies outside the simulated run (0 … {end} s)"),
                ))
            })?;
            v.push(ch.signal.of(&sim.row(te, &y)));
        }
        values.push(v);
    }
    Ok(ModelSeries { values, sim })
}

fn time_slack(t: f64) -> f64 {
    1e-9 * (1.0 + t.abs())
}

/// RMSE, RRMSE and rating of one signal (eqs. 13–14).
pub(crate) fn fit_signal(signal: Signal, measured: &[f64], model: &[f64]) -> SignalFit {
    let n = measured.len().min(model.len());
    let rmse = crate::numerics::accuracy::rmse(&measured[..n], &model[..n]);
    let mean_abs = crate::numerics::accuracy::mean_abs(&measured[..n]);
    let (rrmse_percent, note) = if mean_abs > signal.floor() {
        (Some(100.0 * rmse / mean_abs), None)
    } else {
        (
            None,
            Some(format!(
                "mean |measured| {mean_abs:.3e} is ~0 (≤ {:.0e}): RRMSE undefined",
                signal.floor()
            )),
        )
    };
    SignalFit {
        signal,
        rmse,
        rrmse_percent,
        rating: rrmse_percent.map(Rating::of),
        samples: n,
        mean_abs_measured: mean_abs,
        note,
    }
}

/// Goodness of fit of every measured signal against the model series.
pub fn compare(measured: &Measured, model: &ModelSeries) -> Vec<SignalFit> {
    measured
        .channels
        .iter()
        .zip(&model.values)
        .map(|(ch, m)| fit_signal(ch.signal, &ch.value, m))
        .collect()
}

/// A validation: the fit figures and the model series they came from.
#[derive(Debug, Clone)]
pub struct Validation {
    /// The comparison of each measured signal.
    pub signals: Vec<SignalFit>,
    /// The model's series.
    pub model: ModelSeries,
}

/// Simulate `problem` and compare it with `measured`.
pub fn validate(problem: &Problem, measured: &Measured) -> Result<Validation, SimError> {
    let model = model_at(problem, measured)?;
    Ok(Validation {
        signals: compare(measured, &model),
        model,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmse_uses_mean_of_absolute_values() {
        let f = fit_signal(Signal::Velocity, &[1.0, -1.0], &[1.1, -0.9]);
        assert!((f.rmse - 0.1).abs() < 1e-12);
        assert!((f.rrmse_percent.unwrap() - 10.0).abs() < 1e-9);
        assert_eq!(f.rating, Some(Rating::Good));
        let z = fit_signal(Signal::Velocity, &[0.0, 0.0], &[0.1, 0.0]);
        assert!(z.rrmse_percent.is_none() && z.note.is_some());
    }
}
