//! The connections of `advisor serve`, and what keeps slow or hostile clients from holding them:
//!
//! * **Places**: at most [`MAX_CONNECTIONS`] connections are served at once. When every place is
//!   taken, a new connection does not wait behind them: the connection that has waited longest
//!   on its client is closed to make room ([`Connections::admit`]). A connection waits on its
//!   client while it reads a request's head or body and after its answer is produced (while the
//!   answer is written, and until the next request arrives); it does not while its request is
//!   served (a run, bounded by the workers and the queue), and such a one is never closed for
//!   room. A client that trickles its request a byte a second (slowloris), that never reads its
//!   answers, or that keeps an idle connection open is thus the first to go, and a client that
//!   sends its request at once is served at once, however many of the others there are.
//! * **Deadlines**: a request's head within [`HEADER_TIMEOUT`] (hyper's, also for an idle
//!   connection waiting for its next request), its body within the API's `BODY_TIMEOUT`; each
//!   write of an answer within [`WRITE_TIMEOUT`] ([`Deadline`]: a client that stops reading
//!   loses its connection then); a connection lives [`CONNECTION_LIFETIME`] at most.

use std::collections::BTreeMap;
use std::future::Future;
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::sync::{Notify, OwnedSemaphorePermit, Semaphore};

/// Connections served at once (a page keeps one or two open).
pub const MAX_CONNECTIONS: usize = 128;
/// Longest time a client may take to send a request's head (or to start its next one).
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);
/// Longest time one write of an answer may wait for the client to read: then the connection is
/// closed.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(10);
/// Longest life of one connection (a browser opens a new one when it needs to).
pub const CONNECTION_LIFETIME: Duration = Duration::from_secs(300);

/// `since` of a connection that is being served (not waiting on its client).
const SERVING: u64 = u64::MAX;

/// What one connection is doing, and how to close it.
#[derive(Debug)]
pub struct Activity {
    /// Milliseconds (from the server's start) since which it waits on its client; [`SERVING`]
    /// while its request is served.
    since_ms: AtomicU64,
    epoch: Instant,
    close: Notify,
}

impl Activity {
    fn now_ms(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    /// From now on it waits on its client (for a request, the rest of one, or to read an answer).
    pub fn waiting(&self) {
        self.since_ms.store(self.now_ms(), Ordering::Relaxed);
    }

    /// Its request is being served.
    pub fn serving(&self) {
        self.since_ms.store(SERVING, Ordering::Relaxed);
    }

    /// How long it has waited on its client (`None` while served).
    fn waited_ms(&self) -> Option<u64> {
        let since = self.since_ms.load(Ordering::Relaxed);
        (since != SERVING).then(|| self.now_ms().saturating_sub(since))
    }

    /// Resolves when the server closes this connection to make room.
    pub async fn closed(&self) {
        self.close.notified().await;
    }
}

/// The server's connections.
#[derive(Debug)]
pub struct Connections {
    places: Arc<Semaphore>,
    live: Mutex<BTreeMap<u64, Arc<Activity>>>,
    next: AtomicU64,
    epoch: Instant,
}

/// A served connection: its place (given back on drop) and its activity.
pub struct Place {
    _permit: OwnedSemaphorePermit,
    id: u64,
    owner: Arc<Connections>,
    pub activity: Arc<Activity>,
}

impl Drop for Place {
    fn drop(&mut self) {
        if let Ok(mut live) = self.owner.live.lock() {
            live.remove(&self.id);
        }
    }
}

impl Connections {
    pub fn new(places: usize) -> Arc<Self> {
        Arc::new(Self {
            places: Arc::new(Semaphore::new(places)),
            live: Mutex::new(BTreeMap::new()),
            next: AtomicU64::new(0),
            epoch: Instant::now(),
        })
    }

    /// A place for a new connection: a free one, or the place of the connection that has waited
    /// longest on its client, closed for it; when every connection is being served, the first
    /// place given back.
    pub async fn admit(self: &Arc<Self>) -> Place {
        let permit = match self.places.clone().try_acquire_owned() {
            Ok(p) => p,
            Err(_) => {
                self.close_longest_waiting();
                match self.places.clone().acquire_owned().await {
                    Ok(p) => p,
                    // The semaphore is never closed.
                    Err(_) => unreachable!("the connection places are never closed"),
                }
            }
        };
        let activity = Arc::new(Activity {
            since_ms: AtomicU64::new(0),
            epoch: self.epoch,
            close: Notify::new(),
        });
        activity.waiting();
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut live) = self.live.lock() {
            live.insert(id, activity.clone());
        }
        Place {
            _permit: permit,
            id,
            owner: self.clone(),
            activity,
        }
    }

    /// Close the connection that has waited longest on its client, if one waits.
    fn close_longest_waiting(&self) {
        let Ok(live) = self.live.lock() else {
            return;
        };
        let longest = live
            .values()
            .filter_map(|a| a.waited_ms().map(|w| (w, a)))
            .max_by_key(|(w, _)| *w);
        if let Some((_, a)) = longest {
            // Not waiting any more: the next admission picks another.
            a.serving();
            a.close.notify_one();
        }
    }
}

/// A stream whose writes each complete within [`WRITE_TIMEOUT`]: a write the client does not
/// make room for by then fails (`TimedOut`), and hyper closes the connection.
pub struct Deadline<S> {
    io: S,
    stalled: Option<Pin<Box<tokio::time::Sleep>>>,
}

impl<S> Deadline<S> {
    pub fn new(io: S) -> Self {
        Self { io, stalled: None }
    }

    /// `result` of a write-side call, with the stall clock run while it is pending.
    fn timed<T>(
        &mut self,
        cx: &mut Context<'_>,
        result: Poll<std::io::Result<T>>,
    ) -> Poll<std::io::Result<T>> {
        match result {
            Poll::Ready(r) => {
                self.stalled = None;
                Poll::Ready(r)
            }
            Poll::Pending => {
                let clock = self
                    .stalled
                    .get_or_insert_with(|| Box::pin(tokio::time::sleep(WRITE_TIMEOUT)));
                match clock.as_mut().poll(cx) {
                    Poll::Ready(()) => Poll::Ready(Err(std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        "the client did not read its answer in time",
                    ))),
                    Poll::Pending => Poll::Pending,
                }
            }
        }
    }
}

impl<S: AsyncRead + Unpin> AsyncRead for Deadline<S> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.io).poll_read(cx, buf)
    }
}

impl<S: AsyncWrite + Unpin> AsyncWrite for Deadline<S> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write(cx, buf);
        self.timed(cx, r)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.io).poll_write_vectored(cx, bufs);
        self.timed(cx, r)
    }

    fn is_write_vectored(&self) -> bool {
        self.io.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let r = Pin::new(&mut self.io).poll_flush(cx);
        self.timed(cx, r)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let r = Pin::new(&mut self.io).poll_shutdown(cx);
        self.timed(cx, r)
    }
}

/// The router as hyper's service, marking the connection's [`Activity`]: served from the
/// request's head to its answer, waiting on the client otherwise; the activity goes with the
/// request (an extension), so that reading the body counts as waiting too.
pub struct Tracked<S> {
    pub inner: S,
    pub activity: Arc<Activity>,
}

/// The connection's activity, in a request's extensions.
#[derive(Clone)]
pub struct ConnActivity(pub Arc<Activity>);

impl<S, B> hyper::service::Service<hyper::Request<B>> for Tracked<S>
where
    S: hyper::service::Service<hyper::Request<B>>,
    S::Future: Send + 'static,
{
    type Response = S::Response;
    type Error = S::Error;
    type Future = Pin<Box<dyn Future<Output = Result<S::Response, S::Error>> + Send>>;

    fn call(&self, mut req: hyper::Request<B>) -> Self::Future {
        self.activity.serving();
        req.extensions_mut()
            .insert(ConnActivity(self.activity.clone()));
        let answer = self.inner.call(req);
        let activity = self.activity.clone();
        Box::pin(async move {
            let r = answer.await;
            activity.waiting();
            r
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_server_closes_the_connection_that_waited_longest_and_never_one_being_served() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_time()
            .build()
            .unwrap();
        rt.block_on(async {
            let c = Connections::new(3);
            let old = c.admit().await;
            tokio::time::sleep(Duration::from_millis(20)).await;
            let served = c.admit().await;
            served.activity.serving();
            let young = c.admit().await;
            // Full: the next one closes `old` (waited longest), not `served` (older than
            // `young`, but served) nor `young`.
            let closed = {
                let a = old.activity.clone();
                tokio::spawn(async move { a.closed().await })
            };
            let admit = {
                let c = c.clone();
                tokio::spawn(async move { c.admit().await })
            };
            tokio::time::sleep(Duration::from_millis(10)).await;
            assert!(
                closed.is_finished(),
                "the longest-waiting connection was not closed"
            );
            assert!(
                !admit.is_finished(),
                "admitted before a place was given back"
            );
            drop(old);
            let new = tokio::time::timeout(Duration::from_secs(1), admit)
                .await
                .unwrap()
                .unwrap();
            assert_eq!(c.live.lock().unwrap().len(), 3);
            // Every one served: the next waits for a place.
            for p in [&served, &young, &new] {
                p.activity.serving();
            }
            let waiting = tokio::time::timeout(Duration::from_millis(50), c.admit()).await;
            assert!(waiting.is_err(), "a served connection was closed for room");
        });
    }
}
