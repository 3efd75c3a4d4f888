//! Derived predicates (PDDL 2.2 `:derived` rules) through the pddl crate:
//! parsing, printing (round trip), static checks with stratification, and
//! the lifted validator, which recomputes derived atoms in every state.
//! The power-strip domain and its problems are in
//! `planner/tests/data/axioms/` (their optimal costs reasoned in their
//! comments).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a test failure

use momagraph_pddl::{
    Plan, Requirement, ValidationError, check_domain, check_problem, derived_strata, has_errors,
    parse_domain, parse_problem, round_trip, validate_plan,
};

const DOMAIN: &str = include_str!("../../planner/tests/data/axioms/power-domain.pddl");
const P01: &str = include_str!("../../planner/tests/data/axioms/power-p01.pddl");
const P02: &str = include_str!("../../planner/tests/data/axioms/power-p02.pddl");

fn plan(text: &str) -> Plan {
    Plan::parse_ipc(text).unwrap()
}

#[test]
fn derived_rules_parse_print_and_round_trip() {
    let d = parse_domain(DOMAIN).unwrap();
    assert!(d.requirements.contains(&Requirement::DerivedPredicates));
    let heads: Vec<&str> = d.axioms.iter().map(|a| a.predicate.as_str()).collect();
    assert_eq!(heads, ["live", "powered", "cold"]);
    assert_eq!(d.axioms[1].params.len(), 1);
    assert!(d.is_derived(&"POWERED".into()));
    assert!(!d.is_derived(&"in".into()));
    let printed = d.to_string();
    assert!(
        printed.contains("(:derived (cold ?x - node)\n    (not (powered ?x)))"),
        "{printed}"
    );
    assert_eq!(parse_domain(&printed).unwrap(), d);
    round_trip(&d).unwrap();
    assert!(!has_errors(&check_domain(&d)), "{:?}", check_domain(&d));
    let p = parse_problem(P01).unwrap();
    assert!(!has_errors(&check_problem(&p, &d)));
}

#[test]
fn strata_put_negation_one_level_up() {
    let d = parse_domain(DOMAIN).unwrap();
    let strata = derived_strata(&d).unwrap();
    let of = |n: &str| strata.iter().find(|(p, _)| p.is(n)).unwrap().1;
    assert_eq!(of("live"), 0);
    assert_eq!(of("powered"), 0);
    assert_eq!(of("cold"), 1);
}

const CYCLE: &str = "(define (domain c) (:requirements :derived-predicates)
  (:predicates (p ?x) (a ?x) (b ?x) (c ?x) (d ?x))
  (:derived (d ?x) (p ?x))
  (:derived (a ?x) (and (d ?x) (not (c ?x))))
  (:derived (b ?x) (a ?x))
  (:derived (c ?x) (imply (p ?x) (b ?x)))
  (:action go :parameters (?x) :effect (p ?x)))";

#[test]
fn a_cycle_through_a_negation_is_an_error_naming_its_predicates() {
    let d = parse_domain(CYCLE).unwrap();
    let cycle: Vec<String> = derived_strata(&d)
        .unwrap_err()
        .iter()
        .map(|n| n.to_string())
        .collect();
    assert_eq!(cycle, ["a", "b", "c"], "d is below the cycle, not on it");
    let diags = check_domain(&d);
    let msg = diags
        .iter()
        .find(|x| x.is_error())
        .map(|x| x.message.clone())
        .unwrap();
    assert!(msg.contains("not stratified: `a`, `b`, `c`"), "{msg}");
    let p = parse_problem("(define (problem q) (:domain c) (:objects o) (:init) (:goal (a o)))")
        .unwrap();
    assert_eq!(
        validate_plan(&d, &p, &plan("(go o)\n")).unwrap_err(),
        ValidationError::NotStratified {
            predicates: "a, b, c".into()
        }
    );
    // `imply`'s antecedent is negative: (c ?x) :- (imply (p ?x) (b ?x))
    // reads (or (not (p ?x)) (b ?x)), a positive use of b.
    let positive = CYCLE.replace("(not (c ?x))", "(c ?x)");
    assert!(derived_strata(&parse_domain(&positive).unwrap()).is_ok());
}

#[test]
fn derived_atoms_in_init_and_effects_are_errors() {
    let d = parse_domain(DOMAIN).unwrap();
    let p = parse_problem(&P01.replace("(loose lamp)", "(loose lamp) (powered lamp)")).unwrap();
    let diags = check_problem(&p, &d);
    assert!(
        diags
            .iter()
            .any(|x| x.is_error() && x.message.contains("derived predicate `powered`")),
        "{diags:?}"
    );
    let bad = DOMAIN.replace(":effect (on ?n))", ":effect (and (on ?n) (live ?n)))");
    let diags = check_domain(&parse_domain(&bad).unwrap());
    assert!(
        diags.iter().any(|x| x.is_error()
            && x.message
                .contains("action `switch-on` changes derived predicate `live`")),
        "{diags:?}"
    );
}

#[test]
fn the_validator_recomputes_derived_atoms_in_every_state() {
    let d = parse_domain(DOMAIN).unwrap();
    let p1 = parse_problem(P01).unwrap();
    let ok = validate_plan(&d, &p1, &plan("(unplug heater a1)\n(plug lamp a1)\n")).unwrap();
    assert_eq!((ok.steps, ok.cost), (2, 2.0));
    // a1 holds the heater until it is unplugged.
    let e = validate_plan(&d, &p1, &plan("(plug lamp a1)\n")).unwrap_err();
    assert!(
        matches!(&e, ValidationError::PreconditionUnsatisfied { step: 1, condition, .. }
            if condition == "(free a1)"),
        "{e}"
    );
    // The heater is cold now, but the lamp is not powered.
    let e = validate_plan(&d, &p1, &plan("(unplug heater a1)\n")).unwrap_err();
    assert!(
        matches!(&e, ValidationError::GoalNotSatisfied { condition, .. }
            if condition == "(powered lamp)"),
        "{e}"
    );
    // Switching the strip off makes the heater cold (negation as failure on
    // a recomputed `powered`) ...
    let p = parse_problem(&P01.replace("(powered lamp)", "(loose lamp)")).unwrap();
    validate_plan(&d, &p, &plan("(switch-off strip1)\n")).unwrap();
    // ... and on again powered: derived atoms do not stick.
    let e = validate_plan(&d, &p, &plan("(switch-off strip1)\n(switch-on strip1)\n")).unwrap_err();
    assert!(
        matches!(&e, ValidationError::GoalNotSatisfied { condition, .. }
            if condition == "(cold heater)"),
        "{e}"
    );
    let p2 = parse_problem(P02).unwrap();
    let four = "(switch-on strip1)\n(unplug heater a1)\n(plug lamp a1)\n(plug radio a2)\n";
    assert_eq!(validate_plan(&d, &p2, &plan(four)).unwrap().cost, 4.0);
    // Through two strips: strip2 in strip1's a2, both on.
    let chain = "(switch-on strip1)\n(plug strip2 a2)\n(switch-on strip2)\n(unplug heater a1)\n\
                 (plug lamp b1)\n(plug radio b2)\n";
    assert_eq!(validate_plan(&d, &p2, &plan(chain)).unwrap().cost, 6.0);
    // Without strip2 switched on, the radio in b2 is not powered.
    let off = chain.replace("(switch-on strip2)\n", "");
    let e = validate_plan(&d, &p2, &plan(&off)).unwrap_err();
    assert!(
        matches!(&e, ValidationError::GoalNotSatisfied { condition, .. }
            if condition == "(powered lamp)"),
        "{e}"
    );
}
