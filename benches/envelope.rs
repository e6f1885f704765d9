//! The envelope optimizer: wall time of the guide's envelope command
//! (`--pmax 20.63MPa --mass 17kg..57kg --direction extend,retract
//! --uncertain bulk_modulus=±15%,coulomb_friction=±30%`, all four design variables free, the
//! real-oil check on), and ours against brute force on the cases of `tests/envelope_brute`.
//! Run: `cargo bench -p advisor-bench --bench envelope`.

#[path = "../tests/brute/mod.rs"]
mod brute;

use advisor::optimize::{optimize_envelope, Envelope, Masses, RobustSettings, Settings, Uncertain};
use advisor::problem::{Direction, Problem};
use brute::*;
use std::time::Instant;

fn main() {
    // The guide's envelope command (docs/designing.md).
    let mut base = Problem::default();
    base.set_text("mass", "57kg").unwrap();
    let u = ["bulk_modulus=±15%", "coulomb_friction=±30%"]
        .iter()
        .map(|t| Uncertain::parse(t, &base).unwrap())
        .collect();
    let env = Envelope::new(
        &base,
        Masses::Interval {
            lo_kg: 17.0,
            hi_kg: 57.0,
        },
        &[Direction::Extend, Direction::Retract],
        u,
    )
    .unwrap();
    for run in 1..=3 {
        let t0 = Instant::now();
        let r = optimize_envelope(
            &base,
            &Settings::new(20.63e6),
            &env,
            &RobustSettings::default(),
            &mut (),
        )
        .unwrap();
        let m = r.result.best.metrics().unwrap();
        println!(
            "issue command, run {run}: {:.2} s wall, {} simulations, feasible {}, worst braking time {:.4} s, worst peak {:.2} MPa, {} points checked, searched on {}, {} rounds",
            t0.elapsed().as_secs_f64(),
            r.result.evaluations,
            r.result.feasible,
            m.braking_time_s,
            m.peak_pressure_pa / 1e6,
            r.coverage.checked_points,
            r.coverage.searched_points,
            r.coverage.rounds
        );
    }
    // Against brute force.
    for case in [interval_case(), uncertain_case()] {
        let base = brute::base();
        let env = envelope(&base, &case);
        let t0 = Instant::now();
        let r = ours(&base, &env);
        let wall = t0.elapsed().as_secs_f64();
        let t = r.result.best.metrics().unwrap().braking_time_s;
        let t1 = Instant::now();
        let (t_star, d) = brute(&r.envelope, &r);
        println!(
            "{}: ours {t:.5} s ({} simulations, {wall:.2} s), brute force {}x{} grid T* = {t_star:.5} s at {:.3} mm, {:.1} ms ({:.2} s); ours/T* - 1 = {:+.2} %",
            case.name,
            r.result.evaluations,
            GRID.0,
            GRID.1,
            d.opening_m * 1e3,
            d.response_time_s * 1e3,
            t1.elapsed().as_secs_f64(),
            100.0 * (t / t_star - 1.0)
        );
    }
}
