//! Inverse questions: the largest or smallest value of one input within the box such that the
//! predicted responses meet limits, the other inputs fixed — by a scan of 401 points and
//! bisection on the first violated limit.

use std::collections::BTreeMap;

use super::{extend_once, Extrapolation, Model, SurrogateError};
use crate::numerics::bisect::{bisect, Bisection};

/// Comparison of a limit on a response.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// `<=`.
    Le,
    /// `>=`.
    Ge,
}

/// A limit `response <= value` or `response >= value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    /// The response limited.
    pub response: String,
    /// Which way.
    pub cmp: Cmp,
    /// The bound, SI.
    pub value: f64,
}

impl Limit {
    fn holds(&self, v: f64) -> bool {
        match self.cmp {
            Cmp::Le => v <= self.value,
            Cmp::Ge => v >= self.value,
        }
    }

    pub(crate) fn describe(&self) -> String {
        let op = match self.cmp {
            Cmp::Le => "<=",
            Cmp::Ge => ">=",
        };
        format!("{} {op} {}", self.response, self.value)
    }
}

/// Halvings of the inverse questions' bracket at most (the bracket is 1/400 of the box; 2⁻¹⁰⁰ of
/// it is below any double's resolution, so the bisection ends on floating point first).
pub(crate) const INVERSE_BISECTIONS: u64 = 100;
/// Steps of the scan from the preferred end of the range before the bisection.
pub(crate) const INVERSE_SCAN_STEPS: usize = 400;

/// Answer of an inverse question.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseAnswer {
    /// The value of the solved-for input.
    pub value: f64,
    /// The limit that stops it, or `None` when the box edge does.
    pub binding: Option<String>,
    /// Predictions of every model at the answer.
    pub prediction: BTreeMap<String, f64>,
    /// The inputs outside a model's box at the answer.
    pub warnings: Vec<Extrapolation>,
}

/// The range of `var` every model covers (`BoxesDisjoint` when they share none).
fn common_range(used: &[&Model], var: &str) -> Result<(f64, f64), SurrogateError> {
    let (lo, hi) = used
        .iter()
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), m| {
            let i = &m.inputs[m.input_index(var).expect("checked")];
            (a.max(i.min), b.min(i.max))
        });
    // Disjoint boxes, or a bound that is not a number.
    if hi.partial_cmp(&lo).is_none_or(std::cmp::Ordering::is_lt) {
        return Err(SurrogateError::BoxesDisjoint { var: var.into() });
    }
    Ok((lo, hi))
}

/// [`INVERSE_SCAN_STEPS`] + 1 points from the preferred end of `[lo, hi]` (the top when
/// maximising) to the other.
fn scan_points(lo: f64, hi: f64, maximise: bool) -> Vec<f64> {
    (0..=INVERSE_SCAN_STEPS)
        .map(|k| {
            let t = k as f64 / INVERSE_SCAN_STEPS as f64;
            if maximise {
                hi - t * (hi - lo)
            } else {
                lo + t * (hi - lo)
            }
        })
        .collect()
}

/// The limits in words, joined by "and".
fn limits_text(limits: &[Limit]) -> String {
    limits
        .iter()
        .map(Limit::describe)
        .collect::<Vec<_>>()
        .join(" and ")
}

/// Every model's prediction at `pt` (a model that does not take the point is left out), its
/// extrapolation warnings added once each to `warnings`.
fn predictions(
    models: &[Model],
    pt: &BTreeMap<String, f64>,
    warnings: &mut Vec<Extrapolation>,
) -> BTreeMap<String, f64> {
    let mut prediction = BTreeMap::new();
    for m in models {
        if let Ok((x, w)) = m.point(pt) {
            prediction.insert(m.response.name.clone(), m.predict(&x));
            extend_once(warnings, w);
        }
    }
    prediction
}

/// The largest (`maximise`) or smallest value of input `var` within the box (intersection over
/// the models of the limited responses) such that every limit holds, the other inputs fixed by
/// `at`. Scan of `INVERSE_SCAN_STEPS` + 1 points, then `INVERSE_BISECTIONS` bisections between
/// the last feasible and the first infeasible point ([`crate::numerics::bisect`]).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(a > b)` on purpose: NaN fails the test
pub fn solve_inverse(
    models: &[Model],
    var: &str,
    maximise: bool,
    limits: &[Limit],
    at: &BTreeMap<String, f64>,
) -> Result<InverseAnswer, SurrogateError> {
    let used = limited_models(models, var, limits)?;
    if at.contains_key(var) {
        return Err(SurrogateError::SolvedForIsFixed { var: var.into() });
    }
    let (lo, hi) = common_range(&used, var)?;
    let mut warnings = Vec::new();
    let eval =
        |v: f64, warn: Option<&mut Vec<Extrapolation>>| -> Result<Vec<f64>, SurrogateError> {
            let mut pt = at.clone();
            pt.insert(var.into(), v);
            let mut out = Vec::new();
            let mut ws = Vec::new();
            for m in &used {
                let (x, w) = m.point(&pt)?;
                ws.extend(w);
                out.push(m.predict(&x));
            }
            if let Some(dst) = warn {
                extend_once(dst, ws);
            }
            Ok(out)
        };
    let first_violated = |vals: &[f64]| limits.iter().zip(vals).position(|(l, &v)| !l.holds(v));
    let xs = scan_points(lo, hi, maximise);
    // scan from the preferred end: the first feasible point bounds the answer
    let mut found = None;
    for (k, &x) in xs.iter().enumerate() {
        let vals = eval(x, if k == 0 { Some(&mut warnings) } else { None })?;
        if first_violated(&vals).is_none() {
            found = Some(k);
            break;
        }
    }
    let k = found.ok_or_else(|| SurrogateError::NoSolution {
        var: var.into(),
        lo,
        hi,
        limits: limits_text(limits),
    })?;
    let (value, binding) = if k == 0 {
        (xs[0], None)
    } else {
        // The bracketing driver: argmin's executor halving [xs[k − 1], xs[k]] on the verdict
        // "every limit holds", keeping the first violated limit of the latest failing point.
        let which = first_violated(&eval(xs[k - 1], None)?);
        let test = |x: f64| {
            let w = first_violated(&eval(x, None)?);
            Ok::<_, argmin::core::Error>((w.is_none(), w))
        };
        let start = Bisection::new(xs[k], xs[k - 1]).failing_with(which);
        let (b, _) = bisect(test, start, 0.0, INVERSE_BISECTIONS).map_err(|e| {
            e.downcast::<SurrogateError>()
                .unwrap_or_else(|e| SurrogateError::Numerical {
                    response: limits[0].response.clone(),
                    what: "inverse bisection".into(),
                    cause: e.to_string(),
                })
        })?;
        let which = b.fail_found.flatten().unwrap_or(0);
        (b.pass(), Some(limits[which].describe()))
    };
    let mut pt = at.clone();
    pt.insert(var.into(), value);
    let prediction = predictions(models, &pt, &mut warnings);
    Ok(InverseAnswer {
        value,
        binding,
        prediction,
        warnings,
    })
}

/// The model of each limited response, in the order of `limits`; each must have input `var`.
fn limited_models<'m>(
    models: &'m [Model],
    var: &str,
    limits: &[Limit],
) -> Result<Vec<&'m Model>, SurrogateError> {
    if limits.is_empty() {
        return Err(SurrogateError::NoLimits);
    }
    let mut used: Vec<&Model> = Vec::new();
    for l in limits {
        let m = models
            .iter()
            .find(|m| m.response.name == l.response)
            .ok_or_else(|| SurrogateError::NoModelOf {
                response: l.response.clone(),
                available: models
                    .iter()
                    .map(|m| m.response.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })?;
        if m.input_index(var).is_none() {
            return Err(SurrogateError::NotAnInput {
                var: var.into(),
                response: m.response.name.clone(),
                inputs: m.input_names().join(", "),
            });
        }
        used.push(m);
    }
    Ok(used)
}

#[cfg(test)]
mod tests {
    use super::super::test_data as data;
    use super::super::{fit, Family, FitOptions};
    use super::*;

    #[test]
    fn inverse_finds_the_boundary() {
        let d = data(|a, b| a * b);
        let m = fit(
            &d,
            &FitOptions {
                family: Family::Poly,
                degree: Some(2),
                ..FitOptions::default()
            },
        )
        .unwrap();
        let at = BTreeMap::from([("b_m_s".to_string(), 20.0)]);
        let lim = [Limit {
            response: "y_s".into(),
            cmp: Cmp::Le,
            value: 50.0,
        }];
        let r = solve_inverse(std::slice::from_ref(&m), "a_kg", true, &lim, &at).unwrap();
        assert!((r.value - 2.5).abs() < 1e-9, "{r:?}");
        assert!(r.binding.is_some());
        let lim = [Limit {
            response: "y_s".into(),
            cmp: Cmp::Le,
            value: 1e6,
        }];
        let r = solve_inverse(&[m], "a_kg", true, &lim, &at).unwrap();
        assert_eq!((r.value, r.binding), (6.0, None));
    }
}
