//! Cross-validation and the ranking of the candidates: leave-one-out for n ≤ 200, else 10 folds
//! of the rows i mod 10; each candidate is fitted without its fold and predicts it; the
//! candidates are ranked by cross-validated RMSE, the best one that can be used is chosen
//! ([`super::fit`]), and its cross-validated predictions are the model's reported quality (paper
//! eqs. 13–14). A kriging candidate's hyperparameters are estimated in every fold too (from
//! those of all rows), so that its error is as honest as a polynomial's.

use rayon::prelude::*;

use super::fit::{fit_kriging, fit_spec, Prepared, Spec, KRIGING_REFIT_POINTS, KRIGING_RESTARTS};
use super::quality;
use super::{Candidate, Dataset, Surface, SurrogateError};
use crate::numerics::kriging::Start;

/// The outcome of the selection.
pub(super) struct Selection {
    /// The candidates with their cross-validated predictions (response units), best first.
    pub(super) ranked: Vec<(Spec, Vec<f64>)>,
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
    if tried.is_empty() {
        return Err(first_err.unwrap_or_else(|| SurrogateError::NoData {
            response: data.response.clone(),
        }));
    }
    let candidates = tried
        .iter()
        .map(|(s, cv)| Candidate {
            model: s.name(),
            cv_rmse: quality::rmse(&data.y, cv),
            cv_rrmse_pct: quality::rrmse_pct(&data.y, cv),
            note: None,
        })
        .collect();
    let mut ranked = tried;
    ranked.sort_by(|a, b| score(&a.1).total_cmp(&score(&b.1)));
    Ok(Selection {
        ranked,
        tried: candidates,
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

/// Cross-validated predictions (response units) of `spec`, the folds fitted in parallel. A
/// kriging candidate's folds start from the hyperparameters of all rows
/// ([`KRIGING_REFIT_POINTS`]).
fn cross_validate(p: &Prepared, spec: Spec, folds: &[Vec<usize>]) -> Result<Vec<f64>, String> {
    let n = p.u.len();
    let start = match spec {
        Spec::Kriging(kernel, degree) => {
            let all: Vec<usize> = (0..n).collect();
            let k = fit_kriging(p, kernel, degree, &all, &Start::Restarts(KRIGING_RESTARTS))?;
            Some(if n <= KRIGING_REFIT_POINTS {
                Start::From(k.hyper.clone())
            } else {
                Start::Fixed(k.hyper.clone())
            })
        }
        _ => None,
    };
    let per_fold: Vec<Vec<(usize, f64)>> = folds
        .par_iter()
        .map(|f| {
            let train: Vec<usize> = (0..n).filter(|i| !f.contains(i)).collect();
            let surface = match (spec, &start) {
                (Spec::Kriging(kernel, degree), Some(s)) => {
                    Surface::Kriging(fit_kriging(p, kernel, degree, &train, s)?)
                }
                _ => fit_spec(p, spec, &train)?.0,
            };
            Ok(f.iter()
                .map(|&i| (i, p.response_tf.invert(surface.eval(&p.u[i]))))
                .collect())
        })
        .collect::<Result<_, String>>()?;
    let mut out = vec![f64::NAN; n];
    for (i, v) in per_fold.into_iter().flatten() {
        out[i] = v;
    }
    Ok(out)
}
