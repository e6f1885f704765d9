//! Convergence harness, shared by `tests/convergence.rs` and `benches/kernel.rs`:
//! designs drawn uniformly from the paper's box (mass 17–57 kg, opening 0.12–0.52 mm, response
//! time 0–50 ms, ramp spool) with a fixed seed, and the relative error of every SPEC §2 metric
//! of a run against the same design at rtol 1e-10.
#![allow(dead_code)] // the test and the bench use different subsets

use advisor::metrics::Metrics;
use advisor::problem::{Physics, Problem};
use advisor::simulate::{simulate, Options};

/// The paper's design box: (low, high) of mass (kg), opening (m), response time (s).
pub const MASS_KG: (f64, f64) = (17.0, 57.0);
pub const OPENING_M: (f64, f64) = (0.12e-3, 0.52e-3);
pub const RESPONSE_TIME_S: (f64, f64) = (0.0, 0.050);
/// Relative tolerance of the reference runs.
pub const REFERENCE_RTOL: f64 = 1e-10;
/// Seed of the fixed design set.
pub const SEED: u64 = 11;

/// One design of the box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    pub mass_kg: f64,
    pub opening_m: f64,
    pub response_time_s: f64,
}

impl Design {
    /// The default problem with this design, `physics` and relative tolerance `rtol`.
    pub fn problem(&self, physics: Physics, rtol: Option<f64>) -> Problem {
        let mut p = Problem::default();
        p.apply_physics(physics);
        p.set_value("mass", Some(self.mass_kg)).expect("in range");
        p.set_value("opening", Some(self.opening_m))
            .expect("in range");
        p.set_value("response_time", Some(self.response_time_s))
            .expect("in range");
        if let Some(r) = rtol {
            p.set_value("rtol", Some(r)).expect("in range");
        }
        p
    }

    /// The flags of `advisor simulate` for this design (for messages).
    pub fn flags(&self) -> String {
        format!(
            "--mass {:.3}kg --opening {:.4}mm --response-time {:.3}ms",
            self.mass_kg,
            self.opening_m * 1e3,
            self.response_time_s * 1e3
        )
    }
}

/// `n` designs drawn uniformly from the box with `seed` (SplitMix64, so the set is the same on
/// every machine).
pub fn designs(n: usize, seed: u64) -> Vec<Design> {
    let mut state = seed;
    let mut uniform = |(lo, hi): (f64, f64)| {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        let u = ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    };
    (0..n)
        .map(|_| Design {
            mass_kg: uniform(MASS_KG),
            opening_m: uniform(OPENING_M),
            response_time_s: uniform(RESPONSE_TIME_S),
        })
        .collect()
}

/// Relative errors of a run's metrics against the reference's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Errors {
    /// Braking time; for a run whose braking time is flagged as ill-conditioned, the smaller
    /// of the errors of its braking time and of its alternative.
    pub braking_time: f64,
    pub peak_pressure: f64,
    pub min_pressure: f64,
    pub steady_speed: f64,
    pub stopping_distance: f64,
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs()
    }
}

/// The errors of `run` against `reference`.
pub fn errors(run: &Metrics, reference: &Metrics) -> Errors {
    let t_ref = reference.braking_time_s;
    let braking_time = run
        .braking_time_alternative_s
        .map_or(f64::INFINITY, |alt| rel(alt, t_ref))
        .min(rel(run.braking_time_s, t_ref));
    Errors {
        braking_time,
        peak_pressure: rel(run.peak_pressure_pa, reference.peak_pressure_pa),
        min_pressure: rel(run.min_pressure_pa, reference.min_pressure_pa),
        steady_speed: rel(run.steady_speed_m_s, reference.steady_speed_m_s),
        stopping_distance: rel(run.stopping_distance_m, reference.stopping_distance_m),
    }
}

/// The metrics of a design, `None` when the run failed.
pub fn metrics(problem: &Problem) -> Option<Metrics> {
    simulate(problem, &Options::default())
        .ok()
        .map(|s| s.metrics)
}

/// The `q`-quantile (0 ≤ q ≤ 1) of `values`, nearest rank.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[k]
}
