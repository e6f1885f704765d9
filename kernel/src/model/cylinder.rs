//! The asymmetric single-rod cylinder with its lines: chamber volumes and the pressure build-up
//! law (paper eqs. 5–8; SPEC §1).
//!
//! ```text
//! V1 = V1_0 + S1·x,            dp1/dt = E/(V1 + E·K_A) · (q1 − S1·v)
//! V2 = V2_0 + S2·(L − x),       dp2/dt = E/(V2 + E·K_B) · (q2 + S2·v)
//! ```
//!
//! `q1`, `q2` are net flows into the chambers; `V1_0`, `V2_0` the chambers' dead volumes with
//! their lines' oil `V_A`, `V_B` (`Problem::line_volume_a`). The line from the valve to a chamber (hose or
//! pipe, length `l`, inner diameter `d`) holds `V_l = π·d²/4·l` of oil at the chamber's pressure
//! (its pressure drop is the valve's: a lumped line) and, with an effective bulk modulus `E_l`
//! for the oil in it (a hose's wall is far softer than the oil: 0.3–0.8 GPa for hoses, about
//! 0.9·E for steel pipe), the compliance `V_l/E_l`: the oil's `V_l/E` plus the wall's
//! `K = V_l·(1/E_l − 1/E)`. The chamber's capacitance is `V/E + K`, which is the law above; the
//! wall term counts only where the pressure changes with the state (not in a vapour void,
//! whose pressure is pinned at the floor). A wave crosses a line of length `l` in `l/c`,
//! `c = √(E_l/ρ)`: the lumped line holds while the round trip `2l/c` is short against the
//! pressure's rise time (`crate::metrics::Warning::LineWaves` says when it is not). Volumes are floored so the right-hand side stays
//! finite where the rod presses into an end stop (or a trial stage overshoots an end) with no
//! dead volume. The floor `m` of a chamber is `MIN_VOLUME_FRACTION` of its swept volume `S·L`,
//! at least `MIN_VOLUME_M3`: a numerical guard far below any real dead volume, but one the
//! integrator can resolve (the bend below is `2m/S` of stroke wide, which must not shrink below
//! the position tolerance of a long stroke, nor the fluid spring `E·S²/m` at the end stiffen
//! without bound on a large piston). The floor is smooth: with `V` the geometric volume,
//!
//! ```text
//! V_eff = V                  (V ≥ 2m)
//!       = m + V²/(4m)        (0 ≤ V < 2m)
//!       = m                  (V < 0)
//! ```
//!
//! continuous with a continuous slope, and the piston flow of the pressure law is
//! `V_eff' = dV_eff/dx·v`, so the chamber's volume and its rate of change agree everywhere and
//! the rate has no jump where the floor begins.

/// Smallest chamber volume floor, m³ (1 mm³).
pub(crate) const MIN_VOLUME_M3: f64 = 1e-9;
/// The volume floor of a chamber as a fraction of its swept volume `S·L` (1 ppm).
pub(crate) const MIN_VOLUME_FRACTION: f64 = 1e-6;

/// Cylinder geometry, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Cap-end piston area S1, m².
    pub area_a_m2: f64,
    /// Rod-end annulus area S2, m².
    pub area_b_m2: f64,
    /// Stroke L, m.
    pub stroke_m: f64,
    /// Volume of chamber 1 at x = 0: its dead volume and the oil of line A (valve to chamber
    /// 1), m³.
    pub dead_volume_a_m3: f64,
    /// Volume of chamber 2 at x = L: its dead volume and the oil of line B, m³.
    pub dead_volume_b_m3: f64,
    /// Wall compliance of line A, `V_l·(1/E_l − 1/E)`, m³/Pa.
    pub wall_compliance_a_m3_pa: f64,
    /// Wall compliance of line B, m³/Pa.
    pub wall_compliance_b_m3_pa: f64,
}

/// `(V_eff, dV_eff/dV, d²V_eff/dV²)` of the smooth floor `m`.
#[inline]
fn floored(v: f64, m: f64) -> (f64, f64, f64) {
    if v >= 2.0 * m {
        (v, 1.0, 0.0)
    } else if v > 0.0 {
        (m + v * v / (4.0 * m), v / (2.0 * m), 1.0 / (2.0 * m))
    } else {
        (m, 0.0, 0.0)
    }
}

impl Cylinder {
    /// The volume floor of a chamber of area `area`, m³.
    #[inline]
    pub fn min_volume(&self, area: f64) -> f64 {
        (MIN_VOLUME_FRACTION * area * self.stroke_m).max(MIN_VOLUME_M3)
    }

    /// `(V1, dV1/dx, d²V1/dx²)` with the floor applied (the curvature is non-zero only on the
    /// floor's bend, where the Jacobian needs it).
    #[inline]
    pub fn volume_a(&self, x: f64) -> (f64, f64, f64) {
        let a = self.area_a_m2;
        let (v, dv, d2v) = floored(self.dead_volume_a_m3 + a * x, self.min_volume(a));
        (v, dv * a, d2v * a * a)
    }

    /// `(V2, dV2/dx, d²V2/dx²)` with the floor applied.
    #[inline]
    pub fn volume_b(&self, x: f64) -> (f64, f64, f64) {
        let a = self.area_b_m2;
        let (v, dv, d2v) = floored(
            self.dead_volume_b_m3 + a * (self.stroke_m - x),
            self.min_volume(a),
        );
        (v, -dv * a, d2v * a * a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_volume_floor_is_smooth_and_exact_away_from_it() {
        let c = Cylinder {
            area_a_m2: 1e-3,
            area_b_m2: 5e-4,
            stroke_m: 0.5,
            dead_volume_a_m3: 0.0,
            dead_volume_b_m3: 0.0,
            wall_compliance_a_m3_pa: 0.0,
            wall_compliance_b_m3_pa: 0.0,
        };
        assert_eq!(c.volume_a(0.25), (2.5e-4, 1e-3, 0.0));
        assert_eq!(c.volume_b(0.25), (1.25e-4, -5e-4, 0.0));
        assert_eq!(c.volume_a(-1e-3), (MIN_VOLUME_M3, 0.0, 0.0));
        // The floor is a ppm of the swept volume where that is more than 1 mm³.
        assert_eq!(c.min_volume(1e-3), MIN_VOLUME_M3);
        let big = Cylinder {
            area_a_m2: 1.5,
            stroke_m: 4.0,
            ..c
        };
        assert_eq!(big.min_volume(1.5), 6e-6);
        assert_eq!(big.volume_a(-1e-3), (6e-6, 0.0, 0.0));
        // Value and slope continuous at both joints (x = 0 and V = 2·floor), the slope
        // matching the difference quotient in between.
        for x0 in [0.0, 2.0 * MIN_VOLUME_M3 / 1e-3] {
            let h = 1e-12 * MIN_VOLUME_M3 / 1e-3;
            let (a, b) = (c.volume_a(x0 - h), c.volume_a(x0 + h));
            assert!((a.0 - b.0).abs() < 1e-9 * MIN_VOLUME_M3, "{a:?} {b:?}");
            assert!((a.1 - b.1).abs() < 1e-9 * 1e-3, "{a:?} {b:?}");
        }
        let x = 0.7 * MIN_VOLUME_M3 / 1e-3;
        let h = 1e-4 * x;
        let fd = (c.volume_a(x + h).0 - c.volume_a(x - h).0) / (2.0 * h);
        assert!((c.volume_a(x).1 - fd).abs() < 1e-9 * 1e-3);
        // The curvature likewise, for both chambers.
        let fd2 = (c.volume_a(x + h).1 - c.volume_a(x - h).1) / (2.0 * h);
        assert!((c.volume_a(x).2 - fd2).abs() < 1e-6 * fd2.abs(), "{fd2}");
        let xb = 0.5 - 0.7 * MIN_VOLUME_M3 / 5e-4;
        let fd2 = (c.volume_b(xb + h).1 - c.volume_b(xb - h).1) / (2.0 * h);
        assert!((c.volume_b(xb).2 - fd2).abs() < 1e-6 * fd2.abs(), "{fd2}");
    }
}
