//! The STRIPS view of a compiled task for relaxed reachability.
//!
//! The compiler emits two ADL forms: a universal precondition over a static
//! predicate, `(forall (?x ?y) (imply (needs-paired ?d ?x ?y) (paired ?x ?y)))`,
//! and conditional effects, `(forall (?x) (when (and ...) (powered ?x)))`.
//! The relaxed grounder handles conjunctions of atoms only, so verification
//! grounds this view instead: a universal precondition becomes one copy of
//! the schema per value of its free variables in the static facts (with
//! `(= ?d o)` and the instantiated consequents) plus a copy for every other
//! value (with `(not (= ?d o))`, which the relaxed fixpoint may ignore: an
//! over-approximation); a conditional effect becomes an extra schema whose
//! precondition adds the effect's condition and whose effect is its adds.
//! Any other formula is dropped from preconditions (over-approximation).
//! Relaxed reachability in the view is sound for proving a goal unreachable;
//! the view is for verification only, never for search.

use indexmap::IndexSet;

use crate::pddl::*;

/// The STRIPS view of `domain`, or `None` when it is STRIPS already.
pub fn strips_relaxation(domain: &Domain, problem: &Problem) -> Option<Domain> {
    let adl = domain.actions.iter().any(|a| {
        a.precondition.as_ref().is_some_and(complex_formula)
            || a.effect.as_ref().is_some_and(complex_effect)
    });
    if !adl {
        return None;
    }
    let mut changing: IndexSet<String> = IndexSet::new();
    for a in &domain.actions {
        if let Some(e) = &a.effect {
            changed(e, &mut changing);
        }
    }
    let mut actions = Vec::new();
    for a in &domain.actions {
        let mut base = Vec::new();
        let mut quantified = Vec::new();
        if let Some(p) = &a.precondition {
            split_pre(p, &mut base, &mut quantified);
        }
        let mut plain = Vec::new();
        let mut conditional = Vec::new();
        if let Some(e) = &a.effect {
            split_effect(e, &[], &[], &mut plain, &mut conditional);
        }
        // One precondition variant per combination of the quantified
        // conjuncts' expansions.
        let mut variants: Vec<Vec<Formula>> = vec![base.clone()];
        for (vars, s, p) in &quantified {
            if changing.contains(&s.predicate.key()) {
                continue; // not static: dropped (over-approximation)
            }
            let opts = expand(vars, s, p, problem);
            variants = variants
                .into_iter()
                .flat_map(|v| {
                    opts.iter().map(move |o| {
                        let mut v = v.clone();
                        v.extend(o.iter().cloned());
                        v
                    })
                })
                .collect();
        }
        for pre in variants {
            actions.push(Action {
                name: a.name.clone(),
                params: a.params.clone(),
                precondition: Some(Formula::And(pre.clone())),
                effect: Some(Effect::And(plain.clone())),
            });
            for (vars, cond, adds) in &conditional {
                let mut params = a.params.clone();
                params.extend(vars.iter().cloned());
                let mut p = pre.clone();
                p.extend(cond.iter().cloned());
                actions.push(Action {
                    name: a.name.clone(),
                    params,
                    precondition: Some(Formula::And(p)),
                    effect: Some(Effect::And(adds.iter().cloned().map(Effect::Add).collect())),
                });
            }
        }
    }
    Some(Domain {
        actions,
        ..domain.clone()
    })
}

fn complex_formula(f: &Formula) -> bool {
    match f {
        Formula::Atom(_) | Formula::Eq(..) => false,
        Formula::Not(x) => !matches!(x.as_ref(), Formula::Eq(..)),
        Formula::And(v) => v.iter().any(complex_formula),
        _ => true,
    }
}

fn complex_effect(e: &Effect) -> bool {
    match e {
        Effect::And(v) => v.iter().any(complex_effect),
        Effect::Forall(..) | Effect::When(..) => true,
        _ => false,
    }
}

fn changed(e: &Effect, out: &mut IndexSet<String>) {
    match e {
        Effect::Add(a) | Effect::Del(a) => {
            out.insert(a.predicate.key());
        }
        Effect::And(v) => v.iter().for_each(|x| changed(x, out)),
        Effect::Forall(_, x) | Effect::When(_, x) => changed(x, out),
        Effect::Increase(..) => {}
    }
}

/// A universal precondition `(forall vars (imply S P))` with atoms S, P.
type Quantified = (Vec<Typed>, Atom, Atom);

fn split_pre(f: &Formula, base: &mut Vec<Formula>, quantified: &mut Vec<Quantified>) {
    match f {
        Formula::And(v) => v.iter().for_each(|x| split_pre(x, base, quantified)),
        Formula::Atom(_) | Formula::Eq(..) => base.push(f.clone()),
        Formula::Not(x) if matches!(x.as_ref(), Formula::Eq(..)) => base.push(f.clone()),
        Formula::Forall(vars, body) => {
            if let Formula::Imply(s, p) = body.as_ref() {
                if let (Formula::Atom(s), Formula::Atom(p)) = (s.as_ref(), p.as_ref()) {
                    quantified.push((vars.clone(), s.clone(), p.clone()));
                }
            }
        }
        _ => {}
    }
}

/// A conditional effect: extra variables, condition atoms, added atoms.
type Conditional = (Vec<Typed>, Vec<Formula>, Vec<Atom>);

fn split_effect(
    e: &Effect,
    vars: &[Typed],
    cond: &[Formula],
    plain: &mut Vec<Effect>,
    conditional: &mut Vec<Conditional>,
) {
    let nested = !vars.is_empty() || !cond.is_empty();
    match e {
        Effect::And(v) => v
            .iter()
            .for_each(|x| split_effect(x, vars, cond, plain, conditional)),
        Effect::Add(a) if nested => {
            conditional.push((vars.to_vec(), cond.to_vec(), vec![a.clone()]))
        }
        Effect::Del(_) if nested => {}
        Effect::Forall(vs, x) => {
            let mut all = vars.to_vec();
            all.extend(vs.iter().cloned());
            split_effect(x, &all, cond, plain, conditional);
        }
        Effect::When(c, x) => {
            let mut all = cond.to_vec();
            let mut q = Vec::new();
            split_pre(c, &mut all, &mut q);
            split_effect(x, vars, &all, plain, conditional);
        }
        other => plain.push(other.clone()),
    }
}

/// The expansions of `(forall vars (imply s p))` over the static facts of
/// `s` in the problem's init: per value tuple of the free variables of `s`,
/// their equalities and the instantiated `p`s; then the inequalities for
/// every other value.
fn expand(vars: &[Typed], s: &Atom, p: &Atom, problem: &Problem) -> Vec<Vec<Formula>> {
    let bound = |n: &Name| vars.iter().any(|v| v.name == *n);
    let free: Vec<(usize, Name)> = s
        .args
        .iter()
        .enumerate()
        .filter_map(|(i, t)| match t {
            Term::Var(n) if !bound(n) => Some((i, n.clone())),
            _ => None,
        })
        .collect();
    let mut groups: Vec<(Vec<Name>, Vec<Formula>)> = Vec::new();
    for el in &problem.init {
        let InitElem::Atom(f) = el else { continue };
        if f.predicate != s.predicate || f.args.len() != s.args.len() {
            continue;
        }
        let mut bind: Vec<(Name, Name)> = Vec::new();
        let mut ok = true;
        for (t, v) in s.args.iter().zip(&f.args) {
            match t {
                Term::Const(c) => ok &= c == v.name(),
                Term::Var(n) => match bind.iter().find(|(k, _)| k == n) {
                    Some((_, w)) => ok &= w == v.name(),
                    None => bind.push((n.clone(), v.name().clone())),
                },
            }
        }
        if !ok {
            continue;
        }
        let key: Vec<Name> = free
            .iter()
            .map(|(i, _)| f.args[*i].name().clone())
            .collect();
        let inst = Atom {
            predicate: p.predicate.clone(),
            args: p
                .args
                .iter()
                .map(|t| match t {
                    Term::Var(n) if bound(n) => bind
                        .iter()
                        .find(|(k, _)| k == n)
                        .map_or_else(|| t.clone(), |(_, v)| Term::Const(v.clone())),
                    other => other.clone(),
                })
                .collect(),
        };
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(Formula::Atom(inst)),
            None => groups.push((key, vec![Formula::Atom(inst)])),
        }
    }
    let mut out = Vec::new();
    let mut others = Vec::new();
    for (key, atoms) in groups {
        let mut v: Vec<Formula> = free
            .iter()
            .zip(&key)
            .map(|((_, n), o)| Formula::Eq(Term::Var(n.clone()), Term::Const(o.clone())))
            .collect();
        if free.len() == 1 {
            others.push(Formula::Not(Box::new(v[0].clone())));
        }
        v.extend(atoms);
        out.push(v);
    }
    out.push(others);
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::compile::ground::relaxed_reachability;

    const DOMAIN: &str = "(define (domain d)
      (:requirements :strips :typing :disjunctive-preconditions :universal-preconditions :conditional-effects)
      (:types item)
      (:predicates (needs ?d ?x - item) (paired ?x - item) (pairs ?x - item)
                   (off ?d - item) (on ?d - item) (plugged ?x - item) (powered ?x - item))
      (:action pair :parameters (?x - item) :precondition (pairs ?x) :effect (paired ?x))
      (:action start :parameters (?d - item)
        :precondition (and (off ?d) (forall (?x - item) (imply (needs ?d ?x) (paired ?x))))
        :effect (and (on ?d) (forall (?x - item) (when (plugged ?x) (powered ?x))))))";

    fn reachable(init: &str, goal: &str) -> bool {
        let d = crate::pddl::parse_domain(DOMAIN).unwrap();
        let p = crate::pddl::parse_problem(&format!(
            "(define (problem p) (:domain d) (:objects m t cup lamp - item)
               (:init (off m) (off t) (needs m cup) {init}) (:goal {goal}))"
        ))
        .unwrap();
        let view = strips_relaxation(&d, &p).expect("ADL");
        relaxed_reachability(&view, &p).unwrap().goal_reachable()
    }

    #[test]
    fn a_universal_precondition_is_expanded_per_device_from_the_static_facts() {
        // The machine needs the cup, which can be paired; the toaster needs nothing.
        assert!(reachable("(pairs cup)", "(on m)"));
        assert!(reachable("", "(on t)"));
        // The copy for the machine asks for the cup; the copy for every
        // other device has the inequality (which the relaxed fixpoint may
        // ignore: an over-approximation).
        let d = crate::pddl::parse_domain(DOMAIN).unwrap();
        let p = crate::pddl::parse_problem(
            "(define (problem p) (:domain d) (:objects m t cup - item)
               (:init (off m) (off t) (needs m cup)) (:goal (on m)))",
        )
        .unwrap();
        let view = strips_relaxation(&d, &p).unwrap();
        let starts: Vec<String> = view
            .actions
            .iter()
            .filter(|a| a.name.is("start") && a.params.len() == 1)
            .map(|a| a.precondition.as_ref().unwrap().to_string())
            .collect();
        assert_eq!(
            starts,
            [
                "(and (off ?d) (= ?d m) (paired cup))",
                "(and (off ?d) (not (= ?d m)))"
            ]
        );
    }

    #[test]
    fn a_conditional_effect_becomes_a_schema_with_its_condition() {
        assert!(reachable("(plugged lamp)", "(powered lamp)"));
        assert!(!reachable("", "(powered lamp)"));
    }

    #[test]
    fn a_strips_domain_has_no_view() {
        let d = crate::pddl::parse_domain(
            "(define (domain s) (:predicates (a) (b)) (:action x :parameters () :precondition (a) :effect (b)))",
        )
        .unwrap();
        let p =
            crate::pddl::parse_problem("(define (problem p) (:domain s) (:init (a)) (:goal (b)))")
                .unwrap();
        assert!(strips_relaxation(&d, &p).is_none());
    }
}
