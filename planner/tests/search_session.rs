//! Re-planning sessions: the ground task is kept; new current states,
//! changed facts and removed or re-added actions change the plans as they
//! should, and every plan validates against the task with the new state.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_pddl::{Atom, InitElem, Name, Problem, Term, parse_domain, parse_problem};
use momagraph_planner::PlannerError;
use momagraph_planner::session::ReplanKind;
use momagraph_planner::task::FactName;
use momagraph_planner::{Limits, Outcome, PlanStep, Session, find_search, validate_plan};

const DOMAIN: &str = "(define (domain rooms)
  (:requirements :strips :typing)
  (:types room)
  (:predicates (at ?r - room) (door ?a - room ?b - room))
  (:action move :parameters (?a - room ?b - room)
    :precondition (and (at ?a) (door ?a ?b))
    :effect (and (at ?b) (not (at ?a)))))";

const PROBLEM: &str = "(define (problem line) (:domain rooms)
  (:objects r1 r2 r3 r4 - room)
  (:init (at r1) (door r1 r2) (door r2 r3) (door r3 r4) (door r1 r4) (door r4 r1))
  (:goal (at r3)))";

fn fact(p: &str, args: &[&str]) -> FactName {
    FactName {
        predicate: Name::new(p),
        args: args.iter().map(|a| Name::new(*a)).collect(),
    }
}

fn step(a: &str, args: &[&str]) -> PlanStep {
    PlanStep {
        action: Name::new(a),
        args: args.iter().map(|a| Name::new(*a)).collect(),
    }
}

/// The problem with its fluent init replaced by `at`, for validation.
fn problem_at(base: &Problem, room: &str) -> Problem {
    let mut p = base.clone();
    p.init
        .retain(|e| !matches!(e, InitElem::Atom(a) if a.predicate.is("at")));
    p.init.push(InitElem::Atom(Atom {
        predicate: Name::new("at"),
        args: vec![Term::Const(Name::new(room))],
    }));
    p
}

fn solved_len(out: &Outcome) -> usize {
    match out {
        Outcome::Solved { plan, .. } => plan.steps.len(),
        other => panic!("expected a plan, got {other:?}"),
    }
}

#[test]
fn replans_from_new_states_and_after_action_changes() {
    let d = parse_domain(DOMAIN).unwrap();
    let p = parse_problem(PROBLEM).unwrap();
    let mut s = Session::new(&d, &p, find_search("astar-lmcut").unwrap()).unwrap();
    let out = s.replan(Limits::default());
    assert_eq!(solved_len(&out), 2); // r1 r2 r3
    if let Outcome::Solved { plan, .. } = &out {
        validate_plan(&d, &p, plan).unwrap();
    }

    // The robot was carried to r4: no way on from there but back to r1.
    s.set_state(&[fact("at", &["r4"])]).unwrap();
    let out = s.replan(Limits::default());
    assert_eq!(solved_len(&out), 3);
    if let Outcome::Solved { plan, .. } = &out {
        validate_plan(&d, &problem_at(&p, "r4"), plan).unwrap();
        assert_eq!(plan.steps[0], step("move", &["r4", "r1"]));
    }

    // The door r2 -> r3 is found locked: no plan at all.
    s.set_state(&[fact("at", &["r1"])]).unwrap();
    assert_eq!(s.remove_action(&step("move", &["r2", "r3"])).unwrap(), 1);
    assert!(matches!(
        s.replan(Limits::default()),
        Outcome::Unsolvable { .. }
    ));

    // It opens again.
    s.add_action(&step("move", &["r2", "r3"])).unwrap();
    assert_eq!(solved_len(&s.replan(Limits::default())), 2);

    // Setting a fact directly: the robot is at r2 as well as r1 (a belief
    // update); from r2 one step suffices.
    s.set_fact(&fact("at", &["r1"]), false).unwrap();
    s.set_fact(&fact("at", &["r2"]), true).unwrap();
    assert_eq!(solved_len(&s.replan(Limits::default())), 1);
    // Latency is measured by benches/session_replan.rs, not asserted here;
    // the session records it.
    assert!(s.last_latency > std::time::Duration::ZERO);
}

#[test]
fn unknown_actions_and_facts_are_errors() {
    let d = parse_domain(DOMAIN).unwrap();
    let p = parse_problem(PROBLEM).unwrap();
    let mut s = Session::new(&d, &p, find_search("lama").unwrap()).unwrap();
    // Each refusal is the specific error that names what is unknown.
    let e = s.remove_action(&step("fly", &["r1"])).unwrap_err();
    assert!(
        matches!(&e, PlannerError::UnknownAction(a) if a.contains("fly")),
        "{e:?}"
    );
    // A door that does not exist: move r3 r1 cannot be grounded.
    let e = s.add_action(&step("move", &["r3", "r1"])).unwrap_err();
    assert!(
        matches!(&e, PlannerError::UnknownAction(a) if a.contains("r3")),
        "{e:?}"
    );
    // A fact over an undeclared object.
    let e = s.set_state(&[fact("at", &["kitchen"])]).unwrap_err();
    assert!(
        matches!(&e, PlannerError::Undeclared { kind: "object", name, .. } if name == "kitchen"),
        "{e:?}"
    );
}

const LINE: &str = "(define (problem line6) (:domain rooms)
  (:objects r1 r2 r3 r4 r5 r6 - room)
  (:init (at r1) (door r1 r2) (door r2 r3) (door r3 r4) (door r4 r5) (door r5 r6))
  (:goal (at r6)))";

fn focus_levels_tried(out: &Outcome) -> usize {
    out.stats().focus_levels
}

#[test]
fn a_focused_session_widens_until_solved_and_proves_unsolvability_on_the_whole_task() {
    // Focusing keeps the goal's room and its neighbours by `door` atoms
    // (level 1: r5 r6; level 2: r4 r5 r6); from r1 neither has a plan, the
    // whole task has.
    let d = parse_domain(DOMAIN).unwrap();
    let p = parse_problem(LINE).unwrap();
    let mut s = Session::new(&d, &p, find_search("lama").unwrap()).unwrap();
    let out = s.replan(Limits::default());
    assert_eq!(solved_len(&out), 5);
    assert_eq!(focus_levels_tried(&out), 2);
    if let Outcome::Solved { plan, .. } = &out {
        validate_plan(&d, &s.current_problem(), plan).unwrap();
    }
    // From r5 the rest of the last plan (its last step) still reaches the
    // goal: reused, no search.
    s.set_state(&[fact("at", &["r5"])]).unwrap();
    let out = s.replan(Limits::default());
    assert_eq!(solved_len(&out), 1);
    assert_eq!(s.last_kind, ReplanKind::Reused);
    assert_eq!(focus_levels_tried(&out), 0);
    if let Outcome::Solved { plan, .. } = &out {
        validate_plan(&d, &s.current_problem(), plan).unwrap();
        assert_eq!(plan.steps[0], step("move", &["r5", "r6"]));
    }
    // The last door is locked: every level fails, and only the whole task
    // says unsolvable.
    s.remove_action(&step("move", &["r5", "r6"])).unwrap();
    let out = s.replan(Limits::default());
    assert!(matches!(out, Outcome::Unsolvable { .. }), "{out:?}");
    assert_eq!(
        focus_levels_tried(&out),
        2,
        "both focused levels were tried"
    );
    s.set_state(&[fact("at", &["r1"])]).unwrap();
    let out = s.replan(Limits::default());
    assert!(matches!(out, Outcome::Unsolvable { .. }), "{out:?}");
    assert_eq!(focus_levels_tried(&out), 2);
}

#[test]
fn a_session_on_a_taskography_task_replans_mid_way_and_its_plan_validates() {
    let root = std::path::PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap())
        .join("../tests/data/benchmarks/taskography/v2");
    let d = parse_domain(&std::fs::read_to_string(root.join("domain.pddl")).unwrap()).unwrap();
    let p = parse_problem(
        &std::fs::read_to_string(root.join("tiny10/BenevolenceTaskographyv2Rearrangement80.pddl"))
            .unwrap(),
    )
    .unwrap();
    let mut s = Session::new(&d, &p, find_search("lama").unwrap()).unwrap();
    let Outcome::Solved { plan, .. } = s.replan(Limits::default()) else {
        panic!("no first plan");
    };
    validate_plan(&d, &p, &plan).unwrap();
    // The robot executed the first half; re-plan from there.
    let half = plan.steps.len() / 2;
    s.execute(&plan.steps[..half]).unwrap();
    // Steps that do not apply are refused and change nothing.
    let before = s.current_state();
    let err = s.execute(&[plan.steps[half].clone(), plan.steps[0].clone()]);
    assert!(
        matches!(
            err,
            Err(momagraph_planner::PlannerError::NotApplicable { index: 1, .. })
        ),
        "{err:?}"
    );
    assert_eq!(s.current_state(), before);
    let out = s.replan(Limits::default());
    // The state is the one the plan predicted: its rest is reused.
    assert_eq!(s.last_kind, ReplanKind::Reused);
    let Outcome::Solved { plan: rest, .. } = &out else {
        panic!("no plan from mid-way: {out:?}");
    };
    assert_eq!(rest.steps, plan.steps[half..]);
    validate_plan(&d, &s.current_problem(), rest).unwrap();
    assert!(
        rest.steps.len() < plan.steps.len(),
        "{} steps from mid-way, {} from the start",
        rest.steps.len(),
        plan.steps.len()
    );
}
