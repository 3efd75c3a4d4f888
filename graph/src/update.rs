//! The graph update U(G, a, s): what a robot's belief graph becomes after it
//! executed an action `a` and observed `s`.
//!
//! [`update`] takes the belief graph, the [`Executed`] action (the skill, the
//! nodes it touched, the functional edge it relied on, the effect the belief
//! predicted, and whether the skill reported success) and the
//! [`Observation`] (node states seen, nodes seen missing, nodes and edges
//! newly seen), and returns the updated graph with an [`UpdateRecord`]: one
//! [`Change`] per thing that changed, each saying why.
//!
//! # Semantics
//!
//! The rules run in this order; each is a no-op when its input is empty.
//!
//! 1. **Missing.** A node listed in `missing` (and every part of it, down the
//!    `part_of` chain) is marked missing (`"missing": true` among its extra
//!    fields); every edge with a missing end is dropped. The node itself stays,
//!    so goals and ids that name it stay valid; nodes seen missing are ignored
//!    by the rules below.
//! 2. **New nodes.** A seen node whose id the graph lacks is added with
//!    `"source"` set to the observation's source. A `part_of` naming a node
//!    the graph (with the new nodes) lacks is dropped and the node becomes an
//!    object; a box that is not finite and non-negative is dropped. A node
//!    marked missing that is seen again is no longer missing. A seen node
//!    whose whole is missing is ignored.
//! 3. **States.** Each observed state field overwrites the belief's (fields
//!    the observation leaves unknown keep their value). A field the reader
//!    kept raw is replaced, and its recorded problem forgotten.
//! 4. **New edges.** A seen edge between two present nodes that the graph
//!    has (same ends and functional relation) confirms it (rule 5's
//!    confirmation); otherwise it is added as a confirmed edge (never a
//!    hypothesis), with a fresh relation id when its id is taken, labels
//!    taken from the nodes, and `"source"` recorded; both relations of a
//!    contradictory spatial pair it carries are dropped and `is_touching`
//!    follows `touching`, so that the graph stays valid.
//! 5. **Hypotheses.** When the skill succeeded and relied on a hypothesis
//!    edge T → X, the expected effect on X is compared with X's observed
//!    state: if every expected field was seen with the expected value, the
//!    edge is *confirmed* (confidence 1, `hypothesis` false) and the other
//!    hypotheses of its group (same affected node and relation) are removed;
//!    if an expected field was seen with another value, the observation
//!    *contradicts* the hypothesis and the edge is removed. An observation
//!    that says nothing about X changes nothing. Confirmed edges are only
//!    ever removed by rule 1.
//! 6. **Failed attempts.** When the skill reported failure, or it succeeded
//!    on a confirmed edge whose expected effect was contradicted, the
//!    attempt's id is added to the edge's `"failed_attempts"` list (a set:
//!    the same attempt counts once), so a retry budget can be kept per edge
//!    ([`failed_attempts`]).
//!
//! Properties (tested in `graph/tests/update_props.rs`): hypotheses only
//! shrink; a confirmed edge is never removed by a later consistent
//! observation; applying the same action and observation twice changes
//! nothing; the update of a valid graph is valid. The reader's
//! [`TaskGraph::uninterpreted`] entries follow the edges they belong to when
//! edges are removed.

use std::fmt;

use indexmap::{IndexMap, IndexSet};
use serde_json::Value;

use crate::model::{BBox, Edge, Node, NodeKind, NodeState, OnOff, OpenClosed, TaskGraph};

/// The extra field that marks a node seen missing.
pub const MISSING_KEY: &str = "missing";
/// The extra field that records where a node or edge was first seen.
pub const SOURCE_KEY: &str = "source";
/// The extra field of an edge listing the ids of its failed attempts.
pub const FAILED_KEY: &str = "failed_attempts";

/// The action that was executed, as the update needs to know it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Executed {
    /// An id of this attempt, unique within a run (the step number).
    pub attempt: u32,
    /// The skill that ran (`rotate`, `press`, ...), for the record.
    pub skill: String,
    /// The graph nodes the action touched (the part, the target).
    pub nodes: Vec<String>,
    /// The functional edge the action relied on, if any.
    pub edge: Option<String>,
    /// The effect the belief predicted: node id → the state fields it expects.
    pub expected: IndexMap<String, NodeState>,
    /// Whether the skill reported success.
    pub succeeded: bool,
}

/// What the robot observed after the action.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Observation {
    /// States seen, node id → the fields seen (others unknown).
    pub states: IndexMap<String, NodeState>,
    /// Nodes looked for and not found.
    pub missing: Vec<String>,
    /// Nodes seen that the belief may lack.
    pub new_nodes: Vec<Node>,
    /// Functional edges seen (e.g. which burner a knob lit).
    pub new_edges: Vec<Edge>,
    /// Where the observation comes from (`step 3`), recorded on new elements.
    pub source: String,
}

/// One change the update made, with its reason.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// A node (or part of a missing node) was marked missing.
    MarkedMissing {
        /// The node.
        node: String,
    },
    /// A node marked missing was seen again.
    Reappeared {
        /// The node.
        node: String,
    },
    /// An edge was dropped because one of its ends is missing.
    EdgeDropped {
        /// The edge's relation id.
        edge: String,
        /// The missing node.
        missing: String,
    },
    /// A node was added.
    NodeAdded {
        /// The node.
        node: String,
        /// The observation's source.
        source: String,
    },
    /// A state field was set.
    StateSet {
        /// The node.
        node: String,
        /// The field (`power`, `door`, ...).
        field: &'static str,
        /// The value before (`None`: unknown).
        from: Option<String>,
        /// The observed value.
        to: String,
    },
    /// An edge was added.
    EdgeAdded {
        /// The new edge's relation id.
        edge: String,
        /// The observation's source.
        source: String,
    },
    /// A hypothesis was confirmed.
    Confirmed {
        /// The edge.
        edge: String,
        /// Why.
        reason: String,
    },
    /// A hypothesis was removed.
    Pruned {
        /// The edge.
        edge: String,
        /// Why.
        reason: String,
    },
    /// A failed attempt was recorded on an edge.
    AttemptFailed {
        /// The edge.
        edge: String,
        /// How many failed attempts the edge has now.
        failures: usize,
    },
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Change::MarkedMissing { node } => write!(f, "{node} marked missing"),
            Change::Reappeared { node } => write!(f, "{node} seen again: no longer missing"),
            Change::EdgeDropped { edge, missing } => {
                write!(f, "edge {edge} dropped: {missing} is missing")
            }
            Change::NodeAdded { node, source } => write!(f, "node {node} added ({source})"),
            Change::StateSet {
                node,
                field,
                from,
                to,
            } => write!(
                f,
                "{node}.{field}: {} -> {to}",
                from.as_deref().unwrap_or("unknown")
            ),
            Change::EdgeAdded { edge, source } => write!(f, "edge {edge} added ({source})"),
            Change::Confirmed { edge, reason } => write!(f, "edge {edge} confirmed: {reason}"),
            Change::Pruned { edge, reason } => write!(f, "edge {edge} removed: {reason}"),
            Change::AttemptFailed { edge, failures } => {
                write!(
                    f,
                    "edge {edge}: failed attempt recorded ({failures} so far)"
                )
            }
        }
    }
}

/// Everything one update changed, in the order of the rules.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UpdateRecord {
    /// The changes.
    pub changes: Vec<Change>,
}

impl UpdateRecord {
    /// Whether nothing changed.
    pub fn is_empty(&self) -> bool {
        self.changes.is_empty()
    }

    /// What changed, for caches ([`crate::Delta`]): the nodes whose states
    /// were set when nothing else changed (a failed attempt recorded on an
    /// edge changes the edge's `extra`, so it is no state change).
    pub fn delta(&self) -> crate::Delta {
        let mut nodes: Vec<String> = Vec::new();
        for c in &self.changes {
            match c {
                Change::StateSet { node, .. } => {
                    if !nodes.contains(node) {
                        nodes.push(node.clone());
                    }
                }
                _ => return crate::Delta::Unknown,
            }
        }
        crate::Delta::States(nodes)
    }

    /// Whether the graph's structure changed (nodes or edges added or
    /// removed, hypotheses confirmed), not only facts.
    pub fn structural(&self) -> bool {
        self.changes
            .iter()
            .any(|c| !matches!(c, Change::StateSet { .. } | Change::AttemptFailed { .. }))
    }
}

/// Whether the node is marked missing.
pub fn is_missing(node: &Node) -> bool {
    node.extra.get(MISSING_KEY) == Some(&Value::Bool(true))
}

/// The ids of the failed attempts recorded on the edge.
pub fn failed_attempts(edge: &Edge) -> Vec<u32> {
    match edge.extra.get(FAILED_KEY) {
        Some(Value::Array(a)) => a
            .iter()
            .filter_map(|v| v.as_u64().and_then(|n| u32::try_from(n).ok()))
            .collect(),
        _ => Vec::new(),
    }
}

/// Applies the action and observation to the graph (see the module docs).
pub fn update(g: &TaskGraph, a: &Executed, obs: &Observation) -> (TaskGraph, UpdateRecord) {
    let mut g = g.clone();
    let rec = update_in_place(&mut g, a, obs);
    (g, rec)
}

/// [`update`] on the graph itself, without a copy (a closed loop on a big
/// graph that keeps no earlier version).
pub fn update_in_place(g: &mut TaskGraph, a: &Executed, obs: &Observation) -> UpdateRecord {
    let mut rec = UpdateRecord::default();
    mark_missing(g, obs, &mut rec);
    add_nodes(g, obs, &mut rec);
    set_states(g, obs, &mut rec);
    let confirmed_by_edges = add_edges(g, obs, &mut rec);
    for (edge, reason) in confirmed_by_edges {
        confirm(g, &edge, &reason, &mut rec);
    }
    judge_hypothesis(g, a, obs, &mut rec);
    rec
}

fn present(g: &TaskGraph, id: &str) -> bool {
    g.node(id).is_some_and(|n| !is_missing(n))
}

fn mark_missing(g: &mut TaskGraph, obs: &Observation, rec: &mut UpdateRecord) {
    let mut gone: IndexSet<String> = obs
        .missing
        .iter()
        .filter(|id| g.node(id).is_some())
        .cloned()
        .collect();
    // Parts of a missing whole are missing too.
    loop {
        let more: Vec<String> = g
            .nodes
            .iter()
            .filter(|n| !gone.contains(&n.id))
            .filter(|n| n.part_of.as_ref().is_some_and(|w| gone.contains(w)))
            .map(|n| n.id.clone())
            .collect();
        if more.is_empty() {
            break;
        }
        gone.extend(more);
    }
    for n in &mut g.nodes {
        if gone.contains(&n.id) && !is_missing(n) {
            n.extra.insert(MISSING_KEY.into(), Value::Bool(true));
            rec.changes
                .push(Change::MarkedMissing { node: n.id.clone() });
        }
    }
    let missing: IndexSet<String> = g
        .nodes
        .iter()
        .filter(|n| is_missing(n))
        .map(|n| n.id.clone())
        .collect();
    if missing.is_empty() {
        // No edge to drop: the edges stay as they are.
        return;
    }
    retain_edges(g, |e| {
        let m = [&e.object1.id, &e.object2.id]
            .into_iter()
            .find(|id| missing.contains(id.as_str()));
        match m {
            Some(m) => Err(Change::EdgeDropped {
                edge: e.relation_id.clone(),
                missing: m.clone(),
            }),
            None => Ok(()),
        }
    })
    .into_iter()
    .for_each(|c| rec.changes.push(c));
}

fn valid_box(b: &BBox) -> bool {
    b.center.iter().all(|v| v.is_finite()) && b.size.iter().all(|v| v.is_finite() && *v >= 0.0)
}

fn add_nodes(g: &mut TaskGraph, obs: &Observation, rec: &mut UpdateRecord) {
    if obs.new_nodes.is_empty() {
        // Nothing to add, and no added part to check: no pass over the
        // graph's ids (a state observation on a big graph).
        return;
    }
    let seen_missing: IndexSet<&str> = obs.missing.iter().map(String::as_str).collect();
    let mut ids: IndexSet<String> = g.nodes.iter().map(|n| n.id.clone()).collect();
    let mut added: IndexSet<String> = IndexSet::new();
    for n in &obs.new_nodes {
        let whole_missing = n.part_of.as_ref().is_some_and(|w| {
            seen_missing.contains(w.as_str()) || g.node(w).is_some_and(is_missing)
        });
        if n.id.trim().is_empty() || seen_missing.contains(n.id.as_str()) || whole_missing {
            continue;
        }
        if let Some(old) = g.nodes.iter_mut().find(|o| o.id == n.id) {
            if is_missing(old) {
                old.extra.shift_remove(MISSING_KEY);
                rec.changes.push(Change::Reappeared { node: n.id.clone() });
            }
            continue;
        }
        if !ids.insert(n.id.clone()) {
            continue;
        }
        added.insert(n.id.clone());
        let mut n = n.clone();
        n.extra
            .insert(SOURCE_KEY.into(), Value::from(obs.source.clone()));
        if n.bbox.as_ref().is_some_and(|b| !valid_box(b)) {
            n.bbox = None;
        }
        rec.changes.push(Change::NodeAdded {
            node: n.id.clone(),
            source: obs.source.clone(),
        });
        g.nodes.push(n);
    }
    // A part whose whole is unknown (or itself) becomes an object; a whole
    // that would close a part_of cycle is dropped.
    let all: IndexSet<String> = g.nodes.iter().map(|n| n.id.clone()).collect();
    let parents: IndexMap<String, Option<String>> = g
        .nodes
        .iter()
        .map(|n| (n.id.clone(), n.part_of.clone()))
        .collect();
    for n in &mut g.nodes {
        if !added.contains(&n.id) {
            continue;
        }
        let bad = match &n.part_of {
            None => false,
            Some(w) => !all.contains(w) || closes_cycle(&parents, &n.id),
        };
        if bad {
            n.part_of = None;
            n.kind = NodeKind::Object;
        }
    }
}

fn closes_cycle(parents: &IndexMap<String, Option<String>>, start: &str) -> bool {
    let mut cur = parents.get(start).cloned().flatten();
    let mut steps = 0;
    while let Some(c) = cur {
        if c == start || steps > parents.len() {
            return true;
        }
        steps += 1;
        cur = parents.get(&c).cloned().flatten();
    }
    false
}

fn on_off(v: OnOff) -> String {
    match v {
        OnOff::On => "on".into(),
        OnOff::Off => "off".into(),
    }
}

fn open_closed(v: OpenClosed) -> String {
    match v {
        OpenClosed::Open => "open".into(),
        OpenClosed::Closed => "closed".into(),
    }
}

/// The known fields of a state as `(field, value)` pairs, in field order.
pub fn state_fields(st: &NodeState) -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    if let Some(v) = st.power {
        out.push(("power", on_off(v)));
    }
    if let Some(v) = st.door {
        out.push(("door", open_closed(v)));
    }
    if let Some(v) = st.water {
        out.push(("water", on_off(v)));
    }
    if let Some(v) = &st.setting {
        out.push(("setting", v.clone()));
    }
    if let Some(v) = st.plugged {
        out.push(("plugged", v.to_string()));
    }
    out
}

fn field_value(st: &NodeState, field: &str) -> Option<String> {
    state_fields(st)
        .into_iter()
        .find(|(f, _)| *f == field)
        .map(|(_, v)| v)
}

fn set_field(st: &mut NodeState, from: &NodeState, field: &str) {
    match field {
        "power" => st.power = from.power,
        "door" => st.door = from.door,
        "water" => st.water = from.water,
        "setting" => st.setting.clone_from(&from.setting),
        _ => st.plugged = from.plugged,
    }
}

fn set_states(g: &mut TaskGraph, obs: &Observation, rec: &mut UpdateRecord) {
    for (id, seen) in &obs.states {
        let Some(i) = g.nodes.iter().position(|n| &n.id == id && !is_missing(n)) else {
            continue;
        };
        for (field, to) in state_fields(seen) {
            let node = &mut g.nodes[i];
            let from = field_value(&node.state, field);
            let raw = node.state.extra.shift_remove(field).is_some();
            if raw {
                g.uninterpreted.remove(&format!("nodes[{i}].state.{field}"));
            }
            if from.as_deref() != Some(to.as_str()) || raw {
                set_field(&mut g.nodes[i].state, seen, field);
                rec.changes.push(Change::StateSet {
                    node: id.clone(),
                    field,
                    from,
                    to,
                });
            }
        }
    }
}

/// Adds the seen edges; returns the existing hypotheses they confirm.
fn add_edges(
    g: &mut TaskGraph,
    obs: &Observation,
    rec: &mut UpdateRecord,
) -> Vec<(String, String)> {
    let mut confirms = Vec::new();
    for e in &obs.new_edges {
        if e.functional.is_none()
            || e.object1.id == e.object2.id
            || !present(g, &e.object1.id)
            || !present(g, &e.object2.id)
        {
            continue;
        }
        if let Some(old) = g.edges.iter().find(|o| {
            o.object1.id == e.object1.id
                && o.object2.id == e.object2.id
                && o.functional == e.functional
        }) {
            if old.hypothesis {
                confirms.push((
                    old.relation_id.clone(),
                    format!("the relation was seen ({})", obs.source),
                ));
            }
            continue;
        }
        let mut e = e.clone();
        let mut id = if e.relation_id.trim().is_empty() {
            "obs".to_string()
        } else {
            e.relation_id.clone()
        };
        let base = id.clone();
        let mut k = 2;
        while g.edges.iter().any(|o| o.relation_id == id) {
            id = format!("{base}_{k}");
            k += 1;
        }
        e.relation_id = id;
        e.hypothesis = false;
        e.confidence = Some(1.0);
        for r in [&mut e.object1, &mut e.object2] {
            if let Some(n) = g.node(&r.id) {
                r.label.clone_from(&n.label);
            }
        }
        sanitize_spatial(&mut e);
        e.extra.shift_remove(FAILED_KEY);
        e.extra
            .insert(SOURCE_KEY.into(), Value::from(obs.source.clone()));
        rec.changes.push(Change::EdgeAdded {
            edge: e.relation_id.clone(),
            source: obs.source.clone(),
        });
        g.edges.push(e);
    }
    confirms
}

/// Drops both relations of each contradictory pair a seen edge carries and
/// makes `is_touching` agree with `touching`, so the edge validates.
fn sanitize_spatial(e: &mut Edge) {
    use crate::model::SpatialRelation as S;
    let mut drop = Vec::new();
    for (a, b) in [
        (S::LeftOf, S::RightOf),
        (S::InFrontOf, S::Behind),
        (S::HigherThan, S::LowerThan),
        (S::Close, S::Far),
        (S::Touching, S::Far),
    ] {
        if e.spatial.contains(&a) && e.spatial.contains(&b) {
            drop.extend([a, b]);
        }
    }
    e.spatial.retain(|r| !drop.contains(r));
    e.spatial.sort();
    e.spatial.dedup();
    let touching = e.spatial.contains(&S::Touching);
    if e.is_touching.is_some_and(|t| t != touching) {
        e.is_touching = Some(touching);
    }
}

fn confirm(g: &mut TaskGraph, edge: &str, reason: &str, rec: &mut UpdateRecord) {
    let Some(i) = g
        .edges
        .iter()
        .position(|e| e.relation_id == edge && e.hypothesis)
    else {
        return;
    };
    let e = &mut g.edges[i];
    e.hypothesis = false;
    e.confidence = Some(1.0);
    for k in ["hypothesis", "confidence"] {
        if e.extra.shift_remove(k).is_some() {
            g.uninterpreted.remove(&format!("edges[{i}].{k}"));
        }
    }
    let (target, rel) = (g.edges[i].object2.id.clone(), g.edges[i].functional);
    rec.changes.push(Change::Confirmed {
        edge: edge.to_string(),
        reason: reason.to_string(),
    });
    let dropped = retain_edges(g, |o| {
        if o.hypothesis && o.object2.id == target && o.functional == rel && o.relation_id != edge {
            Err(Change::Pruned {
                edge: o.relation_id.clone(),
                reason: format!("{edge} was confirmed for {target}"),
            })
        } else {
            Ok(())
        }
    });
    rec.changes.extend(dropped);
}

fn judge_hypothesis(g: &mut TaskGraph, a: &Executed, obs: &Observation, rec: &mut UpdateRecord) {
    let Some(edge) = &a.edge else { return };
    let Some(e) = g.edges.iter().find(|e| &e.relation_id == edge) else {
        return;
    };
    let target = e.object2.id.clone();
    let hypothesis = e.hypothesis;
    let verdict = match (a.expected.get(&target), obs.states.get(&target)) {
        (Some(want), Some(seen)) if a.succeeded => {
            let want = state_fields(want);
            let mut seen_all = !want.is_empty();
            let mut contradicted = None;
            for (field, value) in &want {
                match field_value(seen, field) {
                    Some(v) if &v == value => {}
                    Some(v) => {
                        contradicted =
                            Some(format!("{target}.{field} stayed {v}, expected {value}"));
                        seen_all = false;
                    }
                    None => seen_all = false,
                }
            }
            match contradicted {
                Some(why) => Some(Err(why)),
                None if seen_all => Some(Ok(format!(
                    "{} changed {target} as expected ({})",
                    a.skill, obs.source
                ))),
                None => None,
            }
        }
        _ => None,
    };
    match verdict {
        Some(Ok(reason)) if hypothesis => confirm(g, edge, &reason, rec),
        Some(Err(why)) if hypothesis => {
            let edge = edge.clone();
            let dropped = retain_edges(g, |o| {
                if o.relation_id == edge {
                    Err(Change::Pruned {
                        edge: edge.clone(),
                        reason: format!("contradicted: {why}"),
                    })
                } else {
                    Ok(())
                }
            });
            rec.changes.extend(dropped);
        }
        Some(Err(_)) => record_failure(g, edge, a.attempt, rec),
        _ if !a.succeeded => record_failure(g, edge, a.attempt, rec),
        _ => {}
    }
}

fn record_failure(g: &mut TaskGraph, edge: &str, attempt: u32, rec: &mut UpdateRecord) {
    let Some(e) = g.edges.iter_mut().find(|e| e.relation_id == edge) else {
        return;
    };
    let mut list = failed_attempts(e);
    if list.contains(&attempt) {
        return;
    }
    list.push(attempt);
    let n = list.len();
    e.extra.insert(
        FAILED_KEY.into(),
        Value::Array(list.into_iter().map(Value::from).collect()),
    );
    rec.changes.push(Change::AttemptFailed {
        edge: edge.to_string(),
        failures: n,
    });
}

/// Keeps the edges `keep` accepts; returns the changes of the others. The
/// reader's problems recorded under `edges[i]` move with their edges.
fn retain_edges(
    g: &mut TaskGraph,
    mut keep: impl FnMut(&Edge) -> Result<(), Change>,
) -> Vec<Change> {
    let mut out = Vec::new();
    let mut map: Vec<Option<usize>> = Vec::with_capacity(g.edges.len());
    let mut kept = Vec::with_capacity(g.edges.len());
    for e in std::mem::take(&mut g.edges) {
        match keep(&e) {
            Ok(()) => {
                map.push(Some(kept.len()));
                kept.push(e);
            }
            Err(c) => {
                map.push(None);
                out.push(c);
            }
        }
    }
    g.edges = kept;
    if !out.is_empty() && !g.uninterpreted.is_empty() {
        let mut fresh = crate::model::Uninterpreted::default();
        for (path, problems) in g.uninterpreted.iter() {
            match edge_index(path) {
                Some((i, rest)) => {
                    if let Some(Some(j)) = map.get(i) {
                        let problems = problems
                            .iter()
                            .cloned()
                            .map(|mut d| {
                                if let Some((_, r)) = edge_index(&d.path) {
                                    d.path = format!("edges[{j}]{r}");
                                }
                                d
                            })
                            .collect();
                        fresh.insert(format!("edges[{j}]{rest}"), problems);
                    }
                }
                None => fresh.insert(path, problems.to_vec()),
            }
        }
        g.uninterpreted = fresh;
    }
    out
}

/// `edges[12].confidence` → `(12, ".confidence")`.
fn edge_index(path: &str) -> Option<(usize, &str)> {
    let rest = path.strip_prefix("edges[")?;
    let close = rest.find(']')?;
    let i = rest[..close].parse().ok()?;
    Some((i, &rest[close + 1..]))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::json::parse_graph;
    use crate::model::SpatialRelation;
    use crate::validate::{has_errors, validate};

    const KNOBS: &str =
        include_str!("../../examples/graphs/kitchen_t4_light_burner_three_knobs.json");

    fn knobs() -> TaskGraph {
        parse_graph(KNOBS).unwrap()
    }

    fn lit() -> NodeState {
        NodeState {
            power: Some(OnOff::On),
            ..NodeState::default()
        }
    }

    fn unlit() -> NodeState {
        NodeState {
            power: Some(OnOff::Off),
            ..NodeState::default()
        }
    }

    fn rotate(edge: &str, knob: &str, succeeded: bool) -> Executed {
        Executed {
            attempt: 1,
            skill: "rotate".into(),
            nodes: vec![knob.into(), "burner_front_left".into()],
            edge: Some(edge.into()),
            expected: [("burner_front_left".to_string(), lit())]
                .into_iter()
                .collect(),
            succeeded,
        }
    }

    fn seen(id: &str, st: NodeState) -> Observation {
        Observation {
            states: [(id.to_string(), st)].into_iter().collect(),
            source: "step 1".into(),
            ..Observation::default()
        }
    }

    fn ids(g: &TaskGraph) -> Vec<&str> {
        g.edges.iter().map(|e| e.relation_id.as_str()).collect()
    }

    #[test]
    fn a_consistent_observation_confirms_and_prunes_the_group() {
        let (g, rec) = update(
            &knobs(),
            &rotate("e2", "knob2", true),
            &seen("burner_front_left", lit()),
        );
        assert_eq!(ids(&g), ["e2"]);
        let e = &g.edges[0];
        assert!(!e.hypothesis);
        assert_eq!(e.confidence, Some(1.0));
        assert!(
            matches!(&rec.changes[1], Change::Confirmed { edge, .. } if edge == "e2"),
            "{rec:?}"
        );
        let pruned: Vec<_> = rec
            .changes
            .iter()
            .filter_map(|c| match c {
                Change::Pruned { edge, .. } => Some(edge.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(pruned, ["e1", "e3"]);
        assert_eq!(
            g.node("burner_front_left").unwrap().state.power,
            Some(OnOff::On)
        );
        assert!(!has_errors(&validate(&g)));
    }

    #[test]
    fn a_contradicting_observation_removes_only_that_hypothesis() {
        let (g, rec) = update(
            &knobs(),
            &rotate("e1", "knob1", true),
            &seen("burner_front_left", unlit()),
        );
        assert_eq!(ids(&g), ["e2", "e3"]);
        assert!(g.edges.iter().all(|e| e.hypothesis));
        assert!(rec.changes.iter().any(|c| matches!(c, Change::Pruned { edge, reason } if edge == "e1" && reason.contains("stayed off"))));
    }

    #[test]
    fn a_failed_skill_judges_nothing_and_records_the_attempt_once() {
        let a = rotate("e1", "knob1", false);
        let obs = seen("burner_front_left", unlit());
        let (g, rec) = update(&knobs(), &a, &obs);
        assert_eq!(ids(&g), ["e1", "e2", "e3"]);
        assert_eq!(failed_attempts(&g.edges[0]), [1]);
        assert!(rec.changes.contains(&Change::AttemptFailed {
            edge: "e1".into(),
            failures: 1
        }));
        let (g2, rec2) = update(&g, &a, &obs);
        assert_eq!(g2, g);
        assert!(rec2.is_empty(), "{rec2:?}");
        let (g3, _) = update(&g, &Executed { attempt: 2, ..a }, &obs);
        assert_eq!(failed_attempts(&g3.edges[0]), [1, 2]);
    }

    #[test]
    fn a_missing_object_is_marked_with_its_parts_and_its_edges_dropped() {
        let mut g = knobs();
        g.nodes[2].part_of = Some("stove".into());
        let obs = Observation {
            missing: vec!["stove".into()],
            source: "step 2".into(),
            ..Observation::default()
        };
        let (g, rec) = update(&g, &Executed::default(), &obs);
        assert!(
            g.nodes.iter().all(is_missing),
            "every node is the stove or a part of it"
        );
        assert!(g.edges.is_empty());
        assert!(rec.changes.contains(&Change::EdgeDropped {
            edge: "e1".into(),
            missing: "knob1".into()
        }));
        assert!(!has_errors(&validate(&g)));
    }

    #[test]
    fn new_nodes_and_edges_are_added_with_their_source() {
        let mut burner = knobs().nodes[1].clone();
        burner.id = "burner_back_left".into();
        let mut edge = knobs().edges[0].clone();
        edge.object2.id = "burner_back_left".into();
        edge.relation_id = "e1".into();
        edge.hypothesis = true;
        let obs = Observation {
            states: [("burner_back_left".to_string(), lit())]
                .into_iter()
                .collect(),
            new_nodes: vec![burner],
            new_edges: vec![edge],
            source: "step 1".into(),
            ..Observation::default()
        };
        let (g, rec) = update(&knobs(), &rotate("e1", "knob1", true), &obs);
        let n = g.node("burner_back_left").unwrap();
        assert_eq!(n.extra.get(SOURCE_KEY), Some(&Value::from("step 1")));
        assert_eq!(n.state.power, Some(OnOff::On));
        let e = g
            .edges
            .iter()
            .find(|e| e.object2.id == "burner_back_left")
            .unwrap();
        assert_eq!(e.relation_id, "e1_2");
        assert!(!e.hypothesis);
        assert!(
            rec.changes
                .iter()
                .any(|c| matches!(c, Change::EdgeAdded { edge, .. } if edge == "e1_2"))
        );
        // The front-left burner was not seen: e1 is neither confirmed nor removed.
        assert!(
            g.edges
                .iter()
                .any(|e| e.relation_id == "e1" && e.hypothesis)
        );
        assert!(!has_errors(&validate(&g)));
        assert!(rec.structural());
    }

    /// Found by the `load` fuzz target: a seen edge whose spatial relations
    /// contradict each other made the updated graph invalid.
    #[test]
    fn a_seen_edge_with_contradictory_relations_is_cleaned() {
        let mut e = knobs().edges[0].clone();
        e.object2.id = "stove".into();
        e.spatial = vec![
            SpatialRelation::RightOf,
            SpatialRelation::HigherThan,
            SpatialRelation::LowerThan,
            SpatialRelation::Far,
            SpatialRelation::Touching,
        ];
        e.is_touching = Some(true);
        let obs = Observation {
            new_edges: vec![e],
            source: "step 1".into(),
            ..Observation::default()
        };
        let (g, _) = update(&knobs(), &Executed::default(), &obs);
        let added = g.edges.last().unwrap();
        assert_eq!(added.spatial, [SpatialRelation::RightOf]);
        assert_eq!(added.is_touching, Some(false));
        assert!(!has_errors(&validate(&g)), "{:?}", validate(&g));
    }

    #[test]
    fn an_observed_state_replaces_a_raw_field_and_its_problem() {
        let text = KNOBS.replacen(
            r#""state": {"power": "off", "setting": "off"}"#,
            r#""state": {"power": "blinking"}"#,
            1,
        );
        let g = parse_graph(&text).unwrap();
        assert!(!g.uninterpreted.is_empty());
        let (g, rec) = update(
            &g,
            &Executed::default(),
            &seen("burner_front_left", unlit()),
        );
        assert!(g.uninterpreted.is_empty());
        assert!(g.nodes[1].state.extra.is_empty());
        assert_eq!(rec.changes.len(), 1);
        assert!(!rec.structural());
    }

    #[test]
    fn a_state_observation_is_a_state_delta_that_revalidates_like_validate() {
        // The raw power value is a reader's problem that the observed state
        // removes: the incremental validation must drop it too.
        let text = KNOBS.replacen(
            r#""state": {"power": "off", "setting": "off"}"#,
            r#""state": {"power": "blinking"}"#,
            1,
        );
        let g = parse_graph(&text).unwrap();
        let mut revalidator = crate::validate::Revalidator::new();
        let before = revalidator.validate(&g, &crate::Delta::Unknown);
        assert_eq!(before, validate(&g));
        assert!(!before.is_empty());
        let obs = seen("burner_front_left", unlit());
        let (copy, rec) = update(&g, &Executed::default(), &obs);
        let mut g2 = g.clone();
        assert_eq!(update_in_place(&mut g2, &Executed::default(), &obs), rec);
        assert_eq!(g2, copy);
        let delta = rec.delta();
        assert_eq!(
            delta,
            crate::Delta::States(vec!["burner_front_left".into()])
        );
        let after = revalidator.validate(&g2, &delta);
        assert_eq!(after, validate(&g2));
        assert_ne!(after, before);
        // A missing node is no state change.
        let gone = Observation {
            missing: vec!["knob1".into()],
            ..Observation::default()
        };
        let (_, rec) = update(&g2, &Executed::default(), &gone);
        assert_eq!(rec.delta(), crate::Delta::Unknown);
    }

    #[test]
    fn problems_of_kept_edges_follow_them_when_an_earlier_edge_is_removed() {
        let text = KNOBS.replacen(r#""confidence": 0.2"#, r#""confidence": "low""#, 1);
        let g = parse_graph(&text).unwrap();
        assert!(!g.uninterpreted.get("edges[2].confidence").is_empty());
        let (g, _) = update(
            &g,
            &rotate("e1", "knob1", true),
            &seen("burner_front_left", unlit()),
        );
        assert!(g.uninterpreted.get("edges[2].confidence").is_empty());
        assert!(!g.uninterpreted.get("edges[1].confidence").is_empty());
        assert_eq!(
            g.uninterpreted.get("edges[1].confidence")[0].path,
            "edges[1].confidence"
        );
    }
}
