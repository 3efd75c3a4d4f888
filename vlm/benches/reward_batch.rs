//! Benchmark: the JSONL batch scorer on one core (target: at least 100,000
//! scores/s). Generates a deterministic batch of realistic lines (a few
//! hundred characters of reasoning, an `Answer:` graph of 3–6 nodes and 2–4
//! edges, a ground truth in annotation form), scores it through
//! [`score_jsonl`] into memory, and prints scores per second; then the same
//! for [`score_text`] alone with the ground truth reduced once.
//!
//! Run: `cargo bench -p momagraph-vlm --bench reward_batch`
//! (`-- --lines N` to change the batch size, default 20,000).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Instant;

use momagraph_vlm::batch::score_jsonl;
use momagraph_vlm::length::LengthMeasure;
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, score_text};
use serde_json::json;

const LABELS: [&str; 8] = [
    "electric outlet",
    "toaster",
    "kitchen counter",
    "remote control",
    "tv",
    "cabinet",
    "handle",
    "light switch",
];
const FUNCTIONAL: [&str; 4] = ["power_by", "control", "open_or_close", "activate"];
const SPATIAL: [&str; 6] = [
    "higher_than",
    "right_of",
    "in_front_of",
    "close",
    "left_of",
    "touching",
];

struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 33) % n as u64) as usize
    }
}

fn graph(rng: &mut Lcg, annotation: bool) -> serde_json::Value {
    let n = 3 + rng.below(4);
    let first = rng.below(LABELS.len());
    let labels: Vec<&str> = (0..n).map(|i| LABELS[(first + i) % LABELS.len()]).collect();
    let edges: Vec<_> = (0..2 + rng.below(3))
        .map(|_| {
            let a = labels[rng.below(n)];
            let b = labels[rng.below(n)];
            let sp: Vec<&str> = (0..1 + rng.below(4))
                .map(|_| SPATIAL[rng.below(6)])
                .collect();
            let f = FUNCTIONAL[rng.below(4)];
            if annotation {
                let id = |l: &str| l.replace(' ', "_");
                json!({"functional_relationship": f,
                       "object1": {"id": id(a), "label": a}, "object2": {"id": id(b), "label": b},
                       "spatial_relations": sp, "is_touching": false})
            } else {
                json!({"functional_relationship": f, "object1": a, "object2": b,
                       "spatial_relations": sp})
            }
        })
        .collect();
    let nodes: serde_json::Value = if annotation {
        labels
            .iter()
            .map(|l| json!({"id": l.replace(' ', "_"), "label": l}))
            .collect()
    } else {
        json!(labels)
    };
    json!({"task_instruction": "Power on the toaster.", "nodes": nodes, "edges": edges,
           "action_type": "insert", "function_type": "power_supply"})
}

fn batch(lines: usize) -> String {
    let mut rng = Lcg(7);
    let reasoning = "The toaster must be powered, so its plug goes into the outlet \
        above the counter; the outlet is higher than and close to the toaster. "
        .repeat(3);
    let mut out = String::new();
    for i in 0..lines {
        let pred = format!("{reasoning}\nAnswer: {}", graph(&mut rng, false));
        let line = json!({"id": i, "pred": pred, "gt": graph(&mut rng, true)});
        out.push_str(&line.to_string());
        out.push('\n');
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let lines = args
        .iter()
        .position(|a| a == "--lines")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000usize);
    let input = batch(lines);
    let cfg = RewardConfig::default();
    let measure = LengthMeasure::CharsOver4;
    println!(
        "batch: {lines} lines, {:.1} MB, mean line {} bytes",
        input.len() as f64 / 1e6,
        input.len() / lines
    );

    // Warm up, then the best of three rounds.
    let mut sink = Vec::with_capacity(input.len() / 4);
    score_jsonl(input.as_bytes(), &mut sink, &measure, &cfg).unwrap();
    let mut best = f64::MAX;
    for _ in 0..3 {
        sink.clear();
        let t = Instant::now();
        let s = score_jsonl(input.as_bytes(), &mut sink, &measure, &cfg).unwrap();
        best = best.min(t.elapsed().as_secs_f64());
        assert_eq!(s.scored, lines);
    }
    println!(
        "score_jsonl (line JSON + gt graph + pred parse + reward): {:.0} scores/s ({:.2} us/score)",
        lines as f64 / best,
        best * 1e6 / lines as f64
    );

    // The output parse and reward alone, ground truth reduced once per line up front.
    let items: Vec<(String, ScoreGraph)> = input
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let gt = momagraph_graph::json::from_value(v["gt"].clone()).unwrap();
            (
                v["pred"].as_str().unwrap().to_string(),
                ScoreGraph::from_graph(&gt),
            )
        })
        .collect();
    let mut best = f64::MAX;
    for _ in 0..3 {
        let t = Instant::now();
        for (pred, gt) in &items {
            black_box(score_text(black_box(pred), gt, 100.0, &cfg));
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "score_text (pred parse + reward): {:.0} scores/s ({:.2} us/score)",
        lines as f64 / best,
        best * 1e6 / lines as f64
    );
}
