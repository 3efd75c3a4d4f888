//! `momagraph skill-server` and `momagraph run --robot` end to end over
//! loopback (issue 17): the run through the server is the run on the
//! simulator, the server's log shows each step executed once, a wrong
//! token is refused (and never logged), and a server other hosts could
//! reach needs a token.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a failure should panic

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::Value;

mod cli_common;
use cli_common::p;
use cli_common::run as momagraph;

const BELIEF: &str = "examples/worlds/beliefs/kitchen_t4_light_burner_four_knobs.json";
const WORLD: &str = "examples/worlds/kitchen_t4_true_knob_third.json";

/// A running `momagraph skill-server` and the lines of its log.
struct Server {
    child: Child,
    addr: String,
    log: Arc<Mutex<Vec<String>>>,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    fn start(world: &str, token_file: &Path) -> Server {
        Server::start_with(world, token_file, &[])
    }

    fn start_with(world: &str, token_file: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_momagraph"))
            .args([
                "skill-server",
                "--world",
                &p(world),
                "--bind",
                "127.0.0.1:0",
            ])
            .args(extra)
            .arg("--token-file")
            .arg(token_file)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let addr = first
            .trim()
            .strip_prefix("listening on ")
            .unwrap_or_else(|| panic!("{first:?}"))
            .to_string();
        let log = Arc::new(Mutex::new(Vec::new()));
        let l = Arc::clone(&log);
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                l.lock().unwrap().push(line);
            }
        });
        Server { child, addr, log }
    }

    /// The log once it has `n` lines containing `what` (or after 5 s).
    fn log_with(&self, what: &str, n: usize) -> Vec<String> {
        let t = Instant::now();
        loop {
            let log = self.log.lock().unwrap().clone();
            if log.iter().filter(|l| l.contains(what)).count() >= n
                || t.elapsed() > Duration::from_secs(5)
            {
                return log;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

fn token_file(dir: &str, token: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("momagraph-cli-robot-{}-{dir}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("token");
    std::fs::write(&f, format!("{token}\n")).unwrap();
    f
}

/// `momagraph run BELIEF --robot URL --token-file TOKEN [--json]`.
fn run_robot(url: &str, token: &Path, json: bool) -> (i32, String, String) {
    let (belief, token) = (p(BELIEF), token.to_str().unwrap());
    let mut args = vec![
        "run",
        belief.as_str(),
        "--robot",
        url,
        "--token-file",
        token,
    ];
    if json {
        args.push("--json");
    }
    momagraph(&args)
}

#[test]
fn issue17_run_through_the_skill_server_is_the_simulator_run() {
    let tok = token_file("same", "cli-token-4242");
    let server = Server::start(WORLD, &tok);
    let url = format!("tcp://{}", server.addr);
    let (code, out, err) = run_robot(&url, &tok, true);
    assert_eq!(code, 0, "{out}{err}");
    let remote: Value = serde_json::from_str(&out).unwrap();
    let (code, out, err) = momagraph(&["run", &p(BELIEF), "--world", &p(WORLD), "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let local: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(remote, local);
    assert_eq!(remote["status"], "success");
    let actions = remote["actions"].as_u64().unwrap() as usize;
    let log = server.log_with(": success", actions);
    let ran: Vec<&String> = log.iter().filter(|l| l.contains("request ")).collect();
    assert_eq!(ran.len(), actions, "{log:#?}");
    for (i, t) in remote["timeline"].as_array().unwrap().iter().enumerate() {
        let text = t["call"]["text"].as_str().unwrap();
        assert!(
            ran[i].contains(&format!("request {} ({text})", i + 1)),
            "{} vs {text}",
            ran[i]
        );
    }
    // The text form runs too, and says it reached the goal.
    let (code, out, _) = run_robot(&url, &tok, false);
    assert_eq!(code, 0);
    assert!(out.contains("success: goal reached"), "{out}");
}

#[test]
fn issue17_skill_server_with_failure_injection_is_the_simulator_run_with_the_same_seed() {
    // The first seed whose fail-rate-0.2 run on the simulator has a failed step.
    let failed = |r: &Value| {
        r["timeline"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|t| t["outcome"]["status"] == "failure")
            .count()
    };
    let (seed, local) = (0..20)
        .map(|seed| {
            let s = seed.to_string();
            let (code, out, err) = momagraph(&[
                "run",
                &p(BELIEF),
                "--world",
                &p(WORLD),
                "--seed",
                &s,
                "--fail-rate",
                "0.2",
                "--json",
            ]);
            assert_eq!(code, 0, "{out}{err}");
            (s, serde_json::from_str::<Value>(&out).unwrap())
        })
        .find(|(_, r)| failed(r) > 0)
        .expect("a seed in 0..20 with a failed step at fail rate 0.2");
    let tok = token_file("seeded", "cli-token-seeded");
    let server = Server::start_with(WORLD, &tok, &["--seed", &seed, "--fail-rate", "0.2"]);
    let (code, out, err) = run_robot(&format!("tcp://{}", server.addr), &tok, true);
    assert_eq!(code, 0, "{out}{err}");
    let remote: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(remote, local, "seed {seed}");
    let actions = remote["actions"].as_u64().unwrap() as usize;
    let log = server.log_with("request ", actions);
    let failures = log.iter().filter(|l| l.contains("): failure")).count();
    assert_eq!(failures, failed(&remote), "{log:#?}");
}

#[test]
fn issue17_run_with_a_wrong_token_is_refused_nothing_runs_and_the_token_is_not_logged() {
    let tok = token_file("right", "the-right-token-77");
    let wrong = token_file("wrong", "a-wrong-token-88");
    let server = Server::start(WORLD, &tok);
    let url = format!("tcp://{}", server.addr);
    let (code, out, _) = run_robot(&url, &wrong, true);
    assert_eq!(code, 1, "{out}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["error"]["code"], "robot-refused", "{v}");
    assert!(
        v["error"]["message"]
            .as_str()
            .unwrap()
            .contains("unauthorized"),
        "{v}"
    );
    let (code, _, err) = momagraph(&["run", &p(BELIEF), "--robot", &url]);
    assert_eq!(code, 1);
    assert!(err.contains("unauthorized"), "{err}");
    let log = server.log_with("refused", 2);
    let joined = log.join("\n");
    assert!(
        joined.contains("wrong token") && joined.contains("no token"),
        "{joined}"
    );
    assert!(!joined.contains("request "), "nothing executed: {joined}");
    assert!(
        !joined.contains("the-right-token-77") && !joined.contains("a-wrong-token-88"),
        "{joined}"
    );
}

#[test]
fn issue17_skill_server_usage_errors() {
    // Reachable from other hosts without a token.
    let (code, _, err) = momagraph(&["skill-server", "--world", &p(WORLD), "--bind", "0.0.0.0:0"]);
    assert_eq!(code, 1);
    assert!(err.contains("a token is required"), "{err}");
    let empty = token_file("empty", "");
    let (code, _, err) = momagraph(&[
        "skill-server",
        "--world",
        &p(WORLD),
        "--token-file",
        empty.to_str().unwrap(),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("the token file is empty"), "{err}");
    let (code, _, err) = momagraph(&["run", &p(BELIEF)]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = momagraph(&[
        "run",
        &p(BELIEF),
        "--world",
        &p(WORLD),
        "--robot",
        "tcp://127.0.0.1:9",
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = momagraph(&["run", &p(BELIEF), "--robot", "http://x:1"]);
    assert_eq!(code, 1);
    assert!(err.contains("not a robot address"), "{err}");
    // Nobody listens: a clear error, exit 1.
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = l.local_addr().unwrap().port();
    drop(l);
    let (code, _, err) = momagraph(&[
        "run",
        &p(BELIEF),
        "--robot",
        &format!("tcp://127.0.0.1:{port}"),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("cannot connect"), "{err}");
}

#[cfg(unix)]
#[test]
fn issue17_ctrl_c_cancels_the_running_skill_and_the_run_stops_safely() {
    let tok = token_file("ctrlc", "ctrl-c-token-5150");
    // Skills take twice their simulated time: the first one runs for seconds.
    let server = Server::start_with(WORLD, &tok, &["--time-scale", "2"]);
    let url = format!("tcp://{}", server.addr);
    let child = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(["run", &p(BELIEF), "--robot", &url, "--json", "--token-file"])
        .arg(&tok)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    server.log_with("opened session", 1);
    std::thread::sleep(Duration::from_millis(500));
    let killed = Command::new("kill")
        .args(["-s", "INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["status"], "safe-stop", "{v}");
    assert!(v["reason"].as_str().unwrap().contains("cancelled"), "{v}");
    assert_eq!(v["timeline"][0]["outcome"]["status"], "cancelled", "{v}");
    let log = server.log_with(": cancelled", 1);
    let ran: Vec<&String> = log.iter().filter(|l| l.contains("request ")).collect();
    assert_eq!(ran.len(), 1, "{log:#?}");
    assert!(ran[0].ends_with(": cancelled"), "{log:#?}");
}
