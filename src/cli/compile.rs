//! `momagraph compile`: a task scene graph to `domain.pddl`, `problem.pddl`
//! and `trace.json`, verified.

use std::path::PathBuf;

use clap::Args;
use momagraph_compiler::compile::Compiled;
use serde_json::{Value, json};

use crate::cli::output::{Failure, emit, input_name, is_stdin};
use crate::cli::pipeline::load_and_compile;

/// Arguments of `momagraph compile`.
#[derive(Debug, Args)]
#[command(
    long_about = "Compile a task scene graph into a verified PDDL task.\n\n\
Writes DIR/domain.pddl, DIR/problem.pddl and DIR/trace.json (every action schema, \
object and init fact mapped back to graph nodes and edges) and prints a summary: \
objects, actions, the goal and how it was derived. `--out -` or `--print` writes \
the domain and the problem to standard output instead. GRAPH.json `-` reads the \
graph from standard input. Invalid graphs are refused with the validator's \
diagnostics. Exit status: 0 compiled and verified, 1 bad input, 2 usage error."
)]
pub struct CompileArgs {
    /// The graph file (annotation or model-output JSON form); `-` reads standard input.
    #[arg(value_name = "GRAPH.json")]
    pub graph: PathBuf,
    /// Output directory (created if missing); `-` prints domain and problem to stdout.
    #[arg(long, value_name = "DIR", required_unless_present = "print")]
    pub out: Option<PathBuf>,
    /// Print the domain and the problem to stdout (as `--out -`).
    #[arg(long, conflicts_with = "out")]
    pub print: bool,
    /// Print one JSON object (summary, goal, verification; with --print the PDDL texts).
    #[arg(long)]
    pub json: bool,
}

/// Runs `compile` and returns the process exit code.
pub fn run(args: CompileArgs) -> u8 {
    match execute(&args) {
        Ok(code) => code,
        Err(f) => f.report(args.json),
    }
}

fn execute(args: &CompileArgs) -> Result<u8, Failure> {
    let file = input_name(&args.graph);
    let prepared = load_and_compile(&args.graph)?;
    let c = &prepared.compiled;
    let print = args.print || args.out.as_deref().is_some_and(is_stdin);
    let out_dir = if print { None } else { args.out.clone() };
    if let Some(dir) = &out_dir {
        c.write_to(dir).map_err(|e| {
            Failure::new(
                1,
                "write",
                format!("cannot write to {}: {e}", dir.display()),
            )
            .at(dir.display().to_string())
        })?;
    }
    Ok(emit(
        args.json,
        || {
            let mut v = summary_json(c);
            v["status"] = json!("compiled");
            v["graph"] = json!(file);
            v["out"] = json!(out_dir.as_ref().map(|d| d.display().to_string()));
            v["warnings"] = json!(prepared.warnings);
            if print {
                v["domain_pddl"] = json!(c.domain_text());
                v["problem_pddl"] = json!(c.problem_text());
            }
            v
        },
        || match &out_dir {
            Some(dir) => format!(
                "compiled {file} → {}/{{domain.pddl, problem.pddl, trace.json}}\n{}",
                dir.display(),
                c.summary()
            ),
            None => pddl_texts(c),
        },
    ))
}

/// The domain, then the problem, as PDDL text with a comment line before each.
pub fn pddl_texts(c: &Compiled) -> String {
    format!(
        "; domain.pddl\n{}\n; problem.pddl\n{}\n",
        c.domain_text().trim_end(),
        c.problem_text().trim_end()
    )
}

/// The compilation summary as JSON: counts, actions, goal and its grounding,
/// edges left unused, unknown labels, verification.
pub fn summary_json(c: &Compiled) -> Value {
    let t = &c.trace;
    let places = t
        .objects
        .iter()
        .filter(|o| o.pddl_type == momagraph_compiler::compile::ObjectType::Place)
        .count();
    json!({
        "domain": t.domain,
        "problem": t.problem,
        "objects": t.objects.len(),
        "nodes": t.objects.len() - places,
        "places": places,
        "actions": t.actions.iter().map(|a| a.name.as_str()).collect::<Vec<_>>(),
        "init_facts": c.problem.init.len(),
        "unit_cost": t.unit_cost,
        "goal": t.goal,
        "hypotheses": t.hypotheses.len(),
        "unused_edges": t.unused_edges,
        "unknown_labels": t.unknown_labels,
        "verification": c.report,
    })
}
