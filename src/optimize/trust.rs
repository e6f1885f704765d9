//! The local phase's step: local models fitted to the evaluated designs, and a trust-region
//! subproblem solved as a convex QP (Clarabel, through [`crate::numerics::qp`]).
//!
//! Around the current centre `c` (unit-cube coordinates) and for a radius Δ, every evaluated
//! design with `‖u − c‖∞ ≤ 2Δ` enters the fit, by least squares through the centre's own value,
//!
//! ```text
//! objective   m_f(c + s) = f(c) + gᵀs + ½ sᵀHs      (quadratic; linear while points are few)
//! constraint  m_k(c + s) = g_k(c) + a_kᵀs             (linear, one per constraint, g_k ≤ 0)
//! ```
//!
//! and the step solves the elastic (ℓ₁) subproblem, an SQP step in the manner of Fletcher's
//! Sℓ₁QP that stays well posed when the linearised constraints cannot all be met inside the
//! trust region:
//!
//! ```text
//! minimise  gᵀs + ½ sᵀH₊s + ρ Σ t_k
//! subject to  g_k(c) + a_kᵀs + β ≤ t_k,  t_k ≥ 0,  |s_j| ≤ Δ,  0 ≤ c_j + s_j ≤ 1
//! ```
//!
//! with a small back-off β = 1e-4 so that a step aimed at an active limit lands inside it.
//! `H₊` is `H` with its negative eigenvalues set to zero: the QP must be convex, and along a
//! direction of negative curvature the model is then linear, so a slope there carries the step to
//! the trust-region bound, where the minimiser of the true model lies too. The objective is normalised by `|f(c)|`, so ρ weighs a unit of
//! normalised violation (e.g. 100 % of pmax) against 100 % of the objective. Whether the step is
//! taken is decided outside, on the simulated design, by the feasibility rules: the models only
//! propose.
//!
//! Reference: Conn, Scheinberg & Vicente, *Introduction to Derivative-Free Optimization* (SIAM,
//! 2009), ch. 10–11 (model-based trust-region methods); Fletcher, *Practical Methods of
//! Optimization* (1987), §12.4 (Sℓ₁QP).

use crate::numerics::qp::quadratic_program;
use nalgebra::{DMatrix, DVector};

/// Penalty weight of the elastic variables, per unit of normalised violation.
const RHO: f64 = 100.0;
/// The step aims this far inside each linearised constraint (normalised units, 100 ppm of the
/// limit): a step aimed exactly at an active limit lands on either side of it by the model's and
/// the integration's error, and a design violating by 1e-8 loses to every feasible one. With the
/// converged kernel the steady speed at a fixed opening varies with the response time
/// alone by up to 2.5e-5 of v_req (47 kg, 20.63 MPa: 2.54e-5 at t_sp = 20 ms); at 1e-5 half the
/// steps along the speed limit were rejected as infeasible by less than that, and the warm start
/// needed 15 simulations to the 1 % band instead of 5 (benches/optimize_peers.rs).
pub(super) const BACKOFF: f64 = 1e-4;

/// A local model `m(c + s) = value + gradᵀs + ½ sᵀ hess s`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct LocalModel {
    pub value: f64,
    pub grad: Vec<f64>,
    pub hess: DMatrix<f64>,
}

/// Fit a local model through `(center, value)` to `samples` (points and values; a sample exactly
/// at the centre is skipped, one within rounding of it stays as a near-zero row). Coordinates are scaled by `radius`; directions the
/// points do not span get a zero slope (minimum-norm least squares). A full quadratic needs
/// 1.5 times as many points as it has terms and points that determine every term; otherwise (or
/// with `quadratic == false`) the model is linear. `None` with fewer points than dimensions.
pub(super) fn fit(
    samples: &[(&[f64], f64)],
    center: &[f64],
    value: f64,
    radius: f64,
    quadratic: bool,
) -> Option<LocalModel> {
    let d = center.len();
    let rows: Vec<(Vec<f64>, f64)> = samples
        .iter()
        .filter(|(u, _)| *u != center)
        .map(|(u, y)| {
            let z: Vec<f64> = u
                .iter()
                .zip(center)
                .map(|(a, c)| (a - c) / radius)
                .collect();
            (z, y - value)
        })
        .collect();
    if rows.len() < d {
        return None;
    }
    let n_quad = d * (d + 1) / 2;
    let full = quadratic && 2 * rows.len() >= 3 * (d + n_quad);
    // A quadratic the points do not determine (e.g. all off-centre points on one line) is not
    // fitted: its minimum-norm solution would trade slope for curvature arbitrarily.
    let (coef, quad) = match full.then(|| solve(&rows, d, true)).flatten() {
        Some((c, true)) => (c, true),
        _ => (solve(&rows, d, false)?.0, false),
    };
    let grad = (0..d).map(|j| coef[j] / radius).collect();
    let mut hess = DMatrix::zeros(d, d);
    if quad {
        for k in 0..n_quad {
            let (p, q) = pair(d, k);
            let h = coef[d + k] / (radius * radius);
            hess[(p, q)] = h;
            hess[(q, p)] = h;
        }
    }
    Some(LocalModel { value, grad, hess })
}

/// Least squares for the slope (and, with `quad`, the curvature) terms; the flag says whether the
/// columns had full rank. Unspanned directions get zero (minimum-norm solution).
fn solve(rows: &[(Vec<f64>, f64)], d: usize, quad: bool) -> Option<(DVector<f64>, bool)> {
    let n_quad = d * (d + 1) / 2;
    let cols = d + if quad { n_quad } else { 0 };
    let a = DMatrix::from_fn(rows.len(), cols, |i, k| {
        let z = &rows[i].0;
        if k < d {
            z[k]
        } else {
            let (p, q) = pair(d, k - d);
            if p == q {
                0.5 * z[p] * z[p]
            } else {
                z[p] * z[q]
            }
        }
    });
    let y = DVector::from_iterator(rows.len(), rows.iter().map(|r| r.1));
    let svd = a.svd(true, true);
    let tol = svd.singular_values.max() * 1e-8;
    let rank = svd.singular_values.iter().filter(|s| **s > tol).count();
    let coef = svd.solve(&y, tol).ok()?;
    coef.iter()
        .all(|c| c.is_finite())
        .then_some((coef, rank == cols))
}

/// The `k`-th pair `(p, q)`, `p ≤ q`, in row order of the upper triangle.
fn pair(d: usize, mut k: usize) -> (usize, usize) {
    for p in 0..d {
        let len = d - p;
        if k < len {
            return (p, p + k);
        }
        k -= len;
    }
    unreachable!("pair index beyond the triangle")
}

/// The symmetric matrix with the negative eigenvalues of `h` set to zero.
fn positive_part(h: &DMatrix<f64>) -> DMatrix<f64> {
    let eig = h.clone().symmetric_eigen();
    let lam = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0)));
    let p = &eig.eigenvectors * lam * eig.eigenvectors.transpose();
    // Exact symmetry for the solver.
    (&p + p.transpose()) * 0.5
}

/// The trust-region step from `center` (module header); `None` when the QP solver fails.
pub(super) fn step(
    objective: &LocalModel,
    constraints: &[LocalModel],
    center: &[f64],
    delta: f64,
) -> Option<Vec<f64>> {
    let d = center.len();
    let m = constraints.len();
    let scale = objective.value.abs().max(1e-12);
    let n = d + m;
    let h = positive_part(&objective.hess) / scale;
    let p = DMatrix::from_fn(n, n, |i, j| if i < d && j < d { h[(i, j)] } else { 0.0 });
    let mut q: Vec<f64> = objective.grad.iter().map(|g| g / scale).collect();
    q.extend(std::iter::repeat_n(RHO, m));
    let mut a = Vec::new();
    let mut b = Vec::new();
    for (k, c) in constraints.iter().enumerate() {
        let mut row = c.grad.clone();
        row.resize(n, 0.0);
        row[d + k] = -1.0;
        a.push(row);
        b.push(-c.value - BACKOFF);
        let mut t = vec![0.0; n];
        t[d + k] = -1.0;
        a.push(t);
        b.push(0.0);
    }
    for j in 0..d {
        let mut up = vec![0.0; n];
        up[j] = 1.0;
        a.push(up);
        b.push(delta.min(1.0 - center[j]).max(0.0));
        let mut down = vec![0.0; n];
        down[j] = -1.0;
        a.push(down);
        b.push(delta.min(center[j]).max(0.0));
    }
    let sol = quadratic_program(&p, &q, &a, &b).ok()?;
    let s: Vec<f64> = sol.x[..d].to_vec();
    s.iter().all(|v| v.is_finite()).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_fit_recovers_an_exact_quadratic() {
        // f = 1 + 2x − y + 3x² + xy + 0.5y² around c = (0.3, 0.6).
        let f = |u: &[f64]| {
            let (x, y) = (u[0], u[1]);
            1.0 + 2.0 * x - y + 3.0 * x * x + x * y + 0.5 * y * y
        };
        let c = [0.3, 0.6];
        let pts: Vec<Vec<f64>> = (0..5)
            .flat_map(|i| (0..5).map(move |j| vec![0.2 + 0.05 * i as f64, 0.5 + 0.05 * j as f64]))
            .collect();
        let samples: Vec<(&[f64], f64)> = pts.iter().map(|p| (p.as_slice(), f(p))).collect();
        let m = fit(&samples, &c, f(&c), 0.1, true).unwrap();
        // ∇f = (2 + 6x + y, −1 + x + y), H = [[6, 1], [1, 1]].
        assert!((m.grad[0] - (2.0 + 1.8 + 0.6)).abs() < 1e-9, "{:?}", m.grad);
        assert!((m.grad[1] - (-1.0 + 0.9)).abs() < 1e-9);
        assert!((m.hess[(0, 0)] - 6.0).abs() < 1e-8);
        assert!((m.hess[(0, 1)] - 1.0).abs() < 1e-8);
        assert!((m.hess[(1, 1)] - 1.0).abs() < 1e-8);
    }

    #[test]
    fn few_points_give_a_linear_model_with_zero_slope_where_unspanned() {
        // Points only along x: the slope in y is unknown and must come out zero.
        let pts = [vec![0.6, 0.5], vec![0.4, 0.5]];
        let samples: Vec<(&[f64], f64)> = pts.iter().map(|p| (p.as_slice(), 2.0 * p[0])).collect();
        let m = fit(&samples, &[0.5, 0.5], 1.0, 0.1, true).unwrap();
        assert!((m.grad[0] - 2.0).abs() < 1e-12);
        assert_eq!(m.grad[1], 0.0);
        assert_eq!(m.hess, DMatrix::zeros(2, 2));
        assert!(fit(&samples[..1], &[0.5, 0.5], 1.0, 0.1, true).is_none());
    }

    #[test]
    fn step_minimises_inside_the_box_and_respects_a_linear_constraint() {
        // f = (x − 0.9)² + (y − 0.9)² from c = (0.5, 0.5), constraint x ≤ 0.6 (g = x − 0.6).
        let c = [0.5, 0.5];
        let obj = LocalModel {
            value: 0.32,
            grad: vec![-0.8, -0.8],
            hess: DMatrix::from_diagonal_element(2, 2, 2.0),
        };
        let s = step(&obj, &[], &c, 0.2).unwrap();
        assert!(
            (s[0] - 0.2).abs() < 1e-6 && (s[1] - 0.2).abs() < 1e-6,
            "{s:?}"
        );
        let s = step(&obj, &[], &c, 1.0).unwrap();
        assert!(
            (s[0] - 0.4).abs() < 1e-6 && (s[1] - 0.4).abs() < 1e-6,
            "{s:?}"
        );
        let g = LocalModel {
            value: -0.1,
            grad: vec![1.0, 0.0],
            hess: DMatrix::zeros(2, 2),
        };
        let s = step(&obj, &[g], &c, 1.0).unwrap();
        assert!(
            (s[0] - (0.1 - BACKOFF)).abs() < 1e-7 && (s[1] - 0.4).abs() < 1e-6,
            "{s:?}"
        );
    }

    #[test]
    fn infeasible_centre_steps_towards_feasibility_and_negative_curvature_is_dropped() {
        // Violated constraint g = 0.3 − y (needs y ≥ 0.8 from y = 0.5): the elastic step goes as
        // far as the radius allows towards it, even against a mild objective slope.
        let c = [0.5, 0.5];
        let obj = LocalModel {
            value: 1.0,
            grad: vec![0.0, 0.1],
            hess: DMatrix::from_diagonal(&DVector::from_vec(vec![-4.0, 0.0])),
        };
        let g = LocalModel {
            value: 0.3,
            grad: vec![0.0, -1.0],
            hess: DMatrix::zeros(2, 2),
        };
        let s = step(&obj, &[g], &c, 0.1).unwrap();
        assert!((s[1] - 0.1).abs() < 1e-6, "{s:?}");
        // The negative curvature in x is dropped and x has no slope, so the step in x is zero: a
        // non-convex P would make the "solution" arbitrary (Clarabel may call it solved).
        assert!(s[0].abs() < 1e-6, "{s:?}");
        let h = DMatrix::from_diagonal(&DVector::from_vec(vec![-4.0, 1.0]));
        let hp = positive_part(&h);
        let want = DMatrix::from_diagonal(&DVector::from_vec(vec![0.0, 1.0]));
        assert!((hp - want).abs().max() < 1e-12);
    }
}
