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
use crate::common::PAPER_PMAX;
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
        // ADVISOR_SERVE_BIN: another build of the binary (the release one, for the README's
        // measurements with the long tests).
        let bin = std::env::var_os("ADVISOR_SERVE_BIN")
            .map_or_else(|| assert_cmd::cargo::cargo_bin("advisor"), Into::into);
        let mut child = Command::new(bin)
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
        "pmax": PAPER_PMAX, "mass": "17kg..57kg", "direction": "extend,retract",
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
        PAPER_PMAX,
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
        &json!({"pmax": PAPER_PMAX, "mass": "47kg"}),
    );
    assert_eq!(done["status"], 200, "{done}");
    assert_eq!(done["exit_code"], 0);
    assert_eq!(done["kind"], "optimize");
    // The job reported the search's simulations as they ran, at most the answer's count.
    let reported = done["simulations"].as_u64().unwrap();
    let counted = done["result"]["evaluations"].as_u64().unwrap();
    assert!(reported > 50 && reported <= counted, "{done}");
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
    let body = json!({"from": "100mm", "target": "600mm", "pmax": PAPER_PMAX, "mass": "47kg"});
    let (done, _) = s.job("/api/control", &body);
    assert_eq!(done["status"], 200, "{done}");
    let (code, out) = cli(&[
        "control", "--from", "100mm", "--target", "600mm", "--pmax", PAPER_PMAX, "--mass", "47kg",
        "--format", "json",
    ]);
    assert_eq!(code, 0);
    assert_eq!(done["exit_code"], 0);
    assert_eq!(done["result"], serde_json::from_str::<Value>(&out).unwrap());
    // The job's count is the answer's, though control's search tells no progress.
    assert_eq!(
        done["simulations"], done["result"]["results"]["simulations"],
        "{done}"
    );
    assert!(done["simulations"].as_u64().unwrap() > 0);
}

#[test]
fn control_job_takes_a_target_range_as_the_cli_does() {
    let s = Server::start(&[]);
    // The page's Control form sends the target field as typed: a range goes to the request.
    let body = json!({"from": "100mm", "target": "300mm..600mm", "pmax": PAPER_PMAX,
        "mass": "17kg..57kg", "mass_points": 2, "direction": "extend,retract",
        "free": "opening,response_time", "max_evaluations": 30});
    let (done, _) = s.job("/api/control", &body);
    assert_eq!(done["status"], 200, "{done}");
    assert_eq!(done["exit_code"], 0, "{done}");
    let command = done["command"].as_str().unwrap();
    assert!(command.contains("--target 300mm..600mm"), "{command}");
    let r = &done["result"];
    assert_eq!(r["results"]["targets_m"], json!([0.3, 0.45, 0.6]), "{r}");
    assert_eq!(r["target_range_m"], json!([0.3, 0.6]));
    assert_eq!(
        r["target_m"], 0.6,
        "the view's move goes to the farthest target"
    );
    let mut args = vec!["control"];
    args.extend(crate::common::TARGET_RANGE_CASE);
    args.extend(["--format", "json"]);
    let (code, out) = cli(&args);
    assert_eq!(code, 0);
    assert_eq!(*r, serde_json::from_str::<Value>(&out).unwrap());
    // The view under the rule file (the answer without its results): the move to 600 mm.
    let mut rule = r.clone();
    rule.as_object_mut().unwrap().remove("results");
    let v = s.post("/api/view", &json!({ "rule": rule, "mass": "37kg" }));
    assert_eq!(v.status, 200, "{}", v.body);
    let v = v.json();
    assert!(
        v["rule_lines"][0]
            .as_str()
            .unwrap()
            .starts_with("rule: target 600.000 mm"),
        "{v}"
    );
    assert_eq!(v["message"], Value::Null, "{v}");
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
    assert_eq!(e["error"]["allowed"], "[0.001, 1e6 kg]");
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
        &json!({"pmax": PAPER_PMAX, "free": "opening,spool"}),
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
        &json!({"pmax": PAPER_PMAX, "mass": "17kg..57kg", "direction": "extend,retract"}),
    );
    assert_eq!(r.status, 202, "{}", r.body);
    let busy = s.post(
        "/api/optimize",
        &json!({"pmax": PAPER_PMAX, "mass": "47kg"}),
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
        let body = json!({"pmax": PAPER_PMAX, "mass": "17kg..57kg", "direction": "extend,retract",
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
            &json!({"mass": "47kg", "pmax": PAPER_PMAX, "opening": "0.42mm"}),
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

/// Send `bytes` as they are on a new connection and read the answer until the server closes
/// it (at most `wait`): (the status of the first response, the whole text).
fn raw(addr: &str, bytes: &[u8], wait: Duration) -> (u16, String) {
    let mut c = TcpStream::connect(addr).unwrap();
    c.set_read_timeout(Some(wait)).unwrap();
    let _ = c.write_all(bytes);
    let mut out = Vec::new();
    let mut chunk = [0u8; 16384];
    while let Ok(n) = c.read(&mut chunk) {
        if n == 0 {
            break;
        }
        out.extend_from_slice(&chunk[..n]);
    }
    let text = String::from_utf8_lossy(&out).into_owned();
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    (status, text)
}

/// Each malformed request of the adversarial pass gets the status of what it is: a broken or
/// overflowing chunk size 400 (not 413), a declared body over the limit 413 at once with no
/// `100 Continue`, two Host headers or a request line naming another host 400, a body with a
/// key twice 400 naming the key, and a pmax the figure cannot draw 400 naming its range (not
/// an exit-1 "physical" failure).
#[test]
fn malformed_requests_get_the_status_of_what_they_are() {
    let s = Server::start(&[]);
    let post = |extra: &str, body: &str| {
        format!(
            "POST /api/simulate HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nConnection: close\r\n{extra}\r\n{body}",
            s.addr
        )
    };
    let wait = Duration::from_secs(20);
    for (what, body) in [
        ("a chunk size that is not hex", "zz\r\n{}\r\n0\r\n\r\n"),
        (
            "a chunk size that overflows",
            "fffffffffffffffffffff\r\n{}\r\n0\r\n\r\n",
        ),
    ] {
        let (status, text) = raw(
            &s.addr,
            post("Transfer-Encoding: chunked\r\n", body).as_bytes(),
            wait,
        );
        assert_eq!(status, 400, "{what}: {text}");
    }
    // A chunked body over the limit is still 413.
    let big = format!("{:x}\r\n{}\r\n0\r\n\r\n", 70_000, "x".repeat(70_000));
    let (status, text) = raw(
        &s.addr,
        post("Transfer-Encoding: chunked\r\n", &big).as_bytes(),
        wait,
    );
    assert_eq!(status, 413, "{text}");
    // Declared too large, waiting for 100 Continue: refused at once, the body never asked for.
    let start = Instant::now();
    let (status, text) = raw(
        &s.addr,
        post("Content-Length: 1000000000\r\nExpect: 100-continue\r\n", "").as_bytes(),
        wait,
    );
    assert_eq!(status, 413, "{text}");
    assert!(!text.contains("100 Continue"), "{text}");
    assert!(
        start.elapsed() < Duration::from_secs(2),
        "{:?}",
        start.elapsed()
    );
    // Two Host headers, the allowed one first.
    let req = format!(
        "GET /api/status HTTP/1.1\r\nHost: {}\r\nHost: evil.example\r\nConnection: close\r\n\r\n",
        s.addr
    );
    let (status, text) = raw(&s.addr, req.as_bytes(), wait);
    assert_eq!(status, 400, "{text}");
    assert!(text.contains("more than one Host header"), "{text}");
    // An absolute-form target naming another host; naming this one is served.
    for (target, expected) in [("evil.example", 400), (s.addr.as_str(), 200)] {
        let req = format!(
            "GET http://{target}/api/status HTTP/1.1\r\nHost: {}\r\nConnection: close\r\n\r\n",
            s.addr
        );
        let (status, text) = raw(&s.addr, req.as_bytes(), wait);
        assert_eq!(status, expected, "{target}: {text}");
    }
    // A key twice.
    let r = s.request(
        "POST",
        "/api/simulate",
        &[("Content-Type", "application/json")],
        r#"{"mass": "47kg", "opening": "0.3mm", "mass": "1kg"}"#,
    );
    assert_eq!(r.status, 400, "{}", r.body);
    let message = r.json()["error"]["message"].as_str().unwrap().to_string();
    assert!(message.contains("duplicate key \"mass\""), "{message}");
    assert_eq!(r.header("x-advisor-exit-code"), Some("2"));
    // A pmax no figure can hold.
    let r = s.post("/api/view", &json!({"pmax": 1e308}));
    assert_eq!(r.status, 400, "{}", r.body);
    assert_eq!(r.json()["error"]["field"], "pmax");
    assert_eq!(r.header("x-advisor-exit-code"), Some("2"));
}

impl Server {
    fn pid(&self) -> u32 {
        self.child.id()
    }

    /// The server's resident memory, bytes (VmRSS).
    fn rss(&self) -> u64 {
        self.memory("VmRSS:")
    }

    /// The most resident memory the server has had, bytes (VmHWM).
    fn peak_rss(&self) -> u64 {
        self.memory("VmHWM:")
    }

    /// A memory figure of /proc/PID/status (`key` with its colon), bytes.
    fn memory(&self, key: &str) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid())).unwrap();
        let kb: u64 = status
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap();
        kb * 1024
    }

    /// The names of the server's threads.
    fn threads(&self) -> Vec<String> {
        std::fs::read_dir(format!("/proc/{}/task", self.pid()))
            .unwrap()
            .flatten()
            .filter_map(|t| std::fs::read_to_string(t.path().join("comm")).ok())
            .map(|n| n.trim().to_string())
            .collect()
    }

    /// CPU time the server has used (user + system), seconds.
    fn cpu_s(&self) -> f64 {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", self.pid())).unwrap();
        // After the command name in parentheses: state is field 3, utime 14, stime 15.
        let rest = stat.rsplit_once(')').unwrap().1;
        let f: Vec<&str> = rest.split_whitespace().collect();
        let ticks: f64 = f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap();
        ticks / 100.0
    }
}

/// The request of the adversarial pass that took 2.7 GB: a trace step of 2.01 us over a 20 s
/// run, as the page's view. It is drawn thinned to the figure's samples, as `simulate --plot`
/// draws it, quickly and in little memory.
#[test]
fn a_view_of_a_trace_too_fine_is_thinned_to_the_figure() {
    let s = Server::start(&["--workers", "2"]);
    let start = Instant::now();
    let r = s.post(
        "/api/view",
        &json!({"trace_step": "2.01us", "end_time": "20s"}),
    );
    let took = start.elapsed();
    assert_eq!(r.status, 200, "{}", &r.body[..r.body.len().min(500)]);
    let svg = r.json()["plot_svg"].as_str().unwrap().len();
    eprintln!(
        "view of a 2.01 us trace over 20 s: {took:.2?}, SVG {} kB, server RSS {} MB (peak {} MB)",
        svg / 1024,
        s.rss() >> 20,
        s.peak_rss() >> 20
    );
    assert!(svg < 3 << 20, "SVG of {svg} bytes");
    assert!(took < Duration::from_secs(5), "{took:?}");
    // The stated bound for two workers is about 1 GB; a view needs a few MB.
    assert!(
        s.peak_rss() < 100 << 20,
        "peak RSS {} MB",
        s.peak_rss() >> 20
    );
}

/// 20 heavy envelope requests on `--workers 2`, each client gone 50 ms after sending: never more
/// than the two workers' threads and two runs at once (`/api/status` agrees), and each run
/// stops when its client goes (the CPU use ends within a second or so of the last one), so
/// the server is idle again, not busy for nobody.
#[test]
fn clients_that_hang_up_free_their_worker_only_when_their_run_has_stopped() {
    let s = Server::start(&["--workers", "2"]);
    let body = json!({"pmax": PAPER_PMAX, "mass": "17kg..57kg", "direction": "extend,retract",
                      "uncertain": "bulk_modulus=±15%,coulomb_friction=±30%"})
    .to_string();
    let workers = |s: &Server| {
        s.threads()
            .iter()
            .filter(|n| n.starts_with("advisor-worker"))
            .count()
    };
    // The pools' threads name themselves once they first run: on a loaded machine that can
    // follow the server's first answer by a moment.
    let start = Instant::now();
    while workers(&s) < 2 && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(workers(&s), 2);
    let threads_before = s.threads().len();
    let mut most_running = 0;
    for _ in 0..20 {
        let mut c = TcpStream::connect(&s.addr).unwrap();
        let req = format!(
            "POST /api/envelope HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
            s.addr,
            body.len()
        );
        c.write_all(req.as_bytes()).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        drop(c);
        let st = s.get("/api/status").json();
        let running = st["runs"]["running"].as_u64().unwrap();
        most_running = most_running.max(running);
        assert!(running <= 2, "{st}");
        assert_eq!(workers(&s), 2);
        assert!(s.threads().len() <= threads_before + 1, "{:?}", s.threads());
    }
    assert!(most_running >= 1, "no envelope ran");
    // Every run was stopped with its client: the server is idle within a second or two.
    let start = Instant::now();
    loop {
        let st = s.get("/api/status").json();
        if st["runs"]["running"] == 0 && st["runs"]["waiting"] == 0 {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(5), "still busy: {st}");
        std::thread::sleep(Duration::from_millis(20));
    }
    let idle_after = start.elapsed();
    let cpu = s.cpu_s();
    std::thread::sleep(Duration::from_secs(1));
    let spent = s.cpu_s() - cpu;
    eprintln!(
        "20 disconnected envelopes: idle {idle_after:.2?} after the last, then {spent:.2} CPU-s in 1 s; RSS {} MB (peak {} MB)",
        s.rss() >> 20,
        s.peak_rss() >> 20
    );
    assert!(
        s.peak_rss() < 200 << 20,
        "peak RSS {} MB",
        s.peak_rss() >> 20
    );
    assert!(
        spent < 0.2,
        "{spent} CPU-s in a second after the runs ended"
    );
    // And it still answers.
    assert_eq!(s.post("/api/simulate", &json!({})).status, 200);
}

/// A connection to `addr` whose receive buffer is `bytes` (set before it connects, so that the
/// window it offers is that small).
fn small_window(addr: &str, bytes: i32) -> TcpStream {
    use std::os::fd::FromRawFd;
    let sa: std::net::SocketAddrV4 = addr.parse().unwrap();
    // SAFETY: a new socket, its option and its connect, each with valid pointers and sizes;
    // the descriptor is handed to the TcpStream, which closes it.
    unsafe {
        let fd = libc::socket(libc::AF_INET, libc::SOCK_STREAM, 0);
        assert!(fd >= 0);
        let size = bytes;
        libc::setsockopt(
            fd,
            libc::SOL_SOCKET,
            libc::SO_RCVBUF,
            (&size as *const i32).cast(),
            std::mem::size_of::<i32>() as u32,
        );
        let sin = libc::sockaddr_in {
            sin_family: libc::AF_INET as u16,
            sin_port: sa.port().to_be(),
            sin_addr: libc::in_addr {
                s_addr: u32::from(*sa.ip()).to_be(),
            },
            sin_zero: [0; 8],
        };
        let r = libc::connect(
            fd,
            (&sin as *const libc::sockaddr_in).cast(),
            std::mem::size_of::<libc::sockaddr_in>() as u32,
        );
        assert_eq!(r, 0, "connect");
        TcpStream::from_raw_fd(fd)
    }
}

/// The time a normal request takes: (status, seconds).
fn timed_status(s: &Client) -> (u16, f64) {
    let start = Instant::now();
    let r = s.get("/api/status");
    (r.status, start.elapsed().as_secs_f64())
}

/// 130 clients with a 2 kB receive buffer, each pipelining 200 `GET /` and reading nothing:
/// more than the 128 places, all stalled in their answers. A normal client is answered at once
/// all the same (the longest-waiting connection is closed for it), at every probe over 15 s,
/// and the stalled connections are closed by the write timeout.
#[test]
#[ignore = "long: 130 non-reading clients probed over 15 s"]
fn clients_that_never_read_their_answers_lock_nobody_out() {
    let s = Server::start(&[]);
    let pipelined = format!("GET / HTTP/1.1\r\nHost: {}\r\n\r\n", s.addr).repeat(200);
    let mut stalled = Vec::new();
    for _ in 0..130 {
        let mut c = small_window(&s.addr, 2048);
        c.set_write_timeout(Some(Duration::from_secs(5))).unwrap();
        let _ = c.write_all(pipelined.as_bytes());
        stalled.push(c);
    }
    let mut worst: f64 = 0.0;
    for _ in 0..15 {
        let (status, secs) = timed_status(&s);
        assert_eq!(status, 200);
        worst = worst.max(secs);
        std::thread::sleep(Duration::from_secs(1));
    }
    eprintln!(
        "130 non-reading clients: a normal request answered in {worst:.3} s at worst; RSS peak {} MB",
        s.peak_rss() >> 20
    );
    // The documented bound is the write timeout (10 s); closing for room gets it in at once.
    assert!(worst < 5.0, "{worst} s");
    // Each stalled connection was closed (for room, or by the write timeout): reading it now
    // ends.
    let mut closed = 0;
    for c in &mut stalled {
        c.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let mut sink = vec![0u8; 1 << 16];
        loop {
            match c.read(&mut sink) {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
        closed += usize::from(matches!(c.read(&mut sink), Ok(0) | Err(_)));
    }
    assert_eq!(closed, 130);
}

/// 200 slowloris clients (a request's head, or its body, a byte a second, reconnecting when
/// closed) against the 128 places: a normal request is answered within 2 s at every probe
/// over 15 s.
#[test]
#[ignore = "long: 200 slow clients probed over 15 s"]
fn slow_clients_cannot_hold_the_connections() {
    let s = Server::start(&[]);
    let addr = s.addr.clone();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let heads = [
        format!("POST /api/simulate HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n"),
        format!("POST /api/simulate HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\nContent-Length: 10000\r\n\r\n{{\"mass\": \""),
    ];
    let attacker = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let open = |k: usize| {
                let mut c = TcpStream::connect(&addr).ok()?;
                c.set_nonblocking(true).ok()?;
                let _ = c.write(heads[k % 2].as_bytes());
                Some(c)
            };
            let mut conns: Vec<Option<TcpStream>> = (0..200).map(open).collect();
            let mut reconnects = 0;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                for (k, c) in conns.iter_mut().enumerate() {
                    let alive = c.as_mut().is_some_and(|c| {
                        let mut b = [0u8; 1024];
                        let closed = matches!(c.read(&mut b), Ok(0));
                        !closed && c.write(b"x").is_ok()
                    });
                    if !alive {
                        *c = open(k);
                        reconnects += 1;
                    }
                }
                std::thread::sleep(Duration::from_secs(1));
            }
            reconnects
        })
    };
    std::thread::sleep(Duration::from_secs(1));
    let mut worst: f64 = 0.0;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(15) {
        let (status, secs) = timed_status(&s);
        assert_eq!(status, 200);
        worst = worst.max(secs);
        std::thread::sleep(Duration::from_millis(500));
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let reconnects = attacker.join().unwrap();
    eprintln!(
        "200 slow clients ({reconnects} reconnections): a normal request answered in {worst:.3} s at worst; RSS peak {} MB",
        s.peak_rss() >> 20
    );
    assert!(worst < 2.0, "{worst} s");
}

#[test]
fn the_page_starts_at_the_served_problems_duty_and_shows_a_rule_files_move() {
    let near = |v: &Value, x: f64| (v.as_f64().unwrap() - x).abs() < 1e-12;
    // A press of its own (63/36 mm, 500 mm, 16 MPa, 120 kg): the page opens at its mass, an
    // envelope around it and a move inside its stroke.
    let file = format!("{}/problems/press.toml", env!("CARGO_MANIFEST_DIR"));
    let press = Server::start(&["--problem", &file]);
    let d = press.get("/api/problem").json();
    assert!(
        near(&d["mass_kg"], 120.0) && near(&d["stroke_m"], 0.5),
        "{d}"
    );
    assert!(
        near(&d["masses_kg"][0], 80.0) && near(&d["masses_kg"][1], 160.0),
        "{d}"
    );
    assert!(
        near(&d["from_m"], 0.0625) && near(&d["target_m"], 0.375),
        "{d}"
    );
    assert!(d["mass_slider_max_kg"].as_f64().unwrap() >= 160.0);
    let summary = d["summary"].as_str().unwrap();
    assert!(
        summary.starts_with(&format!("problem {file} (fingerprint "))
            && summary.contains("5 parameters differ from the paper's"),
        "{summary}"
    );
    // The paper's: its studied masses and the move of the control study.
    let paper = Server::start(&[]);
    let d = paper.get("/api/problem").json();
    assert!(
        near(&d["masses_kg"][0], 17.0) && near(&d["masses_kg"][1], 57.0),
        "{d}"
    );
    assert!(near(&d["from_m"], 0.1) && near(&d["target_m"], 0.6), "{d}");
    // A rule file's Structured Text, as `control --out-st` wrote it from the same answer.
    let dir = format!("{}/results/control", env!("CARGO_MANIFEST_DIR"));
    let rule: Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{dir}/rule.json")).unwrap())
            .unwrap();
    let st = paper.post("/api/structured-text", &json!({ "rule": rule }));
    assert_eq!(st.status, 200, "{}", st.body);
    assert_eq!(
        st.json()["structured_text"],
        std::fs::read_to_string(format!("{dir}/rule.st")).unwrap()
    );
    let r = paper.post("/api/structured-text", &json!({}));
    assert_eq!(r.status, 400, "{}", r.body);
    // The move under the rule: simulate --rule's run, its verdict, the command that reproduces it.
    let v = paper.post("/api/view", &json!({ "rule": rule, "mass": "47kg" }));
    assert_eq!(v.status, 200, "{}", v.body);
    let v = v.json();
    assert_eq!(
        v["command"],
        "advisor simulate --rule rule.json --mass 47kg --format json"
    );
    let (code, out) = cli(&[
        "simulate",
        "--rule",
        &format!("{dir}/rule.json"),
        "--mass",
        "47kg",
        "--format",
        "json",
    ]);
    assert_eq!(code, 0);
    let out: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["simulate"]["metrics"], out["metrics"]);
    assert!(v["rule_lines"][0]
        .as_str()
        .unwrap()
        .starts_with("rule: target 600.000 mm"));
    assert_eq!(v["message"], Value::Null);
    // Outside what the rule proves: the verdict says so (the command line's exit 1).
    let v = paper.post("/api/view", &json!({ "rule": rule, "mass": "80kg" }));
    assert_eq!(v.status, 200, "{}", v.body);
    assert_eq!(v.header("x-advisor-exit-code"), Some("1"));
    assert!(v.json()["message"].as_str().unwrap().contains("80 kg"));
    // The paper's rule on the press's server: another machine, refused naming what differs.
    let r = press.post("/api/view", &json!({ "rule": rule, "mass": "47kg" }));
    assert_eq!(r.status, 400, "{}", r.body);
    assert!(r.body.contains("piston_diameter"), "{}", r.body);
}
