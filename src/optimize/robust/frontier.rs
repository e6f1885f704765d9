//! The frontier made honest (step 4b of [`super`]): each row is the least braking time found
//! for its required speed. The main search aims at the highest requirement, so the designs it
//! evaluated rarely cover the slower rows: every row below the top is searched for at its own
//! speed (a few simulations placed by constrained expected improvement around the best design
//! known to meet it, on the points searched), then judged on every design point (module
//! `verdict`). A row that still brakes later there than a faster row's design, which meets its
//! speed too, takes that design ([`dominated`]); a row that repeats a faster row's design says
//! so ([`FrontierPoint::same_design_as_m_s`]); the recommended design is marked, as a row of its
//! own when the fragility rule chose a design no row holds.

use super::Ctx;
use crate::optimize::envelope::Envelope;
use crate::optimize::search::{search_at_speed, RowModels};
use crate::optimize::{
    Design, Evaluation, FrontierPoint, Objective, OptimizeError, OptimizeResult,
};

/// Search every row below the top, from the second-fastest down, at its speed; `seen` is
/// every design the last round evaluated on the `active` points of `check`. A row the evaluated
/// designs seem to cover may hold a design the search met by chance (on the guide's envelope
/// run, two such rows braked up to 8 % later than their own search finds).
pub(super) fn complete(
    ctx: &mut Ctx,
    check: &Envelope,
    active: &[usize],
    r: &mut OptimizeResult,
    seen: &[Evaluation],
) -> Result<(), OptimizeError> {
    if ctx.rs.given || !r.feasible || ctx.s.objective != Objective::BrakingTime {
        return Ok(());
    }
    let sub = check.subset(active);
    let f = |d: &Design| sub.evaluate(d);
    let mut known: Vec<Evaluation> = seen.to_vec();
    let mut models = RowModels::of(r);
    let n = r.frontier.len();
    for i in (0..n.saturating_sub(1)).rev() {
        let level = r.frontier[i].required_speed_m_s;
        // The best start known to meet this row: its own design or a faster row's.
        let start = std::iter::once(r.frontier[i].design)
            .chain(r.frontier[i + 1..].iter().map(|row| row.design))
            .flatten()
            .map(|d| lookup(&known, &d).unwrap_or_else(|| f(&d)))
            .filter(|e| e.metrics().is_some())
            .min_by(|a, b| bt(a).total_cmp(&bt(b)));
        let Some(start) = start else { continue };
        let found = search_at_speed(ctx.base, ctx.s, &f, &known, &start, level, &mut models)?;
        let pick = found.filter(|e| bt(e) < bt(&start)).unwrap_or(start);
        if let Some(m) = pick.metrics() {
            let row = &mut r.frontier[i];
            row.searched = row.design != Some(pick.design) || row.searched;
            row.design = Some(pick.design);
            row.braking_time_s = Some(m.braking_time_s);
            row.peak_pressure_pa = Some(m.peak_pressure_pa);
            row.steady_speed_m_s = Some(m.steady_speed_m_s);
        }
        known.push(pick);
    }
    Ok(())
}

/// After the rows (slowest requirement first) are judged on every design point: a row that
/// brakes later than a faster row's design that meets its required speed there takes that
/// design, for a faster row's design meets this row too (the rows were searched on the active
/// points only, where the order can differ).
pub(super) fn dominated(rows: &mut [FrontierPoint]) {
    let n = rows.len();
    for i in (0..n.saturating_sub(1)).rev() {
        let Some((row, faster)) = rows[i..].split_first_mut() else {
            continue;
        };
        let level = row.required_speed_m_s;
        let best = faster
            .iter()
            .filter(|f| f.steady_speed_m_s.is_some_and(|v| v.abs() >= level))
            .filter_map(|f| Some((f.braking_time_s?, f)))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((t_best, best)) = best else { continue };
        if row.braking_time_s.is_none_or(|t| t_best < t) {
            row.design = best.design;
            row.braking_time_s = best.braking_time_s;
            row.peak_pressure_pa = best.peak_pressure_pa;
            row.steady_speed_m_s = best.steady_speed_m_s;
        }
    }
}

/// The braking time of an evaluation (a failed run: infinite).
fn bt(e: &Evaluation) -> f64 {
    e.metrics().map_or(f64::INFINITY, |m| m.braking_time_s)
}

fn lookup(known: &[Evaluation], d: &Design) -> Option<Evaluation> {
    known.iter().find(|e| e.design == *d).cloned()
}

/// Mark the rows that repeat a faster row's design, and the recommended design (`best`, its
/// worst case over the envelope): its row, or a row of its own after the row of the required
/// speed when no row holds it.
pub(super) fn mark(r: &mut OptimizeResult) {
    let n = r.frontier.len();
    for i in 0..n {
        let Some(d) = r.frontier[i].design else {
            continue;
        };
        r.frontier[i].same_design_as_m_s = r.frontier[i + 1..]
            .iter()
            .rev()
            .find(|row| row.design == Some(d))
            .map(|row| row.required_speed_m_s);
    }
    if !r.feasible || n == 0 {
        return;
    }
    let best = r.best.design;
    if let Some(row) = r
        .frontier
        .iter_mut()
        .rev()
        .find(|row| row.design == Some(best))
    {
        row.recommended = true;
        return;
    }
    let m = r.best.metrics();
    r.frontier.push(FrontierPoint {
        required_speed_m_s: r.required_speed_m_s,
        braking_time_s: m.map(|m| m.braking_time_s),
        design: Some(best),
        peak_pressure_pa: m.map(|m| m.peak_pressure_pa),
        steady_speed_m_s: m.map(|m| m.steady_speed_m_s),
        recommended: true,
        same_design_as_m_s: None,
        searched: false,
        worst_at: None,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(level: f64, braking_time_s: f64, speed: f64, opening_mm: f64) -> FrontierPoint {
        FrontierPoint {
            required_speed_m_s: level,
            braking_time_s: Some(braking_time_s),
            design: Some(Design {
                opening_m: opening_mm * 1e-3,
                response_time_s: 0.03,
                throttle_a_m2: None,
                throttle_b_m2: None,
                relief_pressure_pa: None,
            }),
            peak_pressure_pa: Some(5e6),
            steady_speed_m_s: Some(speed),
            recommended: false,
            same_design_as_m_s: None,
            searched: true,
            worst_at: None,
        }
    }

    #[test]
    fn a_row_braking_later_than_a_faster_rows_design_that_meets_its_speed_takes_that_design() {
        // The 0.5 m/s row brakes later than the 0.6 m/s row's design, which moves at 0.62 m/s
        // on every point: it takes that design. The 0.6 m/s row brakes sooner than the 0.7 m/s
        // row's and keeps its own.
        let mut rows = vec![
            row(0.5, 0.070, 0.51, 0.20),
            row(0.6, 0.065, 0.62, 0.25),
            row(0.7, 0.068, 0.71, 0.29),
        ];
        dominated(&mut rows);
        assert_eq!(rows[0].design, rows[1].design);
        assert_eq!(rows[0].braking_time_s, Some(0.065));
        assert_eq!(rows[0].steady_speed_m_s, Some(0.62));
        assert_eq!(rows[0].required_speed_m_s, 0.5);
        assert_eq!(rows[1].braking_time_s, Some(0.065));
        assert_eq!(rows[2].braking_time_s, Some(0.068));
        // A faster row's design that misses this row's speed at some point (0.48 m/s worst
        // against 0.5 m/s required) does not meet it, however soon it brakes.
        let mut rows = vec![row(0.5, 0.070, 0.51, 0.20), row(0.6, 0.060, 0.48, 0.25)];
        dominated(&mut rows);
        assert_eq!(rows[0].braking_time_s, Some(0.070));
        assert_eq!(rows[0].design.unwrap().opening_m, 0.20e-3);
    }
}
