//! The fast path of the reward equals the full path (the oracle:
//! `parse_output`, the graph crate's reader, `ScoreGraph::from_graph`) on
//! generated answers, their repaired, truncated and mangled variants, and
//! ground truths; and it does apply to the common case.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_graph::json::parse_graph;
use momagraph_vlm::fast::{reduce_graph, reduce_output};
use momagraph_vlm::parse::parse_output;
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, score_text, score_text_full};
use proptest::prelude::*;

/// A JSON string literal from pieces that stress normalization, derived
/// ids and escapes.
fn label() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\"toaster\"".to_string()),
        Just("\"electric outlet\"".to_string()),
        Just("\"Electric_Outlet\"".to_string()),
        Just("\"electric_outlet\"".to_string()),
        Just("\"handle\"".to_string()),
        Just("\"handle1\"".to_string()),
        Just("\"handle2\"".to_string()),
        Just("\"TV\"".to_string()),
        Just("\"tv\"".to_string()),
        Just("\" tv  \"".to_string()),
        Just("\"t\\u0076\"".to_string()),
        Just("\"node\"".to_string()),
        Just("\"\"".to_string()),
        Just("\"!!\"".to_string()),
        Just("\"Caf\u{e9} Table\"".to_string()),
        Just("\"caf\u{e9} table\"".to_string()),
        Just("\"\u{130}stanbul lamp\"".to_string()),
        Just("\"a\\tb\"".to_string()),
        Just("\"lamp\\u000bx\"".to_string()),
        Just("\"light switch\"".to_string()),
    ]
}

fn word(choices: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop::sample::select(choices).prop_map(str::to_string)
}

const FUNCTIONAL: &[&str] = &[
    "\"power_by\"",
    "\"providepower\"",
    "\"Control\"",
    "\"open or close\"",
    "\"zap_it\"",
    "\"none\"",
    "\"\"",
    "\"  \"",
    "null",
    "3",
    "[\"control\"]",
    "{\"a\": 1}",
];
const ACTION: &[&str] = &[
    "\"insert\"",
    "\"plug in\"",
    "\"Press\"",
    "\"press\"",
    "\"twist\"",
    "\"Squeeze_Hard\"",
    "\"NONE\"",
    "\"\"",
    "null",
    "true",
    "[1]",
];
const SPATIAL_WORD: &[&str] = &[
    "\"higher_than\"",
    "\"above\"",
    "\"close\"",
    "\"left of\"",
    "\"near-ish\"",
    "\"Near_Ish\"",
    "\"none\"",
    "\"\"",
    "4",
    "null",
    "[\"close\"]",
    "{}",
];

fn spatial() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::collection::vec(word(SPATIAL_WORD), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => word(SPATIAL_WORD),
    ]
}

/// A node: a label string, or an object with some of `id` and `label`.
fn node() -> impl Strategy<Value = String> {
    prop_oneof![
        24 => label(),
        6 => (label(), label()).prop_map(|(i, l)| format!("{{\"id\": {i}, \"label\": {l}}}")),
        3 => label().prop_map(|l| format!("{{\"label\": {l}, \"kind\": \"part\"}}")),
        1 => label().prop_map(|i| format!("{{\"id\": {i}, \"state\": {{\"power\": \"on\"}}}}")),
        1 => label().prop_map(|l| format!("{{\"id\": null, \"label\": {l}}}")),
        1 => label().prop_map(|l| format!("{{\"id\": 7, \"label\": {l}}}")),
        1 => Just("{\"label\": null}".to_string()),
        1 => Just("{\"label\": 5}".to_string()),
        1 => Just("42".to_string()),
        1 => (label(), label()).prop_map(|(a, b)| format!("{{\"label\": {a}, \"label\": {b}}}")),
    ]
}

/// An edge end: a string, or an object reference.
fn end() -> impl Strategy<Value = String> {
    prop_oneof![
        30 => label(),
        6 => (label(), label()).prop_map(|(i, l)| format!("{{\"id\": {i}, \"label\": {l}}}")),
        3 => label().prop_map(|l| format!("{{\"label\": {l}}}")),
        3 => label().prop_map(|i| format!("{{\"id\": {i}}}")),
        1 => Just("{\"id\": null, \"label\": \"\"}".to_string()),
        1 => Just("{\"id\": 3}".to_string()),
        1 => Just("null".to_string()),
        1 => Just("[\"tv\"]".to_string()),
    ]
}

fn edge() -> impl Strategy<Value = String> {
    (
        word(FUNCTIONAL),
        end(),
        end(),
        spatial(),
        0..24u8,
    )
        .prop_map(|(f, a, b, sp, shape)| match shape {
            0 => format!("{{\"object1\": {a}, \"spatial_relations\": {sp}}}"),
            1 => format!("{{\"functional_relationship\": {f}, \"object2\": {b}, \"object1\": {a}, \"functional_relationship\": \"control\"}}"),
            2 => "\"not an edge\"".to_string(),
            3 => format!("{{\"relation_id\": 9, \"object1\": {a}, \"object2\": {b}, \"is_touching\": \"yes\", \"confidence\": 2}}"),
            _ => format!("{{\"functional_relationship\": {f}, \"object1\": {a}, \"object2\": {b}, \"spatial_relations\": {sp}}}"),
        })
}

/// A graph object; each field present or not, in a shuffled order, with
/// sometimes an unknown key or a repeated one.
fn graph() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(node(), 0..6),
        prop::collection::vec(edge(), 0..5),
        word(ACTION),
        prop::collection::vec(prop::bool::weighted(0.9), 9),
        0..6usize,
    )
        .prop_map(|(nodes, edges, action, keep, rot)| {
            let nodes_v = if keep[6] {
                format!("[{}]", nodes.join(", "))
            } else {
                ["null", "{}", "\"a, b\"", "[]"][rot % 4].to_string()
            };
            let edges_v = if keep[7] || rot > 2 {
                format!("[{}]", edges.join(", "))
            } else {
                ["null", "3", "[]"][rot % 3].to_string()
            };
            let mut fields = vec![];
            if keep[0] || rot == 0 {
                fields.push("\"task_instruction\": \"Power on the toaster.\"".to_string());
            }
            if keep[1] || rot == 1 {
                fields.push(format!("\"nodes\": {nodes_v}"));
            }
            if keep[2] || rot == 2 {
                fields.push(format!("\"edges\": {edges_v}"));
            }
            if keep[3] || rot == 3 {
                fields.push(format!("\"action_type\": {action}"));
            }
            if keep[4] || rot == 4 {
                fields.push("\"function_type\": \"power_supply\"".to_string());
            }
            if !keep[5] {
                fields.push("\"goal\": [{\"node\": \"toaster\", \"state\": {\"power\": \"on\"}}], \"x\": [[{\"deep\": 1e5}]]".to_string());
            }
            if !keep[8] {
                fields.push("\"action_type\": \"press\"".to_string());
            }
            let n = fields.len().max(1);
            fields.rotate_left(rot % n);
            format!("{{{}}}", fields.join(", "))
        })
}

/// A model output around a graph: reasoning, markers, fences, repairs,
/// truncation, trailing text.
fn output() -> impl Strategy<Value = String> {
    (
        graph(),
        0..18u8,
        any::<prop::sample::Index>(),
        "[a-z :*]{0,12}",
    )
        .prop_map(|(g, wrap, cut, noise)| match wrap {
            0 => g,
            1 => format!("Reasoning here.\n**Answer:** {g}"),
            2 => format!("answer: {{\"nodes\": [\"x\"]}} then\nANSWER : {g}\n{noise}"),
            3 => format!("Answer:\n```json\n{g}\n```"),
            4 => format!("Answer: {}", g.replace('"', "'")),
            5 => format!("Answer: {}", g.replacen(']', ",]", 1)),
            6 => {
                let full = format!("Answer: {g}");
                let at = cut.index(full.len() + 1);
                let at = (0..=at)
                    .rev()
                    .find(|&i| full.is_char_boundary(i))
                    .unwrap_or(0);
                full[..at].to_string()
            }
            7 => format!("Answer: {g} trailing {noise} {{\"nodes\": []}}"),
            8 => format!("{noise} Answer: [{g}]"),
            9 => format!("Answer: {g}").replacen("\"nodes\"", "\"no\\u0064es\"", 1),
            10 => format!("Answer: {}", g.replacen("toaster", "toa\nster", 1)),
            _ => format!("{noise}\nAnswer: {g}"),
        })
}

const GTS: &[&str] = &[
    r#"{"task_instruction": "Power on the toaster.", "action_type": "insert", "function_type": "power_supply",
        "nodes": [{"id": "electric_outlet", "label": "electric outlet"}, {"id": "toaster", "label": "toaster"}],
        "edges": [{"functional_relationship": "power_by", "object1": {"id": "electric_outlet", "label": "electric outlet"},
          "object2": {"id": "toaster", "label": "toaster"}, "spatial_relations": ["higher_than", "right_of", "in_front_of", "close"]}]}"#,
    r#"{"task_instruction": "t", "action_type": "press", "nodes": ["handle", "handle", "TV", "near-ish"],
        "edges": [{"functional_relationship": "zap it", "object1": "handle1", "object2": "tv", "spatial_relations": ["near ish", "above"]},
                  {"object1": "handle2", "object2": "TV", "spatial_relations": []}]}"#,
    r#"{"task_instruction": "t", "nodes": [], "edges": []}"#,
];

fn reduced_full(text: &str) -> (Option<ScoreGraph>, bool) {
    let p = parse_output(text);
    (
        p.graph.as_ref().map(ScoreGraph::from_graph),
        p.well_formed(),
    )
}

fn check(text: &str) -> Result<(), TestCaseError> {
    if let Some(fast) = reduce_output(text) {
        let (graph, well_formed) = reduced_full(text);
        prop_assert_eq!(
            Some(fast.graph.to_owned_graph()),
            graph,
            "graph of {:?}",
            text
        );
        prop_assert_eq!(fast.well_formed, well_formed, "format of {:?}", text);
    }
    let cfg = RewardConfig::default();
    for gt in GTS {
        let gt = ScoreGraph::from_graph(&parse_graph(gt).unwrap());
        let (a, b) = (
            score_text(text, &gt, 100.0, &cfg),
            score_text_full(text, &gt, 100.0, &cfg),
        );
        prop_assert_eq!(a, b, "scores of {:?}", text);
    }
    // The same text as a ground truth (bare graph JSON).
    if let Some(fast) = reduce_graph(text) {
        let full = parse_graph(text).map(|g| ScoreGraph::from_graph(&g));
        prop_assert_eq!(Ok(fast), full.map_err(|e| e.to_string()), "gt {:?}", text);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn fast_path_equals_full_path_on_generated_outputs(text in output()) {
        check(&text)?;
    }

    #[test]
    fn fast_path_equals_full_path_on_mangled_outputs(
        text in output(),
        edits in prop::collection::vec((any::<prop::sample::Index>(), prop::sample::select(&["", "\"", "{", "}", ",", "[", "]", ":", "\\", "null", "e", " "][..])), 1..4),
    ) {
        let mut t = text;
        for (at, piece) in edits {
            let i = at.index(t.len() + 1);
            let i = (0..=i).rev().find(|&i| t.is_char_boundary(i)).unwrap_or(0);
            // Replace the character at `i` (if any) by the piece.
            let next = t[i..].chars().next().map_or(0, char::len_utf8);
            t.replace_range(i..i + next, piece);
        }
        check(&t)?;
    }

    #[test]
    fn fast_path_equals_full_path_on_arbitrary_text(text in any::<String>()) {
        check(&text)?;
    }
}

#[test]
fn fast_path_takes_the_common_case() {
    let gt = GTS[0];
    let pred = format!("The outlet powers the toaster.\nAnswer: {gt}");
    let fast = reduce_output(&pred).expect("a strict answer takes the fast path");
    assert!(fast.well_formed);
    assert_eq!(fast.graph.to_owned_graph(), reduced_full(&pred).0.unwrap());
    assert!(reduce_graph(gt).is_some());
    // Fences, repairs and a string-valued ground truth go the full way.
    assert!(reduce_output(&format!("Answer: ```json\n{gt}\n```")).is_none());
    assert!(reduce_output(&format!("Answer: {}", gt.replace('"', "'"))).is_none());
    assert!(reduce_graph(&serde_json::to_string(gt).unwrap()).is_none());
}

#[test]
fn worked_example_is_the_same_on_both_paths() {
    let gt = ScoreGraph::from_graph(&parse_graph(GTS[0]).unwrap());
    let pred = r#"Answer: {"task_instruction": "Power on the toaster.", "nodes": ["electric outlet", "toaster", "kitchen counter"],
      "edges": [{"functional_relationship": "power_by", "object1": "electric outlet", "object2": "toaster",
      "spatial_relations": ["higher_than", "close"]}], "action_type": "press", "function_type": "power_supply"}"#;
    assert!(reduce_output(pred).is_some());
    let r = score_text(pred, &gt, 10.0, &RewardConfig::default());
    assert_eq!(
        r,
        score_text_full(pred, &gt, 10.0, &RewardConfig::default())
    );
    assert_eq!((r.action, r.edges), (0.0, 0.75));
    assert!((r.nodes - 2.0 / 3.0).abs() < 1e-12);
    assert!((r.overall - 0.5778).abs() < 1e-4);
}

#[test]
fn generated_outputs_reach_the_fast_path_often_in_every_way() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut fast, mut fast_ill_formed, mut full_graph_declined, n) = (0, 0, 0, 2000);
    for _ in 0..n {
        let text = output().new_tree(&mut runner).unwrap().current();
        match reduce_output(&text) {
            Some(f) => {
                fast += 1;
                if !f.well_formed {
                    fast_ill_formed += 1;
                }
            }
            None => {
                if reduced_full(&text).0.is_some() {
                    full_graph_declined += 1;
                }
            }
        }
    }
    eprintln!(
        "fast {fast} ill-formed {fast_ill_formed} declined-with-graph {full_graph_declined} of {n}"
    );
    // The generator exercises the fast path, with and without all keys, and
    // the declined cases that still hold a graph (the full path's repairs).
    assert!(fast > n / 5, "{fast}");
    assert!(fast_ill_formed > n / 50, "{fast_ill_formed}");
    assert!(full_graph_declined > n / 20, "{full_graph_declined}");
}
