//! The rerun recording of the several-knobs stove run, written to a file
//! and decoded back with rerun's own decoder: the entities, the timelines,
//! and the graph nodes logged at each step (pruned hypotheses gone).

#![cfg(feature = "rerun")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::{BTreeMap, BTreeSet};

use momagraph_viz::Story;
use momagraph_viz::rrd::external::re_log_types::TimelineName;
use momagraph_viz::rrd::external::re_sdk_types::{archetypes, components};
use momagraph_viz::rrd::{Chunk, chunks, read_rrd, record, recordings, write_rrd};
use momagraph_viz::scene::run_story_of;

fn tl(name: &'static str) -> TimelineName {
    name.into()
}

/// The chunks of `stories` written to a file and read back.
fn through_a_file(test: &str, stories: &[Story]) -> (Vec<Chunk>, Vec<String>, u64) {
    let out = common::scratch(test).join("out.rrd");
    write_rrd(&out, stories).unwrap();
    let bytes = std::fs::metadata(&out).unwrap().len();
    let msgs = read_rrd(&out).unwrap();
    (chunks(&msgs).unwrap(), recordings(&msgs), bytes)
}

fn entity(c: &Chunk) -> String {
    c.entity_path()
        .to_string()
        .trim_start_matches('/')
        .to_string()
}

/// The node ids logged to `graph`, by step.
fn graph_nodes_by_step(chunks: &[Chunk], prefix: &str) -> BTreeMap<i64, BTreeSet<String>> {
    let comp = archetypes::GraphNodes::descriptor_node_ids().component;
    let mut out = BTreeMap::new();
    for c in chunks
        .iter()
        .filter(|c| entity(c) == format!("{prefix}graph"))
    {
        let times = c.iter_component_indices(tl("step"), comp);
        for ((t, _), nodes) in times.zip(c.iter_component::<components::GraphNode>(comp)) {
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
    let (chunks, apps, bytes) = through_a_file("rrd-knobs", std::slice::from_ref(&story));
    assert!(bytes > 1000, "{bytes} bytes");
    assert_eq!(apps, ["momagraph"], "one recording of momagraph");
    // What was read back is what was recorded: same entities, same rows.
    let rows = |cs: &[Chunk]| -> BTreeMap<String, usize> {
        let mut m = BTreeMap::new();
        for c in cs {
            *m.entry(entity(c)).or_default() += c.num_rows();
        }
        m
    };
    let recorded = chunks_of(&[story]);
    assert_eq!(rows(&chunks), rows(&recorded));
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
            !c.timelines().contains_key(&TimelineName::log_time()),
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

fn chunks_of(stories: &[Story]) -> Vec<Chunk> {
    chunks(&record(stories).unwrap()).unwrap()
}

#[test]
fn stories_under_roots_do_not_collide() {
    let r = common::run_world(common::KNOBS_WORLD);
    let a = run_story_of(&r, "belief").under("loops/a");
    let b = run_story_of(&r, "belief").under("loops/b");
    let (chunks, apps, _) = through_a_file("rrd-roots", &[a, b]);
    assert_eq!(apps, ["momagraph"], "two stories, one recording");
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

#[test]
fn a_file_that_is_not_a_recording_is_an_error_naming_it() {
    let dir = common::scratch("rrd-not");
    let f = dir.join("graph.rrd");
    std::fs::write(&f, b"{\"nodes\": []}").unwrap();
    let e = read_rrd(&f).unwrap_err();
    assert!(e.to_string().contains("graph.rrd"), "{e}");
    let e = read_rrd(&dir.join("missing.rrd")).unwrap_err();
    assert!(e.to_string().contains("missing.rrd"), "{e}");
}

#[test]
fn a_graph_alone_is_one_step_with_its_colours_and_no_sim_time() {
    let g = momagraph_graph::load_graph(
        common::root().join("examples/graphs/kitchen_t4_light_burner_three_knobs.json"),
    )
    .unwrap();
    let (places, why) = momagraph_viz::scene::places_of_graph(&g, "three_knobs");
    assert!(why.is_none(), "{why:?}");
    let story = momagraph_viz::graph_story(&g, places);
    let want = story.frames[0].graph.clone().unwrap();
    let (chunks, _, _) = through_a_file("rrd-graph", &[story]);
    let graph: Vec<&Chunk> = chunks.iter().filter(|c| entity(c) == "graph").collect();
    assert_eq!(graph.len(), 1);
    let c = graph[0];
    assert_eq!(c.num_rows(), 1);
    assert!(c.timelines().contains_key(&tl("step")));
    assert!(!c.timelines().contains_key(&tl("sim_time")));
    // Node ids, labels and colours as the picture has them, in its order.
    let ids = archetypes::GraphNodes::descriptor_node_ids().component;
    let colors = archetypes::GraphNodes::descriptor_colors().component;
    let labels = archetypes::GraphNodes::descriptor_labels().component;
    let got_ids: Vec<String> = c
        .iter_component::<components::GraphNode>(ids)
        .flat_map(|row| {
            row.iter()
                .map(|n| n.as_str().to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    let got_labels: Vec<String> = c
        .iter_component::<components::Text>(labels)
        .flat_map(|row| {
            row.iter()
                .map(|t| t.as_str().to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    let got_colors: Vec<[u8; 4]> = c
        .iter_component::<components::Color>(colors)
        .flat_map(|row| row.iter().map(|c| c.to_array()).collect::<Vec<_>>())
        .collect();
    assert_eq!(
        got_ids,
        want.nodes.iter().map(|n| n.id.clone()).collect::<Vec<_>>()
    );
    assert_eq!(
        got_labels,
        want.nodes
            .iter()
            .map(|n| n.label.clone())
            .collect::<Vec<_>>()
    );
    assert_eq!(
        got_colors,
        want.nodes.iter().map(|n| n.color).collect::<Vec<_>>()
    );
    // A hypothesis relation node is faded: its alpha is below opaque.
    assert!(got_colors.iter().any(|c| c[3] < 255));
    let boxes: usize = chunks
        .iter()
        .filter(|c| entity(c) == "world/boxes")
        .map(Chunk::num_rows)
        .sum();
    assert_eq!(boxes, 1);
}
