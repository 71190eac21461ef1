//! `sond serve` over real HTTP on 127.0.0.1: each test starts the real binary on port 0
//! with its own data directory, and the server is killed when the test ends.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// A running `sond serve`, killed on drop.
struct Serve {
    child: Child,
    addr: SocketAddr,
}

impl Serve {
    fn start(data: &Path, extra: &[&str], env: &[(&str, &str)]) -> Self {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_sond"));
        cmd.args(["serve", "--addr", "127.0.0.1:0", "--data"])
            .arg(data)
            .args(extra)
            .env_remove("SOND_TOKEN");
        for (k, v) in env {
            cmd.env(k, v);
        }
        Self::spawn(cmd)
    }

    /// Start `sond serve` under an open-file limit of `nofile` (by the shell's ulimit).
    fn start_limited(data: &Path, extra: &[&str], nofile: u64) -> Self {
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg(format!("ulimit -n {nofile} && exec \"$0\" \"$@\""))
            .arg(env!("CARGO_BIN_EXE_sond"))
            .args(["serve", "--addr", "127.0.0.1:0", "--data"])
            .arg(data)
            .args(extra)
            .env_remove("SOND_TOKEN");
        Self::spawn(cmd)
    }

    fn spawn(mut cmd: Command) -> Self {
        // stderr to a file, shown if the server does not start
        let err = tempfile::tempfile().unwrap();
        cmd.stdout(Stdio::piped())
            .stderr(Stdio::from(err.try_clone().unwrap()));
        let mut child = cmd.spawn().expect("sond serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let addr = line
            .trim()
            .strip_prefix("sond serve: listening on http://")
            .unwrap_or_else(|| {
                let mut text = String::new();
                let mut err = err;
                use std::io::Seek;
                err.rewind().unwrap();
                err.read_to_string(&mut text).unwrap();
                panic!("unexpected first line {line:?}; stderr: {text}")
            })
            .parse()
            .unwrap();
        Self { child, addr }
    }

    /// Kill -9.
    fn kill(mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }
}

impl Drop for Serve {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// One HTTP/1.1 exchange on a fresh connection: (status, headers in lower case, body).
fn raw(addr: SocketAddr, head: &str, body: &[u8]) -> (u16, String, String) {
    let text = exchange(addr, head, body, false);
    let (headers, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
    let status = headers
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status line in {text:?}"));
    (status, headers.to_ascii_lowercase(), body.to_string())
}

/// Send `head` and `body` (then close the sending side if `hang_up`), read all the answer.
fn exchange(addr: SocketAddr, head: &str, body: &[u8], hang_up: bool) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    s.write_all(head.as_bytes()).unwrap();
    // The server may answer (413) and stop reading before the body is all sent.
    let _ = s.write_all(body);
    if hang_up {
        let _ = s.shutdown(Shutdown::Write);
    }
    let mut out = Vec::new();
    // A server that drops the connection may reset it: whatever came is the answer.
    let _ = s.read_to_end(&mut out);
    String::from_utf8_lossy(&out).into_owned()
}

fn call(
    addr: SocketAddr,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: &[u8],
) -> (u16, String, String) {
    let auth = token.map_or(String::new(), |t| format!("Authorization: Bearer {t}\r\n"));
    let head = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{auth}Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    raw(addr, &head, body)
}

fn get(addr: SocketAddr, path: &str) -> (u16, Value) {
    let (code, _, body) = call(addr, "GET", path, None, b"");
    (
        code,
        serde_json::from_str(&body).unwrap_or(Value::String(body)),
    )
}

fn post(addr: SocketAddr, config: &Value) -> (u16, Value) {
    let (code, _, body) = call(
        addr,
        "POST",
        "/v1/jobs",
        None,
        config.to_string().as_bytes(),
    );
    (code, serde_json::from_str(&body).unwrap())
}

/// The built-in default config, shortened, with an explicit evaluation budget (so that the
/// server adds none and the CLI runs the very same config).
fn config(pso: u64, polish: u64, halvings: u64) -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/configs/tune/sond_paper_case1.json"
    ))
    .unwrap();
    let mut c: Value = serde_json::from_str(&text).unwrap();
    c["solver"]["pso"]["iterations"] = pso.into();
    c["solver"]["polish"]["iterations"] = polish.into();
    c["stop"]["stall_iterations"] = 0.into();
    c["stop"]["max_evaluations"] = 1_000_000.into();
    c["checkpoint_every"] = 5.into();
    c["objective"]["scenario"]["refinement"]["max_halvings"] = halvings.into();
    c
}

/// Run `config` with `sond tune` and return its record and log, timing fields zeroed.
fn cli_run(config: &Value, dir: &Path) -> (Value, Vec<Value>) {
    let file = dir.join("config.json");
    std::fs::write(&file, config.to_string()).unwrap();
    let out = dir.join("cli");
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .arg("tune")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let name = config["name"].as_str().unwrap();
    let rec = std::fs::read_to_string(out.join(format!("{name}.json"))).unwrap();
    let log = std::fs::read_to_string(out.join(format!("{name}.log.ndjson"))).unwrap();
    (
        timeless(serde_json::from_str(&rec).unwrap()),
        log_lines(&log),
    )
}

/// A record without the fields that depend on the machine.
fn timeless(mut v: Value) -> Value {
    v["wall_time_s"] = 0.into();
    v["threads"] = 0.into();
    v
}

fn log_lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap();
            v["elapsed_s"] = 0.into();
            v
        })
        .collect()
}

/// Poll job `id` until `pred` holds of its status (at most `secs` seconds).
fn wait_for(addr: SocketAddr, id: &str, secs: u64, pred: impl Fn(&Value) -> bool) -> Value {
    wait_every(addr, id, secs, 20, pred)
}

/// [`wait_for`], polling every `ms` milliseconds.
fn wait_every(
    addr: SocketAddr,
    id: &str,
    secs: u64,
    ms: u64,
    pred: impl Fn(&Value) -> bool,
) -> Value {
    let t0 = Instant::now();
    loop {
        let (code, s) = get(addr, &format!("/v1/jobs/{id}"));
        assert_eq!(code, 200, "{s}");
        if pred(&s) {
            return s;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(secs),
            "job {id} never got there: {s}"
        );
        std::thread::sleep(Duration::from_millis(ms));
    }
}

fn ended(s: &Value) -> bool {
    ["done", "failed", "cancelled"].contains(&s["state"].as_str().unwrap())
}

fn server_result(addr: SocketAddr, id: &str) -> (Value, Vec<Value>) {
    let (code, rec) = get(addr, &format!("/v1/jobs/{id}/result"));
    assert_eq!(code, 200, "{rec}");
    let (code, _, log) = call(addr, "GET", &format!("/v1/jobs/{id}/log"), None, b"");
    assert_eq!(code, 200);
    (timeless(rec), log_lines(&log))
}

#[test]
fn a_submitted_job_gives_the_cli_record_and_log() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(12, 10, 2);
    let server = Serve::start(&tmp.path().join("data"), &[], &[]);
    let (code, health) = get(server.addr, "/v1/health");
    assert_eq!((code, health["status"].as_str()), (200, Some("ok")));

    let (code, job) = post(server.addr, &cfg);
    assert_eq!(code, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    assert_eq!(job["state"], "queued");
    let (cli_rec, cli_log) = cli_run(&cfg, tmp.path());
    let status = wait_for(server.addr, &id, 120, ended);
    assert_eq!(status["state"], "done", "{status}");
    let (rec, log) = server_result(server.addr, &id);
    assert_eq!(rec, cli_rec);
    assert_eq!(log, cli_log);
    assert_eq!(status["progress"]["iteration"], rec["iterations"]);
    assert_eq!(status["progress"]["evaluations"], rec["evaluations"]);
    let (code, list) = get(server.addr, "/v1/jobs");
    assert_eq!(code, 200);
    assert_eq!(list["jobs"][0]["id"], id.as_str());
    // nothing left but the job's files, and no temporary file (a state.json being
    // replaced just now shows for a moment as its temporary file)
    let dir = tmp.path().join("data/jobs").join(&id);
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let want = ["config.json", "log.ndjson", "result.json", "state.json"];
    let t0 = Instant::now();
    while listing() != want && t0.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(listing(), want);
}

#[test]
fn kill_9_during_a_run_then_a_restart_ends_where_an_uninterrupted_run_does() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let cfg = config(1500, 50, 2);
    let server = Serve::start(&data, &[], &[]);
    let (code, job) = post(server.addr, &cfg);
    assert_eq!(code, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    let s = wait_for(server.addr, &id, 120, |s| {
        s["progress"]["iteration"].as_u64().unwrap() >= 12 || ended(s)
    });
    server.kill();
    assert_eq!(s["state"], "running", "the job ended before the kill: {s}");
    let dir = data.join("jobs").join(&id);
    let saved: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("state.json")).unwrap()).unwrap();
    assert_eq!(saved["state"], "running");
    assert!(
        dir.join("checkpoint.json").exists(),
        "no checkpoint to resume from"
    );
    assert!(!dir.join("result.json").exists());

    let (cli_rec, cli_log) = cli_run(&cfg, tmp.path());
    let server = Serve::start(&data, &[], &[]);
    let status = wait_for(server.addr, &id, 120, ended);
    assert_eq!(status["state"], "done", "{status}");
    let (rec, log) = server_result(server.addr, &id);
    assert_eq!(rec, cli_rec);
    assert_eq!(log, cli_log);

    // a second server on the same data is refused while this one lives
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["serve", "--addr", "127.0.0.1:0", "--data"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("in use by another sond serve"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // a second restart serves the finished job as it is
    drop(server);
    let server = Serve::start(&data, &[], &[]);
    let (code, s) = get(server.addr, &format!("/v1/jobs/{id}"));
    assert_eq!((code, s["state"].as_str()), (200, Some("done")));
    assert_eq!(server_result(server.addr, &id).0, cli_rec);
}

#[test]
fn cancel_keeps_the_best_so_far_and_a_queued_job_ends_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    let server = Serve::start(
        &tmp.path().join("data"),
        &["--workers", "1", "--queue", "1"],
        &[],
    );
    let long = config(5000, 10, 1);
    let (code, a) = post(server.addr, &long);
    assert_eq!(code, 202, "{a}");
    let a = a["id"].as_str().unwrap();
    let s = wait_for(server.addr, a, 60, |s| {
        s["progress"]["iteration"].as_u64().unwrap() >= 3
    });
    assert!(s["progress"]["eta_s"].as_f64().unwrap() > 0.0, "{s}");
    // a runs, so b is the one job the queue holds, and a third is refused
    let (code, b) = post(server.addr, &long);
    assert_eq!(code, 202, "{b}");
    let b = b["id"].as_str().unwrap();
    assert_eq!(
        get(server.addr, &format!("/v1/jobs/{b}")).1["state"],
        "queued"
    );
    let (code, headers, body) = call(
        server.addr,
        "POST",
        "/v1/jobs",
        None,
        long.to_string().as_bytes(),
    );
    assert_eq!(code, 503, "{body}");
    assert!(headers.contains("retry-after: 5"), "{headers}");
    let e: Value = serde_json::from_str(&body).unwrap();
    assert!(
        e["error"].as_str().unwrap().contains("queue is full"),
        "{e}"
    );

    let (code, _, body) = call(server.addr, "DELETE", &format!("/v1/jobs/{b}"), None, b"");
    assert_eq!(code, 202, "{body}");
    let (code, e) = get(server.addr, &format!("/v1/jobs/{b}/result"));
    assert_eq!(code, 409, "{e}");
    assert_eq!(
        get(server.addr, &format!("/v1/jobs/{b}")).1["state"],
        "cancelled"
    );

    let (code, e) = get(server.addr, &format!("/v1/jobs/{a}/result"));
    assert_eq!(code, 409, "no result while running: {e}");
    let (code, _, body) = call(server.addr, "DELETE", &format!("/v1/jobs/{a}"), None, b"");
    assert_eq!(code, 202, "{body}");
    let s = wait_for(server.addr, a, 60, ended);
    assert_eq!(s["state"], "cancelled");
    let (code, rec) = get(server.addr, &format!("/v1/jobs/{a}/result"));
    assert_eq!(code, 200);
    assert_eq!(rec["interrupted"], true);
    assert!(rec["tuned"]["cost"].is_f64());
    assert!(rec["iterations"].as_u64().unwrap() < 5000);
    let (code, e) = get(server.addr, &format!("/v1/jobs/{a}"));
    assert_eq!(code, 200, "{e}");
    let (code, _, body) = call(server.addr, "DELETE", &format!("/v1/jobs/{a}"), None, b"");
    assert_eq!(code, 409, "{body}");
}

#[test]
fn malformed_bodies_get_4xx_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let server = Serve::start(
        &tmp.path().join("data"),
        &["--max-body", "65536", "--max-evaluations", "2000000"],
        &[],
    );
    let addr = server.addr;
    let good = config(2, 2, 1).to_string();
    let send = |body: &[u8]| {
        let (code, _, text) = call(addr, "POST", "/v1/jobs", None, body);
        let v: Value = serde_json::from_str(&text)
            .unwrap_or_else(|_| panic!("error bodies are JSON: {text:?}"));
        assert!(code < 300 || v["error"].is_string(), "{v}");
        (code, v)
    };
    let with = |path: &[&str], value: Value| {
        let mut c: Value = serde_json::from_str(&good).unwrap();
        let mut node = &mut c;
        for p in &path[..path.len() - 1] {
            node = &mut node[*p];
        }
        node[path[path.len() - 1]] = value;
        c.to_string().into_bytes()
    };

    // truncated JSON
    let (code, e) = send(&good.as_bytes()[..good.len() / 2]);
    assert_eq!(code, 400, "{e}");
    assert!(
        e["error"].as_str().unwrap().contains("malformed JSON"),
        "{e}"
    );
    // a body shorter than its Content-Length (the client hung up): no job, no harm
    let head = format!(
        "POST /v1/jobs HTTP/1.1\r\nHost: {addr}\r\nContent-Length: {}\r\n\r\n",
        good.len()
    );
    let text = exchange(addr, &head, &good.as_bytes()[..100], true);
    assert!(
        text.is_empty() || text.starts_with("HTTP/1.1 400"),
        "no one is left to answer, or a 400: {text}"
    );
    // huge
    let huge = format!("{{\"name\": \"{}\"}}", "x".repeat(1 << 20));
    let (code, e) = send(huge.as_bytes());
    assert_eq!(code, 413, "{e}");
    // a terabyte announced, a few bytes sent, the connection closed: 413, and no harm done
    let head =
        format!("POST /v1/jobs HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 1000000000000\r\n\r\n");
    let (code, _, text) = raw(addr, &head, b"{\"name\": ");
    assert_eq!(code, 413, "{text}");
    // not UTF-8, empty, not an object
    assert_eq!(send(b"\xff\xfe{}").0, 400);
    assert_eq!(send(b"").0, 400);
    assert_eq!(send(b"[1, 2]").0, 400);
    // wrong types
    let (code, e) = send(&with(&["stop", "stall_iterations"], json!(-3)));
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("stop.stall_iterations")),
        "{e}"
    );
    let (code, e) = send(&with(&["solver", "pso", "iterations"], json!(-3)));
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("solver.pso.iterations")),
        "{e}"
    );
    let (code, e) = send(&with(&["seed"], json!("abc")));
    assert_eq!((code, e["field"].as_str()), (400, Some("seed")), "{e}");
    // unknown fields, at the top and deep down
    let (code, e) = send(&with(&["bogus"], json!(1)));
    assert_eq!((code, e["field"].as_str()), (400, Some("bogus")), "{e}");
    let (code, e) = send(&with(&["stop", "bogus"], json!(1)));
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("stop.bogus")),
        "{e}"
    );
    // broken rules: every problem listed, the first one's field named
    let (code, e) = send(&with(&["solver", "pso", "iterations"], json!(0)));
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("solver.pso.iterations")),
        "{e}"
    );
    assert!(e["problems"].as_array().unwrap().len() == 1, "{e}");
    // the evaluation limit
    let (code, e) = send(&with(&["stop", "max_evaluations"], json!(2_000_001)));
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("stop.max_evaluations")),
        "{e}"
    );
    // a config without an evaluation budget gets the server's
    let (code, s) = send(&with(&["stop", "max_evaluations"], Value::Null));
    assert_eq!(code, 202, "{s}");
    assert_eq!(s["progress"]["max_evaluations"], 2_000_000);
    // the service reads no files: a recorded noise is refused with the inline form
    let recorded: Value = serde_json::from_str(
        &std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/tune/sond_recorded_noise.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let (code, e) = send(recorded.to_string().as_bytes());
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("objective.scenario.noise[0].file")),
        "{e}"
    );
    assert!(e.to_string().contains("trace"), "{e}");
    // routes, methods and ids that do not exist
    assert_eq!(get(addr, "/v1/nothing").0, 404);
    assert_eq!(get(addr, "/v1/jobs/job-999999").0, 404);
    assert_eq!(get(addr, "/v1/jobs/job-999999/result").0, 404);
    assert_eq!(call(addr, "PUT", "/v1/jobs", None, b"{}").0, 405);
    // and the server is still up
    assert_eq!(get(addr, "/v1/health").0, 200);
}

#[test]
fn a_missing_or_wrong_token_gets_401() {
    let tmp = tempfile::tempdir().unwrap();
    for (args, env) in [
        (&["--token", "s3cret"][..], &[][..]),
        (&[][..], &[("SOND_TOKEN", "s3cret")][..]),
    ] {
        let server = Serve::start(&tmp.path().join("data"), args, env);
        for path in ["/v1/health", "/v1/jobs", "/v1/jobs/job-000001"] {
            for token in [None, Some("wrong"), Some("s3cre"), Some("s3cret2")] {
                let (code, headers, body) = call(server.addr, "GET", path, token, b"");
                assert_eq!(code, 401, "{path} {token:?}: {body}");
                assert!(headers.contains("www-authenticate: bearer"), "{headers}");
                let e: Value = serde_json::from_str(&body).unwrap();
                assert!(e["error"].is_string());
            }
        }
        let (code, _, body) = call(server.addr, "POST", "/v1/jobs", Some("nope"), b"{}");
        assert_eq!(code, 401, "{body}");
        let (code, _, body) = call(server.addr, "GET", "/v1/health", Some("s3cret"), b"");
        assert_eq!(code, 200, "{body}");
    }
    // anything but loopback is refused without a token, before binding
    let o = Command::new(env!("CARGO_BIN_EXE_sond"))
        .args(["serve", "--addr", "0.0.0.0:0", "--data"])
        .arg(tmp.path().join("public"))
        .env_remove("SOND_TOKEN")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("bearer token is required"));
}

/// 100 clients at once, each submitting a small job and polling it to its end: every
/// answer is a 202, a 200 or the documented 503 of a full queue.
#[test]
fn a_hundred_concurrent_clients_get_no_error_but_the_documented_503() {
    let tmp = tempfile::tempdir().unwrap();
    let server = Serve::start(
        &tmp.path().join("data"),
        &["--workers", "2", "--queue", "10"],
        &[],
    );
    let addr = server.addr;
    let body = config(2, 2, 1).to_string();
    let t0 = Instant::now();
    let clients: Vec<_> = (0..100)
        .map(|_| {
            let body = body.clone();
            std::thread::spawn(move || {
                let (code, headers, text) = call(addr, "POST", "/v1/jobs", None, body.as_bytes());
                let v: Value = serde_json::from_str(&text).unwrap();
                match code {
                    503 => {
                        assert!(headers.contains("retry-after: 5"), "{headers}");
                        assert!(v["error"].as_str().unwrap().contains("queue is full"));
                        false
                    }
                    202 => {
                        let id = v["id"].as_str().unwrap();
                        let s = wait_every(addr, id, 240, 250, ended);
                        assert_eq!(s["state"], "done", "{s}");
                        let (code, rec) = get(addr, &format!("/v1/jobs/{id}/result"));
                        assert_eq!(code, 200, "{rec}");
                        true
                    }
                    c => panic!("unexpected {c}: {text}"),
                }
            })
        })
        .collect();
    let accepted = clients
        .into_iter()
        .map(|c| c.join().expect("a client failed"))
        .filter(|a| *a)
        .count();
    assert!(accepted >= 10, "only {accepted} accepted");
    eprintln!("{accepted} accepted, {} refused with 503", 100 - accepted);
    assert!(t0.elapsed() < Duration::from_secs(300));
    let (code, list) = get(addr, "/v1/jobs");
    assert_eq!(code, 200);
    assert_eq!(list["jobs"].as_array().unwrap().len(), accepted);
}

/// A job whose files vanish under it fails with the reason; the server goes on.
#[test]
fn a_failing_job_is_failed_and_the_server_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let server = Serve::start(&data, &[], &[]);
    let (code, job) = post(server.addr, &config(5000, 10, 1));
    assert_eq!(code, 202, "{job}");
    let id = job["id"].as_str().unwrap();
    wait_for(server.addr, id, 60, |s| {
        s["progress"]["iteration"].as_u64().unwrap() >= 1
    });
    // the next checkpoint cannot be written (the job writes one every few milliseconds,
    // so a removal can meet a file created under it: try again)
    let dir = data.join("jobs").join(id);
    let mut tries = 0;
    while let Err(e) = std::fs::remove_dir_all(&dir) {
        tries += 1;
        assert!(tries < 100, "cannot remove {}: {e}", dir.display());
        std::thread::sleep(Duration::from_millis(1));
    }
    let s = wait_for(server.addr, id, 60, ended);
    assert_eq!(s["state"], "failed", "{s}");
    assert!(
        s["message"].as_str().unwrap().contains("cannot write"),
        "{s}"
    );
    let (code, e) = get(server.addr, &format!("/v1/jobs/{id}/result"));
    assert_eq!(code, 409, "{e}");
    let (code, next) = post(server.addr, &config(2, 2, 1));
    assert_eq!(code, 202, "{next}");
    let s = wait_for(server.addr, next["id"].as_str().unwrap(), 60, ended);
    assert_eq!(s["state"], "done", "{s}");
}

/// A config whose first iteration takes far longer than the tests wait (20,000
/// particles over a 50,000-step horizon and its halving: 3·10^9 RK4 steps before the
/// first log line).
fn stuck_config() -> Value {
    let mut c = config(5000, 10, 1);
    c["name"] = "stuck".into();
    c["solver"]["pso"]["particles"] = 10_000.into();
    c["objective"]["scenario"]["horizon"] = 100.0.into();
    c
}

/// The job's state as saved in `<data>/jobs/<id>/state.json`.
fn saved_state(data: &Path, id: &str) -> Value {
    let text = std::fs::read_to_string(data.join("jobs").join(id).join("state.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// A job that takes its worker down (over the worker's CPU limit) ends `failed` with the
/// signal named, the server goes on, and a restart does not run it again.
#[test]
fn a_poison_job_fails_with_its_cause_and_stays_failed_across_restarts() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let server = Serve::start(&data, &["--worker-cpu-s", "1"], &[]);
    // 10^6 evaluations (the server's limit): several CPU seconds however fast the batch
    // path gets (2·10^5 once finished inside the second on a loaded machine)
    let (code, job) = post(server.addr, &config(25_000, 10, 1));
    assert_eq!(code, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    let s = wait_for(server.addr, &id, 60, ended);
    assert_eq!(s["state"], "failed", "{s}");
    let message = s["message"].as_str().unwrap().to_string();
    assert!(message.contains("SIGXCPU"), "{message}");
    assert!(message.contains("--worker-cpu-s"), "{message}");
    assert_eq!(s["starts"], 1, "{s}");
    assert_eq!(get(server.addr, "/v1/health").0, 200);
    // the server goes on: a small job still runs to its end
    let (code, small) = post(server.addr, &config(2, 2, 1));
    assert_eq!(code, 202, "{small}");
    let small = wait_for(server.addr, small["id"].as_str().unwrap(), 60, ended);
    assert_eq!(small["state"], "done", "{small}");
    drop(server);

    let server = Serve::start(&data, &[], &[]);
    std::thread::sleep(Duration::from_millis(300));
    let (code, s) = get(server.addr, &format!("/v1/jobs/{id}"));
    assert_eq!(code, 200, "{s}");
    assert_eq!(s["state"], "failed", "re-queued after a restart: {s}");
    assert_eq!(s["message"].as_str(), Some(message.as_str()));
    assert_eq!(s["starts"], 1, "started again: {s}");
    assert_eq!(saved_state(&data, &id)["state"], "failed");
}

/// A job that needs more memory than its worker may have ends `failed` with SIGABRT, never
/// hangs: at 16 MiB its input grid (1.92·10^6 steps, 15.4 MB a series) cannot be
/// allocated, and the failed allocation is named; at 8 MiB the worker's threads cannot get
/// their stacks, a panic whose report ran out of memory too (std's hook once hung there).
#[test]
fn a_job_over_the_worker_memory_limit_fails_naming_the_abort() {
    let mut big = config(50, 10, 1);
    big["objective"]["scenario"]["horizon"] = 60.0.into();
    big["objective"]["scenario"]["step"] = 3.125e-5.into();
    for mib in ["16", "8"] {
        let tmp = tempfile::tempdir().unwrap();
        let server = Serve::start(&tmp.path().join("data"), &["--worker-memory-mib", mib], &[]);
        let (code, job) = post(server.addr, &big);
        assert_eq!(code, 202, "{job}");
        let s = wait_for(server.addr, job["id"].as_str().unwrap(), 60, ended);
        assert_eq!(s["state"], "failed", "{mib} MiB: {s}");
        let message = s["message"].as_str().unwrap();
        assert!(message.contains("SIGABRT"), "{mib} MiB: {message}");
        if mib == "16" {
            // Rust's "memory allocation of N bytes failed", or glibc's own "out of
            // memory" when the allocation that fails is its own
            assert!(
                message.contains("memory allocation of") || message.contains("out of memory"),
                "{message}"
            );
        }
        assert_eq!(get(server.addr, "/v1/health").0, 200);
    }
}

/// A job queued under one server's limits and run after a restart under lower ones is
/// admitted again by its worker under the limits of the server that runs it: refused,
/// `failed` with the limit named, not run.
#[test]
fn a_job_is_admitted_again_under_the_limits_of_the_server_that_runs_it() {
    for (flag, value, named) in [
        ("--max-steps", "100", "limits.max_steps"),
        ("--max-evaluations", "10", "stop.max_evaluations"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let data = tmp.path().join("data");
        let server = Serve::start(&data, &["--workers", "1"], &[]);
        let (code, job) = post(server.addr, &config(5000, 10, 1));
        assert_eq!(code, 202, "{job}");
        let id = job["id"].as_str().unwrap().to_string();
        wait_for(server.addr, &id, 60, |s| s["state"] == "running");
        // past the worker's start (see the quarantine test)
        std::thread::sleep(Duration::from_millis(300));
        server.kill();
        let server = Serve::start(&data, &[flag, value], &[]);
        let s = wait_for(server.addr, &id, 60, ended);
        assert_eq!(s["state"], "failed", "{flag}: {s}");
        let message = s["message"].as_str().unwrap();
        assert!(message.contains(named), "{flag}: {message}");
        assert_eq!(get(server.addr, "/v1/health").0, 200);
    }
}

/// A job under which the whole server dies twice is quarantined on the next start:
/// `failed`, never run again (the start count is saved before each start).
#[test]
fn a_job_that_took_the_server_down_twice_is_quarantined() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let mut id = String::new();
    for round in 1..=2 {
        let server = Serve::start(&data, &[], &[]);
        if round == 1 {
            let (code, job) = post(server.addr, &config(5000, 10, 1));
            assert_eq!(code, 202, "{job}");
            id = job["id"].as_str().unwrap().to_string();
        }
        let s = wait_for(server.addr, &id, 60, |s| {
            s["state"] == "running" && s["starts"] == round || ended(s)
        });
        assert_eq!(s["state"], "running", "{s}");
        // past the worker's start (a kill between its fork and its exec would leave the
        // lock on --data held by the child for that moment, and the restart refused)
        std::thread::sleep(Duration::from_millis(300));
        server.kill();
    }
    let server = Serve::start(&data, &[], &[]);
    let (code, s) = get(server.addr, &format!("/v1/jobs/{id}"));
    assert_eq!(code, 200, "{s}");
    assert_eq!(s["state"], "failed", "{s}");
    assert!(
        s["message"].as_str().unwrap().contains("quarantined"),
        "{s}"
    );
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(saved_state(&data, &id)["starts"], 2);
    assert_eq!(get(server.addr, "/v1/health").1["running"], 0);
}

/// `DELETE` and `stop.wall_time_s` stop a job stuck inside its first iteration (it never
/// reaches a point where it could stop by itself): asked, then killed after the grace.
#[test]
fn delete_and_wall_time_stop_a_job_stuck_in_a_long_iteration() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let server = Serve::start(
        &data,
        &["--workers", "2", "--threads", "1", "--stop-grace-s", "1"],
        &[],
    );
    let (code, a) = post(server.addr, &stuck_config());
    assert_eq!(code, 202, "{a}");
    let a = a["id"].as_str().unwrap().to_string();
    let mut timed = stuck_config();
    timed["stop"]["wall_time_s"] = 1.0.into();
    let (code, b) = post(server.addr, &timed);
    assert_eq!(code, 202, "{b}");
    let b = b["id"].as_str().unwrap().to_string();
    wait_for(server.addr, &a, 30, |s| s["state"] == "running");

    let t0 = Instant::now();
    let (code, _, body) = call(server.addr, "DELETE", &format!("/v1/jobs/{a}"), None, b"");
    assert_eq!(code, 202, "{body}");
    let s = wait_for(server.addr, &a, 30, ended);
    let took = t0.elapsed();
    assert_eq!(s["state"], "cancelled", "{s}");
    assert_eq!(s["progress"]["iteration"], 0, "it was not stuck: {s}");
    assert!(s["message"].as_str().unwrap().contains("was killed"), "{s}");
    assert!(took < Duration::from_secs(15), "took {took:?}");

    // 1 s of wall time, 1 s of margin, 1 s of grace
    let s = wait_for(server.addr, &b, 30, ended);
    assert_eq!(s["state"], "failed", "{s}");
    assert!(
        s["message"].as_str().unwrap().contains("stop.wall_time_s"),
        "{s}"
    );
    assert_eq!(get(server.addr, "/v1/health").1["running"], 0);
}

/// Two servers started at the same moment on one --data: exactly one serves, every time;
/// and a pid file naming an unrelated live process (pid 1) does not block start-up.
#[test]
fn two_simultaneous_starts_on_one_data_never_both_serve() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("server.pid"), "1").unwrap();
    let t0 = Instant::now();
    for round in 0..100 {
        let mut pair: Vec<Child> = (0..2)
            .map(|_| {
                Command::new(env!("CARGO_BIN_EXE_sond"))
                    .args(["serve", "--addr", "127.0.0.1:0", "--data"])
                    .arg(&data)
                    .env_remove("SOND_TOKEN")
                    .stdout(Stdio::piped())
                    .stderr(Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let firsts: Vec<String> = pair
            .iter_mut()
            .map(|c| {
                let mut line = String::new();
                BufReader::new(c.stdout.take().unwrap())
                    .read_line(&mut line)
                    .unwrap();
                line
            })
            .collect();
        let serving = firsts.iter().filter(|l| l.contains("listening")).count();
        for c in &mut pair {
            let _ = c.kill();
        }
        let mut refused = 0;
        for c in &mut pair {
            let mut err = String::new();
            c.stderr.take().unwrap().read_to_string(&mut err).unwrap();
            let status = c.wait().unwrap();
            if err.contains("in use by another sond serve") {
                assert_eq!(status.code(), Some(1), "{err}");
                refused += 1;
            }
        }
        assert_eq!((serving, refused), (1, 1), "round {round}: {firsts:?}");
    }
    assert!(t0.elapsed() < Duration::from_secs(60));
}

/// Raise this process's soft open-file limit to `n` if it is lower (for the clients).
fn want_open_files(n: u64) {
    use nix::sys::resource::{getrlimit, setrlimit, Resource};
    let (soft, hard) = getrlimit(Resource::RLIMIT_NOFILE).unwrap();
    if soft < n {
        assert!(hard >= n, "the open-file limit {hard} is below {n}");
        setrlimit(Resource::RLIMIT_NOFILE, n, hard).unwrap();
    }
}

/// Whatever answer comes on a fresh connection, as text ("" if it was closed or reset).
fn try_get(addr: SocketAddr, path: &str) -> String {
    let Ok(mut s) = TcpStream::connect(addr) else {
        return String::new();
    };
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let head = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    if s.write_all(head.as_bytes()).is_err() {
        return String::new();
    }
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    String::from_utf8_lossy(&out).into_owned()
}

/// 2,000 connections held open (silent, half-sent headers, a byte at a time, idle after
/// an answer) against a server whose open-file limit is 1,024 and that serves 200 at
/// once: those past its limit get 503 with Retry-After (or are closed), the rest are
/// closed by the server within its timeouts, and it answers `/v1/health` afterwards.
#[test]
fn two_thousand_held_connections_are_shed_timed_out_and_survived() {
    want_open_files(4096);
    let tmp = tempfile::tempdir().unwrap();
    // the default connection limit: 1,024 files less those kept for jobs and files
    let server = Serve::start_limited(&tmp.path().join("default"), &[], 1024);
    let (code, health) = get(server.addr, "/v1/health");
    assert_eq!(code, 200);
    assert_eq!(health["limits"]["connections"]["max_connections"], 704);
    drop(server);
    // 200 at once, so that the 2,000 exceed them well within the header timeout
    let server = Serve::start_limited(
        &tmp.path().join("data"),
        &[
            "--max-connections",
            "200",
            "--header-timeout-s",
            "2",
            "--body-timeout-s",
            "1",
            "--idle-timeout-s",
            "3",
        ],
        1024,
    );
    let addr = server.addr;
    // a body that stops coming: 408 after the body timeout
    let t0 = Instant::now();
    let mut s = TcpStream::connect(addr).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    s.write_all(b"POST /v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 100\r\n\r\n{\"name\"")
        .unwrap();
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let text = String::from_utf8_lossy(&out);
    assert!(text.starts_with("HTTP/1.1 408"), "{text}");
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    let t0 = Instant::now();
    let mut held = Vec::new();
    for batch in 0..8 {
        for i in 0..250 {
            let mut s = TcpStream::connect(addr).unwrap();
            let sent: &[u8] = match (batch * 250 + i) % 4 {
                0 => b"",
                1 => b"GET /v1/health HTTP/1.1\r\nHost: x\r\n",
                2 => b"G",
                _ => b"GET /v1/health HTTP/1.1\r\nHost: x\r\n\r\n",
            };
            // a connection shed at once may be closed already
            let _ = s.write_all(sent);
            held.push(s);
        }
    }
    let opened = t0.elapsed();
    // a byte at a time: the slow ones go on sending, and are cut all the same
    for s in held.iter_mut().skip(2).step_by(4) {
        let _ = s.write_all(b"E");
    }
    let mut shed = 0;
    let mut closed = 0;
    for mut s in held {
        assert!(
            t0.elapsed() < Duration::from_secs(40),
            "connections left open"
        );
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        let mut out = Vec::new();
        match s.read_to_end(&mut out) {
            Ok(_) => {}
            Err(e) => assert!(
                !matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ),
                "a connection was never closed: {e}"
            ),
        }
        let text = String::from_utf8_lossy(&out);
        if text.starts_with("HTTP/1.1 503") {
            assert!(text.contains("Retry-After: 1"), "{text}");
            shed += 1;
        } else {
            closed += 1;
        }
    }
    let all_closed = t0.elapsed();
    eprintln!(
        "opened in {opened:?}, all closed after {all_closed:?}: {shed} shed with 503, {closed} closed by the server (timed out, or dropped past the limit and its 503s)"
    );
    assert!(shed > 0, "no connection was shed");
    assert!(all_closed < Duration::from_secs(40), "{all_closed:?}");
    let answer = try_get(addr, "/v1/health");
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
}
