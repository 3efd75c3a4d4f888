//! momagraph-planner: grounding, relevance analysis, heuristics, search
//! engines and independent plan validation, on the PDDL layer's AST.

pub mod plan;
pub mod validate;

pub use plan::{Plan, PlanParseError, PlanStep};
pub use validate::{ValidPlan, ValidationError, Validator, validate_plan};
