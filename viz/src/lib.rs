//! momagraph-viz: pictures of task graphs, plans and runs.
//!
//! - [`scene`]: what a recording shows, as plain data: a [`Story`] of
//!   frames (the graph as nodes and relation nodes coloured by state and
//!   relation, the boxes in the robot frame, the places and the robot's
//!   path, the plan, log lines of skill calls, observations, graph updates
//!   and re-plans), built from a graph, a plan or an executor report;
//! - `rrd` (feature `rerun`, on by default): a story written to a rerun
//!   recording (`.rrd`), read back, and opened in a viewer; the entity
//!   paths and timelines are listed there;
//! - [`stats`]: dataset statistics of graph files (room types, tiers,
//!   action × function types, relation and label frequencies, sizes) and
//!   their tables;
//! - [`plots`] (feature `plots`): those statistics as SVG and PNG plots.

pub mod error;
#[cfg(feature = "plots")]
pub mod plots;
#[cfg(feature = "rerun")]
pub mod rrd;
pub mod scene;
pub mod stats;

pub use error::VizError;
pub use scene::{Story, graph_story, plan_story, run_story};
pub use stats::Stats;
