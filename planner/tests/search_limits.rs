//! Limits are honoured promptly on hard tasks: a planner call with a time
//! limit returns `LimitReached { which: Time }` soon after the limit, even
//! where one LM-cut evaluation is slow and each expansion evaluates many
//! successors (Taskography), and a memory limit stops the search.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod peers;

use std::time::{Duration, Instant};

use momagraph_pddl::{Domain, Problem};
use momagraph_planner::{LimitKind, Limits, Outcome, find_search, plan};

fn taskography_medium() -> (Domain, Problem) {
    peers::load_task(
        "taskography/v2/domain.pddl",
        "taskography/v2/medium10/AdairsvilleTaskographyv2Rearrangement124.pddl",
    )
}

#[test]
fn astar_lmcut_stops_at_the_time_limit_on_taskography() {
    let (domain, problem) = taskography_medium();
    let config = find_search("astar-lmcut").expect("registered");
    let limit = Duration::from_secs(1);
    let start = Instant::now();
    let outcome = plan(
        &domain,
        &problem,
        config,
        Limits {
            time: Some(limit),
            memory_bytes: None,
        },
    )
    .expect("plans");
    let took = start.elapsed();
    assert!(
        matches!(
            outcome,
            Outcome::LimitReached {
                which: LimitKind::Time,
                ..
            }
        ),
        "expected the time limit, got {outcome:?}"
    );
    // Generous: before the fix this took 10 s and more past a 2 s limit.
    assert!(
        took < Duration::from_secs(10),
        "returned {took:?} after a {limit:?} limit"
    );
}

#[test]
fn astar_blind_stops_at_the_memory_limit() {
    let (domain, problem) = taskography_medium();
    let config = find_search("astar-blind").expect("registered");
    let start = Instant::now();
    let outcome = plan(
        &domain,
        &problem,
        config,
        Limits {
            time: Some(Duration::from_secs(30)),
            memory_bytes: Some(4 << 20),
        },
    )
    .expect("plans");
    let took = start.elapsed();
    assert!(
        matches!(
            outcome,
            Outcome::LimitReached {
                which: LimitKind::Memory,
                ..
            }
        ),
        "expected the memory limit, got {outcome:?}"
    );
    assert!(took < Duration::from_secs(10), "returned after {took:?}");
}
