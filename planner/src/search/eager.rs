//! Eager best-first search: A*, weighted A* and greedy best-first search,
//! with an optional second queue of states reached by preferred operators.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use rustc_hash::FxHashMap;

use super::{Budget, Key, LimitKind, SearchResult, SearchStats, Space};
use crate::heuristic::{Estimate, Heuristic};
use crate::state::{StateId, apply};
use crate::task::{OpId, Task};

/// The knobs of eager best-first search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EagerParams {
    /// Weight of `g` in the priority (0 for greedy search).
    pub weight_g: f64,
    /// Weight of `h` in the priority.
    pub weight_h: f64,
    /// Whether states reached again more cheaply are re-opened.
    pub reopen: bool,
    /// Whether preferred operators feed a second, alternating queue.
    pub preferred: bool,
    /// Generate successors in the order of their operators' names (action,
    /// then arguments) instead of operator ids: Fast Downward's translator
    /// sorts operators by name, so ties among equal priorities break the
    /// same way (A* with LM-cut on visitall problem12 expands 240 states as
    /// FD does instead of 399).
    pub name_order: bool,
}

type Entry = Reverse<(Key, Key, u64, u32)>;

impl EagerParams {
    /// A*: `f = g + h`, re-opening, successors in name order.
    pub const ASTAR: EagerParams = EagerParams {
        weight_g: 1.0,
        weight_h: 1.0,
        reopen: true,
        preferred: false,
        name_order: true,
    };

    /// Weighted A*: `f = g + w h`, re-opening.
    pub const fn weighted(w: f64, preferred: bool) -> EagerParams {
        EagerParams {
            weight_g: 1.0,
            weight_h: w,
            reopen: true,
            preferred,
            name_order: false,
        }
    }

    /// Greedy best-first search: `f = h`, no re-opening.
    pub const fn greedy(preferred: bool) -> EagerParams {
        EagerParams {
            weight_g: 0.0,
            weight_h: 1.0,
            reopen: false,
            preferred,
            name_order: false,
        }
    }
}

/// Eager best-first search; see [`EagerParams`]. It stops with
/// [`LimitKind::Evaluations`] once it has made more evaluations than the
/// budget allows.
pub fn eager_search(
    task: &Task,
    h: &mut dyn Heuristic,
    p: EagerParams,
    budget: &Budget,
) -> (SearchResult, SearchStats) {
    let mut sp = Space::new(task, &mut *h, budget);
    let rank = p.name_order.then(|| name_ranks(task));
    let mut pref = Vec::new();
    let (root, _, h0) = match sp.evaluate_root(&mut *h, &mut pref) {
        Ok(r) => r,
        Err(result) => return (result, sp.stats),
    };
    let mut hval = vec![h0];
    let mut prefs: FxHashMap<u32, Vec<OpId>> = FxHashMap::default();
    if p.preferred {
        prefs.insert(root.0, std::mem::take(&mut pref));
    }
    let mut open: BinaryHeap<Entry> = BinaryHeap::new();
    let mut open_pref: BinaryHeap<Entry> = BinaryHeap::new();
    let mut seq = 0u64;
    open.push(Reverse((Key(p.weight_h * h0), Key(h0), seq, root.0)));
    let (mut prio_reg, mut prio_pref) = (0i64, 0i64);
    let mut best_h = h0;
    let mut ops = Vec::new();
    let mut succ = Vec::new();
    let mut child_pref = Vec::new();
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
            p.preferred && !open_pref.is_empty() && (open.is_empty() || prio_pref <= prio_reg);
        let popped = if use_pref {
            prio_pref += 1;
            open_pref.pop()
        } else {
            prio_reg += 1;
            open.pop()
        };
        let Some(Reverse((Key(f), _, _, id))) = popped else {
            sp.finish(0);
            return (SearchResult::Unsolvable, sp.stats);
        };
        let node = sp.nodes[id as usize];
        if node.closed {
            continue;
        }
        let hv = hval[id as usize];
        if p.reopen && (p.weight_g * node.g + p.weight_h * hv - f).abs() > 1e-9 {
            continue; // stale entry of a re-opened state
        }
        let state = sp.reg.get(StateId(id)).to_vec();
        if sp.is_goal(&state) {
            sp.finish(open_len);
            return (SearchResult::Solved(sp.path_to(StateId(id))), sp.stats);
        }
        sp.nodes[id as usize].closed = true;
        sp.stats.expanded += 1;
        if hv < best_h {
            best_h = hv;
            if p.preferred {
                prio_pref -= 1000;
            }
        }
        let my_pref = prefs.remove(&id).unwrap_or_default();
        sp.succ.applicable(task, &state, &mut ops);
        if let Some(rank) = &rank {
            ops.sort_unstable_by_key(|o| rank[o.index()]);
        }
        for &o in &ops {
            let op = task.op(o);
            apply(task, op, &state, &mut succ);
            let g2 = node.g + op.cost;
            sp.stats.generated += 1;
            let (cid, new) = sp.add(&succ, StateId(id), o, g2);
            let c = cid.0 as usize;
            if new {
                sp.stats.evaluated += 1;
                let e = h.evaluate(task, &succ, &mut child_pref);
                sp.note(&e);
                let open_len = open.len() + open_pref.len();
                if let Some(l) = sp.check_after_eval(&*h, open_len) {
                    sp.finish(open_len);
                    return (SearchResult::Limit(l), sp.stats);
                }
                match e {
                    Estimate::DeadEnd => {
                        sp.stats.dead_ends += 1;
                        sp.nodes[c].closed = true;
                        hval.push(f64::INFINITY);
                        continue;
                    }
                    Estimate::Value(hc) => {
                        hval.push(hc);
                        if p.preferred && !child_pref.is_empty() {
                            prefs.insert(cid.0, std::mem::take(&mut child_pref));
                        }
                    }
                }
            } else {
                if !(p.reopen && g2 + 1e-9 < sp.nodes[c].g && hval[c].is_finite()) {
                    continue;
                }
                sp.nodes[c].parent = id;
                sp.nodes[c].op = o.0;
                sp.nodes[c].g = g2;
                sp.nodes[c].closed = false;
            }
            let hc = hval[c];
            seq += 1;
            let entry = Reverse((Key(p.weight_g * g2 + p.weight_h * hc), Key(hc), seq, cid.0));
            if p.preferred && my_pref.binary_search(&o).is_ok() {
                open_pref.push(entry);
            }
            open.push(entry);
        }
    }
}

/// Each operator's position in the order of operator names (lowercase, as
/// Fast Downward writes them: action, then arguments).
fn name_ranks(task: &Task) -> Vec<u32> {
    let keys: Vec<String> = task
        .ops
        .iter()
        .map(|o| {
            let mut k = o.step.action.key();
            for a in &o.step.args {
                k.push(' ');
                k.push_str(&a.key());
            }
            k
        })
        .collect();
    let mut by_name: Vec<u32> = (0..task.num_ops() as u32).collect();
    by_name.sort_by(|&a, &b| keys[a as usize].cmp(&keys[b as usize]));
    let mut rank = vec![0; task.num_ops()];
    for (r, &o) in by_name.iter().enumerate() {
        rank[o as usize] = r as u32;
    }
    rank
}
