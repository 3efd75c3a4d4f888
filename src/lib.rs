//! momagraph: embodied task planning with state-aware unified scene graphs.
//!
//! This facade re-exports the workspace crates so that users depend on one
//! crate: [`graph`] (the scene graph model), [`compiler`] (PDDL layer and
//! graph compilation), [`planner`] (grounding, search, plan validation) and
//! [`vlm`] (prompts, model-output parsing, backends, the graph reward).

pub mod bench;

pub use momagraph_compiler as compiler;
pub use momagraph_graph as graph;
pub use momagraph_planner as planner;
pub use momagraph_vlm as vlm;
