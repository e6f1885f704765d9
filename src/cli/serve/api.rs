//! The routes of `advisor serve`: the page, and an API whose requests are JSON objects keyed by
//! the command line's option names (the library's request [`Input`], the same one the Python
//! package builds from keyword arguments) and whose answers are the objects `--format json`
//! prints, byte for byte:
//!
//! * `POST /api/simulate`: `advisor simulate --format json`;
//! * `POST /api/envelope`: the design judged across its envelope (masses, directions,
//!   uncertainty), `advisor report --no-optimize --format json`;
//! * `POST /api/optimize`, `POST /api/control`: jobs (202 and the job's id), polled at
//!   `GET /api/jobs/ID` for the phase, the simulations so far and, once done, the HTTP status,
//!   exit status and result of `advisor optimize` / `advisor control --format json`;
//! * `GET /api/status`: the runs going and waiting;
//! * `GET /api/problem`: the served problem (its identity) and the defaults the page starts
//!   from (its mass, envelope, move, pmax);
//! * `POST /api/structured-text`: a rule file's (the `rule` key) Structured Text, as
//!   `control --out-st` writes it;
//! * `POST /api/view`, `POST /api/view/envelope`: the page's own: the same answers with their
//!   figures (the report's SVG plots, drawn here), the command line that reproduces them and the
//!   design as a problem file.
//!
//! Safety: every request is checked before it runs (its Host when the server listens on the
//! loopback address, so that another site's page cannot reach it by DNS rebinding; an `Origin`
//! other than the server's own is refused, and no CORS header is ever sent, so no other site may
//! read an answer; a POST must say `Content-Type: application/json`, which a cross-site form
//! cannot; one `Host`, and a request line that names no other host); a body is read with a
//! size limit ([`MAX_BODY_BYTES`], 413 beyond, and at once for a declared length over it, before
//! any `100 Continue`), a deadline ([`BODY_TIMEOUT`]) and its framing checked (400), and parsed
//! as strict JSON (a key twice is 400, naming it); runs take a place in a bounded queue
//! ([`super::limit`], 503 beyond) and run on a worker thread of their own until they return, and
//! a run whose client has gone is stopped ([`advisor::interrupt`]); a figure draws at most
//! [`MAX_PLOT_SAMPLES`] samples; the problem comes from the server's start (`--problem FILE`,
//! read once): no request reads or writes a file.

use super::conn::ConnActivity;
use super::jobs::Jobs;
use super::limit::Limiter;
use super::reply::{input_error, refusal, request_error, Outcome, Reply, KEYS};
use crate::cli::spelling::FLAGS;
use advisor::interrupt::Stop;
use advisor::request::control::ControlRequest;
use advisor::request::simulate::SimulateRequest;
use advisor::request::view::{envelope_view, judge, ViewRequest};
use advisor::request::RequestError;
use advisor::request::{Input, OptimizeRequest, Source, Value, READING_ORDER};
use advisor::spelling::{Setting, Spelling};
use axum::body::Body;
use axum::extract::{Path, Request, State};
use axum::http::{header, HeaderValue, Method, StatusCode};
use axum::middleware::{from_fn_with_state, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use serde_json::json;
use std::sync::Arc;
use std::time::Duration;

/// Largest request body, bytes: a request is a few settings (a problem file's text is at most
/// a few kB).
pub const MAX_BODY_BYTES: usize = 64 * 1024;
/// Longest time a client may take to send its body.
pub const BODY_TIMEOUT: Duration = Duration::from_secs(10);
/// Longest wait of a simulation for a worker before 503.
pub const RUN_WAIT: Duration = Duration::from_secs(30);

/// The page (with its script and style inline: it loads nothing else).
const PAGE: &str = include_str!("page.html");

/// What every request of the server shares.
pub struct App {
    /// The problem every request builds on (`--problem FILE`, read at start, or the paper's).
    pub source: Source,
    /// `--problem FILE` as given, for the reproducing command lines.
    pub problem_flag: Option<String>,
    /// Host headers accepted (empty: any, when listening beyond the loopback address).
    pub hosts: Vec<String>,
    /// Simulations (simulate, envelope, the views): their turns, and the worker of each turn.
    pub runs: Arc<Limiter>,
    pub workers: Vec<rayon::ThreadPool>,
    /// Optimize and control jobs.
    pub job_runs: Arc<Limiter>,
    pub jobs: Arc<Jobs>,
}

/// The router of the page and the API.
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(page))
        .route("/api/simulate", post(simulate))
        .route("/api/envelope", post(envelope))
        .route("/api/optimize", post(optimize))
        .route("/api/control", post(control))
        .route("/api/jobs/{id}", get(job))
        .route("/api/status", get(status))
        .route("/api/problem", get(problem))
        .route("/api/structured-text", post(structured_text))
        .route("/api/view", post(view))
        .route("/api/view/envelope", post(view_envelope))
        .fallback(not_found)
        .layer(from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

/// The reply as an HTTP response: the JSON as the command line prints it.
fn respond(r: Reply) -> Response {
    let mut res = (
        StatusCode::from_u16(r.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR),
        format!("{:#}\n", r.body),
    )
        .into_response();
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    if let Some(code) = r.exit_code {
        h.insert("x-advisor-exit-code", HeaderValue::from(u16::from(code)));
    }
    if r.status == 503 {
        h.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    }
    res
}

/// Checks before any route: the headers ([`refused_headers`]), then for a POST the body read
/// whole ([`with_whole_body`]) before the route runs; every answer carries the page's hardening
/// headers.
async fn guard(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    if let Some(refused) = refused_headers(&app, &req) {
        return respond(refused);
    }
    let req = if req.method() == Method::POST {
        match with_whole_body(req).await {
            Ok(req) => req,
            Err(r) => return respond(r),
        }
    } else {
        req
    };
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(
        "x-content-type-options",
        HeaderValue::from_static("nosniff"),
    );
    h.insert("x-frame-options", HeaderValue::from_static("DENY"));
    res
}

/// The refusal of a request by its headers: one Host, and a request line that names no other
/// host; the Host (when listening on the loopback address), the Origin and, for a POST, the
/// content type and the body's declared length within [`MAX_BODY_BYTES`] (413 before any
/// `100 Continue`: the body is not read).
fn refused_headers(app: &App, req: &Request) -> Option<Reply> {
    let headers = req.headers();
    if headers.get_all(header::HOST).iter().count() > 1 {
        return Some(refusal(400, "more than one Host header"));
    }
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    // An absolute-form target (`POST http://other/api/...`) names the host the request is for
    // (RFC 9112 §3.2.2): it must be the Host too.
    if let Some(authority) = req.uri().authority() {
        if !authority.as_str().eq_ignore_ascii_case(host) {
            return Some(refusal(
                400,
                &format!(
                    "the request line names the host {:?}, its Host header {host:?}",
                    authority.as_str()
                ),
            ));
        }
    }
    if !app.hosts.is_empty() && !app.hosts.iter().any(|h| h == host) {
        return Some(refusal(
            403,
            &format!(
                "Host {host:?} is not this server's address: requests go to {}",
                app.hosts[0]
            ),
        ));
    }
    if let Some(origin) = headers.get(header::ORIGIN) {
        let own = format!("http://{host}");
        if origin.to_str().ok() != Some(own.as_str()) {
            return Some(refusal(
                403,
                "cross-origin requests are not served: use the page of this server, or a client that sends no Origin (curl)",
            ));
        }
    }
    if req.method() != Method::POST {
        return None;
    }
    let json = headers
        .get(header::CONTENT_TYPE)
        .and_then(|h| h.to_str().ok())
        .is_some_and(|t| {
            t.split(';')
                .next()
                .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
        });
    if !json {
        return Some(refusal(
            415,
            "a request body is a JSON object: send it with Content-Type: application/json",
        ));
    }
    let declared = headers
        .get(header::CONTENT_LENGTH)
        .and_then(|h| h.to_str().ok())
        .and_then(|t| t.parse::<u64>().ok());
    declared
        .is_some_and(|n| n > MAX_BODY_BYTES as u64)
        .then(too_large)
}

/// The request with its body read whole ([`read_body`]).
async fn with_whole_body(req: Request) -> Result<Request, Reply> {
    let (parts, body) = req.into_parts();
    let activity = parts.extensions.get::<ConnActivity>().cloned();
    // Reading the body is waiting on the client (a connection that trickles it may be closed
    // for room).
    if let Some(a) = &activity {
        a.0.waiting();
    }
    let read = read_body(body).await;
    if let Some(a) = &activity {
        a.0.serving();
    }
    read.map(|bytes| Request::from_parts(parts, Body::from(bytes)))
}

async fn page() -> Response {
    let mut res = PAGE.into_response();
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/html; charset=utf-8"),
    );
    // The page loads nothing from anywhere: its script and style are inline, its figures are
    // SVG text from this server.
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:; connect-src 'self'; form-action 'none'; frame-ancestors 'none'",
        ),
    );
    res
}

async fn not_found() -> Response {
    respond(refusal(
        404,
        "no such route: the API is POST /api/simulate, /api/envelope, /api/optimize, /api/control, /api/structured-text, GET /api/jobs/ID, /api/status, /api/problem",
    ))
}

/// The refusal of a body over [`MAX_BODY_BYTES`].
fn too_large() -> Reply {
    refusal(
        413,
        &format!(
            "the request body is larger than {} kB, the limit",
            MAX_BODY_BYTES / 1024
        ),
    )
}

/// A request's body, whole: at most [`MAX_BODY_BYTES`] (413), within [`BODY_TIMEOUT`] (408);
/// a body whose framing is broken (a bad chunk size, a chunk size that overflows, a body cut
/// short) is 400, as what it is.
async fn read_body(mut body: Body) -> Result<Vec<u8>, Reply> {
    use axum::body::HttpBody;
    let read = async {
        let mut bytes = Vec::new();
        loop {
            let frame = std::future::poll_fn(|cx| std::pin::Pin::new(&mut body).poll_frame(cx));
            match frame.await {
                None => return Ok(bytes),
                Some(Err(e)) => {
                    return Err(refusal(400, &format!("the request body is malformed: {e}")))
                }
                Some(Ok(frame)) => {
                    if let Ok(data) = frame.into_data() {
                        if bytes.len() + data.len() > MAX_BODY_BYTES {
                            return Err(too_large());
                        }
                        bytes.extend_from_slice(&data);
                    }
                }
            }
        }
    };
    tokio::time::timeout(BODY_TIMEOUT, read)
        .await
        .unwrap_or_else(|_| Err(refusal(408, "the request body did not arrive in time")))
}

/// The body (read whole by [`guard`]) as a request's input: a JSON object, each key once.
async fn read_input(body: Body) -> Result<Input, Reply> {
    let bytes = axum::body::to_bytes(body, MAX_BODY_BYTES)
        .await
        .map_err(|_| too_large())?;
    let v: Value = advisor::limits::json_slice(&bytes).map_err(|e| {
        let what = if e.is_data() {
            "the request body is not a valid request"
        } else {
            "the request body is not JSON"
        };
        let mut r = refusal(400, &format!("{what}: {e}"));
        r.exit_code = Some(2);
        r.body["error"]["exit_code"] = 2.into();
        r
    })?;
    Input::from_json(&v).map_err(|e| input_error(&e))
}

/// Asks a run to stop when dropped: the future of a request whose client has gone is dropped
/// (hyper closes the connection), and its run then stops within one integrator step
/// ([`advisor::interrupt`]) instead of running on for nobody.
struct StopOnDrop(Stop);

impl Drop for StopOnDrop {
    fn drop(&mut self) {
        self.0.request();
    }
}

/// Run `f` on a simulation worker (503 when every worker is busy and the queue is full, or the
/// wait is too long): on that worker's own thread ([`App::workers`], so every simulation of the
/// run, an envelope's too, is on it and sees the request's stop), holding the worker until `f`
/// returns, even when the request is gone before.
async fn on_worker<F>(app: &App, f: F) -> Reply
where
    F: FnOnce() -> Reply + Send + 'static,
{
    let limiter = &app.runs;
    let busy = || {
        refusal(
            503,
            &format!(
                "busy: {} runs going and {} waiting, the most this server takes (advisor serve --workers, --queue); try again",
                limiter.running(),
                limiter.waiting()
            ),
        )
    };
    let Ok(ticket) = limiter.admit() else {
        return busy();
    };
    let Ok(turn) = limiter.turn(ticket, RUN_WAIT).await else {
        return busy();
    };
    let stop = Stop::new();
    let _stop_on_drop = StopOnDrop(stop.clone());
    let (tx, rx) = tokio::sync::oneshot::channel();
    app.workers[turn.worker()].spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            advisor::interrupt::within(&stop, f)
        }));
        // The worker is given back once the run has returned, not when the request went.
        drop(turn);
        let _ = tx.send(r);
    });
    match rx.await {
        Ok(Ok(reply)) => reply,
        _ => refusal(500, "the run failed (a defect of the server)"),
    }
}

/// The simulation workers: one thread each (a pool of one, on which a run's parallel parts run
/// too), named `advisor-worker-N`.
pub fn workers(n: usize) -> std::io::Result<Vec<rayon::ThreadPool>> {
    (0..n)
        .map(|i| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name(move |_| format!("advisor-worker-{i}"))
                .build()
                .map_err(std::io::Error::other)
        })
        .collect()
}

/// A route that reads its input and answers with `f` on a simulation worker.
async fn answer<F>(app: Arc<App>, body: Body, f: F) -> Response
where
    F: FnOnce(&App, Input) -> Result<Reply, Reply> + Send + 'static,
{
    let input = match read_input(body).await {
        Ok(i) => i,
        Err(r) => return respond(r),
    };
    let a = app.clone();
    respond(on_worker(&app, move || f(&a, input).unwrap_or_else(|e| e)).await)
}

async fn simulate(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, input| {
        let mut req =
            SimulateRequest::from_input(&app.source, input).map_err(|e| request_error(&e))?;
        // The answer has no trace: the step is checked, and no steps are kept for it.
        req.trace_step_s = None;
        let a = req.run().map_err(|e| request_error(&e))?;
        Ok(Reply::answer(&a))
    })
    .await
}

async fn envelope(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, input| {
        let a = judge(&app.source, input).map_err(|e| request_error(&e))?;
        Ok(Reply::answer(&a))
    })
    .await
}

/// The page's time history: the simulate answer, its figure with `pmax` drawn, the command
/// line and the problem file.
async fn view(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, input| {
        let mut command_input = input.clone();
        command_input.take("pmax");
        // A move under a rule file (the page's view after Control): the command line runs the
        // file the page offers for download.
        let command = if command_input.take("rule").is_some() {
            command_line(
                app,
                "simulate --rule rule.json",
                &command_input,
                "--format json",
            )
        } else {
            command_line(app, "simulate", &command_input, "--format json")
        };
        let req = ViewRequest::from_input(&app.source, input).map_err(|e| request_error(&e))?;
        let a = req.run().map_err(|e| view_error(&e))?;
        let mut r = Reply::answer(&a);
        r.body["command"] = command.into();
        r.body["rule_lines"] = json!(a.simulate.verdict.as_ref().map(|v| v.lines(&KEYS)));
        Ok(r)
    })
    .await
}

/// The page's envelope: the judged design, its figure and the command line.
async fn view_envelope(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, input| {
        let command = command_line(
            app,
            "report --no-optimize",
            &input,
            "--format json --out report",
        );
        let a = envelope_view(&app.source, input, &KEYS).map_err(|e| view_error(&e))?;
        let mut r = Reply::answer(&a);
        r.body["command"] = command.into();
        Ok(r)
    })
    .await
}

/// A view's error as a reply: a figure that could not be drawn is a defect of the server's
/// drawing, not a property of the design (500, no exit status: the command line has no such
/// outcome); the rest as the request's.
fn view_error(e: &RequestError) -> Reply {
    match e {
        RequestError::Plot(p) => refusal(
            500,
            &format!("drawing the figure failed (a defect of the server): {p}"),
        ),
        other => request_error(other),
    }
}

/// Submit a job: its input checked now (400 at once), its run queued (503 when the queue is
/// full), 202 with its id.
async fn submit<F>(
    app: Arc<App>,
    body: Body,
    kind: &'static str,
    check: impl FnOnce(&App, Input) -> Result<F, Reply>,
) -> Response
where
    F: FnOnce(super::jobs::Progress) -> Outcome + Send + 'static,
{
    let input = match read_input(body).await {
        Ok(i) => i,
        Err(r) => return respond(r),
    };
    let command = command_line(&app, kind, &input, "--format json");
    let run = match check(&app, input) {
        Ok(run) => run,
        Err(r) => return respond(r),
    };
    let Ok(ticket) = app.job_runs.admit() else {
        return respond(refusal(
            503,
            &format!(
                "busy: {} job(s) running and {} waiting, the most this server takes (advisor serve --queue); try again when one is done",
                app.job_runs.running(),
                app.job_runs.waiting()
            ),
        ));
    };
    let id = app
        .jobs
        .submit(app.job_runs.clone(), ticket, kind, command, run);
    let mut res = respond(Reply {
        status: 202,
        exit_code: None,
        body: json!({"job": id, "kind": kind, "poll": format!("/api/jobs/{id}")}),
    });
    if let Ok(v) = HeaderValue::from_str(&format!("/api/jobs/{id}")) {
        res.headers_mut().insert(header::LOCATION, v);
    }
    res
}

async fn optimize(State(app): State<Arc<App>>, body: Body) -> Response {
    submit(app, body, "optimize", |app, input| {
        let req = OptimizeRequest::from_input(&app.source, input).map_err(|e| input_error(&e))?;
        let study = req.validate().map_err(|e| request_error(&e))?;
        Ok(move |mut progress: super::jobs::Progress| {
            Outcome::of(
                study
                    .run(&mut progress)
                    .map(|a| Outcome::answer(&a, a.failure_message(&KEYS))),
            )
        })
    })
    .await
}

async fn control(State(app): State<Arc<App>>, body: Body) -> Response {
    submit(app, body, "control", |app, input| {
        let req = ControlRequest::from_input(&app.source, input).map_err(|e| input_error(&e))?;
        Ok(move |mut progress: super::jobs::Progress| {
            Outcome::of(req.run().map(|a| {
                progress.counted(a.result.simulations);
                Outcome::answer(&a, a.failure_message(&KEYS))
            }))
        })
    })
    .await
}

async fn job(State(app): State<Arc<App>>, Path(id): Path<String>) -> Response {
    match id.parse::<u64>().ok().and_then(|id| app.jobs.state(id)) {
        Some(v) => respond(Reply {
            status: 200,
            exit_code: v["exit_code"].as_u64().map(|c| c as u8),
            body: v,
        }),
        None => respond(refusal(
            404,
            &format!("no job {id:?} (finished jobs are kept for a while, the oldest dropped)"),
        )),
    }
}

async fn problem(State(app): State<Arc<App>>) -> Response {
    respond(
        match advisor::request::explorer::ExplorerDefaults::of(&app.source) {
            Ok(d) => Reply::result(d.json(), 0),
            Err(e) => input_error(&e),
        },
    )
}

async fn structured_text(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |_, input| {
        let text =
            advisor::request::explorer::structured_text_of(input).map_err(|e| input_error(&e))?;
        Ok(Reply::result(json!({ "structured_text": text }), 0))
    })
    .await
}

async fn status(State(app): State<Arc<App>>) -> Response {
    let of = |l: &Limiter| json!({"workers": l.workers, "queue": l.queue, "running": l.running(), "waiting": l.waiting()});
    respond(Reply {
        status: 200,
        exit_code: None,
        body: json!({"runs": of(&app.runs), "jobs": of(&app.job_runs)}),
    })
}

/// A value of the request as the command line writes it.
fn value_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Null => "none".into(),
        Value::Array(items) => items.iter().map(value_text).collect::<Vec<_>>().join(","),
        Value::Object(map) => map
            .iter()
            .map(|(k, v)| format!("{k}={}", value_text(v)))
            .collect::<Vec<_>>()
            .join(","),
        other => other.to_string(),
    }
}

/// `text` as one word of a POSIX shell.
fn shell_word(text: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "._,:=/+%-±@".contains(c);
    if !text.is_empty() && text.chars().all(safe) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// The command line that asks `command` what `input` asks: each key as its flag (the command
/// line's spelling), `--problem FILE` when the server was started with one, then `tail`.
pub fn command_line(app: &App, command: &str, input: &Input, tail: &str) -> String {
    let mut words = vec![format!("advisor {command}")];
    if let Some(p) = &app.problem_flag {
        words.push(format!("--problem {}", shell_word(p)));
    }
    // The order a person reads a command in (a JSON object's keys come sorted).
    let rank = |name: &str| {
        READING_ORDER
            .iter()
            .position(|k| *k == name)
            .unwrap_or(usize::MAX)
    };
    let mut entries = input.clone().into_entries();
    entries.sort_by_key(|(name, _)| rank(name));
    for (name, v) in entries {
        match v {
            Value::Bool(true) => words.push(format!("--{}", name.replace('_', "-"))),
            Value::Bool(false) => {}
            v => words.push(FLAGS.spell(Setting::Value(&name, &shell_word(&value_text(&v))))),
        }
    }
    if !tail.is_empty() {
        words.push(tail.to_string());
    }
    words.join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_are_quoted_for_the_shell_only_when_needed() {
        assert_eq!(shell_word("17kg..57kg"), "17kg..57kg");
        assert_eq!(shell_word("bulk_modulus=±15%"), "bulk_modulus=±15%");
        assert_eq!(shell_word("47 kg"), "'47 kg'");
        assert_eq!(shell_word("a'b"), r"'a'\''b'");
        assert_eq!(value_text(&json!(["extend", "retract"])), "extend,retract");
    }
}
