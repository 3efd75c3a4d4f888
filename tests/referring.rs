//! Issue 13, "ground the instruction": every graph of
//! `examples/graphs/referring/` compiles to exactly the goal its reviewed
//! entry in `expected.json` names and a plan that acts on exactly the
//! expected nodes and touches exactly the expected parts, or fails with the
//! expected error (an ambiguous singular phrase lists its candidates).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure should panic

use std::collections::BTreeSet;
use std::path::PathBuf;

use momagraph::compiler::compile::Skill;
use momagraph::pipeline::{PipelineError, Solution, prepare_text};
use momagraph::planner::{Limits, default_search};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/graphs/referring")
}

fn strings(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn each_referring_graph_grounds_to_exactly_the_expected_nodes() {
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir().join("expected.json")).unwrap())
            .unwrap();
    let expected = expected.as_object().unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && p.file_name().is_some_and(|n| n != "expected.json")
        })
        .collect();
    files.sort();
    assert!(files.len() >= 40, "{} graphs", files.len());
    assert_eq!(files.len(), expected.len() - 1, "one entry per graph");
    let mut failures = Vec::new();
    let (mut errors, mut plans) = (0, 0);
    for f in &files {
        let name = f.file_stem().unwrap().to_str().unwrap();
        let want = expected
            .get(name)
            .unwrap_or_else(|| panic!("{name} has no entry in expected.json"));
        let text = std::fs::read_to_string(f).unwrap();
        let prepared = prepare_text(&text, name);
        if let Some(subs) = want.get("error") {
            errors += 1;
            match prepared {
                Err(PipelineError::Compile { error, .. }) => {
                    let msg = error.to_string();
                    for s in strings(subs) {
                        if !msg.contains(&s) {
                            failures.push(format!("{name}: error lacks {s:?}: {msg}"));
                        }
                    }
                }
                Err(e) => failures.push(format!("{name}: wrong error kind: {e}")),
                Ok(p) => failures.push(format!(
                    "{name}: compiled, expected an error; goal {:?}",
                    p.compiled.trace.goal.facts
                )),
            }
            continue;
        }
        plans += 1;
        let p = match prepared {
            Ok(p) => p,
            Err(e) => {
                let why = match &e {
                    PipelineError::Compile { error, .. } => error.to_string(),
                    _ => String::new(),
                };
                failures.push(format!("{name}: {e}: {why}"));
                continue;
            }
        };
        let goal = &p.compiled.trace.goal;
        if goal.facts != strings(&want["goal"]) {
            failures.push(format!(
                "{name}: goal {:?} ({}), expected {}",
                goal.facts, goal.derivation, want["goal"]
            ));
            continue;
        }
        // The trace says which phrase picked which node.
        let picked: BTreeSet<String> = goal
            .groundings
            .iter()
            .flat_map(|g| g.picked.iter().cloned())
            .collect();
        let targets: BTreeSet<String> = strings(&want["targets"]).into_iter().collect();
        if picked != targets {
            failures.push(format!("{name}: groundings picked {picked:?}"));
        }
        let Solution::Solved(s) = p.solve(default_search(), Limits::default()).unwrap() else {
            failures.push(format!("{name}: no plan"));
            continue;
        };
        let acts: Vec<_> = s
            .steps
            .iter()
            .filter(|m| m.skill != Skill::Navigate)
            .collect();
        let got_targets: BTreeSet<String> = acts.iter().filter_map(|m| m.target.clone()).collect();
        let got_parts: BTreeSet<String> = acts.iter().filter_map(|m| m.part.clone()).collect();
        let parts: BTreeSet<String> = strings(&want["parts"]).into_iter().collect();
        if got_targets != targets || got_parts != parts {
            failures.push(format!(
                "{name}: plan acts on {got_targets:?} touching {got_parts:?}, expected {targets:?} touching {parts:?}"
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} graphs differ:\n{}",
        failures.len(),
        files.len(),
        failures.join("\n")
    );
    assert!(
        errors >= 10 && plans >= 30,
        "{errors} errors, {plans} plans"
    );
}
