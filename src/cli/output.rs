//! Shared output helpers for the command line: writing to stdout without
//! treating a closed pipe as an error, reading inputs (`-` is standard
//! input), and [`Failure`], the one way a verb reports an error, as text on
//! stderr or as JSON on stdout with `--json`, with the same exit code.

use std::io::{self, Read, Write};
use std::path::Path;

use momagraph_graph::validate::Diagnostic;
use serde_json::{Value, json};

/// Exit code: bad input, an invalid plan, or a run that stopped safely.
pub const EXIT_BAD_INPUT: u8 = 1;
/// Exit code: a usage error (unknown option value, nonsense limit).
pub const EXIT_USAGE: u8 = 2;

/// Writes `text` to stdout; a broken pipe (e.g. `| head`) is not an error.
pub fn print_stdout(text: &str) -> io::Result<()> {
    let mut out = io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

/// Prints `value` as one JSON line to stdout (a broken pipe is not an error).
pub fn print_json(value: &Value) -> io::Result<()> {
    print_stdout(&format!("{value}\n"))
}

/// Prints `error: <err>` and each `caused by:` in its source chain to stderr.
pub fn print_error(err: &dyn std::error::Error) {
    let mut msg = format!("error: {err}");
    for cause in causes(err) {
        msg.push_str(&format!("\n  caused by: {cause}"));
    }
    eprintln!("{msg}");
}

/// The messages of an error's source chain, outermost first, without the
/// error itself; a cause already contained in the message before it is
/// skipped, so that each cause is said once.
pub fn causes(err: &dyn std::error::Error) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut last = err.to_string();
    let mut source = err.source();
    while let Some(s) = source {
        let text = s.to_string();
        if !last.contains(&text) {
            out.push(text.clone());
        }
        last = text;
        source = s.source();
    }
    out
}

/// The name an input is reported under: its path, or `<stdin>` for `-`.
pub fn input_name(path: &Path) -> String {
    if is_stdin(path) {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    }
}

/// Whether `path` means standard input (`-`).
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads a whole input file as text, `-` from standard input; `what` names
/// it in the error ("domain", "graph").
pub fn read_input(path: &Path, what: &str) -> Result<String, Failure> {
    let result = if is_stdin(path) {
        let mut s = String::new();
        io::stdin().read_to_string(&mut s).map(|_| s)
    } else {
        std::fs::read_to_string(path)
    };
    result.map_err(|e| {
        Failure::new(
            EXIT_BAD_INPUT,
            "read",
            format!("cannot read {what} file {}: {e}", input_name(path)),
        )
        .at(input_name(path))
    })
}

/// A failed command: what to report and the exit code (boxed, so that a
/// `Result<_, Failure>` stays small; the fields are reached through it).
#[derive(Debug, Clone)]
pub struct Failure(Box<FailureReport>);

impl std::ops::Deref for Failure {
    type Target = FailureReport;
    fn deref(&self) -> &FailureReport {
        &self.0
    }
}

impl std::ops::DerefMut for Failure {
    fn deref_mut(&mut self) -> &mut FailureReport {
        &mut self.0
    }
}

/// What a [`Failure`] reports.
#[derive(Debug, Clone)]
pub struct FailureReport {
    /// The process exit code (DESIGN.md).
    pub exit: u8,
    /// A stable machine-readable kind (`read`, `parse`, `invalid-graph`, ...).
    pub code: &'static str,
    /// The message, lowercase, without the `error: ` prefix.
    pub message: String,
    /// The file (or file:line:column) the error is about.
    pub path: Option<String>,
    /// The causes, outermost first, each said once.
    pub causes: Vec<String>,
    /// Graph diagnostics that explain the error, each with its JSON path.
    pub diagnostics: Vec<Diagnostic>,
    /// The source file of `diagnostics` (printed before each in text form).
    pub diagnostics_file: Option<String>,
    /// Pre-rendered text printed before the message in text form (a PDDL
    /// snippet with a caret); JSON carries `line` and `column` instead.
    pub rendered: Option<String>,
    /// Line and column, when the error points into a file.
    pub location: Option<(u32, u32)>,
    /// Whether the text form ends with `error: message` (off when the
    /// diagnostics already say everything).
    pub message_in_text: bool,
}

impl Failure {
    /// A failure with exit code `exit`, kind `code` and `message`.
    pub fn new(exit: u8, code: &'static str, message: impl Into<String>) -> Self {
        Failure(Box::new(FailureReport {
            exit,
            code,
            message: message.into(),
            path: None,
            causes: Vec::new(),
            diagnostics: Vec::new(),
            diagnostics_file: None,
            rendered: None,
            location: None,
            message_in_text: true,
        }))
    }

    /// A bad-input failure (exit 1) from an error value and its causes.
    pub fn from_error(code: &'static str, err: &dyn std::error::Error) -> Self {
        let mut f = Failure::new(EXIT_BAD_INPUT, code, err.to_string());
        f.causes = causes(err);
        f
    }

    /// A usage failure (exit 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Failure::new(EXIT_USAGE, "usage", message)
    }

    /// The same failure, about `path`.
    pub fn at(mut self, path: impl Into<String>) -> Self {
        self.path = Some(path.into());
        self
    }

    /// The same failure, explained by graph `diagnostics` of `file`.
    pub fn with_diagnostics(mut self, file: &str, diagnostics: Vec<Diagnostic>) -> Self {
        self.diagnostics_file = Some(file.to_string());
        self.diagnostics = diagnostics;
        self
    }

    /// A PDDL parse error of `file` (text `src`), rendered with a snippet.
    pub fn pddl_parse(err: &momagraph_compiler::pddl::ParseError, src: &str, file: &str) -> Self {
        let rendered = err.render(src, file);
        // The message is the rendered form's headline; line and column are
        // separate fields.
        let message = rendered
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("error: "))
            .map_or_else(|| err.to_string(), str::to_string);
        let mut f = Failure::new(EXIT_BAD_INPUT, "parse", message).at(file);
        f.location = Some((err.line(), err.column()));
        f.rendered = Some(rendered);
        f
    }

    /// The JSON object of the error (`{"code", "message", "path", ...}`).
    pub fn to_json(&self) -> Value {
        let mut v = json!({
            "code": self.code,
            "message": self.message,
            "path": self.path,
            "causes": self.causes,
            "diagnostics": self.diagnostics,
        });
        if let Some((line, column)) = self.location {
            v["line"] = json!(line);
            v["column"] = json!(column);
        }
        v
    }

    /// The text form: diagnostics (one a line, prefixed with their file),
    /// the rendered snippet, then `error: message` and the causes.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for d in &self.diagnostics {
            match &self.diagnostics_file {
                Some(f) => s.push_str(&format!("{f}: {d}\n")),
                None => s.push_str(&format!("{d}\n")),
            }
        }
        if let Some(r) = &self.rendered {
            s.push_str(r);
            if !r.ends_with('\n') {
                s.push('\n');
            }
        } else if self.message_in_text {
            s.push_str(&format!("error: {}\n", self.message));
        }
        for c in &self.causes {
            s.push_str(&format!("  caused by: {c}\n"));
        }
        s
    }

    /// Reports the failure (JSON on stdout with `json`, else text on
    /// stderr) and returns its exit code.
    pub fn report(&self, json: bool) -> u8 {
        if json {
            let v = json!({
                "status": "error",
                "exit_code": self.exit,
                "error": self.to_json(),
            });
            // The exit code says it failed even if stdout is gone.
            let _ = print_json(&v);
        } else {
            eprint!("{}", self.to_text());
        }
        self.exit
    }
}

/// Prints a verb's successful result: `value` as JSON with `json`, else `text`.
pub fn emit(json: bool, value: impl FnOnce() -> Value, text: impl FnOnce() -> String) -> u8 {
    let r = if json {
        print_json(&value())
    } else {
        print_stdout(&text())
    };
    match r {
        Ok(()) => 0,
        Err(e) => {
            print_error(&e);
            EXIT_BAD_INPUT
        }
    }
}
