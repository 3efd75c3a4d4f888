//! The Graph-then-Plan path shared by `compile`, `plan GRAPH.json` and
//! `demo`: read a graph, refuse it with the validator's diagnostics when it
//! is invalid, compile and verify it, and explain plan steps through the
//! trace.

use std::path::Path;

use momagraph_compiler::compile::{Compiled, StepMeaning, compile, map_back};
use momagraph_graph::TaskGraph;
use momagraph_graph::json::{load_graph, parse_graph};
use momagraph_graph::validate::{has_errors, validate};
use momagraph_planner::Plan;

use crate::cli::output::print_error;

/// A graph that was read, validated and compiled.
pub struct GraphTask {
    /// Its compilation (domain, problem, trace, verification report).
    pub compiled: Compiled,
}

/// Reads, validates and compiles the graph file at `path`. Problems are
/// printed to stderr, prefixed with the file name; `Err` carries the exit
/// code (1: bad input).
pub fn load_and_compile(path: &Path) -> Result<GraphTask, u8> {
    let file = path.display().to_string();
    let graph = match load_graph(path) {
        Ok(g) => g,
        Err(e) => {
            for d in e.diagnostics() {
                eprintln!("{file}: {d}");
            }
            return Err(1);
        }
    };
    compile_checked(graph, &file)
}

/// Parses, validates and compiles graph JSON text named `file`.
pub fn compile_text(text: &str, file: &str) -> Result<GraphTask, u8> {
    let graph = match parse_graph(text) {
        Ok(g) => g,
        Err(e) => {
            for d in e.diagnostics() {
                eprintln!("{file}: {d}");
            }
            return Err(1);
        }
    };
    compile_checked(graph, file)
}

fn compile_checked(graph: TaskGraph, file: &str) -> Result<GraphTask, u8> {
    let diags = validate(&graph);
    if has_errors(&diags) {
        for d in &diags {
            eprintln!("{file}: {d}");
        }
        eprintln!("error: {file} is not a valid task scene graph; nothing compiled");
        return Err(1);
    }
    match compile(&graph) {
        Ok(compiled) => Ok(GraphTask { compiled }),
        Err(e) => {
            eprintln!("error: cannot compile {file}");
            print_error(&e);
            Err(1)
        }
    }
}

/// What each plan step means on the robot: graph nodes and Q5 skill.
///
/// Plans come from the compiled task, so every step maps back; a step that
/// does not is reported as an internal error naming the step.
pub fn explain_plan(compiled: &Compiled, plan: &Plan) -> Result<Vec<StepMeaning>, String> {
    plan.steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            let args: Vec<&str> = step.args.iter().map(|a| a.as_str()).collect();
            let mut m = map_back(&compiled.trace, step.action.as_str(), &args).map_err(|e| {
                format!(
                    "internal: plan step {} {step} does not map back: {e}",
                    i + 1
                )
            })?;
            // A knob turned to a setting level: say which level.
            let level = |p: &str| {
                let (_, obj) = m.bindings.iter().find(|(q, _)| q == p)?;
                let o = compiled.trace.object(obj)?;
                (o.pddl_type == "level").then(|| o.label.clone().unwrap_or_else(|| o.name.clone()))
            };
            if let (Some(from), Some(to)) = (level("from"), level("to")) {
                m.text.push_str(&format!(" from {from} to {to}"));
            }
            Ok(m)
        })
        .collect()
}

/// Renders step meanings as IPC comment lines: `; 1. pull handle to open fridge [pull]`.
pub fn meanings_as_comments(meanings: &[StepMeaning]) -> String {
    let mut out = String::new();
    for (i, m) in meanings.iter().enumerate() {
        out.push_str(&format!("; {}. {} [skill {}]\n", i + 1, m.text, m.skill));
    }
    out
}
