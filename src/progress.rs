//! Progress of a long computation (a sweep, an optimisation) for a front end to draw: one
//! observer trait, in the manner of argmin's observers. The library reports where it is and what
//! it finished; the binary draws it (an indicatif bar on stderr). Nothing here prints.

/// Where a long computation is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The points of a sweep ([`crate::study::run`]).
    Sweep,
    /// The optimizer's baseline bisection on the opening.
    Baseline,
    /// The optimizer's space-filling global phase.
    Global,
    /// The optimizer's local (trust-region) phase.
    Local,
}

impl Phase {
    /// Lower-case name, e.g. for a progress message.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sweep => "sweep",
            Self::Baseline => "baseline",
            Self::Global => "global",
            Self::Local => "local",
        }
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Observer of a long computation whose unit of work is a `T`: a sweep's row
/// ([`crate::study::Row`]), an optimizer's simulated design ([`crate::optimize::Evaluation`]).
pub trait Observer<T: ?Sized> {
    /// `done` units of work so far, in `phase`, of `total` when that is known.
    fn progress(&mut self, phase: Phase, done: usize, total: Option<usize>);

    /// Each finished unit of work, in the computation's order; `n` numbers them from 1 (the
    /// optimizer counts its baseline's simulations first, see `optimize::optimize`). Ignored unless implemented.
    fn finished(&mut self, _n: usize, _item: &T) {}
}

/// No observer.
impl<T: ?Sized> Observer<T> for () {
    fn progress(&mut self, _phase: Phase, _done: usize, _total: Option<usize>) {}
}
