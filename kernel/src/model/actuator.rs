//! The assembled actuator: state, right-hand side and analytic Jacobian (paper eqs. 1–12).
//!
//! State `y = [x, v, p1, p2, z]`:
//!
//! ```text
//! x'  = v
//! v'  = (p1·S1 − p2·S2 − F − Fr(v, z)) / m                    (eq. 9)
//! p1' = E/V1(x) · (q1 − S1·v)                                 (eqs. 5, 8)
//! p2' = E/V2(x) · (q2 + S2·v)                                 (eqs. 6, 7)
//! z'  = v − σ0·|v|·z/g(v)                                     (eq. 11)
//! ```
//!
//! with `x_v > 0`: `q1 = q(k_A, ps − p1)`, `q2 = −q(k_B, p2 − pr)`; `x_v < 0`:
//! `q2 = q(k_B, ps − p2)`, `q1 = −q(k_A, p1 − pr)`; `x_v = 0`: no flow. `k_A`, `k_B` combine the
//! valve port `Cd·π·d·|x_v|·√(2/ρ)` with the line throttles (see [`super::valve`]).

use super::cylinder::Cylinder;
use super::end_stop::{Contact, Cushion, EndStops};
use super::friction::LuGre;
use super::liquid::{Air, Cavitation, Floor, Liquid, Regime};
use super::valve::{inverse_square, orifice, series_gain, Relief, SpoolPhase};
use crate::problem::{CavitationModel, Problem};
use crate::solver::{OdeSystem, Step};
use nalgebra::{SMatrix, SVector};
use std::f64::consts::PI;

/// State dimension.
pub const N: usize = 5;

/// Width of the bend of the pump's flow bound, as a fraction of the pump flow
/// ([`Actuator::supply_limited`]).
pub(crate) const PUMP_FLOW_SMOOTHING: f64 = 1e-3;

/// `(min(a, b), ∂/∂a)` smoothed over a width `eps`: `(a + b − √((a − b)² + ε²))/2`.
#[inline]
pub(crate) fn smooth_min(a: f64, b: f64, eps: f64) -> (f64, f64) {
    let d = a - b;
    let r = (d * d + eps * eps).sqrt();
    (0.5 * (a + b - r), 0.5 * (1.0 - d / r))
}
/// State vector `[x, v, ψ1, ψ2, z]` (ψ is the chamber pressure above any cavitation floor).
pub type State = SVector<f64, N>;
/// Index of the rod position, m.
pub const X: usize = 0;
/// Index of the rod velocity, m/s.
pub const V: usize = 1;
/// Index of the cap-end pressure state, Pa.
pub const P1: usize = 2;
/// Index of the rod-end pressure state, Pa.
pub const P2: usize = 3;
/// Index of the bristle deflection, m.
pub const Z: usize = 4;

/// The sides of the model's state-dependent switches that the right-hand side takes: end-stop
/// contact and, under `clamp` cavitation, each chamber's floor. `Switches::AUTO` decides them
/// from the state, as the model equations read. Across either switch the right-hand side
/// jumps (the damper force `c·δ'` at contact, the clamped pressure rate at landing on the
/// floor), which an error-controlled integrator can only pass with steps near round-off; the
/// simulation driver therefore holds them (see `Actuator::switches_of`) and restarts at the
/// crossing that `Actuator::next_switch` locates on the dense output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Switches {
    /// Which end stop the rod is in contact with, if any.
    pub contact: Contact,
    /// Chambers 1 and 2.
    pub floor: [Floor; 2],
}

impl Switches {
    /// Every switch decided by the state.
    pub(crate) const AUTO: Self = Self {
        contact: Contact::Auto,
        floor: [Floor::Auto; 2],
    };
}

/// Physical constants of one actuator, SI, derived once from a validated problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// The cylinder's geometry (areas, stroke, dead volumes).
    pub cylinder: Cylinder,
    /// The LuGre friction model.
    pub friction: LuGre,
    /// Liquid: bulk modulus, entrained air, cavitation.
    pub liquid: Liquid,
    /// Moving mass, kg.
    pub mass_kg: f64,
    /// External load F opposing extension, N.
    pub load_n: f64,
    /// Supply pressure ps, Pa.
    pub supply_pa: f64,
    /// Tank pressure pr, Pa.
    pub tank_pa: f64,
    /// Square of the orifice transition pressure, Pa².
    pub transition_pa2: f64,
    /// Valve flow gain per metre of spool opening: `Cd·π·d·√(2/ρ)`.
    pub valve_gain_per_m: f64,
    /// Flow gain of the line-A throttle, `Cd·A_t·√(2/ρ)` (None: no throttle).
    pub throttle_a_gain: Option<f64>,
    /// Flow gain of the line-B throttle.
    pub throttle_b_gain: Option<f64>,
    /// End-stop contact (None: reaching an end is an error).
    pub end_stops: Option<EndStops>,
    /// End cushions at both ends.
    pub cushion: Option<Cushion>,
    /// Laminar piston leakage coefficient, m³/(s·Pa).
    pub piston_leakage: f64,
    /// Laminar valve leakage coefficient per path, m³/(s·Pa).
    pub valve_leakage: f64,
    /// Cross-port relief valves.
    pub relief: Option<Relief>,
    /// The pump's flow, m³/s (`None`: the supply holds its pressure whatever the valve draws).
    pub pump_flow_m3_s: Option<f64>,
    /// Whether a line wall adds compliance to either chamber (else the right-hand side skips
    /// the wall terms).
    pub walls: bool,
}

/// Chamber flows and their derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Flows {
    /// Net flow into chamber 1, m³/s.
    pub q1: f64,
    /// Net flow into chamber 2, m³/s.
    pub q2: f64,
    /// ∂q1/∂p1, m³/(s·Pa).
    pub dq1_dp1: f64,
    /// ∂q1/∂p2, m³/(s·Pa).
    pub dq1_dp2: f64,
    /// ∂q2/∂p1, m³/(s·Pa).
    pub dq2_dp1: f64,
    /// ∂q2/∂p2, m³/(s·Pa).
    pub dq2_dp2: f64,
    /// ∂q1/∂x (through the end cushion's throttle), m²/s.
    pub dq1_dx: f64,
    /// ∂q2/∂x (through the end cushion's throttle), m²/s.
    pub dq2_dx: f64,
}

impl Actuator {
    /// The physical constants of a validated problem (gains `Cd·A·√(2/ρ)` of every orifice,
    /// chamber geometry, friction, liquid): the one place where the model reads the parameter
    /// table.
    pub fn of(problem: &Problem) -> Self {
        let p = &problem.params;
        let root = (2.0 / p.density).sqrt();
        let gain = |area: Option<f64>| area.map(|a| p.flow_coefficient * a * root);
        Actuator {
            cylinder: Cylinder {
                area_a_m2: problem.area_a(),
                area_b_m2: problem.area_b(),
                stroke_m: p.stroke,
                dead_volume_a_m3: p.dead_volume_a + problem.line_volume_a(),
                dead_volume_b_m3: p.dead_volume_b + problem.line_volume_b(),
                wall_compliance_a_m3_pa: problem.wall_compliance_a(),
                wall_compliance_b_m3_pa: problem.wall_compliance_b(),
            },
            friction: LuGre {
                coulomb_n: p.coulomb_friction,
                stiction_n: p.stiction_friction,
                stribeck_velocity_m_s: p.stribeck_velocity,
                stribeck_exponent: p.stribeck_exponent,
                sigma0: p.bristle_stiffness,
                sigma1: p.bristle_damping,
                sigma2: p.viscous_friction,
            },
            liquid: Liquid {
                bulk_modulus_pa: p.bulk_modulus,
                cavitation: match problem.cavitation {
                    CavitationModel::None => Cavitation::None,
                    CavitationModel::Clamp => Cavitation::Clamp {
                        floor_pa: p.vapour_pressure,
                    },
                    CavitationModel::Vapour => Cavitation::Vapour {
                        floor_pa: p.vapour_pressure,
                    },
                },
                air: (p.air_fraction > 0.0).then_some(Air {
                    fraction: p.air_fraction,
                    polytropic_index: p.polytropic_index,
                }),
            },
            mass_kg: p.mass,
            load_n: p.load_force,
            supply_pa: p.pump_pressure,
            tank_pa: p.tank_pressure,
            end_stops: p.end_stop_stiffness.map(|k| EndStops {
                stiffness_n_m: k,
                damping_n_s_m: p.end_stop_damping,
            }),
            cushion: p.cushion_length.map(|l| Cushion {
                length_m: l,
                gain: p.flow_coefficient * p.cushion_area * root,
            }),
            piston_leakage: p.piston_leakage,
            valve_leakage: p.valve_leakage,
            relief: p.relief_pressure.map(|c| Relief {
                cracking_pa: c,
                gain: p.relief_gain,
            }),
            pump_flow_m3_s: p.pump_flow,
            walls: problem.wall_compliance_a() > 0.0 || problem.wall_compliance_b() > 0.0,
            transition_pa2: p.transition_pressure * p.transition_pressure,
            valve_gain_per_m: p.flow_coefficient * PI * p.spool_diameter * root,
            throttle_a_gain: gain(p.throttle_a),
            throttle_b_gain: gain(p.throttle_b),
        }
    }

    /// Flow gain of one line and its derivative with respect to x: valve port, throttle and
    /// (on the outlet side) cushion in series. `d` is the distance to the cushioned end and
    /// `dd_dx` its derivative.
    #[inline]
    fn line_gain(
        &self,
        kv: f64,
        throttle: Option<f64>,
        outlet_end: Option<(f64, f64)>,
    ) -> (f64, f64) {
        // The paper's case (no throttle, no cushion) is the hot path: no series combination.
        if throttle.is_none() && (self.cushion.is_none() || outlet_end.is_none()) {
            return (kv, 0.0);
        }
        let mut i = inverse_square(Some(kv)) + inverse_square(throttle);
        let mut di_dx = 0.0;
        if let (Some(c), Some((d, dd_dx))) = (self.cushion, outlet_end) {
            let (w, dw) = c.inverse_square_gain(d);
            i += w;
            di_dx = dw * dd_dx;
        }
        let k = series_gain(i);
        (k, -0.5 * k * k * k * di_dx)
    }

    /// The flow from the supply through the valve, `(q, dq/dΔp)` of the orifice law, bounded by
    /// the pump's flow `Q_p` when one is given: a fixed pump with a relief valve delivers `q`
    /// at the relief setting while `q < Q_p`; beyond, the relief closes and the supply pressure
    /// sags until the valve passes `Q_p`. With no volume at the supply node that is
    /// `min(q, Q_p)`, smoothed as `m(q) − m(0)` with `m(q) = (q + Q_p − √((q − Q_p)² + ε²))/2`
    /// and `ε = PUMP_FLOW_SMOOTHING·Q_p` (0.05 % off at the knee), so that the Jacobian stays
    /// continuous and a closed port passes nothing.
    #[inline]
    pub(crate) fn supply_limited(&self, (q, dq): (f64, f64)) -> (f64, f64) {
        match self.pump_flow_m3_s {
            None => (q, dq),
            Some(qp) => {
                let eps = PUMP_FLOW_SMOOTHING * qp;
                let (c, dc) = smooth_min(q, qp, eps);
                (c - smooth_min(0.0, qp, eps).0, dc * dq)
            }
        }
    }

    /// Flows into the chambers at spool position `xv` (signed, m), pressures `p1`, `p2` and
    /// rod position `x`.
    #[inline]
    pub fn flows(&self, xv: f64, p1: f64, p2: f64, x: f64) -> Flows {
        let mut f = Flows::default();
        let t2 = self.transition_pa2;
        let stroke = self.cylinder.stroke_m;
        if xv != 0.0 {
            let kv = self.valve_gain_per_m * xv.abs();
            if xv > 0.0 {
                let (ka, _) = self.line_gain(kv, self.throttle_a_gain, None);
                let (kb, dkb) = self.line_gain(kv, self.throttle_b_gain, Some((stroke - x, -1.0)));
                let (qa, da) = self.supply_limited(orifice(ka, self.supply_pa - p1, t2));
                let (qb, db) = orifice(kb, p2 - self.tank_pa, t2);
                f.q1 = qa;
                f.dq1_dp1 = -da;
                f.q2 = -qb;
                f.dq2_dp2 = -db;
                f.dq2_dx = -qb / kb * dkb;
            } else {
                let (kb, _) = self.line_gain(kv, self.throttle_b_gain, None);
                let (ka, dka) = self.line_gain(kv, self.throttle_a_gain, Some((x, 1.0)));
                let (qb, db) = self.supply_limited(orifice(kb, self.supply_pa - p2, t2));
                let (qa, da) = orifice(ka, p1 - self.tank_pa, t2);
                f.q1 = -qa;
                f.dq1_dp1 = -da;
                f.q2 = qb;
                f.dq2_dp2 = -db;
                f.dq1_dx = -qa / ka * dka;
            }
        }
        if self.valve_leakage > 0.0 {
            let k = self.valve_leakage;
            f.q1 += k * (self.supply_pa - p1) - k * (p1 - self.tank_pa);
            f.q2 += k * (self.supply_pa - p2) - k * (p2 - self.tank_pa);
            f.dq1_dp1 -= 2.0 * k;
            f.dq2_dp2 -= 2.0 * k;
        }
        let mut cross = |q: f64, dq: f64| {
            f.q1 -= q;
            f.q2 += q;
            f.dq1_dp1 -= dq;
            f.dq1_dp2 += dq;
            f.dq2_dp1 += dq;
            f.dq2_dp2 -= dq;
        };
        if self.piston_leakage > 0.0 {
            cross(self.piston_leakage * (p1 - p2), self.piston_leakage);
        }
        if let Some(r) = self.relief {
            let (q, dq) = r.flow(p1, p2);
            cross(q, dq);
        }
        f
    }

    /// `∂min/∂q` of the pump's bound ([`Actuator::supply_limited`]) at the flow of gain `k` over
    /// `dp` (1 without a pump flow).
    #[inline]
    fn supply_slope(&self, k: f64, dp: f64) -> f64 {
        match self.pump_flow_m3_s {
            None => 1.0,
            Some(qp) => {
                let q = orifice(k, dp, self.transition_pa2).0;
                smooth_min(q, qp, PUMP_FLOW_SMOOTHING * qp).1
            }
        }
    }

    /// Chamber pressures `(p1, p2)` of a state, Pa.
    #[inline]
    pub fn pressures(&self, y: &State) -> (f64, f64) {
        (self.liquid.pressure(y[P1]), self.liquid.pressure(y[P2]))
    }

    /// End-stop force on the rod and its partials.
    #[inline]
    fn stop_force(&self, contact: Contact, x: f64, v: f64) -> (f64, f64, f64) {
        self.end_stops.map_or((0.0, 0.0, 0.0), |s| {
            s.force_in(contact, x, v, self.cylinder.stroke_m)
        })
    }

    /// The chamber regimes of a state on the given sides of the floor.
    #[inline]
    fn regimes(&self, sw: &Switches, y: &State) -> (Regime, Regime) {
        (
            self.liquid.regime_on(sw.floor[0], y[P1]),
            self.liquid.regime_on(sw.floor[1], y[P2]),
        )
    }

    /// The switches a state is on (at a switch exactly, the side it is heading for is not
    /// known from the state alone: contact by the velocity, the floor as clamped).
    pub(crate) fn switches_of(&self, y: &State) -> Switches {
        let mut sw = Switches::AUTO;
        if self.end_stops.is_some() {
            sw.contact = Contact::of(y[X], y[V], self.cylinder.stroke_m);
        }
        if let Cavitation::Clamp { floor_pa } = self.liquid.cavitation {
            for (k, i) in [P1, P2].into_iter().enumerate() {
                sw.floor[k] = if y[i] <= floor_pa {
                    Floor::Clamped
                } else {
                    Floor::Free
                };
            }
        }
        sw
    }

    /// The first crossing of a held switch within the step `s` (integrated with `sw`): its
    /// time, the switches after it and the state component set exactly onto the switch
    /// `(index, value)`. `None` when no held switch is crossed.
    ///
    /// A switch is entered where its component crosses the level (`x` = 0 or `L`, ψ = `p_f`)
    /// and left only `band[i]` beyond it on the way back (`band` is the integrator's absolute
    /// tolerance): a hysteresis below the solution's own accuracy, so that a state grazing
    /// the level (a pressure resting on the floor with a rate near zero) cannot switch back and
    /// forth without the integration advancing.
    pub(crate) fn next_switch(
        &self,
        sw: &Switches,
        s: &Step<N>,
        band: &[f64; N],
    ) -> Option<(f64, Switches, (usize, f64))> {
        let mut best: Option<(f64, Switches, (usize, f64))> = None;
        let mut consider = |i: usize, level: f64, rising: bool, after: Switches| {
            // Cheap bounds first: most steps are nowhere near a switch.
            let (lo, hi) = s.bounds(i);
            if level < lo || level > hi {
                return;
            }
            if let Some(t) = s.component(i).first_crossing(level, rising) {
                if best.is_none_or(|b| t < b.0) {
                    best = Some((t, after, (i, level)));
                }
            }
        };
        if self.end_stops.is_some() {
            let l = self.cylinder.stroke_m;
            let with = |contact| Switches { contact, ..*sw };
            match sw.contact {
                Contact::Free => {
                    consider(X, 0.0, false, with(Contact::Retracted));
                    consider(X, l, true, with(Contact::Extended));
                }
                Contact::Retracted => consider(X, band[X], true, with(Contact::Free)),
                Contact::Extended => consider(X, l - band[X], false, with(Contact::Free)),
                Contact::Auto => {}
            }
        }
        if let Cavitation::Clamp { floor_pa } = self.liquid.cavitation {
            for (k, i) in [P1, P2].into_iter().enumerate() {
                let mut after = *sw;
                match sw.floor[k] {
                    Floor::Free => {
                        after.floor[k] = Floor::Clamped;
                        consider(i, floor_pa, false, after);
                    }
                    Floor::Clamped => {
                        after.floor[k] = Floor::Free;
                        consider(i, floor_pa + band[i], true, after);
                    }
                    Floor::Auto => {}
                }
            }
        }
        best
    }

    /// Rate of a chamber state: `E(p)/D·(q·g ± S·v)` with `D = V + E(p)·K·dp/dψ` (the line
    /// wall's compliance `K` where the pressure follows the state), clipped at 0 from below
    /// while clamped; also `E`, `dE/dp` and `D`.
    #[inline]
    fn chamber_rate(
        &self,
        r: &Regime,
        q: f64,
        vol: f64,
        piston_flow: f64,
        wall: f64,
    ) -> (f64, f64, f64, f64) {
        self.chamber_rate_with::<true>(r, q, vol, piston_flow, wall)
    }

    /// [`Actuator::chamber_rate`] with the wall term compiled in (`WALL`) or out (no line wall:
    /// the hot path, where `vol + E·0` would still cost its arithmetic).
    #[inline]
    fn chamber_rate_with<const WALL: bool>(
        &self,
        r: &Regime,
        q: f64,
        vol: f64,
        piston_flow: f64,
        wall: f64,
    ) -> (f64, f64, f64, f64) {
        let (e, de) = self.liquid.modulus(r.p);
        let w = q * r.g - piston_flow;
        let d = if WALL {
            vol + e * wall * r.dp_dpsi
        } else {
            vol
        };
        let rate = e / d * w;
        if r.clamped && rate < 0.0 {
            (0.0, e, de, d)
        } else {
            (rate, e, de, d)
        }
    }

    /// Right-hand side at spool position `xv`.
    #[inline]
    pub fn rhs_at(&self, xv: f64, y: &State) -> State {
        self.rhs_on(&Switches::AUTO, xv, y)
    }

    /// Right-hand side at spool position `xv` on the switches `sw`.
    #[inline]
    pub(crate) fn rhs_on(&self, sw: &Switches, xv: f64, y: &State) -> State {
        let (x, v, z) = (y[X], y[V], y[Z]);
        let c = &self.cylinder;
        let (r1, r2) = self.regimes(sw, y);
        let fl = self.flows(xv, r1.p, r2.p, x);
        let (dz, fr) = self.friction.eval(v, z);
        let (v1, dv1, _) = c.volume_a(x);
        let (v2, dv2, _) = c.volume_b(x);
        let (fs, _, _) = self.stop_force(sw.contact, x, v);
        // The paper's case (no line wall) is the hot path: the wall terms only where there are.
        let (rate1, rate2) = if self.walls {
            (
                self.chamber_rate(&r1, fl.q1, v1, dv1 * v, c.wall_compliance_a_m3_pa)
                    .0,
                self.chamber_rate(&r2, fl.q2, v2, dv2 * v, c.wall_compliance_b_m3_pa)
                    .0,
            )
        } else {
            (
                self.chamber_rate_with::<false>(&r1, fl.q1, v1, dv1 * v, 0.0)
                    .0,
                self.chamber_rate_with::<false>(&r2, fl.q2, v2, dv2 * v, 0.0)
                    .0,
            )
        };
        State::new(
            v,
            (r1.p * c.area_a_m2 - r2.p * c.area_b_m2 - self.load_n - fr + fs) / self.mass_kg,
            rate1,
            rate2,
            dz,
        )
    }

    /// `∂f/∂x_v`, the sensitivity of the right-hand side to the spool position at `xv`; `side`
    /// (±1, see `SpoolPhase::side`) names the ports that open when `xv = 0`, where the
    /// derivative is one-sided. Only the chamber rows depend on the spool: with `q = k·φ(Δp)`
    /// and the line gain `k(k_v)` of the port `k_v = K·|x_v|` in series with throttle and
    /// cushion, `∂q/∂x_v = φ·(k/k_v)³·K·sign(x_v)`.
    pub fn rhs_dxv(&self, xv: f64, side: f64, y: &State) -> State {
        self.rhs_dxv_on(&Switches::AUTO, xv, side, y)
    }

    /// [`Actuator::rhs_dxv`] on the switches `sw`.
    pub(crate) fn rhs_dxv_on(&self, sw: &Switches, xv: f64, side: f64, y: &State) -> State {
        let s = if xv != 0.0 { xv.signum() } else { side };
        let mut d = State::zeros();
        if s == 0.0 {
            return d;
        }
        let x = y[X];
        let c = &self.cylinder;
        let (r1, r2) = self.regimes(sw, y);
        let t2 = self.transition_pa2;
        let kv = self.valve_gain_per_m * xv.abs();
        let dk_dxv = |k: f64| {
            let ratio = if kv > 0.0 { k / kv } else { 1.0 };
            ratio * ratio * ratio * self.valve_gain_per_m * s
        };
        let stroke = c.stroke_m;
        let (dq1, dq2) = if s > 0.0 {
            let (ka, _) = self.line_gain(kv, self.throttle_a_gain, None);
            let (kb, _) = self.line_gain(kv, self.throttle_b_gain, Some((stroke - x, -1.0)));
            (
                orifice(1.0, self.supply_pa - r1.p, t2).0
                    * dk_dxv(ka)
                    * self.supply_slope(ka, self.supply_pa - r1.p),
                -orifice(1.0, r2.p - self.tank_pa, t2).0 * dk_dxv(kb),
            )
        } else {
            let (kb, _) = self.line_gain(kv, self.throttle_b_gain, None);
            let (ka, _) = self.line_gain(kv, self.throttle_a_gain, Some((x, 1.0)));
            (
                -orifice(1.0, r1.p - self.tank_pa, t2).0 * dk_dxv(ka),
                orifice(1.0, self.supply_pa - r2.p, t2).0
                    * dk_dxv(kb)
                    * self.supply_slope(kb, self.supply_pa - r2.p),
            )
        };
        let fl = self.flows(xv, r1.p, r2.p, x);
        let (v1, dv1, _) = c.volume_a(x);
        let (v2, dv2, _) = c.volume_b(x);
        for (row, r, q, dq, vol, piston_flow, wall) in [
            (
                P1,
                &r1,
                fl.q1,
                dq1,
                v1,
                dv1 * y[V],
                c.wall_compliance_a_m3_pa,
            ),
            (
                P2,
                &r2,
                fl.q2,
                dq2,
                v2,
                dv2 * y[V],
                c.wall_compliance_b_m3_pa,
            ),
        ] {
            let (rate, e, _, den) = self.chamber_rate(r, q, vol, piston_flow, wall);
            if !(r.clamped && rate == 0.0) {
                d[row] = e / den * r.g * dq;
            }
        }
        d
    }

    /// Jacobian `∂f/∂y` at spool position `xv`.
    pub fn jacobian_at(&self, xv: f64, y: &State) -> SMatrix<f64, N, N> {
        self.jacobian_on(&Switches::AUTO, xv, y)
    }

    /// Jacobian `∂f/∂y` at spool position `xv` on the switches `sw`.
    pub(crate) fn jacobian_on(&self, sw: &Switches, xv: f64, y: &State) -> SMatrix<f64, N, N> {
        let (x, v, z) = (y[X], y[V], y[Z]);
        let c = &self.cylinder;
        let (r1, r2) = self.regimes(sw, y);
        let fl = self.flows(xv, r1.p, r2.p, x);
        let fr = self.friction.eval_with_partials(v, z);
        let (v1, dv1, d2v1) = c.volume_a(x);
        let (v2, dv2, d2v2) = c.volume_b(x);
        let (_, dfs_dx, dfs_dv) = self.stop_force(sw.contact, x, v);
        let m = self.mass_kg;
        let mut j = SMatrix::<f64, N, N>::zeros();
        j[(X, V)] = 1.0;
        j[(V, X)] = dfs_dx / m;
        j[(V, V)] = (dfs_dv - fr.dforce_dv) / m;
        j[(V, P1)] = c.area_a_m2 * r1.dp_dpsi / m;
        j[(V, P2)] = -c.area_b_m2 * r2.dp_dpsi / m;
        j[(V, Z)] = -fr.dforce_dz / m;
        // Chamber rows: rate = E(p)/V·(q·g − V'), V' = V_x·v (±S, or 0 where the volume is
        // floored: the volume and its rate of change must agree, or a floored chamber would
        // see a piston flow into a volume that does not change).
        let rows = [
            (
                P1,
                &r1,
                &r2,
                fl.q1,
                fl.dq1_dp1,
                fl.dq1_dp2,
                fl.dq1_dx,
                v1,
                dv1,
                d2v1,
                c.wall_compliance_a_m3_pa,
            ),
            (
                P2,
                &r2,
                &r1,
                fl.q2,
                fl.dq2_dp2,
                fl.dq2_dp1,
                fl.dq2_dx,
                v2,
                dv2,
                d2v2,
                c.wall_compliance_b_m3_pa,
            ),
        ];
        for (row, own, other, q, dq_own, dq_other, dq_dx, vol, dvol, d2vol, wall) in rows {
            let (rate, e, de, den) = self.chamber_rate(own, q, vol, dvol * v, wall);
            if own.clamped && rate == 0.0 {
                continue;
            }
            // rate = E(p)·w/D, D = V + E(p)·K·s (s = dp/dψ, constant within a regime): the
            // volume enters through D alone, the pressure through E in the numerator and in D,
            // d(E/D)/dψ = E'·s·V/D².
            let w = q * own.g - dvol * v;
            let other_col = if row == P1 { P2 } else { P1 };
            j[(row, X)] = -e * dvol / (den * den) * w + e / den * (dq_dx * own.g - d2vol * v);
            j[(row, V)] = -e / den * dvol;
            // Without a wall D = V: the plain law's expression, to the bit.
            let de_term = if wall == 0.0 {
                de * own.dp_dpsi / vol * w
            } else {
                de * own.dp_dpsi * vol / (den * den) * w
            };
            j[(row, row)] = de_term + e / den * (dq_own * own.dp_dpsi * own.g + q * own.dg_dpsi);
            j[(row, other_col)] = e / den * own.g * dq_other * other.dp_dpsi;
        }
        j[(Z, V)] = fr.ddz_dv;
        j[(Z, Z)] = fr.ddz_dz;
        j
    }

    /// Friction force at a state, N.
    pub fn friction_force(&self, y: &State) -> f64 {
        self.friction.eval(y[V], y[Z]).1
    }

    /// The system to integrate over one spool phase, switches decided by the state.
    pub fn on(&self, phase: SpoolPhase) -> PhaseSystem<'_> {
        self.on_held(phase, Switches::AUTO)
    }

    /// The system to integrate over one spool phase with the switches held at `switches`.
    pub(crate) fn on_held(&self, phase: SpoolPhase, switches: Switches) -> PhaseSystem<'_> {
        PhaseSystem {
            actuator: self,
            phase,
            switches,
        }
    }
}

/// The actuator with the spool law of one phase and its switches held: an [`OdeSystem`]
/// smooth in time (and without jumps in the state while the switches are held).
#[derive(Debug, Clone, Copy)]
pub struct PhaseSystem<'a> {
    /// The actuator whose equations these are.
    pub actuator: &'a Actuator,
    /// The spool's motion in this phase.
    pub phase: SpoolPhase,
    /// The discrete state held fixed over the phase (end-stop contact).
    pub switches: Switches,
}

impl OdeSystem<N> for PhaseSystem<'_> {
    #[inline]
    fn rhs(&self, t: f64, y: &State) -> State {
        self.actuator
            .rhs_on(&self.switches, self.phase.position(t), y)
    }

    fn jacobian(&self, t: f64, y: &State) -> SMatrix<f64, N, N> {
        self.actuator
            .jacobian_on(&self.switches, self.phase.position(t), y)
    }

    /// `∂f/∂t = ∂f/∂x_v · dx_v/dt`: exact, and zero (no work) while the spool rests.
    fn time_derivative(&self, t: f64, y: &State) -> State {
        let rate = self.phase.velocity(t);
        if rate == 0.0 {
            return State::zeros();
        }
        self.actuator
            .rhs_dxv_on(&self.switches, self.phase.position(t), self.phase.side(), y)
            * rate
    }

    fn shifted_inverse(&self, jac: &SMatrix<f64, N, N>, c: f64) -> Option<SMatrix<f64, N, N>> {
        structured_inverse(jac, c)
            .or_else(|| crate::solver::dense_inverse(&(SMatrix::<f64, N, N>::identity() - jac * c)))
    }
}

/// Nonzeros the closed-form elimination allows (row, column).
const PATTERN: [(usize, usize); 13] = [
    (X, V),
    (V, V),
    (V, P1),
    (V, P2),
    (V, Z),
    (P1, X),
    (P1, V),
    (P1, P1),
    (P2, X),
    (P2, V),
    (P2, P2),
    (Z, V),
    (Z, Z),
];

/// True when every entry of `j` outside [`PATTERN`] is zero (a model extension that couples
/// more states falls back to the dense inverse automatically).
fn has_actuator_pattern(j: &SMatrix<f64, N, N>) -> bool {
    (0..N).all(|r| (0..N).all(|k| j[(r, k)] == 0.0 || PATTERN.contains(&(r, k))))
}

/// `(I − c·J)⁻¹` by closed-form elimination on the actuator's sparsity: x, p1, p2 and z depend
/// on v alone through their own rows (`x = b_x + c·v`, `p_i = α_i + β_i·v`, `z = α_z + β_z·v`),
/// which leaves one scalar equation for v. The diagonals `1 − c·J_ii` of the pressure and
/// bristle rows are ≥ 1 (those J_ii ≤ 0: outflow and bristle relaxation only dissipate), so
/// the only division that can fail is the final one; then the dense inverse is used.
fn structured_inverse(j: &SMatrix<f64, N, N>, c: f64) -> Option<SMatrix<f64, N, N>> {
    // The pattern this relies on (the rest of J is zero by construction in `jacobian_at`).
    let a = |r: usize, k: usize| -c * j[(r, k)];
    let d = |r: usize| 1.0 - c * j[(r, r)];
    let (d1, d2, d3, d4) = (d(V), d(P1), d(P2), d(Z));
    let (cx, a20, a21, a30, a31, a41) = (
        c * j[(X, V)],
        a(P1, X),
        a(P1, V),
        a(P2, X),
        a(P2, V),
        a(Z, V),
    );
    let (a12, a13, a14) = (a(V, P1), a(V, P2), a(V, Z));
    let (r2, r3, r4) = (1.0 / d2, 1.0 / d3, 1.0 / d4);
    let b2 = -(a20 * cx + a21) * r2;
    let b3 = -(a30 * cx + a31) * r3;
    let b4 = -a41 * r4;
    let den = d1 + a12 * b2 + a13 * b3 + a14 * b4;
    let scale = d1.abs() + (a12 * b2).abs() + (a13 * b3).abs() + (a14 * b4).abs();
    // Written as a negated `>` so that a NaN denominator also takes the fallback.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    let singular = !(den.abs() > 1e-10 * scale);
    if singular || !den.is_finite() || !has_actuator_pattern(j) {
        return None;
    }
    let rden = 1.0 / den;
    let mut inv = SMatrix::<f64, N, N>::zeros();
    for k in 0..N {
        // Solve for the unit right-hand side e_k.
        let e = |i: usize| if i == k { 1.0 } else { 0.0 };
        let bx = e(X);
        let al2 = (e(P1) - a20 * bx) * r2;
        let al3 = (e(P2) - a30 * bx) * r3;
        let al4 = e(Z) * r4;
        let v = (e(V) - a12 * al2 - a13 * al3 - a14 * al4) * rden;
        inv[(X, k)] = bx + cx * v;
        inv[(V, k)] = v;
        inv[(P1, k)] = al2 + b2 * v;
        inv[(P2, k)] = al3 + b3 * v;
        inv[(Z, k)] = al4 + b4 * v;
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_inverse_equals_the_dense_one() {
        let mut p = Problem::default();
        p.set_text("throttle_a", "10mm2").unwrap();
        let a = Actuator::of(&p);
        for (k, &(xv, v)) in [(3.2e-4, 0.8), (0.0, -0.02), (-2e-4, 1e-4), (3.2e-4, 0.0)]
            .iter()
            .enumerate()
        {
            let y = State::new(0.3 + 0.05 * k as f64, v, 3e6, -2e6 + 1e6 * k as f64, 4e-7);
            let j = a.jacobian_at(xv, &y);
            for &c in &[1e-9, 1e-6, 1e-4, 1e-2] {
                let s = structured_inverse(&j, c).expect("pattern holds");
                let d = crate::solver::dense_inverse(&(SMatrix::<f64, N, N>::identity() - j * c))
                    .unwrap();
                let err = (s - d).abs().max() / d.abs().max();
                assert!(err < 1e-9, "case {k}, c = {c}: relative difference {err}");
            }
        }
        // A coupling outside the pattern must fall back to the dense inverse.
        let mut j = a.jacobian_at(3.2e-4, &State::new(0.4, 0.5, 1e6, 1e6, 0.0));
        j[(P1, P2)] = 1.0;
        assert!(structured_inverse(&j, 1e-5).is_none());
    }
}
