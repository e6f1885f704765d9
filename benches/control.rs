//! `advisor control` on the guide's move (docs/control.md) (100 mm → 600 mm under 20.63 MPa over 17..57 kg,
//! extend, ±0.5 mm, all four design variables free, the real-oil check on) as the PLC applies
//! the rule: a 1 ms scan (the default), and the ideal controller (`--scan-time 0`) beside it.
//! The budget is 15 s for the 1 ms case on the project's 2-core machine.
//! Run: `cargo bench -p advisor-bench --bench control`.

use advisor::control::{self, ControlSpec, RuleKind};
use advisor::optimize::{DesignSpace, Var, DEFAULT_STROKE_MARGIN_FRACTION};
use advisor::problem::{Direction, Problem};
use advisor::simulate::Controller;
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

/// The guide's move for `scan_time_s`.
fn spec(base: &Problem, scan_time_s: f64) -> ControlSpec {
    ControlSpec {
        from_m: 0.1,
        targets_m: vec![0.6],
        pmax_pa: 20.63e6,
        masses_kg: vec![17.0, 37.0, 57.0],
        directions: vec![Direction::Extend],
        tolerance_m: advisor::metrics::DEFAULT_POSITIONING_TOLERANCE_M,
        stroke_margin_m: DEFAULT_STROKE_MARGIN_FRACTION * base.params.stroke,
        space: DesignSpace {
            vars: Var::DEFAULT_FREE
                .iter()
                .map(|&v| {
                    let (lo, hi) = v.default_bounds();
                    (v, lo, hi)
                })
                .collect(),
        },
        rule: RuleKind::SpeedTable,
        max_evaluations: 600,
        realistic_check: true,
        uncertain: vec![],
        timing: Controller {
            scan_time_s,
            ..Controller::IDEAL
        },
        proof: control::Proof::default(),
    }
}

fn readme_move(c: &mut Criterion) {
    let base = Problem::default();
    let mut g = c.benchmark_group("control_readme_move");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(120))
        .warm_up_time(Duration::from_secs(1));
    for (name, scan) in [("scan_1ms", 1e-3), ("ideal", 0.0)] {
        let s = spec(&base, scan);
        let r = control::control(&base, &s).expect("runs");
        println!(
            "{name}: feasible {}, worst cycle time {:.4} s, {} offsets, {} evaluations, {} simulations",
            r.feasible,
            r.worst_cycle_time_s(),
            r.offsets(),
            r.evaluations,
            r.simulations
        );
        g.bench_function(name, |b| {
            b.iter(|| control::control(&base, &s).expect("runs"))
        });
    }
    g.finish();
}

criterion_group!(benches, readme_move);
criterion_main!(benches);
