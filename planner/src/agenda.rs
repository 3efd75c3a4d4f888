//! Plan improvement by a goal agenda (Koehler and Hoffmann's goal agenda,
//! used here after a first plan): the goal facts are ordered, then reached
//! one more at a time, each stage a small search from the state the last
//! stage ended in to "every goal so far". A satisficing search's first plan
//! often parks an object half way to free a resource and fetches it again
//! much later (in Taskography: an item put down to free the hand); the
//! stages never do, because each one ends as soon as its goal holds.
//!
//! The result is an alternative plan: the caller
//! ([`crate::postprocess::post_optimize`]) keeps whichever of the two is
//! cheaper. The agenda gives up (returns `None`) when a stage fails or the
//! evaluation budget or deadline is reached, so it never costs more than
//! its budget.

use crate::heuristic::{RelaxedHeuristic, RelaxedKind};
use crate::search::{Budget, EagerParams, SearchResult, SearchStats, eager_search};
use crate::state::{apply, initial_state, test, true_facts};
use crate::task::{Condition, FactId, OpId, Task};

/// The order of the positive goal facts in which `plan` reaches them for
/// the last time (facts true from the start and never deleted come first).
fn goal_order(task: &Task, plan: &[OpId]) -> Vec<FactId> {
    let mut state = initial_state(task);
    let mut reached: Vec<usize> = task
        .goal
        .pos
        .iter()
        .map(|&g| if test(&state, g) { 0 } else { usize::MAX })
        .collect();
    let mut next = Vec::new();
    for (i, &o) in plan.iter().enumerate() {
        apply(task, task.op(o), &state, &mut next);
        std::mem::swap(&mut state, &mut next);
        for (k, &g) in task.goal.pos.iter().enumerate() {
            let now = test(&state, g);
            let before = test(&next, g);
            if now && !before {
                reached[k] = i + 1;
            }
        }
    }
    let mut order: Vec<(usize, FactId)> = reached
        .into_iter()
        .zip(task.goal.pos.iter().copied())
        .collect();
    order.sort_by_key(|&(t, g)| (t, g));
    order.into_iter().map(|(_, g)| g).collect()
}

/// Evaluations every stage may spend on top of its share of the budget.
const STAGE_EXTRA_EVALUATIONS: u64 = 100;

/// Runs the goal agenda in the goal order of `plan` (the first plan) on
/// `budget` (its evaluations over all stages; none given: no limit): a plan
/// for `task` cheaper than `max_cost` (the plan to beat), or `None` when a
/// stage failed, a limit was reached or the stages so far cost too much,
/// and the stages' search statistics summed. Each stage is A* with h_FF and
/// its helpful actions in a second queue (the helpful actions cut the
/// evaluations of long stages by an order of magnitude at the same plan
/// lengths on Taskography). `task` is borrowed mutably to swap its initial
/// state and goal per stage; both are restored.
pub fn improve_by_agenda(
    task: &mut Task,
    plan: &[OpId],
    budget: &Budget,
    max_cost: f64,
) -> (Option<Vec<OpId>>, SearchStats) {
    let mut stats = SearchStats::default();
    if task.goal.pos.len() < 2 {
        return (None, stats);
    }
    let order = goal_order(task, plan);
    let mut h = RelaxedHeuristic::new(task, RelaxedKind::FF);
    let init = std::mem::take(&mut task.init);
    let goal = std::mem::take(&mut task.goal);
    let limits = StageLimits {
        budget,
        max_evaluations: budget.evaluations.unwrap_or(u64::MAX),
        max_cost,
    };
    let result = stages(task, &mut h, (&init, &goal), &order, limits, &mut stats);
    task.init = init;
    task.goal = goal;
    (result, stats)
}

/// What all stages together may spend.
#[derive(Clone, Copy)]
struct StageLimits<'b> {
    /// Deadline and memory of every stage.
    budget: &'b Budget,
    /// Heuristic evaluations over all stages.
    max_evaluations: u64,
    /// Give up once the plan so far costs this much.
    max_cost: f64,
}

/// The stages, from the task's real initial state and toward its real goal
/// (`start`), the goal's positive facts reached in `order`.
fn stages(
    task: &mut Task,
    h: &mut RelaxedHeuristic,
    start: (&[FactId], &Condition),
    order: &[FactId],
    limits: StageLimits<'_>,
    total: &mut SearchStats,
) -> Option<Vec<OpId>> {
    let (init, goal) = start;
    task.init = init.to_vec();
    let mut state = initial_state(task);
    let mut out = Vec::new();
    let mut next = Vec::new();
    // No stage may take more than four times its share of the budget: when the
    // first stages are hard the agenda is a poor fit and gives up early.
    let stage_budget = limits.max_evaluations.saturating_mul(4) / order.len().max(1) as u64
        + STAGE_EXTRA_EVALUATIONS;
    for k in 1..=order.len() {
        let stage_goal = Condition {
            pos: order[..k].to_vec(),
            neg: if k == order.len() {
                goal.neg.clone()
            } else {
                Vec::new()
            },
        };
        if stage_goal.holds(|f| test(&state, f)) {
            continue;
        }
        if !h.set_goal(&stage_goal) {
            return None;
        }
        task.init = true_facts(&state).collect();
        task.goal = stage_goal;
        let params = EagerParams {
            weight_g: 1.0,
            weight_h: 1.0,
            reopen: false,
            preferred: true,
            name_order: false,
        };
        let budget = limits.budget.with_evaluations(
            limits
                .max_evaluations
                .saturating_sub(total.evaluated)
                .min(stage_budget),
        );
        let (r, stats) = eager_search(task, &mut *h, params, &budget);
        total.add_counts(&stats);
        let SearchResult::Solved(segment) = r else {
            return None;
        };
        for &o in &segment {
            apply(task, task.op(o), &state, &mut next);
            std::mem::swap(&mut state, &mut next);
        }
        out.extend(segment);
        if task.cost_of(&out) >= limits.max_cost {
            return None;
        }
    }
    goal.holds(|f| test(&state, f)).then_some(out)
}
