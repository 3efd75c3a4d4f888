//! momagraph-planner: grounding, relevance analysis, heuristics, search
//! engines and independent plan validation, on the PDDL layer's AST.

pub mod plan;

pub use plan::{Plan, PlanParseError, PlanStep};
