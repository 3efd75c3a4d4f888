//! What a planner call returns: its [`Outcome`] (a plan exists only inside
//! [`Outcome::Solved`]) and [`Stats`], both serializable with serde in the
//! shape `plan --json` prints.

use crate::ground::GroundStats;
use crate::plan::Plan;
use crate::relevance::RelevanceStats;
use crate::search::{LimitKind, SearchStats};
use crate::task::Task;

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
}
