//! Edge classification: which functional edges the compiler uses, read in
//! which direction, by which family of schemas; the others are reported
//! with the reason.

use momagraph_graph::FunctionalRelation;
use rustc_hash::FxHashMap;

use super::super::trace::UnusedEdge;
use super::Cx;

/// Which family of schemas a used edge feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Group {
    /// A fixed switch: `switch-on`, `switch-off`.
    Switch,
    /// A held remote: `remote-on`, `remote-off`.
    Remote,
    /// A handle: the opening and closing variants.
    Door,
    /// An outlet: `plug-in`.
    Power,
    /// A water outlet: `turn-on-water`, `turn-off-water`.
    Water,
    /// A drain: `close-drain`, `open-drain`.
    Drain,
    /// A start button: `press-start`, `press-stop`.
    Start,
    /// A fixed knob: `rotate-knob`.
    Knob,
    /// A knob on a held remote: `remote-adjust`.
    RemoteKnob,
    /// A burner's knob: `light-burner`, `extinguish-burner`.
    Burner,
    /// A pairing: `place-on`.
    Pair,
}

impl Group {
    /// The template and its schemas for this group; `open` and `close` are
    /// the door variants the action type picked.
    pub fn schemas(
        self,
        open: &'static str,
        close: &'static str,
    ) -> (&'static str, Vec<&'static str>) {
        match self {
            Group::Switch => ("control", vec!["switch-on", "switch-off"]),
            Group::Remote => ("control", vec!["remote-on", "remote-off"]),
            Group::Door => ("open_or_close", vec![open, close]),
            Group::Power => ("power_by", vec!["plug-in"]),
            Group::Water => ("activate", vec!["turn-on-water", "turn-off-water"]),
            Group::Drain => ("activate", vec!["close-drain", "open-drain"]),
            Group::Start => ("activate", vec!["press-start", "press-stop"]),
            Group::Knob => ("adjust", vec!["rotate-knob"]),
            Group::RemoteKnob => ("adjust", vec!["remote-adjust"]),
            Group::Burner => ("adjust", vec!["light-burner", "extinguish-burner"]),
            Group::Pair => ("pair_with", vec!["place-on"]),
        }
    }
}

/// A functional edge the compiler uses.
#[derive(Debug, Clone)]
pub(crate) struct Use {
    /// The edge's index in the graph.
    pub edge: usize,
    /// Its functional relation.
    pub rel: FunctionalRelation,
    /// The node the robot operates (a remote's whole when a part was given).
    pub trigger: usize,
    /// The affected node.
    pub target: usize,
    /// The node the hand touches, when it differs from `trigger`.
    pub touched: Option<usize>,
    /// The schema family.
    pub group: Group,
    /// The static relation predicate (`controls`, `opens`, ...).
    pub predicate: &'static str,
    /// How the edge was read, when not as written.
    pub note: Option<String>,
}

/// The static relation predicate of a functional relation.
pub(crate) fn relation_predicate(rel: FunctionalRelation) -> &'static str {
    match rel {
        FunctionalRelation::OpenOrClose => "opens",
        FunctionalRelation::Adjust => "adjusts",
        FunctionalRelation::Control => "controls",
        FunctionalRelation::Activate => "activates",
        FunctionalRelation::PowerBy => "powers",
        FunctionalRelation::PairWith => "pairs",
    }
}

/// The edges phase's result.
#[derive(Debug, Clone, Default)]
pub(crate) struct Edges {
    /// The used edges, in graph order.
    pub uses: Vec<Use>,
    /// The functional edges no schema uses, with the reason.
    pub unused: Vec<UnusedEdge>,
}

impl Edges {
    /// The uses of one schema family, in graph order.
    pub fn of(&self, group: Group) -> impl Iterator<Item = &Use> {
        self.uses.iter().filter(move |u| u.group == group)
    }
}

/// Classifies the functional edges: lifts a remote's button to the remote,
/// turns `power_by` and `pair_with` edges round when written backwards,
/// rejects a portable trigger where a fixed part is needed, pairings of two
/// fixed nodes and duplicates.
pub(crate) fn classify(cx: &Cx<'_>) -> Edges {
    let graph = cx.graph;
    let mut out = Edges::default();
    let mut seen_keys: FxHashMap<(&'static str, usize, usize), String> = FxHashMap::default();
    for (ei, e) in graph.edges.iter().enumerate() {
        let Some(rel) = e.functional else { continue };
        let mut a = cx.index[e.object1.id.as_str()];
        let mut b = cx.index[e.object2.id.as_str()];
        let mut note = None;
        let mut touched = None;
        let reject = |reason: String| UnusedEdge {
            edge: e.relation_id.clone(),
            relation: rel.as_str().into(),
            reason,
        };
        // A part of a portable object (a remote's button) is operated by
        // holding the whole.
        let lift = |i: usize| -> Option<usize> {
            let w = graph.nodes[i]
                .part_of
                .as_deref()
                .and_then(|w| cx.index.get(w))
                .copied()?;
            (!cx.portable(i) && cx.has_cat(w, "remote")).then_some(w)
        };
        let group = match rel {
            FunctionalRelation::Control | FunctionalRelation::Adjust => {
                if let Some(w) = lift(a) {
                    note = Some(format!(
                        "{} is part of the portable {}: hold it and press {}",
                        graph.nodes[a].id, graph.nodes[w].id, graph.nodes[a].id
                    ));
                    touched = Some(a);
                    a = w;
                }
                match (rel, cx.portable(a)) {
                    (FunctionalRelation::Control, true) => Group::Remote,
                    // A handle that controls a tap runs its water: there is
                    // nothing to switch on.
                    (FunctionalRelation::Control, false) if cx.has_cat(b, "water_outlet") => {
                        note = Some(format!(
                            "{} is a water outlet: {} controls its water (read as activate: turn-on-water, turn-off-water)",
                            graph.nodes[b].id, graph.nodes[a].id
                        ));
                        Group::Water
                    }
                    (FunctionalRelation::Control, false) => Group::Switch,
                    (_, true) => Group::RemoteKnob,
                    (_, false) if cx.has_cat(b, "burner") => Group::Burner,
                    (_, false) => Group::Knob,
                }
            }
            FunctionalRelation::OpenOrClose => Group::Door,
            FunctionalRelation::Activate => {
                if cx.has_cat(b, "water_outlet")
                    && (cx.has_cat(a, "drain") || cx.has_cat(a, "plug"))
                {
                    // "drain stopper button --activate--> sink": what a
                    // stopper or plug works is the basin's drain.
                    note = Some(format!(
                        "{} is a drain's trigger (label {:?}): it closes and opens {}'s drain (read as close-drain, open-drain)",
                        graph.nodes[a].id, graph.nodes[a].label, graph.nodes[b].id
                    ));
                    Group::Drain
                } else if cx.has_cat(b, "water_outlet") {
                    Group::Water
                } else if cx.has_cat(b, "drain") {
                    Group::Drain
                } else {
                    Group::Start
                }
            }
            FunctionalRelation::PowerBy => {
                if !cx.has_cat(a, "outlet") && cx.has_cat(b, "outlet") {
                    std::mem::swap(&mut a, &mut b);
                    note = Some(format!(
                        "{} is the outlet: read as {} powers {}",
                        graph.nodes[a].id, graph.nodes[a].id, graph.nodes[b].id
                    ));
                }
                Group::Power
            }
            FunctionalRelation::PairWith => {
                if !cx.portable(a) && cx.portable(b) {
                    std::mem::swap(&mut a, &mut b);
                    note = Some(format!(
                        "{} is the movable one: read as {} goes on {}",
                        graph.nodes[a].id, graph.nodes[a].id, graph.nodes[b].id
                    ));
                }
                Group::Pair
            }
        };
        let needs_fixed = !matches!(group, Group::Remote | Group::RemoteKnob | Group::Pair);
        if needs_fixed && cx.portable(a) {
            out.unused.push(reject(format!(
                "the trigger {} is portable, and {} needs a fixed part to operate",
                graph.nodes[a].id,
                rel.as_str()
            )));
            continue;
        }
        if group == Group::Pair && !cx.portable(a) {
            out.unused.push(reject(format!(
                "neither {} nor {} can be picked up (no portable category)",
                graph.nodes[a].id, graph.nodes[b].id
            )));
            continue;
        }
        // The water schemas read `activates`, whichever relation chose them.
        let predicate = if group == Group::Water {
            "activates"
        } else {
            relation_predicate(rel)
        };
        if let Some(first) = seen_keys.get(&(predicate, a, b)) {
            out.unused
                .push(reject(format!("duplicate of edge {first}")));
            continue;
        }
        seen_keys.insert((predicate, a, b), e.relation_id.clone());
        out.uses.push(Use {
            edge: ei,
            rel,
            trigger: a,
            target: b,
            touched,
            group,
            predicate,
            note,
        });
    }
    // A basin whose water some trigger runs and whose drain a stopper
    // works would have both as `(activates T basin)`: the planner could
    // press the stopper to run the water, or turn the handle to close the
    // drain. The stopper's edge is left out (the water's stays).
    let runs_water: Vec<usize> = out
        .uses
        .iter()
        .filter(|u| u.group == Group::Water)
        .map(|u| u.target)
        .collect();
    let (keep, clash): (Vec<Use>, Vec<Use>) = std::mem::take(&mut out.uses)
        .into_iter()
        .partition(|u| !(u.group == Group::Drain && runs_water.contains(&u.target)));
    out.uses = keep;
    for u in clash {
        let e = &graph.edges[u.edge];
        out.unused.push(UnusedEdge {
            edge: e.relation_id.clone(),
            relation: u.rel.as_str().into(),
            reason: format!(
                "{} works {}'s drain, but another edge runs {}'s water and both would read as (activates _ {}): the two cannot be told apart on one node; write the drain as its own node",
                graph.nodes[u.trigger].id,
                graph.nodes[u.target].id,
                graph.nodes[u.target].id,
                graph.nodes[u.target].id
            ),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::testing::{self, LAMP, TV};
    use super::*;

    #[test]
    fn a_wall_switch_is_a_switch_and_a_remote_a_remote() {
        let g = testing::graph(LAMP);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = classify(&cx);
        assert_eq!(e.uses.len(), 1);
        let u = &e.uses[0];
        assert_eq!((u.group, u.predicate), (Group::Switch, "controls"));
        assert_eq!(
            (cx.id(u.trigger), cx.id(u.target)),
            ("switch".into(), "lamp".into())
        );
        assert!(u.note.is_none() && u.touched.is_none());

        let g = testing::graph(TV);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        assert_eq!(classify(&cx).uses[0].group, Group::Remote);
    }

    #[test]
    fn a_handle_that_controls_a_tap_runs_its_water() {
        let g = testing::graph(
            r#"{"task_instruction": "Turn on the kitchen tap.",
              "nodes": [{"id": "h", "label": "faucet handle"}, {"id": "f", "label": "faucet"},
                        {"id": "s", "label": "light switch"}, {"id": "l", "label": "lamp"}],
              "edges": [{"relation_id": "e1", "functional_relationship": "control",
                         "object1": {"id": "h", "label": "faucet handle"}, "object2": {"id": "f", "label": "faucet"},
                         "spatial_relations": ["touching"], "is_touching": true},
                        {"relation_id": "e2", "functional_relationship": "control",
                         "object1": {"id": "s", "label": "light switch"}, "object2": {"id": "l", "label": "lamp"},
                         "spatial_relations": ["far"], "is_touching": false}]}"#,
        );
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = classify(&cx);
        let got: Vec<(Group, &str)> = e.uses.iter().map(|u| (u.group, u.predicate)).collect();
        assert_eq!(
            got,
            [(Group::Water, "activates"), (Group::Switch, "controls")]
        );
        assert!(
            e.uses[0]
                .note
                .as_deref()
                .unwrap()
                .contains("f is a water outlet")
        );
        assert!(e.uses[1].note.is_none());
    }

    #[test]
    fn a_stopper_into_a_basin_works_its_drain_unless_the_basin_runs_water_too() {
        let sink = |with_handle: bool| {
            let handle = if with_handle {
                r#",{"relation_id": "w1", "functional_relationship": "activate",
                     "object1": {"id": "h", "label": "handle"}, "object2": {"id": "sink", "label": "sink"},
                     "spatial_relations": ["touching"], "is_touching": true}"#
            } else {
                ""
            };
            testing::graph(&format!(
                r#"{{"task_instruction": "Fill the sink.",
                  "nodes": [{{"id": "sink", "label": "sink"}},
                            {{"id": "h", "label": "handle", "kind": "part", "part_of": "sink"}},
                            {{"id": "b", "label": "drain stopper button", "kind": "part", "part_of": "sink"}}],
                  "edges": [{{"relation_id": "d1", "functional_relationship": "activate",
                             "object1": {{"id": "b", "label": "drain stopper button"}}, "object2": {{"id": "sink", "label": "sink"}},
                             "spatial_relations": ["touching"], "is_touching": true}}{handle}]}}"#
            ))
        };
        let g = sink(false);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = classify(&cx);
        assert_eq!(e.uses.len(), 1);
        assert_eq!(
            (e.uses[0].group, e.uses[0].predicate),
            (Group::Drain, "activates")
        );
        assert!(
            e.uses[0]
                .note
                .as_deref()
                .unwrap()
                .contains("closes and opens sink's drain")
        );
        // With the handle running the sink's water, the stopper's edge would
        // let either trigger do either job: it is left out.
        let g = sink(true);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = classify(&cx);
        let used: Vec<(Group, String)> =
            e.uses.iter().map(|u| (u.group, cx.id(u.trigger))).collect();
        assert_eq!(used, [(Group::Water, "h".to_string())]);
        assert_eq!(e.unused.len(), 1);
        assert_eq!(e.unused[0].edge, "d1");
        assert!(e.unused[0].reason.contains("cannot be told apart"));
    }

    #[test]
    fn backward_power_edges_turn_round_and_duplicates_are_unused() {
        let g = testing::graph(
            r#"{"task_instruction": "Plug in the toaster.",
              "nodes": [{"id": "toaster", "label": "toaster"}, {"id": "outlet", "label": "outlet"},
                        {"id": "remote", "label": "remote"}, {"id": "fridge", "label": "fridge"}],
              "edges": [{"relation_id": "e1", "functional_relationship": "power_by",
                         "object1": {"id": "toaster", "label": "toaster"}, "object2": {"id": "outlet", "label": "outlet"},
                         "spatial_relations": ["close"], "is_touching": false},
                        {"relation_id": "e2", "functional_relationship": "power_by",
                         "object1": {"id": "outlet", "label": "outlet"}, "object2": {"id": "toaster", "label": "toaster"},
                         "spatial_relations": ["close"], "is_touching": false},
                        {"relation_id": "e3", "functional_relationship": "open_or_close",
                         "object1": {"id": "remote", "label": "remote"}, "object2": {"id": "fridge", "label": "fridge"},
                         "spatial_relations": ["far"], "is_touching": false}]}"#,
        );
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = classify(&cx);
        assert_eq!(e.uses.len(), 1);
        let u = &e.uses[0];
        assert_eq!(u.group, Group::Power);
        assert_eq!(
            (cx.id(u.trigger), cx.id(u.target)),
            ("outlet".into(), "toaster".into())
        );
        assert_eq!(
            u.note.as_deref(),
            Some("outlet is the outlet: read as outlet powers toaster")
        );
        let reasons: Vec<(&str, &str)> = e
            .unused
            .iter()
            .map(|u| (u.edge.as_str(), u.reason.as_str()))
            .collect();
        assert_eq!(
            reasons,
            [
                ("e2", "duplicate of edge e1"),
                (
                    "e3",
                    "the trigger remote is portable, and open_or_close needs a fixed part to operate"
                )
            ]
        );
    }
}
