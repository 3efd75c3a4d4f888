//! Benchmark: the JSONL batch scorer on one core (target: at least 100,000
//! scores/s). Generates a deterministic batch of realistic lines (a few
//! hundred characters of reasoning, an `Answer:` graph of 3–6 nodes and 2–4
//! edges, a ground truth in annotation form), scores it through
//! [`score_jsonl_with`] into memory, and prints scores per second, once with
//! a new ground truth on every line and once with groups of 8 lines sharing
//! one (the rollouts of a prompt); then [`score_text`] alone (output parse
//! and reward) with the ground truth reduced up front. Each is measured by
//! the fast path and by the full path (the reference, `ScorePath::Full`,
//! [`score_text_full`]) in the same run, checked to give the same output,
//! and the ratio is printed.
//!
//! The rate that counts is the on-CPU one (this thread's CPU time, so other
//! load on the machine does not dilute it); pin the process to one core
//! with `taskset -c 0` for single-core numbers.
//!
//! Run: `cargo bench -p momagraph-vlm --bench reward_batch`
//! (`-- --lines N` to change the batch size, default 20,000).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Instant;

use momagraph_vlm::batch::{ScorePath, score_jsonl_with};
use momagraph_vlm::length::LengthMeasure;
use momagraph_vlm::reward::{RewardConfig, ScoreGraph, score_text, score_text_full};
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

/// Nanoseconds this thread has run on a CPU (Linux `schedstat`), so the
/// rate is per core even when other processes share the machine.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Runs `f` three times; the best wall time and the best CPU time in seconds.
fn best_of_three(mut f: impl FnMut()) -> (f64, Option<f64>) {
    let (mut wall, mut cpu) = (f64::MAX, None::<f64>);
    for _ in 0..3 {
        let (t, c) = (Instant::now(), cpu_ns());
        f();
        wall = wall.min(t.elapsed().as_secs_f64());
        if let (Some(c0), Some(c1)) = (c, cpu_ns()) {
            let secs = (c1 - c0) as f64 / 1e9;
            cpu = Some(cpu.map_or(secs, |b: f64| b.min(secs)));
        }
    }
    (wall, cpu)
}

/// The speed-up of `fast` over `full` (on-CPU when both have it, else wall).
fn ratio(fast: (f64, Option<f64>), full: (f64, Option<f64>)) -> f64 {
    match (fast.1, full.1) {
        (Some(a), Some(b)) => b / a,
        _ => full.0 / fast.0,
    }
}

fn report(what: &str, lines: usize, (wall, cpu): (f64, Option<f64>)) {
    let cpu = cpu.map_or(String::from("n/a"), |c| {
        format!(
            "{:.0} scores/s ({:.2} us/score)",
            lines as f64 / c,
            c * 1e6 / lines as f64
        )
    });
    println!(
        "  {what}: wall {:.0} scores/s ({:.2} us/score); on-CPU {cpu}",
        lines as f64 / wall,
        wall * 1e6 / lines as f64
    );
}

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

/// `lines` lines; every `group` consecutive lines share one ground truth
/// (the rollouts of one prompt in GRPO-style training).
fn batch(lines: usize, group: usize) -> String {
    let mut rng = Lcg(7);
    let reasoning = "The toaster must be powered, so its plug goes into the outlet \
        above the counter; the outlet is higher than and close to the toaster. "
        .repeat(3);
    let mut out = String::new();
    let mut gt = graph(&mut rng, true);
    for i in 0..lines {
        if i % group == 0 {
            gt = graph(&mut rng, true);
        }
        let pred = format!("{reasoning}\nAnswer: {}", graph(&mut rng, false));
        let line = json!({"id": i, "pred": pred, "gt": gt});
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
    let cfg = RewardConfig::default();
    let measure = LengthMeasure::CharsOver4;
    let mut input = String::new();
    for group in [1, 8] {
        input = batch(lines, group);
        println!(
            "batch: {lines} lines, {:.1} MB, mean line {} bytes, {group} line(s) per ground truth",
            input.len() as f64 / 1e6,
            input.len() / lines
        );
        let mut timings = Vec::new();
        let mut outputs = Vec::new();
        for path in [ScorePath::Fast, ScorePath::Full] {
            let mut sink = Vec::with_capacity(input.len() / 4);
            // Warm up.
            score_jsonl_with(input.as_bytes(), &mut sink, &measure, &cfg, path).unwrap();
            let timing = best_of_three(|| {
                sink.clear();
                let s =
                    score_jsonl_with(input.as_bytes(), &mut sink, &measure, &cfg, path).unwrap();
                assert_eq!(s.scored, lines);
            });
            report(
                &format!("score_jsonl, {path:?} path (line JSON + gt graph + pred parse + reward)"),
                lines,
                timing,
            );
            timings.push(timing);
            outputs.push(sink);
        }
        assert!(
            outputs[0] == outputs[1],
            "the two paths wrote different scores"
        );
        println!(
            "  fast / full: {:.2}x (same output)",
            ratio(timings[0], timings[1])
        );
    }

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
    let fast = best_of_three(|| {
        for (pred, gt) in &items {
            black_box(score_text(black_box(pred), gt, 100.0, &cfg));
        }
    });
    report("score_text, fast path (pred parse + reward)", lines, fast);
    let full = best_of_three(|| {
        for (pred, gt) in &items {
            black_box(score_text_full(black_box(pred), gt, 100.0, &cfg));
        }
    });
    report("score_text_full (pred parse + reward)", lines, full);
    println!("  fast / full: {:.2}x", ratio(fast, full));
}
