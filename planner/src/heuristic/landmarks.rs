//! Fact landmarks with orderings, and LAMA's landmark-count heuristic h_LM.
//!
//! **Extraction** back-chains from the goal in the style of Richter, Helmert
//! and Westphal (2008) over the delete relaxation of [`RelaxedTask`]
//! (negative conditions become complement facts, as for h_FF). For a
//! landmark `L` not true initially, the *possible first achievers* are the
//! relaxed operators adding `L` whose preconditions are relaxed-reachable
//! with every operator adding `L` removed: the operator that first makes `L`
//! true in any plan is among them, so the preconditions they share are
//! landmarks too, ordered greedy-necessarily before `L` (true in the state
//! just before `L` first becomes true). Natural orderings come from the same
//! explorations: a landmark `M` unreachable without the achievers of `L` is
//! never first true before `L` is.
//!
//! Soundness: every real plan, read as a sequence of relaxed operators (each
//! operator's unconditional part and its fired conditional effects), is a
//! relaxed plan, so whatever holds of all relaxed plans holds of all plans.
//!
//! **h_LM** (Richter and Westphal 2010) counts the landmarks not yet
//! accepted plus the accepted ones that are required again: false now and
//! either a goal or greedy-necessarily ordered before a landmark not yet
//! accepted. Acceptance is path-dependent: a search keeps one accepted set
//! per state, derived from its parent's ([`LandmarkCount::progress`]). The
//! count is unit-cost and inadmissible; it is 0 exactly in goal states.

use std::time::Instant;

use rustc_hash::FxHashMap;

use super::Estimate;
use super::relaxed::RelaxedTask;
use crate::state::{applicable, initial_state, test};
use crate::task::{FactId, OpId, Task};

/// How one landmark is ordered before another.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OrderingKind {
    /// In every plan, `from` is true in the state just before `to` first
    /// becomes true.
    GreedyNecessary,
    /// In every plan, `from` is true at some point no later than the first
    /// time `to` is true.
    Natural,
}

/// An ordering between two landmarks (indices into [`LandmarkGraph::facts`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LandmarkOrdering {
    /// The landmark ordered first.
    pub from: usize,
    /// The landmark ordered after it.
    pub to: usize,
    /// The kind of ordering.
    pub kind: OrderingKind,
}

/// Fact landmarks of a task with their orderings and achievers.
#[derive(Debug, Clone, Default)]
pub struct LandmarkGraph {
    /// The landmark facts, goals first, in discovery order.
    pub facts: Vec<FactId>,
    /// The orderings, sorted, at most one per pair (greedy-necessary wins).
    pub orderings: Vec<LandmarkOrdering>,
    /// Whether each landmark is a (positive) goal fact.
    pub is_goal: Vec<bool>,
    /// The operators adding each landmark (unconditionally or by a
    /// conditional effect), sorted by id.
    pub achievers: Vec<Vec<OpId>>,
    /// Whether extraction stopped early at the deadline (the landmarks
    /// found so far are still landmarks).
    pub truncated: bool,
    parents: Vec<Vec<u32>>,
    gn_children: Vec<Vec<u32>>,
}

/// Relaxed reachability from `init`, with the relaxed operators adding
/// `excluded` left out: `reached[f]` for every relaxed fact.
fn reach_without(
    rt: &RelaxedTask,
    init: &[u32],
    excluded: Option<u32>,
    unsat: &mut [u32],
    reached: &mut [bool],
    stack: &mut Vec<u32>,
) {
    reached.fill(false);
    stack.clear();
    for (i, r) in rt.ops.iter().enumerate() {
        unsat[i] = r.pre.len() as u32;
    }
    let allowed = |r: &super::relaxed::ROp| excluded.is_none_or(|x| !r.eff.contains(&x));
    for &f in init {
        if !reached[f as usize] {
            reached[f as usize] = true;
            stack.push(f);
        }
    }
    for r in rt.ops.iter().filter(|r| r.pre.is_empty() && allowed(r)) {
        for &e in &r.eff {
            if !reached[e as usize] {
                reached[e as usize] = true;
                stack.push(e);
            }
        }
    }
    while let Some(f) = stack.pop() {
        for &oi in &rt.pre_of[f as usize] {
            let oi = oi as usize;
            unsat[oi] -= 1;
            if unsat[oi] == 0 && allowed(&rt.ops[oi]) {
                for &e in &rt.ops[oi].eff {
                    if !reached[e as usize] {
                        reached[e as usize] = true;
                        stack.push(e);
                    }
                }
            }
        }
    }
}

impl LandmarkGraph {
    /// Extracts the landmarks of `task`; stops early (keeping what it has)
    /// once `deadline` has passed.
    pub fn new(task: &Task, deadline: Option<Instant>) -> Self {
        let rt = RelaxedTask::new(task);
        Self::from_relaxed(task, &rt, deadline)
    }

    pub(crate) fn from_relaxed(task: &Task, rt: &RelaxedTask, deadline: Option<Instant>) -> Self {
        let base = rt.base_facts;
        let s0 = initial_state(task);
        let mut init = Vec::new();
        rt.true_in(&s0, &mut init);
        let mut adders: Vec<Vec<u32>> = vec![Vec::new(); rt.num_facts];
        for (i, r) in rt.ops.iter().enumerate() {
            for &e in &r.eff {
                adders[e as usize].push(i as u32);
            }
        }
        let mut g = LandmarkGraph::default();
        let mut index: FxHashMap<u32, u32> = FxHashMap::default();
        let mut add_lm = |g: &mut LandmarkGraph, f: u32, goal: bool| -> (usize, bool) {
            if let Some(&i) = index.get(&f) {
                return (i as usize, false);
            }
            let i = g.facts.len();
            index.insert(f, i as u32);
            g.facts.push(FactId(f));
            g.is_goal.push(goal);
            (i, true)
        };
        for &f in &task.goal.pos {
            add_lm(&mut g, f.0, true);
        }
        let mut unsat = vec![0u32; rt.ops.len()];
        let mut reached = vec![false; rt.num_facts];
        let mut stack = Vec::new();
        // reach[i]: the relaxed facts reachable without the achievers of
        // landmark i (empty for landmarks true initially).
        let mut reach: Vec<Vec<u64>> = Vec::new();
        let mut orderings: Vec<LandmarkOrdering> = Vec::new();
        let mut next = 0;
        while next < g.facts.len() {
            let i = next;
            next += 1;
            let l = g.facts[i].0;
            if test(&s0, FactId(l)) {
                reach.push(Vec::new());
                continue;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                g.truncated = true;
                reach.push(Vec::new());
                continue;
            }
            reach_without(rt, &init, Some(l), &mut unsat, &mut reached, &mut stack);
            reach.push(pack(&reached));
            let mut shared: Option<Vec<u32>> = None;
            for &oi in &adders[l as usize] {
                let r = &rt.ops[oi as usize];
                if !r.pre.iter().all(|&p| reached[p as usize]) {
                    continue;
                }
                shared = Some(match shared {
                    None => r.pre.clone(),
                    Some(s) => s.into_iter().filter(|p| r.pre.contains(p)).collect(),
                });
            }
            for p in shared.unwrap_or_default() {
                if (p as usize) >= base || p == l {
                    continue;
                }
                let (j, _) = add_lm(&mut g, p, false);
                orderings.push(LandmarkOrdering {
                    from: j,
                    to: i,
                    kind: OrderingKind::GreedyNecessary,
                });
            }
        }
        // Natural orderings: m unreachable without the achievers of l.
        for (i, r) in reach.iter().enumerate() {
            if r.is_empty() {
                continue;
            }
            for (j, &m) in g.facts.iter().enumerate() {
                if i != j && r[m.index() >> 6] >> (m.index() & 63) & 1 == 0 {
                    orderings.push(LandmarkOrdering {
                        from: i,
                        to: j,
                        kind: OrderingKind::Natural,
                    });
                }
            }
        }
        orderings.sort();
        // One ordering per pair; GreedyNecessary sorts before Natural.
        orderings.dedup_by(|b, a| a.from == b.from && a.to == b.to);
        let n = g.facts.len();
        g.parents = vec![Vec::new(); n];
        g.gn_children = vec![Vec::new(); n];
        for o in &orderings {
            g.parents[o.to].push(o.from as u32);
            if o.kind == OrderingKind::GreedyNecessary {
                g.gn_children[o.from].push(o.to as u32);
            }
        }
        g.orderings = orderings;
        g.achievers = g
            .facts
            .iter()
            .map(|f| {
                let mut v: Vec<OpId> = adders[f.index()]
                    .iter()
                    .map(|&oi| OpId(rt.ops[oi as usize].op))
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        g
    }

    /// The number of landmarks.
    pub fn len(&self) -> usize {
        self.facts.len()
    }

    /// Whether there are no landmarks (the goal is empty).
    pub fn is_empty(&self) -> bool {
        self.facts.is_empty()
    }
}

fn pack(bits: &[bool]) -> Vec<u64> {
    let mut v = vec![0u64; bits.len().div_ceil(64).max(1)];
    for (i, _) in bits.iter().enumerate().filter(|(_, b)| **b) {
        v[i >> 6] |= 1 << (i & 63);
    }
    v
}

#[inline]
fn bit(set: &[u64], i: usize) -> bool {
    set[i >> 6] >> (i & 63) & 1 == 1
}

#[inline]
fn set_bit(set: &mut [u64], i: usize) {
    set[i >> 6] |= 1 << (i & 63);
}

/// LAMA's landmark-count heuristic over a [`LandmarkGraph`], with
/// path-dependent acceptance kept by the search (one accepted set of
/// [`LandmarkCount::words`] words per state).
#[derive(Debug, Clone)]
pub struct LandmarkCount {
    graph: LandmarkGraph,
    words: usize,
}

impl LandmarkCount {
    /// Extracts the landmarks of `task` (stopping early at `deadline`).
    pub fn new(task: &Task, deadline: Option<Instant>) -> Self {
        Self::with_graph(LandmarkGraph::new(task, deadline))
    }

    /// The heuristic over a given landmark graph.
    pub fn with_graph(graph: LandmarkGraph) -> Self {
        let words = graph.len().div_ceil(64).max(1);
        LandmarkCount { graph, words }
    }

    /// The landmark graph.
    pub fn graph(&self) -> &LandmarkGraph {
        &self.graph
    }

    /// The words of one accepted set.
    pub fn words(&self) -> usize {
        self.words
    }

    /// Approximate bytes of the landmark graph.
    pub fn bytes(&self) -> usize {
        self.graph.len() * 48
            + self.graph.orderings.len() * 32
            + self
                .graph
                .achievers
                .iter()
                .map(|a| a.len() * 4)
                .sum::<usize>()
    }

    /// The accepted set of the initial state: the landmarks true in it.
    pub fn initial_accepted(&self, state: &[u64], out: &mut Vec<u64>) {
        out.clear();
        out.resize(self.words, 0);
        for (i, &f) in self.graph.facts.iter().enumerate() {
            if test(state, f) {
                set_bit(out, i);
            }
        }
    }

    /// The accepted set of `state` reached from a state with accepted set
    /// `parent`: the parent's, plus every landmark true in `state` whose
    /// ordered predecessors are all accepted by the parent or true now.
    pub fn progress(&self, parent: &[u64], state: &[u64], out: &mut Vec<u64>) {
        out.clear();
        out.extend_from_slice(parent);
        for (i, &f) in self.graph.facts.iter().enumerate() {
            if !bit(parent, i)
                && test(state, f)
                && self.graph.parents[i]
                    .iter()
                    .all(|&p| bit(parent, p as usize) || test(state, self.graph.facts[p as usize]))
            {
                set_bit(out, i);
            }
        }
    }

    /// h_LM of `state` with accepted set `accepted`; `preferred` gets the
    /// applicable achievers of the landmarks to reach next (not accepted
    /// with all predecessors accepted, or required again).
    pub fn evaluate(
        &self,
        task: &Task,
        accepted: &[u64],
        state: &[u64],
        preferred: &mut Vec<OpId>,
    ) -> Estimate {
        preferred.clear();
        if task.goal.holds(|f| test(state, f)) {
            return Estimate::Value(0.0);
        }
        let g = &self.graph;
        let mut count = 0usize;
        for i in 0..g.len() {
            let interesting = if !bit(accepted, i) {
                count += 1;
                g.parents[i].iter().all(|&p| bit(accepted, p as usize))
            } else if !test(state, g.facts[i])
                && (g.is_goal[i] || g.gn_children[i].iter().any(|&c| !bit(accepted, c as usize)))
            {
                count += 1;
                true
            } else {
                false
            };
            if interesting {
                preferred.extend(
                    g.achievers[i]
                        .iter()
                        .copied()
                        .filter(|&o| applicable(task.op(o), state)),
                );
            }
        }
        preferred.sort_unstable();
        preferred.dedup();
        // A non-goal state whose only unmet goal is a negative literal.
        Estimate::Value(count.max(1) as f64)
    }
}
