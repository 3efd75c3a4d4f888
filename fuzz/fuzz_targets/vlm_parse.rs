//! Fuzz target: model-output parsing, choice extraction and the reward never
//! panic on arbitrary bytes (read lossily as UTF-8).
//!
//!   RUSTC_BOOTSTRAP=1 cargo fuzz run vlm_parse -- -max_total_time=300

#![no_main]

use libfuzzer_sys::fuzz_target;
use momagraph_vlm::parse::{extract_choice, parse_output};
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, score_text};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let parsed = parse_output(&text);
    assert!(!parsed.well_formed() || parsed.graph.is_some());
    let _ = extract_choice(&text);
    if let Some(g) = &parsed.graph {
        // Score the output against its own graph: every term stays in range.
        let r = score_text(&text, &ScoreGraph::from_graph(g), 0.0, &RewardConfig::default());
        assert!((0.0..=1.0).contains(&r.overall), "{r:?}");
    }
});
