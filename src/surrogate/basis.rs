//! Bases of the response surfaces, on inputs scaled to the unit box.
//!
//! Scaling: each input `x_i` is first transformed (`t = x` or `t = ln x`) and then mapped
//! affinely onto [-1, 1] over the data box: `u = 2 (t − t_min)/(t_max − t_min) − 1`. The map is
//! increasing, so the sign of ∂f/∂x_i is the sign of ∂f/∂u_i (shape constraints are imposed on
//! the latter).
//!
//! * Polynomial of total degree `d`: `f(u) = Σ_k c_k Π_i u_i^{e_ki}`, all exponent vectors with
//!   `Σ_i e_ki ≤ d` (graded order: constant, linear, quadratic, …). Derivative:
//!   `∂/∂u_j Π u_i^{e_i} = e_j u_j^{e_j−1} Π_{i≠j} u_i^{e_i}`.
//! * Radial basis functions: cubic `φ(r) = r³` with a linear tail (the polyharmonic spline;
//!   conditionally positive definite of order 2, so the linear tail and the side condition
//!   `Pᵀw = 0` make the interpolation system nonsingular for distinct, unisolvent centres;
//!   Wendland, *Scattered Data Approximation*, 2005, §8). `f(u) = Σ_j w_j φ(‖u − u_j‖) + a_0 +
//!   Σ_i a_i u_i`.

use serde::{Deserialize, Serialize};

/// How one input is transformed before the affine map onto [-1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Transform {
    /// The value as it is.
    Linear,
    /// Its natural logarithm (positive values only).
    Log,
}

impl Transform {
    pub(crate) fn apply(self, x: f64) -> f64 {
        match self {
            Self::Linear => x,
            Self::Log => x.ln(),
        }
    }

    pub(crate) fn invert(self, t: f64) -> f64 {
        match self {
            Self::Linear => t,
            Self::Log => t.exp(),
        }
    }
}

/// Affine map of one transformed input onto [-1, 1]: `u = 2 (t − lo)/(hi − lo) − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scale {
    /// The transformed value that maps to −1.
    pub lo: f64,
    /// The transformed value that maps to 1.
    pub hi: f64,
}

impl Scale {
    pub(crate) fn to_unit(self, t: f64) -> f64 {
        2.0 * (t - self.lo) / (self.hi - self.lo) - 1.0
    }

    pub(crate) fn of_unit(self, u: f64) -> f64 {
        self.lo + (u + 1.0) * 0.5 * (self.hi - self.lo)
    }
}

pub use crate::numerics::monomials::{exponents, n_terms, poly_row, poly_row_deriv};

/// Cubic radial function φ(r) = r³.
pub(crate) fn phi(r: f64) -> f64 {
    r * r * r
}

/// Euclidean distance.
pub(crate) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Value of the RBF interpolant `Σ w_j φ(‖u − c_j‖) + a_0 + Σ a_i u_i`.
pub(crate) fn rbf_eval(centers: &[Vec<f64>], weights: &[f64], tail: &[f64], u: &[f64]) -> f64 {
    let radial: f64 = centers
        .iter()
        .zip(weights)
        .map(|(c, w)| w * phi(dist(c, u)))
        .sum();
    radial + tail[0] + tail[1..].iter().zip(u).map(|(a, x)| a * x).sum::<f64>()
}

/// ∂/∂u_j of the RBF interpolant: ∂φ(‖u − c‖)/∂u_j = 3 r (u_j − c_j).
pub(crate) fn rbf_deriv(
    centers: &[Vec<f64>],
    weights: &[f64],
    tail: &[f64],
    u: &[f64],
    j: usize,
) -> f64 {
    let radial: f64 = centers
        .iter()
        .zip(weights)
        .map(|(c, w)| w * 3.0 * dist(c, u) * (u[j] - c[j]))
        .sum();
    radial + tail[1 + j]
}
