//! The server side of the protocol over any [`SkillAdapter`]: threads on
//! `std::net`, one session, one controlling client at a time, outcomes
//! remembered per request id until acknowledged (see `skills/PROTOCOL.md`).
//!
//! One thread accepts connections, one thread per connection reads its
//! lines and answers at once (heartbeats, queries, errors), and one worker
//! thread per request waits out the skill's pace (a simulated motion time,
//! during which `cancel` and the request's time-out apply), then calls the
//! adapter and remembers and sends the result. The skill keeps running when
//! the connection is lost; the outcome waits for the client's `query`.

use std::collections::{BTreeMap, VecDeque};
use std::io::{self, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use momagraph_graph::update::Observation;

use crate::adapter::{SkillAdapter, Status};
use crate::remote::lines::{Line, LineReader};
use crate::remote::wire::{
    ClientMsg, MAX_MESSAGE_BYTES, MAX_REMEMBERED, PROTOCOL_VERSION, Request, ResultMsg, ServerMsg,
    SkillInfo, WireError, WireOutcome, call_of, error_line, parse_client, q5_capabilities,
    server_line,
};
use crate::skill::SkillCall;

/// How long a skill takes on the server before its effect (wall time).
pub type Pace = Arc<dyn Fn(&SkillCall) -> Duration + Send + Sync>;

/// How a server behaves.
#[derive(Clone)]
pub struct ServerConfig {
    /// The token clients must send (`None`: any client; loopback only).
    pub token: Option<String>,
    /// The server's name in `welcome`.
    pub name: String,
    /// A client silent this long is disconnected (its session stays).
    pub idle_timeout: Duration,
    /// The time-out of a request that names none.
    pub default_timeout: Duration,
    /// The wall time each skill takes before its effect.
    pub pace: Pace,
    /// Whether log lines also go to standard error.
    pub echo_log: bool,
}

impl std::fmt::Debug for ServerConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServerConfig")
            .field("token", &self.token.as_ref().map(|_| "(set)"))
            .field("name", &self.name)
            .field("idle_timeout", &self.idle_timeout)
            .field("default_timeout", &self.default_timeout)
            .finish_non_exhaustive()
    }
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            token: None,
            name: format!("momagraph-skill-server/{}", env!("CARGO_PKG_VERSION")),
            idle_timeout: Duration::from_secs(15),
            default_timeout: Duration::from_secs(120),
            pace: Arc::new(|_| Duration::ZERO),
            echo_log: false,
        }
    }
}

impl ServerConfig {
    /// Skills take `scale` wall seconds per second of the simulator's
    /// default duration (`0`: no wait).
    pub fn scaled(scale: f64) -> Pace {
        Arc::new(move |c: &SkillCall| {
            Duration::from_secs_f64((crate::sim::default_duration(&c.skill) * scale).max(0.0))
        })
    }
}

/// Why a server cannot start.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// Bound to an address other hosts can reach, without a token.
    #[error(
        "{addr} is reachable from other hosts: a token is required (--token-file), or bind 127.0.0.1"
    )]
    TokenRequired {
        /// The address.
        addr: SocketAddr,
    },
    /// The token is empty.
    #[error("the token is empty")]
    EmptyToken,
    /// The socket failed.
    #[error("cannot serve: {0}")]
    Io(#[from] io::Error),
}

/// One request the server received and how it ended (the robot side's
/// execution log).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExecRecord {
    /// The session.
    pub session: String,
    /// The request id.
    pub id: u64,
    /// The skill.
    pub skill: String,
    /// The step's text.
    pub text: String,
    /// `success`, `failure`, `cancelled`, `timeout`.
    pub status: String,
    /// Whether the adapter was called (the skill took effect).
    pub executed: bool,
}

enum Remembered {
    Running,
    Done(Box<ResultMsg>),
}

struct Session {
    id: String,
    last_id: Option<u64>,
    outcomes: BTreeMap<u64, Remembered>,
}

struct Controller {
    conn: u64,
    client: String,
    peer: SocketAddr,
    writer: Arc<Mutex<TcpStream>>,
}

#[derive(Default)]
struct State {
    session: Option<Session>,
    controller: Option<Controller>,
    running: Option<(u64, Arc<AtomicBool>)>,
    next_conn: u64,
    conns: Vec<(u64, TcpStream)>,
    threads: Vec<JoinHandle<()>>,
    executed: VecDeque<ExecRecord>,
    log: VecDeque<String>,
    max_remembered: usize,
    max_buffered: usize,
    sessions_made: u64,
}

struct Shared<A> {
    cfg: ServerConfig,
    adapter: Mutex<Option<A>>,
    state: Mutex<State>,
    stop: AtomicBool,
    seed: u64,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

const LOG_LINES: usize = 10_000;
/// The execution records kept (the oldest are dropped past this).
const EXEC_RECORDS: usize = 100_000;

impl<A> Shared<A> {
    fn log(&self, st: &mut State, line: String) {
        if self.cfg.echo_log {
            eprintln!("skill-server: {line}");
        }
        if st.log.len() >= LOG_LINES {
            st.log.pop_front();
        }
        st.log.push_back(line);
    }
}

fn send(w: &Mutex<TcpStream>, line: &str) -> io::Result<()> {
    let mut s = lock(w);
    s.write_all(line.as_bytes())?;
    s.flush()
}

/// Compares two tokens without stopping at the first difference.
fn same_token(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    let mut diff = a.len() ^ b.len();
    for i in 0..a.len().max(b.len()) {
        diff |= usize::from(a.get(i).copied().unwrap_or(0) ^ b.get(i).copied().unwrap_or(0));
    }
    diff == 0
}

/// A running server.
pub struct ServerHandle<A> {
    shared: Arc<Shared<A>>,
    addr: SocketAddr,
    accept: Option<JoinHandle<()>>,
}

/// Serves the protocol on `listener` with `adapter`. A listener on a
/// non-loopback address needs a token.
pub fn serve<A: SkillAdapter + Send + 'static>(
    listener: TcpListener,
    adapter: A,
    cfg: ServerConfig,
) -> Result<ServerHandle<A>, ServeError> {
    let addr = listener.local_addr()?;
    match &cfg.token {
        Some(t) if t.is_empty() => return Err(ServeError::EmptyToken),
        None if !addr.ip().is_loopback() => return Err(ServeError::TokenRequired { addr }),
        _ => {}
    }
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
        ^ (u64::from(std::process::id()) << 32)
        ^ u64::from(addr.port());
    let shared = Arc::new(Shared {
        cfg,
        adapter: Mutex::new(Some(adapter)),
        state: Mutex::new(State::default()),
        stop: AtomicBool::new(false),
        seed,
    });
    {
        let mut st = lock(&shared.state);
        let token = if shared.cfg.token.is_some() {
            "token required"
        } else {
            "no token"
        };
        shared.log(&mut st, format!("listening on {addr} ({token})"));
    }
    let sh = Arc::clone(&shared);
    let accept = thread::spawn(move || accept_loop(&sh, &listener));
    Ok(ServerHandle {
        shared,
        addr,
        accept: Some(accept),
    })
}

fn accept_loop<A: SkillAdapter + Send + 'static>(shared: &Arc<Shared<A>>, listener: &TcpListener) {
    for stream in listener.incoming() {
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        let Ok(stream) = stream else { continue };
        let Ok(peer) = stream.peer_addr() else {
            continue;
        };
        let Ok(keep) = stream.try_clone() else {
            continue;
        };
        let sh = Arc::clone(shared);
        let mut st = lock(&shared.state);
        st.next_conn += 1;
        let id = st.next_conn;
        st.conns.push((id, keep));
        st.threads.retain(|t| !t.is_finished());
        st.threads
            .push(thread::spawn(move || connection(&sh, stream, peer, id)));
    }
}

impl<A: SkillAdapter + Send + 'static> ServerHandle<A> {
    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The requests received, in order (the robot side's execution log;
    /// the last 100,000).
    pub fn executed(&self) -> Vec<ExecRecord> {
        lock(&self.shared.state).executed.iter().cloned().collect()
    }

    /// The last log lines (connections, refusals, requests).
    pub fn log(&self) -> Vec<String> {
        lock(&self.shared.state).log.iter().cloned().collect()
    }

    /// Outcomes the session remembers now.
    pub fn remembered(&self) -> usize {
        lock(&self.shared.state)
            .session
            .as_ref()
            .map_or(0, |s| s.outcomes.len())
    }

    /// The most outcomes remembered at once so far.
    pub fn max_remembered(&self) -> usize {
        lock(&self.shared.state).max_remembered
    }

    /// The most bytes held for one partial line by any connection so far.
    pub fn max_buffered(&self) -> usize {
        lock(&self.shared.state).max_buffered
    }

    /// The request running now, if any.
    pub fn running(&self) -> Option<u64> {
        lock(&self.shared.state).running.as_ref().map(|(id, _)| *id)
    }

    /// Sessions opened so far.
    pub fn sessions_made(&self) -> u64 {
        lock(&self.shared.state).sessions_made
    }

    /// Stops: no new connections, open ones closed, the running skill
    /// waited for (up to its pace and time-out); returns the adapter.
    pub fn shutdown(mut self) -> Option<A> {
        self.stop();
        lock(&self.shared.adapter).take()
    }

    /// Stops as [`ServerHandle::shutdown`] does, keeping the handle for its
    /// logs.
    pub fn stop(&mut self) {
        self.stop_all();
        let deadline = Instant::now() + Duration::from_secs(30);
        while lock(&self.shared.state).running.is_some() && Instant::now() < deadline {
            thread::sleep(Duration::from_millis(5));
        }
    }

    fn stop_all(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        // Wake the accept loop.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
        if let Some(t) = self.accept.take() {
            let _ = t.join();
        }
        let threads = {
            let mut st = lock(&self.shared.state);
            for (_, s) in &st.conns {
                let _ = s.shutdown(Shutdown::Both);
            }
            st.conns.clear();
            std::mem::take(&mut st.threads)
        };
        for t in threads {
            let _ = t.join();
        }
    }
}

impl<A> Drop for ServerHandle<A> {
    fn drop(&mut self) {
        if self.accept.is_some() {
            self.shared.stop.store(true, Ordering::SeqCst);
            let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
            let st = lock(&self.shared.state);
            for (_, s) in &st.conns {
                let _ = s.shutdown(Shutdown::Both);
            }
        }
    }
}

/// What a connection does after a message.
enum Next {
    Go,
    Close,
}

struct Conn {
    id: u64,
    peer: SocketAddr,
    writer: Arc<Mutex<TcpStream>>,
    client: Option<String>,
}

fn connection<A: SkillAdapter + Send + 'static>(
    shared: &Arc<Shared<A>>,
    stream: TcpStream,
    peer: SocketAddr,
    id: u64,
) {
    let tick = Duration::from_millis(100);
    let writer = match stream.try_clone() {
        Ok(w) => w,
        Err(_) => return,
    };
    let _ = stream.set_read_timeout(Some(tick));
    let _ = stream.set_nodelay(true);
    let _ = writer.set_write_timeout(Some(Duration::from_secs(5)));
    let mut conn = Conn {
        id,
        peer,
        writer: Arc::new(Mutex::new(writer)),
        client: None,
    };
    let mut reader = LineReader::new(&stream, MAX_MESSAGE_BYTES);
    let mut last_rx = Instant::now();
    let why = loop {
        if shared.stop.load(Ordering::SeqCst) {
            break "the server stops".to_string();
        }
        let got = reader.next_line();
        {
            let buffered = reader.buffered();
            let mut st = lock(&shared.state);
            st.max_buffered = st.max_buffered.max(buffered);
        }
        let reply = match got {
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                if last_rx.elapsed() > shared.cfg.idle_timeout {
                    break format!(
                        "silent for {:.1} s (idle time-out)",
                        last_rx.elapsed().as_secs_f64()
                    );
                }
                continue;
            }
            Err(e) => break format!("read failed: {e}"),
            Ok(Line::Eof) => break "closed the connection".to_string(),
            Ok(Line::TooLong) => Some(error_line(
                "too-large",
                &format!("a message is at most {MAX_MESSAGE_BYTES} bytes; the line was discarded"),
                None,
            )),
            Ok(Line::NotUtf8) => Some(error_line("not-utf8", "a message must be UTF-8", None)),
            Ok(Line::Text(s)) => match parse_client(&s) {
                Err(e) => Some(e.to_line()),
                Ok(msg) => match handle(shared, &mut conn, msg) {
                    Next::Go => None,
                    Next::Close => break "closed by the server".to_string(),
                },
            },
        };
        last_rx = Instant::now();
        if let Some(r) = reply {
            if send(&conn.writer, &r).is_err() {
                break "write failed".to_string();
            }
        }
    };
    let mut st = lock(&shared.state);
    if st.controller.as_ref().is_some_and(|c| c.conn == id) {
        st.controller = None;
    }
    st.conns.retain(|(c, _)| *c != id);
    let line = match conn.client.as_deref() {
        Some(name) => format!("client {name:?} from {peer} left: {why}"),
        None => format!("connection from {peer} ended without a session: {why}"),
    };
    shared.log(&mut st, line);
    let _ = stream.shutdown(Shutdown::Both);
}

fn reply(conn: &Conn, line: &str) {
    let _ = send(&conn.writer, line);
}

fn handle<A: SkillAdapter + Send + 'static>(
    shared: &Arc<Shared<A>>,
    conn: &mut Conn,
    msg: ClientMsg,
) -> Next {
    let greeted = conn.client.is_some();
    match msg {
        ClientMsg::Hello { .. } if greeted => {
            reply(
                conn,
                &error_line(
                    "already-greeted",
                    "this connection said hello already",
                    None,
                ),
            );
            Next::Go
        }
        ClientMsg::Hello {
            version,
            token,
            client,
            resume,
        } => hello(shared, conn, version, token, client, resume),
        ClientMsg::Error { code, message } => {
            let mut st = lock(&shared.state);
            let m: String = message.chars().take(200).collect();
            shared.log(
                &mut st,
                format!("client from {} reported {code}: {m}", conn.peer),
            );
            Next::Go
        }
        _ if !greeted => {
            reply(
                conn,
                &error_line("hello-first", "the first message must be hello", None),
            );
            Next::Go
        }
        ClientMsg::Heartbeat { seq } => {
            reply(conn, &server_line(&ServerMsg::Heartbeat { seq }));
            Next::Go
        }
        ClientMsg::Request(r) => {
            request(shared, conn, r);
            Next::Go
        }
        ClientMsg::Cancel { id } => {
            let st = lock(&shared.state);
            match &st.running {
                Some((rid, flag)) if *rid == id => flag.store(true, Ordering::SeqCst),
                _ => {
                    drop(st);
                    reply(
                        conn,
                        &error_line(
                            "unknown-id",
                            &format!("request {id} is not running"),
                            Some(id),
                        ),
                    );
                }
            }
            Next::Go
        }
        ClientMsg::Query { id } => {
            let line = {
                let st = lock(&shared.state);
                let s = st.session.as_ref();
                match s.and_then(|s| s.outcomes.get(&id)) {
                    Some(Remembered::Running) => server_line(&ServerMsg::Running { id }),
                    Some(Remembered::Done(r)) => {
                        let mut r = (**r).clone();
                        r.replay = true;
                        server_line(&ServerMsg::Result(r))
                    }
                    None if s.and_then(|s| s.last_id).is_some_and(|l| id <= l) => {
                        server_line(&ServerMsg::Forgotten { id })
                    }
                    None => server_line(&ServerMsg::Unknown { id }),
                }
            };
            reply(conn, &line);
            Next::Go
        }
        ClientMsg::Bye => {
            let mut st = lock(&shared.state);
            if st.controller.as_ref().is_some_and(|c| c.conn == conn.id) {
                st.controller = None;
                let sid = st.session.take().map(|s| s.id).unwrap_or_default();
                shared.log(&mut st, format!("session {sid} ended by the client"));
            }
            Next::Close
        }
    }
}

fn hello<A: SkillAdapter + Send + 'static>(
    shared: &Arc<Shared<A>>,
    conn: &mut Conn,
    version: u64,
    token: Option<String>,
    client: String,
    resume: Option<String>,
) -> Next {
    let client: String = client.chars().take(80).collect();
    let peer = conn.peer;
    let refuse = |code: &str, why: &str, message: &str| {
        let mut st = lock(&shared.state);
        shared.log(
            &mut st,
            format!("refused client {client:?} from {peer}: {why}"),
        );
        drop(st);
        reply(conn, &error_line(code, message, None));
        Next::Close
    };
    if version != PROTOCOL_VERSION {
        return refuse(
            "unsupported-version",
            &format!("protocol version {version}"),
            &format!("this server speaks protocol version {PROTOCOL_VERSION}, not {version}"),
        );
    }
    if let Some(want) = &shared.cfg.token {
        let why = match &token {
            None => Some("no token"),
            Some(t) if !same_token(t, want) => Some("wrong token"),
            Some(_) => None,
        };
        if let Some(why) = why {
            return refuse("unauthorized", why, "a valid token is required");
        }
    }
    let mut st = lock(&shared.state);
    let resumable = resume
        .as_ref()
        .is_some_and(|r| st.session.as_ref().is_some_and(|s| &s.id == r));
    if resumable {
        if let Some(old) = st.controller.take() {
            if let Ok(s) = lock(&old.writer).try_clone() {
                let _ = s.shutdown(Shutdown::Both);
            }
            let line = format!(
                "client {client:?} from {peer} took over its session from {}",
                old.peer
            );
            shared.log(&mut st, line);
        }
    } else {
        if let Some(c) = &st.controller {
            let message = format!(
                "another client ({:?} from {}) controls this robot; one controlling client at a time",
                c.client, c.peer
            );
            drop(st);
            return refuse("busy", "another client controls the robot", &message);
        }
        if st.running.is_some() {
            drop(st);
            return refuse(
                "busy",
                "a skill of the previous session still runs",
                "a skill of the previous session is still running; try again when it ends",
            );
        }
        st.sessions_made += 1;
        let sid = format!(
            "s-{:016x}",
            shared.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ st.sessions_made
        );
        st.session = Some(Session {
            id: sid,
            last_id: None,
            outcomes: BTreeMap::new(),
        });
    }
    let (sid, last_id) = st
        .session
        .as_ref()
        .map(|s| (s.id.clone(), s.last_id))
        .unwrap_or_default();
    st.controller = Some(Controller {
        conn: conn.id,
        client: client.clone(),
        peer,
        writer: Arc::clone(&conn.writer),
    });
    let how = if resumable { "resumed" } else { "opened" };
    shared.log(
        &mut st,
        format!("client {client:?} from {peer} {how} session {sid}"),
    );
    drop(st);
    conn.client = Some(client);
    let welcome = ServerMsg::Welcome {
        version: PROTOCOL_VERSION,
        server: shared.cfg.name.clone(),
        session: sid,
        resumed: resumable,
        last_id,
        idle_timeout_s: shared.cfg.idle_timeout.as_secs_f64(),
    };
    let caps: Vec<SkillInfo> = q5_capabilities();
    reply(conn, &server_line(&welcome));
    reply(conn, &server_line(&ServerMsg::Capabilities(caps)));
    Next::Go
}

fn request<A: SkillAdapter + Send + 'static>(shared: &Arc<Shared<A>>, conn: &Conn, r: Request) {
    let refuse = |e: WireError| reply(conn, &e.about(Some(r.id)).to_line());
    let call = match call_of(&r) {
        Ok(c) => c,
        Err(e) => return refuse(e),
    };
    let mut st = lock(&shared.state);
    if st.controller.as_ref().is_none_or(|c| c.conn != conn.id) {
        drop(st);
        return refuse(WireError::new(
            "busy",
            "this connection no longer controls the robot",
        ));
    }
    let Some(session) = st.session.as_mut() else {
        drop(st);
        return refuse(WireError::new("hello-first", "no session: say hello again"));
    };
    if let Some(last) = session.last_id.filter(|l| r.id <= *l) {
        drop(st);
        return refuse(WireError::new(
            "stale-id",
            format!(
                "request ids must increase: {} is not greater than {last}",
                r.id
            ),
        ));
    }
    if let Some((running, _)) = &st.running {
        let m = format!("request {running} is still running; one request at a time");
        drop(st);
        return refuse(WireError::new("in-progress", m));
    }
    let Some(session) = st.session.as_mut() else {
        return;
    };
    if let Some(ack) = r.ack {
        session
            .outcomes
            .retain(|id, o| *id > ack || matches!(o, Remembered::Running));
    }
    session.last_id = Some(r.id);
    session.outcomes.insert(r.id, Remembered::Running);
    while session.outcomes.len() > MAX_REMEMBERED {
        let Some((&oldest, _)) = session
            .outcomes
            .iter()
            .find(|(_, o)| matches!(o, Remembered::Done(_)))
        else {
            break;
        };
        session.outcomes.remove(&oldest);
    }
    let n = session.outcomes.len();
    let sid = session.id.clone();
    st.max_remembered = st.max_remembered.max(n);
    let cancel = Arc::new(AtomicBool::new(false));
    st.running = Some((r.id, Arc::clone(&cancel)));
    let timeout = r
        .timeout_s
        .map_or(shared.cfg.default_timeout, Duration::from_secs_f64);
    let sh = Arc::clone(shared);
    let id = r.id;
    st.threads.retain(|t| !t.is_finished());
    st.threads.push(thread::spawn(move || {
        work(&sh, &sid, id, &call, timeout, &cancel);
    }));
}

fn work<A: SkillAdapter + Send + 'static>(
    shared: &Arc<Shared<A>>,
    sid: &str,
    id: u64,
    call: &SkillCall,
    timeout: Duration,
    cancel: &AtomicBool,
) {
    let pace = (shared.cfg.pace)(call);
    let start = Instant::now();
    let to_controller = |line: &str| {
        let w = lock(&shared.state)
            .controller
            .as_ref()
            .map(|c| Arc::clone(&c.writer));
        if let Some(w) = w {
            let _ = send(&w, line);
        }
    };
    let mut next_progress = Duration::ZERO;
    let (outcome, observation, duration_s, executed) = loop {
        let t = start.elapsed();
        if cancel.load(Ordering::SeqCst) {
            break (
                WireOutcome::Cancelled(
                    "cancelled by the client before the skill took effect".into(),
                ),
                Observation::default(),
                t.as_secs_f64(),
                false,
            );
        }
        if t >= timeout && pace > Duration::ZERO {
            break (
                WireOutcome::Timeout(format!(
                    "the skill did not finish in {} s",
                    timeout.as_secs_f64()
                )),
                Observation::default(),
                t.as_secs_f64(),
                false,
            );
        }
        if t >= pace {
            let run = catch_unwind(AssertUnwindSafe(|| {
                lock(&shared.adapter).as_mut().map(|a| a.execute(call))
            }));
            match run {
                Ok(Some(o)) => {
                    let w = match o.status {
                        Status::Success => WireOutcome::Success,
                        Status::Cancelled { reason } => WireOutcome::Cancelled(reason),
                        Status::Failure { reason }
                        | Status::Unknown { reason }
                        | Status::Unreachable { reason } => WireOutcome::Failure(reason),
                    };
                    break (w, o.observation, o.duration_s, true);
                }
                Ok(None) => {
                    break (
                        WireOutcome::Failure("the server is shutting down".into()),
                        Observation::default(),
                        0.0,
                        false,
                    );
                }
                Err(_) => {
                    to_controller(&error_line(
                        "internal",
                        "the skill handler crashed",
                        Some(id),
                    ));
                    break (
                        WireOutcome::Failure("internal: the skill handler crashed".into()),
                        Observation::default(),
                        t.as_secs_f64(),
                        true,
                    );
                }
            }
        }
        if t >= next_progress {
            let fraction = (t.as_secs_f64() / pace.as_secs_f64()).clamp(0.0, 1.0);
            to_controller(&server_line(&ServerMsg::Progress {
                id,
                fraction: Some(fraction),
                message: format!("{} running", call.skill),
            }));
            next_progress = t + Duration::from_millis(500);
        }
        let left = pace.saturating_sub(t).min(timeout.saturating_sub(t));
        thread::sleep(left.min(Duration::from_millis(20)));
    };
    let status = match &outcome {
        WireOutcome::Success => "success",
        WireOutcome::Failure(_) => "failure",
        WireOutcome::Cancelled(_) => "cancelled",
        WireOutcome::Timeout(_) => "timeout",
    };
    let result = ResultMsg {
        id,
        outcome,
        observation,
        duration_s,
        replay: false,
    };
    let line = server_line(&ServerMsg::Result(result.clone()));
    let writer = {
        let mut st = lock(&shared.state);
        st.running = None;
        if st.executed.len() >= EXEC_RECORDS {
            st.executed.pop_front();
        }
        st.executed.push_back(ExecRecord {
            session: sid.to_string(),
            id,
            skill: call.skill.clone(),
            text: call.text.clone(),
            status: status.to_string(),
            executed,
        });
        if let Some(s) = st.session.as_mut().filter(|s| s.id == sid) {
            s.outcomes.insert(id, Remembered::Done(Box::new(result)));
        }
        let text = if call.text.is_empty() {
            call.skill.clone()
        } else {
            call.text.clone()
        };
        shared.log(&mut st, format!("request {id} ({text}): {status}"));
        st.controller.as_ref().map(|c| Arc::clone(&c.writer))
    };
    if let Some(w) = writer {
        let _ = send(&w, &line);
    }
}
