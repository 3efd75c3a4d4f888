//! The command line's side of the library pipeline ([`crate::pipeline`]):
//! reading a graph from a file or standard input, and turning a
//! [`PipelineError`] into a [`Failure`] with the same text as before.

use std::path::Path;

use momagraph::pipeline::{PipelineError, Prepared, prepare_file, prepare_text};

use crate::cli::output::{Failure, input_name, is_stdin, read_input};

/// Reads (`-`: standard input), validates and compiles the graph at `path`.
pub fn load_and_compile(path: &Path) -> Result<Prepared, Failure> {
    if is_stdin(path) {
        let text = read_input(path, "graph")?;
        prepare_text(&text, &input_name(path)).map_err(|e| failure(&e))
    } else {
        prepare_file(path).map_err(|e| failure(&e))
    }
}

/// The command-line report of a pipeline error.
pub fn failure(e: &PipelineError) -> Failure {
    match e {
        PipelineError::Unreadable {
            source_name,
            diagnostics,
        } => {
            let mut f = Failure::new(1, e.code(), e.to_string())
                .at(source_name.clone())
                .with_diagnostics(source_name, diagnostics.clone());
            // The diagnostics say what is wrong; the text form adds nothing.
            f.message_in_text = false;
            f
        }
        PipelineError::Invalid {
            source_name,
            diagnostics,
        } => Failure::new(1, e.code(), e.to_string())
            .at(source_name.clone())
            .with_diagnostics(source_name, diagnostics.clone()),
        PipelineError::Compile { source_name, .. } | PipelineError::Planner { source_name, .. } => {
            Failure::from_error(e.code(), e).at(source_name.clone())
        }
        _ => Failure::from_error(e.code(), e),
    }
}
