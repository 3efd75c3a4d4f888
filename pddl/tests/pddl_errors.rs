//! Malformed PDDL in `tests/data/pddl/err/`: each file must be rejected (a
//! parse error, or at least one static-check error) at the place and with the
//! message its first line announces (`; expect: LINE:COL message`, written by
//! hand), and the full report (position, message, found, expected, breadcrumb,
//! rendered snippet) is pinned in one reviewed insta snapshot.
//!
//! Problems are checked against the `ok/` domain of the same name, else
//! against `ok/blocks/domain.pddl`.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a test failure

use std::fmt::Write as _;
use std::path::Path;

use momagraph_pddl::{Domain, PddlFile, check_domain, check_problem, parse_bytes, parse_domain};

fn ok_domains(root: &Path) -> Vec<Domain> {
    let mut out = Vec::new();
    let mut dirs: Vec<_> = std::fs::read_dir(root.join("tests/data/pddl/ok"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    for d in dirs {
        for f in ["domain.pddl", "p01-domain.pddl"] {
            let p = d.join(f);
            if p.is_file() {
                out.push(parse_domain(&std::fs::read_to_string(&p).unwrap()).unwrap());
            }
        }
    }
    out
}

/// `(line, column, message substring)` from the first line.
fn expectation(bytes: &[u8], name: &str) -> (u32, u32, String) {
    let first = bytes.split(|&b| b == b'\n').next().unwrap();
    let first = std::str::from_utf8(first).unwrap();
    let rest = first
        .strip_prefix("; expect: ")
        .unwrap_or_else(|| panic!("{name}: first line must be `; expect: L:C message`"));
    let (pos, msg) = rest.split_once(' ').unwrap();
    let (l, c) = pos.split_once(':').unwrap();
    (l.parse().unwrap(), c.parse().unwrap(), msg.to_string())
}

#[test]
fn malformed_files_are_rejected_where_announced() {
    let root = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    );
    let domains = ok_domains(&root);
    let blocks = domains.iter().find(|d| d.name.is("blocks")).unwrap();
    let mut files: Vec<_> = std::fs::read_dir(root.join("tests/data/pddl/err"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "pddl"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "only {} malformed files", files.len());
    let mut report = String::new();
    let mut mismatches = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let bytes = std::fs::read(path).unwrap();
        let src = String::from_utf8_lossy(&bytes).into_owned();
        let (want_line, want_col, want_msg) = expectation(&bytes, &name);
        let _ = writeln!(report, "=== {name}");
        // (line, column, message) of every error found.
        let mut found: Vec<(u32, u32, String)> = Vec::new();
        match parse_bytes(&bytes) {
            Err(e) => {
                let _ = writeln!(
                    report,
                    "parse error {}:{}: {}",
                    e.line(),
                    e.column(),
                    e.message
                );
                let _ = writeln!(report, "kind: {:?}", e.kind);
                let _ = writeln!(report, "found: {}", e.found);
                let _ = writeln!(report, "expected: {}", e.expected);
                let _ = writeln!(report, "breadcrumb: {}", e.breadcrumb());
                report.push_str(&e.render(&src, &name));
                found.push((e.line(), e.column(), e.message.clone()));
            }
            Ok(PddlFile::Domain(d)) => {
                for diag in check_domain(&d) {
                    let _ = writeln!(report, "{diag}");
                    report.push_str(&diag.render(&src, &name));
                    if diag.is_error() {
                        found.push((diag.span.line, diag.span.column, diag.message));
                    }
                }
            }
            Ok(PddlFile::Problem(p)) => {
                let d = domains
                    .iter()
                    .find(|d| d.name == p.domain)
                    .unwrap_or(blocks);
                let _ = writeln!(report, "(checked against domain {})", d.name);
                for diag in check_problem(&p, d) {
                    let _ = writeln!(report, "{diag}");
                    report.push_str(&diag.render(&src, &name));
                    if diag.is_error() {
                        found.push((diag.span.line, diag.span.column, diag.message));
                    }
                }
            }
        }
        report.push('\n');
        let hit = found
            .iter()
            .any(|(l, c, m)| *l == want_line && *c == want_col && m.contains(&want_msg));
        if !hit {
            mismatches.push(format!(
                "{name}: expected {want_line}:{want_col} {want_msg:?}, got {found:?}"
            ));
        }
    }
    assert!(
        mismatches.is_empty(),
        "errors not where announced:\n{}",
        mismatches.join("\n")
    );
    insta::assert_snapshot!("malformed_files", report);
}

#[test]
fn hundred_thousand_parentheses_give_an_error_not_a_stack_overflow() {
    let n = 100_000;
    // Inside a precondition: the formula depth counter stops it.
    let prefix = "(define (domain d) (:predicates (p)) (:action a :precondition ";
    let src = format!("{prefix}{}(p){}))", "(and ".repeat(n), ")".repeat(n));
    let e = parse_domain(&src).unwrap_err();
    assert_eq!(e.kind, momagraph_pddl::ParseErrorKind::TooDeep);
    // The 129th `(and` (depth 128 is the first one refused).
    let col = prefix.len() + 1 + 5 * momagraph_pddl::MAX_DEPTH;
    assert_eq!((e.line(), e.column() as usize), (1, col));
    // Bare parentheses everywhere: rejected at the first place a name is due.
    let src = "(".repeat(n);
    let e = momagraph_pddl::parse_file(&src).unwrap_err();
    assert_eq!((e.line(), e.column()), (1, 2));
    assert!(e.message.starts_with("expected `define`"), "{}", e.message);
    let src = format!("(define (domain d) (:action a :effect {}", "(".repeat(n));
    let e = parse_domain(&src).unwrap_err();
    assert_eq!((e.line(), e.column()), (1, 40));
}

#[test]
fn display_is_message_at_line_column() {
    let root = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/data/pddl/err");
    let src = std::fs::read_to_string(root.join("10_durative_action.pddl")).unwrap();
    let e = parse_domain(&src).unwrap_err();
    assert_eq!(e.to_string(), "unsupported: durative actions at 4:4");
    assert_eq!(e.unsupported_feature(), Some("durative actions"));
    assert_eq!(e.breadcrumb(), "in (define (domain rover))");
}

#[test]
fn asking_for_the_wrong_kind_of_file_says_so() {
    let e = parse_domain("(define (problem p) (:domain d) (:goal (and)))").unwrap_err();
    assert_eq!(e.to_string(), "expected `domain`, found `problem` at 1:10");
    let e = momagraph_pddl::parse_problem("(define (domain d))").unwrap_err();
    assert_eq!(e.to_string(), "expected `problem`, found `domain` at 1:10");
}
