//! What both integrators share: the weighted error norm, the error scale and the outcome of a
//! call.

use super::{Settings, Status};
use nalgebra::SVector;

/// Weighted root-mean-square norm; `inv_scale` holds `1/(atol + rtol·|y|)`.
#[inline]
pub(super) fn wrms<const N: usize>(e: &SVector<f64, N>, inv_scale: &SVector<f64, N>) -> f64 {
    (e.component_mul(inv_scale).norm_squared() / N as f64).sqrt()
}

/// `1/(atol + rtol·max(|a|, |b|))` per component.
pub(super) fn inv_scale_of<const N: usize>(
    settings: &Settings<N>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|i, _| {
        1.0 / (settings.atol[i] + settings.rtol * a[i].abs().max(b[i].abs()))
    })
}

/// Where an integration call ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome<const N: usize> {
    pub status: Status,
    /// Time reached.
    pub t: f64,
    /// State at `t`.
    pub y: SVector<f64, N>,
    /// Step size proposed for a continuation.
    pub next_step: f64,
}
