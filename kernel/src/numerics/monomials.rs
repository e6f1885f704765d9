//! Monomials of several variables: every exponent vector of total degree ≤ d (graded order:
//! constant, linear, quadratic, …), their values and their partial derivatives
//! (`∂/∂u_j Π u_i^{e_i} = e_j u_j^{e_j−1} Π_{i≠j} u_i^{e_i}`). The polynomial response surfaces
//! and the kriging trend are built on them.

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
