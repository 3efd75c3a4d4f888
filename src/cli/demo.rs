//! `momagraph demo`: the main job on built-in data.
//!
//! For now the demo validates and summarizes a handful of example graphs
//! embedded in the binary (so it runs from any directory); compiling and
//! planning them joins as the pipeline lands.

use clap::Args;
use momagraph_graph::json::parse_graph;
use momagraph_graph::validate::{Severity, has_errors, validate};
use momagraph_graph::view::GraphView;

use crate::cli::output::{print_error, print_stdout};

/// Arguments of `momagraph demo`.
#[derive(Debug, Args)]
#[command(
    after_help = "Parses and validates each built-in example graph (embedded in the binary), \
then prints a summary (task, nodes, edges, functional relations, diagnostics). \
Exit status 0 when every built-in graph is valid."
)]
pub struct DemoArgs {}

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
pub fn run(_args: DemoArgs) -> u8 {
    let mut out = String::new();
    let mut invalid = 0;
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
        } else {
            out.push_str(&format!("  valid ({warnings} warning(s))\n"));
        }
    }
    out.push_str(&format!(
        "\n{} of {} built-in graphs valid\n",
        BUILTIN_GRAPHS.len() - invalid,
        BUILTIN_GRAPHS.len()
    ));
    if let Err(e) = print_stdout(&out) {
        print_error(&e);
        return 1;
    }
    if invalid == 0 { 0 } else { 1 }
}
