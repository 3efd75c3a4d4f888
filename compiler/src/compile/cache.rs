//! Re-planning on a big graph: the structure-only work of a compilation,
//! kept between compilations of graphs with the same structure.
//!
//! A closed loop compiles its belief graph again after every update, and a
//! typical update sets a few node states. Much of a compilation reads only
//! the graph's *structure*: its nodes' ids, labels, kinds, `part_of` links
//! and boxes, and its edges. That is `Structure`:
//!
//! | kept | phase | reads |
//! |---|---|---|
//! | node index, categories, PDDL types | `phases::NodeFacts` | ids, labels, kinds, edges |
//! | edge classification, its fluents and pairings | `phases::edges`, `phases::fluents` | edges, `part_of`, categories, types |
//! | the focus's index of the used edges by target | `focus::FocusIndex` | the classification, `part_of` |
//! | the place partition | `places::partition` | `part_of`, spatial relations, `is_touching`, boxes |
//! | the whole task's place graph and the ways found on it | `phases::costs::PlaceMemo` | the partition's positions of the whole task's places, `default_distance_dm` |
//! | the trace's functional edges and unknown labels | `rules` | edges, labels, categories |
//!
//! Everything else is computed again on every compilation, from the node
//! states, the goal (explicit or derived from the instruction) and the
//! options (what the robot holds and where it stands): the goal, the task
//! focus (its worklist runs over the kept index), the objects, places and
//! their names, the schemas, the init facts, the travel costs between the
//! task's places (read from the kept searches), the trace, and
//! verification. The compiled output is the one-shot compiler's
//! ([`super::compile_with`] runs the same code over a fresh `Structure`):
//! `tests/recompile.rs` checks that on generated houses under random state
//! and structure updates.
//!
//! # When the kept structure is used
//!
//! [`Recompiler::compile`] compares the new graph's structural fields with
//! those of the graph the structure was built from (one pass, no
//! allocation) and builds it again when any differs: a node or edge added,
//! removed or reordered, a label, kind, `part_of` link or box changed, an
//! edge's relations, confidence or hypothesis flag changed. Node states,
//! `extra` fields (a node marked missing drops its edges, which is a
//! structural change; failed attempts on an edge are read by no phase) and
//! the top-level task fields are not structure.
//!
//! [`Recompiler::compile_after`] skips the comparison when the caller knows
//! that only node states changed since the last graph it was given
//! ([`Delta::States`], e.g. from the graph update's record): a re-plan
//! then does no pass over the whole graph's structure.

use momagraph_graph::{Delta, Edge, Node, TaskGraph};

use super::focus::FocusIndex;
use super::phases::costs::PlaceMemo;
use super::phases::edges::{self, Edges};
use super::phases::fluents::{self, Fluents};
use super::phases::{Cx, NodeFacts};
use super::places::{self, Partition};
use super::trace::UnknownLabel;
use super::{CompileError, CompileOptions, Compiled};

/// The structure-only findings of a compilation of one graph.
#[derive(Debug)]
pub(crate) struct Structure {
    /// Node index, categories, types.
    pub facts: NodeFacts,
    /// The classification of every functional edge.
    pub edges: Edges,
    /// The fluents of the used edges (the goal derivation's).
    pub fluents: Fluents,
    /// The used `pair_with` edges.
    pub pairs: Vec<(usize, usize)>,
    /// The focus's index (built on the first focused compilation).
    pub focus: Option<FocusIndex>,
    /// The place partition.
    pub part: std::sync::Arc<Partition>,
    /// The functional edges' relation ids (the trace's).
    pub functional_edges: Vec<String>,
    /// The labels the category table does not know (the trace's).
    pub unknown_labels: Vec<UnknownLabel>,
    /// The whole task's place graph and its searches.
    pub places: PlaceMemo,
}

impl Structure {
    /// The structure-only findings for `graph`; `keep` keeps every search
    /// over the place graph for later compilations.
    pub fn new(graph: &TaskGraph, keep: bool) -> Result<Structure, CompileError> {
        let facts = NodeFacts::new(graph)?;
        // No phase kept here reads the options.
        let opts = CompileOptions::default();
        let cx = Cx::with(graph, &opts, &facts);
        let edges = edges::classify(&cx);
        let fluents = fluents::collect(&edges.uses);
        let pairs = fluents::pairs(&edges.uses);
        let part = std::sync::Arc::new(places::partition(graph, &facts.index));
        let functional_edges = graph
            .edges
            .iter()
            .filter(|e| e.functional.is_some())
            .map(|e| e.relation_id.clone())
            .collect();
        let unknown_labels = cx.unknown_labels();
        Ok(Structure {
            edges,
            fluents,
            pairs,
            focus: None,
            part,
            functional_edges,
            unknown_labels,
            places: if keep {
                PlaceMemo::kept()
            } else {
                PlaceMemo::default()
            },
            facts,
        })
    }
}

/// Compiles `graph` with `opts` over `s`, the structure-only findings for
/// it, and verifies the result; a focused task that fails verification is
/// compiled whole (as [`super::compile_with`]).
pub(crate) fn compile_in(
    graph: &TaskGraph,
    opts: &CompileOptions,
    s: &mut Structure,
) -> Result<Compiled, CompileError> {
    let (domain, problem, trace, focus) = super::rules::build_in(graph, opts, s)?;
    let focused = focus
        .as_ref()
        .is_some_and(super::FocusReport::left_out_anything);
    let mut c = Compiled {
        domain,
        problem,
        trace,
        report: None,
        focus,
    };
    if opts.verify {
        match super::verify(&c) {
            Ok(r) => c.report = Some(r),
            Err(_) if focused => return compile_in(graph, &opts.unfocused(), s),
            Err(e) => return Err(e.into()),
        }
    }
    Ok(c)
}

/// How often a [`Recompiler`] used its kept structure.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecompileStats {
    /// Compilations that used the kept structure.
    pub reused: usize,
    /// Compilations that built it (the first, and after a structural change).
    pub rebuilt: usize,
}

/// A compiler for successive versions of one graph (a closed loop's
/// belief): [`super::compile_with`]'s result, with the structure-only work
/// kept between compilations of graphs with the same structure (module
/// docs).
#[derive(Debug, Default)]
pub struct Recompiler {
    /// The graph the structure was built from (its structural fields are
    /// compared; its states may be older) and the structure.
    kept: Option<(TaskGraph, Structure)>,
    stats: RecompileStats,
}

impl Recompiler {
    /// A recompiler that keeps nothing yet.
    pub fn new() -> Recompiler {
        Recompiler::default()
    }

    /// [`super::compile_with`]`(graph, opts)`, over the kept structure when
    /// `graph` has the structure of the graph it was built from (checked).
    pub fn compile(
        &mut self,
        graph: &TaskGraph,
        opts: &CompileOptions,
    ) -> Result<Compiled, CompileError> {
        self.compile_after(graph, opts, &Delta::Unknown)
    }

    /// [`Recompiler::compile`], told what changed since the last graph this
    /// recompiler was given: with [`Delta::States`] (only node states and
    /// top-level task fields changed) the kept structure is used without
    /// comparing the graphs. A wrong delta gives a wrong task.
    pub fn compile_after(
        &mut self,
        graph: &TaskGraph,
        opts: &CompileOptions,
        delta: &Delta,
    ) -> Result<Compiled, CompileError> {
        let reuse = match (&self.kept, delta) {
            (None, _) => false,
            (Some(_), Delta::States(_)) => true,
            (Some((old, _)), Delta::Unknown) => same_structure(old, graph),
        };
        if !reuse {
            self.kept = None;
            let s = Structure::new(graph, true)?;
            self.kept = Some((graph.clone(), s));
            self.stats.rebuilt += 1;
        } else {
            self.stats.reused += 1;
        }
        let Some((_, s)) = self.kept.as_mut() else {
            unreachable!("the structure was kept above")
        };
        compile_in(graph, opts, s)
    }

    /// How often the kept structure was used.
    pub fn stats(&self) -> RecompileStats {
        self.stats
    }

    /// Forgets the kept structure: the next compilation builds it.
    pub fn clear(&mut self) {
        self.kept = None;
    }
}

/// Whether two graphs have the same structure: the same nodes (ids,
/// labels, kinds, `part_of`, boxes) and edges (everything but `extra`), in
/// the same order.
pub fn same_structure(a: &TaskGraph, b: &TaskGraph) -> bool {
    let node = |x: &Node, y: &Node| {
        x.id == y.id
            && x.label == y.label
            && x.kind == y.kind
            && x.part_of == y.part_of
            && x.bbox == y.bbox
    };
    let edge = |x: &Edge, y: &Edge| {
        x.relation_id == y.relation_id
            && x.functional == y.functional
            && x.object1 == y.object1
            && x.object2 == y.object2
            && x.spatial == y.spatial
            && x.is_touching == y.is_touching
            && x.confidence == y.confidence
            && x.hypothesis == y.hypothesis
    };
    a.nodes.len() == b.nodes.len()
        && a.edges.len() == b.edges.len()
        && a.nodes.iter().zip(&b.nodes).all(|(x, y)| node(x, y))
        && a.edges.iter().zip(&b.edges).all(|(x, y)| edge(x, y))
}
