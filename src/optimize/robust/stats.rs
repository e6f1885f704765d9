//! Statistics of the Monte Carlo check: the Wilson score interval of an exceedance probability
//! and quantiles of sorted samples.

/// z of the two-sided 95 % normal interval.
const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval for `k` successes of `n` at 95 %.
pub fn wilson95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = Z95;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / den;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    [(c - h).max(0.0), (c + h).min(1.0)]
}

/// The `q` quantile (0..1) of sorted values, linear interpolation.
pub(in crate::optimize) fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_hand_values() {
        // 0 of 100: [0, 3.70 %]; 5 of 100: [2.15 %, 11.2 %] (z = 1.96).
        let [a, b] = wilson95(0, 100);
        assert!(a.abs() < 1e-9 && (b - 0.0370).abs() < 1e-4, "{a} {b}");
        let [a, b] = wilson95(5, 100);
        assert!(
            (a - 0.0215).abs() < 1e-4 && (b - 0.1118).abs() < 1e-4,
            "{a} {b}"
        );
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert!((quantile(&v, 0.95) - 4.8).abs() < 1e-12);
    }
}
