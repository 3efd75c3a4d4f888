//! The messages of the remote skill protocol (`skills/PROTOCOL.md`) and
//! their JSON lines: typed messages in, one line out, and every way a line
//! can be wrong as a [`WireError`] with the protocol's error code.

use indexmap::IndexMap;
use momagraph_graph::json::{edge_to_value, from_value, node_to_value, state_to_value};
use momagraph_graph::update::Observation;
use momagraph_graph::{Edge, Node, NodeState};
use serde_json::{Map, Value, json};

use crate::skill::{Direction, Primitive, SkillCall};

/// The protocol version this crate speaks.
pub const PROTOCOL_VERSION: u64 = 1;
/// The longest message, in bytes without its newline.
pub const MAX_MESSAGE_BYTES: usize = 1 << 20;
/// The most outcomes a server remembers per session.
pub const MAX_REMEMBERED: usize = 1024;
/// The largest request id (integers stay exact in every JSON reader).
pub const MAX_ID: u64 = 1 << 53;

/// A message that could not be used, with the protocol's error code.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{code}: {message}")]
pub struct WireError {
    /// The error code (`malformed`, `too-large`, ...; see PROTOCOL.md).
    pub code: &'static str,
    /// What is wrong, naming the field.
    pub message: String,
    /// The request the message was about, when it could be read.
    pub id: Option<u64>,
}

impl WireError {
    /// An error with a code and a message.
    pub fn new(code: &'static str, message: impl Into<String>) -> WireError {
        WireError {
            code,
            message: message.into(),
            id: None,
        }
    }

    /// The same error about request `id`.
    pub fn about(mut self, id: Option<u64>) -> WireError {
        self.id = id;
        self
    }

    /// The `error` message that reports it.
    pub fn to_line(&self) -> String {
        error_line(self.code, &self.message, self.id)
    }
}

/// The `error` line with `code`, `message` and an optional request id.
pub fn error_line(code: &str, message: &str, id: Option<u64>) -> String {
    let mut v = json!({"type": "error", "code": code, "message": message});
    if let Some(id) = id {
        v["id"] = json!(id);
    }
    line(&v)
}

/// One JSON value as a protocol line (with its newline).
pub fn line(v: &Value) -> String {
    let mut s = v.to_string();
    s.push('\n');
    s
}

fn malformed(message: impl Into<String>) -> WireError {
    WireError::new("malformed", message)
}

/// Field access on a message object, with errors that name the field.
struct Fields<'a> {
    what: &'static str,
    m: &'a Map<String, Value>,
}

impl<'a> Fields<'a> {
    fn get(&self, k: &str) -> Option<&'a Value> {
        self.m.get(k).filter(|v| !v.is_null())
    }
    fn bad(&self, k: &str, expected: &str) -> WireError {
        malformed(format!("{}.{k}: expected {expected}", self.what))
    }
    fn u64(&self, k: &str) -> Result<u64, WireError> {
        self.opt_u64(k)?.ok_or_else(|| self.bad(k, "an integer"))
    }
    fn opt_u64(&self, k: &str) -> Result<Option<u64>, WireError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => v
                .as_u64()
                .filter(|n| *n <= MAX_ID)
                .map(Some)
                .ok_or_else(|| self.bad(k, "an integer from 0 to 2^53")),
        }
    }
    fn id(&self) -> Result<u64, WireError> {
        match self.get("id").and_then(Value::as_u64) {
            Some(n) if (1..=MAX_ID).contains(&n) => Ok(n),
            _ => Err(self.bad("id", "an integer from 1 to 2^53")),
        }
    }
    fn str(&self, k: &str) -> Result<&'a str, WireError> {
        self.opt_str(k)?.ok_or_else(|| self.bad(k, "a string"))
    }
    fn opt_str(&self, k: &str) -> Result<Option<&'a str>, WireError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => v.as_str().map(Some).ok_or_else(|| self.bad(k, "a string")),
        }
    }
    fn secs(&self, k: &str) -> Result<Option<f64>, WireError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => v
                .as_f64()
                .filter(|s| s.is_finite() && *s >= 0.0)
                .map(Some)
                .ok_or_else(|| self.bad(k, "seconds (a number ≥ 0)")),
        }
    }
    fn bool(&self, k: &str) -> Result<bool, WireError> {
        match self.get(k) {
            None => Ok(false),
            Some(v) => v.as_bool().ok_or_else(|| self.bad(k, "true or false")),
        }
    }
    fn object(&self, k: &str) -> Result<Option<&'a Map<String, Value>>, WireError> {
        match self.get(k) {
            None => Ok(None),
            Some(v) => v
                .as_object()
                .map(Some)
                .ok_or_else(|| self.bad(k, "an object")),
        }
    }
}

/// Parses a line into a JSON object and its `type`.
fn object_of(text: &str) -> Result<(Map<String, Value>, String), WireError> {
    let v: Value = serde_json::from_str(text).map_err(|e| malformed(format!("not JSON: {e}")))?;
    let Value::Object(m) = v else {
        return Err(malformed("a message must be a JSON object"));
    };
    let ty = match m.get("type") {
        Some(Value::String(s)) => s.clone(),
        _ => return Err(malformed("message.type: expected a string")),
    };
    Ok((m, ty))
}

/// The plan step a request executes (what the simulator needs besides the
/// primitive: the action schema and the setting level).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepInfo {
    /// The action schema (`light-burner`).
    pub action: String,
    /// The affected node.
    pub target: Option<String>,
    /// The node the hand touches.
    pub part: Option<String>,
    /// The functional edge the step relies on.
    pub edge: Option<String>,
    /// A setting level.
    pub level: Option<String>,
    /// One line for people.
    pub text: String,
}

/// A `request`.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The request id.
    pub id: u64,
    /// The skill name.
    pub skill: String,
    /// Its parameters (checked against the skill's schema by [`call_of`]).
    pub params: Map<String, Value>,
    /// The plan step.
    pub step: StepInfo,
    /// Seconds the skill may take.
    pub timeout_s: Option<f64>,
    /// The highest id whose result the client has (with all lower ones).
    pub ack: Option<u64>,
}

/// A message from the client.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMsg {
    /// Start or resume a session.
    Hello {
        /// The protocol version.
        version: u64,
        /// The token, if any.
        token: Option<String>,
        /// The client's name, for logs.
        client: String,
        /// The session to resume.
        resume: Option<String>,
    },
    /// Execute a skill.
    Request(Request),
    /// Stop a running request.
    Cancel {
        /// Which.
        id: u64,
    },
    /// Ask for the outcome of a request.
    Query {
        /// Which.
        id: u64,
    },
    /// Liveness.
    Heartbeat {
        /// Echoed back.
        seq: u64,
    },
    /// End the session.
    Bye,
    /// The client could not use a server message.
    Error {
        /// The code.
        code: String,
        /// Its message.
        message: String,
    },
}

/// Parses a line from a client.
pub fn parse_client(text: &str) -> Result<ClientMsg, WireError> {
    let (m, ty) = object_of(text)?;
    let f = Fields { what: "", m: &m };
    let f = Fields {
        what: match ty.as_str() {
            "hello" => "hello",
            "request" => "request",
            "cancel" => "cancel",
            "query" => "query",
            "heartbeat" => "heartbeat",
            "bye" => "bye",
            "error" => "error",
            "welcome" | "capabilities" | "progress" | "result" | "running" | "unknown"
            | "forgotten" => {
                return Err(WireError::new(
                    "unexpected",
                    format!("a client does not send {ty:?} messages"),
                )
                .about(f.get("id").and_then(Value::as_u64)));
            }
            other => {
                return Err(WireError::new(
                    "unknown-type",
                    format!("unknown message type {other:?}"),
                ));
            }
        },
        m: &m,
    };
    Ok(match f.what {
        "hello" => ClientMsg::Hello {
            version: f.u64("version")?,
            token: f.opt_str("token")?.map(str::to_string),
            client: f.opt_str("client")?.unwrap_or("unnamed").to_string(),
            resume: f.opt_str("resume")?.map(str::to_string),
        },
        "request" => {
            let id = f.id()?;
            let with_id = |e: WireError| e.about(Some(id));
            let step = match f.object("step").map_err(with_id)? {
                None => StepInfo::default(),
                Some(s) => {
                    let g = Fields {
                        what: "request.step",
                        m: s,
                    };
                    let opt = |k| g.opt_str(k).map(|s| s.map(str::to_string));
                    StepInfo {
                        action: g.opt_str("action").map_err(with_id)?.unwrap_or("").into(),
                        target: opt("target").map_err(with_id)?,
                        part: opt("part").map_err(with_id)?,
                        edge: opt("edge").map_err(with_id)?,
                        level: opt("level").map_err(with_id)?,
                        text: g.opt_str("text").map_err(with_id)?.unwrap_or("").into(),
                    }
                }
            };
            ClientMsg::Request(Request {
                id,
                skill: f.str("skill").map_err(with_id)?.to_string(),
                params: f
                    .object("params")
                    .map_err(with_id)?
                    .cloned()
                    .unwrap_or_default(),
                step,
                timeout_s: f.secs("timeout_s").map_err(with_id)?,
                ack: f.opt_u64("ack").map_err(with_id)?,
            })
        }
        "cancel" => ClientMsg::Cancel { id: f.id()? },
        "query" => ClientMsg::Query { id: f.id()? },
        "heartbeat" => ClientMsg::Heartbeat {
            seq: f.opt_u64("seq")?.unwrap_or(0),
        },
        "bye" => ClientMsg::Bye,
        _ => ClientMsg::Error {
            code: f.opt_str("code")?.unwrap_or("").to_string(),
            message: f.opt_str("message")?.unwrap_or("").to_string(),
        },
    })
}

/// How a request ended, on the wire.
#[derive(Debug, Clone, PartialEq)]
pub enum WireOutcome {
    /// The skill ran to its end.
    Success,
    /// It could not be carried out.
    Failure(String),
    /// It was cancelled.
    Cancelled(String),
    /// It did not finish within its time-out.
    Timeout(String),
}

/// A `result`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultMsg {
    /// The request.
    pub id: u64,
    /// How it ended.
    pub outcome: WireOutcome,
    /// What the robot saw.
    pub observation: Observation,
    /// Seconds it took.
    pub duration_s: f64,
    /// Whether this answers a `query`.
    pub replay: bool,
}

/// One skill a server offers.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillInfo {
    /// Its name.
    pub name: String,
    /// One line for people.
    pub doc: String,
    /// The JSON Schema of its parameters.
    pub params: Value,
}

/// A message from the server.
#[derive(Debug, Clone, PartialEq)]
pub enum ServerMsg {
    /// The session is open.
    Welcome {
        /// The protocol version.
        version: u64,
        /// The server's name.
        server: String,
        /// The session id (for `resume`).
        session: String,
        /// Whether the session asked for was resumed.
        resumed: bool,
        /// The session's last request id.
        last_id: Option<u64>,
        /// Seconds of silence after which the server drops the client.
        idle_timeout_s: f64,
    },
    /// The skills offered.
    Capabilities(Vec<SkillInfo>),
    /// A running skill is alive.
    Progress {
        /// The request.
        id: u64,
        /// How far, 0 to 1, when known.
        fraction: Option<f64>,
        /// In words.
        message: String,
    },
    /// A request ended.
    Result(ResultMsg),
    /// Answer to `query`: still running.
    Running {
        /// The request.
        id: u64,
    },
    /// Answer to `query`: never received.
    Unknown {
        /// The request.
        id: u64,
    },
    /// Answer to `query`: acknowledged and dropped.
    Forgotten {
        /// The request.
        id: u64,
    },
    /// Answer to a heartbeat.
    Heartbeat {
        /// The heartbeat's `seq`.
        seq: u64,
    },
    /// The server could not act on a message.
    Error {
        /// The code.
        code: String,
        /// Its message.
        message: String,
        /// The request it is about.
        id: Option<u64>,
    },
}

/// Parses a line from a server.
pub fn parse_server(text: &str) -> Result<ServerMsg, WireError> {
    let (m, ty) = object_of(text)?;
    let what = match ty.as_str() {
        "welcome" => "welcome",
        "capabilities" => "capabilities",
        "progress" => "progress",
        "result" => "result",
        "running" => "running",
        "unknown" => "unknown",
        "forgotten" => "forgotten",
        "heartbeat" => "heartbeat",
        "error" => "error",
        "hello" | "request" | "cancel" | "query" | "bye" => {
            return Err(WireError::new(
                "unexpected",
                format!("a server does not send {ty:?} messages"),
            ));
        }
        other => {
            return Err(WireError::new(
                "unknown-type",
                format!("unknown message type {other:?}"),
            ));
        }
    };
    let f = Fields { what, m: &m };
    Ok(match what {
        "welcome" => ServerMsg::Welcome {
            version: f.u64("version")?,
            server: f.opt_str("server")?.unwrap_or("unnamed").to_string(),
            session: f.str("session")?.to_string(),
            resumed: f.bool("resumed")?,
            last_id: f.opt_u64("last_id")?,
            idle_timeout_s: f.secs("idle_timeout_s")?.unwrap_or(f64::INFINITY),
        },
        "capabilities" => {
            let Some(Value::Array(items)) = f.get("skills") else {
                return Err(f.bad("skills", "an array"));
            };
            let mut skills = Vec::new();
            for (i, s) in items.iter().enumerate() {
                let Some(o) = s.as_object() else {
                    return Err(malformed(format!(
                        "capabilities.skills[{i}]: expected an object"
                    )));
                };
                let g = Fields {
                    what: "capabilities.skills[]",
                    m: o,
                };
                skills.push(SkillInfo {
                    name: g.str("name")?.to_string(),
                    doc: g.opt_str("doc")?.unwrap_or("").to_string(),
                    params: o.get("params").cloned().unwrap_or(json!({})),
                });
            }
            ServerMsg::Capabilities(skills)
        }
        "progress" => ServerMsg::Progress {
            id: f.id()?,
            fraction: match f.get("fraction") {
                None => None,
                Some(v) => Some(
                    v.as_f64()
                        .filter(|x| (0.0..=1.0).contains(x))
                        .ok_or_else(|| f.bad("fraction", "a number from 0 to 1"))?,
                ),
            },
            message: f.opt_str("message")?.unwrap_or("").to_string(),
        },
        "result" => {
            let id = f.id()?;
            let with_id = |e: WireError| e.about(Some(id));
            let o = f.object("outcome").map_err(with_id)?;
            let Some(o) = o else {
                return Err(f.bad("outcome", "an object").about(Some(id)));
            };
            let g = Fields {
                what: "result.outcome",
                m: o,
            };
            let reason = || g.opt_str("reason").map(|r| r.unwrap_or("").to_string());
            let outcome = match g.str("status").map_err(with_id)? {
                "success" => WireOutcome::Success,
                "failure" => WireOutcome::Failure(reason().map_err(with_id)?),
                "cancelled" => WireOutcome::Cancelled(reason().map_err(with_id)?),
                "timeout" => WireOutcome::Timeout(reason().map_err(with_id)?),
                other => {
                    return Err(malformed(format!(
                        "result.outcome.status: expected success, failure, cancelled or timeout, got {other:?}"
                    ))
                    .about(Some(id)));
                }
            };
            let observation = match f.object("observation").map_err(with_id)? {
                None => Observation::default(),
                Some(o) => observation_from_json(o).map_err(with_id)?,
            };
            ServerMsg::Result(ResultMsg {
                id,
                outcome,
                observation,
                duration_s: f.secs("duration_s").map_err(with_id)?.unwrap_or(0.0),
                replay: f.bool("replay").map_err(with_id)?,
            })
        }
        "running" => ServerMsg::Running { id: f.id()? },
        "unknown" => ServerMsg::Unknown { id: f.id()? },
        "forgotten" => ServerMsg::Forgotten { id: f.id()? },
        "heartbeat" => ServerMsg::Heartbeat {
            seq: f.opt_u64("seq")?.unwrap_or(0),
        },
        _ => ServerMsg::Error {
            code: f.opt_str("code")?.unwrap_or("").to_string(),
            message: f.opt_str("message")?.unwrap_or("").to_string(),
            id: f.opt_u64("id")?,
        },
    })
}

/// The line of a server message.
pub fn server_line(msg: &ServerMsg) -> String {
    let v = match msg {
        ServerMsg::Welcome {
            version,
            server,
            session,
            resumed,
            last_id,
            idle_timeout_s,
        } => json!({"type": "welcome", "version": version, "server": server,
            "session": session, "resumed": resumed, "last_id": last_id,
            "idle_timeout_s": idle_timeout_s, "max_message_bytes": MAX_MESSAGE_BYTES}),
        ServerMsg::Capabilities(skills) => json!({"type": "capabilities", "skills":
            skills.iter().map(|s| json!({"name": s.name, "doc": s.doc, "params": s.params})).collect::<Vec<_>>()}),
        ServerMsg::Progress {
            id,
            fraction,
            message,
        } => json!({"type": "progress", "id": id, "fraction": fraction, "message": message}),
        ServerMsg::Result(r) => {
            let (status, reason) = match &r.outcome {
                WireOutcome::Success => ("success", None),
                WireOutcome::Failure(s) => ("failure", Some(s)),
                WireOutcome::Cancelled(s) => ("cancelled", Some(s)),
                WireOutcome::Timeout(s) => ("timeout", Some(s)),
            };
            let mut outcome = json!({"status": status});
            if let Some(r) = reason {
                outcome["reason"] = json!(r);
            }
            json!({"type": "result", "id": r.id, "outcome": outcome,
                "observation": observation_to_json(&r.observation),
                "duration_s": r.duration_s, "replay": r.replay})
        }
        ServerMsg::Running { id } => json!({"type": "running", "id": id}),
        ServerMsg::Unknown { id } => json!({"type": "unknown", "id": id}),
        ServerMsg::Forgotten { id } => json!({"type": "forgotten", "id": id}),
        ServerMsg::Heartbeat { seq } => json!({"type": "heartbeat", "seq": seq}),
        ServerMsg::Error { code, message, id } => return error_line(code, message, *id),
    };
    line(&v)
}

/// The line of a client message.
pub fn client_line(msg: &ClientMsg) -> String {
    let v = match msg {
        ClientMsg::Hello {
            version,
            token,
            client,
            resume,
        } => {
            json!({"type": "hello", "version": version, "token": token, "client": client, "resume": resume})
        }
        ClientMsg::Request(r) => {
            let s = &r.step;
            json!({"type": "request", "id": r.id, "skill": r.skill, "params": r.params,
                "step": {"action": s.action, "target": s.target, "part": s.part,
                         "edge": s.edge, "level": s.level, "text": s.text},
                "timeout_s": r.timeout_s, "ack": r.ack})
        }
        ClientMsg::Cancel { id } => json!({"type": "cancel", "id": id}),
        ClientMsg::Query { id } => json!({"type": "query", "id": id}),
        ClientMsg::Heartbeat { seq } => json!({"type": "heartbeat", "seq": seq}),
        ClientMsg::Bye => json!({"type": "bye"}),
        ClientMsg::Error { code, message } => return error_line(code, message, None),
    };
    line(&v)
}

/// An observation as the protocol's JSON object.
pub fn observation_to_json(o: &Observation) -> Value {
    let states: Map<String, Value> = o
        .states
        .iter()
        .map(|(k, s)| (k.clone(), state_to_value(s)))
        .collect();
    json!({"states": states, "missing": o.missing,
        "nodes": o.new_nodes.iter().map(node_to_value).collect::<Vec<_>>(),
        "edges": o.new_edges.iter().map(edge_to_value).collect::<Vec<_>>(),
        "source": o.source})
}

/// Reads nodes and edges (annotation form) through the graph crate's reader;
/// any field it could not interpret is an error naming it.
fn read_fragment(
    nodes: Value,
    edges: Value,
    what: &str,
) -> Result<(Vec<Node>, Vec<Edge>), WireError> {
    let g = from_value(json!({"task_instruction": "", "nodes": nodes, "edges": edges})).map_err(
        |e| {
            let d = e.diagnostics();
            let first = d
                .first()
                .map(|d| format!("{}: {}", d.path, d.message))
                .unwrap_or_else(|| e.to_string());
            malformed(format!("{what}: {first}"))
        },
    )?;
    if let Some((path, problems)) = g.uninterpreted.iter().next() {
        let why = problems
            .first()
            .map_or("cannot be read", |d| d.message.as_str());
        return Err(malformed(format!("{what}: {path}: {why}")));
    }
    Ok((g.nodes, g.edges))
}

/// Reads the protocol's observation object.
pub fn observation_from_json(m: &Map<String, Value>) -> Result<Observation, WireError> {
    let f = Fields {
        what: "result.observation",
        m,
    };
    let mut states: IndexMap<String, NodeState> = IndexMap::new();
    if let Some(s) = f.object("states")? {
        let as_nodes: Vec<Value> = s
            .iter()
            .map(|(k, v)| json!({"id": k, "label": k, "state": v}))
            .collect();
        let (nodes, _) = read_fragment(
            Value::Array(as_nodes),
            json!([]),
            "result.observation.states",
        )?;
        for n in nodes {
            states.insert(n.id, n.state);
        }
    }
    let missing = match f.get("missing") {
        None => Vec::new(),
        Some(Value::Array(a)) => a
            .iter()
            .map(|v| v.as_str().map(str::to_string))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| f.bad("missing", "an array of node ids"))?,
        Some(_) => return Err(f.bad("missing", "an array of node ids")),
    };
    let nodes = f.get("nodes").cloned().unwrap_or(json!([]));
    let edges = f.get("edges").cloned().unwrap_or(json!([]));
    if !nodes.is_array() {
        return Err(f.bad("nodes", "an array"));
    }
    if !edges.is_array() {
        return Err(f.bad("edges", "an array"));
    }
    let (new_nodes, new_edges) = read_fragment(nodes, edges, "result.observation")?;
    Ok(Observation {
        states,
        missing,
        new_nodes,
        new_edges,
        source: f.opt_str("source")?.unwrap_or("").to_string(),
    })
}

/// The kind of one parameter in the skill table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Str,
    Num,
    Pose,
    Dir,
}

/// A parameter: name, kind, required.
type Param = (&'static str, Kind, bool);

/// The Q5 primitives and their parameters: one table drives the
/// capabilities message and request checking (PROTOCOL.md and the Python
/// server's SCHEMAS copy it).
const SKILLS: &[(&str, &str, &[Param])] = &[
    (
        "navigate",
        "move the base to a place",
        &[("place", Kind::Str, true), ("pose", Kind::Pose, false)],
    ),
    (
        "reach",
        "move the hand to a pose",
        &[("pose", Kind::Pose, true)],
    ),
    (
        "grasp",
        "grasp a part or portable object",
        &[("part", Kind::Str, true)],
    ),
    ("release", "open the hand", &[]),
    (
        "press",
        "press a button, switch or remote key",
        &[("part", Kind::Str, true)],
    ),
    (
        "rotate",
        "rotate a knob or handle",
        &[
            ("part", Kind::Str, true),
            ("angle_deg", Kind::Num, true),
            ("direction", Kind::Dir, true),
        ],
    ),
    ("pull", "pull a handle", &[("part", Kind::Str, true)]),
    (
        "push",
        "push a handle or door",
        &[("part", Kind::Str, true)],
    ),
    (
        "insert",
        "insert the held plug into a socket",
        &[("plug", Kind::Str, true), ("into", Kind::Str, true)],
    ),
    (
        "place",
        "put the held object down, or onto another",
        &[("object", Kind::Str, true), ("on", Kind::Str, false)],
    ),
];

/// The capabilities of a server that runs every Q5 primitive.
pub fn q5_capabilities() -> Vec<SkillInfo> {
    SKILLS
        .iter()
        .map(|(name, doc, params)| {
            let mut props = Map::new();
            let mut required = Vec::new();
            for (p, k, req) in *params {
                let schema = match k {
                    Kind::Str => json!({"type": "string"}),
                    Kind::Num => json!({"type": "number"}),
                    Kind::Pose => {
                        json!({"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3})
                    }
                    Kind::Dir => json!({"enum": ["clockwise", "counterclockwise"]}),
                };
                props.insert((*p).to_string(), schema);
                if *req {
                    required.push(*p);
                }
            }
            SkillInfo {
                name: (*name).to_string(),
                doc: (*doc).to_string(),
                params: json!({"type": "object", "properties": props, "required": required}),
            }
        })
        .collect()
}

/// The skill name and parameters of a primitive.
pub fn params_of(p: &Primitive) -> (String, Map<String, Value>) {
    let mut v = serde_json::to_value(p).unwrap_or(Value::Null);
    let name = v
        .get("primitive")
        .and_then(Value::as_str)
        .unwrap_or("")
        .to_string();
    let mut params = v.as_object_mut().map(std::mem::take).unwrap_or_default();
    params.shift_remove("primitive");
    params.retain(|_, v| !v.is_null());
    (name, params)
}

/// The request that executes `call`.
pub fn request_of(id: u64, call: &SkillCall, timeout_s: f64, ack: Option<u64>) -> Request {
    let (skill, params) = params_of(&call.primitive);
    Request {
        id,
        skill,
        params,
        step: StepInfo {
            action: call.action.clone(),
            target: call.target.clone(),
            part: call.part.clone(),
            edge: call.edge.clone(),
            level: call.level.clone(),
            text: call.text.clone(),
        },
        timeout_s: Some(timeout_s),
        ack,
    }
}

/// The skill call a request asks for, its parameters checked against the
/// skill table (`unknown-skill`, `bad-params`).
pub fn call_of(r: &Request) -> Result<SkillCall, WireError> {
    let Some((_, _, spec)) = SKILLS.iter().find(|(n, _, _)| *n == r.skill) else {
        return Err(WireError::new(
            "unknown-skill",
            format!("no skill {:?} (see capabilities)", r.skill),
        )
        .about(Some(r.id)));
    };
    let bad = |p: &str, what: &str| {
        WireError::new("bad-params", format!("request.params.{p}: expected {what}"))
            .about(Some(r.id))
    };
    for k in r.params.keys() {
        if !spec.iter().any(|(p, _, _)| p == k) {
            return Err(WireError::new(
                "bad-params",
                format!("request.params.{k}: {} takes no such parameter", r.skill),
            )
            .about(Some(r.id)));
        }
    }
    let mut strs: IndexMap<&str, String> = IndexMap::new();
    let mut pose = None;
    let mut num = 0.0;
    let mut dir = Direction::Clockwise;
    for (p, k, req) in *spec {
        let v = r.params.get(*p).filter(|v| !v.is_null());
        let Some(v) = v else {
            if *req {
                return Err(bad(p, "a value (required)"));
            }
            continue;
        };
        match k {
            Kind::Str => {
                strs.insert(p, v.as_str().ok_or_else(|| bad(p, "a string"))?.to_string());
            }
            Kind::Num => {
                num = v
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| bad(p, "a number"))?;
            }
            Kind::Pose => {
                let a = v
                    .as_array()
                    .filter(|a| a.len() == 3)
                    .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
                    .filter(|a| a.iter().all(|x| x.is_finite()))
                    .ok_or_else(|| bad(p, "[x, y, z] in metres"))?;
                pose = Some([a[0], a[1], a[2]]);
            }
            Kind::Dir => {
                dir = match v.as_str() {
                    Some("clockwise") => Direction::Clockwise,
                    Some("counterclockwise") => Direction::Counterclockwise,
                    _ => return Err(bad(p, "\"clockwise\" or \"counterclockwise\"")),
                };
            }
        }
    }
    let mut s = |k: &str| strs.shift_remove(k).unwrap_or_default();
    let primitive = match r.skill.as_str() {
        "navigate" => Primitive::Navigate {
            place: s("place"),
            pose,
        },
        "reach" => Primitive::Reach {
            pose: pose.unwrap_or_default(),
        },
        "grasp" => Primitive::Grasp { part: s("part") },
        "release" => Primitive::Release,
        "press" => Primitive::Press { part: s("part") },
        "rotate" => Primitive::Rotate {
            part: s("part"),
            angle_deg: num,
            direction: dir,
        },
        "pull" => Primitive::Pull { part: s("part") },
        "push" => Primitive::Push { part: s("part") },
        "insert" => Primitive::Insert {
            plug: s("plug"),
            into: s("into"),
        },
        _ => {
            let object = s("object");
            let on = strs.shift_remove("on");
            Primitive::Place { object, on }
        }
    };
    let st = &r.step;
    Ok(SkillCall {
        primitive,
        // The compiled skill of every Q5 step is named as its primitive.
        skill: r.skill.clone(),
        action: st.action.clone(),
        target: st.target.clone(),
        part: st.part.clone(),
        edge: st.edge.clone(),
        level: st.level.clone(),
        text: st.text.clone(),
    })
}
