//! The PDDL language layer: AST, parser, printer and static checks. It knows
//! nothing about scene graphs.

pub mod ast;

pub use ast::*;
