//! Fitting one response: options checked, inputs scaled to [-1, 1] over the data box (after the
//! log transform in a log fit), shape constraints gathered at a tensor grid, candidates listed
//! and selected by cross-validation ([`super::cross_validation`]), the chosen one refitted on
//! every row (least squares under constraints for polynomials, the smoothed interpolation system
//! for RBFs) and reported with its quality and active constraints.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::basis::{self, exponents, n_terms, Scale, Transform};
use super::cross_validation;
use super::quality::Quality;
use super::{column_unit, ConstraintKind, ConstraintReport, Dataset, Model, ModelInput, Response};
use super::{Surface, SurrogateError};
use crate::numerics::kriging::{self, Kernel, Kriging, Start};
use crate::numerics::qp;

/// Which family to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    /// The best of the others by cross-validation.
    Auto,
    /// A polynomial.
    Poly,
    /// A radial basis function interpolant.
    Rbf,
    /// A kriging (Gaussian process) surface.
    Kriging,
}

/// Options of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// The model family.
    pub family: Family,
    /// Polynomial degree (1–4); `None`: chosen by cross-validation.
    pub degree: Option<usize>,
    /// Fit ln y against ln x.
    pub log: bool,
    /// Inputs in which the fit must be non-decreasing.
    pub monotone: Vec<String>,
    /// f ≥ 0 over the box.
    pub positive: bool,
    /// Kriging's correlation function; `None`: chosen by cross-validation.
    pub kernel: Option<Kernel>,
    /// Kriging's trend degree (0 constant, 1 linear, 2 quadratic, 3 cubic); `None`: chosen by
    /// cross-validation.
    pub trend: Option<usize>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            family: Family::Auto,
            degree: None,
            log: false,
            monotone: vec![],
            positive: false,
            kernel: None,
            trend: None,
        }
    }
}

/// What is fitted, in scaled variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Spec {
    Poly(usize),
    Rbf(f64),
    /// Correlation function and trend degree.
    Kriging(Kernel, usize),
}

impl Spec {
    pub(super) fn name(self) -> String {
        match self {
            Self::Poly(d) => format!("poly degree {d}"),
            Self::Rbf(l) => format!("rbf cubic, smoothing {l:e}"),
            Self::Kriging(k, d) => kriging::describe(k, d),
        }
    }

    /// Fewest training points the fit needs.
    pub(super) fn n_coef(self, dim: usize) -> usize {
        match self {
            Self::Poly(d) => n_terms(dim, d),
            Self::Rbf(_) => dim + 2,
            Self::Kriging(_, d) => n_terms(dim, d) + 1,
        }
    }
}

/// Largest data set the (dense, O(n³)) RBF fit accepts.
pub const RBF_MAX_POINTS: usize = 1000;

/// Largest data set the kriging family accepts: its likelihood costs a Cholesky factorisation
/// (O(n³)) per evaluation, a few hundred evaluations per start.
pub const KRIGING_MAX_POINTS: usize = 400;

/// Starts of the likelihood's maximisation in a kriging fit to all rows.
pub(super) const KRIGING_RESTARTS: usize = 6;

/// Up to this many points each cross-validation fold re-estimates the kriging hyperparameters
/// (a local search from those of all rows); above, the folds keep those of all rows, as is
/// usual for a Gaussian process's leave-one-out (Rasmussen & Williams 2006, §5.4.2): the
/// cross-validated error is then slightly optimistic.
pub(super) const KRIGING_REFIT_POINTS: usize = 100;

/// Smoothing values λ tried for the RBF family.
const RBF_SMOOTHING: [f64; 5] = [0.0, 1e-5, 1e-4, 1e-3, 1e-2];

pub(super) struct Prepared {
    pub(super) u: Vec<Vec<f64>>,
    pub(super) g: Vec<f64>,
    pub(super) response_tf: Transform,
    /// Constraint rows builders: (kind, input index) and grid in u.
    pub(super) grid: Vec<Vec<f64>>,
    pub(super) grid_per_input: usize,
    pub(super) constraints: Vec<(ConstraintKind, Option<usize>)>,
}

/// Fit one response. The options' family/degree fix the candidates; the rest are chosen by CV.
pub fn fit(data: &Dataset, opts: &FitOptions) -> Result<Model, SurrogateError> {
    check_options(opts)?;
    let tf = if opts.log {
        Transform::Log
    } else {
        Transform::Linear
    };
    let inputs = scaled_inputs(data, opts.log, tf)?;
    let constraints = shape_constraints(data, opts)?;
    let shaped = !constraints.is_empty();
    let prep = Prepared::new(data, &inputs, tf, constraints);
    let n = data.y.len();
    let mut selection = cross_validation::select(&prep, &candidates(opts, shaped, n), data)?;
    let all: Vec<usize> = (0..n).collect();
    // The best candidate by cross-validation whose fit to every row succeeds and, for a kriging
    // surface under shape constraints, meets them at the grid.
    let mut chosen = None;
    let mut first_err = None;
    for (spec, cv) in &selection.ranked {
        match fit_spec(&prep, *spec, &all) {
            Ok((surface, active)) => match shape_violation(&prep, &inputs, &surface) {
                Some(v) if shaped => {
                    if let Some(c) = selection.tried.iter_mut().find(|c| c.model == spec.name()) {
                        c.note = Some(format!("not chosen: {v}"));
                    }
                }
                _ => {
                    chosen = Some((cv.clone(), surface, active));
                    break;
                }
            },
            Err(cause) => {
                first_err.get_or_insert(SurrogateError::Numerical {
                    response: data.response.clone(),
                    what: spec.name(),
                    cause,
                });
            }
        }
    }
    let Some((best_cv, surface, active)) = chosen else {
        return Err(first_err.unwrap_or_else(|| SurrogateError::ShapeNotMet {
            response: data.response.clone(),
        }));
    };
    let fitted: Vec<f64> = prep.u.iter().map(|u| tf.invert(surface.eval(u))).collect();
    let quality = Quality::new(&data.y, &fitted, &best_cv, selection.method);
    let reports = constraint_reports(&prep, &inputs, &active, opts.log, &surface);
    Ok(Model {
        response: Response {
            name: data.response.clone(),
            unit: column_unit(&data.response),
            transform: tf,
        },
        inputs,
        scaling: "u_i = 2 (t_i - scale.lo)/(scale.hi - scale.lo) - 1, t_i = x_i (linear) or ln x_i (log); prediction = f(u) (linear) or exp f(u) (log response)".into(),
        surface,
        quality,
        constraints: reports,
        selection: selection.tried,
        not_fitted: selection.not_fitted,
        rows: n,
        skipped_rows: data.skipped.clone(),
    })
}

/// A given degree is 1–4 and only for polynomials; a kernel or trend only for kriging (a trend
/// 0–3).
fn check_options(opts: &FitOptions) -> Result<(), SurrogateError> {
    if opts.kernel.is_some() || opts.trend.is_some() {
        if opts.family != Family::Kriging {
            return Err(SurrogateError::KrigingOptionWithFamily);
        }
        if let Some(d) = opts.trend.filter(|&d| d >= kriging::TREND_NAMES.len()) {
            return Err(SurrogateError::TrendOutOfRange { degree: d });
        }
    }
    if let Some(d) = opts.degree {
        if !(1..=4).contains(&d) {
            return Err(SurrogateError::DegreeOutOfRange { degree: d });
        }
        if matches!(opts.family, Family::Rbf | Family::Kriging) {
            return Err(SurrogateError::DegreeWithFamily {
                family: opts.family,
            });
        }
    }
    Ok(())
}

/// The inputs with their boxes (the data's ranges) and scalings; in a log fit every input and
/// the response must be positive, and no input may be constant.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
fn scaled_inputs(
    data: &Dataset,
    log: bool,
    tf: Transform,
) -> Result<Vec<ModelInput>, SurrogateError> {
    let n = data.y.len();
    let mut inputs = Vec::new();
    for (j, name) in data.inputs.iter().enumerate() {
        let col: Vec<f64> = data.x.iter().map(|r| r[j]).collect();
        if log {
            check_positive(&col, name)?;
        }
        let (min, max) = col
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        if n > 0 && !(max > min) {
            return Err(SurrogateError::Constant {
                column: name.clone(),
                value: min,
            });
        }
        inputs.push(ModelInput {
            name: name.clone(),
            unit: column_unit(name),
            min,
            max,
            transform: tf,
            scale: Scale {
                lo: tf.apply(min),
                hi: tf.apply(max),
            },
        });
    }
    if log {
        check_positive(&data.y, &data.response)?;
    }
    Ok(inputs)
}

/// Every value of column `name` is > 0 (a log fit's precondition).
fn check_positive(col: &[f64], name: &str) -> Result<(), SurrogateError> {
    match col.iter().enumerate().find(|(_, v)| **v <= 0.0) {
        Some((r, &v)) => Err(SurrogateError::NonPositive {
            column: name.to_string(),
            row: r + 1,
            value: v,
        }),
        None => Ok(()),
    }
}

/// The shape constraints asked for (non-decreasing in named inputs, positive), checked against
/// the family and the data's size.
fn shape_constraints(
    data: &Dataset,
    opts: &FitOptions,
) -> Result<Vec<(ConstraintKind, Option<usize>)>, SurrogateError> {
    let mut constraints = Vec::new();
    for m in &opts.monotone {
        let j = data.inputs.iter().position(|c| c == m).ok_or_else(|| {
            SurrogateError::MonotoneNotInput {
                column: m.clone(),
                inputs: data.inputs.join(", "),
            }
        })?;
        constraints.push((ConstraintKind::NonDecreasing, Some(j)));
    }
    if opts.positive {
        constraints.push((ConstraintKind::Positive, None));
    }
    let shaped = !constraints.is_empty();
    let dim = data.inputs.len();
    if shaped && dim > 8 {
        return Err(SurrogateError::TooManyShapedInputs { dim });
    }
    if opts.family == Family::Rbf && data.y.len() > RBF_MAX_POINTS {
        return Err(SurrogateError::RbfTooManyPoints { n: data.y.len() });
    }
    if opts.family == Family::Kriging && data.y.len() > KRIGING_MAX_POINTS {
        return Err(SurrogateError::KrigingTooManyPoints { n: data.y.len() });
    }
    if shaped && opts.family == Family::Rbf {
        return Err(SurrogateError::ShapedRbf);
    }
    Ok(constraints)
}

impl Prepared {
    /// The data in scaled variables and the constraint grid.
    fn new(
        data: &Dataset,
        inputs: &[ModelInput],
        tf: Transform,
        constraints: Vec<(ConstraintKind, Option<usize>)>,
    ) -> Self {
        let dim = inputs.len();
        let u: Vec<Vec<f64>> = data
            .x
            .iter()
            .map(|r| inputs.iter().zip(r).map(|(i, &v)| i.to_unit(v)).collect())
            .collect();
        let g: Vec<f64> = data.y.iter().map(|&v| tf.apply(v)).collect();
        let grid_per_input = ((2000f64).powf(1.0 / dim as f64).floor() as usize).clamp(3, 41);
        Self {
            u,
            g,
            response_tf: tf,
            grid: tensor_grid(dim, grid_per_input),
            grid_per_input,
            constraints,
        }
    }
}

/// The candidates of the selection: the given degree, or every degree, smoothing or kernel and
/// trend of the family (RBFs only unshaped and up to [`RBF_MAX_POINTS`] points, kriging up to
/// [`KRIGING_MAX_POINTS`]; a shaped kriging candidate is checked at the grid after its fit).
fn candidates(opts: &FitOptions, shaped: bool, n: usize) -> Vec<Spec> {
    let kernels: Vec<Kernel> = match opts.kernel {
        Some(k) => vec![k],
        None => vec![Kernel::SquaredExponential, Kernel::Matern52],
    };
    let trends: Vec<usize> = match opts.trend {
        Some(d) => vec![d],
        None => (0..kriging::TREND_NAMES.len()).collect(),
    };
    let kriging = || {
        kernels
            .iter()
            .flat_map(|&k| trends.iter().map(move |&d| Spec::Kriging(k, d)))
    };
    match (opts.family, opts.degree) {
        (_, Some(d)) => vec![Spec::Poly(d)],
        (Family::Poly, None) => (1..=4).map(Spec::Poly).collect(),
        (Family::Rbf, None) => RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)).collect(),
        (Family::Kriging, None) => kriging().collect(),
        (Family::Auto, None) => {
            let mut c: Vec<Spec> = (1..=4).map(Spec::Poly).collect();
            if !shaped && n <= RBF_MAX_POINTS {
                c.extend(RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)));
            }
            if n <= KRIGING_MAX_POINTS {
                c.extend(kriging());
            }
            c
        }
    }
}

/// Tensor grid of `m` points per axis on [-1, 1]^dim.
fn tensor_grid(dim: usize, m: usize) -> Vec<Vec<f64>> {
    let axis: Vec<f64> = (0..m)
        .map(|k| -1.0 + 2.0 * k as f64 / (m - 1) as f64)
        .collect();
    let mut pts = vec![vec![]];
    for _ in 0..dim {
        pts = pts
            .into_iter()
            .flat_map(|p: Vec<f64>| {
                axis.iter().map(move |&a| {
                    let mut q = p.clone();
                    q.push(a);
                    q
                })
            })
            .collect();
    }
    pts
}

/// Fit `spec` on the rows `train`; returns the surface and the active flags of the constraint
/// rows (grid-major per constraint).
pub(super) fn fit_spec(
    p: &Prepared,
    spec: Spec,
    train: &[usize],
) -> Result<(Surface, Vec<bool>), String> {
    match spec {
        Spec::Poly(degree) => fit_poly(p, degree, train),
        Spec::Rbf(lambda) => Ok((fit_rbf(p, lambda, train)?, vec![])),
        Spec::Kriging(kernel, degree) => Ok((
            Surface::Kriging(fit_kriging(
                p,
                kernel,
                degree,
                train,
                &Start::Restarts(KRIGING_RESTARTS),
            )?),
            vec![],
        )),
    }
}

/// The kriging model of the rows `train` ([`crate::numerics::kriging`]), hyperparameters as `start` says.
pub(super) fn fit_kriging(
    p: &Prepared,
    kernel: Kernel,
    degree: usize,
    train: &[usize],
    start: &Start,
) -> Result<Box<Kriging>, String> {
    let u: Vec<Vec<f64>> = train.iter().map(|&i| p.u[i].clone()).collect();
    let g: Vec<f64> = train.iter().map(|&i| p.g[i]).collect();
    Kriging::fit(kernel, degree, &u, &g, start).map(Box::new)
}

/// Where a kriging surface breaks the shape constraints at the grid (they are checked, not
/// imposed): "decreasing in mass_kg at 3 of 1681 grid points", or `None` when it meets them.
fn shape_violation(p: &Prepared, inputs: &[ModelInput], surface: &Surface) -> Option<String> {
    let Surface::Kriging(k) = surface else {
        return None;
    };
    let mut out = Vec::new();
    for &(kind, j) in &p.constraints {
        let bad = match (kind, j) {
            (ConstraintKind::NonDecreasing, Some(j)) => {
                p.grid.iter().filter(|q| k.slope(q, j) < 0.0).count()
            }
            (ConstraintKind::Positive, _) if p.response_tf == Transform::Linear => {
                p.grid.iter().filter(|q| k.mean(q) < 0.0).count()
            }
            _ => 0,
        };
        if bad > 0 {
            let what = match j {
                Some(j) => format!("decreasing in {}", inputs[j].name),
                None => "negative".to_string(),
            };
            out.push(format!("{what} at {bad} of {} grid points", p.grid.len()));
        }
    }
    (!out.is_empty()).then(|| out.join(", "))
}

/// Least squares of the polynomial of total `degree`, subject to the shape constraints at the
/// grid points. A monomial the rows cannot determine is left out (its coefficient is zero): one
/// whose power of an input is at least the number of that input's distinct values among the
/// rows, as on a grid with a level left out ([`cross_validation::levels`]; a least-squares
/// program drops such aliased columns the same way).
fn fit_poly(p: &Prepared, degree: usize, train: &[usize]) -> Result<(Surface, Vec<bool>), String> {
    let dim = p.u.first().map_or(0, Vec::len);
    let points: Vec<Vec<f64>> = train.iter().map(|&i| p.u[i].clone()).collect();
    let distinct: Vec<usize> = (0..dim)
        .map(|j| cross_validation::levels(&points, j).len())
        .collect();
    let mut terms = exponents(dim, degree);
    terms.retain(|t| t.iter().zip(&distinct).all(|(&e, &c)| (e as usize) < c));
    let a = DMatrix::from_fn(train.len(), terms.len(), |r, c| {
        basis::poly_row(&terms[c..=c], &p.u[train[r]])[0]
    });
    let y: Vec<f64> = train.iter().map(|&i| p.g[i]).collect();
    let mut rows = Vec::new();
    for &(kind, j) in &p.constraints {
        if kind == ConstraintKind::Positive && p.response_tf == Transform::Log {
            continue; // exp f > 0 always
        }
        for q in &p.grid {
            rows.push(match (kind, j) {
                (ConstraintKind::NonDecreasing, Some(j)) => basis::poly_row_deriv(&terms, q, j),
                _ => basis::poly_row(&terms, q),
            });
        }
    }
    let s = qp::solve(&a, &y, &rows).map_err(|e| e.to_string())?;
    Ok((
        Surface::Poly {
            degree,
            terms,
            coefficients: s.coef,
        },
        s.active,
    ))
}

/// The cubic RBF interpolant with linear tail, smoothed by `lambda` (the system of the module
/// header), with a residual check.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
fn fit_rbf(p: &Prepared, lambda: f64, train: &[usize]) -> Result<Surface, String> {
    let dim = p.u.first().map_or(0, Vec::len);
    let m = train.len();
    let k = m + dim + 1;
    let mut a = DMatrix::zeros(k, k);
    for r in 0..m {
        for c in 0..m {
            a[(r, c)] = basis::phi(basis::dist(&p.u[train[r]], &p.u[train[c]]));
        }
        a[(r, r)] += lambda;
        a[(r, m)] = 1.0;
        a[(m, r)] = 1.0;
        for d in 0..dim {
            a[(r, m + 1 + d)] = p.u[train[r]][d];
            a[(m + 1 + d, r)] = p.u[train[r]][d];
        }
    }
    let mut b = DVector::zeros(k);
    for r in 0..m {
        b[r] = p.g[train[r]];
    }
    let lu = a.clone().lu();
    let sol = lu
        .solve(&b)
        .filter(|s| s.iter().all(|v| v.is_finite()))
        .ok_or("singular interpolation system (repeated points?)")?;
    // residual check: a near-singular system gives garbage silently
    let res = (&a * &sol - &b).norm();
    if !(res <= 1e-6 * b.norm().max(1e-300)) {
        return Err("ill-conditioned interpolation system (repeated points?)".into());
    }
    Ok(Surface::Rbf {
        basis: "cubic r^3 + linear tail".into(),
        smoothing: lambda,
        centers: train.iter().map(|&i| p.u[i].clone()).collect(),
        weights: sol.rows(0, m).iter().copied().collect(),
        tail: sol.rows(m, dim + 1).iter().copied().collect(),
    })
}

fn constraint_reports(
    p: &Prepared,
    inputs: &[ModelInput],
    active: &[bool],
    log: bool,
    surface: &Surface,
) -> Vec<ConstraintReport> {
    let checked = matches!(surface, Surface::Kriging(_));
    let mut out = Vec::new();
    let mut offset = 0;
    for &(kind, j) in &p.constraints {
        let implied = kind == ConstraintKind::Positive && log;
        let flags: &[bool] = if implied || active.is_empty() {
            &[]
        } else {
            let f = &active[offset..offset + p.grid.len()];
            offset += p.grid.len();
            f
        };
        let points: Vec<BTreeMap<String, f64>> = p
            .grid
            .iter()
            .zip(flags)
            .filter(|(_, a)| **a)
            .take(20)
            .map(|(q, _)| {
                inputs
                    .iter()
                    .zip(q)
                    .map(|(i, &u)| (i.name.clone(), i.transform.invert(i.scale.of_unit(u))))
                    .collect()
            })
            .collect();
        out.push(ConstraintReport {
            kind,
            input: j.map(|j| inputs[j].name.clone()),
            grid_per_input: p.grid_per_input,
            grid_points: p.grid.len(),
            active: flags.iter().filter(|a| **a).count(),
            active_points: points,
            note: if implied {
                Some("implied by the log response (exp f > 0)".into())
            } else if checked {
                Some("checked at the grid points, not imposed: holds at every one".into())
            } else {
                None
            },
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::cross_validation::folds;
    use super::super::test_data as data;
    use super::*;

    #[test]
    fn quadratic_is_chosen_and_exact() {
        let d = data(|a, b| 1.0 + 2.0 * a - 0.5 * b + 0.1 * a * b + 0.3 * a * a);
        let m = fit(&d, &FitOptions::default()).unwrap();
        assert!(m.quality.cv_rmse < 1e-8, "{}", m.summary());
        assert!(m.predict(&[2.5, 12.0]) - (1.0 + 5.0 - 6.0 + 3.0 + 0.3 * 6.25) < 1e-9);
        assert_eq!(m.inputs[1].unit, "m/s");
    }

    #[test]
    fn grid_and_folds() {
        assert_eq!(tensor_grid(2, 3).len(), 9);
        assert_eq!(folds(5).len(), 5);
        let f = folds(205);
        assert_eq!(f.len(), 10);
        assert_eq!(f.iter().map(Vec::len).sum::<usize>(), 205);
    }

    #[test]
    fn a_grid_adds_its_inner_levels_and_a_scatter_does_not() {
        // test_data: 6 values of a × 5 of b, 30 rows: 30 single rows, then 4 inner levels of a
        // (5 rows each) and 3 of b (6 rows each).
        let d = data(|a, b| a + b);
        let inputs = scaled_inputs(&d, false, Transform::Linear).unwrap();
        let prep = Prepared::new(&d, &inputs, Transform::Linear, vec![]);
        let p = cross_validation::plan(&prep.u, &d.inputs);
        assert_eq!(p.folds.len(), 30 + 4 + 3);
        assert!(p.folds[30..34].iter().all(|f| f.len() == 5));
        assert!(p.folds[34..].iter().all(|f| f.len() == 6));
        // the first inner level of a (a = 2): rows 5..10 of the row-major grid
        assert_eq!(p.folds[30], vec![5, 6, 7, 8, 9]);
        assert_eq!(p.method, "leave-one-out + levels of a_kg, b_m_s");
        // distinct values everywhere: no level is left out
        let u: Vec<Vec<f64>> = (0..12)
            .map(|i| vec![i as f64, (i * 5 % 12) as f64])
            .collect();
        let p = cross_validation::plan(&u, &["x".into(), "y".into()]);
        assert_eq!((p.folds.len(), p.method.as_str()), (12, "leave-one-out"));
    }

    #[test]
    fn a_monomial_the_rows_cannot_determine_is_left_out() {
        // 5 levels of b, one left out: a quartic in b is aliased with the lower powers there.
        let d = data(|a, b| a * b);
        let inputs = scaled_inputs(&d, false, Transform::Linear).unwrap();
        let prep = Prepared::new(&d, &inputs, Transform::Linear, vec![]);
        let train: Vec<usize> = (0..30).filter(|i| i % 5 != 2).collect();
        let Ok((Surface::Poly { terms, .. }, _)) = fit_poly(&prep, 4, &train) else {
            panic!("the fold is fitted");
        };
        assert_eq!(terms.len(), 14);
        assert!(!terms.contains(&vec![0, 4]));
        let Ok((Surface::Poly { terms, .. }, _)) = fit_poly(&prep, 4, &(0..30).collect::<Vec<_>>())
        else {
            panic!("every row is fitted");
        };
        assert_eq!(terms.len(), 15);
    }
}
