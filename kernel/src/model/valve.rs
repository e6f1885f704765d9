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
//! closed once `|x_v|` falls below 0.1 % of the opening; `t_sp = 0` is instantaneous. A real
//! directional valve adds a dead time before the spool moves and a positive overlap that the
//! spool travels before any port opens ([`SpoolLaw`]): then `t_sp` is the whole travel and the
//! port meters over its last part only, in the metering time `t_sp·opening/(overlap + opening)`
//! for a ramp. The spool
//! position is an explicit function of time (the command is known in advance), so it is not an
//! ODE state: the run is split into [`SpoolPhase`]s on which `x_v(t)` is smooth, and the
//! integrator restarts at each phase boundary.

use crate::problem::{Problem, ResponseModel};

/// `(q, dq/dΔp)` of the regularised orifice law.
#[inline]
pub(crate) fn orifice(k: f64, dp: f64, dp_t2: f64) -> (f64, f64) {
    let s = dp * dp + dp_t2;
    let r = s.sqrt().sqrt();
    (k * dp / r, k * (0.5 * dp * dp + dp_t2) / (s * r))
}

/// `1/k²` of an orifice of flow gain `k` (`None`: no orifice, 0). Orifices in series with no
/// volume between them pass the same flow, so their pressure drops `q²/k²` add: the pair's
/// `1/k²` is the sum of theirs.
#[inline]
pub(crate) fn inverse_square(k: Option<f64>) -> f64 {
    k.map_or(0.0, |k| 1.0 / (k * k))
}

/// Flow gain of orifices in series from the sum of their `1/k²` ([`inverse_square`]):
/// `k = 1/√Σ`.
#[inline]
pub(crate) fn series_gain(inverse_square_sum: f64) -> f64 {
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
    Linear {
        /// Start of the segment, s.
        t0: f64,
        /// Spool position at `t0`, m.
        x0: f64,
        /// Spool speed, m/s.
        rate: f64,
    },
    /// `x_v = target + (x0 − target)·exp(−(t − t0)/tau)`.
    Relax {
        /// Start of the segment, s.
        t0: f64,
        /// Spool position at `t0`, m.
        x0: f64,
        /// The position the spool relaxes towards, m.
        target: f64,
        /// Time constant, s.
        tau: f64,
    },
}

impl SpoolPhase {
    /// Spool velocity `dx_v/dt` at `t`, m/s.
    #[inline]
    pub(crate) fn velocity(&self, t: f64) -> f64 {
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
    pub(crate) fn side(&self) -> f64 {
        let sign = |x: f64| if x == 0.0 { 0.0 } else { x.signum() };
        match *self {
            Self::Closed => 0.0,
            Self::Constant(x) => sign(x),
            Self::Linear { x0, rate, .. } => sign(if x0 != 0.0 { x0 } else { rate }),
            Self::Relax { x0, target, .. } => sign(if x0 != 0.0 { x0 } else { target }),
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
    /// Start of the segment, s.
    pub t_start: f64,
    /// End of the segment, s.
    pub t_end: f64,
    /// The spool's motion over the segment.
    pub phase: SpoolPhase,
}

/// Fraction of the opening below which a first-order spool counts as closed.
pub(crate) const FIRST_ORDER_CLOSED_FRACTION: f64 = 1e-3;

/// Phase ends closer than this (relative to the time) to a step end or start are moved onto it.
pub(crate) const SLIVER_RELATIVE: f64 = 1e-11;

/// How the spool follows its command: the response law, the whole travel's time, the metering
/// travel (the port opening) and the overlap before it, the dead time before it moves.
///
/// The spool travels `overlap + opening` from the centre to its end position: over the overlap
/// no port is open, over the last `opening` the port opens from 0 to `opening` (the metering
/// travel). `response_time` is the whole travel's time: a ramp moves at
/// `(overlap + opening)/t_sp`, a first-order spool relaxes with `t_sp/3` towards the end
/// position. The spool starts to move `dead_time` after each edge of its command (the
/// solenoid's current and force build-up). With no overlap and no dead time this is SPEC §1's
/// law: the response time is the metering time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpoolLaw {
    /// The spool law (ramp or first-order).
    pub model: ResponseModel,
    /// The whole travel's time t_sp, s.
    pub response_time_s: f64,
    /// The port opening at the end position (the metering travel), m.
    pub opening_m: f64,
    /// Spool travel before a port opens, m.
    pub overlap_m: f64,
    /// From a command edge to the spool's first motion, s.
    pub dead_time_s: f64,
}

impl SpoolLaw {
    /// The law of a problem: `response_model`, `response_time`, `opening`, `valve_overlap`,
    /// `valve_dead_time`.
    pub fn of(problem: &Problem) -> Self {
        let p = &problem.params;
        Self {
            model: problem.response_model,
            response_time_s: p.response_time,
            opening_m: p.opening,
            overlap_m: p.valve_overlap,
            dead_time_s: p.valve_dead_time,
        }
    }

    /// SPEC §1's law: no overlap, no dead time.
    pub(crate) fn plain(model: ResponseModel, response_time_s: f64, opening_m: f64) -> Self {
        Self {
            model,
            response_time_s,
            opening_m,
            overlap_m: 0.0,
            dead_time_s: 0.0,
        }
    }

    /// The spool's whole travel, centre to end position, m.
    pub(crate) fn travel_m(&self) -> f64 {
        self.overlap_m + self.opening_m
    }

    /// Whether the spool switches at once (no response time, or the instant law).
    pub fn instant(&self) -> bool {
        self.response_time_s <= 0.0 || self.model == ResponseModel::Instant
    }

    /// The metering time: how long the port takes to close from full opening, where the flow is
    /// throttled, s. A ramp covers the opening in `t_sp·opening/(overlap + opening)`; a
    /// first-order spool goes from full to 5 % open in `(t_sp/3)·ln(travel/(overlap + 0.05·opening))`
    /// (`t_sp` without overlap: its 95 % time); 0 for an instant spool.
    pub fn metering_time_s(&self) -> f64 {
        if self.instant() {
            return 0.0;
        }
        match self.model {
            ResponseModel::FirstOrder => {
                self.response_time_s / 3.0
                    * (self.travel_m() / (self.overlap_m + 0.05 * self.opening_m)).ln()
            }
            _ => self.response_time_s * self.opening_m / self.travel_m(),
        }
    }

    /// The port opening of spool position `s` (signed): 0 within the overlap, `s ∓ overlap`
    /// beyond it.
    pub(crate) fn port(&self, s: f64) -> f64 {
        let o = self.overlap_m;
        if s.abs() <= o {
            0.0
        } else {
            s - o * s.signum()
        }
    }

    /// The port law of a piece of spool motion that stays on one side of the overlap band (or
    /// inside it): the spool law shifted by the overlap, or closed inside the band.
    fn port_phase(&self, spool: SpoolPhase, s_start: f64, s_end: f64) -> SpoolPhase {
        let o = self.overlap_m;
        let mid = 0.5 * (s_start + s_end);
        if (mid.abs() <= o && o > 0.0) || (s_start == 0.0 && s_end == 0.0) {
            return SpoolPhase::Closed;
        }
        let shift = o * mid.signum();
        match spool {
            SpoolPhase::Closed => SpoolPhase::Closed,
            SpoolPhase::Constant(x) => hold(x - shift),
            SpoolPhase::Linear { t0, x0, rate } => SpoolPhase::Linear {
                t0,
                x0: x0 - shift,
                rate,
            },
            SpoolPhase::Relax {
                t0,
                x0,
                target,
                tau,
            } => SpoolPhase::Relax {
                t0,
                x0: x0 - shift,
                target: target - shift,
                tau,
            },
        }
    }
}

/// The law the spool holds once it has reached a constant position.
fn hold(x: f64) -> SpoolPhase {
    if x == 0.0 {
        SpoolPhase::Closed
    } else {
        SpoolPhase::Constant(x)
    }
}

/// How the spool moves over `[t0, t1]` from spool position `s0` while its command holds the
/// signed spool target `target` (m, `±travel` or 0), by the law `law`: the port phases on which
/// `x_v(t)` is smooth are appended to `out`, split where the spool reaches its target, enters or
/// leaves the overlap band `|s| ≤ overlap` (without overlap: passes through zero, where the flow
/// paths change) or, first-order without overlap, counts as closed; returns the spool position
/// at `t1`. The dead time is the caller's: `follow` moves the spool from `t0`. The pulse
/// scenario and co-simulation ([`crate::cosim`]) both build their phases from this one function,
/// command interval by command interval.
pub(crate) fn follow(
    law: &SpoolLaw,
    s0: f64,
    target: f64,
    t0: f64,
    t1: f64,
    out: &mut Vec<Segment>,
) -> f64 {
    let mut push = |a: f64, b: f64, phase: SpoolPhase| push_phase(out, a, b, phase);
    if t1 <= t0 {
        return s0;
    }
    if law.instant() {
        push(t0, t1, law.port_phase(hold(target), target, target));
        return target;
    }
    // A phase end this close to t1 lands on it: a sliver phase would be shorter than the
    // integrator's smallest step.
    let tiny = SLIVER_RELATIVE * t0.abs().max(t1.abs()).max(1e-3);
    let (mut t, mut x) = (t0, s0);
    loop {
        if x == target {
            push(t, t1, law.port_phase(hold(target), target, target));
            return target;
        }
        // Where this smooth piece ends (t_stop) and the spool position there.
        let Some((phase, t_stop, x_stop)) = law.piece(t, x, target) else {
            x = 0.0;
            continue;
        };
        let port = |a: f64, b: f64| law.port_phase(phase, a, b);
        if t_stop > t1 + tiny {
            let x1 = phase.position(t1);
            push(t, t1, port(x, x1));
            return x1;
        }
        if t_stop >= t1 - tiny {
            push(t, t1, port(x, x_stop));
            return x_stop;
        }
        if t_stop > t + tiny {
            push(t, t_stop, port(x, x_stop));
        }
        (t, x) = (t_stop.max(t), x_stop);
    }
}

/// Append the phase `phase` on `[a, b]` to `out` (nothing when empty), one closed phase however
/// the spool moves inside the overlap band.
fn push_phase(out: &mut Vec<Segment>, a: f64, b: f64, phase: SpoolPhase) {
    if b <= a {
        return;
    }
    if let Some(last) = out.last_mut() {
        if last.phase == SpoolPhase::Closed && phase == SpoolPhase::Closed && last.t_end == a {
            last.t_end = b;
            return;
        }
    }
    out.push(Segment {
        t_start: a,
        t_end: b,
        phase,
    });
}

impl SpoolLaw {
    /// The next break on the way from spool position `x` towards `target`: the target itself,
    /// or an edge of the overlap band strictly between (zero without overlap).
    fn next_break(&self, x: f64, target: f64) -> f64 {
        let (o, dir) = (self.overlap_m, (target - x).signum());
        [o, -o]
            .into_iter()
            .filter(|&b| (b - x) * dir > 0.0 && (target - b) * dir > 0.0)
            .min_by(|a, b| ((a - x) * dir).total_cmp(&((b - x) * dir)))
            .unwrap_or(target)
    }

    /// The smooth piece of spool motion from `(t, x)` towards `target`: the spool phase, where
    /// it ends and the spool position there; `None` when a first-order spool without overlap
    /// relaxing to the centre counts as closed already (it is then at 0).
    fn piece(&self, t: f64, x: f64, target: f64) -> Option<(SpoolPhase, f64, f64)> {
        let (response_time, travel, o) = (self.response_time_s, self.travel_m(), self.overlap_m);
        if self.model == ResponseModel::Ramp {
            let stop = self.next_break(x, target);
            let phase = SpoolPhase::Linear {
                t0: t,
                x0: x,
                rate: (target - x).signum() * travel / response_time,
            };
            // The fraction of the travel first: a full swing takes exactly t_sp.
            return Some((phase, t + response_time * ((stop - x).abs() / travel), stop));
        }
        let tau = response_time / 3.0;
        // Without overlap a spool relaxing to the centre counts as closed at a small fraction
        // of the opening (it would never get there).
        let closed = FIRST_ORDER_CLOSED_FRACTION * self.opening_m;
        let to_centre = o == 0.0 && target == 0.0;
        if to_centre && x.abs() <= closed {
            return None;
        }
        let phase = SpoolPhase::Relax {
            t0: t,
            x0: x,
            target,
            tau,
        };
        let stop = if to_centre {
            closed * x.signum()
        } else {
            self.next_break(x, target)
        };
        // The target itself is reached only asymptotically.
        let t_stop = if stop == target {
            f64::INFINITY
        } else {
            t + tau * ((x - target) / (stop - target)).ln()
        };
        Some((phase, t_stop, if to_centre { 0.0 } else { stop }))
    }
}

/// Split `[0, t_end]` into phases of a pulse command `t_on → t_off` (direction `sign`, ±1:
/// negative retracts): the command is 0, then the full travel, then 0 again, and the spool
/// [`follow`]s it `law.dead_time_s` after each edge. Zero-length phases are dropped.
pub(crate) fn pulse_segments(
    law: &SpoolLaw,
    sign: f64,
    t_on: f64,
    t_off: f64,
    t_end: f64,
) -> Vec<Segment> {
    let mut out = Vec::with_capacity(6);
    let dead = law.dead_time_s;
    let (t_on, t_off) = ((t_on + dead).min(t_end), (t_off + dead).min(t_end));
    let x = follow(law, 0.0, 0.0, 0.0, t_on, &mut out);
    let x = follow(law, x, sign * law.travel_m(), t_on, t_off, &mut out);
    follow(law, x, 0.0, t_off, t_end, &mut out);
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
        let law = SpoolLaw::plain(ResponseModel::Ramp, 0.02, 3e-4);
        let segs = pulse_segments(&law, 1.0, 0.01, 0.21, 0.61);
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
        let law = SpoolLaw::plain(ResponseModel::Ramp, 0.05, 2e-4);
        let segs = pulse_segments(&law, -1.0, 0.0, 0.01, 0.5);
        // reached 1/5 of the opening, closes in 10 ms
        assert_relative_eq!(spool_at(&segs, 0.01), -0.4e-4, max_relative = 1e-12);
        assert_relative_eq!(segs[1].t_end, 0.02, max_relative = 1e-12);
    }

    #[test]
    fn first_order_reaches_95_percent_in_response_time_and_closes() {
        let law = SpoolLaw::plain(ResponseModel::FirstOrder, 0.03, 1e-3);
        let segs = pulse_segments(&law, 1.0, 0.0, 0.2, 0.6);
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

    /// The first and last instant the port is open, from the phases.
    fn open_interval(segs: &[Segment]) -> (f64, f64) {
        let open: Vec<&Segment> = segs
            .iter()
            .filter(|s| s.phase != SpoolPhase::Closed)
            .collect();
        (open[0].t_start, open[open.len() - 1].t_end)
    }

    #[test]
    fn dead_time_and_overlap_delay_the_port_by_their_own_times() {
        // Ramp: 20 ms over the whole travel, half of it overlap: the port starts to open
        // 5 ms (dead time) + 10 ms (the overlap at 0.03 m/s) after the rising edge, is full
        // 10 ms later, and closes 5 ms + 10 ms after the falling edge (the metering time).
        let law = SpoolLaw {
            overlap_m: 3e-4,
            dead_time_s: 0.005,
            ..SpoolLaw::plain(ResponseModel::Ramp, 0.02, 3e-4)
        };
        assert_relative_eq!(law.metering_time_s(), 0.01, max_relative = 1e-12);
        let segs = pulse_segments(&law, 1.0, 0.01, 0.21, 0.61);
        let (open, closed) = open_interval(&segs);
        assert_relative_eq!(open, 0.01 + 0.005 + 0.01, max_relative = 1e-12);
        assert_relative_eq!(closed, 0.21 + 0.005 + 0.01, max_relative = 1e-12);
        assert_relative_eq!(spool_at(&segs, 0.03), 1.5e-4, max_relative = 1e-9);
        assert_relative_eq!(spool_at(&segs, 0.1), 3e-4);
        // Retracting, the same delays on the other side.
        let segs = pulse_segments(&law, -1.0, 0.01, 0.21, 0.61);
        assert_relative_eq!(spool_at(&segs, 0.03), -1.5e-4, max_relative = 1e-9);
        // Without dead time and overlap: the plain law, the metering time is t_sp.
        let plain = SpoolLaw::plain(ResponseModel::Ramp, 0.02, 3e-4);
        assert_eq!(plain.metering_time_s(), 0.02);
        assert_eq!(
            open_interval(&pulse_segments(&plain, 1.0, 0.01, 0.21, 0.61)).0,
            0.01
        );
        // First order: the port opens when the spool, relaxing with t_sp/3 towards the full
        // travel T, passes the overlap o: after (t_sp/3)·ln(T/(T − o)); it closes when the spool
        // comes back to o: after (t_sp/3)·ln(T/o) (T = 2o: ln 2 both).
        let fo = SpoolLaw {
            overlap_m: 3e-4,
            ..SpoolLaw::plain(ResponseModel::FirstOrder, 0.03, 3e-4)
        };
        let (open, closed) = open_interval(&pulse_segments(&fo, 1.0, 0.01, 0.21, 0.61));
        assert_relative_eq!(open, 0.01 + 0.01 * 2f64.ln(), max_relative = 1e-9);
        assert_relative_eq!(
            closed,
            0.21 + 0.01 * (6e-4f64 / 3e-4).ln(),
            max_relative = 1e-6
        );
        // The port law is the spool's shifted by the overlap, continuous where it opens.
        assert_eq!(fo.port(2e-4), 0.0);
        assert_relative_eq!(fo.port(5e-4), 2e-4, max_relative = 1e-12);
        assert_relative_eq!(fo.port(-5e-4), -2e-4, max_relative = 1e-12);
    }
}

/// Cross-port relief valves A→B and B→A: above the cracking pressure difference each
/// passes `q = k_r·(Δp − p_c)`, from the higher to the lower chamber.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relief {
    /// Cracking pressure, Pa.
    pub cracking_pa: f64,
    /// Flow gain above cracking, m³/(s·Pa).
    pub gain: f64,
}

impl Relief {
    /// `(flow from chamber 1 to chamber 2, d/dp1)`; d/dp2 is the negative of d/dp1.
    #[inline]
    pub(crate) fn flow(&self, p1: f64, p2: f64) -> (f64, f64) {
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
