//! The PDDL language layer: AST, parser, printer and static checks. It knows
//! nothing about scene graphs.
//!
//! - [`parse_domain`], [`parse_problem`], [`parse_file`], [`parse_bytes`]: text to AST,
//!   with [`ParseError`]s that carry line:column, the offending token, the
//!   expectation and a breadcrumb, and render with a source snippet.
//! - `Display` on every AST node: the canonical printer; `parse(print(x)) == x`.

pub mod ast;
pub mod check;
pub mod error;
pub mod parse;
pub mod print;

pub use ast::*;
pub use check::{Diagnostic, Severity, check_domain, check_problem, has_errors};
pub use error::{ParseError, ParseErrorKind};
pub use parse::{
    MAX_DEPTH, PddlFile, RESERVED_WORDS, parse_bytes, parse_domain, parse_file, parse_problem,
};
pub use print::TypedVars;
