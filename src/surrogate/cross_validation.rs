//! Cross-validation and the ranking of the candidates: leave-one-out for n ≤ 200, else 10 folds
//! of the rows i mod 10; and where the data repeat an input's values (a sweep's grid: at most
//! n/2 distinct values, at least 3), each inner level of that input left out in turn (the rows
//! at one value together). Each candidate is fitted without its fold and predicts it; the
//! candidates are ranked by the RMSE of all these predictions, the best one that can be used is
//! chosen ([`super::fit`]), and its cross-validated predictions are the model's reported quality
//! (paper eqs. 13–14). A kriging candidate's hyperparameters are estimated in every fold too
//! (from those of all rows), so that its error is as honest as a polynomial's.
//!
//! Why the levels: on a tensor grid, leaving one point out keeps the other rows at its speed,
//! so the error never measures interpolation *along* the speed, which is what a point between
//! the grid's speeds asks of the model (on the Figs. 5–7 grid, leave-one-out alone preferred a
//! kriging surface whose speed correlation was too short: 0.24 % RRMSE of the peak between the
//! grid's points against the quartic's 0.09 %). An outer level is not left out: that would
//! measure extrapolation. Grouped (blocked) cross-validation: Roberts et al. 2017, Ecography
//! 40, 913–929.

use rayon::prelude::*;

use super::fit::{fit_kriging, fit_spec, Prepared, Spec, KRIGING_REFIT_POINTS, KRIGING_RESTARTS};
use super::quality;
use super::{Candidate, Dataset, NotFitted, Surface, SurrogateError};
use crate::numerics::kriging::Start;

/// The outcome of the selection.
pub(super) struct Selection {
    /// The candidates with their cross-validated predictions (row, response units), best first.
    pub(super) ranked: Vec<(Spec, Vec<(usize, f64)>)>,
    /// Every candidate that could be cross-validated, with its figures.
    pub(super) tried: Vec<Candidate>,
    /// The others, and why.
    pub(super) not_fitted: Vec<NotFitted>,
    /// The method in words: "leave-one-out", "k-fold (k = 10)", with the inputs whose levels
    /// were left out: "leave-one-out + levels of steady_speed_m_s, mass_kg".
    pub(super) method: String,
}

/// The folds of a cross-validation and the method in words.
pub(super) struct Plan {
    /// Rows left out together, one fold each.
    pub(super) folds: Vec<Vec<usize>>,
    pub(super) method: String,
}

/// Two scaled input values (box width 2) closer than this are one level of a grid: a sweep's
/// derived input (the steady speed of one opening at every mass) repeats to ~1e-9.
const LEVEL_TOLERANCE: f64 = 1e-6;

/// The plan for the scaled inputs `u` (rows) named `names`: the point folds of [`folds`], then
/// the inner levels of every input whose values repeat ([`levels`]).
pub(super) fn plan(u: &[Vec<f64>], names: &[String]) -> Plan {
    let n = u.len();
    let mut folds = folds(n);
    let mut method = if n <= 200 {
        "leave-one-out".to_string()
    } else {
        format!("k-fold (k = {})", folds.len())
    };
    let mut grouped = Vec::new();
    for (j, name) in names.iter().enumerate() {
        let lv = levels(u, j);
        if lv.len() >= 3 && 2 * lv.len() <= n {
            folds.extend(lv[1..lv.len() - 1].iter().cloned());
            grouped.push(name.as_str());
        }
    }
    if !grouped.is_empty() {
        method.push_str(&format!(" + levels of {}", grouped.join(", ")));
    }
    Plan { folds, method }
}

/// The rows of `u` grouped by the value of input `j` (values within [`LEVEL_TOLERANCE`] of the
/// previous one are one level), in increasing order of the value.
pub(super) fn levels(u: &[Vec<f64>], j: usize) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..u.len()).collect();
    order.sort_by(|&a, &b| u[a][j].total_cmp(&u[b][j]));
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for i in order {
        let v = u[i][j];
        match out.last_mut() {
            Some(level) if v - last <= LEVEL_TOLERANCE => level.push(i),
            _ => out.push(vec![i]),
        }
        last = v;
    }
    out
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
    let Plan { folds, method } = plan(&prep.u, &data.inputs);
    let train_min = n - folds.iter().map(Vec::len).max().unwrap_or(0);
    let explicit = candidates.len() == 1;
    let mut tried: Vec<(Spec, Vec<(usize, f64)>)> = Vec::new();
    let mut first_err = None;
    let mut not_fitted = Vec::new();
    for &spec in candidates {
        match try_candidate(prep, spec, &folds, train_min, data) {
            Ok(cv) => tried.push((spec, cv)),
            Err((e, reason)) => {
                if explicit {
                    return Err(e);
                }
                not_fitted.push(NotFitted {
                    model: spec.name(),
                    reason,
                });
                first_err.get_or_insert(e);
            }
        }
    }
    let score = |cv: &[(usize, f64)]| quality::cv_figures(&data.y, cv).0;
    if tried.is_empty() {
        return Err(first_err.unwrap_or_else(|| SurrogateError::NoData {
            response: data.response.clone(),
        }));
    }
    let candidates = tried
        .iter()
        .map(|(s, cv)| {
            let (cv_rmse, cv_rrmse_pct, _) = quality::cv_figures(&data.y, cv);
            Candidate {
                model: s.name(),
                cv_rmse,
                cv_rrmse_pct,
                note: None,
            }
        })
        .collect();
    let mut ranked = tried;
    ranked.sort_by(|a, b| score(&a.1).total_cmp(&score(&b.1)));
    Ok(Selection {
        ranked,
        tried: candidates,
        not_fitted,
        method,
    })
}

/// The cross-validated predictions of one candidate, or why it has none: the error (too few
/// training points for its coefficients, or a fit that failed) and the reason in words.
fn try_candidate(
    prep: &Prepared,
    spec: Spec,
    folds: &[Vec<usize>],
    train_min: usize,
    data: &Dataset,
) -> Result<Vec<(usize, f64)>, (SurrogateError, String)> {
    let (n, dim) = (data.y.len(), data.inputs.len());
    let need = spec.n_coef(dim);
    if train_min < need || n < 2 {
        let e = SurrogateError::TooFewPoints {
            what: format!("{} in {dim} input(s)", spec.name()),
            terms: need,
            need: need + 1,
            n,
        };
        return Err((
            e,
            format!("{need} coefficients, {train_min} points in the smallest fit"),
        ));
    }
    cross_validate(prep, spec, folds).map_err(|cause| {
        let e = SurrogateError::Numerical {
            response: data.response.clone(),
            what: spec.name(),
            cause: cause.clone(),
        };
        (e, cause)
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

/// Cross-validated predictions (row, response units) of `spec`, fold by fold, the folds fitted
/// in parallel (a row is predicted once per fold that leaves it out). A kriging candidate's
/// folds start from the hyperparameters of all rows ([`KRIGING_REFIT_POINTS`]).
fn cross_validate(
    p: &Prepared,
    spec: Spec,
    folds: &[Vec<usize>],
) -> Result<Vec<(usize, f64)>, String> {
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
    Ok(per_fold.into_iter().flatten().collect())
}
