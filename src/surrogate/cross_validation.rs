//! Cross-validation and the selection of a candidate: leave-one-out for n ≤ 200, else 10 folds
//! of the rows i mod 10; each candidate is fitted without its fold and predicts it; the
//! candidate with the least cross-validated RMSE is chosen, and its cross-validated predictions
//! are the model's reported quality (paper eqs. 13–14).

use super::fit::{fit_spec, Prepared, Spec};
use super::quality;
use super::{Candidate, Dataset, SurrogateError};

/// The outcome of the selection.
pub(super) struct Selection {
    /// The chosen candidate and its cross-validated predictions (response units).
    pub(super) best: Spec,
    pub(super) best_cv: Vec<f64>,
    /// Every candidate that could be cross-validated, with its figures.
    pub(super) tried: Vec<Candidate>,
    /// The method in words: "leave-one-out" or "k-fold (k = 10)".
    pub(super) method: String,
}

/// Cross-validate every candidate and choose the best. A candidate with too few training points
/// or a numerical failure is skipped; when it was the only one (family and degree given) its
/// error is the answer, and when none is left the first error is.
pub(super) fn select(
    prep: &Prepared,
    candidates: &[Spec],
    data: &Dataset,
) -> Result<Selection, SurrogateError> {
    let n = data.y.len();
    let dim = data.inputs.len();
    let folds = folds(n);
    let train_min = n - folds.iter().map(Vec::len).max().unwrap_or(0);
    let explicit = candidates.len() == 1;
    let mut tried: Vec<(Spec, Vec<f64>)> = Vec::new();
    let mut first_err = None;
    for &spec in candidates {
        let need = spec.n_coef(dim);
        if train_min < need || n < 2 {
            if explicit || first_err.is_none() {
                let e = SurrogateError::TooFewPoints {
                    what: format!("{} in {dim} input(s)", spec.name()),
                    terms: need,
                    need: need + 1,
                    n,
                };
                if explicit {
                    return Err(e);
                }
                first_err = Some(e);
            }
            continue;
        }
        match cross_validate(prep, spec, &folds) {
            Ok(cv) => tried.push((spec, cv)),
            Err(cause) => {
                let e = SurrogateError::Numerical {
                    response: data.response.clone(),
                    what: spec.name(),
                    cause,
                };
                if explicit {
                    return Err(e);
                }
                first_err.get_or_insert(e);
            }
        }
    }
    let method = if n <= 200 {
        "leave-one-out".to_string()
    } else {
        format!("k-fold (k = {})", folds.len())
    };
    let score = |cv: &[f64]| quality::rmse(&data.y, cv);
    let best = tried
        .iter()
        .min_by(|a, b| score(&a.1).total_cmp(&score(&b.1)))
        .ok_or_else(|| {
            first_err.clone().unwrap_or_else(|| SurrogateError::NoData {
                response: data.response.clone(),
            })
        })?;
    let (best, best_cv) = (best.0, best.1.clone());
    let tried = tried
        .iter()
        .map(|(s, cv)| Candidate {
            model: s.name(),
            cv_rmse: quality::rmse(&data.y, cv),
            cv_rrmse_pct: quality::rrmse_pct(&data.y, cv),
        })
        .collect();
    Ok(Selection {
        best,
        best_cv,
        tried,
        method,
    })
}

/// Cross-validation folds: leave-one-out for n ≤ 200, else 10 folds of i mod 10.
pub(super) fn folds(n: usize) -> Vec<Vec<usize>> {
    if n <= 200 {
        (0..n).map(|i| vec![i]).collect()
    } else {
        (0..10).map(|k| (k..n).step_by(10).collect()).collect()
    }
}

/// Cross-validated predictions (response units) of `spec`.
fn cross_validate(p: &Prepared, spec: Spec, folds: &[Vec<usize>]) -> Result<Vec<f64>, String> {
    let n = p.u.len();
    let mut out = vec![f64::NAN; n];
    let mut held = vec![false; n];
    for f in folds {
        for &i in f {
            held[i] = true;
        }
        let train: Vec<usize> = (0..n).filter(|&i| !held[i]).collect();
        let (s, _) = fit_spec(p, spec, &train)?;
        for &i in f {
            out[i] = p.response_tf.invert(s.eval(&p.u[i]));
            held[i] = false;
        }
    }
    Ok(out)
}
