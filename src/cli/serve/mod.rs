//! `advisor serve`: a local web server with a live design explorer (the page, [`api`]) and an
//! HTTP API whose requests and answers are the command line's (its option names as JSON keys,
//! its `--format json` objects as answers). The server is a door of the binary like the command
//! line: it translates HTTP into the library's requests and prints only its address and
//! warnings; it lives in the binary so that the library's embedders (the Python package, the
//! FMU, `default-features = false`) build no HTTP stack.
//!
//! The stack: axum's router on tokio's current-thread runtime (the I/O is light; the
//! simulations run on blocking worker threads, as many at once as [`limit::Limiter`] allows),
//! served by hyper's HTTP/1 connection with deadlines on each request's head
//! ([`HEADER_TIMEOUT`]), on each write of an answer ([`conn::WRITE_TIMEOUT`]) and on each
//! connection's life ([`CONNECTION_LIFETIME`]), at most [`MAX_CONNECTIONS`] at once; when
//! every place is taken the connection that has waited longest on its client is closed for the
//! new one ([`conn`]), so that slow, stalled or non-reading clients cannot lock others out. Ctrl-C (or SIGTERM) stops accepting and ends the
//! process with status 0.

mod api;
mod conn;
mod jobs;
mod limit;
mod reply;

use super::args::count;
use super::error::CliError;
use super::files;
use advisor::request::Source;
use clap::Args;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

pub use conn::{CONNECTION_LIFETIME, HEADER_TIMEOUT, MAX_CONNECTIONS};

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Problem file (TOML) the page starts from and every request builds on; default: the
    /// paper's problem. Read once, at start: requests never read or write files.
    #[arg(long, value_name = "FILE")]
    pub problem: Option<PathBuf>,
    /// Port to listen on (0: a free port, printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address to listen on. The page has no login: any address but the loopback one lets
    /// other machines run simulations on this one (a warning says so).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Open the page in the desktop's browser (xdg-open).
    #[arg(long)]
    pub open: bool,
    /// Simulations (simulate, envelope) run at once [default: the number of cores]. Optimize
    /// and control jobs run one at a time (each uses every core).
    #[arg(long, value_name = "N", value_parser = count::<1, 256>)]
    pub workers: Option<usize>,
    /// Requests that may wait for a worker, and jobs for their turn, beyond those running;
    /// more are refused with HTTP 503.
    #[arg(long, value_name = "N", default_value_t = 16, value_parser = count::<0, 1024>)]
    pub queue: usize,
}

/// The address to listen on: an IP address, or `localhost`.
fn host_address(host: &str) -> Result<IpAddr, CliError> {
    if host.eq_ignore_ascii_case("localhost") {
        return Ok(IpAddr::V4(Ipv4Addr::LOCALHOST));
    }
    host.parse().map_err(|_| {
        CliError::flag(
            "--host",
            format!("{host:?}: expected an IP address, e.g. 127.0.0.1 (the default) or 0.0.0.0"),
        )
    })
}

/// The Host headers a loopback server accepts (any, beyond the loopback address).
fn accepted_hosts(addr: SocketAddr) -> Vec<String> {
    if !addr.ip().is_loopback() {
        return Vec::new();
    }
    let port = addr.port();
    vec![
        format!("{addr}"),
        format!("localhost:{port}"),
        format!("127.0.0.1:{port}"),
        format!("[::1]:{port}"),
    ]
}

/// `advisor serve`.
pub fn run(args: &ServeArgs) -> Result<String, CliError> {
    let (source, problem_flag) = match &args.problem {
        Some(path) => (
            Source::Toml {
                text: files::read_input("--problem", path)?,
                origin: path.display().to_string(),
            },
            Some(path.display().to_string()),
        ),
        None => (Source::Default, None),
    };
    // A bad problem file stops the server before it starts.
    super::args::print_notes(&source.problem()?);
    let ip = host_address(&args.host)?;
    let listener = std::net::TcpListener::bind((ip, args.port)).map_err(|e| {
        CliError::flag(
            "--port",
            format!("cannot listen on {ip}:{}: {e}", args.port),
        )
    })?;
    let addr = listener
        .local_addr()
        .map_err(|e| CliError::flag("--port", e.to_string()))?;
    listener
        .set_nonblocking(true)
        .map_err(|e| CliError::flag("--port", e.to_string()))?;
    let workers = args.workers.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let app = Arc::new(api::App {
        source,
        problem_flag,
        hosts: accepted_hosts(addr),
        runs: Arc::new(limit::Limiter::new(workers, args.queue)),
        workers: api::workers(workers)
            .map_err(|e| CliError::flag("--workers", format!("cannot start the workers: {e}")))?,
        job_runs: Arc::new(limit::Limiter::new(1, args.queue)),
        jobs: Arc::new(jobs::Jobs::default()),
    });
    let url = format!("http://{addr}/");
    println!("advisor serve: {url} (Ctrl-C stops)");
    let _ = std::io::stdout().flush();
    if !ip.is_loopback() {
        eprintln!(
            "warning: listening on {ip}, beyond this machine: the page has no login, so anyone who can reach {addr} can run simulations here"
        );
    }
    if args.open {
        if let Err(e) = std::process::Command::new("xdg-open")
            .arg(&url)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
        {
            eprintln!("note: could not open a browser (xdg-open: {e}): open {url}");
        }
    }
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .enable_time()
        .build()
        .map_err(|e| CliError::flag("serve", format!("cannot start the runtime: {e}")))?;
    let result = rt.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(listener)?;
        serve(listener, api::router(app)).await;
        Ok::<_, std::io::Error>(())
    });
    // Runs still going are not waited for: the process ends with them.
    rt.shutdown_timeout(Duration::from_millis(200));
    result.map_err(|e| CliError::flag("--port", e.to_string()))?;
    Ok("advisor serve: stopped\n".into())
}

/// Ctrl-C or SIGTERM.
async fn stop_signal() {
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term => {}
    }
}

/// Accept and serve connections until the stop signal ([`conn`]: places, deadlines, and the
/// connection closed for room when every place is taken).
async fn serve(listener: tokio::net::TcpListener, router: axum::Router) {
    let connections = conn::Connections::new(MAX_CONNECTIONS);
    let stop = stop_signal();
    tokio::pin!(stop);
    loop {
        // Accepted first, then given a place: room is made only for a connection that came.
        let stream = tokio::select! {
            _ = &mut stop => break,
            a = listener.accept() => match a {
                Ok((s, _)) => s,
                // Out of file descriptors or a connection reset before it was accepted: wait a
                // little rather than spin.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
        };
        let place = tokio::select! {
            _ = &mut stop => break,
            p = connections.admit() => p,
        };
        let _ = stream.set_nodelay(true);
        let service = conn::Tracked {
            inner: TowerToHyperService::new(router.clone()),
            activity: place.activity.clone(),
        };
        tokio::spawn(async move {
            let conn = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(conn::Deadline::new(stream)), service);
            // Dropped (closed) at the end of its life or when closed for room; a request still
            // being served is then cancelled.
            tokio::select! {
                _ = tokio::time::timeout(CONNECTION_LIFETIME, conn) => {}
                _ = place.activity.closed() => {}
            }
            drop(place);
        });
    }
}
