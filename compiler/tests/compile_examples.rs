//! Every graph in `examples/graphs/` compiles and verifies (round trip,
//! traceability, relaxed reachability of the goal).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use momagraph_compiler::compile::compile;
use momagraph_graph::json::load_graph;

fn example_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/graphs");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples/graphs")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_example_graph_compiles_and_verifies() {
    let files = example_files();
    assert!(
        files.len() >= 40,
        "expected 40+ example graphs, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let g = load_graph(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        match compile(&g) {
            Ok(c) => {
                let r = c.report.as_ref().expect("verified");
                assert!(r.ground_actions > 0, "{}", f.display());
                if std::env::var_os("MG_DUMP").is_some() {
                    let name = f.file_stem().unwrap().to_string_lossy().to_string();
                    let dir = std::path::Path::new("/tmp/mgc").join(&name);
                    c.write_to(&dir).unwrap();
                    eprintln!("== {name}\n{}", c.summary());
                }
            }
            Err(e) => failures.push(format!("{}: {e}", f.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{} graphs fail:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

mod compile_common;

/// Representative graphs whose compiled PDDL is snapshot-tested (reviewed
/// by reading: the snapshots under `tests/snapshots/compile_examples__*`).
const SNAPSHOTS: &[&str] = &[
    "kitchen_t1_open_fridge_handle",
    "living_room_t1_turn_on_tv_remote",
    "kitchen_t2_power_on_toaster",
    "model_output_kitchen_t1_power_on_toaster",
    "living_room_t3_watch_tv_power_strip",
    "bathroom_t2_fill_bathtub",
    "kitchen_t4_light_burner_three_knobs",
    "kitchen_t1_put_lid_on_pot",
    "living_room_t1_adjust_thermostat",
    "model_output_bathroom_t1_flush_toilet",
    "bedroom_t2_reading_light",
    "kitchen_t3_boil_clean_water",
    "living_room_t2_air_out_room",
];

#[test]
fn compiled_pddl_of_representative_graphs_matches_the_reviewed_snapshots() {
    for name in SNAPSHOTS {
        let f = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../examples/graphs")
            .join(format!("{name}.json"));
        let c = compile(&load_graph(&f).unwrap()).unwrap();
        let text = format!(
            "{}\n{}\n; goal ({}): {}\n",
            c.domain_text(),
            c.problem_text(),
            c.trace.goal.source,
            c.trace.goal.derivation
        );
        insta::assert_snapshot!(*name, text);
    }
}

/// The peer venv, or `None` (with a skip line) when it is missing and not
/// required.
fn venv() -> Option<PathBuf> {
    let v = std::env::var_os("MOMAGRAPH_VENV")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache/momagraph-venv"))
        })?;
    let fd = v.join("lib/python3.11/site-packages/up_fast_downward/downward/fast-downward.py");
    if fd.exists() && v.join("bin/python").exists() {
        return Some(v);
    }
    if std::env::var("MOMAGRAPH_REQUIRE_PEERS").is_ok_and(|x| x == "1") {
        panic!(
            "MOMAGRAPH_REQUIRE_PEERS=1 but Fast Downward is missing under {}",
            v.display()
        );
    }
    eprintln!(
        "skipped: Fast Downward not found under {} (run scripts/peers.sh)",
        v.display()
    );
    None
}

/// Solves a task with Fast Downward's optimal `astar(lmcut())`; returns the
/// plan's steps and cost.
fn fast_downward(
    venv: &std::path::Path,
    dir: &std::path::Path,
) -> (Vec<(String, Vec<String>)>, f64) {
    let fd = venv.join("lib/python3.11/site-packages/up_fast_downward/downward/fast-downward.py");
    let out = std::process::Command::new(venv.join("bin/python"))
        .arg(fd)
        .arg("--plan-file")
        .arg(dir.join("plan"))
        .arg(dir.join("domain.pddl"))
        .arg(dir.join("problem.pddl"))
        .arg("--search")
        .arg("astar(lmcut())")
        .current_dir(dir)
        .output()
        .expect("run fast downward");
    assert!(
        out.status.success(),
        "{}: fast downward failed:\n{}\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("plan")).expect("plan file");
    let mut steps = Vec::new();
    let mut cost = None;
    for line in text.lines() {
        if let Some(c) = line.strip_prefix("; cost = ") {
            cost = c
                .split_whitespace()
                .next()
                .and_then(|x| x.parse::<f64>().ok());
        } else if let Some(s) = line.strip_prefix('(') {
            let mut w = s
                .trim_end_matches(')')
                .split_whitespace()
                .map(str::to_string);
            let a = w.next().unwrap();
            steps.push((a, w.collect()));
        }
    }
    (steps, cost.expect("cost line"))
}

#[test]
fn fast_downward_solves_every_example_with_our_optimal_cost() {
    let Some(venv) = venv() else { return };
    let files = example_files();
    let base = std::env::temp_dir().join(format!("momagraph-compile-fd-{}", std::process::id()));
    let work: Vec<(PathBuf, PathBuf)> = files
        .iter()
        .map(|f| (f.clone(), base.join(f.file_stem().unwrap())))
        .collect();
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some((f, dir)) = work.get(i) else { break };
                    let c = compile(&load_graph(f).unwrap()).unwrap();
                    c.write_to(dir).unwrap();
                    let ours = compile_common::optimal_plan(&c).expect("our search solves it");
                    let (fd_steps, fd_cost) = fast_downward(&venv, dir);
                    // FD's plan means the same on our side: the independent
                    // replay accepts it, with the cost FD reports.
                    let replayed = compile_common::replay(&c.domain, &c.problem, &fd_steps);
                    let name = f.file_stem().unwrap().to_string_lossy().to_string();
                    match replayed {
                        Ok(cost) if cost == fd_cost && cost == ours.cost => {}
                        other => failures.lock().unwrap().push(format!(
                            "{name}: ours {} vs fast downward {fd_cost} (replay: {other:?})",
                            ours.cost
                        )),
                    }
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&base);
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
