//! The searched box ([`DesignSpace`]): the free design variables with their bounds, in SI, and
//! its one constructor from names ([`DesignSpace::from_names`]), shared by the command line
//! (`--free`, `--bounds`, the problem's `[optimize]` table) and the Python binding (`free=`,
//! `bounds=`). The constructor checks the names and the bounds against the parameter table
//! ([`crate::params`]) and says what is wrong in a typed [`DesignSpaceError`]; each front end
//! words it with its own flag or argument names.

use super::{Design, Var};
use crate::params::spec;
use crate::units::format_quantity;

/// The searched box: free variables with bounds, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    /// Each free variable with its lower and upper bound, SI.
    pub vars: Vec<(Var, f64, f64)>,
}

/// A throttle as every output states it, the one that was simulated: `none` when absent, else
/// its area; at the top of its search box (`box_top_m2`, when it was free) the area with what
/// that means: the answer was simulated with that throttle, so that is what to fit (a throttle
/// at the top of its box restricts little, but "none" is a different circuit that was not
/// simulated).
pub fn throttle_statement(area_m2: Option<f64>, box_top_m2: Option<f64>) -> String {
    match area_m2 {
        None => "none".into(),
        Some(a) => {
            let text = format_quantity(a, crate::units::Dim::Area);
            if box_top_m2.is_some_and(|hi| a >= hi * (1.0 - 1e-9)) {
                format!("{text} (the top of its search box, as simulated: fit it, not none)")
            } else {
                text
            }
        }
    }
}

/// [`throttle_statement`] for a table column: the area, marked `(box top)` at the top of its
/// search box.
pub fn throttle_brief(area_m2: Option<f64>, box_top_m2: Option<f64>) -> String {
    match area_m2 {
        None => "none".into(),
        Some(a) if box_top_m2.is_some_and(|hi| a >= hi * (1.0 - 1e-9)) => {
            format!("{} (box top)", format_quantity(a, crate::units::Dim::Area))
        }
        Some(a) => format_quantity(a, crate::units::Dim::Area),
    }
}

impl DesignSpace {
    /// The top of the search box of `var` (when it is free).
    pub(crate) fn box_top(&self, var: Var) -> Option<f64> {
        self.bounds(var).map(|b| b.1)
    }

    /// Bounds of `var` when it is free.
    pub fn bounds(&self, var: Var) -> Option<(f64, f64)> {
        self.vars.iter().find(|v| v.0 == var).map(|v| (v.1, v.2))
    }

    /// The opening range the baseline bisection searches: the free opening's bounds, else the
    /// default ones.
    pub fn opening_bounds(&self) -> (f64, f64) {
        self.bounds(Var::Opening)
            .unwrap_or(Var::Opening.default_bounds())
    }

    /// Map a point of the unit cube to SI values.
    pub fn decode(&self, u: &[f64]) -> Vec<f64> {
        self.vars
            .iter()
            .zip(u)
            .map(|(&(v, lo, hi), &t)| {
                let t = t.clamp(0.0, 1.0);
                if v.log_scale() {
                    (lo.ln() + t * (hi.ln() - lo.ln())).exp()
                } else {
                    lo + t * (hi - lo)
                }
            })
            .collect()
    }

    /// Map SI values into the unit cube.
    pub fn encode(&self, x: &[f64]) -> Vec<f64> {
        self.vars
            .iter()
            .zip(x)
            .map(|(&(v, lo, hi), &x)| {
                let t = if v.log_scale() {
                    (x.ln() - lo.ln()) / (hi.ln() - lo.ln())
                } else {
                    (x - lo) / (hi - lo)
                };
                if t.is_finite() {
                    t.clamp(0.0, 1.0)
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Why `DesignSpace::from_names` refuses. `E` is the error of reading one variable's bounds
/// (the caller's parsing of its text).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignSpaceError<E> {
    /// A free name that is not a design variable.
    #[error("{name}: not a design variable (choose from opening, response_time, throttle_a, throttle_b, relief_pressure)")]
    UnknownVar {
        /// The name given.
        name: String,
    },
    /// Bounds not increasing, outside the parameter's range, or (a throttle area) not above 0.
    #[error("{}={}..{}: the bounds must be increasing and within {}", var.name(), format_quantity(*lo, var.dim()), format_quantity(*hi, var.dim()), bounds_range(*var))]
    Bounds {
        /// The variable.
        var: Var,
        /// The lower bound given, SI.
        lo: f64,
        /// The upper bound given, SI.
        hi: f64,
    },
    /// Bounds asked for explicitly for a variable that is not free (`given`: it has a value).
    #[error("bounds of {}: not a free variable", var.name())]
    NotFree {
        /// The variable.
        var: Var,
        /// Whether it has a given value.
        given: bool,
    },
    /// No free variable: none named, or every one fixed by a given value (`given`).
    #[error("no free design variable")]
    NoFree {
        /// Whether every variable is fixed by a given value.
        given: bool,
    },
    /// The given value of a free variable (its start point) lies outside its box.
    #[error("{}: the given start {} is outside the search box {}..{}", var.name(), format_quantity(*start, var.dim()), format_quantity(*lo, var.dim()), format_quantity(*hi, var.dim()))]
    StartOutside {
        /// The variable.
        var: Var,
        /// Its given value, SI.
        start: f64,
        /// Lower end of its box, SI.
        lo: f64,
        /// Upper end of its box, SI.
        hi: f64,
    },
    /// Reading a variable's bounds failed.
    #[error("{0}")]
    Read(E),
}

/// The range a variable's bounds must lie in, as the error says it: the parameter's range, and
/// "(and above 0)" for a log-scaled variable.
fn bounds_range(var: Var) -> String {
    let s = spec(var.name()).expect("design variables are parameters");
    let above = if var.log_scale() {
        " (and above 0)"
    } else {
        ""
    };
    format!("{}{above}", s.bounds.describe(s.dim))
}

impl DesignSpace {
    /// The box of the free variables named in `free` (in order, a repeated name once; `None`:
    /// [`Var::DEFAULT_FREE`] but those in `given`), each with the bounds `bounds_of` reads for it
    /// (`None`: [`Var::default_bounds`]), checked against the parameter's range. `bounded` are
    /// the variables whose bounds were asked for explicitly: each must be free. `given` are the
    /// variables given a value in `own`: a free one's value is a start point, which must lie in
    /// its box; the start points are returned beside the box (`own`, or none).
    pub(crate) fn from_names<E>(
        free: Option<&[String]>,
        mut bounds_of: impl FnMut(Var) -> Result<Option<(f64, f64)>, E>,
        bounded: &[Var],
        given: &[Var],
        own: &Design,
    ) -> Result<(Self, Vec<Design>), DesignSpaceError<E>> {
        let names: Vec<String> = match free {
            Some(names) => names.to_vec(),
            None => Var::DEFAULT_FREE
                .iter()
                .filter(|v| !given.contains(v))
                .map(|v| v.name().to_string())
                .collect(),
        };
        let mut vars = Vec::new();
        for n in &names {
            let v = Var::from_name(n)
                .ok_or_else(|| DesignSpaceError::UnknownVar { name: n.clone() })?;
            if vars.iter().any(|(w, _, _)| *w == v) {
                continue;
            }
            let (lo, hi) = bounds_of(v)
                .map_err(DesignSpaceError::Read)?
                .unwrap_or(v.default_bounds());
            let spec = spec(v.name()).expect("design variables are parameters");
            if !(lo < hi && spec.bounds.contains(lo) && spec.bounds.contains(hi))
                || (v == Var::ResponseTime && lo < 0.0)
                || (v.log_scale() && lo <= 0.0)
            {
                return Err(DesignSpaceError::Bounds { var: v, lo, hi });
            }
            vars.push((v, lo, hi));
        }
        if let Some(&var) = bounded.iter().find(|v| !vars.iter().any(|w| w.0 == **v)) {
            return Err(DesignSpaceError::NotFree {
                var,
                given: given.contains(&var),
            });
        }
        if vars.is_empty() {
            return Err(DesignSpaceError::NoFree {
                given: !given.is_empty(),
            });
        }
        // A given value of a free variable is a start point, and must lie in its box.
        let mut starts = Vec::new();
        if given.iter().any(|v| vars.iter().any(|w| w.0 == *v)) {
            for &(v, lo, hi) in &vars {
                if let Some(x) = own.get(v).filter(|_| given.contains(&v)) {
                    if !(lo..=hi).contains(&x) {
                        return Err(DesignSpaceError::StartOutside {
                            var: v,
                            start: x,
                            lo,
                            hi,
                        });
                    }
                }
            }
            starts.push(*own);
        }
        Ok((Self { vars }, starts))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::Problem;

    type Space = Result<(DesignSpace, Vec<Design>), DesignSpaceError<String>>;

    fn build(free: Option<&[&str]>, bounds: &[(Var, f64, f64)], given: &[Var]) -> Space {
        let free: Option<Vec<String>> = free.map(|f| f.iter().map(|s| s.to_string()).collect());
        let bounds_of =
            |v: Var| Ok::<_, String>(bounds.iter().find(|b| b.0 == v).map(|b| (b.1, b.2)));
        let bounded: Vec<Var> = bounds.iter().map(|b| b.0).collect();
        let own = Design::of(&Problem::default());
        DesignSpace::from_names(free.as_deref(), bounds_of, &bounded, given, &own)
    }

    #[test]
    fn names_give_the_box_in_order_with_default_or_given_bounds() {
        let (space, starts) = build(None, &[], &[Var::Opening]).unwrap();
        let vars: Vec<Var> = space.vars.iter().map(|v| v.0).collect();
        assert_eq!(vars, [Var::ResponseTime, Var::ThrottleA, Var::ThrottleB]);
        assert!(starts.is_empty());
        let free = ["response_time", "opening", "response_time"];
        let (space, _) = build(Some(&free), &[(Var::Opening, 0.1e-3, 0.4e-3)], &[]).unwrap();
        assert_eq!(
            space.vars,
            [
                (Var::ResponseTime, 0.0, 0.050),
                (Var::Opening, 0.1e-3, 0.4e-3)
            ]
        );
        // A given value of a free variable is the start point.
        let (_, starts) = build(Some(&["opening"]), &[], &[Var::Opening]).unwrap();
        assert_eq!(starts, [Design::of(&Problem::default())]);
    }

    #[test]
    fn each_refusal_names_the_variable() {
        let e = build(Some(&["openin"]), &[], &[]).unwrap_err();
        assert_eq!(
            e,
            DesignSpaceError::UnknownVar {
                name: "openin".into()
            }
        );
        let e = build(Some(&["opening"]), &[(Var::Opening, 0.4e-3, 0.1e-3)], &[]).unwrap_err();
        assert!(matches!(
            e,
            DesignSpaceError::Bounds {
                var: Var::Opening,
                ..
            }
        ));
        assert!(
            e.to_string()
                .starts_with("opening=0.4 mm..0.1 mm: the bounds must"),
            "{e}"
        );
        let e = build(Some(&["opening"]), &[(Var::ThrottleA, 1e-6, 2e-6)], &[]).unwrap_err();
        let given = false;
        assert_eq!(
            e,
            DesignSpaceError::NotFree {
                var: Var::ThrottleA,
                given
            }
        );
        assert_eq!(
            build(Some(&[]), &[], &[]).unwrap_err(),
            DesignSpaceError::NoFree { given }
        );
        // The default opening (0.32 mm) outside a box that does not hold it.
        let e = build(
            Some(&["opening"]),
            &[(Var::Opening, 0.1e-3, 0.2e-3)],
            &[Var::Opening],
        );
        assert!(matches!(
            e,
            Err(DesignSpaceError::StartOutside {
                var: Var::Opening,
                ..
            })
        ));
        let failing = |_: Var| Err::<Option<(f64, f64)>, _>("unreadable".to_string());
        let own = Design::of(&Problem::default());
        let e = DesignSpace::from_names(None, failing, &[], &[], &own).unwrap_err();
        assert_eq!(e, DesignSpaceError::Read("unreadable".into()));
    }
}
