//! Data-driven tests: the invalid-graph corpus with its expected diagnostics,
//! and every example graph of the project.

use std::path::{Path, PathBuf};

use momagraph_graph::geometry::{GeometryConfig, check_geometry};
use momagraph_graph::json::{load_graph, parse_graph, to_canonical_json};
use momagraph_graph::validate::{Diagnostic, Severity, has_errors, validate};
use serde_json::Value;

fn root() -> PathBuf {
    std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("..")
}

fn diagnostics_of(path: &Path, geometry: bool) -> Vec<Diagnostic> {
    match load_graph(path) {
        Ok(g) => {
            let mut d = validate(&g);
            if geometry {
                d.extend(check_geometry(&g, &GeometryConfig::default()));
            }
            d
        }
        Err(e) => e.diagnostics(),
    }
}

#[test]
fn invalid_corpus_yields_expected_diagnostics() {
    let dir = root().join("tests/data/graphs/invalid");
    let expected: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json") && n != "expected.json")
        .collect();
    files.sort();
    assert!(
        files.len() >= 20,
        "the corpus has only {} files",
        files.len()
    );
    let mut failures = Vec::new();
    for file in &files {
        let entries: Vec<&Value> = expected
            .iter()
            .filter(|e| e["file"] == file.as_str())
            .collect();
        if entries.is_empty() {
            failures.push(format!("{file}: no expected diagnostic in expected.json"));
            continue;
        }
        for e in &entries {
            let geometry = e["geometry"].as_bool().unwrap_or(false);
            let diags = diagnostics_of(&dir.join(file), geometry);
            let (path, code, msg) = (
                e["path"].as_str().unwrap(),
                e["code"].as_str().unwrap(),
                e["message"].as_str().unwrap(),
            );
            let severity = if e["severity"] == "warning" {
                Severity::Warning
            } else {
                Severity::Error
            };
            let found = diags.iter().any(|d| {
                d.path == path
                    && d.code == code
                    && d.severity == severity
                    && d.message.contains(msg)
            });
            if !found {
                failures.push(format!(
                    "{file}: expected {severity} {code} at '{path}' containing {msg:?}; got:\n    {}",
                    diags.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n    ")
                ));
            }
            if severity == Severity::Error && !has_errors(&diags) {
                failures.push(format!("{file}: expected the graph to be invalid"));
            }
        }
    }
    for e in &expected {
        let f = e["file"].as_str().unwrap();
        if !files.iter().any(|x| x == f) {
            failures.push(format!(
                "expected.json names {f}, which is not in the corpus"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn many_problems_are_all_reported() {
    // One graph with five independent problems: validation reports each.
    let g = parse_graph(
        r#"{"task_instruction": "", "nodes": [{"id": "a", "label": "a"}, {"id": "a", "label": "b"}],
            "edges": [{"functional_relationship": "contrl", "object1": "a", "object2": "zz"},
                      {"object1": "a", "object2": "a", "spatial_relations": ["left", "right"]}]}"#,
    )
    .unwrap();
    let d = validate(&g);
    let codes: Vec<&str> = d.iter().map(|d| d.code).collect();
    for c in [
        "empty-instruction",
        "duplicate-id",
        "unknown-vocabulary",
        "unknown-node",
        "self-loop",
        "contradictory-spatial",
    ] {
        assert!(codes.contains(&c), "{c} missing from {codes:?}");
    }
}

/// The example graphs: exactly the files `examples/graphs/README.md` lists
/// (as `` `name.json` ``), so an emptied or moved folder, or a file added
/// without a description, fails instead of passing on fewer files.
fn example_files() -> Vec<PathBuf> {
    let dir = root().join("examples/graphs");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    let readme = std::fs::read_to_string(dir.join("README.md"))
        .unwrap_or_else(|e| panic!("{}/README.md: {e}", dir.display()));
    let mut listed: Vec<String> = readme
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|w| w.ends_with(".json") && !w.contains(['/', ' ', '<']))
        .map(str::to_string)
        .collect();
    listed.sort();
    listed.dedup();
    let present: Vec<String> = files
        .iter()
        .filter_map(|f| f.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        present, listed,
        "examples/graphs differs from the files its README lists"
    );
    assert!(files.len() >= 60, "only {} example graphs", files.len());
    files
}

#[test]
fn every_example_graph_validates() {
    let files = example_files();
    let mut failures = Vec::new();
    for f in &files {
        let d = diagnostics_of(f, true);
        if has_errors(&d) {
            failures.push(format!(
                "{}:\n    {}",
                f.display(),
                d.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("\n    ")
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_example_round_trips_through_the_canonical_form() {
    for f in example_files() {
        let g = load_graph(&f).unwrap();
        let text = to_canonical_json(&g);
        let again = parse_graph(&text).unwrap();
        assert_eq!(again, g, "{}", f.display());
        assert_eq!(
            to_canonical_json(&again),
            text,
            "{}: fmt is not idempotent",
            f.display()
        );
    }
}

#[test]
fn readme_examples_are_valid() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = &readme[readme
        .find("## Scene graph format")
        .expect("README section")..];
    let blocks: Vec<&str> = section
        .split("```json\n")
        .skip(1)
        .filter_map(|b| b.split("```").next())
        .collect();
    assert_eq!(blocks.len(), 2, "both forms are shown");
    for b in blocks {
        let g = parse_graph(b).unwrap();
        let mut d = validate(&g);
        d.extend(check_geometry(&g, &GeometryConfig::default()));
        assert!(d.is_empty(), "{d:?}");
    }
}
