//! Benchmark: re-planning latency of a [`Session`] (the ground task kept
//! between calls) against planning from scratch (`momagraph_planner::plan`
//! on the parsed PDDL: focus, ground, prune, search, post-optimize) from the
//! same state, measured in the same run. The task: a Taskography v2
//! rearrangement problem; the robot has executed the first half of the
//! session's first plan, then asks for a new plan. Both plans are checked by
//! the independent validator. Prints per-problem latencies and the median
//! ratio session / from scratch (target: <= 1, a session must not be slower
//! than starting over).
//!
//! Run: `cargo bench --bench session_replan` (`MG_PROBLEMS=N` problems per
//! set, default 5, from `v2/tiny10` and `v2/medium10`; `MOMAGRAPH_BENCHMARKS`
//! names the benchmark folder, default `../shared/benchmarks`).

#![allow(clippy::expect_used, clippy::unwrap_used)] // a benchmark binary: a failure should stop it

use std::path::PathBuf;
use std::time::{Duration, Instant};

use momagraph::compiler::pddl::{Domain, Problem, parse_domain, parse_problem};
use momagraph::planner::{Limits, Outcome, Plan, Session, find_search, plan, validate_plan};

const ROUNDS: usize = 3;

fn benchmarks() -> PathBuf {
    match std::env::var_os("MOMAGRAPH_BENCHMARKS") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| ".".into()))
            .join("../shared/benchmarks"),
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn plan_of(o: &Outcome) -> Plan {
    match o {
        Outcome::Solved { plan, .. } => plan.clone(),
        other => panic!("no plan: {other:?}"),
    }
}

fn check(d: &Domain, p: &Problem, plan: &Plan, what: &str) {
    validate_plan(d, p, plan).unwrap_or_else(|e| panic!("{what}: invalid plan: {e}"));
}

fn main() {
    let n: usize = std::env::var("MG_PROBLEMS")
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(5);
    let lama = find_search("lama").expect("lama is registered");
    let root = benchmarks().join("taskography/v2");
    let d = parse_domain(&std::fs::read_to_string(root.join("domain.pddl")).expect("domain"))
        .expect("domain parses");
    println!(
        "{:<46} {:>7} {:>11} {:>11} {:>6} {:>5} {:>5}",
        "problem", "ops", "session_s", "scratch_s", "ratio", "len_s", "len_f"
    );
    let mut ratios = Vec::new();
    for set in ["tiny10", "medium10"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(set))
            .expect("set folder")
            .map(|e| e.expect("entry").path())
            .filter(|p| p.extension().is_some_and(|x| x == "pddl"))
            .collect();
        files.sort();
        for f in files.into_iter().take(n) {
            let p = parse_problem(&std::fs::read_to_string(&f).expect("problem"))
                .expect("problem parses");
            let mut s = Session::new(&d, &p, lama).expect("session");
            let first = plan_of(&s.replan(Limits::default()));
            let ops_in_task = s.task().num_ops();
            // The robot executed the first half of the plan.
            s.execute(&first.steps[..first.steps.len() / 2])
                .expect("the plan's own steps apply");
            let now = s.current_problem();
            let mut session_t = Vec::new();
            let mut session_plan = Plan::default();
            for _ in 0..ROUNDS {
                let o = s.replan(Limits::default());
                session_plan = plan_of(&o);
                session_t.push(s.last_latency);
            }
            let mut scratch_t = Vec::new();
            let mut scratch_plan = Plan::default();
            for _ in 0..ROUNDS {
                let t = Instant::now();
                let o = plan(&d, &now, lama, Limits::default()).expect("plans");
                scratch_plan = plan_of(&o);
                scratch_t.push(t.elapsed());
            }
            let name = f.file_stem().unwrap().to_string_lossy().to_string();
            check(&d, &now, &session_plan, &format!("{name} session"));
            check(&d, &now, &scratch_plan, &format!("{name} from scratch"));
            let (a, b) = (median(session_t), median(scratch_t));
            let r = a.as_secs_f64() / b.as_secs_f64();
            ratios.push(r);
            println!(
                "{:<46} {:>7} {:>11.4} {:>11.4} {:>6.2} {:>5} {:>5}",
                name,
                ops_in_task,
                a.as_secs_f64(),
                b.as_secs_f64(),
                r,
                session_plan.steps.len(),
                scratch_plan.steps.len()
            );
        }
    }
    ratios.sort_by(f64::total_cmp);
    let m = ratios[ratios.len() / 2];
    println!(
        "median ratio session / from scratch: {m:.3} over {} problems (target <= 1: {})",
        ratios.len(),
        if m <= 1.0 { "met" } else { "missed" }
    );
}
