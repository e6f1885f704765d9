//! Stopping a computation from outside, one task at a time: a door that starts a computation
//! it may have to abandon (a Python call on Ctrl-C, a server request whose client has gone)
//! makes a [`Stop`], runs the computation [`within`] it, and calls [`Stop::request`] when the
//! work is no longer wanted. Every simulation of the library checks [`requested`] when it starts
//! and at every step of its integrator, and fails at once with `SimError::Interrupted`; a sweep
//! stops scheduling points. The door then discards the partial result.
//!
//! The stop is the task's, not the process's: it is carried by the threads that run the task
//! (the caller's thread inside [`within`], and the threads of a pool made for the task, which
//! [`adopt`] it when they start), so that two requests of one server, or two Python threads,
//! stop independently. Work handed to a pool that does not carry the stop (rayon's global pool)
//! is not stopped by it; a door that can stop a parallel computation runs it on its own pool.
//! The check is a thread-local read and one relaxed atomic load. Nothing here installs a signal
//! handler; the doors decide what an interrupt is.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The stop of one task: cloned into every thread that runs it.
#[derive(Debug, Clone, Default)]
pub struct Stop(Arc<AtomicBool>);

impl Stop {
    /// A stop not yet asked for.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask the task to stop.
    pub fn request(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether a stop was asked for.
    pub(crate) fn is_requested(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

thread_local! {
    /// The stop of the task this thread runs, if any.
    static CURRENT: RefCell<Option<Stop>> = const { RefCell::new(None) };
}

/// Run `f` on this thread as part of the task `stop` belongs to (the previous one restored after,
/// also on a panic).
pub fn within<T>(stop: &Stop, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Stop>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            CURRENT.with(|c| *c.borrow_mut() = previous);
        }
    }
    let previous = CURRENT.with(|c| c.borrow_mut().replace(stop.clone()));
    let _restore = Restore(previous);
    f()
}

/// Make `stop` this thread's for the rest of its life (a thread of a pool made for one task:
/// its start handler).
pub fn adopt(stop: Stop) {
    CURRENT.with(|c| *c.borrow_mut() = Some(stop));
}

/// Whether the task this thread runs was asked to stop (never, outside a task).
pub fn requested() -> bool {
    CURRENT.with(|c| c.borrow().as_ref().is_some_and(Stop::is_requested))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_reaches_its_own_task_only() {
        let (a, b) = (Stop::new(), Stop::new());
        assert!(!requested());
        a.request();
        within(&a, || {
            assert!(requested());
            // A task inside another: its own stop counts, then the outer one again.
            within(&b, || assert!(!requested()));
            assert!(requested());
        });
        assert!(!requested());
        // Another thread running task b is not stopped by a.
        let b2 = b.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        let other = std::thread::spawn(move || {
            adopt(b2);
            tx.send(requested()).unwrap();
            while !requested() {
                std::thread::yield_now();
            }
        });
        assert!(!rx.recv().unwrap(), "stopped before its request");
        b.request();
        other.join().unwrap();
        // A panic inside restores the previous task.
        let r = std::panic::catch_unwind(|| within(&a, || panic!("inside")));
        assert!(r.is_err());
        assert!(!requested());
    }
}
