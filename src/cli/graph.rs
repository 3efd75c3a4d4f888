//! `momagraph graph show|fmt`: look at a task scene graph.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use momagraph_graph::json::{load_graph, parse_graph, to_canonical_json};
use momagraph_graph::model::{NodeKind, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph_graph::validate::Diagnostic;
use momagraph_graph::view::GraphView;

use crate::cli::output::{Failure, emit, input_name, is_stdin, read_input};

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
    ///
    /// Values the reader could not understand (an unknown relation, a
    /// misspelt state) are marked `?` in the table and listed below it with
    /// their JSON paths (as the reader recorded them); `momagraph validate`
    /// reports them too.
    Show {
        /// The graph file (annotation or model-output form); `-` reads standard input.
        #[arg(value_name = "GRAPH.json")]
        graph: PathBuf,
        /// Print one JSON object (the canonical graph, its connected
        /// components and the values not understood) instead of tables; errors too.
        #[arg(long)]
        json: bool,
    },
    /// Print the graph in canonical annotation-form JSON to stdout.
    Fmt {
        /// The graph file (annotation or model-output form); `-` reads standard input.
        #[arg(value_name = "GRAPH.json")]
        graph: PathBuf,
    },
}

/// Runs `graph` and returns the process exit code.
pub fn run(args: GraphArgs) -> u8 {
    let (path, show, json) = match &args.action {
        GraphAction::Show { graph, json } => (graph, true, *json),
        GraphAction::Fmt { graph } => (graph, false, false),
    };
    let g = match read_graph(path) {
        Ok(g) => g,
        Err(f) => return f.report(json),
    };
    if !show {
        return emit(false, || serde_json::Value::Null, || to_canonical_json(&g));
    }
    let unclear = not_understood(&g);
    emit(
        json,
        || {
            let graph: serde_json::Value =
                serde_json::from_str(&to_canonical_json(&g)).unwrap_or(serde_json::Value::Null);
            serde_json::json!({
                "graph": graph,
                "components": GraphView::new(&g).connected_components(),
                "not_understood": unclear,
            })
        },
        || show_table(&g, &unclear),
    )
}

/// Reads the graph at `path` (`-`: standard input).
fn read_graph(path: &Path) -> Result<TaskGraph, Failure> {
    let name = input_name(path);
    let loaded = if is_stdin(path) {
        parse_graph(&read_input(path, "graph")?)
    } else {
        load_graph(path)
    };
    loaded.map_err(|e| {
        Failure::new(1, "unreadable-graph", format!("{name}: {e}"))
            .at(name.clone())
            .with_diagnostics(&name, Vec::new())
    })
}

/// The values the reader could not understand (unknown vocabulary, values
/// of the wrong type or shape), as it recorded them with their JSON paths.
pub fn not_understood(g: &TaskGraph) -> Vec<Diagnostic> {
    g.uninterpreted
        .iter()
        .flat_map(|(_, problems)| problems.iter().cloned())
        .collect()
}

/// Whether a diagnostic path is at or below `prefix` (`edges[0]` covers
/// `edges[0].spatial_relations[1]`, not `edges[01]`).
fn under(path: &str, prefix: &str) -> bool {
    path.strip_prefix(prefix)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('.') || rest.starts_with('['))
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

/// Marks a table cell whose value was not understood: `?` alone for an
/// absent value, else the value followed by `?`.
fn mark(cell: String, unclear: bool) -> String {
    match (unclear, cell.as_str()) {
        (false, _) => cell,
        (true, "-") => "?".into(),
        (true, _) => format!("{cell} ?"),
    }
}

/// The readable table printed by `graph show`; cells holding a value listed
/// in `unclear` are marked `?` and the values are listed at the end.
pub fn show_table(g: &TaskGraph, unclear: &[Diagnostic]) -> String {
    let bad = |path: String| unclear.iter().any(|d| under(&d.path, &path));
    let mut out = String::new();
    let _ = writeln!(out, "task: {}", g.task_instruction);
    let _ = writeln!(
        out,
        "action type: {}   function type: {}",
        mark(
            g.action_type.map_or("-", |a| a.as_str()).to_string(),
            bad("action_type".into())
        ),
        mark(
            g.function_type.map_or("-", |f| f.as_str()).to_string(),
            bad("function_type".into())
        )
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
    for (i, n) in g.nodes.iter().enumerate() {
        let at = |field: &str| bad(format!("nodes[{i}].{field}"));
        rows.push(vec![
            n.id.clone(),
            n.label.clone(),
            mark(
                if n.kind == NodeKind::Part {
                    "part".into()
                } else {
                    "object".into()
                },
                at("kind"),
            ),
            n.part_of.clone().unwrap_or_else(|| "-".into()),
            mark(
                n.bbox.map_or("-".into(), |b| {
                    format!(
                        "({:.2}, {:.2}, {:.2})",
                        b.center[0], b.center[1], b.center[2]
                    )
                }),
                at("bbox"),
            ),
            mark(state_summary(&n.state), at("state")),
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
    for (i, e) in g.edges.iter().enumerate() {
        let at = |field: &str| bad(format!("edges[{i}].{field}"));
        let spatial: Vec<&str> = e.spatial.iter().map(|r| r.as_str()).collect();
        rows.push(vec![
            e.relation_id.clone(),
            e.object1.id.clone(),
            mark(
                e.functional.map_or("-", |f| f.as_str()).to_string(),
                at("functional_relationship"),
            ),
            e.object2.id.clone(),
            mark(
                if spatial.is_empty() {
                    "-".into()
                } else {
                    spatial.join(",")
                },
                at("spatial_relations"),
            ),
            mark(
                e.is_touching.map_or("-".into(), |t| t.to_string()),
                at("is_touching"),
            ),
            mark(
                match (e.hypothesis, e.confidence) {
                    (true, Some(c)) => format!("yes ({c})"),
                    (true, None) => "yes".into(),
                    (false, Some(c)) => format!("no ({c})"),
                    (false, None) => "-".into(),
                },
                at("confidence") || at("hypothesis"),
            ),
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
    if !unclear.is_empty() {
        let _ = writeln!(out, "\nnot understood ({}), marked ?:", unclear.len());
        for d in unclear {
            let _ = writeln!(out, "  {}: {}", d.path, d.message);
        }
    }
    out
}
