//! LAMA-first-style lazy greedy best-first search with several heuristics:
//! h_FF (unit costs) and the landmark count h_LM (unit costs) each order a regular queue and a queue
//! of successors by preferred operators (h_FF's helpful actions, plus
//! h_LM's preferred operators when asked for); the search takes from the queues in turn (the one
//! taken from least often first) and boosts the preferred queues whenever
//! either heuristic reaches a new best value. Successors are evaluated when
//! taken out (lazy); landmark acceptance is kept per state, derived from the
//! parent's when the state is first reached.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{Budget, Key, LimitKind, SearchResult, SearchStats, Space};
use crate::heuristic::{Estimate, Heuristic, LandmarkCount, RelaxedHeuristic, RelaxedKind};
use crate::state::{StateId, apply};
use crate::task::{OpId, Task};

type Entry = Reverse<(Key, u64, u32, u32)>;

/// How much the preferred queues are boosted on progress (as in Fast Downward).
const BOOST: i64 = 1000;

/// Which heuristics the alternating search uses (at least one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AlternationParams {
    /// h_FF (with helpful actions).
    pub ff: bool,
    /// The landmark count h_LM (with its preferred operators).
    pub landmarks: bool,
    /// Whether preferred operators feed the boosted preferred queues.
    pub preferred: bool,
    /// Whether h_LM's preferred operators (applicable achievers of the
    /// landmarks to reach next) join h_FF's helpful actions. Fast
    /// Downward's lama-first leaves them out, and so does `lazy-ff-lm`:
    /// on childsnack they send trays to the tables before any sandwich is
    /// on them (387k expansions without a plan in 30 s, against 215 with
    /// h_FF's helpful actions alone).
    pub landmark_preferred: bool,
}

impl AlternationParams {
    /// `lazy-ff-lm`: h_FF and h_LM queues, h_FF's helpful actions preferred.
    pub const FF_LANDMARKS: AlternationParams = AlternationParams {
        ff: true,
        landmarks: true,
        preferred: true,
        landmark_preferred: false,
    };
    /// `lazy-lm`: h_LM queues only, its own preferred operators and h_FF's.
    pub const LANDMARKS: AlternationParams = AlternationParams {
        ff: false,
        landmarks: true,
        preferred: true,
        landmark_preferred: true,
    };
}

/// Queue indices: h_FF regular, h_FF preferred, h_LM regular, h_LM preferred.
const FF: usize = 0;
const FF_PREF: usize = 1;
const LM: usize = 2;
const LM_PREF: usize = 3;

/// Lazy greedy search alternating between h_FF and h_LM queues. It stops
/// with [`LimitKind::Evaluations`] once it has made as many evaluations as
/// the budget allows.
pub fn alternation_search(
    task: &Task,
    p: AlternationParams,
    budget: &Budget,
) -> (SearchResult, SearchStats) {
    let lm = p
        .landmarks
        .then(|| LandmarkCount::new(task, budget.deadline));
    let mut s = Alternation::new(task, p, lm, budget);
    let r = s.run(budget.evaluations, 0);
    (
        r.unwrap_or(SearchResult::Limit(LimitKind::Evaluations)),
        s.sp.stats,
    )
}

/// Evaluations the first member of [`portfolio_search`] (`lazy-ff-lm` in
/// the registry) gets before the second first runs; each later turn
/// doubles the slice. Every IPC-subset problem `lazy-ff-lm` solves within
/// 60 s takes at most 27k evaluations (depot p05); most take a few
/// thousand.
pub const PORTFOLIO_FIRST_SLICE: u64 = 32_000;

/// Alternating searches (`members`, in the registry `lazy-ff-lm` and
/// `lazy-lm`: landmark queues with h_LM's preferred operators) as
/// independent searches run in turns, each resumed where it stopped: the
/// first for `first_slice` evaluations ([`PORTFOLIO_FIRST_SLICE`] in the
/// registry), then the next for as many, and so on; then each again for
/// twice the last slice. Each member is set up when its first turn comes
/// and shares one landmark graph with the others. The first plan found
/// wins; any search exhausting its queues proves the task unsolvable. Slices count
/// evaluations, not time, so the result is deterministic. Neither of the
/// registry's members dominates: on depot `lazy-lm` needs 3-10x fewer
/// evaluations (p06: 9k, where `lazy-ff-lm` finds nothing in 120 s), on
/// barman, assembly and childsnack it fails where `lazy-ff-lm` needs a few
/// hundred to 21k. The budget's evaluation limit is checked between turns;
/// an empty portfolio stops at once with [`LimitKind::Evaluations`].
pub fn portfolio_search(
    task: &Task,
    members: &[AlternationParams],
    first_slice: u64,
    budget: &Budget,
) -> (SearchResult, SearchStats) {
    if members.is_empty() {
        return (
            SearchResult::Limit(LimitKind::Evaluations),
            SearchStats::default(),
        );
    }
    let graph = members
        .iter()
        .any(|m| m.landmarks)
        .then(|| LandmarkCount::new(task, budget.deadline));
    let mut runs: Vec<Alternation<'_>> = Vec::with_capacity(members.len());
    let mut budgets = vec![0u64; members.len()];
    let mut slice = first_slice.max(1);
    loop {
        for (i, &p) in members.iter().enumerate() {
            if budget.over_evaluations(runs.iter().map(|r| r.sp.stats.evaluated).sum()) {
                return (
                    SearchResult::Limit(LimitKind::Evaluations),
                    sum_stats(&runs),
                );
            }
            budgets[i] += slice;
            if runs.len() == i {
                runs.push(Alternation::new(task, p, graph.clone(), budget));
            }
            let other_bytes = runs
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, r)| r.bytes())
                .sum();
            if let Some(r) = runs[i].run(Some(budgets[i]), other_bytes) {
                return (r, sum_stats(&runs));
            }
        }
        slice *= 2;
    }
}

/// The statistics of the portfolio's members, summed (states and memory
/// counted now: a member stopped by its budget has not recorded them); the
/// initial heuristic value is the first member's.
fn sum_stats(runs: &[Alternation<'_>]) -> SearchStats {
    let Some((a, rest)) = runs.split_first() else {
        return SearchStats::default();
    };
    let mut s = a.sp.stats;
    s.states = a.sp.reg.len() as u64;
    s.memory_bytes = a.bytes() as u64;
    for b in rest {
        let t = &b.sp.stats;
        s.expanded += t.expanded;
        s.generated += t.generated;
        s.evaluated += t.evaluated;
        s.dead_ends += t.dead_ends;
        s.states += b.sp.reg.len() as u64;
        s.memory_bytes += b.bytes() as u64;
    }
    s
}

/// One alternating lazy search that can stop after an evaluation budget
/// and be resumed.
struct Alternation<'t> {
    task: &'t Task,
    p: AlternationParams,
    ff: RelaxedHeuristic,
    lm: Option<LandmarkCount>,
    sp: Space<'t>,
    /// The heuristics' own bytes (without another search's).
    own_heuristic_bytes: usize,
    words: usize,
    /// accepted[id * words ..][..words]: the landmarks accepted in state id.
    accepted: Vec<u64>,
    active: [bool; 4],
    open: [BinaryHeap<Entry>; 4],
    prio: [i64; 4],
    seq: u64,
    best_ff: f64,
    best_lm: f64,
    /// The result once the search has ended.
    done: Option<SearchResult>,
}

impl<'t> Alternation<'t> {
    /// Sets the search up and evaluates and expands the initial state.
    fn new(
        task: &'t Task,
        p: AlternationParams,
        lm: Option<LandmarkCount>,
        budget: &Budget,
    ) -> Self {
        let p = AlternationParams {
            ff: p.ff || !p.landmarks,
            ..p
        };
        // Unit costs, as in lama-first: on barman (action costs) h_FF with the
        // real costs expanded 7x more states for a 23% costlier plan.
        let mut ff = RelaxedHeuristic::with_unit_costs(task, RelaxedKind::FF);
        let lm = lm.filter(|_| p.landmarks).map(|mut lm| {
            lm.set_preferred(p.preferred && p.landmark_preferred);
            lm
        });
        let mut sp = Space::new(task, &mut ff, budget);
        sp.heuristic_bytes += lm.as_ref().map_or(0, |l| l.bytes());
        let own_heuristic_bytes = sp.heuristic_bytes;
        let words = lm.as_ref().map_or(0, |l| l.words());
        let active = [
            p.ff,
            p.ff && p.preferred,
            p.landmarks,
            p.landmarks && p.preferred,
        ];
        let mut s = Alternation {
            task,
            p,
            ff,
            lm,
            sp,
            own_heuristic_bytes,
            words,
            accepted: Vec::new(),
            active,
            open: Default::default(),
            prio: [0; 4],
            seq: 0,
            best_ff: 0.0,
            best_lm: 0.0,
            done: None,
        };
        s.start();
        s
    }

    /// Evaluates and expands the initial state (or ends the search).
    fn start(&mut self) {
        let task = self.task;
        let mut ff_pref = Vec::new();
        let mut lm_pref = Vec::new();
        let (root, s0, hff0) = match self.sp.evaluate_root(&mut self.ff, &mut ff_pref) {
            Ok(r) => r,
            Err(result) => {
                self.done = Some(result);
                return;
            }
        };
        if self.sp.is_goal(&s0) {
            self.sp.finish(0);
            self.done = Some(SearchResult::Solved(Vec::new()));
            return;
        }
        let mut acc = Vec::new();
        let mut hlm0 = 0.0;
        if let Some(lm) = &self.lm {
            lm.initial_accepted(&s0, &mut acc);
            self.accepted.extend_from_slice(&acc);
            hlm0 = lm
                .evaluate(task, &acc, &s0, &mut lm_pref)
                .value()
                .unwrap_or(0.0);
        }
        let mut pref = Vec::new();
        union(&ff_pref, &lm_pref, &mut pref);
        self.push(root, &s0, hff0, hlm0, &pref, &mut Vec::new());
        (self.best_ff, self.best_lm) = (hff0, hlm0);
    }

    /// Approximate bytes of this search's space, queues and heuristics.
    fn bytes(&self) -> usize {
        self.sp.bytes(self.open_len()) - self.sp.heuristic_bytes + self.own_heuristic_bytes
    }

    /// Open entries, plus the accepted sets counted as entries of 32 bytes.
    fn open_len(&self) -> usize {
        self.open.iter().map(BinaryHeap::len).sum::<usize>() + self.accepted.len() / 4
    }

    /// Expands `state` (`id`): one entry per applicable operator in each
    /// regular queue, and in each preferred queue for preferred ones.
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        id: StateId,
        state: &[u64],
        hff: f64,
        hlm: f64,
        pref: &[OpId],
        ops: &mut Vec<OpId>,
    ) {
        self.sp.succ.applicable(self.task, state, ops);
        self.sp.stats.expanded += 1;
        let active = self.active;
        for &o in ops.iter() {
            self.seq += 1;
            let seq = self.seq;
            let is_pref = pref.binary_search(&o).is_ok();
            if active[FF] {
                self.open[FF].push(Reverse((Key(hff), seq, id.0, o.0)));
                if active[FF_PREF] && is_pref {
                    self.open[FF_PREF].push(Reverse((Key(hff), seq, id.0, o.0)));
                }
            }
            if active[LM] {
                self.open[LM].push(Reverse((Key(hlm), seq, id.0, o.0)));
                if active[LM_PREF] && is_pref {
                    self.open[LM_PREF].push(Reverse((Key(hlm), seq, id.0, o.0)));
                }
            }
        }
    }

    /// Runs until the search ends (`Some`) or, with a `budget`, until it has
    /// made that many evaluations in all (`None`; call again with a larger
    /// one to resume). `other_bytes` (another search's memory) counts
    /// against the memory limit.
    fn run(&mut self, budget: Option<u64>, other_bytes: usize) -> Option<SearchResult> {
        if let Some(r) = &self.done {
            return Some(r.clone());
        }
        self.sp.heuristic_bytes = self.own_heuristic_bytes + other_bytes;
        let r = self.run_inner(budget);
        if let Some(r) = &r {
            self.done = Some(r.clone());
        }
        r
    }

    fn run_inner(&mut self, budget: Option<u64>) -> Option<SearchResult> {
        let task = self.task;
        let p = self.p;
        let words = self.words;
        let mut ff_pref = Vec::new();
        let mut lm_pref = Vec::new();
        let mut pref: Vec<OpId> = Vec::new();
        let mut ops: Vec<OpId> = Vec::new();
        let mut acc = Vec::new();
        let mut succ = Vec::new();
        loop {
            if budget.is_some_and(|b| self.sp.stats.evaluated >= b) {
                return None;
            }
            let open_len = self.open_len();
            if let Some(l) = self.sp.check(open_len) {
                self.sp.finish(open_len);
                return Some(SearchResult::Limit(l));
            }
            let Some(q) = (0..4)
                .filter(|&q| self.active[q] && !self.open[q].is_empty())
                .min_by_key(|&q| self.prio[q])
            else {
                self.sp.finish(0);
                return Some(SearchResult::Unsolvable);
            };
            self.prio[q] += 1;
            let Some(Reverse((_, _, parent, o))) = self.open[q].pop() else {
                continue;
            };
            let op = task.op(OpId(o));
            let g = self.sp.nodes[parent as usize].g + op.cost;
            apply(self.task, op, self.sp.reg.get(StateId(parent)), &mut succ);
            self.sp.stats.generated += 1;
            let (id, new) = self.sp.add(&succ, StateId(parent), OpId(o), g);
            if !new {
                continue;
            }
            if let Some(lm) = &self.lm {
                let pa = parent as usize * words;
                lm.progress(&self.accepted[pa..pa + words], &succ, &mut acc);
                self.accepted.extend_from_slice(&acc);
            }
            self.sp.stats.evaluated += 1;
            let e = self.ff.evaluate(task, &succ, &mut ff_pref);
            self.sp.note(&e);
            if let Some(l) = self.sp.check_after_eval(&self.ff, open_len) {
                self.sp.finish(open_len);
                return Some(SearchResult::Limit(l));
            }
            let Estimate::Value(hff) = e else {
                self.sp.stats.dead_ends += 1;
                continue;
            };
            if self.sp.is_goal(&succ) {
                self.sp.finish(open_len);
                return Some(SearchResult::Solved(self.sp.path_to(id)));
            }
            let mut hlm = 0.0;
            if let Some(lm) = &self.lm {
                match lm.evaluate(task, &acc, &succ, &mut lm_pref) {
                    Estimate::Value(v) => hlm = v,
                    Estimate::DeadEnd => {
                        self.sp.stats.dead_ends += 1;
                        continue;
                    }
                }
            }
            let mut progress = false;
            if p.ff && hff < self.best_ff {
                self.best_ff = hff;
                progress = true;
            }
            if p.landmarks && hlm < self.best_lm {
                self.best_lm = hlm;
                progress = true;
            }
            if progress && p.preferred {
                self.prio[FF_PREF] -= BOOST;
                self.prio[LM_PREF] -= BOOST;
            }
            if !p.landmark_preferred {
                lm_pref.clear();
            }
            if p.preferred {
                union(&ff_pref, &lm_pref, &mut pref);
            } else {
                pref.clear();
            }
            self.push(id, &succ, hff, hlm, &pref, &mut ops);
        }
    }
}

/// The sorted union of two sorted operator lists.
fn union(a: &[OpId], b: &[OpId], out: &mut Vec<OpId>) {
    out.clear();
    out.extend_from_slice(a);
    out.extend_from_slice(b);
    out.sort_unstable();
    out.dedup();
}
