//! Optimal-cost cross-check: momagraph's `astar-lmcut` returns the same plan
//! cost as Fast Downward's `astar(lmcut())`, on small IPC tasks (costs stored
//! from FD runs in `tests/data/plans/manifest.csv`, and live FD runs when the
//! peer venv exists) and on hand-made tasks where the cheapest plan is not the
//! shortest. Every plan is checked by the independent validator.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use std::path::Path;
use std::time::Duration;

use momagraph_pddl::{Domain, Problem, parse_domain, parse_problem};
use momagraph_planner::{Limits, Outcome, find_search, plan, validate_plan};

/// A safety net against a hang, not a timing check: on a loaded 2-core CI
/// runner in the test profile, elevators p01 has taken 7 s alone and hit a
/// 30 s limit with other test binaries running; the costs are what is tested.
const LIMIT: Duration = Duration::from_secs(600);

/// Runs our `astar-lmcut`; returns (cost, expansions) of the validated plan,
/// or `None` when the task is proven unsolvable.
fn ours(name: &str, d: &Domain, p: &Problem) -> Option<(f64, u64)> {
    let config = find_search("astar-lmcut").unwrap();
    let limits = Limits {
        time: Some(LIMIT),
        memory_bytes: None,
    };
    match plan(d, p, config, limits).unwrap_or_else(|e| panic!("{name}: {e}")) {
        Outcome::Solved { plan, cost, stats } => {
            let ok = validate_plan(d, p, &plan).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(
                ok.cost, cost,
                "{name}: search and validator disagree on the cost"
            );
            Some((cost, stats.search.expanded))
        }
        Outcome::Unsolvable { .. } => None,
        Outcome::LimitReached { which, .. } => panic!("{name}: {which:?} limit reached"),
    }
}

fn load_files(domain: &Path, problem: &Path) -> (Domain, Problem) {
    let read =
        |p: &Path| std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (
        parse_domain(&read(domain)).unwrap(),
        parse_problem(&read(problem)).unwrap(),
    )
}

/// FD-optimal costs stored with the plan fixtures (`fd_search` = `astar(lmcut())`).
#[test]
fn stored_fd_optimal_costs_are_reproduced() {
    let root = peers::benchmarks();
    let manifest = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/data/plans/manifest.csv");
    let text = std::fs::read_to_string(manifest).unwrap();
    let mut checked = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 6 || f[3] != "astar(lmcut())" {
            continue;
        }
        let (d, p) = load_files(&root.join(f[1]), &root.join(f[2]));
        let expected: f64 = f[5].parse().unwrap();
        let (cost, _) = ours(f[0], &d, &p).unwrap_or_else(|| panic!("{}: called unsolvable", f[0]));
        assert_eq!(
            cost, expected,
            "{}: astar-lmcut cost vs FD astar(lmcut())",
            f[0]
        );
        checked += 1;
    }
    assert!(checked >= 6, "only {checked} optimal fixtures");
}

// Roads with costs: the direct road a-d costs 10, the detour a-b-c-d costs 3
// each (9), a-b-d costs 3 + 7 (10). The optimum is 9 with 3 steps, not 1 step.
const ROADS_DOMAIN: &str = "
(define (domain roads)
  (:requirements :typing :action-costs :negative-preconditions)
  (:types place vehicle)
  (:predicates (at ?v - vehicle ?p - place) (road ?a ?b - place) (closed ?p - place))
  (:functions (total-cost) (len ?a ?b - place))
  (:action drive
    :parameters (?v - vehicle ?a ?b - place)
    :precondition (and (at ?v ?a) (road ?a ?b) (not (closed ?b)))
    :effect (and (not (at ?v ?a)) (at ?v ?b) (increase (total-cost) (len ?a ?b)))))";

fn roads_problem(closed: &[&str], goal: &str) -> String {
    let closed: String = closed.iter().map(|c| format!("(closed {c}) ")).collect();
    format!(
        "(define (problem r) (:domain roads)
  (:objects a b c d e - place car - vehicle)
  (:init (at car a) {closed}
    (road a d) (= (len a d) 10)
    (road a b) (= (len a b) 3) (road b c) (= (len b c) 3) (road c d) (= (len c d) 3)
    (road b d) (= (len b d) 7) (road d e) (= (len d e) 1)
    (= (total-cost) 0))
  (:goal {goal})
  (:metric minimize (total-cost)))"
    )
}

#[test]
fn hand_made_costs_prefer_cheap_detours() {
    let d = parse_domain(ROADS_DOMAIN).unwrap();
    for (closed, goal, expected) in [
        (&[][..], "(at car d)", Some(9.0)),
        (&["c"][..], "(at car d)", Some(10.0)),
        (&[][..], "(at car e)", Some(10.0)),
        (&["d"][..], "(at car e)", None),
    ] {
        let p = parse_problem(&roads_problem(closed, goal)).unwrap();
        let got = ours("roads", &d, &p).map(|(c, _)| c);
        assert_eq!(got, expected, "closed {closed:?}, goal {goal}");
    }
}

/// Live cross-check with FD `astar(lmcut())` on more tasks, when the venv exists.
#[test]
#[cfg_attr(
    not(momagraph_peers),
    ignore = "needs the peer venv: run scripts/peers.sh, set MOMAGRAPH_VENV"
)]
fn live_fd_astar_lmcut_costs_match() {
    let fd = peers::fast_downward("live_fd_astar_lmcut_costs_match");
    let root = peers::benchmarks();
    let scratch = std::env::temp_dir().join(format!("momagraph-crosscheck-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut cases: Vec<(String, std::path::PathBuf, std::path::PathBuf)> = [
        ("ipc/gripper/domain.pddl", "ipc/gripper/prob02.pddl"),
        ("ipc/blocks/domain.pddl", "ipc/blocks/probBLOCKS-5-1.pddl"),
        (
            "ipc/logistics00/domain.pddl",
            "ipc/logistics00/probLOGISTICS-4-1.pddl",
        ),
        ("ipc/miconic/domain.pddl", "ipc/miconic/s2-0.pddl"),
        (
            "ipc/scanalyzer-08-strips/domain.pddl",
            "ipc/scanalyzer-08-strips/p02.pddl",
        ),
        ("ipc/satellite/domain.pddl", "ipc/satellite/p02-pfile2.pddl"),
    ]
    .iter()
    .map(|(d, p)| (p.to_string(), root.join(d), root.join(p)))
    .collect();
    let domain_file = scratch.join("roads-domain.pddl");
    std::fs::write(&domain_file, ROADS_DOMAIN).unwrap();
    for (i, closed) in [&[][..], &["c"][..]].iter().enumerate() {
        let problem_file = scratch.join(format!("roads-{i}.pddl"));
        std::fs::write(&problem_file, roads_problem(closed, "(at car e)")).unwrap();
        cases.push((format!("roads-{i}"), domain_file.clone(), problem_file));
    }
    for (name, domain, problem) in &cases {
        let run = fd.run(domain, problem, &["--search", "astar(lmcut())"], 60);
        let fd_cost = run
            .cost
            .unwrap_or_else(|| panic!("{name}: FD found no plan:\n{}", run.output));
        let (d, p) = load_files(domain, problem);
        let (cost, expanded) =
            ours(name, &d, &p).unwrap_or_else(|| panic!("{name}: called unsolvable"));
        assert_eq!(cost, fd_cost, "{name}: astar-lmcut vs FD astar(lmcut())");
        // Expansion counts are reported, not asserted: speed targets live in benches/.
        eprintln!(
            "{name}: cost {cost}, expansions ours {expanded} / FD {}",
            run.expansions.map_or("?".to_string(), |e| e.to_string())
        );
    }
    let _ = std::fs::remove_dir_all(&scratch);
}
