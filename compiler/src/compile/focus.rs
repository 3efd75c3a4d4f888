//! Task focus: before the schemas, objects, places and facts are built,
//! keep only the functional edges that can matter to the goal, so a task on
//! a whole house compiles to the few rooms the goal is in.
//!
//! # What is kept
//!
//! The *relevant nodes* `R` are the least set that holds
//!
//! 1. every node a goal atom names (after filling added `(filled D)`), and
//!    every node the options ask to keep (what the robot holds, where it
//!    stands: [`super::CompileOptions::keep`]);
//! 2. for every used edge `u` whose target is in `R`: its trigger and the
//!    part the hand touches (the trigger of a lamp's switch, the outlet of a
//!    `power_by` edge, the remote of a TV, the handle of a door);
//! 3. for every device in `R`: the portable and the target of every
//!    `pair_with` edge that ends at the device or at one of its parts (the
//!    pairings its start needs).
//!
//! The focused task uses exactly the used edges whose target is in `R`;
//! the others are listed in the trace's `unused_edges` with the reason.
//! Objects are then chosen as always (the ends of the kept edges and the
//! goal's nodes), so they are `R`; the place partition is computed on the
//! whole graph (a chain of `close` links through a left-out node still
//! joins two places), and only the places that hold a kept object exist.
//! Travel costs between those places are the shortest ways over the
//! *whole* task's place graph (`places::PlaceGraph`, `phases::costs`): a
//! focused task has a `distance` for every pair of its places, the cost of
//! the whole task's cheapest way between them.
//!
//! # Why nothing left out changes the optimal plan
//!
//! Let `T` be the whole task and `F` the focused one. Every fact of `F`
//! is about the robot, a node in `R` or a place of `F`, and for a node
//! `n` in `R` *every* used edge that ends at `n` is kept (rule 2), so the
//! fluents of `n`, its init facts and the static facts of the edges into
//! it are the same in `F` and `T`.
//!
//! *A plan of `F` is a plan of `T` with the same cost.* Each action of `F`
//! other than `navigate` is an action of `T` with the same preconditions,
//! effects and cost (the same edges and places); a navigation of `F`
//! between two places is a cheapest way between them in `T` (one
//! navigation, or one per link of the place graph when `T` drives over
//! links), of the same cost. By induction on the plan, `T`'s state
//! restricted to `F`'s facts equals `F`'s state, so every step is
//! applicable in `T` and the goal (over `R`) holds at the end. Hence
//! `opt(T) <= opt(F)`, and `T` is solvable when `F` is.
//!
//! *A plan `P` of `T` gives a plan of `F` that costs no more, unless it
//! sets a kept portable down outside `F`.* Drop from `P` every step that
//! `F` lacks: steps of left-out edges, and the pick-up, put-down and use
//! of portables outside `R`. A left-out edge's target is outside `R`
//! (rule 2 read backwards), so its steps change only fluents of nodes
//! outside `R`, which no kept precondition and no goal atom reads (a kept
//! start needs only pairings kept by rule 3). The one shared resource is
//! the hand: between the pick-up of a portable `x` outside `R` and its
//! release the hand is not free and holds `x`, so no kept step that needs
//! a free hand or a kept held object happens there; dropping the interval
//! leaves the hand free, which no kept step forbids (preconditions are
//! positive). Every run of consecutive navigations that is left is
//! replaced by one navigation from its first place to its last place
//! (nothing when they are equal); both are places of `F` (the robot
//! starts at `start`, and every kept step of a fixed part or a device in
//! view stands at the place of a node in `R`), and the run costs at least
//! the shortest way between them, which is `F`'s cost of that navigation.
//!
//! That leaves the steps on kept portables at a place `q` outside `F` (a
//! *depot*): `put-down` works at any place, so `P` may carry a kept
//! portable (a remote, a cup to pair) to a `q` that lies on the robot's
//! way, leave it there to free the hand, and fetch it later. `F` has no
//! such `q`, and `tests/focus.rs` builds a house where every way between
//! the goal's objects crosses an unrelated fan: the whole task sets the
//! remote down at the fan, and `F` costs exactly 2 more. Solvability is
//! never affected (set the portable down at the next place of `F` the
//! robot stands at instead, where it stays until fetched).
//!
//! *Certified optimal plans.* The pipeline's optimal search does not
//! search `F` first but its depot relaxation `R` (`compile::depots`): `F`
//! plus copies of the schemas that work on a portable at the robot's
//! place, working on a portable `stashed` at a depot from anywhere. The
//! construction above, with every step at a depot mapped to its copy,
//! turns a plan of `T` into a plan of `R` that costs no more, so
//! `opt(R) <= opt(T) <= opt(F)`. A plan of `R` that needs no depot (or
//! whose depot steps all happen at one place of `F`, where the portable is
//! then set down) is a plan of `F` of cost `opt(R)`: it is optimal for `T`;
//! so is an optimal plan of `F` that costs `opt(R)`. Otherwise the gap may
//! be real (the crossing of `tests/focus.rs`), and the pipeline plans for
//! the whole graph, or, on a graph too big for an optimal search of the
//! whole task, keeps `F`'s plan and reports both bounds. A satisficing
//! search plans for `F` itself: its plans are plans of `T`, and it promises
//! no cost.
//!
//! The compiler still falls back to the whole graph when the focused task
//! fails verification, and the pipeline does when the planner proves the
//! focused task (or its relaxation) unsolvable, so an unsolvable verdict is
//! always the whole graph's.
//!
//! # Re-planning
//!
//! The executor's re-plan compiles the updated belief graph again with
//! the focus seeded by what the robot holds and where it stands
//! (`CompileOptions::keep`, `stand`). It goes through one
//! `compile::cache::Recompiler` for the whole run (by way of the
//! pipeline's `Preparer`), which keeps what depends only on the graph's
//! structure: the node index and categories, the edge classification,
//! this focus's index of the used edges by target (`FocusIndex`, with
//! each use's left-out entry), the place partition, and the whole task's
//! place graph with the shortest ways already searched on it. After an
//! update that only set node states (the graph update's record says so,
//! or the recompiler compares the structure itself) the focus is
//! recomputed from the new goal and seeds by the worklist alone, over the
//! kept index (`focus_on`): the goal may change with the states (a
//! derived goal, an undone side effect), so the focus is not patched but
//! re-run, at the cost of the goal's closure plus one pass that keeps or
//! leaves out each use. Validation likewise checks only the changed nodes'
//! states (`graph::validate::Revalidator`). A structural change (an edge
//! dropped, a node added or missing, a box moved) builds the kept
//! structure again.
//!
//! What a re-plan still pays for the whole graph is what its output holds
//! for the whole graph: the trace's `unused_edges` and `omitted_nodes`
//! (one entry per left-out edge and per node that is no object) and the
//! objects' name table; `benches/loop_house.rs` measures the re-plan
//! against a from-scratch one on the same updates (its numbers are in
//! `benches/README.md`), and `tests/recompile.rs` checks on random updates
//! of generated houses that the re-planned task equals the from-scratch
//! one.

//! # Cost
//!
//! One pass over the used edges to index them by target, then a worklist
//! over `R`: linear in the graph. The focused task grows with the goal's
//! closure, not with the house.

use momagraph_graph::TaskGraph;

use super::goal::GoalPlan;
use super::phases::edges::{Edges, Group};
use super::trace::UnusedEdge;

/// What the task focus left out: the numbers, for the trace, the summary
/// and the pipeline's fallback.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct FocusReport {
    /// Nodes in the graph.
    pub nodes: usize,
    /// Relevant nodes (the goal's functional closure).
    pub relevant: usize,
    /// Used edges of the whole graph.
    pub uses: usize,
    /// Used edges kept.
    pub kept_uses: usize,
    /// Nodes that the whole task has as objects and the focus left out.
    pub left_out_objects: usize,
}

impl FocusReport {
    /// Whether anything was left out (a whole-graph compilation differs).
    pub fn left_out_anything(&self) -> bool {
        self.kept_uses < self.uses || self.left_out_objects > 0
    }

    /// One line for people.
    pub fn line(&self) -> String {
        format!(
            "task focus: {} of {} nodes relevant to the goal; {} of {} used edges kept, {} objects of the whole task left out (edges: unused_edges, nodes: omitted_nodes)",
            self.relevant, self.nodes, self.kept_uses, self.uses, self.left_out_objects
        )
    }
}

/// The focus phase's result.
#[derive(Debug, Clone)]
pub(crate) struct Focused {
    /// The kept edges (in graph order) and the unused ones, the left-out
    /// ones among them with the reason.
    pub edges: Edges,
    /// Whether each node is relevant.
    pub relevant: Vec<bool>,
    /// Whether each node is an object of the whole task (an end of a used
    /// edge or a goal node).
    pub whole_object: Vec<bool>,
    /// The numbers.
    pub report: FocusReport,
}

/// The focus's index of the used edges: which end at each node, and which
/// pairings end at a part of each node; with the ends of the used edges
/// and the reason each use would be left out. It depends only on the
/// graph's structure and the edge classification, so the re-planning cache
/// (`compile::cache`) keeps it between compilations.
#[derive(Debug, Clone)]
pub(crate) struct FocusIndex {
    /// Used edges (by use index) by target.
    into: Vec<Vec<usize>>,
    /// `pair_with` uses by the whole of their target.
    pairs_into_whole: Vec<Vec<usize>>,
    /// Whether each node is an end of a used edge.
    ends: Vec<bool>,
    /// The entry of each use in `unused_edges` when the focus leaves it out.
    left_out: Vec<UnusedEdge>,
}

impl FocusIndex {
    /// One pass over the used edges of `edges`.
    pub fn new(graph: &TaskGraph, index: &super::NodeIndex, edges: &Edges) -> FocusIndex {
        let n = graph.nodes.len();
        let mut into: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut pairs_into_whole: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut ends = vec![false; n];
        let mut left_out = Vec::with_capacity(edges.uses.len());
        for (k, u) in edges.uses.iter().enumerate() {
            into[u.target].push(k);
            ends[u.trigger] = true;
            ends[u.target] = true;
            if u.group == Group::Pair {
                if let Some(&w) = graph.nodes[u.target]
                    .part_of
                    .as_deref()
                    .and_then(|w| index.get(w))
                {
                    pairs_into_whole[w].push(k);
                }
            }
            left_out.push(UnusedEdge {
                edge: graph.edges[u.edge].relation_id.clone(),
                relation: u.rel.as_str().into(),
                reason: format!(
                    "outside the task focus: {} is no goal node, and no trigger, part, power or pairing chain leads from the goal to it",
                    graph.nodes[u.target].id
                ),
            });
        }
        FocusIndex {
            into,
            pairs_into_whole,
            ends,
            left_out,
        }
    }
}

/// Focuses `edges` on what the goal needs, seeded with the goal, the
/// filled drains' water outlets (`fills`) and `keep`.
#[cfg(test)]
pub(crate) fn focus(
    graph: &TaskGraph,
    index: &super::NodeIndex,
    edges: Edges,
    goal: &GoalPlan,
    fills: &[(usize, usize)],
    keep: &[usize],
) -> Focused {
    let ix = FocusIndex::new(graph, index, &edges);
    focus_on(graph, &ix, &edges, goal, fills, keep)
}

/// [`focus`] over the index `ix` of `edges`: a worklist from the seeds
/// over the uses into each relevant node, then one pass that keeps or
/// leaves out each use.
pub(crate) fn focus_on(
    graph: &TaskGraph,
    ix: &FocusIndex,
    edges: &Edges,
    goal: &GoalPlan,
    fills: &[(usize, usize)],
    keep: &[usize],
) -> Focused {
    let n = graph.nodes.len();
    let uses_total = edges.uses.len();
    let mut whole_object = ix.ends.clone();
    let mut relevant = vec![false; n];
    let mut work: Vec<usize> = Vec::new();
    let add = |i: usize, relevant: &mut Vec<bool>, work: &mut Vec<usize>| {
        if !relevant[i] {
            relevant[i] = true;
            work.push(i);
        }
    };
    for a in &goal.atoms {
        for &i in &a.args {
            whole_object[i] = true;
            add(i, &mut relevant, &mut work);
        }
    }
    for &(w, d) in fills {
        add(w, &mut relevant, &mut work);
        add(d, &mut relevant, &mut work);
    }
    for &i in keep {
        add(i, &mut relevant, &mut work);
    }
    let mut kept = vec![false; uses_total];
    let mut relevant_count = 0usize;
    while let Some(i) = work.pop() {
        relevant_count += 1;
        for &k in ix.into[i].iter().chain(&ix.pairs_into_whole[i]) {
            kept[k] = true;
            let u = &edges.uses[k];
            add(u.trigger, &mut relevant, &mut work);
            add(u.target, &mut relevant, &mut work);
            if let Some(t) = u.touched {
                add(t, &mut relevant, &mut work);
            }
        }
    }
    let mut unused = edges.unused.clone();
    let mut kept_uses = Vec::new();
    for (k, u) in edges.uses.iter().enumerate() {
        if kept[k] {
            kept_uses.push(u.clone());
        } else {
            unused.push(ix.left_out[k].clone());
        }
    }
    let left_out_objects = (0..n).filter(|&i| whole_object[i] && !relevant[i]).count();
    let report = FocusReport {
        nodes: n,
        relevant: relevant_count,
        uses: uses_total,
        kept_uses: kept_uses.len(),
        left_out_objects,
    };
    Focused {
        edges: Edges {
            uses: kept_uses,
            unused,
        },
        relevant,
        whole_object,
        report,
    }
}

/// Whether each node is an object of the whole task: an end of a used
/// edge or a goal node.
pub(crate) fn whole_objects(graph: &TaskGraph, edges: &Edges, goal: &GoalPlan) -> Vec<bool> {
    let mut w = vec![false; graph.nodes.len()];
    for u in &edges.uses {
        w[u.trigger] = true;
        w[u.target] = true;
    }
    for a in &goal.atoms {
        for &i in &a.args {
            w[i] = true;
        }
    }
    w
}

/// The reason recorded for a node of the whole task the focus left out.
pub(crate) const LEFT_OUT_NODE: &str = "outside the task focus: not in the goal's functional closure (triggers, parts, power chains, pairings)";

#[cfg(test)]
mod tests {
    use super::super::phases::testing::{self, STRIP};
    use super::super::phases::{Cx, edges};
    use super::*;

    /// The strip graph plus a TV (`lamp2`) with its own switch that the
    /// goal does not name.
    fn two_lamps() -> TaskGraph {
        let mut g = testing::graph(STRIP);
        let extra = testing::graph(
            r#"{"task_instruction": "x",
              "nodes": [{"id": "lamp2", "label": "tv", "state": {"power": "off"}},
                        {"id": "switch2", "label": "switch", "kind": "part", "part_of": "lamp2"}],
              "edges": [{"relation_id": "e9", "functional_relationship": "control",
                         "object1": {"id": "switch2", "label": "switch"}, "object2": {"id": "lamp2", "label": "tv"},
                         "spatial_relations": ["touching"], "is_touching": true}]}"#,
        );
        g.nodes.extend(extra.nodes);
        g.edges.extend(extra.edges);
        g
    }

    #[test]
    fn the_power_chain_of_the_goal_is_kept_and_the_other_lamp_left_out() {
        let g = two_lamps();
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let goal = testing::derived_goal(&cx, &e);
        let f = focus(&g, cx.index, e, &goal, &[], &[]);
        let ids = |v: &[bool]| -> Vec<String> {
            (0..v.len()).filter(|&i| v[i]).map(|i| cx.id(i)).collect()
        };
        // The lamp, its switch, the strip that powers it, the strip's
        // switch and the wall outlet behind the strip.
        assert_eq!(
            ids(&f.relevant),
            ["lamp", "lamp_switch", "strip", "strip_switch", "wall"]
        );
        assert_eq!(f.report.kept_uses, 4);
        assert_eq!(f.report.uses, 5);
        assert_eq!(f.report.left_out_objects, 2);
        assert!(f.report.left_out_anything());
        let left: Vec<&UnusedEdge> = f
            .edges
            .unused
            .iter()
            .filter(|u| u.reason.starts_with("outside the task focus"))
            .collect();
        assert_eq!(left.len(), 1);
        assert_eq!(left[0].edge, "e9");
    }

    #[test]
    fn a_kept_node_pulls_in_its_triggers() {
        let g = two_lamps();
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let goal = testing::derived_goal(&cx, &e);
        let f = focus(&g, cx.index, e, &goal, &[], &[cx.index["lamp2"]]);
        assert_eq!(f.report.kept_uses, 5);
        assert!(!f.report.left_out_anything());
    }
}
