//! LM-cut values of initial states of IPC tasks against the values Fast
//! Downward reports for them.
//!
//! The reference numbers were measured here with the pinned peer (PyPI
//! `up-fast-downward` 1.0.0): `fast-downward.py DOMAIN PROBLEM --search
//! "astar(lmcut())"`, its line "Initial heuristic value for lmcut: N", and the
//! plan cost of the same run (an optimal cost). On scanalyzer p02, FD reports
//! 20 with its default precondition tie-breaking and 19 with
//! `lmcut(goal_zone_detection=false, border_detection=false)`; momagraph
//! computed 19 before it broke ties the same way, and expanded 4.3 times as
//! many states as FD.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use momagraph_planner::heuristic::{Estimate, Heuristic, LmCut};
use momagraph_planner::{ground_task, state::initial_state};

fn h0(domain: &str, problem: &str) -> f64 {
    let (d, p) = peers::load_task(domain, problem);
    let t = ground_task(&d, &p, None).unwrap().task;
    let mut h = LmCut::new(&t);
    match h.evaluate(&t, &initial_state(&t), &mut Vec::new()) {
        Estimate::Value(v) => v,
        other => panic!("{problem}: {other:?}"),
    }
}

#[test]
fn scanalyzer_p02_initial_value_is_fast_downwards() {
    let v = h0(
        "ipc/scanalyzer-08-strips/domain.pddl",
        "ipc/scanalyzer-08-strips/p02.pddl",
    );
    assert_eq!(v, 20.0);
}

/// (domain folder, problem, FD's initial LM-cut value, optimal cost).
const FD: &[(&str, &str, f64, f64)] = &[
    ("blocks", "probBLOCKS-4-1", 6.0, 10.0),
    ("depot", "p01", 9.0, 10.0),
    ("depot", "p02", 12.0, 15.0),
    ("driverlog", "p02", 13.0, 19.0),
    ("elevators-sat08-strips", "p01", 25.0, 52.0),
    ("gripper", "prob02", 13.0, 17.0),
    ("logistics00", "probLOGISTICS-4-0", 19.0, 20.0),
    ("logistics00", "probLOGISTICS-4-1", 17.0, 19.0),
    ("miconic", "s1-0", 3.0, 4.0),
    ("rovers", "p01", 8.0, 10.0),
    ("rovers", "p02", 7.0, 8.0),
    ("satellite", "p02-pfile2", 12.0, 13.0),
    ("scanalyzer-08-strips", "p01", 18.0, 18.0),
    ("visitall-sat11-strips", "problem12", 143.0, 143.0),
    ("zenotravel", "p02", 4.0, 6.0),
];

/// At least FD's value (ours also drops operators h^2 proves inapplicable,
/// so it may be higher: rovers p01 gives 9) and at most the optimal cost.
#[test]
fn initial_values_are_at_least_fast_downwards_and_admissible() {
    for &(dom, prob, fd, opt) in FD {
        let v = h0(
            &format!("ipc/{dom}/domain.pddl"),
            &format!("ipc/{dom}/{prob}.pddl"),
        );
        assert!(
            fd <= v && v <= opt,
            "{dom}/{prob}: h0 {v}, FD {fd}, optimal {opt}"
        );
    }
}

/// Rovers p03: a `communicate_*` operator deletes and adds back
/// `channel_free` and `available`, which are its preconditions; that alone
/// must not make it relevant. Fast Downward's translator keeps 43 of the 76
/// operators ("43 of 76 operators necessary"); the 29 operators that send
/// data the goal does not ask for went into A*'s successors before, with the
/// same f and h as the useful ones (46 expansions against FD's 29).
#[test]
fn rovers_p03_drops_communicating_what_the_goal_does_not_ask_for() {
    let (d, p) = peers::load_task("ipc/rovers/domain.pddl", "ipc/rovers/p03.pddl");
    let t = ground_task(&d, &p, None).unwrap().task;
    let names: Vec<String> = t.ops.iter().map(|o| o.step.to_string()).collect();
    let comm = |what: &str| names.iter().filter(|n| n.contains(what)).count();
    // The goal: soil of waypoint2, rock of waypoint0, image objective0 colour.
    assert_eq!(
        comm("communicate_image_data"),
        comm("objective0 colour waypoint")
    );
    assert!(comm("communicate_image_data") > 0, "{names:?}");
    assert!(comm("communicate_soil_data") > 0 && comm("communicate_rock_data") > 0);
    for n in &names {
        if n.contains("communicate_soil_data") {
            assert!(n.contains("general waypoint2 "), "{n}");
        }
        if n.contains("communicate_rock_data") {
            assert!(n.contains("general waypoint0 "), "{n}");
        }
    }
    let config = momagraph_planner::find_search("astar-lmcut").unwrap();
    let limits = momagraph_planner::Limits {
        time: Some(std::time::Duration::from_secs(600)),
        memory_bytes: None,
    };
    match momagraph_planner::plan(&d, &p, config, limits).unwrap() {
        // FD's astar(lmcut()) plan cost on this task.
        momagraph_planner::Outcome::Solved { cost, .. } => assert_eq!(cost, 11.0),
        _ => panic!("rovers p03 not solved"),
    }
}

/// Runs A* with LM-cut on a benchmark task and checks it finds the optimal
/// `cost` within issue 5's 1.5 times the `fd` states Fast Downward's
/// `astar(lmcut())` expands (up-fast-downward 1.0.0, its "Expanded N
/// state(s)").
fn assert_astar_lmcut_within_fast_downward(domain: &str, problem: &str, cost: f64, fd: f64) {
    let (d, p) = peers::load_task(domain, problem);
    let config = momagraph_planner::find_search("astar-lmcut").unwrap();
    let out =
        momagraph_planner::plan(&d, &p, config, momagraph_planner::Limits::default()).unwrap();
    let momagraph_planner::Outcome::Solved { cost: c, stats, .. } = out else {
        panic!("{problem} not solved");
    };
    assert_eq!(c, cost, "{problem}");
    let ours = stats.search.expanded as f64;
    assert!(ours <= 1.5 * fd, "{problem}: {ours} expansions, FD {fd}");
}

/// A* with LM-cut breaks ties among equal priorities in the order of
/// operator names, as Fast Downward's sorted operators do. On visitall
/// problem12 the initial value is already the optimal cost (143), so only
/// tie-breaking decides the expansions: FD expands 240; operator-id order
/// expanded 399 (1.66x, over issue 5's 1.5x), name order 239.
#[test]
fn astar_lmcut_breaks_ties_like_fast_downward_on_visitall() {
    assert_astar_lmcut_within_fast_downward(
        "ipc/visitall-sat11-strips/domain.pddl",
        "ipc/visitall-sat11-strips/problem12.pddl",
        143.0,
        240.0,
    );
}

/// The goal-zone tie-breaking prefers preconditions already in the zone to
/// border ones: on rovers p03 taking the first of either kind made A* expand
/// 44 states where FD expands 29, over issue 5's 1.5x; in-zone first gives 35.
#[test]
fn astar_lmcut_on_rovers_p03_stays_within_one_and_a_half_times_fast_downward() {
    assert_astar_lmcut_within_fast_downward(
        "ipc/rovers/domain.pddl",
        "ipc/rovers/p03.pddl",
        11.0,
        29.0,
    );
}

/// Precondition ties go to the fact grounding reached last. On satellite
/// p06 taking the first-reached one (rising fact ids) made A* expand 1573
/// states where FD expands 564 (plan cost 20): 2.79x, over issue 5's 1.5x.
/// The last-reached one gives 786 (1.39x).
#[test]
fn astar_lmcut_on_satellite_p06_stays_within_one_and_a_half_times_fast_downward() {
    assert_astar_lmcut_within_fast_downward(
        "ipc/satellite/domain.pddl",
        "ipc/satellite/p06-pfile6.pddl",
        20.0,
        564.0,
    );
}
