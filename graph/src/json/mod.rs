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
//! typed field is left empty, and the reader records why, with the JSON
//! path, in [`TaskGraph::uninterpreted`];
//! [`crate::validate::validate`] reports those problems without
//! interpreting the value again. Only a graph whose shape is unusable (top
//! level not an object, `nodes` not an array, an edge without `object1`) is
//! an error here: [`GraphError::Structure`] lists all such problems with
//! paths.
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
//!
//! # Modules
//!
//! One step each, in the order data flows; none imports [`mod@crate::validate`]:
//!
//! * `source`: bytes and text to a JSON value (limits, UTF-8, positions);
//! * `schema`: the known keys of each level, derived ids, kind names;
//! * `interpret`: one known field's value to its typed value or a problem;
//! * `read`: a JSON value to a [`TaskGraph`], with
//!   the problems of the fields it kept raw;
//! * `write`: a graph to the canonical annotation form;
//! * `error`: [`GraphError`], why a graph could not be read at all.
//!
//! The items of this module are the API; the submodules are private.

use std::path::Path;

use crate::model::TaskGraph;

mod error;
mod interpret;
mod read;
mod schema;
mod source;
mod write;

pub use error::GraphError;
pub use read::{GraphForm, detect_form, from_value};
pub use schema::{EDGE_KEYS, GRAPH_KEYS, NODE_KEYS, STATE_KEYS, derive_id, kind_of};
pub use source::{DEFAULT_MAX_BYTES, MAX_NESTING, ParseOptions, parse_value_with, read_limited};
pub use write::{edge_to_value, node_to_value, state_to_value, to_canonical_json, to_value};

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
    parse_graph_with(source::text_of(bytes, opts)?, opts)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ActionType, FunctionType, FunctionalRelation, OnOff, SpatialRelation};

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
