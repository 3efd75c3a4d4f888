//! momagraph-pddl: the PDDL language layer. It knows nothing about scene
//! graphs or search.
//!
//! The public API is what this file re-exports, plus the two public
//! modules [`plan`] and [`validate`]; the other modules are private to the
//! crate.
//!
//! - [`parse_domain`], [`parse_problem`], [`parse_file`], [`parse_bytes`]: text to AST,
//!   with [`ParseError`]s that carry line:column, the offending token, the
//!   expectation and a breadcrumb, and render with a source snippet.
//! - `Display` on every AST node: the canonical printer; `parse(print(x)) == x`.
//! - [`check_domain`], [`check_problem`]: static checks as [`Diagnostic`]s.
//! - [`round_trip`]: print, re-parse, compare; the one check behind compile
//!   verification and `momagraph pddl check`.
//! - [`plan`]: sequential plans in the IPC text format.
//! - [`validate`]: the plan validator on the lifted AST (it shares no code
//!   with any grounder or successor generator).

mod ast;
mod check;
mod error;
mod parse;
pub mod plan;
mod print;
mod round_trip;
pub mod validate;

pub use ast::*;
pub use check::{Diagnostic, Severity, check_domain, check_problem, derived_strata, has_errors};
pub use error::{ParseError, ParseErrorKind};
pub use parse::{
    MAX_DEPTH, PddlFile, RESERVED_WORDS, parse_bytes, parse_domain, parse_file, parse_problem,
};
pub use plan::{Plan, PlanParseError, PlanStep, format_cost};
pub use print::TypedVars;
pub use round_trip::{RoundTrip, RoundTripError, round_trip};
pub use validate::{ValidPlan, ValidationError, Validator, validate_plan};
