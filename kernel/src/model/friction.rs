//! LuGre friction (paper eqs. 10–12, with the sum in the Stribeck curve as its references have
//! it — the paper's product is a typo, SPEC §1):
//!
//! ```text
//! g(v)  = Fc + (Fs − Fc)·exp(−|v/vs|^n)
//! dz/dt = v − σ0·|v|·z / g(v)
//! Fr    = σ0·z + σ1·dz/dt + σ2·v
//! ```
//!
//! Canudas de Wit et al., "A new model for control of systems with friction", IEEE TAC 40 (1995).
//! At steady sliding `dz/dt = 0`, so `Fr = g(v)·sign(v) + σ2·v`: the Stribeck curve plus viscous
//! friction. `n ≥ 1` keeps `g` differentiable at `v = 0`.

/// LuGre parameters, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre {
    /// Coulomb friction force, N (> 0).
    pub coulomb_n: f64,
    /// Stiction (break-away) force, N.
    pub stiction_n: f64,
    /// Stribeck velocity, m/s.
    pub stribeck_velocity_m_s: f64,
    /// Stribeck exponent (≥ 1).
    pub stribeck_exponent: f64,
    /// Bristle stiffness σ0, N/m.
    pub sigma0: f64,
    /// Bristle damping σ1, N·s/m.
    pub sigma1: f64,
    /// Viscous friction σ2, N·s/m.
    pub sigma2: f64,
}

/// Friction state derivative, force and their partial derivatives at one `(v, z)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FrictionEval {
    /// dz/dt, m/s.
    pub dz: f64,
    /// Friction force Fr, N.
    pub force: f64,
    pub ddz_dv: f64,
    pub ddz_dz: f64,
    pub dforce_dv: f64,
    pub dforce_dz: f64,
}

impl LuGre {
    /// `(g(v), g'(v))`.
    #[inline]
    pub(crate) fn stribeck(&self, v: f64) -> (f64, f64) {
        let u = v.abs() / self.stribeck_velocity_m_s;
        let n = self.stribeck_exponent;
        let (un, dun_du) = if n == 1.0 {
            (u, 1.0)
        } else {
            (u.powf(n), n * u.powf(n - 1.0))
        };
        // Beyond 40 the Stribeck term is below 1e-17 of (Fs − Fc): skip the exponential (and
        // its slope, where u^(n−1) may have overflowed).
        if un >= 40.0 {
            return (self.coulomb_n, 0.0);
        }
        let e = (-un).exp();
        let dg = -(self.stiction_n - self.coulomb_n) * e * dun_du * v.signum()
            / self.stribeck_velocity_m_s;
        (
            self.coulomb_n + (self.stiction_n - self.coulomb_n) * e,
            if v == 0.0 { 0.0 } else { dg },
        )
    }

    /// `(dz/dt, Fr)`.
    #[inline]
    pub(crate) fn eval(&self, v: f64, z: f64) -> (f64, f64) {
        let (g, _) = self.stribeck(v);
        let dz = v - self.sigma0 * v.abs() * z / g;
        (dz, self.sigma0 * z + self.sigma1 * dz + self.sigma2 * v)
    }

    /// Values and partial derivatives.
    #[inline]
    pub(crate) fn eval_with_partials(&self, v: f64, z: f64) -> FrictionEval {
        let (g, dg) = self.stribeck(v);
        let a = v.abs();
        let sgn = if v > 0.0 {
            1.0
        } else if v < 0.0 {
            -1.0
        } else {
            0.0
        };
        let dz = v - self.sigma0 * a * z / g;
        let ddz_dz = -self.sigma0 * a / g;
        let ddz_dv = 1.0 - self.sigma0 * z * (sgn * g - a * dg) / (g * g);
        FrictionEval {
            dz,
            force: self.sigma0 * z + self.sigma1 * dz + self.sigma2 * v,
            ddz_dv,
            ddz_dz,
            dforce_dv: self.sigma1 * ddz_dv + self.sigma2,
            dforce_dz: self.sigma0 + self.sigma1 * ddz_dz,
        }
    }

    /// Steady sliding friction `g(v)·sign(v) + σ2·v` (dz/dt = 0).
    #[cfg(test)]
    pub(crate) fn steady_force(&self, v: f64) -> f64 {
        self.stribeck(v).0 * v.signum() + self.sigma2 * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn paper() -> LuGre {
        LuGre {
            coulomb_n: 60.0,
            stiction_n: 500.0,
            stribeck_velocity_m_s: 0.025,
            stribeck_exponent: 1.0,
            sigma0: 1e8,
            sigma1: 1000.0,
            sigma2: 1395.0,
        }
    }

    #[test]
    fn stribeck_curve_limits() {
        let f = paper();
        assert_relative_eq!(f.stribeck(0.0).0, 500.0);
        assert_relative_eq!(f.stribeck(10.0).0, 60.0, max_relative = 1e-12);
        assert_relative_eq!(
            f.stribeck(-0.025).0,
            60.0 + 440.0 / std::f64::consts::E,
            max_relative = 1e-12
        );
    }

    #[test]
    fn steady_sliding_has_no_bristle_motion() {
        let f = paper();
        let v = 0.3;
        let z = f.stribeck(v).0 / f.sigma0;
        let (dz, force) = f.eval(v, z);
        assert!(dz.abs() < 1e-12);
        assert_relative_eq!(force, f.steady_force(v), max_relative = 1e-12);
    }

    #[test]
    fn partials_match_finite_differences() {
        let mut f = paper();
        for &n in &[1.0, 2.0] {
            f.stribeck_exponent = n;
            for &(v, z) in &[(0.3, 4e-7), (-0.01, -2e-6), (0.02, 1e-6), (-1.2, 6e-7)] {
                let p = f.eval_with_partials(v, z);
                let (hv, hz) = (1e-7, 1e-13);
                let dv = |v| f.eval(v, z);
                let dzf = |z| f.eval(v, z);
                let fd_v = (
                    (dv(v + hv).0 - dv(v - hv).0) / (2.0 * hv),
                    (dv(v + hv).1 - dv(v - hv).1) / (2.0 * hv),
                );
                let fd_z = (
                    (dzf(z + hz).0 - dzf(z - hz).0) / (2.0 * hz),
                    (dzf(z + hz).1 - dzf(z - hz).1) / (2.0 * hz),
                );
                assert_relative_eq!(p.ddz_dv, fd_v.0, max_relative = 1e-5);
                assert_relative_eq!(p.dforce_dv, fd_v.1, max_relative = 1e-5);
                assert_relative_eq!(p.ddz_dz, fd_z.0, max_relative = 1e-5);
                assert_relative_eq!(p.dforce_dz, fd_z.1, max_relative = 1e-5);
            }
        }
    }
}
