//! Benchmark: re-planning latency of a [`Session`] (the ground task and the
//! last plan kept between calls) against planning from scratch
//! (`momagraph_planner::plan` on the parsed PDDL: focus, ground, prune,
//! search, post-optimize) from the same state, measured in the same run, on
//! Taskography v2 rearrangement problems. The robot has executed the first
//! half of the session's first plan, then asks for a new plan, in two cases:
//!
//! - **as expected**: nothing else changed (the issue's target, "re-plan
//!   time as a ratio of planning from scratch", is this case: the session
//!   may reuse the rest of its plan after checking it);
//! - **diverged**: an item the rest of the plan picks up later is not where
//!   it was believed (it is found in another receptacle), so the rest fails
//!   at that pick-up; the session repairs or searches.
//!
//! Every plan, the session's and the one from scratch, is checked by the
//! independent validator (outside the timings). Prints per problem and case
//! the latencies, their ratio, how the session found its plan (reused,
//! repaired, searched) and both plan lengths; then the median ratio of each
//! case and the summed plan lengths (target: "as expected" median < 0.3).
//!
//! Run: `cargo bench --bench session_replan` (`MG_PROBLEMS=N` problems per
//! set, default 5, from `v2/tiny10` and `v2/medium10`; `MOMAGRAPH_BENCHMARKS`
//! names the benchmark folder, default `../shared/benchmarks`).

#![allow(clippy::expect_used, clippy::unwrap_used)] // a benchmark binary: a failure should stop it

use std::path::PathBuf;
use std::time::{Duration, Instant};

use momagraph::compiler::pddl::{Domain, InitElem, Name, Problem, parse_domain, parse_problem};
use momagraph::planner::session::ReplanKind;
use momagraph::planner::task::FactName;
use momagraph::planner::{Limits, Outcome, Plan, Session, find_search, plan, validate_plan};

const ROUNDS: usize = 3;

fn benchmarks() -> PathBuf {
    match std::env::var_os("MOMAGRAPH_BENCHMARKS") {
        Some(d) => PathBuf::from(d),
        None => PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| ".".into()))
            .join("../shared/benchmarks"),
    }
}

fn median_d(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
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

fn fact(p: &str, args: &[&str]) -> FactName {
    FactName {
        predicate: Name::new(p),
        args: args.iter().map(|a| Name::new(*a)).collect(),
    }
}

fn lower(n: &Name) -> String {
    n.as_str().to_ascii_lowercase()
}

/// The divergence: the first item the rest of the plan picks up is found
/// in another (non-opening) receptacle than the believed one. Returns a
/// description, or `None` when the rest picks nothing up.
fn move_an_item(
    s: &mut Session,
    p: &Problem,
    rest: &[momagraph::planner::PlanStep],
) -> Option<String> {
    let pick = rest
        .iter()
        .find(|st| lower(&st.action).starts_with("pickupitem"))?;
    let item = lower(&pick.args[1]);
    let state: Vec<FactName> = s.current_state();
    let holds = |pred: &str, first: &str| -> Vec<Vec<String>> {
        state
            .iter()
            .filter(|f| {
                lower(&f.predicate) == pred && f.args.first().is_some_and(|a| lower(a) == first)
            })
            .map(|f| f.args.iter().map(lower).collect())
            .collect()
    };
    let at = holds("itematlocation", &item);
    let inside = holds("inreceptacle", &item);
    let goal_text = format!("{:?}", p.goal).to_ascii_lowercase();
    let static_atoms: Vec<Vec<String>> = p
        .init
        .iter()
        .filter_map(|e| match e {
            InitElem::Atom(a) => Some(
                std::iter::once(lower(&a.predicate))
                    .chain(a.args.iter().map(|t| lower(t.name())))
                    .collect(),
            ),
            InitElem::Numeric(_) => None,
        })
        .collect();
    let opening: Vec<&String> = static_atoms
        .iter()
        .filter(|a| a[0] == "receptacleopeningtype")
        .map(|a| &a[1])
        .collect();
    let (r2, l2) = static_atoms
        .iter()
        .filter(|a| a[0] == "receptacleatlocation")
        .map(|a| (a[1].clone(), a[2].clone()))
        .filter(|(r, l)| {
            !opening.contains(&r)
                && !inside.iter().any(|x| &x[1] == r)
                && !at.iter().any(|x| &x[1] == l)
                && !goal_text.contains(r.as_str())
        })
        .min()?;
    for a in &at {
        s.set_fact(&fact("itematlocation", &[&a[0], &a[1]]), false)
            .unwrap();
    }
    for a in &inside {
        s.set_fact(&fact("inreceptacle", &[&a[0], &a[1]]), false)
            .unwrap();
    }
    s.set_fact(&fact("itematlocation", &[&item, &l2]), true)
        .unwrap();
    s.set_fact(&fact("inreceptacle", &[&item, &r2]), true)
        .unwrap();
    s.set_fact(&fact("inanyreceptacle", &[&item]), true)
        .unwrap();
    Some(format!("{item} found in {r2}"))
}

/// One case's numbers: latencies, the session's kind, plan lengths.
struct Case {
    session: Duration,
    scratch: Duration,
    kind: ReplanKind,
    len_session: usize,
    len_scratch: usize,
}

/// Re-plans `ROUNDS` times through a clone of the session (each clone
/// keeps the same last plan) and plans from scratch as often, validating both.
fn measure(
    d: &Domain,
    s: &Session,
    lama: &'static momagraph::planner::SearchConfig,
    what: &str,
) -> Case {
    let now = s.current_problem();
    let mut session_t = Vec::new();
    let mut session_plan = Plan::default();
    let mut kind = ReplanKind::None;
    for _ in 0..ROUNDS {
        let mut c = s.clone();
        let o = c.replan(Limits::default());
        session_plan = plan_of(&o);
        session_t.push(c.last_latency);
        kind = c.last_kind;
    }
    let mut scratch_t = Vec::new();
    let mut scratch_plan = Plan::default();
    for _ in 0..ROUNDS {
        let t = Instant::now();
        let o = plan(d, &now, lama, Limits::default()).expect("plans");
        scratch_plan = plan_of(&o);
        scratch_t.push(t.elapsed());
    }
    check(d, &now, &session_plan, &format!("{what} session"));
    check(d, &now, &scratch_plan, &format!("{what} from scratch"));
    Case {
        session: median_d(session_t),
        scratch: median_d(scratch_t),
        kind,
        len_session: session_plan.steps.len(),
        len_scratch: scratch_plan.steps.len(),
    }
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
        "{:<44} {:<9} {:>7} {:>10} {:>10} {:>6} {:<9} {:>5} {:>5}",
        "problem", "case", "ops", "session_s", "scratch_s", "ratio", "kind", "len_s", "len_f"
    );
    let mut ratios: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut lengths = [[0usize; 2]; 2];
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
            let name = f.file_stem().unwrap().to_string_lossy().to_string();
            let mut s = Session::new(&d, &p, lama).expect("session");
            let first = plan_of(&s.replan(Limits::default()));
            let ops_in_task = s.task().num_ops();
            // The robot executed the first half of the plan.
            let half = first.steps.len() / 2;
            s.execute(&first.steps[..half])
                .expect("the plan's own steps apply");
            let expected = measure(&d, &s, lama, &format!("{name} as expected"));
            let mut diverged = s.clone();
            let moved = move_an_item(&mut diverged, &p, &first.steps[half..]);
            let mut cases = vec![("expected", expected)];
            if moved.is_some() {
                cases.push((
                    "diverged",
                    measure(&d, &diverged, lama, &format!("{name} diverged")),
                ));
            }
            for (i, (label, c)) in cases.iter().enumerate() {
                let r = c.session.as_secs_f64() / c.scratch.as_secs_f64();
                ratios[i].push(r);
                lengths[i][0] += c.len_session;
                lengths[i][1] += c.len_scratch;
                println!(
                    "{:<44} {:<9} {:>7} {:>10.4} {:>10.4} {:>6.3} {:<9} {:>5} {:>5}",
                    name,
                    label,
                    ops_in_task,
                    c.session.as_secs_f64(),
                    c.scratch.as_secs_f64(),
                    r,
                    format!("{:?}", c.kind).to_ascii_lowercase(),
                    c.len_session,
                    c.len_scratch
                );
            }
            if let Some(m) = moved {
                println!("    divergence: {m}");
            }
        }
    }
    for (i, label) in ["as expected", "diverged"].iter().enumerate() {
        if ratios[i].is_empty() {
            continue;
        }
        let m = median(ratios[i].clone());
        println!(
            "{label}: median ratio session / from scratch {m:.3} over {} problems; plan steps session {} vs from scratch {}{}",
            ratios[i].len(),
            lengths[i][0],
            lengths[i][1],
            if i == 0 {
                format!(
                    " (issue 14 target < 0.3: {})",
                    if m < 0.3 { "met" } else { "missed" }
                )
            } else {
                String::new()
            }
        );
    }
}
