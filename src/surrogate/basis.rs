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
    Linear,
    Log,
}

impl Transform {
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Self::Linear => x,
            Self::Log => x.ln(),
        }
    }

    pub fn invert(self, t: f64) -> f64 {
        match self {
            Self::Linear => t,
            Self::Log => t.exp(),
        }
    }
}

/// Affine map of one transformed input onto [-1, 1]: `u = 2 (t − lo)/(hi − lo) − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scale {
    pub lo: f64,
    pub hi: f64,
}

impl Scale {
    pub fn to_unit(&self, t: f64) -> f64 {
        2.0 * (t - self.lo) / (self.hi - self.lo) - 1.0
    }

    pub fn from_unit(&self, u: f64) -> f64 {
        self.lo + (u + 1.0) * 0.5 * (self.hi - self.lo)
    }
}

/// All exponent vectors of `dim` variables with total degree ≤ `degree`, graded order.
pub fn exponents(dim: usize, degree: usize) -> Vec<Vec<u32>> {
    let mut out = Vec::new();
    for total in 0..=degree {
        let mut cur = vec![0u32; dim];
        fill(&mut out, &mut cur, 0, total as u32);
    }
    out
}

fn fill(out: &mut Vec<Vec<u32>>, cur: &mut Vec<u32>, i: usize, left: u32) {
    if i + 1 == cur.len() {
        cur[i] = left;
        out.push(cur.clone());
        return;
    }
    if cur.is_empty() {
        if left == 0 {
            out.push(Vec::new());
        }
        return;
    }
    for e in (0..=left).rev() {
        cur[i] = e;
        fill(out, cur, i + 1, left - e);
    }
    cur[i] = 0;
}

/// Number of terms of a total-degree-`degree` polynomial in `dim` variables: C(dim+degree, dim).
pub fn n_terms(dim: usize, degree: usize) -> usize {
    (1..=dim).fold(1usize, |acc, k| acc * (degree + k) / k)
}

/// Values of the monomials at `u`.
pub fn poly_row(terms: &[Vec<u32>], u: &[f64]) -> Vec<f64> {
    terms
        .iter()
        .map(|e| e.iter().zip(u).map(|(&k, &x)| x.powi(k as i32)).product())
        .collect()
}

/// ∂/∂u_j of the monomials at `u`.
pub fn poly_row_deriv(terms: &[Vec<u32>], u: &[f64], j: usize) -> Vec<f64> {
    terms
        .iter()
        .map(|e| {
            if e[j] == 0 {
                return 0.0;
            }
            e.iter()
                .zip(u)
                .enumerate()
                .map(|(i, (&k, &x))| {
                    if i == j {
                        k as f64 * x.powi(k as i32 - 1)
                    } else {
                        x.powi(k as i32)
                    }
                })
                .product()
        })
        .collect()
}

/// Cubic radial function φ(r) = r³.
pub fn phi(r: f64) -> f64 {
    r * r * r
}

/// Euclidean distance.
pub fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Value of the RBF interpolant `Σ w_j φ(‖u − c_j‖) + a_0 + Σ a_i u_i`.
pub fn rbf_eval(centers: &[Vec<f64>], weights: &[f64], tail: &[f64], u: &[f64]) -> f64 {
    let radial: f64 = centers
        .iter()
        .zip(weights)
        .map(|(c, w)| w * phi(dist(c, u)))
        .sum();
    radial + tail[0] + tail[1..].iter().zip(u).map(|(a, x)| a * x).sum::<f64>()
}

/// ∂/∂u_j of the RBF interpolant: ∂φ(‖u − c‖)/∂u_j = 3 r (u_j − c_j).
pub fn rbf_deriv(centers: &[Vec<f64>], weights: &[f64], tail: &[f64], u: &[f64], j: usize) -> f64 {
    let radial: f64 = centers
        .iter()
        .zip(weights)
        .map(|(c, w)| w * 3.0 * dist(c, u) * (u[j] - c[j]))
        .sum();
    radial + tail[1 + j]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn term_counts() {
        for dim in 1..=3 {
            for d in 0..=4 {
                assert_eq!(
                    exponents(dim, d).len(),
                    n_terms(dim, d),
                    "dim {dim} deg {d}"
                );
            }
        }
        assert_eq!(exponents(2, 1), vec![vec![0, 0], vec![1, 0], vec![0, 1]]);
    }

    #[test]
    fn derivative_matches_finite_difference() {
        let terms = exponents(2, 4);
        let u = [0.3, -0.7];
        for j in 0..2 {
            let d = poly_row_deriv(&terms, &u, j);
            let mut up = u;
            up[j] += 1e-6;
            let mut dn = u;
            dn[j] -= 1e-6;
            let (a, b) = (poly_row(&terms, &up), poly_row(&terms, &dn));
            for k in 0..terms.len() {
                assert!((d[k] - (a[k] - b[k]) / 2e-6).abs() < 1e-7);
            }
        }
    }
}
