//! `momagraph validate`: check task scene graph files and list every problem.

use std::path::PathBuf;

use clap::Args;
use momagraph_graph::geometry::{GeometryConfig, check_geometry};
use momagraph_graph::json::{load_graph, parse_graph};
use momagraph_graph::validate::{Diagnostic, Severity, has_errors, validate};
use serde_json::json;

use crate::cli::output::{input_name, is_stdin, print_stdout, read_input};

/// Arguments of `momagraph validate`.
#[derive(Debug, Args)]
#[command(
    after_help = "Accepts the annotation and the model-output JSON forms.\n\
Every problem is listed, one a line, with the JSON path of the offending value \
(e.g. `edges[2].object1.id`), its severity and a code. Exit status: 0 when every \
file is valid (warnings allowed), 1 when any file is invalid or cannot be read."
)]
pub struct ValidateArgs {
    /// Graph files to validate (`-`: standard input).
    #[arg(required = true, value_name = "GRAPH.json")]
    pub graphs: Vec<PathBuf>,
    /// Print one JSON object with all diagnostics instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also check stated spatial relations against the nodes' boxes.
    #[arg(long)]
    pub check_geometry: bool,
}

/// The outcome for one file.
struct FileReport {
    file: String,
    diagnostics: Vec<Diagnostic>,
    /// Whether the file could be read and parsed at all.
    parsed: bool,
}

fn check_file(path: &std::path::Path, geometry: bool) -> FileReport {
    let file = input_name(path);
    let loaded = if is_stdin(path) {
        match read_input(path, "graph") {
            Ok(text) => parse_graph(&text),
            Err(f) => {
                return FileReport {
                    file,
                    diagnostics: vec![Diagnostic::error("", "read", f.message.clone())],
                    parsed: false,
                };
            }
        }
    } else {
        load_graph(path)
    };
    match loaded {
        Ok(g) => {
            let mut diagnostics = validate(&g);
            if geometry {
                diagnostics.extend(check_geometry(&g, &GeometryConfig::default()));
            }
            FileReport {
                file,
                diagnostics,
                parsed: true,
            }
        }
        Err(e) => FileReport {
            file,
            diagnostics: e.diagnostics(),
            parsed: false,
        },
    }
}

/// Runs `validate` and returns the process exit code.
pub fn run(args: ValidateArgs) -> u8 {
    let reports: Vec<FileReport> = args
        .graphs
        .iter()
        .map(|p| check_file(p, args.check_geometry))
        .collect();
    let all_valid = reports
        .iter()
        .all(|r| r.parsed && !has_errors(&r.diagnostics));
    let text = if args.json {
        let files: Vec<serde_json::Value> = reports
            .iter()
            .map(|r| {
                json!({
                    "file": r.file,
                    "valid": r.parsed && !has_errors(&r.diagnostics),
                    "errors": count(&r.diagnostics, Severity::Error),
                    "warnings": count(&r.diagnostics, Severity::Warning),
                    "diagnostics": r.diagnostics,
                })
            })
            .collect();
        let mut s = serde_json::to_string_pretty(&json!({ "valid": all_valid, "files": files }))
            .unwrap_or_default();
        s.push('\n');
        s
    } else {
        let mut s = String::new();
        for r in &reports {
            for d in &r.diagnostics {
                s.push_str(&format!("{}: {d}\n", r.file));
            }
            let (e, w) = (
                count(&r.diagnostics, Severity::Error),
                count(&r.diagnostics, Severity::Warning),
            );
            if r.parsed && e == 0 {
                s.push_str(&format!("{}: valid ({w} warning{})\n", r.file, plural(w)));
            } else if r.parsed {
                s.push_str(&format!(
                    "{}: invalid ({e} error{}, {w} warning{})\n",
                    r.file,
                    plural(e),
                    plural(w)
                ));
            } else {
                s.push_str(&format!(
                    "{}: invalid (cannot be read as a graph)\n",
                    r.file
                ));
            }
        }
        s
    };
    if let Err(e) = print_stdout(&text) {
        crate::cli::output::print_error(&e);
        return 1;
    }
    if all_valid { 0 } else { 1 }
}

fn count(d: &[Diagnostic], s: Severity) -> usize {
    d.iter().filter(|d| d.severity == s).count()
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
