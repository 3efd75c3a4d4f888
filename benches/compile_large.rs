//! Benchmark: compile a generated 10,000-node household task scene graph
//! (500 areas of 20 nodes: lamps with switches, cabinets with handles, a
//! burner with its knob, a TV with its remote or power button, a toaster
//! with its button plugged into an outlet or not, a table) into PDDL, with
//! and without verification (round trip, static checks, traceability,
//! relaxed reachability). Target: compile < 100 ms (release).
//!
//! Every node has a box (issue 20): an area's nodes lie within reach of one
//! another, areas 6 m apart on a square grid, so the task has travel costs
//! and one place per area. The compiler focuses the task on the goal
//! (`compile::focus`); the bench also times the whole graph's compilation
//! (focus off: one place per area, all-pairs travel costs) and the plan
//! step (`Prepared::solve`: default search, plan validation, step
//! explanations) on the focused task.
//!
//! The peer, measured in the same run when the pinned venv exists, is Fast
//! Downward's translator (`fast-downward.py --translate`) on the PDDL we
//! emit: the ratio says how our whole graph → verified PDDL step compares
//! with a planner's own parse-and-ground front end on the result.
//!
//! Run: `cargo bench --bench compile_large`. `MG_AREAS=N` changes the
//! number of areas, `MG_WRITE=DIR` writes the compiled task to DIR, and
//! `MOMAGRAPH_VENV=/nonexistent` skips the peer (its translator takes
//! minutes on this task).

#![allow(clippy::expect_used)] // a benchmark binary: a failure should stop it

use std::process::Command;
use std::time::{Duration, Instant};

#[path = "../planner/tests/peers/venv.rs"]
mod venv;

use momagraph::compiler::compile::{CompileOptions, compile_with, verify};
use momagraph::graph::model::{
    BBox, Edge, Extra, FunctionalRelation, GoalSpec, Node, NodeKind, NodeRef, NodeState, OnOff,
    OpenClosed, SpatialRelation, TaskGraph,
};
use momagraph::pipeline::{Solution, prepare};
use momagraph::planner::{Limits, default_search};

const AREAS: usize = 500;

fn areas() -> usize {
    std::env::var("MG_AREAS")
        .ok()
        .and_then(|x| x.parse().ok())
        .unwrap_or(AREAS)
}

fn node(id: String, label: &str, part_of: Option<String>, state: NodeState) -> Node {
    Node {
        id,
        label: label.to_string(),
        kind: if part_of.is_some() {
            NodeKind::Part
        } else {
            NodeKind::Object
        },
        part_of,
        state,
        bbox: None,
        extra: Extra::default(),
    }
}

fn edge(id: String, rel: Option<FunctionalRelation>, a: &str, b: &str) -> Edge {
    Edge {
        relation_id: id,
        functional: rel,
        object1: NodeRef {
            id: a.to_string(),
            label: String::new(),
        },
        object2: NodeRef {
            id: b.to_string(),
            label: String::new(),
        },
        spatial: vec![SpatialRelation::Close],
        is_touching: Some(false),
        confidence: None,
        hypothesis: false,
        extra: Extra::default(),
    }
}

fn generate() -> TaskGraph {
    let mut nodes = Vec::new();
    let mut edges = Vec::new();
    let off = NodeState {
        power: Some(OnOff::Off),
        ..NodeState::default()
    };
    let closed = NodeState {
        door: Some(OpenClosed::Closed),
        ..NodeState::default()
    };
    for a in 0..areas() {
        let anchor = format!("lamp{a}_0");
        let e = |rel, x: &str, y: &str, edges: &mut Vec<Edge>| {
            let id = format!("r{}", edges.len());
            edges.push(edge(id, rel, x, y));
        };
        for k in 0..4 {
            let d = format!("lamp{a}_{k}");
            let s = format!("switch{a}_{k}");
            nodes.push(node(d.clone(), "lamp", None, off.clone()));
            nodes.push(node(
                s.clone(),
                "switch",
                Some(d.clone()),
                NodeState::default(),
            ));
            e(Some(FunctionalRelation::Control), &s, &d, &mut edges);
            if k > 0 {
                e(None, &d, &anchor, &mut edges);
            }
        }
        for k in 0..2 {
            let c = format!("cabinet{a}_{k}");
            let h = format!("handle{a}_{k}");
            nodes.push(node(c.clone(), "cabinet", None, closed.clone()));
            nodes.push(node(
                h.clone(),
                "handle",
                Some(c.clone()),
                NodeState::default(),
            ));
            e(Some(FunctionalRelation::OpenOrClose), &h, &c, &mut edges);
            e(None, &c, &anchor, &mut edges);
        }
        let (b, kn) = (format!("burner{a}"), format!("knob{a}"));
        nodes.push(node(b.clone(), "burner", None, off.clone()));
        nodes.push(node(
            kn.clone(),
            "knob",
            Some(b.clone()),
            NodeState::default(),
        ));
        e(Some(FunctionalRelation::Adjust), &kn, &b, &mut edges);
        e(None, &b, &anchor, &mut edges);
        // A TV in every area; a remote for one in ten (homes have few
        // portable things); the other TVs have a power button.
        let tv = format!("tv{a}");
        nodes.push(node(tv.clone(), "tv", None, off.clone()));
        if a % 10 == 0 {
            let rm = format!("remote{a}");
            nodes.push(node(rm.clone(), "remote", None, NodeState::default()));
            e(Some(FunctionalRelation::Control), &rm, &tv, &mut edges);
        } else {
            let pb = format!("tv_button{a}");
            nodes.push(node(
                pb.clone(),
                "power button",
                Some(tv.clone()),
                NodeState::default(),
            ));
            e(Some(FunctionalRelation::Control), &pb, &tv, &mut edges);
        }
        e(None, &tv, &anchor, &mut edges);
        // A toaster with its button, plugged into an outlet in half the
        // areas (power_by: the start needs the plug in).
        let (ts, tb, out) = (
            format!("toaster{a}"),
            format!("toaster_button{a}"),
            format!("outlet{a}"),
        );
        nodes.push(node(ts.clone(), "toaster", None, off.clone()));
        nodes.push(node(
            tb.clone(),
            "button",
            Some(ts.clone()),
            NodeState::default(),
        ));
        nodes.push(node(out.clone(), "outlet", None, NodeState::default()));
        e(Some(FunctionalRelation::Control), &tb, &ts, &mut edges);
        e(Some(FunctionalRelation::PowerBy), &out, &ts, &mut edges);
        if let Some(last) = edges.last_mut() {
            last.is_touching = Some(a % 2 == 0);
        }
        e(None, &ts, &anchor, &mut edges);
        e(None, &out, &anchor, &mut edges);
        let f = format!("table{a}");
        nodes.push(node(f.clone(), "table", None, NodeState::default()));
        e(None, &f, &anchor, &mut edges);
    }
    let want = |n: &str, state: NodeState| GoalSpec {
        node: n.to_string(),
        state,
    };
    // Boxes: the k-th node of an area at a small offset from the area's
    // origin (all within reach), areas on a grid 6 m apart.
    let cols = (1..).find(|c| c * c >= areas()).unwrap_or(1);
    let mut slot = vec![0usize; areas()];
    for nd in &mut nodes {
        let a: usize = nd
            .id
            .trim_start_matches(|c: char| c.is_ascii_alphabetic() || c == '_')
            .split('_')
            .next()
            .and_then(|x| x.parse().ok())
            .expect("area number in the id");
        let k = slot[a];
        slot[a] += 1;
        nd.bbox = Some(BBox {
            center: [
                (a % cols) as f64 * 6.0 + (k % 5) as f64 * 0.3,
                (a / cols) as f64 * 6.0 + (k / 5) as f64 * 0.3,
                0.5,
            ],
            size: [0.2, 0.2, 0.2],
        });
    }
    TaskGraph {
        task_instruction: "Turn on a lamp, the TV and a toaster, open a cabinet.".into(),
        action_type: None,
        function_type: None,
        nodes,
        edges,
        goal: Some(vec![
            want(
                "lamp0_0",
                NodeState {
                    power: Some(OnOff::On),
                    ..NodeState::default()
                },
            ),
            want(
                &format!("tv{}", areas() / 2),
                NodeState {
                    power: Some(OnOff::On),
                    ..NodeState::default()
                },
            ),
            // Area 1's toaster is not plugged in.
            want(
                "toaster1",
                NodeState {
                    power: Some(OnOff::On),
                    ..NodeState::default()
                },
            ),
            want(
                &format!("cabinet{}_1", areas() - 1),
                NodeState {
                    door: Some(OpenClosed::Open),
                    ..NodeState::default()
                },
            ),
        ]),
        subgraph_id: Some("generated/household-10k".into()),
        scene_id: None,
        extra: Extra::default(),
        uninterpreted: Default::default(),
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// CPU time of the calling thread (Linux: `/proc/thread-self/schedstat`).
fn thread_cpu() -> Option<Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1000.0
}

fn main() {
    let g = generate();
    println!("graph: {} nodes, {} edges", g.nodes.len(), g.edges.len());
    let quick = CompileOptions {
        verify: false,
        ..CompileOptions::default()
    };
    let full = CompileOptions::default();
    // Warm-up: parses the embedded domain knowledge once.
    let t0 = Instant::now();
    let c = compile_with(&g, &full).expect("compiles and verifies");
    println!(
        "first compile + verify (parses the domain knowledge): {:.1} ms",
        ms(t0.elapsed())
    );
    let report = c.report.clone().expect("verified");
    println!(
        "task: {} objects, {} action schemas, {} init facts; {} relaxed-reachable ground actions",
        c.problem.objects.len(),
        c.domain.actions.len(),
        c.problem.init.len(),
        report.ground_actions
    );
    if let Some(dir) = std::env::var_os("MG_WRITE") {
        c.write_to(std::path::Path::new(&dir))
            .expect("write the task");
    }
    let rounds = 9;
    // Wall time, and the CPU time of this thread (on a shared machine the
    // wall time also counts the waits for a core).
    let measure = |f: &dyn Fn()| -> (Duration, Option<Duration>) {
        let mut wall = Vec::new();
        let mut cpu = Vec::new();
        for _ in 0..rounds {
            let (t, c) = (Instant::now(), thread_cpu());
            f();
            wall.push(t.elapsed());
            if let (Some(a), Some(b)) = (c, thread_cpu()) {
                cpu.push(b.saturating_sub(a));
            }
        }
        let cpu = (cpu.len() == rounds).then(|| median(cpu));
        (median(wall), cpu)
    };
    let run = |opts: &CompileOptions| {
        let c = compile_with(&g, opts).expect("compiles");
        std::hint::black_box(c);
    };
    let (t_compile, cpu_compile) = measure(&|| run(&quick));
    let (t_full, cpu_full) = measure(&|| run(&full));
    let (t_verify, cpu_verify) = measure(&|| {
        std::hint::black_box(verify(&c).expect("verifies"));
    });
    let show = |what: &str, wall: Duration, cpu: Option<Duration>, target: &str| {
        let cpu = cpu.map_or(String::new(), |c| format!(", {:.1} ms CPU", ms(c)));
        println!(
            "{what:<27}{:.1} ms wall{cpu} (medians of {rounds}){target}",
            ms(wall)
        );
    };
    show(
        "compile (no verification): ",
        t_compile,
        cpu_compile,
        "; target < 100 ms",
    );
    show("compile + verify:", t_full, cpu_full, "");
    show("verify alone:", t_verify, cpu_verify, "");
    if let Some(f) = &c.focus {
        println!("{}", f.line());
    }
    // The whole graph: one round (its all-pairs travel costs are the cost
    // the focus avoids).
    let whole = CompileOptions {
        verify: false,
        ..CompileOptions::default().unfocused()
    };
    let t = Instant::now();
    let w = compile_with(&g, &whole).expect("compiles whole");
    let t_whole = t.elapsed();
    println!(
        "compile, whole graph (focus off): {:.1} ms, {} objects, {} init facts ({:.0}x the focused compile)",
        ms(t_whole),
        w.problem.objects.len(),
        w.problem.init.len(),
        t_whole.as_secs_f64() / t_compile.as_secs_f64()
    );
    drop(w);
    // Plan step on the focused task.
    let mut prepared = prepare(g.clone(), "compile_large").expect("prepares");
    let (t_plan, _) = measure(&|| {
        let Solution::Solved(s) = prepared
            .solve_as_compiled(default_search(), Limits::default())
            .expect("solves")
        else {
            panic!("no plan");
        };
        std::hint::black_box(s);
    });
    let Solution::Solved(s) = prepared
        .solve(default_search(), Limits::default())
        .expect("solves")
    else {
        panic!("no plan");
    };
    println!(
        "plan + validate + explain (focused task): {:.1} ms (median of {rounds}); {} steps, cost {}",
        ms(t_plan),
        s.plan.steps.len(),
        s.cost
    );

    // Peer: Fast Downward's translator on the emitted PDDL.
    let fd = venv::venv_dir().and_then(|v| venv::fast_downward_in(&v));
    match fd {
        Some((py, fd)) => {
            let dir = std::env::temp_dir()
                .join(format!("momagraph-bench-compile-{}", std::process::id()));
            c.write_to(&dir).expect("write the task");
            let t = Instant::now();
            let out = Command::new(py)
                .arg(fd)
                .arg("--translate")
                .arg("domain.pddl")
                .arg("problem.pddl")
                .current_dir(&dir)
                .output()
                .expect("run the translator");
            let t_fd = t.elapsed();
            let _ = std::fs::remove_dir_all(&dir);
            if out.status.success() {
                println!(
                    "peer: fast downward translate on our output: {:.1} ms",
                    ms(t_fd)
                );
                println!(
                    "ratio: compile / fd-translate = {:.5}; compile+verify / fd-translate = {:.5} \
                     (fd-translate takes {:.0}x our compile + verify)",
                    t_compile.as_secs_f64() / t_fd.as_secs_f64(),
                    t_full.as_secs_f64() / t_fd.as_secs_f64(),
                    t_fd.as_secs_f64() / t_full.as_secs_f64()
                );
            } else {
                println!(
                    "peer: fast downward translate failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
        None => {
            println!("peer: skipped (no Fast Downward in the pinned venv; run scripts/peers.sh)")
        }
    }
}
