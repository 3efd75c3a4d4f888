//! Every example graph with boxes keeps its plan cost (issue 20: the place
//! graph must not change an optimal plan's cost where the examples have
//! one). `tests/data/example_costs.tsv` holds, for each example graph
//! under `examples/graphs` (and `referring/`) that has boxes, the optimal
//! cost (the planner's `astar-lmcut`) and the `lama` cost of the task that
//! `compile` gives, as main computed them before the place graph replaced
//! the all-pairs distances (commit 78f8c4c, and c930317 for the referring
//! graphs added with the drain and clause-order grounding; `-` when the
//! graph does not compile or the task is unsolvable). This test compiles every such
//! example, with and without the task focus, plans it with both searches,
//! replays the optimal plan on the lifted PDDL and compares the costs.
//!
//! `MOMAGRAPH_WRITE_EXAMPLE_COSTS=1` prints the table instead of checking
//! it (how the file was made).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod compile_common;

use std::path::{Path, PathBuf};

use compile_common::{plan_steps, replay};
use momagraph::compiler::compile::{CompileOptions, Compiled, compile_with};
use momagraph::graph::TaskGraph;
use momagraph::graph::json::load_graph;
use momagraph::planner::{Limits, Outcome, find_search, plan};

fn root() -> PathBuf {
    PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
}

/// The example graphs with boxes, by path relative to `examples/graphs`.
fn examples() -> Vec<(String, TaskGraph)> {
    let base = root().join("examples/graphs");
    let mut out = Vec::new();
    for dir in [base.clone(), base.join("referring")] {
        let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        paths.sort();
        for p in paths {
            // `referring/expected.json` holds the referring tests' answers.
            let Ok(g) = load_graph(&p) else {
                assert!(
                    p.ends_with("expected.json"),
                    "{} does not load",
                    p.display()
                );
                continue;
            };
            if g.nodes.iter().any(|n| n.bbox.is_some()) {
                let rel = p.strip_prefix(&base).unwrap_or(Path::new(""));
                out.push((rel.display().to_string(), g));
            }
        }
    }
    out
}

/// The cost `search` finds (`None`: unsolvable), with the optimal plan
/// replayed on the lifted PDDL.
fn cost(c: &Compiled, search: &str) -> Option<f64> {
    let config = find_search(search).expect("registered");
    match plan(&c.domain, &c.problem, config, Limits::default()).expect("plans") {
        Outcome::Solved { plan, cost, .. } => {
            let steps = plan_steps(&plan);
            let replayed = replay(&c.domain, &c.problem, &steps)
                .unwrap_or_else(|e| panic!("{search} plan does not replay: {e}"));
            assert_eq!(replayed, cost, "{search}: replayed cost");
            Some(cost)
        }
        Outcome::Unsolvable { .. } => None,
        Outcome::LimitReached { which, .. } => panic!("limit {which:?} on an example"),
    }
}

fn show(c: Option<f64>) -> String {
    c.map_or("-".into(), |c| format!("{c}"))
}

/// `(optimal, lama)` of one compilation, `-` for none.
fn costs(g: &TaskGraph, opts: &CompileOptions) -> (String, String) {
    match compile_with(g, opts) {
        Ok(c) => (show(cost(&c, "astar-lmcut")), show(cost(&c, "lama"))),
        Err(_) => ("-".into(), "-".into()),
    }
}

#[test]
fn every_example_with_boxes_keeps_its_plan_costs() {
    let write = std::env::var_os("MOMAGRAPH_WRITE_EXAMPLE_COSTS").is_some();
    let table = if write {
        String::new()
    } else {
        std::fs::read_to_string(root().join("tests/data/example_costs.tsv")).unwrap()
    };
    let want: std::collections::BTreeMap<&str, (&str, &str)> = table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[0], (f[1], f[2]))
        })
        .collect();
    let all = examples();
    assert!(all.len() >= 100, "{} examples with boxes", all.len());
    let mut bad = Vec::new();
    let mut solved = 0;
    for (name, g) in &all {
        let focused = costs(g, &CompileOptions::default());
        if write {
            println!("{name}\t{}\t{}", focused.0, focused.1);
            continue;
        }
        let whole = costs(g, &CompileOptions::default().unfocused());
        let Some(&(opt, lama)) = want.get(name.as_str()) else {
            bad.push(format!("{name}: not in the table"));
            continue;
        };
        if focused.0 != "-" {
            solved += 1;
        }
        if focused.0 != opt || whole.0 != opt {
            bad.push(format!(
                "{name}: optimal {opt} before, now {} focused and {} whole",
                focused.0, whole.0
            ));
        }
        if focused.1 != lama {
            bad.push(format!("{name}: lama {lama} before, now {}", focused.1));
        }
    }
    assert!(write || solved >= 100, "{solved} examples solved");
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
