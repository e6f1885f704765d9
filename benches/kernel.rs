//! Kernel benchmark: speed and braking-time accuracy of each integration method,
//! with diffsol 0.19's BDF as a peer on the same right-hand side and Jacobian.
//!
//! 1. Accuracy table: the fixed set of 100 designs of `tests/common/box_designs.rs` (uniform in the
//!    paper's box, seed 11, paper physics) against the default method at rtol 1e-10; for each
//!    method and rtol the mean steps, the mean time per run (one thread, the 100 designs in a
//!    row) and the worst and 99th-percentile relative braking-time error (a flagged design
//!    counts with whichever of its two candidates is closer, as in `tests/convergence.rs`).
//!    diffsol's BDF runs the same designs at rtol 1e-6 and 1e-8 with our absolute tolerances,
//!    and at rtol 1e-6 with SPEC §1's, restarted at every spool phase as ours is, its steps fed
//!    to the same metrics recorder (cubic Hermite between its steps).
//! 2. Fig. 4 head to head: ours (default) and diffsol BDF at rtol 1e-6, with the same absolute
//!    tolerances and with those SPEC §1 quotes for diffsol (1e-9 m, 1e-9 m/s, 1 Pa, 1e-12 m),
//!    timed alternately in one loop so that a shared, loaded machine slows all alike; medians
//!    of 15 rounds.
//! 3. criterion: the Fig. 4 case and 57 kg / 0.52 mm with the default settings.
//!
//! Run on one core: `taskset -c 0 cargo bench -p advisor-bench --bench kernel`.

#[path = "../tests/common/box_designs.rs"]
mod box_designs;

use advisor::metrics::{Metrics, Recorder};
use advisor::model::actuator::{Actuator, State, N};
use advisor::problem::{Physics, Problem};
use advisor::simulate::{metrics_config, segments, simulate, solver_settings, Options};
use advisor::solver::{Method, Step};
use box_designs::{designs, errors, quantile, Design, REFERENCE_RTOL, SEED};
use criterion::{criterion_group, criterion_main, Criterion};
use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
use std::time::Instant;

/// Metrics and steps of diffsol's BDF on `problem`: one diffsol problem per spool phase
/// (restart at every discontinuity, as SPEC §1 recommends), right-hand side and Jacobian
/// (`J·v` from our analytic Jacobian) of `advisor`'s actuator, absolute tolerances of
/// `solver_settings`.
fn diffsol_bdf(problem: &Problem) -> Option<(Metrics, usize)> {
    diffsol_bdf_with(problem, solver_settings(problem).atol)
}

/// Absolute tolerances SPEC §1 quotes as known to work with diffsol (x, v, p1, p2, z).
const SPEC_ATOL: [f64; N] = [1e-9, 1e-9, 1.0, 1.0, 1e-12];

/// [`diffsol_bdf`] with other absolute tolerances.
fn diffsol_bdf_with(problem: &Problem, atol: [f64; N]) -> Option<(Metrics, usize)> {
    let actuator = Actuator::of(problem);
    let settings = solver_settings(problem);
    let horizon = problem.end_time();
    let segments = segments(problem, horizon);
    let mut y = State::new(problem.initial_position(), 0.0, 0.0, 0.0, 0.0);
    let mut recorder = Recorder::new(metrics_config(problem), &y);
    let mut steps = 0;
    for seg in &segments {
        let (phase, a) = (seg.phase, &actuator);
        let y0 = y;
        let built = OdeBuilder::<NalgebraMat<f64>>::new()
            .t0(seg.t_start)
            .h0(1e-5)
            .rtol(settings.rtol)
            .atol(atol)
            .rhs_implicit(
                move |x: &[f64], _p: &[f64], t: f64, out: &mut [f64]| {
                    let f = a.rhs_at(phase.position(t), &State::from_column_slice(x));
                    out.copy_from_slice(f.as_slice());
                },
                move |x: &[f64], _p: &[f64], t: f64, v: &[f64], out: &mut [f64]| {
                    let j = a.jacobian_at(phase.position(t), &State::from_column_slice(x));
                    out.copy_from_slice((j * State::from_column_slice(v)).as_slice());
                },
            )
            .init(
                move |_p: &[f64], _t: f64, out: &mut [f64]| out.copy_from_slice(y0.as_slice()),
                N,
            )
            .build()
            .ok()?;
        let mut built = built;
        // The default budget (5000 steps per call) is too small for a phase at tight tolerances.
        built.ode_options.max_number_timesteps = 2_000_000;
        let mut solver = built.bdf::<NalgebraLU<f64>>().ok()?;
        solver.set_stop_time(seg.t_end).ok()?;
        let (mut t_prev, mut y_prev) = (seg.t_start, y0);
        let mut f_prev = a.rhs_at(phase.position(t_prev), &y_prev);
        loop {
            let reason = match solver.step() {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("diffsol failed at t = {}: {e}", solver.state().t);
                    return None;
                }
            };
            let st = solver.state();
            let y1 = State::from_fn(|i, _| st.y[i]);
            let f1 = a.rhs_at(phase.position(st.t), &y1);
            recorder.observe(&Step {
                t0: t_prev,
                y0: y_prev,
                f0: f_prev,
                t1: st.t,
                y1,
                f1,
            });
            (t_prev, y_prev, f_prev) = (st.t, y1, f1);
            if matches!(reason, OdeSolverStopReason::TstopReached) {
                break;
            }
        }
        steps += solver.get_statistics().number_of_steps;
        y = y_prev;
    }
    Some((recorder.finish(horizon).0, steps))
}

/// One row of the accuracy table.
struct Row {
    method: String,
    rtol: f64,
    mean_steps: f64,
    time_per_run_s: f64,
    worst: f64,
    p99: f64,
    failed: usize,
}

fn row(
    method: &str,
    rtol: f64,
    set: &[Design],
    reference: &[Option<Metrics>],
    run: impl Fn(&Problem) -> Option<(Metrics, usize)>,
) -> Row {
    let start = Instant::now();
    let out: Vec<_> = set
        .iter()
        .map(|d| run(&d.problem(Physics::Paper, Some(rtol))))
        .collect();
    let time_per_run_s = start.elapsed().as_secs_f64() / set.len() as f64;
    let mut err = Vec::new();
    let (mut steps, mut failed) = (0, 0);
    for (o, r) in out.iter().zip(reference) {
        match (o, r) {
            (Some((m, n)), Some(r)) => {
                err.push(errors(m, r).braking_time);
                steps += n;
            }
            _ => failed += 1,
        }
    }
    Row {
        method: method.into(),
        rtol,
        mean_steps: steps as f64 / err.len().max(1) as f64,
        time_per_run_s,
        worst: err.iter().cloned().fold(0.0, f64::max),
        p99: quantile(&err, 0.99),
        failed,
    }
}

fn ours(method: Method) -> impl Fn(&Problem) -> Option<(Metrics, usize)> {
    move |p: &Problem| {
        let mut p = p.clone();
        p.method = method;
        simulate(&p, &Options::default())
            .ok()
            .map(|s| (s.metrics, s.stats.steps))
    }
}

fn accuracy_table() {
    let set = designs(100, SEED);
    let reference: Vec<Option<Metrics>> = set
        .iter()
        .map(|d| box_designs::metrics(&d.problem(Physics::Paper, Some(REFERENCE_RTOL))))
        .collect();
    let default = Problem::default();
    let mut rows = Vec::new();
    for method in [Method::Rodas4, Method::TrBdf2] {
        for rtol in [1e-4, 1e-5, 1e-6, 1e-7, 1e-8] {
            rows.push(row(method.label(), rtol, &set, &reference, ours(method)));
        }
    }
    for rtol in [1e-6, 1e-8] {
        rows.push(row("diffsol BDF", rtol, &set, &reference, diffsol_bdf));
    }
    rows.push(row(
        "diffsol BDF, SPEC §1 atol",
        1e-6,
        &set,
        &reference,
        |p: &Problem| diffsol_bdf_with(p, SPEC_ATOL),
    ));
    eprintln!(
        "\nbraking-time error against {} at rtol {REFERENCE_RTOL:e}, 100 designs from the box (seed {SEED}), paper physics; default: {}, rtol {:e}",
        default.method.label(),
        default.method.label(),
        default.params.rtol
    );
    eprintln!("| method | rtol | mean steps | time per run | worst error | 99th percentile |");
    eprintln!("|---|---|---|---|---|---|");
    for r in &rows {
        eprintln!(
            "| {} | {:e} | {:.0} | {:.3} ms | {:.2e} | {:.2e} |{}",
            r.method,
            r.rtol,
            r.mean_steps,
            r.time_per_run_s * 1e3,
            r.worst,
            r.p99,
            if r.failed > 0 {
                format!(" {} failed", r.failed)
            } else {
                String::new()
            }
        );
    }
}

/// Median per-run time of ours and diffsol on the Fig. 4 case, measured alternately.
fn head_to_head() {
    let p = Problem::default();
    let s = simulate(&p, &Options::default()).expect("Fig. 4 case runs");
    let (dm, dsteps) = diffsol_bdf(&p).expect("diffsol runs");
    let (sm, ssteps) = diffsol_bdf_with(&p, SPEC_ATOL).expect("diffsol runs");
    eprintln!(
        "\nFig. 4 case, rtol 1e-6: {} {} steps ({} rejected), {} rhs, {} Jacobians, braking time {:.5} s; diffsol BDF {dsteps} steps, braking time {:.5} s; diffsol BDF with SPEC §1 atol {ssteps} steps, braking time {:.5} s",
        p.method.label(),
        s.stats.steps,
        s.stats.rejected_steps,
        s.stats.rhs_evaluations,
        s.stats.jacobian_evaluations,
        s.metrics.braking_time_s,
        dm.braking_time_s,
        sm.braking_time_s
    );
    let time = |f: &dyn Fn(), n: usize| {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        t.elapsed().as_secs_f64() / n as f64
    };
    let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..15 {
        a.push(time(
            &|| {
                std::hint::black_box(simulate(std::hint::black_box(&p), &Options::default()))
                    .expect("runs");
            },
            40,
        ));
        b.push(time(
            &|| {
                std::hint::black_box(diffsol_bdf(std::hint::black_box(&p))).expect("runs");
            },
            10,
        ));
        c.push(time(
            &|| {
                std::hint::black_box(diffsol_bdf_with(std::hint::black_box(&p), SPEC_ATOL))
                    .expect("runs");
            },
            5,
        ));
    }
    let (ta, tb, tc) = (quantile(&a, 0.5), quantile(&b, 0.5), quantile(&c, 0.5));
    eprintln!(
        "Fig. 4 head to head (alternating, median of 15 rounds): {} {:.3} ms; diffsol BDF, same tolerances, {:.3} ms ({:.1}x); diffsol BDF, SPEC §1 atol, {:.3} ms ({:.1}x)",
        p.method.label(),
        ta * 1e3,
        tb * 1e3,
        tb / ta,
        tc * 1e3,
        tc / ta
    );
}

fn fig4(c: &mut Criterion) {
    accuracy_table();
    head_to_head();
    let p = Problem::default();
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
