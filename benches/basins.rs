//! The default search under realistic physics at every 2 kg from 17 to 57 kg against a
//! brute-force grid (`tests/common/brute.rs`, `brute::basins`): per mass, ours (braking time,
//! speed, the other basin's answer, simulations, wall time) beside the grid's best feasible
//! design, and whether ours is within 1 % of it or lists its basin as the second answer.
//! Run: `cargo bench -p advisor-bench --bench basins`.

#[path = "../tests/common/brute.rs"]
mod brute;

use brute::basins::{brute, line, masses, ours, verdict};
use std::time::Instant;

fn main() {
    let (mut sims, mut wall, mut pass) = (0, 0.0, 0);
    let all = masses();
    for &m in &all {
        let t0 = Instant::now();
        let answer = ours(m);
        let w = t0.elapsed().as_secs_f64();
        let star = brute(m, &answer);
        let v = verdict(&answer, &star);
        let ok = v.excess <= brute::BAND || v.grid_basin_listed;
        pass += usize::from(ok);
        sims += answer.result.result.evaluations;
        wall += w;
        println!(
            "{}; {} simulations, {w:.2} s{}",
            line(m, &answer, &star),
            answer.result.result.evaluations,
            if ok { "" } else { "  <-- FAILS" }
        );
    }
    println!(
        "{pass} of {} masses within 1 % of the grid or listing its basin; ours {sims} simulations, {wall:.1} s in all",
        all.len()
    );
}
