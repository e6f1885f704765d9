//! Small dense linear algebra for the Newton iterations.

use nalgebra::SMatrix;

/// Inverse of a small dense matrix by Gauss–Jordan elimination with partial pivoting, on plain
/// row-major arrays so that the fixed-size loops unroll. With two to four solves per
/// factorisation, a matrix-vector product (independent multiply-adds) is cheaper than serial
/// triangular substitutions. `None` when the matrix is singular or not finite.
pub fn dense_inverse<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    let mut a = [[0.0; N]; N];
    let mut inv = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = m[(i, j)];
        }
        inv[i][i] = 1.0;
    }
    for k in 0..N {
        let mut p = k;
        let mut best = a[k][k].abs();
        for (i, row) in a.iter().enumerate().skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        a.swap(k, p);
        inv.swap(k, p);
        let d = 1.0 / a[k][k];
        for j in 0..N {
            a[k][j] *= d;
            inv[k][j] *= d;
        }
        let (ak, ik) = (a[k], inv[k]);
        for i in 0..N {
            let l = a[i][k];
            // Iteration matrices of physical models are sparse: skip zero multipliers.
            if i != k && l != 0.0 {
                for j in 0..N {
                    a[i][j] -= l * ak[j];
                    inv[i][j] -= l * ik[j];
                }
            }
        }
    }
    Some(SMatrix::<f64, N, N>::from_fn(|i, j| inv[i][j]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix3;

    #[test]
    fn inverse_of_a_matrix_that_needs_pivoting() {
        let m = Matrix3::new(0.0, 2.0, 1.0, 1.0, 0.0, 3.0, 4.0, 1.0, 0.0);
        let inv = dense_inverse(&m).unwrap();
        assert!((inv * m - Matrix3::identity()).norm() < 1e-14);
        assert!(
            dense_inverse(&Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0)).is_none()
        );
    }
}
