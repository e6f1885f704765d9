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
use super::{column_unit, ConstraintKind, ConstraintReport, Dataset, Input, Model, Response};
use super::{Surface, SurrogateError};
use crate::numerics::qp;

/// Which family to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Family {
    Auto,
    Poly,
    Rbf,
}

/// Options of a fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    pub family: Family,
    /// Polynomial degree (1–4); `None`: chosen by cross-validation.
    pub degree: Option<usize>,
    /// Fit ln y against ln x.
    pub log: bool,
    /// Inputs in which the fit must be non-decreasing.
    pub monotone: Vec<String>,
    /// f ≥ 0 over the box.
    pub positive: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            family: Family::Auto,
            degree: None,
            log: false,
            monotone: vec![],
            positive: false,
        }
    }
}

/// What is fitted, in scaled variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Spec {
    Poly(usize),
    Rbf(f64),
}

impl Spec {
    pub(super) fn name(self) -> String {
        match self {
            Self::Poly(d) => format!("poly degree {d}"),
            Self::Rbf(l) => format!("rbf cubic, smoothing {l:e}"),
        }
    }

    /// Fewest training points the fit needs.
    pub(super) fn n_coef(self, dim: usize) -> usize {
        match self {
            Self::Poly(d) => n_terms(dim, d),
            Self::Rbf(_) => dim + 2,
        }
    }
}

/// Largest data set the (dense, O(n³)) RBF fit accepts.
pub const RBF_MAX_POINTS: usize = 1000;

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
    let selection = cross_validation::select(&prep, &candidates(opts, shaped, n), data)?;
    let all: Vec<usize> = (0..n).collect();
    let (surface, active) =
        fit_spec(&prep, selection.best, &all).map_err(|cause| SurrogateError::Numerical {
            response: data.response.clone(),
            what: selection.best.name(),
            cause,
        })?;
    let fitted: Vec<f64> = prep.u.iter().map(|u| tf.invert(surface.eval(u))).collect();
    let quality = Quality::new(&data.y, &fitted, &selection.best_cv, selection.method);
    let reports = constraint_reports(&prep, &inputs, &active, opts.log);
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
        rows: n,
        skipped_rows: data.skipped.clone(),
    })
}

/// A given degree is 1–4 and only for polynomials.
fn check_options(opts: &FitOptions) -> Result<(), SurrogateError> {
    if let Some(d) = opts.degree {
        if !(1..=4).contains(&d) {
            return Err(SurrogateError::DegreeOutOfRange { degree: d });
        }
        if opts.family == Family::Rbf {
            return Err(SurrogateError::DegreeWithRbf);
        }
    }
    Ok(())
}

/// The inputs with their boxes (the data's ranges) and scalings; in a log fit every input and
/// the response must be positive, and no input may be constant.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
fn scaled_inputs(data: &Dataset, log: bool, tf: Transform) -> Result<Vec<Input>, SurrogateError> {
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
        inputs.push(Input {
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
    if shaped && opts.family == Family::Rbf {
        return Err(SurrogateError::ShapedRbf);
    }
    Ok(constraints)
}

impl Prepared {
    /// The data in scaled variables and the constraint grid.
    fn new(
        data: &Dataset,
        inputs: &[Input],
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

/// The candidates of the selection: the given degree, or every degree and/or smoothing of the
/// family (RBFs only unshaped and up to [`RBF_MAX_POINTS`] points).
fn candidates(opts: &FitOptions, shaped: bool, n: usize) -> Vec<Spec> {
    match (opts.family, opts.degree) {
        (_, Some(d)) => vec![Spec::Poly(d)],
        (Family::Poly, None) => (1..=4).map(Spec::Poly).collect(),
        (Family::Rbf, None) => RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)).collect(),
        (Family::Auto, None) => {
            let mut c: Vec<Spec> = (1..=4).map(Spec::Poly).collect();
            if !shaped && n <= RBF_MAX_POINTS {
                c.extend(RBF_SMOOTHING.iter().map(|&l| Spec::Rbf(l)));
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
    }
}

/// Least squares of the polynomial of total `degree`, subject to the shape constraints at the
/// grid points.
fn fit_poly(p: &Prepared, degree: usize, train: &[usize]) -> Result<(Surface, Vec<bool>), String> {
    let dim = p.u.first().map_or(0, Vec::len);
    let terms = exponents(dim, degree);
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
    inputs: &[Input],
    active: &[bool],
    log: bool,
) -> Vec<ConstraintReport> {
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
                    .map(|(i, &u)| (i.name.clone(), i.transform.invert(i.scale.from_unit(u))))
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
            note: implied.then(|| "implied by the log response (exp f > 0)".into()),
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
}
