//! End-to-end tests of the Graph-then-Plan path on the command line:
//! `momagraph plan GRAPH.json` and `momagraph demo`.

#![allow(clippy::unwrap_used)] // helpers of a test binary: a failure should panic

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("examples/graphs")
    .join(name)
}

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_momagraph"))
        .args(args)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The IPC action lines of a printed plan (comments dropped).
fn steps(stdout: &str) -> Vec<&str> {
    stdout.lines().filter(|l| l.starts_with('(')).collect()
}

#[test]
fn plan_graph_powers_the_toaster_by_plugging_in_first() {
    let g = example("model_output_kitchen_t1_power_on_toaster.json");
    let (code, out, err) = run(&["plan", g.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let s = steps(&out);
    assert_eq!(s.len(), 2, "{out}");
    assert!(s[0].starts_with("(navigate "), "{out}");
    assert!(
        s[1].starts_with("(plug-in toaster electric-outlet"),
        "{out}"
    );
    assert!(out.contains("; cost = 2 (unit cost)"), "{out}");
    // Each step is explained with its Q5 skill.
    assert!(
        out.contains("[skill navigate]") && out.contains("[skill insert]"),
        "{out}"
    );
}

#[test]
fn plan_graph_json_maps_steps_to_graph_nodes_and_skills() {
    let g = example("kitchen_t1_open_fridge_handle.json");
    let (code, out, err) = run(&["plan", g.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["status"], "solved");
    let plan = v["plan"].as_array().unwrap();
    let meanings = v["steps"].as_array().unwrap();
    assert_eq!(plan.len(), meanings.len());
    let last = meanings.last().unwrap();
    assert_eq!(last["skill"], "pull");
    assert_eq!(last["target"], "fridge");
    assert_eq!(last["part"], "fridge_handle");
}

#[test]
fn plan_graph_refuses_an_invalid_graph_naming_the_json_path() {
    let bad = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("tests/data/graphs/invalid/ambiguous_label.json");
    let (code, out, err) = run(&["plan", bad.to_str().unwrap()]);
    assert_eq!(code, 1, "{out}");
    assert!(out.is_empty(), "nothing may be printed as a plan: {out}");
    assert!(err.contains("edges[0].object1.id"), "{err}");
    assert!(err.contains("nothing compiled"), "{err}");
}

#[test]
fn plan_graph_and_pddl_inputs_are_exclusive() {
    let g = example("kitchen_t1_open_fridge_handle.json");
    let (code, _, err) = run(&[
        "plan",
        g.to_str().unwrap(),
        "--domain",
        "d.pddl",
        "--problem",
        "p.pddl",
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&["plan"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn demo_compiles_plans_and_validates_every_builtin_graph() {
    let (code, out, err) = run(&["demo"]);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(
        out.contains("7 of 7 built-in graphs valid; 7 compiled, solved and validated"),
        "{out}"
    );
    // The paper's first task: go to the remote, pick it up, press it at the TV.
    let tv = out
        .split("== ")
        .find(|s| s.starts_with("living_room_t1_turn_on_tv_remote.json"))
        .unwrap();
    let s: Vec<&str> = tv
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with('('))
        .collect();
    assert_eq!(s.len(), 3, "{tv}");
    assert!(s[0].starts_with("(navigate "), "{tv}");
    assert!(s[1].starts_with("(pick-up remote"), "{tv}");
    assert!(s[2].starts_with("(remote-on remote tv"), "{tv}");
    assert!(tv.contains("goal: (on tv)"), "{tv}");
}

#[test]
fn an_optimal_plan_that_needs_a_place_outside_the_focus_is_the_whole_graphs() {
    // Every way between the remote, the lamps and the TV runs past a fan
    // the goal does not need; the whole graph's optimal plan sets the
    // remote down at the fan (issue 20's depot case).
    let g = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/graphs/focus_depot_crossing.json");
    let g = g.to_str().unwrap();
    let (code, out, err) = run(&["plan", g, "--search", "astar-lmcut"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(
            "note: the focused task's optimal plan costs more than its depot relaxation's"
        ),
        "{err}"
    );
    assert!(steps(&out).contains(&"(put-down remote near-fan)"), "{out}");
    // The --json report carries the note too.
    let (code, json, err) = run(&["plan", g, "--search", "astar-lmcut", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    let notes = v["notes"].as_array().unwrap();
    assert!(
        notes[0]
            .as_str()
            .unwrap()
            .contains("planned for the whole graph"),
        "{v}"
    );
    let cost = |out: &str| -> f64 {
        let line = out.lines().find(|l| l.starts_with("; cost = ")).unwrap();
        line["; cost = ".len()..]
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    // The satisficing default plans for the focused task, which has no fan
    // place: no note, no depot, and a plan no cheaper than the optimum.
    let (code, out2, err2) = run(&["plan", g]);
    assert_eq!(code, 0, "{err2}");
    assert!(!err2.contains("note:"), "{err2}");
    assert!(!out2.contains("near-fan"), "{out2}");
    assert!(cost(&out2) >= cost(&out), "{out2}\n{out}");
}
