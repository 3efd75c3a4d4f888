//! Benchmark: a task on a whole house, end to end (issue 20). A generated
//! house (`momagraph_graph::generate`: 400 rooms of 27 boxed nodes, 10,800
//! nodes) with the goal in three rooms far apart, and the same house with
//! a one-room goal: validate, compile (focused on the goal), verify, plan
//! (the default search), validate the plan and explain its steps, as the
//! pipeline does for `momagraph plan`. Targets (release): under 1 s median
//! for the three-room goal, under 100 ms for the one-room goal, under 500
//! MB peak resident memory.
//!
//! It also prints the same end-to-end time on houses of 100 and 1,600
//! rooms with the same goal rooms' contents (the focused task does not grow
//! with the house, only the linear passes over the graph do), and, on a
//! small house (`MG_WHOLE_ROOMS`, default 16), the whole-graph task (focus
//! off) against the focused one. On the whole house it compiles the
//! whole graph (focus off) and counts its navigation facts (the place
//! graph's links against one distance for every pair of places);
//! `MG_WHOLE_PLAN=1` also plans it (60 s limit).
//!
//! The peer, in the same run when the pinned venv exists
//! (`scripts/peers.sh`), is Fast Downward (`fast-downward.py --alias
//! lama-first`, 60 s limit) on the focused PDDL we emit, timed as one
//! process (translate and search), against our plan step alone.
//!
//! Run: `cargo bench --bench house`. `MG_ROOMS=N` changes the house size,
//! `MG_ROUNDS=N` the number of timed rounds (default 7), `MG_WRITE=DIR`
//! writes the focused three-room task, `MOMAGRAPH_VENV=/nonexistent` skips
//! the peer, `MG_PROFILE_ONE=N` times only the one-room goal, `N` rounds
//! (for a profiler).

#![allow(clippy::expect_used, clippy::unwrap_used)] // a benchmark binary: a failure should stop it

use std::process::Command;
use std::time::{Duration, Instant};

#[path = "../planner/tests/peers/venv.rs"]
mod venv;

use momagraph::compiler::compile::{CompileOptions, compile_with};
use momagraph::graph::TaskGraph;
use momagraph::graph::generate::{House, house};
use momagraph::pipeline::{Prepared, Solution, prepare_with};
use momagraph::planner::{Limits, default_search};

#[path = "common/mod.rs"]
mod common;
use common::{env_or, median, ms};

/// CPU time of the calling thread (Linux: `/proc/thread-self/schedstat`).
fn thread_cpu() -> Option<Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

/// Peak resident memory of this process since the last [`reset_peak`], MB.
fn peak_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Current resident memory, MB.
fn rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Resets the peak resident memory to the current one (Linux `clear_refs`).
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Validate, compile, verify, plan, validate the plan, explain: one run.
fn end_to_end(g: TaskGraph, opts: &CompileOptions) -> (Prepared, f64, usize, Duration) {
    let t = Instant::now();
    let mut p = prepare_with(g, "house", opts.clone()).expect("prepares");
    let t_prep = t.elapsed();
    let Solution::Solved(s) = p
        .solve(default_search(), Limits::default())
        .expect("solves")
    else {
        panic!("no plan");
    };
    assert_eq!(s.steps.len(), s.plan.steps.len());
    (p, s.cost, s.plan.steps.len(), t_prep)
}

struct Timed {
    total: Duration,
    /// CPU time of the thread (the wall time also counts waits for a core
    /// on a shared machine).
    cpu: Option<Duration>,
    prepare: Duration,
    /// Median of the rounds' plan steps (search, plan validation,
    /// explanations): the part that sees only the focused task.
    plan: Duration,
    cost: f64,
    steps: usize,
    prepared: Prepared,
}

fn timed(g: &TaskGraph, opts: &CompileOptions, rounds: usize) -> Timed {
    let mut total = Vec::new();
    let mut cpu = Vec::new();
    let mut prep = Vec::new();
    let mut plan = Vec::new();
    let mut last = None;
    for _ in 0..rounds {
        let g = g.clone();
        let (t, c) = (Instant::now(), thread_cpu());
        let (p, cost, steps, t_prep) = end_to_end(g, opts);
        let elapsed = t.elapsed();
        total.push(elapsed);
        plan.push(elapsed.saturating_sub(t_prep));
        if let (Some(a), Some(b)) = (c, thread_cpu()) {
            cpu.push(b.saturating_sub(a));
        }
        prep.push(t_prep);
        last = Some((p, cost, steps));
    }
    let (prepared, cost, steps) = last.expect("at least one round");
    Timed {
        cpu: (cpu.len() == rounds).then(|| median(cpu)),
        total: median(total),
        prepare: median(prep),
        plan: median(plan),
        cost,
        steps,
        prepared,
    }
}

/// The places of a prepared task.
fn place_count(p: &Prepared) -> usize {
    p.compiled
        .trace
        .objects
        .iter()
        .filter(|o| o.pddl_type == momagraph::compiler::compile::ObjectType::Place)
        .count()
}

fn describe(what: &str, g: &TaskGraph, t: &Timed, rounds: usize, target: &str) {
    let p = &t.prepared;
    let places = place_count(p);
    println!(
        "{what}: {} nodes; task {} objects ({places} places), {} init facts; plan {} steps, cost {}",
        g.nodes.len(),
        p.compiled.problem.objects.len(),
        p.compiled.problem.init.len(),
        t.steps,
        t.cost
    );
    println!(
        "  end to end {:.1} ms wall{} (validate+compile+verify {:.1} ms, plan+validate+explain {:.1} ms), medians of {rounds}{target}",
        ms(t.total),
        t.cpu
            .map_or(String::new(), |c| format!(", {:.1} ms CPU", ms(c))),
        ms(t.prepare),
        ms(t.total.saturating_sub(t.prepare))
    );
    if let Some(f) = &p.compiled.focus {
        println!("  {}", f.line());
    }
}

fn main() {
    let rooms = env_or("MG_ROOMS", 400);
    let rounds = env_or("MG_ROUNDS", 7).max(1);
    // Warm-up: parses the embedded domain knowledge once.
    let _ = compile_with(&house(&House::new(2, 1)), &CompileOptions::default());

    let spec3 = House::new(rooms, 3);
    let g3 = house(&spec3);
    let spec1 = House::new(rooms, 1);
    let g1 = house(&spec1);
    println!(
        "house: {rooms} rooms, {} nodes, {} edges; goal rooms {:?} (three) and {:?} (one)",
        g3.nodes.len(),
        g3.edges.len(),
        spec3.goal_rooms,
        spec1.goal_rooms
    );
    let opts = CompileOptions::default();
    if let Some(n) = std::env::var("MG_PROFILE_ONE")
        .ok()
        .and_then(|x| x.parse().ok())
    {
        // Only the one-room goal, `n` rounds (for a profiler).
        let t1 = timed(&g1, &opts, n);
        describe("one room", &g1, &t1, n, "; target < 100 ms");
        return;
    }
    let base_rss = rss_mb();
    let peak_ok = reset_peak();
    let t3 = timed(&g3, &opts, rounds);
    let peak = peak_mb();
    describe("three far rooms", &g3, &t3, rounds, "; target < 1000 ms");
    match (peak_ok, peak, base_rss) {
        (true, Some(p), Some(b)) => println!(
            "  peak resident memory {p:.1} MB (process, graph and its copy included; {b:.1} MB before); target < 500 MB"
        ),
        _ => println!("  peak resident memory: not measurable here"),
    }
    // Plan quality: the optimal search on the same focused task (through
    // the pipeline, so the plan is certified for the whole graph or says
    // why not), against the default search's plan.
    {
        let mut p = t3.prepared.clone();
        let config = momagraph::planner::find_search("astar-lmcut").expect("registered");
        let t = Instant::now();
        let out = p.solve(config, Limits::default()).expect("solves");
        let took = t.elapsed();
        match out {
            Solution::Solved(s) => println!(
                "  optimal (astar-lmcut through the pipeline): cost {} in {:.1} ms, {} steps; the default search's plan costs {:.2}x that{}",
                s.cost,
                ms(took),
                s.plan.steps.len(),
                t3.cost / s.cost,
                if p.notes.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", p.notes.join("; "))
                }
            ),
            _ => println!("  optimal (astar-lmcut): no plan in {:.1} ms", ms(took)),
        }
    }
    if let Some(dir) = std::env::var_os("MG_WRITE") {
        t3.prepared
            .compiled
            .write_to(std::path::Path::new(&dir))
            .expect("write the task");
    }
    let t1 = timed(&g1, &opts, rounds);
    describe("one room", &g1, &t1, rounds, "; target < 100 ms");

    // Growth: the same goal contents on smaller and larger houses.
    for r in [rooms / 4, rooms * 4] {
        let mut spec = House::new(r.max(3), 3);
        spec.seed = spec3.seed;
        let g = house(&spec);
        let t = timed(&g, &opts, rounds.min(3));
        let ratio = match (t.cpu, t3.cpu) {
            (Some(a), Some(b)) => format!("{:.2}x CPU", a.as_secs_f64() / b.as_secs_f64()),
            _ => format!(
                "{:.2}x wall",
                t.total.as_secs_f64() / t3.total.as_secs_f64()
            ),
        };
        // The plan step sees only the focused task; the rest reads the
        // whole graph.
        let plan_ms = |t: &Timed| ms(t.plan);
        println!(
            "growth: {} rooms ({} nodes, {:.2}x): end to end {:.1} ms wall ({ratio} the {rooms}-room house's), of which plan+validate+explain {:.1} ms (the {rooms}-room house's: {:.1} ms), {} places, plan cost {}",
            spec.rooms,
            g.nodes.len(),
            g.nodes.len() as f64 / g3.nodes.len() as f64,
            ms(t.total),
            plan_ms(&t),
            plan_ms(&t3),
            place_count(&t.prepared),
            t.cost
        );
    }

    // The focus against the whole graph, on a house small enough for both.
    let small = env_or("MG_WHOLE_ROOMS", 16);
    let gs = house(&House::new(small, 3));
    let tf = timed(&gs, &opts, rounds.min(3));
    let tw = timed(&gs, &opts.unfocused(), 1);
    println!(
        "whole graph vs focus, {small} rooms ({} nodes): whole {:.1} ms (cost {}, {} init facts), focused {:.1} ms (cost {}, {} init facts): whole / focused = {:.1}",
        gs.nodes.len(),
        ms(tw.total),
        tw.cost,
        tw.prepared.compiled.problem.init.len(),
        ms(tf.total),
        tf.cost,
        tf.prepared.compiled.problem.init.len(),
        tw.total.as_secs_f64() / tf.total.as_secs_f64()
    );

    // Navigation on the whole house (focus off): the place graph's links
    // instead of a distance for every pair of places.
    let whole_opts = opts.unfocused();
    let t = Instant::now();
    let pw = prepare_with(g3.clone(), "house", whole_opts.clone()).expect("prepares whole");
    let t_whole = t.elapsed();
    let init = &pw.compiled.problem.init;
    let count = |pred: &str| {
        pw.compiled
            .trace
            .init
            .iter()
            .filter(|f| f.fact.starts_with(pred))
            .count()
    };
    let places = place_count(&pw);
    let (links, distances) = (count("(adjacent "), count("(= (distance "));
    println!(
        "whole graph, {rooms} rooms (focus off): validate+compile+verify {:.1} ms, {places} places, {} init facts: {distances} distances over {links} place-graph links ({:.1} a place), against {} for every pair of places ({:.0}x fewer)",
        ms(t_whole),
        init.len(),
        links as f64 / places.max(1) as f64,
        places * places.saturating_sub(1),
        (places * places.saturating_sub(1)) as f64 / distances.max(1) as f64
    );
    if std::env::var_os("MG_WHOLE_PLAN").is_some() {
        let mut pw = pw;
        let t = Instant::now();
        let limits = Limits {
            time: Some(Duration::from_secs(60)),
            ..Limits::default()
        };
        let out = pw.solve(default_search(), limits).expect("solves");
        match out {
            Solution::Solved(s) => println!(
                "  planned on the whole graph in {:.1} ms: cost {} ({} steps) against {} focused",
                ms(t.elapsed()),
                s.cost,
                s.plan.steps.len(),
                t3.cost
            ),
            other => println!(
                "  no plan on the whole graph in {:.1} ms: {:?}",
                ms(t.elapsed()),
                std::mem::discriminant(&other)
            ),
        }
    }

    // Peer: Fast Downward (lama-first) on the same focused PDDL.
    let Some((py, fd)) = venv::venv_dir().and_then(|v| venv::fast_downward_in(&v)) else {
        println!("peer: skipped (no Fast Downward in the pinned venv; run scripts/peers.sh)");
        return;
    };
    let c = &t3.prepared.compiled;
    let dir = std::env::temp_dir().join(format!("momagraph-bench-house-{}", std::process::id()));
    c.write_to(&dir).expect("write the task");
    let t = Instant::now();
    let out = Command::new(py)
        .arg(fd)
        .args(["--overall-time-limit", "60s", "--alias", "lama-first"])
        .args(["domain.pddl", "problem.pddl"])
        .current_dir(&dir)
        .output()
        .expect("run fast downward");
    let t_fd = t.elapsed();
    let plan = std::fs::read_to_string(dir.join("sas_plan")).ok();
    let _ = std::fs::remove_dir_all(&dir);
    let t_plan = t3.total.saturating_sub(t3.prepare);
    match plan {
        Some(plan) if out.status.success() => {
            let cost = plan
                .lines()
                .find_map(|l| l.strip_prefix("; cost = "))
                .unwrap_or("?");
            println!(
                "peer: fast downward lama-first on our focused PDDL: {:.1} ms (one process: translate + search), plan {cost}",
                ms(t_fd)
            );
            println!(
                "ratio: our plan+validate / fd = {:.3}; our end to end (from the graph) / fd = {:.3}",
                t_plan.as_secs_f64() / t_fd.as_secs_f64(),
                t3.total.as_secs_f64() / t_fd.as_secs_f64()
            );
        }
        _ => println!(
            "peer: fast downward did not finish with a plan ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stdout)
                .lines()
                .rev()
                .take(3)
                .collect::<Vec<_>>()
                .join(" | ")
        ),
    }
}
