//! Issue 5 verification, pinned: on the reduced problems of `benches/optimize.rs` (harness in
//! `tests/peers`), both peers (COBYLA with constraints, Nelder–Mead on a penalised objective,
//! each from the baseline with first steps 0.02–0.3) stall from the smallest first step, ours
//! reaches the band from every seed and every first radius, and on the second problem it
//! enters the 1 % band of the brute-force optimum in no more simulations than the fastest run
//! of either peer. Measured (`cargo bench --bench optimize`, the bisection's 21 simulations
//! included), with the converged metrics of issue 11:
//!
//! * 47 kg, 20.63 MPa: ours 36 (seeds 1–5), COBYLA 31–39 in 4 of 5 starts, Nelder–Mead 38–51 in
//!   4 of 5; ours with first radius 0.02–0.3: 34–61. Before issue 11 ours needed 27 here and
//!   beat both peers; with the braking time now free of tolerance noise COBYLA's starts with
//!   rhobeg 0.1 and 0.2 (31, 33) are faster than ours, so that comparison is not asserted for
//!   this problem;
//! * 57 kg, 15 MPa: ours 27, COBYLA 33–38 in 3 of 5, Nelder–Mead 36–54 in 4 of 5; ours with first
//!   radius 0.02–0.3: 27–122.

mod peers;

use peers::{
    cobyla_run, nelder_mead_run, ours, Reduced, Row, BAND, MASS, OPENING, PMAX, SECOND, STEPS,
};

/// Pinned simulations to the band for the default settings (measured 36 at 47 kg, 27 at 57 kg).
const MAX_SIMS_TO_BAND: [usize; 2] = [40, 30];
/// Whether ours is asserted to need no more simulations than the fastest peer run (see above).
const NO_LATER_THAN_PEERS: [bool; 2] = [false, true];

fn fastest(rows: &[Row]) -> Option<usize> {
    rows.iter().filter_map(|r| r.to_band.map(|h| h.0)).min()
}

#[test]
fn ours_never_stalls_and_reaches_the_band_as_pinned() {
    for (k, (mass, pmax, opening)) in [(MASS, PMAX, OPENING), SECOND].into_iter().enumerate() {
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
                n <= peer_best || !NO_LATER_THAN_PEERS[k],
                "{mass}, seed {seed}: {n} simulations, a peer {peer_best}"
            );
            assert!(
                n <= MAX_SIMS_TO_BAND[k],
                "{mass}, seed {seed}: {n} simulations to the band (pinned {})",
                MAX_SIMS_TO_BAND[k]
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
