//! From bytes to a JSON value: the size limit, UTF-8, emptiness, nesting
//! depth and well-formedness, each a [`GraphError`] with a position.

use std::path::Path;

use serde_json::Value;

use crate::json::error::GraphError;

/// The default size limit of a graph file: 64 MiB.
pub const DEFAULT_MAX_BYTES: u64 = 64 * 1024 * 1024;

/// serde_json's nesting limit; deeper input is an error.
pub const MAX_NESTING: usize = 128;

/// Options for reading a graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseOptions {
    /// Inputs larger than this many bytes are refused (default 64 MiB).
    pub max_bytes: u64,
}

impl Default for ParseOptions {
    fn default() -> Self {
        ParseOptions {
            max_bytes: DEFAULT_MAX_BYTES,
        }
    }
}

/// Reads a file into memory, refusing it when it is over the size limit.
pub fn read_limited(path: &Path, opts: &ParseOptions) -> Result<Vec<u8>, GraphError> {
    let io = |source| GraphError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_file() {
        check_size(meta.len(), opts)?;
    }
    let bytes = std::fs::read(path).map_err(io)?;
    check_size(bytes.len() as u64, opts)?;
    Ok(bytes)
}

/// Parses text into a JSON value with the size, emptiness and depth checks.
pub fn parse_value_with(text: &str, opts: &ParseOptions) -> Result<Value, GraphError> {
    check_size(text.len() as u64, opts)?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(GraphError::Empty);
    }
    serde_json::from_str(text).map_err(json_error)
}

/// Checks bytes against the size limit and decodes them as UTF-8.
pub(crate) fn text_of<'b>(bytes: &'b [u8], opts: &ParseOptions) -> Result<&'b str, GraphError> {
    check_size(bytes.len() as u64, opts)?;
    utf8(bytes)
}

fn check_size(size: u64, opts: &ParseOptions) -> Result<(), GraphError> {
    if size > opts.max_bytes {
        Err(GraphError::TooLarge {
            size,
            limit: opts.max_bytes,
        })
    } else {
        Ok(())
    }
}

fn utf8(bytes: &[u8]) -> Result<&str, GraphError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let offset = e.valid_up_to();
        // The prefix is valid UTF-8 by definition of `valid_up_to`.
        let prefix = String::from_utf8_lossy(&bytes[..offset]);
        let line = prefix.matches('\n').count() + 1;
        let column = prefix.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        GraphError::NotUtf8 {
            line,
            column,
            offset,
        }
    })
}

fn json_error(e: serde_json::Error) -> GraphError {
    let (line, column) = (e.line(), e.column());
    let full = e.to_string();
    let suffix = format!(" at line {line} column {column}");
    let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
    if message.contains("recursion limit exceeded") {
        GraphError::TooDeep { line, column }
    } else {
        GraphError::Json {
            line,
            column,
            message,
        }
    }
}
