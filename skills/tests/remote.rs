//! The remote skill protocol over loopback (issue 17): every test asserts
//! what the robot side executed (the server's execution log, or what a
//! scripted server received).

#![cfg(feature = "remote")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

use momagraph_graph::json::to_canonical_json;
use momagraph_graph::{TaskGraph, load_graph};
use momagraph_skills::remote::{
    ConnectError, ExecRecord, MAX_MESSAGE_BYTES, RemoteAdapter, RemoteConfig, ServeError,
    ServerConfig, ServerHandle, serve,
};
use momagraph_skills::{
    Outcome, Primitive, Report, RunConfig, SimConfig, Simulator, SkillAdapter, SkillCall, Status,
    World, run,
};
use serde_json::{Value, json};

const TOKEN: &str = "tok-9f8e7d6c5b4a";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn world_files() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples/worlds"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

fn load(path: &Path) -> (World, TaskGraph) {
    let world = World::load(path).unwrap();
    let b = path
        .parent()
        .unwrap()
        .join(world.belief.as_deref().unwrap());
    let belief = load_graph(&b).unwrap();
    world.check_against(&belief).unwrap();
    (world, belief)
}

fn world(name: &str) -> (World, TaskGraph) {
    load(&root().join("examples/worlds").join(name))
}

fn local() -> TcpListener {
    TcpListener::bind("127.0.0.1:0").unwrap()
}

fn cfg_with_token() -> ServerConfig {
    ServerConfig {
        token: Some(TOKEN.into()),
        ..ServerConfig::default()
    }
}

fn paced(ms: u64) -> ServerConfig {
    ServerConfig {
        pace: Arc::new(move |_| Duration::from_millis(ms)),
        ..cfg_with_token()
    }
}

fn sim_server(name: &str, cfg: ServerConfig) -> (ServerHandle<Simulator>, TaskGraph, World) {
    let (w, belief) = world(name);
    let h = serve(
        local(),
        Simulator::new(w.clone(), SimConfig::default()),
        cfg,
    )
    .unwrap();
    (h, belief, w)
}

/// Fast time-outs for tests.
fn quick() -> RemoteConfig {
    RemoteConfig {
        connect_timeout: Duration::from_millis(500),
        heartbeat_interval: Duration::from_millis(50),
        heartbeat_timeout: Duration::from_millis(400),
        reconnect_attempts: 3,
        backoff_initial: Duration::from_millis(20),
        backoff_max: Duration::from_millis(100),
        cancel_grace: Duration::from_secs(2),
        ..RemoteConfig::default()
    }
}

fn url(addr: std::net::SocketAddr) -> String {
    format!("tcp://{addr}")
}

fn connect(addr: std::net::SocketAddr) -> RemoteAdapter {
    RemoteAdapter::connect(&url(addr), Some(TOKEN.into()), quick()).unwrap()
}

fn press(part: &str, n: usize) -> SkillCall {
    SkillCall {
        primitive: Primitive::Press { part: part.into() },
        skill: "press".into(),
        action: "switch-on".into(),
        target: None,
        part: Some(part.into()),
        edge: None,
        level: None,
        text: format!("call {n}"),
    }
}

fn report_value(r: &Report) -> Value {
    serde_json::to_value(r).unwrap()
}

// ---- raw protocol helpers -------------------------------------------------

struct Raw {
    s: TcpStream,
    r: BufReader<TcpStream>,
}

impl Raw {
    fn open(addr: std::net::SocketAddr) -> Raw {
        let s = TcpStream::connect(addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let r = BufReader::new(s.try_clone().unwrap());
        Raw { s, r }
    }
    fn send(&mut self, line: &str) {
        self.s.write_all(line.as_bytes()).unwrap();
        self.s.write_all(b"\n").unwrap();
    }
    fn recv(&mut self) -> Value {
        let mut l = String::new();
        let n = self.r.read_line(&mut l).unwrap();
        assert!(n > 0, "the server closed the connection");
        serde_json::from_str(&l).unwrap_or_else(|e| panic!("not JSON from the server: {e}: {l}"))
    }
    /// The next message that is not a progress report.
    fn recv_skip_progress(&mut self) -> Value {
        loop {
            let v = self.recv();
            if v["type"] != "progress" {
                return v;
            }
        }
    }
    fn closed(&mut self) -> bool {
        let mut l = String::new();
        matches!(self.r.read_line(&mut l), Ok(0) | Err(_))
    }
    fn hello(&mut self, token: &str) -> Value {
        self.send(
            &json!({"type": "hello", "version": 1, "token": token, "client": "raw"}).to_string(),
        );
        let w = self.recv();
        assert_eq!(w["type"], "welcome", "{w}");
        let c = self.recv();
        assert_eq!(c["type"], "capabilities", "{c}");
        w
    }
}

fn request_json(id: u64, part: &str) -> String {
    json!({"type": "request", "id": id, "skill": "press", "params": {"part": part},
           "step": {"action": "switch-on", "text": format!("press {part}")}, "timeout_s": 10})
    .to_string()
}

// ---- authentication and control -------------------------------------------

#[test]
fn issue17_wrong_or_missing_token_is_refused_and_nothing_executes() {
    let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", cfg_with_token());
    let addr = h.addr();
    for token in [None, Some("wrong-token-xyz".to_string())] {
        let e = RemoteAdapter::connect(&url(addr), token.clone(), quick()).unwrap_err();
        match &e {
            ConnectError::Refused { code, .. } => assert_eq!(code, "unauthorized", "{e}"),
            other => panic!("{token:?}: {other}"),
        }
        assert!(e.permanent());
    }
    // A raw client that ignores the refusal and sends a request anyway.
    let mut raw = Raw::open(addr);
    raw.send(
        &json!({"type": "hello", "version": 1, "token": "guess", "client": "intruder"}).to_string(),
    );
    let e = raw.recv();
    assert_eq!(e["code"], "unauthorized", "{e}");
    let _ = raw
        .s
        .write_all(format!("{}\n", request_json(1, "switch1")).as_bytes());
    assert!(
        raw.closed(),
        "the server closes the connection after a refusal"
    );
    assert!(h.executed().is_empty(), "{:?}", h.executed());
    let log = h.log().join("\n");
    assert!(log.contains("refused client \"intruder\""), "{log}");
    assert!(
        log.contains("wrong token") && log.contains("no token"),
        "{log}"
    );
    for secret in [TOKEN, "wrong-token-xyz", "guess"] {
        assert!(!log.contains(secret), "the log shows a token: {log}");
    }
    // The right token works.
    let mut ok = connect(addr);
    let o = ok.execute(&press("switch1", 1));
    assert!(
        matches!(o.status, Status::Success | Status::Failure { .. }),
        "{:?}",
        o.status
    );
    assert_eq!(h.executed().len(), 1);
}

#[test]
fn issue17_one_controlling_client_at_a_time() {
    let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", cfg_with_token());
    let a = connect(h.addr());
    let e = RemoteAdapter::connect(&url(h.addr()), Some(TOKEN.into()), quick()).unwrap_err();
    match &e {
        ConnectError::Refused { code, message, .. } => {
            assert_eq!(code, "busy");
            assert!(
                message.contains("one controlling client at a time"),
                "{message}"
            );
        }
        other => panic!("{other}"),
    }
    a.close();
    // After `bye` another client may take control.
    let mut b = {
        let mut tries = 0;
        loop {
            match RemoteAdapter::connect(&url(h.addr()), Some(TOKEN.into()), quick()) {
                Ok(b) => break b,
                Err(e) if tries < 50 => {
                    tries += 1;
                    let _ = e;
                    thread::sleep(Duration::from_millis(10));
                }
                Err(e) => panic!("{e}"),
            }
        }
    };
    b.execute(&press("switch1", 1));
    assert_eq!(h.executed().len(), 1);
    assert_eq!(h.sessions_made(), 2);
}

#[test]
fn issue17_a_server_reachable_from_other_hosts_requires_a_token() {
    let (w, _) = world("bathroom_t1_turn_on_light.json");
    let l = TcpListener::bind("0.0.0.0:0").unwrap();
    let e = serve(
        l,
        Simulator::new(w.clone(), SimConfig::default()),
        ServerConfig::default(),
    );
    assert!(
        matches!(e, Err(ServeError::TokenRequired { .. })),
        "{:?}",
        e.err()
    );
    let l = TcpListener::bind("0.0.0.0:0").unwrap();
    let h = serve(l, Simulator::new(w, SimConfig::default()), cfg_with_token()).unwrap();
    let port = h.addr().port();
    let c = RemoteAdapter::connect(
        &format!("tcp://127.0.0.1:{port}"),
        Some(TOKEN.into()),
        quick(),
    );
    assert!(c.is_ok(), "{:?}", c.err());
}

// ---- lost connections -------------------------------------------------------

#[derive(Clone, Copy, PartialEq, Eq)]
enum Fault {
    /// Forward the first request, then cut the connection.
    KillAfterRequest,
    /// Swallow the first request and cut the connection.
    DropRequest,
}

/// A TCP proxy that injects one fault into the first connection.
fn proxy(upstream: std::net::SocketAddr, fault: Fault) -> (std::net::SocketAddr, Arc<AtomicUsize>) {
    let l = local();
    let addr = l.local_addr().unwrap();
    let armed = Arc::new(AtomicBool::new(true));
    let conns = Arc::new(AtomicUsize::new(0));
    let c2 = Arc::clone(&conns);
    thread::spawn(move || {
        for client in l.incoming() {
            let Ok(client) = client else { continue };
            c2.fetch_add(1, Ordering::SeqCst);
            let Ok(server) = TcpStream::connect(upstream) else {
                continue;
            };
            let armed = Arc::clone(&armed);
            let (mut s_read, mut c_write) =
                (server.try_clone().unwrap(), client.try_clone().unwrap());
            thread::spawn(move || {
                let _ = std::io::copy(&mut s_read, &mut c_write);
                let _ = c_write.shutdown(Shutdown::Both);
            });
            thread::spawn(move || {
                let mut r = BufReader::new(client.try_clone().unwrap());
                let mut server = server;
                loop {
                    let mut l = String::new();
                    match r.read_line(&mut l) {
                        Ok(0) | Err(_) => break,
                        Ok(_) => {}
                    }
                    let is_request = l.contains("\"type\":\"request\"");
                    if is_request && armed.swap(false, Ordering::SeqCst) {
                        if fault == Fault::KillAfterRequest {
                            let _ = server.write_all(l.as_bytes());
                            thread::sleep(Duration::from_millis(50));
                        }
                        let _ = client.shutdown(Shutdown::Both);
                        let _ = server.shutdown(Shutdown::Both);
                        return;
                    }
                    if server.write_all(l.as_bytes()).is_err() {
                        break;
                    }
                }
                let _ = server.shutdown(Shutdown::Both);
            });
        }
    });
    (addr, conns)
}

#[test]
fn issue17_connection_killed_mid_skill_outcome_learned_and_executed_once() {
    let (h, _, w) = sim_server("bathroom_t1_turn_on_light.json", paced(300));
    let (p, conns) = proxy(h.addr(), Fault::KillAfterRequest);
    let mut c = connect(p);
    let call = press("switch1", 1);
    let o = c.execute(&call);
    // What the same simulator does with the same call, in process.
    let expected = Simulator::new(w, SimConfig::default()).execute(&call);
    assert_eq!(
        o, expected,
        "the outcome learned after reconnecting is the robot's"
    );
    let ex = h.executed();
    assert_eq!(ex.len(), 1, "{ex:?}");
    assert!(ex[0].executed && ex[0].id == 1);
    let st = c.stats();
    assert_eq!((st.reconnects, st.queries, st.resent), (1, 1, 0), "{st:?}");
    assert_eq!(conns.load(Ordering::SeqCst), 2);
    assert!(
        c.notes().iter().any(|n| n.contains("session resumed")),
        "{:?}",
        c.notes()
    );
    // The next call goes on in the same session.
    c.execute(&press("switch1", 2));
    assert_eq!(h.executed().len(), 2);
    assert_eq!(h.sessions_made(), 1);
}

#[test]
fn issue17_request_lost_on_the_way_is_sent_again_only_after_the_server_says_unknown() {
    let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", paced(50));
    let (p, _) = proxy(h.addr(), Fault::DropRequest);
    let mut c = connect(p);
    let o = c.execute(&press("switch1", 1));
    assert!(o.succeeded(), "{:?}", o.status);
    let ex = h.executed();
    assert_eq!(ex.len(), 1, "{ex:?}");
    let st = c.stats();
    assert_eq!((st.reconnects, st.queries, st.resent), (1, 1, 1), "{st:?}");
}

/// A server that answers the first hello and heartbeats until the first
/// request, then reads everything and says nothing more (a robot computer
/// that hangs in the middle of a skill); later connections get no answer at
/// all. Keeps what it received.
fn silent_server() -> (std::net::SocketAddr, Arc<Mutex<Vec<Value>>>) {
    let l = local();
    let addr = l.local_addr().unwrap();
    let got = Arc::new(Mutex::new(Vec::new()));
    let g = Arc::clone(&got);
    let quiet = Arc::new(AtomicBool::new(false));
    thread::spawn(move || {
        let mut first = true;
        for s in l.incoming() {
            let Ok(s) = s else { continue };
            let greet = std::mem::replace(&mut first, false);
            let g = Arc::clone(&g);
            let quiet = Arc::clone(&quiet);
            thread::spawn(move || {
                let mut w = s.try_clone().unwrap();
                let r = BufReader::new(s);
                for line in r.lines() {
                    let Ok(line) = line else { break };
                    let v: Value = serde_json::from_str(&line).unwrap_or(Value::Null);
                    if v["type"] == "request" {
                        quiet.store(true, Ordering::SeqCst);
                    }
                    if greet && v["type"] == "heartbeat" && !quiet.load(Ordering::SeqCst) {
                        let _ = writeln!(w, "{}", json!({"type": "heartbeat", "seq": v["seq"]}));
                    }
                    if greet && v["type"] == "hello" {
                        let caps: Vec<Value> = [
                            "navigate", "press", "rotate", "pull", "push", "grasp", "insert",
                            "place",
                        ]
                        .iter()
                        .map(|n| json!({"name": n, "params": {}}))
                        .collect();
                        let _ = writeln!(
                            w,
                            "{}",
                            json!({"type": "welcome", "version": 1, "session": "s1", "resumed": false, "idle_timeout_s": 60})
                        );
                        let _ = writeln!(w, "{}", json!({"type": "capabilities", "skills": caps}));
                    }
                    g.lock().unwrap().push(v);
                }
            });
        }
    });
    (addr, got)
}

#[test]
fn issue17_server_that_stops_answering_heartbeat_time_out_and_safe_stop() {
    let (addr, got) = silent_server();
    let mut c = connect(addr);
    let (_, belief) = world("bathroom_t1_turn_on_light.json");
    let r = run(belief, "belief", &mut c, &RunConfig::default()).unwrap();
    assert!(!r.success);
    let why = r.reason.clone().unwrap();
    assert!(
        why.contains("heartbeat time-out") && why.contains("outcome is unknown"),
        "{why}"
    );
    let last = r.timeline.last().unwrap();
    assert!(
        matches!(last.outcome, Status::Unknown { .. }),
        "{:?}",
        last.outcome
    );
    assert_eq!(r.steps, 1);
    let got = got.lock().unwrap();
    let count = |t: &str| got.iter().filter(|v| v["type"] == t).count();
    assert_eq!(count("request"), 1, "the request was never sent twice");
    assert!(
        count("hello") >= 2,
        "it tried to reconnect: {}",
        count("hello")
    );
    assert!(count("heartbeat") >= 1);
}

/// Restarts the server (same port, same simulated world: a robot computer
/// whose server process restarts) after `after` calls.
struct Restarting {
    inner: RemoteAdapter,
    server: Option<ServerHandle<Simulator>>,
    addr: std::net::SocketAddr,
    after: usize,
    calls: usize,
    logs: Vec<ExecRecord>,
}

impl Restarting {
    fn restart(&mut self) {
        let old = self.server.take().unwrap();
        self.logs.extend(old.executed());
        let sim = old.shutdown().unwrap();
        let l = TcpListener::bind(self.addr).unwrap();
        self.server = Some(serve(l, sim, cfg_with_token()).unwrap());
        // A real restart takes far longer than the client's reader needs to
        // see the old connection close; without a pause, a loaded machine
        // can send the next request into the closed connection first, and
        // the client then (rightly) stops with an unknown outcome.
        std::thread::sleep(std::time::Duration::from_millis(300));
    }
}

impl SkillAdapter for Restarting {
    fn execute(&mut self, call: &SkillCall) -> Outcome {
        let o = self.inner.execute(call);
        self.calls += 1;
        if self.calls == self.after {
            self.restart();
        }
        o
    }
}

#[test]
fn issue17_server_restarted_between_steps_continues_and_never_repeats_a_step() {
    let (h, belief, w) = sim_server("living_room_t3_watch_tv_power_strip.json", cfg_with_token());
    let addr = h.addr();
    let mut a = Restarting {
        inner: connect(addr),
        server: Some(h),
        addr,
        after: 3,
        calls: 0,
        logs: Vec::new(),
    };
    let r = run(belief.clone(), "belief", &mut a, &RunConfig::default()).unwrap();
    let last = a.server.take().unwrap();
    a.logs.extend(last.executed());
    let sim = last.shutdown().unwrap();
    assert!(r.success, "{:?}", r.reason);
    assert!(sim.goal_reached(r.belief.goal.as_deref().unwrap_or_default()));
    // Exactly the timeline's steps ran, each once, in order.
    let ran: Vec<&str> = a.logs.iter().map(|e| e.text.as_str()).collect();
    let planned: Vec<&str> = r.timeline.iter().map(|t| t.call.text.as_str()).collect();
    assert_eq!(ran, planned);
    let sessions: std::collections::BTreeSet<&str> =
        a.logs.iter().map(|e| e.session.as_str()).collect();
    assert_eq!(sessions.len(), 2, "{sessions:?}");
    assert!(
        a.inner.notes().iter().any(|n| n.contains("new session")),
        "{:?}",
        a.inner.notes()
    );
    // And the run is the one the simulator gives in process.
    let mut sim = Simulator::new(w, SimConfig::default());
    let local = run(belief, "belief", &mut sim, &RunConfig::default()).unwrap();
    assert_eq!(report_value(&r), report_value(&local));
}

#[test]
fn issue17_server_restarted_during_a_skill_outcome_unknown_safe_stop_not_resent() {
    let (h, belief, _) = sim_server("bathroom_t1_turn_on_light.json", paced(300));
    let addr = h.addr();
    let slot = Arc::new(Mutex::new(h));
    let s2 = Arc::clone(&slot);
    let restarted = thread::spawn(move || {
        // Wait until the first request runs, then restart the server.
        while s2.lock().unwrap().running().is_none() {
            thread::sleep(Duration::from_millis(5));
        }
        let mut old = s2.lock().unwrap();
        old.stop();
        let (w, _) = world("bathroom_t1_turn_on_light.json");
        let l = TcpListener::bind(addr).unwrap();
        serve(l, Simulator::new(w, SimConfig::default()), paced(300)).unwrap()
    });
    let cfg = RemoteConfig {
        reconnect_attempts: 30,
        ..quick()
    };
    let mut c = RemoteAdapter::connect(&url(addr), Some(TOKEN.into()), cfg).unwrap();
    let r = run(belief, "belief", &mut c, &RunConfig::default()).unwrap();
    let second = restarted.join().unwrap();
    assert!(!r.success);
    let why = r.reason.unwrap();
    assert!(
        why.contains("new session") && why.contains("not re-sent"),
        "{why}"
    );
    let first = slot.lock().unwrap().executed();
    assert_eq!(first.len(), 1, "{first:?}");
    assert!(
        first[0].executed,
        "the skill ran to its end on the old server"
    );
    assert!(
        second.executed().is_empty(),
        "nothing was re-sent: {:?}",
        second.executed()
    );
}

// ---- cancel and time-outs ---------------------------------------------------

#[test]
fn issue17_interrupt_cancels_the_running_skill_and_the_run_stops() {
    let (h, belief, _) = sim_server("bathroom_t1_turn_on_light.json", paced(3000));
    let h = Arc::new(h);
    let flag = Arc::new(AtomicBool::new(false));
    let cfg = RemoteConfig {
        interrupt: Some(Arc::clone(&flag)),
        ..quick()
    };
    let mut c = RemoteAdapter::connect(&url(h.addr()), Some(TOKEN.into()), cfg).unwrap();
    let (f2, h2) = (Arc::clone(&flag), Arc::clone(&h));
    thread::spawn(move || {
        while h2.running().is_none() {
            thread::sleep(Duration::from_millis(5));
        }
        thread::sleep(Duration::from_millis(100));
        f2.store(true, Ordering::SeqCst);
    });
    let r = run(belief, "belief", &mut c, &RunConfig::default()).unwrap();
    assert!(!r.success);
    assert!(
        r.reason.as_deref().unwrap().contains("cancelled"),
        "{:?}",
        r.reason
    );
    let ex = h.executed();
    assert_eq!(ex.len(), 1);
    assert_eq!(
        (ex[0].status.as_str(), ex[0].executed),
        ("cancelled", false)
    );
    assert_eq!(c.stats().cancels, 1);
}

#[test]
fn issue17_request_time_out_is_a_failure_the_executor_can_retry() {
    let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", paced(2000));
    let cfg = RemoteConfig {
        request_timeout: Duration::from_millis(200),
        ..quick()
    };
    let mut c = RemoteAdapter::connect(&url(h.addr()), Some(TOKEN.into()), cfg).unwrap();
    let o = c.execute(&press("switch1", 1));
    match &o.status {
        Status::Failure { reason } => assert!(reason.contains("timed out"), "{reason}"),
        other => panic!("{other:?}"),
    }
    let ex = h.executed();
    assert_eq!((ex[0].status.as_str(), ex[0].executed), ("timeout", false));
}

// ---- bad messages -------------------------------------------------------------

#[test]
fn issue17_malformed_oversized_and_out_of_order_messages_to_the_server() {
    let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", paced(200));
    let mut raw = Raw::open(h.addr());
    let code = |raw: &mut Raw, line: &str| {
        raw.send(line);
        let v = raw.recv_skip_progress();
        assert_eq!(v["type"], "error", "{line} -> {v}");
        v["code"].as_str().unwrap().to_string()
    };
    assert_eq!(code(&mut raw, "not json"), "malformed");
    assert_eq!(code(&mut raw, "[1, 2]"), "malformed");
    assert_eq!(code(&mut raw, "{\"no\": \"type\"}"), "malformed");
    let huge = format!(
        "{{\"type\": \"hello\", \"pad\": \"{}\"}}",
        "x".repeat(MAX_MESSAGE_BYTES + 10)
    );
    assert_eq!(code(&mut raw, &huge), "too-large");
    assert_eq!(code(&mut raw, &request_json(1, "switch1")), "hello-first");
    assert_eq!(
        code(&mut raw, "{\"type\": \"result\", \"id\": 1}"),
        "unexpected"
    );
    assert_eq!(code(&mut raw, "{\"type\": \"teleport\"}"), "unknown-type");
    raw.s.write_all(b"\xff\xfe\n").unwrap();
    assert_eq!(raw.recv()["code"], "not-utf8");
    assert_eq!(
        code(&mut raw, "{\"type\": \"hello\", \"version\": \"one\"}"),
        "malformed"
    );
    raw.hello(TOKEN);
    assert_eq!(
        code(
            &mut raw,
            &json!({"type": "hello", "version": 1, "token": TOKEN}).to_string()
        ),
        "already-greeted"
    );
    let bad = json!({"type": "request", "id": 1, "skill": "press", "params": {"part": 7}});
    assert_eq!(code(&mut raw, &bad.to_string()), "bad-params");
    let bad =
        json!({"type": "request", "id": 1, "skill": "press", "params": {"part": "x", "force": 9}});
    assert_eq!(code(&mut raw, &bad.to_string()), "bad-params");
    let bad = json!({"type": "request", "id": 1, "skill": "fly", "params": {}});
    assert_eq!(code(&mut raw, &bad.to_string()), "unknown-skill");
    let bad = json!({"type": "request", "id": 0, "skill": "press", "params": {"part": "x"}});
    assert_eq!(code(&mut raw, &bad.to_string()), "malformed");
    assert_eq!(
        code(&mut raw, "{\"type\": \"cancel\", \"id\": 99}"),
        "unknown-id"
    );
    // One request runs; a second one meanwhile is refused.
    raw.send(&request_json(5, "switch1"));
    assert_eq!(code(&mut raw, &request_json(6, "switch1")), "in-progress");
    let res = raw.recv_skip_progress();
    assert_eq!(
        (res["type"].as_str(), res["id"].as_u64()),
        (Some("result"), Some(5)),
        "{res}"
    );
    assert_eq!(code(&mut raw, &request_json(5, "switch1")), "stale-id");
    assert_eq!(code(&mut raw, &request_json(3, "switch1")), "stale-id");
    raw.send("{\"type\": \"query\", \"id\": 5}");
    let q = raw.recv();
    assert_eq!(
        (q["type"].as_str(), q["replay"].as_bool()),
        (Some("result"), Some(true)),
        "{q}"
    );
    assert_eq!(q["outcome"], res["outcome"]);
    raw.send("{\"type\": \"query\", \"id\": 6}");
    assert_eq!(raw.recv()["type"], "unknown");
    raw.send("{\"type\": \"heartbeat\", \"seq\": 42}");
    assert_eq!(raw.recv(), json!({"type": "heartbeat", "seq": 42}));
    // Acknowledging 5 makes the server forget it.
    raw.send(&json!({"type": "request", "id": 7, "skill": "press", "params": {"part": "switch1"}, "ack": 5}).to_string());
    assert_eq!(raw.recv_skip_progress()["id"], 7);
    raw.send("{\"type\": \"query\", \"id\": 5}");
    assert_eq!(raw.recv()["type"], "forgotten");
    assert_eq!(h.remembered(), 1);
    let ex: Vec<u64> = h.executed().iter().map(|e| e.id).collect();
    assert_eq!(ex, [5, 7], "only the two valid requests ran");
    assert!(
        h.max_buffered() <= MAX_MESSAGE_BYTES + 8192,
        "{}",
        h.max_buffered()
    );
}

/// A scripted server that answers the first request with garbage, an
/// oversized line and a result for another request, then the real result.
#[test]
fn issue17_malformed_oversized_and_out_of_order_messages_to_the_client() {
    let l = local();
    let addr = l.local_addr().unwrap();
    let got = Arc::new(Mutex::new(Vec::<Value>::new()));
    let g = Arc::clone(&got);
    thread::spawn(move || {
        let (s, _) = l.accept().unwrap();
        let mut w = s.try_clone().unwrap();
        for line in BufReader::new(s).lines() {
            let Ok(line) = line else { break };
            let v: Value = serde_json::from_str(&line).unwrap();
            match v["type"].as_str() {
                Some("hello") => {
                    writeln!(
                        w,
                        "{}",
                        json!({"type": "welcome", "version": 1, "session": "s", "resumed": false})
                    )
                    .unwrap();
                    writeln!(
                        w,
                        "{}",
                        json!({"type": "capabilities", "skills": [{"name": "press"}]})
                    )
                    .unwrap();
                }
                Some("request") => {
                    let id = v["id"].as_u64().unwrap();
                    writeln!(w, "this is not json").unwrap();
                    writeln!(w, "{}", "y".repeat(MAX_MESSAGE_BYTES + 1)).unwrap();
                    writeln!(
                        w,
                        "{}",
                        json!({"type": "result", "id": id + 100, "outcome": {"status": "success"}})
                    )
                    .unwrap();
                    writeln!(w, "{}", json!({"type": "warp"})).unwrap();
                    writeln!(
                        w,
                        "{}",
                        json!({"type": "progress", "id": id, "fraction": 7})
                    )
                    .unwrap();
                    writeln!(w, "{}", json!({"type": "result", "id": id, "outcome": {"status": "failure", "reason": "the switch is jammed"},
                        "observation": {"states": {"light": {"power": "off"}}}, "duration_s": 1.5})).unwrap();
                }
                _ => {}
            }
            g.lock().unwrap().push(v);
        }
    });
    let mut c = RemoteAdapter::connect(&url(addr), None, quick()).unwrap();
    let o = c.execute(&press("switch1", 1));
    assert_eq!(
        o.status,
        Status::Failure {
            reason: "the switch is jammed".into()
        }
    );
    assert_eq!(o.duration_s, 1.5);
    assert_eq!(
        o.observation.states["light"].power,
        Some(momagraph_graph::OnOff::Off)
    );
    thread::sleep(Duration::from_millis(100));
    let codes: Vec<String> = got
        .lock()
        .unwrap()
        .iter()
        .filter(|v| v["type"] == "error")
        .map(|v| v["code"].as_str().unwrap().to_string())
        .collect();
    let mut codes = codes;
    codes.sort();
    assert_eq!(
        codes,
        [
            "malformed",
            "malformed",
            "too-large",
            "unknown-id",
            "unknown-type"
        ]
    );
    assert_eq!(c.stats().requests, 1);
}

mod arbitrary_bytes {
    use proptest::prelude::*;

    use super::*;

    fn server() -> &'static ServerHandle<Simulator> {
        static S: std::sync::OnceLock<ServerHandle<Simulator>> = std::sync::OnceLock::new();
        S.get_or_init(|| sim_server("bathroom_t1_turn_on_light.json", cfg_with_token()).0)
    }

    fn bytes() -> impl Strategy<Value = Vec<u8>> {
        let fragments = prop::sample::select(vec![
            b"{\"type\":\"hello\",\"version\":1,\"token\":\"x\"}\n".to_vec(),
            b"{\"type\":\"request\",\"id\":1,\"skill\":\"press\",\"params\":{\"part\":\"switch1\"}}\n".to_vec(),
            b"{\"type\":\"query\",\"id\":1}\n".to_vec(),
            b"{\"type\":\"heartbeat\"}\n".to_vec(),
            b"\n".to_vec(),
            b"{".to_vec(),
            b"\xff".to_vec(),
        ]);
        prop::collection::vec(
            prop_oneof![prop::collection::vec(any::<u8>(), 0..200), fragments],
            0..12,
        )
        .prop_map(|parts| parts.concat())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        #[test]
        fn issue17_arbitrary_bytes_get_errors_never_a_crash_or_an_execution(input in bytes()) {
            let h = server();
            let mut s = TcpStream::connect(h.addr()).unwrap();
            s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
            let _ = s.write_all(&input);
            let _ = s.shutdown(Shutdown::Write);
            let mut out = String::new();
            let _ = BufReader::new(&s).read_to_string(&mut out);
            // Complete lines only (a reset connection may cut the last one).
            let complete = out.rfind('\n').map_or("", |i| &out[..i]);
            for line in complete.lines() {
                let v: Value = serde_json::from_str(line).unwrap();
                let t = v["type"].as_str().unwrap();
                prop_assert!(["error", "heartbeat"].contains(&t), "{}", line);
            }
            prop_assert!(h.executed().is_empty());
        }
    }

    #[test]
    fn issue17_the_server_still_serves_after_arbitrary_bytes() {
        let (h, _, _) = sim_server("bathroom_t1_turn_on_light.json", cfg_with_token());
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        for _ in 0..20 {
            let junk: Vec<u8> = (0..500)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    (x >> 24) as u8
                })
                .collect();
            let mut s = TcpStream::connect(h.addr()).unwrap();
            let _ = s.write_all(&junk);
        }
        for junk in [
            &b"\x00\x01\x02"[..],
            b"{{{{{{{{",
            b"{\"type\":\"hello\",\"version\":1}\n\xff\n",
        ] {
            let mut s = TcpStream::connect(h.addr()).unwrap();
            s.write_all(junk).unwrap();
        }
        let mut tries = 0;
        let mut c = loop {
            match RemoteAdapter::connect(&url(h.addr()), Some(TOKEN.into()), quick()) {
                Ok(c) => break c,
                Err(e) if tries < 100 => {
                    tries += 1;
                    let _ = e;
                    thread::sleep(Duration::from_millis(20));
                }
                Err(e) => panic!("{e}"),
            }
        };
        assert!(c.execute(&press("switch1", 1)).succeeded());
    }
}

// ---- soak -----------------------------------------------------------------------

/// Counts calls; each outcome carries its call number back.
struct Counter {
    seen: Arc<Mutex<Vec<usize>>>,
}

impl SkillAdapter for Counter {
    fn execute(&mut self, call: &SkillCall) -> Outcome {
        let n: usize = call.text.trim_start_matches("call ").parse().unwrap_or(0);
        self.seen.lock().unwrap().push(n);
        Outcome {
            status: Status::Success,
            observation: Default::default(),
            duration_s: n as f64,
        }
    }
}

#[test]
fn issue17_soak_10000_calls_over_one_connection_none_lost_or_duplicated() {
    let seen = Arc::new(Mutex::new(Vec::new()));
    let counter = Arc::new(AtomicUsize::new(0));
    let c2 = Arc::clone(&counter);
    let cfg = ServerConfig {
        // Random small delays: 0 to 200 µs, from a fixed-seed generator.
        pace: Arc::new(move |_| {
            let i = c2.fetch_add(1, Ordering::SeqCst) as u64;
            let x = i
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            Duration::from_micros((x >> 33) % 200)
        }),
        ..cfg_with_token()
    };
    let h = serve(
        local(),
        Counter {
            seen: Arc::clone(&seen),
        },
        cfg,
    )
    .unwrap();
    let mut c = connect(h.addr());
    const N: usize = 10_000;
    for n in 1..=N {
        let o = c.execute(&press("b", n));
        assert!(o.succeeded(), "call {n}: {:?}", o.status);
        assert_eq!(o.duration_s, n as f64, "call {n} got another call's result");
        if n % 1000 == 0 {
            assert!(
                h.remembered() <= 2,
                "{} outcomes remembered",
                h.remembered()
            );
        }
    }
    let seen = seen.lock().unwrap().clone();
    assert_eq!(
        seen,
        (1..=N).collect::<Vec<_>>(),
        "each call ran once, in order"
    );
    let ids: Vec<u64> = h.executed().iter().map(|e| e.id).collect();
    assert_eq!(ids, (1..=N as u64).collect::<Vec<_>>());
    assert!(h.max_remembered() <= 2, "{}", h.max_remembered());
    assert!(h.max_buffered() < 8192, "{}", h.max_buffered());
    let st = c.stats();
    assert_eq!(
        (st.requests, st.reconnects, st.resent),
        (N as u64, 0, 0),
        "{st:?}"
    );
    assert_eq!(h.sessions_made(), 1);
}

// ---- the example worlds ----------------------------------------------------------

/// Which server a sweep run goes through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Via {
    /// `serve` over the simulator (what `momagraph skill-server` runs).
    Rust,
    /// `examples/robot/skill_server.py --world`.
    Python,
}

/// Runs of one server at one fail rate.
#[derive(Debug, Default)]
struct Tally {
    runs: usize,
    ok: usize,
    actions: usize,
    retries: usize,
    equal: usize,
    problems: Vec<String>,
}

/// One run through a server: the report and the texts of the steps the
/// server executed, in order, and (Rust) whether the truth reached the goal.
fn run_via(
    via: Via,
    f: &Path,
    w: &World,
    belief: &TaskGraph,
    sc: SimConfig,
    dir: &Path,
) -> (Report, Vec<String>, Option<bool>) {
    match via {
        Via::Rust => {
            let h = serve(local(), Simulator::new(w.clone(), sc), cfg_with_token()).unwrap();
            let mut c = connect(h.addr());
            let r = run(belief.clone(), "belief", &mut c, &RunConfig::default()).unwrap();
            c.close();
            let ex = h.executed();
            assert!(ex.iter().all(|e| e.executed), "{ex:?}");
            let texts = ex.into_iter().map(|e| e.text).collect();
            let truth = h.shutdown().unwrap();
            let reached = truth.goal_reached(r.belief.goal.as_deref().unwrap_or_default());
            (r, texts, Some(reached))
        }
        Via::Python => {
            let tag = format!("s{}-p{}", sc.seed, sc.fail_rate);
            let extra = [
                "--seed".to_string(),
                sc.seed.to_string(),
                "--fail-rate".to_string(),
                sc.fail_rate.to_string(),
            ];
            let py = python::start(f, dir, &tag, &extra);
            let mut c = connect(py.addr);
            let r = run(belief.clone(), "belief", &mut c, &RunConfig::default()).unwrap();
            c.close();
            let texts = python::executed(&py.log)
                .iter()
                .map(|e| e["text"].as_str().unwrap().to_string())
                .collect();
            (r, texts, None)
        }
    }
}

/// Every world in `examples/worlds/` at each `(fail rate, seeds)` through
/// each server, against the in-process run with the same seed: the same
/// report and belief graph, each step executed once on the server, and the
/// closed-loop criteria (checked by the caller on the tallies).
fn sweep(vias: &[Via], plan: &[(f64, std::ops::Range<u64>)]) -> Vec<((Via, f64), Tally)> {
    let files = world_files();
    assert!(files.len() >= 25, "{} worlds", files.len());
    // One folder per sweep: tests run in parallel and each removes its own.
    static SWEEPS: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "momagraph-sweep-{}-{}",
        std::process::id(),
        SWEEPS.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let mut tallies: Vec<((Via, f64), Tally)> = Vec::new();
    for &via in vias {
        for (p, _) in plan {
            tallies.push(((via, *p), Tally::default()));
        }
    }
    for f in &files {
        let (w, belief) = load(f);
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let mut bound = w.max_actions;
        for (fail_rate, seeds) in plan {
            for seed in seeds.clone() {
                let sc = SimConfig {
                    seed,
                    fail_rate: *fail_rate,
                    ..SimConfig::default()
                };
                let mut sim = Simulator::new(w.clone(), sc);
                let local = run(belief.clone(), "belief", &mut sim, &RunConfig::default()).unwrap();
                let local_reached =
                    sim.goal_reached(local.belief.goal.as_deref().unwrap_or_default());
                if *fail_rate == 0.0 && bound.is_none() {
                    // Belief and truth agree: exactly the first plan's steps.
                    bound = Some(local.first_plan.len());
                }
                for &via in vias {
                    let here = format!("{via:?} {name} seed {seed} p={fail_rate}");
                    let (remote, texts, reached) = run_via(via, f, &w, &belief, sc, &dir);
                    let t = &mut tallies
                        .iter_mut()
                        .find(|(k, _)| *k == (via, *fail_rate))
                        .unwrap()
                        .1;
                    t.runs += 1;
                    t.actions += remote.actions;
                    t.retries += remote
                        .timeline
                        .iter()
                        .filter(|e| matches!(e.outcome, Status::Failure { .. }))
                        .count();
                    if report_value(&remote) != report_value(&local)
                        || to_canonical_json(&remote.belief) != to_canonical_json(&local.belief)
                    {
                        t.problems.push(format!(
                            "{here}: the report differs from the in-process run"
                        ));
                    } else {
                        t.equal += 1;
                    }
                    let planned: Vec<&str> = remote
                        .timeline
                        .iter()
                        .map(|e| e.call.text.as_str())
                        .collect();
                    if texts != planned {
                        t.problems.push(format!(
                            "{here}: the server executed {texts:?}, the run made {planned:?}"
                        ));
                    }
                    if remote.success && reached.unwrap_or(local_reached) {
                        t.ok += 1;
                    } else if *fail_rate == 0.0 {
                        t.problems
                            .push(format!("{here}: failed: {:?}", remote.reason));
                    }
                    if *fail_rate == 0.0 {
                        if let Some(b) = bound.filter(|&b| remote.actions > b) {
                            t.problems
                                .push(format!("{here}: {} actions, bound {b}", remote.actions));
                        }
                    }
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    tallies
}

/// The closed-loop criteria on a sweep: every run equal to its in-process
/// run and executed once; 100% success within the bound at fail rate 0;
/// at least 95% at fail rate 0.1.
fn check_sweep(tallies: &[((Via, f64), Tally)]) {
    let mut problems = Vec::new();
    for ((via, p), t) in tallies {
        problems.extend(t.problems.iter().cloned());
        if *p == 0.0 {
            assert_eq!(t.ok, t.runs, "{via:?} p=0: {problems:#?}");
        } else {
            assert!(
                t.ok * 100 >= t.runs * 95,
                "{via:?} p={p}: {}/{}",
                t.ok,
                t.runs
            );
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

fn print_sweep(tallies: &[((Via, f64), Tally)]) {
    println!(
        "| server | fail rate | runs | successes | mean actions | mean retries | equal to in process |"
    );
    println!("|---|---|---|---|---|---|---|");
    for ((via, p), t) in tallies {
        let n = t.runs.max(1) as f64;
        println!(
            "| {via:?} | {p} | {} | {} | {:.2} | {:.2} | {} |",
            t.runs,
            t.ok,
            t.actions as f64 / n,
            t.retries as f64 / n,
            t.equal
        );
    }
}

/// The deterministic subset run by `cargo test`: every world at seed 0
/// fail-free and seeds 0 and 1 at fail rate 0.1.
const SUBSET: [(f64, std::ops::Range<u64>); 2] = [(0.0, 0..1), (0.1, 0..2)];

#[test]
fn issue17_every_example_world_runs_through_the_rust_server_as_in_process() {
    let t = sweep(&[Via::Rust], &SUBSET);
    print_sweep(&t);
    check_sweep(&t);
}

#[test]
#[cfg_attr(
    not(momagraph_python),
    ignore = "python3 not found on PATH (MOMAGRAPH_REQUIRE_PEERS=1 makes this a failure)"
)]
fn issue17_every_example_world_runs_through_the_python_server_as_in_process() {
    let t = sweep(&[Via::Python], &SUBSET);
    print_sweep(&t);
    check_sweep(&t);
}

/// The closed-loop sweep of issue 14 through both servers: every world,
/// seeds 0..9, fail rates 0 and 0.1 (`scripts/remote-sweep.sh` runs it and
/// prints the table).
#[test]
#[ignore = "the full sweep (a few minutes): scripts/remote-sweep.sh"]
fn issue17_full_sweep_every_world_10_seeds_both_servers() {
    let t = sweep(&[Via::Rust, Via::Python], &[(0.0, 0..10), (0.1, 0..10)]);
    print_sweep(&t);
    check_sweep(&t);
}

// ---- the Python reference server ----------------------------------------------

mod python {
    use std::process::{Child, Command, Stdio};

    use super::*;

    pub(super) struct Py {
        child: Child,
        pub(super) addr: std::net::SocketAddr,
        pub(super) log: PathBuf,
    }

    impl Drop for Py {
        fn drop(&mut self) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }

    pub(super) fn start(world: &Path, dir: &Path, tag: &str, extra: &[String]) -> Py {
        let stem = world.file_stem().unwrap().to_string_lossy().into_owned();
        let mut args = vec!["--world".to_string(), world.display().to_string()];
        args.extend(extra.iter().cloned());
        launch(
            &root().join("examples/robot/skill_server.py"),
            dir,
            &format!("{stem}-{tag}"),
            &args,
        )
    }

    /// Runs a server script (the reference server or a wrapper of it) with
    /// the test token, a free loopback port and a log named after `tag`.
    fn launch(script: &Path, dir: &Path, tag: &str, args: &[String]) -> Py {
        let token = dir.join("token");
        std::fs::write(&token, format!("{TOKEN}\n")).unwrap();
        let log = dir.join(format!("{tag}.log"));
        let mut child = Command::new("python3")
            .arg(script)
            .arg("--token-file")
            .arg(&token)
            .arg("--bind")
            .arg("127.0.0.1:0")
            .arg("--log")
            .arg(&log)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("python3 runs");
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let addr = first
            .trim()
            .strip_prefix("listening on ")
            .unwrap_or_else(|| panic!("unexpected first line {first:?}"))
            .parse()
            .unwrap();
        Py { child, addr, log }
    }

    pub(super) fn executed(log: &Path) -> Vec<Value> {
        std::fs::read_to_string(log)
            .unwrap_or_default()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }

    #[test]
    #[cfg_attr(
        not(momagraph_python),
        ignore = "python3 not found on PATH (MOMAGRAPH_REQUIRE_PEERS=1 makes this a failure)"
    )]
    fn issue17_python_server_refuses_a_wrong_token_and_survives_bad_messages() {
        let dir = std::env::temp_dir().join(format!("momagraph-py2-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = root().join("examples/worlds/bathroom_t1_turn_on_light.json");
        let py = start(&f, &dir, "bad", &[]);
        let e = RemoteAdapter::connect(&url(py.addr), Some("nope".into()), quick()).unwrap_err();
        assert_eq!(e.code(), "unauthorized", "{e}");
        let mut raw = Raw::open(py.addr);
        raw.send("not json");
        assert_eq!(raw.recv()["code"], "malformed");
        let huge = "z".repeat(MAX_MESSAGE_BYTES + 5);
        raw.send(&huge);
        assert_eq!(raw.recv()["code"], "too-large");
        assert_eq!(
            {
                raw.send(&request_json(1, "switch1"));
                raw.recv()["code"].clone()
            },
            "hello-first"
        );
        raw.hello(TOKEN);
        raw.send(
            &json!({"type": "request", "id": 1, "skill": "press", "params": {"part": 3}})
                .to_string(),
        );
        assert_eq!(raw.recv()["code"], "bad-params");
        raw.send(&request_json(2, "switch1"));
        let r = raw.recv_skip_progress();
        assert_eq!(
            (r["type"].as_str(), r["id"].as_u64()),
            (Some("result"), Some(2)),
            "{r}"
        );
        raw.send(&request_json(2, "switch1"));
        assert_eq!(raw.recv()["code"], "stale-id");
        raw.send("{\"type\": \"query\", \"id\": 2}");
        assert_eq!(raw.recv()["replay"], true);
        drop(raw);
        assert_eq!(executed(&py.log).len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }

    fn timed_request(id: u64, part: &str, timeout_s: f64) -> String {
        json!({"type": "request", "id": id, "skill": "press", "params": {"part": part},
               "step": {"action": "switch-on", "text": format!("press {part} #{id}")},
               "timeout_s": timeout_s})
        .to_string()
    }

    #[test]
    #[cfg_attr(
        not(momagraph_python),
        ignore = "python3 not found on PATH (MOMAGRAPH_REQUIRE_PEERS=1 makes this a failure)"
    )]
    fn issue17_python_server_times_out_and_cancels_during_simulated_motion() {
        let dir = std::env::temp_dir().join(format!("momagraph-py3-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = root().join("examples/worlds/bathroom_t1_turn_on_light.json");
        // A press takes 1.5 s of simulated motion before its effect.
        let py = start(&f, &dir, "motion", &["--time-scale".into(), "1".into()]);
        let mut raw = Raw::open(py.addr);
        raw.hello(TOKEN);
        let t = std::time::Instant::now();
        raw.send(&timed_request(1, "switch1", 0.3));
        let r = raw.recv_skip_progress();
        assert_eq!(r["outcome"]["status"], "timeout", "{r}");
        assert!(
            t.elapsed() < Duration::from_millis(1400),
            "{:?}",
            t.elapsed()
        );
        raw.send("{\"type\": \"query\", \"id\": 1}");
        assert_eq!(raw.recv()["outcome"]["status"], "timeout");
        raw.send(&timed_request(2, "switch1", 10.0));
        thread::sleep(Duration::from_millis(200));
        raw.send("{\"type\": \"cancel\", \"id\": 2}");
        let r = raw.recv_skip_progress();
        assert_eq!(r["outcome"]["status"], "cancelled", "{r}");
        // Neither took effect: the third press is the one that lights the lamp.
        raw.send(&timed_request(3, "switch1", 10.0));
        let r = raw.recv_skip_progress();
        assert_eq!(r["outcome"]["status"], "success", "{r}");
        assert_eq!(
            r["observation"]["edges"].as_array().map(Vec::len),
            Some(1),
            "{r}"
        );
        let ex: Vec<(String, Value)> = executed(&py.log)
            .into_iter()
            .map(|e| {
                (
                    e["status"].as_str().unwrap().to_string(),
                    e["executed"].clone(),
                )
            })
            .collect();
        assert_eq!(
            ex,
            [
                ("timeout".to_string(), json!(false)),
                ("cancelled".to_string(), json!(false)),
                ("success".to_string(), json!(true))
            ]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    #[cfg_attr(
        not(momagraph_python),
        ignore = "python3 not found on PATH (MOMAGRAPH_REQUIRE_PEERS=1 makes this a failure)"
    )]
    fn issue17_python_server_reports_a_handler_that_ignores_its_time_out() {
        let dir = std::env::temp_dir().join(format!("momagraph-py4-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A robot team's handler that neither finishes in time nor stops.
        let wrapper = dir.join("hung_server.py");
        std::fs::write(
            &wrapper,
            format!(
                "import sys, time\nsys.path.insert(0, {:?})\nimport skill_server\n\
                 def press(params, step, ctx):\n    time.sleep(1.0)\n    return {{\"status\": \"success\"}}\n\
                 skill_server.SKILLS[\"press\"] = press\nsys.exit(skill_server.main())\n",
                root().join("examples/robot").display().to_string()
            ),
        )
        .unwrap();
        let py = launch(
            &wrapper,
            &dir,
            "hung",
            &["--cancel-grace".into(), "0.2".into()],
        );
        let mut raw = Raw::open(py.addr);
        raw.hello(TOKEN);
        let t = std::time::Instant::now();
        raw.send(&timed_request(1, "switch1", 0.1));
        let r = raw.recv_skip_progress();
        assert_eq!(r["outcome"]["status"], "timeout", "{r}");
        assert!(
            r["outcome"]["reason"]
                .as_str()
                .unwrap()
                .contains("did not stop when cancelled"),
            "{r}"
        );
        assert!(
            t.elapsed() < Duration::from_millis(900),
            "{:?}",
            t.elapsed()
        );
        // The robot may still be moving: nothing else starts until the handler returns.
        raw.send(&timed_request(2, "switch1", 10.0));
        assert_eq!(raw.recv()["code"], "in-progress");
        let r = loop {
            raw.send(&timed_request(2, "switch1", 10.0));
            let r = raw.recv_skip_progress();
            if r["code"] != "in-progress" {
                break r;
            }
            assert!(
                t.elapsed() < Duration::from_secs(5),
                "the handler never returned"
            );
            thread::sleep(Duration::from_millis(50));
        };
        assert!(
            t.elapsed() >= Duration::from_millis(950),
            "{:?}",
            t.elapsed()
        );
        assert_eq!(r["outcome"]["status"], "success", "{r}");
        let ex: Vec<Value> = executed(&py.log)
            .into_iter()
            .map(|e| e["executed"].clone())
            .collect();
        assert_eq!(
            ex,
            [Value::Null, json!(true)],
            "request 1's effect is unknown"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn issue17_the_protocol_page_and_the_python_server_list_every_skill() {
    let page = std::fs::read_to_string(root().join("skills/PROTOCOL.md")).unwrap();
    let py = std::fs::read_to_string(root().join("examples/robot/skill_server.py")).unwrap();
    let caps = momagraph_skills::remote::wire::q5_capabilities();
    assert_eq!(caps.len(), 10);
    for s in &caps {
        assert!(
            page.contains(&format!("| `{}` |", s.name)),
            "PROTOCOL.md lacks {}",
            s.name
        );
        assert!(
            py.contains(&format!("    \"{}\": (\"{}\"", s.name, s.doc)),
            "skill_server.py lacks {}",
            s.name
        );
    }
    assert!(page.contains("1,048,576 bytes") && MAX_MESSAGE_BYTES == 1_048_576);
    assert!(py.contains("MAX_MESSAGE_BYTES = 1 << 20"));
}
