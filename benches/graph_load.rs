//! Benchmark: load + validate a generated 10,000-node, 50,000-edge task scene
//! graph, against a bare `serde_json::from_slice::<serde_json::Value>` of the
//! same bytes measured in the same run. Prints the ratio (target: <= 3x).
//!
//! Run: `cargo bench --bench graph_load` (add `-- --quick` for fewer rounds).

use std::hint::black_box;
use std::time::{Duration, Instant};

use momagraph::graph::json::{parse_graph_bytes, to_canonical_json};
use momagraph::graph::model::{
    BBox, Edge, Extra, FunctionalRelation, Node, NodeKind, NodeRef, NodeState, OnOff,
    SpatialRelation, TaskGraph,
};
use momagraph::graph::validate::{has_errors, validate};

const NODES: usize = 10_000;
const EDGES: usize = 50_000;

/// A small deterministic generator (64-bit LCG), so every run sees the same graph.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() % 10_000) as f64 / 10_000.0
    }
}

fn generate() -> TaskGraph {
    let mut rng = Lcg(42);
    let labels = [
        "fridge", "handle", "knob", "burner", "tv", "remote", "switch", "lamp",
    ];
    let nodes: Vec<Node> = (0..NODES)
        .map(|i| {
            let part = i % 4 == 1;
            Node {
                id: format!("n{i}"),
                label: labels[i % labels.len()].to_string(),
                kind: if part {
                    NodeKind::Part
                } else {
                    NodeKind::Object
                },
                part_of: part.then(|| format!("n{}", i - 1)),
                state: NodeState {
                    power: (i % 3 == 0).then_some(OnOff::Off),
                    ..NodeState::default()
                },
                bbox: Some(BBox {
                    center: [rng.unit() * 8.0, rng.unit() * 8.0 - 4.0, rng.unit() * 2.5],
                    size: [0.1 + rng.unit(), 0.1 + rng.unit(), 0.1 + rng.unit()],
                }),
                extra: Extra::default(),
            }
        })
        .collect();
    let edges: Vec<Edge> = (0..EDGES)
        .map(|i| {
            let a = rng.below(NODES);
            let b = (a + 1 + rng.below(NODES - 1)) % NODES;
            let spatial = vec![
                SpatialRelation::ALL[rng.below(2)],
                SpatialRelation::ALL[2 + rng.below(2)],
                SpatialRelation::ALL[6 + rng.below(2)],
            ];
            Edge {
                relation_id: format!("e{i}"),
                functional: Some(FunctionalRelation::ALL[rng.below(6)]),
                object1: NodeRef {
                    id: format!("n{a}"),
                    label: nodes[a].label.clone(),
                },
                object2: NodeRef {
                    id: format!("n{b}"),
                    label: nodes[b].label.clone(),
                },
                spatial,
                is_touching: Some(false),
                confidence: None,
                hypothesis: false,
                extra: Extra::default(),
            }
        })
        .collect();
    TaskGraph {
        task_instruction: "benchmark graph".into(),
        action_type: None,
        function_type: None,
        nodes,
        edges,
        goal: None,
        subgraph_id: None,
        scene_id: None,
        extra: Extra::default(),
        uninterpreted: Default::default(),
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let rounds = if quick { 3 } else { 15 };
    let bytes = to_canonical_json(&generate()).into_bytes();
    // Sanity: the generated graph is valid, so validation does its full work.
    match parse_graph_bytes(&bytes) {
        Ok(g) => assert!(
            !has_errors(&validate(&g)),
            "the generated graph must be valid"
        ),
        Err(e) => panic!("the generated graph must parse: {e}"),
    }
    let mut base = Vec::new();
    let mut ours = Vec::new();
    for _ in 0..rounds {
        let t = Instant::now();
        let v: serde_json::Value = serde_json::from_slice(black_box(&bytes)).unwrap_or_default();
        black_box(&v);
        drop(v);
        base.push(t.elapsed());
        let t = Instant::now();
        let g = parse_graph_bytes(black_box(&bytes));
        let d = g.as_ref().map(validate).unwrap_or_default();
        black_box((&g, &d));
        drop((g, d));
        ours.push(t.elapsed());
    }
    let (b, o) = (median(base), median(ours));
    println!(
        "graph_load: {NODES} nodes, {EDGES} edges, {:.1} MiB, {rounds} rounds (median)",
        bytes.len() as f64 / (1024.0 * 1024.0)
    );
    println!(
        "  serde_json::from_slice::<Value>   {:>9.2} ms",
        b.as_secs_f64() * 1e3
    );
    println!(
        "  momagraph load + validate          {:>9.2} ms",
        o.as_secs_f64() * 1e3
    );
    println!(
        "  ratio load+validate / serde_json Value: {:.2}x (target <= 3x)",
        o.as_secs_f64() / b.as_secs_f64()
    );
}
