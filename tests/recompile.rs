//! Incremental re-planning (issue 20): preparing successive versions of a
//! generated house through one `Preparer` (kept validation findings, the
//! compiler's kept structure) gives exactly what preparing each version
//! from scratch gives, under random state updates and some structural
//! ones (an edge removed, a node added, a box moved, a label changed), with
//! the goal, the robot's place and what it holds changing too.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph::compiler::compile::{CompileOptions, Recompiler, compile_with};
use momagraph::graph::generate::{House, house, node_id};
use momagraph::graph::validate::{Revalidator, validate};
use momagraph::graph::{Delta, GoalSpec, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph::pipeline::{PipelineError, Prepared, Preparer, prepare_with};
use proptest::prelude::*;

/// One update of the belief graph.
#[derive(Debug, Clone)]
enum Update {
    /// Set a state field of node `.0` (modulo the node count) to value `.1`.
    State(usize, u8),
    /// Several state fields at once.
    States(Vec<(usize, u8)>),
    /// Put a misspelt field into node `.0`'s state (a validation warning).
    Misspelt(usize),
    /// Drop or add a goal spec (a top-level change).
    Goal(usize),
    /// Remove edge `.0`.
    RemoveEdge(usize),
    /// Add a copy of node `.0` under a new id.
    AddNode(usize),
    /// Move node `.0`'s box by `.1` decimetres along x.
    MoveBox(usize, i8),
    /// Give node `.0` another label.
    Relabel(usize),
}

impl Update {
    fn structural(&self) -> bool {
        matches!(
            self,
            Update::RemoveEdge(_) | Update::AddNode(_) | Update::MoveBox(..) | Update::Relabel(_)
        )
    }
}

fn update() -> impl Strategy<Value = Update> {
    prop_oneof![
        6 => (any::<usize>(), any::<u8>()).prop_map(|(n, v)| Update::State(n, v)),
        2 => prop::collection::vec((any::<usize>(), any::<u8>()), 1..4).prop_map(Update::States),
        1 => any::<usize>().prop_map(Update::Misspelt),
        1 => any::<usize>().prop_map(Update::Goal),
        1 => any::<usize>().prop_map(Update::RemoveEdge),
        1 => any::<usize>().prop_map(Update::AddNode),
        1 => (any::<usize>(), any::<i8>()).prop_map(|(n, d)| Update::MoveBox(n, d)),
        1 => any::<usize>().prop_map(Update::Relabel),
    ]
}

fn set_state(s: &mut NodeState, v: u8) {
    let on = |b: bool| if b { OnOff::On } else { OnOff::Off };
    match v % 6 {
        0 => s.power = Some(on(v & 8 != 0)),
        1 => {
            s.door = Some(if v & 8 != 0 {
                OpenClosed::Open
            } else {
                OpenClosed::Closed
            })
        }
        2 => s.plugged = Some(v & 8 != 0),
        3 => s.water = Some(on(v & 8 != 0)),
        4 => s.setting = Some(["low", "high", "2"][usize::from(v / 8) % 3].into()),
        _ => *s = NodeState::default(),
    }
}

/// Applies `u` to `g`; returns the delta a caller that made the change
/// knows.
fn apply(g: &mut TaskGraph, u: &Update) -> Delta {
    let n = g.nodes.len();
    match u {
        Update::State(i, v) => {
            let node = &mut g.nodes[i % n];
            set_state(&mut node.state, *v);
            Delta::States(vec![node.id.clone()])
        }
        Update::States(list) => {
            let mut ids = Vec::new();
            for (i, v) in list {
                let node = &mut g.nodes[i % n];
                set_state(&mut node.state, *v);
                ids.push(node.id.clone());
            }
            Delta::States(ids)
        }
        Update::Misspelt(i) => {
            let node = &mut g.nodes[i % n];
            node.state.extra.insert("pwer".into(), "on".into());
            Delta::States(vec![node.id.clone()])
        }
        Update::Goal(i) => {
            let goal = g.goal.get_or_insert_with(Vec::new);
            if goal.len() > 1 && i % 2 == 0 {
                goal.remove(i % goal.len());
            } else {
                goal.push(GoalSpec {
                    node: node_id(0, if i % 3 == 0 { "window" } else { "tv" }),
                    state: NodeState {
                        door: (i % 3 == 0).then_some(OpenClosed::Open),
                        power: (i % 3 != 0).then_some(OnOff::Off),
                        ..NodeState::default()
                    },
                });
            }
            Delta::none()
        }
        Update::RemoveEdge(i) => {
            if !g.edges.is_empty() {
                let k = i % g.edges.len();
                g.edges.remove(k);
            }
            Delta::Unknown
        }
        Update::AddNode(i) => {
            let mut c = g.nodes[i % n].clone();
            c.id = format!("{}_copy{}", c.id, g.nodes.len());
            g.nodes.push(c);
            Delta::Unknown
        }
        Update::MoveBox(i, d) => {
            if let Some(b) = g.nodes[i % n].bbox.as_mut() {
                b.center[0] += f64::from(*d) / 10.0;
            }
            Delta::Unknown
        }
        Update::Relabel(i) => {
            let node = &mut g.nodes[i % n];
            node.label = ["lamp", "remote", "cabinet", "chair"][i % 4].into();
            Delta::Unknown
        }
    }
}

/// The options of a re-plan: the robot holds node `hold` and stands at
/// node `at`, when given (modulo the node count).
fn options(g: &TaskGraph, hold: Option<usize>, at: Option<usize>) -> CompileOptions {
    let id = |i: usize| g.nodes[i % g.nodes.len()].id.clone();
    CompileOptions {
        keep: hold.map(id).into_iter().collect(),
        stand: at.map(id).into_iter().collect(),
        ..CompileOptions::default()
    }
}

/// What a prepare gave, as far as a caller can see it.
fn same(a: &Result<Prepared, PipelineError>, b: &Result<Prepared, PipelineError>) -> bool {
    match (a, b) {
        (Ok(a), Ok(b)) => {
            a.compiled == b.compiled
                && a.warnings == b.warnings
                && a.graph == b.graph
                && a.options == b.options
                && a.notes == b.notes
        }
        (Err(a), Err(b)) => {
            a.code() == b.code()
                && a.to_string() == b.to_string()
                && a.diagnostics() == b.diagnostics()
        }
        _ => false,
    }
}

fn describe(r: &Result<Prepared, PipelineError>) -> String {
    match r {
        Ok(p) => format!(
            "ok: {} objects, {} init facts, {} warnings, goal {}",
            p.compiled.problem.objects.len(),
            p.compiled.problem.init.len(),
            p.warnings.len(),
            p.compiled.trace.goal.text()
        ),
        Err(e) => format!(
            "error {}: {e}: {:?}",
            e.code(),
            std::error::Error::source(e).map(ToString::to_string)
        ),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Every version prepared incrementally equals the version prepared
    /// from scratch: domain, problem, trace, verification report, focus
    /// report and warnings (or the same error). The compiler told the
    /// deltas, the compiler that checks the structure itself and the
    /// revalidator agree with the one-shot functions too.
    #[test]
    fn incremental_replans_equal_from_scratch_ones(
        rooms in 1usize..=6,
        goal_rooms in 1usize..=3,
        seed in 0u64..1000,
        derived in any::<bool>(),
        updates in prop::collection::vec(
            (update(), prop::option::of(any::<usize>()), prop::option::of(any::<usize>())),
            1..10,
        ),
    ) {
        let mut spec = House::new(rooms, goal_rooms.min(rooms));
        spec.seed = seed;
        let mut g = house(&spec);
        if derived {
            // A derived goal (it reads the states).
            g.goal = None;
            g.task_instruction = "Turn on all the TVs.".into();
        }
        let mut preparer = Preparer::new();
        let mut checked = Recompiler::new();
        let mut revalidator = Revalidator::new();
        let opts = CompileOptions::default();
        let first = preparer.prepare(g.clone(), "house", opts.clone(), &Delta::Unknown);
        let scratch = prepare_with(g.clone(), "house", opts.clone());
        prop_assert!(same(&first, &scratch), "first: {} vs {}", describe(&first), describe(&scratch));
        let _ = checked.compile(&g, &opts);
        let _ = revalidator.validate(&g, &Delta::Unknown);
        let mut structural = 0usize;
        for (step, (u, hold, at)) in updates.iter().enumerate() {
            let delta = apply(&mut g, u);
            structural += usize::from(u.structural());
            let opts = options(&g, *hold, *at);
            let inc = preparer.prepare(g.clone(), "house", opts.clone(), &delta);
            let scratch = prepare_with(g.clone(), "house", opts.clone());
            prop_assert!(
                same(&inc, &scratch),
                "step {step} ({u:?}): incremental {} vs from scratch {}",
                describe(&inc),
                describe(&scratch)
            );
            prop_assert_eq!(revalidator.validate(&g, &delta), validate(&g), "step {} ({:?})", step, u);
            let a = checked.compile(&g, &opts);
            let b = compile_with(&g, &opts);
            prop_assert_eq!(a, b, "step {} ({:?}): checked recompiler", step, u);
        }
        // The kept structure was used on every version without a
        // structural change (the checked recompiler compares it itself).
        let stats = checked.stats();
        prop_assert_eq!(stats.reused + stats.rebuilt, updates.len() + 1);
        prop_assert!(stats.rebuilt <= structural + 1, "{stats:?} with {structural} structural updates");
    }
}

/// A box moved by a few centimetres changes the travel costs: the kept
/// place graph must not be reused for it.
#[test]
fn a_moved_box_is_a_structural_change() {
    let g = house(&House::new(4, 2));
    let mut r = Recompiler::new();
    let opts = CompileOptions::default();
    r.compile(&g, &opts).unwrap();
    let mut moved = g.clone();
    let i = moved
        .nodes
        .iter()
        .position(|n| n.id == node_id(0, "tv"))
        .unwrap();
    moved.nodes[i].bbox.as_mut().unwrap().center[0] += 2.0;
    let a = r.compile(&moved, &opts).unwrap();
    let b = compile_with(&moved, &opts).unwrap();
    assert_eq!(a, b);
    assert_eq!(r.stats().rebuilt, 2);
    // A state change reuses it.
    let mut on = moved.clone();
    on.nodes[i].state.power = Some(OnOff::On);
    assert_eq!(
        r.compile(&on, &opts).unwrap(),
        compile_with(&on, &opts).unwrap()
    );
    assert_eq!(r.stats().reused, 1);
}
