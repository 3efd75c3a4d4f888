//! momagraph-graph: the MomaGraph task scene graph model, its JSON forms,
//! validation, geometry-derived spatial relations and graph views.

pub mod model;

pub use model::*;
