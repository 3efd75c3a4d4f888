//! The reader: a JSON value in either form to a [`TaskGraph`].
//!
//! Each known field is interpreted once ([`crate::json::interpret`]). A field
//! that cannot be is kept raw in the `extra` map of its level and its
//! problems are recorded with their JSON paths in
//! [`TaskGraph::uninterpreted`]; a graph whose shape is unusable is a
//! [`GraphError::Structure`] listing every such problem.

use std::fmt;

use rustc_hash::FxHashMap;
use serde_json::{Map, Value};

use crate::diagnostic::{Diagnostic, Severity};
use crate::json::error::GraphError;
use crate::json::interpret::{self, Problem, keyed};
use crate::json::schema::{derive_id, kind_of};
use crate::model::{
    ActionType, Edge, Extra, FunctionType, FunctionalRelation, Node, NodeKind, NodeRef, NodeState,
    TaskGraph, Uninterpreted,
};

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

/// Parses a JSON value into a graph (see the [`crate::json`] documentation).
pub fn from_value(value: Value) -> Result<TaskGraph, GraphError> {
    Reader::default().graph(value)
}

#[derive(Default)]
struct Reader {
    /// Problems of shape: any one makes the graph unreadable.
    structure: Vec<Diagnostic>,
    /// Problems of known fields kept raw.
    uninterpreted: Uninterpreted,
}

/// Raw values of known fields, in the order they were read, for `extra`.
type Raw = Vec<(String, Value)>;

/// Takes a field out of a map; `None` for absent.
fn take(map: &mut Map<String, Value>, key: &str) -> Option<Value> {
    map.shift_remove(key)
}

/// The object being read: its JSON path is only written out when a problem
/// needs it.
#[derive(Debug, Clone, Copy)]
enum At {
    /// The top-level object.
    Top,
    /// `nodes[i]`.
    Node(usize),
    /// `edges[i]`.
    Edge(usize),
}

impl At {
    /// The JSON path of the field `key` of this object.
    fn path(self, key: &str) -> String {
        match self {
            At::Top => key.to_string(),
            At::Node(i) => format!("nodes[{i}].{key}"),
            At::Edge(i) => format!("edges[{i}].{key}"),
        }
    }
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Top => Ok(()),
            At::Node(i) => write!(f, "nodes[{i}]"),
            At::Edge(i) => write!(f, "edges[{i}]"),
        }
    }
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

fn finish_extra(map: Map<String, Value>, raw: Raw) -> Extra {
    let mut extra: Extra = map.into_iter().collect();
    extra.extend(raw);
    extra
}

impl Reader {
    fn structure(&mut self, path: String, message: String) {
        self.structure.push(Diagnostic {
            path,
            severity: Severity::Error,
            code: "structure",
            message,
        });
    }

    /// Records the problems of the field at `path`, kept raw as `raw`.
    fn keep(
        &mut self,
        raw: &mut Raw,
        key: &str,
        value: Value,
        path: String,
        problems: Vec<Diagnostic>,
    ) {
        raw.push((key.to_string(), value));
        if !problems.is_empty() {
            self.uninterpreted.insert(path, problems);
        }
    }

    /// Takes the field `key` of the object `at` and interprets it; keeps
    /// it raw, with its problem, when it does not parse.
    fn field<T>(
        &mut self,
        map: &mut Map<String, Value>,
        at: At,
        key: &str,
        raw: &mut Raw,
        f: impl Fn(&Value) -> Result<Option<T>, Problem>,
    ) -> Option<T> {
        let v = take(map, key)?;
        match f(&v) {
            Ok(t) => t,
            Err(p) => {
                let path = at.path(key);
                let d = p.at(path.clone());
                self.keep(raw, key, v, path, vec![d]);
                None
            }
        }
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
        let top = &mut top;
        let task_instruction = self
            .field(top, At::Top, "task_instruction", &mut raw, |v| {
                keyed("task_instruction", interpret::opt_text(v))
            })
            .unwrap_or_default();
        let action_type = self.field(
            top,
            At::Top,
            "action_type",
            &mut raw,
            interpret::opt_word::<ActionType>,
        );
        let function_type = self.field(
            top,
            At::Top,
            "function_type",
            &mut raw,
            interpret::opt_word::<FunctionType>,
        );
        let subgraph_id = self.field(top, At::Top, "subgraph_id", &mut raw, |v| {
            keyed("subgraph_id", interpret::opt_string(v))
        });
        let scene_id = self.field(top, At::Top, "scene_id", &mut raw, |v| {
            keyed("scene_id", interpret::opt_string(v))
        });
        let nodes = match take(top, "nodes") {
            Some(Value::Array(items)) => self.nodes(items),
            Some(other) => {
                self.structure(
                    "nodes".into(),
                    format!("must be an array, found {}", kind_of(&other)),
                );
                Vec::new()
            }
            None => {
                self.structure(
                    "nodes".into(),
                    "missing: a graph needs a nodes array".into(),
                );
                Vec::new()
            }
        };
        let edges = match take(top, "edges") {
            Some(Value::Array(items)) => self.edges(items, &nodes),
            Some(Value::Null) | None => {
                self.structure(
                    "edges".into(),
                    "missing: a graph needs an edges array".into(),
                );
                Vec::new()
            }
            Some(other) => {
                self.structure(
                    "edges".into(),
                    format!("must be an array, found {}", kind_of(&other)),
                );
                Vec::new()
            }
        };
        let goal = match take(top, "goal") {
            None | Some(Value::Null) => None,
            Some(v) => match interpret::goal(&v) {
                Ok(g) => {
                    if goal_has_extra(&v) {
                        raw.push(("goal".into(), v));
                    }
                    Some(g)
                }
                Err(p) => {
                    let d = p.at("goal");
                    self.keep(&mut raw, "goal", v, "goal".into(), vec![d]);
                    None
                }
            },
        };
        if !self.structure.is_empty() {
            return Err(GraphError::Structure(self.structure));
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
            extra: finish_extra(std::mem::take(top), raw),
            uninterpreted: self.uninterpreted,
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
                self.structure(
                    format!("nodes[{i}]"),
                    format!(
                        "a node must be an object or a label string, found {}",
                        kind_of(&other)
                    ),
                );
                return None;
            }
        };
        let at = At::Node(i);
        let mut raw = Vec::new();
        let label = match take(&mut map, "label") {
            Some(Value::String(s)) => Some(s),
            None | Some(Value::Null) => None,
            Some(other) => {
                self.structure(
                    format!("{at}.label"),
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
                    self.structure(at.to_string(), "a node needs an id or a label".into());
                    return None;
                }
            },
            Some(other) => {
                self.structure(
                    format!("{at}.id"),
                    format!("must be a string, found {}", kind_of(&other)),
                );
                return None;
            }
        };
        let label = label.unwrap_or_else(|| id.clone());
        let map = &mut map;
        let kind = self
            .field(map, at, "kind", &mut raw, interpret::opt_word::<NodeKind>)
            .unwrap_or_default();
        let part_of = self.field(map, at, "part_of", &mut raw, |v| {
            keyed("part_of", interpret::opt_text(v))
        });
        let state = match take(map, "state") {
            None | Some(Value::Null) => NodeState::default(),
            Some(v) => match interpret::state(&v) {
                Ok((s, bad)) => {
                    for (k, p) in bad {
                        let path = format!("{at}.state.{k}");
                        let d = p.at(path.clone());
                        self.uninterpreted.insert(path, vec![d]);
                    }
                    s
                }
                Err(p) => {
                    let path = at.path("state");
                    let d = p.at(path.clone());
                    self.keep(&mut raw, "state", v, path, vec![d]);
                    NodeState::default()
                }
            },
        };
        let bbox = match take(map, "bbox") {
            None | Some(Value::Null) => None,
            Some(v) => match interpret::bbox(&v) {
                Ok(b) => {
                    if has_keys_beyond(&v, &["center", "size"]) {
                        raw.push(("bbox".into(), v));
                    }
                    Some(b)
                }
                Err(p) => {
                    let path = at.path("bbox");
                    let d = p.at(path.clone());
                    self.keep(&mut raw, "bbox", v, path, vec![d]);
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
            extra: finish_extra(std::mem::take(map), raw),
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
        at: At,
        key: &str,
        v: Option<Value>,
        resolve: &dyn Fn(&str) -> String,
        raw: &mut Raw,
    ) -> Option<NodeRef> {
        let path = || at.path(key);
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
                        self.structure(
                            format!("{}.label", path()),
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
                        self.structure(path(), "a node reference needs an id or a label".into());
                        return None;
                    }
                    Some(other) => {
                        self.structure(
                            format!("{}.id", path()),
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
                self.structure(
                    path(),
                    format!(
                        "must be a node reference (object or label string), found {}",
                        kind_of(&other)
                    ),
                );
                None
            }
            None => {
                self.structure(path(), "missing: an edge needs object1 and object2".into());
                None
            }
        }
    }

    fn edge(&mut self, i: usize, item: Value, resolve: &dyn Fn(&str) -> String) -> Option<Edge> {
        let Value::Object(mut map) = item else {
            self.structure(
                format!("edges[{i}]"),
                format!("an edge must be an object, found {}", kind_of(&item)),
            );
            return None;
        };
        let at = At::Edge(i);
        let mut raw = Vec::new();
        let map = &mut map;
        let relation_id = self
            .field(map, at, "relation_id", &mut raw, |v| {
                keyed("relation_id", interpret::opt_string(v))
            })
            .unwrap_or_else(|| format!("e{}", i + 1));
        let functional = self.field(
            map,
            at,
            "functional_relationship",
            &mut raw,
            interpret::opt_word::<FunctionalRelation>,
        );
        let object1 = self.end(at, "object1", take(map, "object1"), resolve, &mut raw);
        let object2 = self.end(at, "object2", take(map, "object2"), resolve, &mut raw);
        let spatial = match take(map, "spatial_relations") {
            None => Vec::new(),
            Some(v) => {
                let (rels, bad) = interpret::spatial(&v);
                if !bad.is_empty() {
                    let path = at.path("spatial_relations");
                    let problems = bad
                        .into_iter()
                        .map(|(idx, p)| match idx {
                            Some(j) => p.at(format!("{path}[{j}]")),
                            None => p.at(path.clone()),
                        })
                        .collect();
                    self.keep(&mut raw, "spatial_relations", v, path, problems);
                }
                rels
            }
        };
        let is_touching = self.field(map, at, "is_touching", &mut raw, |v| {
            keyed("is_touching", interpret::opt_bool(v))
        });
        let confidence = self.field(map, at, "confidence", &mut raw, |v| {
            keyed("confidence", interpret::opt_number(v))
        });
        let hypothesis = self
            .field(map, at, "hypothesis", &mut raw, |v| {
                keyed("hypothesis", interpret::opt_bool(v))
            })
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
            extra: finish_extra(std::mem::take(map), raw),
        })
    }
}
