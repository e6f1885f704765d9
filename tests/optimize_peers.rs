//! Issue 5 verification, pinned: on the reduced problem of `benches/optimize.rs` (harness in
//! `tests/peers`), our optimizer with default settings enters the 1 % band of the brute-force
//! optimum in no more simulations than the fastest run of either peer (COBYLA with constraints,
//! Nelder–Mead on a penalised objective, each from the baseline with first steps 0.02–0.3), the
//! peers stall at the baseline from the small first steps, and ours reaches the band from every
//! first radius. Measured (`cargo bench --bench optimize`): ours 26 simulations (seeds 1–5, the
//! bisection's 21 included), COBYLA 31–38 in 3 of 5 starts, Nelder–Mead 44–83 in 3 of 5; ours with
//! first radius 0.02–0.3: 26–61.

mod peers;

use peers::{cobyla_run, nelder_mead_run, ours, Reduced, Row, BAND, STEPS};

/// Pinned simulations to the band for the default settings (measured 26).
const MAX_SIMS_TO_BAND: usize = 30;

fn fastest(rows: &[Row]) -> Option<usize> {
    rows.iter().filter_map(|r| r.to_band.map(|h| h.0)).min()
}

#[test]
fn ours_reaches_the_band_no_later_than_either_peer_and_never_stalls() {
    let r = Reduced::new();
    assert!((r.v_req - 1.015).abs() < 0.005, "{}", r.v_req);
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
    assert!(cobyla[0].to_band.is_none(), "COBYLA no longer stalls");
    assert!(
        nelder_mead[0].to_band.is_none(),
        "Nelder-Mead no longer stalls"
    );

    for seed in [1, 2] {
        let row = ours(&r, target, seed, None);
        assert!(row.best <= target, "seed {seed}: {} vs {t_star}", row.best);
        let n = row
            .to_band
            .unwrap_or_else(|| panic!("seed {seed}: never within 1 % of {t_star}"))
            .0;
        assert!(
            n <= peer_best,
            "seed {seed}: {n} simulations, a peer {peer_best}"
        );
        assert!(
            n <= MAX_SIMS_TO_BAND,
            "seed {seed}: {n} simulations to the band (pinned {MAX_SIMS_TO_BAND})"
        );
    }
    for h in STEPS {
        let row = ours(&r, target, 1, Some(h));
        assert!(
            row.to_band.is_some(),
            "first radius {h}: stalled at {}",
            row.best
        );
    }
}
