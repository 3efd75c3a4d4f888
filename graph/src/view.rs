//! A petgraph view of a task scene graph, with the queries later crates need.
//!
//! The view borrows the graph. Its petgraph [`DiGraph`] has one node per
//! graph node (weight: index into `TaskGraph::nodes`) and one edge per graph
//! edge whose two ends exist (weight: index into `TaskGraph::edges`),
//! directed from object1 (the trigger) to object2 (the affected object).
//! Every query answers in document order (node order, edge order), never in
//! petgraph's internal order.

use petgraph::graph::{DiGraph, NodeIndex};
use petgraph::unionfind::UnionFind;
use petgraph::visit::EdgeRef;
use rustc_hash::FxHashMap;

use crate::model::{Edge, FunctionalRelation, Node, SpatialRelation, TaskGraph};

/// A borrowed petgraph view of a [`TaskGraph`].
#[derive(Debug)]
pub struct GraphView<'g> {
    g: &'g TaskGraph,
    graph: DiGraph<usize, usize>,
    index: FxHashMap<&'g str, NodeIndex>,
}

impl<'g> GraphView<'g> {
    /// Builds the view; edges with an unknown end are left out (validation reports them).
    pub fn new(g: &'g TaskGraph) -> Self {
        let mut graph = DiGraph::with_capacity(g.nodes.len(), g.edges.len());
        let mut index = FxHashMap::default();
        for (i, n) in g.nodes.iter().enumerate() {
            let ix = graph.add_node(i);
            index.entry(n.id.as_str()).or_insert(ix);
        }
        for (i, e) in g.edges.iter().enumerate() {
            if let (Some(&a), Some(&b)) = (
                index.get(e.object1.id.as_str()),
                index.get(e.object2.id.as_str()),
            ) {
                graph.add_edge(a, b, i);
            }
        }
        GraphView { g, graph, index }
    }

    /// The underlying petgraph graph (weights are indices into the task graph).
    pub fn graph(&self) -> &DiGraph<usize, usize> {
        &self.graph
    }

    /// The petgraph index of a node id.
    pub fn node_index(&self, id: &str) -> Option<NodeIndex> {
        self.index.get(id).copied()
    }

    fn edges_dir(&self, id: &str, dir: petgraph::Direction) -> Vec<usize> {
        let Some(ix) = self.node_index(id) else {
            return Vec::new();
        };
        let mut out: Vec<usize> = self
            .graph
            .edges_directed(ix, dir)
            .map(|e| *e.weight())
            .collect();
        out.sort_unstable();
        out
    }

    /// The triggers of a node: (trigger node, edge) for every functional edge into it.
    pub fn triggers_of(&self, id: &str) -> Vec<(&'g Node, &'g Edge)> {
        let g = self.g;
        self.edges_dir(id, petgraph::Direction::Incoming)
            .into_iter()
            .map(|i| &g.edges[i])
            .filter(|e| e.functional.is_some())
            .filter_map(|e| self.node(&e.object1.id).map(|n| (n, e)))
            .collect()
    }

    /// What a node triggers: (edge, affected node) for every functional edge out of it.
    pub fn affected_by(&self, id: &str) -> Vec<(&'g Edge, &'g Node)> {
        let g = self.g;
        self.edges_dir(id, petgraph::Direction::Outgoing)
            .into_iter()
            .map(|i| &g.edges[i])
            .filter(|e| e.functional.is_some())
            .filter_map(|e| self.node(&e.object2.id).map(|n| (e, n)))
            .collect()
    }

    /// The parts of a node: the nodes whose `part_of` is its id.
    pub fn parts_of(&self, id: &str) -> Vec<&'g Node> {
        self.g
            .nodes
            .iter()
            .filter(|n| n.part_of.as_deref() == Some(id))
            .collect()
    }

    /// The node with this id (the first, if ids repeat).
    pub fn node(&self, id: &str) -> Option<&'g Node> {
        self.node_index(id).map(|ix| &self.g.nodes[self.graph[ix]])
    }

    /// The whole a part belongs to.
    pub fn whole_of(&self, id: &str) -> Option<&'g Node> {
        self.node(id)?.part_of.as_deref().and_then(|p| self.node(p))
    }

    /// The edges with a functional relation.
    pub fn edges_by_relation(&self, rel: FunctionalRelation) -> Vec<&'g Edge> {
        self.g
            .edges
            .iter()
            .filter(|e| e.functional == Some(rel))
            .collect()
    }

    /// The edges that state a spatial relation.
    pub fn edges_with_spatial(&self, rel: SpatialRelation) -> Vec<&'g Edge> {
        self.g
            .edges
            .iter()
            .filter(|e| e.spatial.contains(&rel))
            .collect()
    }

    /// Weakly connected components over edges and `part_of` links: node ids,
    /// each component in node order, components ordered by their first node.
    pub fn connected_components(&self) -> Vec<Vec<&'g str>> {
        let n = self.g.nodes.len();
        let mut uf = UnionFind::<usize>::new(n);
        for e in self.graph.edge_references() {
            uf.union(self.graph[e.source()], self.graph[e.target()]);
        }
        for (i, node) in self.g.nodes.iter().enumerate() {
            if let Some(w) = node.part_of.as_deref().and_then(|p| self.node_index(p)) {
                uf.union(i, self.graph[w]);
            }
        }
        let mut by_root: indexmap::IndexMap<usize, Vec<&'g str>> = indexmap::IndexMap::new();
        for (i, node) in self.g.nodes.iter().enumerate() {
            by_root
                .entry(uf.find(i))
                .or_default()
                .push(node.id.as_str());
        }
        by_root.into_values().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::json::parse_graph;

    fn sample() -> TaskGraph {
        parse_graph(
            r#"{"task_instruction": "light the burner", "nodes": [
                {"id": "stove", "label": "stove"},
                {"id": "knob1", "label": "knob", "kind": "part", "part_of": "stove"},
                {"id": "knob2", "label": "knob", "kind": "part", "part_of": "stove"},
                {"id": "burner", "label": "burner", "kind": "part", "part_of": "stove"},
                {"id": "lamp", "label": "lamp"}, {"id": "switch", "label": "switch"},
                {"id": "plant", "label": "plant"}],
              "edges": [
                {"functional_relationship": "adjust", "object1": "knob2", "object2": "burner",
                 "hypothesis": true, "confidence": 0.4},
                {"functional_relationship": "control", "object1": "switch", "object2": "lamp"},
                {"functional_relationship": "adjust", "object1": "knob1", "object2": "burner",
                 "hypothesis": true, "confidence": 0.6, "spatial_relations": ["left_of"]},
                {"object1": "knob1", "object2": "knob2", "spatial_relations": ["left_of", "close"]},
                {"functional_relationship": "control", "object1": "ghost", "object2": "lamp"}]}"#,
        )
        .unwrap()
    }

    #[test]
    fn triggers_and_parts() {
        let g = sample();
        let v = GraphView::new(&g);
        let t: Vec<&str> = v
            .triggers_of("burner")
            .iter()
            .map(|(n, _)| n.id.as_str())
            .collect();
        assert_eq!(t, ["knob2", "knob1"]);
        let t: Vec<&str> = v
            .triggers_of("lamp")
            .iter()
            .map(|(n, _)| n.id.as_str())
            .collect();
        assert_eq!(
            t,
            ["switch"],
            "the edge from the unknown 'ghost' is left out"
        );
        let a: Vec<&str> = v
            .affected_by("knob1")
            .iter()
            .map(|(_, n)| n.id.as_str())
            .collect();
        assert_eq!(a, ["burner"], "spatial-only edges are not functional");
        let p: Vec<&str> = v.parts_of("stove").iter().map(|n| n.id.as_str()).collect();
        assert_eq!(p, ["knob1", "knob2", "burner"]);
        assert_eq!(v.whole_of("knob2").map(|n| n.id.as_str()), Some("stove"));
        assert!(v.whole_of("stove").is_none());
        assert_eq!(v.graph().edge_count(), 4);
    }

    #[test]
    fn relations_and_components() {
        let g = sample();
        let v = GraphView::new(&g);
        let adj: Vec<&str> = v
            .edges_by_relation(FunctionalRelation::Adjust)
            .iter()
            .map(|e| e.relation_id.as_str())
            .collect();
        assert_eq!(adj, ["e1", "e3"]);
        assert_eq!(v.edges_with_spatial(SpatialRelation::LeftOf).len(), 2);
        assert!(v.edges_by_relation(FunctionalRelation::PowerBy).is_empty());
        let c = v.connected_components();
        assert_eq!(
            c,
            vec![
                vec!["stove", "knob1", "knob2", "burner"],
                vec!["lamp", "switch"],
                vec!["plant"]
            ]
        );
    }
}
