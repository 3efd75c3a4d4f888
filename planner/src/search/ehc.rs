//! Enforced hill-climbing (Hoffmann and Nebel 2001): from the current state,
//! breadth-first search over helpful actions until a strictly better state
//! is found, then commit to it. Getting stuck proves nothing: it is its own
//! outcome ([`EhcResult::Stuck`]), and the configurations built in
//! [`crate::compose`] fall back to a complete search.

use std::collections::VecDeque;

use super::{Budget, LimitKind, SearchResult, SearchStats, Space};
use crate::heuristic::{Estimate, Heuristic};
use crate::state::{StateRegistry, apply, initial_state, words_for};
use crate::task::{OpId, Task};

/// The most states one breadth-first improvement step may visit before
/// hill-climbing counts as stuck (big plateaus are left to the complete
/// fallback search, which handles them better). On the first 10 problems of
/// each Taskography v2/v3 tiny10/medium10 set no step that succeeds visits
/// more than 288 states; on the IPC subset successful steps reach 726
/// (elevators p03) and 799 (tidybot p01: plan 69, where the fallback's is
/// 75), while the step where hill-climbing gets stuck mostly runs to the
/// limit (openstacks, elevators, barman, visitall, tidybot): with 2000,
/// `lama` made 10-60x the evaluations of its fallback search alone on
/// openstacks and elevators.
pub const EHC_MAX_STEP_STATES: usize = 1000;

/// The most heuristic evaluations hill-climbing may spend in all before it
/// counts as stuck. Taskography problems (first 10 of each v2/v3
/// tiny10/medium10 set) take at most 1.2k; visitall climbs through
/// plateaus of up to 1.9k states for 4.7k-11.7k evaluations and then gets
/// stuck, where the fallback search needs 0.4k-1.3k.
pub const EHC_MAX_EVALUATIONS: u64 = 4000;

/// How enforced hill-climbing ended.
#[derive(Debug, Clone, PartialEq)]
pub enum EhcResult {
    /// A plan, a proof of unsolvability (the initial state is a dead end)
    /// or a limit of the budget.
    Ended(SearchResult),
    /// No improving state within [`EHC_MAX_STEP_STATES`] states of a step,
    /// or [`EHC_MAX_EVALUATIONS`] evaluations in all: nothing is proven.
    Stuck,
}

/// Enforced hill-climbing; see [`EhcResult`]. It stops with
/// [`LimitKind::Evaluations`] once it has made more evaluations than the
/// budget allows.
pub fn ehc_search(task: &Task, h: &mut dyn Heuristic, budget: &Budget) -> (EhcResult, SearchStats) {
    use EhcResult::Ended;
    let mut sp = Space::new(task, &mut *h, budget);
    let mut cur = initial_state(task);
    let mut pref = Vec::new();
    let e0 = h.evaluate(task, &cur, &mut pref);
    sp.stats.evaluated = 1;
    sp.stats.initial_h = e0.value();
    if h.interrupted() {
        sp.finish(0);
        return (Ended(SearchResult::Limit(LimitKind::Time)), sp.stats);
    }
    let Estimate::Value(mut cur_h) = e0 else {
        return (Ended(SearchResult::Unsolvable), sp.stats);
    };
    let mut plan: Vec<OpId> = Vec::new();
    let mut ops = Vec::new();
    let mut succ = Vec::new();
    let mut child_pref = Vec::new();
    'climb: loop {
        if sp.is_goal(&cur) {
            sp.finish(0);
            return (Ended(SearchResult::Solved(plan)), sp.stats);
        }
        let mut reg = StateRegistry::new(words_for(task.num_facts()));
        let mut back: Vec<(u32, u32)> = Vec::new();
        let mut helpful: Vec<Vec<OpId>> = Vec::new();
        reg.insert(&cur);
        back.push((u32::MAX, 0));
        helpful.push(std::mem::take(&mut pref));
        let mut queue = VecDeque::from([0u32]);
        while let Some(id) = queue.pop_front() {
            if reg.len() > EHC_MAX_STEP_STATES || sp.stats.evaluated >= EHC_MAX_EVALUATIONS {
                break;
            }
            if let Some(l) = sp.check(queue.len()) {
                sp.finish(queue.len());
                return (Ended(SearchResult::Limit(l)), sp.stats);
            }
            if sp.over_evaluations() {
                sp.finish(queue.len());
                return (Ended(SearchResult::Limit(LimitKind::Evaluations)), sp.stats);
            }
            let state = reg.get(crate::state::StateId(id)).to_vec();
            sp.stats.expanded += 1;
            let mut candidates = std::mem::take(&mut helpful[id as usize]);
            if candidates.is_empty() {
                sp.succ.applicable(task, &state, &mut ops);
                candidates = ops.clone();
            }
            for &o in &candidates {
                apply(task, task.op(o), &state, &mut succ);
                sp.stats.generated += 1;
                let (cid, new) = reg.insert(&succ);
                if !new {
                    continue;
                }
                back.push((id, o.0));
                helpful.push(Vec::new());
                sp.stats.evaluated += 1;
                let e = h.evaluate(task, &succ, &mut child_pref);
                sp.note(&e);
                if let Some(l) = sp.check_after_eval(&*h, queue.len()) {
                    sp.stats.states += reg.len() as u64;
                    sp.finish(queue.len());
                    return (Ended(SearchResult::Limit(l)), sp.stats);
                }
                match e {
                    Estimate::DeadEnd => sp.stats.dead_ends += 1,
                    Estimate::Value(v) => {
                        if v < cur_h || sp.is_goal(&succ) {
                            let mut path = Vec::new();
                            let mut c = cid.0;
                            while back[c as usize].0 != u32::MAX {
                                path.push(OpId(back[c as usize].1));
                                c = back[c as usize].0;
                            }
                            path.reverse();
                            plan.extend(path);
                            sp.stats.states += reg.len() as u64;
                            cur = succ.clone();
                            cur_h = v;
                            pref = std::mem::take(&mut child_pref);
                            continue 'climb;
                        }
                        helpful[cid.0 as usize] = std::mem::take(&mut child_pref);
                        queue.push_back(cid.0);
                    }
                }
            }
        }
        sp.stats.states += reg.len() as u64;
        sp.finish(0);
        return (EhcResult::Stuck, sp.stats);
    }
}
