//! Lazy greedy best-first search (the lama-first / FF style): successors
//! enter the queues with their parent's heuristic value and are evaluated
//! only when taken out; successors by preferred operators also enter a
//! second queue that is boosted whenever the search makes progress.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{Budget, Key, LimitKind, SearchResult, SearchStats, Space};
use crate::heuristic::{Estimate, Heuristic};
use crate::state::{StateId, apply};
use crate::task::{OpId, Task};

type Entry = Reverse<(Key, u64, u32, u32)>;

/// How much a preferred queue is boosted on progress (as in Fast Downward).
const BOOST: i64 = 1000;

/// Lazy greedy best-first search. It stops with [`LimitKind::Evaluations`]
/// once it has made more evaluations than the budget allows.
pub fn lazy_search(
    task: &Task,
    h: &mut dyn Heuristic,
    preferred: bool,
    budget: &Budget,
) -> (SearchResult, SearchStats) {
    let mut sp = Space::new(task, &mut *h, budget);
    let mut pref = Vec::new();
    let (root, s0, h0) = match sp.evaluate_root(&mut *h, &mut pref) {
        Ok(r) => r,
        Err(result) => return (result, sp.stats),
    };
    if sp.is_goal(&s0) {
        sp.finish(0);
        return (SearchResult::Solved(Vec::new()), sp.stats);
    }
    let mut open: BinaryHeap<Entry> = BinaryHeap::new();
    let mut open_pref: BinaryHeap<Entry> = BinaryHeap::new();
    let mut seq = 0u64;
    let mut ops: Vec<OpId> = Vec::new();
    let mut push_successors = |sp: &mut Space<'_>,
                               id: StateId,
                               state: &[u64],
                               hv: f64,
                               pref: &[OpId],
                               open: &mut BinaryHeap<Entry>,
                               open_pref: &mut BinaryHeap<Entry>| {
        sp.succ.applicable(task, state, &mut ops);
        sp.stats.expanded += 1;
        // Preferred successors first (among equal values, FIFO order).
        for &o in pref {
            seq += 1;
            open_pref.push(Reverse((Key(hv), seq, id.0, o.0)));
        }
        for &o in &ops {
            seq += 1;
            open.push(Reverse((Key(hv), seq, id.0, o.0)));
        }
    };
    push_successors(&mut sp, root, &s0, h0, &pref, &mut open, &mut open_pref);
    let (mut prio_reg, mut prio_pref) = (0i64, 0i64);
    let mut best_h = h0;
    let mut succ = Vec::new();
    loop {
        let open_len = open.len() + open_pref.len();
        if let Some(l) = sp.check(open_len) {
            sp.finish(open_len);
            return (SearchResult::Limit(l), sp.stats);
        }
        if sp.over_evaluations() {
            sp.finish(open_len);
            return (SearchResult::Limit(LimitKind::Evaluations), sp.stats);
        }
        let use_pref =
            preferred && !open_pref.is_empty() && (open.is_empty() || prio_pref <= prio_reg);
        let popped = if use_pref {
            prio_pref += 1;
            open_pref.pop()
        } else {
            prio_reg += 1;
            open.pop()
        };
        let Some(Reverse((_, _, parent, o))) = popped else {
            sp.finish(0);
            return (SearchResult::Unsolvable, sp.stats);
        };
        let op = task.op(OpId(o));
        let g = sp.nodes[parent as usize].g + op.cost;
        {
            let ps = sp.reg.get(StateId(parent));
            apply(task, op, ps, &mut succ);
        }
        sp.stats.generated += 1;
        let (id, new) = sp.add(&succ, StateId(parent), OpId(o), g);
        if !new {
            continue;
        }
        sp.stats.evaluated += 1;
        let e = h.evaluate(task, &succ, &mut pref);
        sp.note(&e);
        if let Some(l) = sp.check_after_eval(&*h, open_len) {
            sp.finish(open_len);
            return (SearchResult::Limit(l), sp.stats);
        }
        let hv = match e {
            Estimate::DeadEnd => {
                sp.stats.dead_ends += 1;
                continue;
            }
            Estimate::Value(v) => v,
        };
        if sp.is_goal(&succ) {
            sp.finish(open_len);
            return (SearchResult::Solved(sp.path_to(id)), sp.stats);
        }
        if hv < best_h {
            best_h = hv;
            if preferred {
                prio_pref -= BOOST;
            }
        }
        let state = std::mem::take(&mut succ);
        if preferred {
            push_successors(&mut sp, id, &state, hv, &pref, &mut open, &mut open_pref);
        } else {
            push_successors(&mut sp, id, &state, hv, &[], &mut open, &mut open_pref);
        }
        succ = state;
    }
}
