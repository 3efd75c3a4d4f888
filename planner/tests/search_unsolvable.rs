//! Hand-made unsolvable tasks are proven unsolvable by every complete
//! configuration (exit code 3 on the command line); solvable twins of the
//! same tasks are solved, so the proofs are not vacuous.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_pddl::{parse_domain, parse_problem};
use momagraph_planner::{Limits, Outcome, SEARCHES, find_search, plan, validate_plan};

/// A door opened by a key that the only pick-up action consumes twice:
/// relaxed-reachable (so heuristics do not see it) but unsolvable.
const LOCKS: &str = "(define (domain locks)
  (:requirements :strips :typing :negative-preconditions)
  (:types key door)
  (:predicates (have ?k - key) (used ?k - key) (open ?d - door) (fits ?k - key ?d - door) (free ?k - key))
  (:action take :parameters (?k - key)
    :precondition (and (free ?k) (not (used ?k)))
    :effect (and (have ?k) (not (free ?k))))
  (:action unlock :parameters (?k - key ?d - door)
    :precondition (and (have ?k) (fits ?k ?d) (not (used ?k)))
    :effect (and (open ?d) (used ?k) (not (have ?k)))))";

fn problem(doors: &str, fits: &str, goal: &str) -> String {
    format!(
        "(define (problem p) (:domain locks)
  (:objects k1 - key {doors} - door)
  (:init (free k1) {fits})
  (:goal (and {goal})))"
    )
}

fn outcome(search: &str, prob: &str) -> Outcome {
    let d = parse_domain(LOCKS).expect("domain");
    let p = parse_problem(prob).expect("problem");
    let config = find_search(search).expect("config");
    let out = plan(&d, &p, config, Limits::default()).expect("plans");
    if let Outcome::Solved { plan, .. } = &out {
        validate_plan(&d, &p, plan).expect("valid plan");
    }
    out
}

#[test]
fn one_key_cannot_open_two_doors() {
    let prob = problem("d1 d2", "(fits k1 d1) (fits k1 d2)", "(open d1) (open d2)");
    for c in SEARCHES {
        let out = outcome(c.name, &prob);
        assert!(
            matches!(out, Outcome::Unsolvable { .. }),
            "{}: expected a proof of unsolvability, got {out:?}",
            c.name
        );
    }
}

#[test]
fn one_key_opens_one_door() {
    let prob = problem("d1 d2", "(fits k1 d1) (fits k1 d2)", "(open d2)");
    for c in SEARCHES {
        match outcome(c.name, &prob) {
            Outcome::Solved { plan, .. } => assert_eq!(plan.steps.len(), 2, "{}", c.name),
            other => panic!("{}: {other:?}", c.name),
        }
    }
}

#[test]
fn relaxed_unreachable_goal_is_unsolvable_at_once() {
    // No key fits d2: grounding already shows the goal is unreachable.
    let prob = problem("d1 d2", "(fits k1 d1)", "(open d2)");
    for c in SEARCHES {
        match outcome(c.name, &prob) {
            Outcome::Unsolvable { stats } => {
                // Relevance pruning leaves no operator: at most the initial
                // state of each grounding (focused, then full) is expanded.
                assert_eq!(stats.relevance.ops_after, 0, "{}", c.name);
                assert!(stats.search.expanded <= 2, "{}: {stats:?}", c.name)
            }
            other => panic!("{}: {other:?}", c.name),
        }
    }
}

#[test]
fn disjunctive_goal_over_unsolvable_and_solvable_parts() {
    // (or (and d1 d2) d2): the second disjunct is reachable.
    let prob = problem(
        "d1 d2",
        "(fits k1 d1) (fits k1 d2)",
        "(or (and (open d1) (open d2)) (open d2))",
    );
    for c in SEARCHES {
        match outcome(c.name, &prob) {
            Outcome::Solved { plan, .. } => assert_eq!(plan.steps.len(), 2, "{}", c.name),
            other => panic!("{}: {other:?}", c.name),
        }
    }
}
