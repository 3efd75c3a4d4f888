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
//! `unknown-vocabulary` and `invalid-value` are the reader's: it records
//! them once, when it keeps a known field raw
//! ([`TaskGraph::uninterpreted`]), and validation reports those of the
//! fields still kept raw, in document order with the other checks, without
//! interpreting any value again.
//!
//! Geometry checks (boxes against stated relations) are in
//! [`crate::geometry::check_geometry`].

use rustc_hash::FxHashMap;

use crate::delta::Delta;

pub use crate::diagnostic::{Diagnostic, Severity, has_errors};
use crate::json::{EDGE_KEYS, GRAPH_KEYS, NODE_KEYS, STATE_KEYS, derive_id};
use crate::model::{Extra, FunctionalRelation, NodeKind, NodeState, SpatialRelation, TaskGraph};

/// Validates a graph: all problems, in document order.
pub fn validate(g: &TaskGraph) -> Vec<Diagnostic> {
    let mut v = Validator {
        g,
        out: Vec::new(),
        ids: FxHashMap::default(),
    };
    v.run(false);
    v.out
}

/// Validation of successive versions of one graph (a closed loop's
/// belief): [`validate`]'s findings, with those that cannot change kept
/// between versions whose structure stays the same.
///
/// Every check but three reads only what a [`Delta::States`] update leaves
/// alone (nodes' ids, kinds, `part_of`, boxes and `extra`, the edges, the
/// reader's problems of their fields): a node's state is checked by its
/// `state` fields alone (unknown state fields, the reader's problems of
/// known ones), the top-level fields by themselves, and the goal against
/// the node ids. So after a [`Delta::States`] update only the changed
/// nodes' state checks, the top-level checks and the goal's run again, and
/// the kept findings of the rest are put back in document order: the
/// result is [`validate`]'s (`tests/recompile.rs` checks it on random
/// updates). Any other delta, a different node count or a graph with
/// duplicate ids validates the whole graph.
#[derive(Debug, Clone, Default)]
pub struct Revalidator {
    kept: Option<Kept>,
}

/// The findings of the last whole validation that no state update changes.
#[derive(Debug, Clone)]
struct Kept {
    /// First index of each node id.
    ids: FxHashMap<Box<str>, usize>,
    /// Number of nodes.
    nodes: usize,
    /// Whether two nodes share an id (a state update by id is ambiguous).
    duplicates: bool,
    /// For each node with findings: those before its state, its state's,
    /// and those after.
    per_node: std::collections::BTreeMap<usize, [Vec<Diagnostic>; 3]>,
    /// The findings after the nodes' and before the goal's: `part_of`
    /// cycles, edges, hypothesis groups.
    rest: Vec<Diagnostic>,
}

impl Revalidator {
    /// A revalidator that keeps nothing yet.
    pub fn new() -> Revalidator {
        Revalidator::default()
    }

    /// [`validate`]`(g)`, where `delta` says what changed since the last
    /// graph this revalidator was given. A wrong delta gives wrong findings.
    pub fn validate(&mut self, g: &TaskGraph, delta: &Delta) -> Vec<Diagnostic> {
        match (self.kept.as_mut(), delta) {
            (Some(k), Delta::States(changed)) if k.nodes == g.nodes.len() && !k.duplicates => {
                let mut v = Validator {
                    g,
                    out: Vec::new(),
                    ids: FxHashMap::default(),
                };
                for id in changed {
                    let Some(&i) = k.ids.get(id.as_str()) else {
                        continue;
                    };
                    v.node_state(i);
                    let found = std::mem::take(&mut v.out);
                    let entry = k.per_node.entry(i).or_default();
                    entry[1] = found;
                    if entry.iter().all(Vec::is_empty) {
                        k.per_node.remove(&i);
                    }
                }
                v.top();
                for blocks in k.per_node.values() {
                    for b in blocks {
                        v.out.extend_from_slice(b);
                    }
                }
                v.out.extend_from_slice(&k.rest);
                let ids = &k.ids;
                v.goal_with(&|id| ids.contains_key(id));
                v.out
            }
            _ => {
                let mut v = Validator {
                    g,
                    out: Vec::new(),
                    ids: FxHashMap::default(),
                };
                self.kept = v.run(true);
                v.out
            }
        }
    }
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

    /// Runs every check, in document order; with `keep`, returns the
    /// findings a state update cannot change ([`Revalidator`]).
    fn run(&mut self, keep: bool) -> Option<Kept> {
        let g = self.g;
        for (i, n) in g.nodes.iter().enumerate() {
            self.ids.entry(n.id.as_str()).or_insert(i);
        }
        self.top();
        let mut per_node = std::collections::BTreeMap::new();
        for i in 0..g.nodes.len() {
            let a = self.out.len();
            self.node_before_state(i);
            let b = self.out.len();
            self.node_state(i);
            let c = self.out.len();
            self.node_after_state(i);
            let d = self.out.len();
            if keep && d > a {
                let o = &self.out;
                per_node.insert(i, [o[a..b].to_vec(), o[b..c].to_vec(), o[c..d].to_vec()]);
            }
        }
        let rest_from = self.out.len();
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
        let rest_to = self.out.len();
        let ids = std::mem::take(&mut self.ids);
        self.goal_with(&|id| ids.contains_key(id));
        let kept = keep.then(|| Kept {
            ids: ids.iter().map(|(&id, &i)| (Box::from(id), i)).collect(),
            nodes: g.nodes.len(),
            duplicates: ids.len() < g.nodes.len(),
            per_node,
            rest: self.out[rest_from..rest_to].to_vec(),
        });
        self.ids = ids;
        kept
    }

    /// Reports the reader's problems of the known fields kept raw in
    /// `extra` (without interpreting them again) and the unknown fields that
    /// look like misspelt known ones, in the order of `extra`.
    fn raw_fields(&mut self, base: &str, extra: &Extra, known: &[&'static str]) {
        for k in extra.keys() {
            let path = if base.is_empty() {
                k.clone()
            } else {
                format!("{base}.{k}")
            };
            if known.contains(&k.as_str()) {
                self.read_problems(&path);
            } else if let Some(s) = near_field(k, known) {
                self.warn(
                    path,
                    "unknown-field",
                    format!("unknown field '{k}' (did you mean '{s}'?)"),
                );
            }
        }
    }

    /// The problems the reader recorded for the raw field at `path`.
    fn read_problems(&mut self, path: &str) {
        let problems = self.g.uninterpreted.get(path);
        self.out.extend_from_slice(problems);
    }

    fn state(&mut self, base: &str, state: &NodeState) {
        for k in state.extra.keys() {
            let path = format!("{base}.{k}");
            if STATE_KEYS.contains(&k.as_str()) {
                self.read_problems(&path);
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

    /// The checks of node `i` that read no state.
    fn node_before_state(&mut self, i: usize) {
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
    }

    /// The checks of node `i`'s state.
    fn node_state(&mut self, i: usize) {
        let n = &self.g.nodes[i];
        self.state(&format!("nodes[{i}].state"), &n.state);
    }

    /// The checks of node `i`'s other fields, after its state's.
    fn node_after_state(&mut self, i: usize) {
        let n = &self.g.nodes[i];
        self.raw_fields(&format!("nodes[{i}]"), &n.extra, NODE_KEYS);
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

    /// The goal's checks; `has` says whether a node id exists.
    fn goal_with(&mut self, has: &dyn Fn(&str) -> bool) {
        let Some(goal) = &self.g.goal else { return };
        for (i, spec) in goal.iter().enumerate() {
            if !has(spec.node.as_str()) {
                let msg = self.unknown_node_message("goal node", &spec.node);
                self.err(format!("goal[{i}].node"), "unknown-node", msg);
            }
            self.state(&format!("goal[{i}].state"), &spec.state);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::parse_graph;
    use crate::model::Uninterpreted;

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

    /// Issue 11, item 6: the reader records each interpretation problem once,
    /// with its JSON path; validation reports each of them exactly once and
    /// takes them from the reader instead of interpreting the raw values.
    #[test]
    fn issue11_reader_problems_are_reported_once_without_reinterpretation() {
        let g = parse_graph(
            r#"{"task_instruction": "t", "action_type": "jumpp", "subgraph_id": [1],
                "nodes": [{"id": "a", "label": "a", "kind": "prt",
                           "state": {"power": "maybe", "colour": 1}, "bbox": "big"},
                          {"id": "b", "label": "b"}],
                "edges": [{"relation_id": "r1", "functional_relationship": "contrl",
                           "object1": "a", "object2": "b",
                           "spatial_relations": ["left_of", "sideways", 3],
                           "confidence": "high"}],
                "goal": [{"node": "b"}]}"#,
        )
        .unwrap();
        let recorded: Vec<(&str, Vec<(&str, &str)>)> = g
            .uninterpreted
            .iter()
            .map(|(field, ds)| {
                let ds = ds.iter().map(|d| (d.path.as_str(), d.code)).collect();
                (field, ds)
            })
            .collect();
        let expected = vec![
            ("action_type", vec![("action_type", "unknown-vocabulary")]),
            ("subgraph_id", vec![("subgraph_id", "invalid-value")]),
            (
                "nodes[0].kind",
                vec![("nodes[0].kind", "unknown-vocabulary")],
            ),
            (
                "nodes[0].state.power",
                vec![("nodes[0].state.power", "invalid-value")],
            ),
            ("nodes[0].bbox", vec![("nodes[0].bbox", "invalid-value")]),
            (
                "edges[0].functional_relationship",
                vec![("edges[0].functional_relationship", "unknown-vocabulary")],
            ),
            (
                "edges[0].spatial_relations",
                vec![
                    ("edges[0].spatial_relations[1]", "unknown-vocabulary"),
                    ("edges[0].spatial_relations[2]", "invalid-value"),
                ],
            ),
            (
                "edges[0].confidence",
                vec![("edges[0].confidence", "invalid-value")],
            ),
            ("goal", vec![("goal", "invalid-value")]),
        ];
        assert_eq!(recorded, expected);

        // Validation reports each recorded problem exactly once, as recorded.
        let reported = validate(&g);
        for (_, ds) in g.uninterpreted.iter() {
            for d in ds {
                let n = reported.iter().filter(|r| *r == d).count();
                assert_eq!(n, 1, "{d} reported {n} times in {reported:?}");
            }
        }
        let reader_codes = |ds: &[Diagnostic]| {
            ds.iter()
                .filter(|d| matches!(d.code, "unknown-vocabulary" | "invalid-value"))
                .count()
        };
        assert_eq!(reader_codes(&reported), 10, "{reported:?}");

        // Validation does not interpret the raw values: without the reader's
        // record the same raw values yield none of these problems ...
        let mut forgotten = g.clone();
        forgotten.uninterpreted = Uninterpreted::default();
        assert!(forgotten.edges[0].extra.contains_key("confidence"));
        assert_eq!(reader_codes(&validate(&forgotten)), 0);
        // ... a raw value changed after reading still reports what the reader
        // found in it ...
        let mut changed = g.clone();
        changed.edges[0]
            .extra
            .insert("functional_relationship".into(), "xyzzy".into());
        let d = validate(&changed);
        let f = d
            .iter()
            .find(|d| d.path == "edges[0].functional_relationship")
            .unwrap();
        assert!(f.message.contains("did you mean 'control'"), "{f}");
        // ... and a field that is no longer kept raw is no longer reported.
        let mut fixed = g.clone();
        fixed.edges[0].extra.shift_remove("confidence");
        fixed.edges[0].confidence = Some(0.5);
        let d = validate(&fixed);
        assert!(d.iter().all(|d| d.path != "edges[0].confidence"), "{d:?}");
        assert_eq!(reader_codes(&d), 9);
    }
}
