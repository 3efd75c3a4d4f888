//! momagraph: embodied task planning with state-aware unified scene graphs.
//!
//! This facade re-exports the workspace crates so that users depend on one
//! crate: [`graph`] (the scene graph model), [`compiler`] (PDDL layer and
//! graph compilation) and [`planner`] (grounding, search, plan validation),
//! and it holds what spans them: [`pipeline`], the Graph-then-Plan path
//! (graph → validated, compiled, verified task → validated, explained plan)
//! that the command line, executors and benchmark harnesses call.

pub mod pipeline;

pub use momagraph_compiler as compiler;
pub use momagraph_graph as graph;
pub use momagraph_planner as planner;
