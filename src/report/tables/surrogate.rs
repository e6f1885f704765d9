//! `advisor fit` (each model's quality, its shape constraints and the candidates of the
//! selection) and `advisor predict` (the point, the solution, the predictions, the
//! extrapolation warnings) as text.

use crate::numerics::table::column_dim;
use crate::spelling::{Setting, Spelling};
use crate::surrogate::{ConstraintKind, Model};
use crate::units::format_quantity;
use std::collections::BTreeMap;

/// The quality of one fitted model.
pub fn fit_report(m: &Model) -> String {
    let mut s = format!("{}\n", m.summary());
    for c in &m.constraints {
        s.push_str(&format!(
            "  constraint {}{}: active at {} of {} grid points{}\n",
            match c.kind {
                ConstraintKind::NonDecreasing => "non-decreasing",
                ConstraintKind::Positive => "f >= 0",
            },
            c.input
                .as_deref()
                .map_or(String::new(), |i| format!(" in {i}")),
            c.active,
            c.grid_points,
            c.note
                .as_deref()
                .map_or(String::new(), |n| format!(" ({n})"))
        ));
    }
    if m.selection.len() > 1 {
        s.push_str("  candidates (CV RRMSE): ");
        let parts: Vec<String> = m
            .selection
            .iter()
            .map(|c| format!("{} {:.2} %", c.model, c.cv_rrmse_pct))
            .collect();
        s.push_str(&parts.join(", "));
        s.push('\n');
    }
    if !m.skipped_rows.is_empty() {
        s.push_str(&format!(
            "  skipped {} failed sweep row(s): {:?}\n",
            m.skipped_rows.len(),
            m.skipped_rows
        ));
    }
    s
}

/// A prediction: the point, the solution of an inverse question, the predictions (each in the
/// unit its column names, `peak_pressure_pa` in MPa), what binds, the extrapolation warnings.
pub fn predict_table(
    at: &BTreeMap<String, f64>,
    solution: Option<&BTreeMap<String, f64>>,
    prediction: &BTreeMap<String, f64>,
    binding: Option<Option<&str>>,
    extrapolation: &[String],
) -> String {
    let mut s = String::new();
    let empty = BTreeMap::new();
    for (key, values) in [
        ("at", at),
        ("solution", solution.unwrap_or(&empty)),
        ("prediction", prediction),
    ] {
        for (k, v) in values {
            let shown = format_quantity(*v, column_dim(k));
            s.push_str(&format!("{key:<11} {k:<24} {shown}\n"));
        }
    }
    if let Some(b) = binding {
        s.push_str(&format!(
            "{:<11} {}\n",
            "binding",
            b.unwrap_or("none (the box edge)")
        ));
    }
    for w in extrapolation {
        s.push_str(&format!("warning: {w}\n"));
    }
    s
}

/// The note on a contour level outside the fitted response over the data box (the figure
/// `figure` then has no iso-line).
pub fn contour_note(
    (response, level, lo, hi): (&str, f64, f64, f64),
    figure: &str,
    spelling: &dyn Spelling,
) -> String {
    let d = column_dim(response);
    format!(
        "{} {}: outside the fitted {response} over the data box ({} to {}), so {figure} has no iso-line",
        spelling.spell(Setting::Name("contour")),
        format_quantity(level, d),
        format_quantity(lo, d),
        format_quantity(hi, d),
    )
}
