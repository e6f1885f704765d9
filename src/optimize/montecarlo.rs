//! The Monte Carlo check of a recommended design, and the same check sharded
//! over the tasks of a cluster's job array.
//!
//! Sample `g` (0-based) of `n`: a mass uniform in the envelope's interval (or one of its listed
//! masses), a direction of the envelope, and every uncertain parameter uniform in its box, all
//! drawn from one SplitMix64 stream seeded by the optimizer's seed, in sample order. The draw of
//! every sample is cheap, so each shard draws the whole sequence and simulates only its own
//! samples: `g ≡ I (mod N)` for shard `I/N`, as a sharded sweep ([`crate::study::shard`]).
//!
//! From the outcomes of the `n` samples:
//!
//! * P(peak > pmax) = k / n, where k counts the samples whose peak exceeds pmax *or whose run
//!   failed* (a failure is not evidence of safety), with its Wilson score interval at 95 %
//!   (Wilson 1927: centre (p̂ + z²/2n)/(1 + z²/n), half-width z·√(p̂(1−p̂)/n + z²/4n²)/(1 + z²/n),
//!   z = 1.96);
//! * the braking-time median and 95th percentile of the successful runs (linear interpolation
//!   between order statistics).
//!
//! A shard writes a part file: the line `#advisor-part v2 kind=samples id=… shard=I/N points=n
//! format=csv version=… seed=…`, the column header `row,checksum,exceeds_pmax,peak_pressure_pa,
//! braking_time_s`, then one line per sample (`exceeds_pmax` 0 or 1; both numbers empty when
//! the run failed; numbers in Rust's shortest round-trip form, so the merge reads back the very
//! values), each with its index and checksum, and the end line with the part's checksum
//! (`crate::study::shard::PartWriter`). `advisor merge` checks the parts like a sweep's ([`crate::study::merge`]) and hands
//! the records to `ReliabilitySink`, which computes the same [`Reliability`] as the unsharded
//! run, bit for bit. Its memory is one braking time per sample (8 MB per million).

use super::envelope::{Envelope, Masses, Point, Positions, Role};
use super::global::SplitMix;
use super::robust::{quantile, wilson95, Reliability};
use super::Design;
use crate::metrics::Metrics;
use crate::numerics::histogram::Histogram;
use crate::problem::Problem;
use crate::study::merge::MergeSink;
use crate::study::rows::RowFormat;
use crate::study::shard::{fnv1a64, PartHeader, PartWriter, Shard};
use rayon::prelude::*;

/// `kind` of a Monte Carlo study's parts.
pub(crate) const SAMPLES_KIND: &str = "samples";

/// Most samples of one unsharded run (`--samples`); a sharded run may have
/// [`MAX_SHARDED_SAMPLES`].
pub(crate) const MAX_SAMPLES: usize = 100_000;
/// Most samples of a sharded Monte Carlo study (all shards together).
pub(crate) const MAX_SHARDED_SAMPLES: usize = 100_000_000;

/// Column header of a samples part, after `row`.
pub(crate) const SAMPLE_COLUMNS: &str = "exceeds_pmax,peak_pressure_pa,braking_time_s";

/// Salt of the sample stream (so that it differs from the global sample's with the same seed).
const SAMPLE_SALT: u64 = 0x005E_ED0F_CA8E;

/// What one sample's run gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleOutcome {
    /// The cycle's highest pressure (with the supply level at a stall) exceeds pmax, or the
    /// run failed.
    pub exceeds_pmax: bool,
    /// The braking peak (its distribution over the samples), `None` when the run failed.
    pub peak_pressure_pa: Option<f64>,
    /// `None` when the run failed.
    pub braking_time_s: Option<f64>,
}

impl SampleOutcome {
    fn of(run: Option<&Metrics>, pmax_pa: f64) -> Self {
        Self {
            exceeds_pmax: run.is_none_or(|m| m.rating_pressure_pa > pmax_pa),
            peak_pressure_pa: run.map(|m| m.peak_pressure_pa),
            braking_time_s: run.map(|m| m.braking_time_s),
        }
    }

    /// The record's fields after `row` (no newline).
    fn line(&self) -> String {
        let num = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        format!(
            "{},{},{}",
            u8::from(self.exceeds_pmax),
            num(self.peak_pressure_pa),
            num(self.braking_time_s)
        )
    }

    /// Read a record's fields after `row` back (as [`SampleOutcome::line`] wrote them).
    fn parse(line: &str) -> Option<Self> {
        let mut f = line.trim_end_matches(['\n', '\r']).split(',');
        let exceeds_pmax = match f.next()? {
            "0" => false,
            "1" => true,
            _ => return None,
        };
        let num = |t: &str| -> Option<Option<f64>> {
            if t.is_empty() {
                Some(None)
            } else {
                t.parse::<f64>().ok().filter(|v| v.is_finite()).map(Some)
            }
        };
        let peak_pressure_pa = num(f.next()?)?;
        let braking_time_s = num(f.next()?)?;
        (f.next().is_none() && peak_pressure_pa.is_some() == braking_time_s.is_some()).then_some(
            Self {
                exceeds_pmax,
                peak_pressure_pa,
                braking_time_s,
            },
        )
    }
}

/// The `n` sample points of the envelope, in sample order.
pub(crate) fn sample_points(base: &Problem, env: &Envelope, n: usize, seed: u64) -> Vec<Point> {
    let mut rng = SplitMix(seed ^ SAMPLE_SALT);
    let (lo, hi) = env.masses.range();
    let pick =
        |len: usize, rng: &mut SplitMix| ((rng.next_f64() * len as f64) as usize).min(len - 1);
    (0..n)
        .map(|_| {
            let mass_kg = match &env.masses {
                Masses::List { masses_kg } => masses_kg[pick(masses_kg.len(), &mut rng)],
                Masses::Interval { .. } => lo + rng.next_f64() * (hi - lo),
            };
            let direction = env.directions[pick(env.directions.len(), &mut rng)];
            let parameters = env
                .uncertain
                .iter()
                .map(|u| (u.name.clone(), u.lo + rng.next_f64() * (u.hi - u.lo)))
                .collect();
            let switch_off_m = env.positions.as_ref().map(|p| match p {
                Positions::List { positions_m } => positions_m[pick(positions_m.len(), &mut rng)],
                Positions::Interval { lo_m, hi_m } => lo_m + rng.next_f64() * (hi_m - lo_m),
            });
            Point {
                mass_kg,
                direction,
                switch_off_m,
                parameters,
                corner: None,
                physics: base.physics,
                role: Role::Design,
            }
        })
        .collect()
}

/// The outcomes of design `d` at the samples of `shard` (every sample without one), with their
/// global indices, in order; simulated in parallel.
pub(crate) fn run_samples(
    base: &Problem,
    env: &Envelope,
    d: &Design,
    pmax_pa: f64,
    (n, seed): (usize, u64),
    shard: Option<Shard>,
) -> Vec<(usize, SampleOutcome)> {
    let owned: Vec<(usize, Point)> = sample_points(base, env, n, seed)
        .into_iter()
        .enumerate()
        .filter(|(g, _)| shard.is_none_or(|s| s.owns(*g)))
        .collect();
    owned
        .par_iter()
        .map(|(g, p)| {
            let run = Envelope::scenario(base, p)
                .ok()
                .and_then(|q| super::evaluate(&q, d).metrics());
            (*g, SampleOutcome::of(run.as_ref(), pmax_pa))
        })
        .collect()
}

/// The statistics of all `outcomes` of a study seeded with `seed`.
pub(crate) fn reliability_from<'a>(
    outcomes: impl IntoIterator<Item = &'a SampleOutcome>,
    seed: u64,
) -> Reliability {
    let (mut n, mut over, mut failed) = (0, 0, 0);
    let (mut bt, mut peaks) = (Vec::new(), Vec::new());
    for o in outcomes {
        n += 1;
        over += usize::from(o.exceeds_pmax);
        match (o.braking_time_s, o.peak_pressure_pa) {
            (Some(t), Some(p)) => {
                bt.push(t);
                peaks.push(p);
            }
            _ => failed += 1,
        }
    }
    bt.sort_by(f64::total_cmp);
    Reliability {
        samples: n,
        exceedance_probability: over as f64 / n.max(1) as f64,
        exceedance_ci95: wilson95(over, n),
        braking_time_p50_s: quantile(&bt, 0.5),
        braking_time_p95_s: quantile(&bt, 0.95),
        failed,
        seed,
        braking_time_histogram: Histogram::of(&bt),
        peak_pressure_histogram: Histogram::of(&peaks),
    }
}

/// Identity of a Monte Carlo study: the advisor's version and `definition` (the resolved problem,
/// envelope, settings and the design sampled, as the caller spells them) with the sample count
/// and seed.
pub(crate) fn samples_id(definition: &str, n: usize, seed: u64) -> u64 {
    fnv1a64(
        format!(
            "advisor {} samples\n{definition}\nsamples {n}\nseed {seed}\n",
            env!("CARGO_PKG_VERSION")
        )
        .as_bytes(),
    )
}

/// The bytes of shard `shard` of a Monte Carlo study on the machine of fingerprint `problem`:
/// its header line, column header and its samples' records (as [`run_samples`] gave them for
/// that shard).
pub(crate) fn samples_part(
    definition: &str,
    problem: &str,
    (n, seed): (usize, u64),
    shard: Shard,
    outcomes: &[(usize, SampleOutcome)],
) -> String {
    let header = PartHeader {
        kind: SAMPLES_KIND.into(),
        id: samples_id(definition, n, seed),
        shard,
        points: n,
        format: RowFormat::Csv,
        version: env!("CARGO_PKG_VERSION").into(),
        seed: Some(seed),
        problem: Some(problem.to_string()),
    };
    let mut w = PartWriter::new(Vec::new(), &header, Some(&format!("{SAMPLE_COLUMNS}\n")));
    // Writing to memory cannot fail.
    for (g, o) in outcomes {
        let _ = w.record(*g, &format!("{}\n", o.line()));
    }
    let bytes = w.finish().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// A merge of a Monte Carlo study's parts into its [`Reliability`]
/// ([`ReliabilitySink::reliability`] after the merge).
#[derive(Debug, Default)]
pub(crate) struct ReliabilitySink {
    seed: u64,
    outcomes: Vec<SampleOutcome>,
}

impl ReliabilitySink {
    /// The statistics of every record merged.
    pub(crate) fn reliability(&self) -> Reliability {
        reliability_from(&self.outcomes, self.seed)
    }
}

impl MergeSink for ReliabilitySink {
    fn begin(&mut self, study: &PartHeader, header: Option<&[u8]>) -> std::io::Result<()> {
        let bad = |what: String| std::io::Error::new(std::io::ErrorKind::InvalidData, what);
        if study.kind != SAMPLES_KIND {
            return Err(bad(format!(
                "the parts are of a {} study, not Monte Carlo samples",
                study.kind
            )));
        }
        if header.map(|h| h.trim_ascii_end()) != Some(SAMPLE_COLUMNS.as_bytes()) {
            return Err(bad(format!("the parts' columns are not {SAMPLE_COLUMNS}")));
        }
        self.seed = study
            .seed
            .ok_or_else(|| bad("the parts' header has no seed=".into()))?;
        self.outcomes = Vec::with_capacity(study.points);
        Ok(())
    }

    fn record(&mut self, g: usize, line: &[u8]) -> std::io::Result<()> {
        let o = std::str::from_utf8(line)
            .ok()
            .and_then(SampleOutcome::parse)
            .ok_or_else(|| {
                std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    format!(
                        "sample {g}: not a record exceeds_pmax,peak_pressure_pa,braking_time_s"
                    ),
                )
            })?;
        self.outcomes.push(o);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::merge::{merge, MemoryPart, PartSource};

    fn outcome(g: usize) -> SampleOutcome {
        if g % 7 == 3 {
            return SampleOutcome {
                exceeds_pmax: true,
                peak_pressure_pa: None,
                braking_time_s: None,
            };
        }
        let peak = 1.9e7 + 1.3e5 * (g % 13) as f64 / 3.0;
        SampleOutcome {
            exceeds_pmax: peak > 2.063e7,
            peak_pressure_pa: Some(peak),
            braking_time_s: Some(0.05 + 1e-3 * ((g * 37) % 11) as f64 / 7.0),
        }
    }

    #[test]
    fn a_record_reads_back_the_same_bits() {
        for g in 0..50 {
            let o = outcome(g);
            assert_eq!(SampleOutcome::parse(&o.line()), Some(o), "{}", o.line());
        }
        for bad in ["2,1,1", "0,1", "0,1,", "0,x,1", "0,1,1,1", "1,inf,0.1"] {
            assert_eq!(SampleOutcome::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn statistics_by_hand() {
        // 4 samples: one failed (an exceedance), one over pmax; braking times 0.1, 0.2, 0.3.
        let o = |e: bool, bt: Option<f64>| SampleOutcome {
            exceeds_pmax: e,
            peak_pressure_pa: bt.map(|_| 1e7),
            braking_time_s: bt,
        };
        let r = reliability_from(
            &[
                o(false, Some(0.3)),
                o(true, None),
                o(true, Some(0.1)),
                o(false, Some(0.2)),
            ],
            9,
        );
        assert_eq!((r.samples, r.failed, r.seed), (4, 1, 9));
        assert_eq!(r.exceedance_probability, 0.5);
        assert_eq!(r.exceedance_ci95, wilson95(2, 4));
        assert!((r.braking_time_p50_s - 0.2).abs() < 1e-15);
        // 95th percentile of [0.1, 0.2, 0.3]: 0.2 + 0.9·0.1.
        assert!((r.braking_time_p95_s - 0.29).abs() < 1e-15);
    }

    #[test]
    fn merged_shards_give_the_unsharded_statistics_bit_for_bit() {
        let (n, seed) = (103, 5);
        let all: Vec<SampleOutcome> = (0..n).map(outcome).collect();
        let parts: Vec<MemoryPart> = (0..4)
            .map(|i| {
                let shard = Shard::new(i, 4).unwrap();
                let mine: Vec<(usize, SampleOutcome)> = (0..n)
                    .filter(|&g| shard.owns(g))
                    .map(|g| (g, all[g]))
                    .collect();
                MemoryPart {
                    name: format!("part-{i}"),
                    bytes: samples_part("def", "0123456789abcdef", (n, seed), shard, &mine)
                        .into_bytes(),
                }
            })
            .collect();
        let refs: Vec<&dyn PartSource> = parts.iter().map(|p| p as &dyn PartSource).collect();
        let mut sink = ReliabilitySink::default();
        merge(&refs, &mut sink).unwrap();
        assert_eq!(sink.reliability(), reliability_from(&all, seed));
        // A part of another study (another seed: another id) is refused.
        let other = MemoryPart {
            name: "other".into(),
            bytes: samples_part(
                "def",
                "0123456789abcdef",
                (n, seed + 1),
                Shard::new(0, 4).unwrap(),
                &[],
            )
            .into_bytes(),
        };
        let mixed: Vec<&dyn PartSource> = vec![&other, refs[1], refs[2], refs[3]];
        assert!(merge(&mixed, &mut ReliabilitySink::default()).is_err());
    }
}
