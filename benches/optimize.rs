//! Optimizer verification (issue 5, item 5): simulations and wall time to reach within 1 % of a
//! brute-force optimum, for our optimizer and two plain peers on the same kernel.
//!
//! Reduced problem: m = 47 kg, pmax = 20.63 MPa, free opening 0.3–0.5 mm and response time
//! 0–50 ms, no throttles, required speed = the baseline's (t_sp = 0, largest opening under pmax,
//! ≈ 1.015 m/s). Feasible: the run succeeds without end contact, peak ≤ pmax, steady speed ≥
//! v_req and stroke margin ≥ 2 % of the stroke — the optimizer's own definition.
//!
//! * brute force: 41 × 101 grid over the box → T* (computed once at the start, in parallel);
//! * ours: `advisor::optimize::optimize` with default settings on the reduced space, seeds 1–3;
//!   simulations to the band and wall time from `Observer::evaluated` (every simulation in
//!   evaluation order, after its batch finished);
//! * COBYLA (`cobyla` crate): objective t_b, constraints 1 − peak/pmax ≥ 0, v/v_req − 1 ≥ 0,
//!   margin/margin_req − 1 ≥ 0, variables scaled to [0, 1]², started at the baseline
//!   (opening at the baseline, t_sp = 0), rhobeg 0.05 / 0.1 / 0.2, xtol 1e-3;
//! * Nelder–Mead (argmin) on t_b + μ·violation, μ = 10 s per unit of normalised violation
//!   (violation as the optimizer's: relative peak excess + relative speed shortfall + relative
//!   margin shortfall; a failed run is t_b = 1 s with violation 10), points clamped to the box,
//!   started at the baseline with simplex edges 0.05 / 0.1 / 0.2.
//!
//! Every method pays the baseline bisection (the peers need it for their start point and v_req),
//! so its simulations are included in every count. Peers run serially; ours evaluates its
//! batches on rayon's pool, so its wall time benefits from the cores, its counts do not.
//! Budget 2000 simulations per run. Run: `cargo bench --bench optimize`.

use advisor::optimize::{
    baseline, evaluate, optimize, BaselineOutcome, Design, DesignSpace, Evaluation, Observer,
    Settings, Var,
};
use advisor::problem::Problem;
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::cell::RefCell;
use std::collections::HashMap;
use std::time::{Duration, Instant};

const PMAX: f64 = 20.63e6;
const OPENING: (f64, f64) = (0.3e-3, 0.5e-3);
const RESPONSE: (f64, f64) = (0.0, 0.05);
const BUDGET: usize = 2000;
const BAND: f64 = 1.01;
/// Penalty weight of Nelder–Mead, s per unit of normalised violation.
const MU: f64 = 10.0;
const GRID: (usize, usize) = (41, 101);
/// Starts of the peers: COBYLA's rhobeg and Nelder–Mead's simplex edge, in the unit box.
const STEPS: [f64; 5] = [0.02, 0.05, 0.1, 0.2, 0.3];

struct Reduced {
    base: Problem,
    space: DesignSpace,
    v_req: f64,
    margin: f64,
    u0: Vec<f64>,
    baseline_evals: usize,
    baseline_tb: f64,
}

impl Reduced {
    fn new() -> Self {
        let mut base = Problem::default();
        base.set_text("mass", "47kg").unwrap();
        let space = DesignSpace {
            vars: vec![
                (Var::Opening, OPENING.0, OPENING.1),
                (Var::ResponseTime, RESPONSE.0, RESPONSE.1),
            ],
        };
        let b = match baseline(&base, PMAX, OPENING).unwrap() {
            BaselineOutcome::Found(b) => b,
            BaselineOutcome::Infeasible(_) => panic!("no baseline"),
        };
        let m = b.evaluation.metrics.unwrap();
        let u0 = space.encode(&[b.evaluation.design.opening_m, 0.0]);
        let margin = 0.02 * base.params.stroke;
        Self {
            base,
            space,
            v_req: m.steady_speed_m_s.abs(),
            margin,
            u0,
            baseline_evals: b.evaluations,
            baseline_tb: m.braking_time_s,
        }
    }

    fn design(&self, u: &[f64]) -> Design {
        let x = self.space.decode(u);
        Design {
            opening_m: x[0],
            response_time_s: x[1],
            throttle_a_m2: None,
            throttle_b_m2: None,
            relief_pressure_pa: None,
        }
    }

    /// Normalised violation (the optimizer's definition); 10 for a failed run.
    fn violation(&self, e: &Evaluation) -> f64 {
        match e.metrics.filter(|m| m.end_contact_time_s.is_none()) {
            None => 10.0,
            Some(m) => {
                (m.peak_pressure_pa / PMAX - 1.0).max(0.0)
                    + (1.0 - m.stroke_margin_m / self.margin).max(0.0)
                    + (1.0 - m.steady_speed_m_s.abs() / self.v_req).max(0.0)
            }
        }
    }

    fn feasible_tb(&self, e: &Evaluation) -> Option<f64> {
        (self.violation(e) == 0.0).then(|| e.metrics.unwrap().braking_time_s)
    }

    /// Brute force over the grid: (T*, its design).
    fn brute_force(&self) -> (f64, Design) {
        let pts: Vec<(usize, usize)> = (0..GRID.0)
            .flat_map(|i| (0..GRID.1).map(move |j| (i, j)))
            .collect();
        pts.par_iter()
            .filter_map(|&(i, j)| {
                let u = [
                    i as f64 / (GRID.0 - 1) as f64,
                    j as f64 / (GRID.1 - 1) as f64,
                ];
                let d = self.design(&u);
                self.feasible_tb(&evaluate(&self.base, &d)).map(|t| (t, d))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("a feasible grid point")
    }
}

/// One row of the table.
struct Row {
    method: String,
    start: String,
    to_band: Option<(usize, Duration)>,
    sims: usize,
    wall: Duration,
    best: f64,
    stalled: String,
}

/// Cached, counting evaluator for the peers (serial).
struct Tracker<'a> {
    r: &'a Reduced,
    target: f64,
    start: Instant,
    cache: RefCell<HashMap<[u64; 2], Evaluation>>,
    state: RefCell<(usize, f64, Option<(usize, Duration)>)>, // sims, best feasible, band hit
}

impl<'a> Tracker<'a> {
    fn new(r: &'a Reduced, target: f64) -> Self {
        Self {
            r,
            target,
            start: Instant::now(),
            cache: RefCell::new(HashMap::new()),
            state: RefCell::new((r.baseline_evals, f64::INFINITY, None)),
        }
    }

    fn eval(&self, u: &[f64]) -> Evaluation {
        let d = self.r.design(u);
        let key = [d.opening_m.to_bits(), d.response_time_s.to_bits()];
        if let Some(e) = self.cache.borrow().get(&key) {
            return e.clone();
        }
        let e = evaluate(&self.r.base, &d);
        let mut s = self.state.borrow_mut();
        s.0 += 1;
        if let Some(t) = self.r.feasible_tb(&e) {
            s.1 = s.1.min(t);
            if s.2.is_none() && s.1 <= self.target {
                s.2 = Some((s.0, self.start.elapsed()));
            }
        }
        self.cache.borrow_mut().insert(key, e.clone());
        e
    }

    fn exhausted(&self) -> bool {
        self.state.borrow().0 >= BUDGET
    }

    fn row(&self, method: &str, start: String, converged_early: bool) -> Row {
        let s = *self.state.borrow();
        let stalled = match (s.2, converged_early) {
            (Some(_), _) => "no".to_string(),
            (None, true) => format!(
                "yes (converged at {:.1} % of baseline t_b)",
                100.0 * s.1 / self.r.baseline_tb
            ),
            (None, false) => "budget exhausted".to_string(),
        };
        Row {
            method: method.into(),
            start,
            to_band: s.2,
            sims: s.0,
            wall: self.start.elapsed(),
            best: s.1,
            stalled,
        }
    }
}

/// Records every simulation of our search with the time its batch finished.
struct Clock {
    start: Instant,
    evals: Vec<(usize, Evaluation, Duration)>,
}

impl Observer for Clock {
    fn progress(&mut self, _: &str, _: usize) {}
    fn evaluated(&mut self, n: usize, e: &Evaluation) {
        self.evals.push((n, e.clone(), self.start.elapsed()));
    }
}

fn ours(r: &Reduced, target: f64, seed: u64, samples_per_var: usize) -> Row {
    let s = Settings {
        space: r.space.clone(),
        seed,
        samples_per_var,
        ..Settings::new(PMAX)
    };
    let mut clock = Clock {
        start: Instant::now(),
        evals: Vec::new(),
    };
    let res = optimize(&r.base, &s, &mut clock).unwrap();
    let wall = clock.start.elapsed();
    assert!((res.required_speed_m_s - r.v_req).abs() < 1e-12);
    // First simulation at which the best feasible value so far is within the band.
    let hit = clock
        .evals
        .iter()
        .find(|(_, e, _)| r.feasible_tb(e).is_some_and(|t| t <= target))
        .map(|(n, _, t)| (*n, *t));
    assert!(res.feasible);
    let best = res.best.metrics.unwrap().braking_time_s;
    Row {
        method: if samples_per_var == Settings::new(PMAX).samples_per_var {
            "ours (default settings)".into()
        } else {
            format!("ours (samples_per_var {samples_per_var})")
        },
        start: format!("seed {seed}"),
        to_band: hit,
        sims: res.evaluations,
        wall,
        best,
        stalled: if hit.is_some() {
            "no".into()
        } else {
            "yes".into()
        },
    }
}

fn cobyla_run(r: &Reduced, target: f64, rhobeg: f64) -> Row {
    let tr = Tracker::new(r, target);
    let obj = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics.map_or(1.0, |m| m.braking_time_s)
    };
    let c_peak = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics.map_or(-1.0, |m| 1.0 - m.peak_pressure_pa / PMAX)
    };
    let c_speed = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics
            .map_or(-1.0, |m| m.steady_speed_m_s.abs() / r.v_req - 1.0)
    };
    let c_margin = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics
            .filter(|m| m.end_contact_time_s.is_none())
            .map_or(-1.0, |m| m.stroke_margin_m / r.margin - 1.0)
    };
    let cons: Vec<&dyn cobyla::Func<()>> = vec![&c_peak, &c_speed, &c_margin];
    let out = cobyla::minimize(
        obj,
        &r.u0,
        &[(0.0, 1.0), (0.0, 1.0)],
        &cons,
        (),
        BUDGET - r.baseline_evals,
        cobyla::RhoBeg::All(rhobeg),
        Some(cobyla::StopTols {
            xtol_abs: vec![1e-3; 2],
            ..Default::default()
        }),
    );
    let early = !matches!(out, Ok((cobyla::SuccessStatus::MaxEvalReached, _, _)));
    tr.row("COBYLA (constraints)", format!("rhobeg {rhobeg}"), early)
}

struct Penalised<'a> {
    tr: &'a Tracker<'a>,
}

impl CostFunction for Penalised<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Vec<f64>) -> Result<f64, ArgminError> {
        if self.tr.exhausted() {
            return Err(argmin::core::Error::msg("budget"));
        }
        let e = self.tr.eval(u);
        let tb = e.metrics.map_or(1.0, |m| m.braking_time_s);
        Ok(tb + MU * self.tr.r.violation(&e))
    }
}

fn nelder_mead_run(r: &Reduced, target: f64, h: f64) -> Row {
    let tr = Tracker::new(r, target);
    let mut simplex = vec![r.u0.clone()];
    for j in 0..2 {
        let mut p = r.u0.clone();
        p[j] += h;
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-6).unwrap();
    let res = Executor::new(Penalised { tr: &tr }, solver)
        .configure(|s| s.max_iters(100_000))
        .run();
    let early = res.is_ok() && !tr.exhausted();
    tr.row("Nelder-Mead (penalty mu=10)", format!("edge {h}"), early)
}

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
    let t0 = Instant::now();
    let r = Reduced::new();
    let (t_star, d_star) = r.brute_force();
    let target = BAND * t_star;
    println!(
        "reduced problem: m 47 kg, pmax 20.63 MPa, opening 0.3-0.5 mm, t_sp 0-50 ms, no throttles"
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
    for spv in [48, 8] {
        for seed in 1..=5 {
            rows.push(ours(&r, target, seed, spv));
        }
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
    println!("\ntotal {:.1} s", t0.elapsed().as_secs_f64());
}
