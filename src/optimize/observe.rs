//! Progress and the evaluation trace as argmin observers: [`Forward`] observes each phase's
//! [`SearchState`] after every iteration and forwards the iteration's simulations
//! ([`Observer::finished`], numbered) and the phase's progress ([`Observer::progress`]) to the
//! crate's one progress trait, [`crate::progress::Observer`], which the command line draws.
//!
//! argmin keeps its observers for the life of the executor (`'static`), while the optimizer's
//! caller lends its observer for the call; so [`Forward`] sends the events down a channel and a
//! scoped thread ([`forwarding`]) hands them, in order, to the caller's observer as they come.

use super::state::SearchState;
use super::Evaluation;
use crate::progress::{Observer, Phase};
use argmin::core::observers::Observe;
use argmin::core::{Error, KV};
use std::sync::mpsc::{channel, Sender};

/// What an observer is told.
enum Event {
    Progress(Phase, usize),
    /// Boxed: an evaluation is large, and most events are progress.
    Finished(usize, Box<Evaluation>),
}

/// The argmin observer of one phase.
#[derive(Clone)]
pub(super) struct Forward {
    tx: Sender<Event>,
    phase: Phase,
}

impl Forward {
    /// The same channel, for another phase.
    pub(crate) fn phase(&self, phase: Phase) -> Self {
        Self {
            tx: self.tx.clone(),
            phase,
        }
    }

    /// Tell the caller's observer directly (outside a solver's iterations).
    pub(crate) fn progress(&self, done: usize) {
        // A receiver that has gone away (the caller's observer panicked) leaves nothing to tell:
        // the optimisation still stands.
        let _ = self.tx.send(Event::Progress(self.phase, done));
    }
}

impl Forward {
    /// Tell the caller's observer of simulations made outside a solver's iterations (numbered,
    /// as [`super::evaluator::Batch::fresh`] holds them).
    pub(crate) fn finished(&self, fresh: &[(usize, Evaluation)]) {
        for (n, e) in fresh {
            let _ = self.tx.send(Event::Finished(*n, Box::new(e.clone())));
        }
    }
}

impl Observe<SearchState> for Forward {
    fn observe_iter(&mut self, state: &SearchState, _kv: &KV) -> Result<(), Error> {
        self.finished(&state.trace);
        self.progress(state.simulations);
        Ok(())
    }
}

/// Run `f` with a [`Forward`] (in `phase`) whose events reach `observer` as they are sent.
pub(super) fn forwarding<O, R>(observer: &mut O, phase: Phase, f: impl FnOnce(Forward) -> R) -> R
where
    O: Observer<Evaluation> + Send,
{
    let (tx, rx) = channel();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            for event in rx {
                match event {
                    Event::Progress(phase, done) => observer.progress(phase, done, None),
                    Event::Finished(n, e) => observer.finished(n, &e),
                }
            }
        });
        // `f` owns the only sender: when it returns, the channel closes and the thread ends.
        f(Forward { tx, phase })
    })
}
