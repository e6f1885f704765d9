//! The asymmetric single-rod cylinder: chamber volumes and the pressure build-up law
//! (paper eqs. 5–8; SPEC §1).
//!
//! ```text
//! V1 = V1_dead + S1·x,            dp1/dt = E/V1 · (q1 − S1·v)
//! V2 = V2_dead + S2·(L − x),      dp2/dt = E/V2 · (q2 + S2·v)
//! ```
//!
//! `q1`, `q2` are net flows into the chambers. Volumes are floored at [`MIN_VOLUME_M3`] so the
//! right-hand side stays finite if a trial Newton iterate overshoots an end with no dead volume;
//! a run that really reaches an end is stopped by the driver before that matters.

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

impl Cylinder {
    /// `(V1, dV1/dx)` with the floor applied (derivative 0 where floored).
    #[inline]
    pub fn volume_a(&self, x: f64) -> (f64, f64) {
        let v = self.dead_volume_a_m3 + self.area_a_m2 * x;
        if v > MIN_VOLUME_M3 {
            (v, self.area_a_m2)
        } else {
            (MIN_VOLUME_M3, 0.0)
        }
    }

    /// `(V2, dV2/dx)` with the floor applied.
    #[inline]
    pub fn volume_b(&self, x: f64) -> (f64, f64) {
        let v = self.dead_volume_b_m3 + self.area_b_m2 * (self.stroke_m - x);
        if v > MIN_VOLUME_M3 {
            (v, -self.area_b_m2)
        } else {
            (MIN_VOLUME_M3, 0.0)
        }
    }
}
