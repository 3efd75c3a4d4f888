//! Every benchmark file parses, passes the static checks with its domain and
//! round-trips through the printer (`parse(print(x)) == x`).
//!
//! Reads `../shared/benchmarks` (relative to the workspace root) when present,
//! pairing problems with domains by the manifests; otherwise falls back to the
//! stand-alone copies in `tests/data/pddl/ok/` (same manifest format).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a test failure

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use momagraph_pddl::{
    Domain, check_domain, check_problem, has_errors, parse_domain, parse_problem,
};

/// (problem path, domain path) pairs from a `manifest.csv` (paths relative to it).
fn manifest(path: &Path) -> Vec<(PathBuf, PathBuf)> {
    let dir = path.parent().unwrap();
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    for line in text.lines().skip(1) {
        let cols: Vec<&str> = line.split(',').collect();
        assert!(
            cols.len() >= 3,
            "bad manifest line {line:?} in {}",
            path.display()
        );
        out.push((dir.join(cols[1]), dir.join(cols[2])));
    }
    out
}

/// The pairs, and how many there must be at least (a guard against an empty sweep).
fn benchmark_pairs() -> (Vec<(PathBuf, PathBuf)>, usize) {
    let root = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    );
    let shared = root.join("../../shared/benchmarks");
    let shared = if shared.is_dir() {
        shared
    } else {
        root.join("../shared/benchmarks")
    };
    if shared.is_dir() {
        let mut pairs = manifest(&shared.join("taskography/manifest.csv"));
        pairs.extend(manifest(&shared.join("ipc/manifest.csv")));
        (pairs, 500)
    } else {
        eprintln!("note: ../shared/benchmarks not found, using tests/data/pddl/ok");
        (manifest(&root.join("tests/data/pddl/ok/manifest.csv")), 7)
    }
}

fn errors_of(diags: &[momagraph_pddl::Diagnostic]) -> String {
    diags
        .iter()
        .filter(|d| d.is_error())
        .map(|d| d.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn all_benchmarks_parse_check_and_round_trip() {
    let (pairs, at_least) = benchmark_pairs();
    assert!(
        pairs.len() >= at_least,
        "too few benchmark files: {}",
        pairs.len()
    );
    let mut domains: BTreeMap<PathBuf, Domain> = BTreeMap::new();
    let mut failures = Vec::new();
    for (problem_path, domain_path) in &pairs {
        if !domains.contains_key(domain_path) {
            let src = std::fs::read_to_string(domain_path).unwrap();
            let d = match parse_domain(&src) {
                Ok(d) => d,
                Err(e) => panic!("{}", e.render(&src, &domain_path.display().to_string())),
            };
            let diags = check_domain(&d);
            if has_errors(&diags) {
                failures.push(format!("{}:\n{}", domain_path.display(), errors_of(&diags)));
            }
            let printed = d.to_string();
            match parse_domain(&printed) {
                Ok(again) => assert!(again == d, "{} does not round-trip", domain_path.display()),
                Err(e) => panic!("{}", e.render(&printed, "printed domain")),
            }
            domains.insert(domain_path.clone(), d);
        }
        let d = &domains[domain_path];
        let src = std::fs::read_to_string(problem_path).unwrap();
        let p = match parse_problem(&src) {
            Ok(p) => p,
            Err(e) => panic!("{}", e.render(&src, &problem_path.display().to_string())),
        };
        let diags = check_problem(&p, d);
        if has_errors(&diags) {
            failures.push(format!(
                "{}:\n{}",
                problem_path.display(),
                errors_of(&diags)
            ));
        }
        let printed = p.to_string();
        match parse_problem(&printed) {
            Ok(again) => assert!(again == p, "{} does not round-trip", problem_path.display()),
            Err(e) => panic!("{}", e.render(&printed, "printed problem")),
        }
    }
    assert!(
        failures.is_empty(),
        "static check errors:\n{}",
        failures.join("\n")
    );
}
