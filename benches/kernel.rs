//! Kernel benchmark: the paper's Fig. 4 scenario (37 kg, 0.32 mm, pulse 10 → 210 ms, run to
//! 0.61 s) at rtol 1e-6 on one core. Budget (issue 2): ≤ 1 ms.

use advisor::problem::Problem;
use advisor::simulate::{simulate, Options};
use criterion::{criterion_group, criterion_main, Criterion};

fn fig4(c: &mut Criterion) {
    let p = Problem::default();
    let s = simulate(&p, &Options::default()).expect("Fig. 4 case runs");
    eprintln!(
        "Fig. 4 case: {} steps, {} rejected, {} rhs, {} Jacobians",
        s.stats.steps,
        s.stats.rejected_steps,
        s.stats.rhs_evaluations,
        s.stats.jacobian_evaluations
    );
    c.bench_function("simulate_fig4_rtol1e-6", |b| {
        b.iter(|| simulate(std::hint::black_box(&p), &Options::default()).expect("runs"))
    });
    let mut slow = p.clone();
    slow.set_text("mass", "57kg").expect("valid");
    slow.set_text("opening", "0.52mm").expect("valid");
    c.bench_function("simulate_57kg_0.52mm", |b| {
        b.iter(|| simulate(std::hint::black_box(&slow), &Options::default()).expect("runs"))
    });
}

criterion_group!(benches, fig4);
criterion_main!(benches);
