//! Where the robot can stand: nodes linked by `close`, `touching`,
//! `is_touching`, `part_of` or boxes within reach share a place (the
//! connected components of those links); `far` keeps places apart.

use momagraph_graph::geometry::surface_gap;
use momagraph_graph::{BBox, SpatialRelation, TaskGraph};
use rustc_hash::FxHashMap;

/// Boxes whose gap is at most this many metres are within reach of one
/// standing pose.
pub const REACH_M: f64 = 0.5;

/// A union-find over node indices.
#[derive(Debug, Clone)]
struct Dsu {
    parent: Vec<usize>,
}

impl Dsu {
    fn new(n: usize) -> Dsu {
        Dsu {
            parent: (0..n).collect(),
        }
    }
    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }
    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // Keep the smaller index as root: components are named by their
            // first node, independent of union order.
            let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[hi] = lo;
        }
    }
}

/// The place partition of a graph's nodes.
#[derive(Debug, Clone)]
pub struct Partition {
    /// Component id (dense, in order of first node) of each node.
    pub component: Vec<usize>,
    /// Why two nodes share a place: for each component, the edges and
    /// links that merged it ([`Partition::reasons`] in words).
    pub links: Vec<Vec<Link>>,
    /// `far` edges whose two ends ended up in one place (relation ids).
    pub far_conflicts: Vec<String>,
    /// Centre of each component (mean of its members' box centres).
    pub position: Vec<Option<[f64; 3]>>,
}

/// A link that puts two nodes at one place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Link {
    /// Node `.0` is part of node `.1`.
    PartOf(usize, usize),
    /// Edge `.0` (by index) is close or touching.
    Edge(usize),
    /// The boxes of two nodes are within reach.
    Boxes(usize, usize),
}

impl Partition {
    /// Why the nodes of component `c` share a place, in words (only the
    /// places a task has are described, so the words are made on demand).
    pub fn reasons(&self, c: usize, graph: &TaskGraph) -> Vec<String> {
        let id = |i: usize| graph.nodes[i].id.as_str();
        self.links[c]
            .iter()
            .map(|l| match *l {
                Link::PartOf(i, w) => format!("{} is part of {}", id(i), id(w)),
                Link::Edge(e) => {
                    format!("edge {} (close/touching)", graph.edges[e].relation_id)
                }
                Link::Boxes(i, j) => {
                    format!("boxes of {} and {} within {REACH_M} m", id(i), id(j))
                }
            })
            .collect()
    }
}

/// Partitions the nodes of `graph` into places. `index` maps node ids to
/// node indices.
pub fn partition(graph: &TaskGraph, index: &FxHashMap<&str, usize>) -> Partition {
    let n = graph.nodes.len();
    let mut dsu = Dsu::new(n);
    let mut why: Vec<(usize, Link)> = Vec::new();
    for (i, node) in graph.nodes.iter().enumerate() {
        if let Some(w) = node.part_of.as_deref().and_then(|w| index.get(w)) {
            dsu.union(i, *w);
            why.push((i, Link::PartOf(i, *w)));
        }
    }
    let mut far_pairs: Vec<(usize, usize, String)> = Vec::new();
    for (ei, e) in graph.edges.iter().enumerate() {
        let (Some(&a), Some(&b)) = (
            index.get(e.object1.id.as_str()),
            index.get(e.object2.id.as_str()),
        ) else {
            continue;
        };
        let near = e.spatial.contains(&SpatialRelation::Close)
            || e.spatial.contains(&SpatialRelation::Touching)
            || e.is_touching == Some(true);
        if e.spatial.contains(&SpatialRelation::Far) {
            far_pairs.push((a, b, e.relation_id.clone()));
        } else if near {
            dsu.union(a, b);
            why.push((a, Link::Edge(ei)));
        }
    }
    // Boxes within reach; explicit `far` pairs excluded.
    let far_set: rustc_hash::FxHashSet<(usize, usize)> = far_pairs
        .iter()
        .flat_map(|(a, b, _)| [(*a, *b), (*b, *a)])
        .collect();
    for (i, j) in boxes_within_reach(graph) {
        if !far_set.contains(&(i, j)) {
            dsu.union(i, j);
            why.push((i, Link::Boxes(i, j)));
        }
    }
    let mut dense: FxHashMap<usize, usize> = FxHashMap::default();
    let mut component = Vec::with_capacity(n);
    for i in 0..n {
        let r = dsu.find(i);
        let next = dense.len();
        component.push(*dense.entry(r).or_insert(next));
    }
    let k = dense.len();
    let mut links = vec![Vec::new(); k];
    for (i, r) in why {
        links[component[i]].push(r);
    }
    let far_conflicts = far_pairs
        .into_iter()
        .filter(|(a, b, _)| component[*a] == component[*b])
        .map(|(_, _, id)| id)
        .collect();
    let mut sum = vec![([0.0f64; 3], 0usize); k];
    for (i, nd) in graph.nodes.iter().enumerate() {
        if let Some(b) = &nd.bbox {
            let s = &mut sum[component[i]];
            for d in 0..3 {
                s.0[d] += b.center[d];
            }
            s.1 += 1;
        }
    }
    let position = sum
        .into_iter()
        .map(|(s, c)| (c > 0).then(|| s.map(|v| v / c as f64)))
        .collect();
    Partition {
        component,
        links,
        far_conflicts,
        position,
    }
}

/// Side of the cells of the grid that finds boxes within reach, metres.
const CELL_M: f64 = 2.0;

/// Most cells one box may cover before the grid gives way to the sweep.
const MAX_CELLS: i64 = 4096;

/// The pairs of nodes whose boxes are within [`REACH_M`], each once as
/// `(i, j)` with `i` the box that starts first along x (ties: the lower
/// index), in order of `i` then `j` along x.
///
/// Boxes go into the cells of a grid over the floor that their extent,
/// grown by half the reach, covers; two boxes within reach share a cell
/// (the gap along each axis is at most the whole gap), and each pair is
/// checked in the first cell both cover. On a house that is linear in the
/// boxes (a sweep along x alone meets every box of the same column of
/// rooms). A box over more than [`MAX_CELLS`] cells (huge or far-flung
/// coordinates) sends all boxes to the sweep.
fn boxes_within_reach(graph: &TaskGraph) -> Vec<(usize, usize)> {
    let lo = |b: &BBox, d: usize| b.center[d] - b.size[d] / 2.0;
    let hi = |b: &BBox, d: usize| b.center[d] + b.size[d] / 2.0;
    let mut boxed: Vec<(usize, &BBox)> = graph
        .nodes
        .iter()
        .enumerate()
        .filter_map(|(i, nd)| nd.bbox.as_ref().map(|b| (i, b)))
        .collect();
    boxed.sort_by(|x, y| lo(x.1, 0).total_cmp(&lo(y.1, 0)).then(x.0.cmp(&y.0)));
    let cells = |b: &BBox| -> Option<[i64; 4]> {
        let c = |v: f64| (v / CELL_M).floor();
        let r = [
            c(lo(b, 0) - REACH_M / 2.0),
            c(hi(b, 0) + REACH_M / 2.0),
            c(lo(b, 1) - REACH_M / 2.0),
            c(hi(b, 1) + REACH_M / 2.0),
        ];
        if r.iter().any(|v| !v.is_finite() || v.abs() > 1e12) {
            return None;
        }
        let r = r.map(|v| v as i64);
        let n = (r[1] - r[0] + 1).max(0) * (r[3] - r[2] + 1).max(0);
        (n <= MAX_CELLS).then_some(r)
    };
    let ranges: Option<Vec<[i64; 4]>> = boxed.iter().map(|(_, b)| cells(b)).collect();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    match ranges {
        Some(ranges) => {
            let mut grid: FxHashMap<(i64, i64), Vec<usize>> = FxHashMap::default();
            for (k, r) in ranges.iter().enumerate() {
                for x in r[0]..=r[1] {
                    for y in r[2]..=r[3] {
                        grid.entry((x, y)).or_default().push(k);
                    }
                }
            }
            for (&(x, y), members) in &grid {
                for (m, &a) in members.iter().enumerate() {
                    for &b in &members[m + 1..] {
                        let (ra, rb) = (ranges[a], ranges[b]);
                        // Only in the first cell both cover.
                        if (ra[0].max(rb[0]), ra[2].max(rb[2])) != (x, y) {
                            continue;
                        }
                        if surface_gap(boxed[a].1, boxed[b].1) <= REACH_M {
                            pairs.push((a.min(b), a.max(b)));
                        }
                    }
                }
            }
            pairs.sort_unstable();
        }
        None => {
            for (k, &(_, bi)) in boxed.iter().enumerate() {
                for (m, &(_, bj)) in boxed.iter().enumerate().skip(k + 1) {
                    if lo(bj, 0) > hi(bi, 0) + REACH_M {
                        break;
                    }
                    if surface_gap(bi, bj) <= REACH_M {
                        pairs.push((k, m));
                    }
                }
            }
        }
    }
    pairs
        .into_iter()
        .map(|(a, b)| (boxed[a].0, boxed[b].0))
        .collect()
}

/// Travel cost in decimetres between two positions (at least 1), over the
/// floor (x, y); `default_dm` when a position is unknown.
pub fn distance_dm(a: Option<[f64; 3]>, b: Option<[f64; 3]>, default_dm: u32) -> u32 {
    match (a, b) {
        (Some(a), Some(b)) => {
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            ((d * 10.0).ceil() as u32).max(1)
        }
        _ => default_dm,
    }
}

/// Travel cost in decimetres between two places of a task: the floor
/// distance ([`distance_dm`]), except that a trip between two places with
/// known positions costs at most `2 * default_dm` when `detour` (the whole
/// task has a place of unknown position, `default_dm` from everywhere, so
/// that going through it is a way of that length).
///
/// These costs are the shortest-path costs of the direct distances over the
/// whole task's places, so they satisfy the triangle inequality: a direct
/// trip never costs more than a trip through another place. The floor
/// distance does (`ceil` is subadditive and every trip costs at least 1);
/// a trip through an unknown place costs `2 * default_dm`, which bounds
/// every known-to-known trip when `detour`; and a trip from or to an
/// unknown place costs `default_dm`, the least any trip through a third
/// place to or from it can cost. The task focus relies on this
/// (`compile::focus`): dropping the places a plan only passes through
/// never makes it cheaper.
pub fn travel_dm(a: Option<[f64; 3]>, b: Option<[f64; 3]>, default_dm: u32, detour: bool) -> u32 {
    let d = distance_dm(a, b, default_dm);
    if detour && a.is_some() && b.is_some() {
        d.min(default_dm.saturating_mul(2))
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use momagraph_graph::{BBox, Edge, Extra, Node, NodeKind, NodeRef, NodeState};

    fn node(id: &str, x: f64) -> Node {
        Node {
            id: id.into(),
            label: "box".into(),
            kind: NodeKind::Object,
            part_of: None,
            state: NodeState::default(),
            bbox: Some(BBox {
                center: [x, 0.0, 0.5],
                size: [1.0, 1.0, 1.0],
            }),
            extra: Extra::default(),
        }
    }

    fn end(id: &str) -> NodeRef {
        NodeRef {
            id: id.into(),
            label: String::new(),
        }
    }

    fn components(graph: &TaskGraph) -> Vec<usize> {
        let index: FxHashMap<&str, usize> = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id.as_str(), i))
            .collect();
        partition(graph, &index).component
    }

    #[test]
    fn the_grid_finds_the_pairs_within_reach_that_all_pairs_find() {
        // Scattered boxes of mixed sizes; a brute-force check of every pair.
        let mut state = 7u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        let mut g = TaskGraph::default();
        for i in 0..300 {
            let mut n = node(&format!("n{i}"), next() * 30.0);
            let b = n.bbox.as_mut().unwrap();
            b.center[1] = next() * 30.0;
            b.size = [0.1 + next() * 2.5, 0.1 + next() * 2.5, 0.5];
            g.nodes.push(n);
        }
        let mut want = Vec::new();
        for i in 0..g.nodes.len() {
            for j in 0..g.nodes.len() {
                let (a, b) = (
                    g.nodes[i].bbox.as_ref().unwrap(),
                    g.nodes[j].bbox.as_ref().unwrap(),
                );
                if i != j && surface_gap(a, b) <= REACH_M {
                    want.push((i.min(j), i.max(j)));
                }
            }
        }
        want.sort_unstable();
        want.dedup();
        let mut got: Vec<(usize, usize)> = boxes_within_reach(&g)
            .into_iter()
            .map(|(i, j)| (i.min(j), i.max(j)))
            .collect();
        let n_got = got.len();
        got.sort_unstable();
        got.dedup();
        assert_eq!(n_got, got.len(), "each pair once");
        assert!(!want.is_empty());
        assert_eq!(got, want);
    }

    #[test]
    fn travel_costs_satisfy_the_triangle_inequality() {
        let pts: Vec<Option<[f64; 3]>> = vec![
            Some([0.0, 0.0, 0.0]),
            Some([0.04, 0.0, 0.0]),
            Some([3.33, 1.17, 0.0]),
            Some([12.0, -7.5, 1.0]),
            Some([0.05, 0.03, 0.0]),
            None,
        ];
        for detour in [false, true] {
            // Without an unknown place no detour bound applies.
            let pts = if detour { &pts[..] } else { &pts[..5] };
            for a in pts {
                for b in pts {
                    for c in pts {
                        let d = |x, y| travel_dm(x, y, 30, detour);
                        assert!(d(*a, *c) <= d(*a, *b) + d(*b, *c), "{a:?} {b:?} {c:?}");
                    }
                }
            }
        }
        assert_eq!(
            travel_dm(Some([0.0; 3]), Some([12.0, 0.0, 0.0]), 30, true),
            60
        );
        assert_eq!(
            travel_dm(Some([0.0; 3]), Some([12.0, 0.0, 0.0]), 30, false),
            120
        );
    }

    #[test]
    fn boxes_within_reach_share_a_place_unless_far() {
        // Surface gaps: a-b 0.4 m (within reach), b-c 0.6 m (not).
        let mut g = TaskGraph {
            task_instruction: String::new(),
            action_type: None,
            function_type: None,
            nodes: vec![node("a", 0.0), node("b", 1.4), node("c", 3.0)],
            edges: vec![],
            goal: None,
            subgraph_id: None,
            scene_id: None,
            extra: Extra::default(),
            uninterpreted: Default::default(),
        };
        assert_eq!(components(&g), [0, 0, 1]);
        g.edges.push(Edge {
            relation_id: "r1".into(),
            functional: None,
            object1: end("a"),
            object2: end("b"),
            spatial: vec![SpatialRelation::Far],
            is_touching: None,
            confidence: None,
            hypothesis: false,
            extra: Extra::default(),
        });
        assert_eq!(components(&g), [0, 1, 2]);
    }
}
