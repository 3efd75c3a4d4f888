//! The closed loop end to end on the simulator: the acceptance cases of
//! issue 14 (the knob case, the missing remote) and bad world files.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use momagraph_graph::{OnOff, load_graph};
use momagraph_skills::{Report, RunConfig, SimConfig, Simulator, World, run};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run_world(name: &str, cfg: SimConfig) -> (Report, Simulator) {
    let wpath = root().join("examples/worlds").join(name);
    let world = World::load(&wpath).unwrap();
    let bpath = wpath
        .parent()
        .unwrap()
        .join(world.belief.as_deref().unwrap());
    let belief = load_graph(&bpath).unwrap();
    world.check_against(&belief).unwrap();
    let mut sim = Simulator::new(world, cfg);
    let report = run(belief, "belief", &mut sim, &RunConfig::default()).unwrap();
    (report, sim)
}

fn print(r: &Report) {
    for t in &r.timeline {
        eprintln!(
            "{:>2}. {} -> {:?} | seen {:?} | {:?} | {:?} | {:?}",
            t.step, t.call.text, t.outcome, t.observation.effects, t.update, t.divergence, t.replan
        );
    }
    eprintln!(
        "success {} reason {:?} actions {}",
        r.success, r.reason, r.actions
    );
}

#[test]
fn issue14_knobs_are_tried_in_confidence_order_and_wrong_ones_turned_back() {
    let (r, sim) = run_world("kitchen_t4_true_knob_third.json", SimConfig::default());
    print(&r);
    assert!(r.success, "{:?}", r.reason);
    let rotations: Vec<(String, String)> = r
        .timeline
        .iter()
        .filter(|t| t.call.skill == "rotate")
        .map(|t| (t.call.part.clone().unwrap(), t.call.action.clone()))
        .collect();
    let lit: Vec<&str> = rotations
        .iter()
        .filter(|(_, a)| a == "light-burner")
        .map(|(k, _)| k.as_str())
        .collect();
    assert_eq!(
        lit,
        ["knob1", "knob2", "knob3"],
        "tried in order of confidence"
    );
    for k in ["knob1", "knob2"] {
        assert!(
            rotations.contains(&(k.to_string(), "extinguish-burner".to_string())),
            "{k} turned back: {rotations:?}"
        );
    }
    let on: Vec<&str> = sim
        .truth()
        .nodes
        .iter()
        .filter(|n| n.state.power == Some(OnOff::On))
        .map(|n| n.id.as_str())
        .collect();
    assert_eq!(on, ["burner_front_left"], "only the named burner is lit");
    // The belief kept only the true knob for the named burner.
    let to_fl: Vec<&str> = r
        .belief
        .edges
        .iter()
        .filter(|e| e.object2.id == "burner_front_left")
        .map(|e| e.object1.id.as_str())
        .collect();
    assert_eq!(to_fl, ["knob3"]);
    assert!(r.actions <= 6, "{}", r.actions);
    assert!(r.replans >= 2);
    // Edges and goals changed at every re-plan: each one recompiled.
    assert_eq!(r.session_replans, 0);
}

#[test]
fn issue14_missing_remote_ends_with_the_tv_on_through_its_button() {
    let (r, sim) = run_world(
        "living_room_t4_remote_missing_use_button.json",
        SimConfig::default(),
    );
    print(&r);
    assert!(r.success, "{:?}", r.reason);
    assert_eq!(r.first_plan[1], "(pick-up remote near-remote)");
    let grasp = &r.timeline[1];
    assert_eq!(grasp.observation.missing, ["remote"]);
    assert!(
        grasp.update.iter().any(|u| u == "remote marked missing"),
        "{:?}",
        grasp.update
    );
    // The robot stays where it stood when the remote was found missing:
    // the re-plan starts from the remote's place, not from `start`.
    assert_eq!(
        grasp.replan_steps.first().map(String::as_str),
        Some("(navigate near-remote near-tv)"),
        "{:?}",
        grasp.replan_steps
    );
    let last = r.timeline.last().unwrap();
    assert_eq!(last.call.part.as_deref(), Some("tv_power_button"));
    assert_eq!(sim.truth().node("tv").unwrap().state.power, Some(OnOff::On));
    assert!(r.belief.edges.iter().all(|e| e.object1.id != "remote"));
}

#[test]
fn issue14_a_stuck_door_opens_on_the_second_pull_within_the_retry_budget() {
    let (r, _) = run_world("kitchen_t1_stuck_fridge_door.json", SimConfig::default());
    assert!(r.success);
    let pulls: Vec<bool> = r
        .timeline
        .iter()
        .filter(|t| t.call.skill == "pull")
        .map(|t| t.outcome == momagraph_skills::Status::Success)
        .collect();
    assert_eq!(pulls, [false, true]);
    // Only a failed attempt changed: the re-plan went through the session.
    assert_eq!((r.replans, r.session_replans), (1, 1));
    let replan = r.timeline[1].replan.as_deref().unwrap();
    assert!(
        replan.starts_with("re-planned through the session"),
        "{replan}"
    );
}

#[test]
fn repeated_failure_ends_in_a_safe_stop_that_says_why() {
    let wpath = root().join("examples/worlds/kitchen_t1_stuck_fridge_door.json");
    let text = std::fs::read_to_string(&wpath)
        .unwrap()
        .replace(r#""stuck": 1"#, r#""stuck": 9"#);
    let world = World::parse(&text, "stuck9.json").unwrap();
    let belief =
        load_graph(root().join("examples/graphs/kitchen_t1_open_fridge_handle.json")).unwrap();
    let mut sim = Simulator::new(world, SimConfig::default());
    let cfg = RunConfig {
        max_retries: 2,
        ..RunConfig::default()
    };
    let r = run(belief, "fridge", &mut sim, &cfg).unwrap();
    assert!(!r.success);
    let why = r.reason.unwrap();
    assert!(
        why.contains("gave up on e1 after 3 failed attempts"),
        "{why}"
    );
    assert_eq!(
        r.timeline.iter().filter(|t| t.call.skill == "pull").count(),
        3
    );
}

#[test]
fn the_same_seed_gives_the_same_run_and_failures_are_injected() {
    let cfg = SimConfig {
        seed: 7,
        fail_rate: 0.3,
        ..SimConfig::default()
    };
    let (a, _) = run_world("living_room_t3_watch_tv_power_strip.json", cfg);
    let (b, _) = run_world("living_room_t3_watch_tv_power_strip.json", cfg);
    assert_eq!(
        serde_json::to_value(&a).unwrap(),
        serde_json::to_value(&b).unwrap()
    );
    let failed = a
        .timeline
        .iter()
        .filter(|t| t.outcome != momagraph_skills::Status::Success)
        .count();
    assert!(
        failed > 0,
        "fail rate 0.3 injected nothing in {} steps",
        a.steps
    );
}

#[test]
fn bad_world_files_are_errors_with_their_json_path() {
    let belief =
        load_graph(root().join("examples/graphs/kitchen_t1_open_fridge_handle.json")).unwrap();
    let text =
        std::fs::read_to_string(root().join("examples/worlds/kitchen_t1_open_fridge_handle.json"))
            .unwrap();
    // A world that calls the belief's handle a knob.
    let w = World::parse(
        &text.replacen(r#""label": "handle""#, r#""label": "knob""#, 1),
        "w.json",
    )
    .unwrap();
    let e = w.check_against(&belief).unwrap_err();
    assert_eq!(e.code(), "world-contradicts-belief");
    assert_eq!(e.diagnostics()[0].path, "nodes[1].label", "{e}");
    // A malformed sim key.
    let bad = text.replacen(
        r#""kind": "object","#,
        r#""kind": "object", "sim": {"stuck": "yes"},"#,
        1,
    );
    let e = World::parse(&bad, "w.json").unwrap_err();
    assert_eq!(e.diagnostics()[0].path, "nodes[0].sim.stuck", "{e}");
    // Broken JSON.
    let e = World::parse("{\"nodes\": [", "w.json").unwrap_err();
    assert_eq!(e.code(), "unreadable-world");
    // A hypothesis in a world.
    let hyp = text.replacen(
        r#""is_touching": true"#,
        r#""is_touching": true, "hypothesis": true, "confidence": 0.5"#,
        1,
    );
    let e = World::parse(&hyp, "w.json").unwrap_err();
    assert_eq!(e.diagnostics()[0].path, "edges[0].hypothesis", "{e}");
}
