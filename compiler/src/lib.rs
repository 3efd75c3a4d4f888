//! momagraph-compiler: the PDDL language layer (AST, parser, printer, static
//! checks) and the compilation of task scene graphs into verified PDDL.

pub mod compile;
pub mod pddl;
