//! Compilation of task scene graphs into verified PDDL.
//!
//! [`compile`] turns a [`TaskGraph`] into a PDDL [`Domain`] and [`Problem`]
//! plus a [`Trace`] that maps every action schema, object and init fact back
//! to graph nodes and edges, and runs [`verify()`] on the result. The rules
//! are documented, each with a small graph and the PDDL it compiles to, in
//! `domains/README.md`; the domain knowledge (schema templates, category
//! table, skill mapping) is data under `domains/`, embedded at build time.
//!
//! **API boundary:** [`compile`], [`compile_with`], [`Compiled`], [`map_back`],
//! [`Recompiler`] (the re-planning cache of [`cache`])
//! and the re-exported error, trace and verification types are the API;
//! the public modules `state` (node states to init facts, for executors),
//! `trace`, `goal`, `refer`, `names`, `ground` and `verify` expose the parts
//! other crates use. The phases, the rules driver, the knowledge tables,
//! categories, places and the ADL view are internal.

mod adl;
pub mod cache;
mod categories;
pub mod depots;
pub mod focus;
pub mod goal;
pub mod ground;
pub(crate) mod knowledge;
pub mod names;
mod phases;
mod places;
pub mod refer;
mod rules;
pub mod state;
pub mod trace;
pub mod verify;

use std::io;
use std::path::Path;

use momagraph_graph::TaskGraph;

use crate::pddl::{Domain, Problem};

pub use cache::{RecompileStats, Recompiler};
pub use focus::FocusReport;
pub use goal::GoalError;
pub use knowledge::KnowledgeError;
pub use momagraph_household::{Fluent, Intent, Predicate, Skill};
pub use rules::DOMAIN_NAME;
pub use trace::{
    FactSource, GoalFact, GoalSource, MapBackError, ObjectType, Rule, StepMeaning, Trace, map_back,
};
pub use verify::{VerifyError, VerifyReport, verify};

/// Node id → node index, as the phases look nodes up.
pub type NodeIndex = rustc_hash::FxHashMap<Box<str>, usize>;

/// Options of a compilation.
#[derive(Debug, Clone, PartialEq)]
pub struct CompileOptions {
    /// `:action-costs` with distances: `None` = when the graph has boxes.
    pub action_costs: Option<bool>,
    /// Travel cost (decimetres) between places whose position is unknown.
    pub default_distance_dm: u32,
    /// Run [`verify()`] on the result (on by default).
    pub verify: bool,
    /// Compile only what the goal needs ([`focus`]; on by default). A
    /// focused task that fails verification is compiled whole instead.
    pub focus: bool,
    /// Nodes the task keeps as objects, seeds of the focus (what the robot
    /// holds when re-planning). Ids the graph lacks are ignored.
    pub keep: Vec<String>,
    /// Nodes at the robot's place: the task keeps a place for them, seeds
    /// of the focus (where the robot stands when re-planning).
    pub stand: Vec<String>,
}

impl Default for CompileOptions {
    fn default() -> Self {
        CompileOptions {
            action_costs: None,
            default_distance_dm: 30,
            verify: true,
            focus: true,
            keep: Vec::new(),
            stand: Vec::new(),
        }
    }
}

/// A compiled task.
#[derive(Debug, Clone, PartialEq)]
pub struct Compiled {
    /// The PDDL domain.
    pub domain: Domain,
    /// The PDDL problem.
    pub problem: Problem,
    /// The trace map back to the graph.
    pub trace: Trace,
    /// The verification report (`None` when verification was switched off).
    pub report: Option<VerifyReport>,
    /// What the task focus left out (`None`: the whole graph was compiled).
    pub focus: Option<FocusReport>,
}

/// A graph that cannot be compiled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompileError {
    /// The embedded domain knowledge is broken.
    #[error(transparent)]
    Knowledge(#[from] KnowledgeError),
    /// Two nodes share an id.
    #[error("{path}: duplicate node id {id:?}")]
    DuplicateNode {
        /// JSON path.
        path: String,
        /// The id.
        id: String,
    },
    /// An edge names a node that does not exist.
    #[error("{path}: edge {edge} names unknown node {id:?}")]
    UnknownNode {
        /// JSON path.
        path: String,
        /// The edge's relation id.
        edge: String,
        /// The id.
        id: String,
    },
    /// No goal can be found.
    #[error(transparent)]
    Goal(#[from] GoalError),
    /// The compiled task fails verification.
    #[error("the compiled task fails verification: {0}")]
    Verify(#[from] VerifyError),
}

/// Compiles a graph with default options and verifies the result.
pub fn compile(graph: &TaskGraph) -> Result<Compiled, CompileError> {
    compile_with(graph, &CompileOptions::default())
}

/// Compiles a graph with `opts`. A focused task that fails verification
/// is compiled again without the focus, so that the error (or the task) is
/// the whole graph's.
pub fn compile_with(graph: &TaskGraph, opts: &CompileOptions) -> Result<Compiled, CompileError> {
    cache::compile_in(graph, opts, &mut cache::Structure::new(graph, false)?)
}

impl CompileOptions {
    /// These options with the task focus off: the whole graph.
    pub fn unfocused(&self) -> CompileOptions {
        CompileOptions {
            focus: false,
            ..self.clone()
        }
    }
}

impl Compiled {
    /// `domain.pddl`.
    pub fn domain_text(&self) -> String {
        self.domain.to_string()
    }

    /// `problem.pddl`.
    pub fn problem_text(&self) -> String {
        self.problem.to_string()
    }

    /// Writes `domain.pddl`, `problem.pddl` and `trace.json` into `dir`
    /// (created if missing).
    pub fn write_to(&self, dir: &Path) -> io::Result<()> {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join("domain.pddl"), self.domain_text())?;
        std::fs::write(dir.join("problem.pddl"), self.problem_text())?;
        std::fs::write(dir.join("trace.json"), self.trace.to_json() + "\n")?;
        Ok(())
    }

    /// A short summary for people: objects, actions, goal and its derivation.
    pub fn summary(&self) -> String {
        let t = &self.trace;
        let places = t
            .objects
            .iter()
            .filter(|o| o.pddl_type == ObjectType::Place)
            .count();
        let mut s = format!(
            "objects: {} ({} nodes, {} places)\n",
            t.objects.len(),
            t.objects.len() - places,
            places
        );
        let names: Vec<&str> = t.actions.iter().map(|a| a.name.as_str()).collect();
        s.push_str(&format!(
            "actions: {} ({})\n",
            names.len(),
            names.join(", ")
        ));
        s.push_str(&format!(
            "init: {} facts; cost: {}\n",
            self.problem.init.len(),
            if t.unit_cost {
                "unit"
            } else {
                "action costs (distances in dm)"
            }
        ));
        s.push_str(&format!("goal: {}\n", t.goal.text()));
        s.push_str(&format!(
            "  {} goal: {}\n",
            t.goal.source, t.goal.derivation
        ));
        for g in &t.goal.groundings {
            s.push_str(&format!("  {}\n", g.line()));
        }
        if !t.hypotheses.is_empty() {
            s.push_str(&format!("hypotheses: {}\n", t.hypotheses.len()));
        }
        for u in &t.unused_edges {
            s.push_str(&format!(
                "unused edge {} ({}): {}\n",
                u.edge, u.relation, u.reason
            ));
        }
        for u in &t.unknown_labels {
            let fb = if u.fallback.is_empty() {
                "none".to_string()
            } else {
                u.fallback.join(", ")
            };
            s.push_str(&format!(
                "unknown label {:?} of {}: categories from edges: {fb}\n",
                u.label, u.node
            ));
        }
        if let Some(r) = &self.report {
            s.push_str(&format!(
                "verified: round trip, traceability, goal relaxed-reachable ({} ground actions, {} layers)\n",
                r.ground_actions, r.layers
            ));
        }
        s
    }
}
