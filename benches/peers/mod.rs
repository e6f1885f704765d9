//! The optimizer-verification harness, shared by `benches/optimize.rs` (the table)
//! and `benches/optimize_peers.rs` (the pinned criterion): the reduced problem, its brute-force
//! optimum, our optimizer and two plain peers on the same kernel, each counted by the simulation
//! at which its best feasible design first enters the 1 % band.
//!
//! Reduced problem: m = 47 kg, pmax = 20.63 MPa, free opening 0.3–0.5 mm and response time
//! 0–50 ms, no throttles, required speed = the baseline's (t_sp = 0, largest opening under pmax,
//! ≈ 1.015 m/s). Feasible: the run succeeds without end contact, peak ≤ pmax, steady speed ≥
//! v_req and stroke margin ≥ 2 % of the stroke — the optimizer's own definition.
#![allow(dead_code)] // the bench and the test each use their own subset

use advisor::optimize::{
    baseline, evaluate, optimize, BaselineOutcome, Design, DesignSpace, Evaluation, Limits,
    Settings, Var, DEFAULT_STROKE_MARGIN_FRACTION,
};
use advisor::problem::Problem;
use advisor::progress::{Observer, Phase};
use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use std::cell::RefCell;
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// The reduced problem: pmax, mass, opening box.
pub const PMAX: f64 = 20.63e6;
pub const MASS: &str = "47kg";
pub const OPENING: (f64, f64) = (0.3e-3, 0.5e-3);
pub const RESPONSE: (f64, f64) = (0.0, 0.05);
/// A second reduced problem, not the one the default settings were chosen on: heavier, lower
/// limit (mass, pmax, opening box).
pub const SECOND: (&str, f64, (f64, f64)) = ("57kg", 15e6, (0.2e-3, 0.4e-3));
pub const BUDGET: usize = 2000;
pub const BAND: f64 = 1.01;
/// Penalty weight of Nelder–Mead, s per unit of normalised violation.
pub const MU: f64 = 10.0;
pub const GRID: (usize, usize) = (41, 101);
/// Starts of the peers: COBYLA's rhobeg and Nelder–Mead's simplex edge, in the unit box.
pub const STEPS: [f64; 5] = [0.02, 0.05, 0.1, 0.2, 0.3];

pub struct Reduced {
    pub base: Problem,
    pub pmax: f64,
    pub space: DesignSpace,
    pub v_req: f64,
    pub margin: f64,
    pub u0: Vec<f64>,
    pub baseline_evals: usize,
    pub baseline_tb: f64,
}

impl Default for Reduced {
    fn default() -> Self {
        Self::new(MASS, PMAX, OPENING)
    }
}

impl Reduced {
    /// The reduced problem for a mass, a pressure limit and an opening box (response time
    /// 0–50 ms).
    pub fn new(mass: &str, pmax: f64, opening: (f64, f64)) -> Self {
        let mut base = Problem::default();
        base.set_text("mass", mass).unwrap();
        let space = DesignSpace {
            vars: vec![
                (Var::Opening, opening.0, opening.1),
                (Var::ResponseTime, RESPONSE.0, RESPONSE.1),
            ],
        };
        let b = match baseline(&base, pmax, opening).unwrap() {
            BaselineOutcome::Found(b) => b,
            BaselineOutcome::Infeasible(_) => panic!("no baseline"),
        };
        let m = b.evaluation.metrics().unwrap();
        let u0 = space.encode(&[b.evaluation.design.opening_m, 0.0]);
        let margin = DEFAULT_STROKE_MARGIN_FRACTION * base.params.stroke;
        Self {
            base,
            pmax,
            space,
            // The requirement exactly as the optimizer takes it from the baseline.
            v_req: advisor::optimize::baseline_speed_requirement(m.steady_speed_m_s.abs()),
            margin,
            u0,
            baseline_evals: b.evaluations,
            baseline_tb: m.braking_time_s,
        }
    }

    pub fn design(&self, u: &[f64]) -> Design {
        let x = self.space.decode(u);
        Design {
            opening_m: x[0],
            response_time_s: x[1],
            throttle_a_m2: None,
            throttle_b_m2: None,
            relief_pressure_pa: None,
        }
    }

    /// Normalised violation, the optimizer's own ([`Limits::violation`]: peak, stroke margin
    /// and speed; `FAILED_RUN_VIOLATION` for a failed run).
    pub fn violation(&self, e: &Evaluation) -> f64 {
        Limits {
            pmax_pa: self.pmax,
            stroke_margin_m: Some(self.margin),
            min_speed_m_s: Some(self.v_req),
            max_braking_time_s: None,
            max_speed_m_s: None,
        }
        .violation(e)
    }

    pub fn feasible_tb(&self, e: &Evaluation) -> Option<f64> {
        (self.violation(e) == 0.0).then(|| e.metrics().unwrap().braking_time_s)
    }

    /// Brute force over the grid: (T*, its design).
    pub fn brute_force(&self) -> (f64, Design) {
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

/// The simulation (and the wall time) at which a run first had a feasible design in the band.
pub type BandHit = Option<(usize, Duration)>;

/// One row of the table.
pub struct Row {
    pub method: String,
    pub start: String,
    pub to_band: BandHit,
    pub sims: usize,
    pub wall: Duration,
    pub best: f64,
    pub stalled: String,
}

/// Cached, counting evaluator for the peers (serial).
pub struct Tracker<'a> {
    r: &'a Reduced,
    target: f64,
    start: Instant,
    cache: RefCell<HashMap<[u64; 2], Evaluation>>,
    state: RefCell<(usize, f64, BandHit)>, // sims, best feasible, band hit
}

impl<'a> Tracker<'a> {
    pub fn new(r: &'a Reduced, target: f64) -> Self {
        Self {
            r,
            target,
            start: Instant::now(),
            cache: RefCell::new(HashMap::new()),
            state: RefCell::new((r.baseline_evals, f64::INFINITY, None)),
        }
    }

    pub fn eval(&self, u: &[f64]) -> Evaluation {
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

    pub fn exhausted(&self) -> bool {
        self.state.borrow().0 >= BUDGET
    }

    pub fn row(&self, method: &str, start: String, converged_early: bool) -> Row {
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
pub struct Clock {
    start: Instant,
    evals: Vec<(usize, Evaluation, Duration)>,
}

impl Observer<Evaluation> for Clock {
    fn progress(&mut self, _: Phase, _: usize, _: Option<usize>) {}
    fn finished(&mut self, n: usize, e: &Evaluation) {
        self.evals.push((n, e.clone(), self.start.elapsed()));
    }
}

/// Ours with default settings, or with another first trust-region radius (the counterpart of the
/// peers' first step).
pub fn ours(r: &Reduced, target: f64, seed: u64, radius: Option<f64>) -> Row {
    let defaults = Settings::new(r.pmax);
    let s = Settings {
        space: r.space.clone(),
        seed,
        initial_radius: radius.unwrap_or(defaults.initial_radius),
        ..defaults
    };
    let mut clock = Clock {
        start: Instant::now(),
        evals: Vec::new(),
    };
    let res = optimize(&r.base, &s, &mut clock).unwrap();
    let wall = clock.start.elapsed();
    assert!((res.required_speed_m_s - r.v_req).abs() < 1e-12);
    // The observer saw every simulation of the search, numbered after the bisection's (whose
    // runs the search reuses and does not repeat).
    assert_eq!(clock.evals[0].0, r.baseline_evals + 1);
    assert_eq!(clock.evals.last().unwrap().0, res.evaluations);
    assert!(clock.evals.windows(2).all(|w| w[1].0 == w[0].0 + 1));
    // First simulation at which the best feasible value so far is within the band.
    let hit = clock
        .evals
        .iter()
        .find(|(_, e, _)| r.feasible_tb(e).is_some_and(|t| t <= target))
        .map(|(n, _, t)| (*n, *t));
    assert!(res.feasible);
    let best = res.best.metrics().unwrap().braking_time_s;
    Row {
        method: match radius {
            None => "ours (default settings)".into(),
            Some(_) => "ours (first radius varied)".into(),
        },
        start: match radius {
            None => format!("seed {seed}"),
            Some(h) => format!("radius {h}, seed {seed}"),
        },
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

pub fn cobyla_run(r: &Reduced, target: f64, rhobeg: f64) -> Row {
    let tr = Tracker::new(r, target);
    let obj = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics().map_or(1.0, |m| m.braking_time_s)
    };
    let c_peak = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics()
            .map_or(-1.0, |m| 1.0 - m.peak_pressure_pa / r.pmax)
    };
    let c_speed = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics()
            .map_or(-1.0, |m| m.steady_speed_m_s.abs() / r.v_req - 1.0)
    };
    let c_margin = |u: &[f64], _: &mut ()| {
        let e = tr.eval(u);
        e.metrics()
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

pub struct Penalised<'a> {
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
        let tb = e.metrics().map_or(1.0, |m| m.braking_time_s);
        Ok(tb + MU * self.tr.r.violation(&e))
    }
}

pub fn nelder_mead_run(r: &Reduced, target: f64, h: f64) -> Row {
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
