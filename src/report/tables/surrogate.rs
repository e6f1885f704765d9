//! `advisor fit` (each model's quality, its shape constraints and the candidates of the
//! selection) and `advisor predict` (the point, the solution, the predictions, the
//! extrapolation warnings) as text.

use crate::numerics::table::column_dim;
use crate::spelling::{Setting, Spelling};
use crate::surrogate::{Candidate, ConstraintKind, ErrorBasis, Model};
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
            .map(|c| {
                let note = c
                    .note
                    .as_deref()
                    .map_or(String::new(), |n| format!(" ({n})"));
                format!("{} {:.2} %{note}", c.model, c.cv_rrmse_pct)
            })
            .collect();
        s.push_str(&parts.join(", "));
        s.push('\n');
        // The best of each family, so that the choice between families is visible at a glance.
        let mut best: Vec<&Candidate> = Vec::new();
        for c in &m.selection {
            let family = c.model.split(' ').next().unwrap_or_default();
            match best.iter_mut().find(|b| b.model.starts_with(family)) {
                Some(b) if c.cv_rmse < b.cv_rmse => *b = c,
                Some(_) => {}
                None => best.push(c),
            }
        }
        if best.len() > 1 {
            let parts: Vec<String> = best
                .iter()
                .map(|c| format!("{} {:.2} %", c.model, c.cv_rrmse_pct))
                .collect();
            s.push_str(&format!(
                "  best of each family (CV RRMSE): {}\n",
                parts.join(", ")
            ));
        }
    }
    if !m.not_fitted.is_empty() {
        let parts: Vec<String> = m
            .not_fitted
            .iter()
            .map(|c| format!("{}: {}", c.model, c.reason))
            .collect();
        s.push_str(&format!("  not fitted: {}\n", parts.join("; ")));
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

/// The standard error of each prediction and its basis, by response name.
pub(crate) type StandardErrors<'a> = (&'a BTreeMap<String, f64>, &'a BTreeMap<String, ErrorBasis>);

/// What a prediction's table shows.
pub struct PredictView<'a> {
    /// The inputs given, SI, by name.
    pub at: &'a BTreeMap<String, f64>,
    /// The solution of an inverse question.
    pub solution: Option<&'a BTreeMap<String, f64>>,
    /// Each response's value at `at`, SI, by name.
    pub prediction: &'a BTreeMap<String, f64>,
    /// The standard error of each prediction and its basis.
    pub standard_error: Option<StandardErrors<'a>>,
    /// What binds an inverse question's solution (`None` inside: the box edge).
    pub binding: Option<Option<&'a str>>,
    /// The inputs outside the data's box.
    pub extrapolation: &'a [String],
}

/// A prediction: the point, the solution of an inverse question, the predictions (each in the
/// unit its column names, `peak_pressure_pa` in MPa), each standard error on a line of its own
/// with where it comes from, what binds, the extrapolation warnings.
pub fn predict_table(v: &PredictView) -> String {
    let mut s = String::new();
    let shown = |k: &str, x: f64| format_quantity(x, column_dim(k));
    let empty = BTreeMap::new();
    for (key, values) in [
        ("at", v.at),
        ("solution", v.solution.unwrap_or(&empty)),
        ("prediction", v.prediction),
    ] {
        for (k, x) in values {
            s.push_str(&format!("{key:<11} {k:<24} {}\n", shown(k, *x)));
        }
    }
    if let Some((errors, basis)) = v.standard_error {
        for (k, se) in errors {
            let from = match basis.get(k) {
                Some(ErrorBasis::Kriging) => "kriging's error at the point",
                _ => "the fit's cross-validated RMSE",
            };
            s.push_str(&format!(
                "{:<11} {k:<24} {} ({from})\n",
                "± std error",
                shown(k, *se)
            ));
        }
    }
    if let Some(b) = v.binding {
        s.push_str(&format!(
            "{:<11} {}\n",
            "binding",
            b.unwrap_or("none (the box edge)")
        ));
    }
    for w in v.extrapolation {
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
