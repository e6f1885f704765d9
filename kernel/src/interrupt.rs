//! Stopping a long computation from outside: a door that sees an interrupt (Python's
//! `KeyboardInterrupt` on Ctrl-C, a server shutting down) calls [`request`], and every
//! computation of the library stops within one simulation: each run starts by checking
//! [`requested`] and fails at once with `SimError::Interrupted`, and a sweep stops scheduling
//! points. The door then discards the partial result and calls [`clear`].
//!
//! One flag for the process, not one per call: an interrupt is a process-wide event (a signal),
//! and the check costs one relaxed atomic load per simulation (a run takes ~0.4 ms). Nothing here
//! installs a signal handler; the doors decide what an interrupt is.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Ask every running computation to stop.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether a stop was asked for (and not cleared since).
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Let computations run again (after the interrupted one has returned).
pub fn clear() {
    REQUESTED.store(false, Ordering::Relaxed);
}
