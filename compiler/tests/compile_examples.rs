//! Every graph in `examples/graphs/` compiles and verifies (round trip,
//! traceability, relaxed reachability of the goal).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use momagraph_compiler::compile::compile;
use momagraph_graph::json::load_graph;

fn example_files() -> Vec<PathBuf> {
    let dir = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("../examples/graphs");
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
        let f = std::path::PathBuf::from(
            std::env::var_os("CARGO_MANIFEST_DIR")
                .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
        )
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
