//! The graph reward against hand-computed cases.
//!
//! Every expected number below was computed by hand from the definitions in
//! `src/reward.rs` (the paper's Eq. 2), with the default weights
//! w_a = 0.8, w_f = 0.2, w_l = 0.5 unless a case says otherwise:
//!
//! ```text
//! overall = 0.8·(R_action + R_edges + R_nodes)/3 + 0.2·R_format + 0.5·R_length
//! ```
//!
//! Lengths are given explicitly (in tokens) so the cases do not depend on the
//! length of their own text.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_graph::json::parse_graph;
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, Weights, score_text};

/// The worked example's ground truth, in annotation form.
const GT_TOASTER: &str = r#"{
  "task_instruction": "Power on the toaster.",
  "action_type": "insert", "function_type": "power_supply",
  "nodes": [{"id": "electric_outlet", "label": "electric outlet"}, {"id": "toaster", "label": "toaster"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "power_by",
             "object1": {"id": "electric_outlet", "label": "electric outlet"},
             "object2": {"id": "toaster", "label": "toaster"},
             "spatial_relations": ["higher_than", "right_of", "in_front_of", "close"],
             "is_touching": false}]
}"#;

/// A model-output answer with the given nodes, edges and action (function
/// type `power_supply`), after a line of reasoning.
fn answer(nodes: &str, edges: &str, action: &str) -> String {
    format!(
        "Reasoning.\nAnswer: {{\"task_instruction\": \"Power on the toaster.\", \"nodes\": [{nodes}], \
         \"edges\": [{edges}], \"action_type\": \"{action}\", \"function_type\": \"power_supply\"}}"
    )
}

/// The ground truth's edge written the model's way, with these spatial relations.
fn outlet_edge(functional: &str, spatial: &str) -> String {
    format!(
        "{{\"functional_relationship\": \"{functional}\", \"object1\": \"electric outlet\", \
         \"object2\": \"toaster\", \"spatial_relations\": [{spatial}]}}"
    )
}

const NODES2: &str = r#""electric outlet", "toaster""#;
const SPATIAL_GT: &str = r#""higher_than", "right_of", "in_front_of", "close""#;

struct Case {
    name: &'static str,
    pred: String,
    gt: String,
    len: f64,
    weights: Weights,
    /// action, nodes, edges, format, length, overall
    want: [f64; 6],
}

fn case(name: &'static str, pred: String, gt: &str, want: [f64; 6]) -> Case {
    Case {
        name,
        pred,
        gt: gt.to_string(),
        len: 100.0,
        weights: Weights::default(),
        want,
    }
}

/// A ground truth in model-output form.
fn gt_model(nodes: &str, edges: &str, action: &str) -> String {
    let a = answer(nodes, edges, action);
    a[a.find('{').unwrap()..].to_string()
}

fn cases() -> Vec<Case> {
    let perfect = answer(NODES2, &outlet_edge("power_by", SPATIAL_GT), "insert");
    let mut v = vec![
        // 1. The issue's worked example. Action press ≠ insert: 0. Nodes
        // {outlet, toaster, counter} vs {outlet, toaster}: 2/3. Edge ends match;
        // functional equal: 0.5; spatial {higher, close} vs {higher, right,
        // front, close}: 2/4, ·0.5 = 0.25; R_edges = 0.75.
        // overall = 0.8·(0 + 0.75 + 0.6667)/3 + 0.2 = 0.8·0.47222 + 0.2 = 0.57778.
        case(
            "worked example",
            answer(
                r#""electric outlet", "toaster", "kitchen counter""#,
                &outlet_edge("power_by", r#""higher_than", "close""#),
                "press",
            ),
            GT_TOASTER,
            [0.0, 2.0 / 3.0, 0.75, 1.0, 0.0, 0.577778],
        ),
        // 2. The ground truth itself: every term 1 → 0.8·1 + 0.2 = 1.
        case(
            "identical",
            perfect.clone(),
            GT_TOASTER,
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
        // 3. Labels differ only in case, `_` and blanks: normalized equal → 1.
        case(
            "label normalization",
            answer(
                r#""Electric_Outlet", "  TOASTER ""#,
                r#"{"functional_relationship": "power_by", "object1": "Electric_Outlet", "object2": "  TOASTER ", "spatial_relations": ["higher_than", "right_of", "in_front_of", "close"]}"#,
                "insert",
            ),
            GT_TOASTER,
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
        // 4. The edge reversed (toaster → outlet): ends do not match → S = 0,
        // R_edges = 0. overall = 0.8·(1 + 0 + 1)/3 + 0.2 = 0.53333 + 0.2 = 0.73333.
        case(
            "reversed edge",
            answer(
                NODES2,
                r#"{"functional_relationship": "power_by", "object1": "toaster", "object2": "electric outlet", "spatial_relations": ["higher_than", "right_of", "in_front_of", "close"]}"#,
                "insert",
            ),
            GT_TOASTER,
            [1.0, 1.0, 0.0, 1.0, 0.0, 0.733333],
        ),
        // 5. Functional control ≠ power_by, spatial identical: S = 0 + 0.5·1 = 0.5.
        // overall = 0.8·(1 + 0.5 + 1)/3 + 0.2 = 0.66667 + 0.2 = 0.86667.
        case(
            "functional differs",
            answer(NODES2, &outlet_edge("control", SPATIAL_GT), "insert"),
            GT_TOASTER,
            [1.0, 1.0, 0.5, 1.0, 0.0, 0.866667],
        ),
        // 6. Synonyms: providepower = power_by, "higher than" = higher_than,
        // "in front of" = in_front_of, "right" = right_of: identical → 1.
        case(
            "vocabulary synonyms",
            answer(
                NODES2,
                &outlet_edge(
                    "providepower",
                    r#""higher than", "right", "in front of", "close""#,
                ),
                "INSERT",
            ),
            GT_TOASTER,
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
        // 7. Both edges without spatial relations, functional equal:
        // S = 0.5 + 0.5·1 (two empty sets count 1) = 1 → everything 1.
        case(
            "both spatial sets empty",
            answer(NODES2, &outlet_edge("power_by", ""), "insert"),
            &gt_model(NODES2, &outlet_edge("power_by", ""), "insert"),
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
        // 8. Ground truth {close}, prediction {}: Jaccard 0/1 = 0; S = 0.5.
        // overall = 0.8·(1 + 0.5 + 1)/3 + 0.2 = 0.86667.
        case(
            "one spatial set empty",
            answer(NODES2, &outlet_edge("power_by", ""), "insert"),
            &gt_model(NODES2, &outlet_edge("power_by", r#""close""#), "insert"),
            [1.0, 1.0, 0.5, 1.0, 0.0, 0.866667],
        ),
        // 9. Two ground-truth edges, the prediction has only the first, and
        // the wrong action. R_edges = (1 + 0)/2 = 0.5; R_nodes 1; R_action 0.
        // overall = 0.8·(0 + 0.5 + 1)/3 + 0.2 = 0.4 + 0.2 = 0.6.
        case(
            "half the edges",
            answer(NODES2, &outlet_edge("power_by", r#""close""#), "press"),
            &gt_model(
                NODES2,
                &format!(
                    "{}, {}",
                    outlet_edge("power_by", r#""close""#),
                    r#"{"functional_relationship": "control", "object1": "toaster", "object2": "electric outlet", "spatial_relations": ["close"]}"#
                ),
                "insert",
            ),
            [0.0, 1.0, 0.5, 1.0, 0.0, 0.6],
        ),
        // 10. Best match among predicted edges: ground truth power_by {higher,
        // close}; predicted control {higher, close} → 0 + 0.5·1 = 0.5 and
        // power_by {close} → 0.5 + 0.5·(1/2) = 0.75. Best 0.75.
        // overall = 0.8·(1 + 0.75 + 1)/3 + 0.2 = 0.73333 + 0.2 = 0.93333.
        case(
            "best predicted edge counts",
            answer(
                NODES2,
                &format!(
                    "{}, {}",
                    outlet_edge("control", r#""higher_than", "close""#),
                    outlet_edge("power_by", r#""close""#)
                ),
                "insert",
            ),
            &gt_model(
                NODES2,
                &outlet_edge("power_by", r#""higher_than", "close""#),
                "insert",
            ),
            [1.0, 1.0, 0.75, 1.0, 0.0, 0.933333],
        ),
        // 11. Neither graph has edges: R_edges = 1. Nodes {outlet, toaster} vs
        // {toaster}: 1/2. Action wrong: 0.
        // overall = 0.8·(0 + 1 + 0.5)/3 + 0.2 = 0.4 + 0.2 = 0.6.
        case(
            "no edges on either side",
            answer(NODES2, "", "press"),
            &gt_model(r#""toaster""#, "", "insert"),
            [0.0, 0.5, 1.0, 1.0, 0.0, 0.6],
        ),
        // 12. Only the ground truth has edges: R_edges = 0.
        // overall = 0.8·(1 + 0 + 1)/3 + 0.2 = 0.73333.
        case(
            "prediction has no edges",
            answer(NODES2, "", "insert"),
            GT_TOASTER,
            [1.0, 1.0, 0.0, 1.0, 0.0, 0.733333],
        ),
        // 13. Only the prediction has edges: R_edges = 0 as well.
        case(
            "ground truth has no edges",
            answer(NODES2, &outlet_edge("power_by", ""), "insert"),
            &gt_model(NODES2, "", "insert"),
            [1.0, 1.0, 0.0, 1.0, 0.0, 0.733333],
        ),
        // 14. No graph at all: every term 0, overall 0.
        case(
            "unparseable",
            "I am not sure what the picture shows.".to_string(),
            GT_TOASTER,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        // 15. Truncated inside the edge: the unfinished edge is dropped, the
        // nodes survive (1), no edges (0), no action (0), format 0.
        // overall = 0.8·(0 + 0 + 1)/3 + 0 = 0.26667.
        case(
            "truncated",
            format!(
                "Answer: {{\"task_instruction\": \"Power on the toaster.\", \"nodes\": [{NODES2}], \
                 \"edges\": [{{\"functional_relationship\": \"power_by\", \"object1\": \"electric outlet\", \"obj"
            ),
            GT_TOASTER,
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.266667],
        ),
        // 16. A required key (function_type) missing, otherwise perfect:
        // format 0 → overall = 0.8·1 + 0 = 0.8.
        case(
            "missing key",
            perfect.replace(", \"function_type\": \"power_supply\"", ""),
            GT_TOASTER,
            [1.0, 1.0, 1.0, 0.0, 0.0, 0.8],
        ),
        // 19. Duplicate labels: nodes handle, handle, cabinet (ids handle1,
        // handle2); the label set is {handle, cabinet} = the ground truth's → 1;
        // the edge handle1 → cabinet has ends labelled handle → cabinet → 1.
        case(
            "duplicate labels",
            "Answer: {\"task_instruction\": \"Open the cabinet.\", \"nodes\": [\"handle\", \"handle\", \"cabinet\"], \
                 \"edges\": [{\"functional_relationship\": \"open_or_close\", \"object1\": \"handle1\", \"object2\": \"cabinet\", \
                 \"spatial_relations\": [\"touching\"]}], \"action_type\": \"pull\", \"function_type\": \"open_close_control\"}"
            .to_string(),
            r#"{"task_instruction": "Open the cabinet.", "action_type": "pull", "function_type": "open_close_control",
                "nodes": [{"id": "h", "label": "handle"}, {"id": "c", "label": "cabinet"}],
                "edges": [{"functional_relationship": "open_or_close", "object1": {"id": "h", "label": "handle"},
                           "object2": {"id": "c", "label": "cabinet"}, "spatial_relations": ["touching"]}]}"#,
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
        // 20. A spatial word outside the vocabulary ("next to") on both sides,
        // plus close only in the ground truth: {close, next to} vs {next to}:
        // 1/2; S = 0.5 + 0.25 = 0.75. overall = 0.8·(2.75/3) + 0.2 = 0.93333.
        case(
            "unknown spatial words compare by spelling",
            answer(NODES2, &outlet_edge("power_by", r#""Next_To""#), "insert"),
            &gt_model(
                NODES2,
                &outlet_edge("power_by", r#""close", "next to""#),
                "insert",
            ),
            [1.0, 1.0, 0.75, 1.0, 0.0, 0.933333],
        ),
        // 21. An action outside the vocabulary, spelled alike after
        // normalization ("Wiggle" / "wiggle"): R_action 1 → overall 1.
        case(
            "unknown action compares by spelling",
            answer(NODES2, &outlet_edge("power_by", SPATIAL_GT), "Wiggle"),
            &gt_model(NODES2, &outlet_edge("power_by", SPATIAL_GT), "wiggle"),
            [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
        ),
    ];
    // 17. Soft overlong penalty inside the buffer: length 1792, free length
    // 2048 − 512 = 1536: (1536 − 1792)/512 = −0.5 → overall 1 − 0.25 = 0.75.
    let mut c = case(
        "length in the buffer",
        perfect.clone(),
        GT_TOASTER,
        [1.0, 1.0, 1.0, 1.0, -0.5, 0.75],
    );
    c.len = 1792.0;
    v.push(c);
    // 18. Over the maximum (3000 > 2048): −1 → overall 1 − 0.5 = 0.5.
    let mut c = case(
        "over the maximum length",
        perfect.clone(),
        GT_TOASTER,
        [1.0, 1.0, 1.0, 1.0, -1.0, 0.5],
    );
    c.len = 3000.0;
    v.push(c);
    // 18b. Exactly at the free length 1536: no penalty → 1.
    let mut c = case(
        "at the free length",
        perfect.clone(),
        GT_TOASTER,
        [1.0, 1.0, 1.0, 1.0, 0.0, 1.0],
    );
    c.len = 1536.0;
    v.push(c);
    // 22. The worked example with w = (1, 0, 0): the plain accuracy mean
    // (0 + 0.75 + 0.66667)/3 = 0.47222.
    let mut c = case(
        "custom weights",
        answer(
            r#""electric outlet", "toaster", "kitchen counter""#,
            &outlet_edge("power_by", r#""higher_than", "close""#),
            "press",
        ),
        GT_TOASTER,
        [0.0, 2.0 / 3.0, 0.75, 1.0, 0.0, 0.472222],
    );
    c.weights = Weights {
        accuracy: 1.0,
        format: 0.0,
        length: 0.0,
    };
    v.push(c);
    v
}

#[test]
fn hand_computed_cases() {
    let cases = cases();
    assert!(cases.len() >= 20);
    let mut failures = Vec::new();
    for c in &cases {
        let gt = ScoreGraph::from_graph(
            &parse_graph(&c.gt).unwrap_or_else(|e| panic!("{}: {e}", c.name)),
        );
        let cfg = RewardConfig {
            weights: c.weights,
            ..RewardConfig::default()
        };
        let r = score_text(&c.pred, &gt, c.len, &cfg);
        let got = [r.action, r.nodes, r.edges, r.format, r.length, r.overall];
        if got.iter().zip(c.want).any(|(g, w)| (g - w).abs() > 1e-5) {
            failures.push(format!("{}: got {got:?}, want {:?}", c.name, c.want));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The JSONL batch path (what `momagraph score --batch` and RL loops use)
/// gives the same numbers as the table, line for line.
#[test]
fn the_batch_scorer_reproduces_the_table() {
    let cases: Vec<Case> = cases()
        .into_iter()
        .filter(|c| c.weights == Weights::default())
        .collect();
    let mut input = String::new();
    for c in &cases {
        let gt: serde_json::Value = serde_json::from_str(&c.gt).unwrap();
        input.push_str(
            &serde_json::json!({"id": c.name, "pred": c.pred, "gt": gt, "length": c.len})
                .to_string(),
        );
        input.push('\n');
    }
    let mut out = Vec::new();
    let summary = momagraph_vlm::batch::score_jsonl(
        input.as_bytes(),
        &mut out,
        &momagraph_vlm::LengthMeasure::CharsOver4,
        &RewardConfig::default(),
    )
    .unwrap();
    assert_eq!(summary.scored, cases.len());
    let text = String::from_utf8(out).unwrap();
    for (c, line) in cases.iter().zip(text.lines()) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["id"], c.name);
        let got: Vec<f64> = ["action", "nodes", "edges", "format", "length", "overall"]
            .iter()
            .map(|k| v[k].as_f64().unwrap())
            .collect();
        for (g, w) in got.iter().zip(c.want) {
            assert!(
                (g - w).abs() < 1e-5,
                "{}: got {got:?}, want {:?}",
                c.name,
                c.want
            );
        }
    }
}

#[test]
fn the_reward_is_symmetric_in_nodes_but_not_in_edges() {
    let a = parse_graph(&gt_model(NODES2, &outlet_edge("power_by", ""), "insert")).unwrap();
    let b = parse_graph(&gt_model(r#""toaster""#, "", "insert")).unwrap();
    let (a, b) = (ScoreGraph::from_graph(&a), ScoreGraph::from_graph(&b));
    use momagraph_vlm::reward::{edges_reward, nodes_reward};
    assert_eq!(nodes_reward(&a, &b), nodes_reward(&b, &a));
    assert_eq!(edges_reward(&a, &b), 0.0);
    assert_eq!(edges_reward(&b, &a), 0.0);
}
