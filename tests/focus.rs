//! The task focus (issue 20) on generated houses small enough for the whole
//! task: the pipeline's optimal plan for the focused task (the planner's
//! `astar-lmcut`, through the depot relaxation) costs what the whole task's
//! does, solvability is the same, and rooms far from the goal change
//! neither the focused task nor its plan.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod compile_common;

use compile_common::{optimal_plan, plan_steps, replay};
use momagraph::compiler::compile::depots;
use momagraph::compiler::compile::{CompileOptions, Compiled, compile_with};
use momagraph::graph::generate::{House, house, node_id};
use momagraph::graph::{GoalSpec, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph::pipeline::{Solution, prepare};
use momagraph::planner::{Limits, default_search, find_search};
use proptest::prelude::*;

/// The goal states a test can ask of a room's things.
fn goal_spec(r: usize, k: usize) -> GoalSpec {
    let power = |on| NodeState {
        power: Some(if on { OnOff::On } else { OnOff::Off }),
        ..NodeState::default()
    };
    let door = |open| NodeState {
        door: Some(if open {
            OpenClosed::Open
        } else {
            OpenClosed::Closed
        }),
        ..NodeState::default()
    };
    let (what, state) = match k % 8 {
        0 => ("floor_lamp", power(true)),
        1 => ("tv", power(true)),
        2 => ("cabinet", door(true)),
        3 => ("window", door(false)),
        4 => ("door", door(true)),
        5 => ("ceiling_lamp", power(true)),
        6 => ("ceiling_lamp", power(false)),
        _ => ("window", door(true)),
    };
    GoalSpec {
        node: node_id(r, what),
        state,
    }
}

/// A small house with a goal of `picks` (room, thing) pairs; the boxes of
/// the nodes in `unboxed` (indices modulo the node count) are dropped, so
/// some places have no position; `cut` drops the remote's edge of room 0.
fn small_house(
    rooms: usize,
    seed: u64,
    picks: &[(usize, usize)],
    unboxed: &[usize],
    cut: bool,
) -> TaskGraph {
    let spec = House {
        rooms,
        columns: Some(2),
        goal_rooms: vec![],
        seed,
    };
    let mut g = house(&spec);
    let mut goal: Vec<GoalSpec> = Vec::new();
    for &(r, k) in picks {
        let s = goal_spec(r % rooms, k);
        if !goal.iter().any(|x| x.node == s.node) {
            goal.push(s);
        }
    }
    g.goal = Some(goal);
    let n = g.nodes.len();
    for &i in unboxed {
        g.nodes[i % n].bbox = None;
    }
    if cut {
        let remote = node_id(0, "remote");
        g.edges
            .retain(|e| !(e.object1.id == remote && e.functional.is_some()));
    }
    g
}

fn whole() -> CompileOptions {
    CompileOptions {
        focus: false,
        ..CompileOptions::default()
    }
}

/// The optimal cost, `None` when unsolvable, `Err` when the compiler
/// refuses the task (with the error's text).
fn optimum(c: &Result<Compiled, String>) -> Result<Option<f64>, String> {
    match c {
        Ok(c) => Ok(optimal_plan(c).map(|f| {
            let cost = replay(&c.domain, &c.problem, &f.steps).expect("the plan replays");
            assert_eq!(cost, f.cost, "replayed cost equals the search's");
            f.cost
        })),
        Err(e) => Err(e.clone()),
    }
}

/// The pipeline's optimal cost for graph `g` (focused, with the depot
/// relaxation and its fallbacks), `None` when unsolvable, `Err` when the
/// compiler refuses the task; and whether the pipeline ended on the whole
/// graph.
fn pipeline_optimum(g: &TaskGraph) -> (Result<Option<f64>, String>, bool) {
    let mut p = match prepare(g.clone(), "house") {
        Ok(p) => p,
        Err(e) => return (Err(e.to_string()), false),
    };
    let config = find_search("astar-lmcut").unwrap();
    let s = p.solve(config, Limits::default()).unwrap();
    let whole = !p.is_focused();
    match s {
        Solution::Solved(s) => {
            let c = &p.compiled;
            let steps = plan_steps(&s.plan);
            // Replayed on the task the pipeline ended with, by the
            // independent lifted replay.
            let cost = replay(&c.domain, &c.problem, &steps).expect("the plan replays");
            assert_eq!(cost, s.cost, "replayed cost equals the pipeline's");
            (Ok(Some(s.cost)), whole)
        }
        Solution::Unsolvable { .. } => (Ok(None), whole),
        Solution::LimitReached { which, .. } => panic!("limit {which:?} on a small task"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn the_focused_task_has_the_whole_tasks_optimal_cost_and_solvability(
        rooms in 1usize..=3,
        seed in 0u64..1000,
        picks in prop::collection::vec((0usize..3, 0usize..8), 1..=3),
        unboxed in prop::collection::vec(0usize..200, 0..=3),
        cut in prop::bool::weighted(0.2),
    ) {
        let g = small_house(rooms, seed, &picks, &unboxed, cut);
        let focused = compile_with(&g, &CompileOptions::default()).map_err(|e| e.to_string());
        let full = compile_with(&g, &whole()).map_err(|e| e.to_string());
        if let Ok(f) = &focused {
            // Something was left out unless the goal's closure is the task.
            if let Ok(w) = &full {
                prop_assert!(f.problem.init.len() <= w.problem.init.len());
            }
        }
        let (a, b) = (pipeline_optimum(&g).0, optimum(&full));
        match (&a, &b) {
            (Ok(x), Ok(y)) => prop_assert_eq!(x, y, "focused vs whole optimal cost"),
            (Err(_), Err(_)) => {}
            _ => prop_assert!(false, "focused {a:?}, whole {b:?}"),
        }
    }

    #[test]
    fn depots_on_the_way_never_make_the_pipelines_optimal_plan_dearer(
        remote in (-5i32..=5, 10i32..=25),
        tv in (-5i32..=5, 175i32..=190),
        lamps in prop::collection::vec((20i32..=40, 95i32..=105), 2..=3),
        fans in prop::collection::vec((-5i32..=5, 95i32..=105), 1..=2),
    ) {
        // A remote, its TV 16-18 m north, lamps to switch on with a free
        // hand 2-4 m east and west of the middle, and fans the goal does
        // not need in the middle (positions in decimetres). The place
        // graph links places within 8 m, so the ways from the remote to
        // the lamps and from the lamps to the TV run past the fans, whose
        // places are depots only the whole task has: in about two cases
        // of five the focused task alone costs more than the whole one.
        let lamps: Vec<(i32, i32)> = lamps
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| (if k % 2 == 0 { x } else { -x }, y))
            .collect();
        let g = scattered_house(remote, tv, &lamps, &fans);
        let whole_cost = optimum(&compile_with(&g, &whole()).map_err(|e| e.to_string()));
        let (focused, _) = pipeline_optimum(&g);
        prop_assert_eq!(focused, whole_cost);
    }

    #[test]
    fn rooms_far_from_the_goal_change_neither_the_task_nor_the_plan(
        rooms in 1usize..=2,
        more in 1usize..=6,
        seed in 0u64..1000,
        picks in prop::collection::vec((0usize..2, 0usize..8), 1..=3),
    ) {
        let picks: Vec<(usize, usize)> = picks.into_iter().map(|(r, k)| (r % rooms, k)).collect();
        let mut near = small_house(rooms, seed, &picks, &[], false);
        let mut far = small_house(rooms + more, seed, &picks, &[], false);
        near.subgraph_id = None;
        far.subgraph_id = None;
        let (a, b) = match (compile_with(&near, &CompileOptions::default()),
                            compile_with(&far, &CompileOptions::default())) {
            (Ok(a), Ok(b)) => (a, b),
            (Err(x), Err(y)) => {
                prop_assert_eq!(x.to_string(), y.to_string());
                return Ok(());
            }
            (x, y) => {
                prop_assert!(false, "near {:?}, far {:?}", x.err(), y.err());
                unreachable!()
            }
        };
        prop_assert_eq!(&a.domain, &b.domain);
        prop_assert_eq!(&a.problem, &b.problem);
        let (pa, pb) = (optimal_plan(&a), optimal_plan(&b));
        prop_assert_eq!(pa, pb);
    }
}

#[test]
fn the_trace_says_what_the_focus_left_out_and_why() {
    let g = house(&House::new(4, 1));
    let c = compile_with(&g, &CompileOptions::default()).unwrap();
    let f = c.focus.as_ref().unwrap();
    assert!(f.left_out_anything());
    assert_eq!(f.nodes, g.nodes.len());
    // The goal room's floor lamp (switch, outlet), TV (remote), cabinet
    // (handle): 7 nodes, 4 edges.
    assert_eq!((f.relevant, f.kept_uses), (7, 4), "{f:?}");
    assert!(c.trace.notes.iter().any(|n| n.starts_with("task focus:")));
    let left: Vec<_> = c
        .trace
        .unused_edges
        .iter()
        .filter(|u| u.reason.starts_with("outside the task focus"))
        .collect();
    assert_eq!(left.len(), f.uses - f.kept_uses);
    let tv0 = node_id(0, "tv");
    assert!(
        c.trace
            .omitted_nodes
            .iter()
            .any(|o| o.node == tv0 && o.reason.starts_with("outside the task focus")),
        "{:?}",
        c.trace.omitted_nodes.iter().find(|o| o.node == tv0)
    );
    // The whole graph keeps every edge.
    let w = compile_with(&g, &whole()).unwrap();
    assert!(w.focus.is_none());
    assert!(
        !w.trace
            .unused_edges
            .iter()
            .any(|u| u.reason.starts_with("outside the task focus"))
    );
}

#[test]
fn an_unsolvable_focused_task_is_proven_unsolvable_on_the_whole_graph() {
    // The TV of room 0 must be on and off at once: no focused plan; the
    // pipeline then compiles and searches the whole graph (one room, so
    // that the exhaustive search of its states stays small).
    let mut g = house(&House::new(1, 1));
    let cab = node_id(0, "cabinet");
    let tv = node_id(0, "tv");
    g.goal = Some(vec![
        GoalSpec {
            node: tv.clone(),
            state: NodeState {
                power: Some(OnOff::On),
                ..NodeState::default()
            },
        },
        GoalSpec {
            node: tv,
            state: NodeState {
                power: Some(OnOff::Off),
                ..NodeState::default()
            },
        },
        GoalSpec {
            node: cab,
            state: NodeState {
                door: Some(OpenClosed::Open),
                ..NodeState::default()
            },
        },
    ]);
    let mut p = match prepare(g, "contradiction") {
        Ok(p) => p,
        // The compiler may refuse a contradictory goal outright; then there
        // is no focused verdict to fall back from.
        Err(e) => {
            assert_eq!(e.code(), "compile", "{e}");
            return;
        }
    };
    assert!(p.is_focused());
    let s = p.solve(default_search(), Limits::default()).unwrap();
    assert!(matches!(s, Solution::Unsolvable { .. }), "{s:?}");
    assert!(!p.is_focused(), "the verdict is the whole graph's");
    assert!(p.compiled.focus.is_none());
}

/// The one situation the focus's proof leaves open (`compile::focus`, "a
/// kept portable set down outside the focus"): the remote lies 7.9 m
/// south of a crossing, the TV 7.9 m north of it, a lamp 3 m east and one
/// 3 m west of it, and at the crossing stands a fan the goal does not need
/// (a place of the whole task only). Every way between the remote, the
/// lamps and the TV runs through the crossing (the place graph links
/// places within 8 m). The whole task's best plan carries the remote to
/// the fan, sets it down there to switch both lamps on, and fetches it on
/// the way to the TV; the focused task has no such place and sets the
/// remote down at each lamp instead: the same travel, two steps more.
/// (`tests/data/graphs/focus_depot_crossing.json`; `unit` drops the boxes.)
fn depot_house(unit: bool) -> TaskGraph {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/graphs/focus_depot_crossing.json"
    );
    let mut g = momagraph::graph::load_graph(std::path::Path::new(path)).unwrap();
    if unit {
        for n in &mut g.nodes {
            n.bbox = None;
        }
    }
    g
}

#[test]
fn a_portable_set_down_outside_the_focus_costs_the_focused_task_two_steps_but_not_the_pipeline() {
    // With unit navigation costs a place outside the focus is never a
    // better depot than the place the robot goes to next: the costs are
    // equal even without the relaxation.
    let g = depot_house(true);
    let f = compile_with(&g, &CompileOptions::default()).unwrap();
    let w = compile_with(&g, &whole()).unwrap();
    assert!(f.focus.as_ref().unwrap().left_out_anything());
    let (a, b) = (optimum(&Ok(f)), optimum(&Ok(w)));
    assert_eq!(a, b);
    assert!(a.unwrap().is_some());
    assert_eq!(pipeline_optimum(&g).0, b);

    // With travel costs the whole task sets the remote down at the fan.
    let g = depot_house(false);
    let f = compile_with(&g, &CompileOptions::default()).unwrap();
    let w = compile_with(&g, &whole()).unwrap();
    let pw = optimal_plan(&w).unwrap();
    let fan_place = pw
        .steps
        .iter()
        .find(|(a, _)| a == "put-down")
        .map(|(_, args)| args[1].clone());
    assert_eq!(fan_place.as_deref(), Some("near-fan"), "{:?}", pw.steps);
    // The depot relaxation of the focused task sets it down at a depot.
    let r = depots::relax(&f.domain).unwrap();
    let relaxed = Compiled {
        domain: r.domain.clone(),
        ..f.clone()
    };
    let pr = optimal_plan(&relaxed).unwrap();
    assert!(
        pr.steps.iter().any(|(a, _)| a == "put-down-at-depot"),
        "{:?}",
        pr.steps
    );
    let (a, b) = (
        optimum(&Ok(f)).unwrap().unwrap(),
        optimum(&Ok(w)).unwrap().unwrap(),
    );
    // The focused task alone costs 2 more: one portable, two free-hand
    // steps while it lies at the depot.
    assert_eq!(a - b, 2.0, "focused {a}, whole {b}");
    // The relaxation's optimum is the whole task's, and the pipeline's
    // optimal plan is the whole graph's.
    assert_eq!(pr.cost, b);
    let (p, on_whole) = pipeline_optimum(&g);
    assert_eq!(p, Ok(Some(b)));
    assert!(
        on_whole,
        "the relaxed plan needs the fan, so the whole graph is planned"
    );
    // A satisficing search plans for the focused task itself.
    let mut prepared = prepare(g, "depot").unwrap();
    let s = prepared.solve(default_search(), Limits::default()).unwrap();
    assert!(matches!(s, Solution::Solved(_)));
    assert!(prepared.is_focused());
}

/// A remote, its TV, lamps with switches and fans (not in the goal) with
/// switches at the given spots (x, y in decimetres): the goal is the TV
/// and every lamp on.
fn scattered_house(
    remote: (i32, i32),
    tv: (i32, i32),
    lamps: &[(i32, i32)],
    fans: &[(i32, i32)],
) -> TaskGraph {
    let node = |id: &str, label: &str, at: (i32, i32), power: bool| {
        format!(
            r#"{{"id": "{id}", "label": "{label}", "state": {}, "bbox": {{"center": [{}, {}, 0.5], "size": [0.3, 0.3, 0.3]}}}}"#,
            if power { r#"{"power": "off"}"# } else { "{}" },
            f64::from(at.0) / 10.0,
            f64::from(at.1) / 10.0
        )
    };
    let edge = |id: &str, a: &str, b: &str, spatial: &str| {
        format!(
            r#"{{"relation_id": "{id}", "functional_relationship": "control", "object1": {{"id": "{a}", "label": "{a}"}}, "object2": {{"id": "{b}", "label": "{b}"}}, "spatial_relations": [{spatial}], "is_touching": false}}"#
        )
    };
    let mut nodes = vec![
        node("remote", "remote", remote, false),
        node("tv", "tv", tv, true),
    ];
    let mut edges = vec![edge("e0", "remote", "tv", r#""far""#)];
    let mut goal = vec!["tv".to_string()];
    // Lamps (in the goal) and fans (not), each with its switch.
    for (kind, spots, wanted) in [("lamp", lamps, true), ("fan", fans, false)] {
        for (k, &at) in spots.iter().enumerate() {
            let (thing, switch) = (format!("{kind}{k}"), format!("{kind}_switch{k}"));
            nodes.push(node(&thing, kind, at, true));
            nodes.push(node(&switch, "switch", at, false));
            edges.push(edge(&format!("e_{thing}"), &switch, &thing, r#""close""#));
            if wanted {
                goal.push(thing);
            }
        }
    }
    let json = format!(
        r#"{{"task_instruction": "Turn on the TV and the lamps.", "nodes": [{}], "edges": [{}]}}"#,
        nodes.join(","),
        edges.join(",")
    );
    let mut g = momagraph::graph::json::parse_graph(&json).unwrap();
    let on = NodeState {
        power: Some(OnOff::On),
        ..NodeState::default()
    };
    g.goal = Some(
        goal.into_iter()
            .map(|n| GoalSpec {
                node: n,
                state: on.clone(),
            })
            .collect(),
    );
    g
}

#[test]
fn a_whole_house_drives_over_the_place_graph_at_the_focused_tasks_optimal_cost() {
    // 24 rooms: more places than a task gets every pair of (128), so the
    // whole task drives over the place graph's links; a goal in room 1.
    let spec = House {
        rooms: 24,
        columns: Some(6),
        goal_rooms: vec![1],
        seed: 20,
    };
    let g = house(&spec);
    let w = compile_with(&g, &whole()).unwrap();
    let f = compile_with(&g, &CompileOptions::default()).unwrap();
    let count = |c: &Compiled, pred: &str| {
        c.trace
            .init
            .iter()
            .filter(|t| t.fact.starts_with(pred))
            .count()
    };
    let places = w
        .trace
        .objects
        .iter()
        .filter(|o| o.pddl_type == momagraph::compiler::compile::ObjectType::Place)
        .count();
    assert!(places > 128, "{places} places");
    let links = count(&w, "(adjacent ");
    assert_eq!(count(&w, "(= (distance "), links);
    // A few links a place, far fewer than every pair.
    assert!(links <= 40 * places, "{links} links over {places} places");
    assert!(w.domain.to_string().contains("(adjacent ?from ?to)"));
    // The focused task has every pair of its few places, no links.
    assert_eq!(count(&f, "(adjacent "), 0);
    let (a, b) = (optimum(&Ok(f)), optimum(&Ok(w)));
    assert_eq!(a, b);
    assert!(a.unwrap().is_some());
}

#[test]
fn on_a_graph_too_big_for_a_whole_optimal_search_the_focused_optimum_comes_with_its_bounds() {
    // The crossing of `depot_house` plus furniture in no edge, so that the
    // graph has more nodes than the pipeline searches whole optimally.
    let mut g = depot_house(false);
    let chair = g.nodes.iter().find(|n| n.id == "remote").unwrap().clone();
    for k in 0..momagraph::pipeline::WHOLE_OPTIMAL_MAX_NODES {
        let mut c = chair.clone();
        c.id = format!("chair{k}");
        c.label = "chair".into();
        if let Some(b) = &mut c.bbox {
            b.center[0] = 40.0 + (k % 25) as f64;
            b.center[1] = 40.0 + (k / 25) as f64;
        }
        g.nodes.push(c);
    }
    assert!(g.nodes.len() > momagraph::pipeline::WHOLE_OPTIMAL_MAX_NODES);
    let f = compile_with(&g, &CompileOptions::default()).unwrap();
    let r = depots::relax(&f.domain).unwrap();
    let lower = optimal_plan(&Compiled {
        domain: r.domain.clone(),
        ..f.clone()
    })
    .unwrap()
    .cost;
    let upper = optimal_plan(&f).unwrap().cost;
    assert!(lower < upper, "{lower} {upper}");
    let mut p = prepare(g, "crossing").unwrap();
    let Solution::Solved(s) = p
        .solve(find_search("astar-lmcut").unwrap(), Limits::default())
        .unwrap()
    else {
        panic!("solved")
    };
    assert!(p.is_focused(), "the whole graph is not searched");
    assert_eq!(s.cost, upper);
    let note = p.notes.join("\n");
    let bounds = format!(
        "between {} and {}",
        momagraph::planner::plan::format_cost(lower),
        momagraph::planner::plan::format_cost(upper)
    );
    assert!(note.contains(&bounds), "{note}");
}
