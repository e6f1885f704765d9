//! The long requests (optimize, control) as jobs: `POST /api/optimize` checks the request,
//! takes a place in the jobs' queue and answers 202 with the job's id at once; the run goes on
//! in a worker thread, reporting its phase and simulation count (the optimizer's progress
//! observer), and `GET /api/jobs/ID` reads where it is and, once done, its HTTP status and the
//! same JSON object the command line prints. Finished jobs are kept for polling, the oldest
//! dropped beyond [`KEPT_JOBS`].

use super::limit::{Busy, Limiter, Ticket};
use super::reply::{error_body, Outcome};
use advisor::progress::{Observer, Phase};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Finished jobs kept for polling.
pub const KEPT_JOBS: usize = 64;

/// Longest wait of a queued job for its turn.
pub const JOB_WAIT: Duration = Duration::from_secs(600);

/// Where one job is.
#[derive(Debug)]
struct Job {
    kind: &'static str,
    command: String,
    submitted: Instant,
    started: Option<Instant>,
    finished: Option<Instant>,
    phase: Option<Phase>,
    simulations: usize,
    reply: Option<Outcome>,
}

/// The jobs of the server.
#[derive(Debug, Default)]
pub struct Jobs {
    next: Mutex<u64>,
    table: Mutex<BTreeMap<u64, Arc<Mutex<Job>>>>,
}

/// The progress of a running job, as the optimizer's observer.
#[derive(Clone)]
pub struct Progress(Arc<Mutex<Job>>);

impl Progress {
    /// The simulations of a job whose run tells no progress (control), once it is done.
    pub fn counted(&mut self, simulations: usize) {
        if let Ok(mut j) = self.0.lock() {
            j.simulations = j.simulations.max(simulations);
        }
    }
}

impl<T: ?Sized> Observer<T> for Progress {
    fn progress(&mut self, phase: Phase, done: usize, _total: Option<usize>) {
        if let Ok(mut j) = self.0.lock() {
            j.phase = Some(phase);
            j.simulations = j.simulations.max(done);
        }
    }
}

impl Jobs {
    /// Submit `run` as a job of `kind` on `limiter` (its place taken already: `ticket`); its
    /// id.
    pub fn submit<F>(
        self: &Arc<Self>,
        limiter: Arc<Limiter>,
        ticket: Ticket,
        kind: &'static str,
        command: String,
        run: F,
    ) -> u64
    where
        F: FnOnce(Progress) -> Outcome + Send + 'static,
    {
        let id = {
            let mut n = self.next.lock().expect("job counter");
            *n += 1;
            *n
        };
        let job = Arc::new(Mutex::new(Job {
            kind,
            command,
            submitted: Instant::now(),
            started: None,
            finished: None,
            phase: None,
            simulations: 0,
            reply: None,
        }));
        {
            let mut table = self.table.lock().expect("job table");
            table.insert(id, job.clone());
            // Drop the oldest finished jobs beyond the kept number.
            let finished: Vec<u64> = table
                .iter()
                .filter(|(_, j)| j.lock().is_ok_and(|j| j.reply.is_some()))
                .map(|(k, _)| *k)
                .collect();
            for k in finished
                .iter()
                .take(finished.len().saturating_sub(KEPT_JOBS))
            {
                table.remove(k);
            }
        }
        tokio::spawn(async move {
            let reply = match limiter.turn(ticket, JOB_WAIT).await {
                Err(Busy::Waited | Busy::Full) => Outcome::error(
                    503,
                    error_body("the job waited too long for its turn", None, None),
                ),
                Ok(turn) => {
                    if let Ok(mut j) = job.lock() {
                        j.started = Some(Instant::now());
                    }
                    let progress = Progress(job.clone());
                    // The job's place is given back when its run returns.
                    let r = tokio::task::spawn_blocking(move || {
                        let r = run(progress);
                        drop(turn);
                        r
                    })
                    .await;
                    r.unwrap_or_else(|_| {
                        Outcome::error(500, error_body("the job failed (a defect)", None, Some(3)))
                    })
                }
            };
            if let Ok(mut j) = job.lock() {
                j.finished = Some(Instant::now());
                j.reply = Some(reply);
            }
        });
        id
    }

    /// The state of job `id` as JSON, `None` if there is none.
    pub fn state(&self, id: u64) -> Option<Value> {
        let job = self.table.lock().ok()?.get(&id)?.clone();
        let j = job.lock().ok()?;
        let state = match (&j.started, &j.reply) {
            (_, Some(_)) => "done",
            (Some(_), None) => "running",
            (None, None) => "queued",
        };
        let since = |t: Option<Instant>| {
            t.map(|t| {
                j.finished
                    .unwrap_or_else(Instant::now)
                    .duration_since(t)
                    .as_secs_f64()
            })
        };
        let mut v = json!({
            "job": id,
            "kind": j.kind,
            "state": state,
            "phase": j.phase.map(Phase::name),
            "simulations": j.simulations,
            "queued_s": j.started.unwrap_or_else(Instant::now).duration_since(j.submitted).as_secs_f64(),
            "elapsed_s": since(j.started),
            "command": j.command,
        });
        if let Some(r) = &j.reply {
            v["status"] = r.status.into();
            v["exit_code"] = r.exit_code.into();
            v["message"] = r.message.clone().into();
            v["result"] = r.result.clone();
        }
        Some(v)
    }
}
