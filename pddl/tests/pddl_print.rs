//! The canonical printer's layout, pinned by reviewed insta snapshots of a
//! few stand-alone benchmark files, and its idempotence (`fmt` of `fmt`
//! output changes nothing).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a test failure

use momagraph_pddl::{PddlFile, parse_file};

fn fmt(rel: &str) -> String {
    let path = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/data/pddl/ok")
    .join(rel);
    let src = std::fs::read_to_string(&path).unwrap();
    let printed = parse_file(&src).unwrap().to_string();
    let again = parse_file(&printed).unwrap().to_string();
    assert_eq!(printed, again, "printing is not idempotent for {rel}");
    printed
}

#[test]
fn blocks_domain_and_problem_layout() {
    insta::assert_snapshot!("blocks_domain", fmt("blocks/domain.pddl"));
    insta::assert_snapshot!("blocks_problem", fmt("blocks/probBLOCKS-4-0.pddl"));
}

#[test]
fn adl_domain_layout_breaks_long_formulas() {
    let airport = fmt("airport-adl/domain.pddl");
    assert!(
        airport.lines().all(|l| l.len() <= 100),
        "overlong line in:\n{airport}"
    );
    insta::assert_snapshot!("airport_domain", airport);
}

#[test]
fn action_costs_and_metric_layout() {
    insta::assert_snapshot!(
        "elevators_domain",
        fmt("elevators-sat08-strips/domain.pddl")
    );
    let p = fmt("elevators-sat08-strips/p01.pddl");
    assert!(p.contains("(= (total-cost) 0)"), "{p}");
    assert!(
        p.trim_end().ends_with("(:metric minimize (total-cost)))"),
        "{p}"
    );
}

#[test]
fn names_keep_their_spelling() {
    let src =
        "(define (problem P) (:domain BLOCKS) (:objects A b) (:INIT (CLEAR A)) (:goal (On A b)))";
    let PddlFile::Problem(p) = parse_file(src).unwrap() else {
        panic!("not a problem")
    };
    assert_eq!(
        p.to_string(),
        "(define (problem P)\n  (:domain BLOCKS)\n  (:objects A b)\n  (:init\n    (CLEAR A))\n  (:goal (On A b)))\n"
    );
}
