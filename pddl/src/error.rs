//! Parse errors with position, offending token, expectation and breadcrumb,
//! and their rendering with a source snippet.

use std::fmt::Write as _;

use super::ast::Span;

/// What kind of problem stopped the parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// The text does not follow the PDDL grammar.
    Syntax,
    /// A PDDL feature this layer does not support (durative actions, ...);
    /// [`ParseError::unsupported_feature`] names it.
    Unsupported,
    /// Parentheses nested deeper than [`crate::MAX_DEPTH`].
    TooDeep,
    /// The input is not valid UTF-8.
    NotUtf8,
}

/// A parse error: where (line:column and byte span), what was found, what was
/// expected and inside which constructs (the breadcrumb, outermost first).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message} at {}:{}", span.line, span.column)]
pub struct ParseError {
    /// The kind of error.
    pub kind: ParseErrorKind,
    /// The one-line message, lowercase, without position.
    pub message: String,
    /// Where the offending token starts (and ends).
    pub span: Span,
    /// The offending token as found in the source (escaped), or `end of input`.
    pub found: String,
    /// What the parser expected instead (empty when not applicable).
    pub expected: String,
    /// The enclosing constructs, outermost first, e.g. `(:action pick-up)`, `:precondition`.
    pub context: Box<[String]>,
}

impl ParseError {
    /// 1-based line of the error.
    pub fn line(&self) -> u32 {
        self.span.line
    }

    /// The unsupported feature's name, for [`ParseErrorKind::Unsupported`] errors.
    pub fn unsupported_feature(&self) -> Option<&str> {
        match self.kind {
            ParseErrorKind::Unsupported => self.message.strip_prefix("unsupported: "),
            _ => None,
        }
    }

    /// 1-based column (in characters) of the error.
    pub fn column(&self) -> u32 {
        self.span.column
    }

    /// The breadcrumb, e.g. `in (:action pick-up) > :precondition > (and ...)`;
    /// empty when the error is at the top level.
    pub fn breadcrumb(&self) -> String {
        if self.context.is_empty() {
            return String::new();
        }
        // Runs of the same frame (deep nesting) are shown once with a count.
        let mut parts: Vec<String> = Vec::new();
        let mut k = 0;
        while k < self.context.len() {
            let run = self.context[k..]
                .iter()
                .take_while(|f| **f == self.context[k])
                .count();
            if run > 2 {
                parts.push(format!("{} (x{run})", self.context[k]));
            } else {
                parts.extend(self.context[k..k + run].iter().cloned());
            }
            k += run;
        }
        format!("in {}", parts.join(" > "))
    }

    /// Renders the error with a source snippet and a caret under the offending
    /// token, in the style of rustc / ariadne:
    ///
    /// ```text
    /// error: expected `)`, found `:foo`
    ///   --> blocks.pddl:3:5
    ///    |
    ///  3 |     :foo
    ///    |     ^^^^ expected `)`
    ///    = in (:action pick-up) > :precondition
    /// ```
    pub fn render(&self, src: &str, filename: &str) -> String {
        render_snippet(
            "error",
            &self.message,
            &self.expected,
            &self.breadcrumb(),
            self.span,
            src,
            filename,
        )
    }
}

/// Shared snippet renderer for parse errors and diagnostics.
pub(crate) fn render_snippet(
    level: &str,
    message: &str,
    label: &str,
    note: &str,
    span: Span,
    src: &str,
    filename: &str,
) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{level}: {message}");
    if !span.is_known() {
        let _ = writeln!(out, "  --> {filename}");
        if !note.is_empty() {
            let _ = writeln!(out, "   = {note}");
        }
        return out;
    }
    let line_no = span.line as usize;
    let gutter = line_no.to_string().len().max(2);
    let _ = writeln!(
        out,
        "{:gutter$}--> {filename}:{}:{}",
        "", span.line, span.column
    );
    let line_text = src.split('\n').nth(line_no - 1).unwrap_or("");
    let line_text = line_text.strip_suffix('\r').unwrap_or(line_text);
    let chars: Vec<char> = line_text
        .chars()
        .map(|c| if c == '\t' { ' ' } else { c })
        .map(|c| if c.is_control() { '\u{fffd}' } else { c })
        .collect();
    let mut col = span.column.max(1) as usize - 1;
    // Long lines are shown as a window around the column.
    const WINDOW: usize = 60;
    let from = col.saturating_sub(WINDOW);
    let to = (col + WINDOW).min(chars.len());
    let mut shown: String = chars[from.min(to)..to].iter().collect();
    if from > 0 {
        shown.insert_str(0, "...");
        col = col - from + 3;
    }
    if to < chars.len() {
        shown.push_str("...");
    }
    let _ = writeln!(out, "{:gutter$} |", "");
    let _ = writeln!(out, "{line_no:>gutter$} | {shown}");
    let len = if span.end > span.start {
        src.get(span.start..span.end)
            .map(|s| s.chars().take_while(|&c| c != '\n').count())
            .unwrap_or(1)
            .max(1)
    } else {
        1
    };
    let len = len.min(shown.chars().count().saturating_sub(col).max(1));
    let _ = write!(
        out,
        "{:gutter$} | {}{}",
        "",
        " ".repeat(col),
        "^".repeat(len)
    );
    if label.is_empty() {
        out.push('\n');
    } else {
        let _ = writeln!(out, " {label}");
    }
    if !note.is_empty() {
        let _ = writeln!(out, "{:gutter$} = {note}", "");
    }
    out
}

/// Describes the token at the start of `rest` for messages: `(`, `)`, a word
/// (cut at 40 characters), `end of input`, or an escaped control character.
pub(crate) fn describe_token(rest: &str) -> (String, usize) {
    let Some(c) = rest.chars().next() else {
        return ("end of input".to_string(), 0);
    };
    if c == '(' || c == ')' {
        return (format!("`{c}`"), 1);
    }
    if c.is_control() || !(c.is_ascii_graphic() || c.is_alphanumeric()) {
        return (format!("character {}", c.escape_debug()), c.len_utf8());
    }
    let len: usize = rest
        .char_indices()
        .find(|&(_, c)| c.is_whitespace() || c == '(' || c == ')' || c == ';' || c.is_control())
        .map(|(i, _)| i)
        .unwrap_or(rest.len());
    let word = &rest[..len];
    let shown: String = word.chars().take(40).collect();
    let ell = if word.chars().count() > 40 { "..." } else { "" };
    (format!("`{}{ell}`", shown.escape_debug()), len)
}
