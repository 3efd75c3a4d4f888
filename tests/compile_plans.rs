//! The paper's tasks give the expected plans; derived goals, errors and
//! property tests over generated graphs whose goal is achievable.
//!
//! Plans come from the planner's optimal `astar-lmcut`
//! (`compile_common::optimal_plan`) and are checked by an independent
//! replay on the lifted PDDL (`compile_common::replay`). Fast Downward, when
//! installed, solves every example graph with the same optimal cost.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod compile_common;

use std::path::PathBuf;

use compile_common::{optimal_cost, optimal_plan, replay, show, steps};
use momagraph::compiler::compile::{
    CompileError, CompileOptions, GoalError, compile, compile_with, map_back,
};
use momagraph::compiler::pddl::Requirement;
use momagraph::graph::json::{load_graph, parse_graph};
use momagraph::graph::*;

fn example(name: &str) -> TaskGraph {
    let p = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("examples/graphs")
    .join(name);
    load_graph(&p).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn plan_of(g: &TaskGraph) -> Vec<String> {
    let c = compile(g).unwrap();
    let found = optimal_plan(&c).expect("solvable");
    let cost = replay(&c.domain, &c.problem, &found.steps).expect("replay reaches the goal");
    assert_eq!(cost, found.cost, "replayed cost equals the search's cost");
    show(&found.steps)
}

#[test]
fn turn_on_the_tv_go_to_the_remote_pick_it_up_press_it_at_the_tv() {
    let g = example("living_room_t1_turn_on_tv_remote.json");
    assert_eq!(
        plan_of(&g),
        [
            "(navigate start near-remote)",
            "(pick-up remote near-remote)",
            // The remote lies in front of the TV: it works from there.
            "(remote-on remote tv near-remote)",
        ]
    );
}

#[test]
fn power_on_the_toaster_go_to_the_outlet_insert_the_plug_then_switch_on() {
    let g = example("kitchen_t2_power_on_toaster.json");
    assert_eq!(
        plan_of(&g),
        [
            "(navigate start near-outlet)",
            "(plug-in toaster outlet near-outlet)",
            "(switch-on toaster-lever toaster near-outlet)",
        ]
    );
}

#[test]
fn open_the_fridge_go_to_the_fridge_pull_the_handle() {
    let g = example("kitchen_t1_open_fridge_handle.json");
    assert_eq!(
        plan_of(&g),
        [
            "(navigate start near-fridge)",
            "(pull-open fridge-handle fridge near-fridge)"
        ]
    );
}

#[test]
fn the_tv_behind_a_power_strip_needs_the_strip_switched_on_and_the_tv_plugged_in() {
    let g = example("living_room_t3_watch_tv_power_strip.json");
    // Cost-optimal with the boxes' distances: fetch the remote on the way
    // (start → remote 17 dm, → strip 21 dm, → TV 9 dm), put it down to use
    // the hand, switch the strip on and plug the TV in (either order: power
    // reaches what is plugged into a strip when it is switched on), and
    // press the remote at the TV.
    let plan = plan_of(&g);
    assert_eq!(plan.len(), 9, "{plan:?}");
    assert_eq!(
        plan[..4],
        [
            "(navigate start near-remote)",
            "(pick-up remote near-remote)",
            "(navigate near-remote near-power-strip)",
            "(put-down remote near-power-strip)",
        ]
    );
    let mut middle = plan[4..6].to_vec();
    middle.sort();
    assert_eq!(
        middle,
        [
            "(plug-in tv power-strip near-power-strip)",
            "(switch-on strip-switch power-strip near-power-strip)",
        ]
    );
    assert_eq!(
        plan[6..],
        [
            "(pick-up remote near-power-strip)",
            "(navigate near-power-strip near-tv)",
            "(remote-on remote tv near-tv)",
        ]
    );
}

#[test]
fn fill_the_bathtub_closes_the_drain_and_opens_the_faucet() {
    let g = example("bathroom_t2_fill_bathtub.json");
    let plan = plan_of(&g);
    let close = plan
        .iter()
        .position(|s| s.starts_with("(close-drain drain-button drain"));
    let water = plan
        .iter()
        .position(|s| s.starts_with("(turn-on-water faucet-handle faucet"));
    assert!(close.is_some() && water.is_some(), "{plan:?}");
    assert!(close < water, "the drain is closed first: {plan:?}");
}

#[test]
fn filling_turns_the_water_on_only_while_the_drain_is_closed() {
    let c = compile(&example("bathroom_t2_fill_bathtub.json")).unwrap();
    let domain = c.domain_text();
    assert!(domain.contains("(drain-closed ?d)"), "{domain}");
    assert!(c.problem_text().contains("(fills faucet drain)"));
    assert!(c.trace.goal.facts.iter().any(|f| f == "(filled drain)"));
    // The water already running into an open drain does not fill the tub:
    // turn it off, close the drain, turn it on again.
    let mut g = example("bathroom_t2_fill_bathtub.json");
    let faucet = g.nodes.iter_mut().find(|n| n.id == "faucet").unwrap();
    faucet.state.water = Some(OnOff::On);
    let plan = plan_of(&g);
    let last = plan.last().unwrap();
    assert!(
        last.starts_with("(turn-on-water faucet-handle faucet drain"),
        "{plan:?}"
    );
}

#[test]
fn make_coffee_puts_the_cup_and_the_water_in_before_brewing() {
    let g = example("kitchen_t3_make_coffee.json");
    let c = compile(&g).unwrap();
    let problem = c.problem_text();
    assert!(
        problem.contains("(needs-paired coffee-machine water-bottle water-tank)"),
        "{problem}"
    );
    assert!(
        problem.contains("(needs-paired coffee-machine cup coffee-machine)"),
        "{problem}"
    );
    let plan = plan_of(&g);
    let at = |p: &str| plan.iter().position(|s| s.starts_with(p));
    let cup = at("(place-on cup coffee-machine");
    let water = at("(place-on water-bottle water-tank");
    let brew = at("(press-start brew-button coffee-machine");
    assert!(
        cup.is_some() && water.is_some() && brew.is_some(),
        "{plan:?}"
    );
    assert!(cup < brew && water < brew, "{plan:?}");
}

/// A coffee machine whose start needs the cup under its spout, and a
/// toaster started by a button of its own, both through `press-start`.
const COFFEE_AND_TOAST: &str = r#"{"task_instruction": "Make coffee.",
  "nodes": [{"id": "coffee_machine", "label": "coffee machine", "state": {"power": "off"}},
            {"id": "brew_button", "label": "button", "part_of": "coffee_machine"},
            {"id": "cup", "label": "cup"},
            {"id": "toaster", "label": "toaster", "state": {"power": "off"}},
            {"id": "toast_button", "label": "button", "part_of": "toaster"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "activate",
             "object1": {"id": "brew_button", "label": "button"}, "object2": {"id": "coffee_machine", "label": "coffee machine"},
             "spatial_relations": ["touching"], "is_touching": true},
            {"relation_id": "e2", "functional_relationship": "pair_with",
             "object1": {"id": "cup", "label": "cup"}, "object2": {"id": "coffee_machine", "label": "coffee machine"},
             "spatial_relations": ["far"], "is_touching": false},
            {"relation_id": "e3", "functional_relationship": "activate",
             "object1": {"id": "toast_button", "label": "button"}, "object2": {"id": "toaster", "label": "toaster"},
             "spatial_relations": ["touching"], "is_touching": true}],
  "goal": [{"node": "coffee_machine", "state": {"power": "on"}}]}"#;

#[test]
fn a_start_shared_by_devices_with_and_without_pairings_needs_them_per_device() {
    let g = parse_graph(COFFEE_AND_TOAST).unwrap();
    let c = compile(&g).unwrap();
    let problem = c.problem_text();
    assert!(
        problem.contains("(needs-paired coffee-machine cup coffee-machine)"),
        "{problem}"
    );
    assert!(!problem.contains("(needs-paired toaster"), "{problem}");
    // The coffee machine starts only once the cup is under its spout.
    let plan = plan_of(&g);
    let at = |p: &str| plan.iter().position(|s| s.starts_with(p));
    let cup = at("(place-on cup coffee-machine");
    let brew = at("(press-start brew-button coffee-machine");
    assert!(cup.is_some() && brew.is_some() && cup < brew, "{plan:?}");
    let skip = steps(&[
        "(navigate start near-coffee-machine)",
        "(press-start brew-button coffee-machine near-coffee-machine)",
    ]);
    assert!(replay(&c.domain, &c.problem, &skip).is_err());
    // The toaster, started by the same schema, needs no cup.
    let mut toast = g.clone();
    toast.goal.as_mut().unwrap()[0].node = "toaster".into();
    toast.goal.as_mut().unwrap().push(GoalSpec {
        node: "coffee_machine".into(),
        state: NodeState {
            power: Some(OnOff::On),
            ..NodeState::default()
        },
    });
    let plan = plan_of(&toast);
    let toast_at = plan
        .iter()
        .position(|s| s.starts_with("(press-start toast-button toaster"));
    assert!(toast_at.is_some(), "{plan:?}");
    let only_toast = {
        let mut g = toast.clone();
        g.goal.as_mut().unwrap().pop();
        plan_of(&g)
    };
    assert_eq!(
        only_toast,
        [
            "(navigate start near-toaster)",
            "(press-start toast-button toaster near-toaster)"
        ]
    );
}

#[test]
fn switching_a_power_strip_on_powers_what_is_already_plugged_into_it() {
    let g = example("living_room_t3_watch_tv_power_strip.json");
    let c = compile(&g).unwrap();
    // Plug the TV into the dead strip first, then switch the strip on, then
    // the TV: no second plug-in.
    let plan = steps(&[
        "(navigate start near-power-strip)",
        "(plug-in tv power-strip near-power-strip)",
        "(switch-on strip-switch power-strip near-power-strip)",
        "(navigate near-power-strip near-remote)",
        "(pick-up remote near-remote)",
        "(remote-on remote tv near-remote)",
    ]);
    replay(&c.domain, &c.problem, &plan).unwrap();
    // The strip switched off again takes the power away.
    let off = steps(&[
        "(navigate start near-power-strip)",
        "(switch-on strip-switch power-strip near-power-strip)",
        "(plug-in tv power-strip near-power-strip)",
        "(switch-off strip-switch power-strip near-power-strip)",
        "(navigate near-power-strip near-remote)",
        "(pick-up remote near-remote)",
        "(remote-on remote tv near-remote)",
    ]);
    let e = replay(&c.domain, &c.problem, &off).unwrap_err();
    assert!(e.starts_with("step 6: precondition of (remote-on"), "{e}");
    // The TV already plugged into the dead strip: the optimal plan switches
    // the strip on and never plugs the TV in again.
    let mut plugged = g.clone();
    plugged
        .nodes
        .iter_mut()
        .find(|n| n.id == "tv")
        .unwrap()
        .state
        .plugged = Some(true);
    let plan = plan_of(&plugged);
    assert!(
        plan.iter()
            .any(|s| s.starts_with("(switch-on strip-switch power-strip")),
        "{plan:?}"
    );
    assert!(!plan.iter().any(|s| s.starts_with("(plug-in")), "{plan:?}");
    // A strip that is on but not plugged in: plugging it in powers the TV
    // already plugged into it.
    let mut unplugged = plugged.clone();
    let strip = unplugged
        .nodes
        .iter_mut()
        .find(|n| n.id == "power_strip")
        .unwrap();
    strip.state.plugged = Some(false);
    strip.state.power = Some(OnOff::On);
    let plan = plan_of(&unplugged);
    assert!(
        plan.iter()
            .any(|s| s.starts_with("(plug-in power-strip outlet")),
        "{plan:?}"
    );
    assert!(
        !plan.iter().any(|s| s.starts_with("(plug-in tv")),
        "{plan:?}"
    );
}

#[test]
fn turning_a_lit_burner_down_to_low_needs_the_knob() {
    let g = example("kitchen_t2_cover_pot_and_simmer.json");
    let c = compile(&g).unwrap();
    assert_eq!(
        c.trace.goal.facts,
        [
            "(lit burner-front-right)",
            "(setting burner-front-right low)"
        ]
    );
    let plan = plan_of(&g);
    assert!(
        plan.iter()
            .any(|s| s.starts_with("(rotate-knob knob4 burner-front-right high low")),
        "{plan:?}"
    );
}

/// A burner that is off, its knob, and a goal with a power and a setting.
const BURNER: &str = r#"{"task_instruction": "Put the burner on low.",
  "nodes": [{"id": "burner", "label": "burner", "state": {"power": "off", "setting": "off"}},
            {"id": "knob", "label": "knob"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "adjust",
             "object1": {"id": "knob", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
             "spatial_relations": ["close"], "is_touching": false}],
  "goal": [{"node": "burner", "state": {"power": "on", "setting": "low"}}]}"#;

#[test]
fn a_setting_level_is_a_fact_the_knob_changes_and_the_goal_checks() {
    let g = parse_graph(BURNER).unwrap();
    let c = compile(&g).unwrap();
    assert_eq!(c.trace.goal.facts, ["(lit burner)", "(setting burner low)"]);
    let problem = c.problem_text();
    for f in [
        "(setting burner off)",
        "(level-of burner off)",
        "(level-of burner low)",
    ] {
        assert!(problem.contains(f), "{f} in {problem}");
    }
    let mut plan = plan_of(&g);
    plan.sort();
    assert_eq!(
        plan,
        [
            "(light-burner knob burner near-burner)",
            "(navigate start near-burner)",
            "(rotate-knob knob burner off low near-burner)",
        ]
    );
    // Lit but left at its old level: the goal does not hold.
    let lit_only = steps(&[
        "(navigate start near-burner)",
        "(light-burner knob burner near-burner)",
    ]);
    assert!(replay(&c.domain, &c.problem, &lit_only).is_err());
    // Already on low: nothing to turn.
    let mut low = g.clone();
    low.nodes[0].state.setting = Some("Low".into());
    assert_eq!(
        plan_of(&low),
        [
            "(navigate start near-burner)",
            "(light-burner knob burner near-burner)"
        ]
    );
    // A thermostat value: 20C to 22C, names made PDDL-safe.
    let g = example("living_room_t1_adjust_thermostat.json");
    let plan = plan_of(&g);
    assert!(
        plan.last()
            .unwrap()
            .contains(" thermostat level-20c level-22c "),
        "{plan:?}"
    );
}

#[test]
fn a_pairing_goal_is_explicit_or_derived_from_the_instruction() {
    let g = example("kitchen_t3_make_coffee.json");
    // Explicit: "the cup under the coffee machine", in either order.
    for (node, key, partner) in [
        ("cup", "under", "coffee_machine"),
        ("coffee_machine", "paired_with", "cup"),
    ] {
        let mut g = g.clone();
        let mut state = NodeState::default();
        state
            .extra
            .insert(key.into(), serde_json::Value::String(partner.into()));
        g.goal = Some(vec![GoalSpec {
            node: node.into(),
            state,
        }]);
        let c = compile(&g).unwrap();
        assert_eq!(c.trace.goal.facts, ["(paired cup coffee-machine)"]);
        let plan = plan_of(&g);
        assert!(
            plan.last()
                .unwrap()
                .starts_with("(place-on cup coffee-machine"),
            "{plan:?}"
        );
    }
    // Derived, also as one clause of a compound instruction.
    let mut g = example("kitchen_t2_cover_pot_and_simmer.json");
    g.goal = None;
    g.task_instruction = "Cover the pot and light the burner.".into();
    let c = compile(&g).unwrap();
    assert!(
        c.trace.goal.facts.iter().any(|f| f == "(paired lid pot)") && c.trace.goal.facts.len() == 2,
        "{:?}",
        c.trace.goal.facts
    );
    assert!(
        c.trace
            .goal
            .derivation
            .contains("'cover' → put together lid with pot"),
        "{}",
        c.trace.goal.derivation
    );
    let plan = plan_of(&g);
    assert!(
        plan.iter().any(|s| s.starts_with("(place-on lid pot")),
        "{plan:?}"
    );
}

#[test]
fn boil_water_plugs_the_base_in_and_presses_the_kettle_switch() {
    let g = example("kitchen_t3_boil_clean_water.json");
    let c = compile(&g).unwrap();
    let problem = c.problem_text();
    assert!(
        problem.contains("(controls kettle-switch kettle)"),
        "{problem}"
    );
    assert!(!problem.contains("(controls kettle kettle)"), "{problem}");
    assert!(!problem.contains("(plugged kettle-base)"), "{problem}");
    let plan = plan_of(&g);
    let plug = plan
        .iter()
        .position(|s| s.starts_with("(plug-in kettle-base outlet"));
    let press = plan
        .iter()
        .position(|s| s.starts_with("(switch-on kettle-switch kettle"));
    assert!(
        plug.is_some() && press.is_some() && plug < press,
        "{plan:?}"
    );
}

#[test]
fn plan_steps_map_back_to_graph_nodes_and_q5_skills() {
    let g = example("living_room_t2_air_conditioner_remote.json");
    let c = compile(&g).unwrap();
    let found = optimal_plan(&c).unwrap();
    let mut skills = Vec::new();
    for (a, args) in &found.steps {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let m = map_back(&c.trace, a, &args).unwrap();
        skills.push(m.skill);
        if m.skill == "press" {
            assert_eq!(m.target.as_deref(), Some("air_conditioner"));
            assert_eq!(m.part.as_deref(), Some("ac_remote"));
            assert!(m.edge.is_some(), "{m:?}");
        }
        if m.skill == "grasp" {
            let pose = m.pose.expect("the remote's box");
            assert!(
                (pose.center[0] - g.node("ac_remote").unwrap().bbox.unwrap().center[0]).abs()
                    < 1e-9
            );
        }
    }
    assert_eq!(skills, ["navigate", "grasp", "press", "press"]);
    assert!(map_back(&c.trace, "fly", &[]).is_err());
    assert!(map_back(&c.trace, "navigate", &["start"]).is_err());
    assert!(map_back(&c.trace, "navigate", &["start", "moon"]).is_err());
}

#[test]
fn hypothesis_edges_are_usable_and_marked_with_their_confidence() {
    let g = example("kitchen_t4_light_burner_three_knobs.json");
    let c = compile(&g).unwrap();
    assert_eq!(c.trace.hypotheses.len(), 3);
    assert_eq!(c.trace.hypotheses[0].confidence, Some(0.5));
    assert_eq!(
        c.trace.hypotheses[0].fact,
        "(adjusts knob1 burner-front-left)"
    );
    let found = optimal_plan(&c).unwrap();
    let last = found.steps.last().unwrap();
    let args: Vec<&str> = last.1.iter().map(String::as_str).collect();
    let m = map_back(&c.trace, &last.0, &args).unwrap();
    assert!(m.hypothesis_confidence.is_some(), "{m:?}");
}

/// Two knobs that may light the burner: `knob_a` a hypothesis of
/// confidence `CA`, `knob_b` an edge of confidence `CB` (confirmed when
/// `HB` is false).
const TWO_KNOBS: &str = r#"{"task_instruction": "Light the burner.",
  "nodes": [{"id": "burner", "label": "burner", "state": {"power": "off"}},
            {"id": "knob_a", "label": "knob"}, {"id": "knob_b", "label": "knob"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "adjust",
             "object1": {"id": "knob_a", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
             "spatial_relations": ["close"], "is_touching": false, "hypothesis": true, "confidence": CA},
            {"relation_id": "e2", "functional_relationship": "adjust",
             "object1": {"id": "knob_b", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
             "spatial_relations": ["close"], "is_touching": false, "hypothesis": HB, "confidence": CB}]}"#;

#[test]
fn the_planner_prefers_the_more_confident_of_two_knobs() {
    let graph = |ca: &str, hb: &str, cb: &str| {
        parse_graph(
            &TWO_KNOBS
                .replace("CA", ca)
                .replace("HB", hb)
                .replace("CB", cb),
        )
        .unwrap()
    };
    // A hypothesis (0.3, listed first) against a confirmed edge.
    let g = graph("0.3", "false", "1.0");
    let c = compile(&g).unwrap();
    let problem = c.problem_text();
    assert!(
        problem.contains("(= (edge-cost knob-a burner) 8)"),
        "{problem}"
    );
    assert!(
        problem.contains("(= (edge-cost knob-b burner) 1)"),
        "{problem}"
    );
    assert!(
        c.domain_text()
            .contains("(increase (total-cost) (edge-cost ?k ?b))"),
        "{}",
        c.domain_text()
    );
    let plan = plan_of(&g);
    assert_eq!(
        plan.last().unwrap(),
        "(light-burner knob-b burner near-burner)"
    );
    // Two hypotheses: the more confident one (0.9 against 0.4).
    let plan = plan_of(&graph("0.4", "true", "0.9"));
    assert_eq!(
        plan.last().unwrap(),
        "(light-burner knob-b burner near-burner)"
    );
    let plan = plan_of(&graph("0.9", "true", "0.4"));
    assert_eq!(
        plan.last().unwrap(),
        "(light-burner knob-a burner near-burner)"
    );
    // The three-knob example: knob1 (0.5) over knob2 (0.3) and knob3 (0.2).
    let plan = plan_of(&example("kitchen_t4_light_burner_three_knobs.json"));
    assert!(
        plan.last().unwrap().starts_with("(light-burner knob1 "),
        "{plan:?}"
    );
}

#[test]
fn derived_goals_record_their_derivation() {
    let c = compile(&example("bedroom_t2_reading_light.json")).unwrap();
    assert_eq!(c.trace.goal.source, "derived");
    assert_eq!(c.trace.goal.facts, ["(closed curtain)", "(on lamp)"]);
    assert!(
        c.trace.goal.derivation.contains("compound instruction"),
        "{}",
        c.trace.goal.derivation
    );
    let c = compile(&example("bathroom_t1_drain_bathtub.json")).unwrap();
    assert_eq!(c.trace.goal.facts, ["(drain-open drain)"]);
    let c = compile(&example("living_room_t1_turn_off_ceiling_light.json")).unwrap();
    assert_eq!(c.trace.goal.facts, ["(off ceiling-light)"]);
    assert!(c.trace.goal.derivation.contains("turn ... off"));
}

const TV: &str = r#"{"task_instruction": "Turn on the TV.",
  "nodes": [{"id": "tv", "label": "tv"}, {"id": "remote", "label": "remote"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "control",
             "object1": {"id": "remote", "label": "remote"}, "object2": {"id": "tv", "label": "tv"},
             "spatial_relations": ["far"], "is_touching": false}]}"#;

#[test]
fn an_ungroundable_instruction_is_a_typed_error_naming_what_is_missing() {
    let g = parse_graph(&TV.replace("Turn on the TV.", "Open the window.")).unwrap();
    match compile(&g) {
        Err(CompileError::Goal(GoalError::Ungroundable { missing, .. })) => {
            assert!(missing.contains("no open_or_close edge"), "{missing}");
        }
        other => panic!("expected an ungroundable goal, got {other:?}"),
    }
    let mut g = parse_graph(TV).unwrap();
    g.edges.clear();
    let e = compile(&g).unwrap_err().to_string();
    assert!(
        e.contains(
            "no node can be switched on: no control, activate or power_by edge ends at a device"
        ),
        "{e}"
    );
    let g = parse_graph(&TV.replace("Turn on the TV.", "Look around.")).unwrap();
    assert!(matches!(
        compile(&g),
        Err(CompileError::Goal(GoalError::NoIntent { .. }))
    ));
}

#[test]
fn an_unreachable_explicit_goal_names_the_missing_link() {
    // The TV is far from the remote, and the remote is not in front of it:
    // the remote only works at the TV. Remove the TV from every place by
    // asking for a goal no action can reach: water from a TV.
    let mut g = parse_graph(TV).unwrap();
    g.goal = Some(vec![GoalSpec {
        node: "tv".into(),
        state: NodeState {
            water: Some(OnOff::On),
            ..NodeState::default()
        },
    }]);
    let e = compile(&g).unwrap_err().to_string();
    assert!(e.contains("goal (water-on tv) is unreachable"), "{e}");
    assert!(e.contains("no action adds (water-on"), "{e}");
}

#[test]
fn an_edge_naming_an_unknown_node_is_refused_with_its_path() {
    let mut g = parse_graph(TV).unwrap();
    g.edges[0].object2.id = "ghost".into();
    let e = compile(&g).unwrap_err();
    assert!(matches!(e, CompileError::UnknownNode { .. }));
    assert!(e.to_string().starts_with("edges[0].object2.id"), "{e}");
}

#[test]
fn unit_cost_without_boxes_and_distances_with_them() {
    let g = parse_graph(TV).unwrap();
    let c = compile(&g).unwrap();
    assert!(c.trace.unit_cost && c.problem.metric.is_none());
    let c = compile_with(
        &g,
        &CompileOptions {
            action_costs: Some(true),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!c.trace.unit_cost && c.problem.metric.is_some());
    let found = optimal_plan(&c).unwrap();
    // Unknown positions: default 30 dm per navigation; two navigations
    // (to the remote, then to the TV, where the remote works) and two
    // manipulation steps at cost 1.
    assert_eq!(found.cost, 62.0, "{:?}", show(&found.steps));
}

/// The example graphs, sorted.
fn example_files() -> Vec<PathBuf> {
    let dir = std::path::PathBuf::from(
        std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
    )
    .join("examples/graphs");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("examples/graphs")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

/// Every example graph: its optimal plan (the planner's A* with LM-cut)
/// replays on the lifted task with the planner's cost, that cost is the
/// optimum found by an independent uniform-cost search over lifted states,
/// and the plan without its last step does not reach the goal. The compiler's own verification
/// report is not trusted here: the replay shares no code with the compiler
/// or the planner.
#[test]
fn every_example_plan_replays_independently_with_its_cost() {
    let files = example_files();
    assert!(files.len() >= 60, "{} example graphs", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let c = compile(&load_graph(f).unwrap()).unwrap();
        let Some(found) = optimal_plan(&c) else {
            failures.push(format!("{name}: no plan"));
            continue;
        };
        // The optimum itself, from a search that shares nothing with the
        // planner: uniform-cost search over lifted states.
        match optimal_cost(&c.domain, &c.problem, 200_000) {
            Some(best) if (best - found.cost).abs() < 1e-6 => {}
            other => failures.push(format!(
                "{name}: lifted uniform-cost search gives {other:?}, astar-lmcut {}",
                found.cost
            )),
        }
        match replay(&c.domain, &c.problem, &found.steps) {
            Ok(cost) if (cost - found.cost).abs() < 1e-6 => {}
            Ok(cost) => failures.push(format!(
                "{name}: replay cost {cost}, planner {}",
                found.cost
            )),
            Err(e) => failures.push(format!("{name}: {e}")),
        }
        let mut short = found.steps.clone();
        if short.pop().is_some() && replay(&c.domain, &c.problem, &short).is_ok() {
            failures.push(format!(
                "{name}: the plan without its last step still reaches the goal"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[path = "../planner/tests/peers/venv.rs"]
mod venv;

/// The peer venv's Python and Fast Downward driver. The test that calls this
/// runs only with `cfg(momagraph_peers)` (see `build.rs`); a peer missing
/// then is a failure naming where it was looked for.
fn fast_downward_driver() -> (PathBuf, PathBuf) {
    venv::venv_dir()
        .and_then(|v| venv::fast_downward_in(&v))
        .unwrap_or_else(|| {
            panic!(
                "Fast Downward not found at {} (run scripts/peers.sh and set MOMAGRAPH_VENV)",
                venv::where_looked()
            )
        })
}

/// Solves a task with an optimal Fast Downward search, `astar(lmcut())`,
/// or `astar(blind())` when the domain has quantified preconditions or
/// conditional effects (Fast Downward's LM-cut supports neither, nor the
/// axioms its translator makes of universal preconditions); returns the
/// plan's steps and cost.
fn fast_downward(
    (python, fd): &(PathBuf, PathBuf),
    dir: &std::path::Path,
    adl: bool,
) -> (Vec<(String, Vec<String>)>, f64) {
    let out = std::process::Command::new(python)
        .arg(fd)
        .args(["--overall-time-limit", "300s"])
        .arg("--plan-file")
        .arg(dir.join("plan"))
        .arg(dir.join("domain.pddl"))
        .arg(dir.join("problem.pddl"))
        .arg("--search")
        .arg(if adl {
            "astar(blind())"
        } else {
            "astar(lmcut())"
        })
        .current_dir(dir)
        .output()
        .expect("run fast downward");
    assert!(
        out.status.success(),
        "{}: fast downward failed:\n{}\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("plan")).expect("plan file");
    let mut steps = Vec::new();
    let mut cost = None;
    for line in text.lines() {
        if let Some(c) = line.strip_prefix("; cost = ") {
            cost = c
                .split_whitespace()
                .next()
                .and_then(|x| x.parse::<f64>().ok());
        } else if let Some(s) = line.strip_prefix('(') {
            let mut w = s
                .trim_end_matches(')')
                .split_whitespace()
                .map(str::to_string);
            let a = w.next().unwrap();
            steps.push((a, w.collect()));
        }
    }
    (steps, cost.expect("cost line"))
}

#[test]
#[cfg_attr(
    not(momagraph_peers),
    ignore = "needs the peer venv: run scripts/peers.sh, set MOMAGRAPH_VENV"
)]
fn fast_downward_solves_every_example_with_our_optimal_cost() {
    let venv = fast_downward_driver();
    let files = example_files();
    assert!(files.len() >= 40, "{} example graphs", files.len());
    let base = std::env::temp_dir().join(format!("momagraph-compile-fd-{}", std::process::id()));
    let work: Vec<(PathBuf, PathBuf)> = files
        .iter()
        .map(|f| (f.clone(), base.join(f.file_stem().unwrap())))
        .collect();
    let failures = std::sync::Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                    let Some((f, dir)) = work.get(i) else { break };
                    let c = compile(&load_graph(f).unwrap()).unwrap();
                    c.write_to(dir).unwrap();
                    let ours = optimal_plan(&c).expect("our planner solves it");
                    let adl = c.domain.requirements.iter().any(|r| {
                        matches!(
                            r,
                            Requirement::UniversalPreconditions
                                | Requirement::ConditionalEffects
                                | Requirement::Adl
                        )
                    });
                    let (fd_steps, fd_cost) = fast_downward(&venv, dir, adl);
                    // FD's plan means the same on our side: the independent
                    // replay accepts it, with the cost FD reports.
                    let replayed = replay(&c.domain, &c.problem, &fd_steps);
                    let name = f.file_stem().unwrap().to_string_lossy().to_string();
                    match replayed {
                        Ok(cost) if cost == fd_cost && cost == ours.cost => {}
                        other => failures.lock().unwrap().push(format!(
                            "{name}: ours {} vs fast downward {fd_cost} (replay: {other:?})",
                            ours.cost
                        )),
                    }
                }
            });
        }
    });
    let _ = std::fs::remove_dir_all(&base);
    let failures = failures.into_inner().unwrap();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

mod props {
    //! Generated graphs whose goal is achievable by construction.
    use super::*;

    /// One task: a device with a trigger of some relation, maybe a power
    /// chain, maybe distractor nodes; the goal follows from the relation.
    #[derive(Debug, Clone)]
    pub struct Spec {
        pub kind: u8,
        pub far: bool,
        pub powered_by_outlet: bool,
        pub extra_devices: u8,
    }

    fn node(id: &str, label: &str, state: &str) -> String {
        format!(r#"{{"id": "{id}", "label": "{label}", "state": {{{state}}}}}"#)
    }

    fn edge(id: &str, rel: &str, a: &str, b: &str, far: bool) -> String {
        let sp = if far { r#"["far"]"# } else { r#"["close"]"# };
        format!(
            r#"{{"relation_id": "{id}", "functional_relationship": "{rel}", "object1": {{"id": "{a}", "label": "{a}"}}, "object2": {{"id": "{b}", "label": "{b}"}}, "spatial_relations": {sp}, "is_touching": false}}"#
        )
    }

    /// The graph JSON for a spec, with node ids prefixed by `p`.
    pub fn graph_json(s: &Spec, p: &str) -> String {
        let mut nodes = Vec::new();
        let mut edges = Vec::new();
        let (instr, goal) = match s.kind {
            0 => {
                nodes.push(node(&format!("{p}lamp"), "lamp", r#""power": "off""#));
                nodes.push(node(&format!("{p}switch"), "switch", ""));
                edges.push(edge(
                    "e1",
                    "control",
                    &format!("{p}switch"),
                    &format!("{p}lamp"),
                    s.far,
                ));
                (
                    "Turn on the lamp.",
                    format!(r#"[{{"node": "{p}lamp", "state": {{"power": "on"}}}}]"#),
                )
            }
            1 => {
                nodes.push(node(&format!("{p}tv"), "tv", r#""power": "off""#));
                nodes.push(node(&format!("{p}remote"), "remote", ""));
                edges.push(edge(
                    "e1",
                    "control",
                    &format!("{p}remote"),
                    &format!("{p}tv"),
                    s.far,
                ));
                (
                    "Turn on the TV.",
                    format!(r#"[{{"node": "{p}tv", "state": {{"power": "on"}}}}]"#),
                )
            }
            2 => {
                nodes.push(node(&format!("{p}fridge"), "fridge", r#""door": "closed""#));
                nodes.push(node(&format!("{p}handle"), "handle", ""));
                edges.push(edge(
                    "e1",
                    "open_or_close",
                    &format!("{p}handle"),
                    &format!("{p}fridge"),
                    s.far,
                ));
                (
                    "Open the fridge.",
                    format!(r#"[{{"node": "{p}fridge", "state": {{"door": "open"}}}}]"#),
                )
            }
            3 => {
                nodes.push(node(&format!("{p}burner"), "burner", r#""power": "off""#));
                nodes.push(node(&format!("{p}knob"), "knob", ""));
                edges.push(edge(
                    "e1",
                    "adjust",
                    &format!("{p}knob"),
                    &format!("{p}burner"),
                    s.far,
                ));
                (
                    "Light the burner.",
                    format!(r#"[{{"node": "{p}burner", "state": {{"power": "on"}}}}]"#),
                )
            }
            _ => {
                nodes.push(node(&format!("{p}pot"), "pot", ""));
                nodes.push(node(&format!("{p}lid"), "lid", ""));
                edges.push(edge(
                    "e1",
                    "pair_with",
                    &format!("{p}lid"),
                    &format!("{p}pot"),
                    s.far,
                ));
                (
                    "Put the lid on the pot.",
                    format!(r#"[{{"node": "{p}lid", "state": {{"paired": "{p}pot"}}}}]"#),
                )
            }
        };
        if s.powered_by_outlet && s.kind <= 1 {
            let dev = if s.kind == 0 {
                format!("{p}lamp")
            } else {
                format!("{p}tv")
            };
            nodes.push(node(&format!("{p}outlet"), "outlet", ""));
            edges.push(edge("e2", "power_by", &format!("{p}outlet"), &dev, s.far));
        }
        for i in 0..s.extra_devices {
            nodes.push(node(&format!("{p}fan{i}"), "fan", r#""power": "on""#));
            nodes.push(node(&format!("{p}fan{i}button"), "button", ""));
            edges.push(edge(
                &format!("x{i}"),
                "control",
                &format!("{p}fan{i}button"),
                &format!("{p}fan{i}"),
                true,
            ));
        }
        format!(
            r#"{{"task_instruction": "{instr}", "nodes": [{}], "edges": [{}], "goal": {goal}}}"#,
            nodes.join(", "),
            edges.join(", ")
        )
    }

    /// The plan with object names mapped back to graph ids (prefix removed).
    fn shape(c: &momagraph::compiler::compile::Compiled, prefix: &str) -> Vec<String> {
        let found = optimal_plan(c).expect("solvable by construction");
        replay(&c.domain, &c.problem, &found.steps).expect("the replayed plan reaches the goal");
        found
            .steps
            .iter()
            .map(|(a, args)| {
                let args: Vec<String> = args
                    .iter()
                    .map(|x| {
                        let node = c
                            .trace
                            .node_of(x)
                            .map(|n| n.trim_start_matches(prefix).to_string());
                        // Places are named after nodes: strip the prefix too.
                        node.unwrap_or_else(|| {
                            if prefix.is_empty() {
                                x.clone()
                            } else {
                                let p = momagraph::compiler::compile::names::sanitize(prefix);
                                x.replace(&format!("{p}-"), "")
                            }
                        })
                    })
                    .collect();
                format!("({a} {})", args.join(" "))
            })
            .collect()
    }

    /// Every one of the 60 specs (5 kinds × far × powered × 0-2 extra
    /// devices): the space is small, so it is enumerated, not sampled.
    fn all_specs() -> Vec<Spec> {
        let mut out = Vec::new();
        for kind in 0u8..5 {
            for far in [false, true] {
                for powered_by_outlet in [false, true] {
                    for extra_devices in 0u8..3 {
                        out.push(Spec {
                            kind,
                            far,
                            powered_by_outlet,
                            extra_devices,
                        });
                    }
                }
            }
        }
        out
    }

    #[test]
    fn generated_tasks_are_deterministic_solvable_and_rename_invariant() {
        let specs = all_specs();
        assert_eq!(specs.len(), 60);
        for s in &specs {
            let g = parse_graph(&graph_json(s, "")).unwrap();
            let c1 = compile(&g).unwrap();
            let c2 = compile(&g).unwrap();
            assert_eq!(c1.domain_text(), c2.domain_text(), "{s:?}");
            assert_eq!(c1.problem_text(), c2.problem_text(), "{s:?}");
            assert_eq!(c1.trace.to_json(), c2.trace.to_json(), "{s:?}");
            let base = shape(&c1, "");
            assert!(!base.is_empty(), "{s:?}");
            // Renaming every node id does not change the plan's shape.
            let renamed = parse_graph(&graph_json(s, "Obj_")).unwrap();
            let cr = compile(&renamed).unwrap();
            assert_eq!(&shape(&cr, "Obj_"), &base, "{s:?}");
            // An irrelevant node does not change the plan.
            let mut extra = g.clone();
            let mut n = g.nodes[0].clone();
            n.id = "painting".into();
            n.label = "painting".into();
            n.state = NodeState::default();
            extra.nodes.push(n);
            let ce = compile(&extra).unwrap();
            assert_eq!(&shape(&ce, ""), &base, "{s:?}");
        }
    }
}
