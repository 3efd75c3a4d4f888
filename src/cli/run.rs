//! `momagraph run`: the closed loop on the household simulator, or on a
//! robot through the remote skill protocol (`--robot`). Plans for the
//! belief graph, executes each step, observes, updates the graph and
//! re-plans, and prints the run step by step or as one JSON report.
//!
//! Exit codes: 0 the goal was reached; 1 bad input or a safe stop (the
//! report says why); 2 usage error.

use std::path::PathBuf;

use clap::Args;
use momagraph::skills::{
    Report, RunConfig, SimConfig, Simulator, SkillAdapter, World, WorldError, run as run_loop,
};
use serde_json::{Value, json};

use super::output::{EXIT_BAD_INPUT, Failure, emit};
use super::pipeline::{failure, load_and_compile};

/// Arguments of `momagraph run`.
#[derive(Debug, Args)]
#[command(
    long_about = "Execute the plan for a belief graph on the household simulator and close \
the loop: after each skill the robot observes what it can see, the graph is updated \
(hypotheses confirmed or pruned, states set, missing objects marked, new objects added), \
divergence is detected and the task re-planned, with bounded retries per edge and a safe \
stop after repeated failure. The world file holds the truth (skills/README.md). With \
--robot the skills run on a robot's skill server instead (skills/PROTOCOL.md; e.g. \
`momagraph skill-server` or examples/robot/skill_server.py); a lost connection whose \
outcome cannot be learned, and Ctrl-C, stop the run safely with its report.",
    after_help = "Exit status: 0 the goal was reached, 1 bad input or a safe stop (the report \
says why), 2 usage error."
)]
pub struct RunArgs {
    /// The belief graph (JSON); `-` reads standard input.
    #[arg(value_name = "GRAPH.json")]
    pub graph: PathBuf,
    /// The world file: the truth the simulator runs on.
    #[arg(long, value_name = "WORLD.json", required_unless_present = "robot")]
    pub world: Option<PathBuf>,
    /// Execute on the robot's skill server at this address instead.
    #[arg(long, value_name = "tcp://HOST:PORT", conflicts_with_all = ["world", "seed", "fail_rate"])]
    pub robot: Option<String>,
    /// The file holding the robot's token (with --robot).
    #[arg(long, value_name = "F", requires = "robot")]
    pub token_file: Option<PathBuf>,
    /// Seed of the failure injection.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Probability that a skill fails without effect (0 to 1).
    #[arg(long, value_name = "P", default_value_t = 0.0, value_parser = probability)]
    pub fail_rate: f64,
    /// Failed attempts allowed per edge before a safe stop.
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub max_retries: u32,
    /// Print one JSON report instead; errors too.
    #[arg(long)]
    pub json: bool,
    /// A rerun recording of the run.
    #[command(flatten)]
    pub record: super::viz::RecordArgs,
}

/// Parses a probability between 0 and 1.
pub fn probability(s: &str) -> Result<f64, String> {
    let p: f64 = s.parse().map_err(|_| format!("{s:?} is not a number"))?;
    if (0.0..=1.0).contains(&p) {
        Ok(p)
    } else {
        Err(format!("{s} is not a probability between 0 and 1"))
    }
}

/// The command-line report of a bad world file.
pub fn world_failure(e: &WorldError, file: &str) -> Failure {
    Failure::new(EXIT_BAD_INPUT, e.code(), e.to_string())
        .at(file.to_string())
        .with_diagnostics(file, e.diagnostics())
}

/// Runs the verb and returns the exit code.
pub fn run(args: RunArgs) -> u8 {
    match execute(&args) {
        Ok(report) => {
            let name = super::output::input_name(&args.graph);
            if let Err(f) =
                super::viz::record_runs(&args.record, &[(name.as_str(), &report)], "run", args.json)
            {
                return f.report(args.json);
            }
            let code = emit(args.json, || report_json(&report), || report_text(&report));
            if code != 0 {
                code
            } else if report.success {
                0
            } else {
                EXIT_BAD_INPUT
            }
        }
        Err(f) => f.report(args.json),
    }
}

fn execute(args: &RunArgs) -> Result<Report, Failure> {
    let prepared = load_and_compile(&args.graph)?;
    let (mut sim, mut robot) = (None, None);
    let adapter: &mut dyn SkillAdapter = match (&args.robot, &args.world) {
        (Some(url), _) => robot.insert(super::skill_server::connect_robot(
            url,
            args.token_file.as_deref(),
        )?),
        (None, Some(world_file)) => {
            let world_name = world_file.display().to_string();
            let world = World::load(world_file).map_err(|e| world_failure(&e, &world_name))?;
            world
                .check_against(&prepared.graph)
                .map_err(|e| world_failure(&e, &world_name))?;
            let cfg = SimConfig {
                seed: args.seed,
                fail_rate: args.fail_rate,
                ..SimConfig::default()
            };
            sim.insert(Simulator::new(world, cfg))
        }
        (None, None) => {
            return Err(Failure::usage(
                "give --world WORLD.json or --robot tcp://HOST:PORT",
            ));
        }
    };
    let run_cfg = RunConfig {
        max_retries: args.max_retries,
        ..RunConfig::default()
    };
    let report =
        run_loop(prepared.graph, &prepared.source_name, adapter, &run_cfg).map_err(|e| match e {
            momagraph::skills::ExecError::Pipeline(p) => failure(&p),
            other => Failure::from_error("internal", &other),
        });
    // What happened to the connection (reconnections, errors), on stderr.
    for note in robot.iter().flat_map(|r| r.notes()) {
        eprintln!("robot: {note}");
    }
    report
}

/// The JSON report (`status`, `success`, `steps`, `replans`, `actions`,
/// `updates`, `timeline`, `simulated_time`, ...).
pub fn report_json(r: &Report) -> Value {
    let mut v = serde_json::to_value(r).unwrap_or_else(|e| json!({"error": e.to_string()}));
    v["status"] = json!(if r.success { "success" } else { "safe-stop" });
    v
}

/// The run step by step, for people.
pub fn report_text(r: &Report) -> String {
    let mut out = String::new();
    out.push_str(&format!("goal: {}\n", r.goal.join(", ")));
    out.push_str(&format!("first plan: {}\n", r.first_plan.join(" ")));
    for t in &r.timeline {
        let outcome = t.outcome.to_string();
        out.push_str(&format!(
            "{:>3}. {} [{}] {outcome} ({:.1} s)\n",
            t.step, t.call.text, t.call.skill, t.duration_s
        ));
        if !t.observation.missing.is_empty() {
            out.push_str(&format!(
                "     not found: {}\n",
                t.observation.missing.join(", ")
            ));
        }
        if !t.observation.effects.is_empty() {
            out.push_str(&format!("     saw: {}\n", t.observation.effects.join(", ")));
        }
        for u in &t.update {
            out.push_str(&format!("     update: {u}\n"));
        }
        for d in &t.divergence {
            out.push_str(&format!("     divergence: {d}\n"));
        }
        if let Some(p) = &t.replan {
            out.push_str(&format!("     {p}\n"));
        }
    }
    match &r.reason {
        None => out.push_str(&format!(
            "success: goal reached with {} actions, {} re-plans, {} graph changes, {:.1} s simulated\n",
            r.actions, r.replans, r.updates, r.simulated_time
        )),
        Some(why) => out.push_str(&format!(
            "safe stop after {} actions: {why}\n",
            r.actions
        )),
    }
    out
}
