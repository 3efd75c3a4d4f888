//! Parsing never panics on arbitrary text, and its results stay consistent.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_graph::json::parse_graph;
use momagraph_vlm::parse::{extract_choice, parse_output};
use momagraph_vlm::repair::repair_json;
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, score_text};
use proptest::prelude::*;

const GT: &str = r#"{"task_instruction": "t", "action_type": "press", "function_type": "device_control",
  "nodes": ["switch", "lamp"], "edges": [{"functional_relationship": "control", "object1": "switch",
  "object2": "lamp", "spatial_relations": ["close"]}]}"#;

/// Fragments a model's JSON is made of, so that generated text is often
/// nearly JSON (random characters alone seldom reach the repair paths).
fn jsonish() -> impl Strategy<Value = String> {
    let piece = prop_oneof![
        Just("{".to_string()),
        Just("}".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just(",".to_string()),
        Just(":".to_string()),
        Just("\"".to_string()),
        Just("'".to_string()),
        Just("\u{201C}".to_string()),
        Just("\u{2019}".to_string()),
        Just("\\".to_string()),
        Just("Answer:".to_string()),
        Just("```json\n".to_string()),
        Just("\"nodes\"".to_string()),
        Just("\"edges\"".to_string()),
        Just("\"object1\"".to_string()),
        Just("True".to_string()),
        Just("-1.5e3".to_string()),
        "[a-z ]{0,6}",
        any::<char>().prop_map(|c| c.to_string()),
    ];
    prop::collection::vec(piece, 0..40).prop_map(|v| v.concat())
}

fn gt() -> ScoreGraph {
    ScoreGraph::from_graph(&parse_graph(GT).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_text_never_panics(s in any::<String>()) {
        let p = parse_output(&s);
        prop_assert!(!p.well_formed() || p.graph.is_some());
        let _ = extract_choice(&s);
        let r = score_text(&s, &gt(), 10.0, &RewardConfig::default());
        prop_assert!((0.0..=1.0).contains(&r.overall));
    }

    #[test]
    fn nearly_json_never_panics(s in jsonish()) {
        let p = parse_output(&s);
        prop_assert!(!p.well_formed() || p.graph.is_some());
        if let Some(r) = repair_json(&s) {
            // Repairs are reported once each.
            let mut seen = r.repairs.clone();
            seen.sort();
            seen.dedup();
            prop_assert_eq!(seen.len(), r.repairs.len());
        }
        let r = score_text(&s, &gt(), 10.0, &RewardConfig::default());
        for term in [r.action, r.nodes, r.edges, r.format] {
            prop_assert!((0.0..=1.0).contains(&term));
        }
    }

    #[test]
    fn every_prefix_of_an_answer_parses_or_reports(cut in 0usize..400) {
        let full = format!("Let me think.\nAnswer: {GT}");
        let cut = cut.min(full.len());
        let prefix: String = full.char_indices().take_while(|(i, _)| *i < cut).map(|(_, c)| c).collect();
        let p = parse_output(&prefix);
        // A proper prefix that stops inside the JSON is never well formed.
        if prefix.len() < full.len() && prefix.contains('{') {
            prop_assert!(!p.well_formed(), "{prefix}");
        }
    }
}

#[test]
fn the_full_answer_is_well_formed() {
    assert!(parse_output(&format!("Answer: {GT}")).well_formed());
}
