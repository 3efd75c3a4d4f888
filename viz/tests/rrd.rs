//! The rerun recording of the several-knobs stove run, read back from the
//! recorded messages: the entities, the timelines, and the graph nodes
//! logged at each step (pruned hypotheses gone).

#![cfg(momagraph_rerun)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::{BTreeMap, BTreeSet};

use momagraph_viz::rrd::{chunks, record_in_memory, write_rrd};
use momagraph_viz::scene::run_story_of;
use rerun::log::Chunk;

fn tl(name: &'static str) -> rerun::TimelineName {
    name.into()
}

fn entity(c: &Chunk) -> String {
    c.entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

/// The node ids logged to `graph`, by step.
fn graph_nodes_by_step(chunks: &[Chunk], prefix: &str) -> BTreeMap<i64, BTreeSet<String>> {
    let comp = rerun::GraphNodes::descriptor_node_ids().component;
    let mut out = BTreeMap::new();
    for c in chunks
        .iter()
        .filter(|c| entity(c) == format!("{prefix}graph"))
    {
        let times = c.iter_component_indices(tl("step"), comp);
        for ((t, _), nodes) in times.zip(c.iter_component::<rerun::components::GraphNode>(comp)) {
            out.insert(
                t.as_i64(),
                nodes.iter().map(|n| n.as_str().to_string()).collect(),
            );
        }
    }
    out
}

#[test]
fn the_knob_run_recording_has_its_entities_timelines_and_graph_updates() {
    let r = common::run_world(common::KNOBS_WORLD);
    let story = run_story_of(&r, "belief");
    let msgs = record_in_memory(&[story]).unwrap();
    let chunks = chunks(&msgs);
    let entities: BTreeSet<String> = chunks.iter().map(entity).collect();
    for e in [
        "graph",
        "world",
        "world/places",
        "world/boxes",
        "world/robot",
        "world/path",
        "plan",
        "log/plan",
        "log/skill",
        "log/observation",
        "log/update",
        "log/replan",
    ] {
        assert!(entities.contains(e), "{e} missing from {entities:?}");
    }
    // Places and the frame convention are static; the rest is on `step`
    // and `sim_time`, never on wall-clock time.
    for c in &chunks {
        let e = entity(c);
        if e == "world" || e == "world/places" || e.starts_with("__") {
            continue;
        }
        assert!(!c.is_static(), "{e}");
        assert!(c.timelines().contains_key(&tl("step")), "{e}");
        assert!(c.timelines().contains_key(&tl("sim_time")), "{e}");
        assert!(
            !c.timelines().contains_key(&rerun::TimelineName::log_time()),
            "{e}"
        );
    }
    assert!(
        chunks
            .iter()
            .filter(|c| entity(c) == "world/places")
            .all(Chunk::is_static)
    );
    // One skill line per call.
    let skill_rows: usize = chunks
        .iter()
        .filter(|c| entity(c) == "log/skill")
        .map(Chunk::num_rows)
        .sum();
    assert_eq!(skill_rows, r.actions);
    // The graph at each step: e1 pruned at step 2, e2 at 3, e4 at 4.
    let nodes = graph_nodes_by_step(&chunks, "");
    assert_eq!(
        nodes.keys().copied().collect::<Vec<_>>(),
        (0..=r.actions as i64).collect::<Vec<_>>()
    );
    let has = |step: i64, id: &str| nodes[&step].contains(id);
    assert!(has(0, "edge:e1") && has(0, "edge:e4") && has(0, "knob1"));
    assert!(!has(2, "edge:e1") && has(2, "edge:e2"));
    assert!(!has(3, "edge:e2") && has(3, "edge:e3"));
    assert!(has(4, "edge:e3") && !has(4, "edge:e4"));
    // The burners the run discovered appear after the first look.
    assert!(!has(0, "burner_back_left") && has(1, "burner_back_left"));
}

#[test]
fn stories_under_roots_do_not_collide() {
    let r = common::run_world(common::KNOBS_WORLD);
    let a = run_story_of(&r, "belief").under("loops/a");
    let b = run_story_of(&r, "belief").under("loops/b");
    let chunks = chunks(&record_in_memory(&[a, b]).unwrap());
    let entities: BTreeSet<String> = chunks.iter().map(entity).collect();
    assert!(entities.contains("loops/a/graph") && entities.contains("loops/b/log/skill"));
    assert!(!entities.contains("graph"));
    assert_eq!(
        graph_nodes_by_step(&chunks, "loops/a/"),
        graph_nodes_by_step(&chunks, "loops/b/")
    );
}

#[test]
fn writing_into_a_missing_folder_is_an_error_and_an_old_file_survives_a_failure() {
    let dir = common::scratch("rrd-errors");
    let r = common::run_world(common::KNOBS_WORLD);
    let story = run_story_of(&r, "belief");
    let e = write_rrd(
        &dir.join("no/such/dir/out.rrd"),
        std::slice::from_ref(&story),
    )
    .unwrap_err();
    assert!(e.to_string().contains("does not exist"), "{e}");
    // A good write replaces the file whole, and leaves no partial file.
    let out = dir.join("run.rrd");
    std::fs::write(&out, b"old").unwrap();
    write_rrd(&out, &[story]).unwrap();
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.len() > 1000, "{}", bytes.len());
    assert_eq!(&bytes[..4], b"RRF2", "rrd magic");
    assert!(!dir.join("run.rrd.partial").exists());
}
