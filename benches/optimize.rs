//! Optimizer verification: simulations and wall time to reach within 1 % of a
//! brute-force optimum, for our optimizer and two plain peers on the same kernel.
//!
//! Reduced problem (and a second one, 57 kg at 15 MPa with the opening in 0.2–0.4 mm, as a check
//! on a problem the settings were not chosen on): m = 47 kg, pmax = 20.63 MPa, free opening 0.3–0.5 mm and response time
//! 0–50 ms, no throttles, required speed = the baseline's (t_sp = 0, largest opening under pmax,
//! ≈ 1.015 m/s). Feasible: the run succeeds without end contact, peak ≤ pmax, steady speed ≥
//! v_req and stroke margin ≥ 2 % of the stroke — the optimizer's own definition.
//!
//! * brute force: 41 × 101 grid over the box → T* (computed once at the start, in parallel);
//! * ours: `advisor::optimize::optimize` on the reduced space, with default settings for seeds
//!   1–5, and with the first trust-region radius set to each of the peers' first steps (seed 1);
//!   simulations to the band and wall time from `Observer::finished` (every simulation in
//!   evaluation order, after its batch finished). The bisection's own runs are reused by our
//!   models, and counted once, as for the peers;
//! * COBYLA (`cobyla` crate): objective t_b, constraints 1 − peak/pmax ≥ 0, v/v_req − 1 ≥ 0,
//!   margin/margin_req − 1 ≥ 0, variables scaled to [0, 1]², started at the baseline
//!   (opening at the baseline, t_sp = 0), rhobeg 0.02 / 0.05 / 0.1 / 0.2 / 0.3, xtol 1e-3;
//! * Nelder–Mead (argmin) on t_b + μ·violation, μ = 10 s per unit of normalised violation
//!   (violation as the optimizer's: relative peak excess + relative speed shortfall + relative
//!   margin shortfall; a failed run is t_b = 1 s with violation 10), points clamped to the box,
//!   started at the baseline with simplex edges 0.02 / 0.05 / 0.1 / 0.2 / 0.3.
//!
//! Every method pays the baseline bisection (the peers need it for their start point and v_req),
//! so its simulations are included in every count. Peers run serially; ours evaluates its
//! batches on rayon's pool, so its wall time benefits from the cores, its counts do not.
//! Budget 2000 simulations per run. Run: `cargo bench -p advisor-bench --bench optimize`.

mod peers;

use peers::{
    cobyla_run, nelder_mead_run, ours, Reduced, Row, BAND, GRID, OPENING, PMAX, SECOND, STEPS,
};
use std::time::{Duration, Instant};

fn fmt_row(r: &Row) -> String {
    let (n, t) = match r.to_band {
        Some((n, t)) => (n.to_string(), format!("{:.3} s", t.as_secs_f64())),
        None => ("never".into(), "-".into()),
    };
    format!(
        "| {} | {} | {} | {} | {} | {:.3} s | {:.4} s | {} |",
        r.method,
        r.start,
        n,
        t,
        r.sims,
        r.wall.as_secs_f64(),
        r.best,
        r.stalled
    )
}

fn main() {
    // `cargo bench` passes `--bench`; nothing to parse.
    study("47kg", PMAX, OPENING);
    study(SECOND.0, SECOND.1, SECOND.2);
}

/// The table and the summary for one reduced problem.
fn study(mass: &str, pmax: f64, opening: (f64, f64)) {
    let t0 = Instant::now();
    let r = Reduced::new(mass, pmax, opening);
    let (t_star, d_star) = r.brute_force();
    let target = BAND * t_star;
    println!(
        "\nreduced problem: m {mass}, pmax {:.2} MPa, opening {:.2}-{:.2} mm, t_sp 0-50 ms, no throttles",
        pmax / 1e6,
        opening.0 * 1e3,
        opening.1 * 1e3
    );
    println!(
        "baseline: opening {:.4} mm, v_req {:.4} m/s, t_b {:.4} s ({} simulations)",
        r.space.decode(&r.u0)[0] * 1e3,
        r.v_req,
        r.baseline_tb,
        r.baseline_evals
    );
    println!(
        "brute force {}x{}: T* = {:.4} s at opening {:.4} mm, t_sp {:.2} ms ({:.2} s); band <= {:.4} s",
        GRID.0,
        GRID.1,
        t_star,
        d_star.opening_m * 1e3,
        d_star.response_time_s * 1e3,
        t0.elapsed().as_secs_f64(),
        target
    );
    println!("rayon threads: {}\n", rayon::current_num_threads());
    let mut rows = Vec::new();
    for seed in 1..=5 {
        rows.push(ours(&r, target, seed, None));
    }
    for radius in STEPS {
        rows.push(ours(&r, target, 1, Some(radius)));
    }
    for rho in STEPS {
        rows.push(cobyla_run(&r, target, rho));
    }
    for h in STEPS {
        rows.push(nelder_mead_run(&r, target, h));
    }
    println!("| method | start | sims to 1 % band | wall to band | sims total | wall total | best feasible t_b | stalled? |");
    println!("|---|---|---|---|---|---|---|---|");
    for row in &rows {
        println!("{}", fmt_row(row));
    }
    println!("\nsummary (runs reaching the band; simulations to the band: median, worst):\n");
    println!("| method | runs in band | median sims | worst sims | median wall to band |");
    println!("|---|---|---|---|---|");
    let mut methods: Vec<&str> = rows.iter().map(|r| r.method.as_str()).collect();
    methods.dedup();
    for m in methods {
        let of: Vec<&Row> = rows.iter().filter(|r| r.method == m).collect();
        let mut hits: Vec<(usize, Duration)> = of.iter().filter_map(|r| r.to_band).collect();
        hits.sort();
        let worst = if hits.len() < of.len() {
            "never".to_string()
        } else {
            hits.last().unwrap().0.to_string()
        };
        let (med, wall) = if hits.is_empty() {
            ("never".to_string(), "-".to_string())
        } else {
            // Median over all runs, a run that never reaches the band counting as infinite.
            let k = of.len() / 2;
            match hits.get(k) {
                Some(h) => {
                    let mut w: Vec<Duration> = hits.iter().map(|h| h.1).collect();
                    w.sort();
                    (h.0.to_string(), format!("{:.3} s", w[k].as_secs_f64()))
                }
                None => ("never".to_string(), "-".to_string()),
            }
        };
        println!(
            "| {m} | {}/{} | {med} | {worst} | {wall} |",
            hits.len(),
            of.len()
        );
    }
    println!("\n{mass}: {:.1} s", t0.elapsed().as_secs_f64());
}
