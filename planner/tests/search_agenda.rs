//! The goal agenda after a first plan (`momagraph_planner::agenda`): on
//! Taskography rearrangement tasks the lama-first search parks items to free
//! the hand and fetches them again later; the agenda's plan picks every
//! item up once and is shorter. Every agenda plan is checked by simulation
//! and by the independent lifted validator; a run over budget gives up and
//! leaves the task as it was.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use momagraph_planner::agenda::improve_by_agenda;
use momagraph_planner::ground_task;
use momagraph_planner::postprocess::{eliminate_actions, shortcut};
use momagraph_planner::search::{AlternationParams, Budget, SearchResult, alternation_search};
use momagraph_planner::task::{OpId, Task};
use momagraph_planner::validate_plan;

/// Lama-first's plan, polished as `momagraph plan` polishes it.
fn first_plan(task: &Task) -> Vec<OpId> {
    let lama_first = AlternationParams::FF_LANDMARKS;
    let SearchResult::Solved(ops) = alternation_search(task, lama_first, &Budget::default()).0
    else {
        panic!("lazy-ff-lm found no plan");
    };
    eliminate_actions(task, &shortcut(task, &ops, 2, None), None)
}

fn limits(max_evaluations: u64) -> Budget {
    Budget::default().with_evaluations(max_evaluations)
}

/// How many pick-up steps pick up an item that was picked up before.
fn repeated_pickups(task: &Task, ops: &[OpId]) -> usize {
    let mut seen = std::collections::BTreeSet::new();
    ops.iter()
        .map(|&o| &task.op(o).step)
        .filter(|s| s.action.as_str().to_ascii_lowercase().starts_with("pickup"))
        .filter(|s| !seen.insert(s.args[1].as_str().to_ascii_lowercase()))
        .count()
}

#[test]
fn the_agenda_picks_every_item_up_once_and_shortens_taskography_plans() {
    // Three v2 tiny10 problems whose lama-first plans park items (checked:
    // the first plans have repeated pick-ups; BFWS's plans are 131, 168
    // and 120 steps long).
    let mut parked = 0;
    for name in [
        "BenevolenceTaskographyv2Rearrangement84",
        "CoffeenTaskographyv2Rearrangement28",
        "BenevolenceTaskographyv2Rearrangement81",
    ] {
        let (d, p) = peers::load_task(
            "taskography/v2/domain.pddl",
            &format!("taskography/v2/tiny10/{name}.pddl"),
        );
        let mut task = ground_task(&d, &p, None).unwrap().task;
        let first = first_plan(&task);
        parked += repeated_pickups(&task, &first);
        let (agenda, stats) = improve_by_agenda(&mut task, &first, &limits(100_000), f64::INFINITY);
        let agenda = agenda.unwrap_or_else(|| panic!("{name}: the agenda gave up"));
        assert!(stats.evaluated > 0, "{name}: no stage searched");
        assert_eq!(
            task.simulate(&agenda),
            Ok(()),
            "{name}: invalid agenda plan"
        );
        let v = validate_plan(&d, &p, &task.plan_of(&agenda))
            .unwrap_or_else(|e| panic!("{name}: the validator rejects the agenda plan: {e}"));
        assert_eq!(v.cost, agenda.len() as f64);
        assert_eq!(
            repeated_pickups(&task, &agenda),
            0,
            "{name}: the agenda plan parks an item"
        );
        assert!(
            agenda.len() < first.len(),
            "{name}: agenda {} steps, first plan {}",
            agenda.len(),
            first.len()
        );
    }
    assert!(
        parked > 0,
        "no first plan parked an item: the test lost its point"
    );
}

#[test]
fn the_agenda_gives_up_within_its_budget_and_restores_the_task() {
    let (d, p) = peers::load_task(
        "taskography/v2/domain.pddl",
        "taskography/v2/tiny10/BenevolenceTaskographyv2Rearrangement84.pddl",
    );
    let mut task = ground_task(&d, &p, None).unwrap().task;
    let first = first_plan(&task);
    let (init, goal) = (task.init.clone(), task.goal.clone());
    let (agenda, stats) = improve_by_agenda(&mut task, &first, &limits(5), f64::INFINITY);
    assert_eq!(agenda, None, "five evaluations cannot deliver ten items");
    // The budget is checked before each expansion, so one expansion's
    // successors may go over it; a full run takes hundreds.
    assert!(stats.evaluated < 100, "{} evaluations", stats.evaluated);
    assert_eq!(task.init, init);
    assert_eq!(task.goal, goal);
    // The task still plans as before.
    assert_eq!(task.simulate(&first), Ok(()));
}

#[test]
fn agenda_plans_on_ipc_tasks_are_valid_whenever_the_agenda_succeeds() {
    // Domains where the last-reached goal order is a poor agenda (blocks,
    // depot: a goal reached early must be undone) as well as good ones.
    let mut succeeded = 0;
    for &(dom, prob) in peers::SMALL_IPC_TASKS {
        let (d, p) = peers::load_task(dom, prob);
        let mut task = ground_task(&d, &p, None).unwrap().task;
        let first = first_plan(&task);
        let (agenda, _) = improve_by_agenda(&mut task, &first, &limits(50_000), f64::INFINITY);
        let Some(agenda) = agenda else { continue };
        succeeded += 1;
        assert_eq!(
            task.simulate(&agenda),
            Ok(()),
            "{prob}: invalid agenda plan"
        );
        validate_plan(&d, &p, &task.plan_of(&agenda))
            .unwrap_or_else(|e| panic!("{prob}: the validator rejects the agenda plan: {e}"));
    }
    assert!(succeeded >= 3, "the agenda succeeded on {succeeded} of 5");
}
