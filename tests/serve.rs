//! `advisor serve`, the real binary on a free local port (`--port 0`, the address read from its
//! first line): each route answers what the command line prints for the same settings (the
//! JSON keys are the options' names), bad input is a 400 with the command line's error object
//! (the key named, the allowed range), the physics' failures are results, the body limit and
//! the concurrency limit hold, a stalled client blocks nothing, foreign origins and hosts are
//! refused, the page loads nothing from elsewhere, and Ctrl-C stops the server with status 0.
//!
//! The HTTP client is a few lines over a TCP stream (`Connection: close`), so the test needs no
//! HTTP crate.

use crate::common::advisor;
use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `advisor serve`, stopped on drop; its client by deref.
struct Server {
    child: Child,
    client: Client,
}

/// A client of a server at `addr` (`127.0.0.1:PORT`).
struct Client {
    addr: String,
}

impl std::ops::Deref for Server {
    type Target = Client;
    fn deref(&self) -> &Client {
        &self.client
    }
}

impl Server {
    fn start(extra: &[&str]) -> Self {
        let mut child = Command::new(assert_cmd::cargo::cargo_bin("advisor"))
            .args(["serve", "--port", "0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("advisor serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.as_mut().unwrap())
            .read_line(&mut line)
            .unwrap();
        let addr = line
            .split("http://")
            .nth(1)
            .and_then(|r| r.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        Self {
            child,
            client: Client { addr },
        }
    }
}

impl Client {
    /// One request: (status, headers in lower case, body).
    fn request(&self, method: &str, path: &str, headers: &[(&str, &str)], body: &str) -> Reply {
        let mut s = TcpStream::connect(&self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(300))).unwrap();
        let mut head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nContent-Length: {}\r\n",
            self.addr,
            body.len()
        );
        for (k, v) in headers {
            head.push_str(&format!("{k}: {v}\r\n"));
        }
        head.push_str("\r\n");
        s.write_all(head.as_bytes()).unwrap();
        // A server that refuses a body may answer and close before it has all of it: the rest
        // of the write can fail, and the answer is read all the same.
        let _ = s.write_all(body.as_bytes());
        let mut raw = Vec::new();
        let mut chunk = [0u8; 16384];
        while let Ok(n) = s.read(&mut chunk) {
            if n == 0 {
                break;
            }
            raw.extend_from_slice(&chunk[..n]);
        }
        let raw = String::from_utf8(raw).unwrap();
        let (head, body) = raw.split_once("\r\n\r\n").expect("a response head");
        let mut lines = head.lines();
        let status: u16 = lines
            .next()
            .unwrap()
            .split(' ')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        let headers = lines
            .filter_map(|l| l.split_once(": "))
            .map(|(k, v)| (k.to_ascii_lowercase(), v.to_string()))
            .collect();
        Reply {
            status,
            headers,
            body: body.to_string(),
        }
    }

    fn post(&self, path: &str, body: &Value) -> Reply {
        self.request(
            "POST",
            path,
            &[("Content-Type", "application/json")],
            &body.to_string(),
        )
    }

    fn get(&self, path: &str) -> Reply {
        self.request("GET", path, &[], "")
    }

    /// Submit a job and poll it until done: (its final state, the states seen while it ran).
    fn job(&self, path: &str, body: &Value) -> (Value, Vec<Value>) {
        let r = self.post(path, body);
        assert_eq!(r.status, 202, "{}", r.body);
        let poll = r.json()["poll"].as_str().unwrap().to_string();
        assert_eq!(r.header("location"), Some(poll.as_str()));
        let start = Instant::now();
        let mut seen = Vec::new();
        loop {
            let s = self.get(&poll).json();
            if s["state"] == "done" {
                return (s, seen);
            }
            seen.push(s);
            assert!(start.elapsed() < Duration::from_secs(300), "job too slow");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

struct Reply {
    status: u16,
    headers: Vec<(String, String)>,
    body: String,
}

impl Reply {
    fn json(&self) -> Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("{e}: {}", self.body))
    }

    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

/// `advisor ARGS`: (exit status, stdout).
fn cli(args: &[&str]) -> (i32, String) {
    let o = advisor().args(args).output().unwrap();
    (
        o.status.code().unwrap(),
        String::from_utf8(o.stdout).unwrap(),
    )
}

#[test]
fn simulate_answers_what_the_cli_prints_byte_for_byte() {
    let s = Server::start(&[]);
    let cases: [(Value, &[&str]); 4] = [
        (json!({}), &[]),
        (
            json!({"mass": "47kg", "opening": "0.42mm", "response_time": "20ms"}),
            &[
                "--mass",
                "47kg",
                "--opening",
                "0.42mm",
                "--response-time",
                "20ms",
            ],
        ),
        // Numbers are SI, as in Python; a parameter without a flag is `--set` on the command line.
        (
            json!({"mass": 30, "pump_pressure": 8e6, "physics": "realistic", "throttle_b": "20mm2"}),
            &[
                "--mass",
                "30kg",
                "--set",
                "pump_pressure=8MPa",
                "--physics",
                "realistic",
                "--throttle-b",
                "20mm2",
            ],
        ),
        (
            json!({"direction": "retract", "response_model": "first-order", "response_time": 0.03}),
            &[
                "--direction",
                "retract",
                "--response-model",
                "first-order",
                "--response-time",
                "30ms",
            ],
        ),
    ];
    for (body, flags) in cases {
        let r = s.post("/api/simulate", &body);
        assert_eq!(r.status, 200, "{body}: {}", r.body);
        assert_eq!(r.header("content-type"), Some("application/json"));
        assert_eq!(r.header("x-advisor-exit-code"), Some("0"));
        let mut args = vec!["simulate", "--format", "json"];
        args.extend_from_slice(flags);
        let (code, out) = cli(&args);
        assert_eq!(code, 0);
        assert_eq!(r.body, out, "{body} against {args:?}");
    }
    // The door's own `timing` puts the wall time in, as --timing does.
    let r = s.post("/api/simulate", &json!({"timing": true})).json();
    assert!(r["solver"]["wall_time_s"].as_f64().unwrap() > 0.0, "{r}");
}

#[test]
fn envelope_answers_what_report_no_optimize_prints() {
    let s = Server::start(&[]);
    let body = json!({
        "pmax": "20.63MPa", "mass": "17kg..57kg", "direction": "extend,retract",
        "opening": "0.3mm", "response_time": "30ms", "throttle_a": "none", "throttle_b": "10mm2",
    });
    let r = s.post("/api/envelope", &body);
    assert_eq!(r.status, 200, "{}", r.body);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let (code, cli_out) = cli(&[
        "report",
        "--no-optimize",
        "--pmax",
        "20.63MPa",
        "--mass",
        "17kg..57kg",
        "--direction",
        "extend,retract",
        "--opening",
        "0.3mm",
        "--response-time",
        "30ms",
        "--throttle-a",
        "none",
        "--throttle-b",
        "10mm2",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    assert_eq!(r.body, cli_out);
    let v = r.json();
    assert_eq!(v["given"], true);
    assert_eq!(v["envelope"]["directions"], json!(["extend", "retract"]));
    // The page's envelope view: the same answer with the report's envelope figure.
    let page = s.post("/api/view/envelope", &body).json();
    assert_eq!(page["envelope"], v);
    let svg = page["plot_svg"].as_str().unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Braking time across the mass range"));
    assert!(svg.contains("pmax 20.63 MPa"));
    assert!(page["command"]
        .as_str()
        .unwrap()
        .starts_with("advisor report --no-optimize --pmax 20.63MPa --mass 17kg..57kg --direction extend,retract --opening 0.3mm"));
}

#[test]
fn optimize_job_reports_progress_and_answers_what_the_cli_prints() {
    let s = Server::start(&[]);
    let (done, seen) = s.job(
        "/api/optimize",
        &json!({"pmax": "20.63MPa", "mass": "47kg"}),
    );
    assert_eq!(done["status"], 200, "{done}");
    assert_eq!(done["exit_code"], 0);
    assert_eq!(done["kind"], "optimize");
    assert!(done["simulations"].as_u64().unwrap() > 100, "{done}");
    let command = done["command"].as_str().unwrap();
    assert_eq!(
        command,
        "advisor optimize --pmax 20.63MPa --mass 47kg --format json"
    );
    // The job's command line, run, prints the job's result.
    let words: Vec<&str> = command.split_whitespace().skip(1).collect();
    let (code, out) = cli(&words);
    assert_eq!(code, 0);
    let expected: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(done["result"], expected);
    // Progress was visible while it ran (the phases in order, the count growing).
    assert!(
        seen.iter()
            .any(|st| st["state"] == "running" && st["phase"].is_string()),
        "no progress seen: {seen:?}"
    );
    let counts: Vec<u64> = seen
        .iter()
        .filter_map(|st| st["simulations"].as_u64())
        .collect();
    assert!(counts.windows(2).all(|w| w[0] <= w[1]), "{counts:?}");
}

#[test]
fn control_job_answers_what_the_cli_prints() {
    let s = Server::start(&[]);
    let body = json!({"from": "100mm", "target": "600mm", "pmax": "20.63MPa", "mass": "47kg"});
    let (done, _) = s.job("/api/control", &body);
    assert_eq!(done["status"], 200, "{done}");
    let (code, out) = cli(&[
        "control", "--from", "100mm", "--target", "600mm", "--pmax", "20.63MPa", "--mass", "47kg",
        "--format", "json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(done["exit_code"], 0);
    assert_eq!(done["result"], serde_json::from_str::<Value>(&out).unwrap());
}

#[test]
fn bad_input_is_400_with_the_key_and_the_range_as_the_cli_says_it() {
    let s = Server::start(&[]);
    // (request, the command line's flags for it, the key named)
    let cases: [(Value, &[&str], &str); 4] = [
        (json!({"mass": "-4kg"}), &["--mass=-4kg"], "mass"),
        (
            json!({"opening": "3 furlongs"}),
            &["--opening", "3 furlongs"],
            "opening",
        ),
        (
            json!({"response_time": "-1ms"}),
            &["--response-time=-1ms"],
            "response_time",
        ),
        (
            json!({"trace_step": "1s"}),
            &["--trace-step", "1s"],
            "trace_step",
        ),
    ];
    for (body, flags, key) in cases {
        let r = s.post("/api/simulate", &body);
        assert_eq!(r.status, 400, "{body}: {}", r.body);
        assert_eq!(r.header("x-advisor-exit-code"), Some("2"));
        let e = &r.json()["error"];
        assert_eq!(e["field"], key, "{e}");
        assert_eq!(e["exit_code"], 2);
        let mut args = vec!["simulate", "--format", "json"];
        args.extend_from_slice(flags);
        let (code, out) = cli(&args);
        assert_eq!(code, 2);
        let c: Value = serde_json::from_str(&out).unwrap();
        // The same message, the setting spelled as the key instead of the flag.
        let flag = c["error"]["field"].as_str().unwrap().to_string();
        let cli_message = c["error"]["message"].as_str().unwrap().replace(&flag, key);
        assert_eq!(e["message"], cli_message.as_str(), "{body}");
    }
    // An out-of-range value names the allowed range on its own too.
    let e = s.post("/api/simulate", &json!({"mass": "-4kg"})).json();
    assert_eq!(e["error"]["allowed"], "(0, 1e6 kg]");
    // Unknown keys, wrong types, and options the request does not have.
    for (body, key) in [
        (json!({"mas": 47}), "mas"),
        (json!({"mass": true}), "mass"),
        (json!({"pmax": "20MPa"}), "pmax"),
    ] {
        let r = s.post("/api/simulate", &body);
        assert_eq!(r.status, 400, "{body}");
        assert_eq!(r.json()["error"]["field"], key, "{}", r.body);
    }
    let e = s.post("/api/simulate", &json!({"mas": 47})).json();
    assert!(e["error"]["message"]
        .as_str()
        .unwrap()
        .contains("did you mean 'mass'"));
    // Not a JSON object.
    for body in ["{", "[1, 2]", "\"mass\""] {
        let r = s.request(
            "POST",
            "/api/simulate",
            &[("Content-Type", "application/json")],
            body,
        );
        assert_eq!(r.status, 400, "{body}: {}", r.body);
        assert_eq!(r.json()["error"]["exit_code"], 2);
    }
    // A job's input is checked before it is queued: 400 at once, no job.
    let r = s.post("/api/optimize", &json!({"mass": "47kg"}));
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["error"]["field"], "pmax");
    let r = s.post(
        "/api/optimize",
        &json!({"pmax": "20.63MPa", "free": "opening,spool"}),
    );
    assert_eq!(r.status, 400, "{}", r.body);
    assert_eq!(r.json()["error"]["field"], "free");
    let r = s.post("/api/control", &json!({"from": "100mm", "pmax": "20MPa"}));
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["error"]["field"], "target");
    // Routes and jobs that do not exist.
    assert_eq!(s.get("/api/nothing").status, 404);
    assert_eq!(s.get("/api/jobs/999").status, 404);
    assert_eq!(s.get("/api/jobs/x").status, 404);
    assert_eq!(s.get("/api/simulate").status, 405);
}

#[test]
fn physical_failures_are_results_not_input_errors() {
    let s = Server::start(&[]);
    // The rod runs into the end of the stroke: the command line's exit 1, with no result.
    let r = s.post("/api/simulate", &json!({"pulse": "10ms,3s"}));
    let (code, out) = cli(&["simulate", "--pulse", "10ms,3s", "--format", "json"]);
    assert_eq!(code, 1, "{out}");
    assert_eq!(r.status, 422, "{}", r.body);
    assert_eq!(r.json()["error"]["exit_code"], 1);
    // No instant-spool design meets 1 MPa (no baseline to take the speed from): a result
    // (200) with exit code 1, the closest design and the reason.
    let (done, _) = s.job("/api/optimize", &json!({"pmax": "1MPa", "mass": "47kg"}));
    assert_eq!(done["status"], 200, "{done}");
    assert_eq!(done["exit_code"], 1);
    assert!(done["message"].as_str().unwrap().starts_with("no baseline"));
    let (code, out) = cli(&[
        "optimize", "--pmax", "1MPa", "--mass", "47kg", "--format", "json",
    ]);
    assert_eq!(code, 1);
    assert_eq!(done["result"], serde_json::from_str::<Value>(&out).unwrap());
}

#[test]
fn bodies_are_limited_and_slow_clients_block_nothing() {
    let s = Server::start(&[]);
    let big = format!(
        "{{\"mass\": \"47kg\", \"pad\": \"{}\"}}",
        "x".repeat(70_000)
    );
    let r = s.request(
        "POST",
        "/api/simulate",
        &[("Content-Type", "application/json")],
        &big,
    );
    assert_eq!(r.status, 413, "{}", r.body);
    assert!(r.json()["error"]["message"]
        .as_str()
        .unwrap()
        .contains("64 kB"));
    // Clients that stall mid-head and mid-body hold their own connections only.
    let mut stalled = Vec::new();
    for part in [
        "POST /api/simulate HTTP/1.1\r\nHost: x\r\nContent-Le".to_string(),
        format!(
            "POST /api/simulate HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{{\"ma",
            s.addr
        ),
    ] {
        let mut c = TcpStream::connect(&s.addr).unwrap();
        c.write_all(part.as_bytes()).unwrap();
        stalled.push(c);
    }
    let start = Instant::now();
    let r = s.post("/api/simulate", &json!({"mass": "47kg"}));
    assert_eq!(r.status, 200);
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
}

#[test]
fn beyond_the_workers_and_the_queue_the_server_says_503() {
    let s = Server::start(&["--workers", "1", "--queue", "0"]);
    // One job runs; the next finds the queue full.
    let r = s.post(
        "/api/optimize",
        &json!({"pmax": "20.63MPa", "mass": "17kg..57kg", "direction": "extend,retract"}),
    );
    assert_eq!(r.status, 202, "{}", r.body);
    let busy = s.post(
        "/api/optimize",
        &json!({"pmax": "20.63MPa", "mass": "47kg"}),
    );
    assert_eq!(busy.status, 503, "{}", busy.body);
    assert_eq!(busy.header("retry-after"), Some("1"));
    assert!(busy.json()["error"]["message"]
        .as_str()
        .unwrap()
        .starts_with("busy"));
    // Simulations have workers of their own: a job does not hold them up.
    assert_eq!(s.post("/api/simulate", &json!({})).status, 200);
    // One heavy envelope on the one worker; a simulation meanwhile finds no place.
    let addr = s.addr.clone();
    let heavy = std::thread::spawn(move || {
        let body = json!({"pmax": "20.63MPa", "mass": "17kg..57kg", "direction": "extend,retract",
                          "uncertain": "bulk_modulus=±15%,coulomb_friction=±30%"});
        Client { addr }.post("/api/envelope", &body).status
    });
    let start = Instant::now();
    while s.get("/api/status").json()["runs"]["running"] != 1 {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the envelope never ran"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    let r = s.post("/api/simulate", &json!({}));
    assert_eq!(r.status, 503, "{}", r.body);
    assert_eq!(heavy.join().unwrap(), 200);
    assert_eq!(s.post("/api/simulate", &json!({})).status, 200);
    let st = s.get("/api/status").json();
    assert_eq!(
        st["runs"],
        json!({"workers": 1, "queue": 0, "running": 0, "waiting": 0})
    );
}

#[test]
fn foreign_origins_hosts_and_content_types_are_refused() {
    let s = Server::start(&[]);
    let own = format!("http://{}", s.addr);
    let ok = s.request(
        "POST",
        "/api/simulate",
        &[("Content-Type", "application/json"), ("Origin", &own)],
        "{}",
    );
    assert_eq!(ok.status, 200);
    assert!(ok
        .headers
        .iter()
        .all(|(k, _)| !k.starts_with("access-control-")));
    let r = s.request(
        "POST",
        "/api/simulate",
        &[
            ("Content-Type", "application/json"),
            ("Origin", "http://example.com"),
        ],
        "{}",
    );
    assert_eq!(r.status, 403);
    // A form post (a cross-site page can send one without asking) is not a JSON request.
    let r = s.request(
        "POST",
        "/api/simulate",
        &[("Content-Type", "application/x-www-form-urlencoded")],
        "mass=47",
    );
    assert_eq!(r.status, 415);
    // DNS rebinding: another name for this address.
    let mut c = TcpStream::connect(&s.addr).unwrap();
    c.write_all(b"GET / HTTP/1.1\r\nHost: evil.example:80\r\nConnection: close\r\n\r\n")
        .unwrap();
    let mut out = String::new();
    c.read_to_string(&mut out).unwrap();
    assert!(out.starts_with("HTTP/1.1 403"), "{out}");
}

#[test]
fn the_page_is_served_whole_and_loads_nothing_from_elsewhere() {
    let s = Server::start(&[]);
    let r = s.get("/");
    assert_eq!(r.status, 200);
    assert_eq!(r.header("content-type"), Some("text/html; charset=utf-8"));
    assert!(r
        .header("content-security-policy")
        .unwrap()
        .starts_with("default-src 'none'"));
    for key in [
        "mass",
        "opening",
        "response_time",
        "throttle_a",
        "throttle_b",
        "pump_pressure",
        "pmax",
    ] {
        assert!(
            r.body.contains(&format!("key:\"{key}\"")),
            "no slider for {key}"
        );
    }
    for id in [
        "id=\"optimize\"",
        "id=\"control\"",
        "id=\"download\"",
        "id=\"envelope-plot\"",
        "id=\"physics\"",
        "id=\"direction\"",
        "id=\"response_model\"",
    ] {
        assert!(r.body.contains(id), "{id}");
    }
    assert!(!r.body.contains("src=\"http") && !r.body.contains("href=\"http"));
    // The page's view: the simulate answer, its figure with pmax, the command line, the file.
    let v = s
        .post(
            "/api/view",
            &json!({"mass": "47kg", "pmax": "20.63MPa", "opening": "0.42mm"}),
        )
        .json();
    assert_eq!(
        v["simulate"],
        s.post(
            "/api/simulate",
            &json!({"mass": "47kg", "opening": "0.42mm"})
        )
        .json()
    );
    assert!(v["plot_svg"].as_str().unwrap().contains("pmax 20.63 MPa"));
    assert_eq!(
        v["command"],
        "advisor simulate --mass 47kg --opening 0.42mm --format json"
    );
    let toml = v["problem_toml"].as_str().unwrap();
    let p = advisor::Problem::from_toml(toml, "download").unwrap();
    assert_eq!(p.params.mass, 47.0);
    assert!((p.params.opening - 0.42e-3).abs() < 1e-15);
}

#[test]
fn another_host_is_warned_about_and_ctrl_c_stops_cleanly() {
    let mut s = Server::start(&["--host", "0.0.0.0"]);
    let port = s.addr.rsplit(':').next().unwrap().to_string();
    let local = Client {
        addr: format!("127.0.0.1:{port}"),
    };
    assert_eq!(local.post("/api/simulate", &json!({})).status, 200);
    let pid = s.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let start = Instant::now();
    let status = loop {
        if let Some(st) = s.child.try_wait().unwrap() {
            break st;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "still running after Ctrl-C"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status}");
    let mut out = String::new();
    s.child
        .stdout
        .take()
        .unwrap()
        .read_to_string(&mut out)
        .unwrap();
    assert!(out.contains("advisor serve: stopped"), "{out}");
    let mut err = String::new();
    s.child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(
        err.contains("warning: listening on 0.0.0.0") && err.contains("no login"),
        "{err}"
    );
}

#[test]
fn the_problem_file_is_read_once_at_the_start_and_named_in_the_command_lines() {
    let file = format!("{}/problems/fig8a.toml", env!("CARGO_MANIFEST_DIR"));
    let s = Server::start(&["--problem", &file]);
    let r = s.post("/api/simulate", &json!({"mass": "20kg"}));
    assert_eq!(r.status, 200, "{}", r.body);
    let (code, out) = cli(&[
        "simulate",
        "--problem",
        &file,
        "--mass",
        "20kg",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(r.body, out);
    let v = s.post("/api/view", &json!({"mass": "20kg"})).json();
    assert_eq!(
        v["command"],
        format!("advisor simulate --problem {file} --mass 20kg --format json")
    );
    // A key naming a file is a parameter like any other: requests cannot reach the file system.
    let r = s.post("/api/simulate", &json!({"problem": "/etc/passwd"}));
    assert_eq!(r.status, 400, "{}", r.body);
    // A file that cannot be read stops the server before it listens: exit 2.
    let o = advisor()
        .args(["serve", "--port", "0", "--problem", "/nonexistent/p.toml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--problem /nonexistent/p.toml"));
    // So does a refused port.
    let port = s.addr.rsplit(':').next().unwrap();
    let o = advisor().args(["serve", "--port", port]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot listen"));
}
