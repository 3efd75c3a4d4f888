//! The phases of a compilation, in the order [`super::rules::build_in`] runs
//! them. Each phase is a function from what the earlier phases found to a
//! small named result; the driver threads them through and assembles the
//! domain, problem and trace. `domains/README.md` documents the rules the
//! phases implement.
//!
//! | phase | module | finds |
//! |---|---|---|
//! | nodes | [`Cx::new`] | node index, categories, PDDL types |
//! | edges | [`edges`] | which functional edges are used, by which schema family |
//! | fluents | [`fluents`] | the state variables each node has, the outlets |
//! | goal | `compile::goal` | the goal atoms |
//! | filling | [`filling`] | (water outlet, drain) pairs that fill a basin |
//! | pairings | [`pairings`] | the pairings each device's start needs |
//! | levels | [`levels`] | the setting levels of adjusted nodes |
//! | objects | [`objects`] | which nodes are objects, their PDDL names |
//! | places | [`placement`] | the places and level names |
//! | costs | [`costs`] | whether the task has action costs, and per-edge costs |
//! | schemas | [`schemas`] | which template schemas the task needs |
//! | power chains | [`power`] | outlets that can be dead |
//! | schema patching | [`schemas`], [`patch`] | the schemas as this task needs them |
//! | init | [`init`] (node states through `compile::state`) | the init facts with their trace |
//! | declarations | [`declare`] | objects, goal, predicates, types, requirements |

pub(crate) mod costs;
pub(crate) mod declare;
pub(crate) mod edges;
pub(crate) mod filling;
pub(crate) mod fluents;
pub(crate) mod init;
pub(crate) mod levels;
pub(crate) mod objects;
pub(crate) mod pairings;
pub(crate) mod patch;
pub(crate) mod placement;
pub(crate) mod power;
pub(crate) mod schemas;

use momagraph_graph::TaskGraph;
use rustc_hash::FxHashMap;

use super::categories::{Categorized, CategorySource, categorize};
use super::knowledge::Knowledge;
use super::trace::{ObjectType, UnknownLabel};
use super::{CompileError, CompileOptions, NodeIndex};

/// The nodes phase's findings, which depend only on the graph's structure
/// (ids, labels, kinds, edges): kept between compilations by
/// [`super::cache`].
#[derive(Debug, Clone)]
pub(crate) struct NodeFacts {
    /// The embedded domain knowledge.
    pub k: &'static Knowledge,
    /// Node id → node index.
    pub index: NodeIndex,
    /// The categories of each node.
    pub cats: Vec<Categorized>,
    /// The PDDL type of each node.
    pub types: Vec<ObjectType>,
}

impl NodeFacts {
    /// The nodes phase: indexes the nodes (ids must be unique, edges must
    /// name existing nodes), categorizes them and gives each its type.
    pub fn new(graph: &TaskGraph) -> Result<NodeFacts, CompileError> {
        let k = Knowledge::get()?;
        let mut index: NodeIndex = FxHashMap::default();
        index.reserve(graph.nodes.len());
        for (i, n) in graph.nodes.iter().enumerate() {
            if index.insert(n.id.as_str().into(), i).is_some() {
                return Err(CompileError::DuplicateNode {
                    path: format!("nodes[{i}].id"),
                    id: n.id.clone(),
                });
            }
        }
        for (i, e) in graph.edges.iter().enumerate() {
            for (side, r) in [("object1", &e.object1), ("object2", &e.object2)] {
                if !index.contains_key(r.id.as_str()) {
                    return Err(CompileError::UnknownNode {
                        path: format!("edges[{i}].{side}.id"),
                        edge: e.relation_id.clone(),
                        id: r.id.clone(),
                    });
                }
            }
        }
        let cats = categorize(&k.categories, graph);
        let types = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| k.categories.pddl_type(&cats[i].categories, n.kind))
            .collect();
        Ok(NodeFacts {
            k,
            index,
            cats,
            types,
        })
    }
}

/// What every phase reads: the graph, the options, the knowledge, and the
/// first phase's findings about the nodes (index, categories, types).
pub(crate) struct Cx<'g> {
    /// The graph being compiled.
    pub graph: &'g TaskGraph,
    /// The options.
    pub opts: &'g CompileOptions,
    /// The embedded domain knowledge.
    pub k: &'static Knowledge,
    /// Node id → node index.
    pub index: &'g NodeIndex,
    /// The categories of each node.
    pub cats: &'g [Categorized],
    /// The PDDL type of each node.
    pub types: &'g [ObjectType],
}

impl<'g> Cx<'g> {
    /// The phases' context over `facts`, the nodes phase's findings for
    /// `graph` ([`NodeFacts::new`]).
    pub fn with(graph: &'g TaskGraph, opts: &'g CompileOptions, facts: &'g NodeFacts) -> Cx<'g> {
        Cx {
            graph,
            opts,
            k: facts.k,
            index: &facts.index,
            cats: &facts.cats,
            types: &facts.types,
        }
    }

    /// The context of `graph` with its own nodes phase, for phase tests
    /// (the findings are leaked: they live as long as the test).
    #[cfg(test)]
    pub fn new(graph: &'g TaskGraph, opts: &'g CompileOptions) -> Result<Cx<'g>, CompileError> {
        let facts: &'static NodeFacts = Box::leak(Box::new(NodeFacts::new(graph)?));
        Ok(Cx::with(graph, opts, facts))
    }

    /// Whether node `i` has category `c`.
    pub fn has_cat(&self, i: usize, c: &str) -> bool {
        self.cats[i].categories.iter().any(|x| x == c)
    }

    /// Whether node `i` can be picked up.
    pub fn portable(&self, i: usize) -> bool {
        self.types[i] == ObjectType::Portable
    }

    /// The graph id of node `i`.
    pub fn id(&self, i: usize) -> String {
        self.graph.nodes[i].id.clone()
    }

    /// The labels the category table does not know, with the categories
    /// taken from the edges instead.
    pub fn unknown_labels(&self) -> Vec<UnknownLabel> {
        self.graph
            .nodes
            .iter()
            .enumerate()
            .filter(|(i, _)| self.cats[*i].source != CategorySource::Label)
            .map(|(i, n)| UnknownLabel {
                node: n.id.clone(),
                label: n.label.clone(),
                fallback: self.cats[i].categories.clone(),
            })
            .collect()
    }
}

/// `(pred c1 c2 ...)` over constants.
pub(crate) fn atom(pred: &str, args: &[&str]) -> crate::pddl::Atom {
    use crate::pddl::{Atom, Name, Term};
    Atom {
        predicate: Name::new(pred),
        args: args.iter().map(|a| Term::Const(Name::new(*a))).collect(),
    }
}

/// Test support: graphs from JSON and the early phases run on them.
#[cfg(test)]
pub(crate) mod testing {
    use momagraph_graph::TaskGraph;

    use super::super::CompileOptions;

    /// Parses a graph (annotation form) for a phase test.
    pub fn graph(json: &str) -> TaskGraph {
        momagraph_graph::parse_graph(json).expect("test graph parses")
    }

    /// A goal of `atoms` from `source`, without intent, derivation or
    /// groundings.
    pub fn goal_of(
        atoms: Vec<super::super::goal::GoalAtom>,
        source: super::super::trace::GoalSource,
    ) -> super::super::goal::GoalPlan {
        super::super::goal::GoalPlan {
            atoms,
            source,
            intent: None,
            derivation: String::new(),
            groundings: Vec::new(),
        }
    }

    /// The goal the compiler derives for the graph of `cx` with its edges `e`.
    pub fn derived_goal(
        cx: &super::Cx<'_>,
        e: &super::edges::Edges,
    ) -> super::super::goal::GoalPlan {
        let fl = super::fluents::collect(&e.uses);
        super::super::goal::derive(&super::super::goal::GoalInput {
            graph: cx.graph,
            cats: cx.cats,
            table: &cx.k.categories,
            fluents: &fl.of,
            pairs: &super::fluents::pairs(&e.uses),
            index: cx.index,
        })
        .expect("test goal derives")
    }

    /// Default options that live as long as the test.
    pub fn opts() -> &'static CompileOptions {
        static OPTS: std::sync::OnceLock<CompileOptions> = std::sync::OnceLock::new();
        OPTS.get_or_init(CompileOptions::default)
    }

    /// A lamp with a wall switch, off: the smallest control task.
    pub const LAMP: &str = r#"{"task_instruction": "Turn on the lamp.",
      "nodes": [{"id": "lamp", "label": "lamp", "state": {"power": "off"}},
                {"id": "switch", "label": "switch", "kind": "part", "part_of": "lamp"}],
      "edges": [{"relation_id": "e1", "functional_relationship": "control",
                 "object1": {"id": "switch", "label": "switch"}, "object2": {"id": "lamp", "label": "lamp"},
                 "spatial_relations": ["touching"], "is_touching": true}]}"#;

    /// A TV with a remote in front of it, power unknown.
    pub const TV: &str = r#"{"task_instruction": "Turn on the TV.",
      "nodes": [{"id": "tv", "label": "tv"}, {"id": "remote", "label": "remote"},
                {"id": "sofa", "label": "sofa"}],
      "edges": [{"relation_id": "e1", "functional_relationship": "control",
                 "object1": {"id": "remote", "label": "remote"}, "object2": {"id": "tv", "label": "tv"},
                 "spatial_relations": ["in_front_of", "far"], "is_touching": false}]}"#;

    /// A lamp plugged into a power strip that is off and plugged into a wall outlet.
    pub const STRIP: &str = r#"{"task_instruction": "Turn on the lamp.",
      "nodes": [{"id": "lamp", "label": "lamp", "state": {"power": "off", "plugged": true}},
                {"id": "lamp_switch", "label": "switch", "kind": "part", "part_of": "lamp"},
                {"id": "strip", "label": "power strip", "state": {"power": "off", "plugged": true}},
                {"id": "strip_switch", "label": "switch", "kind": "part", "part_of": "strip"},
                {"id": "wall", "label": "wall outlet"}],
      "edges": [{"relation_id": "e1", "functional_relationship": "power_by",
                 "object1": {"id": "strip", "label": "power strip"}, "object2": {"id": "lamp", "label": "lamp"},
                 "spatial_relations": ["close"], "is_touching": true},
                {"relation_id": "e2", "functional_relationship": "control",
                 "object1": {"id": "strip_switch", "label": "switch"}, "object2": {"id": "strip", "label": "power strip"},
                 "spatial_relations": ["touching"], "is_touching": true},
                {"relation_id": "e3", "functional_relationship": "power_by",
                 "object1": {"id": "wall", "label": "wall outlet"}, "object2": {"id": "strip", "label": "power strip"},
                 "spatial_relations": ["close"], "is_touching": true},
                {"relation_id": "e4", "functional_relationship": "control",
                 "object1": {"id": "lamp_switch", "label": "switch"}, "object2": {"id": "lamp", "label": "lamp"},
                 "spatial_relations": ["touching"], "is_touching": true}]}"#;
}
