//! Quality of a fit: R², RMSE and RRMSE (paper eqs. 13–14) with the paper's rating bands, and
//! the maximum absolute error — on cross-validated predictions, so that they say how well the
//! model predicts points it was not fitted on.
//!
//! * `RMSE = √(Σ (y_i − ŷ_i)² / n)` (eq. 13)
//! * `RRMSE = 100 · RMSE / mean(|y|)` in % (eq. 14; the paper divides by the mean of the
//!   measured values, here their absolute values so that a response crossing zero cannot make
//!   the mean vanish)
//! * rating (paper §4, after its ref. \[32\]): < 10 % excellent, < 20 % good, < 30 % fair, else poor
//! * `R² = 1 − Σ (y − ŷ)² / Σ (y − ȳ)²` of the in-sample fit.

use serde::{Deserialize, Serialize};

pub use crate::numerics::accuracy::{rmse, rrmse_pct, Rating};

/// Coefficient of determination.
pub(crate) fn r_squared(y: &[f64], yhat: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    let ss_tot: f64 = y.iter().map(|v| (v - mean) * (v - mean)).sum();
    let ss_res: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b) * (a - b)).sum();
    if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else if ss_res == 0.0 {
        1.0
    } else {
        f64::NEG_INFINITY
    }
}

/// Quality figures of one fitted model (stored in the model file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quality {
    /// Number of data points fitted.
    pub n: usize,
    /// R² of the in-sample fit.
    pub r2: f64,
    /// In-sample RMSE (response units).
    pub rmse: f64,
    /// How the cross-validated figures were obtained: "leave-one-out" or "k-fold (k = 10)",
    /// with the inputs whose inner levels were left out too ("leave-one-out + levels of
    /// steady_speed_m_s, mass_kg").
    pub cv: String,
    /// Cross-validated RMSE (response units).
    pub cv_rmse: f64,
    /// Cross-validated RRMSE in % (eq. 14).
    pub cv_rrmse_pct: f64,
    /// Rating band of `cv_rrmse_pct`.
    pub rating: Rating,
    /// Largest cross-validated absolute error (response units).
    pub cv_max_abs_error: f64,
}

impl Quality {
    /// Figures from the data `y`, in-sample predictions `fit` and cross-validated predictions
    /// `cv` (row, prediction: a row may be predicted by several folds).
    pub(crate) fn new(y: &[f64], fit: &[f64], cv: &[(usize, f64)], method: String) -> Self {
        let (cv_rmse, cv_rrmse_pct, cv_max_abs_error) = cv_figures(y, cv);
        Self {
            n: y.len(),
            r2: r_squared(y, fit),
            rmse: rmse(y, fit),
            cv: method,
            cv_rmse,
            cv_rrmse_pct,
            rating: Rating::of(cv_rrmse_pct),
            cv_max_abs_error,
        }
    }
}

/// RMSE, RRMSE (%) and largest absolute error of the cross-validated predictions `cv` (row,
/// prediction) against the data `y`, over every prediction.
pub(crate) fn cv_figures(y: &[f64], cv: &[(usize, f64)]) -> (f64, f64, f64) {
    let (actual, predicted): (Vec<f64>, Vec<f64>) = cv.iter().map(|&(i, v)| (y[i], v)).unzip();
    let max = actual
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    (
        rmse(&actual, &predicted),
        rrmse_pct(&actual, &predicted),
        max,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    // RMSE, RRMSE and the rating bands are `crate::numerics::accuracy`'s and tested there.
    #[test]
    fn r_squared_of_a_known_fit() {
        // Σ(y − ȳ)² = 2, Σ(y − ŷ)² = 1.
        let y = [1.0, 2.0, 3.0];
        let yh = [1.0, 2.0, 4.0];
        assert!((r_squared(&y, &yh) - 0.5).abs() < 1e-15);
    }
}
