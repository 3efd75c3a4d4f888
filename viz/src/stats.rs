//! Dataset statistics of task scene graphs: what `momagraph stats` counts
//! and prints, and what [`crate::plots`] draws.
//!
//! A graph's room type and tier come from its file name,
//! `[model_output_]<room>_t<N>_<task>.json` (the naming of
//! `examples/graphs`); when the name does not follow it, the room is the
//! graph's `scene_id` without its trailing `_<number>` and the tier is
//! `unknown`. Relations are counted per edge (a functional relation once,
//! each spatial relation of the edge once); labels per node, as the reader
//! gives them, lowercased.

use std::path::{Path, PathBuf};

use indexmap::IndexMap;
use momagraph_graph::{ActionType, FunctionType, FunctionalRelation, SpatialRelation, TaskGraph};
use serde::Serialize;

use crate::error::VizError;

/// The expansion of the command line's inputs: files as given, folders
/// replaced by their `*.json` files (not recursive), sorted by name.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, VizError> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let rd = std::fs::read_dir(p).map_err(|source| VizError::Io {
                what: "list",
                path: p.clone(),
                source,
            })?;
            let mut files: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.is_file() && f.extension().is_some_and(|x| x == "json"))
                .collect();
            if files.is_empty() {
                return Err(VizError::NoGraphs(p.display().to_string()));
            }
            files.sort();
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// Reads one graph file.
pub fn read_graph(path: &Path) -> Result<TaskGraph, VizError> {
    momagraph_graph::json::load_graph(path).map_err(|e| VizError::Graph {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The room type and tier (`t1` ..) of a graph file.
pub fn room_and_tier(file: &Path, g: &TaskGraph) -> (String, String) {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let stem = stem.strip_prefix("model_output_").unwrap_or(&stem);
    let parts: Vec<&str> = stem.split('_').collect();
    let tier_at = parts.iter().position(|p| {
        p.len() == 2 && p.starts_with('t') && p[1..].chars().all(|c| c.is_ascii_digit())
    });
    if let Some(i) = tier_at.filter(|&i| i > 0) {
        return (parts[..i].join("_"), parts[i].to_string());
    }
    let room = g
        .scene_id
        .as_deref()
        .map_or("unknown".to_string(), |s| match s.rsplit_once('_') {
            Some((r, n)) if !r.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => r.to_string(),
            _ => s.to_string(),
        });
    (room, "unknown".to_string())
}

/// The size of one graph.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct GraphSize {
    /// The file.
    pub file: String,
    /// Its nodes.
    pub nodes: usize,
    /// Its edges.
    pub edges: usize,
}

/// The statistics of a set of graphs. Maps list every known value (zero
/// counts included) in canonical order; rooms, tiers and labels are
/// sorted by count, then name.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Graphs counted.
    pub graphs: usize,
    /// Nodes in all graphs.
    pub nodes: usize,
    /// Of those, parts (`kind: part` or `part_of`).
    pub parts: usize,
    /// Edges in all graphs.
    pub edges: usize,
    /// Of those, hypotheses.
    pub hypotheses: usize,
    /// Graphs per room type.
    pub rooms: IndexMap<String, usize>,
    /// Graphs per tier.
    pub tiers: IndexMap<String, usize>,
    /// Graphs per action type (rows of the heat map, `none` last).
    pub action_types: Vec<String>,
    /// Graphs per function type (columns of the heat map, `none` last).
    pub function_types: Vec<String>,
    /// `action_function[a][f]`: graphs with action type `a` and function type `f`.
    pub action_function: Vec<Vec<usize>>,
    /// Edges per functional relation (`none`: spatial only).
    pub functional: IndexMap<String, usize>,
    /// Edges per spatial relation.
    pub spatial: IndexMap<String, usize>,
    /// Nodes per label, most frequent first.
    pub labels: IndexMap<String, usize>,
    /// Each graph's size, in input order.
    pub sizes: Vec<GraphSize>,
}

fn section<'a>(out: &mut String, title: &str, rows: impl Iterator<Item = (&'a str, usize)>) {
    out.push_str(&format!("\n{title}\n"));
    for (k, v) in rows {
        out.push_str(&format!("  {k:<24} {v:>5}\n"));
    }
}

fn pairs(m: &IndexMap<String, usize>) -> impl Iterator<Item = (&str, usize)> {
    m.iter().map(|(k, v)| (k.as_str(), *v))
}

fn sorted(m: IndexMap<String, usize>) -> IndexMap<String, usize> {
    let mut v: Vec<(String, usize)> = m.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v.into_iter().collect()
}

impl Stats {
    /// Counts the graphs, each with its file name.
    pub fn collect(graphs: &[(PathBuf, TaskGraph)]) -> Stats {
        let mut action_types: Vec<String> =
            ActionType::ALL.iter().map(|a| a.as_str().into()).collect();
        action_types.push("none".into());
        let mut function_types: Vec<String> = FunctionType::ALL
            .iter()
            .map(|a| a.as_str().into())
            .collect();
        function_types.push("none".into());
        let mut functional: IndexMap<String, usize> = FunctionalRelation::ALL
            .iter()
            .map(|f| (f.as_str().to_string(), 0))
            .collect();
        functional.insert("none".into(), 0);
        let mut s = Stats {
            graphs: graphs.len(),
            nodes: 0,
            parts: 0,
            edges: 0,
            hypotheses: 0,
            rooms: IndexMap::new(),
            tiers: IndexMap::new(),
            action_function: vec![vec![0; function_types.len()]; action_types.len()],
            action_types,
            function_types,
            functional,
            spatial: SpatialRelation::ALL
                .iter()
                .map(|f| (f.as_str().to_string(), 0))
                .collect(),
            labels: IndexMap::new(),
            sizes: Vec::new(),
        };
        for (file, g) in graphs {
            let (room, tier) = room_and_tier(file, g);
            *s.rooms.entry(room).or_insert(0) += 1;
            *s.tiers.entry(tier).or_insert(0) += 1;
            let a = g
                .action_type
                .and_then(|a| ActionType::ALL.iter().position(|x| *x == a))
                .unwrap_or(ActionType::ALL.len());
            let f = g
                .function_type
                .and_then(|f| FunctionType::ALL.iter().position(|x| *x == f))
                .unwrap_or(FunctionType::ALL.len());
            s.action_function[a][f] += 1;
            s.nodes += g.nodes.len();
            s.parts += g
                .nodes
                .iter()
                .filter(|n| n.kind == momagraph_graph::NodeKind::Part || n.part_of.is_some())
                .count();
            s.edges += g.edges.len();
            s.hypotheses += g.edges.iter().filter(|e| e.hypothesis).count();
            for n in &g.nodes {
                *s.labels.entry(n.label.trim().to_lowercase()).or_insert(0) += 1;
            }
            for e in &g.edges {
                let key = e.functional.map_or("none", |f| f.as_str());
                *s.functional.entry(key.to_string()).or_insert(0) += 1;
                for r in &e.spatial {
                    *s.spatial.entry(r.as_str().to_string()).or_insert(0) += 1;
                }
            }
            s.sizes.push(GraphSize {
                file: file.file_name().map_or_else(
                    || file.display().to_string(),
                    |n| n.to_string_lossy().into(),
                ),
                nodes: g.nodes.len(),
                edges: g.edges.len(),
            });
        }
        s.rooms = sorted(std::mem::take(&mut s.rooms));
        let mut tiers: Vec<(String, usize)> = std::mem::take(&mut s.tiers).into_iter().collect();
        tiers.sort();
        s.tiers = tiers.into_iter().collect();
        s.labels = sorted(std::mem::take(&mut s.labels));
        s
    }

    /// The `top` most frequent labels.
    pub fn top_labels(&self, top: usize) -> Vec<(&str, usize)> {
        self.labels
            .iter()
            .take(top)
            .map(|(k, v)| (k.as_str(), *v))
            .collect()
    }

    /// (min, mean, max) of a per-graph count.
    pub fn spread(&self, f: impl Fn(&GraphSize) -> usize) -> (usize, f64, usize) {
        let v: Vec<usize> = self.sizes.iter().map(f).collect();
        let min = v.iter().copied().min().unwrap_or(0);
        let max = v.iter().copied().max().unwrap_or(0);
        let mean = if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<usize>() as f64 / v.len() as f64
        };
        (min, mean, max)
    }

    /// The tables for people: one section per statistic, one `name count`
    /// row a line; `top` labels.
    pub fn table(&self, top: usize) -> String {
        let mut out = String::new();
        out.push_str(&format!(
            "graphs {}\nnodes {} (parts {})\nedges {} (hypotheses {})\n",
            self.graphs, self.nodes, self.parts, self.edges, self.hypotheses
        ));
        let (a, b, c) = self.spread(|g| g.nodes);
        out.push_str(&format!("nodes per graph: min {a}, mean {b:.1}, max {c}\n"));
        let (a, b, c) = self.spread(|g| g.edges);
        out.push_str(&format!("edges per graph: min {a}, mean {b:.1}, max {c}\n"));
        section(&mut out, "room types (graphs)", pairs(&self.rooms));
        section(&mut out, "tiers (graphs)", pairs(&self.tiers));
        section(
            &mut out,
            "functional relations (edges)",
            pairs(&self.functional),
        );
        section(&mut out, "spatial relations (edges)", pairs(&self.spatial));
        section(
            &mut out,
            &format!("object labels (nodes, top {top} of {})", self.labels.len()),
            self.top_labels(top).into_iter(),
        );
        out.push_str("\naction type x function type (graphs)\n");
        let short = |s: &str| s.chars().take(10).collect::<String>();
        out.push_str(&format!("  {:<10}", ""));
        for f in &self.function_types {
            out.push_str(&format!(" {:>10}", short(f)));
        }
        out.push('\n');
        for (a, row) in self.action_types.iter().zip(&self.action_function) {
            out.push_str(&format!("  {a:<10}"));
            for v in row {
                out.push_str(&format!(" {v:>10}"));
            }
            out.push('\n');
        }
        out
    }
}
