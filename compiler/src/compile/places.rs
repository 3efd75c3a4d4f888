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
pub fn partition(graph: &TaskGraph, index: &super::NodeIndex) -> Partition {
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
#[cfg(test)]
pub fn travel_dm(a: Option<[f64; 3]>, b: Option<[f64; 3]>, default_dm: u32, detour: bool) -> u32 {
    let d = distance_dm(a, b, default_dm);
    if detour && a.is_some() && b.is_some() {
        d.min(default_dm.saturating_mul(2))
    } else {
        d
    }
}

/// Two places whose centres are at most this many metres apart (over the
/// floor) are linked in the place graph: the robot drives between them
/// directly.
pub const LINK_M: f64 = 8.0;

/// Most links a place with a position makes itself (its nearest within
/// [`LINK_M`]; others may still link to it): a bound on the links of a
/// crowded spot.
pub const MAX_LINKS: usize = 32;

/// The place graph: where the robot can drive directly, with the travel
/// cost of each link in decimetres.
///
/// Places are numbered by the caller. Two places with known centres are
/// linked when their centres are within [`LINK_M`] (each place links at
/// most its [`MAX_LINKS`] nearest), and the link costs the floor distance
/// ([`distance_dm`]). When these links leave the known places in more than
/// one piece, the closest pair of places between a piece and the rest is
/// linked too, until the graph is connected (so every place stays
/// reachable, as with a direct trip between every two places). A place of
/// unknown position is linked to every other place at `default_dm`.
///
/// Travel between two places costs the shortest way over the links
/// ([`PlaceGraph::distances_from`]). That is a metric (the triangle
/// inequality holds for shortest ways), and on a graph whose known places
/// lie within [`LINK_M`] of each other and number at most
/// `MAX_LINKS + 1` it is the direct trip's `travel_dm`: the links are
/// every pair, and a shortest way is a direct link or a detour through a
/// place of unknown position (`2 * default_dm`). Every example graph is
/// such a graph.
///
/// *Size*: a link joins places within [`LINK_M`] and a place makes at
/// most [`MAX_LINKS`] of them, so a house has a few links per place: the
/// graph is linear in the places (plus one link per pair that involves a
/// place of unknown position). Building it is linear too (a grid of
/// [`LINK_M`] cells), except that joining pieces that the radius leaves
/// apart compares every pair of places once per round (rounds halve the
/// pieces).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlaceGraph {
    /// Neighbours of each place with the link's cost, by neighbour.
    adj: Vec<Vec<(usize, u32)>>,
}

impl PlaceGraph {
    /// The place graph over places at `pos` (`None`: unknown position).
    pub fn new(pos: &[Option<[f64; 3]>], default_dm: u32) -> PlaceGraph {
        let n = pos.len();
        let known: Vec<(usize, [f64; 2])> = pos
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, [p[0], p[1]])))
            .collect();
        let floor =
            |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let cell = |p: [f64; 2]| {
            (
                (p[0] / LINK_M).floor() as i64,
                (p[1] / LINK_M).floor() as i64,
            )
        };
        let mut grid: FxHashMap<(i64, i64), Vec<usize>> = FxHashMap::default();
        for (k, &(_, p)) in known.iter().enumerate() {
            grid.entry(cell(p)).or_default().push(k);
        }
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut near: Vec<(f64, usize)> = Vec::new();
        for (k, &(_, p)) in known.iter().enumerate() {
            near.clear();
            let (cx, cy) = cell(p);
            for dx in -1..=1i64 {
                for dy in -1..=1i64 {
                    let key = (cx.saturating_add(dx), cy.saturating_add(dy));
                    for &m in grid.get(&key).into_iter().flatten() {
                        let d = floor(p, known[m].1);
                        if m != k && d <= LINK_M {
                            near.push((d, m));
                        }
                    }
                }
            }
            // Only a crowded spot needs its nearest picked out (duplicates,
            // possible only at the far ends of the coordinates, are dropped
            // with the pairs').
            if near.len() > MAX_LINKS {
                near.select_nth_unstable_by(MAX_LINKS - 1, |a, b| {
                    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
                });
                near.truncate(MAX_LINKS);
            }
            for &(_, m) in &near {
                pairs.push((k.min(m), k.max(m)));
            }
        }
        // Join the pieces: each round links every piece to its closest
        // place outside it.
        let mut dsu = Dsu::new(known.len());
        for &(a, b) in &pairs {
            dsu.union(a, b);
        }
        loop {
            let roots: Vec<usize> = (0..known.len()).map(|k| dsu.find(k)).collect();
            if roots.iter().all(|&r| r == roots[0]) {
                break;
            }
            let mut best: FxHashMap<usize, (f64, usize, usize)> = FxHashMap::default();
            for a in 0..known.len() {
                for b in a + 1..known.len() {
                    if roots[a] == roots[b] {
                        continue;
                    }
                    let d = floor(known[a].1, known[b].1);
                    for r in [roots[a], roots[b]] {
                        let e = best.entry(r).or_insert((f64::INFINITY, a, b));
                        if d < e.0 {
                            *e = (d, a, b);
                        }
                    }
                }
            }
            let mut joins: Vec<(usize, usize)> = best.values().map(|&(_, a, b)| (a, b)).collect();
            joins.sort_unstable();
            for (a, b) in joins {
                dsu.union(a, b);
                pairs.push((a, b));
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut adj: Vec<Vec<(usize, u32)>> = vec![Vec::new(); n];
        for (a, b) in pairs {
            let (i, j) = (known[a].0, known[b].0);
            let d = distance_dm(pos[i], pos[j], default_dm);
            adj[i].push((j, d));
            adj[j].push((i, d));
        }
        for u in (0..n).filter(|&u| pos[u].is_none()) {
            for v in 0..n {
                // Pairs of two unknown places once, from the lower index.
                if v != u && (pos[v].is_some() || v > u) {
                    adj[u].push((v, default_dm));
                    adj[v].push((u, default_dm));
                }
            }
        }
        for a in &mut adj {
            a.sort_unstable();
        }
        PlaceGraph { adj }
    }

    /// Number of places.
    pub fn place_count(&self) -> usize {
        self.adj.len()
    }

    /// The links out of place `p` with their costs, by neighbour.
    pub fn links(&self, p: usize) -> &[(usize, u32)] {
        &self.adj[p]
    }

    /// Number of links, each direction counted.
    #[cfg(test)]
    pub fn link_count(&self) -> usize {
        self.adj.iter().map(Vec::len).sum()
    }

    /// The cost of the shortest way from `s` to every place (Dijkstra over
    /// the links; `u32::MAX` for a place out of reach, which a connected
    /// graph has none of).
    #[cfg(test)]
    pub fn distances_from(&self, s: usize) -> Vec<u32> {
        let all: Vec<usize> = (0..self.adj.len()).collect();
        self.distances_to(s, &all)
    }

    /// The cost of the shortest way from `s` to each place of `targets`,
    /// at their indices of the result (Dijkstra that stops once every
    /// target is settled; other entries are upper bounds or `u32::MAX`).
    pub fn distances_to(&self, s: usize, targets: &[usize]) -> Vec<u32> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        let n = self.adj.len();
        let mut dist = vec![u64::MAX; n];
        let mut want = vec![false; n];
        let mut left = 0usize;
        for &t in targets {
            if t < n && !want[t] {
                want[t] = true;
                left += 1;
            }
        }
        let mut heap = BinaryHeap::new();
        if s < n {
            dist[s] = 0;
            if left > 0 {
                heap.push(Reverse((0u64, s)));
            }
        }
        while let Some(Reverse((d, u))) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            if want[u] {
                want[u] = false;
                left -= 1;
                if left == 0 {
                    break;
                }
            }
            for &(v, c) in &self.adj[u] {
                let nd = d + u64::from(c);
                if nd < dist[v] {
                    dist[v] = nd;
                    heap.push(Reverse((nd, v)));
                }
            }
        }
        dist.into_iter()
            .map(|d| u32::try_from(d).unwrap_or(u32::MAX))
            .collect()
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
        let index: crate::compile::NodeIndex = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id.as_str().into(), i))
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

    /// Deterministic points in `[0, side)^2` (a linear congruential
    /// generator).
    fn points(n: usize, side: f64, seed: u64) -> Vec<Option<[f64; 3]>> {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        (0..n)
            .map(|_| Some([next() * side, next() * side, 0.0]))
            .collect()
    }

    #[test]
    fn on_a_small_area_the_place_graph_gives_the_direct_trip_cost() {
        for seed in 0..20 {
            // Up to MAX_LINKS + 1 places within LINK_M of each other (a
            // 5 m square), the start at the origin, and with seeds >= 10
            // two places of unknown position.
            let mut pos = vec![Some([0.0; 3])];
            pos.extend(points(3 + seed as usize, 5.0, seed));
            if seed >= 10 {
                pos.insert(2, None);
                pos.push(None);
            }
            assert!(pos.len() <= MAX_LINKS + 1);
            let detour = pos.iter().any(Option::is_none);
            let g = PlaceGraph::new(&pos, 30);
            for (a, pa) in pos.iter().enumerate() {
                let d = g.distances_from(a);
                for (b, pb) in pos.iter().enumerate() {
                    let want = if a == b {
                        0
                    } else {
                        travel_dm(*pa, *pb, 30, detour)
                    };
                    assert_eq!(d[b], want, "seed {seed}: {a} -> {b}");
                }
            }
        }
    }

    #[test]
    fn a_long_row_of_places_links_neighbours_only_and_stays_connected() {
        // 60 places 6 m apart along x, then a second row 100 m away: the
        // radius links each place to its two neighbours, and one link
        // joins the rows.
        let mut pos: Vec<Option<[f64; 3]>> =
            (0..60).map(|i| Some([i as f64 * 6.0, 0.0, 0.0])).collect();
        pos.extend((0..5).map(|i| Some([i as f64 * 6.0, 100.0, 0.0])));
        let g = PlaceGraph::new(&pos, 30);
        // 59 + 4 links in the rows, 1 between them, both directions.
        assert_eq!(g.link_count(), 2 * (59 + 4 + 1));
        assert_eq!(g.links(1), [(0, 60), (2, 60)]);
        let d = g.distances_from(0);
        assert_eq!(d[59], 59 * 60);
        assert_eq!(d[60], 1000, "the rows join at their first places");
        assert!(d.iter().all(|&x| x < u32::MAX));
        // Shortest ways satisfy the triangle inequality.
        let d5 = g.distances_from(5);
        for b in 0..pos.len() {
            assert!(d[b] <= d[5] + d5[b]);
        }
    }

    #[test]
    fn a_crowded_spot_links_each_place_to_its_nearest_only() {
        let pos = points(400, 3.0, 11);
        let g = PlaceGraph::new(&pos, 30);
        // Each place makes at most MAX_LINKS links; others' links to it
        // at most double that.
        assert!(g.link_count() <= 2 * MAX_LINKS * pos.len());
        let d = g.distances_from(0);
        assert!(d.iter().all(|&x| x < u32::MAX));
        for (b, pb) in pos.iter().enumerate() {
            assert!(d[b] >= distance_dm(pos[0], *pb, 30) || b == 0);
        }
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
