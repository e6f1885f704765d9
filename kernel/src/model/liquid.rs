//! The liquid in a chamber: bulk modulus with entrained air, and cavitation.
//!
//! Each chamber carries one state ψ that covers both regimes. While ψ is above the cavitation
//! floor `p_f`, ψ is the pressure and obeys the paper's law `ψ' = E(p)/V·(q − V')`. Below the
//! floor the pressure is held at `p_f`:
//!
//! * `clamp` (what Hopsan does): `ψ' = 0` while the chamber would expand (`q − V' < 0`), so the
//!   pressure rises again as soon as the chamber is compressed — not mass conserving;
//! * `vapour` (mass conserving): the liquid is modelled with the density `ρ₀·e^{p/E}` that the
//!   paper's constant-E law implies, and `M = V·e^{ψ/E}` is the liquid content in every regime.
//!   Below the floor the liquid sits at `p_f` and the rest of the chamber is a void of volume
//!   `V_void = V·(1 − e^{(ψ − p_f)/E})`; conservation `dM/dt = q·e^{p/E}` gives
//!   `ψ' = E/V·(q·e^{(p_f − ψ)/E} − V')`, which equals the liquid law at `ψ = p_f`. The void
//!   must be refilled (ψ back to `p_f`) before the pressure rises.
//!
//! Under `clamp` the rate of a falling pressure jumps to 0 where it lands on the floor; the
//! simulation driver holds the side of the floor ([`Floor`]) fixed between events and restarts
//! the integrator where ψ crosses `p_f`. The `vapour` law is continuous there (only its slope
//! changes) and needs no event.
//!
//! Entrained air (isothermal-liquid formula as in Simscape, polytropic air): with absolute
//! pressure `P = p + p_atm`, `r = (p_atm/P)^{1/n}` and air fraction `α` at atmospheric pressure,
//!
//! ```text
//! E_eff(p) = E · (1 + α·r) / (1 + α·E·r/(n·P))
//! ```
//!
//! which is exactly `E` for `α = 0`. `P` is floored at 1 kPa absolute to keep `E_eff` finite.

/// Atmospheric pressure, Pa.
pub(crate) const ATMOSPHERIC_PA: f64 = 101_325.0;
/// Smallest absolute pressure used in the air law, Pa.
const MIN_ABSOLUTE_PA: f64 = 1e3;
/// Largest exponent `(p_f − ψ)/E` of the vapour flow weight: a liquid fraction of `e^-600`
/// (1e-261) is none, and `e^600` leaves room below `f64::MAX` for the products it enters.
const MAX_VOID_EXPONENT: f64 = 600.0;

/// What happens below the cavitation floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cavitation {
    /// The paper's ideal liquid: any pressure is allowed.
    None,
    /// Pressure held at the floor while the chamber expands (gauge, Pa).
    Clamp {
        /// The floor the pressures are clamped to (gauge), Pa.
        floor_pa: f64,
    },
    /// Mass-conserving vapour/air void at the floor (gauge, Pa).
    Vapour {
        /// The vapour pressure (gauge), Pa.
        floor_pa: f64,
    },
}

/// Which side of the `clamp` floor a chamber is taken to be on (other cavitation models
/// ignore it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Floor {
    /// Decided by the state: clamped at `ψ ≤ p_f`.
    #[default]
    Auto,
    /// Liquid: `p = ψ` wherever ψ is.
    Free,
    /// Held at the floor: `p = p_f`, rate clipped at 0 from below, wherever ψ is.
    Clamped,
}

/// Entrained air.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Air {
    /// Air volume fraction at atmospheric pressure.
    pub fraction: f64,
    /// Polytropic index n.
    pub polytropic_index: f64,
}

/// The liquid model of both chambers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Liquid {
    /// Bulk modulus of the pure liquid E, Pa.
    pub bulk_modulus_pa: f64,
    /// How the liquid behaves below the vapour pressure.
    pub cavitation: Cavitation,
    /// Entrained air (`None`: a constant bulk modulus).
    pub air: Option<Air>,
}

/// Pressure and the factors of the state law in the current regime.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Regime {
    /// Chamber pressure p, Pa.
    pub p: f64,
    /// dp/dψ (1 above the floor, 0 on it).
    pub dp_dpsi: f64,
    /// Flow weight g (`e^{(p_f − ψ)/E}` in a vapour void, else 1).
    pub g: f64,
    /// dg/dψ.
    pub dg_dpsi: f64,
    /// True when `clamp` holds the pressure at the floor (rate clipped at 0 from below).
    pub clamped: bool,
}

impl Liquid {
    /// The regime at state ψ.
    #[inline]
    #[cfg(test)]
    pub(crate) fn regime(&self, psi: f64) -> Regime {
        self.regime_on(Floor::Auto, psi)
    }

    /// The regime at state ψ on the given side of a `clamp` floor.
    #[inline]
    pub(crate) fn regime_on(&self, side: Floor, psi: f64) -> Regime {
        match self.cavitation {
            Cavitation::None => Regime {
                p: psi,
                dp_dpsi: 1.0,
                g: 1.0,
                dg_dpsi: 0.0,
                clamped: false,
            },
            Cavitation::Clamp { floor_pa }
                if side == Floor::Clamped || (side == Floor::Auto && psi <= floor_pa) =>
            {
                Regime {
                    p: floor_pa,
                    dp_dpsi: 0.0,
                    g: 1.0,
                    dg_dpsi: 0.0,
                    clamped: true,
                }
            }
            Cavitation::Vapour { floor_pa } if psi < floor_pa => {
                let e = self.modulus(floor_pa).0;
                let u = (floor_pa - psi) / e;
                // Beyond a liquid fraction of e^-MAX_VOID_EXPONENT the chamber holds no liquid
                // to speak of: saturate rather than overflow to inf.
                if u < MAX_VOID_EXPONENT {
                    let g = u.exp();
                    Regime {
                        p: floor_pa,
                        dp_dpsi: 0.0,
                        g,
                        dg_dpsi: -g / e,
                        clamped: false,
                    }
                } else {
                    Regime {
                        p: floor_pa,
                        dp_dpsi: 0.0,
                        g: MAX_VOID_EXPONENT.exp(),
                        dg_dpsi: 0.0,
                        clamped: false,
                    }
                }
            }
            _ => Regime {
                p: psi,
                dp_dpsi: 1.0,
                g: 1.0,
                dg_dpsi: 0.0,
                clamped: false,
            },
        }
    }

    /// Chamber pressure at state ψ, Pa.
    #[inline]
    pub(crate) fn pressure(&self, psi: f64) -> f64 {
        match self.cavitation {
            Cavitation::None => psi,
            Cavitation::Clamp { floor_pa } | Cavitation::Vapour { floor_pa } => psi.max(floor_pa),
        }
    }

    /// Void volume of a chamber of volume `v` at state ψ (vapour model only), m³.
    pub fn void_volume(&self, psi: f64, v: f64) -> f64 {
        match self.cavitation {
            Cavitation::Vapour { floor_pa } if psi < floor_pa => {
                -v * ((psi - floor_pa) / self.modulus(floor_pa).0).exp_m1()
            }
            _ => 0.0,
        }
    }

    /// `(E_eff(p), dE_eff/dp)`.
    #[inline]
    pub(crate) fn modulus(&self, p: f64) -> (f64, f64) {
        let e = self.bulk_modulus_pa;
        let Some(air) = self.air.filter(|a| a.fraction > 0.0) else {
            return (e, 0.0);
        };
        let (a, n) = (air.fraction, air.polytropic_index);
        let abs = p + ATMOSPHERIC_PA;
        let (pa, dpa) = if abs > MIN_ABSOLUTE_PA {
            (abs, 1.0)
        } else {
            (MIN_ABSOLUTE_PA, 0.0)
        };
        let r = (ATMOSPHERIC_PA / pa).powf(1.0 / n);
        let dr = -r / (n * pa) * dpa;
        let num = 1.0 + a * r;
        let den = 1.0 + a * e * r / (n * pa);
        let dnum = a * dr;
        let dden = a * e / n * (dr / pa - r / (pa * pa) * dpa);
        (e * num / den, e * (dnum * den - num * dden) / (den * den))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn liquid(cavitation: Cavitation, fraction: f64) -> Liquid {
        Liquid {
            bulk_modulus_pa: 1.74e9,
            cavitation,
            air: Some(Air {
                fraction,
                polytropic_index: 1.4,
            }),
        }
    }

    #[test]
    fn no_air_is_exactly_constant_modulus() {
        let l = liquid(Cavitation::None, 0.0);
        for &p in &[-5e6, 0.0, 1e7] {
            assert_eq!(l.modulus(p), (1.74e9, 0.0));
        }
    }

    #[test]
    fn air_softens_at_low_pressure_and_vanishes_at_high() {
        let l = liquid(Cavitation::None, 0.005);
        let (e0, _) = l.modulus(0.0);
        let (e20, _) = l.modulus(20e6);
        assert!(e0 < 0.1 * 1.74e9, "{e0}");
        assert!(e20 > 0.95 * 1.74e9 && e20 < 1.74e9, "{e20}");
        for &p in &[-5e4f64, 1e5, 2e6, 1.5e7] {
            let h = 1e-3 * (p.abs() + 1e4);
            let fd = (l.modulus(p + h).0 - l.modulus(p - h).0) / (2.0 * h);
            assert_relative_eq!(l.modulus(p).1, fd, max_relative = 1e-5);
        }
    }

    #[test]
    fn regimes_are_continuous_at_the_floor() {
        let l = liquid(Cavitation::Vapour { floor_pa: -1e5 }, 0.0);
        let above = l.regime(-1e5 + 1e-6);
        let below = l.regime(-1e5 - 1e-6);
        assert_relative_eq!(above.p, below.p, epsilon = 1e-5);
        assert_relative_eq!(below.g, 1.0, epsilon = 1e-12);
        assert_eq!(l.pressure(-3e6), -1e5);
        // void of 1 MPa "below" the floor: V (1 - e^{-1e6/E})
        assert_relative_eq!(
            l.void_volume(-1.1e6, 1e-3),
            1e-3 * (1.0 - (-1e6f64 / 1.74e9).exp()),
            max_relative = 1e-12
        );
    }
}
