//! The depot relaxation of a focused task: what makes an optimal search of
//! the focused task exact (`compile::focus`, "a kept portable set down
//! outside the focus").
//!
//! The focused task `F` has only the places of the goal's closure; the whole
//! task `T` also has the places of everything the focus left out, and a plan
//! of `T` may set a kept portable down at one of them (a *depot*) and fetch
//! it later, because that place lies on the robot's way. So `opt(T)` can be
//! below `opt(F)`. The relaxation `R` is `F` plus, for every manipulation
//! schema that works at the robot's place on a portable lying there
//! (`pick-up`, `put-down`, `place-on`), a copy that works on a portable
//! lying *at a depot* wherever the robot stands: `(located ?x ?p)` becomes
//! `(stashed ?x)` and `(at robot ?p)` is dropped (`put-down-at-depot`,
//! `pick-up-at-depot`, `place-on-at-depot`, same costs).
//!
//! # Why `opt(R) <= opt(T)`
//!
//! Take any plan `P` of `T`; `compile::focus` turns it into a plan of `F`
//! by dropping the steps of left-out edges and left-out portables and
//! merging every run of navigations into one (the distance of `F` between
//! two places is the whole task's shortest way). What that construction
//! cannot keep are the steps at places outside `F`. By the checks of
//! [`relax`], the only steps of kept objects that can happen at such a
//! place `q` are the copied schemas: every other schema with a place
//! parameter either moves the robot or reads a static fact about the place
//! (a fixed part `located` there, a device `in-view` from it), and static
//! facts of kept objects name only places of `F`. So map `(located x q)`,
//! for `q` outside `F`, to `(stashed x)`, and each step at `q` to its
//! `-at-depot` copy, done at the last place of `F` the robot stood at (the
//! copies do not read the robot's place; their order is kept, so the hand
//! and every held object go through the same states). The result is a plan
//! of `R`: the navigations between places of `F` cost at most the runs
//! they replace, the copies cost what the originals cost, and the goal
//! (over kept nodes, no robot place, no depot) holds at the end. Hence
//! `opt(R) <= opt(T)`, and `R` is solvable when `T` is.
//!
//! # How the pipeline uses it
//!
//! `F` is `R` without the copies, so a plan of `R` that uses none of them
//! is a plan of `F`, hence of `T`; and a plan of `R` whose every depot step
//! for an object happens at one robot place `p` becomes a plan of `F` by
//! setting the object down at `p` instead ([`DepotRelaxation::realize`];
//! the same costs). With `opt(T) <= opt(F)` from `compile::focus`, an
//! optimal search on `R` therefore gives:
//!
//! - a plan without depots, or one realized at the robot's places: a plan
//!   of `T` of cost `opt(R) <= opt(T)`, so it is optimal for `T` (and
//!   `opt(F) = opt(T)`);
//! - otherwise a lower bound: `R` may fetch a portable from a depot the
//!   robot never passed (a copy works from anywhere), so `opt(R)` can be
//!   below `opt(T)`. The pipeline then searches `F` too: an optimum of `F`
//!   equal to `opt(R)` is optimal for `T`; a dearer one leaves the gap
//!   open, and the pipeline plans for the whole graph (small graphs), or
//!   keeps `F`'s plan and reports `opt(R) <= opt(T) <= opt(F)` (graphs
//!   too big for an optimal search of the whole task).
//!
//! A relaxation that [`relax`] cannot build (a schema reads the robot's
//! place or a portable's place in a way the copies do not cover) is
//! reported as [`NotRelaxable`], and the pipeline plans for `F` as before.

use crate::pddl::{Action, Atom, Domain, Effect, Formula, Name, NumExpr, Plan, PlanStep, Problem};
use crate::pddl::{InitElem, PredicateDecl, Term, Type, Typed};

/// The relaxed domain, with the copies it added.
#[derive(Debug, Clone, PartialEq)]
pub struct DepotRelaxation {
    /// The focused domain plus the `-at-depot` copies and `stashed`.
    pub domain: Domain,
    /// Each copy: its name, the original schema's name and the index of the
    /// original's place parameter.
    pub copies: Vec<DepotCopy>,
}

/// One `-at-depot` copy of a manipulation schema.
#[derive(Debug, Clone, PartialEq)]
pub struct DepotCopy {
    /// The copy's name.
    pub name: Name,
    /// The original schema's name.
    pub original: Name,
    /// Where the original's place parameter is in its parameter list.
    pub place_index: usize,
    /// The copy's parameters whose objects are at a depot or put there
    /// (their indices in the copy's parameter list).
    pub stashed_params: Vec<usize>,
}

/// Why a focused domain has no depot relaxation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no depot relaxation: {0}")]
pub struct NotRelaxable(pub String);

/// Builds the depot relaxation of a focused domain; `Ok` with no copies
/// when no schema works on a portable at the robot's place (then `R = F`).
pub fn relax(domain: &Domain) -> Result<DepotRelaxation, NotRelaxable> {
    let places = place_types(domain);
    let fixed = types_below(domain, "fixed");
    for ax in &domain.axioms {
        if mentions(&ax.body, &["at", "located"]) {
            return Err(NotRelaxable(format!(
                "the derived predicate {} reads where the robot or an item is",
                ax.predicate
            )));
        }
    }
    let stashed = fresh_predicate(domain, "stashed");
    let item_ty = domain
        .predicates
        .iter()
        .find(|p| p.name.is("located"))
        .and_then(|p| p.params.first())
        .map_or_else(Type::object, |t| t.ty.clone());
    let mut copies = Vec::new();
    let mut actions = Vec::new();
    for a in &domain.actions {
        if moves_robot(a) {
            // The proof replaces runs of navigations by one; another schema
            // that moves the robot is not covered.
            if !a.name.is("navigate") {
                return Err(NotRelaxable(format!(
                    "{} moves the robot and is no navigation",
                    a.name
                )));
            }
            continue;
        }
        let place_params: Vec<usize> = (0..a.params.len())
            .filter(|&i| within(&a.params[i].ty, &places))
            .collect();
        let &[k] = place_params.as_slice() else {
            if place_params.is_empty() {
                continue;
            }
            return Err(NotRelaxable(format!(
                "{} has more than one place parameter",
                a.name
            )));
        };
        let p = a.params[k].name.clone();
        match copy_of(a, k, &p, &stashed, domain, &fixed)? {
            Some((copy, stashed_params)) => {
                copies.push(DepotCopy {
                    name: copy.name.clone(),
                    original: a.name.clone(),
                    place_index: k,
                    stashed_params,
                });
                actions.push(copy);
            }
            None => continue,
        }
    }
    let mut out = domain.clone();
    if !copies.is_empty() {
        out.predicates.push(PredicateDecl {
            name: stashed.clone(),
            params: vec![Typed::new(Name::new("x"), item_ty)],
        });
        out.actions.extend(actions);
    }
    Ok(DepotRelaxation {
        domain: out,
        copies,
    })
}

impl DepotRelaxation {
    /// Whether `plan` uses a depot copy.
    pub fn uses_depot(&self, plan: &Plan) -> bool {
        plan.steps.iter().any(|s| self.copy(&s.action).is_some())
    }

    fn copy(&self, action: &Name) -> Option<&DepotCopy> {
        self.copies.iter().find(|c| &c.name == action)
    }

    /// The plan with every depot step replaced by the original schema at
    /// the robot's place, when each object's depot steps all happen at one
    /// place; `None` otherwise. The result is meant for the focused task
    /// and still has to be validated on it.
    pub fn realize(&self, problem: &Problem, plan: &Plan) -> Option<Plan> {
        let mut at = problem.init.iter().find_map(|e| match e {
            InitElem::Atom(a) if a.predicate.is("at") && a.args.len() == 2 => match &a.args[..] {
                [Term::Const(r), Term::Const(p)] if r.is("robot") => Some(p.clone()),
                _ => None,
            },
            _ => None,
        })?;
        // First pass: the robot's place at each step; each object's depot
        // place must be one.
        let mut depot_of: Vec<(Name, Name)> = Vec::new();
        let mut places = Vec::with_capacity(plan.steps.len());
        for s in &plan.steps {
            places.push(at.clone());
            if let Some(c) = self.copy(&s.action) {
                for &i in &c.stashed_params {
                    let o = s.args.get(i)?;
                    match depot_of.iter().find(|(x, _)| x == o) {
                        Some((_, p)) if p != &at => return None,
                        Some(_) => {}
                        None => depot_of.push((o.clone(), at.clone())),
                    }
                }
            } else if let Some(to) = robot_destination(&self.domain, s) {
                at = to;
            }
        }
        let steps = plan
            .steps
            .iter()
            .zip(places)
            .map(|(s, place)| match self.copy(&s.action) {
                Some(c) => {
                    let mut args = s.args.clone();
                    args.insert(c.place_index.min(args.len()), place);
                    PlanStep {
                        action: c.original.clone(),
                        args,
                    }
                }
                None => s.clone(),
            })
            .collect();
        Some(Plan { steps })
    }
}

/// Where step `s` moves the robot, when its schema adds `(at robot ?v)`.
fn robot_destination(domain: &Domain, s: &PlanStep) -> Option<Name> {
    let a = domain.actions.iter().find(|a| a.name == s.action)?;
    let mut dest = None;
    walk_effect(a.effect.as_ref()?, &mut |e| {
        if let Effect::Add(atom) = e {
            if let [Term::Const(r), Term::Var(v)] = &atom.args[..] {
                if atom.predicate.is("at") && r.is("robot") {
                    if let Some(i) = a.params.iter().position(|t| &t.name == v) {
                        dest = s.args.get(i).cloned();
                    }
                }
            }
        }
    });
    dest
}

/// The copy of `a` whose place parameter (index `k`, name `p`) is a depot,
/// with the copy's parameters that are stashed; `None` when `a` cannot work
/// at a place outside the focus (it reads a static fact of its place).
fn copy_of(
    a: &Action,
    k: usize,
    p: &Name,
    stashed: &Name,
    domain: &Domain,
    fixed: &[Name],
) -> Result<Option<(Action, Vec<usize>)>, NotRelaxable> {
    let refuse = |what: &str| NotRelaxable(format!("{} {what}", a.name));
    let mut pre: Vec<Formula> = Vec::new();
    let mut stashed_vars: Vec<Name> = Vec::new();
    let conjuncts: Vec<&Formula> = match &a.precondition {
        None => Vec::new(),
        Some(Formula::And(v)) => v.iter().collect(),
        Some(f) => vec![f],
    };
    for c in conjuncts {
        if !formula_has_var(c, p) {
            pre.push(c.clone());
            continue;
        }
        let Formula::Atom(atom) = c else {
            return Err(refuse(
                "reads its place in a condition that is not a plain atom",
            ));
        };
        if is_robot_at(atom, p) {
            continue;
        }
        if let Some(v) = located_var(atom, p) {
            let ty = a.params.iter().find(|t| t.name == v).map(|t| &t.ty);
            if ty.is_some_and(|t| within(t, fixed)) {
                // A fixed item lies only at its own place, one of the focus.
                return Ok(None);
            }
            pre.push(Formula::Atom(stashed_atom(stashed, &v)));
            if !stashed_vars.contains(&v) {
                stashed_vars.push(v);
            }
            continue;
        }
        if is_static(domain, &atom.predicate) {
            // Only places of the focus have static facts of kept objects.
            return Ok(None);
        }
        return Err(refuse(&format!(
            "reads its place through ({} ...), which actions change",
            atom.predicate
        )));
    }
    let effect = match &a.effect {
        None => None,
        Some(e) => Some(copy_effect(e, p, stashed, &mut stashed_vars).map_err(|w| refuse(&w))?),
    };
    if stashed_vars.is_empty() {
        return Err(refuse("works at any place without an item lying there"));
    }
    let mut params = a.params.clone();
    params.remove(k);
    let stashed_params = stashed_vars
        .iter()
        .filter_map(|v| params.iter().position(|t| &t.name == v))
        .collect();
    let name = fresh_action(domain, &format!("{}-at-depot", a.name));
    Ok(Some((
        Action {
            name,
            params,
            precondition: Some(Formula::And(pre)),
            effect,
        },
        stashed_params,
    )))
}

fn copy_effect(
    e: &Effect,
    p: &Name,
    stashed: &Name,
    vars: &mut Vec<Name>,
) -> Result<Effect, String> {
    Ok(match e {
        Effect::And(v) => Effect::And(
            v.iter()
                .map(|x| copy_effect(x, p, stashed, vars))
                .collect::<Result<_, _>>()?,
        ),
        Effect::Add(a) | Effect::Del(a) if atom_has_var(a, p) => {
            let Some(v) = located_var(a, p) else {
                return Err(format!("changes ({} ...) of its place", a.predicate));
            };
            if !vars.contains(&v) {
                vars.push(v.clone());
            }
            let s = stashed_atom(stashed, &v);
            if matches!(e, Effect::Add(_)) {
                Effect::Add(s)
            } else {
                Effect::Del(s)
            }
        }
        Effect::Add(_) | Effect::Del(_) => e.clone(),
        Effect::Increase(f, n) => {
            let in_expr = match n {
                NumExpr::Number(_) => false,
                NumExpr::Function(g) => g.args.iter().any(|t| is_var(t, p)),
            };
            if f.args.iter().any(|t| is_var(t, p)) || in_expr {
                return Err("has a cost that depends on its place".into());
            }
            e.clone()
        }
        Effect::Forall(_, x) | Effect::When(_, x) => {
            let mut found = false;
            walk_effect(x, &mut |y| {
                if let Effect::Add(a) | Effect::Del(a) = y {
                    found |= atom_has_var(a, p);
                }
            });
            if let Effect::When(c, _) = e {
                found |= formula_has_var(c, p);
            }
            if found {
                return Err("has a conditional or quantified effect on its place".into());
            }
            e.clone()
        }
    })
}

fn walk_effect(e: &Effect, f: &mut dyn FnMut(&Effect)) {
    f(e);
    match e {
        Effect::And(v) => v.iter().for_each(|x| walk_effect(x, f)),
        Effect::Forall(_, x) | Effect::When(_, x) => walk_effect(x, f),
        _ => {}
    }
}

fn is_var(t: &Term, p: &Name) -> bool {
    matches!(t, Term::Var(v) if v == p)
}

fn atom_has_var(a: &Atom, p: &Name) -> bool {
    a.args.iter().any(|t| is_var(t, p))
}

fn formula_has_var(f: &Formula, p: &Name) -> bool {
    match f {
        Formula::Atom(a) => atom_has_var(a, p),
        Formula::Eq(x, y) => is_var(x, p) || is_var(y, p),
        Formula::Not(x) => formula_has_var(x, p),
        Formula::And(v) | Formula::Or(v) => v.iter().any(|x| formula_has_var(x, p)),
        Formula::Imply(x, y) => formula_has_var(x, p) || formula_has_var(y, p),
        Formula::Exists(_, x) | Formula::Forall(_, x) => formula_has_var(x, p),
    }
}

fn mentions(f: &Formula, preds: &[&str]) -> bool {
    match f {
        Formula::Atom(a) => preds.iter().any(|p| a.predicate.is(p)),
        Formula::Eq(..) => false,
        Formula::Not(x) | Formula::Exists(_, x) | Formula::Forall(_, x) => mentions(x, preds),
        Formula::And(v) | Formula::Or(v) => v.iter().any(|x| mentions(x, preds)),
        Formula::Imply(x, y) => mentions(x, preds) || mentions(y, preds),
    }
}

/// `(at robot ?p)`.
fn is_robot_at(a: &Atom, p: &Name) -> bool {
    a.predicate.is("at")
        && matches!(&a.args[..], [Term::Const(r), t] if r.is("robot") && is_var(t, p))
}

/// `?v` of `(located ?v ?p)`.
fn located_var(a: &Atom, p: &Name) -> Option<Name> {
    match &a.args[..] {
        [Term::Var(v), t] if a.predicate.is("located") && is_var(t, p) && v != p => Some(v.clone()),
        _ => None,
    }
}

fn stashed_atom(stashed: &Name, v: &Name) -> Atom {
    Atom {
        predicate: stashed.clone(),
        args: vec![Term::Var(v.clone())],
    }
}

/// Whether a schema adds `(at robot ?v)`: it moves the robot.
fn moves_robot(a: &Action) -> bool {
    let mut moves = false;
    if let Some(e) = &a.effect {
        walk_effect(e, &mut |x| {
            if let Effect::Add(atom) = x {
                moves |= atom.predicate.is("at")
                    && matches!(atom.args.first(), Some(Term::Const(r)) if r.is("robot"));
            }
        });
    }
    moves
}

/// Whether no action changes `pred` and no axiom derives it.
fn is_static(domain: &Domain, pred: &Name) -> bool {
    if domain.is_derived(pred) {
        return false;
    }
    !domain.actions.iter().any(|a| {
        let mut changed = false;
        if let Some(e) = &a.effect {
            walk_effect(e, &mut |x| {
                if let Effect::Add(atom) | Effect::Del(atom) = x {
                    changed |= &atom.predicate == pred;
                }
            });
        }
        changed
    })
}

/// `place` and every type below it.
fn place_types(domain: &Domain) -> Vec<Name> {
    types_below(domain, "place")
}

/// `root` and every type below it.
fn types_below(domain: &Domain, root: &str) -> Vec<Name> {
    let mut out = vec![Name::new(root)];
    loop {
        let before = out.len();
        for t in &domain.types {
            let parent_is_place = match &t.ty {
                Type::Named(n) => out.contains(n),
                Type::Either(v) => v.iter().all(|n| out.contains(n)),
            };
            if parent_is_place && !out.contains(&t.name) {
                out.push(t.name.clone());
            }
        }
        if out.len() == before {
            return out;
        }
    }
}

fn within(ty: &Type, places: &[Name]) -> bool {
    match ty {
        Type::Named(n) => places.contains(n),
        Type::Either(v) => !v.is_empty() && v.iter().all(|n| places.contains(n)),
    }
}

fn fresh_predicate(domain: &Domain, stem: &str) -> Name {
    let taken = |n: &str| domain.predicates.iter().any(|p| p.name.is(n));
    fresh(stem, taken)
}

fn fresh_action(domain: &Domain, stem: &str) -> Name {
    let taken = |n: &str| domain.actions.iter().any(|a| a.name.is(n));
    fresh(stem, taken)
}

fn fresh(stem: &str, taken: impl Fn(&str) -> bool) -> Name {
    if !taken(stem) {
        return Name::new(stem);
    }
    let mut k = 2;
    loop {
        let n = format!("{stem}-{k}");
        if !taken(&n) {
            return Name::new(n);
        }
        k += 1;
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::pddl::{parse_domain, parse_problem};

    const DOMAIN: &str = "(define (domain d)
      (:requirements :strips :typing)
      (:types agent place item - object portable fixed - item)
      (:constants robot - agent)
      (:predicates (at ?a - agent ?p - place) (located ?x - item ?p - place)
                   (hand-free ?a - agent) (holding ?a - agent ?x - item)
                   (controls ?t - item ?d - item) (in-view ?d - item ?p - place)
                   (pairs ?a - item ?b - item) (paired ?a - item ?b - item)
                   (on ?d - item) (off ?d - item))
      (:action navigate :parameters (?from ?to - place)
        :precondition (at robot ?from)
        :effect (and (not (at robot ?from)) (at robot ?to)))
      (:action pick-up :parameters (?x - portable ?p - place)
        :precondition (and (at robot ?p) (located ?x ?p) (hand-free robot))
        :effect (and (holding robot ?x) (not (located ?x ?p)) (not (hand-free robot))))
      (:action put-down :parameters (?x - portable ?p - place)
        :precondition (and (at robot ?p) (holding robot ?x))
        :effect (and (located ?x ?p) (hand-free robot) (not (holding robot ?x))))
      (:action place-on :parameters (?a - portable ?b - item ?p - place)
        :precondition (and (pairs ?a ?b) (holding robot ?a) (located ?b ?p) (at robot ?p))
        :effect (and (paired ?a ?b) (located ?a ?p) (hand-free robot) (not (holding robot ?a))))
      (:action switch-on :parameters (?s - fixed ?d - item ?p - place)
        :precondition (and (controls ?s ?d) (located ?s ?p) (at robot ?p) (hand-free robot) (off ?d))
        :effect (and (on ?d) (not (off ?d))))
      (:action remote-on :parameters (?r - portable ?d - item ?p - place)
        :precondition (and (controls ?r ?d) (holding robot ?r) (at robot ?p) (in-view ?d ?p) (off ?d))
        :effect (and (on ?d) (not (off ?d)))))";

    const PROBLEM: &str = "(define (problem p) (:domain d)
      (:objects start near-a near-b - place remote - portable)
      (:init (at robot start) (located remote near-a) (hand-free robot))
      (:goal (hand-free robot)))";

    #[test]
    fn the_portable_schemas_get_depot_copies_and_the_others_none() {
        let d = parse_domain(DOMAIN).unwrap();
        let r = relax(&d).unwrap();
        let names: Vec<&str> = r.copies.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["pick-up-at-depot", "put-down-at-depot", "place-on-at-depot"]
        );
        let pick = r
            .domain
            .actions
            .iter()
            .find(|a| a.name.is("pick-up-at-depot"))
            .unwrap();
        assert_eq!(
            pick.precondition.as_ref().unwrap().to_string(),
            "(and (stashed ?x) (hand-free robot))"
        );
        assert_eq!(pick.params.len(), 1);
        let place_on = &r.copies[2];
        assert_eq!(place_on.place_index, 2);
        // Both the held portable (put at the depot) and the target (lying
        // there) are stashed.
        assert_eq!(place_on.stashed_params, [1, 0]);
        assert!(r.domain.predicates.iter().any(|p| p.name.is("stashed")));
        assert_eq!(r.domain.actions.len(), d.actions.len() + 3);
    }

    #[test]
    fn a_schema_that_reads_its_place_otherwise_is_refused_by_name() {
        let text = DOMAIN.replace(
            "(:action switch-on",
            "(:action mark :parameters (?p - place)
               :precondition (and (at robot ?p) (off ?p)) :effect (on ?p))
             (:action switch-on",
        );
        let d = parse_domain(&text).unwrap();
        let e = relax(&d).unwrap_err();
        assert!(
            e.to_string().contains("mark reads its place through (off"),
            "{e}"
        );
    }

    fn plan(steps: &[&str]) -> Plan {
        let steps = steps
            .iter()
            .map(|s| {
                let mut w = s.split(' ');
                PlanStep {
                    action: Name::new(w.next().unwrap()),
                    args: w.map(Name::new).collect(),
                }
            })
            .collect();
        Plan { steps }
    }

    #[test]
    fn depot_steps_at_one_place_are_set_down_there_and_others_are_not() {
        let d = parse_domain(DOMAIN).unwrap();
        let p = parse_problem(PROBLEM).unwrap();
        let r = relax(&d).unwrap();
        let same = plan(&[
            "navigate start near-a",
            "pick-up remote near-a",
            "navigate near-a near-b",
            "put-down-at-depot remote",
            "pick-up-at-depot remote",
        ]);
        assert!(r.uses_depot(&same));
        let done = r.realize(&p, &same).unwrap();
        let text: Vec<String> = done.steps.iter().map(ToString::to_string).collect();
        assert_eq!(
            text[3..],
            ["(put-down remote near-b)", "(pick-up remote near-b)"]
        );
        assert!(!r.uses_depot(&done));
        let apart = plan(&[
            "navigate start near-a",
            "pick-up remote near-a",
            "put-down-at-depot remote",
            "navigate near-a near-b",
            "pick-up-at-depot remote",
        ]);
        assert_eq!(r.realize(&p, &apart), None);
    }
}
