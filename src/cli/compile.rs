//! `momagraph compile`: a task scene graph to `domain.pddl`, `problem.pddl`
//! and `trace.json`, verified.

use std::path::PathBuf;

use crate::cli::output::print_stdout;
use crate::cli::pipeline::load_and_compile;
use clap::Args;

/// Arguments of `momagraph compile`.
#[derive(Debug, Args)]
#[command(
    long_about = "Compile a task scene graph into a verified PDDL task.\n\n\
Writes DIR/domain.pddl, DIR/problem.pddl and DIR/trace.json (every action schema, \
object and init fact mapped back to graph nodes and edges) and prints a summary: \
objects, actions, the goal and how it was derived. Invalid graphs are refused with \
the validator's diagnostics. Exit status: 0 compiled and verified, 1 bad input."
)]
pub struct CompileArgs {
    /// The graph file (annotation or model-output JSON form).
    #[arg(value_name = "GRAPH.json")]
    pub graph: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Runs `compile` and returns the process exit code.
pub fn run(args: CompileArgs) -> u8 {
    let file = args.graph.display().to_string();
    let c = match load_and_compile(&args.graph) {
        Ok(t) => t.compiled,
        Err(code) => return code,
    };
    if let Err(e) = c.write_to(&args.out) {
        eprintln!("error: cannot write to {}: {e}", args.out.display());
        return 1;
    }
    let text = format!(
        "compiled {file} → {}/{{domain.pddl, problem.pddl, trace.json}}\n{}",
        args.out.display(),
        c.summary()
    );
    match print_stdout(&text) {
        Ok(()) => 0,
        Err(_) => 1,
    }
}
