//! End-to-end tests of `momagraph compile`: files written, summary printed,
//! invalid graphs refused with the validator's diagnostics (exit 1).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure should panic

use std::path::PathBuf;
use std::process::Command;

use momagraph::compiler::pddl::{
    check_domain, check_problem, has_errors, parse_domain, parse_problem,
};

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "momagraph-compile-cli-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn compile_writes_domain_problem_and_trace_and_prints_the_goal_derivation() {
    let g = root().join("examples/graphs/kitchen_t1_open_fridge_handle.json");
    let out = scratch("fridge");
    let (code, stdout, stderr) = run(&[
        "compile".as_ref(),
        g.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("goal: (open fridge)"), "{stdout}");
    assert!(
        stdout.contains("derived goal: instruction verb 'open'"),
        "{stdout}"
    );
    // One line per grounded phrase.
    assert!(stdout.contains("  \"the fridge\" → fridge"), "{stdout}");
    assert!(
        stdout.contains("actions: 3 (navigate, pull-open, push-close)"),
        "{stdout}"
    );
    let d = parse_domain(&std::fs::read_to_string(out.join("domain.pddl")).unwrap()).unwrap();
    let p = parse_problem(&std::fs::read_to_string(out.join("problem.pddl")).unwrap()).unwrap();
    assert!(!has_errors(&check_domain(&d)) && !has_errors(&check_problem(&p, &d)));
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("trace.json")).unwrap()).unwrap();
    assert_eq!(trace["names"][0]["node"], "fridge");
    assert_eq!(trace["goal"]["source"], "derived");
    let acts: Vec<&str> = trace["actions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["skill"]["skill"].as_str().unwrap())
        .collect();
    assert_eq!(acts, ["navigate", "pull", "push"]);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn invalid_graphs_are_refused_with_the_validators_diagnostics() {
    let dir = root().join("tests/data/graphs/invalid");
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let mut checked = 0;
    for e in expected.as_array().unwrap() {
        // Geometry contradictions are errors only under `validate
        // --check-geometry`; compile validates like plain `validate`.
        if e["severity"] != "error" || e["file"].as_str().unwrap().starts_with("geometry") {
            continue;
        }
        let file = dir.join(e["file"].as_str().unwrap());
        let out = scratch("invalid");
        let (code, stdout, stderr) = run(&[
            "compile".as_ref(),
            file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(code, 1, "{}: {stdout}{stderr}", file.display());
        let path = e["path"].as_str().unwrap();
        assert!(
            stderr.contains(path),
            "{}: expected {path} in\n{stderr}",
            file.display()
        );
        assert!(
            !out.join("domain.pddl").exists(),
            "{}: nothing may be written",
            file.display()
        );
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} invalid graphs checked");
}

#[test]
fn an_ambiguous_singular_phrase_fails_with_exit_1_and_lists_the_candidates() {
    let g = root().join("examples/graphs/referring/bedroom_lamp_ambiguous.json");
    let out = scratch("ambiguous");
    let (code, stdout, stderr) = run(&[
        "compile".as_ref(),
        g.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(
        stderr.contains("\"the lamp\" names one node but 2 match: l1, l2"),
        "{stderr}"
    );
    assert!(stderr.contains("left/right"), "{stderr}");
}

#[test]
fn plan_prints_how_each_phrase_was_grounded_and_json_carries_it() {
    let g = root().join("examples/graphs/referring/kitchen_drawer_and_burner.json");
    let (code, stdout, stderr) = run(&["plan".as_ref(), g.as_os_str(), "-q".as_ref()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("; goal: (open d1) (lit b2)"), "{stdout}");
    assert!(
        stdout.contains("; grounded \"the top drawer\" → d1 (of d1, d2, d3): 'top'"),
        "{stdout}"
    );
    assert!(
        stdout.contains("; grounded \"the front right burner\" → b2 (of b1, b2, b3, b4)"),
        "{stdout}"
    );
    let (code, stdout, stderr) = run(&["plan".as_ref(), g.as_os_str(), "--json".as_ref()]);
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let gr = &v["goal"]["groundings"];
    assert_eq!(gr[0]["picked"], serde_json::json!(["d1"]), "{v}");
    assert_eq!(gr[1]["picked"], serde_json::json!(["b2"]), "{v}");
    assert_eq!(gr[1]["candidates"].as_array().map(Vec::len), Some(4));
}
