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
        let mut p = match prepared {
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

mod properties {
    //! Which node a phrase picks depends on the scene, never on node order
    //! or ids; mirroring the scene left-right swaps left and right; a
    //! distractor of another category changes nothing.

    use super::*;
    use momagraph::compiler::compile::refer::ReferError;
    use momagraph::compiler::compile::{CompileError, GoalError, compile};
    use momagraph::graph::json::parse_graph;
    use momagraph::graph::{BBox, Node, NodeKind, NodeState, SpatialRelation, TaskGraph};
    use proptest::prelude::*;
    use std::collections::BTreeMap;

    /// The referring graphs, parsed once.
    fn graphs() -> Vec<(String, TaskGraph)> {
        let mut v: Vec<(String, TaskGraph)> = std::fs::read_dir(dir())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "json")
                    && p.file_name().is_some_and(|n| n != "expected.json")
            })
            .map(|p| {
                let name = p.file_stem().unwrap().to_string_lossy().to_string();
                (
                    name,
                    parse_graph(&std::fs::read_to_string(&p).unwrap()).unwrap(),
                )
            })
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0));
        v
    }

    /// The picked node ids (sorted), or the ambiguous candidates, or the
    /// kind of the other error.
    fn outcome(g: &TaskGraph) -> Result<Vec<String>, Vec<String>> {
        match compile(g) {
            Ok(c) => {
                let mut v: Vec<String> = c
                    .trace
                    .goal
                    .groundings
                    .iter()
                    .flat_map(|x| x.picked.clone())
                    .collect();
                v.sort();
                Ok(v)
            }
            Err(CompileError::Goal(GoalError::Refer { error, .. })) => match *error {
                ReferError::Ambiguous { mut candidates, .. } => {
                    candidates.sort();
                    Err(candidates)
                }
                ReferError::NoMatch { .. } => Err(vec!["no match".into()]),
            },
            Err(e) => Err(vec![format!(
                "other: {}",
                e.to_string().split(':').next().unwrap_or("")
            )]),
        }
    }

    fn rename(g: &mut TaskGraph, map: &BTreeMap<String, String>) {
        let m = |s: &mut String| {
            if let Some(n) = map.get(s.as_str()) {
                *s = n.clone();
            }
        };
        for n in &mut g.nodes {
            m(&mut n.id);
            if let Some(p) = n.part_of.as_mut() {
                m(p);
            }
        }
        for e in &mut g.edges {
            m(&mut e.object1.id);
            m(&mut e.object2.id);
        }
    }

    fn back(v: Vec<String>, inverse: &BTreeMap<String, String>) -> Vec<String> {
        let mut v: Vec<String> = v
            .into_iter()
            .map(|x| inverse.get(&x).cloned().unwrap_or(x))
            .collect();
        v.sort();
        v
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        #[test]
        fn permuting_nodes_and_renaming_ids_never_changes_the_pick(seed in any::<u64>()) {
            for (name, g) in graphs() {
                let want = outcome(&g);
                let n = g.nodes.len();
                // A permutation from the seed (a small LCG shuffle).
                let mut order: Vec<usize> = (0..n).collect();
                let mut s = seed | 1;
                for i in (1..n).rev() {
                    s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    order.swap(i, (s >> 33) as usize % (i + 1));
                }
                let mut h = g.clone();
                h.nodes = order.iter().map(|&i| g.nodes[i].clone()).collect();
                let map: BTreeMap<String, String> = h
                    .nodes
                    .iter()
                    .enumerate()
                    .map(|(k, x)| (x.id.clone(), format!("q{}x{k}", seed % 97)))
                    .collect();
                let inverse: BTreeMap<String, String> =
                    map.iter().map(|(a, b)| (b.clone(), a.clone())).collect();
                rename(&mut h, &map);
                let got = match outcome(&h) {
                    Ok(v) => Ok(back(v, &inverse)),
                    Err(v) => Err(back(v, &inverse)),
                };
                prop_assert_eq!(&got, &want, "{}", name);
            }
        }
    }

    #[test]
    fn mirroring_the_scene_left_right_swaps_left_and_right() {
        let (mut checked, mut differ) = (0, 0);
        for (name, g) in graphs() {
            let text = g.task_instruction.to_lowercase();
            if !text.contains("left") && !text.contains("right") {
                continue;
            }
            let want = outcome(&g);
            let mut m = g.clone();
            for n in &mut m.nodes {
                if let Some(b) = n.bbox.as_mut() {
                    b.center[1] = -b.center[1];
                }
            }
            for e in &mut m.edges {
                for r in &mut e.spatial {
                    *r = match *r {
                        SpatialRelation::LeftOf => SpatialRelation::RightOf,
                        SpatialRelation::RightOf => SpatialRelation::LeftOf,
                        x => x,
                    };
                }
            }
            // Mirrored, "left" names what "right" named before.
            let mut same = m.clone();
            same.task_instruction = g.task_instruction.clone();
            if outcome(&same) != want {
                differ += 1;
            }
            m.task_instruction = text
                .replace("left", "\u{0}")
                .replace("right", "left")
                .replace('\u{0}', "right");
            assert_eq!(outcome(&m), want, "{name}: {}", m.task_instruction);
            checked += 1;
        }
        assert!(checked >= 15, "{checked} graphs with left or right");
        // The unswapped instruction picks the mirror image instead.
        assert!(
            differ >= 12,
            "only {differ} of {checked} picks change when mirrored"
        );
    }

    #[test]
    fn a_distractor_of_another_category_changes_nothing() {
        for (name, g) in graphs() {
            let want = outcome(&g);
            let mut d = g.clone();
            d.nodes.insert(
                0,
                Node {
                    id: "plant".into(),
                    label: "potted plant".into(),
                    kind: NodeKind::Object,
                    part_of: None,
                    state: NodeState::default(),
                    bbox: Some(BBox {
                        center: [1.1, 0.0, 0.9],
                        size: [0.3, 0.3, 0.5],
                    }),
                    extra: Default::default(),
                },
            );
            assert_eq!(outcome(&d), want, "{name}");
        }
    }
}

/// The issue's own cases: both clauses count whatever their order, and
/// charging the phone also plugs the charger into the wall.
#[test]
fn issue_13_every_clause_counts_and_charging_plugs_in_the_charger() {
    use momagraph::compiler::compile::compile;
    use momagraph::graph::json::load_graph;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/graphs");
    let mut g = load_graph(root.join("kitchen_t2_cover_pot_and_simmer.json")).unwrap();
    g.goal = None;
    for text in [
        "Put the lid on the pot and turn on the stove.",
        "Turn on the stove and put the lid on the pot.",
    ] {
        g.task_instruction = text.into();
        let c = compile(&g).unwrap_or_else(|e| panic!("{text}: {e}"));
        let mut facts: Vec<String> = c.trace.goal.facts.iter().map(|f| f.fact.clone()).collect();
        facts.sort();
        assert_eq!(
            facts,
            ["(lit burner-front-right)", "(paired lid pot)"],
            "{text}"
        );
        assert_eq!(c.trace.goal.groundings.len(), 2, "{text}");
    }
    let mut g = load_graph(root.join("bedroom_t2_charge_phone.json")).unwrap();
    g.goal = None;
    let c = compile(&g).unwrap();
    assert_eq!(c.trace.goal.facts, ["(plugged phone)", "(plugged charger)"]);
    assert!(
        c.trace.goal.derivation.contains("needs power itself"),
        "{}",
        c.trace.goal.derivation
    );
}

/// "After X, Y", "Y after X", "before Y, X", "once X, Y": the goal's atoms
/// come in the order the clauses are performed, and the trace says which
/// connective ordered them, whether that is the written order, and that a
/// goal of final states does not carry it (no precondition orders opening
/// a drawer and lighting a burner).
#[test]
fn connectives_order_the_clauses_and_the_trace_says_so() {
    use momagraph::compiler::compile::compile;
    use momagraph::graph::json::load_graph;
    for (name, connective, first, then, written) in [
        (
            "kitchen_after_drawer_burner",
            "after",
            "opening the top drawer",
            "turn on the front right burner",
            true,
        ),
        (
            "kitchen_burner_after_drawer",
            "after",
            "opening the top drawer",
            "turn on the front right burner",
            false,
        ),
        (
            "kitchen_before_burner_drawer",
            "before",
            "open the top drawer",
            "turning on the front right burner",
            false,
        ),
        (
            "kitchen_once_drawer_open_burner",
            "once",
            "the top drawer is open",
            "turn on the front right burner",
            true,
        ),
    ] {
        let g = load_graph(dir().join(format!("{name}.json"))).unwrap();
        let c = compile(&g).unwrap();
        let goal = &c.trace.goal;
        assert_eq!(goal.facts, ["(open d1)", "(lit b2)"], "{name}");
        let how = if written {
            "as written"
        } else {
            "not the written order"
        };
        let note = format!("clause order by '{connective}': '{first}' before '{then}' ({how})");
        assert!(
            goal.derivation.contains(&note),
            "{name}: {}",
            goal.derivation
        );
        let carried = format!("order '{first}' before '{then}': not carried");
        assert!(
            goal.derivation.contains(&carried),
            "{name}: {}",
            goal.derivation
        );
        // The groundings come in the performed order too.
        let picked: Vec<&str> = goal
            .groundings
            .iter()
            .flat_map(|x| x.picked.iter().map(String::as_str))
            .collect();
        assert_eq!(picked, ["d1", "b2"], "{name}");
    }
}
