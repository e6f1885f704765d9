//! How much work the server takes at once: a [`Limiter`] lets `workers` runs go at a time and
//! `queue` more wait for a turn; a request beyond that is refused at once (HTTP 503 with
//! `Retry-After`) instead of piling up. A [`Turn`] names the worker it runs on (0 ..
//! `workers`), and is given back only when dropped: the run holds it until it returns, whatever
//! became of the request that asked for it. The server has one limiter for the short runs
//! (simulate, envelope: one core each) and one for the long jobs (optimize, control: one at a
//! time, each using every core through the optimizer's own thread pool).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{OwnedSemaphorePermit, Semaphore};

/// Runs at a time and places in the queue.
#[derive(Debug)]
pub struct Limiter {
    turns: Arc<Semaphore>,
    /// The workers not running (as many as the semaphore's permits).
    free: Arc<Mutex<Vec<usize>>>,
    /// Requests admitted: running plus waiting.
    admitted: Arc<AtomicUsize>,
    pub workers: usize,
    pub queue: usize,
}

/// Why a request was not admitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Busy {
    /// Every worker is busy and the queue is full.
    Full,
    /// The request waited in the queue longer than [`Limiter::wait`] allows.
    Waited,
}

/// A place in the queue: dropping it gives the place back.
#[derive(Debug)]
pub struct Ticket {
    admitted: Arc<AtomicUsize>,
}

impl Drop for Ticket {
    fn drop(&mut self) {
        self.admitted.fetch_sub(1, Ordering::SeqCst);
    }
}

/// A running turn: its place and its worker, both given back on drop.
#[derive(Debug)]
pub struct Turn {
    worker: usize,
    free: Arc<Mutex<Vec<usize>>>,
    _ticket: Ticket,
    _permit: OwnedSemaphorePermit,
}

impl Turn {
    /// The worker this turn runs on.
    pub fn worker(&self) -> usize {
        self.worker
    }
}

impl Drop for Turn {
    fn drop(&mut self) {
        // Before the permit (a field, dropped after this): the next turn finds it free.
        self.free
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(self.worker);
    }
}

impl Limiter {
    pub fn new(workers: usize, queue: usize) -> Self {
        Self {
            turns: Arc::new(Semaphore::new(workers)),
            free: Arc::new(Mutex::new((0..workers).rev().collect())),
            admitted: Arc::new(AtomicUsize::new(0)),
            workers,
            queue,
        }
    }

    /// A place in the queue, or [`Busy::Full`].
    pub fn admit(&self) -> Result<Ticket, Busy> {
        let before = self.admitted.fetch_add(1, Ordering::SeqCst);
        let ticket = Ticket {
            admitted: self.admitted.clone(),
        };
        if before >= self.workers + self.queue {
            return Err(Busy::Full);
        }
        Ok(ticket)
    }

    /// Wait (at most `wait`) for a worker.
    pub async fn turn(&self, ticket: Ticket, wait: Duration) -> Result<Turn, Busy> {
        match tokio::time::timeout(wait, self.turns.clone().acquire_owned()).await {
            Ok(Ok(permit)) => {
                // A permit is a free worker: one is on the list.
                let worker = self
                    .free
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .pop()
                    .unwrap_or(0);
                Ok(Turn {
                    worker,
                    free: self.free.clone(),
                    _ticket: ticket,
                    _permit: permit,
                })
            }
            _ => Err(Busy::Waited),
        }
    }

    /// Runs going now.
    pub fn running(&self) -> usize {
        self.workers - self.turns.available_permits()
    }

    /// Requests waiting for a worker.
    pub fn waiting(&self) -> usize {
        self.admitted
            .load(Ordering::SeqCst)
            .saturating_sub(self.running())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn admits_workers_plus_queue_then_refuses() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap();
        rt.block_on(async {
            let l = Limiter::new(1, 1);
            let t1 = l.admit().unwrap();
            let t2 = l.admit().unwrap();
            assert_eq!(l.admit().unwrap_err(), Busy::Full);
            let turn = l.turn(t1, Duration::from_secs(1)).await.unwrap();
            assert_eq!(turn.worker(), 0);
            assert_eq!((l.running(), l.waiting()), (1, 1));
            // The second waits behind the first and gives up after its wait.
            let w = l.turn(t2, Duration::from_millis(20)).await;
            assert_eq!(w.unwrap_err(), Busy::Waited);
            assert_eq!((l.running(), l.waiting()), (1, 0));
            drop(turn);
            assert_eq!((l.running(), l.waiting()), (0, 0));
            assert!(l.admit().is_ok());
        });
    }
}
