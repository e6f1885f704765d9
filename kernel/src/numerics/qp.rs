//! Linear least squares with linear inequality constraints, as a convex QP solved by Clarabel
//! (Goulart & Chen, "Clarabel: an interior-point solver for conic programs with quadratic
//! objectives", 2024).
//!
//! ```text
//! minimise ‖A c − y‖²  subject to  G c ≥ 0
//! ```
//!
//! is passed as `½ cᵀ (AᵀA) c − (Aᵀy)ᵀ c`, `−G c + s = 0`, `s ∈ ℝ₊`. Without constraints the
//! minimiser is that of the normal equations; it is computed by SVD (same minimiser, full
//! precision, and rank deficiency is detected). A constraint is reported active when its
//! multiplier exceeds 1e-6 of the largest linear-term coefficient or its slack is below 1e-8 of
//! the largest coefficient (both in the problem scaled by max |y|).
//!
//! [`quadratic_program`] is the general convex QP `min ½ xᵀPx + qᵀx, A x ≤ b` behind it, also used
//! by the optimizer's trust-region step (`optimize::trust`).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};

/// Solution of the constrained least-squares problem.
#[derive(Debug, Clone)]
pub struct LsSolution {
    /// The least-squares coefficients.
    pub coef: Vec<f64>,
    /// One flag per row of G.
    pub active: Vec<bool>,
}

/// Why a least-squares solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LsError {
    /// The matrix has fewer independent columns than unknowns.
    #[error("the design matrix has rank {rank} < {cols} coefficients (too few distinct points)")]
    RankDeficient {
        /// Numerical rank of the matrix.
        rank: usize,
        /// Number of columns (unknowns).
        cols: usize,
    },
    /// The solver failed (its message).
    #[error("the QP solver stopped with status {0}")]
    Solver(String),
}

/// Minimise ‖A c − y‖² subject to `G c ≥ 0` (rows of `g`; empty = unconstrained).
pub fn solve(a: &DMatrix<f64>, y: &[f64], g: &[Vec<f64>]) -> Result<LsSolution, LsError> {
    let cols = a.ncols();
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let tol = smax * 1e-12 * (a.nrows().max(cols) as f64);
    let rank = svd.singular_values.iter().filter(|s| **s > tol).count();
    if rank < cols {
        return Err(LsError::RankDeficient { rank, cols });
    }
    let yv = DVector::from_column_slice(y);
    let free = svd
        .solve(&yv, tol)
        .map_err(|e| LsError::Solver(e.to_string()))?;
    if g.is_empty() {
        return Ok(LsSolution {
            coef: free.iter().copied().collect(),
            active: vec![],
        });
    }
    // Scale the response so that the QP is O(1); constraints are homogeneous, so unaffected.
    let ys = y.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
    let ata = a.transpose() * a;
    let aty = a.transpose() * &yv / ys;
    let q: Vec<f64> = aty.iter().map(|v| -v).collect();
    let rows: Vec<Vec<f64>> = g
        .iter()
        .map(|row| {
            let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300);
            row.iter().map(|v| -v / norm).collect()
        })
        .collect();
    let m = g.len();
    let sol = quadratic_program(&ata, &q, &rows, &vec![0.0; m])?;
    // Active: multiplier significant against the objective's gradient scale, or slack at zero
    // against the size of the (scaled) coefficients.
    let qmax = q.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let xmax = sol.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let active = (0..m)
        .map(|i| sol.z[i] > 1e-6 * qmax || sol.s[i] < 1e-8 * xmax)
        .collect();
    let coef: Vec<f64> = sol.x.iter().map(|v| v * ys).collect();
    Ok(LsSolution { coef, active })
}

/// Primal–dual solution of a convex QP.
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// The minimiser.
    pub x: Vec<f64>,
    /// Multipliers of the rows of `A x ≤ b` (≥ 0).
    pub z: Vec<f64>,
    /// Slacks `b − A x` (≥ 0).
    pub s: Vec<f64>,
}

/// Minimise `½ xᵀ P x + qᵀ x` subject to `A x ≤ b` (rows of `a`). `P` must be symmetric
/// positive semidefinite: only its upper triangle is read, and convexity is the caller's to
/// ensure (Clarabel may report a non-convex problem as solved). Solved or almost solved, else an
/// error naming Clarabel's status; mismatched dimensions are an error too.
pub fn quadratic_program(
    p: &DMatrix<f64>,
    q: &[f64],
    a: &[Vec<f64>],
    b: &[f64],
) -> Result<QpSolution, LsError> {
    let n = q.len();
    if p.nrows() != n || p.ncols() != n || a.len() != b.len() || a.iter().any(|r| r.len() != n) {
        return Err(LsError::Solver(format!(
            "dimensions: P {}x{}, q {n}, A {} rows, b {}",
            p.nrows(),
            p.ncols(),
            a.len(),
            b.len()
        )));
    }
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for j in 0..n {
        for i in 0..=j {
            if p[(i, j)] != 0.0 {
                pi.push(i);
                pj.push(j);
                pv.push(p[(i, j)]);
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(n, n, pi, pj, pv);
    let (mut ai, mut aj, mut av) = (vec![], vec![], vec![]);
    for (r, row) in a.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            if *v != 0.0 {
                ai.push(r);
                aj.push(c);
                av.push(*v);
            }
        }
    }
    let m = a.len();
    let am = CscMatrix::new_from_triplets(m, n, ai, aj, av);
    let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(m)];
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 400,
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&pm, q, &am, b, &cones, settings)
        .map_err(|e| LsError::Solver(format!("{e:?}")))?;
    solver.solve();
    let sol = &solver.solution;
    if !matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return Err(LsError::Solver(format!("{:?}", sol.status)));
    }
    Ok(QpSolution {
        x: sol.x.clone(),
        z: sol.z.clone(),
        s: sol.s.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constrained_line_through_decreasing_data() {
        // y decreases with x; with slope >= 0 imposed the best fit is the constant mean.
        let xs = [-1.0, 0.0, 1.0];
        let a = DMatrix::from_fn(3, 2, |i, j| if j == 0 { 1.0 } else { xs[i] });
        let y = [3.0, 2.0, 1.0];
        let s = solve(&a, &y, &[vec![0.0, 1.0]]).unwrap();
        assert!((s.coef[0] - 2.0).abs() < 1e-7, "{:?}", s.coef);
        assert!(s.coef[1].abs() < 1e-7);
        assert_eq!(s.active, vec![true]);
        let f = solve(&a, &y, &[]).unwrap();
        assert!((f.coef[1] + 1.0).abs() < 1e-12);
    }
}
