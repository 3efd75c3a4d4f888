//! momagraph-compiler: the compilation of task scene graphs into verified
//! PDDL. The PDDL language layer itself is the `momagraph-pddl` crate,
//! re-exported here as [`pddl`] so that `momagraph_compiler::pddl::...` paths
//! keep working.
//!
//! The public API is the [`compile`] module.

#[macro_use]
extern crate momagraph_household;

pub mod compile;
pub use momagraph_pddl as pddl;
