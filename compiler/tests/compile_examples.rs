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
