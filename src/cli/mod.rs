//! One module per command-line verb; each exposes `XxxArgs` and `run(args) -> u8`.

pub mod bench;
pub mod compile;
pub mod demo;
pub mod graph;
pub mod output;
pub mod pddl;
pub mod perceive;
pub mod pipeline;
pub mod plan;
pub mod run;
pub mod score;
pub mod skill_server;
pub mod stats;
pub mod validate;
pub mod validate_plan;
pub mod viz;
