//! momagraph-graph: the MomaGraph task scene graph model, its JSON forms,
//! validation, geometry-derived spatial relations and graph views.
//!
//! # API
//!
//! Every module here is public API: [`model`] (the graph types),
//! [`delta`] (what changed between two versions of a graph, for caches),
//! [`vocab`] (lenient spellings in, canonical out), [`diagnostic`] (a problem
//! with its JSON path), [`json`] (read and write both forms; its
//! submodules are private and their API is re-exported from [`json`]),
//! [`mod@validate`], [`geometry`], [`view`] and [`update`] (the graph update
//! U(G, a, s) after an action and an observation). The most used items are
//! re-exported at the crate root.
//!
//! # Layers
//!
//! Imports point one way, down this list: [`delta`], [`diagnostic`] and [`model`] at
//! the bottom, [`vocab`] on the model; then [`json`] (source → schema →
//! interpret → read, and write); then [`mod@validate`], which uses [`json`]'s
//! schema (known keys, derived ids) but never interprets a value: it
//! reports the problems the reader recorded; [`geometry`] and [`view`] need
//! only the model (and diagnostics).

pub mod delta;
pub mod diagnostic;
pub mod generate;
pub mod geometry;
pub mod json;
pub mod model;
pub mod update;
pub mod validate;
pub mod view;
pub mod vocab;

pub use delta::Delta;
pub use diagnostic::{Diagnostic, Severity, has_errors};
pub use json::{GraphError, load_graph, parse_graph, to_canonical_json};
pub use model::*;
pub use validate::validate;

#[cfg(test)]
mod layering {
    /// The sources of the `json` module.
    const JSON: [(&str, &str); 7] = [
        ("json/mod.rs", include_str!("json/mod.rs")),
        ("json/error.rs", include_str!("json/error.rs")),
        ("json/interpret.rs", include_str!("json/interpret.rs")),
        ("json/read.rs", include_str!("json/read.rs")),
        ("json/schema.rs", include_str!("json/schema.rs")),
        ("json/source.rs", include_str!("json/source.rs")),
        ("json/write.rs", include_str!("json/write.rs")),
    ];

    /// Issue 11, item 6: `json` and `validate` no longer import each other,
    /// and validation has no way to interpret a value itself.
    #[test]
    fn issue11_json_and_validate_do_not_import_each_other() {
        for (file, src) in JSON {
            assert!(
                !src.contains("use crate::validate"),
                "{file} imports validate"
            );
        }
        let validate = include_str!("validate.rs");
        assert!(!validate.contains("interpret::"), "validate.rs interprets");
        assert!(!validate.contains("interp_"), "validate.rs interprets");
        for (file, src) in [
            ("model.rs", include_str!("model.rs")),
            ("diagnostic.rs", include_str!("diagnostic.rs")),
        ] {
            assert!(!src.contains("use crate::json"), "{file} imports json");
            assert!(
                !src.contains("use crate::validate"),
                "{file} imports validate"
            );
        }
    }
}
