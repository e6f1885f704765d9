//! End stops and end cushions.
//!
//! Contact at the stroke ends is a spring–damper acting only in compression (so it cannot pull
//! the rod back: no sticking, no chattering from tensile damper force):
//!
//! ```text
//! δ = −x (x < 0)  or  x − L (x > L),   F_stop = ∓ max(0, k·δ + c·δ')
//! ```
//!
//! The damper term makes the force jump from 0 to `c·|δ'|` at the instant of contact; the
//! simulation driver therefore holds the contact state ([`Contact`]) fixed between events and
//! restarts the integrator where `x` crosses 0 or `L`, as at a command edge.
//!
//! A cushion throttles the outlet of the chamber being emptied over the last `ℓ` of the stroke:
//! its orifice (area `A_c`, gain `k_c`) is in series with the valve path, weighted smoothly as
//! `1/k² = 1/k_v² + 1/k_t² + w(d)/k_c²` with `w = (1 − d/ℓ)²` for the distance to the end
//! `d < ℓ`, else 0 (continuous with continuous slope at `d = ℓ`).

/// Contact parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStops {
    /// Contact stiffness, N/m.
    pub stiffness_n_m: f64,
    /// Contact damping, N·s/m.
    pub damping_n_s_m: f64,
}

/// Which stop the rod is taken to touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Contact {
    /// Decided by the position: `x < 0` the retracted stop, `x > L` the extended one.
    #[default]
    Auto,
    /// Neither, wherever `x` is.
    Free,
    /// The stop at `x = 0`, wherever `x` is (the spring–damper law extended across `x = 0`).
    Retracted,
    /// The stop at `x = L`, likewise.
    Extended,
}

impl Contact {
    /// The contact a rod at `(x, v)` is in: by position, and at an end exactly by the direction
    /// it moves.
    pub(crate) fn of(x: f64, v: f64, stroke: f64) -> Self {
        if x < 0.0 || (x == 0.0 && v < 0.0) {
            Self::Retracted
        } else if x > stroke || (x == stroke && v > 0.0) {
            Self::Extended
        } else {
            Self::Free
        }
    }
}

impl EndStops {
    /// `(force on the rod, dF/dx, dF/dv)` at position `x` of a stroke `stroke`, position
    /// deciding the contact.
    #[inline]
    #[cfg(test)]
    pub(crate) fn force(&self, x: f64, v: f64, stroke: f64) -> (f64, f64, f64) {
        self.force_in(Contact::Auto, x, v, stroke)
    }

    /// The same with the contact given.
    #[inline]
    pub(crate) fn force_in(
        &self,
        contact: Contact,
        x: f64,
        v: f64,
        stroke: f64,
    ) -> (f64, f64, f64) {
        let (k, c) = (self.stiffness_n_m, self.damping_n_s_m);
        let contact = match contact {
            Contact::Auto if x < 0.0 => Contact::Retracted,
            Contact::Auto if x > stroke => Contact::Extended,
            Contact::Auto => Contact::Free,
            held => held,
        };
        match contact {
            Contact::Retracted => {
                let f = k * (-x) + c * (-v);
                if f > 0.0 {
                    return (f, -k, -c);
                }
            }
            Contact::Extended => {
                let f = k * (x - stroke) + c * v;
                if f > 0.0 {
                    return (-f, -k, -c);
                }
            }
            Contact::Free | Contact::Auto => {}
        }
        (0.0, 0.0, 0.0)
    }
}

/// End cushion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cushion {
    /// Length of the stroke's last part over which the cushion throttles the outlet, m.
    pub length_m: f64,
    /// Flow gain of the engaged cushion orifice `Cd·A_c·√(2/ρ)`.
    pub gain: f64,
}

impl Cushion {
    /// `(w/k_c², d(w/k_c²)/dd)` for distance `d` to the end.
    #[inline]
    pub(crate) fn inverse_square_gain(&self, d: f64) -> (f64, f64) {
        if d >= self.length_m {
            return (0.0, 0.0);
        }
        let d = d.max(0.0);
        let u = 1.0 - d / self.length_m;
        let ikc2 = 1.0 / (self.gain * self.gain);
        (u * u * ikc2, -2.0 * u / self.length_m * ikc2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops_push_only() {
        let s = EndStops {
            stiffness_n_m: 1e9,
            damping_n_s_m: 1e5,
        };
        assert_eq!(s.force(0.4, 1.0, 0.8), (0.0, 0.0, 0.0));
        let (f, _, _) = s.force(-1e-6, -0.1, 0.8);
        assert!((f - (1e3 + 1e4)).abs() < 1e-6);
        // leaving the stop fast: the damper would pull, the contact force is 0 instead
        assert_eq!(s.force(-1e-6, 1.0, 0.8).0, 0.0);
        assert!(s.force(0.8 + 1e-6, 0.1, 0.8).0 < 0.0);
    }

    #[test]
    fn cushion_weight_is_smooth() {
        let c = Cushion {
            length_m: 0.02,
            gain: 1e-7,
        };
        assert_eq!(c.inverse_square_gain(0.03), (0.0, 0.0));
        let (w0, _) = c.inverse_square_gain(0.0);
        assert!((w0 - 1e14).abs() < 1.0);
        let (w, dw) = c.inverse_square_gain(0.02 - 1e-9);
        assert!(w < 1e-6 * w0 && dw.abs() < 1e-4 * w0);
    }
}
