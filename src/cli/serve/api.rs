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
//! * `POST /api/view`, `POST /api/view/envelope`: the page's own: the same answers with their
//!   figures (the report's SVG plots, drawn here), the command line that reproduces them and the
//!   design as a problem file.
//!
//! Safety: every request is checked before it runs (its Host when the server listens on the
//! loopback address, so that another site's page cannot reach it by DNS rebinding; an `Origin`
//! other than the server's own is refused, and no CORS header is ever sent, so no other site may
//! read an answer; a POST must say `Content-Type: application/json`, which a cross-site form
//! cannot); a body is read with a size limit ([`MAX_BODY_BYTES`], 413 beyond) and a deadline
//! ([`BODY_TIMEOUT`]); runs take a place in a bounded queue ([`super::limit`], 503 beyond); the
//! problem comes from the server's start (`--problem FILE`, read once): no request reads or
//! writes a file.

use super::jobs::Jobs;
use super::limit::Limiter;
use super::reply::{input_error, refusal, request_error, Outcome, Reply, KEYS};
use crate::cli::spelling::FLAGS;
use advisor::control::RuleKind;
use advisor::problem::Field;
use advisor::report::design::envelope_figure_svg;
use advisor::report::time_history_limit_svg;
use advisor::request::control::ControlRequest;
use advisor::request::input::{flag, opt_positive};
use advisor::request::simulate::SimulateRequest;
use advisor::request::{Input, OptimizeAnswer, OptimizeRequest, ReportRequest, Source, Value};
use advisor::spelling::{Setting, Spelling};
use advisor::units::Dim;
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
/// Sampling interval of the page's time history: the trace of a run of 0.6 s in 1200 points,
/// finer than a pixel of the figure.
pub const VIEW_TRACE_STEP: &str = "0.5ms";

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
    /// Simulations (simulate, envelope, the views).
    pub runs: Arc<Limiter>,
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

/// Checks before any route: the Host (when listening on the loopback address), the Origin and,
/// for a POST, the content type.
async fn guard(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    let headers = req.headers();
    let host = headers
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !app.hosts.is_empty() && !app.hosts.iter().any(|h| h == host) {
        return respond(refusal(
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
            return respond(refusal(
                403,
                "cross-origin requests are not served: use the page of this server, or a client that sends no Origin (curl)",
            ));
        }
    }
    if req.method() == Method::POST {
        let json = headers
            .get(header::CONTENT_TYPE)
            .and_then(|h| h.to_str().ok())
            .is_some_and(|t| {
                t.split(';')
                    .next()
                    .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
            });
        if !json {
            return respond(refusal(
                415,
                "a request body is a JSON object: send it with Content-Type: application/json",
            ));
        }
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(
        "x-content-type-options",
        HeaderValue::from_static("nosniff"),
    );
    h.insert("x-frame-options", HeaderValue::from_static("DENY"));
    res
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
        "no such route: the API is POST /api/simulate, /api/envelope, /api/optimize, /api/control, GET /api/jobs/ID, /api/status",
    ))
}

/// The body as a request's input: at most [`MAX_BODY_BYTES`], within [`BODY_TIMEOUT`], a JSON
/// object.
async fn read_input(body: Body) -> Result<Input, Reply> {
    let bytes = match tokio::time::timeout(BODY_TIMEOUT, axum::body::to_bytes(body, MAX_BODY_BYTES))
        .await
    {
        Err(_) => return Err(refusal(408, "the request body did not arrive in time")),
        Ok(Err(_)) => {
            return Err(refusal(
                413,
                &format!(
                    "the request body is larger than {} kB, the limit",
                    MAX_BODY_BYTES / 1024
                ),
            ))
        }
        Ok(Ok(b)) => b,
    };
    let v: Value = advisor::limits::json_slice(&bytes).map_err(|e| {
        let mut r = refusal(400, &format!("the request body is not JSON: {e}"));
        r.exit_code = Some(2);
        r.body["error"]["exit_code"] = 2.into();
        r
    })?;
    Input::from_json(&v).map_err(|e| input_error(&e))
}

/// Run `f` on a worker of `limiter` (503 when every worker is busy and the queue is full, or
/// the wait is too long).
async fn on_worker<F>(limiter: &Limiter, f: F) -> Reply
where
    F: FnOnce() -> Reply + Send + 'static,
{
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
    let r = tokio::task::spawn_blocking(f).await;
    drop(turn);
    r.unwrap_or_else(|_| refusal(500, "the run failed (a defect of the server)"))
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
    respond(on_worker(&app.runs, move || f(&a, input).unwrap_or_else(|e| e)).await)
}

/// Take the door's own `timing` setting (the wall time in the answer, as `--timing`).
fn timing(input: &mut Input) -> Result<bool, Reply> {
    input
        .take("timing")
        .map(|v| flag(&v, Field::option("timing")))
        .transpose()
        .map(|t| t.unwrap_or(false))
        .map_err(|e| input_error(&e))
}

async fn simulate(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, mut input| {
        let timing = timing(&mut input)?;
        let req = SimulateRequest::from_input(&app.source, input).map_err(|e| request_error(&e))?;
        let a = req.run().map_err(|e| request_error(&e))?;
        Ok(Reply::result(a.json(timing), 0))
    })
    .await
}

/// The design of `input` judged across its envelope (`report --no-optimize`).
fn judge(app: &App, input: Input) -> Result<OptimizeAnswer, Reply> {
    let optimize = OptimizeRequest::from_input(&app.source, input).map_err(|e| input_error(&e))?;
    ReportRequest {
        optimize,
        no_optimize: true,
    }
    .answer(&mut ())
    .map_err(|e| request_error(&e))
}

async fn envelope(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, mut input| {
        let timing = timing(&mut input)?;
        let a = judge(app, input)?;
        Ok(Reply::result(a.json(timing), u8::from(!a.feasible())))
    })
    .await
}

/// The page's time history: the simulate answer, its figure with `pmax` drawn, the command
/// line and the problem file.
async fn view(State(app): State<Arc<App>>, body: Body) -> Response {
    answer(app, body, |app, mut input| {
        let pmax = opt_positive(input.take("pmax"), Field::option("pmax"), Dim::Pressure)
            .map_err(|e| input_error(&e))?;
        let command = command_line(app, "simulate", &input, "--format json");
        if !input.has("trace_step") {
            input.push("trace_step", VIEW_TRACE_STEP);
        }
        let req = SimulateRequest::from_input(&app.source, input).map_err(|e| request_error(&e))?;
        let a = req.run().map_err(|e| request_error(&e))?;
        let trace = a.trace().map_err(|e| request_error(&e.into()))?;
        let svg = time_history_limit_svg(&a.problem, &a.simulation, &trace, pmax)
            .map_err(|e| request_error(&e.into()))?;
        Ok(Reply::result(
            json!({
                "simulate": a.json(false),
                "plot_svg": svg,
                "command": command,
                "problem_toml": a.problem.to_toml(),
            }),
            0,
        ))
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
        let a = judge(app, input)?;
        let st = &a.study;
        let svg = envelope_figure_svg(&a.result, st.problem.physics, st.settings.pmax_pa)
            .map_err(|e| request_error(&e.into()))?;
        Ok(Reply::result(
            json!({
                "envelope": a.json(false),
                "plot_svg": svg,
                "command": command,
                "message": a.failure_message(&KEYS),
            }),
            u8::from(!a.feasible()),
        ))
    })
    .await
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
    submit(app, body, "optimize", |app, mut input| {
        let timing = timing(&mut input)?;
        let req = OptimizeRequest::from_input(&app.source, input).map_err(|e| input_error(&e))?;
        let study = req.validate().map_err(|e| request_error(&e))?;
        Ok(move |mut progress: super::jobs::Progress| {
            Outcome::of(
                study
                    .run(&mut progress)
                    .map(|a| Outcome::answer(a.json(timing), a.failure_message(&KEYS))),
            )
        })
    })
    .await
}

async fn control(State(app): State<Arc<App>>, body: Body) -> Response {
    submit(app, body, "control", |app, input| {
        let req = ControlRequest::from_input(&app.source, input, RuleKind::SpeedTable)
            .map_err(|e| input_error(&e))?;
        Ok(move |_progress: super::jobs::Progress| {
            Outcome::of(
                req.run()
                    .map(|a| Outcome::answer(a.json(), a.failure_message(&KEYS))),
            )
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

/// The keys of a reproducing command line in the order it gives them (the rest after these).
const COMMAND_ORDER: &[&str] = &[
    "from",
    "target",
    "tolerance",
    "pmax",
    "physics",
    "mass",
    "direction",
    "opening",
    "response_time",
    "response_model",
    "throttle_a",
    "throttle_b",
    "pump_pressure",
    "uncertain",
];

/// The command line that asks `command` what `input` asks: each key as its flag (the command
/// line's spelling), `--problem FILE` when the server was started with one, then `tail`.
pub fn command_line(app: &App, command: &str, input: &Input, tail: &str) -> String {
    let mut words = vec![format!("advisor {command}")];
    if let Some(p) = &app.problem_flag {
        words.push(format!("--problem {}", shell_word(p)));
    }
    // The order a person reads a command in (a JSON object's keys come sorted).
    let rank = |name: &str| {
        COMMAND_ORDER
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
