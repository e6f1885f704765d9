//! The asymmetric single-rod cylinder: chamber volumes and the pressure build-up law
//! (paper eqs. 5–8; SPEC §1).
//!
//! ```text
//! V1 = V1_dead + S1·x,            dp1/dt = E/V1 · (q1 − S1·v)
//! V2 = V2_dead + S2·(L − x),      dp2/dt = E/V2 · (q2 + S2·v)
//! ```
//!
//! `q1`, `q2` are net flows into the chambers. Volumes are floored at [`MIN_VOLUME_M3`] so the
//! right-hand side stays finite where the rod presses into an end stop (or a trial stage
//! overshoots an end) with no dead volume. The floor is smooth: with `V` the geometric volume
//! and `m` the floor,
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

/// Smallest chamber volume used in the pressure law, m³ (1 mm³).
pub const MIN_VOLUME_M3: f64 = 1e-9;

/// Cylinder geometry, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Cap-end piston area S1, m².
    pub area_a_m2: f64,
    /// Rod-end annulus area S2, m².
    pub area_b_m2: f64,
    /// Stroke L, m.
    pub stroke_m: f64,
    /// Dead volume of chamber 1 at x = 0, m³.
    pub dead_volume_a_m3: f64,
    /// Dead volume of chamber 2 at x = L, m³.
    pub dead_volume_b_m3: f64,
}

/// `(V_eff, dV_eff/dV, d²V_eff/dV²)` of the smooth floor.
#[inline]
fn floored(v: f64) -> (f64, f64, f64) {
    const M: f64 = MIN_VOLUME_M3;
    if v >= 2.0 * M {
        (v, 1.0, 0.0)
    } else if v > 0.0 {
        (M + v * v / (4.0 * M), v / (2.0 * M), 1.0 / (2.0 * M))
    } else {
        (M, 0.0, 0.0)
    }
}

impl Cylinder {
    /// `(V1, dV1/dx, d²V1/dx²)` with the floor applied (the curvature is non-zero only on the
    /// floor's bend, where the Jacobian needs it).
    #[inline]
    pub fn volume_a(&self, x: f64) -> (f64, f64, f64) {
        let a = self.area_a_m2;
        let (v, dv, d2v) = floored(self.dead_volume_a_m3 + a * x);
        (v, dv * a, d2v * a * a)
    }

    /// `(V2, dV2/dx, d²V2/dx²)` with the floor applied.
    #[inline]
    pub fn volume_b(&self, x: f64) -> (f64, f64, f64) {
        let a = self.area_b_m2;
        let (v, dv, d2v) = floored(self.dead_volume_b_m3 + a * (self.stroke_m - x));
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
        };
        assert_eq!(c.volume_a(0.25), (2.5e-4, 1e-3, 0.0));
        assert_eq!(c.volume_b(0.25), (1.25e-4, -5e-4, 0.0));
        assert_eq!(c.volume_a(-1e-3), (MIN_VOLUME_M3, 0.0, 0.0));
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
