//! Plan post-optimization keeps plans valid and never makes them costlier:
//! long plans from greedy goal-count search on small IPC tasks go through
//! the shortcut pass and greedy action elimination, alone and chained; every
//! result is checked by simulation on the ground task and by the independent
//! lifted validator, and at least some of them must get cheaper.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use momagraph_planner::ground_task;
use momagraph_planner::postprocess::{eliminate_actions, shortcut};
use momagraph_planner::search::{Budget, EagerParams, HeuristicKind, SearchResult, eager_search};
use momagraph_planner::task::{OpId, Task};
use momagraph_planner::validate_plan;

#[test]
fn polishing_keeps_plans_valid_and_never_costlier() {
    let mut before = 0.0;
    let mut after = 0.0;
    for &(dom, prob) in peers::SMALL_IPC_TASKS {
        let (d, p) = peers::load_task(dom, prob);
        let task = ground_task(&d, &p, None).unwrap().task;
        let mut h = HeuristicKind::GoalCount.build(&task);
        let greedy = EagerParams::greedy(false);
        let SearchResult::Solved(ops) =
            eager_search(&task, h.as_mut(), greedy, &Budget::default()).0
        else {
            panic!("{prob}: greedy search found no plan");
        };
        let input = task.cost_of(&ops);
        let check = |what: &str, out: &[OpId], task: &Task| {
            assert_eq!(task.simulate(out), Ok(()), "{prob} {what}: invalid plan");
            let cost = task.cost_of(out);
            assert!(cost <= input, "{prob} {what}: {cost} > {input}");
            let v = validate_plan(&d, &p, &task.plan_of(out))
                .unwrap_or_else(|e| panic!("{prob} {what}: validator rejects: {e}"));
            assert_eq!(v.cost, cost, "{prob} {what}: validator cost");
            cost
        };
        let s = shortcut(&task, &ops, 2, None);
        check("shortcut", &s, &task);
        let e = eliminate_actions(&task, &ops, None);
        check("elimination", &e, &task);
        let both = eliminate_actions(&task, &s, None);
        before += input;
        after += check("shortcut then elimination", &both, &task);
    }
    assert!(
        after < before,
        "polishing shortened none of the greedy plans ({before} -> {after})"
    );
}
