//! `momagraph run` end to end (issue 14): the closed loop on world files,
//! step by step or as one JSON report; safe stops exit 1; bad world files
//! are errors that name their JSON path, as text or JSON.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a failure should panic

use serde_json::Value;

mod cli_common;
use cli_common::p;
use cli_common::run;

const KNOBS: &str = "examples/worlds/beliefs/kitchen_t4_light_burner_four_knobs.json";
const KNOBS_WORLD: &str = "examples/worlds/kitchen_t4_true_knob_third.json";
const FRIDGE: &str = "examples/graphs/kitchen_t1_open_fridge_handle.json";

#[test]
fn issue14_run_json_reports_the_closed_loop() {
    let (code, out, err) = run(&["run", &p(KNOBS), "--world", &p(KNOBS_WORLD), "--json"]);
    assert_eq!(code, 0, "{out}{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "success");
    assert_eq!(v["success"], true);
    for k in [
        "steps",
        "replans",
        "actions",
        "updates",
        "timeline",
        "simulated_time",
    ] {
        assert!(!v[k].is_null(), "{k} missing: {v}");
    }
    assert_eq!(v["actions"], 6);
    let timeline = v["timeline"].as_array().unwrap();
    assert_eq!(timeline[1]["call"]["part"], "knob1");
    assert_eq!(timeline[1]["call"]["primitive"]["primitive"], "rotate");
    assert!(
        timeline[1]["replan"]
            .as_str()
            .unwrap()
            .starts_with("re-planned")
    );
}

#[test]
fn issue14_run_text_shows_the_missing_remote_and_the_button() {
    let (code, out, err) = run(&[
        "run",
        &p("examples/worlds/beliefs/living_room_t4_turn_on_tv_remote_or_button.json"),
        "--world",
        &p("examples/worlds/living_room_t4_remote_missing_use_button.json"),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("FAILED: remote not found"), "{out}");
    assert!(out.contains("press tv_power_button"), "{out}");
    assert!(out.trim_end().ends_with("simulated"), "{out}");
}

#[test]
fn a_safe_stop_exits_1_and_says_why() {
    let (code, out, _) = run(&[
        "run",
        &p(FRIDGE),
        "--world",
        &p("examples/worlds/kitchen_t1_stuck_fridge_door.json"),
        "--max-retries",
        "0",
        "--json",
    ]);
    assert_eq!(code, 1, "{out}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "safe-stop");
    assert!(
        v["reason"].as_str().unwrap().contains("gave up on e1"),
        "{v}"
    );
}

#[test]
fn a_world_that_contradicts_the_belief_is_an_error_with_its_json_path() {
    let dir = std::env::temp_dir().join(format!("mg-cli-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(p("examples/worlds/kitchen_t1_open_fridge_handle.json")).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        text.replacen(r#""label": "handle""#, r#""label": "knob""#, 1),
    )
    .unwrap();
    let (code, out, _) = run(&[
        "run",
        &p(FRIDGE),
        "--world",
        bad.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 1);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["error"]["code"], "world-contradicts-belief");
    assert_eq!(
        v["error"]["diagnostics"][0]["path"], "nodes[1].label",
        "{v}"
    );
    std::fs::write(&bad, "{\"nodes\": [").unwrap();
    let (code, _, err) = run(&["run", &p(FRIDGE), "--world", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.json"), "{err}");
    let (code, _, err) = run(&[
        "run",
        &p(FRIDGE),
        "--world",
        &p(KNOBS_WORLD),
        "--fail-rate",
        "2",
    ]);
    assert_eq!(code, 2, "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
