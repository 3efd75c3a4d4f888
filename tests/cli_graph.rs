//! End-to-end tests of `momagraph validate`, `graph show|fmt` and `demo`:
//! exit codes and output.

#![allow(clippy::unwrap_used)] // helpers of a test binary: a failure should panic

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_momagraph"))
}

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
}

fn invalid(name: &str) -> PathBuf {
    root().join("tests/data/graphs/invalid").join(name)
}

fn example(name: &str) -> PathBuf {
    root().join("examples/graphs").join(name)
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = bin().args(args).output().unwrap();
    (
        status.code().unwrap_or(-1),
        String::from_utf8(stdout).unwrap(),
        String::from_utf8(stderr).unwrap(),
    )
}

fn os(p: &Path) -> &std::ffi::OsStr {
    p.as_os_str()
}

/// A scratch directory for this test process.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("momagraph-cli-graph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn valid_graph_exits_zero() {
    let f = example("kitchen_t1_open_fridge_handle.json");
    let (code, out, _) = run(&["validate".as_ref(), os(&f)]);
    assert_eq!(code, 0, "{out}");
    assert!(out.trim_end().ends_with("valid (0 warnings)"), "{out}");
}

#[test]
fn invalid_graph_exits_one_and_names_the_path() {
    let f = invalid("unknown_node.json");
    let (code, out, _) = run(&["validate".as_ref(), os(&f)]);
    assert_eq!(code, 1, "{out}");
    let line = out.lines().next().unwrap();
    assert!(
        line.ends_with(
            "unknown_node.json: error: edges[0].object2.id: object2 'tvv' names no node (did you mean 'tv'?) [unknown-node]"
        ),
        "{line}"
    );
    assert!(out.contains("invalid (1 error, 0 warnings)"), "{out}");
}

#[test]
fn warnings_alone_keep_exit_zero() {
    let f = invalid("hypothesis_overflow.json");
    let (code, out, _) = run(&["validate".as_ref(), os(&f)]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("warning: edges[0].confidence: confidences"),
        "{out}"
    );
    assert!(out.contains("valid (1 warning)"), "{out}");
}

#[test]
fn json_output_lists_diagnostics() {
    let a = invalid("left_and_right.json");
    let b = example("living_room_t1_turn_on_tv_remote.json");
    let (code, out, _) = run(&["validate".as_ref(), "--json".as_ref(), os(&a), os(&b)]);
    assert_eq!(code, 1);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["valid"], false);
    let files = v["files"].as_array().unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[0]["valid"], false);
    assert_eq!(files[0]["errors"], 1);
    let d = &files[0]["diagnostics"][0];
    assert_eq!(d["path"], "edges[0].spatial_relations");
    assert_eq!(d["severity"], "error");
    assert_eq!(d["code"], "contradictory-spatial");
    assert_eq!(files[1]["valid"], true);
}

#[test]
fn geometry_check_is_opt_in() {
    let f = invalid("geometry_contradiction.json");
    let (code, _, _) = run(&["validate".as_ref(), os(&f)]);
    assert_eq!(code, 0);
    let (code, out, _) = run(&["validate".as_ref(), "--check-geometry".as_ref(), os(&f)]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("[geometry-contradiction]"), "{out}");
    assert!(
        out.contains("right_of is stated but the boxes give left_of"),
        "{out}"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    for (name, msg) in [
        (
            "malformed.json",
            "malformed JSON at line 5, column 3: trailing comma",
        ),
        ("empty.json", "input is empty"),
        ("not_utf8.json", "not valid UTF-8 at line 2, column 37"),
    ] {
        let (code, out, err) = run(&["validate".as_ref(), os(&invalid(name))]);
        assert_eq!(code, 1, "{name}");
        assert!(out.contains(msg), "{name}: {out}{err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let missing = root().join("tests/data/graphs/no_such_file.json");
    let (code, out, _) = run(&["validate".as_ref(), os(&missing)]);
    assert_eq!(code, 1);
    assert!(out.contains("cannot read"), "{out}");
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let f = scratch("deep.json");
    std::fs::write(&f, "[".repeat(200_000)).unwrap();
    let (code, out, err) = run(&["validate".as_ref(), os(&f)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        out.contains("JSON nested deeper than 128 levels at line 1, column 128"),
        "{out}"
    );
}

#[test]
fn huge_file_is_refused_by_size() {
    let f = scratch("huge.json");
    // A sparse 100 MB file: the size limit is checked before reading.
    std::fs::File::create(&f)
        .unwrap()
        .set_len(100 * 1024 * 1024)
        .unwrap();
    let (code, out, _) = run(&["validate".as_ref(), os(&f)]);
    std::fs::remove_file(&f).unwrap();
    assert_eq!(code, 1);
    assert!(
        out.contains("input is 104857600 bytes, over the limit of 67108864 bytes"),
        "{out}"
    );
}

#[test]
fn usage_error_exits_two() {
    let (code, _, err) = run(&["validate".as_ref()]);
    assert_eq!(code, 2);
    assert!(err.contains("GRAPH.json"), "{err}");
}

#[test]
fn fmt_prints_canonical_annotation_form() {
    let f = example("model_output_living_room_t1_open_sideboard.json");
    let (code, out, _) = run(&["graph".as_ref(), "fmt".as_ref(), os(&f)]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["nodes"][0]["id"], "handle1");
    assert_eq!(v["nodes"][1]["id"], "handle2");
    assert_eq!(v["edges"][1]["functional_relationship"], "open_or_close");
    assert_eq!(v["edges"][0]["object1"]["id"], "handle2");
    // fmt of its own output is a fixed point.
    let again = scratch("fmt.json");
    std::fs::write(&again, &out).unwrap();
    let (code, out2, _) = run(&["graph".as_ref(), "fmt".as_ref(), os(&again)]);
    assert_eq!(code, 0);
    assert_eq!(out2, out);
}

#[test]
fn show_prints_tables() {
    let f = example("kitchen_t4_light_burner_three_knobs.json");
    let (code, out, _) = run(&["graph".as_ref(), "show".as_ref(), os(&f)]);
    assert_eq!(code, 0);
    assert!(
        out.starts_with("task: Light the front left burner."),
        "{out}"
    );
    assert!(out.contains("nodes (5):"), "{out}");
    assert!(out.contains("edges (3):"), "{out}");
    let edge = out.lines().find(|l| l.starts_with("e1 ")).unwrap();
    assert!(
        edge.contains("adjust") && edge.contains("yes (0.5)"),
        "{edge}"
    );
    let (code, _, err) = run(&[
        "graph".as_ref(),
        "show".as_ref(),
        os(&invalid("empty.json")),
    ]);
    assert_eq!(code, 1);
    assert!(err.contains("input is empty"), "{err}");
}

#[test]
fn demo_validates_the_builtin_graphs() {
    let dir = std::env::temp_dir();
    let out = bin().arg("demo").current_dir(dir).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(out.status.code(), Some(0), "{text}");
    assert!(
        text.contains("== kitchen_t1_open_fridge_handle.json"),
        "{text}"
    );
    assert!(text.contains("remote --control--> tv"), "{text}");
    assert!(text.contains("7 of 7 built-in graphs valid"), "{text}");
}
