//! `momagraph graph show|fmt`: look at a task scene graph.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use momagraph_graph::json::{load_graph, to_canonical_json};
use momagraph_graph::model::{NodeKind, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph_graph::view::GraphView;

use crate::cli::output::{print_error, print_stdout};

/// Arguments of `momagraph graph`.
#[derive(Debug, Args)]
pub struct GraphArgs {
    /// What to do with the graph.
    #[command(subcommand)]
    pub action: GraphAction,
}

/// The `graph` sub-verbs.
#[derive(Debug, Subcommand)]
pub enum GraphAction {
    /// Print a readable table of the graph's nodes and edges.
    Show {
        /// The graph file (annotation or model-output form).
        #[arg(value_name = "GRAPH.json")]
        graph: PathBuf,
    },
    /// Print the graph in canonical annotation-form JSON to stdout.
    Fmt {
        /// The graph file (annotation or model-output form).
        #[arg(value_name = "GRAPH.json")]
        graph: PathBuf,
    },
}

/// Runs `graph` and returns the process exit code.
pub fn run(args: GraphArgs) -> u8 {
    let (path, show) = match &args.action {
        GraphAction::Show { graph } => (graph, true),
        GraphAction::Fmt { graph } => (graph, false),
    };
    let g = match load_graph(path) {
        Ok(g) => g,
        Err(e) => {
            eprintln!("error: {}: {e}", path.display());
            return 1;
        }
    };
    let text = if show {
        show_table(&g)
    } else {
        to_canonical_json(&g)
    };
    match print_stdout(&text) {
        Ok(()) => 0,
        Err(e) => {
            print_error(&e);
            1
        }
    }
}

/// A one-line summary of a state (`power=on door=closed`), `-` when unknown.
pub fn state_summary(s: &NodeState) -> String {
    let mut parts = Vec::new();
    let on = |x: OnOff| if x == OnOff::On { "on" } else { "off" };
    if let Some(p) = s.power {
        parts.push(format!("power={}", on(p)));
    }
    if let Some(d) = s.door {
        parts.push(format!(
            "door={}",
            if d == OpenClosed::Open {
                "open"
            } else {
                "closed"
            }
        ));
    }
    if let Some(w) = s.water {
        parts.push(format!("water={}", on(w)));
    }
    if let Some(v) = &s.setting {
        parts.push(format!("setting={v}"));
    }
    if let Some(p) = s.plugged {
        parts.push(format!("plugged={p}"));
    }
    for (k, v) in &s.extra {
        parts.push(format!("{k}={v}"));
    }
    if parts.is_empty() {
        "-".into()
    } else {
        parts.join(" ")
    }
}

fn table(rows: &[Vec<String>]) -> String {
    let cols = rows.first().map_or(0, Vec::len);
    let widths: Vec<usize> = (0..cols)
        .map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for r in rows {
        let mut line = String::new();
        for (c, cell) in r.iter().enumerate() {
            if c + 1 == cols {
                line.push_str(cell);
            } else {
                let _ = write!(line, "{cell:<w$}  ", w = widths[c]);
            }
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The readable table printed by `graph show`.
pub fn show_table(g: &TaskGraph) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "task: {}", g.task_instruction);
    let _ = writeln!(
        out,
        "action type: {}   function type: {}",
        g.action_type.map_or("-", |a| a.as_str()),
        g.function_type.map_or("-", |f| f.as_str())
    );
    let _ = writeln!(out, "\nnodes ({}):", g.nodes.len());
    let mut rows = vec![vec![
        "id".to_string(),
        "label".into(),
        "kind".into(),
        "part_of".into(),
        "bbox center".into(),
        "state".into(),
    ]];
    for n in &g.nodes {
        rows.push(vec![
            n.id.clone(),
            n.label.clone(),
            if n.kind == NodeKind::Part {
                "part".into()
            } else {
                "object".into()
            },
            n.part_of.clone().unwrap_or_else(|| "-".into()),
            n.bbox.map_or("-".into(), |b| {
                format!(
                    "({:.2}, {:.2}, {:.2})",
                    b.center[0], b.center[1], b.center[2]
                )
            }),
            state_summary(&n.state),
        ]);
    }
    out.push_str(&table(&rows));
    let _ = writeln!(out, "\nedges ({}):", g.edges.len());
    let mut rows = vec![vec![
        "id".to_string(),
        "object1".into(),
        "functional".into(),
        "object2".into(),
        "spatial".into(),
        "touching".into(),
        "hypothesis".into(),
    ]];
    for e in &g.edges {
        let spatial: Vec<&str> = e.spatial.iter().map(|r| r.as_str()).collect();
        rows.push(vec![
            e.relation_id.clone(),
            e.object1.id.clone(),
            e.functional.map_or("-", |f| f.as_str()).to_string(),
            e.object2.id.clone(),
            if spatial.is_empty() {
                "-".into()
            } else {
                spatial.join(",")
            },
            e.is_touching.map_or("-".into(), |t| t.to_string()),
            match (e.hypothesis, e.confidence) {
                (true, Some(c)) => format!("yes ({c})"),
                (true, None) => "yes".into(),
                (false, Some(c)) => format!("no ({c})"),
                (false, None) => "-".into(),
            },
        ]);
    }
    out.push_str(&table(&rows));
    if let Some(goal) = &g.goal {
        let _ = writeln!(out, "\ngoal:");
        for s in goal {
            let _ = writeln!(out, "  {}: {}", s.node, state_summary(&s.state));
        }
    }
    let comps = GraphView::new(g).connected_components();
    if comps.len() > 1 {
        let _ = writeln!(out, "\nconnected components ({}):", comps.len());
        for c in comps {
            let _ = writeln!(out, "  {}", c.join(", "));
        }
    }
    out
}
