//! Init: the initial state with a trace entry per fact: the robot, where
//! the objects stand, the static facts of the used edges, the pairings
//! starts need, filling, what is in view of a remote, the node states
//! (through `compile::state`), setting levels and pairings already made.

use momagraph_graph::SpatialRelation;
use rustc_hash::{FxHashMap, FxHashSet};

use super::super::state::{self, PowerLinks, StateFact};
use super::super::trace::{FactSource, HypothesisEntry, TraceFact};
use super::edges::{Edges, Group, Use};
use super::fluents::Fluents;
use super::levels::Levels;
use super::objects::Objects;
use super::pairings::StartNeeds;
use super::placement::Placement;
use super::{Cx, atom};
use crate::pddl::{Atom, InitElem};

/// A growing init section with a trace entry per fact; a fact added twice
/// keeps its first entry.
#[derive(Default)]
pub(crate) struct InitBuilder {
    seen: FxHashSet<String>,
    /// The init elements, in the order added.
    pub elems: Vec<InitElem>,
    /// Their trace entries, in the same order.
    pub trace: Vec<TraceFact>,
}

impl InitBuilder {
    /// Adds a fact unless it is there already.
    pub fn add(
        &mut self,
        a: Atom,
        source: FactSource,
        nodes: Vec<String>,
        edges: Vec<String>,
        detail: String,
    ) {
        let text = a.to_string();
        if !self.seen.insert(text.clone()) {
            return;
        }
        self.elems.push(InitElem::Atom(a));
        self.trace.push(TraceFact {
            fact: text,
            source,
            nodes,
            edges,
            detail,
        });
    }
}

/// What the init phase reads.
pub(crate) struct InitInput<'a> {
    /// The used edges.
    pub edges: &'a Edges,
    /// The fluents of the nodes.
    pub fluents: &'a Fluents,
    /// The objects.
    pub objs: &'a Objects,
    /// The places.
    pub placement: &'a Placement,
    /// The pairings starts need.
    pub start_needs: &'a [StartNeeds],
    /// The (water outlet, drain) pairs the goal fills.
    pub fills: &'a [(usize, usize)],
    /// The setting levels.
    pub levels: &'a Levels,
    /// The task has something to grasp.
    pub grasp: bool,
    /// The task has `power_by` edges.
    pub power: bool,
}

/// The init phase's result.
pub(crate) struct Init {
    /// The facts (atoms only; the numeric ones come from the costs phase).
    pub init: InitBuilder,
    /// The hypothesis edges with the fact each became.
    pub hypotheses: Vec<HypothesisEntry>,
}

/// Builds the initial state, in the documented order.
pub(crate) fn init(cx: &Cx<'_>, inp: &InitInput<'_>) -> Init {
    let mut b = InitBuilder::default();
    robot(&mut b, inp.grasp);
    located(cx, inp, &mut b);
    let hypotheses = edge_facts(cx, inp, &mut b);
    needs_paired(cx, inp, &mut b);
    fills(cx, inp, &mut b);
    in_view(cx, inp, &mut b);
    states(cx, inp, &mut b);
    levels(cx, inp, &mut b);
    paired(cx, inp, &mut b);
    Init {
        init: b,
        hypotheses,
    }
}

/// `(at robot start)`, and `(hand-free robot)` when something can be grasped.
fn robot(b: &mut InitBuilder, grasp: bool) {
    b.add(
        atom("at", &["robot", "start"]),
        FactSource::Robot,
        vec![],
        vec![],
        "the robot starts away from every place".into(),
    );
    if grasp {
        b.add(
            atom("hand-free", &["robot"]),
            FactSource::Robot,
            vec![],
            vec![],
            "the robot starts with a free hand".into(),
        );
    }
}

/// `(located X place)` for every object, with why the place's nodes share it.
fn located(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    let part = &inp.placement.part;
    let mut why_of: FxHashMap<usize, String> = FxHashMap::default();
    for i in inp.objs.nodes() {
        if let Some(p) = inp.placement.place_of(i) {
            let c = part.component[i];
            let why = why_of
                .entry(c)
                .or_insert_with(|| {
                    if part.links[c].is_empty() {
                        "its own place (no close or touching link)".to_string()
                    } else {
                        part.reasons(c, cx.graph).join("; ")
                    }
                })
                .clone();
            b.add(
                atom("located", &[&inp.objs.pn(i), &p]),
                FactSource::Place,
                vec![cx.id(i)],
                vec![],
                why,
            );
        }
    }
}

/// The static relation fact of every used edge; returns the hypotheses.
fn edge_facts(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) -> Vec<HypothesisEntry> {
    let pn = |i: usize| inp.objs.pn(i);
    let mut hypotheses = Vec::new();
    for u in &inp.edges.uses {
        let e = &cx.graph.edges[u.edge];
        let a = atom(u.predicate, &[&pn(u.trigger), &pn(u.target)]);
        let mut detail = format!("{} edge {}", u.rel.as_str(), e.relation_id);
        if let Some(n) = &u.note {
            detail.push_str(&format!(" ({n})"));
        }
        if e.hypothesis {
            detail.push_str(&format!(
                ", hypothesis with confidence {}",
                e.confidence.map_or("unknown".into(), |c| c.to_string())
            ));
            hypotheses.push(HypothesisEntry {
                edge: e.relation_id.clone(),
                confidence: e.confidence,
                fact: a.to_string(),
            });
        }
        let mut nodes = vec![cx.id(u.trigger), cx.id(u.target)];
        if let Some(t) = u.touched {
            nodes.push(cx.id(t));
        }
        b.add(
            a,
            FactSource::Edge,
            nodes,
            vec![e.relation_id.clone()],
            detail,
        );
    }
    hypotheses
}

/// `(needs-paired D A B)` for every pairing a started device needs.
fn needs_paired(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    let pn = |i: usize| inp.objs.pn(i);
    for n in inp.start_needs {
        for (d, needs) in &n.devices {
            for &(a, t, e) in needs {
                let edge = &cx.graph.edges[e].relation_id;
                b.add(
                    atom("needs-paired", &[&pn(*d), &pn(a), &pn(t)]),
                    FactSource::Edge,
                    vec![cx.id(*d), cx.id(a), cx.id(t)],
                    vec![edge.clone()],
                    format!(
                        "{} goes with {} (edge {edge}) before {} starts",
                        cx.id(a),
                        cx.id(t),
                        cx.id(*d)
                    ),
                );
            }
        }
    }
}

/// `(fills W D)` for every filling pair.
fn fills(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    for &(w, d) in inp.fills {
        b.add(
            atom("fills", &[&inp.objs.pn(w), &inp.objs.pn(d)]),
            FactSource::Assumption,
            vec![cx.id(w), cx.id(d)],
            vec![],
            format!(
                "filling: the water of {} fills the basin that {} drains (goal: water on, drain closed)",
                cx.id(w),
                cx.id(d)
            ),
        );
    }
}

/// Remotes: the device is in view at its own place, and at the remote's
/// place when the remote is in front of it.
fn in_view(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    let pn = |i: usize| inp.objs.pn(i);
    for u in inp
        .edges
        .uses
        .iter()
        .filter(|u| matches!(u.group, Group::Remote | Group::RemoteKnob))
    {
        let e = &cx.graph.edges[u.edge];
        let (d, r) = (u.target, u.trigger);
        if let Some(p) = inp.placement.place_of(d) {
            b.add(
                atom("in-view", &[&pn(d), &p]),
                FactSource::Place,
                vec![cx.id(d)],
                vec![],
                "a device is in view from its own place".into(),
            );
        }
        if e.spatial.contains(&SpatialRelation::InFrontOf) {
            if let Some(p) = inp.placement.place_of(r) {
                b.add(
                    atom("in-view", &[&pn(d), &p]),
                    FactSource::Edge,
                    vec![cx.id(r), cx.id(d)],
                    vec![e.relation_id.clone()],
                    format!(
                        "{} is in front of {} (edge {}): it works from where it lies",
                        e.object1.id, e.object2.id, e.relation_id
                    ),
                );
            }
        }
    }
}

/// The power links of every node, from the used `power_by` edges.
pub(crate) fn power_links(cx: &Cx<'_>, edges: &Edges, fluents: &Fluents) -> Vec<PowerLinks> {
    let graph = cx.graph;
    // Power uses by the device they end at, in use order.
    let mut power_in: FxHashMap<usize, Vec<&Use>> = FxHashMap::default();
    for u in edges.of(Group::Power) {
        power_in.entry(u.target).or_default().push(u);
    }
    let touching = |d: usize| {
        power_in.get(&d).is_some_and(|v| {
            v.iter()
                .any(|u| graph.edges[u.edge].is_touching == Some(true))
        })
    };
    (0..graph.nodes.len())
        .map(|i| PowerLinks {
            outlet: fluents.outlets.contains(&i),
            edge_touching: touching(i),
            upstream_live: power_in.get(&i).into_iter().flatten().any(|u| {
                let o = u.trigger;
                state::outlet_live(fluents.get(o), &graph.nodes[o].state, touching(o))
            }),
        })
        .collect()
}

/// Adds one node's state facts.
fn add_state_facts(b: &mut InitBuilder, pn: &str, id: &str, facts: Vec<StateFact>) {
    for f in facts {
        b.add(
            f.atom(pn, None),
            f.source,
            vec![id.to_string()],
            vec![],
            f.detail,
        );
    }
}

/// The states of the object nodes, one fact per fluent, then power.
fn states(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    let links = if inp.power {
        power_links(cx, inp.edges, inp.fluents)
    } else {
        Vec::new()
    };
    for i in inp.objs.nodes() {
        let facts = state::node_facts(inp.fluents.get(i), &cx.graph.nodes[i].state, links.get(i));
        add_state_facts(b, &inp.objs.pn(i), &cx.graph.nodes[i].id, facts);
    }
}

/// `(setting X CUR)` and `(level-of X L)` for the current and goal levels.
fn levels(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    let names = &inp.placement.level_names;
    for (&d, levels) in &inp.levels.of {
        let id = cx.id(d);
        let pn = inp.objs.pn(d);
        let cur = state::setting_fact(&cx.graph.nodes[d].state);
        let source = cur.source;
        b.add(
            cur.atom(&pn, Some(&names[&levels[0]])),
            source,
            vec![id.clone()],
            vec![],
            cur.detail,
        );
        for (j, l) in levels.iter().enumerate() {
            b.add(
                atom("level-of", &[&pn, &names[l]]),
                if j == 0 { source } else { FactSource::Goal },
                vec![id.clone()],
                vec![],
                if j == 0 {
                    "its current level".to_string()
                } else {
                    format!("the goal's level {l}: the knob can turn {id} to it")
                },
            );
        }
    }
}

/// `(paired A B)` for every touching `pair_with` edge.
fn paired(cx: &Cx<'_>, inp: &InitInput<'_>, b: &mut InitBuilder) {
    for u in inp.edges.of(Group::Pair) {
        let e = &cx.graph.edges[u.edge];
        if e.is_touching == Some(true) {
            b.add(
                atom("paired", &[&inp.objs.pn(u.trigger), &inp.objs.pn(u.target)]),
                FactSource::Edge,
                vec![cx.id(u.trigger), cx.id(u.target)],
                vec![e.relation_id.clone()],
                "the pair_with edge is touching: already together".into(),
            );
        }
    }
}

#[cfg(test)]
mod tests {

    use super::super::testing::{self, STRIP, TV};
    use super::super::{edges, fluents};
    use super::super::{filling, levels, objects, pairings, placement, schemas};
    use super::*;

    /// Runs the phases up to init on a graph: (fact, source, detail) rows.
    fn init_of(json: &str) -> (Vec<(String, FactSource, String)>, Vec<HypothesisEntry>) {
        let g = testing::graph(json);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let fl = fluents::collect(&e.uses);
        let mut goal = testing::derived_goal(&cx, &e);
        let fills = filling::fills(&mut goal);
        let needs = pairings::start_needs(&g, &e, &goal);
        let lv = levels::levels(&g, &goal);
        let objs = objects::select(&g, &e.uses, &goal);
        let pl = placement::place(&cx, &objs, &lv);
        let sel = schemas::select(&cx, &e, &goal, &lv);
        let out = init(
            &cx,
            &InitInput {
                edges: &e,
                fluents: &fl,
                objs: &objs,
                placement: &pl,
                start_needs: &needs,
                fills: &fills,
                levels: &lv,
                grasp: sel.grasp,
                power: sel.power,
            },
        );
        assert_eq!(out.init.elems.len(), out.init.trace.len());
        let rows = out
            .init
            .trace
            .into_iter()
            .map(|f| (f.fact, f.source, f.detail))
            .collect();
        (rows, out.hypotheses)
    }

    fn facts(rows: &[(String, FactSource, String)]) -> Vec<(&str, FactSource)> {
        rows.iter().map(|(f, s, _)| (f.as_str(), *s)).collect()
    }

    #[test]
    fn a_remote_task_starts_with_robot_places_edge_view_and_state() {
        let (rows, hyps) = init_of(TV);
        assert_eq!(
            facts(&rows),
            [
                ("(at robot start)", FactSource::Robot),
                ("(hand-free robot)", FactSource::Robot),
                ("(located tv near-tv)", FactSource::Place),
                ("(located remote near-remote)", FactSource::Place),
                ("(controls remote tv)", FactSource::Edge),
                ("(in-view tv near-tv)", FactSource::Place),
                ("(in-view tv near-remote)", FactSource::Edge),
                ("(off tv)", FactSource::Assumption),
            ]
        );
        assert_eq!(rows[7].2, "power unknown: assumed off");
        assert!(hyps.is_empty());
    }

    #[test]
    fn a_switched_off_strip_leaves_the_lamp_plugged_but_unpowered() {
        let (rows, _) = init_of(STRIP);
        let states: Vec<(&str, FactSource)> = facts(&rows)
            .into_iter()
            .filter(|(f, _)| {
                ["(on", "(off", "(plugged", "(powered"]
                    .iter()
                    .any(|p| f.starts_with(p))
            })
            .collect();
        assert_eq!(
            states,
            [
                ("(off lamp)", FactSource::NodeState),
                ("(plugged lamp)", FactSource::NodeState),
                ("(off strip)", FactSource::NodeState),
                ("(plugged strip)", FactSource::NodeState),
                ("(powered strip)", FactSource::NodeState),
                ("(powered wall)", FactSource::Assumption),
                ("(on wall)", FactSource::Assumption),
            ]
        );
    }
}
