//! The envelope optimizer against brute force: see `brute/mod.rs`.

use crate::common::brute;
use advisor::optimize::envelope::Role;
use advisor::optimize::evaluate;
use brute::*;

fn check(case: Case) {
    let base = base();
    let env = envelope(&base, &case);
    let r = ours(&base, &env);
    assert!(r.result.feasible, "{}: infeasible", case.name);
    let t = r.result.best.metrics().unwrap().braking_time_s;
    let (t_star, d_star) = brute(&r.envelope, &r);
    assert!(
        t <= t_star * (1.0 + BAND),
        "{}: ours {t:.5} s, brute force {t_star:.5} s at {d_star:?}",
        case.name
    );
    // Every envelope point of ours, re-simulated on its own, meets pmax and the speed.
    for (i, p) in r.envelope.points.iter().enumerate() {
        if p.role != Role::Design {
            continue;
        }
        let m = evaluate(r.envelope.problem(i), &r.result.best.design)
            .metrics()
            .unwrap();
        assert!(
            m.peak_pressure_pa <= PMAX,
            "{}: {p:?} peak {}",
            case.name,
            m.peak_pressure_pa
        );
        assert!(m.end_contact_time_s.is_none());
    }
}

#[test]
fn envelope_answer_is_within_one_percent_of_brute_force() {
    check(interval_case());
}

#[test]
#[ignore = "long: the uncertain envelope against a brute-force grid, ~6 s (cargo test --test all -- --ignored)"]
fn uncertain_envelope_answer_is_within_one_percent_of_brute_force() {
    check(uncertain_case());
}
