//! Declarations: the problem's objects (nodes, places, levels) with their
//! trace entries, the goal formula, and the domain's predicates, types,
//! requirements and functions, each only as far as the task uses them.

use indexmap::IndexSet;

use super::super::goal::{GoalAtom, GoalPlan};
use super::super::trace::{ObjectType, Pose, TraceObject};
use super::costs::Costs;
use super::levels::Levels;
use super::objects::Objects;
use super::placement::Placement;
use super::{Cx, atom, patch};
use crate::pddl::*;

fn named(t: &str) -> Type {
    Type::Named(Name::new(t))
}

/// The problem's objects: the object nodes, `start`, the places, the
/// levels, each with its trace entry.
pub(crate) fn objects(
    cx: &Cx<'_>,
    objs: &Objects,
    placement: &Placement,
    levels: &Levels,
) -> (Vec<Typed>, Vec<TraceObject>) {
    let graph = cx.graph;
    let mut objects: Vec<Typed> = Vec::new();
    let mut trace: Vec<TraceObject> = Vec::new();
    for i in objs.nodes() {
        let n = &graph.nodes[i];
        objects.push(Typed::new(objs.pn(i), named(cx.types[i].as_str())));
        trace.push(TraceObject {
            name: objs.pn(i),
            pddl_type: cx.types[i],
            node: Some(n.id.clone()),
            label: Some(n.label.clone()),
            categories: cx.cats[i].categories.clone(),
            place_of: vec![],
            place_reasons: vec![],
            pose: n.bbox.map(|b| Pose {
                center: b.center,
                size: b.size,
            }),
        });
    }
    objects.push(Typed::new("start", named("place")));
    trace.push(TraceObject {
        name: "start".into(),
        pddl_type: ObjectType::Place,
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
    let part = &placement.part;
    // Every node of a component stands at its place, objects or not.
    let mut members_of: rustc_hash::FxHashMap<usize, Vec<String>> = Default::default();
    for (i, n) in graph.nodes.iter().enumerate() {
        if placement.place_of_comp.contains_key(&part.component[i]) {
            members_of
                .entry(part.component[i])
                .or_default()
                .push(n.id.clone());
        }
    }
    for (c, pname) in &placement.place_of_comp {
        objects.push(Typed::new(pname.clone(), named("place")));
        let members = members_of.remove(c).unwrap_or_default();
        trace.push(TraceObject {
            name: pname.clone(),
            pddl_type: ObjectType::Place,
            node: None,
            label: None,
            categories: vec![],
            place_of: members,
            place_reasons: part.reasons(*c, graph),
            pose: part.position[*c].map(|p| Pose {
                center: p,
                size: [0.0; 3],
            }),
        });
    }
    for (l, n) in &placement.level_names {
        objects.push(Typed::new(n.clone(), named("level")));
        let devices: Vec<String> = levels
            .of
            .iter()
            .filter(|(_, v)| v.contains(l))
            .map(|(&d, _)| cx.id(d))
            .collect();
        trace.push(TraceObject {
            name: n.clone(),
            pddl_type: ObjectType::Level,
            node: None,
            label: Some(l.clone()),
            categories: vec![],
            place_of: devices.clone(),
            place_reasons: vec![format!("a setting level of {}", devices.join(", "))],
            pose: None,
        });
    }
    (objects, trace)
}

/// The goal atoms with PDDL names.
pub(crate) fn goal_atoms(goal: &GoalPlan, objs: &Objects, placement: &Placement) -> Vec<Atom> {
    goal.atoms
        .iter()
        .map(
            |GoalAtom {
                 predicate,
                 args,
                 level,
             }| {
                let mut names: Vec<String> = args.iter().map(|&i| objs.pn(i)).collect();
                names.extend(level.iter().map(|l| placement.level_names[l].clone()));
                let refs: Vec<&str> = names.iter().map(String::as_str).collect();
                atom(predicate.as_str(), &refs)
            },
        )
        .collect()
}

/// The goal formula: the atom, or their conjunction.
pub(crate) fn goal_formula(atoms: &[Atom]) -> Formula {
    if let [one] = atoms {
        Formula::Atom(one.clone())
    } else {
        Formula::And(atoms.iter().cloned().map(Formula::Atom).collect())
    }
}

/// The predicates the schemas, init and goal use, in template order, then
/// `setting` and `level-of` (with levels) and `needs-paired` (with needs).
pub(crate) fn predicates(
    cx: &Cx<'_>,
    actions: &[Action],
    init: &[InitElem],
    goal: &[Atom],
    levels: bool,
    needs: bool,
) -> Vec<PredicateDecl> {
    let mut used: IndexSet<String> = IndexSet::new();
    for a in actions {
        if let Some(p) = &a.precondition {
            patch::formula_preds(p, &mut used);
        }
        if let Some(e) = &a.effect {
            patch::effect_preds(e, &mut used);
        }
    }
    for el in init {
        if let InitElem::Atom(a) = el {
            used.insert(a.predicate.key());
        }
    }
    for a in goal {
        used.insert(a.predicate.key());
    }
    let mut predicates: Vec<PredicateDecl> = Vec::new();
    for d in cx.k.templates.values() {
        for p in &d.predicates {
            if used.contains(&p.name.key()) && !predicates.iter().any(|q| q.name == p.name) {
                predicates.push(p.clone());
            }
        }
    }
    if levels {
        for p in ["setting", "level-of"] {
            predicates.push(PredicateDecl {
                name: Name::new(p),
                params: vec![
                    Typed::new("x", named("item")),
                    Typed::new("l", named("level")),
                ],
            });
        }
    }
    if used.contains("adjacent") {
        // The place graph's links (`costs::Travel::links`).
        predicates.push(PredicateDecl {
            name: Name::new("adjacent"),
            params: vec![
                Typed::new("from", named("place")),
                Typed::new("to", named("place")),
            ],
        });
    }
    if needs {
        predicates.push(PredicateDecl {
            name: Name::new("needs-paired"),
            params: ["d", "a", "b"]
                .iter()
                .map(|v| Typed::new(*v, named("item")))
                .collect(),
        });
    }
    predicates
}

/// The type hierarchy: `agent`, `place`, `item` (and `level`), with the
/// subtypes of `item` and `fixed` the objects and parameters use.
pub(crate) fn types(cx: &Cx<'_>, objs: &Objects, actions: &[Action], levels: bool) -> Vec<Typed> {
    let mut decls: Vec<Typed> = ["agent", "place", "item"]
        .iter()
        .map(|t| Typed::new(*t, Type::object()))
        .collect();
    if levels {
        decls.push(Typed::new("level", Type::object()));
    }
    let object_has = |t: ObjectType| objs.nodes().any(|i| cx.types[i] == t);
    let param_has = |t: &str| {
        actions
            .iter()
            .flat_map(|a| a.params.iter())
            .any(|p| matches!(&p.ty, Type::Named(n) if n.is(t)))
    };
    let subs: Vec<ObjectType> = [
        ObjectType::Part,
        ObjectType::Appliance,
        ObjectType::Container,
        ObjectType::Fixture,
    ]
    .into_iter()
    .filter(|&t| object_has(t))
    .collect();
    if object_has(ObjectType::Portable) || param_has("portable") {
        decls.push(Typed::new("portable", named("item")));
    }
    if !subs.is_empty() || param_has("fixed") {
        decls.push(Typed::new("fixed", named("item")));
    }
    for sub in subs {
        decls.push(Typed::new(sub.as_str(), named("fixed")));
    }
    decls
}

/// The requirements and functions: `:strips :typing`, the ADL ones the
/// patched schemas need (before `:action-costs`), and with costs
/// `:equality :negative-preconditions :action-costs` with `total-cost`,
/// `edge-cost` (with hypotheses) and `distance`.
pub(crate) fn requirements(
    costs: &Costs,
    needs: bool,
    adl_effects: bool,
) -> (Vec<Requirement>, Vec<FunctionDecl>) {
    let mut requirements = vec![Requirement::Strips, Requirement::Typing];
    let mut functions = Vec::new();
    if costs.on {
        requirements.push(Requirement::Equality);
        requirements.push(Requirement::NegativePreconditions);
        requirements.push(Requirement::ActionCosts);
        functions.push(FunctionDecl {
            name: Name::new("total-cost"),
            params: vec![],
        });
        if !costs.hyp_preds.is_empty() {
            functions.push(FunctionDecl {
                name: Name::new("edge-cost"),
                params: vec![
                    Typed::new("t", named("item")),
                    Typed::new("x", named("item")),
                ],
            });
        }
        functions.push(FunctionDecl {
            name: Name::new("distance"),
            params: vec![
                Typed::new("from", named("place")),
                Typed::new("to", named("place")),
            ],
        });
    }
    // The ADL requirements go before `:action-costs`.
    let at = requirements.len() - usize::from(costs.on);
    let mut adl = Vec::new();
    if needs {
        adl.push(Requirement::DisjunctivePreconditions);
        adl.push(Requirement::UniversalPreconditions);
    }
    if adl_effects {
        adl.push(Requirement::ConditionalEffects);
    }
    requirements.splice(at..at, adl);
    (requirements, functions)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adl_requirements_go_before_action_costs() {
        let costs = Costs {
            on: true,
            hyp_preds: ["adjusts"].into_iter().collect(),
            links: false,
        };
        let (r, f) = requirements(&costs, true, true);
        assert_eq!(
            r,
            [
                Requirement::Strips,
                Requirement::Typing,
                Requirement::Equality,
                Requirement::NegativePreconditions,
                Requirement::DisjunctivePreconditions,
                Requirement::UniversalPreconditions,
                Requirement::ConditionalEffects,
                Requirement::ActionCosts
            ]
        );
        let names: Vec<&str> = f.iter().map(|x| x.name.as_str()).collect();
        assert_eq!(names, ["total-cost", "edge-cost", "distance"]);
        let (r, f) = requirements(&Costs::default(), false, true);
        assert_eq!(
            r,
            [
                Requirement::Strips,
                Requirement::Typing,
                Requirement::ConditionalEffects
            ]
        );
        assert!(f.is_empty());
    }

    #[test]
    fn one_goal_atom_stays_bare() {
        let a = atom("on", &["lamp"]);
        assert_eq!(
            goal_formula(std::slice::from_ref(&a)),
            Formula::Atom(a.clone())
        );
        assert_eq!(
            goal_formula(&[a.clone(), a.clone()]).to_string(),
            "(and (on lamp) (on lamp))"
        );
    }
}
