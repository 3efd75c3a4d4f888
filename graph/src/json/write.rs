//! The writer: a [`TaskGraph`] to the canonical annotation form.
//!
//! Fields come in a fixed order ([`crate::json::schema`]), vocabulary in
//! canonical spelling, optional fields only when set, then the unknown
//! fields in the order they were read. A known field kept raw is written
//! verbatim while it still means the typed value (or the typed value is
//! absent), so nothing the reader kept is lost.

use serde_json::{Map, Number, Value};

use crate::json::interpret;
use crate::json::schema::{EDGE_KEYS, GRAPH_KEYS, NODE_KEYS, STATE_KEYS};
use crate::model::{
    ActionType, Edge, Extra, FunctionType, GoalSpec, Node, NodeKind, NodeRef, NodeState, OnOff,
    OpenClosed, TaskGraph,
};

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
        |v| interpret::on_off(v).ok(),
        on_off,
    );
    put(
        &mut out,
        e,
        "door",
        state.door,
        |v| interpret::open_closed(v).ok(),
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
        |v| interpret::on_off(v).ok(),
        on_off,
    );
    put(
        &mut out,
        e,
        "setting",
        state.setting.clone(),
        |v| interpret::opt_string(v).ok().flatten(),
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
        |v| interpret::opt_word::<NodeKind>(v).ok().flatten(),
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
        |v| interpret::state(v).ok().map(|(s, _)| s),
        |s| state_to_value(&s),
    );
    put(
        &mut out,
        e,
        "bbox",
        n.bbox,
        |v| interpret::bbox(v).ok(),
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
        Some(raw) if interpret::spatial(raw).0 == ed.spatial => raw.clone(),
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
        |v| interpret::opt_word::<ActionType>(v).ok().flatten(),
        |a| word(a.as_str()),
    );
    put(
        &mut out,
        e,
        "function_type",
        g.function_type,
        |v| interpret::opt_word::<FunctionType>(v).ok().flatten(),
        |f| word(f.as_str()),
    );
    put(
        &mut out,
        e,
        "subgraph_id",
        g.subgraph_id.clone(),
        |v| interpret::opt_string(v).ok().flatten(),
        Value::String,
    );
    put(
        &mut out,
        e,
        "scene_id",
        g.scene_id.clone(),
        |v| interpret::opt_string(v).ok().flatten(),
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
        |v| interpret::goal(v).ok(),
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
