//! Every benchmark file parses, passes the static checks with its domain and
//! round-trips through the printer (`parse(print(x)) == x`).
//!
//! Sweeps the repository's benchmark subset (`tests/data/benchmarks` at the
//! workspace root, all three manifests) and requires exactly its 55 problems, so
//! a moved or emptied folder fails instead of passing on nothing. The whole
//! collection (500+ files) is swept only when it is named:
//! `MOMAGRAPH_BENCHMARKS=DIR cargo test -p momagraph-compiler --test pddl_benchmarks`.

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

/// Problems in the repository's subset: 44 IPC, 3 IPC with derived
/// predicates and 8 Taskography manifest lines.
const SUBSET_PAIRS: usize = 55;

/// The pairs, and how many there must be: exactly the subset's, or at
/// least 500 for a named full collection.
fn benchmark_pairs() -> (Vec<(PathBuf, PathBuf)>, std::ops::RangeInclusive<usize>) {
    let (dir, expected) = match std::env::var_os("MOMAGRAPH_BENCHMARKS") {
        Some(d) => (PathBuf::from(d), 500..=usize::MAX),
        None => (
            PathBuf::from(
                std::env::var_os("CARGO_MANIFEST_DIR")
                    .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
            )
            .join("../tests/data/benchmarks"),
            SUBSET_PAIRS..=SUBSET_PAIRS,
        ),
    };
    let mut pairs = manifest(&dir.join("taskography/manifest.csv"));
    pairs.extend(manifest(&dir.join("ipc/manifest.csv")));
    pairs.extend(manifest(&dir.join("ipc-axioms/manifest.csv")));
    (pairs, expected)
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
    let (pairs, expected) = benchmark_pairs();
    assert!(
        expected.contains(&pairs.len()),
        "{} benchmark problems in the manifests, expected {expected:?}",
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
