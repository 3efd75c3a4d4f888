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

/// The examples whose derived goal differs from their explicit one, with the
/// reason (reviewed; see the issue 13 note).
const DERIVED_MISSES: &[(&str, &str)] = &[(
    "kitchen_t2_cover_pot_and_simmer",
    "the explicit goal leaves out the first clause, 'cover the pot': the derived goal also asks for (paired lid pot), which the instruction names",
)];

/// Issue 13: with the `goal` field removed, the goal derived from the
/// instruction equals the explicit one on at least 95% of the examples that
/// have one (20 of 21 when written); the misses are listed above.
#[test]
fn derived_goals_equal_the_explicit_ones_on_95_percent_of_the_examples() {
    let mut total = 0;
    let mut equal = 0;
    let mut misses = Vec::new();
    for f in example_files() {
        let g = load_graph(&f).unwrap();
        if g.goal.is_none() {
            continue;
        }
        total += 1;
        let name = f.file_stem().unwrap().to_string_lossy().to_string();
        let explicit = compile(&g).unwrap();
        let mut want: Vec<String> = explicit
            .trace
            .goal
            .facts
            .iter()
            .map(|f| f.fact.clone())
            .collect();
        want.sort();
        let mut d = g.clone();
        d.goal = None;
        let got = match compile(&d) {
            Ok(c) => {
                let mut v: Vec<String> =
                    c.trace.goal.facts.iter().map(|f| f.fact.clone()).collect();
                v.sort();
                Ok(v)
            }
            Err(e) => Err(e.to_string()),
        };
        if got.as_ref() == Ok(&want) {
            equal += 1;
        } else {
            misses.push(format!(
                "{name}: {:?}: derived {got:?}, explicit {want:?}",
                g.task_instruction
            ));
        }
    }
    let listed: Vec<&str> = DERIVED_MISSES.iter().map(|m| m.0).collect();
    let missed: Vec<&str> = misses
        .iter()
        .map(|m| m.split(':').next().unwrap_or(""))
        .collect();
    assert_eq!(missed, listed, "misses:\n{}", misses.join("\n"));
    assert!(total >= 20, "{total} examples with a goal");
    assert!(
        equal * 100 >= total * 95,
        "{equal} of {total} derived goals equal the explicit one:\n{}",
        misses.join("\n")
    );
}
