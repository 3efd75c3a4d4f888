//! Plan post-optimization for satisficing configurations
//! ([`post_optimize`], the registry's `PostOptimized` step): plan-neighbourhood
//! shortcuts ([`shortcut`]), greedy action elimination (Nakhost and Müller
//! 2010, [`eliminate_actions`]: each step is tried out, removed together
//! with every later step that then becomes inapplicable; if the rest still
//! reaches the goal at no higher cost, the removal is kept), the goal
//! agenda ([`crate::agenda`]) and optionally weighted A*.

use std::time::Instant;

use crate::agenda::improve_by_agenda;
use crate::search::{Budget, EagerParams, HeuristicKind, SearchResult, SearchStats, eager_search};
use crate::task::{OpId, Task};

/// How many times the first search's heuristic evaluations (plus
/// [`AGENDA_EXTRA_EVALUATIONS`]) the goal agenda may spend.
const AGENDA_EVALUATIONS_PER_FIRST: u64 = 2;
/// The goal agenda's evaluations on top of its share of the first search's.
const AGENDA_EXTRA_EVALUATIONS: u64 = 1000;

/// The steps after a satisficing search's first plan, each kept only if
/// its plan is cheaper: polishing (plan-neighbourhood shortcuts, then
/// action elimination), the goal agenda ([`crate::agenda`]) on a budget of
/// the first search's evaluations (`first_stats`), and with `improve > 0`,
/// weighted A* (w = 3) on `improve` times them. Every step stops at the
/// deadline of `budget` (the call's [`Budget::for_post_optimization`]) with
/// the plan so far, so the result is always a valid plan no costlier than
/// `first`. Returns the plan and the statistics of the extra searches.
pub fn post_optimize(
    task: &mut Task,
    first: Vec<OpId>,
    improve: u32,
    first_stats: &SearchStats,
    budget: &Budget,
) -> (Vec<OpId>, SearchStats) {
    let deadline = budget.deadline;
    let polish = |task: &Task, ops: &[OpId]| {
        let ops = shortcut(task, ops, 2, deadline);
        eliminate_actions(task, &ops, deadline)
    };
    let mut extra = SearchStats::default();
    let mut best = polish(task, &first);
    let agenda_budget = budget.with_evaluations(
        first_stats
            .evaluated
            .saturating_mul(AGENDA_EVALUATIONS_PER_FIRST)
            .saturating_add(AGENDA_EXTRA_EVALUATIONS),
    );
    let max_cost = task.cost_of(&best);
    let (other, s) = improve_by_agenda(task, &best, &agenda_budget, max_cost);
    extra.add_counts(&s);
    if let Some(other) = other {
        let other = polish(task, &other);
        if task.cost_of(&other) < task.cost_of(&best) {
            best = other;
        }
    }
    if improve > 0 {
        let mut h = HeuristicKind::FF.build(task);
        let params = EagerParams {
            weight_g: 1.0,
            weight_h: 3.0,
            reopen: false,
            preferred: true,
            name_order: false,
        };
        let wa_budget =
            budget.with_evaluations(first_stats.evaluated.saturating_mul(u64::from(improve)));
        let (r, s) = eager_search(task, h.as_mut(), params, &wa_budget);
        extra.add_counts(&s);
        if let SearchResult::Solved(other) = r {
            let other = polish(task, &other);
            if task.cost_of(&other) < task.cost_of(&best) {
                best = other;
            }
        }
    }
    (best, extra)
}

fn expired(deadline: Option<Instant>) -> bool {
    deadline.is_some_and(|d| Instant::now() >= d)
}

fn run(task: &Task, ops: &[OpId], skip_from: usize) -> Option<Vec<OpId>> {
    let mut state = task.initial_bools();
    let mut kept = Vec::with_capacity(ops.len());
    for (i, &o) in ops.iter().enumerate() {
        if i == skip_from {
            continue;
        }
        if task.op(o).pre.holds(|f| state[f.index()]) {
            task.apply_to_bools(o, &mut state);
            kept.push(o);
        } else if i < skip_from {
            return None;
        }
    }
    task.goal.holds(|f| state[f.index()]).then_some(kept)
}

/// Removes redundant steps; the result is a plan whose cost is not higher.
/// Once `deadline` has passed it stops and returns the plan so far.
pub fn eliminate_actions(task: &Task, plan: &[OpId], deadline: Option<Instant>) -> Vec<OpId> {
    let mut cur = plan.to_vec();
    let mut i = 0;
    while i < cur.len() {
        if expired(deadline) {
            break;
        }
        match run(task, &cur, i) {
            Some(shorter) if task.cost_of(&shorter) <= task.cost_of(&cur) => cur = shorter,
            _ => i += 1,
        }
    }
    cur
}

/// Plan neighbourhood shortcuts: from every state of the plan's trajectory,
/// a breadth-first search of at most `depth` steps looks for a later state
/// of the same trajectory; a cheaper path to it replaces the steps between.
/// Loops (a state visited twice) are cut the same way. Once `deadline` has
/// passed it stops and returns the plan so far (always a valid plan).
pub fn shortcut(task: &Task, plan: &[OpId], depth: usize, deadline: Option<Instant>) -> Vec<OpId> {
    use crate::state::{SuccessorGenerator, apply, initial_state};
    use rustc_hash::FxHashMap;

    let succ = SuccessorGenerator::new(task);
    let mut cur = plan.to_vec();
    let mut i = 0;
    let mut ops = Vec::new();
    let mut next = Vec::new();
    'outer: while i < cur.len() {
        // Trajectory and the last index of each state on it.
        let mut traj = vec![initial_state(task)];
        for &o in &cur {
            let mut s = Vec::new();
            apply(task, task.op(o), &traj[traj.len() - 1], &mut s);
            traj.push(s);
        }
        let mut last: FxHashMap<&[u64], usize> = FxHashMap::default();
        for (k, s) in traj.iter().enumerate() {
            last.insert(s.as_slice(), k);
        }
        while i < cur.len() {
            let prefix_cost = |j: usize| task.cost_of(&cur[i..j]);
            if let Some(&j) = last.get(traj[i].as_slice())
                && j > i
            {
                cur.drain(i..j);
                continue 'outer;
            }
            if expired(deadline) {
                break 'outer;
            }
            let mut frontier: Vec<(Vec<u64>, Vec<OpId>)> = vec![(traj[i].clone(), Vec::new())];
            for d in 0..depth {
                let last_layer = d + 1 == depth;
                let mut layer = Vec::new();
                for (s, path) in &frontier {
                    if expired(deadline) {
                        break 'outer;
                    }
                    succ.applicable(task, s, &mut ops);
                    for &o in &ops {
                        apply(task, task.op(o), s, &mut next);
                        let mut p = path.clone();
                        p.push(o);
                        if let Some(&j) = last.get(next.as_slice())
                            && j > i + p.len()
                            && task.cost_of(&p) < prefix_cost(j)
                        {
                            cur.splice(i..j, p);
                            continue 'outer;
                        }
                        if !last_layer {
                            // The last layer is only compared, never expanded.
                            layer.push((next.clone(), p));
                        }
                    }
                }
                frontier = layer;
            }
            i += 1;
        }
    }
    cur
}
