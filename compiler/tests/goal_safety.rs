//! Issue 13, safety: a derived goal acts only on what the instruction names.
//! An instruction whose phrases name no node of the graph, or nothing the
//! verb can act on, is an error that names the phrase and the nearest labels,
//! never a goal on the first (or the only) candidate.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_compiler::compile::{CompileError, GoalError, compile};
use momagraph_graph::TaskGraph;
use momagraph_graph::json::parse_graph;

/// A microwave with a start button and a door handle (annotation form).
const MICROWAVE: &str = r#"{"task_instruction": "Turn on the oven.",
  "action_type": "press", "function_type": "device_control",
  "nodes": [{"id": "m1", "label": "microwave", "state": {"power": "off", "door": "closed"}},
            {"id": "mb", "label": "button", "kind": "part", "part_of": "m1"},
            {"id": "mh", "label": "handle", "kind": "part", "part_of": "m1"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "activate",
             "object1": {"id": "mb", "label": "button"}, "object2": {"id": "m1", "label": "microwave"},
             "spatial_relations": ["touching"], "is_touching": true},
            {"relation_id": "e2", "functional_relationship": "open_or_close",
             "object1": {"id": "mh", "label": "handle"}, "object2": {"id": "m1", "label": "microwave"},
             "spatial_relations": ["touching"], "is_touching": true}]}"#;

fn with(text: &str, instruction: &str) -> TaskGraph {
    let mut g = parse_graph(text).unwrap();
    g.task_instruction = instruction.into();
    g
}

fn names_nothing(g: &TaskGraph) -> (String, Box<[String]>, String) {
    match compile(g) {
        Err(CompileError::Goal(e @ GoalError::NamesNothing { .. })) => {
            let msg = e.to_string();
            let GoalError::NamesNothing {
                reason, nearest, ..
            } = e
            else {
                unreachable!()
            };
            (reason, nearest, msg)
        }
        Ok(c) => panic!(
            "{:?}: expected an error, got the goal {:?} ({})",
            g.task_instruction, c.trace.goal.facts, c.trace.goal.derivation
        ),
        Err(e) => panic!("{:?}: expected NamesNothing, got {e}", g.task_instruction),
    }
}

#[test]
fn an_instruction_about_the_oven_on_a_graph_with_only_a_microwave_fails() {
    // The microwave is the only thing that can be switched on or opened,
    // and still not what "the oven" names.
    for (text, clause) in [
        ("Turn on the oven.", "turn on the oven"),
        ("Open the oven.", "open the oven"),
        ("Please turn the oven on.", "please turn the oven on"),
    ] {
        let (reason, nearest, msg) = names_nothing(&with(MICROWAVE, text));
        assert_eq!(reason, "\"the oven\" names no node of the graph", "{msg}");
        assert_eq!(nearest[0], "microwave (m1)", "{msg}");
        assert!(msg.contains(&format!("clause {clause:?}")), "{msg}");
    }
    // Named, it derives.
    let c = compile(&with(MICROWAVE, "Turn on the microwave.")).unwrap();
    assert_eq!(c.trace.goal.facts, ["(closed m1)", "(on m1)"]);
    let c = compile(&with(MICROWAVE, "Open the microwave.")).unwrap();
    assert_eq!(c.trace.goal.facts, ["(open m1)"]);
}

#[test]
fn a_word_of_no_label_or_a_pronoun_with_nothing_before_it_fails() {
    let (reason, _, _) = names_nothing(&with(MICROWAVE, "Turn on the gizmo."));
    assert_eq!(reason, "\"the gizmo\" names no node of the graph");
    let (reason, nearest, _) = names_nothing(&with(MICROWAVE, "Turn it on."));
    assert_eq!(reason, "it names no node of the graph");
    assert_eq!(nearest[0], "microwave (m1)");
    // A phrase naming a node the verb cannot act on says so.
    let (reason, _, _) = names_nothing(&with(MICROWAVE, "Turn on the handle."));
    assert_eq!(
        reason,
        "\"the handle\" names mh, but no edge lets the robot switch on it"
    );
}

/// A sink and two faucets that no edge, part_of or box links to it.
const SINK: &str = r#"{"task_instruction": "Fill the sink.",
  "nodes": [{"id": "sink", "label": "sink"},
            {"id": "f1", "label": "faucet", "state": {"water": "off"}},
            {"id": "h1", "label": "handle", "kind": "part", "part_of": "f1"},
            {"id": "f2", "label": "faucet", "state": {"water": "off"}},
            {"id": "h2", "label": "handle", "kind": "part", "part_of": "f2"},
            {"id": "d1", "label": "drain", "state": {"water": "on"}},
            {"id": "b1", "label": "button"},
            {"id": "d2", "label": "drain", "state": {"water": "on"}},
            {"id": "b2", "label": "button"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "activate",
             "object1": {"id": "h1", "label": "handle"}, "object2": {"id": "f1", "label": "faucet"},
             "spatial_relations": [], "is_touching": true},
            {"relation_id": "e2", "functional_relationship": "activate",
             "object1": {"id": "h2", "label": "handle"}, "object2": {"id": "f2", "label": "faucet"},
             "spatial_relations": [], "is_touching": true},
            {"relation_id": "e3", "functional_relationship": "activate",
             "object1": {"id": "b1", "label": "button"}, "object2": {"id": "d1", "label": "drain"},
             "spatial_relations": [], "is_touching": true},
            {"relation_id": "e4", "functional_relationship": "activate",
             "object1": {"id": "b2", "label": "button"}, "object2": {"id": "d2", "label": "drain"},
             "spatial_relations": [], "is_touching": true}]}"#;

#[test]
fn a_fill_never_runs_the_first_faucet_or_closes_every_drain() {
    let g = parse_graph(SINK).unwrap();
    let e = compile(&g).unwrap_err().to_string();
    assert!(
        e.contains("\"the water that flows into sink\" names one node but 2 match: f1, f2"),
        "{e}"
    );
    // One faucet linked to the sink by part_of: that one; but two drains,
    // none known to be the sink's: an error, not both closed.
    let mut g = parse_graph(SINK).unwrap();
    g.nodes[1].part_of = Some("sink".into());
    let e = compile(&g).unwrap_err().to_string();
    assert!(
        e.contains("the graph has drains d1, d2 and none is known to drain sink"),
        "{e}"
    );
    // The sink's own drain: exactly it and the faucet that feeds the sink.
    g.nodes[5].part_of = Some("sink".into());
    let c = compile(&g).unwrap();
    assert_eq!(
        c.trace.goal.facts,
        ["(water-on f1)", "(drain-closed d1)", "(filled d1)"]
    );
}

/// A coffee machine that "make coffee" implies; a second one makes it
/// ambiguous instead of picking the first.
const COFFEE: &str = r#"{"task_instruction": "Make a cup of coffee.",
  "nodes": [{"id": "cm", "label": "coffee machine", "state": {"power": "off", "plugged": true}},
            {"id": "bt", "label": "button", "kind": "part", "part_of": "cm"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "activate",
             "object1": {"id": "bt", "label": "button"}, "object2": {"id": "cm", "label": "coffee machine"},
             "spatial_relations": ["touching"], "is_touching": true}]}"#;

#[test]
fn words_that_imply_a_device_pick_it_and_two_such_devices_are_ambiguous() {
    let c = compile(&parse_graph(COFFEE).unwrap()).unwrap();
    assert_eq!(c.trace.goal.facts, ["(on cm)"]);
    let g = &c.trace.goal.groundings[0];
    assert!(
        g.evidence[0].contains("'coffee' implies a coffee machine"),
        "{g:?}"
    );
    let two = COFFEE
        .replace(
            r#"{"id": "bt", "label": "button", "kind": "part", "part_of": "cm"}],"#,
            r#"{"id": "bt", "label": "button", "kind": "part", "part_of": "cm"},
               {"id": "cm2", "label": "espresso machine"},
               {"id": "bt2", "label": "button", "kind": "part", "part_of": "cm2"}],"#,
        )
        .replace(
            r#""is_touching": true}]}"#,
            r#""is_touching": true},
            {"relation_id": "e2", "functional_relationship": "activate",
             "object1": {"id": "bt2", "label": "button"}, "object2": {"id": "cm2", "label": "espresso machine"},
             "spatial_relations": ["touching"], "is_touching": true}]}"#,
        );
    let e = compile(&parse_graph(&two).unwrap())
        .unwrap_err()
        .to_string();
    assert!(e.contains("names one node but 2 match: cm, cm2"), "{e}");
}

/// A toaster on a lever, powered by an outlet; a window with a handle; a
/// fridge with a handle.
const TOASTER: &str = r#"{"task_instruction": "Plug in the toaster, then switch it on.",
  "nodes": [{"id": "toaster", "label": "toaster", "state": {"power": "off", "plugged": false}},
            {"id": "lever", "label": "lever", "kind": "part", "part_of": "toaster"},
            {"id": "outlet", "label": "outlet"},
            {"id": "win", "label": "window", "state": {"door": "closed"}},
            {"id": "wh", "label": "handle", "kind": "part", "part_of": "win"},
            {"id": "fridge", "label": "fridge", "state": {"door": "closed"}},
            {"id": "fh", "label": "handle", "kind": "part", "part_of": "fridge"}],
  "edges": [{"relation_id": "e1", "functional_relationship": "control",
             "object1": {"id": "lever", "label": "lever"}, "object2": {"id": "toaster", "label": "toaster"},
             "spatial_relations": ["touching"], "is_touching": true},
            {"relation_id": "e2", "functional_relationship": "power_by",
             "object1": {"id": "outlet", "label": "outlet"}, "object2": {"id": "toaster", "label": "toaster"},
             "spatial_relations": ["close"], "is_touching": false},
            {"relation_id": "e3", "functional_relationship": "open_or_close",
             "object1": {"id": "wh", "label": "handle"}, "object2": {"id": "win", "label": "window"},
             "spatial_relations": ["touching"], "is_touching": true},
            {"relation_id": "e4", "functional_relationship": "open_or_close",
             "object1": {"id": "fh", "label": "handle"}, "object2": {"id": "fridge", "label": "fridge"},
             "spatial_relations": ["touching"], "is_touching": true}]}"#;

#[test]
fn ordered_clauses_whose_states_conflict_fail_instead_of_an_unsolvable_goal() {
    // Open, then close: the open microwave is a state to pass through,
    // which a goal of final states cannot carry.
    match compile(&with(MICROWAVE, "Open the microwave, then close it.")) {
        Err(CompileError::Goal(GoalError::ConflictingClauses {
            clauses,
            atoms,
            reason,
        })) => {
            assert_eq!(clauses, "\"open the microwave\" and \"close it\"");
            assert_eq!(atoms, "(open m1) and (closed m1)");
            assert!(reason.contains("give them as two tasks"), "{reason}");
        }
        other => panic!("expected conflicting clauses, got {other:?}"),
    }
    // Unordered, the microwave runs with its door closed: both cannot hold.
    let e = compile(&with(MICROWAVE, "Open the microwave and turn it on."))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ask for (open m1) and (closed m1): both cannot hold at the end"),
        "{e}"
    );
}

#[test]
fn the_trace_says_whether_preconditions_imply_the_order_of_ordered_clauses() {
    let c = compile(&parse_graph(TOASTER).unwrap()).unwrap();
    let d = &c.trace.goal.derivation;
    assert!(
        d.contains("order 'plug in the toaster' before 'switch it on': implied by preconditions: every action that makes (on toaster) true needs (plugged toaster)"),
        "{d}"
    );
    let c = compile(&with(
        TOASTER,
        "First open the window, then switch on the toaster.",
    ))
    .unwrap();
    let d = &c.trace.goal.derivation;
    assert!(
        d.contains("order 'first open the window' before 'switch on the toaster': not carried"),
        "{d}"
    );
    // Unordered clauses get no order note.
    let c = compile(&with(TOASTER, "Open the window and switch on the toaster.")).unwrap();
    assert!(
        !c.trace.goal.derivation.contains("order '"),
        "{}",
        c.trace.goal.derivation
    );
}

#[test]
fn a_clause_with_a_verb_the_compiler_has_no_action_for_is_never_dropped() {
    for text in [
        "Open the fridge, then take out the milk.",
        "First open the fridge and after that take out the milk.",
    ] {
        match compile(&with(TOASTER, text)) {
            Err(CompileError::Goal(GoalError::UngroundedClause { clause, reason, .. })) => {
                assert!(clause.ends_with("take out the milk"), "{text}: {clause}");
                assert!(reason.contains("no action for 'take'"), "{text}: {reason}");
            }
            other => panic!("{text}: expected an ungrounded clause, got {other:?}"),
        }
    }
}
