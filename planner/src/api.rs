//! The public entry points: [`plan`] runs grounding, relevance pruning and
//! one named search configuration under limits; [`ground_task`] exposes the
//! lower-level pipeline.

use std::time::{Duration, Instant};

use momagraph_compiler::pddl::{Domain, Problem};

use crate::error::PlannerError;
use crate::focus::focus_levels;
use crate::ground::{GroundOptions, GroundStats, ground_with};
use crate::plan::Plan;
use crate::registry::SearchConfig;
use crate::relevance::{RelevanceStats, prune};
use crate::search::{
    EagerParams, HeuristicKind, LimitKind, Limits, SearchResult, SearchStats, eager_search,
    run_search,
};
use crate::task::{OpId, Task};

/// Statistics of one planner call. Serializes as the `statistics` object of
/// `plan --json` (`facts`, `operators`, `relevant_operators`,
/// `focus_levels`, then the search counts); the timings serialize apart,
/// as [`Stats::timings`].
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Grounding counts of the last grounded task.
    #[serde(flatten)]
    pub ground: GroundStats,
    /// Relevance pruning of the last grounded task.
    #[serde(flatten)]
    pub relevance: RelevanceStats,
    /// Focus levels tried (0 when focusing was not used).
    pub focus_levels: usize,
    /// Search statistics (summed over focus levels).
    #[serde(flatten)]
    pub search: SearchStats,
    /// Seconds spent grounding and pruning.
    #[serde(skip)]
    pub ground_time_s: f64,
    /// Seconds spent searching.
    #[serde(skip)]
    pub search_time_s: f64,
}

impl Stats {
    /// The planner's timings, as `plan --json` names them.
    pub fn timings(&self) -> Timings {
        Timings {
            ground_s: self.ground_time_s,
            search_s: self.search_time_s,
        }
    }
}

/// The planner's share of `plan --json`'s `timings` (the command line adds
/// its parse and total times around them).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// Seconds spent grounding and pruning.
    pub ground_s: f64,
    /// Seconds spent searching (and post-optimizing).
    pub search_s: f64,
}

/// How a planner call ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// A plan was found.
    Solved {
        /// The plan.
        plan: Plan,
        /// Its cost.
        cost: f64,
        /// Statistics.
        stats: Stats,
    },
    /// The task is proven unsolvable.
    Unsolvable {
        /// Statistics.
        stats: Stats,
    },
    /// A limit was reached before a plan was found.
    LimitReached {
        /// Which limit.
        which: LimitKind,
        /// Statistics so far.
        stats: Stats,
    },
}

impl Outcome {
    /// The statistics of any outcome.
    pub fn stats(&self) -> &Stats {
        match self {
            Outcome::Solved { stats, .. }
            | Outcome::Unsolvable { stats }
            | Outcome::LimitReached { stats, .. } => stats,
        }
    }

    /// How the call ended, as `plan --json`'s `status` names it.
    pub fn status(&self) -> Status {
        match self {
            Outcome::Solved { .. } => Status::Solved,
            Outcome::Unsolvable { .. } => Status::Unsolvable,
            Outcome::LimitReached { which, .. } => Status::Limit(*which),
        }
    }
}

/// Serializes as `{"status", "statistics", "timings", "plan", "cost"}`
/// (the last two only when solved), with the names and shapes of
/// `plan --json`: `status` is [`Status`], `statistics` is [`Stats`],
/// `timings` is [`Timings`], `plan` is [`PlanSteps`].
impl serde::Serialize for Outcome {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        #[derive(serde::Serialize)]
        struct Fields<'a> {
            status: Status,
            statistics: &'a Stats,
            timings: Timings,
            #[serde(skip_serializing_if = "Option::is_none")]
            plan: Option<PlanSteps<'a>>,
            #[serde(skip_serializing_if = "Option::is_none")]
            cost: Option<f64>,
        }
        let (plan, cost) = match self {
            Outcome::Solved { plan, cost, .. } => (Some(PlanSteps(plan)), Some(*cost)),
            _ => (None, None),
        };
        Fields {
            status: self.status(),
            statistics: self.stats(),
            timings: self.stats().timings(),
            plan,
            cost,
        }
        .serialize(serializer)
    }
}

/// How a planner call ended, without its data: `solved`, `unsolvable`,
/// `time-limit` or `memory-limit` (its [`std::fmt::Display`] text, which is
/// also how it serializes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// A plan was found.
    Solved,
    /// The task is proven unsolvable.
    Unsolvable,
    /// A limit was reached before a plan was found.
    Limit(LimitKind),
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Status::Solved => f.write_str("solved"),
            Status::Unsolvable => f.write_str("unsolvable"),
            Status::Limit(which) => write!(f, "{which}-limit"),
        }
    }
}

impl serde::Serialize for Status {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// A plan's steps serialized as an array of IPC strings, `"(action arg...)"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSteps<'a>(pub &'a Plan);

impl serde::Serialize for PlanSteps<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.steps.iter().map(ToString::to_string))
    }
}

/// A ground task after relevance pruning, with its statistics.
#[derive(Debug, Clone)]
pub struct PreparedTask {
    /// The pruned task.
    pub task: Task,
    /// Grounding counts.
    pub ground: GroundStats,
    /// Pruning counts.
    pub relevance: RelevanceStats,
    /// Whether some condition is universally quantified.
    pub universal_conditions: bool,
}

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

/// Plans for a PDDL task with one search configuration under limits.
pub fn plan(
    domain: &Domain,
    problem: &Problem,
    config: &SearchConfig,
    limits: Limits,
) -> Result<Outcome, PlannerError> {
    let start = Instant::now();
    let deadline = limits.time.map(|t| start + t);
    let mut stats = Stats::default();
    let mut levels: Vec<Option<Vec<bool>>> = Vec::new();
    if config.focus {
        levels.extend(focus_levels(domain, problem).into_iter().map(Some));
    }
    levels.push(None);
    let mut i = 0;
    while i < levels.len() {
        let t0 = Instant::now();
        let focused = levels[i].is_some();
        let mut prepared = match ground_task_until(domain, problem, levels[i].clone(), deadline) {
            Ok(p) => p,
            Err(PlannerError::TimeLimit) => {
                stats.ground_time_s += t0.elapsed().as_secs_f64();
                return Ok(Outcome::LimitReached {
                    which: LimitKind::Time,
                    stats,
                });
            }
            Err(e) => return Err(e),
        };
        if focused && prepared.universal_conditions {
            // Focusing is unsound with universal conditions: go straight to the full task.
            i = levels.len() - 1;
            continue;
        }
        stats.focus_levels += usize::from(focused);
        stats.ground = prepared.ground.clone();
        stats.relevance = prepared.relevance;
        stats.ground_time_s += t0.elapsed().as_secs_f64();
        if let Some(d) = deadline
            && Instant::now() >= d
        {
            return Ok(Outcome::LimitReached {
                which: LimitKind::Time,
                stats,
            });
        }
        let t1 = Instant::now();
        let (result, s) = search_task(&prepared.task, config, deadline, limits.memory_bytes);
        stats.search_time_s += t1.elapsed().as_secs_f64();
        add_stats(&mut stats.search, &s);
        match result {
            SearchResult::Solved(ops) => {
                let ops = if config.admissible {
                    ops
                } else {
                    let t2 = Instant::now();
                    let (ops, s2) = post_optimize(
                        &mut prepared.task,
                        ops,
                        config,
                        &s,
                        post_optimize_deadline(start, limits),
                        limits,
                    );
                    stats.search_time_s += t2.elapsed().as_secs_f64();
                    add_counts(&mut stats.search, &s2);
                    ops
                };
                let cost = prepared.task.cost_of(&ops);
                return Ok(Outcome::Solved {
                    plan: prepared.task.plan_of(&ops),
                    cost,
                    stats,
                });
            }
            SearchResult::Limit(which) => return Ok(Outcome::LimitReached { which, stats }),
            SearchResult::Unsolvable if !focused => return Ok(Outcome::Unsolvable { stats }),
            SearchResult::Unsolvable => i += 1,
        }
    }
    Ok(Outcome::Unsolvable { stats })
}

/// When post-optimization must stop under a time limit: a little before
/// the limit (5% of it, at most a second), so that a plan found late is
/// still printed, validated, within the limit.
pub(crate) fn post_optimize_deadline(start: Instant, limits: Limits) -> Option<Instant> {
    limits
        .time
        .map(|t| start + t - (t / 20).min(Duration::from_secs(1)))
}

/// How many times the first search's heuristic evaluations (plus
/// [`AGENDA_EXTRA_EVALUATIONS`]) the goal agenda may spend.
const AGENDA_EVALUATIONS_PER_FIRST: u64 = 2;
/// The goal agenda's evaluations on top of its share of the first search's.
const AGENDA_EXTRA_EVALUATIONS: u64 = 1000;

/// The steps after a satisficing search's first plan, each kept only if
/// its plan is cheaper: polishing (plan-neighbourhood shortcuts, then
/// action elimination), the goal agenda ([`crate::agenda`]) on a budget of
/// the first search's evaluations, and for configurations with `improve`,
/// weighted A*. Every step stops at the deadline with the plan so far, so
/// the result is always a valid plan no costlier than `first`. Returns the
/// plan and the statistics of the extra searches.
pub(crate) fn post_optimize(
    task: &mut Task,
    first: Vec<OpId>,
    config: &SearchConfig,
    first_stats: &SearchStats,
    deadline: Option<Instant>,
    limits: Limits,
) -> (Vec<OpId>, SearchStats) {
    let polish = |task: &Task, ops: &[OpId]| {
        let ops = crate::postprocess::shortcut(task, ops, 2, deadline);
        crate::postprocess::eliminate_actions(task, &ops, deadline)
    };
    let mut extra = SearchStats::default();
    let mut best = polish(task, &first);
    let agenda_limits = crate::agenda::AgendaLimits {
        max_evaluations: first_stats
            .evaluated
            .saturating_mul(AGENDA_EVALUATIONS_PER_FIRST)
            .saturating_add(AGENDA_EXTRA_EVALUATIONS),
        deadline,
        memory_bytes: limits.memory_bytes,
        max_cost: task.cost_of(&best),
    };
    let (other, s) = crate::agenda::improve_by_agenda(task, &best, agenda_limits);
    add_counts(&mut extra, &s);
    if let Some(other) = other {
        let other = polish(task, &other);
        if task.cost_of(&other) < task.cost_of(&best) {
            best = other;
        }
    }
    if config.improve > 0 {
        let mut h = HeuristicKind::FF.build(task);
        let params = EagerParams {
            weight_g: 1.0,
            weight_h: 3.0,
            reopen: false,
            preferred: true,
            max_evaluations: Some(
                first_stats
                    .evaluated
                    .saturating_mul(u64::from(config.improve)),
            ),
            name_order: false,
        };
        let (r, s) = eager_search(task, h.as_mut(), params, deadline, limits.memory_bytes);
        add_counts(&mut extra, &s);
        if let SearchResult::Solved(other) = r {
            let other = polish(task, &other);
            if task.cost_of(&other) < task.cost_of(&best) {
                best = other;
            }
        }
    }
    (best, extra)
}

/// Runs a configuration's search on a ground task.
pub fn search_task(
    task: &Task,
    config: &SearchConfig,
    deadline: Option<Instant>,
    memory: Option<usize>,
) -> (SearchResult, SearchStats) {
    run_search(
        task,
        config.engine,
        config.heuristic,
        config.preferred,
        deadline,
        memory,
    )
}

/// Adds the counts of a later search of the same task (an improvement
/// step); the initial state's heuristic value stays the main search's.
pub(crate) fn add_counts(a: &mut SearchStats, b: &SearchStats) {
    a.expanded += b.expanded;
    a.generated += b.generated;
    a.evaluated += b.evaluated;
    a.dead_ends += b.dead_ends;
    a.states += b.states;
    a.memory_bytes = a.memory_bytes.max(b.memory_bytes);
}

/// Adds the statistics of the search of another focus level: its initial
/// heuristic value replaces the earlier one (the last level is the one
/// that solved or proved the task).
fn add_stats(a: &mut SearchStats, b: &SearchStats) {
    add_counts(a, b);
    a.initial_h = b.initial_h;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_stats() -> Stats {
        Stats {
            search: SearchStats {
                expanded: 7,
                generated: 30,
                evaluated: 21,
                dead_ends: 2,
                states: 25,
                memory_bytes: 4096,
                initial_h: Some(5.0),
            },
            ground: GroundStats {
                facts: 12,
                ops: 40,
                bindings: 44,
            },
            relevance: RelevanceStats {
                facts_before: 12,
                facts_after: 10,
                ops_before: 40,
                ops_after: 33,
            },
            focus_levels: 1,
            ground_time_s: 0.25,
            search_time_s: 0.5,
        }
    }

    #[test]
    fn stats_serialize_as_the_statistics_object_of_plan_json() {
        let s = sample_stats();
        // The object `plan --json` built by hand before `Stats` was
        // serializable: same keys, same order, same values.
        let by_hand = serde_json::json!({
            "facts": s.ground.facts,
            "operators": s.ground.ops,
            "relevant_operators": s.relevance.ops_after,
            "focus_levels": s.focus_levels,
            "expanded": s.search.expanded,
            "evaluated": s.search.evaluated,
            "generated": s.search.generated,
            "dead_ends": s.search.dead_ends,
            "states": s.search.states,
            "memory_bytes": s.search.memory_bytes,
        });
        let derived = serde_json::to_string(&s).expect("serializes");
        assert_eq!(derived, by_hand.to_string());
        let timings = serde_json::to_string(&s.timings()).expect("serializes");
        assert_eq!(timings, r#"{"ground_s":0.25,"search_s":0.5}"#);
    }

    #[test]
    fn outcomes_serialize_with_their_status() {
        let stats = sample_stats();
        let plan = Plan::parse_ipc("(pick a)\n(drop a b)\n").expect("an IPC plan");
        let solved = Outcome::Solved {
            plan,
            cost: 2.0,
            stats: stats.clone(),
        };
        let v = serde_json::to_value(&solved).expect("serializes");
        assert_eq!(v["status"], "solved");
        assert_eq!(v["plan"], serde_json::json!(["(pick a)", "(drop a b)"]));
        assert_eq!(v["cost"], 2.0);
        assert_eq!(v["statistics"]["expanded"], 7);
        assert_eq!(v["timings"]["search_s"], 0.5);
        let keys: Vec<&str> = v
            .as_object()
            .expect("an object")
            .keys()
            .map(String::as_str)
            .collect();
        assert_eq!(keys, ["status", "statistics", "timings", "plan", "cost"]);
        let limit = Outcome::LimitReached {
            which: LimitKind::Memory,
            stats: stats.clone(),
        };
        let v = serde_json::to_value(&limit).expect("serializes");
        assert_eq!(v["status"], "memory-limit");
        assert!(v.get("plan").is_none() && v.get("cost").is_none());
        assert_eq!(
            Outcome::Unsolvable { stats }.status().to_string(),
            "unsolvable"
        );
        assert_eq!(Status::Limit(LimitKind::Time).to_string(), "time-limit");
    }

    #[test]
    fn post_optimization_stops_before_the_time_limit() {
        let start = Instant::now();
        let at = |secs: f64| {
            post_optimize_deadline(
                start,
                Limits {
                    time: Some(seconds(secs)),
                    memory_bytes: None,
                },
            )
            .map(|d| (d - start).as_secs_f64())
        };
        assert_eq!(at(60.0), Some(59.0));
        assert_eq!(at(10.0), Some(9.5));
        assert_eq!(at(0.0), Some(0.0));
        assert_eq!(post_optimize_deadline(start, Limits::default()), None);
    }
}
