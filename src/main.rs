//! The `momagraph` command line: thin glue over the workspace crates.
//!
//! Exit codes (see DESIGN.md): 0 success, 1 bad input or invalid plan,
//! 2 usage error, 3 task proven unsolvable, 4 limit reached; `run`: 0 goal
//! reached, 1 safe stop.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Embodied task planning with task scene graphs: validate a graph,
/// compile it to verified PDDL, plan, validate and explain the plan.
#[derive(Debug, Parser)]
#[command(
    name = "momagraph",
    version,
    long_about = "Embodied task planning with task scene graphs (MomaGraph).\n\n\
Reads a task scene graph (objects, their parts, functional and spatial edges, states), \
validates it, compiles it into a verified PDDL task, plans with momagraph's own \
heuristic-search planner, checks every plan with an independent validator and explains \
each step as the graph nodes it touches and the Q5 primitive skill that executes it. \
PDDL tasks can be planned and plans validated directly.\n\n\
Start with `momagraph demo`. Most verbs take --json for machine-readable output \
(errors included) and `-` for standard input.",
    after_help = "Exit status: 0 success, 1 bad input or an invalid plan, 2 usage error, \
3 task proven unsolvable, 4 a time or memory limit was reached."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The verbs of the command line. Each lives in its own module under `cli/`.
#[derive(Debug, Subcommand)]
enum Command {
    /// Run the main job on the built-in example graphs.
    Demo(cli::demo::DemoArgs),
    /// Compile a task scene graph into verified PDDL (domain, problem, trace).
    Compile(cli::compile::CompileArgs),
    /// Check PDDL files (parse, static checks, round trip) or print them canonically.
    Pddl(cli::pddl::PddlArgs),
    /// Validate task scene graph files; every problem with its JSON path.
    Validate(cli::validate::ValidateArgs),
    /// Show a task scene graph as a table, or print it in canonical form.
    Graph(cli::graph::GraphArgs),
    /// Check a plan (IPC format, any planner's) against a PDDL domain and problem.
    ValidatePlan(cli::validate_plan::ValidatePlanArgs),
    /// Plan for a task scene graph or a PDDL task; every printed plan is validated first.
    Plan(cli::plan::PlanArgs),
    /// Execute a belief graph's plan on the simulator: observe, update the graph, re-plan.
    Run(cli::run::RunArgs),
    /// Serve the remote skill protocol on a TCP port, backed by the simulator over a world file.
    SkillServer(cli::skill_server::SkillServerArgs),
    /// Write a rerun recording (.rrd) of a task scene graph, or open it in a rerun viewer.
    Viz(cli::viz::VizArgs),
    /// Dataset statistics of graph files: a table and SVG/PNG plots.
    Stats(cli::stats::StatsArgs),
    /// Score a model output against a ground-truth graph (the graph reward), or a JSONL batch.
    Score(cli::score::ScoreArgs),
    /// Ask a VLM backend for the task scene graph of images and an instruction.
    Perceive(cli::perceive::PerceiveArgs),
    /// Run multiple-choice bench items through a VLM backend: accuracy per tier and capability.
    Bench(cli::bench::BenchArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions(CompletionsArgs),
}

/// Arguments of `momagraph completions`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Example: momagraph completions bash > ~/.local/share/bash-completion/completions/momagraph"
)]
struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    shell: clap_complete::Shell,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            // Printing help or a usage error to a closed pipe is not an error.
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let code = match cli.command {
        Command::Demo(args) => cli::demo::run(args),
        Command::Compile(args) => cli::compile::run(args),
        Command::Pddl(args) => cli::pddl::run(args),
        Command::Validate(args) => cli::validate::run(args),
        Command::Graph(args) => cli::graph::run(args),
        Command::ValidatePlan(args) => cli::validate_plan::run(args),
        Command::Plan(args) => cli::plan::run(args),
        Command::Run(args) => cli::run::run(args),
        Command::SkillServer(args) => cli::skill_server::run(args),
        Command::Viz(args) => cli::viz::run(args),
        Command::Stats(args) => cli::stats::run(args),
        Command::Score(args) => cli::score::run(args),
        Command::Perceive(args) => cli::perceive::run(args),
        Command::Bench(args) => cli::bench::run(args),
        Command::Completions(args) => {
            use clap::CommandFactory;
            let mut buf = Vec::new();
            clap_complete::generate(args.shell, &mut Cli::command(), "momagraph", &mut buf);
            match cli::output::print_stdout(&String::from_utf8_lossy(&buf)) {
                Ok(()) => 0,
                Err(_) => 1,
            }
        }
    };
    ExitCode::from(code)
}
