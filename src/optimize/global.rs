//! The global phase's first sample: a seeded Latin hypercube per searched subspace (plus the
//! baseline's corner of each subspace the warm start did not begin in), which the infill
//! (module `infill`) simulates first and builds its models on.
//!
//! Reference: McKay, Beckman & Conover, *Technometrics* 21 (1979) 239–245 (Latin hypercube).

use super::subspace::Subspace;
use super::{Evaluation, Var};

/// SplitMix64: a small seeded generator for the sample (reproducible, no dependency).
pub(crate) struct SplitMix(pub(crate) u64);
impl SplitMix {
    /// The next number, uniform in [0, 1).
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Latin hypercube sample of `n` points in `dim` dimensions.
fn latin_hypercube(n: usize, dim: usize, rng: &mut SplitMix) -> Vec<Vec<f64>> {
    let mut pts = vec![vec![0.0; dim]; n];
    for j in 0..dim {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let k = (rng.next_f64() * (i + 1) as f64) as usize;
            perm.swap(i, k.min(i));
        }
        for (i, p) in pts.iter_mut().enumerate() {
            p[j] = (perm[i] as f64 + rng.next_f64()) / n as f64;
        }
    }
    pts
}

/// A Latin hypercube of `n` points in the `dim`-dimensional unit cube from its own generator
/// seeded with `seed` (reproducible): the starts of `control`'s search.
pub(crate) fn seeded_latin_hypercube(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    latin_hypercube(n, dim, &mut SplitMix(seed))
}

/// A point of the sample: its subspace (index) and unit-cube coordinates.
pub(super) type Candidate = (usize, Vec<f64>);

/// The sample: `max(samples_per_var · dim, 2·dim + 1)` Latin-hypercube points per subspace, from
/// one generator seeded with `seed`, and the baseline's corner (its opening, t_sp = 0, throttles
/// and relief at their lower bounds) of every subspace but `warm` (where the warm start began
/// from the baseline itself; `None` when it did not run).
pub(super) fn candidates(
    subspaces: &[Subspace],
    seed: u64,
    samples_per_var: usize,
    baseline: Option<&Evaluation>,
    warm: Option<usize>,
) -> Vec<Candidate> {
    let mut rng = SplitMix(seed);
    let mut out = Vec::new();
    for (si, sub) in subspaces.iter().enumerate() {
        let dim = sub.dim();
        let n = (samples_per_var * dim).max(2 * dim + 1);
        out.extend(
            latin_hypercube(n, dim, &mut rng)
                .into_iter()
                .map(|u| (si, u)),
        );
        if let (Some(b), true) = (baseline, warm != Some(si)) {
            let x: Vec<f64> = sub
                .space
                .vars
                .iter()
                .map(|&(var, lo, _)| match var {
                    Var::Opening => b.design.opening_m,
                    Var::ResponseTime => 0.0,
                    _ => lo,
                })
                .collect();
            out.push((si, sub.space.encode(&x)));
        }
    }
    out
}
