//! Benchmark: graph update + re-plan latency of the closed loop on the
//! household worlds (issue 14). Every world in `examples/worlds/` is run on
//! the simulator at fail rate 0 and at 0.1 (seeds 0..MG_SEEDS, default 10);
//! each re-plan's latency is the graph update that caused it plus preparing
//! (validate, compile, verify) and solving the updated belief graph. Prints
//! the count, median, 90th percentile and maximum (target: median < 5 ms in
//! release) and the slowest worlds.
//!
//! Run: `cargo bench --bench loop_replan`.

#![allow(clippy::expect_used, clippy::unwrap_used)] // a benchmark binary: a failure should stop it

use std::path::PathBuf;
use std::time::Duration;

use momagraph::graph::load_graph;
use momagraph::skills::{RunConfig, SimConfig, Simulator, World, run};

fn pct(v: &[Duration], q: f64) -> Duration {
    let i = ((v.len() as f64 - 1.0) * q).round() as usize;
    v[i.min(v.len() - 1)]
}

fn ms(d: Duration) -> String {
    format!("{:.3} ms", d.as_secs_f64() * 1e3)
}

fn main() {
    let seeds: u64 = std::env::var("MG_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/worlds");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let mut all = Vec::new();
    let mut per_world = Vec::new();
    for f in &files {
        let world = World::load(f).unwrap();
        let belief =
            load_graph(f.parent().unwrap().join(world.belief.as_deref().unwrap())).unwrap();
        let mut mine = Vec::new();
        for (rate, n) in [(0.0, seeds), (0.1, seeds)] {
            for seed in 0..n {
                let cfg = SimConfig {
                    seed,
                    fail_rate: rate,
                    ..SimConfig::default()
                };
                let mut sim = Simulator::new(world.clone(), cfg);
                let r = run(belief.clone(), "bench", &mut sim, &RunConfig::default()).unwrap();
                mine.extend(r.replan_latency);
            }
        }
        mine.sort();
        if !mine.is_empty() {
            per_world.push((
                pct(&mine, 0.5),
                f.file_stem().unwrap().to_string_lossy().into_owned(),
                mine.len(),
            ));
        }
        all.extend(mine);
    }
    all.sort();
    assert!(!all.is_empty(), "no re-plans");
    println!(
        "loop_replan: {} worlds, {} re-plans; update + re-plan latency median {}, p90 {}, max {}",
        files.len(),
        all.len(),
        ms(pct(&all, 0.5)),
        ms(pct(&all, 0.9)),
        ms(*all.last().unwrap())
    );
    per_world.sort();
    per_world.reverse();
    println!("slowest worlds (median):");
    for (m, name, n) in per_world.iter().take(5) {
        println!("  {name}: {} over {n} re-plans", ms(*m));
    }
}
