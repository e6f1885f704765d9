//! The envelope optimizer against brute force, shared by
//! `tests/envelope_brute.rs` and `benches/envelope.rs`.
//!
//! Problem: pmax 20.63 MPa, opening 0.3–0.5 mm and response time 0–50 ms free, no throttles,
//! over an envelope; the real-oil check off on both sides (the brute force judges the ideal
//! liquid, as the search then does). A design is feasible when its worst case over the
//! envelope's points meets the optimizer's limits: no failed run or end contact, peak ≤ pmax,
//! stroke margin ≥ 2 % of the stroke, the slowest extension ≥ the envelope baseline's speed.
//! The grid is 21 × 26 designs (0.01 mm × 2 ms); T* is its best worst-case braking time.
#![allow(dead_code)]

use advisor::optimize::{
    optimize_envelope, Design, DesignSpace, Envelope, Masses, RobustResult, RobustSettings,
    Settings, Uncertain, Var,
};
use advisor::problem::{Direction, Problem};
use rayon::prelude::*;

pub const PMAX: f64 = 20.63e6;
pub const OPENING: (f64, f64) = (0.3e-3, 0.5e-3);
pub const RESPONSE_TIME: (f64, f64) = (0.0, 0.050);
pub const GRID: (usize, usize) = (21, 26);
/// Ours must be within this fraction of T*.
pub const BAND: f64 = 0.01;

/// One envelope case.
pub struct Case {
    pub name: &'static str,
    pub masses: Masses,
    pub uncertain: &'static [&'static str],
}

/// The envelope case: 17–57 kg, both directions, nominal parameters.
pub fn interval_case() -> Case {
    Case {
        name: "17..57 kg, extend+retract",
        masses: Masses::Interval {
            lo_kg: 17.0,
            hi_kg: 57.0,
        },
        uncertain: &[],
    }
}

/// An uncertain case: 17 and 57 kg, both directions, bulk modulus ±15 %.
pub fn uncertain_case() -> Case {
    Case {
        name: "17,57 kg, extend+retract, bulk_modulus ±15 %",
        masses: Masses::List {
            masses_kg: vec![17.0, 57.0],
        },
        uncertain: &["bulk_modulus=±15%"],
    }
}

pub fn envelope(base: &Problem, c: &Case) -> Envelope {
    let u = c
        .uncertain
        .iter()
        .map(|t| Uncertain::parse(t, base).unwrap())
        .collect();
    Envelope::new(
        base,
        c.masses.clone(),
        &[Direction::Extend, Direction::Retract],
        u,
    )
    .unwrap()
}

pub fn settings() -> Settings {
    Settings {
        space: DesignSpace {
            vars: vec![
                (Var::Opening, OPENING.0, OPENING.1),
                (Var::ResponseTime, RESPONSE_TIME.0, RESPONSE_TIME.1),
            ],
        },
        ..Settings::new(PMAX)
    }
}

pub fn base() -> Problem {
    let mut p = Problem::default();
    p.set_text("mass", "57kg").unwrap();
    p
}

/// Ours, without the real-oil check.
pub fn ours(base: &Problem, env: &Envelope) -> RobustResult {
    let rs = RobustSettings {
        realistic_check: false,
        ..RobustSettings::default()
    };
    optimize_envelope(base, &settings(), env, &rs, &mut ()).unwrap()
}

/// Brute force over the grid at every point of `env` (its final, possibly grown, point set):
/// T* and its design, judged against `r`'s limits (the same baseline speed).
pub fn brute(env: &Envelope, r: &RobustResult) -> (f64, Design) {
    let mut designs = Vec::new();
    for i in 0..GRID.0 {
        for j in 0..GRID.1 {
            designs.push(Design {
                opening_m: OPENING.0 + (OPENING.1 - OPENING.0) * i as f64 / (GRID.0 - 1) as f64,
                response_time_s: RESPONSE_TIME.0
                    + (RESPONSE_TIME.1 - RESPONSE_TIME.0) * j as f64 / (GRID.1 - 1) as f64,
                throttle_a_m2: None,
                throttle_b_m2: None,
                relief_pressure_pa: None,
            });
        }
    }
    let limits = r.result.limits;
    designs
        .par_iter()
        .filter_map(|d| {
            let e = env.evaluate(d);
            (limits.violation(&e) == 0.0).then(|| (e.metrics().unwrap().braking_time_s, *d))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("a feasible grid design")
}

/// The two-basin landscape of realistic physics (single mass, extend, all four design
/// variables free, the CLI's default search): `optimize --pmax 20.63MPa --mass M --physics
/// realistic` against the best feasible design of an opening × response-time grid without
/// throttles, 0.05–1 mm in 0.01 mm × 0–50 ms in 2 ms (96 × 26 designs), judged against the
/// answer's own limits (its baseline's speed, pmax, the stroke margin).
pub mod basins {
    use super::PMAX;
    use advisor::optimize::{evaluate, other_basin, Design, Evaluation, Var};
    use advisor::{optimize, OptimizeAnswer, OptimizeRequest, Problem};
    use rayon::prelude::*;

    pub const GRID: (usize, usize) = (96, 26);
    /// The mass range of the check: every 2 kg from 17 to 57 kg.
    pub fn masses() -> Vec<f64> {
        (0..21).map(|i| 17.0 + 2.0 * i as f64).collect()
    }

    pub fn problem(mass_kg: f64) -> Problem {
        let mut p = Problem::default();
        p.set_text("mass", &format!("{mass_kg}kg")).unwrap();
        p.set_text("physics", "realistic").unwrap();
        p
    }

    pub fn ours(mass_kg: f64) -> OptimizeAnswer {
        optimize(&OptimizeRequest::new(problem(mass_kg), PMAX)).unwrap()
    }

    /// The grid's best feasible design under `answer`'s limits.
    pub fn brute(mass_kg: f64, answer: &OptimizeAnswer) -> Evaluation {
        let (lo, hi) = Var::Opening.default_bounds();
        let (t_lo, t_hi) = Var::ResponseTime.default_bounds();
        let p = problem(mass_kg);
        let limits = answer.result.result.limits;
        let designs: Vec<Design> = (0..GRID.0)
            .flat_map(|i| {
                (0..GRID.1).map(move |j| Design {
                    opening_m: lo + (hi - lo) * i as f64 / (GRID.0 - 1) as f64,
                    response_time_s: t_lo + (t_hi - t_lo) * j as f64 / (GRID.1 - 1) as f64,
                    throttle_a_m2: None,
                    throttle_b_m2: None,
                    relief_pressure_pa: None,
                })
            })
            .collect();
        designs
            .par_iter()
            .map(|d| evaluate(&p, d))
            .filter(|e| limits.violation(e) == 0.0)
            .min_by(|a, b| {
                let t = |e: &Evaluation| e.metrics().unwrap().braking_time_s;
                t(a).total_cmp(&t(b))
            })
            .expect("a feasible grid design")
    }

    /// How ours compares with the grid's best `star`: ours/T* − 1, and whether ours lists an
    /// alternative in the basin of `star` when its recommendation lies in another.
    pub struct Verdict {
        pub excess: f64,
        pub grid_basin_listed: bool,
    }

    pub fn verdict(answer: &OptimizeAnswer, star: &Evaluation) -> Verdict {
        let r = &answer.result.result;
        let t = r.best.metrics().unwrap().braking_time_s;
        let t_star = star.metrics().unwrap().braking_time_s;
        Verdict {
            excess: t / t_star - 1.0,
            grid_basin_listed: other_basin(&r.best, star)
                && r.alternatives.iter().any(|a| !other_basin(a, star)),
        }
    }

    /// One line of the comparison.
    pub fn line(mass_kg: f64, answer: &OptimizeAnswer, star: &Evaluation) -> String {
        let r = &answer.result.result;
        let m = r.best.metrics().unwrap();
        let s = star.metrics().unwrap();
        let v = verdict(answer, star);
        let alts: Vec<String> = r
            .alternatives
            .iter()
            .filter_map(|a| a.metrics())
            .map(|a| format!("{:.4} s at {:.3} m/s", a.braking_time_s, a.steady_speed_m_s))
            .collect();
        format!(
            "{mass_kg} kg: ours {:.4} s at {:.3} m/s, other basin [{}]; grid {:.4} s at {:.3} m/s ({:.2} mm, {:.0} ms); ours/grid - 1 = {:+.2} %{}",
            m.braking_time_s,
            m.steady_speed_m_s,
            alts.join(", "),
            s.braking_time_s,
            s.steady_speed_m_s,
            star.design.opening_m * 1e3,
            star.design.response_time_s * 1e3,
            100.0 * v.excess,
            if v.grid_basin_listed { ", the grid's basin listed" } else { "" }
        )
    }
}
