//! The independent validator against plans written by Fast Downward: stored
//! fixtures (produced by FD once, cross-checked with unified-planning's
//! validator, in `tests/data/plans/`), hand-corrupted variants of them that
//! must be rejected at the right step with the right condition, and live FD
//! runs when the peer venv exists.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use momagraph_pddl::{Domain, Problem, parse_domain, parse_problem};
use momagraph_planner::{Plan, PlanStep, ValidationError, validate_plan};

fn load(domain: &str, problem: &str) -> (Domain, Problem) {
    let root = peers::benchmarks();
    let read =
        |p: &str| std::fs::read_to_string(root.join(p)).unwrap_or_else(|e| panic!("{p}: {e}"));
    let d = parse_domain(&read(domain)).unwrap_or_else(|e| panic!("{domain}: {e}"));
    let p = parse_problem(&read(problem)).unwrap_or_else(|e| panic!("{problem}: {e}"));
    (d, p)
}

/// One row of `tests/data/plans/manifest.csv`.
struct Fixture {
    name: String,
    domain: String,
    problem: String,
    length: usize,
    cost: f64,
}

fn fixtures() -> Vec<Fixture> {
    let dir = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/data/plans");
    let text = std::fs::read_to_string(dir.join("manifest.csv")).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "bad manifest line {l:?}");
            Fixture {
                name: f[0].to_string(),
                domain: f[1].to_string(),
                problem: f[2].to_string(),
                length: f[4].parse().unwrap(),
                cost: f[5].parse().unwrap(),
            }
        })
        .collect()
}

fn fixture(name: &str) -> (Domain, Problem, Plan) {
    let fx = fixtures().into_iter().find(|f| f.name == name).unwrap();
    let (d, p) = load(&fx.domain, &fx.problem);
    (d, p, fixture_plan(name))
}

fn fixture_plan(name: &str) -> Plan {
    let path = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join(format!("tests/data/plans/{name}.plan"));
    Plan::parse_ipc(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn step(text: &str) -> PlanStep {
    Plan::parse_ipc(text).unwrap().steps.remove(0)
}

/// The precondition failure of a rejected plan: (step, step text, condition).
fn precondition_failure(e: ValidationError) -> (usize, String, String) {
    match e {
        ValidationError::PreconditionUnsatisfied {
            step,
            action,
            condition,
        } => (step, action, condition),
        other => panic!("expected a precondition failure, got: {other}"),
    }
}

#[test]
fn fd_fixture_plans_are_valid_with_fds_cost() {
    let all = fixtures();
    assert!(all.len() >= 15, "fixtures missing");
    for fx in &all {
        let (d, p) = load(&fx.domain, &fx.problem);
        let plan = fixture_plan(&fx.name);
        assert_eq!(plan.steps.len(), fx.length, "{}", fx.name);
        let ok = validate_plan(&d, &p, &plan).unwrap_or_else(|e| panic!("{}: {e}", fx.name));
        assert_eq!(ok.cost, fx.cost, "{}: cost", fx.name);
        assert_eq!(ok.steps, fx.length, "{}", fx.name);
        assert_eq!(ok.unit_cost, p.metric.is_none(), "{}", fx.name);
    }
}

#[test]
fn action_costs_from_numbers_and_init_functions() {
    // scanalyzer: constant costs 1 and 3; elevators: (travel-slow ?f1 ?f2)
    // looked up in init; openstacks: only open-new-stack costs 1.
    for (name, cost, unit) in [
        ("scanalyzer-p01", 18.0, false),
        ("elevators-p01", 52.0, false),
        ("openstacks-p01", 2.0, false),
        ("gripper-prob01", 11.0, true),
    ] {
        let (d, p, plan) = fixture(name);
        let ok = validate_plan(&d, &p, &plan).unwrap();
        assert_eq!((ok.cost, ok.unit_cost), (cost, unit), "{name}");
    }
}

// gripper prob01, FD's optimal plan:
//  1 (pick ball1 rooma left)   2 (pick ball2 rooma right)  3 (move rooma roomb)
//  4 (drop ball1 roomb left)   5 (drop ball2 roomb right)  6 (move roomb rooma)
//  7 (pick ball3 rooma left)   8 (pick ball4 rooma right)  9 (move rooma roomb)
// 10 (drop ball3 roomb left)  11 (drop ball4 roomb right)

#[test]
fn swapped_steps_fail_at_the_first_inapplicable_one() {
    let (d, p, mut plan) = fixture("gripper-prob01");
    plan.steps.swap(2, 3);
    let e = validate_plan(&d, &p, &plan).unwrap_err();
    assert_eq!(
        precondition_failure(e),
        (
            3,
            "(drop ball1 roomb left)".into(),
            "(at-robby roomb)".into()
        )
    );
}

#[test]
fn removed_step_fails_where_its_effect_was_needed() {
    let (d, p, mut plan) = fixture("gripper-prob01");
    plan.steps.remove(1); // (pick ball2 rooma right)
    let e = validate_plan(&d, &p, &plan).unwrap_err();
    assert_eq!(
        precondition_failure(e),
        (
            4,
            "(drop ball2 roomb right)".into(),
            "(carry ball2 right)".into()
        )
    );
    // Without the last drop the goal's first conjunct fails.
    let (d, p, mut plan) = fixture("gripper-prob01");
    plan.steps.pop();
    let e = validate_plan(&d, &p, &plan).unwrap_err();
    assert_eq!(
        e,
        ValidationError::GoalNotSatisfied {
            steps: 10,
            condition: "(at ball4 roomb)".into()
        }
    );
}

#[test]
fn wrong_object_fails_with_the_ground_precondition() {
    let (d, p, mut plan) = fixture("gripper-prob01");
    plan.steps[6] = step("(pick ball3 roomb left)");
    let e = validate_plan(&d, &p, &plan).unwrap_err();
    assert_eq!(
        precondition_failure(e),
        (
            7,
            "(pick ball3 roomb left)".into(),
            "(at ball3 roomb)".into()
        )
    );
    // Untyped domain: a ball where a room belongs fails the type predicate.
    plan.steps[6] = step("(pick ball3 ball4 left)");
    let (_, _, cond) = precondition_failure(validate_plan(&d, &p, &plan).unwrap_err());
    assert_eq!(cond, "(room ball4)");
    plan.steps[6] = step("(pick ball9 rooma left)");
    assert_eq!(
        validate_plan(&d, &p, &plan).unwrap_err().to_string(),
        "step 7 (pick ball9 rooma left): unknown object ball9"
    );
}

#[test]
fn unknown_action_and_wrong_arity_name_the_step() {
    let (d, p, mut plan) = fixture("gripper-prob01");
    plan.steps[5] = step("(fly roomb rooma)");
    assert_eq!(
        validate_plan(&d, &p, &plan).unwrap_err(),
        ValidationError::UnknownAction {
            step: 6,
            action: "(fly roomb rooma)".into(),
            name: "fly".into()
        }
    );
    plan.steps[5] = step("(move roomb)");
    assert_eq!(
        validate_plan(&d, &p, &plan).unwrap_err(),
        ValidationError::WrongArity {
            step: 6,
            action: "(move roomb)".into(),
            name: "move".into(),
            expected: 2,
            found: 1
        }
    );
}

#[test]
fn typed_arguments_are_checked_against_sibling_types() {
    // elevators: step 1 is (move-down-slow slow0-0 n4 n1); fast0 is a
    // fast-elevator (a sibling of slow-elevator under elevator), p1 a passenger.
    let (d, p, mut plan) = fixture("elevators-p01");
    for (bad, object) in [("fast0", "fast0"), ("p1", "p1")] {
        plan.steps[0] = step(&format!("(move-down-slow {bad} n4 n1)"));
        assert_eq!(
            validate_plan(&d, &p, &plan).unwrap_err(),
            ValidationError::BadArgumentType {
                step: 1,
                action: format!("(move-down-slow {bad} n4 n1)"),
                parameter: "lift".into(),
                object: object.into(),
                expected: "slow-elevator".into(),
            }
        );
    }
}

#[test]
fn taskography_corruptions_are_rejected() {
    let (d, p, plan) = fixture("tg2-tiny-allensville2");
    let mut swapped = plan.clone();
    swapped.steps.swap(0, 1);
    let (step_no, _, cond) = precondition_failure(validate_plan(&d, &p, &swapped).unwrap_err());
    assert_eq!(
        (step_no, cond.as_str()),
        (1, "(inRoom robot room6_corridor)")
    );

    let mut typed = plan.clone();
    typed.steps[0].args[0] = "room11_lobby".into();
    let e = validate_plan(&d, &p, &typed).unwrap_err();
    assert!(
        matches!(&e, ValidationError::BadArgumentType { step: 1, parameter, expected, .. }
            if parameter == "a" && expected == "agent"),
        "{e}"
    );

    let mut short = plan;
    short.steps.truncate(100);
    let e = validate_plan(&d, &p, &short).unwrap_err();
    assert!(
        matches!(&e, ValidationError::GoalNotSatisfied { steps: 100, .. }),
        "{e}"
    );
}

#[test]
fn adl_quantifiers_and_conditional_effects() {
    // miconic-fulladl f1-0: (up f0 f1) (stop f1) (down f1 f0) (stop f0); p0
    // goes from f1 to f0. Boarding and serving are conditional effects of
    // stop; the goal is (forall (?p - passenger) (served ?p)).
    let (d, p, plan) = fixture("miconic-fulladl-f1-0");
    for drop in [1, 3] {
        let mut short = plan.clone();
        short.steps.remove(drop);
        assert_eq!(
            validate_plan(&d, &p, &short).unwrap_err(),
            ValidationError::GoalNotSatisfied {
                steps: 3,
                condition: "(served p0)".into()
            },
            "without step {}",
            drop + 1
        );
    }
    let mut swapped = plan;
    swapped.steps.swap(0, 1);
    let e = validate_plan(&d, &p, &swapped).unwrap_err();
    assert_eq!(
        precondition_failure(e),
        (1, "(stop f1)".into(), "(lift-at f1)".into())
    );
}

/// Live Fast Downward runs: every plan it prints is accepted with its cost.
#[test]
#[cfg_attr(
    not(momagraph_peers),
    ignore = "needs the peer venv: run scripts/peers.sh, set MOMAGRAPH_VENV"
)]
fn live_fast_downward_plans_validate_with_the_same_cost() {
    let fd = peers::fast_downward("live_fast_downward_plans_validate_with_the_same_cost");
    let root = peers::benchmarks();
    let lama: &[&str] = &["--alias", "lama-first"];
    let lmcut: &[&str] = &["--search", "astar(lmcut())"];
    let cases: &[(&str, &str, &[&str])] = &[
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob02.pddl", lmcut),
        (
            "ipc/blocks/domain.pddl",
            "ipc/blocks/probBLOCKS-5-1.pddl",
            lmcut,
        ),
        (
            "ipc/logistics00/domain.pddl",
            "ipc/logistics00/probLOGISTICS-4-1.pddl",
            lama,
        ),
        (
            "ipc/scanalyzer-08-strips/domain.pddl",
            "ipc/scanalyzer-08-strips/p02.pddl",
            lmcut,
        ),
        (
            "ipc/elevators-sat08-strips/domain.pddl",
            "ipc/elevators-sat08-strips/p02.pddl",
            lama,
        ),
        (
            "ipc/openstacks-sat08-adl/domain.pddl",
            "ipc/openstacks-sat08-adl/p02.pddl",
            lama,
        ),
        (
            "ipc/airport-adl/domain.pddl",
            "ipc/airport-adl/p02-airport1-p1.pddl",
            lama,
        ),
        (
            "ipc/miconic-fulladl/domain.pddl",
            "ipc/miconic-fulladl/f1-2.pddl",
            lama,
        ),
        ("ipc/assembly/domain.pddl", "ipc/assembly/prob02.pddl", lama),
        (
            "ipc/psr-small/p02-domain.pddl",
            "ipc/psr-small/p02-s5-n1-l3-f30.pddl",
            lama,
        ),
        (
            "ipc/childsnack-sat14-strips/domain.pddl",
            "ipc/childsnack-sat14-strips/child-snack_pfile05-2.pddl",
            lama,
        ),
        (
            "taskography/v3/domain.pddl",
            "taskography/v3/tiny10/AllensvilleTaskographyv3Rearrangement3.pddl",
            lama,
        ),
    ];
    for (domain, problem, options) in cases {
        let run = fd.run(&root.join(domain), &root.join(problem), options, 60);
        let text = run
            .plan
            .unwrap_or_else(|| panic!("{problem}: FD found no plan:\n{}", run.output));
        let fd_cost = run
            .cost
            .unwrap_or_else(|| panic!("{problem}: no cost in FD output"));
        let (d, p) = load(domain, problem);
        let plan = Plan::parse_ipc(&text).unwrap();
        let ok = validate_plan(&d, &p, &plan).unwrap_or_else(|e| panic!("{problem}: {e}"));
        assert_eq!(ok.cost, fd_cost, "{problem}: cost");
        // A corrupted copy (last step removed) must be rejected.
        let mut short = plan.clone();
        short.steps.pop();
        assert!(
            validate_plan(&d, &p, &short).is_err(),
            "{problem}: plan without its last step accepted"
        );
    }
}
