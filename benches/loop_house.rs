//! Benchmark: update + re-plan latency of the closed loop on a whole house
//! (issue 20: "an update of the belief graph re-focuses incrementally, so
//! the loop stays fast on a big graph"). On a generated house
//! (`momagraph_graph::generate`, 27 nodes a room) with a one-room goal,
//! each round sets one node state (a lamp, a door, a TV of the goal room or
//! of another room, in turn) and re-plans, the way the executor's loop
//! does, through two paths in the same run:
//!
//! - incremental: `Preparer::prepare` told the update (the update
//!   record's `Delta::States`): validation checks only the changed node, the
//!   compiler reuses the kept structure (node index, categories, edge
//!   classification, focus index, place partition, place graph and its
//!   searches);
//! - from scratch: `prepare_with`, as every re-plan did before.
//!
//! Both then solve the task (`Prepared::solve`, default search). Both
//! update the graph of the last prepared task, so neither copies it.
//! Prints medians over `MG_ROUNDS` rounds (default 41) of the prepare step
//! (validate, compile, verify) and of the whole re-plan (update, prepare,
//! solve), the ratio incremental / from scratch, and the same on a house
//! of a quarter of the size (`MG_ROOMS`, default 400, and `MG_ROOMS / 4`):
//! the incremental re-plan should stay roughly flat as the house grows.
//! Every round checks that both paths give the same compiled task. The
//! update is the graph update U(G, a, s) on the graph itself
//! (`graph::update::update_in_place`), the same on both paths; its median
//! is printed too.
//!
//! Run: `cargo bench --bench loop_house`. `MG_PROFILE_INC=N` runs only
//! `N` incremental rounds on the big house (for a profiler).

#![allow(clippy::expect_used, clippy::unwrap_used)] // a benchmark binary: a failure should stop it

use std::time::{Duration, Instant};

use momagraph::compiler::compile::CompileOptions;
use momagraph::graph::generate::{House, house, node_id};
use momagraph::graph::update::{Executed, Observation, update_in_place};
use momagraph::graph::{Delta, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph::pipeline::{Prepared, Preparer, Solution, prepare_with};
use momagraph::planner::{Limits, default_search};

#[path = "common/mod.rs"]
mod common;
use common::{env_or, median, ms};

/// The update of round `k` through the graph update U(G, a, s)
/// (`graph::update::update`): one observed state field of one node,
/// alternating between the goal room and a room far from it. Returns the
/// updated graph and what changed (the update record's delta).
fn apply_update(g: &mut TaskGraph, goal_room: usize, other_room: usize, k: usize) -> Delta {
    let room = if k % 2 == 0 { goal_room } else { other_room };
    let what = ["ceiling_lamp", "window", "tv", "floor_lamp"][(k / 2) % 4];
    let id = node_id(room, what);
    let flip = (k / 8) % 2 == 0;
    let state = match what {
        "window" => NodeState {
            door: Some(if flip {
                OpenClosed::Open
            } else {
                OpenClosed::Closed
            }),
            ..NodeState::default()
        },
        _ => NodeState {
            power: Some(if flip { OnOff::On } else { OnOff::Off }),
            ..NodeState::default()
        },
    };
    let ex = Executed {
        skill: "observe".into(),
        nodes: vec![id.clone()],
        succeeded: true,
        ..Executed::default()
    };
    let mut obs = Observation::default();
    obs.states.insert(id, state);
    update_in_place(g, &ex, &obs).delta()
}

fn solve(p: &mut Prepared) -> usize {
    match p
        .solve(default_search(), Limits::default())
        .expect("solves")
    {
        Solution::Solved(s) => s.plan.steps.len(),
        _ => panic!("no plan"),
    }
}

struct Row {
    rooms: usize,
    nodes: usize,
    /// Medians: prepare incremental, prepare from scratch, re-plan
    /// incremental, re-plan from scratch.
    prep_inc: Duration,
    prep_scratch: Duration,
    replan_inc: Duration,
    replan_scratch: Duration,
    reused: usize,
    /// Median of the graph update U(G, a, s) alone.
    graph_update: Duration,
}

fn measure(rooms: usize, rounds: usize) -> Row {
    let spec = House::new(rooms, 1);
    let goal_room = spec.goal_rooms[0];
    let other_room = (goal_room + rooms / 2) % rooms;
    let g = house(&spec);
    let nodes = g.nodes.len();
    // The robot stands in the goal room, as after its first navigation.
    let opts = CompileOptions {
        stand: vec![node_id(goal_room, "sofa")],
        ..CompileOptions::default()
    };
    let mut preparer = Preparer::new();
    let mut inc_graph: TaskGraph = preparer
        .prepare(g.clone(), "house", opts.clone(), &Delta::Unknown)
        .expect("prepares")
        .graph;
    let mut scratch_graph = g;
    let (mut prep_inc, mut prep_scratch, mut replan_inc, mut replan_scratch, mut updates) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..rounds {
        // Incremental: the update record's delta goes to the preparer.
        let t = Instant::now();
        let delta = apply_update(&mut inc_graph, goal_room, other_room, k);
        updates.push(t.elapsed());
        assert!(matches!(delta, Delta::States(_)), "a state update");
        let t_prep = Instant::now();
        let mut p = preparer
            .prepare(inc_graph, "house", opts.clone(), &delta)
            .expect("prepares");
        prep_inc.push(t_prep.elapsed());
        let steps_inc = solve(&mut p);
        replan_inc.push(t.elapsed());
        let inc = p;

        // From scratch.
        let t = Instant::now();
        apply_update(&mut scratch_graph, goal_room, other_room, k);
        let t_prep = Instant::now();
        let mut p = prepare_with(scratch_graph, "house", opts.clone()).expect("prepares");
        prep_scratch.push(t_prep.elapsed());
        let steps_scratch = solve(&mut p);
        replan_scratch.push(t.elapsed());

        assert_eq!(
            inc.compiled, p.compiled,
            "round {k}: the incremental task differs"
        );
        assert_eq!(steps_inc, steps_scratch);
        inc_graph = inc.graph;
        scratch_graph = p.graph;
    }
    let graph_update = median(updates);
    Row {
        rooms,
        nodes,
        graph_update,
        prep_inc: median(prep_inc),
        prep_scratch: median(prep_scratch),
        replan_inc: median(replan_inc),
        replan_scratch: median(replan_scratch),
        reused: preparer.stats().reused,
    }
}

fn main() {
    let rooms = env_or("MG_ROOMS", 400);
    let rounds = env_or("MG_ROUNDS", 41).max(1);
    // Warm-up: parses the embedded domain knowledge once.
    let _ = prepare_with(
        house(&House::new(2, 1)),
        "warm-up",
        CompileOptions::default(),
    );
    if let Some(n) = std::env::var("MG_PROFILE_INC")
        .ok()
        .and_then(|x| x.parse::<usize>().ok())
    {
        let spec = House::new(rooms, 1);
        let (goal_room, other_room) =
            (spec.goal_rooms[0], (spec.goal_rooms[0] + rooms / 2) % rooms);
        let opts = CompileOptions {
            stand: vec![node_id(goal_room, "sofa")],
            ..CompileOptions::default()
        };
        let mut preparer = Preparer::new();
        let mut g = preparer
            .prepare(house(&spec), "house", opts.clone(), &Delta::Unknown)
            .expect("prepares")
            .graph;
        let t = Instant::now();
        for k in 0..n {
            let delta = apply_update(&mut g, goal_room, other_room, k);
            let mut p = preparer
                .prepare(g, "house", opts.clone(), &delta)
                .expect("prepares");
            solve(&mut p);
            g = p.graph;
        }
        println!(
            "{n} incremental re-plans: {:.3} ms each",
            ms(t.elapsed()) / n as f64
        );
        return;
    }
    let mut rows = Vec::new();
    for r in [(rooms / 4).max(2), rooms] {
        let row = measure(r, rounds);
        println!(
            "loop_house: {} rooms ({} nodes), one state update a round, medians of {rounds}:",
            row.rooms, row.nodes
        );
        println!(
            "  prepare (validate+compile+verify): incremental {:.3} ms, from scratch {:.3} ms: incremental / from scratch = {:.3}",
            ms(row.prep_inc),
            ms(row.prep_scratch),
            row.prep_inc.as_secs_f64() / row.prep_scratch.as_secs_f64()
        );
        println!(
            "  update + re-plan (graph update+prepare+solve): incremental {:.3} ms, from scratch {:.3} ms: incremental / from scratch = {:.3} ({} of {rounds} compilations reused the kept structure)",
            ms(row.replan_inc),
            ms(row.replan_scratch),
            row.replan_inc.as_secs_f64() / row.replan_scratch.as_secs_f64(),
            row.reused
        );
        println!(
            "  (of which the graph update U(G, a, s), graph::update_in_place: {:.3} ms, the same on both paths)",
            ms(row.graph_update)
        );
        rows.push(row);
    }
    let (small, big) = (&rows[0], &rows[1]);
    println!(
        "growth {} -> {} rooms ({:.1}x the nodes): incremental re-plan {:.2}x, from scratch {:.2}x",
        small.rooms,
        big.rooms,
        big.nodes as f64 / small.nodes as f64,
        big.replan_inc.as_secs_f64() / small.replan_inc.as_secs_f64(),
        big.replan_scratch.as_secs_f64() / small.replan_scratch.as_secs_f64()
    );
}
