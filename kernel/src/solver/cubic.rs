//! Scalar cubic polynomials over one step: the per-component dense output.
//!
//! `p(t) = c0 + c1·s + c2·s² + c3·s³` with `s = (t − t0)/(t1 − t0) ∈ [0, 1]`. Built from the
//! Hermite data of a step, it gives exact extrema (roots of the quadratic `p'`) and level
//! crossings (bracketed by the extrema, then refined by bisection to machine precision), so
//! metrics such as peak pressure or the last instant `|v| > v_stop` are taken from the dense
//! output between step points, not only at them.

/// A cubic over `[t0, t1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cubic {
    t0: f64,
    h: f64,
    c: [f64; 4],
}

impl Cubic {
    /// Hermite cubic through `(t0, y0)` and `(t1, y1)` with slopes `d0`, `d1` (per unit time).
    pub(crate) fn hermite(t0: f64, t1: f64, y0: f64, y1: f64, d0: f64, d1: f64) -> Self {
        let h = t1 - t0;
        let (m0, m1) = (d0 * h, d1 * h);
        Self {
            t0,
            h,
            c: [
                y0,
                m0,
                3.0 * (y1 - y0) - 2.0 * m0 - m1,
                2.0 * (y0 - y1) + m0 + m1,
            ],
        }
    }

    /// Start of the interval.
    pub(crate) fn t0(&self) -> f64 {
        self.t0
    }

    /// End of the interval.
    pub(crate) fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    fn at_s(&self, s: f64) -> f64 {
        let c = &self.c;
        ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    }

    fn s_of(&self, t: f64) -> f64 {
        if self.h > 0.0 {
            (t - self.t0) / self.h
        } else {
            0.0
        }
    }

    fn t_of(&self, s: f64) -> f64 {
        self.t0 + s * self.h
    }

    /// Value at time `t`.
    pub(crate) fn eval(&self, t: f64) -> f64 {
        self.at_s(self.s_of(t))
    }

    /// Interior stationary points (`0 < s < 1`), as normalised positions, ascending.
    fn stationary_s(&self) -> ([f64; 2], usize) {
        // p'(s) = c1 + 2 c2 s + 3 c3 s²
        let (a, b, c) = (3.0 * self.c[3], 2.0 * self.c[2], self.c[1]);
        let mut out = [0.0; 2];
        let mut n = 0;
        let mut push = |s: f64| {
            if s > 0.0 && s < 1.0 && s.is_finite() {
                out[n] = s;
                n += 1;
            }
        };
        let scale = a.abs().max(b.abs()).max(c.abs());
        if scale == 0.0 {
            return (out, 0);
        }
        if a.abs() <= 1e-14 * scale {
            if b != 0.0 {
                push(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                // Numerically stable quadratic roots.
                let q = -0.5 * (b + b.signum() * disc.sqrt());
                let (r1, r2) = if q != 0.0 { (q / a, c / q) } else { (0.0, 0.0) };
                let (lo, hi) = if r1 <= r2 { (r1, r2) } else { (r2, r1) };
                push(lo);
                if hi != lo {
                    push(hi);
                }
            }
        }
        (out, n)
    }

    /// Breakpoints where `p` is monotone in between: 0, interior extrema, 1.
    fn monotone_pieces(&self) -> ([f64; 4], usize) {
        let (st, n) = self.stationary_s();
        let mut pts = [0.0; 4];
        pts[0] = 0.0;
        pts[1..1 + n].copy_from_slice(&st[..n]);
        pts[1 + n] = 1.0;
        (pts, n + 2)
    }

    /// Largest value over the interval and the time it occurs.
    pub(crate) fn max(&self) -> (f64, f64) {
        self.extreme(|a, b| a > b)
    }

    /// Smallest value over the interval and the time it occurs.
    pub(crate) fn min(&self) -> (f64, f64) {
        self.extreme(|a, b| a < b)
    }

    fn extreme(&self, better: impl Fn(f64, f64) -> bool) -> (f64, f64) {
        let (pts, n) = self.monotone_pieces();
        let mut best = (self.at_s(0.0), self.t0);
        for &s in &pts[1..n] {
            let v = self.at_s(s);
            if better(v, best.0) {
                best = (v, self.t_of(s));
            }
        }
        best
    }

    /// Interior extrema `(time, value)` in time order (at most two): the stationary points of
    /// `p` strictly inside the interval.
    pub(crate) fn extrema(&self) -> ([(f64, f64); 2], usize) {
        let (st, n) = self.stationary_s();
        let mut out = [(0.0, 0.0); 2];
        for k in 0..n {
            out[k] = (self.t_of(st[k]), self.at_s(st[k]));
        }
        (out, n)
    }

    /// All times in `[t0, t1]` where `p(t) = level`, ascending (at most three).
    pub fn crossings(&self, level: f64) -> ([f64; 3], usize) {
        let (pts, n) = self.monotone_pieces();
        let mut out = [0.0; 3];
        let mut m = 0;
        for k in 0..n - 1 {
            let (sa, sb) = (pts[k], pts[k + 1]);
            let (fa, fb) = (self.at_s(sa) - level, self.at_s(sb) - level);
            if fa == 0.0 && k > 0 {
                continue; // counted as the end of the previous piece
            }
            if (fa <= 0.0 && fb >= 0.0 || fa >= 0.0 && fb <= 0.0) && !(fa == 0.0 && fb == 0.0) {
                let s = self.bisect(sa, sb, fa, level);
                if m < 3 {
                    out[m] = self.t_of(s);
                    m += 1;
                }
            }
        }
        (out, m)
    }

    /// The first time in `[t0, t1]` where `p` passes `level` upwards (`rising`) or downwards:
    /// on the first monotone piece that starts on the near side of the level, or on it, and
    /// ends strictly beyond. A start on the level that moves away to the near side is no
    /// crossing (an event located at a step's end is not found again at the next one's start).
    pub(crate) fn first_crossing(&self, level: f64, rising: bool) -> Option<f64> {
        let (pts, n) = self.monotone_pieces();
        let sign = if rising { 1.0 } else { -1.0 };
        for k in 0..n - 1 {
            let (sa, sb) = (pts[k], pts[k + 1]);
            let (fa, fb) = (self.at_s(sa) - level, self.at_s(sb) - level);
            if fa * sign <= 0.0 && fb * sign > 0.0 {
                return Some(self.t_of(self.bisect(sa, sb, fa, level)));
            }
        }
        None
    }

    /// Root of `p − level` on a monotone piece `[sa, sb]` where it changes sign.
    fn bisect(&self, mut sa: f64, mut sb: f64, fa: f64, level: f64) -> f64 {
        if fa == 0.0 {
            return sa;
        }
        let rising = fa < 0.0;
        for _ in 0..60 {
            let sm = 0.5 * (sa + sb);
            if sm <= sa || sm >= sb {
                break;
            }
            let below = self.at_s(sm) - level < 0.0;
            if below == rising {
                sa = sm;
            } else {
                sb = sm;
            }
        }
        0.5 * (sa + sb)
    }

    /// `(min, max)` over the sub-interval `[a, b]` (clipped to the step).
    pub(crate) fn range_within(&self, a: f64, b: f64) -> (f64, f64) {
        let (sa, sb) = (self.s_of(a).clamp(0.0, 1.0), self.s_of(b).clamp(0.0, 1.0));
        let (va, vb) = (self.at_s(sa), self.at_s(sb));
        let (mut lo, mut hi) = (va.min(vb), va.max(vb));
        let (st, n) = self.stationary_s();
        for &s in &st[..n] {
            if s > sa && s < sb {
                let v = self.at_s(s);
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// p(t) = (t-1)(t-2)(t-3) on [0, 4], written as its Hermite data.
    fn sample() -> Cubic {
        let p = |t: f64| (t - 1.0) * (t - 2.0) * (t - 3.0);
        let dp = |t: f64| 3.0 * t * t - 12.0 * t + 11.0;
        Cubic::hermite(0.0, 4.0, p(0.0), p(4.0), dp(0.0), dp(4.0))
    }

    #[test]
    fn hermite_reproduces_a_cubic() {
        let c = sample();
        for &t in &[0.0, 0.5, 1.7, 3.3, 4.0] {
            let exact = (t - 1.0) * (t - 2.0) * (t - 3.0);
            assert_relative_eq!(c.eval(t), exact, epsilon = 1e-12);
        }
    }

    #[test]
    fn crossings_find_all_three_roots() {
        let (r, n) = sample().crossings(0.0);
        assert_eq!(n, 3);
        for (k, want) in [1.0, 2.0, 3.0].iter().enumerate() {
            assert_relative_eq!(r[k], *want, epsilon = 1e-12);
        }
    }

    #[test]
    fn extrema_are_exact() {
        let c = sample();
        // max on [0,4] is p(4) = 6, min is p(0) = -6; interior local max at 2 - 1/sqrt(3)
        assert_relative_eq!(c.max().0, 6.0, epsilon = 1e-12);
        assert_relative_eq!(c.min().0, -6.0, epsilon = 1e-12);
    }

    #[test]
    fn interior_extrema_with_times() {
        // p' = 3t² − 12t + 11 = 0 at t = 2 ∓ 1/√3: a maximum then a minimum.
        let (e, n) = sample().extrema();
        assert_eq!(n, 2);
        let r = 1.0 / 3f64.sqrt();
        let p = |t: f64| (t - 1.0) * (t - 2.0) * (t - 3.0);
        for (k, t) in [2.0 - r, 2.0 + r].into_iter().enumerate() {
            assert_relative_eq!(e[k].0, t, epsilon = 1e-12);
            assert_relative_eq!(e[k].1, p(t), epsilon = 1e-12);
        }
        assert!(e[0].1 > 0.0 && e[1].1 < 0.0);
    }
}
