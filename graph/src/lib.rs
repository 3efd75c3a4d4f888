//! momagraph-graph: the MomaGraph task scene graph model, its JSON forms,
//! validation, geometry-derived spatial relations and graph views.

pub mod geometry;
pub mod json;
pub mod model;
pub mod validate;
pub mod view;
pub mod vocab;

pub use json::{GraphError, load_graph, parse_graph, to_canonical_json};
pub use model::*;
pub use validate::{Diagnostic, Severity, has_errors, validate};
