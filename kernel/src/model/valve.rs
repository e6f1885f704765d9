//! The 4/3 zero-overlap spool valve: the regularised orifice law, throttles in series, and the
//! spool's response to the pulse command.
//!
//! Orifice (paper eqs. 1–4, SPEC §1): the pure law `q = Cd·A·√(2|Δp|/ρ)·sign(Δp)` has an
//! infinite slope at `Δp = 0`, which stalls implicit solvers. With `k = Cd·A·√(2/ρ)` we use
//!
//! ```text
//! q(Δp) = k·Δp / (Δp² + Δp_t²)^(1/4),   dq/dΔp = k·(Δp²/2 + Δp_t²) / (Δp² + Δp_t²)^(5/4)
//! ```
//!
//! which equals the square-root law for `|Δp| ≫ Δp_t` and is linear near zero. The valve port
//! area is `π·d·|x_v|` (full annulus, zero overlap). A throttle of area `A_t` in the same line has
//! `k_t = Cd·A_t·√(2/ρ)`; with no volume between them the pair is one orifice with
//! `k = 1/√(1/k_v² + 1/k_t²)`.
//!
//! Spool response to a pulse command (SPEC §1): `ramp` moves at constant speed covering the full
//! opening in `t_sp` on both edges; `first-order` relaxes with time constant `t_sp/3` and counts as
//! closed once `|x_v|` falls below 0.1 % of the opening; `t_sp = 0` is instantaneous. The spool
//! position is an explicit function of time (the command is known in advance), so it is not an
//! ODE state: the run is split into [`SpoolPhase`]s on which `x_v(t)` is smooth, and the
//! integrator restarts at each phase boundary.

use crate::problem::ResponseModel;

/// `(q, dq/dΔp)` of the regularised orifice law.
#[inline]
pub fn orifice(k: f64, dp: f64, dp_t2: f64) -> (f64, f64) {
    let s = dp * dp + dp_t2;
    let r = s.sqrt().sqrt();
    (k * dp / r, k * (0.5 * dp * dp + dp_t2) / (s * r))
}

/// `1/k²` of an orifice of flow gain `k` (`None`: no orifice, 0). Orifices in series with no
/// volume between them pass the same flow, so their pressure drops `q²/k²` add: the pair's
/// `1/k²` is the sum of theirs.
#[inline]
pub fn inverse_square(k: Option<f64>) -> f64 {
    k.map_or(0.0, |k| 1.0 / (k * k))
}

/// Flow gain of orifices in series from the sum of their `1/k²` ([`inverse_square`]):
/// `k = 1/√Σ`.
#[inline]
pub fn series_gain(inverse_square_sum: f64) -> f64 {
    1.0 / inverse_square_sum.sqrt()
}

/// Spool position law on one phase of the run: smooth in time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpoolPhase {
    /// Ports closed.
    Closed,
    /// `x_v = x`.
    Constant(f64),
    /// `x_v = x0 + rate·(t − t0)`.
    Linear { t0: f64, x0: f64, rate: f64 },
    /// `x_v = target + (x0 − target)·exp(−(t − t0)/tau)`.
    Relax {
        t0: f64,
        x0: f64,
        target: f64,
        tau: f64,
    },
}

impl SpoolPhase {
    /// Spool velocity `dx_v/dt` at `t`, m/s.
    #[inline]
    pub fn velocity(&self, t: f64) -> f64 {
        match *self {
            Self::Closed | Self::Constant(_) => 0.0,
            Self::Linear { rate, .. } => rate,
            Self::Relax {
                t0,
                x0,
                target,
                tau,
            } => -(x0 - target) / tau * (-(t - t0) / tau).exp(),
        }
    }

    /// The side the spool is on during the phase (+1: supply to chamber 1, −1: to chamber 2,
    /// 0: closed throughout). A phase never crosses the centre, so this also says which ports a
    /// spool at the centre (the start of an opening ramp) is about to open.
    pub fn side(&self) -> f64 {
        let sign = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
        match *self {
            Self::Closed => 0.0,
            Self::Constant(x) => sign(x),
            Self::Linear { x0, rate, .. } => sign(if x0 != 0.0 { x0 } else { rate }),
            Self::Relax { x0, target, .. } => sign(if target != 0.0 { target } else { x0 }),
        }
    }

    /// Signed spool position at `t`, m.
    #[inline]
    pub fn position(&self, t: f64) -> f64 {
        match *self {
            Self::Closed => 0.0,
            Self::Constant(x) => x,
            Self::Linear { t0, x0, rate } => x0 + rate * (t - t0),
            Self::Relax {
                t0,
                x0,
                target,
                tau,
            } => target + (x0 - target) * (-(t - t0) / tau).exp(),
        }
    }
}

/// One interval of the run with its spool law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub t_start: f64,
    pub t_end: f64,
    pub phase: SpoolPhase,
}

/// Fraction of the opening below which a first-order spool counts as closed.
pub const FIRST_ORDER_CLOSED_FRACTION: f64 = 1e-3;

/// Phase ends closer than this (relative to the time) to a step end or start are moved onto it.
pub const SLIVER_RELATIVE: f64 = 1e-11;

/// The law the spool holds once it has reached a constant position.
fn hold(x: f64) -> SpoolPhase {
    if x == 0.0 {
        SpoolPhase::Closed
    } else {
        SpoolPhase::Constant(x)
    }
}

/// Whether a spool at `x` passes through zero on its way to `target` (the flow paths change
/// there).
fn crosses_zero(x: f64, target: f64) -> bool {
    x != 0.0 && target != 0.0 && x.signum() != target.signum()
}

/// A ramp's smooth piece from `(t, x)` towards `target`: the phase, where it ends (zero, when
/// it passes it first, else the target) and the position there. The fraction of the opening
/// first: a full swing takes exactly `response_time`.
fn ramp_piece(
    t: f64,
    x: f64,
    target: f64,
    opening: f64,
    response_time: f64,
) -> (SpoolPhase, f64, f64) {
    let stop = if crosses_zero(x, target) { 0.0 } else { target };
    let phase = SpoolPhase::Linear {
        t0: t,
        x0: x,
        rate: (target - x).signum() * opening / response_time,
    };
    (
        phase,
        t + response_time * ((stop - x).abs() / opening),
        stop,
    )
}

/// A first-order spool's smooth piece from `(t, x)` towards `target` (time constant
/// `response_time / 3`): the phase, where it ends (closed within `closed` of zero when closing,
/// at zero when passing it, never otherwise) and the position there.
fn relax_piece(
    t: f64,
    x: f64,
    target: f64,
    closed: f64,
    response_time: f64,
) -> (SpoolPhase, f64, f64) {
    let tau = response_time / 3.0;
    let phase = SpoolPhase::Relax {
        t0: t,
        x0: x,
        target,
        tau,
    };
    let t_stop = if target == 0.0 {
        t + tau * (x.abs() / closed).ln()
    } else if crosses_zero(x, target) {
        t + tau * ((x - target) / -target).ln()
    } else {
        f64::INFINITY
    };
    (phase, t_stop, 0.0)
}

/// How the spool moves over `[t0, t1]` from position `x0` while its command holds the signed
/// target `target` (m): the phases on which `x_v(t)` is smooth are appended to `out`, split
/// where the spool reaches its target, passes through zero (the flow paths change there) or,
/// first-order, counts as closed; returns the position at `t1`. A ramp moves at
/// `opening / t_sp` (covering the full opening in `t_sp`), a first-order spool relaxes with
/// `t_sp / 3`. The pulse scenario and co-simulation ([`crate::cosim`]) both build their phases
/// from this one function, command interval by command interval.
#[allow(clippy::too_many_arguments)] // the spool law and the interval, all scalars
pub fn follow(
    model: ResponseModel,
    response_time: f64,
    opening: f64,
    x0: f64,
    target: f64,
    t0: f64,
    t1: f64,
    out: &mut Vec<Segment>,
) -> f64 {
    let mut push = |a: f64, b: f64, phase| {
        if b > a {
            out.push(Segment {
                t_start: a,
                t_end: b,
                phase,
            });
        }
    };
    if t1 <= t0 {
        return x0;
    }
    if response_time <= 0.0 || model == ResponseModel::Instant {
        push(t0, t1, hold(target));
        return target;
    }
    // A phase end this close to t1 lands on it: a sliver phase would be shorter than the
    // integrator's smallest step.
    let tiny = SLIVER_RELATIVE * t0.abs().max(t1.abs()).max(1e-3);
    let (mut t, mut x) = (t0, x0);
    loop {
        if x == target {
            push(t, t1, hold(target));
            return target;
        }
        // Where this smooth piece ends (t_stop) and the position there.
        let (phase, t_stop, x_stop) = match model {
            ResponseModel::Ramp => ramp_piece(t, x, target, opening, response_time),
            _ => {
                let closed = FIRST_ORDER_CLOSED_FRACTION * opening;
                if target == 0.0 && x.abs() <= closed {
                    x = 0.0;
                    continue;
                }
                relax_piece(t, x, target, closed, response_time)
            }
        };
        if t_stop > t1 + tiny {
            push(t, t1, phase);
            return phase.position(t1);
        }
        if t_stop >= t1 - tiny {
            push(t, t1, phase);
            return x_stop;
        }
        if t_stop > t + tiny {
            push(t, t_stop, phase);
        }
        (t, x) = (t_stop.max(t), x_stop);
    }
}

/// Split `[0, t_end]` into phases of a pulse command `t_on → t_off` with signed amplitude
/// `amplitude` (m; negative retracts): the command is 0, then `amplitude`, then 0 again, and the
/// spool [`follow`]s it. Zero-length phases are dropped.
pub fn pulse_segments(
    model: ResponseModel,
    response_time: f64,
    amplitude: f64,
    t_on: f64,
    t_off: f64,
    t_end: f64,
) -> Vec<Segment> {
    let mut out = Vec::with_capacity(6);
    let opening = amplitude.abs();
    let (t_on, t_off) = (t_on.min(t_end), t_off.min(t_end));
    let x = follow(model, response_time, opening, 0.0, 0.0, 0.0, t_on, &mut out);
    let x = follow(
        model,
        response_time,
        opening,
        x,
        amplitude,
        t_on,
        t_off,
        &mut out,
    );
    follow(
        model,
        response_time,
        opening,
        x,
        0.0,
        t_off,
        t_end,
        &mut out,
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn orifice_matches_square_root_law_far_from_zero() {
        let k = 2e-7;
        let (q, dq) = orifice(k, 4e6, 1e6);
        assert_relative_eq!(q, k * 2000.0, max_relative = 1e-7);
        assert_relative_eq!(dq, k * 0.5 / 2000.0, max_relative = 1e-6);
        let (qn, _) = orifice(k, -4e6, 1e6);
        assert_relative_eq!(qn, -q);
    }

    #[test]
    fn orifice_slope_against_finite_difference() {
        for &dp in &[-3e6, -1e3, 0.0, 50.0, 2e3, 7e6] {
            let (_, dq) = orifice(1.0, dp, 1e6);
            let h = 1e-3 * (dp.abs() + 1e3);
            let fd = (orifice(1.0, dp + h, 1e6).0 - orifice(1.0, dp - h, 1e6).0) / (2.0 * h);
            assert_relative_eq!(dq, fd, max_relative = 1e-5);
        }
    }

    #[test]
    fn series_throttle_combines_like_resistances() {
        let series = |kv: f64, kt| series_gain(inverse_square(Some(kv)) + inverse_square(kt));
        // equal orifices in series: k/sqrt(2)
        assert_relative_eq!(series(2.0, Some(2.0)), 2.0 / 2f64.sqrt());
        assert_eq!(series(2.0, None), 2.0);
        assert_eq!(series(0.0, Some(1.0)), 0.0);
    }

    fn spool_at(segs: &[Segment], t: f64) -> f64 {
        segs.iter()
            .find(|s| t >= s.t_start && t <= s.t_end)
            .map(|s| s.phase.position(t))
            .unwrap_or(0.0)
    }

    #[test]
    fn ramp_phases_cover_the_run_and_close_on_time() {
        let segs = pulse_segments(ResponseModel::Ramp, 0.02, 3e-4, 0.01, 0.21, 0.61);
        assert_eq!(segs.len(), 5);
        assert_relative_eq!(spool_at(&segs, 0.02), 1.5e-4, max_relative = 1e-12);
        assert_relative_eq!(spool_at(&segs, 0.1), 3e-4);
        assert_relative_eq!(spool_at(&segs, 0.22), 1.5e-4, max_relative = 1e-12);
        assert_relative_eq!(segs[3].t_end, 0.23, max_relative = 1e-12);
        for w in segs.windows(2) {
            assert_eq!(w[0].t_end, w[1].t_start);
        }
    }

    #[test]
    fn short_pulse_ramp_closes_from_partial_opening() {
        let segs = pulse_segments(ResponseModel::Ramp, 0.05, -2e-4, 0.0, 0.01, 0.5);
        // reached 1/5 of the opening, closes in 10 ms
        assert_relative_eq!(spool_at(&segs, 0.01), -0.4e-4, max_relative = 1e-12);
        assert_relative_eq!(segs[1].t_end, 0.02, max_relative = 1e-12);
    }

    #[test]
    fn first_order_reaches_95_percent_in_response_time_and_closes() {
        let segs = pulse_segments(ResponseModel::FirstOrder, 0.03, 1e-3, 0.0, 0.2, 0.6);
        assert_relative_eq!(
            spool_at(&segs, 0.03),
            1e-3 * (1.0 - (-3.0f64).exp()),
            max_relative = 1e-12
        );
        let closing = segs[1];
        assert_relative_eq!(
            closing.phase.position(closing.t_end),
            1e-6,
            max_relative = 1e-3
        );
        assert_eq!(segs.last().unwrap().phase, SpoolPhase::Closed);
    }
}

/// Cross-port relief valves A→B and B→A: above the cracking pressure difference each
/// passes `q = k_r·(Δp − p_c)`, from the higher to the lower chamber.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relief {
    pub cracking_pa: f64,
    /// Flow gain above cracking, m³/(s·Pa).
    pub gain: f64,
}

impl Relief {
    /// `(flow from chamber 1 to chamber 2, d/dp1)`; d/dp2 is the negative of d/dp1.
    #[inline]
    pub fn flow(&self, p1: f64, p2: f64) -> (f64, f64) {
        let dp = p1 - p2;
        if dp > self.cracking_pa {
            (self.gain * (dp - self.cracking_pa), self.gain)
        } else if dp < -self.cracking_pa {
            (self.gain * (dp + self.cracking_pa), self.gain)
        } else {
            (0.0, 0.0)
        }
    }
}
