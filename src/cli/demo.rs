//! `momagraph demo`: the main job on built-in data.
//!
//! The demo runs the whole Graph-then-Plan path on a handful of example
//! graphs embedded in the binary (so it runs from any directory): each graph
//! is validated and summarized, compiled into a verified PDDL task, solved
//! with the default search, and its plan is checked by the independent
//! validator and explained step by step as graph nodes and Q5 skills.

use clap::Args;
use momagraph_graph::json::parse_graph;
use momagraph_graph::validate::{Severity, has_errors, validate};
use momagraph_graph::view::GraphView;

use std::time::Duration;

use momagraph_pddl::format_cost;
use momagraph_planner::{Limits, Outcome, default_search, plan, validate_plan};

use crate::cli::output::{print_error, print_stdout};
use crate::cli::pipeline::{compile_text, explain_plan, meanings_as_comments};

/// Arguments of `momagraph demo`.
#[derive(Debug, Args)]
#[command(
    after_help = "For each built-in example graph (embedded in the binary): validates it and \
prints a summary (task, nodes, edges, functional relations), compiles it into a verified \
PDDL task (objects, actions, goal and how it was derived), plans with the default search, \
validates the plan independently and prints it with each step's graph nodes and Q5 skill. \
Exit status 0 when every built-in graph is valid and solved with a valid plan."
)]
pub struct DemoArgs {
    /// Time limit in seconds for each graph's planning.
    #[arg(long, value_name = "SECS", default_value_t = 10.0)]
    pub time_limit: f64,
}

/// The built-in example graphs: (file name, JSON text).
pub const BUILTIN_GRAPHS: &[(&str, &str)] = &[
    (
        "living_room_t1_turn_on_tv_remote.json",
        include_str!("../../examples/graphs/living_room_t1_turn_on_tv_remote.json"),
    ),
    (
        "kitchen_t1_open_fridge_handle.json",
        include_str!("../../examples/graphs/kitchen_t1_open_fridge_handle.json"),
    ),
    (
        "living_room_t1_turn_on_ceiling_light.json",
        include_str!("../../examples/graphs/living_room_t1_turn_on_ceiling_light.json"),
    ),
    (
        "bathroom_t2_fill_bathtub.json",
        include_str!("../../examples/graphs/bathroom_t2_fill_bathtub.json"),
    ),
    (
        "kitchen_t3_make_coffee.json",
        include_str!("../../examples/graphs/kitchen_t3_make_coffee.json"),
    ),
    (
        "kitchen_t4_light_burner_three_knobs.json",
        include_str!("../../examples/graphs/kitchen_t4_light_burner_three_knobs.json"),
    ),
    (
        "model_output_kitchen_t1_power_on_toaster.json",
        include_str!("../../examples/graphs/model_output_kitchen_t1_power_on_toaster.json"),
    ),
];

/// Runs the demo and returns the process exit code.
pub fn run(args: DemoArgs) -> u8 {
    let mut out = String::new();
    let mut invalid = 0;
    let mut solved = 0;
    for (name, text) in BUILTIN_GRAPHS {
        out.push_str(&format!("== {name}\n"));
        let g = match parse_graph(text) {
            Ok(g) => g,
            Err(e) => {
                out.push_str(&format!("  error: {e}\n"));
                invalid += 1;
                continue;
            }
        };
        let diags = validate(&g);
        let view = GraphView::new(&g);
        out.push_str(&format!("  task: {}\n", g.task_instruction));
        out.push_str(&format!(
            "  {} nodes ({} parts), {} edges, {} connected component(s)\n",
            g.nodes.len(),
            g.nodes.iter().filter(|n| n.part_of.is_some()).count(),
            g.edges.len(),
            view.connected_components().len()
        ));
        for e in &g.edges {
            if let Some(f) = e.functional {
                let hyp = match (e.hypothesis, e.confidence) {
                    (true, Some(c)) => format!(" (hypothesis, confidence {c})"),
                    (true, None) => " (hypothesis)".into(),
                    _ => String::new(),
                };
                out.push_str(&format!(
                    "  {} --{f}--> {}{hyp}\n",
                    e.object1.id, e.object2.id
                ));
            }
        }
        for d in &diags {
            out.push_str(&format!("  {d}\n"));
        }
        let warnings = diags
            .iter()
            .filter(|d| d.severity == Severity::Warning)
            .count();
        if has_errors(&diags) {
            invalid += 1;
            out.push_str("  invalid\n");
            continue;
        }
        out.push_str(&format!("  valid ({warnings} warning(s))\n"));
        match plan_graph(text, name, args.time_limit) {
            Ok(section) => {
                solved += 1;
                out.push_str(&section);
            }
            Err(e) => out.push_str(&format!("  error: {e}\n")),
        }
    }
    out.push_str(&format!(
        "\n{} of {} built-in graphs valid; {} compiled, solved and validated\n",
        BUILTIN_GRAPHS.len() - invalid,
        BUILTIN_GRAPHS.len(),
        solved
    ));
    if let Err(e) = print_stdout(&out) {
        print_error(&e);
        return 1;
    }
    if invalid == 0 && solved == BUILTIN_GRAPHS.len() {
        0
    } else {
        1
    }
}

/// Compiles, plans, validates and explains one graph; returns the text to print.
fn plan_graph(text: &str, name: &str, time_limit: f64) -> Result<String, String> {
    let task = compile_text(text, name).map_err(|_| "cannot compile (see above)".to_string())?;
    let c = &task.compiled;
    let mut out = String::from("  -- compiled task\n");
    for line in c.summary().lines() {
        out.push_str(&format!("  {line}\n"));
    }
    let config = default_search();
    let limits = Limits {
        time: Some(Duration::from_secs_f64(time_limit.max(0.0))),
        memory_bytes: None,
    };
    let outcome = plan(&c.domain, &c.problem, config, limits).map_err(|e| e.to_string())?;
    let Outcome::Solved { plan, cost, .. } = outcome else {
        return Err(match outcome {
            Outcome::Unsolvable { .. } => "the compiled task is unsolvable".to_string(),
            _ => format!("no plan within {time_limit} s"),
        });
    };
    let valid = validate_plan(&c.domain, &c.problem, &plan)
        .map_err(|e| format!("internal: the plan does not validate: {e}"))?;
    let unit = c.problem.metric.is_none();
    let cost = if unit { plan.steps.len() as f64 } else { cost };
    let meanings = explain_plan(c, &plan)?;
    out.push_str(&format!(
        "  -- plan ({}, {} steps, validated: cost {})\n",
        config.name,
        plan.steps.len(),
        format_cost(valid.cost)
    ));
    for line in plan.to_ipc(cost, unit).lines() {
        out.push_str(&format!("  {line}\n"));
    }
    for line in meanings_as_comments(&meanings).lines() {
        out.push_str(&format!("  {line}\n"));
    }
    Ok(out)
}
