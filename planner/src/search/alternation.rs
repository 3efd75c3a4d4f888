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
use std::time::Instant;

use super::{Key, SearchResult, SearchStats, Space};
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

/// Queue indices: h_FF regular, h_FF preferred, h_LM regular, h_LM preferred.
const FF: usize = 0;
const FF_PREF: usize = 1;
const LM: usize = 2;
const LM_PREF: usize = 3;

/// Lazy greedy search alternating between h_FF and h_LM queues.
pub fn alternation_search(
    task: &Task,
    p: AlternationParams,
    deadline: Option<Instant>,
    memory: Option<usize>,
) -> (SearchResult, SearchStats) {
    let p = AlternationParams {
        ff: p.ff || !p.landmarks,
        ..p
    };
    // Unit costs, as in lama-first: on barman (action costs) h_FF with the
    // real costs expanded 7x more states for a 23% costlier plan.
    let mut ff = RelaxedHeuristic::with_unit_costs(task, RelaxedKind::FF);
    let lm = p.landmarks.then(|| {
        let mut lm = LandmarkCount::new(task, deadline);
        lm.set_preferred(p.preferred && p.landmark_preferred);
        lm
    });
    let mut sp = Space::new(task, &mut ff, deadline, memory);
    sp.heuristic_bytes += lm.as_ref().map_or(0, |l| l.bytes());
    let words = lm.as_ref().map_or(0, |l| l.words());
    let mut ff_pref = Vec::new();
    let mut lm_pref = Vec::new();
    let (root, s0, hff0) = match sp.evaluate_root(&mut ff, &mut ff_pref) {
        Ok(r) => r,
        Err(result) => return (result, sp.stats),
    };
    if sp.is_goal(&s0) {
        sp.finish(0);
        return (SearchResult::Solved(Vec::new()), sp.stats);
    }
    // accepted[id * words ..][..words]: the landmarks accepted in state id.
    let mut accepted: Vec<u64> = Vec::new();
    let mut acc = Vec::new();
    let mut hlm0 = 0.0;
    if let Some(lm) = &lm {
        lm.initial_accepted(&s0, &mut acc);
        accepted.extend_from_slice(&acc);
        hlm0 = lm
            .evaluate(task, &acc, &s0, &mut lm_pref)
            .value()
            .unwrap_or(0.0);
    }
    let active = [
        p.ff,
        p.ff && p.preferred,
        p.landmarks,
        p.landmarks && p.preferred,
    ];
    let mut open: [BinaryHeap<Entry>; 4] = Default::default();
    let mut prio = [0i64; 4];
    let mut seq = 0u64;
    let mut ops: Vec<OpId> = Vec::new();
    let mut pref: Vec<OpId> = Vec::new();
    let mut push = |sp: &mut Space<'_>,
                    open: &mut [BinaryHeap<Entry>; 4],
                    id: StateId,
                    state: &[u64],
                    hff: f64,
                    hlm: f64,
                    pref: &[OpId]| {
        sp.succ.applicable(task, state, &mut ops);
        sp.stats.expanded += 1;
        for &o in &ops {
            seq += 1;
            let is_pref = pref.binary_search(&o).is_ok();
            if active[FF] {
                open[FF].push(Reverse((Key(hff), seq, id.0, o.0)));
                if active[FF_PREF] && is_pref {
                    open[FF_PREF].push(Reverse((Key(hff), seq, id.0, o.0)));
                }
            }
            if active[LM] {
                open[LM].push(Reverse((Key(hlm), seq, id.0, o.0)));
                if active[LM_PREF] && is_pref {
                    open[LM_PREF].push(Reverse((Key(hlm), seq, id.0, o.0)));
                }
            }
        }
    };
    union(&ff_pref, &lm_pref, &mut pref);
    push(&mut sp, &mut open, root, &s0, hff0, hlm0, &pref);
    let (mut best_ff, mut best_lm) = (hff0, hlm0);
    let mut succ = Vec::new();
    loop {
        // Open entries, plus the accepted sets counted as entries of 32 bytes.
        let open_len: usize = open.iter().map(BinaryHeap::len).sum::<usize>() + accepted.len() / 4;
        if let Some(l) = sp.check(open_len) {
            sp.finish(open_len);
            return (SearchResult::Limit(l), sp.stats);
        }
        let Some(q) = (0..4)
            .filter(|&q| active[q] && !open[q].is_empty())
            .min_by_key(|&q| prio[q])
        else {
            sp.finish(0);
            return (SearchResult::Unsolvable, sp.stats);
        };
        prio[q] += 1;
        let Some(Reverse((_, _, parent, o))) = open[q].pop() else {
            continue;
        };
        let op = task.op(OpId(o));
        let g = sp.nodes[parent as usize].g + op.cost;
        apply(op, sp.reg.get(StateId(parent)), &mut succ);
        sp.stats.generated += 1;
        let (id, new) = sp.add(&succ, StateId(parent), OpId(o), g);
        if !new {
            continue;
        }
        if let Some(lm) = &lm {
            let pa = parent as usize * words;
            lm.progress(&accepted[pa..pa + words], &succ, &mut acc);
            accepted.extend_from_slice(&acc);
        }
        sp.stats.evaluated += 1;
        let e = ff.evaluate(task, &succ, &mut ff_pref);
        if let Some(l) = sp.check_after_eval(&ff, open_len) {
            sp.finish(open_len);
            return (SearchResult::Limit(l), sp.stats);
        }
        let Estimate::Value(hff) = e else {
            sp.stats.dead_ends += 1;
            continue;
        };
        if sp.is_goal(&succ) {
            sp.finish(open_len);
            return (SearchResult::Solved(sp.path_to(id)), sp.stats);
        }
        let mut hlm = 0.0;
        if let Some(lm) = &lm {
            match lm.evaluate(task, &acc, &succ, &mut lm_pref) {
                Estimate::Value(v) => hlm = v,
                Estimate::DeadEnd => {
                    sp.stats.dead_ends += 1;
                    continue;
                }
            }
        }
        let mut progress = false;
        if p.ff && hff < best_ff {
            best_ff = hff;
            progress = true;
        }
        if p.landmarks && hlm < best_lm {
            best_lm = hlm;
            progress = true;
        }
        if progress && p.preferred {
            prio[FF_PREF] -= BOOST;
            prio[LM_PREF] -= BOOST;
        }
        if !p.landmark_preferred {
            lm_pref.clear();
        }
        if p.preferred {
            union(&ff_pref, &lm_pref, &mut pref);
        } else {
            pref.clear();
        }
        let state = std::mem::take(&mut succ);
        push(&mut sp, &mut open, id, &state, hff, hlm, &pref);
        succ = state;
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
