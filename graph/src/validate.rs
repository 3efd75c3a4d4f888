//! Validation of a task scene graph: every problem, each with its JSON path.
//!
//! [`validate`] never stops at the first problem. Each [`Diagnostic`] names
//! the JSON path of the offending value in the annotation form
//! (`edges[2].object1.id`), a severity, a stable code and a message.
//!
//! Checks (code, severity):
//!
//! | code | severity | what |
//! |---|---|---|
//! | `empty-instruction` | error | `task_instruction` is empty |
//! | `empty-id` | error | a node id is empty |
//! | `duplicate-id` | error | two nodes share an id |
//! | `unknown-node` | error | an edge end, `part_of` or goal names no node (with a suggestion) |
//! | `part-of-cycle` | error | following `part_of` returns to the start |
//! | `part-without-whole` | warning | a node of kind `part` has no `part_of` |
//! | `self-loop` | error | an edge's two ends are one node |
//! | `contradictory-spatial` | error | `left_of`+`right_of`, `higher_than`+`lower_than`, `in_front_of`+`behind`, `close`+`far`, `touching`+`far` on one edge |
//! | `touching-mismatch` | error / warning | `is_touching: false` with `touching` (error); `is_touching: true` without it (warning) |
//! | `empty-edge` | error | neither a functional nor a spatial relation |
//! | `unknown-vocabulary` | error | an unknown relation, type or kind, with did-you-mean |
//! | `invalid-value` | error | a known field whose value has the wrong type or shape |
//! | `invalid-bbox` | error | a box size negative or a coordinate not finite |
//! | `confidence-range` | error | a confidence outside (0, 1] |
//! | `hypothesis-overflow` | warning | confidences of one trigger group (hypothesis edges with the same relation to the same object) sum to more than 1 |
//! | `hypothesis-without-relation` | warning | `hypothesis: true` on an edge without a functional relation |
//! | `duplicate-relation-id` | warning | two edges share a `relation_id` |
//! | `label-mismatch` | warning | an edge end's label differs from its node's label |
//! | `unknown-field` | warning | an unknown field whose name is close to a known one |
//!
//! Geometry checks (boxes against stated relations) are in
//! [`crate::geometry::check_geometry`].

use std::fmt;

use rustc_hash::FxHashMap;
use serde::Serialize;
use serde_json::Value;

use crate::json::{
    EDGE_KEYS, GRAPH_KEYS, NODE_KEYS, STATE_KEYS, derive_id, interp_bbox, interp_goal,
    interp_opt_bool, interp_opt_number, interp_opt_string, interp_opt_word, interp_spatial,
    interp_state, kind_of as kind,
};
use crate::model::{
    ActionType, Extra, FunctionType, FunctionalRelation, NodeKind, NodeState, SpatialRelation,
    TaskGraph,
};

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The graph is invalid.
    Error,
    /// Suspicious but usable.
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

/// One problem found in a graph.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// JSON path of the offending value (`edges[2].object1.id`; empty: the whole input).
    pub path: String,
    /// Error or warning.
    pub severity: Severity,
    /// A stable machine-readable code (`unknown-node`).
    pub code: &'static str,
    /// What is wrong, lowercase, no trailing period.
    pub message: String,
}

impl Diagnostic {
    /// An error.
    pub fn error(path: impl Into<String>, code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            path: path.into(),
            severity: Severity::Error,
            code,
            message: message.into(),
        }
    }

    /// A warning.
    pub fn warning(
        path: impl Into<String>,
        code: &'static str,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic {
            path: path.into(),
            severity: Severity::Warning,
            code,
            message: message.into(),
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}: {} [{}]", self.severity, self.message, self.code)
        } else {
            write!(
                f,
                "{}: {}: {} [{}]",
                self.severity, self.path, self.message, self.code
            )
        }
    }
}

/// Whether any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(|d| d.severity == Severity::Error)
}

/// Validates a graph: all problems, in document order.
pub fn validate(g: &TaskGraph) -> Vec<Diagnostic> {
    let mut v = Validator {
        g,
        out: Vec::new(),
        ids: FxHashMap::default(),
    };
    v.run();
    v.out
}

struct Validator<'a> {
    g: &'a TaskGraph,
    out: Vec<Diagnostic>,
    /// First index of each node id.
    ids: FxHashMap<&'a str, usize>,
}

/// The nearest of `candidates` to `word`, when it is a plausible typo.
fn nearest<'c>(word: &str, candidates: impl Iterator<Item = &'c str>) -> Option<&'c str> {
    let allowed = (word.chars().count() / 3).max(2);
    candidates
        .map(|c| (c, strsim::levenshtein(word, c)))
        .filter(|&(_, d)| d <= allowed)
        .min_by_key(|&(_, d)| d)
        .map(|(c, _)| c)
}

fn near_field(k: &str, known: &[&'static str]) -> Option<&'static str> {
    known.iter().copied().find(|&c| {
        strsim::levenshtein(k, c) <= 2 || (k.len() >= 6 && (c.starts_with(k) || k.starts_with(c)))
    })
}

impl<'a> Validator<'a> {
    fn err(&mut self, path: String, code: &'static str, message: String) {
        self.out.push(Diagnostic::error(path, code, message));
    }

    fn warn(&mut self, path: String, code: &'static str, message: String) {
        self.out.push(Diagnostic::warning(path, code, message));
    }

    fn run(&mut self) {
        let g = self.g;
        for (i, n) in g.nodes.iter().enumerate() {
            self.ids.entry(n.id.as_str()).or_insert(i);
        }
        self.top();
        for i in 0..g.nodes.len() {
            self.node(i);
        }
        self.part_of_cycles();
        let mut rel_ids: FxHashMap<&str, usize> = FxHashMap::default();
        for (i, e) in g.edges.iter().enumerate() {
            self.edge(i);
            if let Some(&first) = rel_ids.get(e.relation_id.as_str()) {
                self.warn(
                    format!("edges[{i}].relation_id"),
                    "duplicate-relation-id",
                    format!(
                        "relation_id '{}' is also used by edges[{first}]",
                        e.relation_id
                    ),
                );
            } else {
                rel_ids.insert(e.relation_id.as_str(), i);
            }
        }
        self.hypothesis_groups();
        self.goal();
    }

    /// Reports known fields kept raw in `extra` (they did not parse) and
    /// unknown fields that look like misspelt known ones.
    fn raw_fields(&mut self, base: &str, extra: &Extra, known: &[&'static str]) {
        for (k, v) in extra {
            let path = if base.is_empty() {
                k.clone()
            } else {
                format!("{base}.{k}")
            };
            if k == "spatial_relations" && known.contains(&k.as_str()) {
                let (_, bad) = interp_spatial(v);
                for (idx, msg) in bad {
                    let elem = idx.and_then(|i| v.get(i)).unwrap_or(v);
                    let code = if elem.is_string() {
                        "unknown-vocabulary"
                    } else {
                        "invalid-value"
                    };
                    let p = idx.map_or(path.clone(), |i| format!("{path}[{i}]"));
                    self.err(p, code, msg);
                }
            } else if known.contains(&k.as_str()) {
                if let Some((code, msg)) = reinterpret(k, v) {
                    self.err(path, code, msg);
                }
            } else if let Some(s) = near_field(k, known) {
                self.warn(
                    path,
                    "unknown-field",
                    format!("unknown field '{k}' (did you mean '{s}'?)"),
                );
            }
        }
    }

    fn state(&mut self, base: &str, state: &NodeState) {
        for (k, v) in &state.extra {
            let path = format!("{base}.{k}");
            if STATE_KEYS.contains(&k.as_str()) {
                let single = Value::Object([(k.clone(), v.clone())].into_iter().collect());
                if let Ok((_, bad)) = interp_state(&single)
                    && let Some((_, e)) = bad.into_iter().next()
                {
                    self.err(path, "invalid-value", e);
                }
            } else if let Some(s) = near_field(k, STATE_KEYS) {
                self.warn(
                    path,
                    "unknown-field",
                    format!("unknown state field '{k}' (did you mean '{s}'?)"),
                );
            }
        }
    }

    fn top(&mut self) {
        let g = self.g;
        if g.task_instruction.trim().is_empty() && !g.extra.contains_key("task_instruction") {
            self.err(
                "task_instruction".into(),
                "empty-instruction",
                "the task instruction is empty".into(),
            );
        }
        self.raw_fields("", &g.extra, GRAPH_KEYS);
    }

    fn unknown_node_message(&self, what: &str, id: &str) -> String {
        let same_label: Vec<&str> = self
            .g
            .nodes
            .iter()
            .filter(|n| n.label == id || derive_id(&n.label) == derive_id(id))
            .map(|n| n.id.as_str())
            .collect();
        if same_label.len() > 1 {
            return format!(
                "{what} '{id}' is ambiguous: {} nodes have this label ({}); name one by its id",
                same_label.len(),
                same_label.join(", ")
            );
        }
        let suggestion = same_label
            .first()
            .copied()
            .or_else(|| nearest(id, self.g.nodes.iter().map(|n| n.id.as_str())));
        match suggestion {
            Some(s) => format!("{what} '{id}' names no node (did you mean '{s}'?)"),
            None => format!("{what} '{id}' names no node"),
        }
    }

    fn node(&mut self, i: usize) {
        let n = &self.g.nodes[i];
        let base = format!("nodes[{i}]");
        if n.id.is_empty() {
            self.err(
                format!("{base}.id"),
                "empty-id",
                "the node id is empty".into(),
            );
        }
        if let Some(&first) = self.ids.get(n.id.as_str())
            && first != i
        {
            self.err(
                format!("{base}.id"),
                "duplicate-id",
                format!(
                    "duplicate node id '{}' (first used by nodes[{first}])",
                    n.id
                ),
            );
        }
        if let Some(p) = &n.part_of
            && !self.ids.contains_key(p.as_str())
        {
            let msg = self.unknown_node_message("part_of", p);
            self.err(format!("{base}.part_of"), "unknown-node", msg);
        }
        if n.kind == NodeKind::Part && n.part_of.is_none() && !n.extra.contains_key("part_of") {
            self.warn(
                format!("{base}.part_of"),
                "part-without-whole",
                format!("part '{}' does not say what it is part of", n.id),
            );
        }
        if let Some(b) = &n.bbox {
            if b.center.iter().chain(&b.size).any(|x| !x.is_finite()) {
                self.err(
                    format!("{base}.bbox"),
                    "invalid-bbox",
                    "box coordinates must be finite".into(),
                );
            } else if b.size.iter().any(|&s| s < 0.0) {
                self.err(
                    format!("{base}.bbox.size"),
                    "invalid-bbox",
                    format!("box size must not be negative, found {:?}", b.size),
                );
            }
        }
        self.state(&format!("{base}.state"), &n.state);
        self.raw_fields(&base, &n.extra, NODE_KEYS);
    }

    fn part_of_cycles(&mut self) {
        let g = self.g;
        // 0 = unvisited, 1 = on the current chain, 2 = done.
        let mut mark = vec![0u8; g.nodes.len()];
        for start in 0..g.nodes.len() {
            if mark[start] != 0 {
                continue;
            }
            let mut chain = Vec::new();
            let mut cur = Some(start);
            while let Some(i) = cur {
                match mark[i] {
                    1 => {
                        // A cycle: from the first occurrence of i in the chain.
                        let pos = chain.iter().position(|&c| c == i).unwrap_or(0);
                        let cycle = &chain[pos..];
                        let first = cycle.iter().copied().min().unwrap_or(i);
                        let names: Vec<&str> =
                            cycle.iter().map(|&c| g.nodes[c].id.as_str()).collect();
                        self.err(
                            format!("nodes[{first}].part_of"),
                            "part-of-cycle",
                            format!(
                                "part_of forms a cycle: {} -> {}",
                                names.join(" -> "),
                                names[0]
                            ),
                        );
                        break;
                    }
                    2 => break,
                    _ => {}
                }
                mark[i] = 1;
                chain.push(i);
                cur = g.nodes[i]
                    .part_of
                    .as_deref()
                    .and_then(|p| self.ids.get(p).copied());
            }
            for c in chain {
                mark[c] = 2;
            }
        }
    }

    fn edge(&mut self, i: usize) {
        let g = self.g;
        let e = &g.edges[i];
        let base = format!("edges[{i}]");
        for (key, r) in [("object1", &e.object1), ("object2", &e.object2)] {
            match self.ids.get(r.id.as_str()) {
                None => {
                    let msg = self.unknown_node_message(key, &r.id);
                    self.err(format!("{base}.{key}.id"), "unknown-node", msg);
                }
                Some(&ni) => {
                    let node = &g.nodes[ni];
                    if !r.label.is_empty()
                        && r.label != node.label
                        && r.label != r.id
                        && derive_id(&r.label) != r.id
                        && derive_id(&r.label) != derive_id(&node.label)
                    {
                        self.warn(
                            format!("{base}.{key}.label"),
                            "label-mismatch",
                            format!(
                                "label '{}' differs from node '{}' label '{}'",
                                r.label, r.id, node.label
                            ),
                        );
                    }
                }
            }
        }
        if e.object1.id == e.object2.id {
            self.err(
                format!("{base}.object2.id"),
                "self-loop",
                format!("the edge connects '{}' to itself", e.object1.id),
            );
        }
        let has = |r: SpatialRelation| e.spatial.contains(&r);
        for (a, b) in [
            (SpatialRelation::LeftOf, SpatialRelation::RightOf),
            (SpatialRelation::InFrontOf, SpatialRelation::Behind),
            (SpatialRelation::HigherThan, SpatialRelation::LowerThan),
            (SpatialRelation::Close, SpatialRelation::Far),
            (SpatialRelation::Touching, SpatialRelation::Far),
        ] {
            if has(a) && has(b) {
                self.err(
                    format!("{base}.spatial_relations"),
                    "contradictory-spatial",
                    format!("{a} and {b} cannot both hold"),
                );
            }
        }
        match e.is_touching {
            Some(false) if has(SpatialRelation::Touching) => self.err(
                format!("{base}.is_touching"),
                "touching-mismatch",
                "is_touching is false but spatial_relations says touching".into(),
            ),
            Some(true) if !has(SpatialRelation::Touching) => self.warn(
                format!("{base}.is_touching"),
                "touching-mismatch",
                "is_touching is true but spatial_relations does not say touching".into(),
            ),
            _ => {}
        }
        let raw_rel = e.extra.contains_key("functional_relationship")
            || e.extra.contains_key("spatial_relations");
        if e.functional.is_none() && e.spatial.is_empty() && !raw_rel {
            self.err(
                base.clone(),
                "empty-edge",
                "the edge has neither a functional nor a spatial relation".into(),
            );
        }
        if let Some(c) = e.confidence
            && !(c > 0.0 && c <= 1.0)
        {
            self.err(
                format!("{base}.confidence"),
                "confidence-range",
                format!("confidence {c} is outside (0, 1]"),
            );
        }
        if e.hypothesis
            && e.functional.is_none()
            && !e.extra.contains_key("functional_relationship")
        {
            self.warn(
                format!("{base}.hypothesis"),
                "hypothesis-without-relation",
                "a hypothesis edge should carry the functional relation it hypothesises".into(),
            );
        }
        self.raw_fields(&base, &e.extra, EDGE_KEYS);
    }

    fn hypothesis_groups(&mut self) {
        let g = self.g;
        let mut groups: indexmap::IndexMap<(&str, Option<FunctionalRelation>), Vec<usize>> =
            indexmap::IndexMap::new();
        for (i, e) in g.edges.iter().enumerate() {
            if e.hypothesis {
                groups
                    .entry((e.object2.id.as_str(), e.functional))
                    .or_default()
                    .push(i);
            }
        }
        for ((obj, rel), members) in groups {
            let sum: f64 = members.iter().filter_map(|&i| g.edges[i].confidence).sum();
            if sum > 1.0 + 1e-9 {
                let list: Vec<String> = members.iter().map(|i| format!("edges[{i}]")).collect();
                let rel = rel.map_or("an unknown relation", FunctionalRelation::as_str);
                self.warn(
                    format!("edges[{}].confidence", members[0]),
                    "hypothesis-overflow",
                    format!(
                        "confidences of the hypotheses that {rel} '{obj}' sum to {sum:.3}, more than 1 ({})",
                        list.join(", ")
                    ),
                );
            }
        }
    }

    fn goal(&mut self) {
        let Some(goal) = &self.g.goal else { return };
        for (i, spec) in goal.iter().enumerate() {
            if !self.ids.contains_key(spec.node.as_str()) {
                let msg = self.unknown_node_message("goal node", &spec.node);
                self.err(format!("goal[{i}].node"), "unknown-node", msg);
            }
            self.state(&format!("goal[{i}].state"), &spec.state);
        }
    }
}

/// Why a raw known field did not parse: (code, message); `None` when it does
/// parse (it was kept raw only to preserve extra fields inside it).
fn reinterpret(key: &str, v: &Value) -> Option<(&'static str, String)> {
    let vocab = |r: Result<(), String>| {
        r.err().map(|m| {
            if v.is_string() {
                ("unknown-vocabulary", m)
            } else {
                ("invalid-value", m)
            }
        })
    };
    let plain = |r: Result<(), String>| r.err().map(|m| ("invalid-value", format!("{key} {m}")));
    match key {
        "functional_relationship" => vocab(interp_opt_word::<FunctionalRelation>(v).map(drop)),
        "action_type" => vocab(interp_opt_word::<ActionType>(v).map(drop)),
        "function_type" => vocab(interp_opt_word::<FunctionType>(v).map(drop)),
        "kind" => vocab(interp_opt_word::<NodeKind>(v).map(drop)),
        "is_touching" | "hypothesis" => plain(interp_opt_bool(v).map(drop)),
        "confidence" => plain(interp_opt_number(v).map(drop)),
        "relation_id" | "subgraph_id" | "scene_id" => plain(interp_opt_string(v).map(drop)),
        "part_of" | "task_instruction" => match v {
            Value::String(_) | Value::Null => None,
            other => Some((
                "invalid-value",
                format!("{key} must be a string, found {}", kind(other)),
            )),
        },
        "state" => interp_state(v).err().map(|m| ("invalid-value", m)),
        "bbox" => interp_bbox(v).err().map(|m| ("invalid-value", m)),
        "goal" => interp_goal(v).err().map(|m| ("invalid-value", m)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::parse_graph;

    fn codes(text: &str) -> Vec<(String, &'static str)> {
        validate(&parse_graph(text).unwrap())
            .into_iter()
            .map(|d| (d.path, d.code))
            .collect()
    }

    #[test]
    fn part_of_cycles_are_reported_once_each() {
        let d = codes(
            r#"{"task_instruction": "t", "nodes": [
                {"id": "a", "label": "a", "part_of": "b"}, {"id": "b", "label": "b", "part_of": "c"},
                {"id": "c", "label": "c", "part_of": "a"}, {"id": "d", "label": "d", "part_of": "d"},
                {"id": "e", "label": "e", "part_of": "a"}], "edges": []}"#,
        );
        assert_eq!(
            d,
            vec![
                ("nodes[0].part_of".to_string(), "part-of-cycle"),
                ("nodes[3].part_of".into(), "part-of-cycle")
            ]
        );
    }

    #[test]
    fn numbered_model_output_labels_are_not_mismatches() {
        let d = codes(
            r#"{"task_instruction": "t", "nodes": ["handle", "handle", "Fridge"],
                "edges": [{"functional_relationship": "open_or_close", "object1": "handle2", "object2": "Fridge"}]}"#,
        );
        assert!(d.is_empty(), "{d:?}");
    }

    #[test]
    fn trigger_groups_are_per_object_and_relation() {
        // 0.7 + 0.6 would overflow, but the two hypotheses differ in relation.
        let d = codes(
            r#"{"task_instruction": "t", "nodes": ["a", "b", "c"], "edges": [
                {"functional_relationship": "adjust", "object1": "a", "object2": "c", "hypothesis": true, "confidence": 0.7},
                {"functional_relationship": "control", "object1": "b", "object2": "c", "hypothesis": true, "confidence": 0.6},
                {"functional_relationship": "adjust", "object1": "b", "object2": "c", "hypothesis": true, "confidence": 0.3}]}"#,
        );
        assert!(d.is_empty(), "{d:?}");
        let d = codes(
            r#"{"task_instruction": "t", "nodes": ["a", "b", "c"], "edges": [
                {"functional_relationship": "adjust", "object1": "a", "object2": "c", "hypothesis": true, "confidence": 0.7},
                {"functional_relationship": "adjust", "object1": "b", "object2": "c", "hypothesis": true, "confidence": 0.31}]}"#,
        );
        assert_eq!(
            d,
            vec![("edges[0].confidence".to_string(), "hypothesis-overflow")]
        );
    }

    #[test]
    fn display_and_has_errors() {
        let d = Diagnostic::warning("edges[1].confidence", "x", "m");
        assert_eq!(d.to_string(), "warning: edges[1].confidence: m [x]");
        assert!(!has_errors(std::slice::from_ref(&d)));
        let e = Diagnostic::error("", "parse", "input is empty");
        assert_eq!(e.to_string(), "error: input is empty [parse]");
        assert!(has_errors(&[d, e]));
    }
}
