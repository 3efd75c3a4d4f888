//! Derived predicates (PDDL 2.2 axioms) through the planner: every search
//! configuration solves the hand-written power-strip problems in
//! `tests/data/axioms/` with plans the lifted validator accepts, the
//! optimal configurations find the optimal costs reasoned by hand in the
//! problem files, which the independent lifted oracle (`tests/lifted`,
//! uniform-cost search substituting into the schemas and the `:derived`
//! rules directly) confirms; the unsolvable one is proven unsolvable, and
//! the axiom evaluator agrees with a naive fixpoint over the ground rules
//! on random walks.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

use std::time::Duration;

#[path = "../../tests/lifted/mod.rs"]
mod lifted;

use momagraph_pddl::{Domain, Problem, parse_domain, parse_problem};
use momagraph_planner::state::{apply, initial_state, test};
use momagraph_planner::task::{FactId, OpId, Task};
use momagraph_planner::{Limits, Outcome, SEARCHES, ground_task, plan, validate_plan};

fn data(name: &str) -> String {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("tests/data/axioms").join(name)).unwrap()
}

fn load(problem: &str) -> (Domain, Problem) {
    (
        parse_domain(&data("power-domain.pddl")).unwrap(),
        parse_problem(&data(problem)).unwrap(),
    )
}

fn limits() -> Limits {
    Limits {
        time: Some(Duration::from_secs(60)),
        memory_bytes: None,
    }
}

/// (problem, optimal cost by hand)
const SOLVABLE: [(&str, f64); 2] = [("power-p01.pddl", 2.0), ("power-p02.pddl", 4.0)];

#[test]
fn every_configuration_gives_valid_plans_and_optimal_ones_the_hand_costs() {
    for (prob, optimal) in SOLVABLE {
        let (d, p) = load(prob);
        for config in SEARCHES {
            let out = plan(&d, &p, config, limits()).unwrap();
            let Outcome::Solved { plan: pl, cost, .. } = out else {
                panic!("{prob} {}: not solved: {out:?}", config.name);
            };
            let v = validate_plan(&d, &p, &pl)
                .unwrap_or_else(|e| panic!("{prob} {}: validator rejects: {e}", config.name));
            assert_eq!(v.cost, cost, "{prob} {}", config.name);
            assert!(
                cost >= optimal,
                "{prob} {}: {cost} < optimal {optimal}",
                config.name
            );
            if config.admissible {
                assert_eq!(cost, optimal, "{prob} {}", config.name);
            }
        }
    }
}

#[test]
fn the_lifted_oracle_confirms_the_hand_costs_and_replays_the_plans() {
    for (prob, optimal) in SOLVABLE {
        let (d, p) = load(prob);
        assert_eq!(
            lifted::optimal_cost(&d, &p, 1 << 14),
            Some(optimal),
            "{prob}"
        );
        let config = SEARCHES.iter().find(|c| c.name == "lama").unwrap();
        let Outcome::Solved { plan: pl, cost, .. } = plan(&d, &p, config, limits()).unwrap() else {
            panic!("{prob}: lama found no plan");
        };
        let steps: Vec<(String, Vec<String>)> = pl
            .steps
            .iter()
            .map(|s| {
                (
                    s.action.to_string(),
                    s.args.iter().map(|a| a.to_string()).collect(),
                )
            })
            .collect();
        assert_eq!(lifted::replay(&d, &p, &steps), Ok(cost), "{prob}");
    }
    let (d, p) = load("power-p03.pddl");
    assert_eq!(lifted::optimal_cost(&d, &p, 1 << 14), None);
}

#[test]
fn a_goal_contradicting_through_axioms_is_proven_unsolvable() {
    let (d, p) = load("power-p03.pddl");
    for name in [
        "astar-blind",
        "astar-lmcut",
        "astar-hmax",
        "gbfs-ff",
        "lama",
    ] {
        let config = SEARCHES.iter().find(|c| c.name == name).unwrap();
        let out = plan(&d, &p, config, limits()).unwrap();
        assert!(matches!(out, Outcome::Unsolvable { .. }), "{name}: {out:?}");
    }
}

/// The derived facts by a naive fixpoint per layer over the ground rules.
fn naive(task: &Task, basic: &[bool]) -> Vec<bool> {
    let mut s = basic.to_vec();
    for &d in task.axioms.derived() {
        s[d.index()] = false;
    }
    let top = task
        .axioms
        .rules()
        .iter()
        .map(|r| r.layer)
        .max()
        .unwrap_or(0);
    for layer in 0..=top {
        loop {
            let mut changed = false;
            for r in task.axioms.rules().iter().filter(|r| r.layer == layer) {
                if !s[r.head.index()] && r.body.holds(|f| s[f.index()]) {
                    s[r.head.index()] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
    }
    s
}

#[test]
fn the_axiom_evaluator_agrees_with_a_naive_fixpoint_on_random_walks() {
    let (d, p) = load("power-p02.pddl");
    let task = ground_task(&d, &p, None).unwrap().task;
    assert!(task.has_axioms());
    let find = |pred: &str, args: &[&str]| {
        task.facts
            .iter()
            .position(|f| {
                f.predicate.is(pred) && f.args.iter().map(|a| a.as_str()).eq(args.iter().copied())
            })
            .map(|i| FactId(i as u32))
    };
    let s0 = initial_state(&task);
    // By hand: strip1 is off, so nothing but the wall is powered.
    assert!(test(&s0, find("powered", &["strip1"]).unwrap()));
    assert!(!test(&s0, find("live", &["strip1"]).unwrap()));
    assert!(test(&s0, find("cold", &["heater"]).unwrap()));
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut checked = 0;
    for _ in 0..40 {
        let mut s = s0.clone();
        for _ in 0..12 {
            let bools: Vec<bool> = (0..task.num_facts())
                .map(|f| test(&s, FactId(f as u32)))
                .collect();
            assert_eq!(
                bools,
                naive(&task, &bools),
                "evaluator and naive fixpoint differ"
            );
            checked += 1;
            let ops: Vec<OpId> = (0..task.num_ops())
                .map(|o| OpId(o as u32))
                .filter(|&o| momagraph_planner::state::applicable(task.op(o), &s))
                .collect();
            if ops.is_empty() {
                break;
            }
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let o = ops[(rng % ops.len() as u64) as usize];
            let mut next = Vec::new();
            apply(&task, task.op(o), &s, &mut next);
            s = next;
        }
    }
    assert!(checked > 100);
}

/// Real IPC-2004 PDDL with derived predicates, copied into
/// `tests/data/benchmarks/ipc-axioms` (see its README): (domain, problem,
/// optimal cost). The costs are Fast Downward's `astar(blind())` costs
/// (`benches/planners.py --sets ipc-axioms`); the optimal searches here
/// must find them and every plan must pass the lifted validator.
const IPC_AXIOMS: [(&str, &str, f64); 3] = [
    (
        "ipc-axioms/philosophers/domain.pddl",
        "ipc-axioms/philosophers/p01-phil2.pddl",
        18.0,
    ),
    (
        "ipc-axioms/psr-middle/domain.pddl",
        "ipc-axioms/psr-middle/p01-s17-n2-l2-f30.pddl",
        4.0,
    ),
    (
        "ipc-axioms/psr-middle/domain.pddl",
        "ipc-axioms/psr-middle/p02-s23-n2-l3-f70.pddl",
        3.0,
    ),
];

#[test]
fn ipc_problems_with_derived_predicates_are_solved_optimally_and_validated() {
    let root =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/data/benchmarks");
    let read = |f: &str| std::fs::read_to_string(root.join(f)).unwrap();
    for (dom, prob, optimal) in IPC_AXIOMS {
        let d = parse_domain(&read(dom)).unwrap();
        let p = parse_problem(&read(prob)).unwrap();
        assert!(!d.axioms.is_empty(), "{dom}");
        for name in ["lama", "astar-lmcut", "astar-blind", "lazy-ff-lm"] {
            let config = SEARCHES.iter().find(|c| c.name == name).unwrap();
            let out = plan(&d, &p, config, limits()).unwrap();
            let Outcome::Solved { plan: pl, cost, .. } = out else {
                panic!("{prob} {name}: not solved: {out:?}");
            };
            let v = validate_plan(&d, &p, &pl)
                .unwrap_or_else(|e| panic!("{prob} {name}: validator rejects: {e}"));
            assert_eq!(v.cost, cost, "{prob} {name}");
            if config.admissible {
                assert_eq!(cost, optimal, "{prob} {name}");
            } else {
                assert!(cost >= optimal, "{prob} {name}: {cost} below the optimum");
            }
        }
    }
}
