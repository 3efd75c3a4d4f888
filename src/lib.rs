//! momagraph: embodied task planning with state-aware unified scene graphs.
//!
//! This facade re-exports the workspace crates so that users depend on one
//! crate: [`graph`] (the scene graph model), [`pddl`] (the PDDL language
//! layer, IPC plans, the lifted plan validator), [`compiler`] (graph
//! compilation; it re-exports [`pddl`] as `compiler::pddl`), [`planner`]
//! (grounding, search) and [`vlm`] (prompts, model-output parsing,
//! backends, the graph reward).
//! [`pipeline`] is the Graph-then-Plan path over them (graph → validated,
//! compiled, verified task → validated, explained plan) that the command
//! line, executors and benchmark harnesses call; [`skills`] closes the
//! loop (skill adapters, the household simulator, the executor that
//! observes, updates the graph and re-plans); [`bench`] runs bench items
//! through a VLM backend.

pub use momagraph_bench as bench;
pub use momagraph_compiler as compiler;
pub use momagraph_graph as graph;
pub use momagraph_pddl as pddl;
pub use momagraph_pipeline as pipeline;
pub use momagraph_planner as planner;
pub use momagraph_skills as skills;
pub use momagraph_vlm as vlm;
