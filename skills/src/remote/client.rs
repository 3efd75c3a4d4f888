//! The client side: [`RemoteAdapter`], a [`SkillAdapter`] that executes
//! each skill call on a robot's server over the protocol of
//! `skills/PROTOCOL.md`.
//!
//! It connects with a time-out and authenticates; a reader thread turns
//! the server's lines into events and a heartbeat thread keeps the
//! connection alive. Each call is one request with a fresh, increasing id
//! and its own time-out (a `cancel` is sent when it passes, and on
//! Ctrl-C). When the connection is lost (closed, failed, or silent past the
//! heartbeat time-out) it reconnects with exponential back-off, resumes the
//! session and asks for the outcome of the unanswered request: it re-sends
//! a request only when the same session answers `unknown` for it (never
//! received), and reports [`Status::Unknown`] when the outcome cannot be
//! learned (the server restarted, or did not come back), so the executor
//! stops safely.

use std::io::{self, Write};
use std::net::{Shutdown, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread;
use std::time::{Duration, Instant};

use momagraph_graph::update::Observation;

use crate::adapter::{Outcome, SkillAdapter, Status};
use crate::remote::lines::{Line, LineReader};
use crate::remote::wire::{
    ClientMsg, MAX_MESSAGE_BYTES, PROTOCOL_VERSION, ResultMsg, ServerMsg, SkillInfo, WireError,
    WireOutcome, client_line, params_of, parse_server, request_of,
};
use crate::skill::SkillCall;

/// How the client behaves.
#[derive(Debug, Clone)]
pub struct RemoteConfig {
    /// The name sent in `hello`.
    pub client_name: String,
    /// Time to connect and finish the hello.
    pub connect_timeout: Duration,
    /// How often to send a heartbeat.
    pub heartbeat_interval: Duration,
    /// Silence from the server after which the connection counts as lost.
    pub heartbeat_timeout: Duration,
    /// The time-out of each request (sent to the server; the client cancels
    /// when it passes).
    pub request_timeout: Duration,
    /// How long to wait for the result after sending `cancel`.
    pub cancel_grace: Duration,
    /// Reconnection attempts after a lost connection.
    pub reconnect_attempts: u32,
    /// The first back-off delay (doubled after each attempt).
    pub backoff_initial: Duration,
    /// The longest back-off delay.
    pub backoff_max: Duration,
    /// Set (e.g. by a Ctrl-C handler) to cancel the running skill and stop.
    pub interrupt: Option<Arc<AtomicBool>>,
}

impl Default for RemoteConfig {
    fn default() -> Self {
        RemoteConfig {
            client_name: format!("momagraph/{}", env!("CARGO_PKG_VERSION")),
            connect_timeout: Duration::from_secs(5),
            heartbeat_interval: Duration::from_secs(1),
            heartbeat_timeout: Duration::from_secs(5),
            request_timeout: Duration::from_secs(120),
            cancel_grace: Duration::from_secs(5),
            reconnect_attempts: 5,
            backoff_initial: Duration::from_millis(250),
            backoff_max: Duration::from_secs(4),
            interrupt: None,
        }
    }
}

/// Why a connection could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum ConnectError {
    /// The robot address cannot be used.
    #[error("{addr:?} is not a robot address: {why}")]
    BadAddress {
        /// As given.
        addr: String,
        /// What is wrong.
        why: String,
    },
    /// The socket failed.
    #[error("cannot connect to {addr}: {source}")]
    Io {
        /// The address.
        addr: String,
        /// The error.
        source: io::Error,
    },
    /// No welcome in time.
    #[error("{addr} did not finish the hello within {secs} s")]
    Timeout {
        /// The address.
        addr: String,
        /// The time-out.
        secs: f64,
    },
    /// The server refused the client.
    #[error("the robot at {addr} refused the connection: {code}: {message}")]
    Refused {
        /// The address.
        addr: String,
        /// The protocol's error code (`unauthorized`, `busy`, ...).
        code: String,
        /// The server's message.
        message: String,
    },
    /// The server answered something the protocol does not allow there.
    #[error("the robot at {addr} broke the protocol: {message}")]
    Protocol {
        /// The address.
        addr: String,
        /// What it sent.
        message: String,
    },
}

impl ConnectError {
    /// A short machine-readable name (`unauthorized`, `connect-failed`, ...).
    pub fn code(&self) -> &str {
        match self {
            ConnectError::BadAddress { .. } => "bad-robot-address",
            ConnectError::Io { .. } => "connect-failed",
            ConnectError::Timeout { .. } => "connect-timeout",
            ConnectError::Refused { code, .. } => code,
            ConnectError::Protocol { .. } => "protocol",
        }
    }

    /// Whether trying again cannot help (a wrong token, another version).
    pub fn permanent(&self) -> bool {
        match self {
            ConnectError::BadAddress { .. } => true,
            ConnectError::Refused { code, .. } => code != "busy",
            _ => false,
        }
    }
}

/// `HOST:PORT` of `tcp://HOST:PORT` (or of `HOST:PORT`).
pub fn parse_robot_address(s: &str) -> Result<String, ConnectError> {
    let bad = |why: &str| ConnectError::BadAddress {
        addr: s.to_string(),
        why: why.to_string(),
    };
    let rest = match s.split_once("://") {
        Some(("tcp", rest)) => rest,
        Some((scheme, _)) => return Err(bad(&format!("unknown scheme {scheme:?} (use tcp://)"))),
        None => s,
    };
    let rest = rest.strip_suffix('/').unwrap_or(rest);
    let Some((host, port)) = rest.rsplit_once(':') else {
        return Err(bad("expected tcp://HOST:PORT"));
    };
    if host.is_empty() || rest.contains('/') {
        return Err(bad("expected tcp://HOST:PORT"));
    }
    port.parse::<u16>()
        .ok()
        .filter(|p| *p != 0)
        .ok_or_else(|| bad(&format!("{port:?} is not a port number")))?;
    Ok(rest.to_string())
}

enum Event {
    Msg(ServerMsg),
    Bad(WireError),
    Closed(String),
}

/// One open connection.
struct Conn {
    writer: Arc<Mutex<TcpStream>>,
    alive: Arc<AtomicBool>,
    /// Milliseconds after `born` of the last message received.
    last_rx: Arc<AtomicU64>,
    born: Instant,
}

impl Conn {
    fn silent_for(&self) -> Duration {
        let ms = self.last_rx.load(Ordering::SeqCst);
        self.born
            .elapsed()
            .saturating_sub(Duration::from_millis(ms))
    }
}

impl Drop for Conn {
    fn drop(&mut self) {
        self.alive.store(false, Ordering::SeqCst);
        let _ = lock(&self.writer).shutdown(Shutdown::Both);
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn write_line(w: &Mutex<TcpStream>, line: &str) -> io::Result<()> {
    let mut s = lock(w);
    s.write_all(line.as_bytes())?;
    s.flush()
}

/// Counters of what the client did (for reports and tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ClientStats {
    /// Requests sent (re-sends included).
    pub requests: u64,
    /// Requests re-sent after the server answered `unknown`.
    pub resent: u64,
    /// Reconnections that succeeded.
    pub reconnects: u64,
    /// `query` messages sent.
    pub queries: u64,
    /// `cancel` messages sent.
    pub cancels: u64,
    /// Error messages sent to the server about its messages.
    pub errors_sent: u64,
}

/// A [`SkillAdapter`] that executes skills on a robot over TCP.
pub struct RemoteAdapter {
    addr: String,
    token: Option<String>,
    cfg: RemoteConfig,
    conn: Option<Conn>,
    session: Option<String>,
    server: String,
    skills: Vec<SkillInfo>,
    next_id: u64,
    acked: Option<u64>,
    generation: u64,
    tx: Sender<(u64, Event)>,
    rx: Receiver<(u64, Event)>,
    notes: Vec<String>,
    stats: ClientStats,
}

impl std::fmt::Debug for RemoteAdapter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteAdapter")
            .field("addr", &self.addr)
            .field("session", &self.session)
            .field("next_id", &self.next_id)
            .finish_non_exhaustive()
    }
}

/// What a handshake returned.
struct Opened {
    conn: Conn,
    session: String,
    resumed: bool,
    server: String,
    skills: Vec<SkillInfo>,
}

impl RemoteAdapter {
    /// Connects to the robot at `address` (`tcp://HOST:PORT`) and opens a
    /// session.
    pub fn connect(
        address: &str,
        token: Option<String>,
        cfg: RemoteConfig,
    ) -> Result<RemoteAdapter, ConnectError> {
        let addr = parse_robot_address(address)?;
        let (tx, rx) = mpsc::channel();
        let mut a = RemoteAdapter {
            addr,
            token,
            cfg,
            conn: None,
            session: None,
            server: String::new(),
            skills: Vec::new(),
            next_id: 1,
            acked: None,
            generation: 0,
            tx,
            rx,
            notes: Vec::new(),
            stats: ClientStats::default(),
        };
        let o = a.open(None)?;
        a.adopt(o);
        Ok(a)
    }

    /// The server's name from its welcome.
    pub fn server_name(&self) -> &str {
        &self.server
    }

    /// The skills the robot offers.
    pub fn capabilities(&self) -> &[SkillInfo] {
        &self.skills
    }

    /// The current session id.
    pub fn session(&self) -> Option<&str> {
        self.session.as_deref()
    }

    /// What happened to the connection, in words (reconnections, errors).
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// What the client did.
    pub fn stats(&self) -> ClientStats {
        self.stats
    }

    /// Ends the session (`bye`) and closes the connection.
    pub fn close(mut self) {
        self.bye();
    }

    fn bye(&mut self) {
        if let Some(c) = self.conn.take() {
            let _ = write_line(&c.writer, &client_line(&ClientMsg::Bye));
        }
    }

    fn note(&mut self, s: String) {
        if self.notes.len() < 1000 {
            self.notes.push(s);
        }
    }

    fn interrupted(&self) -> bool {
        self.cfg
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
    }

    fn open(&mut self, resume: Option<&str>) -> Result<Opened, ConnectError> {
        let addr = self.addr.clone();
        let io_err = |source| ConnectError::Io {
            addr: addr.clone(),
            source,
        };
        let t = self.cfg.connect_timeout;
        let mut last = None;
        let mut stream = None;
        for sa in addr.to_socket_addrs().map_err(io_err)? {
            match TcpStream::connect_timeout(&sa, t) {
                Ok(s) => {
                    stream = Some(s);
                    break;
                }
                Err(e) => last = Some(e),
            }
        }
        let stream = stream.ok_or_else(|| {
            io_err(last.unwrap_or_else(|| io::Error::other("the name resolves to no address")))
        })?;
        let _ = stream.set_nodelay(true);
        stream.set_read_timeout(Some(t)).map_err(io_err)?;
        stream.set_write_timeout(Some(t)).map_err(io_err)?;
        let writer = Arc::new(Mutex::new(stream.try_clone().map_err(io_err)?));
        let hello = ClientMsg::Hello {
            version: PROTOCOL_VERSION,
            token: self.token.clone(),
            client: self.cfg.client_name.clone(),
            resume: resume.map(str::to_string),
        };
        write_line(&writer, &client_line(&hello)).map_err(io_err)?;
        let mut reader = LineReader::new(stream, MAX_MESSAGE_BYTES);
        let deadline = Instant::now() + t;
        let timeout = || ConnectError::Timeout {
            addr: addr.clone(),
            secs: t.as_secs_f64(),
        };
        let protocol = |message: String| ConnectError::Protocol {
            addr: addr.clone(),
            message,
        };
        let mut welcome = None;
        let skills = loop {
            if Instant::now() >= deadline {
                return Err(timeout());
            }
            let line = match reader.next_line() {
                Ok(Line::Text(s)) => s,
                Ok(Line::Eof) => {
                    return Err(io_err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        "the server closed the connection during the hello",
                    )));
                }
                Ok(other) => return Err(protocol(format!("{other:?} during the hello"))),
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(timeout());
                }
                Err(e) => return Err(io_err(e)),
            };
            match parse_server(&line) {
                Ok(ServerMsg::Error { code, message, .. }) => {
                    return Err(ConnectError::Refused {
                        addr: addr.clone(),
                        code,
                        message,
                    });
                }
                Ok(ServerMsg::Welcome {
                    version,
                    server,
                    session,
                    resumed,
                    idle_timeout_s,
                    ..
                }) if welcome.is_none() => {
                    if version != PROTOCOL_VERSION {
                        return Err(protocol(format!(
                            "protocol version {version}, not {PROTOCOL_VERSION}"
                        )));
                    }
                    welcome = Some((server, session, resumed, idle_timeout_s));
                }
                Ok(ServerMsg::Capabilities(s)) if welcome.is_some() => break s,
                Ok(ServerMsg::Heartbeat { .. }) => {}
                Ok(other) => return Err(protocol(format!("{other:?} during the hello"))),
                Err(e) => return Err(protocol(e.to_string())),
            }
        };
        let Some((server, session, resumed, idle_s)) = welcome else {
            return Err(protocol("no welcome".into()));
        };
        let stream = reader.get_ref().try_clone().map_err(io_err)?;
        stream.set_read_timeout(None).map_err(io_err)?;
        self.generation += 1;
        let generation = self.generation;
        let born = Instant::now();
        let conn = Conn {
            writer: Arc::clone(&writer),
            alive: Arc::new(AtomicBool::new(true)),
            last_rx: Arc::new(AtomicU64::new(0)),
            born,
        };
        // Reader: lines to events; a line it cannot use is answered with an error.
        let (tx, last_rx, w, alive) = (
            self.tx.clone(),
            Arc::clone(&conn.last_rx),
            Arc::clone(&writer),
            Arc::clone(&conn.alive),
        );
        thread::spawn(move || {
            let why = loop {
                let ev = match reader.next_line() {
                    Ok(Line::Text(s)) => match parse_server(&s) {
                        Ok(m) => Event::Msg(m),
                        Err(e) => Event::Bad(e),
                    },
                    Ok(Line::TooLong) => Event::Bad(WireError::new(
                        "too-large",
                        format!(
                            "a message is at most {MAX_MESSAGE_BYTES} bytes; the line was discarded"
                        ),
                    )),
                    Ok(Line::NotUtf8) => {
                        Event::Bad(WireError::new("not-utf8", "a message must be UTF-8"))
                    }
                    Ok(Line::Eof) => break "the server closed the connection".to_string(),
                    Err(e) => break format!("reading failed: {e}"),
                };
                let ms = u64::try_from(born.elapsed().as_millis()).unwrap_or(u64::MAX);
                last_rx.store(ms, Ordering::SeqCst);
                if let Event::Bad(e) = &ev {
                    let _ = write_line(&w, &e.to_line());
                }
                if tx.send((generation, ev)).is_err() {
                    return;
                }
            };
            alive.store(false, Ordering::SeqCst);
            let _ = tx.send((generation, Event::Closed(why)));
        });
        // Heartbeats, at least three per idle time-out of the server.
        let every = self
            .cfg
            .heartbeat_interval
            .min(Duration::from_secs_f64((idle_s / 3.0).clamp(0.01, 3600.0)));
        let (w, alive) = (Arc::clone(&writer), Arc::clone(&conn.alive));
        thread::spawn(move || {
            let mut seq = 0u64;
            loop {
                thread::sleep(every);
                if !alive.load(Ordering::SeqCst) {
                    return;
                }
                seq += 1;
                if write_line(&w, &client_line(&ClientMsg::Heartbeat { seq })).is_err() {
                    return;
                }
            }
        });
        Ok(Opened {
            conn,
            session,
            resumed,
            server,
            skills,
        })
    }

    fn adopt(&mut self, o: Opened) {
        self.conn = Some(o.conn);
        self.session = Some(o.session);
        self.server = o.server;
        self.skills = o.skills;
    }

    /// Whether the connection is open and the server was heard lately.
    fn healthy(&self) -> bool {
        self.conn.as_ref().is_some_and(|c| {
            c.alive.load(Ordering::SeqCst) && c.silent_for() < self.cfg.heartbeat_timeout
        })
    }

    /// Reconnects with back-off, resuming the session; whether it was resumed.
    fn reconnect(&mut self, why: &str) -> Result<bool, String> {
        self.conn = None;
        let mut delay = self.cfg.backoff_initial;
        let mut last = String::from("no attempt");
        for attempt in 1..=self.cfg.reconnect_attempts.max(1) {
            if self.interrupted() {
                return Err("interrupted while reconnecting".into());
            }
            thread::sleep(delay);
            delay = (delay * 2).min(self.cfg.backoff_max);
            let resume = self.session.clone();
            match self.open(resume.as_deref()) {
                Ok(o) => {
                    let resumed = o.resumed;
                    let old = self.session.clone();
                    self.adopt(o);
                    self.stats.reconnects += 1;
                    self.note(format!(
                        "reconnected after {why} (attempt {attempt}); {}",
                        if resumed {
                            "session resumed".to_string()
                        } else {
                            format!(
                                "the server did not know session {} (restarted?): new session {}",
                                old.unwrap_or_default(),
                                self.session.clone().unwrap_or_default()
                            )
                        }
                    ));
                    return Ok(resumed);
                }
                Err(e) => {
                    last = e.to_string();
                    if e.permanent() {
                        break;
                    }
                }
            }
        }
        let n = self.cfg.reconnect_attempts.max(1);
        self.note(format!("could not reconnect after {why}: {last}"));
        Err(format!("{why}; reconnecting failed ({n} attempts): {last}"))
    }

    fn send(&mut self, msg: &ClientMsg) -> io::Result<()> {
        let c = self
            .conn
            .as_ref()
            .ok_or_else(|| io::Error::new(io::ErrorKind::NotConnected, "not connected"))?;
        write_line(&c.writer, &client_line(msg))
    }

    fn send_error(&mut self, e: &WireError) {
        self.stats.errors_sent += 1;
        if let Some(c) = &self.conn {
            let _ = write_line(&c.writer, &e.to_line());
        }
    }

    /// The next event of the current connection before `until`.
    fn next_event(&mut self, until: Instant) -> Option<Event> {
        loop {
            let left = until.saturating_duration_since(Instant::now());
            match self.rx.recv_timeout(left) {
                Ok((g, ev)) if g == self.generation => return Some(ev),
                Ok(_) => continue,
                Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => return None,
            }
        }
    }

    /// Handles events that came while no request was waiting.
    fn drain(&mut self) {
        while let Some(ev) = self.next_event(Instant::now()) {
            match ev {
                Event::Closed(why) => {
                    self.note(format!("connection lost between steps: {why}"));
                    self.conn = None;
                }
                Event::Bad(e) => self.note(format!("the server sent an unusable message: {e}")),
                Event::Msg(ServerMsg::Result(r)) => {
                    let e = WireError::new(
                        "unknown-id",
                        format!("no request {} is waiting for a result", r.id),
                    )
                    .about(Some(r.id));
                    self.note(format!("ignored a result for request {}", r.id));
                    self.send_error(&e);
                }
                Event::Msg(ServerMsg::Error { code, message, .. }) => {
                    self.note(format!("the server reported {code}: {message}"));
                }
                Event::Msg(_) => {}
            }
        }
    }

    fn outcome_of(r: ResultMsg) -> Outcome {
        let status = match r.outcome {
            WireOutcome::Success => Status::Success,
            WireOutcome::Failure(reason) => Status::Failure { reason },
            WireOutcome::Timeout(reason) => Status::Failure {
                reason: format!("timed out on the robot: {reason}"),
            },
            WireOutcome::Cancelled(reason) => Status::Cancelled { reason },
        };
        Outcome {
            status,
            observation: r.observation,
            duration_s: r.duration_s,
        }
    }

    fn empty(status: Status, started: Instant) -> Outcome {
        Outcome {
            status,
            observation: Observation::default(),
            duration_s: started.elapsed().as_secs_f64(),
        }
    }

    fn run_request(&mut self, id: u64, call: &SkillCall) -> Outcome {
        let started = Instant::now();
        let unknown = |reason: String| Self::empty(Status::Unknown { reason }, started);
        let timeout_s = self.cfg.request_timeout.as_secs_f64();
        let req = ClientMsg::Request(request_of(id, call, timeout_s, self.acked));
        let deadline = started + self.cfg.request_timeout + self.cfg.heartbeat_timeout;
        let mut cancel_by: Option<Instant> = None;
        let mut lost: Option<String> = match self.send(&req) {
            Ok(()) => None,
            Err(e) => Some(format!("sending request {id} failed: {e}")),
        };
        self.stats.requests += 1;
        loop {
            if let Some(why) = lost.take() {
                match self.reconnect(&why) {
                    Err(e) => return unknown(format!("request {id} ({}): {e}", call.text)),
                    Ok(false) => {
                        return unknown(format!(
                            "request {id} ({}): {why}; the robot's server started a new session, \
                             so it cannot say whether the skill ran; not re-sent",
                            call.text
                        ));
                    }
                    Ok(true) => {
                        self.stats.queries += 1;
                        if let Err(e) = self.send(&ClientMsg::Query { id }) {
                            lost = Some(format!("asking for request {id} failed: {e}"));
                            continue;
                        }
                    }
                }
            }
            let now = Instant::now();
            if cancel_by.is_none() && (self.interrupted() || now >= deadline) {
                let why = if self.interrupted() {
                    "interrupted"
                } else {
                    "request time-out"
                };
                self.note(format!("cancelling request {id}: {why}"));
                self.stats.cancels += 1;
                let _ = self.send(&ClientMsg::Cancel { id });
                cancel_by = Some(now + self.cfg.cancel_grace);
            }
            if let Some(by) = cancel_by.filter(|by| now >= *by) {
                let _ = by;
                return unknown(format!(
                    "request {id} ({}): no result {} s after cancelling it",
                    call.text,
                    self.cfg.cancel_grace.as_secs_f64()
                ));
            }
            let silent = self.conn.as_ref().map_or(Duration::MAX, Conn::silent_for);
            if silent >= self.cfg.heartbeat_timeout {
                lost = Some(format!(
                    "heartbeat time-out: nothing from the robot for {:.1} s",
                    silent.as_secs_f64()
                ));
                continue;
            }
            let wait = (self.cfg.heartbeat_timeout - silent).min(Duration::from_millis(50));
            match self.next_event(Instant::now() + wait) {
                None => {}
                Some(Event::Closed(why)) => lost = Some(format!("connection lost: {why}")),
                Some(Event::Bad(e)) => {
                    if e.id == Some(id) {
                        return unknown(format!(
                            "request {id} ({}): the robot's result cannot be read: {e}",
                            call.text
                        ));
                    }
                    self.note(format!("the server sent an unusable message: {e}"));
                }
                Some(Event::Msg(m)) => match m {
                    ServerMsg::Result(r) if r.id == id => {
                        self.acked = Some(id);
                        return Self::outcome_of(r);
                    }
                    ServerMsg::Result(r) => {
                        let e = WireError::new(
                            "unknown-id",
                            format!("a result for request {} while {id} is waiting", r.id),
                        )
                        .about(Some(r.id));
                        self.send_error(&e);
                    }
                    ServerMsg::Unknown { id: u } if u == id => {
                        // The same session never received it: safe to send.
                        self.stats.resent += 1;
                        self.stats.requests += 1;
                        self.note(format!("request {id} never reached the robot: sent again"));
                        if let Err(e) = self.send(&req) {
                            lost = Some(format!("sending request {id} again failed: {e}"));
                        }
                    }
                    ServerMsg::Forgotten { id: u } if u == id => {
                        return unknown(format!("the robot forgot the outcome of request {id}"));
                    }
                    ServerMsg::Error {
                        code,
                        message,
                        id: Some(u),
                    } if u == id => {
                        let reason = format!("the robot refused request {id}: {code}: {message}");
                        match code.as_str() {
                            "unknown-skill" | "bad-params" | "in-progress" | "malformed" => {
                                // Refused before anything ran.
                                self.acked = Some(id);
                                return Self::empty(Status::Failure { reason }, started);
                            }
                            // A cancel that came too late, a crashed handler:
                            // the result follows.
                            "unknown-id" | "internal" => {}
                            _ => return unknown(reason),
                        }
                    }
                    ServerMsg::Error { code, message, .. } => {
                        self.note(format!("the server reported {code}: {message}"));
                    }
                    ServerMsg::Welcome { .. } | ServerMsg::Capabilities(_) => {
                        let e = WireError::new(
                            "unexpected",
                            "welcome and capabilities come once, after hello",
                        );
                        self.send_error(&e);
                    }
                    _ => {}
                },
            }
        }
    }
}

impl SkillAdapter for RemoteAdapter {
    fn execute(&mut self, call: &SkillCall) -> Outcome {
        let started = Instant::now();
        let id = self.next_id;
        self.next_id += 1;
        if self.interrupted() {
            return Self::empty(
                Status::Cancelled {
                    reason: "interrupted before the step was sent".into(),
                },
                started,
            );
        }
        self.drain();
        let (skill, _) = params_of(&call.primitive);
        if !self.skills.iter().any(|s| s.name == skill) {
            let offered: Vec<&str> = self.skills.iter().map(|s| s.name.as_str()).collect();
            return Self::empty(
                Status::Failure {
                    reason: format!(
                        "the robot does not offer the skill {skill} (it offers: {})",
                        offered.join(", ")
                    ),
                },
                started,
            );
        }
        if !self.healthy() {
            let why = match &self.conn {
                None => "the connection was lost".to_string(),
                Some(c) => format!(
                    "nothing from the robot for {:.1} s",
                    c.silent_for().as_secs_f64()
                ),
            };
            // Nothing is waiting: reconnecting cannot run anything twice.
            if let Err(e) = self.reconnect(&why) {
                return Self::empty(Status::Unreachable { reason: e }, started);
            }
        }
        self.run_request(id, call)
    }
}

impl Drop for RemoteAdapter {
    fn drop(&mut self) {
        self.bye();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_addresses() {
        assert_eq!(
            parse_robot_address("tcp://127.0.0.1:7000").ok(),
            Some("127.0.0.1:7000".into())
        );
        assert_eq!(
            parse_robot_address("robot.local:9").ok(),
            Some("robot.local:9".into())
        );
        assert_eq!(
            parse_robot_address("tcp://[::1]:7000/").ok(),
            Some("[::1]:7000".into())
        );
        for bad in [
            "http://x:1",
            "tcp://x",
            "tcp://:80",
            "tcp://x:0",
            "tcp://x:99999",
            "tcp://x:1/path",
        ] {
            let e = parse_robot_address(bad).err();
            assert!(
                matches!(e, Some(ConnectError::BadAddress { .. })),
                "{bad}: {e:?}"
            );
        }
    }
}
