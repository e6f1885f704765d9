//! The default search under realistic physics against brute force: the braking time over the
//! design space has two basins (near the required speed, and near twice it where the stroke
//! margin binds) that swap between the paper's masses. At each mass the answer must be within
//! 1 % of an opening × response-time grid's best feasible design, or list that design's basin
//! as its second answer. See `common/brute.rs` (`brute::basins`).

use crate::common::brute::basins::{brute, line, masses, ours, verdict};
use crate::common::brute::BAND;

fn check(mass_kg: f64) {
    let answer = ours(mass_kg);
    assert!(answer.result.result.feasible, "{mass_kg} kg: infeasible");
    let star = brute(mass_kg, &answer);
    let v = verdict(&answer, &star);
    let msg = line(mass_kg, &answer, &star);
    eprintln!("{msg}");
    assert!(v.excess <= BAND || v.grid_basin_listed, "{msg}");
}

/// Five masses: both ends and the masses between 37 and 47 kg, where a search that keeps to the
/// basin near the required speed ends 13–22 % slower than the other basin.
#[test]
#[ignore = "long: five optimize runs under realistic physics against a brute-force grid, ~25 s (cargo test --test all -- --ignored)"]
fn realistic_answer_finds_the_best_basin_at_five_masses() {
    for m in [17.0, 29.0, 39.0, 43.0, 57.0] {
        check(m);
    }
}

#[test]
#[ignore = "long: 21 masses × a 2496-design grid, about a minute in release"]
fn realistic_answer_finds_the_best_basin_every_2_kg() {
    for m in masses() {
        check(m);
    }
}

/// The answer at 47 kg lists the basin near the required speed, with what limits it.
#[test]
fn realistic_answer_at_47_kg_lists_the_other_basin() {
    let answer = ours(47.0);
    let r = &answer.result.result;
    let best = r.best.metrics().unwrap();
    assert!(
        best.steady_speed_m_s > 1.5 * r.required_speed_m_s,
        "{best:?}"
    );
    let alt = r
        .alternatives
        .first()
        .expect("an alternative")
        .metrics()
        .unwrap();
    assert!(
        alt.steady_speed_m_s < 1.25 * r.required_speed_m_s,
        "{alt:?}"
    );
    assert!(alt.braking_time_s > best.braking_time_s);
    // The JSON names it with its limits: the basin near the required speed sits on the speed.
    let j = answer.json(false);
    let a = &j["alternatives"][0];
    assert_eq!(
        a["metrics"]["braking_time_s"].as_f64(),
        Some(alt.braking_time_s),
        "{a}"
    );
    let limits: Vec<&str> = a["active_limits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["limit"].as_str().unwrap())
        .collect();
    assert!(limits.contains(&"speed"), "{a}");
    assert_eq!(a["beyond_fragility_spread"], true, "{a}");
    // Its search converged: a local optimum, with no reason to stop given.
    assert_eq!(a["converged"], true, "{a}");
    assert_eq!(a["stopped"], serde_json::Value::Null, "{a}");
}
