//! Every verb with `--json`, on a valid and on an invalid input: stdout is
//! one JSON document, errors included, with the same exit code and message
//! as the text form; plus standard input (`-`), `compile --print`,
//! `plan --show-pddl`, usage errors and shell completions.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a failure should panic

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
}

fn p(rel: &str) -> String {
    root().join(rel).display().to_string()
}

/// Runs the binary with `args` (and `stdin` piped in); returns (exit code, stdout, stderr).
fn run_with(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    if let Some(text) = stdin {
        input.write_all(text.as_bytes()).unwrap();
    }
    drop(input);
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn run(args: &[&str]) -> (i32, String, String) {
    run_with(args, None)
}

/// Parses stdout as exactly one JSON value (one line), failing with the text.
fn json_of(stdout: &str, what: &str) -> Value {
    let t = stdout.trim_end();
    assert!(!t.is_empty(), "{what}: empty stdout");
    serde_json::from_str(t).unwrap_or_else(|e| panic!("{what}: not JSON ({e}):\n{stdout}"))
}

const FRIDGE: &str = "examples/graphs/kitchen_t1_open_fridge_handle.json";
const UNKNOWN_NODE: &str = "tests/data/graphs/invalid/unknown_node.json";
const MALFORMED: &str = "tests/data/graphs/invalid/malformed.json";
const GRIPPER_D: &str = "tests/data/benchmarks/ipc/gripper/domain.pddl";
const GRIPPER_P: &str = "tests/data/benchmarks/ipc/gripper/prob01.pddl";
const TRUNCATED: &str = "pddl/tests/data/pddl/err/06_truncated.pddl";

#[test]
fn every_verb_prints_json_on_success() {
    let dir = std::env::temp_dir().join(format!("momagraph-json-{}", std::process::id()));
    let out = dir.display().to_string();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["validate".into(), "--json".into(), p(FRIDGE)], "valid"),
        (
            vec![
                "compile".into(),
                p(FRIDGE),
                "--out".into(),
                out.clone(),
                "--json".into(),
            ],
            "status",
        ),
        (vec!["plan".into(), p(FRIDGE), "--json".into()], "plan"),
        (
            vec![
                "plan".into(),
                "--domain".into(),
                p(GRIPPER_D),
                "--problem".into(),
                p(GRIPPER_P),
                "--json".into(),
            ],
            "plan",
        ),
        (
            vec!["pddl".into(), "check".into(), "--json".into(), p(GRIPPER_D)],
            "files",
        ),
        (
            vec!["graph".into(), "show".into(), "--json".into(), p(FRIDGE)],
            "graph",
        ),
        (vec!["demo".into(), "--json".into()], "graphs"),
        (
            vec!["plan".into(), "--list-searches".into(), "--json".into()],
            "searches",
        ),
    ];
    for (args, key) in &cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, stdout, stderr) = run(&a);
        assert_eq!(code, 0, "{a:?}: {stderr}");
        let v = json_of(&stdout, &a.join(" "));
        assert!(v.get(key).is_some(), "{a:?}: no `{key}` in {v}");
    }
    // The plan the JSON carries validates with validate-plan --json, and the
    // stated cost is checked.
    let (_, stdout, _) = run(&[
        "plan",
        "--domain",
        &p(GRIPPER_D),
        "--problem",
        &p(GRIPPER_P),
        "--json",
    ]);
    let v = json_of(&stdout, "plan");
    let steps: Vec<String> = v["plan"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect();
    assert_eq!(v["cost"].as_f64(), Some(steps.len() as f64), "{v}");
    let plan_file = dir.join("gripper.plan");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        &plan_file,
        format!(
            "{}\n; cost = {} (unit cost)\n",
            steps.join("\n"),
            steps.len()
        ),
    )
    .unwrap();
    let plan_path = plan_file.display().to_string();
    let (code, stdout, stderr) = run(&[
        "validate-plan",
        "--domain",
        &p(GRIPPER_D),
        "--problem",
        &p(GRIPPER_P),
        "--plan",
        &plan_path,
        "--json",
    ]);
    assert_eq!(code, 0, "{stderr}");
    let v = json_of(&stdout, "validate-plan");
    assert_eq!(v["valid"], true);
    assert_eq!(v["steps"].as_u64(), Some(steps.len() as u64));
    assert_eq!(v["stated_cost"].as_f64(), Some(steps.len() as f64));
    // The demo's JSON names every built-in graph as solved.
    let (_, stdout, _) = run(&["demo", "--json"]);
    let v = json_of(&stdout, "demo");
    assert_eq!(v["solved"], v["total"], "{v}");
    assert!(
        v["graphs"]
            .as_array()
            .unwrap()
            .iter()
            .all(|g| g["plan"]["cost"].is_number())
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs a failing command in text and in JSON form; checks that the exit
/// code is the same, that the JSON error carries `code` and the text form's
/// message, and returns the error object.
fn failing(args: &[&str], expected_code: i32) -> Value {
    let (code, _, text_err) = run(args);
    assert_eq!(code, expected_code, "{args:?}: {text_err}");
    let mut with_json: Vec<&str> = args.to_vec();
    with_json.push("--json");
    let (jcode, stdout, _) = run(&with_json);
    assert_eq!(jcode, expected_code, "{with_json:?}");
    let v = json_of(&stdout, &with_json.join(" "));
    let err = if v.get("error").is_some() {
        assert_eq!(v["status"], "error", "{v}");
        assert_eq!(v["exit_code"].as_i64(), Some(expected_code as i64), "{v}");
        v["error"].clone()
    } else {
        v
    };
    if let Some(msg) = err.get("message").and_then(Value::as_str) {
        // The same message as the text form (which may add diagnostics first).
        assert!(
            text_err.contains(msg) || err["diagnostics"].as_array().is_some_and(|d| !d.is_empty()),
            "{args:?}: JSON message {msg:?} not in the text form:\n{text_err}"
        );
    }
    err
}

#[test]
fn every_verb_prints_json_errors_with_the_same_exit_code() {
    // validate reports invalid files inside its normal JSON.
    let v = failing(&["validate", &p(UNKNOWN_NODE)], 1);
    assert_eq!(v["valid"], false);
    assert_eq!(v["files"][0]["diagnostics"][0]["code"], "unknown-node");
    let dir = std::env::temp_dir().join(format!("momagraph-json-err-{}", std::process::id()));
    let out = dir.display().to_string();
    let e = failing(&["compile", &p(UNKNOWN_NODE), "--out", &out], 1);
    assert_eq!(e["code"], "invalid-graph");
    assert_eq!(e["diagnostics"][0]["path"], "edges[0].object2.id");
    assert!(!dir.exists(), "nothing is written for an invalid graph");
    let e = failing(&["plan", &p(MALFORMED)], 1);
    assert_eq!(e["code"], "unreadable-graph");
    assert!(
        e["diagnostics"][0]["message"]
            .as_str()
            .unwrap()
            .contains("malformed JSON")
    );
    let e = failing(
        &[
            "plan",
            "--domain",
            &p(GRIPPER_D),
            "--problem",
            &p(TRUNCATED),
        ],
        1,
    );
    assert_eq!(e["code"], "parse");
    assert_eq!(
        (e["line"].as_u64(), e["column"].as_u64()),
        (Some(2), Some(10)),
        "{e}"
    );
    assert!(
        e["path"].as_str().unwrap().ends_with("06_truncated.pddl"),
        "{e}"
    );
    let e = failing(
        &[
            "validate-plan",
            "--domain",
            &p(GRIPPER_D),
            "--problem",
            &p(GRIPPER_P),
            "--plan",
            &p(GRIPPER_D),
        ],
        1,
    );
    assert_eq!(e["code"], "parse");
    let v = failing(&["pddl", "check", &p(TRUNCATED)], 1);
    assert_eq!(v["status"], "failed");
    assert_eq!(v["files"][0]["ok"], false);
    assert!(v["files"][0]["diagnostics"][0]["line"].is_number());
    let e = failing(&["graph", "show", &p(MALFORMED)], 1);
    assert_eq!(e["code"], "unreadable-graph");
    // A usage error found after parsing the arguments is JSON too, exit 2.
    let e = failing(&["plan"], 2);
    assert_eq!(e["code"], "usage");
    assert!(
        e["message"]
            .as_str()
            .unwrap()
            .contains("--domain D.pddl --problem P.pddl")
    );
}

#[test]
fn graphs_and_pddl_come_from_standard_input() {
    let text = std::fs::read_to_string(root().join(FRIDGE)).unwrap();
    let (code, stdout, stderr) = run_with(&["plan", "-", "--quiet"], Some(&text));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("(pull-open"), "{stdout}");
    assert!(stderr.is_empty(), "--quiet prints no statistics: {stderr}");
    let (code, stdout, _) = run_with(&["validate", "-"], Some(&text));
    assert_eq!(code, 0);
    assert!(stdout.contains("<stdin>: valid"), "{stdout}");
    let (code, _, stderr) = run_with(&["compile", "-", "--print"], Some("{\"nodes\": ["));
    assert_eq!(code, 1);
    assert!(
        stderr.starts_with("<stdin>: error: malformed JSON"),
        "{stderr}"
    );
    let problem = std::fs::read_to_string(root().join(GRIPPER_P)).unwrap();
    let (code, stdout, _) = run_with(
        &[
            "plan",
            "--domain",
            &p(GRIPPER_D),
            "--problem",
            "-",
            "--quiet",
        ],
        Some(&problem),
    );
    assert_eq!(code, 0);
    assert!(stdout.contains("(pick ball1 rooma"), "{stdout}");
    assert!(stdout.contains(" (unit cost)"), "{stdout}");
}

#[test]
fn compile_prints_pddl_and_plan_shows_it_before_the_plan() {
    let (code, stdout, _) = run(&["compile", &p(FRIDGE), "--out", "-"]);
    assert_eq!(code, 0);
    let d = stdout.find("(define (domain").expect("domain printed");
    let q = stdout.find("(define (problem").expect("problem printed");
    assert!(d < q, "domain first");
    let (code, print, _) = run(&["compile", &p(FRIDGE), "--print"]);
    assert_eq!(code, 0);
    assert_eq!(print, stdout, "--print is --out -");
    let (code, stdout, _) = run(&["plan", &p(FRIDGE), "--show-pddl", "--quiet"]);
    assert_eq!(code, 0);
    let pddl_end = stdout.find("(define (problem").unwrap();
    let plan_at = stdout
        .find("\n(navigate")
        .or(stdout.find("\n(pull-open"))
        .unwrap();
    assert!(
        pddl_end < plan_at,
        "the task comes before the plan:\n{stdout}"
    );
    assert!(stdout.contains("; cost = "), "{stdout}");
}

#[test]
fn nonsense_options_are_usage_errors_with_help() {
    let (code, _, stderr) = run(&["plan", &p(FRIDGE), "--search", "lamma"]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("a similar value exists: 'lama'"),
        "{stderr}"
    );
    let (code, _, stderr) = run(&["plan", &p(FRIDGE), "--memory-limit", "0"]);
    assert_eq!(code, 2, "{stderr}");
    for t in ["0", "-1", "nan", "inf", "soon"] {
        let (code, _, stderr) = run(&["plan", &p(FRIDGE), "--time-limit", t]);
        assert_eq!(code, 2, "--time-limit {t}: {stderr}");
        assert!(stderr.contains("--time-limit"), "{stderr}");
    }
    let (code, _, stderr) = run(&["plan"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("momagraph plan GRAPH.json"), "{stderr}");
    let (code, stdout, _) = run(&["plan", "--help"]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("GRAPH.json") && stdout.contains("Exit status"),
        "{stdout}"
    );
}

#[test]
fn an_empty_plan_says_the_goal_already_holds() {
    let dir = std::env::temp_dir().join(format!("momagraph-goal-holds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.join("d.pddl");
    let q = dir.join("p.pddl");
    std::fs::write(&d, "(define (domain l) (:predicates (on)) (:action a :parameters () :precondition () :effect (on)))").unwrap();
    std::fs::write(
        &q,
        "(define (problem x) (:domain l) (:init (on)) (:goal (on)))",
    )
    .unwrap();
    let (code, stdout, stderr) = run(&[
        "plan",
        "--domain",
        &d.display().to_string(),
        "--problem",
        &q.display().to_string(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("; cost = 0 (unit cost)"), "{stdout}");
    assert!(stderr.contains("the goal already holds"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn completions_are_printed_for_each_shell() {
    for shell in ["bash", "zsh", "fish"] {
        let (code, stdout, stderr) = run(&["completions", shell]);
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.contains("validate-plan"), "{shell}: {stdout}");
    }
    let (code, _, _) = run(&["completions", "cmd"]);
    assert_eq!(code, 2);
}

#[test]
fn graph_show_marks_values_it_could_not_understand() {
    let (code, stdout, _) = run(&[
        "graph",
        "show",
        &p("tests/data/graphs/invalid/unknown_spatial.json"),
    ]);
    assert_eq!(code, 0);
    assert!(
        stdout.contains("far ?"),
        "the edge's spatial cell is marked:\n{stdout}"
    );
    assert!(
        stdout.contains("edges[0].spatial_relations[1]: unknown spatial relation 'benhind'"),
        "{stdout}"
    );
    let (_, stdout, _) = run(&[
        "graph",
        "show",
        "--json",
        &p("tests/data/graphs/invalid/unknown_spatial.json"),
    ]);
    let v = json_of(&stdout, "graph show --json");
    assert_eq!(
        v["not_understood"][0]["path"],
        "edges[0].spatial_relations[1]"
    );
    let (_, stdout, _) = run(&["graph", "show", &p(FRIDGE)]);
    assert!(
        !stdout.contains('?') && !stdout.contains("not understood"),
        "{stdout}"
    );
}

#[test]
fn a_run_longer_than_a_second_reports_progress_unless_quiet() {
    let d = p("tests/data/benchmarks/taskography/v2/domain.pddl");
    let q = p(
        "tests/data/benchmarks/taskography/v2/medium10/AdairsvilleTaskographyv2Rearrangement124.pddl",
    );
    // Blind A* cannot finish this task in 1.5 s: the run lasts until the limit.
    let args = [
        "plan",
        "--search",
        "astar-blind",
        "--time-limit",
        "1.5",
        "--domain",
        &d,
        "--problem",
        &q,
    ];
    let (code, _, stderr) = run(&args);
    assert_eq!(code, 4, "{stderr}");
    let line = stderr
        .lines()
        .find(|l| l.starts_with("[t=1."))
        .unwrap_or_else(|| panic!("no progress line after a second:\n{stderr}"));
    assert!(
        line.contains("] searching: ") && line.contains(" expanded, ") && line.contains("best h "),
        "{line}"
    );
    let mut quiet = args.to_vec();
    quiet.push("--quiet");
    let (code, _, stderr) = run(&quiet);
    assert_eq!(code, 4);
    assert!(
        !stderr.contains("[t="),
        "--quiet prints no progress:\n{stderr}"
    );
}
