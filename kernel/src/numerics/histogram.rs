//! Histograms of a sample: equal-width bins over the sample's finite range, with the number of
//! bins from the square-root choice, `⌈√n⌉` clamped to `MIN_BINS`..=`MAX_BINS` (a rule of
//! thumb for samples of tens to thousands of values; e.g. Wand, *Am. Stat.* 51 (1997) 59–64).
//! Non-finite values are not binned but counted apart.

/// Fewest bins of a histogram of more than one distinct value.
pub(crate) const MIN_BINS: usize = 5;
/// Most bins of a histogram.
pub(crate) const MAX_BINS: usize = 30;

/// Counts of a sample in equal-width bins from `lo` to `hi`.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct Histogram {
    /// Left edge of the first bin.
    pub lo: f64,
    /// Right edge of the last bin.
    pub hi: f64,
    /// Values in each bin; bin `i` covers `[lo + i·w, lo + (i+1)·w)`, the last one closed.
    pub counts: Vec<usize>,
    /// Values not binned (NaN or infinite).
    pub non_finite: usize,
}

impl Histogram {
    /// The histogram of `values` (bins from the square-root choice; one bin when the finite
    /// values are all equal; none when there are none).
    pub fn of(values: &[f64]) -> Self {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        let non_finite = values.len() - finite.len();
        let (lo, hi) = finite
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if finite.is_empty() {
            return Self {
                lo: 0.0,
                hi: 0.0,
                counts: Vec::new(),
                non_finite,
            };
        }
        if hi <= lo {
            return Self {
                lo,
                hi,
                counts: vec![finite.len()],
                non_finite,
            };
        }
        let bins = ((finite.len() as f64).sqrt().ceil() as usize).clamp(MIN_BINS, MAX_BINS);
        let mut counts = vec![0; bins];
        for v in finite {
            let i = ((v - lo) / (hi - lo) * bins as f64) as usize;
            counts[i.min(bins - 1)] += 1;
        }
        Self {
            lo,
            hi,
            counts,
            non_finite,
        }
    }

    /// The bin edges, `counts.len() + 1` of them.
    pub fn edges(&self) -> Vec<f64> {
        let n = self.counts.len();
        (0..=n)
            .map(|i| self.lo + (self.hi - self.lo) * i as f64 / n.max(1) as f64)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_every_finite_value_once_in_its_bin() {
        // 0..=99: 100 values, √100 = 10 bins of width 9.9 over [0, 99].
        let v: Vec<f64> = (0..100).map(f64::from).collect();
        let h = Histogram::of(&v);
        assert_eq!(h.counts.len(), 10);
        assert_eq!(h.counts.iter().sum::<usize>(), 100);
        // [0, 9.9) holds 0..=9; the last, closed bin [89.1, 99] holds 90..=99.
        assert_eq!(h.counts[0], 10);
        assert_eq!(h.counts[9], 10);
        assert_eq!(h.edges().len(), 11);
        assert_eq!(h.edges()[10], 99.0);
    }

    #[test]
    fn non_finite_values_are_counted_apart_and_bins_are_clamped() {
        let h = Histogram::of(&[1.0, f64::NAN, 2.0, f64::INFINITY]);
        assert_eq!(h.non_finite, 2);
        assert_eq!(h.counts.len(), MIN_BINS);
        assert_eq!(h.counts.iter().sum::<usize>(), 2);
        let h = Histogram::of(&[3.0; 7]);
        assert_eq!(h.counts, vec![7]);
        assert!(Histogram::of(&[f64::NAN]).counts.is_empty());
        let many: Vec<f64> = (0..10_000).map(f64::from).collect();
        assert_eq!(Histogram::of(&many).counts.len(), MAX_BINS);
    }
}
