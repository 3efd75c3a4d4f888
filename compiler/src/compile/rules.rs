//! The compilation rules: graph nodes, edges and states to a PDDL domain,
//! problem and trace. `domains/README.md` documents each rule; [`build_in`]
//! runs the phases of [`super::phases`] in order.

use std::sync::Arc;

use indexmap::IndexSet;
use momagraph_graph::TaskGraph;

use super::cache::Structure;
use super::focus::{self, FocusReport};
use super::goal::{self, GoalInput};
use super::phases::{
    Cx, costs, declare, filling, fluents, init, levels, objects, pairings, placement, power,
    schemas,
};
use super::trace::{GoalFact, GoalTrace, NameEntry, Trace};
use super::{CompileError, CompileOptions};
use crate::pddl::{
    Domain, FunctionTerm, Metric, Name, NumExpr, Optimization, Problem, Type, Typed,
};

/// The name of the compiled domain.
pub const DOMAIN_NAME: &str = "momagraph-household";

/// The extra cost of using a hypothesis edge of confidence 0, in the unit
/// of one manipulation step: an edge of confidence `c` costs
/// `1 + round(10 (1 - c))` instead of 1.
pub const HYPOTHESIS_PENALTY: f64 = 10.0;

/// A compiled task before verification, with what the task focus left out
/// (`None` when the focus was off).
pub type Built = (Domain, Problem, Trace, Option<FocusReport>);

/// Compiles a graph (without verification) over `s`, the structure-only
/// findings for `graph` ([`Structure::new`], or kept by the re-planning
/// cache for a graph of the same structure): the node index, categories
/// and types, the edge classification, the focus's index, the place
/// partition and the whole task's place graph come from `s`; everything
/// that reads node states, the goal or the options is computed here.
pub(crate) fn build_in(
    graph: &TaskGraph,
    opts: &CompileOptions,
    s: &mut Structure,
) -> Result<Built, CompileError> {
    let Structure {
        facts,
        edges: all_edges,
        fluents: all_fluents,
        pairs,
        focus: focus_index,
        part,
        functional_edges,
        unknown_labels,
        places: place_memo,
    } = s;
    let cx = Cx::with(graph, opts, facts);
    let (mut goal, stages) = goal::derive_staged(&GoalInput {
        graph,
        cats: cx.cats,
        table: &cx.k.categories,
        fluents: &all_fluents.of,
        pairs,
        index: cx.index,
    })?;
    let fills = filling::fills(&mut goal);
    // The task focus: only the edges the goal's functional closure needs
    // (`compile::focus`); with the focus off, every used edge.
    let ids = |v: &[String]| -> Vec<usize> {
        v.iter()
            .filter_map(|id| cx.index.get(id.as_str()).copied())
            .collect()
    };
    let (keep, stand) = (ids(&opts.keep), ids(&opts.stand));
    let seeds: Vec<usize> = keep.iter().chain(&stand).copied().collect();
    let (edges, whole_object, relevant, focus_report) = if opts.focus {
        let ix =
            focus_index.get_or_insert_with(|| focus::FocusIndex::new(graph, cx.index, all_edges));
        let f = focus::focus_on(graph, ix, all_edges, &goal, &fills, &seeds);
        (f.edges, f.whole_object, f.relevant, Some(f.report))
    } else {
        let w = focus::whole_objects(graph, all_edges, &goal);
        (all_edges.clone(), w, vec![true; graph.nodes.len()], None)
    };
    let fluents = fluents::collect(&edges.uses);
    let start_needs = pairings::start_needs(graph, &edges, &goal);
    let levels = levels::levels(graph, &goal);
    let part = Arc::clone(part);
    let objs = {
        let kept = objects::chosen(graph, &edges.uses, &goal, &keep);
        // Where the robot stands keeps its place: the first such node of a
        // component without an object becomes one.
        let mut extra = keep.clone();
        let mut has_object: rustc_hash::FxHashSet<usize> = (0..kept.len())
            .filter(|&i| kept[i])
            .map(|i| part.component[i])
            .collect();
        for &i in &stand {
            if has_object.insert(part.component[i]) {
                extra.push(i);
            }
        }
        objects::select_with(graph, &edges.uses, &goal, &extra)
    };
    let placement = placement::place_with(&cx, &objs, &levels, part);
    // The whole task's places: its objects, what the options keep and where
    // the robot stands.
    let mut whole = whole_object.clone();
    for &i in keep.iter().chain(&stand) {
        whole[i] = true;
    }
    let travel = costs::travel(&cx, &placement, &whole, place_memo);
    if opts.focus && travel.links {
        // A focus with that many places saves little: the whole task drives
        // over the place graph's links instead.
        return build_in(graph, &opts.unfocused(), s);
    }
    let mut costs = costs::costs(&cx, &edges.uses);
    costs.links = costs.on && travel.links;
    let selection = schemas::select(&cx, &edges, &goal, &levels);
    let chains = power::chains(&edges.uses, &fluents);
    let schemas = schemas::instantiate(
        &cx,
        &selection,
        &schemas::PatchInput {
            edges: &edges,
            fills: &fills,
            start_needs: &start_needs,
            levels: &levels,
            power: &chains,
            costs: &costs,
        },
    )?;
    let init::Init {
        mut init,
        hypotheses,
    } = init::init(
        &cx,
        &init::InitInput {
            edges: &edges,
            fluents: &fluents,
            objs: &objs,
            placement: &placement,
            start_needs: &start_needs,
            fills: &fills,
            levels: &levels,
            grasp: selection.grasp,
            power: selection.power,
        },
    );
    let (objects, trace_objects) = declare::objects(&cx, &objs, &placement, &levels);
    let (numeric, numeric_trace) =
        costs::numeric_init(&cx, &costs, &edges.uses, &objs, &placement, &travel);
    init.elems.extend(numeric);
    init.trace.extend(numeric_trace);
    let goal_atoms = declare::goal_atoms(&goal, &objs, &placement);

    let with_levels = !levels.of.is_empty();
    let with_needs = !start_needs.is_empty();
    let predicates = declare::predicates(
        &cx,
        &schemas.actions,
        &init.elems,
        &goal_atoms,
        with_levels,
        with_needs,
    );
    let types = declare::types(&cx, &objs, &schemas.actions, with_levels);
    let (requirements, functions) = declare::requirements(&costs, with_needs, schemas.adl_effects);
    let domain = Domain {
        name: Name::new(DOMAIN_NAME),
        requirements,
        types,
        constants: vec![Typed::new("robot", Type::Named(Name::new("agent")))],
        predicates,
        functions,
        axioms: Vec::new(),
        actions: schemas.actions,
    };
    // Ordered clauses: the trace says whether preconditions imply the order.
    for note in goal::order_notes(&stages, &domain.actions, &|n| cx.id(n)) {
        goal.derivation.push_str("; ");
        goal.derivation.push_str(&note);
    }
    let problem_name = super::names::sanitize(
        graph
            .subgraph_id
            .as_deref()
            .or(graph.scene_id.as_deref())
            .unwrap_or("task"),
    );
    let problem = Problem {
        name: Name::new(problem_name.clone()),
        domain: Name::new(DOMAIN_NAME),
        requirements: vec![],
        objects,
        init: init.elems,
        goal: declare::goal_formula(&goal_atoms),
        metric: costs.on.then(|| Metric {
            optimization: Optimization::Minimize,
            expr: NumExpr::Function(FunctionTerm {
                function: Name::new("total-cost"),
                args: vec![],
            }),
        }),
    };

    let mut notes = placement.notes;
    if let Some(r) = focus_report.as_ref().filter(|r| r.left_out_anything()) {
        notes.push(r.line());
    }
    // The omitted nodes are the nodes that are no objects, in node order
    // (ids are unique).
    let mut omitted = objs.omitted;
    let no_objects = (0..graph.nodes.len()).filter(|&i| !objs.is_object[i]);
    for (o, i) in omitted.iter_mut().zip(no_objects) {
        debug_assert_eq!(o.node, graph.nodes[i].id);
        if whole_object[i] && !relevant[i] {
            o.reason = focus::LEFT_OUT_NODE.into();
        }
    }
    for u in &edges.uses {
        if let Some(n) = &u.note {
            notes.push(format!("edge {}: {n}", graph.edges[u.edge].relation_id));
        }
    }
    let goal_nodes: IndexSet<String> = goal
        .atoms
        .iter()
        .flat_map(|a| a.args.iter().map(|&n| cx.id(n)))
        .collect();
    let trace = Trace {
        domain: DOMAIN_NAME.into(),
        problem: problem_name,
        unit_cost: !costs.on,
        names: objs
            .names
            .iter()
            .map(|(node, pddl)| NameEntry {
                pddl: pddl.into(),
                node: node.into(),
            })
            .collect(),
        objects: trace_objects,
        actions: schemas.trace,
        init: init.trace,
        goal: GoalTrace {
            facts: goal
                .atoms
                .iter()
                .zip(&goal_atoms)
                .map(|(g, a)| GoalFact {
                    fact: a.to_string(),
                    predicate: g.predicate,
                    nodes: g.args.iter().map(|&n| cx.id(n)).collect(),
                    level: g.level.clone(),
                })
                .collect(),
            source: goal.source,
            intent: goal.intent,
            derivation: goal.derivation,
            groundings: goal.groundings,
            nodes: goal_nodes.into_iter().collect(),
        },
        hypotheses,
        functional_edges: functional_edges.clone(),
        unused_edges: edges.unused,
        omitted_nodes: omitted,
        unknown_labels: unknown_labels.clone(),
        notes,
    };
    Ok((domain, problem, trace, focus_report))
}
