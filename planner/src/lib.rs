//! momagraph-planner: grounding, relevance analysis, heuristics, search
//! engines and independent plan validation, on the PDDL layer's AST.
//!
//! # Architecture
//!
//! The pipeline runs left to right; each stage is one module.
//!
//! ```text
//! AST ─normalize─▶ lifted schemas ─ground─▶ Task ─relevance─▶ Task ─search(+heuristic)─▶ ops ─▶ Plan
//!                      ▲ focus: object subsets, widened until solved        validate (lifted, independent)
//! ```
//!
//! - `normalize` (internal): objects, typed domains (subtypes, `either`), static
//!   predicates, formulas in NNF with variable slots.
//! - [`mod@ground`]: semi-naive relaxed-reachability grounding; statics folded;
//!   disjunctions split into alternatives; conditional effects kept;
//!   `:derived` rules (PDDL 2.2 axioms) grounded as layered
//!   [`task::Axioms`], which every successor and initial state re-evaluates
//!   (Fast Downward's axiom evaluator) and the relaxation heuristics,
//!   LM-cut and landmarks read as zero-cost rules. Every search
//!   configuration supports them; focused grounding is switched off for
//!   them (negation as failure is not monotone in the objects).
//! - [`relevance`]: safe backward relevance over literals (proof in the
//!   module doc).
//! - `focus` (internal): goal-related object subsets for satisficing search.
//! - [`task`]: the ground task with [`task::FactId`]/[`task::OpId`] ids.
//! - [`state`]: packed bitset states, the visited-state registry, the
//!   successor generator (precondition index).
//! - [`heuristic`]: the [`heuristic::Heuristic`] trait and goal count,
//!   blind, h_max, h_add, h_FF (helpful actions), LM-cut, and fact and
//!   disjunctive landmarks with LAMA's landmark count
//!   ([`heuristic::landmarks`]).
//! - [`search`]: A*, weighted A*, eager and lazy GBFS with preferred-operator
//!   queues, lama-first's lazy search alternating h_FF and h_LM queues,
//!   enforced hill-climbing (whose getting stuck is its own outcome); the
//!   budget.
//! - [`postprocess`], [`agenda`]: post-optimization of satisficing plans
//!   (shortcuts and action elimination; a goal agenda that reaches the goal
//!   facts one at a time, kept when cheaper).
//! - [`compose`]: searches as trees of parts (engines; hill-climbing then
//!   another search; a portfolio; post-optimization), run on one
//!   [`search::Budget`].
//! - [`registry`]: the one table of named configurations.
//! - `drive`: the one focus-levels driver of [`plan()`] and [`Session`].
//! - [`outcome`]: [`Outcome`] and [`Stats`], serializable as `plan --json`
//!   prints them.
//! - [`session`]: re-planning on a kept ground task.
//! - [`validate`] and [`plan`](mod@plan): the independent lifted plan validator and
//!   the IPC plan format, from the PDDL layer (`momagraph-pddl`), re-exported
//!   here under their old paths.
//!
//! **API boundary:** the crate root's re-exports ([`plan()`], [`Session`],
//! [`Outcome`], [`Budget`], the registry, the validator) are the API for
//! planning; the public modules `api`, `ground`, `relevance`, `task`,
//! `state`, `heuristic`, `search`, `compose`, `postprocess` and `agenda` are
//! the API for building and studying searches (the tests and benchmarks use
//! them). `normalize`, `focus` and `drive` are internal.
//!
//! **Architecture invariant:** the search and the heuristics see only the
//! ground [`task::Task`], never the AST; the validator sees only the AST.
//! **Architecture invariant:** the planner does no I/O.

pub mod agenda;
pub mod api;
pub mod compose;
mod drive;
pub mod error;
mod focus;
pub mod ground;
pub mod heuristic;
mod normalize;
pub mod outcome;
pub mod postprocess;
pub mod registry;
pub mod relevance;
pub mod search;
pub mod session;
pub mod state;
pub mod task;

pub use api::{
    Outcome, PlanSteps, PreparedTask, Stats, Status, Timings, ground_task, plan, plan_observed,
};
pub use compose::Search;
pub use error::PlannerError;
pub use ground::ground;
pub use heuristic::Estimate;
pub use momagraph_pddl::{
    Plan, PlanParseError, PlanStep, ValidPlan, ValidationError, Validator, plan, validate,
    validate_plan,
};
pub use registry::{SEARCHES, SearchConfig, default_search, find_search};
pub use search::{Budget, LimitKind, Limits, Phase, Progress, ProgressSnapshot};
pub use session::Session;
