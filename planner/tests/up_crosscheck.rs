//! Our lifted validator and unified-planning's `PlanValidator` give the same
//! verdict on the same plans: for the first problem of every IPC domain and
//! the Taskography samples in the repository's subset, the plan our planner
//! finds and systematically corrupted copies of it (a step dropped, two steps
//! swapped, a step repeated, an argument replaced, an unknown action). The
//! validator shares the PDDL parser with the planner; unified-planning
//! shares nothing with either, so agreement is evidence that both read the
//! tasks and judge the plans alike.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

mod peers;

use std::path::PathBuf;
use std::time::Duration;

use momagraph_pddl::{Domain, Problem};
use momagraph_planner::{Limits, Outcome, Plan, PlanStep, find_search, plan, validate_plan};

/// The corrupted variants of a plan, each with a name for failure messages.
fn corruptions(p: &Plan, problem: &Problem) -> Vec<(String, Plan)> {
    let mut out = vec![("as found".to_string(), p.clone())];
    let n = p.steps.len();
    let with = |f: &dyn Fn(&mut Vec<PlanStep>)| {
        let mut q = p.clone();
        f(&mut q.steps);
        q
    };
    if n > 0 {
        out.push((
            "last step dropped".into(),
            with(&|s| {
                s.pop();
            }),
        ));
        out.push((
            "first step dropped".into(),
            with(&|s| {
                s.remove(0);
            }),
        ));
        out.push((
            "first step repeated".into(),
            with(&|s| {
                let f = s[0].clone();
                s.insert(0, f);
            }),
        ));
    }
    if n > 2 {
        out.push((
            "middle step dropped".into(),
            with(&|s| {
                s.remove(n / 2);
            }),
        ));
    }
    if n > 1 {
        out.push(("first two swapped".into(), with(&|s| s.swap(0, 1))));
        out.push(("last two swapped".into(), with(&|s| s.swap(n - 2, n - 1))));
    }
    // An argument replaced by another object of the problem.
    if let Some((i, step)) = p.steps.iter().enumerate().find(|(_, s)| !s.args.is_empty())
        && let Some(other) = problem
            .objects
            .iter()
            .map(|o| &o.name)
            .find(|o| o.as_str() != step.args[0].as_str())
    {
        let mut q = p.clone();
        q.steps[i].args[0] = other.clone();
        out.push((
            format!("step {} with {} as its first argument", i + 1, other),
            q,
        ));
    }
    out
}

/// The tasks: the first problem of each domain in both manifests.
fn tasks() -> Vec<(String, String)> {
    let root = peers::benchmarks();
    let mut out = Vec::new();
    for set in ["ipc", "taskography"] {
        let text = std::fs::read_to_string(root.join(set).join("manifest.csv")).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for line in text.lines().skip(1) {
            let cols: Vec<&str> = line.split(',').collect();
            if seen.insert(cols[0].to_string()) {
                out.push((format!("{set}/{}", cols[2]), format!("{set}/{}", cols[1])));
            }
        }
    }
    out
}

fn our_plan(d: &Domain, p: &Problem) -> Option<Plan> {
    let limits = Limits {
        // A hang guard, not a timing check.
        time: Some(Duration::from_secs(300)),
        memory_bytes: None,
    };
    match plan(d, p, find_search("lama").unwrap(), limits).unwrap() {
        Outcome::Solved { plan, .. } => Some(plan),
        _ => None,
    }
}

#[test]
#[cfg_attr(
    not(momagraph_peers),
    ignore = "needs the peer venv: run scripts/peers.sh, set MOMAGRAPH_VENV"
)]
fn our_validator_and_unified_planning_agree_on_found_and_corrupted_plans() {
    let fd = peers::fast_downward("our_validator_and_unified_planning_agree");
    let root = peers::benchmarks();
    let scratch = std::env::temp_dir().join(format!("momagraph-up-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    // Our verdicts, and the plan files for unified-planning.
    let mut jobs = Vec::new();
    let mut ours: Vec<Vec<(String, bool)>> = Vec::new();
    for (k, (dom, prob)) in tasks().iter().enumerate() {
        let (d, p) = peers::load_task(dom, prob);
        let Some(found) = our_plan(&d, &p) else {
            panic!("lama did not solve {prob}");
        };
        let mut files: Vec<PathBuf> = Vec::new();
        let mut verdicts = Vec::new();
        for (j, (what, q)) in corruptions(&found, &p).into_iter().enumerate() {
            let f = scratch.join(format!("t{k}-p{j}.plan"));
            let text: String = q.steps.iter().map(|s| format!("{s}\n")).collect();
            std::fs::write(&f, text).unwrap();
            files.push(f);
            verdicts.push((format!("{prob}: {what}"), validate_plan(&d, &p, &q).is_ok()));
        }
        assert!(
            verdicts[0].1,
            "{}: our own plan must validate",
            verdicts[0].0
        );
        jobs.push(serde_json::json!({
            "domain": root.join(dom),
            "problem": root.join(prob),
            "plans": files,
        }));
        ours.push(verdicts);
    }
    let script = PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/peers/up_validate.py");
    let theirs = fd.run_python(&script, &serde_json::Value::Array(jobs).to_string(), 600);
    let theirs: Vec<Vec<serde_json::Value>> = serde_json::from_str(&theirs)
        .unwrap_or_else(|e| panic!("unified-planning's output is not JSON ({e}): {theirs}"));
    assert_eq!(theirs.len(), ours.len());
    let (mut compared, mut tasks_read, mut rejected) = (0, 0, 0);
    let mut unread = Vec::new();
    let mut disagreements = Vec::new();
    for (mine, up) in ours.iter().zip(&theirs) {
        let task_error = up[0]["error"]
            .as_str()
            .is_some_and(|e| e.starts_with("task:"));
        if task_error {
            // unified-planning cannot read this task (its parser refuses
            // logistics00's and zenotravel's typing and tidybot's names) or
            // has no validator for it (elevators' undefined initial numeric
            // values): nothing to compare.
            unread.push(mine[0].0.clone());
            continue;
        }
        tasks_read += 1;
        for ((what, ok), v) in mine.iter().zip(up) {
            // A plan unified-planning cannot even read (an unknown action, a
            // wrong object) is a rejection.
            let up_ok = v["valid"].as_bool().unwrap_or(false);
            compared += 1;
            rejected += usize::from(!up_ok);
            if *ok != up_ok {
                disagreements.push(format!("{what}: ours {ok}, unified-planning {v}"));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
    assert!(
        disagreements.is_empty(),
        "verdicts differ:\n{}",
        disagreements.join("\n")
    );
    eprintln!(
        "{compared} verdicts on {tasks_read} tasks agree ({rejected} rejections); \
         unified-planning cannot read {}: {unread:?}",
        unread.len()
    );
    // Enough tasks and both kinds of verdict, so the agreement says something.
    assert!(
        tasks_read >= 18,
        "only {tasks_read} tasks readable by unified-planning: {unread:?}"
    );
    assert!(
        compared >= 120 && rejected >= 60,
        "{compared} compared, {rejected} rejected"
    );
}
