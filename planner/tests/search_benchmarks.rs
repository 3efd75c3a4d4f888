//! Benchmark files through the whole pipeline: every plan the planner
//! returns must pass the independent lifted validator and simulate on the
//! ground task; optimal configurations reproduce known optimal costs
//! (taken from Fast Downward `astar(lmcut())` runs on the same files).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod peers;

use std::time::Duration;

use momagraph_pddl::{Domain, Problem};
use momagraph_planner::api::ops_of_plan;
use momagraph_planner::{Limits, Outcome, find_search, ground_task, plan, validate_plan};

fn limits(secs: u64) -> Limits {
    Limits {
        time: Some(Duration::from_secs(secs)),
        memory_bytes: Some(1 << 30),
    }
}

/// Runs a configuration; on success checks the plan with the validator and
/// by simulation on the (unfocused) ground task. Returns the cost if solved.
fn solve_and_check(domain: &Domain, problem: &Problem, search: &str, secs: u64) -> Option<f64> {
    let config = find_search(search).expect("registered");
    let outcome = plan(domain, problem, config, limits(secs)).expect("plans");
    match outcome {
        Outcome::Solved { plan, cost, .. } => {
            let valid = validate_plan(domain, problem, &plan)
                .unwrap_or_else(|e| panic!("{search} on {}: invalid plan: {e}", problem.name));
            // Every cost is checked: without a :metric it is the plan's length.
            let expected = if problem.metric.is_some() {
                valid.cost
            } else {
                plan.steps.len() as f64
            };
            assert!(
                (valid.cost - expected).abs() < 1e-6 && (cost - expected).abs() < 1e-6,
                "{search} on {}: validator cost {}, planner cost {cost}, expected {expected}",
                problem.name,
                valid.cost
            );
            let task = ground_task(domain, problem, None).expect("grounds").task;
            let ops = ops_of_plan(&task, &plan).expect("every step is a ground operator");
            assert_eq!(
                task.simulate(&ops),
                Ok(()),
                "plan simulates on the ground task"
            );
            Some(valid.cost)
        }
        Outcome::Unsolvable { .. } => panic!("{search} on {}: claims unsolvable", problem.name),
        Outcome::LimitReached { .. } => None,
    }
}

fn manifest(dir: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(peers::benchmarks().join(dir).join("manifest.csv"))
        .expect("manifest");
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let cols: Vec<&str> = l.split(',').collect();
            Some((
                format!("{dir}/{}", cols.get(2)?),
                format!("{dir}/{}", cols.get(1)?),
            ))
        })
        .collect()
}

#[test]
fn ipc_first_problems_give_valid_plans() {
    // The first problem of every IPC domain: parse, ground, plan, validate.
    let mut seen = std::collections::BTreeSet::new();
    let mut solved = 0;
    let mut total = 0;
    for (d, p) in manifest("ipc") {
        let dom_dir = p.split('/').nth(1).unwrap_or("").to_string();
        if !seen.insert(dom_dir.clone()) {
            continue;
        }
        let (domain, problem) = peers::load_task(&d, &p);
        total += 1;
        // The limit is a hang guard, not a timing check (speed is measured
        // by benches/planners.py): every first problem must be solved.
        if solve_and_check(&domain, &problem, "lama", 300).is_some() {
            solved += 1;
        } else {
            eprintln!("not solved within the hang guard: {p}");
        }
    }
    assert_eq!(total, 20);
    assert_eq!(
        solved, total,
        "lama solved only {solved}/{total} first IPC problems"
    );
}

#[test]
fn taskography_samples_give_valid_plans() {
    for (d, p) in [
        (
            "taskography/v2/domain.pddl",
            "taskography/v2/tiny10/AllensvilleTaskographyv2Rearrangement2.pddl",
        ),
        (
            "taskography/v2/domain.pddl",
            "taskography/v2/medium10/AdairsvilleTaskographyv2Rearrangement124.pddl",
        ),
        (
            "taskography/v3/domain.pddl",
            "taskography/v3/tiny10/AllensvilleTaskographyv3Rearrangement2.pddl",
        ),
    ] {
        if !peers::benchmarks().join(p).exists() {
            // The sample names are fixed; a missing one is a broken checkout.
            panic!("missing benchmark file {p}");
        }
        let (domain, problem) = peers::load_task(d, p);
        assert!(
            solve_and_check(&domain, &problem, "lama", 20).is_some(),
            "lama did not solve {p}"
        );
    }
}

#[test]
fn optimal_searches_reproduce_known_costs() {
    // Costs from Fast Downward astar(lmcut()) on the same files.
    for (dir, prob, cost) in [
        ("gripper", "prob01.pddl", 11.0),
        ("blocks", "probBLOCKS-4-0.pddl", 6.0),
        ("logistics00", "probLOGISTICS-4-0.pddl", 20.0),
        ("miconic", "s1-0.pddl", 4.0),
    ] {
        let (domain, problem) = peers::load_task(
            &format!("ipc/{dir}/domain.pddl"),
            &format!("ipc/{dir}/{prob}"),
        );
        for search in ["astar-lmcut", "astar-blind"] {
            let got = solve_and_check(&domain, &problem, search, 20)
                .unwrap_or_else(|| panic!("{search} did not solve {dir}/{prob}"));
            assert_eq!(got, cost, "{search} on {dir}/{prob}");
        }
    }
}
