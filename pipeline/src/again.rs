//! Preparing successive versions of one graph: [`Preparer`], the closed
//! loop's re-plan (issue 20: an update of the belief graph re-focuses
//! incrementally).

use momagraph_compiler::compile::{CompileOptions, Recompiler};
use momagraph_graph::validate::{Revalidator, has_errors};
use momagraph_graph::{Delta, TaskGraph};

use crate::{PipelineError, Prepared};

/// [`crate::prepare_with`] for successive versions of one graph (a closed
/// loop's belief): the same result, with the work that reads only the
/// graph's structure kept between versions. Validation checks again only
/// what the update changed ([`Revalidator`]); compilation reuses the node
/// index, categories, edge classification, the focus's index, the place
/// partition and the place graph with its searches while the structure is
/// the same ([`Recompiler`]), and re-focuses, places, builds schemas and
/// init facts and verifies as a one-shot compilation does.
#[derive(Debug, Default)]
pub struct Preparer {
    validation: Revalidator,
    compiler: Recompiler,
    /// What changed since the last graph the compiler was given (graphs
    /// that failed validation never reach it).
    pending: Delta,
}

impl Preparer {
    /// A preparer that keeps nothing yet.
    pub fn new() -> Preparer {
        Preparer::default()
    }

    /// Prepares `graph` as [`crate::prepare_with`] does; `delta` says what
    /// changed since the last graph this preparer was given
    /// ([`Delta::Unknown`] when the caller does not know: the compiler then
    /// compares the structure itself, and validation runs on the whole
    /// graph).
    pub fn prepare(
        &mut self,
        graph: TaskGraph,
        source_name: &str,
        options: CompileOptions,
        delta: &Delta,
    ) -> Result<Prepared, PipelineError> {
        let diagnostics = self.validation.validate(&graph, delta);
        self.pending = std::mem::take(&mut self.pending).then(delta.clone());
        if has_errors(&diagnostics) {
            return Err(PipelineError::Invalid {
                source_name: source_name.to_string(),
                diagnostics,
            });
        }
        let pending = std::mem::replace(&mut self.pending, Delta::none());
        let compiled = self.compiler.compile_after(&graph, &options, &pending);
        Prepared::of(source_name, graph, diagnostics, compiled, options)
    }

    /// How often the compiler used its kept structure.
    pub fn stats(&self) -> momagraph_compiler::compile::RecompileStats {
        self.compiler.stats()
    }
}
