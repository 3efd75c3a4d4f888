//! What the graph JSON format says independently of any one value: the known
//! keys of each level in canonical order, how an id is derived from a label,
//! and how JSON value kinds are named in messages.
//!
//! The reader, the writer and validation share these; nothing here
//! interprets a value.

use serde_json::Value;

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

/// Derives a node id from a label (see the [`crate::json`] documentation).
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derive_ids() {
        assert_eq!(derive_id("Ceiling Light"), "ceiling_light");
        assert_eq!(derive_id("  (stove) knob-2 "), "stove_knob_2");
        assert_eq!(derive_id("!!"), "node");
    }
}
