//! A searched (sub)space: free variables with bounds (a [`DesignSpace`]) and the fixed values of
//! every other variable. The search runs in the unit cube of the free variables; a point of it
//! maps to a design, and an evaluated design maps back when it lies in the subspace.
//!
//! With throttles free the search covers two subspaces: throttles present, over their box, and
//! absent (the space without them, its fixed design without throttles).

use super::{Design, DesignSpace, Var};

/// Free variables with bounds, and the values of the others.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Subspace {
    pub space: DesignSpace,
    /// A free variable's value here is never read: [`Self::design`] sets it, [`Self::coords`]
    /// ignores it.
    pub fixed: Design,
}

impl Subspace {
    /// The subspaces searched for the free variables `space` around the problem's own design
    /// `fixed`: the space itself and, when throttles are free along with another variable, the
    /// space without the free throttles (a throttle the user fixed stays).
    pub(crate) fn of(space: &DesignSpace, fixed: Design) -> Vec<Subspace> {
        let mut v = vec![Subspace {
            space: space.clone(),
            fixed,
        }];
        let no_throttles: Vec<_> = space
            .vars
            .iter()
            .copied()
            .filter(|x| !matches!(x.0, Var::ThrottleA | Var::ThrottleB))
            .collect();
        if no_throttles.len() < space.vars.len() && !no_throttles.is_empty() {
            v.push(Subspace {
                space: DesignSpace { vars: no_throttles },
                fixed: Design {
                    throttle_a_m2: fixed
                        .throttle_a_m2
                        .filter(|_| space.bounds(Var::ThrottleA).is_none()),
                    throttle_b_m2: fixed
                        .throttle_b_m2
                        .filter(|_| space.bounds(Var::ThrottleB).is_none()),
                    ..fixed
                },
            });
        }
        v
    }

    /// Number of free variables.
    pub(crate) fn dim(&self) -> usize {
        self.space.vars.len()
    }

    /// The design at a point of the unit cube.
    pub(crate) fn design(&self, u: &[f64]) -> Design {
        let mut d = self.fixed;
        for (&(var, _, _), x) in self.space.vars.iter().zip(self.space.decode(u)) {
            d.set(var, x);
        }
        d
    }

    /// Unit-cube coordinates of an evaluated design; `None` when the design lies outside the
    /// subspace: a fixed value differs, a free throttle is absent, or a free value is outside its
    /// bounds (the bisection's runs, at t_sp = 0, are not in a box whose response time starts
    /// above 0).
    pub(crate) fn coords(&self, d: &Design) -> Option<Vec<f64>> {
        let (mut probe, mut reference) = (*d, self.fixed);
        let mut x = Vec::with_capacity(self.dim());
        for &(var, lo, hi) in &self.space.vars {
            let v = d.get(var)?;
            // Decoding from the unit cube may round by an ulp or so.
            let tol = 1e-9 * (hi - lo);
            if !(lo - tol..=hi + tol).contains(&v) {
                return None;
            }
            x.push(v);
            // Free variables take part in the comparison with a common value.
            probe.set(var, 0.0);
            reference.set(var, 0.0);
        }
        (probe.key() == reference.key()).then(|| self.space.encode(&x))
    }
}
