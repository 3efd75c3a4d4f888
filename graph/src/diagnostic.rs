//! Diagnostics: one problem found in a graph, with its JSON path, severity,
//! stable code and message.
//!
//! The reader ([`crate::json`]) and the checks ([`mod@crate::validate`],
//! [`crate::geometry::check_geometry`]) all speak this type; it sits below
//! them so that none of them needs another to describe a problem.

use std::fmt;

use serde::Serialize;

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// The graph is invalid.
    Error,
    /// Suspicious but usable.
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

/// One problem found in a graph.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Diagnostic {
    /// JSON path of the offending value (`edges[2].object1.id`; empty: the whole input).
    pub path: String,
    /// Error or warning.
    pub severity: Severity,
    /// A stable machine-readable code (`unknown-node`).
    pub code: &'static str,
    /// What is wrong, lowercase, no trailing period.
    pub message: String,
}

impl Diagnostic {
    /// An error.
    pub fn error(path: impl Into<String>, code: &'static str, message: impl Into<String>) -> Self {
        Diagnostic {
            path: path.into(),
            severity: Severity::Error,
            code,
            message: message.into(),
        }
    }

    /// A warning.
    pub fn warning(
        path: impl Into<String>,
        code: &'static str,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic {
            path: path.into(),
            severity: Severity::Warning,
            code,
            message: message.into(),
        }
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}: {} [{}]", self.severity, self.message, self.code)
        } else {
            write!(
                f,
                "{}: {}: {} [{}]",
                self.severity, self.path, self.message, self.code
            )
        }
    }
}

/// Whether any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(|d| d.severity == Severity::Error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_and_has_errors() {
        let d = Diagnostic::warning("edges[1].confidence", "x", "m");
        assert_eq!(d.to_string(), "warning: edges[1].confidence: m [x]");
        assert!(!has_errors(std::slice::from_ref(&d)));
        let e = Diagnostic::error("", "parse", "input is empty");
        assert_eq!(e.to_string(), "error: input is empty [parse]");
        assert!(has_errors(&[d, e]));
    }
}
