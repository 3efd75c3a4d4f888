//! Helpers for the tests of compiled tasks: optimal plans from the
//! planner's `astar-lmcut`, and an independent replay of a plan on the
//! lifted PDDL (it shares no code with the compiler's or the planner's
//! grounders).
#![allow(dead_code, unused_imports, clippy::unwrap_used, clippy::expect_used)]

use momagraph::compiler::compile::Compiled;
use momagraph::planner::{Limits, Outcome, Plan, find_search, plan};

#[path = "../lifted/mod.rs"]
mod lifted;

pub use lifted::{optimal_cost, replay, show, steps};

/// A plan's steps as (action, args) strings, for the lifted replay.
pub fn plan_steps(plan: &Plan) -> Vec<(String, Vec<String>)> {
    plan.steps
        .iter()
        .map(|s| {
            (
                s.action.as_str().to_string(),
                s.args.iter().map(|a| a.as_str().to_string()).collect(),
            )
        })
        .collect()
}

/// An optimal plan as (action, args) steps plus its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub steps: Vec<(String, Vec<String>)>,
    pub cost: f64,
}

/// An optimal plan from the planner's A* with LM-cut, or `None` when the
/// task is unsolvable.
pub fn optimal_plan(c: &Compiled) -> Option<Found> {
    let config = find_search("astar-lmcut").expect("astar-lmcut is registered");
    match plan(&c.domain, &c.problem, config, Limits::default()).expect("plans") {
        Outcome::Solved { plan, cost, .. } => Some(Found {
            steps: plan_steps(&plan),
            cost,
        }),
        Outcome::Unsolvable { .. } => None,
        Outcome::LimitReached { which, .. } => panic!("limit {which:?} on a small task"),
    }
}
