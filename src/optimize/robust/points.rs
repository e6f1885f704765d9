//! The envelope's points in the outer approximation: where the search starts, the design
//! points, the worst case over them, and the cuts, the points where a design breaks a limit
//! (a real-oil twin among them where its realistic peak exceeds pmax).

use crate::metrics::Metrics;
use crate::optimize::envelope::{worst_case, Envelope, Role};
use crate::optimize::{Design, Evaluation, Limits};

/// Indices of design points to start from: the heaviest mass of each direction at the nominal
/// parameters. The heaviest mass carries the most kinetic energy, so it brakes latest and peaks
/// highest; a lighter mass, a corner of the uncertainty box or a real-oil twin joins where
/// verification finds it binding ([`offenders`]), so a mass that binds nothing costs no search
/// (docs/numerics.md, "Where the envelope's search starts").
pub(super) fn initial_points(env: &Envelope) -> Vec<usize> {
    let (_, heaviest) = env.masses.range();
    let mut v: Vec<usize> = env
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.role == Role::Design && p.corner.is_none())
        .filter(|(_, p)| p.mass_kg == heaviest)
        .map(|(i, _)| i)
        .collect();
    if v.is_empty() {
        v.push(0);
    }
    v
}

/// Indices of the design points of `env` (not the real-oil checks).
pub(super) fn design_points(env: &Envelope) -> Vec<usize> {
    (0..env.len())
        .filter(|&i| env.points[i].role == Role::Design)
        .collect()
}

/// Worst-case evaluation over the design points only (the paper-physics answer).
pub(super) fn design_worst(env: &Envelope, d: &Design, evals: &[Evaluation]) -> Evaluation {
    let keep = design_points(env);
    let sub = env.subset(&keep);
    let e: Vec<Evaluation> = keep.iter().map(|&i| evals[i].clone()).collect();
    worst_case(&sub, d, &e)
}

/// The point of `idx` where `f` of the evaluation in `all` is largest, a failed run counting as
/// infinite (the last of equals).
pub(super) fn worst_at(
    idx: impl IntoIterator<Item = usize>,
    all: &[Evaluation],
    f: impl Fn(&Metrics) -> f64,
) -> Option<usize> {
    idx.into_iter().max_by(|&a, &b| {
        let v = |i: usize| all[i].metrics().map_or(f64::INFINITY, |m| f(&m));
        v(a).total_cmp(&v(b))
    })
}

/// Points where `evals` (of one design at every point of `env`) breaks `limits` or is worse
/// than `bound` in braking time: for each limit the worst point.
pub(super) fn offenders(
    env: &Envelope,
    evals: &[Evaluation],
    limits: &Limits,
    bound_s: f64,
) -> Vec<usize> {
    let mut out = Vec::new();
    if let Some(i) = evals.iter().position(|e| e.run.is_err()) {
        out.push(i);
    }
    let ms: Vec<(usize, Metrics)> = evals
        .iter()
        .enumerate()
        .filter_map(|(i, e)| e.metrics().map(|m| (i, m)))
        .collect();
    let design = |i: &usize| env.points[*i].role == Role::Design;
    let arg = |f: &dyn Fn(&Metrics) -> f64, only_design: bool| {
        ms.iter()
            .filter(|(i, _)| !only_design || design(i))
            .max_by(|a, b| f(&a.1).total_cmp(&f(&b.1)))
            .map(|(i, m)| (*i, f(m)))
    };
    if let Some((i, v)) = arg(&|m| m.rating_pressure_pa, false) {
        if v > limits.pmax_pa {
            out.push(i);
        }
    }
    // Realistic peaks separately (their own worst), so both kinds join.
    if let Some((i, v)) = ms
        .iter()
        .filter(|(i, _)| !design(i))
        .map(|(i, m)| (*i, m.rating_pressure_pa))
        .max_by(|a, b| a.1.total_cmp(&b.1))
    {
        if v > limits.pmax_pa {
            out.push(i);
        }
    }
    if let Some(r) = limits.stroke_margin_m {
        if let Some((i, v)) = arg(&|m| -m.stroke_margin_m, true) {
            if -v < r {
                out.push(i);
            }
        }
    }
    if let Some(r) = limits.min_speed_m_s {
        let dir = env.speed_direction();
        if let Some((i, v)) = ms
            .iter()
            .filter(|(i, _)| design(i) && env.points[*i].direction == dir)
            .map(|(i, m)| (*i, m.steady_speed_m_s.abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
        {
            if v < r {
                out.push(i);
            }
        }
    }
    if let Some((i, v)) = arg(&|m| m.braking_time_s, true) {
        if v > bound_s || limits.max_braking_time_s.is_some_and(|t| v > t) {
            out.push(i);
        }
    }
    if let Some((i, _)) = ms
        .iter()
        .find(|(i, m)| design(i) && m.end_contact_time_s.is_some())
    {
        out.push(*i);
    }
    out
}

/// Add the points of `new` not yet in `active`; whether any was.
pub(super) fn add_new(active: &mut Vec<usize>, new: &[usize]) -> bool {
    let mut grew = false;
    for &i in new {
        if !active.contains(&i) {
            active.push(i);
            grew = true;
        }
    }
    grew
}
