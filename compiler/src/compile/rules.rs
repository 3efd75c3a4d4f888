//! The compilation rules: graph nodes, edges and states to a PDDL domain,
//! problem and trace. `domains/README.md` documents each rule.

#![allow(clippy::needless_range_loop)] // node indices index several parallel tables

use indexmap::{IndexMap, IndexSet};
use momagraph_graph::{
    FunctionalRelation, NodeKind, OnOff, OpenClosed, SpatialRelation, TaskGraph,
};
use rustc_hash::FxHashMap;

use super::categories::{Categorized, CategorySource, categorize};
use super::goal::{self, Fluent, GoalAtom, GoalInput};
use super::knowledge::Knowledge;
use super::names::{self, NameTable};
use super::places::{self, Partition};
use super::trace::*;
use super::{CompileError, CompileOptions};
use crate::pddl::*;

/// The name of the compiled domain.
pub const DOMAIN_NAME: &str = "momagraph-household";

/// The extra cost of using a hypothesis edge of confidence 0, in the unit
/// of one manipulation step: an edge of confidence `c` costs
/// `1 + round(10 (1 - c))` instead of 1.
pub const HYPOTHESIS_PENALTY: f64 = 10.0;

/// Which family of schemas a used edge feeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Group {
    Switch,
    Remote,
    Door,
    Power,
    Water,
    Drain,
    Start,
    Knob,
    RemoteKnob,
    Burner,
    Pair,
}

impl Group {
    /// The template and its schemas for this group.
    fn schemas(self, open: &'static str, close: &'static str) -> (&'static str, Vec<&'static str>) {
        match self {
            Group::Switch => ("control", vec!["switch-on", "switch-off"]),
            Group::Remote => ("control", vec!["remote-on", "remote-off"]),
            Group::Door => ("open_or_close", vec![open, close]),
            Group::Power => ("power_by", vec!["plug-in"]),
            Group::Water => ("activate", vec!["turn-on-water", "turn-off-water"]),
            Group::Drain => ("activate", vec!["close-drain", "open-drain"]),
            Group::Start => ("activate", vec!["press-start", "press-stop"]),
            Group::Knob => ("adjust", vec!["rotate-knob"]),
            Group::RemoteKnob => ("adjust", vec!["remote-adjust"]),
            Group::Burner => ("adjust", vec!["light-burner", "extinguish-burner"]),
            Group::Pair => ("pair_with", vec!["place-on"]),
        }
    }
}

/// Turns `turn-on-water` into its filling form: it takes the drain `?d` of
/// the basin the water fills, needs `(fills ?w ?d)` and `(drain-closed ?d)`,
/// and adds `(filled ?d)`.
fn fill_schema(a: &mut Action) {
    // Before the place, which stays last like in every other schema.
    let at = a.params.len().saturating_sub(1);
    a.params
        .insert(at, Typed::new("d", Type::Named(Name::new("item"))));
    let var = |v: &str| Term::Var(Name::new(v));
    let mk = |p: &str, args: Vec<Term>| Atom {
        predicate: Name::new(p),
        args,
    };
    let extra = [
        Formula::Atom(mk("fills", vec![var("w"), var("d")])),
        Formula::Atom(mk("drain-closed", vec![var("d")])),
    ];
    push_preconditions(a, extra);
    let filled = Effect::Add(mk("filled", vec![var("d")]));
    push_effect(a, filled);
}

/// A device and the pairings its start needs: (portable A, target B, edge
/// index) each.
type DeviceNeeds = (usize, Vec<(usize, usize, usize)>);

/// Gives a start schema (`press-start`, `switch-on`, `remote-on`) the
/// pairings its device needs, per device: every static
/// `(needs-paired ?d ?x ?y)` must hold as `(paired ?x ?y)`.
fn needs_schema(a: &mut Action) {
    let var = |v: &str| Term::Var(Name::new(v));
    let mk = |p: &str, args: Vec<Term>| {
        Formula::Atom(Atom {
            predicate: Name::new(p),
            args,
        })
    };
    let item = || Type::Named(Name::new("item"));
    let need = Formula::Forall(
        vec![Typed::new("x", item()), Typed::new("y", item())],
        Box::new(Formula::Imply(
            Box::new(mk("needs-paired", vec![var("d"), var("x"), var("y")])),
            Box::new(mk("paired", vec![var("x"), var("y")])),
        )),
    );
    push_preconditions(a, [need]);
}

fn var_atom(p: &str, vars: &[&str]) -> Atom {
    Atom {
        predicate: Name::new(p),
        args: vars.iter().map(|v| Term::Var(Name::new(*v))).collect(),
    }
}

/// Conjoins preconditions to a schema's precondition (a lone one stays bare).
fn push_preconditions<const N: usize>(a: &mut Action, extra: [Formula; N]) {
    a.precondition = match a.precondition.take() {
        Some(Formula::And(mut v)) => {
            v.extend(extra);
            Some(Formula::And(v))
        }
        Some(f) => {
            let mut v = vec![f];
            v.extend(extra);
            Some(Formula::And(v))
        }
        None if N == 1 => extra.into_iter().next(),
        None => Some(Formula::And(extra.into())),
    };
}

/// Conjoins an effect to a schema's effect.
fn push_effect(a: &mut Action, e: Effect) {
    a.effect = Some(match a.effect.take() {
        Some(Effect::And(mut v)) => {
            v.push(e);
            Effect::And(v)
        }
        Some(x) => Effect::And(vec![x, e]),
        None => e,
    });
}

/// A knob schema (`rotate-knob`, `remote-adjust`) that turns `?x` from one
/// level to another: `(setting ?x ?from)` becomes `(setting ?x ?to)` for a
/// level `(level-of ?x ?to)`; `(adjusted ?x)` stays when the goal asks for
/// it (`keep`).
fn level_schema(a: &mut Action, keep: bool) {
    let at = a.params.len().saturating_sub(1);
    a.params
        .insert(at, Typed::new("to", Type::Named(Name::new("level"))));
    a.params
        .insert(at, Typed::new("from", Type::Named(Name::new("level"))));
    let extra = [
        Formula::Atom(var_atom("setting", &["x", "from"])),
        Formula::Atom(var_atom("level-of", &["x", "to"])),
    ];
    push_preconditions(a, extra);
    if !keep {
        a.effect = a.effect.take().and_then(|e| strip_effect(e, "adjusted"));
    }
    push_effect(a, Effect::Del(var_atom("setting", &["x", "from"])));
    push_effect(a, Effect::Add(var_atom("setting", &["x", "to"])));
}

/// `plug-in` when some outlet can be without power (a power strip that is
/// switched off or not plugged in): plugging in needs no live outlet, the
/// device is powered when the outlet is, and with `chain` (an outlet that
/// is itself plugged in) what is already plugged into the device gets power
/// too when the device is on.
fn live_plug_schema(a: &mut Action, chain: bool) {
    for pred in ["powered", "on"] {
        a.precondition = a.precondition.take().and_then(|f| strip_formula(f, pred));
    }
    a.effect = a.effect.take().and_then(|e| strip_effect(e, "powered"));
    let live = || {
        vec![
            Formula::Atom(var_atom("powered", &["o"])),
            Formula::Atom(var_atom("on", &["o"])),
        ]
    };
    push_effect(
        a,
        Effect::When(
            Formula::And(live()),
            Box::new(Effect::Add(var_atom("powered", &["d"]))),
        ),
    );
    if chain {
        let mut cond = live();
        cond.extend([
            Formula::Atom(var_atom("on", &["d"])),
            Formula::Atom(var_atom("powers", &["d", "x"])),
            Formula::Atom(var_atom("plugged", &["x"])),
        ]);
        push_effect(
            a,
            Effect::Forall(
                vec![Typed::new("x", Type::Named(Name::new("item")))],
                Box::new(Effect::When(
                    Formula::And(cond),
                    Box::new(Effect::Add(var_atom("powered", &["x"]))),
                )),
            ),
        );
    }
}

/// A schema that switches an outlet on (`on`) or off passes the power on
/// to what is plugged into it, or takes it away.
fn propagate_schema(a: &mut Action, on: bool) {
    let (cond, eff) = if on {
        (
            Formula::And(vec![
                Formula::Atom(var_atom("powers", &["d", "x"])),
                Formula::Atom(var_atom("plugged", &["x"])),
            ]),
            Effect::Add(var_atom("powered", &["x"])),
        )
    } else {
        (
            Formula::Atom(var_atom("powers", &["d", "x"])),
            Effect::Del(var_atom("powered", &["x"])),
        )
    };
    push_effect(
        a,
        Effect::Forall(
            vec![Typed::new("x", Type::Named(Name::new("item")))],
            Box::new(Effect::When(cond, Box::new(eff))),
        ),
    );
}

/// A functional edge the compiler uses.
#[derive(Debug, Clone)]
struct Use {
    edge: usize,
    rel: FunctionalRelation,
    /// The node the robot operates (a remote's whole when a part was given).
    trigger: usize,
    target: usize,
    /// The node the hand touches, when it differs from `trigger`.
    touched: Option<usize>,
    group: Group,
    predicate: &'static str,
    note: Option<String>,
}

fn relation_predicate(rel: FunctionalRelation) -> &'static str {
    match rel {
        FunctionalRelation::OpenOrClose => "opens",
        FunctionalRelation::Adjust => "adjusts",
        FunctionalRelation::Control => "controls",
        FunctionalRelation::Activate => "activates",
        FunctionalRelation::PowerBy => "powers",
        FunctionalRelation::PairWith => "pairs",
    }
}

fn atom(pred: &str, args: &[&str]) -> Atom {
    Atom {
        predicate: Name::new(pred),
        args: args.iter().map(|a| Term::Const(Name::new(*a))).collect(),
    }
}

/// Removes atoms of `pred` from a formula / effect (a predicate that is
/// always true in this task and only clutters the schemas).
fn strip_formula(f: Formula, pred: &str) -> Option<Formula> {
    match f {
        Formula::Atom(a) if a.predicate.is(pred) => None,
        Formula::And(v) => {
            let mut v: Vec<Formula> = v
                .into_iter()
                .filter_map(|x| strip_formula(x, pred))
                .collect();
            if v.len() == 1 {
                v.pop()
            } else {
                Some(Formula::And(v))
            }
        }
        other => Some(other),
    }
}

fn strip_effect(e: Effect, pred: &str) -> Option<Effect> {
    match e {
        Effect::Add(a) | Effect::Del(a) if a.predicate.is(pred) => None,
        Effect::And(v) => {
            let mut v: Vec<Effect> = v
                .into_iter()
                .filter_map(|x| strip_effect(x, pred))
                .collect();
            if v.len() == 1 {
                v.pop()
            } else {
                Some(Effect::And(v))
            }
        }
        other => Some(other),
    }
}

fn formula_preds(f: &Formula, out: &mut IndexSet<String>) {
    match f {
        Formula::Atom(a) => {
            out.insert(a.predicate.key());
        }
        Formula::Not(x) => formula_preds(x, out),
        Formula::And(v) | Formula::Or(v) => v.iter().for_each(|x| formula_preds(x, out)),
        Formula::Imply(a, b) => {
            formula_preds(a, out);
            formula_preds(b, out);
        }
        Formula::Exists(_, x) | Formula::Forall(_, x) => formula_preds(x, out),
        Formula::Eq(..) => {}
    }
}

fn effect_preds(e: &Effect, out: &mut IndexSet<String>) {
    match e {
        Effect::Add(a) | Effect::Del(a) => {
            out.insert(a.predicate.key());
        }
        Effect::And(v) => v.iter().for_each(|x| effect_preds(x, out)),
        Effect::Forall(_, x) => effect_preds(x, out),
        Effect::When(c, x) => {
            formula_preds(c, out);
            effect_preds(x, out);
        }
        Effect::Increase(..) => {}
    }
}

/// The static relation atom of a schema: its precondition atom over one of
/// the relation predicates, as (predicate, parameter names).
fn relation_of(a: &Action) -> Option<(String, Vec<String>)> {
    const RELS: [&str; 6] = [
        "controls",
        "opens",
        "adjusts",
        "activates",
        "powers",
        "pairs",
    ];
    let mut found = None;
    fn walk(f: &Formula, found: &mut Option<(String, Vec<String>)>) {
        match f {
            Formula::Atom(a) if RELS.iter().any(|r| a.predicate.is(r)) => {
                *found = Some((
                    a.predicate.as_str().to_string(),
                    a.args
                        .iter()
                        .map(|t| t.name().as_str().to_string())
                        .collect(),
                ));
            }
            Formula::And(v) => v.iter().for_each(|x| walk(x, found)),
            _ => {}
        }
    }
    if let Some(p) = &a.precondition {
        walk(p, &mut found);
    }
    found
}

/// A growing init section with a trace entry per fact.
#[derive(Default)]
struct InitBuilder {
    seen: rustc_hash::FxHashSet<String>,
    elems: Vec<InitElem>,
    trace: Vec<TraceFact>,
}

impl InitBuilder {
    fn add(
        &mut self,
        a: Atom,
        source: &str,
        nodes: Vec<String>,
        edges: Vec<String>,
        detail: String,
    ) {
        let text = a.to_string();
        if !self.seen.insert(text.clone()) {
            return;
        }
        self.elems.push(InitElem::Atom(a));
        self.trace.push(TraceFact {
            fact: text,
            source: source.into(),
            nodes,
            edges,
            detail,
        });
    }
}

/// Compiles a graph (without verification).
pub fn build(
    graph: &TaskGraph,
    opts: &CompileOptions,
) -> Result<(Domain, Problem, Trace), CompileError> {
    let k = Knowledge::get()?;
    let table = &k.categories;
    let mut index: FxHashMap<&str, usize> = FxHashMap::default();
    for (i, n) in graph.nodes.iter().enumerate() {
        if index.insert(n.id.as_str(), i).is_some() {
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
    let cats: Vec<Categorized> = categorize(table, graph);
    let has_cat = |i: usize, c: &str| cats[i].categories.iter().any(|x| x == c);
    let types: Vec<String> = graph
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| table.pddl_type(&cats[i].categories, n.kind))
        .collect();
    let portable = |i: usize| types[i] == "portable";
    let mut notes: Vec<String> = Vec::new();
    let mut unknown_labels = Vec::new();
    for (i, n) in graph.nodes.iter().enumerate() {
        if cats[i].source != CategorySource::Label {
            unknown_labels.push(UnknownLabel {
                node: n.id.clone(),
                label: n.label.clone(),
                fallback: cats[i].categories.clone(),
            });
        }
    }

    // Functional edges → uses.
    let mut uses: Vec<Use> = Vec::new();
    let mut unused: Vec<UnusedEdge> = Vec::new();
    let mut seen_keys: FxHashMap<(&'static str, usize, usize), String> = FxHashMap::default();
    for (ei, e) in graph.edges.iter().enumerate() {
        let Some(rel) = e.functional else { continue };
        let mut a = index[e.object1.id.as_str()];
        let mut b = index[e.object2.id.as_str()];
        let mut note = None;
        let mut touched = None;
        let reject = |reason: String| UnusedEdge {
            edge: e.relation_id.clone(),
            relation: rel.as_str().into(),
            reason,
        };
        // A part of a portable object (a remote's button) is operated by
        // holding the whole.
        let lift = |i: usize| -> Option<usize> {
            let w = graph.nodes[i]
                .part_of
                .as_deref()
                .and_then(|w| index.get(w))
                .copied()?;
            (!portable(i) && has_cat(w, "remote")).then_some(w)
        };
        let group = match rel {
            FunctionalRelation::Control | FunctionalRelation::Adjust => {
                if let Some(w) = lift(a) {
                    note = Some(format!(
                        "{} is part of the portable {}: hold it and press {}",
                        graph.nodes[a].id, graph.nodes[w].id, graph.nodes[a].id
                    ));
                    touched = Some(a);
                    a = w;
                }
                match (rel, portable(a)) {
                    (FunctionalRelation::Control, true) => Group::Remote,
                    (FunctionalRelation::Control, false) => Group::Switch,
                    (_, true) => Group::RemoteKnob,
                    (_, false) if has_cat(b, "burner") => Group::Burner,
                    (_, false) => Group::Knob,
                }
            }
            FunctionalRelation::OpenOrClose => Group::Door,
            FunctionalRelation::Activate => {
                if has_cat(b, "water_outlet") {
                    Group::Water
                } else if has_cat(b, "drain") {
                    Group::Drain
                } else {
                    Group::Start
                }
            }
            FunctionalRelation::PowerBy => {
                if !has_cat(a, "outlet") && has_cat(b, "outlet") {
                    std::mem::swap(&mut a, &mut b);
                    note = Some(format!(
                        "{} is the outlet: read as {} powers {}",
                        graph.nodes[a].id, graph.nodes[a].id, graph.nodes[b].id
                    ));
                }
                Group::Power
            }
            FunctionalRelation::PairWith => {
                if !portable(a) && portable(b) {
                    std::mem::swap(&mut a, &mut b);
                    note = Some(format!(
                        "{} is the movable one: read as {} goes on {}",
                        graph.nodes[a].id, graph.nodes[a].id, graph.nodes[b].id
                    ));
                }
                Group::Pair
            }
        };
        let needs_fixed = !matches!(group, Group::Remote | Group::RemoteKnob | Group::Pair);
        if needs_fixed && portable(a) {
            unused.push(reject(format!(
                "the trigger {} is portable, and {} needs a fixed part to operate",
                graph.nodes[a].id,
                rel.as_str()
            )));
            continue;
        }
        if group == Group::Pair && !portable(a) {
            unused.push(reject(format!(
                "neither {} nor {} can be picked up (no portable category)",
                graph.nodes[a].id, graph.nodes[b].id
            )));
            continue;
        }
        let predicate = relation_predicate(rel);
        if let Some(first) = seen_keys.get(&(predicate, a, b)) {
            unused.push(reject(format!("duplicate of edge {first}")));
            continue;
        }
        seen_keys.insert((predicate, a, b), e.relation_id.clone());
        uses.push(Use {
            edge: ei,
            rel,
            trigger: a,
            target: b,
            touched,
            group,
            predicate,
            note,
        });
    }

    // Fluents per node.
    let mut fluents: FxHashMap<usize, Vec<Fluent>> = FxHashMap::default();
    let mut add_fluent = |n: usize, f: Fluent| {
        let v = fluents.entry(n).or_default();
        if !v.contains(&f) {
            v.push(f);
        }
    };
    let mut outlets: IndexSet<usize> = IndexSet::new();
    for u in &uses {
        match u.group {
            Group::Switch | Group::Remote | Group::Start => add_fluent(u.target, Fluent::OnOff),
            Group::Door => add_fluent(u.target, Fluent::Door),
            Group::Power => {
                add_fluent(u.target, Fluent::Power);
                outlets.insert(u.trigger);
            }
            Group::Water => add_fluent(u.target, Fluent::Water),
            Group::Drain => add_fluent(u.target, Fluent::Drain),
            Group::Knob | Group::RemoteKnob => add_fluent(u.target, Fluent::Setting),
            Group::Burner => {
                add_fluent(u.target, Fluent::Burner);
                add_fluent(u.target, Fluent::Setting);
            }
            Group::Pair => {}
        }
    }
    let pairs: Vec<(usize, usize)> = uses
        .iter()
        .filter(|u| u.group == Group::Pair)
        .map(|u| (u.trigger, u.target))
        .collect();
    let mut goal_plan = goal::derive(&GoalInput {
        graph,
        cats: &cats,
        table,
        fluents: &fluents,
        pairs: &pairs,
        index: &index,
    })?;
    // Filling: a goal with water on and a drain closed fills the basin, so
    // the water must be turned on while the drain holds it: each such
    // (water outlet, drain) pair becomes `(fills W D)`, turning the water
    // on needs `(drain-closed D)` and adds `(filled D)`, and the goal asks
    // for `(filled D)`.
    let fills: Vec<(usize, usize)> = {
        let of = |p: &str| -> Vec<usize> {
            goal_plan
                .atoms
                .iter()
                .filter(|a| a.predicate == p)
                .filter_map(|a| a.args.first().copied())
                .collect()
        };
        let (waters, drains) = (of("water-on"), of("drain-closed"));
        waters
            .iter()
            .flat_map(|&w| drains.iter().map(move |&d| (w, d)))
            .collect()
    };
    let mut filled_drains: Vec<usize> = fills.iter().map(|&(_, d)| d).collect();
    filled_drains.sort_unstable();
    filled_drains.dedup();
    for &d in &filled_drains {
        goal_plan.atoms.push(GoalAtom {
            level: None,
            predicate: "filled",
            args: vec![d],
        });
    }
    // Pairings a device's start needs: the pair_with edges that end at a
    // device the goal switches on (or at one of its parts) belong to the
    // task, so the cup and the water go in before the coffee machine
    // starts. Per device, the static `(needs-paired D A B)`; the start
    // schema asks for `(paired A B)` of every need of its device.
    let pair_uses: Vec<&Use> = uses.iter().filter(|u| u.group == Group::Pair).collect();
    let needs_of = |d: usize| -> Vec<(usize, usize, usize)> {
        pair_uses
            .iter()
            .filter(|u| {
                u.target == d
                    || graph.nodes[u.target].part_of.as_deref() == Some(graph.nodes[d].id.as_str())
            })
            .map(|u| (u.trigger, u.target, u.edge))
            .collect()
    };
    let mut start_needs: Vec<(&'static str, Vec<DeviceNeeds>)> = Vec::new();
    for (g, schema) in [
        (Group::Start, "press-start"),
        (Group::Switch, "switch-on"),
        (Group::Remote, "remote-on"),
    ] {
        let mut devices: Vec<usize> = uses
            .iter()
            .filter(|u| u.group == g)
            .map(|u| u.target)
            .collect();
        devices.sort_unstable();
        devices.dedup();
        let in_goal = |d: usize| {
            goal_plan
                .atoms
                .iter()
                .any(|a| a.predicate == "on" && a.args.contains(&d))
        };
        let per: Vec<DeviceNeeds> = devices
            .iter()
            .map(|&d| (d, needs_of(d)))
            .filter(|(_, n)| !n.is_empty())
            .collect();
        if per.iter().any(|(d, _)| in_goal(*d)) {
            start_needs.push((schema, per));
        }
    }
    // A burner asked for a setting needs the knob schema too.
    let goal_needs_setting = goal_plan
        .atoms
        .iter()
        .any(|a| a.predicate == "adjusted" || a.predicate == "setting");
    // Setting levels: a goal `(setting X L)` gives X its levels, the current
    // one (`state.setting`, else `unknown`) first, then the goal's; the knob
    // schemas then turn X from one level to another.
    let mut levels_of: IndexMap<usize, Vec<String>> = IndexMap::new();
    if goal_plan.atoms.iter().any(|a| a.predicate == "setting") {
        for a in &goal_plan.atoms {
            if a.predicate != "setting" && a.predicate != "adjusted" {
                continue;
            }
            let d = a.args[0];
            let v = levels_of.entry(d).or_insert_with(|| {
                vec![
                    graph.nodes[d]
                        .state
                        .setting
                        .as_deref()
                        .map_or_else(|| "unknown".to_string(), goal::level_key),
                ]
            });
            if let Some(l) = &a.level {
                if !v.contains(l) {
                    v.push(l.clone());
                }
            }
        }
    }
    let keep_adjusted = goal_plan.atoms.iter().any(|a| a.predicate == "adjusted");

    // Objects: nodes that take part in a used edge or the goal.
    let mut is_object = vec![false; graph.nodes.len()];
    for u in &uses {
        is_object[u.trigger] = true;
        is_object[u.target] = true;
        if let Some(t) = u.touched {
            let _ = t; // the touched part is named in the trace, not an object
        }
    }
    for a in &goal_plan.atoms {
        for &n in &a.args {
            is_object[n] = true;
        }
    }
    let mut names = NameTable::new();
    for (i, n) in graph.nodes.iter().enumerate() {
        if is_object[i] {
            names.intern(&n.id, &n.id);
        }
    }
    let mut omitted = Vec::new();
    let mut touched = vec![false; graph.nodes.len()];
    for t in uses.iter().filter_map(|u| u.touched) {
        touched[t] = true;
    }
    for (i, n) in graph.nodes.iter().enumerate() {
        if !is_object[i] {
            let used_by_lift = touched[i];
            omitted.push(OmittedNode {
                node: n.id.clone(),
                reason: if used_by_lift {
                    "a part of a held object: pressed through its whole".into()
                } else {
                    "takes part in no functional edge and no goal".into()
                },
            });
        }
    }
    let pnames: Vec<&str> = graph
        .nodes
        .iter()
        .map(|n| names.pddl(&n.id).unwrap_or("?"))
        .collect();
    let pn = |i: usize| pnames[i].to_string();

    // Places.
    let part: Partition = places::partition(graph, &index);
    let mut place_of_comp: IndexMap<usize, String> = IndexMap::new();
    let mut place_names = NameTable::new();
    for (_, pddl) in names.iter() {
        place_names.reserve(pddl);
    }
    // Components in order of their first object node; named after their
    // first whole object.
    let mut comp_members: IndexMap<usize, Vec<usize>> = IndexMap::new();
    for i in 0..graph.nodes.len() {
        if is_object[i] {
            comp_members.entry(part.component[i]).or_default().push(i);
        }
    }
    for (c, members) in &comp_members {
        let rep = members
            .iter()
            .find(|&&m| graph.nodes[m].kind == NodeKind::Object && graph.nodes[m].part_of.is_none())
            .unwrap_or(&members[0]);
        let name = place_names.intern(&format!("place:{c}"), &format!("near-{}", pn(*rep)));
        place_of_comp.insert(*c, name);
    }
    let mut level_names: IndexMap<String, String> = IndexMap::new();
    for l in levels_of.values().flatten() {
        if !level_names.contains_key(l) {
            let stem = names::sanitize(l);
            let stem = if l.starts_with(|c: char| c.is_ascii_alphabetic()) {
                stem
            } else {
                format!("level-{}", stem.trim_start_matches('n'))
            };
            let n = place_names.intern(&format!("level:{l}"), &stem);
            level_names.insert(l.clone(), n);
        }
    }
    let place_of = |i: usize| place_of_comp.get(&part.component[i]).cloned();
    for id in &part.far_conflicts {
        notes.push(format!(
            "far edge {id} joins nodes that share a place through close/touching links or boxes"
        ));
    }
    // Relations with a hypothesis edge: their schemas cost per edge, more
    // for a less confident edge, so costs are on even without boxes.
    let mut hyp_preds: IndexSet<&'static str> = IndexSet::new();
    for u in &uses {
        if graph.edges[u.edge].hypothesis {
            hyp_preds.insert(u.predicate);
        }
    }
    let costs = opts
        .action_costs
        .unwrap_or_else(|| !hyp_preds.is_empty() || graph.nodes.iter().any(|n| n.bbox.is_some()));

    // Schemas.
    // The action type picks the skill for the direction the goal asks for:
    // "push the door open", "pull the drawer shut".
    let goal_has = |p: &str| goal_plan.atoms.iter().any(|a| a.predicate == p);
    let open_variant =
        if graph.action_type == Some(momagraph_graph::ActionType::Push) && goal_has("open") {
            "push-open"
        } else {
            "pull-open"
        };
    let close_variant =
        if graph.action_type == Some(momagraph_graph::ActionType::Pull) && goal_has("closed") {
            "pull-close"
        } else {
            "push-close"
        };
    let mut groups: IndexSet<Group> = IndexSet::new();
    for u in &uses {
        groups.insert(u.group);
    }
    if goal_needs_setting && groups.contains(&Group::Burner) {
        groups.insert(Group::Knob);
    }
    let grasp = groups.contains(&Group::Remote)
        || groups.contains(&Group::RemoteKnob)
        || groups.contains(&Group::Pair);
    let power = groups.contains(&Group::Power);
    let mut chosen: Vec<(&str, &str)> = vec![("base", "navigate")];
    if grasp {
        chosen.push(("grasp", "pick-up"));
        chosen.push(("grasp", "put-down"));
    }
    // Template order, then schema order within each template.
    for (t, d) in &k.templates {
        for a in &d.actions {
            let wanted = groups.iter().any(|g| {
                let (gt, names) = g.schemas(open_variant, close_variant);
                gt == *t && names.iter().any(|n| a.name.is(n))
            });
            if wanted && !chosen.iter().any(|(_, n)| a.name.is(n)) {
                chosen.push((t, a.name.as_str()));
            }
        }
    }
    // Power through outlets that can be dead (a strip switched off or not
    // plugged in): plugging in needs no power, and switching such an outlet
    // on or plugging it in powers what is already plugged into it.
    let dead_outlets: Vec<usize> = outlets
        .iter()
        .copied()
        .filter(|o| {
            fluents
                .get(o)
                .is_some_and(|v| v.contains(&Fluent::OnOff) || v.contains(&Fluent::Power))
        })
        .collect();
    let chained = dead_outlets
        .iter()
        .any(|o| fluents.get(o).is_some_and(|v| v.contains(&Fluent::Power)));
    // Index into (switch, remote, start) of the groups that switch an outlet.
    let switched_outlet_groups: Vec<usize> = uses
        .iter()
        .filter(|u| dead_outlets.contains(&u.target))
        .filter_map(|u| match u.group {
            Group::Switch => Some(0),
            Group::Remote => Some(1),
            Group::Start => Some(2),
            _ => None,
        })
        .collect();
    let mut adl_effects = false;
    let mut actions: Vec<Action> = Vec::new();
    let mut trace_actions: Vec<TraceAction> = Vec::new();
    for (t, name) in &chosen {
        let Some(tmpl) = k.action(t, name) else {
            continue;
        };
        let mut a = tmpl.clone();
        for pred in [
            (!grasp).then_some("hand-free"),
            (!power).then_some("powered"),
        ]
        .into_iter()
        .flatten()
        {
            a.precondition = a.precondition.take().and_then(|f| strip_formula(f, pred));
            a.effect = a.effect.take().and_then(|e| strip_effect(e, pred));
        }
        if !fills.is_empty() && a.name.is("turn-on-water") {
            fill_schema(&mut a);
        }
        if start_needs.iter().any(|(n, _)| a.name.is(n)) {
            needs_schema(&mut a);
        }
        if !levels_of.is_empty() && (a.name.is("rotate-knob") || a.name.is("remote-adjust")) {
            level_schema(&mut a, keep_adjusted);
        }
        if a.name.is("plug-in") && !dead_outlets.is_empty() {
            live_plug_schema(&mut a, chained);
            adl_effects = true;
        }
        for (on, names) in [
            (true, ["switch-on", "remote-on", "press-start"]),
            (false, ["switch-off", "remote-off", "press-stop"]),
        ] {
            if let Some(j) = names.iter().position(|n| a.name.is(n)) {
                if switched_outlet_groups.contains(&j) {
                    propagate_schema(&mut a, on);
                    adl_effects = true;
                }
            }
        }
        if costs {
            let amount = if a.name.is("navigate") {
                NumExpr::Function(FunctionTerm {
                    function: Name::new("distance"),
                    args: vec![Term::Var(Name::new("from")), Term::Var(Name::new("to"))],
                })
            } else if let Some((_, args)) =
                relation_of(&a).filter(|(p, _)| hyp_preds.iter().any(|h| p.eq_ignore_ascii_case(h)))
            {
                NumExpr::Function(FunctionTerm {
                    function: Name::new("edge-cost"),
                    args: args
                        .iter()
                        .map(|v| Term::Var(Name::new(v.as_str())))
                        .collect(),
                })
            } else {
                NumExpr::Number(1.0)
            };
            let inc = Effect::Increase(
                FunctionTerm {
                    function: Name::new("total-cost"),
                    args: vec![],
                },
                amount,
            );
            push_effect(&mut a, inc);
            if a.name.is("navigate") {
                let ne = Formula::Not(Box::new(Formula::Eq(
                    Term::Var(Name::new("from")),
                    Term::Var(Name::new("to")),
                )));
                push_preconditions(&mut a, [ne]);
            }
        }
        let rule = match *t {
            "base" => "navigation".to_string(),
            "grasp" => "grasp".to_string(),
            other => other.to_string(),
        };
        let relation = relation_of(&a);
        let edges: Vec<String> = uses
            .iter()
            .filter(|u| {
                let (gt, names) = u.group.schemas(open_variant, close_variant);
                gt == *t && names.iter().any(|n| a.name.is(n))
            })
            .map(|u| graph.edges[u.edge].relation_id.clone())
            .collect();
        let skill = k.skill_map.get(a.name.as_str()).cloned().ok_or_else(|| {
            CompileError::Knowledge(super::knowledge::KnowledgeError {
                file: "skills.json".into(),
                message: format!("no skill for {}", a.name),
            })
        })?;
        trace_actions.push(TraceAction {
            name: a.name.as_str().to_string(),
            template: t.to_string(),
            rule,
            params: a
                .params
                .iter()
                .map(|p| p.name.as_str().to_string())
                .collect(),
            relation,
            edges,
            skill,
        });
        actions.push(a);
    }

    // Init.
    let mut init = InitBuilder::default();
    init.add(
        atom("at", &["robot", "start"]),
        "robot",
        vec![],
        vec![],
        "the robot starts away from every place".into(),
    );
    if grasp {
        init.add(
            atom("hand-free", &["robot"]),
            "robot",
            vec![],
            vec![],
            "the robot starts with a free hand".into(),
        );
    }
    // Why a place's nodes share it: one text per place.
    let mut why_of: FxHashMap<usize, String> = FxHashMap::default();
    for i in 0..graph.nodes.len() {
        if !is_object[i] {
            continue;
        }
        if let Some(p) = place_of(i) {
            let c = part.component[i];
            let why = why_of
                .entry(c)
                .or_insert_with(|| {
                    if part.reasons[c].is_empty() {
                        "its own place (no close or touching link)".to_string()
                    } else {
                        part.reasons[c].join("; ")
                    }
                })
                .clone();
            init.add(
                atom("located", &[&pn(i), &p]),
                "place",
                vec![graph.nodes[i].id.clone()],
                vec![],
                why,
            );
        }
    }
    let mut hypotheses = Vec::new();
    for u in &uses {
        let e = &graph.edges[u.edge];
        let a = atom(u.predicate, &[&pn(u.trigger), &pn(u.target)]);
        let mut detail = format!("{} edge {}", u.rel.as_str(), e.relation_id);
        if let Some(n) = &u.note {
            detail.push_str(&format!(" ({n})"));
        }
        if e.hypothesis {
            detail.push_str(&format!(
                ", hypothesis with confidence {}",
                e.confidence.map_or("unknown".into(), |c| c.to_string())
            ));
            hypotheses.push(HypothesisEntry {
                edge: e.relation_id.clone(),
                confidence: e.confidence,
                fact: a.to_string(),
            });
        }
        let mut nodes = vec![
            graph.nodes[u.trigger].id.clone(),
            graph.nodes[u.target].id.clone(),
        ];
        if let Some(t) = u.touched {
            nodes.push(graph.nodes[t].id.clone());
        }
        init.add(a, "edge", nodes, vec![e.relation_id.clone()], detail);
    }
    for (_, per) in &start_needs {
        for (d, needs) in per {
            for &(a, b, e) in needs {
                init.add(
                    atom("needs-paired", &[&pn(*d), &pn(a), &pn(b)]),
                    "edge",
                    vec![
                        graph.nodes[*d].id.clone(),
                        graph.nodes[a].id.clone(),
                        graph.nodes[b].id.clone(),
                    ],
                    vec![graph.edges[e].relation_id.clone()],
                    format!(
                        "{} goes with {} (edge {}) before {} starts",
                        graph.nodes[a].id,
                        graph.nodes[b].id,
                        graph.edges[e].relation_id,
                        graph.nodes[*d].id
                    ),
                );
            }
        }
    }
    for &(w, d) in &fills {
        init.add(
            atom("fills", &[&pn(w), &pn(d)]),
            "assumption",
            vec![graph.nodes[w].id.clone(), graph.nodes[d].id.clone()],
            vec![],
            format!(
                "filling: the water of {} fills the basin that {} drains (goal: water on, drain closed)",
                graph.nodes[w].id, graph.nodes[d].id
            ),
        );
    }
    // Remotes: the device is in view at its own place, and at the remote's
    // place when the remote is in front of it.
    for u in uses
        .iter()
        .filter(|u| matches!(u.group, Group::Remote | Group::RemoteKnob))
    {
        let e = &graph.edges[u.edge];
        let (d, r) = (u.target, u.trigger);
        if let Some(p) = place_of(d) {
            init.add(
                atom("in-view", &[&pn(d), &p]),
                "place",
                vec![graph.nodes[d].id.clone()],
                vec![],
                "a device is in view from its own place".into(),
            );
        }
        if e.spatial.contains(&SpatialRelation::InFrontOf) {
            if let Some(p) = place_of(r) {
                init.add(
                    atom("in-view", &[&pn(d), &p]),
                    "edge",
                    vec![graph.nodes[r].id.clone(), graph.nodes[d].id.clone()],
                    vec![e.relation_id.clone()],
                    format!(
                        "{} is in front of {} (edge {}): it works from where it lies",
                        e.object1.id, e.object2.id, e.relation_id
                    ),
                );
            }
        }
    }
    // States.
    // Power uses by the device they end at, in use order.
    let mut power_in: FxHashMap<usize, Vec<&Use>> = FxHashMap::default();
    for u in uses.iter().filter(|u| u.group == Group::Power) {
        power_in.entry(u.target).or_default().push(u);
    }
    let power_edge_touching = |d: usize| {
        power_in.get(&d).is_some_and(|v| {
            v.iter()
                .any(|u| graph.edges[u.edge].is_touching == Some(true))
        })
    };
    for i in 0..graph.nodes.len() {
        if !is_object[i] {
            continue;
        }
        let node = &graph.nodes[i];
        let id = node.id.clone();
        let n = pn(i);
        let st = &node.state;
        let fl = fluents.get(&i).cloned().unwrap_or_default();
        // One initial fact per fluent: from the node's state when it is known
        // (source "node_state"), else the documented default ("assumption").
        let mut put = |pred: &str, known: Result<String, &str>| {
            let (source, detail) = match known {
                Ok(detail) => ("node_state", detail),
                Err(assumed) => ("assumption", assumed.to_string()),
            };
            init.add(atom(pred, &[&n]), source, vec![id.clone()], vec![], detail);
        };
        let from_state = |field: &str, val: &str| Ok(format!("state.{field} = {val}"));
        for f in &fl {
            match f {
                Fluent::OnOff => match st.power {
                    Some(OnOff::On) => put("on", from_state("power", "on")),
                    Some(OnOff::Off) => put("off", from_state("power", "off")),
                    None => put("off", Err("power unknown: assumed off")),
                },
                Fluent::Door => match st.door {
                    Some(OpenClosed::Open) => put("open", from_state("door", "open")),
                    Some(OpenClosed::Closed) => put("closed", from_state("door", "closed")),
                    None => put("closed", Err("door unknown: assumed closed")),
                },
                Fluent::Water => match st.water {
                    Some(OnOff::On) => put("water-on", from_state("water", "on")),
                    Some(OnOff::Off) => put("water-off", from_state("water", "off")),
                    None => put("water-off", Err("water unknown: assumed off")),
                },
                Fluent::Drain => match (st.water, st.door) {
                    (Some(OnOff::Off), _) | (None, Some(OpenClosed::Closed)) => put(
                        "drain-closed",
                        Ok("the drain holds the water (state.water = off)".into()),
                    ),
                    (Some(OnOff::On), _) | (None, Some(OpenClosed::Open)) => put(
                        "drain-open",
                        Ok("the drain lets water out (state.water = on)".into()),
                    ),
                    (None, None) => put("drain-open", Err("drain state unknown: assumed open")),
                },
                Fluent::Burner => match st.power {
                    Some(OnOff::On) => put("lit", from_state("power", "on")),
                    Some(OnOff::Off) => put("unlit", from_state("power", "off")),
                    None => put("unlit", Err("burner state unknown: assumed unlit")),
                },
                Fluent::Setting | Fluent::Power => {}
            }
        }
        if power {
            let has_power_edge = fl.contains(&Fluent::Power);
            let plugged = st.plugged.unwrap_or_else(|| power_edge_touching(i));
            if has_power_edge && plugged {
                let why = if st.plugged.is_some() {
                    "state.plugged = true".to_string()
                } else {
                    "its power_by edge is touching: plugged".to_string()
                };
                init.add(
                    atom("plugged", &[&n]),
                    "node_state",
                    vec![id.clone()],
                    vec![],
                    why,
                );
            }
            // Powered: no power_by edge (on mains), or plugged into an
            // outlet that has power from the start.
            let upstream_live = power_in.get(&i).into_iter().flatten().any(|u| {
                let o = u.trigger;
                let o_has_edge = fluents.get(&o).is_some_and(|v| v.contains(&Fluent::Power));
                let o_plugged = graph.nodes[o]
                    .state
                    .plugged
                    .unwrap_or_else(|| power_edge_touching(o));
                let o_on = !fluents.get(&o).is_some_and(|v| v.contains(&Fluent::OnOff))
                    || graph.nodes[o].state.power == Some(OnOff::On);
                (!o_has_edge || o_plugged) && o_on
            });
            let needs_powered = fl.contains(&Fluent::OnOff) || outlets.contains(&i);
            if !has_power_edge && needs_powered {
                init.add(
                    atom("powered", &[&n]),
                    "assumption",
                    vec![id.clone()],
                    vec![],
                    "no power_by edge: assumed to have power".into(),
                );
            } else if has_power_edge && plugged && upstream_live {
                init.add(
                    atom("powered", &[&n]),
                    "node_state",
                    vec![id.clone()],
                    vec![],
                    "plugged into an outlet that has power".into(),
                );
            }
            if outlets.contains(&i) && !fl.contains(&Fluent::OnOff) {
                init.add(
                    atom("on", &[&n]),
                    "assumption",
                    vec![id.clone()],
                    vec![],
                    "an outlet without a switch is on".into(),
                );
            }
        }
    }
    for (&d, levels) in &levels_of {
        let id = graph.nodes[d].id.clone();
        let (source, detail) = match &graph.nodes[d].state.setting {
            Some(s) => ("node_state", format!("state.setting = {s}")),
            None => (
                "assumption",
                "setting unknown: some other level".to_string(),
            ),
        };
        init.add(
            atom("setting", &[&pn(d), &level_names[&levels[0]]]),
            source,
            vec![id.clone()],
            vec![],
            detail,
        );
        for (j, l) in levels.iter().enumerate() {
            init.add(
                atom("level-of", &[&pn(d), &level_names[l]]),
                if j == 0 { source } else { "goal" },
                vec![id.clone()],
                vec![],
                if j == 0 {
                    "its current level".to_string()
                } else {
                    format!("the goal's level {l}: the knob can turn {id} to it")
                },
            );
        }
    }
    for u in uses.iter().filter(|u| u.group == Group::Pair) {
        let e = &graph.edges[u.edge];
        if e.is_touching == Some(true) {
            init.add(
                atom("paired", &[&pn(u.trigger), &pn(u.target)]),
                "edge",
                vec![
                    graph.nodes[u.trigger].id.clone(),
                    graph.nodes[u.target].id.clone(),
                ],
                vec![e.relation_id.clone()],
                "the pair_with edge is touching: already together".into(),
            );
        }
    }

    // Objects and places.
    let mut objects: Vec<Typed> = Vec::new();
    let mut trace_objects: Vec<TraceObject> = Vec::new();
    for (i, n) in graph.nodes.iter().enumerate() {
        if !is_object[i] {
            continue;
        }
        objects.push(Typed::new(pn(i), Type::Named(Name::new(types[i].clone()))));
        trace_objects.push(TraceObject {
            name: pn(i),
            pddl_type: types[i].clone(),
            node: Some(n.id.clone()),
            label: Some(n.label.clone()),
            categories: cats[i].categories.clone(),
            place_of: vec![],
            place_reasons: vec![],
            pose: n.bbox.map(|b| Pose {
                center: b.center,
                size: b.size,
            }),
        });
    }
    let mut place_list: Vec<(String, Option<[f64; 3]>)> = vec![("start".into(), Some([0.0; 3]))];
    objects.push(Typed::new("start", Type::Named(Name::new("place"))));
    trace_objects.push(TraceObject {
        name: "start".into(),
        pddl_type: "place".into(),
        node: None,
        label: None,
        categories: vec![],
        place_of: vec![],
        place_reasons: vec!["where the robot stands when the graph was observed".into()],
        pose: Some(Pose {
            center: [0.0; 3],
            size: [0.0; 3],
        }),
    });
    let mut all_members: FxHashMap<usize, Vec<String>> = FxHashMap::default();
    for (i, n) in graph.nodes.iter().enumerate() {
        if place_of_comp.contains_key(&part.component[i]) {
            all_members
                .entry(part.component[i])
                .or_default()
                .push(n.id.clone());
        }
    }
    for (c, pname) in &place_of_comp {
        objects.push(Typed::new(pname.clone(), Type::Named(Name::new("place"))));
        let members: Vec<String> = all_members.get(c).cloned().unwrap_or_default();
        trace_objects.push(TraceObject {
            name: pname.clone(),
            pddl_type: "place".into(),
            node: None,
            label: None,
            categories: vec![],
            place_of: members,
            place_reasons: part.reasons[*c].clone(),
            pose: part.position[*c].map(|p| Pose {
                center: p,
                size: [0.0; 3],
            }),
        });
        place_list.push((pname.clone(), part.position[*c]));
    }
    for (l, n) in &level_names {
        objects.push(Typed::new(n.clone(), Type::Named(Name::new("level"))));
        let devices: Vec<String> = levels_of
            .iter()
            .filter(|(_, v)| v.contains(l))
            .map(|(&d, _)| graph.nodes[d].id.clone())
            .collect();
        trace_objects.push(TraceObject {
            name: n.clone(),
            pddl_type: "level".into(),
            node: None,
            label: Some(l.clone()),
            categories: vec![],
            place_of: devices.clone(),
            place_reasons: vec![format!("a setting level of {}", devices.join(", "))],
            pose: None,
        });
    }
    let mut numeric_trace = Vec::new();
    if costs {
        init.elems.push(InitElem::Numeric(NumericFact {
            function: FunctionTerm {
                function: Name::new("total-cost"),
                args: vec![],
            },
            value: 0.0,
        }));
        numeric_trace.push(TraceFact {
            fact: "(= (total-cost) 0)".into(),
            source: "geometry".into(),
            nodes: vec![],
            edges: vec![],
            detail: "the plan cost starts at 0".into(),
        });
        for u in uses.iter().filter(|u| hyp_preds.contains(&u.predicate)) {
            let e = &graph.edges[u.edge];
            let (value, detail) = if e.hypothesis {
                let c = e.confidence.unwrap_or(0.5).clamp(0.0, 1.0);
                let v = 1.0 + (HYPOTHESIS_PENALTY * (1.0 - c)).round();
                (
                    v,
                    format!(
                        "hypothesis edge {} with confidence {}{}: 1 + round({HYPOTHESIS_PENALTY} x (1 - {c})) = {v}",
                        e.relation_id,
                        c,
                        if e.confidence.is_none() {
                            " (unknown: 0.5)"
                        } else {
                            ""
                        }
                    ),
                )
            } else {
                (1.0, format!("confirmed edge {}: cost 1", e.relation_id))
            };
            let f = FunctionTerm {
                function: Name::new("edge-cost"),
                args: vec![
                    Term::Const(Name::new(pn(u.trigger))),
                    Term::Const(Name::new(pn(u.target))),
                ],
            };
            numeric_trace.push(TraceFact {
                fact: format!("(= {f} {value})"),
                source: "edge".into(),
                nodes: vec![
                    graph.nodes[u.trigger].id.clone(),
                    graph.nodes[u.target].id.clone(),
                ],
                edges: vec![e.relation_id.clone()],
                detail,
            });
            init.elems
                .push(InitElem::Numeric(NumericFact { function: f, value }));
        }
        for (p, pp) in &place_list {
            for (q, qp) in &place_list {
                if p == q {
                    continue;
                }
                let d = places::distance_dm(*pp, *qp, opts.default_distance_dm);
                let f = FunctionTerm {
                    function: Name::new("distance"),
                    args: vec![
                        Term::Const(Name::new(p.clone())),
                        Term::Const(Name::new(q.clone())),
                    ],
                };
                let detail = if pp.is_some() && qp.is_some() {
                    "floor distance between place centres, decimetres".to_string()
                } else {
                    format!("no boxes: default distance {} dm", opts.default_distance_dm)
                };
                numeric_trace.push(TraceFact {
                    fact: format!("(= {f} {d})"),
                    source: "geometry".into(),
                    nodes: vec![],
                    edges: vec![],
                    detail,
                });
                init.elems.push(InitElem::Numeric(NumericFact {
                    function: f,
                    value: f64::from(d),
                }));
            }
        }
    }

    // Goal.
    let goal_atoms: Vec<Atom> = goal_plan
        .atoms
        .iter()
        .map(
            |GoalAtom {
                 predicate,
                 args,
                 level,
             }| {
                let mut names: Vec<String> = args.iter().map(|&i| pn(i)).collect();
                names.extend(level.iter().map(|l| level_names[l].clone()));
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                atom(predicate, &refs)
            },
        )
        .collect();
    let goal_formula = if goal_atoms.len() == 1 {
        Formula::Atom(goal_atoms[0].clone())
    } else {
        Formula::And(goal_atoms.iter().cloned().map(Formula::Atom).collect())
    };

    // Predicates: those the schemas, init and goal use, in template order.
    let mut used_preds: IndexSet<String> = IndexSet::new();
    for a in &actions {
        if let Some(p) = &a.precondition {
            formula_preds(p, &mut used_preds);
        }
        if let Some(e) = &a.effect {
            effect_preds(e, &mut used_preds);
        }
    }
    for el in &init.elems {
        if let InitElem::Atom(a) = el {
            used_preds.insert(a.predicate.key());
        }
    }
    for a in &goal_atoms {
        used_preds.insert(a.predicate.key());
    }
    let mut predicates: Vec<PredicateDecl> = Vec::new();
    for d in k.templates.values() {
        for p in &d.predicates {
            if used_preds.contains(&p.name.key()) && !predicates.iter().any(|q| q.name == p.name) {
                predicates.push(p.clone());
            }
        }
    }
    if !levels_of.is_empty() {
        for p in ["setting", "level-of"] {
            predicates.push(PredicateDecl {
                name: Name::new(p),
                params: vec![
                    Typed::new("x", Type::Named(Name::new("item"))),
                    Typed::new("l", Type::Named(Name::new("level"))),
                ],
            });
        }
    }
    if !start_needs.is_empty() {
        predicates.push(PredicateDecl {
            name: Name::new("needs-paired"),
            params: ["d", "a", "b"]
                .iter()
                .map(|v| Typed::new(*v, Type::Named(Name::new("item"))))
                .collect(),
        });
    }
    // Types: the fixed hierarchy, with the subtypes of `fixed` objects use.
    let mut type_decls: Vec<Typed> = ["agent", "place", "item"]
        .iter()
        .map(|t| Typed::new(*t, Type::object()))
        .collect();
    if !levels_of.is_empty() {
        type_decls.push(Typed::new("level", Type::object()));
    }
    let object_has = |t: &str| {
        types
            .iter()
            .enumerate()
            .any(|(i, x)| is_object[i] && x == t)
    };
    let param_has = |t: &str| {
        actions
            .iter()
            .flat_map(|a| a.params.iter())
            .any(|p| matches!(&p.ty, Type::Named(n) if n.is(t)))
    };
    let subs: Vec<&str> = ["part", "appliance", "container", "fixture"]
        .into_iter()
        .filter(|t| object_has(t))
        .collect();
    if object_has("portable") || param_has("portable") {
        type_decls.push(Typed::new("portable", Type::Named(Name::new("item"))));
    }
    if !subs.is_empty() || param_has("fixed") {
        type_decls.push(Typed::new("fixed", Type::Named(Name::new("item"))));
    }
    for sub in subs {
        type_decls.push(Typed::new(sub, Type::Named(Name::new("fixed"))));
    }
    let mut requirements = vec![Requirement::Strips, Requirement::Typing];
    let mut functions = Vec::new();
    if costs {
        requirements.push(Requirement::Equality);
        requirements.push(Requirement::NegativePreconditions);
        requirements.push(Requirement::ActionCosts);
        functions.push(FunctionDecl {
            name: Name::new("total-cost"),
            params: vec![],
        });
        if !hyp_preds.is_empty() {
            functions.push(FunctionDecl {
                name: Name::new("edge-cost"),
                params: vec![
                    Typed::new("t", Type::Named(Name::new("item"))),
                    Typed::new("x", Type::Named(Name::new("item"))),
                ],
            });
        }
        functions.push(FunctionDecl {
            name: Name::new("distance"),
            params: vec![
                Typed::new("from", Type::Named(Name::new("place"))),
                Typed::new("to", Type::Named(Name::new("place"))),
            ],
        });
    }
    // The ADL requirements go before `:action-costs`.
    let at = requirements.len() - usize::from(costs);
    let mut adl = Vec::new();
    if !start_needs.is_empty() {
        adl.push(Requirement::DisjunctivePreconditions);
        adl.push(Requirement::UniversalPreconditions);
    }
    if adl_effects {
        adl.push(Requirement::ConditionalEffects);
    }
    requirements.splice(at..at, adl);
    let domain = Domain {
        name: Name::new(DOMAIN_NAME),
        requirements,
        types: type_decls,
        constants: vec![Typed::new("robot", Type::Named(Name::new("agent")))],
        predicates,
        functions,
        actions,
    };
    let problem_stem = graph
        .subgraph_id
        .as_deref()
        .or(graph.scene_id.as_deref())
        .unwrap_or("task");
    let problem_name = super::names::sanitize(problem_stem);
    let problem = Problem {
        name: Name::new(problem_name.clone()),
        domain: Name::new(DOMAIN_NAME),
        requirements: vec![],
        objects,
        init: init.elems,
        goal: goal_formula,
        metric: costs.then(|| Metric {
            optimization: Optimization::Minimize,
            expr: NumExpr::Function(FunctionTerm {
                function: Name::new("total-cost"),
                args: vec![],
            }),
        }),
    };
    for u in &uses {
        if let Some(n) = &u.note {
            notes.push(format!("edge {}: {n}", graph.edges[u.edge].relation_id));
        }
    }
    let mut init_trace = init.trace;
    init_trace.extend(numeric_trace);
    let goal_nodes: Vec<String> = {
        let mut v: IndexSet<String> = IndexSet::new();
        for a in &goal_plan.atoms {
            for &n in &a.args {
                v.insert(graph.nodes[n].id.clone());
            }
        }
        v.into_iter().collect()
    };
    let trace = Trace {
        domain: DOMAIN_NAME.into(),
        problem: problem_name,
        unit_cost: !costs,
        names: names
            .iter()
            .map(|(node, pddl)| NameEntry {
                pddl: pddl.into(),
                node: node.into(),
            })
            .collect(),
        objects: trace_objects,
        actions: trace_actions,
        init: init_trace,
        goal: GoalTrace {
            facts: goal_atoms.iter().map(ToString::to_string).collect(),
            source: goal_plan.source.into(),
            intent: goal_plan.intent.map(|i| i.as_str().to_string()),
            derivation: goal_plan.derivation,
            nodes: goal_nodes,
        },
        hypotheses,
        functional_edges: graph
            .edges
            .iter()
            .filter(|e| e.functional.is_some())
            .map(|e| e.relation_id.clone())
            .collect(),
        unused_edges: unused,
        omitted_nodes: omitted,
        unknown_labels,
        notes,
    };
    Ok((domain, problem, trace))
}
