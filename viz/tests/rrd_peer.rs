//! The recording of the several-knobs stove run read back by PyPI
//! `rerun-sdk` of the same version (0.36.3, `scripts/rerun-venv.sh`):
//! `rerun rrd verify`, then `tests/peer/check_rrd.py`, which loads the file
//! and checks the entities and timelines, and reports the graph nodes per
//! step. Ignored when the venv is absent; a failure then under
//! `MOMAGRAPH_REQUIRE_PEERS=1`.

#![cfg(feature = "rerun")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "peer/venv.rs"]
mod venv;

use std::process::Command;

use momagraph_viz::rrd::write_rrd;
use momagraph_viz::scene::run_story_of;

#[test]
#[cfg_attr(
    not(momagraph_rerun_peer),
    ignore = "needs the rerun venv: run scripts/rerun-venv.sh (or set MOMAGRAPH_RERUN_VENV)"
)]
fn the_knob_run_recording_verifies_and_loads_in_rerun_sdk() {
    let Some((python, rerun)) = venv::venv_dir().and_then(|v| venv::rerun_in(&v)) else {
        panic!(
            "rerun-sdk not found at {} (run scripts/rerun-venv.sh)",
            venv::where_looked()
        );
    };
    let dir = common::scratch("rrd-peer");
    let out = dir.join("knobs.rrd");
    let r = common::run_world(common::KNOBS_WORLD);
    write_rrd(&out, &[run_story_of(&r, "belief")]).unwrap();

    let verify = Command::new(&rerun)
        .args(["rrd", "verify"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        verify.status.success(),
        "rerun rrd verify failed: {}{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );

    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peer/check_rrd.py");
    let mut cmd = Command::new(&python);
    cmd.arg(&script).arg(&out);
    for e in [
        "graph",
        "world/boxes",
        "world/places",
        "world/robot",
        "world/path",
        "plan",
        "log/skill",
        "log/observation",
        "log/update",
        "log/replan",
    ] {
        cmd.args(["--entity", e]);
    }
    cmd.args(["--timeline", "step", "--timeline", "sim_time"]);
    let check = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&check.stdout);
    assert!(
        check.status.success(),
        "check_rrd.py failed: {stdout}{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(summary["recordings"], serde_json::json!(["momagraph"]));
    assert!(
        !summary["timelines"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t == "log_time"),
        "{}",
        summary["timelines"]
    );
    let rows = |e: &str| summary["entities"][e]["rows"].as_u64().unwrap();
    assert_eq!(rows("log/skill"), r.actions as u64);
    assert_eq!(summary["entities"]["world/places"]["static"], true);
    // The graph as rerun-sdk reads it: e1 present at step 0, gone at 2.
    let nodes = |step: &str| -> Vec<String> {
        summary["graph_nodes"][step]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    assert!(nodes("0").contains(&"edge:e1".to_string()));
    assert!(!nodes("2").contains(&"edge:e1".to_string()));
    assert!(nodes("4").contains(&"edge:e3".to_string()));
    assert!(!nodes("4").contains(&"edge:e4".to_string()));
}
