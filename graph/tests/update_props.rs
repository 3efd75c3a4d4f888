//! Property tests of the graph update U(G, a, s): hypotheses only shrink, a
//! confirmed edge survives every observation that sees nothing missing,
//! applying the same observation twice changes nothing, and the update of a
//! valid graph is valid.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use indexmap::IndexMap;
use momagraph_graph::model::*;
use momagraph_graph::update::{Executed, Observation, update};
use momagraph_graph::validate::{has_errors, validate};
use proptest::prelude::*;
use proptest::sample::select;

const RELS: [FunctionalRelation; 3] = [
    FunctionalRelation::Adjust,
    FunctionalRelation::Control,
    FunctionalRelation::OpenOrClose,
];

fn node(i: usize, part_of: Option<usize>) -> Node {
    Node {
        id: format!("n{i}"),
        label: format!("thing{}", i % 3),
        kind: if part_of.is_some() {
            NodeKind::Part
        } else {
            NodeKind::Object
        },
        part_of: part_of.map(|w| format!("n{w}")),
        state: NodeState::default(),
        bbox: None,
        extra: Extra::default(),
    }
}

fn edge(id: String, a: &Node, b: &Node, rel: FunctionalRelation, hyp: Option<u8>) -> Edge {
    Edge {
        relation_id: id,
        functional: Some(rel),
        object1: NodeRef {
            id: a.id.clone(),
            label: a.label.clone(),
        },
        object2: NodeRef {
            id: b.id.clone(),
            label: b.label.clone(),
        },
        spatial: vec![SpatialRelation::Close],
        is_touching: None,
        confidence: hyp.map(|c| f64::from(c) / 10.0),
        hypothesis: hyp.is_some(),
        extra: Extra::default(),
    }
}

fn arb_state() -> impl Strategy<Value = NodeState> {
    (
        prop::option::of(select(vec![OnOff::On, OnOff::Off])),
        prop::option::of(select(vec![OpenClosed::Open, OpenClosed::Closed])),
        prop::option::of(any::<bool>()),
    )
        .prop_map(|(power, door, plugged)| NodeState {
            power,
            door,
            plugged,
            ..NodeState::default()
        })
}

/// A valid graph of 2..7 nodes (some parts of earlier nodes) and edges,
/// some of them hypotheses.
fn arb_graph() -> impl Strategy<Value = TaskGraph> {
    (2usize..7)
        .prop_flat_map(|n| {
            (
                Just(n),
                prop::collection::vec(prop::option::of(0usize..n), n),
                prop::collection::vec(
                    (0usize..n, 0usize..n, 0usize..3, prop::option::of(1u8..4)),
                    0..8,
                ),
                prop::collection::vec(arb_state(), n),
            )
        })
        .prop_map(|(n, parts, es, states)| {
            let mut nodes: Vec<Node> = (0..n)
                .map(|i| node(i, parts[i].filter(|&w| w < i)))
                .collect();
            for (nd, st) in nodes.iter_mut().zip(states) {
                nd.state = st;
            }
            let edges = es
                .into_iter()
                .filter(|(a, b, _, _)| a != b)
                .enumerate()
                .map(|(k, (a, b, r, h))| edge(format!("e{k}"), &nodes[a], &nodes[b], RELS[r], h))
                .collect();
            TaskGraph {
                task_instruction: "do it".into(),
                nodes,
                edges,
                ..TaskGraph::default()
            }
        })
}

/// An action on one of the graph's edges and an observation about its nodes
/// and a few new ones.
fn arb_step(g: &TaskGraph) -> impl Strategy<Value = (Executed, Observation)> + use<> {
    let n = g.nodes.len();
    let edges: Vec<String> = g.edges.iter().map(|e| e.relation_id.clone()).collect();
    let targets: IndexMap<String, String> = g
        .edges
        .iter()
        .map(|e| (e.relation_id.clone(), e.object2.id.clone()))
        .collect();
    (
        prop::option::of(prop::sample::select(if edges.is_empty() {
            vec![String::new()]
        } else {
            edges
        })),
        arb_state(),
        any::<bool>(),
        prop::collection::vec((0..n + 2, arb_state()), 0..4),
        prop::collection::vec(0..n + 1, 0..2),
        prop::collection::vec(
            (
                0..n + 2,
                0..n + 2,
                0usize..3,
                prop::collection::vec(select(SpatialRelation::ALL.to_vec()), 0..4),
                prop::option::of(any::<bool>()),
            ),
            0..3,
        ),
        0u32..3,
    )
        .prop_map(
            move |(edge, want, ok, states, missing, new_edges, attempt)| {
                let edge = edge.filter(|e| !e.is_empty());
                let expected = edge
                    .as_ref()
                    .and_then(|e| targets.get(e))
                    .map(|t| (t.clone(), want))
                    .into_iter()
                    .collect();
                let new_nodes: Vec<Node> = (n..n + 2).map(|i| node(i, Some(0))).collect();
                let all: Vec<Node> = (0..n + 2).map(|i| node(i, None)).collect();
                let obs = Observation {
                    states: states
                        .into_iter()
                        .map(|(i, s)| (format!("n{i}"), s))
                        .collect(),
                    missing: missing.into_iter().map(|i| format!("n{i}")).collect(),
                    new_edges: new_edges
                        .into_iter()
                        .map(|(a, b, r, sp, t)| edge_of(&all, a, b, r, sp, t))
                        .collect(),
                    new_nodes,
                    source: "step".into(),
                };
                let a = Executed {
                    attempt,
                    skill: "press".into(),
                    nodes: Vec::new(),
                    edge,
                    expected,
                    succeeded: ok,
                };
                (a, obs)
            },
        )
}

/// A seen edge, possibly with contradictory spatial relations (the update
/// must not let them into the graph).
fn edge_of(
    all: &[Node],
    a: usize,
    b: usize,
    r: usize,
    spatial: Vec<SpatialRelation>,
    touching: Option<bool>,
) -> Edge {
    let mut e = edge("e0".into(), &all[a], &all[b], RELS[r], Some(2));
    e.spatial = spatial;
    e.is_touching = touching;
    e
}

fn hyps(g: &TaskGraph) -> Vec<String> {
    g.edges
        .iter()
        .filter(|e| e.hypothesis)
        .map(|e| e.relation_id.clone())
        .collect()
}

fn confirmed(g: &TaskGraph) -> Vec<String> {
    g.edges
        .iter()
        .filter(|e| !e.hypothesis)
        .map(|e| e.relation_id.clone())
        .collect()
}

fn graph_and_steps()
-> impl Strategy<Value = (TaskGraph, (Executed, Observation), (Executed, Observation))> {
    arb_graph().prop_flat_map(|g| {
        let s1 = arb_step(&g);
        let s2 = arb_step(&g);
        (Just(g), s1, s2)
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn hypotheses_only_shrink((g, (a, obs), _) in graph_and_steps()) {
        prop_assert!(!has_errors(&validate(&g)), "{:?}", validate(&g));
        let (g1, _) = update(&g, &a, &obs);
        let before = hyps(&g);
        for h in hyps(&g1) {
            prop_assert!(before.contains(&h), "new hypothesis {h}");
        }
    }

    #[test]
    fn the_update_of_a_valid_graph_is_valid((g, (a, obs), (b, obs2)) in graph_and_steps()) {
        let (g1, _) = update(&g, &a, &obs);
        let d = validate(&g1);
        prop_assert!(!has_errors(&d), "{d:?}");
        let (g2, _) = update(&g1, &b, &obs2);
        let d = validate(&g2);
        prop_assert!(!has_errors(&d), "{d:?}");
    }

    #[test]
    fn applying_the_same_observation_twice_changes_nothing((g, (a, obs), _) in graph_and_steps()) {
        let (g1, _) = update(&g, &a, &obs);
        let (g2, rec) = update(&g1, &a, &obs);
        prop_assert_eq!(&g2, &g1);
        prop_assert!(rec.is_empty(), "{:?}", rec);
    }

    #[test]
    fn a_confirmed_edge_survives_later_observations_that_see_nothing_missing(
        (g, (a, obs), (b, mut obs2)) in graph_and_steps()
    ) {
        let (g1, _) = update(&g, &a, &obs);
        obs2.missing.clear();
        let (g2, _) = update(&g1, &b, &obs2);
        let after = confirmed(&g2);
        for c in confirmed(&g1) {
            prop_assert!(after.contains(&c), "{c} removed");
        }
    }
}
