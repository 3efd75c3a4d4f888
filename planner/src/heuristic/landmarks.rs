//! Fact landmarks with orderings, and LAMA's landmark-count heuristic h_LM.
//!
//! **Extraction** back-chains from the goal in the style of Richter, Helmert
//! and Westphal (2008) over the delete relaxation of `RelaxedTask`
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

use indexmap::IndexMap;
use rustc_hash::FxHashMap;

use super::Estimate;
use super::relaxed::RelaxedTask;
use crate::state::{applicable, initial_state, test};
use crate::task::{FactId, OpId, Task};
use momagraph_pddl::Name;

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

/// An ordering between two landmarks (indices into
/// [`LandmarkGraph::landmarks`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LandmarkOrdering {
    /// The landmark ordered first.
    pub from: usize,
    /// The landmark ordered after it.
    pub to: usize,
    /// The kind of ordering.
    pub kind: OrderingKind,
}

/// A landmark: a fact, or a disjunction of facts one of which is true at
/// some point of every plan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Landmark {
    /// The facts, sorted (one for a simple landmark, 2 to 4 for a
    /// disjunctive one).
    pub facts: Vec<FactId>,
    /// Whether it is a (positive) goal fact.
    pub goal: bool,
    /// The operators adding one of its facts (unconditionally or by a
    /// conditional effect), sorted by id.
    pub achievers: Vec<OpId>,
}

impl Landmark {
    /// Whether the landmark holds in a packed state (one of its facts is true).
    #[inline]
    pub fn holds(&self, state: &[u64]) -> bool {
        self.facts.iter().any(|&f| test(state, f))
    }
}

/// Disjunctive landmarks have at most this many facts (as in Fast Downward).
const MAX_DISJUNCTION: usize = 4;

/// Fact landmarks of a task with their orderings and achievers.
#[derive(Debug, Clone, Default)]
pub struct LandmarkGraph {
    /// The landmarks, goals first, then in discovery order.
    pub landmarks: Vec<Landmark>,
    /// The orderings, sorted, at most one per pair (greedy-necessary wins).
    pub orderings: Vec<LandmarkOrdering>,
    /// Whether extraction stopped early at the deadline (the landmarks
    /// found so far are still landmarks).
    pub truncated: bool,
    parents: Vec<Vec<u32>>,
    gn_children: Vec<Vec<u32>>,
}

/// Relaxed reachability from `init`, with the relaxed operators adding an
/// `excluded` fact left out: `reached[f]` for every relaxed fact.
fn reach_without(
    rt: &RelaxedTask,
    init: &[u32],
    excluded: &[bool],
    unsat: &mut [u32],
    reached: &mut [bool],
    stack: &mut Vec<u32>,
) {
    reached.fill(false);
    stack.clear();
    for (i, r) in rt.ops.iter().enumerate() {
        unsat[i] = r.pre.len() as u32;
    }
    let allowed = |r: &super::relaxed::ROp| !r.eff.iter().any(|&e| excluded[e as usize]);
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
        // Disjunctions group facts of one predicate.
        let mut preds: IndexMap<&Name, u32> = IndexMap::new();
        let pred_of: Vec<u32> = task
            .facts
            .iter()
            .map(|f| {
                let n = preds.len() as u32;
                *preds.entry(&f.predicate).or_insert(n)
            })
            .collect();
        let mut lms: Vec<Vec<u32>> = Vec::new();
        let mut goal: Vec<bool> = Vec::new();
        let mut index: FxHashMap<Vec<u32>, u32> = FxHashMap::default();
        let mut simple = vec![false; rt.num_facts];
        let mut add_lm = |lms: &mut Vec<Vec<u32>>, goal: &mut Vec<bool>, f: Vec<u32>, g: bool| {
            if let Some(&i) = index.get(&f) {
                return i as usize;
            }
            let i = lms.len();
            index.insert(f.clone(), i as u32);
            lms.push(f);
            goal.push(g);
            i
        };
        for &f in &task.goal.pos {
            simple[f.index()] = true;
            add_lm(&mut lms, &mut goal, vec![f.0], true);
        }
        let mut unsat = vec![0u32; rt.ops.len()];
        let mut reached = vec![false; rt.num_facts];
        let mut excluded = vec![false; rt.num_facts];
        let mut stack = Vec::new();
        // reach[i]: the relaxed facts reachable without the achievers of
        // landmark i (empty for landmarks true initially).
        let mut reach: Vec<Vec<u64>> = Vec::new();
        let mut orderings: Vec<LandmarkOrdering> = Vec::new();
        let mut truncated = false;
        let mut next = 0;
        while next < lms.len() {
            let i = next;
            next += 1;
            let l = lms[i].clone();
            if l.iter().any(|&f| test(&s0, FactId(f))) {
                reach.push(Vec::new());
                continue;
            }
            if deadline.is_some_and(|d| Instant::now() >= d) {
                truncated = true;
                reach.push(Vec::new());
                continue;
            }
            for &f in &l {
                excluded[f as usize] = true;
            }
            reach_without(rt, &init, &excluded, &mut unsat, &mut reached, &mut stack);
            for &f in &l {
                excluded[f as usize] = false;
            }
            reach.push(pack(&reached));
            // The possible first achievers.
            let mut first: Vec<u32> = l
                .iter()
                .flat_map(|&f| adders[f as usize].iter().copied())
                .filter(|&oi| rt.ops[oi as usize].pre.iter().all(|&p| reached[p as usize]))
                .collect();
            first.sort_unstable();
            first.dedup();
            let Some((&f0, rest)) = first.split_first() else {
                continue;
            };
            let mut shared: Vec<u32> = rt.ops[f0 as usize].pre.clone();
            for &oi in rest {
                let pre = &rt.ops[oi as usize].pre;
                shared.retain(|p| pre.contains(p));
            }
            shared.retain(|&p| (p as usize) < base && !l.contains(&p));
            for &p in &shared {
                simple[p as usize] = true;
                let j = add_lm(&mut lms, &mut goal, vec![p], false);
                orderings.push(LandmarkOrdering {
                    from: j,
                    to: i,
                    kind: OrderingKind::GreedyNecessary,
                });
            }
            // Disjunctive landmarks: for a predicate that every first
            // achiever has a precondition of, one of those facts holds just
            // before the first achievement.
            let mut classes: IndexMap<u32, (usize, Vec<u32>)> = IndexMap::new();
            for &oi in &first {
                let mut seen: Vec<u32> = Vec::new();
                for &p in &rt.ops[oi as usize].pre {
                    if (p as usize) >= base || l.contains(&p) {
                        continue;
                    }
                    let c = pred_of[p as usize];
                    let e = classes.entry(c).or_insert((0, Vec::new()));
                    if !seen.contains(&c) {
                        seen.push(c);
                        e.0 += 1;
                    }
                    if !e.1.contains(&p) {
                        e.1.push(p);
                    }
                }
            }
            for (_, (n, mut facts)) in classes {
                if n < first.len()
                    || facts.len() < 2
                    || facts.len() > MAX_DISJUNCTION
                    || facts
                        .iter()
                        .any(|&f| simple[f as usize] || test(&s0, FactId(f)))
                {
                    continue;
                }
                facts.sort_unstable();
                let j = add_lm(&mut lms, &mut goal, facts, false);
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
            for (j, m) in lms.iter().enumerate() {
                if i != j && m.iter().all(|&f| !bit(r, f as usize)) {
                    orderings.push(LandmarkOrdering {
                        from: i,
                        to: j,
                        kind: OrderingKind::Natural,
                    });
                }
            }
        }
        // Disjunctions implied by a simple landmark found later are dropped.
        let keep: Vec<bool> = lms
            .iter()
            .map(|m| m.len() == 1 || !m.iter().any(|&f| simple[f as usize]))
            .collect();
        let mut new_index = vec![u32::MAX; lms.len()];
        let mut n = 0;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                new_index[i] = n;
                n += 1;
            }
        }
        let mut orderings: Vec<LandmarkOrdering> = orderings
            .into_iter()
            .filter(|o| keep[o.from] && keep[o.to])
            .map(|o| LandmarkOrdering {
                from: new_index[o.from] as usize,
                to: new_index[o.to] as usize,
                kind: o.kind,
            })
            .collect();
        orderings.sort();
        // One ordering per pair; GreedyNecessary sorts before Natural.
        orderings.dedup_by(|b, a| a.from == b.from && a.to == b.to);
        let landmarks: Vec<Landmark> = lms
            .iter()
            .zip(&goal)
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|((m, &g), _)| {
                let mut achievers: Vec<OpId> = m
                    .iter()
                    .flat_map(|&f| adders[f as usize].iter())
                    .map(|&oi| rt.ops[oi as usize].op)
                    .filter(|&o| (o as usize) < rt.num_real_ops)
                    .map(OpId)
                    .collect();
                achievers.sort_unstable();
                achievers.dedup();
                Landmark {
                    facts: m.iter().map(|&f| FactId(f)).collect(),
                    goal: g,
                    achievers,
                }
            })
            .collect();
        let n = landmarks.len();
        let mut parents = vec![Vec::new(); n];
        let mut gn_children = vec![Vec::new(); n];
        for o in &orderings {
            parents[o.to].push(o.from as u32);
            if o.kind == OrderingKind::GreedyNecessary {
                gn_children[o.from].push(o.to as u32);
            }
        }
        LandmarkGraph {
            landmarks,
            orderings,
            truncated,
            parents,
            gn_children,
        }
    }

    /// The number of landmarks.
    pub fn len(&self) -> usize {
        self.landmarks.len()
    }

    /// Whether there are no landmarks (the goal is empty).
    pub fn is_empty(&self) -> bool {
        self.landmarks.is_empty()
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
    preferred: bool,
}

impl LandmarkCount {
    /// Extracts the landmarks of `task` (stopping early at `deadline`).
    pub fn new(task: &Task, deadline: Option<Instant>) -> Self {
        Self::with_graph(LandmarkGraph::new(task, deadline))
    }

    /// The heuristic over a given landmark graph.
    pub fn with_graph(graph: LandmarkGraph) -> Self {
        let words = graph.len().div_ceil(64).max(1);
        LandmarkCount {
            graph,
            words,
            preferred: true,
        }
    }

    /// Whether [`LandmarkCount::evaluate`] computes preferred operators
    /// (on by default; a search that ignores them saves the work).
    pub fn set_preferred(&mut self, on: bool) {
        self.preferred = on;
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
                .landmarks
                .iter()
                .map(|l| (l.achievers.len() + l.facts.len()) * 4)
                .sum::<usize>()
    }

    /// The accepted set of the initial state: the landmarks true in it.
    pub fn initial_accepted(&self, state: &[u64], out: &mut Vec<u64>) {
        out.clear();
        out.resize(self.words, 0);
        for (i, l) in self.graph.landmarks.iter().enumerate() {
            if l.holds(state) {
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
        let lms = &self.graph.landmarks;
        for (i, l) in lms.iter().enumerate() {
            if !bit(parent, i)
                && l.holds(state)
                && self.graph.parents[i]
                    .iter()
                    .all(|&p| bit(parent, p as usize) || lms[p as usize].holds(state))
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
            } else if !g.landmarks[i].holds(state)
                && (g.landmarks[i].goal
                    || g.gn_children[i].iter().any(|&c| !bit(accepted, c as usize)))
            {
                count += 1;
                true
            } else {
                false
            };
            if interesting && self.preferred {
                preferred.extend(
                    g.landmarks[i]
                        .achievers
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
