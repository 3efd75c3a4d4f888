//! What the pictures of a graph, a plan and the several-knobs stove run
//! show: relation nodes coloured by relation and faded by confidence,
//! hypotheses that disappear when pruned, states that change colour, the
//! robot's path and the log of calls, observations, updates and re-plans.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use momagraph_graph::FunctionalRelation;
use momagraph_graph::load_graph;
use momagraph_viz::scene::{
    ACTIVE, Channel, INACTIVE, Level, MISSING, Role, confidence_alpha, graph_picture,
    places_of_graph, relation_color, relation_node_id, run_story_of,
};

#[test]
fn a_graph_picture_has_a_relation_node_per_functional_edge_and_arrows_to_wholes() {
    let g =
        load_graph(common::root().join("examples/graphs/kitchen_t4_light_burner_three_knobs.json"))
            .unwrap();
    let p = graph_picture(&g, &[]);
    let functional = g.edges.iter().filter(|e| e.functional.is_some()).count();
    let relations: Vec<_> = p
        .nodes
        .iter()
        .filter(|n| n.role == Role::Relation)
        .collect();
    assert_eq!(relations.len(), functional);
    assert_eq!(p.nodes.len(), g.nodes.len() + functional);
    for e in g.edges.iter().filter(|e| e.functional.is_some()) {
        let id = relation_node_id(&e.relation_id);
        let n = p.node(&id).unwrap();
        // Labelled and coloured by relation; hypotheses faded and marked.
        let f = e.functional.unwrap();
        assert!(n.label.starts_with(f.as_str()), "{}", n.label);
        assert_eq!(n.color[..3], relation_color(f)[..3]);
        assert!(e.hypothesis, "the three knobs are hypotheses");
        assert!(n.label.contains('?'), "{}", n.label);
        assert!(n.label.contains(&format!("{:.2}", e.confidence.unwrap())));
        assert_eq!(n.color[3], confidence_alpha(e.confidence));
        assert!(n.color[3] < 255);
        // Trigger -> relation -> affected.
        assert!(p.edges.contains(&(e.object1.id.clone(), id.clone())));
        assert!(p.edges.contains(&(id.clone(), e.object2.id.clone())));
    }
    // Each part points at its whole.
    for n in g.nodes.iter().filter(|n| n.part_of.is_some()) {
        assert!(
            p.edges
                .contains(&(n.id.clone(), n.part_of.clone().unwrap()))
        );
    }
    // More confidence, more opaque.
    assert!(confidence_alpha(Some(0.6)) > confidence_alpha(Some(0.2)));
    // The burner is off: drawn inactive, its state in the label.
    let b = p.node("burner_front_left").unwrap();
    assert_eq!(b.color, INACTIVE);
    assert!(b.label.contains("power=off"), "{}", b.label);
}

#[test]
fn the_knob_run_story_shows_pruned_hypotheses_recoloured_states_and_replans() {
    let r = common::run_world(common::KNOBS_WORLD);
    assert!(r.success);
    let s = run_story_of(&r, "belief");
    assert_eq!(s.timeline, "step");
    assert_eq!(s.frames.len(), r.timeline.len() + 1);
    let idx: Vec<i64> = s.frames.iter().map(|f| f.index).collect();
    assert_eq!(idx, (0..=r.timeline.len() as i64).collect::<Vec<_>>());
    let graph = |k: usize| s.frames[k].graph.as_ref().unwrap();
    let has = |k: usize, id: &str| graph(k).node(id).is_some();
    // Frame 0: the four knob hypotheses, most likely most opaque.
    for e in ["e1", "e2", "e3", "e4"] {
        assert!(has(0, &relation_node_id(e)), "{e} at the start");
    }
    let alpha = |k: usize, e: &str| graph(k).node(&relation_node_id(e)).unwrap().color[3];
    assert!(alpha(0, "e1") > alpha(0, "e2") && alpha(0, "e2") > alpha(0, "e3"));
    // Step 2 tried knob1: e1 pruned, gone from the picture from then on.
    assert!(!has(2, &relation_node_id("e1")));
    assert!(has(2, &relation_node_id("e2")));
    // Step 3 tried knob2: e2 gone too.
    assert!(!has(3, &relation_node_id("e2")));
    // Step 4 confirmed e3 (opaque, no `?`) and pruned e4.
    let e3 = graph(4).node(&relation_node_id("e3")).unwrap();
    assert_eq!(e3.color[3], 255);
    assert_eq!(e3.label, "adjust");
    assert!(!has(4, &relation_node_id("e4")));
    // The burner the wrong knob lit: on at step 2, off again at the end.
    assert_eq!(graph(2).node("burner_back_left").unwrap().color, ACTIVE);
    let last = s.frames.len() - 1;
    assert_eq!(
        graph(last).node("burner_back_left").unwrap().color,
        INACTIVE
    );
    // The named burner: off at the start, on from step 4.
    assert_eq!(graph(0).node("burner_front_left").unwrap().color, INACTIVE);
    assert_eq!(graph(4).node("burner_front_left").unwrap().color, ACTIVE);
    // The step's nodes are drawn larger.
    let k1 = |k: usize| graph(k).node("knob1").unwrap().radius;
    assert!(k1(2) > k1(3));
    // The learned edge knob1 -> burner_back_left is drawn, coloured adjust.
    let t1 = graph(2).node(&relation_node_id("t1")).unwrap();
    assert_eq!(t1.color, relation_color(FunctionalRelation::Adjust));
    // Log: one skill line per call, the re-plans after steps 2 and 3.
    let lines = |c: Channel| -> Vec<(usize, &str)> {
        s.frames
            .iter()
            .enumerate()
            .flat_map(|(k, f)| {
                f.log
                    .iter()
                    .filter(move |l| l.channel == c)
                    .map(move |l| (k, l.text.as_str()))
            })
            .collect()
    };
    let skills = lines(Channel::Skill);
    assert_eq!(skills.len(), r.actions);
    assert!(skills[1].1.contains("rotate knob1"), "{skills:?}");
    let replans: Vec<usize> = lines(Channel::Replan)
        .into_iter()
        .filter(|(_, t)| t.starts_with("re-planned"))
        .map(|(k, _)| k)
        .collect();
    assert_eq!(replans, [2, 3]);
    assert!(
        lines(Channel::Observation)
            .iter()
            .any(|(k, t)| *k == 2 && t.contains("knob1 adjust burner_back_left"))
    );
    assert!(
        lines(Channel::Update)
            .iter()
            .any(|(k, t)| *k == 2 && t.contains("e1 removed"))
    );
    // Divergence is a warning.
    assert!(s.frames[2].log.iter().any(|l| l.level == Level::Warn));
    // The plan document follows the re-plan.
    assert!(s.frames[2].plan.as_ref().unwrap().contains("knob2"));
    // The robot walks from the start to the stove's place.
    let (places, why) = places_of_graph(&r.initial, "belief");
    assert!(why.is_none(), "{why:?}");
    let stove = places
        .iter()
        .find(|p| p.name == "near-burner-front-left")
        .unwrap();
    assert_eq!(s.frames[0].robot, Some([0.0, 0.0, 0.0]));
    assert_eq!(s.frames[1].robot, Some(stove.center));
    assert_eq!(
        s.frames[1].path.as_ref().unwrap(),
        &vec![[0.0, 0.0, 0.0], stove.center]
    );
    // No node is missing in this run.
    assert!(s.frames.iter().all(|f| {
        f.graph
            .as_ref()
            .unwrap()
            .nodes
            .iter()
            .all(|n| n.color != MISSING)
    }));
}

#[test]
fn a_missing_remote_is_drawn_missing() {
    let r = common::run_world("living_room_t4_remote_missing_use_button.json");
    let s = run_story_of(&r, "belief");
    let missing_at = s.frames.iter().position(|f| {
        f.graph
            .as_ref()
            .unwrap()
            .nodes
            .iter()
            .any(|n| n.color == MISSING && n.label.contains("[missing]"))
    });
    assert!(missing_at.is_some_and(|k| k > 0), "{missing_at:?}");
    assert!(
        s.frames
            .iter()
            .flat_map(|f| &f.log)
            .any(|l| l.channel == Channel::Observation && l.text.starts_with("not found"))
    );
}
