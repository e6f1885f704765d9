//! Shared numerics that know no hydraulics: the convex QP and constrained least squares behind
//! the surrogates' shape constraints and the optimizer's trust-region step ([`qp`]), the
//! paper's accuracy measures RMSE, RRMSE and rating (eqs. 13–14, [`accuracy`]) used by the
//! validation against measurements and by the surrogates' cross-validation, tables of rows
//! held as text ([`table`]: a sweep CSV read back for plots and fits), bisection on a
//! pass/fail test as an argmin solver ([`bisect`]: the optimizer's baseline, the surrogates'
//! inverse questions), piecewise-linear interpolation in a table (`interpolate_clamped`,
//! the control rule's lead against speed), and histograms of a sample ([`histogram`]: the Monte
//! Carlo check's), a foreign library's error kept as a source ([`foreign`]), monomials of
//! several variables ([`monomials`]) and Gaussian-process regression with a polynomial trend
//! ([`kriging`]: the surrogates' kriging family and the optimizer's models).
//!
//! This layer sits beside the generic ODE solver, above units and parameters and below the
//! model: nothing here imports a model, a simulation or a report.

pub mod accuracy;
pub mod bisect;
pub mod foreign;
pub mod histogram;
pub mod kriging;
pub mod monomials;
pub mod qp;
pub mod table;

/// Piecewise-linear interpolation of the table `(xs, ys)` at `x` (`xs` increasing): linear
/// between points, the end value beyond either end (a table says nothing outside itself, and a
/// controller must not extrapolate). `NaN` for an empty table or a NaN `x`.
pub(crate) fn interpolate_clamped(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 || x.is_nan() {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let k = xs[..n].partition_point(|&a| a <= x);
    let (x0, x1, y0, y1) = (xs[k - 1], xs[k], ys[k - 1], ys[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::interpolate_clamped;

    #[test]
    fn interpolation_is_linear_inside_and_constant_outside() {
        let (xs, ys) = ([0.5, 1.0, 2.0], [1.0, 3.0, 4.0]);
        assert_eq!(interpolate_clamped(&xs, &ys, 0.75), 2.0);
        assert_eq!(interpolate_clamped(&xs, &ys, 1.5), 3.5);
        assert_eq!(interpolate_clamped(&xs, &ys, 1.0), 3.0);
        assert_eq!(interpolate_clamped(&xs, &ys, 0.1), 1.0);
        assert_eq!(interpolate_clamped(&xs, &ys, 9.0), 4.0);
        assert_eq!(interpolate_clamped(&[2.0], &[7.0], 1.0), 7.0);
        assert!(interpolate_clamped(&[], &[], 1.0).is_nan());
    }
}
