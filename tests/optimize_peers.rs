//! Issue 5 verification, pinned cheaply: on the reduced problem of `benches/optimize.rs`
//! (m 47 kg, pmax 20.63 MPa, opening 0.3–0.5 mm, t_sp 0–50 ms, no throttles, v_req = the
//! baseline's), the optimizer's best feasible design so far enters the 1 % band of the brute-force optimum
//! within a bounded number of simulations. Measured (benches/optimize.rs): 58–133 simulations over
//! seeds 1–5 with default settings, baseline bisection included; pinned at 180.

use advisor::optimize::{
    evaluate, optimize, Design, DesignSpace, Evaluation, Observer, Settings, Var,
};
use advisor::problem::Problem;
use rayon::prelude::*;

const PMAX: f64 = 20.63e6;
const MAX_SIMS_TO_BAND: usize = 180;

/// Every simulation of the search, in evaluation order.
#[derive(Default)]
struct Record(Vec<(usize, Evaluation)>);

impl Observer for Record {
    fn progress(&mut self, _: &str, _: usize) {}
    fn evaluated(&mut self, n: usize, e: &Evaluation) {
        self.0.push((n, e.clone()));
    }
}

#[test]
fn ours_reaches_the_1_percent_band_of_brute_force_within_the_pinned_budget() {
    let mut base = Problem::default();
    base.set_text("mass", "47kg").unwrap();
    let space = DesignSpace {
        vars: vec![
            (Var::Opening, 0.3e-3, 0.5e-3),
            (Var::ResponseTime, 0.0, 0.05),
        ],
    };
    let runs: Vec<_> = [1, 2]
        .iter()
        .map(|&seed| {
            let s = Settings {
                space: space.clone(),
                seed,
                ..Settings::new(PMAX)
            };
            let mut rec = Record::default();
            let r = optimize(&base, &s, &mut rec).unwrap();
            (r, rec.0)
        })
        .collect();
    let v_req = runs[0].0.required_speed_m_s;
    assert!((v_req - 1.015).abs() < 0.005, "{v_req}");
    let margin = 0.02 * base.params.stroke;

    // Brute force, 41 x 101, with the optimizer's feasibility definition.
    let pts: Vec<(usize, usize)> = (0..41)
        .flat_map(|i| (0..101).map(move |j| (i, j)))
        .collect();
    let feasible_tb = |e: &Evaluation| {
        e.metrics
            .filter(|m| {
                m.end_contact_time_s.is_none()
                    && m.peak_pressure_pa <= PMAX
                    && m.steady_speed_m_s.abs() >= v_req
                    && m.stroke_margin_m >= margin
            })
            .map(|m| m.braking_time_s)
    };
    let t_star = pts
        .par_iter()
        .filter_map(|&(i, j)| {
            let u = [i as f64 / 40.0, j as f64 / 100.0];
            let x = space.decode(&u);
            let d = Design {
                opening_m: x[0],
                response_time_s: x[1],
                throttle_a_m2: None,
                throttle_b_m2: None,
                relief_pressure_pa: None,
            };
            feasible_tb(&evaluate(&base, &d))
        })
        .min_by(f64::total_cmp)
        .unwrap();

    for (seed, (r, evals)) in [1, 2].iter().zip(&runs) {
        assert!(r.feasible);
        // The observer saw every simulation of the search, numbered after the baseline's.
        assert_eq!(evals.last().unwrap().0, r.evaluations);
        assert!(evals.windows(2).all(|w| w[1].0 == w[0].0 + 1));
        let best = r.best.metrics.unwrap().braking_time_s;
        assert!(best <= 1.01 * t_star, "seed {seed}: {best} vs {t_star}");
        let n = evals
            .iter()
            .find(|(_, e)| feasible_tb(e).is_some_and(|t| t <= 1.01 * t_star))
            .unwrap_or_else(|| panic!("seed {seed}: never within 1 % of {t_star}"))
            .0;
        assert!(
            n <= MAX_SIMS_TO_BAND,
            "seed {seed}: {n} simulations to the band (pinned {MAX_SIMS_TO_BAND})"
        );
    }
}
