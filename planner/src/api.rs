//! The public entry points: [`plan`] runs grounding, relevance pruning and
//! one named search configuration under limits, through the focus-levels
//! driver (the crate's `drive` module) that [`crate::Session`] shares; [`ground_task`]
//! exposes the lower-level pipeline. The outcome types live in
//! [`crate::outcome`] and are re-exported here.

use std::time::{Duration, Instant};

use momagraph_pddl::{Domain, Problem};

use crate::drive::drive;
use crate::error::PlannerError;
use crate::ground::{GroundOptions, ground_with};
use crate::plan::Plan;
use crate::registry::SearchConfig;
use crate::relevance::prune;
use crate::search::{Budget, Limits, Phase, Progress};
use crate::task::{OpId, Task};

pub use crate::outcome::{Outcome, PlanSteps, PreparedTask, Stats, Status, Timings};

/// Grounds (optionally over a subset of objects) and prunes a task.
pub fn ground_task(
    domain: &Domain,
    problem: &Problem,
    allowed_objects: Option<Vec<bool>>,
) -> Result<PreparedTask, PlannerError> {
    ground_task_until(domain, problem, allowed_objects, None)
}

/// [`ground_task`] that stops with [`PlannerError::TimeLimit`] once
/// `deadline` has passed.
pub fn ground_task_until(
    domain: &Domain,
    problem: &Problem,
    allowed_objects: Option<Vec<bool>>,
    deadline: Option<Instant>,
) -> Result<PreparedTask, PlannerError> {
    let g = ground_with(
        domain,
        problem,
        &GroundOptions {
            allowed_objects,
            deadline,
        },
    )?;
    if deadline.is_some_and(|d| Instant::now() >= d) {
        return Err(PlannerError::TimeLimit);
    }
    let (task, _, relevance) = prune(&g.task);
    Ok(PreparedTask {
        task,
        ground: g.stats,
        relevance,
        universal_conditions: g.universal_conditions,
    })
}

/// Plans for a PDDL task with one search configuration under limits: with
/// focusing, each focus level is grounded over its objects and searched,
/// widening until solved (only the whole task proves unsolvability).
pub fn plan(
    domain: &Domain,
    problem: &Problem,
    config: &SearchConfig,
    limits: Limits,
) -> Result<Outcome, PlannerError> {
    plan_observed(domain, problem, config, limits, None)
}

/// [`plan`], writing live counters to `progress` (phase, expansions,
/// evaluations, states, best heuristic value) for a reporter to read.
pub fn plan_observed(
    domain: &Domain,
    problem: &Problem,
    config: &SearchConfig,
    limits: Limits,
    progress: Option<&'static Progress>,
) -> Result<Outcome, PlannerError> {
    let budget = Budget {
        progress,
        ..Budget::for_call(Instant::now(), limits)
    };
    drive(config, Some((domain, problem)), &budget, |allowed| {
        if let Some(p) = progress {
            p.set_phase(Phase::Grounding);
        }
        let allowed = allowed.map(<[bool]>::to_vec);
        match ground_task_until(domain, problem, allowed, budget.deadline) {
            Ok(prepared) => Ok(Some(prepared)),
            Err(PlannerError::TimeLimit) => Ok(None),
            Err(e) => Err(e),
        }
    })
}

/// The operators of a plan, looked up by their steps in a task.
pub fn ops_of_plan(task: &Task, plan: &Plan) -> Option<Vec<OpId>> {
    plan.steps
        .iter()
        .map(|s| {
            task.ops
                .iter()
                .position(|o| o.step == *s)
                .map(|i| OpId(i as u32))
        })
        .collect()
}

/// A time limit from seconds.
pub fn seconds(s: f64) -> Duration {
    Duration::from_secs_f64(s.max(0.0))
}
