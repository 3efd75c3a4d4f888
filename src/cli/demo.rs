//! `momagraph demo`: the main job on built-in data.
//!
//! The demo runs the whole Graph-then-Plan path on a handful of example
//! graphs embedded in the binary (so it runs from any directory): each graph
//! is validated and summarized, compiled into a verified PDDL task, solved
//! with the default search, and its plan is checked by the independent
//! validator and explained step by step as graph nodes and Q5 skills.
//! Then the closed loop on the simulator: the several-knobs stove task
//! (the true knob is the third most likely) and the TV task with the
//! remote missing, each executed, observed, updated and re-planned.

use clap::Args;
use momagraph::pipeline::{Solution, meanings_as_comments, prepare};
use momagraph_graph::json::parse_graph;
use momagraph_graph::validate::{Severity, has_errors, validate};
use momagraph_graph::view::GraphView;
use serde_json::{Value, json};

use std::time::Duration;

use momagraph_pddl::format_cost;
use momagraph_planner::{Limits, default_search};

use crate::cli::output::{emit, print_error, print_stdout};
use crate::cli::plan::{positive_seconds, steps_json};
use crate::cli::run::{report_json, report_text};
use momagraph::skills::{Report, RunConfig, SimConfig, Simulator, World};

/// Arguments of `momagraph demo`.
#[derive(Debug, Args)]
#[command(
    after_help = "For each built-in example graph (embedded in the binary): validates it and \
prints a summary (task, nodes, edges, functional relations), compiles it into a verified \
PDDL task (objects, actions, goal and how it was derived), plans with the default search, \
validates the plan independently and prints it with each step's graph nodes and Q5 skill. \
Then runs the closed loop on the household simulator for the several-knobs stove task and \
the TV task with the remote missing. \
Exit status 0 when every built-in graph is valid and solved with a valid plan and every \
closed-loop run reaches its goal."
)]
pub struct DemoArgs {
    /// Time limit in seconds for each graph's planning.
    #[arg(long, value_name = "SECS", default_value_t = 10.0, value_parser = positive_seconds)]
    pub time_limit: f64,
    /// Print one JSON object: each graph's validation, compilation and plan.
    #[arg(long)]
    pub json: bool,
    /// A rerun recording of every plan (under `plans/NAME`) and closed loop
    /// (under `loops/NAME`).
    #[command(flatten)]
    pub record: crate::cli::viz::RecordArgs,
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

/// The built-in closed-loop tasks: (name, belief graph, world file).
pub const BUILTIN_LOOPS: &[(&str, &str, &str)] = &[
    (
        "kitchen_t4_true_knob_third",
        include_str!("../../examples/worlds/beliefs/kitchen_t4_light_burner_four_knobs.json"),
        include_str!("../../examples/worlds/kitchen_t4_true_knob_third.json"),
    ),
    (
        "living_room_t4_remote_missing_use_button",
        include_str!(
            "../../examples/worlds/beliefs/living_room_t4_turn_on_tv_remote_or_button.json"
        ),
        include_str!("../../examples/worlds/living_room_t4_remote_missing_use_button.json"),
    ),
];

/// Runs one built-in closed loop on the simulator (fail rate 0, seed 0).
fn run_loop(name: &str, belief: &str, world: &str) -> Result<Report, String> {
    let g = parse_graph(belief).map_err(|e| format!("{name}: {e}"))?;
    let world = World::parse(world, name).map_err(|e| e.to_string())?;
    world.check_against(&g).map_err(|e| e.to_string())?;
    let mut sim = Simulator::new(world, SimConfig::default());
    momagraph::skills::run(g, name, &mut sim, &RunConfig::default()).map_err(|e| e.to_string())
}

/// Runs the demo and returns the process exit code.
pub fn run(args: DemoArgs) -> u8 {
    let mut out = String::new();
    let mut entries: Vec<Value> = Vec::new();
    let mut invalid = 0;
    let mut solved = 0;
    let mut stories = Vec::new();
    for (name, text) in BUILTIN_GRAPHS {
        out.push_str(&format!("== {name}\n"));
        let g = match parse_graph(text) {
            Ok(g) => g,
            Err(e) => {
                out.push_str(&format!("  error: {e}\n"));
                entries.push(json!({"graph": name, "valid": false, "error": e.to_string()}));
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
        let mut entry = json!({
            "graph": name,
            "task": g.task_instruction,
            "nodes": g.nodes.len(),
            "edges": g.edges.len(),
            "valid": !has_errors(&diags),
            "diagnostics": diags,
        });
        if has_errors(&diags) {
            invalid += 1;
            out.push_str("  invalid\n");
            entries.push(entry);
            continue;
        }
        out.push_str(&format!("  valid ({warnings} warning(s))\n"));
        let record = args.record.wanted().then_some(&mut stories);
        match plan_graph(g, name, args.time_limit, &mut entry, record) {
            Ok(section) => {
                solved += 1;
                out.push_str(&section);
            }
            Err(e) => {
                out.push_str(&format!("  error: {e}\n"));
                entry["error"] = json!(e);
            }
        }
        entries.push(entry);
    }
    out.push_str(&format!(
        "\n{} of {} built-in graphs valid; {} compiled, solved and validated\n",
        BUILTIN_GRAPHS.len() - invalid,
        BUILTIN_GRAPHS.len(),
        solved
    ));
    let mut loops: Vec<Value> = Vec::new();
    let mut loops_ok = 0;
    let mut reports = Vec::new();
    for (name, belief, world) in BUILTIN_LOOPS {
        out.push_str(&format!("\n== closed loop: {name}\n"));
        match run_loop(name, belief, world) {
            Ok(r) => {
                loops_ok += usize::from(r.success);
                for line in report_text(&r).lines() {
                    out.push_str(&format!("  {line}\n"));
                }
                let mut v = report_json(&r);
                v["world"] = json!(name);
                loops.push(v);
                reports.push((*name, r));
            }
            Err(e) => {
                out.push_str(&format!("  error: {e}\n"));
                loops.push(json!({"world": name, "error": e}));
            }
        }
    }
    out.push_str(&format!(
        "\n{loops_ok} of {} closed-loop runs reached their goal\n",
        BUILTIN_LOOPS.len()
    ));
    let ok = invalid == 0 && solved == BUILTIN_GRAPHS.len() && loops_ok == BUILTIN_LOOPS.len();
    if args.record.wanted() {
        stories.extend(reports.iter().map(|(name, r)| {
            momagraph_viz::scene::run_story_of(r, name).under(&format!("loops/{name}"))
        }));
        match crate::cli::viz::write(&args.record, &stories, "demo") {
            Ok(done) if !args.json => out.push_str(&format!("\n{}", done.text())),
            Ok(_) => {}
            Err(f) => return f.report(args.json),
        }
    }
    if args.json {
        let code = emit(
            true,
            || {
                json!({
                    "status": if ok { "solved" } else { "failed" },
                    "graphs": entries,
                    "valid": BUILTIN_GRAPHS.len() - invalid,
                    "solved": solved,
                    "total": BUILTIN_GRAPHS.len(),
                    "loops": loops,
                })
            },
            String::new,
        );
        return if ok { code } else { 1 };
    }
    if let Err(e) = print_stdout(&out) {
        print_error(&e);
        return 1;
    }
    if ok { 0 } else { 1 }
}

/// Compiles, plans, validates and explains one graph; returns the text to
/// print and fills `entry` (the graph's JSON report).
fn plan_graph(
    g: momagraph_graph::TaskGraph,
    name: &str,
    time_limit: f64,
    entry: &mut Value,
    record: Option<&mut Vec<momagraph_viz::Story>>,
) -> Result<String, String> {
    let mut prepared = prepare(g, name).map_err(|e| {
        let mut msg = format!("cannot compile {name}");
        if let Some(c) = std::error::Error::source(&e) {
            msg.push_str(&format!(": {c}"));
        }
        msg
    })?;
    let c = &prepared.compiled;
    entry["compiled"] = crate::cli::compile::summary_json(c);
    let mut out = String::from("  -- compiled task\n");
    for line in c.summary().lines() {
        out.push_str(&format!("  {line}\n"));
    }
    let config = default_search();
    let limits = Limits {
        time: Some(Duration::from_secs_f64(time_limit)),
        memory_bytes: None,
    };
    let s = match prepared.solve(config, limits).map_err(|e| e.to_string())? {
        Solution::Solved(s) => s,
        Solution::Unsolvable { .. } => return Err("the compiled task is unsolvable".to_string()),
        Solution::LimitReached { .. } => return Err(format!("no plan within {time_limit} s")),
    };
    if let Some(stories) = record {
        let texts: Vec<String> = s.plan.steps.iter().map(ToString::to_string).collect();
        let story =
            momagraph_viz::plan_story(&prepared.graph, &prepared.compiled.trace, &s.steps, &texts);
        stories.push(story.under(&format!("plans/{}", name.trim_end_matches(".json"))));
    }
    entry["plan"] = json!({
        "search": config.name,
        "steps": steps_json(&s.steps),
        "actions": s.plan.steps.iter().map(|st| st.to_string()).collect::<Vec<_>>(),
        "cost": s.cost,
        "unit_cost": s.unit_cost,
    });
    out.push_str(&format!(
        "  -- plan ({}, {} steps, validated: cost {})\n",
        config.name,
        s.plan.steps.len(),
        format_cost(s.cost)
    ));
    for line in s.plan.to_ipc(s.cost, s.unit_cost).lines() {
        out.push_str(&format!("  {line}\n"));
    }
    for line in meanings_as_comments(&s.steps).lines() {
        out.push_str(&format!("  {line}\n"));
    }
    Ok(out)
}
