//! The two JSON spellings of a task scene graph, read leniently and written
//! canonically.
//!
//! # Input
//!
//! [`parse_graph`] accepts both forms of DESIGN.md and detects them per
//! element, so a file may even mix them:
//!
//! * **annotation form**: nodes are objects `{"id", "label", ...}`; edges
//!   name their ends by `{"id", "label"}` objects;
//! * **model-output form**: nodes are label strings and `object1`/`object2`
//!   are strings.
//!
//! *Derived ids.* A node written as a string (or an object without `id`)
//! gets an id derived from its label: lowercased, every run of characters
//! other than ASCII letters and digits replaced by one `_`, trimmed of `_`
//! (`"Ceiling Light"` → `ceiling_light`). When several such nodes derive the
//! same id, they are numbered from 1 in order of appearance: three `"handle"`
//! nodes become `handle1`, `handle2`, `handle3`.
//!
//! *Edge references in model-output form.* A string end `s` (or an object
//! end with a `label` but no `id`) refers to the node whose id is exactly
//! `s`, else to the node whose id is the derived id of `s`. So with two
//! `"handle"` nodes an edge writes `"handle1"` or `"handle2"`; a bare
//! `"handle"` is ambiguous, is kept as written and is reported by
//! validation as an unknown node that names the candidates.
//!
//! *Vocabulary* is matched leniently (see [`crate::vocab`]). Edges without
//! `relation_id` get `e1`, `e2`, ... by position.
//!
//! *Nothing is dropped.* Unknown fields at every level are kept in the
//! `extra` maps. A known field whose value cannot be interpreted (an unknown
//! functional relation, a confidence that is a string, a malformed box) is
//! kept verbatim in the `extra` map of its level under its own key, the
//! typed field is left empty, and [`crate::validate::validate`] reports it
//! with its JSON path. Only a graph whose shape is unusable (top level not
//! an object, `nodes` not an array, an edge without `object1`) is an error
//! here: [`GraphError::Structure`] lists all such problems with paths.
//!
//! *Limits.* Input over [`DEFAULT_MAX_BYTES`] (64 MiB, see
//! [`ParseOptions::max_bytes`]) is refused before parsing; nesting deeper
//! than serde_json's recursion limit (128) is an error, never a stack
//! overflow; empty input and non-UTF-8 input are errors with positions.
//!
//! # Output
//!
//! [`to_canonical_json`] writes the annotation form: fields in a fixed
//! order, vocabulary in canonical spelling, optional fields only when set,
//! then the unknown fields in the order they were read.

use std::path::{Path, PathBuf};

use rustc_hash::FxHashMap;
use serde_json::{Map, Number, Value};

use crate::model::{
    ActionType, BBox, Edge, Extra, FunctionType, FunctionalRelation, GoalSpec, Node, NodeKind,
    NodeRef, NodeState, OnOff, OpenClosed, SpatialRelation, TaskGraph,
};
use crate::validate::{Diagnostic, Severity};
use crate::vocab::{Vocabulary, unknown_word_message};

/// The default size limit of a graph file: 64 MiB.
pub const DEFAULT_MAX_BYTES: u64 = 64 * 1024 * 1024;

/// serde_json's nesting limit; deeper input is an error.
pub const MAX_NESTING: usize = 128;

/// Options for reading a graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseOptions {
    /// Inputs larger than this many bytes are refused (default 64 MiB).
    pub max_bytes: u64,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }
}

/// Why a graph could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The input is over the size limit.
    #[error("input is {size} bytes, over the limit of {limit} bytes")]
    TooLarge {
        /// Size of the input in bytes.
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The input is empty or only white space.
    #[error("input is empty")]
    Empty,
    /// The input is not UTF-8.
    #[error("input is not valid UTF-8 at line {line}, column {column} (byte {offset})")]
    NotUtf8 {
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based column (in characters) of the first bad byte.
        column: usize,
        /// 0-based byte offset of the first bad byte.
        offset: usize,
    },
    /// The input is not well-formed JSON.
    #[error("malformed JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json found.
        message: String,
    },
    /// The input nests arrays and objects too deeply.
    #[error("JSON nested deeper than {MAX_NESTING} levels at line {line}, column {column}")]
    TooDeep {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// The JSON is well formed but not shaped like a graph.
    #[error("{}", structure_message(.0))]
    Structure(Vec<Diagnostic>),
}

fn structure_message(diags: &[Diagnostic]) -> String {
    let mut msg = String::from("not a task scene graph: ");
    for (i, d) in diags.iter().enumerate() {
        if i > 0 {
            msg.push_str("; ");
        }
        msg.push_str(&d.to_string());
    }
    msg
}

impl GraphError {
    /// The diagnostics of a [`GraphError::Structure`]; one diagnostic with an
    /// empty path for the other errors.
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            GraphError::Structure(d) => d.clone(),
            other => vec![Diagnostic::error("", "parse", other.to_string())],
        }
    }
}

/// Which spelling a graph was written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraphForm {
    /// Nodes are objects with ids.
    Annotation,
    /// Nodes are label strings.
    ModelOutput,
}

impl GraphForm {
    /// A short name for messages.
    pub fn as_str(self) -> &'static str {
        match self {
            GraphForm::Annotation => "annotation",
            GraphForm::ModelOutput => "model-output",
        }
    }
}

/// The form of a parsed JSON value: model-output when any node is a string.
pub fn detect_form(value: &Value) -> GraphForm {
    let any_string = value
        .get("nodes")
        .and_then(Value::as_array)
        .is_some_and(|nodes| nodes.iter().any(Value::is_string));
    if any_string {
        GraphForm::ModelOutput
    } else {
        GraphForm::Annotation
    }
}

/// Parses a graph in either form with the default options.
pub fn parse_graph(text: &str) -> Result<TaskGraph, GraphError> {
    parse_graph_with(text, &ParseOptions::default())
}

/// Parses a graph in either form.
pub fn parse_graph_with(text: &str, opts: &ParseOptions) -> Result<TaskGraph, GraphError> {
    from_value(parse_value_with(text, opts)?)
}

/// Parses bytes (which must be UTF-8) as a graph with the default options.
pub fn parse_graph_bytes(bytes: &[u8]) -> Result<TaskGraph, GraphError> {
    parse_graph_bytes_with(bytes, &ParseOptions::default())
}

/// Parses bytes (which must be UTF-8) as a graph.
pub fn parse_graph_bytes_with(bytes: &[u8], opts: &ParseOptions) -> Result<TaskGraph, GraphError> {
    check_size(bytes.len() as u64, opts)?;
    let text = utf8(bytes)?;
    parse_graph_with(text, opts)
}

/// Reads and parses a graph file with the default options.
pub fn load_graph(path: impl AsRef<Path>) -> Result<TaskGraph, GraphError> {
    load_graph_with(path, &ParseOptions::default())
}

/// Reads and parses a graph file; the size limit is checked before reading.
pub fn load_graph_with(
    path: impl AsRef<Path>,
    opts: &ParseOptions,
) -> Result<TaskGraph, GraphError> {
    let bytes = read_limited(path.as_ref(), opts)?;
    parse_graph_bytes_with(&bytes, opts)
}

/// Reads a file into memory, refusing it when it is over the size limit.
pub fn read_limited(path: &Path, opts: &ParseOptions) -> Result<Vec<u8>, GraphError> {
    let io = |source| GraphError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_file() {
        check_size(meta.len(), opts)?;
    }
    let bytes = std::fs::read(path).map_err(io)?;
    check_size(bytes.len() as u64, opts)?;
    Ok(bytes)
}

/// Parses text into a JSON value with the size, emptiness and depth checks.
pub fn parse_value_with(text: &str, opts: &ParseOptions) -> Result<Value, GraphError> {
    check_size(text.len() as u64, opts)?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(GraphError::Empty);
    }
    serde_json::from_str(text).map_err(json_error)
}

/// Parses a JSON value into a graph (see the module documentation).
pub fn from_value(value: Value) -> Result<TaskGraph, GraphError> {
    Reader::default().graph(value)
}

fn check_size(size: u64, opts: &ParseOptions) -> Result<(), GraphError> {
    if size > opts.max_bytes {
        Err(GraphError::TooLarge {
            size,
            limit: opts.max_bytes,
        })
    } else {
        Ok(())
    }
}

fn utf8(bytes: &[u8]) -> Result<&str, GraphError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let offset = e.valid_up_to();
        // The prefix is valid UTF-8 by definition of `valid_up_to`.
        let prefix = String::from_utf8_lossy(&bytes[..offset]);
        let line = prefix.matches('\n').count() + 1;
        let column = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        GraphError::NotUtf8 {
            line,
            column,
            offset,
        }
    })
}

fn json_error(e: serde_json::Error) -> GraphError {
    let (line, column) = (e.line(), e.column());
    let full = e.to_string();
    let suffix = format!(" at line {line} column {column}");
    let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    if message.contains("recursion limit exceeded") {
        GraphError::TooDeep { line, column }
    } else {
        GraphError::Json {
            line,
            column,
            message,
        }
    }
}

// ---------------------------------------------------------------------------
// Field interpretation, shared by the reader, the writer and validation.

/// Known top-level keys, in canonical output order.
pub const GRAPH_KEYS: &[&str] = &[
    "task_instruction",
    "action_type",
    "function_type",
    "subgraph_id",
    "scene_id",
    "nodes",
    "edges",
    "goal",
];
/// Known node keys, in canonical output order.
pub const NODE_KEYS: &[&str] = &["id", "label", "kind", "part_of", "state", "bbox"];
/// Known edge keys, in canonical output order.
pub const EDGE_KEYS: &[&str] = &[
    "relation_id",
    "functional_relationship",
    "object1",
    "object2",
    "spatial_relations",
    "is_touching",
    "confidence",
    "hypothesis",
];
/// Known state keys, in canonical output order.
pub const STATE_KEYS: &[&str] = &["power", "door", "water", "setting", "plugged"];

/// How a JSON value's type is named in messages (`a string`).
pub fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Interprets a vocabulary word; the error is the did-you-mean message.
pub fn interp_word<V: Vocabulary>(v: &Value) -> Result<V, String> {
    match v {
        Value::String(s) => V::parse_lenient(s).ok_or_else(|| unknown_word_message::<V>(s)),
        other => Err(format!(
            "{} must be a string, found {}",
            V::WHAT,
            kind_of(other)
        )),
    }
}

/// Interprets an optional vocabulary word: null, `""` and `"none"` are absent.
pub fn interp_opt_word<V: Vocabulary>(v: &Value) -> Result<Option<V>, String> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) if is_none_word(s) => Ok(None),
        other => interp_word::<V>(other).map(Some),
    }
}

fn is_none_word(s: &str) -> bool {
    matches!(crate::vocab::key(s).as_str(), "" | "none" | "null")
}

/// Interprets a string field (null is absent).
pub fn interp_opt_string(v: &Value) -> Result<Option<String>, String> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) => Ok(Some(s.clone())),
        Value::Number(n) => Ok(Some(n.to_string())),
        other => Err(format!("must be a string, found {}", kind_of(other))),
    }
}

/// Interprets a boolean field (null is absent).
pub fn interp_opt_bool(v: &Value) -> Result<Option<bool>, String> {
    match v {
        Value::Null => Ok(None),
        Value::Bool(b) => Ok(Some(*b)),
        other => Err(format!("must be true or false, found {}", kind_of(other))),
    }
}

/// Interprets a confidence (a number; the range is checked by validation).
pub fn interp_opt_number(v: &Value) -> Result<Option<f64>, String> {
    match v {
        Value::Null => Ok(None),
        Value::Number(n) => n
            .as_f64()
            .map(Some)
            .ok_or_else(|| "must be a number".to_string()),
        other => Err(format!("must be a number, found {}", kind_of(other))),
    }
}

/// Interprets a list of spatial relations: the relations understood and, for
/// each element that is not, its index and the reason.
pub fn interp_spatial(v: &Value) -> (Vec<SpatialRelation>, Vec<(Option<usize>, String)>) {
    let mut rels = Vec::new();
    let mut bad = Vec::new();
    match v {
        Value::Null => {}
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                match interp_word::<SpatialRelation>(item) {
                    Ok(r) => rels.push(r),
                    Err(e) => bad.push((Some(i), e)),
                }
            }
        }
        Value::String(_) => match interp_word::<SpatialRelation>(v) {
            Ok(r) => rels.push(r),
            Err(e) => bad.push((None, e)),
        },
        other => bad.push((
            None,
            format!("must be an array of strings, found {}", kind_of(other)),
        )),
    }
    rels.sort();
    rels.dedup();
    (rels, bad)
}

fn interp_on_off(v: &Value) -> Result<OnOff, String> {
    match v {
        Value::Bool(true) => Ok(OnOff::On),
        Value::Bool(false) => Ok(OnOff::Off),
        Value::String(s) => match crate::vocab::key(s).as_str() {
            "on" | "true" => Ok(OnOff::On),
            "off" | "false" => Ok(OnOff::Off),
            _ => Err(format!("unknown value '{s}' (expected on or off)")),
        },
        other => Err(format!(
            "must be \"on\" or \"off\", found {}",
            kind_of(other)
        )),
    }
}

fn interp_open_closed(v: &Value) -> Result<OpenClosed, String> {
    match v {
        Value::String(s) => match crate::vocab::key(s).as_str() {
            "open" | "opened" => Ok(OpenClosed::Open),
            "closed" | "close" | "shut" => Ok(OpenClosed::Closed),
            _ => Err(format!("unknown value '{s}' (expected open or closed)")),
        },
        Value::Bool(true) => Ok(OpenClosed::Open),
        Value::Bool(false) => Ok(OpenClosed::Closed),
        other => Err(format!(
            "must be \"open\" or \"closed\", found {}",
            kind_of(other)
        )),
    }
}

/// Interprets one known state field; `Ok(false)` when `key` is not a state key.
fn apply_state_field(state: &mut NodeState, key: &str, v: &Value) -> Result<bool, String> {
    match key {
        "power" => state.power = opt(v, interp_on_off)?,
        "door" => state.door = opt(v, interp_open_closed)?,
        "water" => state.water = opt(v, interp_on_off)?,
        "setting" => state.setting = interp_opt_string(v)?,
        "plugged" => state.plugged = interp_opt_bool(v)?,
        _ => return Ok(false),
    }
    Ok(true)
}

fn opt<T>(v: &Value, f: impl Fn(&Value) -> Result<T, String>) -> Result<Option<T>, String> {
    if v.is_null() {
        Ok(None)
    } else {
        f(v).map(Some)
    }
}

/// Reads a state object: known fields that do not parse stay raw in `extra`;
/// returns the state and the (key, reason) of every such field.
pub fn interp_state(v: &Value) -> Result<(NodeState, Vec<(String, String)>), String> {
    let Value::Object(map) = v else {
        return Err(format!("state must be an object, found {}", kind_of(v)));
    };
    let mut state = NodeState::default();
    let mut bad = Vec::new();
    for (k, val) in map {
        match apply_state_field(&mut state, k, val) {
            Ok(true) => {}
            Ok(false) => {
                state.extra.insert(k.clone(), val.clone());
            }
            Err(e) => {
                state.extra.insert(k.clone(), val.clone());
                bad.push((k.clone(), e));
            }
        }
    }
    Ok((state, bad))
}

fn interp_vec3(v: Option<&Value>, what: &str) -> Result<[f64; 3], String> {
    let Some(Value::Array(items)) = v else {
        return Err(format!("{what} must be an array of three numbers"));
    };
    if items.len() != 3 {
        return Err(format!(
            "{what} must have three numbers, found {}",
            items.len()
        ));
    }
    let mut out = [0.0; 3];
    for (o, item) in out.iter_mut().zip(items) {
        *o = item
            .as_f64()
            .ok_or_else(|| format!("{what} must hold numbers, found {}", kind_of(item)))?;
    }
    Ok(out)
}

/// Interprets a box `{"center": [x,y,z], "size": [dx,dy,dz]}`.
pub fn interp_bbox(v: &Value) -> Result<BBox, String> {
    let Value::Object(map) = v else {
        return Err(format!("bbox must be an object, found {}", kind_of(v)));
    };
    let center = interp_vec3(map.get("center"), "bbox center")?;
    let size = interp_vec3(map.get("size"), "bbox size")?;
    Ok(BBox { center, size })
}

/// Interprets a goal list `[{"node": id, "state": {...}}, ...]`.
pub fn interp_goal(v: &Value) -> Result<Vec<GoalSpec>, String> {
    let Value::Array(items) = v else {
        return Err(format!("goal must be an array, found {}", kind_of(v)));
    };
    let mut goal = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let Value::Object(map) = item else {
            return Err(format!(
                "goal[{i}] must be an object, found {}",
                kind_of(item)
            ));
        };
        let node = match map.get("node") {
            Some(Value::String(s)) => s.clone(),
            _ => return Err(format!("goal[{i}].node must be a node id string")),
        };
        let state = match map.get("state") {
            Some(s) => {
                let (state, bad) = interp_state(s).map_err(|e| format!("goal[{i}].{e}"))?;
                if let Some((k, e)) = bad.into_iter().next() {
                    return Err(format!("goal[{i}].state.{k}: {e}"));
                }
                state
            }
            None => return Err(format!("goal[{i}] needs a state")),
        };
        goal.push(GoalSpec { node, state });
    }
    Ok(goal)
}

fn has_keys_beyond(v: &Value, known: &[&str]) -> bool {
    match v {
        Value::Object(m) => m.keys().any(|k| !known.contains(&k.as_str())),
        _ => false,
    }
}

fn goal_has_extra(v: &Value) -> bool {
    v.as_array()
        .is_some_and(|items| items.iter().any(|i| has_keys_beyond(i, &["node", "state"])))
}

// ---------------------------------------------------------------------------
// Reading.

/// Derives a node id from a label (see the module documentation).
pub fn derive_id(label: &str) -> String {
    let mut id = String::with_capacity(label.len());
    let mut pending_sep = false;
    for c in label.chars() {
        if c.is_ascii_alphanumeric() {
            if pending_sep && !id.is_empty() {
                id.push('_');
            }
            pending_sep = false;
            id.push(c.to_ascii_lowercase());
        } else {
            pending_sep = true;
        }
    }
    if id.is_empty() {
        "node".to_string()
    } else {
        id
    }
}

#[derive(Default)]
struct Reader {
    problems: Vec<Diagnostic>,
}

/// Takes a field out of a map; `None` for absent.
fn take(map: &mut Map<String, Value>, key: &str) -> Option<Value> {
    map.shift_remove(key)
}

/// Interprets a taken field; keeps it raw in `raw` when it does not parse.
fn interp_or_keep<T>(
    v: Option<Value>,
    key: &str,
    raw: &mut Vec<(String, Value)>,
    f: impl Fn(&Value) -> Result<Option<T>, String>,
) -> Option<T> {
    let v = v?;
    match f(&v) {
        Ok(t) => t,
        Err(_) => {
            raw.push((key.to_string(), v));
            None
        }
    }
}

fn finish_extra(map: Map<String, Value>, raw: Vec<(String, Value)>) -> Extra {
    let mut extra: Extra = map.into_iter().collect();
    extra.extend(raw);
    extra
}

impl Reader {
    fn problem(&mut self, path: String, message: String) {
        self.problems.push(Diagnostic {
            path,
            severity: Severity::Error,
            code: "structure",
            message,
        });
    }

    fn graph(mut self, value: Value) -> Result<TaskGraph, GraphError> {
        let Value::Object(mut top) = value else {
            let msg = format!("the top level must be an object, found {}", kind_of(&value));
            return Err(GraphError::Structure(vec![Diagnostic::error(
                "",
                "structure",
                msg,
            )]));
        };
        let mut raw = Vec::new();
        let task_instruction = interp_or_keep(
            take(&mut top, "task_instruction"),
            "task_instruction",
            &mut raw,
            |v| match v {
                Value::String(s) => Ok(Some(s.clone())),
                Value::Null => Ok(None),
                o => Err(kind_of(o).to_string()),
            },
        )
        .unwrap_or_default();
        let action_type = interp_or_keep(
            take(&mut top, "action_type"),
            "action_type",
            &mut raw,
            interp_opt_word::<ActionType>,
        );
        let function_type = interp_or_keep(
            take(&mut top, "function_type"),
            "function_type",
            &mut raw,
            interp_opt_word::<FunctionType>,
        );
        let subgraph_id = interp_or_keep(
            take(&mut top, "subgraph_id"),
            "subgraph_id",
            &mut raw,
            interp_opt_string,
        );
        let scene_id = interp_or_keep(
            take(&mut top, "scene_id"),
            "scene_id",
            &mut raw,
            interp_opt_string,
        );
        let nodes = match take(&mut top, "nodes") {
            Some(Value::Array(items)) => self.nodes(items),
            Some(other) => {
                self.problem(
                    "nodes".into(),
                    format!("must be an array, found {}", kind_of(&other)),
                );
                Vec::new()
            }
            None => {
                self.problem(
                    "nodes".into(),
                    "missing: a graph needs a nodes array".into(),
                );
                Vec::new()
            }
        };
        let edges = match take(&mut top, "edges") {
            Some(Value::Array(items)) => self.edges(items, &nodes),
            Some(Value::Null) | None => {
                self.problem(
                    "edges".into(),
                    "missing: a graph needs an edges array".into(),
                );
                Vec::new()
            }
            Some(other) => {
                self.problem(
                    "edges".into(),
                    format!("must be an array, found {}", kind_of(&other)),
                );
                Vec::new()
            }
        };
        let goal = match take(&mut top, "goal") {
            None | Some(Value::Null) => None,
            Some(v) => match interp_goal(&v) {
                Ok(g) => {
                    if goal_has_extra(&v) {
                        raw.push(("goal".into(), v));
                    }
                    Some(g)
                }
                Err(_) => {
                    raw.push(("goal".into(), v));
                    None
                }
            },
        };
        if !self.problems.is_empty() {
            return Err(GraphError::Structure(self.problems));
        }
        Ok(TaskGraph {
            task_instruction,
            action_type,
            function_type,
            nodes,
            edges,
            goal,
            subgraph_id,
            scene_id,
            extra: finish_extra(top, raw),
        })
    }

    fn nodes(&mut self, items: Vec<Value>) -> Vec<Node> {
        // Derived ids: count how many nodes derive each base id.
        let derived: Vec<Option<String>> = items
            .iter()
            .map(|v| match v {
                Value::String(s) => Some(derive_id(s)),
                Value::Object(m) if !m.contains_key("id") => {
                    m.get("label").and_then(Value::as_str).map(derive_id)
                }
                _ => None,
            })
            .collect();
        let mut counts: FxHashMap<&str, usize> = FxHashMap::default();
        for d in derived.iter().flatten() {
            *counts.entry(d.as_str()).or_default() += 1;
        }
        let mut seen: FxHashMap<&str, usize> = FxHashMap::default();
        let mut ids: Vec<Option<String>> = Vec::with_capacity(items.len());
        for d in &derived {
            ids.push(d.as_ref().map(|base| {
                if counts.get(base.as_str()).copied().unwrap_or(0) > 1 {
                    let n = seen.entry(base.as_str()).or_default();
                    *n += 1;
                    format!("{base}{n}")
                } else {
                    base.clone()
                }
            }));
        }
        let mut nodes = Vec::with_capacity(items.len());
        for (i, (item, derived_id)) in items.into_iter().zip(ids).enumerate() {
            if let Some(n) = self.node(i, item, derived_id) {
                nodes.push(n);
            }
        }
        nodes
    }

    fn node(&mut self, i: usize, item: Value, derived_id: Option<String>) -> Option<Node> {
        let mut map = match item {
            Value::String(label) => {
                return Some(Node {
                    id: derived_id.unwrap_or_else(|| derive_id(&label)),
                    label,
                    kind: NodeKind::Object,
                    part_of: None,
                    state: NodeState::default(),
                    bbox: None,
                    extra: Extra::default(),
                });
            }
            Value::Object(map) => map,
            other => {
                self.problem(
                    format!("nodes[{i}]"),
                    format!(
                        "a node must be an object or a label string, found {}",
                        kind_of(&other)
                    ),
                );
                return None;
            }
        };
        let mut raw = Vec::new();
        let label = match take(&mut map, "label") {
            Some(Value::String(s)) => Some(s),
            None | Some(Value::Null) => None,
            Some(other) => {
                self.problem(
                    format!("nodes[{i}].label"),
                    format!("must be a string, found {}", kind_of(&other)),
                );
                return None;
            }
        };
        let id = match take(&mut map, "id") {
            Some(Value::String(s)) => s,
            Some(Value::Number(n)) => n.to_string(),
            None | Some(Value::Null) => match derived_id {
                Some(d) => d,
                None => {
                    self.problem(
                        format!("nodes[{i}]"),
                        "a node needs an id or a label".into(),
                    );
                    return None;
                }
            },
            Some(other) => {
                self.problem(
                    format!("nodes[{i}].id"),
                    format!("must be a string, found {}", kind_of(&other)),
                );
                return None;
            }
        };
        let label = label.unwrap_or_else(|| id.clone());
        let kind = interp_or_keep(
            take(&mut map, "kind"),
            "kind",
            &mut raw,
            interp_opt_word::<NodeKind>,
        )
        .unwrap_or_default();
        let part_of = interp_or_keep(
            take(&mut map, "part_of"),
            "part_of",
            &mut raw,
            |v| match v {
                Value::Null => Ok(None),
                Value::String(s) => Ok(Some(s.clone())),
                o => Err(kind_of(o).to_string()),
            },
        );
        let state = match take(&mut map, "state") {
            None | Some(Value::Null) => NodeState::default(),
            Some(v) => match interp_state(&v) {
                Ok((s, _)) => s,
                Err(_) => {
                    raw.push(("state".into(), v));
                    NodeState::default()
                }
            },
        };
        let bbox = match take(&mut map, "bbox") {
            None | Some(Value::Null) => None,
            Some(v) => match interp_bbox(&v) {
                Ok(b) => {
                    if has_keys_beyond(&v, &["center", "size"]) {
                        raw.push(("bbox".into(), v));
                    }
                    Some(b)
                }
                Err(_) => {
                    raw.push(("bbox".into(), v));
                    None
                }
            },
        };
        Some(Node {
            id,
            label,
            kind,
            part_of,
            state,
            bbox,
            extra: finish_extra(map, raw),
        })
    }

    fn edges(&mut self, items: Vec<Value>, nodes: &[Node]) -> Vec<Edge> {
        let ids: FxHashMap<&str, ()> = nodes.iter().map(|n| (n.id.as_str(), ())).collect();
        let resolve = |s: &str| -> String {
            if ids.contains_key(s) {
                return s.to_string();
            }
            let d = derive_id(s);
            if ids.contains_key(d.as_str()) {
                d
            } else {
                s.to_string()
            }
        };
        let mut edges = Vec::with_capacity(items.len());
        for (i, item) in items.into_iter().enumerate() {
            if let Some(e) = self.edge(i, item, &resolve) {
                edges.push(e);
            }
        }
        edges
    }

    fn end(
        &mut self,
        path: String,
        v: Option<Value>,
        resolve: &dyn Fn(&str) -> String,
        raw: &mut Vec<(String, Value)>,
        key: &str,
    ) -> Option<NodeRef> {
        match v {
            Some(Value::String(s)) => Some(NodeRef {
                id: resolve(&s),
                label: s,
            }),
            Some(Value::Object(m)) => {
                let label = match m.get("label") {
                    Some(Value::String(s)) => s.clone(),
                    None | Some(Value::Null) => String::new(),
                    Some(other) => {
                        self.problem(
                            format!("{path}.label"),
                            format!("must be a string, found {}", kind_of(other)),
                        );
                        return None;
                    }
                };
                let id = match m.get("id") {
                    Some(Value::String(s)) => s.clone(),
                    Some(Value::Number(n)) => n.to_string(),
                    None | Some(Value::Null) if !label.is_empty() => resolve(&label),
                    None | Some(Value::Null) => {
                        self.problem(path, "a node reference needs an id or a label".into());
                        return None;
                    }
                    Some(other) => {
                        self.problem(
                            format!("{path}.id"),
                            format!("must be a string, found {}", kind_of(other)),
                        );
                        return None;
                    }
                };
                let value = Value::Object(m);
                if has_keys_beyond(&value, &["id", "label"]) {
                    raw.push((key.to_string(), value));
                }
                Some(NodeRef { id, label })
            }
            Some(other) => {
                self.problem(
                    path,
                    format!(
                        "must be a node reference (object or label string), found {}",
                        kind_of(&other)
                    ),
                );
                None
            }
            None => {
                self.problem(path, "missing: an edge needs object1 and object2".into());
                None
            }
        }
    }

    fn edge(&mut self, i: usize, item: Value, resolve: &dyn Fn(&str) -> String) -> Option<Edge> {
        let Value::Object(mut map) = item else {
            self.problem(
                format!("edges[{i}]"),
                format!("an edge must be an object, found {}", kind_of(&item)),
            );
            return None;
        };
        let mut raw = Vec::new();
        let relation_id = interp_or_keep(
            take(&mut map, "relation_id"),
            "relation_id",
            &mut raw,
            interp_opt_string,
        )
        .unwrap_or_else(|| format!("e{}", i + 1));
        let functional = interp_or_keep(
            take(&mut map, "functional_relationship"),
            "functional_relationship",
            &mut raw,
            interp_opt_word::<FunctionalRelation>,
        );
        let object1 = self.end(
            format!("edges[{i}].object1"),
            take(&mut map, "object1"),
            resolve,
            &mut raw,
            "object1",
        );
        let object2 = self.end(
            format!("edges[{i}].object2"),
            take(&mut map, "object2"),
            resolve,
            &mut raw,
            "object2",
        );
        let spatial = match take(&mut map, "spatial_relations") {
            None => Vec::new(),
            Some(v) => {
                let (rels, bad) = interp_spatial(&v);
                if !bad.is_empty() {
                    raw.push(("spatial_relations".into(), v));
                }
                rels
            }
        };
        let is_touching = interp_or_keep(
            take(&mut map, "is_touching"),
            "is_touching",
            &mut raw,
            interp_opt_bool,
        );
        let confidence = interp_or_keep(
            take(&mut map, "confidence"),
            "confidence",
            &mut raw,
            interp_opt_number,
        );
        let hypothesis = interp_or_keep(
            take(&mut map, "hypothesis"),
            "hypothesis",
            &mut raw,
            interp_opt_bool,
        )
        .unwrap_or(false);
        Some(Edge {
            relation_id,
            functional,
            object1: object1?,
            object2: object2?,
            spatial,
            is_touching,
            confidence,
            hypothesis,
            extra: finish_extra(map, raw),
        })
    }
}

// ---------------------------------------------------------------------------
// Writing.

fn num(x: f64) -> Value {
    Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn vec3(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

fn word(s: &str) -> Value {
    Value::String(s.to_string())
}

/// Writes a known field: the typed value, unless the `extra` map holds a raw
/// value under the same key that still means the same thing (or the typed
/// value is absent), in which case the raw value is written verbatim.
fn put<T: PartialEq>(
    out: &mut Map<String, Value>,
    extra: &Extra,
    key: &str,
    typed: Option<T>,
    reinterp: impl Fn(&Value) -> Option<T>,
    write: impl Fn(T) -> Value,
) {
    match (extra.get(key), typed) {
        (Some(raw), Some(t)) => {
            if reinterp(raw).as_ref() == Some(&t) {
                out.insert(key.to_string(), raw.clone());
            } else {
                out.insert(key.to_string(), write(t));
            }
        }
        (Some(raw), None) => {
            out.insert(key.to_string(), raw.clone());
        }
        (None, Some(t)) => {
            out.insert(key.to_string(), write(t));
        }
        (None, None) => {}
    }
}

fn put_extra(out: &mut Map<String, Value>, extra: &Extra, known: &[&str]) {
    for (k, v) in extra {
        if !known.contains(&k.as_str()) {
            out.insert(k.clone(), v.clone());
        }
    }
}

/// The canonical JSON object of a node state.
pub fn state_to_value(state: &NodeState) -> Value {
    let mut out = Map::new();
    let e = &state.extra;
    let on_off = |x: OnOff| word(if x == OnOff::On { "on" } else { "off" });
    put(
        &mut out,
        e,
        "power",
        state.power,
        |v| interp_on_off(v).ok(),
        on_off,
    );
    put(
        &mut out,
        e,
        "door",
        state.door,
        |v| interp_open_closed(v).ok(),
        |x| {
            word(if x == OpenClosed::Open {
                "open"
            } else {
                "closed"
            })
        },
    );
    put(
        &mut out,
        e,
        "water",
        state.water,
        |v| interp_on_off(v).ok(),
        on_off,
    );
    put(
        &mut out,
        e,
        "setting",
        state.setting.clone(),
        |v| interp_opt_string(v).ok().flatten(),
        Value::String,
    );
    put(
        &mut out,
        e,
        "plugged",
        state.plugged,
        |v| v.as_bool(),
        Value::Bool,
    );
    put_extra(&mut out, e, STATE_KEYS);
    Value::Object(out)
}

fn node_ref_to_value(r: &NodeRef) -> Value {
    let mut m = Map::new();
    m.insert("id".into(), word(&r.id));
    m.insert("label".into(), word(&r.label));
    Value::Object(m)
}

fn goal_to_value(goal: &[GoalSpec]) -> Value {
    Value::Array(
        goal.iter()
            .map(|g| {
                let mut m = Map::new();
                m.insert("node".into(), word(&g.node));
                m.insert("state".into(), state_to_value(&g.state));
                Value::Object(m)
            })
            .collect(),
    )
}

/// The canonical annotation-form JSON value of a node.
pub fn node_to_value(n: &Node) -> Value {
    let mut out = Map::new();
    let e = &n.extra;
    out.insert("id".into(), word(&n.id));
    out.insert("label".into(), word(&n.label));
    let kind = (n.kind != NodeKind::Object).then_some(n.kind);
    put(
        &mut out,
        e,
        "kind",
        kind,
        |v| interp_word::<NodeKind>(v).ok(),
        |k| word(k.as_str()),
    );
    put(
        &mut out,
        e,
        "part_of",
        n.part_of.clone(),
        |v| v.as_str().map(str::to_string),
        Value::String,
    );
    let state = (!n.state.is_empty()).then(|| n.state.clone());
    put(
        &mut out,
        e,
        "state",
        state,
        |v| interp_state(v).ok().map(|(s, _)| s),
        |s| state_to_value(&s),
    );
    put(
        &mut out,
        e,
        "bbox",
        n.bbox,
        |v| interp_bbox(v).ok(),
        |b| {
            let mut m = Map::new();
            m.insert("center".into(), vec3(b.center));
            m.insert("size".into(), vec3(b.size));
            Value::Object(m)
        },
    );
    put_extra(&mut out, e, NODE_KEYS);
    Value::Object(out)
}

/// The canonical annotation-form JSON value of an edge.
pub fn edge_to_value(ed: &Edge) -> Value {
    let mut out = Map::new();
    let e = &ed.extra;
    // A relation_id that did not parse stays raw (the typed one was derived).
    let rid = e
        .get("relation_id")
        .cloned()
        .unwrap_or_else(|| word(&ed.relation_id));
    out.insert("relation_id".into(), rid);
    match (e.get("functional_relationship"), ed.functional) {
        (_, Some(f)) => out.insert("functional_relationship".into(), word(f.as_str())),
        (Some(raw), None) => out.insert("functional_relationship".into(), raw.clone()),
        (None, None) => out.insert("functional_relationship".into(), Value::Null),
    };
    let end = |key: &str, r: &NodeRef| -> Value {
        match e.get(key) {
            Some(raw @ Value::Object(m))
                if m.get("id").and_then(Value::as_str) == Some(r.id.as_str())
                    && m.get("label").and_then(Value::as_str).unwrap_or("") == r.label =>
            {
                raw.clone()
            }
            _ => node_ref_to_value(r),
        }
    };
    out.insert("object1".into(), end("object1", &ed.object1));
    out.insert("object2".into(), end("object2", &ed.object2));
    let spatial = match e.get("spatial_relations") {
        Some(raw) if interp_spatial(raw).0 == ed.spatial => raw.clone(),
        _ => Value::Array(ed.spatial.iter().map(|r| word(r.as_str())).collect()),
    };
    out.insert("spatial_relations".into(), spatial);
    put(
        &mut out,
        e,
        "is_touching",
        ed.is_touching,
        |v| v.as_bool(),
        Value::Bool,
    );
    put(&mut out, e, "confidence", ed.confidence, Value::as_f64, num);
    let hyp = ed.hypothesis.then_some(true);
    put(
        &mut out,
        e,
        "hypothesis",
        hyp,
        |v| v.as_bool().filter(|&b| b),
        Value::Bool,
    );
    put_extra(&mut out, e, EDGE_KEYS);
    Value::Object(out)
}

/// The canonical annotation-form JSON value of a graph.
pub fn to_value(g: &TaskGraph) -> Value {
    let mut out = Map::new();
    let e = &g.extra;
    match e.get("task_instruction") {
        Some(raw) if g.task_instruction.is_empty() => {
            out.insert("task_instruction".into(), raw.clone())
        }
        _ => out.insert("task_instruction".into(), word(&g.task_instruction)),
    };
    put(
        &mut out,
        e,
        "action_type",
        g.action_type,
        |v| interp_word::<ActionType>(v).ok(),
        |a| word(a.as_str()),
    );
    put(
        &mut out,
        e,
        "function_type",
        g.function_type,
        |v| interp_word::<FunctionType>(v).ok(),
        |f| word(f.as_str()),
    );
    put(
        &mut out,
        e,
        "subgraph_id",
        g.subgraph_id.clone(),
        |v| interp_opt_string(v).ok().flatten(),
        Value::String,
    );
    put(
        &mut out,
        e,
        "scene_id",
        g.scene_id.clone(),
        |v| interp_opt_string(v).ok().flatten(),
        Value::String,
    );
    out.insert(
        "nodes".into(),
        Value::Array(g.nodes.iter().map(node_to_value).collect()),
    );
    out.insert(
        "edges".into(),
        Value::Array(g.edges.iter().map(edge_to_value).collect()),
    );
    put(
        &mut out,
        e,
        "goal",
        g.goal.clone(),
        |v| interp_goal(v).ok(),
        |goal| goal_to_value(&goal),
    );
    put_extra(&mut out, e, GRAPH_KEYS);
    Value::Object(out)
}

/// The canonical annotation-form JSON text of a graph (pretty, ends with a newline).
pub fn to_canonical_json(g: &TaskGraph) -> String {
    let mut s = serde_json::to_string_pretty(&to_value(g)).unwrap_or_default();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annotation_form() {
        let g = parse_graph(
            r#"{"task_instruction": "turn on the TV", "action_type": "Press",
                "function_type": "device control",
                "nodes": [{"id": "remote", "label": "remote"}, {"id": "tv", "label": "TV"}],
                "edges": [{"relation_id": "r1", "functional_relationship": "CONTROL",
                  "object1": {"id": "remote", "label": "remote"},
                  "object2": {"id": "tv", "label": "TV"},
                  "spatial_relations": ["in front of", "lower"], "is_touching": false}]}"#,
        )
        .unwrap();
        assert_eq!(g.action_type, Some(ActionType::Press));
        assert_eq!(g.function_type, Some(FunctionType::DeviceControl));
        assert_eq!(g.nodes[1].label, "TV");
        let e = &g.edges[0];
        assert_eq!(e.functional, Some(FunctionalRelation::Control));
        assert_eq!(
            e.spatial,
            vec![SpatialRelation::InFrontOf, SpatialRelation::LowerThan]
        );
        assert_eq!(e.is_touching, Some(false));
        assert!(e.extra.is_empty());
    }

    #[test]
    fn model_output_form_numbers_duplicates() {
        let g = parse_graph(
            r#"{"task_instruction": "open the fridge", "nodes": ["handle", "Fridge", "handle"],
                "edges": [{"functional_relationship": "openorclose", "object1": "handle2",
                  "object2": "fridge", "spatial_relations": ["touching"]},
                  {"functional_relationship": "openorclose", "object1": "handle", "object2": "Fridge"}]}"#,
        )
        .unwrap();
        let ids: Vec<&str> = g.nodes.iter().map(|n| n.id.as_str()).collect();
        assert_eq!(ids, ["handle1", "fridge", "handle2"]);
        assert_eq!(g.nodes[1].label, "Fridge");
        assert_eq!(g.edges[0].relation_id, "e1");
        assert_eq!(g.edges[0].object1.id, "handle2");
        assert_eq!(g.edges[0].object2.id, "fridge");
        // An ambiguous bare label is kept as written.
        assert_eq!(g.edges[1].object1.id, "handle");
        assert_eq!(g.edges[1].object2.id, "fridge");
    }

    #[test]
    fn derive_ids() {
        assert_eq!(derive_id("Ceiling Light"), "ceiling_light");
        assert_eq!(derive_id("  (stove) knob-2 "), "stove_knob_2");
        assert_eq!(derive_id("!!"), "node");
    }

    #[test]
    fn unknown_vocabulary_is_kept_raw_and_round_trips() {
        let text = r#"{"task_instruction": "x", "nodes": [{"id": "a", "label": "a", "color": "red"},
            {"id": "b", "label": "b", "bbox": {"center": [1, 2, 3], "size": [0.1, 0.1, 0.1], "frame": "robot"}}],
            "edges": [{"relation_id": "r", "functional_relationship": "contrl",
              "object1": {"id": "a", "label": "a", "note": 1}, "object2": {"id": "b", "label": "b"},
              "spatial_relations": ["left_of", "sideways"], "confidence": "high"}],
            "version": 2}"#;
        let g = parse_graph(text).unwrap();
        let e = &g.edges[0];
        assert_eq!(e.functional, None);
        assert_eq!(e.extra["functional_relationship"], "contrl");
        assert_eq!(e.spatial, vec![SpatialRelation::LeftOf]);
        assert_eq!(e.confidence, None);
        assert_eq!(g.nodes[0].extra["color"], "red");
        assert!(g.nodes[1].bbox.is_some());
        let out = to_value(&g);
        assert_eq!(out["edges"][0]["functional_relationship"], "contrl");
        assert_eq!(out["edges"][0]["spatial_relations"][1], "sideways");
        assert_eq!(out["edges"][0]["confidence"], "high");
        assert_eq!(out["edges"][0]["object1"]["note"], 1);
        assert_eq!(out["nodes"][1]["bbox"]["frame"], "robot");
        assert_eq!(out["version"], 2);
        let again = parse_graph(&to_canonical_json(&g)).unwrap();
        assert_eq!(again, g);
    }

    #[test]
    fn typed_value_wins_over_stale_raw() {
        let mut g = parse_graph(
            r#"{"task_instruction": "x", "nodes": [{"id": "a", "label": "a", "state": {"power": "maybe"}}], "edges": []}"#,
        )
        .unwrap();
        assert_eq!(g.nodes[0].state.power, None);
        assert_eq!(state_to_value(&g.nodes[0].state)["power"], "maybe");
        g.nodes[0].state.power = Some(OnOff::On);
        assert_eq!(state_to_value(&g.nodes[0].state)["power"], "on");
    }

    #[test]
    fn errors_have_positions() {
        match parse_graph("{\n  \"nodes\": [,]\n}") {
            Err(GraphError::Json {
                line: 2, column, ..
            }) => assert!(column > 1),
            other => panic!("{other:?}"),
        }
        assert!(matches!(parse_graph("  \n"), Err(GraphError::Empty)));
        match parse_graph_bytes(b"{\"a\":\n \"\xff\"}") {
            Err(GraphError::NotUtf8 {
                line: 2,
                column: 3,
                offset: 8,
            }) => {}
            other => panic!("{other:?}"),
        }
        let deep = "[".repeat(200_000);
        assert!(matches!(
            parse_graph(&deep),
            Err(GraphError::TooDeep { .. })
        ));
        let small = ParseOptions { max_bytes: 10 };
        assert!(matches!(
            parse_graph_with("{\"nodes\": [], \"edges\": []}", &small),
            Err(GraphError::TooLarge {
                size: 26,
                limit: 10
            })
        ));
    }

    #[test]
    fn structure_errors_are_all_listed() {
        let err = parse_graph(r#"{"nodes": [1, {"label": 2}], "edges": [{"object1": "a"}, 3]}"#)
            .unwrap_err();
        let GraphError::Structure(d) = err else {
            panic!("{err:?}")
        };
        let paths: Vec<&str> = d.iter().map(|d| d.path.as_str()).collect();
        assert_eq!(
            paths,
            ["nodes[0]", "nodes[1].label", "edges[0].object2", "edges[1]"]
        );
        assert!(matches!(parse_graph("[]"), Err(GraphError::Structure(_))));
    }
}
