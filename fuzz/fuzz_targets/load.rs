//! Fuzz target: arbitrary bytes never panic graph or world loading: the
//! graph reader, the validator, the canonical writer, the world reader
//! (`sim` keys), the check of a world against a belief graph, and one graph
//! update with the bytes read as the observation's seen graph.

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use momagraph_graph::json::{parse_graph, parse_graph_bytes, to_canonical_json};
use momagraph_graph::update::{Executed, Observation, update};
use momagraph_graph::validate::validate;
use momagraph_graph::TaskGraph;
use momagraph_skills::World;

const BELIEF: &str = include_str!("../../examples/worlds/beliefs/kitchen_t4_light_burner_four_knobs.json");

fn belief() -> &'static TaskGraph {
    static B: OnceLock<TaskGraph> = OnceLock::new();
    B.get_or_init(|| match parse_graph(BELIEF) {
        Ok(g) => g,
        Err(e) => panic!("the built-in belief does not parse: {e}"),
    })
}

fuzz_target!(|data: &[u8]| {
    if let Ok(g) = parse_graph_bytes(data) {
        let _ = validate(&g);
        let _ = to_canonical_json(&g);
        // The bytes as what the robot saw: every node and edge, every state.
        let obs = Observation {
            states: g.nodes.iter().map(|n| (n.id.clone(), n.state.clone())).collect(),
            missing: g.nodes.iter().filter(|n| n.label.len() % 3 == 0).map(|n| n.id.clone()).collect(),
            new_nodes: g.nodes.clone(),
            new_edges: g.edges.clone(),
            source: "fuzz".into(),
        };
        let a = Executed { edge: g.edges.first().map(|e| e.relation_id.clone()), succeeded: true, ..Executed::default() };
        let (after, _) = update(belief(), &a, &obs);
        let d = validate(&after);
        assert!(!momagraph_graph::has_errors(&d), "update made an invalid graph: {d:?}");
    }
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(w) = World::parse(text, "fuzz.json") {
            let _ = w.check_against(belief());
        }
    }
});
