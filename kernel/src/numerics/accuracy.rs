//! Model accuracy as the paper measures it (§4, eqs. 13–14), shared by `validate` (model against
//! measurements) and the surrogates (fit against held-out simulations).
//!
//! * `RMSE = √(Σ (y_i − ŷ_i)² / n)` (eq. 13)
//! * `RRMSE = 100 · RMSE / mean(|y|)` in % (eq. 14; the paper divides by the mean of the
//!   measured values, here their absolute values so that a signal crossing zero, such as a
//!   velocity, cannot make the mean vanish)
//! * rating (paper §4, after its ref. \[32\]): < 10 % excellent, < 20 % good, < 30 % fair, else poor

use serde::{Deserialize, Serialize};

/// The paper's rating band of an RRMSE.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Rating {
    /// RRMSE below 10 %.
    Excellent,
    /// RRMSE below 20 %.
    Good,
    /// RRMSE below 30 %.
    Fair,
    /// RRMSE of 30 % or more.
    Poor,
}

impl Rating {
    /// Band of an RRMSE in %.
    pub fn of(rrmse_pct: f64) -> Self {
        match rrmse_pct {
            r if r < 10.0 => Self::Excellent,
            r if r < 20.0 => Self::Good,
            r if r < 30.0 => Self::Fair,
            _ => Self::Poor,
        }
    }

    /// The name as written in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Excellent => "excellent",
            Self::Good => "good",
            Self::Fair => "fair",
            Self::Poor => "poor",
        }
    }
}

/// Root mean square of the differences (eq. 13); pairs beyond the shorter slice are ignored.
pub fn rmse(y: &[f64], yhat: &[f64]) -> f64 {
    let n = y.len().min(yhat.len()).max(1) as f64;
    (y.iter()
        .zip(yhat)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Mean of |y|.
pub(crate) fn mean_abs(y: &[f64]) -> f64 {
    y.iter().map(|v| v.abs()).sum::<f64>() / y.len().max(1) as f64
}

/// RRMSE in % (eq. 14, with mean |y|).
pub fn rrmse_pct(y: &[f64], yhat: &[f64]) -> f64 {
    100.0 * rmse(y, yhat) / mean_abs(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_bands_and_definitions() {
        // The paper's own figures: 0.19 % excellent (position), 17.49 % good (velocity).
        assert_eq!(Rating::of(0.19), Rating::Excellent);
        assert_eq!(Rating::of(17.49), Rating::Good);
        assert_eq!(Rating::of(20.0), Rating::Fair);
        assert_eq!(Rating::of(30.0), Rating::Poor);
        let y = [1.0, -3.0];
        let yhat = [2.0, -3.0];
        assert!((rmse(&y, &yhat) - (0.5f64).sqrt()).abs() < 1e-15);
        assert!((rrmse_pct(&y, &yhat) - 100.0 * 0.5f64.sqrt() / 2.0).abs() < 1e-12);
    }
}
