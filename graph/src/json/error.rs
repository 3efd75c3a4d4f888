//! Why a graph could not be read at all.

use std::path::PathBuf;

use crate::diagnostic::Diagnostic;
use crate::json::source::MAX_NESTING;

/// Why a graph could not be read.
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The input is over the size limit.
    #[error("input is {size} bytes, over the limit of {limit} bytes")]
    TooLarge {
        /// Size of the input in bytes.
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The input is empty or only white space.
    #[error("input is empty")]
    Empty,
    /// The input is not UTF-8.
    #[error("input is not valid UTF-8 at line {line}, column {column} (byte {offset})")]
    NotUtf8 {
        /// 1-based line of the first bad byte.
        line: usize,
        /// 1-based column (in characters) of the first bad byte.
        column: usize,
        /// 0-based byte offset of the first bad byte.
        offset: usize,
    },
    /// The input is not well-formed JSON.
    #[error("malformed JSON at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json found.
        message: String,
    },
    /// The input nests arrays and objects too deeply.
    #[error("JSON nested deeper than {MAX_NESTING} levels at line {line}, column {column}")]
    TooDeep {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
    },
    /// The JSON is well formed but not shaped like a graph.
    #[error("{}", structure_message(.0))]
    Structure(Vec<Diagnostic>),
}

fn structure_message(diags: &[Diagnostic]) -> String {
    let mut msg = String::from("not a task scene graph: ");
    for (i, d) in diags.iter().enumerate() {
        if i > 0 {
            msg.push_str("; ");
        }
        msg.push_str(&d.to_string());
    }
    msg
}

impl GraphError {
    /// The diagnostics of a [`GraphError::Structure`]; one diagnostic with an
    /// empty path for the other errors.
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            GraphError::Structure(d) => d.clone(),
            other => vec![Diagnostic::error("", "parse", other.to_string())],
        }
    }
}
