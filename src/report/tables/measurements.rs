//! `advisor validate` (the model against a measured series: RMSE, RRMSE and the paper's rating
//! per signal, eqs. 13–14) and `advisor calibrate` (the fitted parameters with their standard
//! errors and bounds, the figures before and after) as text.

use super::header;
use crate::calibrate::Calibration;
use crate::contract::RRMSE_NOTE;
use crate::params::spec;
use crate::problem::Problem;
use crate::units::{display_unit, format_in, format_quantity, format_significant, Dim};
use crate::validate::{Signal, SignalFit};
use std::fmt::Write;

/// The dimension of a signal, for showing it in its display unit (MPa, mm).
pub(crate) fn dim(s: Signal) -> Dim {
    match s {
        Signal::SpoolPosition | Signal::Position => Dim::Length,
        Signal::Velocity => Dim::Velocity,
        Signal::P1 | Signal::P2 => Dim::Pressure,
        Signal::Friction => Dim::Force,
    }
}

/// Table of the fit figures.
pub(crate) fn signals_table(s: &mut String, fits: &[SignalFit]) {
    let _ = writeln!(
        s,
        "  {:<18} {:>8} {:>16} {:>10}  rating",
        "signal", "samples", "RMSE", "RRMSE %"
    );
    for f in fits {
        let rr = f
            .rrmse_percent
            .map_or("—".to_string(), |r| format!("{r:.4}"));
        let rating = f.rating.map_or("—", |r| r.name());
        let _ = writeln!(
            s,
            "  {:<18} {:>8} {:>16} {:>10}  {}{}",
            f.signal.column(),
            f.samples,
            format_quantity(f.rmse, dim(f.signal)),
            rr,
            rating,
            f.note
                .as_ref()
                .map_or(String::new(), |n| format!("  ({n})")),
        );
    }
}

/// `advisor validate`: the header, the measured file and the fit of each signal.
pub fn validation_table(
    problem: &Problem,
    measured_origin: &str,
    measured_rows: usize,
    signals: &[SignalFit],
) -> String {
    let mut s = String::new();
    header(&mut s, "validate", problem);
    let _ = writeln!(s, "measured: {measured_origin} ({measured_rows} rows)");
    signals_table(&mut s, signals);
    let _ = writeln!(s, "{RRMSE_NOTE}");
    s
}

/// `advisor calibrate`: the header, the measured file and the iterations, each fitted parameter
/// (start, fitted, standard error, bounds; one unit per row, the fitted value's), the fit of
/// each signal before and after.
pub fn calibration_table(
    problem: &Problem,
    measured_origin: &str,
    measured_rows: usize,
    c: &Calibration,
) -> String {
    let mut s = String::new();
    header(&mut s, "calibrate", problem);
    let _ = writeln!(
        s,
        "measured: {} ({} rows); {} iterations, {} simulations{}",
        measured_origin,
        measured_rows,
        c.iterations,
        c.evaluations,
        if c.converged {
            ""
        } else {
            " (iteration limit reached)"
        }
    );
    let _ = writeln!(
        s,
        "  {:<22} {:>16} {:>16} {:>16}   bounds",
        "parameter", "start", "fitted", "std. error"
    );
    for ((f, v), u) in c.free.iter().zip(&c.values).zip(&c.uncertainty) {
        // One unit per row, the fitted value's (not m3 beside ml and mm3).
        let dim = spec(f.name).map(|s| s.dim);
        let unit = dim.map(|d| display_unit(*v, d));
        let fq = |x: f64| unit.map_or(format_significant(x, 4, 4), |u| format_in(x, u, 4));
        let _ = writeln!(
            s,
            "  {:<22} {:>16} {:>16} {:>16}   {} .. {}{}",
            f.name,
            fq(f.start),
            fq(*v),
            u.map_or("—".to_string(), fq),
            fq(f.lo),
            fq(f.hi),
            if c.at_bound.contains(&f.name) {
                "  (at bound)"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(s, "before (cost {:.4e}):", c.cost_before);
    signals_table(&mut s, &c.before);
    let _ = writeln!(s, "after (cost {:.4e}):", c.cost_after);
    signals_table(&mut s, &c.after);
    let _ = writeln!(s, "{RRMSE_NOTE}");
    s
}
