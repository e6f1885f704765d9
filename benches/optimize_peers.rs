//! The optimizer verification, pinned: on the reduced problems of `benches/optimize.rs` (harness in
//! `benches/peers`), our optimizer with default settings enters the 1 % band of the brute-force
//! optimum in no more simulations than the fastest run of either peer (COBYLA with constraints,
//! Nelder–Mead on a penalised objective, each from the baseline with first steps 0.02–0.3), both
//! peers stall from the smallest first step, and ours reaches the band from every seed and every
//! first radius. Measured (`cargo bench -p advisor-bench --bench optimize`, the bisection's 21 simulations
//! included), with the converged metrics:
//!
//! * 47 kg, 20.63 MPa: ours 26 (seeds 1–5), COBYLA 31–39 in 4 of 5 starts, Nelder–Mead 38–51 in
//!   4 of 5; ours with first radius 0.02–0.3: 26–79. (With the QP's back-off at 1e-5, below the
//!   converged kernel's 2.5e-5 variation of the steady speed with the response time, ours
//!   needed 36 here: steps along the speed limit were rejected as infeasible by less than that.)
//! * 57 kg, 15 MPa: ours 27, COBYLA 33–38 in 3 of 5, Nelder–Mead 36–54 in 4 of 5; ours with first
//!   radius 0.02–0.3: 27–123.

mod peers;

use peers::{
    cobyla_run, nelder_mead_run, ours, Reduced, Row, BAND, MASS, OPENING, PMAX, SECOND, STEPS,
};

/// Pinned simulations to the band for the default settings (measured 26 at 47 kg, 27 at 57 kg).
const MAX_SIMS_TO_BAND: usize = 30;

fn fastest(rows: &[Row]) -> Option<usize> {
    rows.iter().filter_map(|r| r.to_band.map(|h| h.0)).min()
}

#[test]
fn ours_reaches_the_band_no_later_than_either_peer_and_never_stalls() {
    for (mass, pmax, opening) in [(MASS, PMAX, OPENING), SECOND] {
        let r = Reduced::new(mass, pmax, opening);
        let (t_star, _) = r.brute_force();
        let target = BAND * t_star;

        let cobyla: Vec<Row> = STEPS.iter().map(|&h| cobyla_run(&r, target, h)).collect();
        let nelder_mead: Vec<Row> = STEPS
            .iter()
            .map(|&h| nelder_mead_run(&r, target, h))
            .collect();
        let peer_best = fastest(&cobyla)
            .into_iter()
            .chain(fastest(&nelder_mead))
            .min()
            .expect("a peer reaches the band");
        // The premise of the comparison: both peers stall at the baseline from the smallest step.
        assert!(
            cobyla[0].to_band.is_none(),
            "{mass}: COBYLA no longer stalls"
        );
        assert!(
            nelder_mead[0].to_band.is_none(),
            "{mass}: Nelder-Mead no longer stalls"
        );

        for seed in [1, 2] {
            let row = ours(&r, target, seed, None);
            assert!(
                row.best <= target,
                "{mass}, seed {seed}: {} vs {t_star}",
                row.best
            );
            let n = row
                .to_band
                .unwrap_or_else(|| panic!("{mass}, seed {seed}: never within 1 % of {t_star}"))
                .0;
            assert!(
                n <= peer_best,
                "{mass}, seed {seed}: {n} simulations, a peer {peer_best}"
            );
            assert!(
                n <= MAX_SIMS_TO_BAND,
                "{mass}, seed {seed}: {n} simulations to the band (pinned {MAX_SIMS_TO_BAND})"
            );
        }
        for h in STEPS {
            let row = ours(&r, target, 1, Some(h));
            assert!(
                row.to_band.is_some(),
                "{mass}, first radius {h}: stalled at {}",
                row.best
            );
        }
    }
}
