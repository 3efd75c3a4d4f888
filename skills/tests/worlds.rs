//! Every world in `examples/worlds/` with 10 seeds: 100% success at fail
//! rate 0 within the action bound the truth and the confidence order of the
//! belief's hypotheses imply ([`World::implied_actions`], derived, not
//! hand-set), at least 95% at fail rate 0.1 with bounded retries. Prints
//! the table (`--nocapture`), with each world's hand-set `max_actions` next
//! to the derived bound.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use momagraph_graph::load_graph;
use momagraph_skills::{RunConfig, SimConfig, Simulator, World, run};

fn worlds() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/worlds");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    v.sort();
    v
}

struct Row {
    name: String,
    ok: usize,
    runs: usize,
    actions: Vec<usize>,
    replans: Vec<usize>,
    session: Vec<usize>,
    bound: usize,
    /// What the bound is made of, in words.
    why: String,
    failures: Vec<String>,
}

fn sweep(path: &Path, fail_rate: f64, seeds: u64) -> Row {
    let world = World::load(path).unwrap();
    let belief_path = path
        .parent()
        .unwrap()
        .join(world.belief.as_deref().expect("sim.belief"));
    let belief = load_graph(&belief_path).unwrap();
    world.check_against(&belief).unwrap();
    let implied = world.implied_actions(&belief).unwrap();
    let mut why = format!("plan {}", implied.true_plan);
    if implied.stuck > 0 {
        why.push_str(&format!(" + stuck {}", implied.stuck));
    }
    for (t, n) in &implied.tries {
        why.push_str(&format!(" + {t} {n}"));
    }
    let mut row = Row {
        name: path.file_stem().unwrap().to_string_lossy().into_owned(),
        ok: 0,
        runs: 0,
        actions: Vec::new(),
        replans: Vec::new(),
        session: Vec::new(),
        bound: implied.total(),
        why,
        failures: Vec::new(),
    };
    for seed in 0..seeds {
        let mut sim = Simulator::new(
            world.clone(),
            SimConfig {
                seed,
                fail_rate,
                ..SimConfig::default()
            },
        );
        let r = run(belief.clone(), &row.name, &mut sim, &RunConfig::default()).unwrap();
        let goal = r.belief.goal.clone().unwrap_or_default();
        let truly = sim.goal_reached(&goal);
        row.runs += 1;
        if r.success && truly {
            row.ok += 1;
        } else {
            row.failures.push(format!(
                "seed {seed}: {:?} (truth reached: {truly})",
                r.reason
            ));
        }
        row.actions.push(r.actions);
        row.replans.push(r.replans);
        row.session.push(r.session_replans);
    }
    row
}

fn mean(v: &[usize]) -> f64 {
    v.iter().sum::<usize>() as f64 / v.len().max(1) as f64
}

#[test]
fn issue14_every_world_succeeds_at_fail_rate_0_and_95_percent_at_0_1() {
    let files = worlds();
    assert!(files.len() >= 25, "{} worlds", files.len());
    let (mut ok0, mut n0, mut ok1, mut n1) = (0, 0, 0, 0);
    let mut problems = Vec::new();
    println!(
        "| world | actions (p=0) | bound (derived) | hand-set | re-plans (p=0) | success p=0 | success p=0.1 | mean actions p=0.1 | re-plans p=0.1 (through the session) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut bounds = Vec::new();
    for f in &files {
        let a = sweep(f, 0.0, 10);
        let b = sweep(f, 0.1, 10);
        let world = World::load(f).unwrap();
        println!(
            "| {} | {} | {} | {} | {} | {}/{} | {}/{} | {:.1} | {} ({}) |",
            a.name,
            a.actions[0],
            a.bound,
            world.max_actions.map_or("-".into(), |b| b.to_string()),
            a.replans[0],
            a.ok,
            a.runs,
            b.ok,
            b.runs,
            mean(&b.actions),
            b.replans.iter().sum::<usize>(),
            b.session.iter().sum::<usize>()
        );
        if a.ok != a.runs {
            problems.push(format!("{}: {:?}", a.name, a.failures));
        }
        bounds.push(format!("{}: {} = {}", a.name, a.bound, a.why));
        if a.actions.iter().any(|&n| n > a.bound) {
            problems.push(format!(
                "{}: {:?} actions, bound {} ({})",
                a.name, a.actions, a.bound, a.why
            ));
        }
        // The hand-set bounds (reasoned per world) agree with the derived ones.
        if let Some(hand) = world.max_actions {
            if hand != a.bound {
                problems.push(format!(
                    "{}: hand-set bound {hand}, derived {} ({})",
                    a.name, a.bound, a.why
                ));
            }
        }
        for fl in &b.failures {
            eprintln!("p=0.1 {}: {fl}", b.name);
        }
        (ok0, n0, ok1, n1) = (ok0 + a.ok, n0 + a.runs, ok1 + b.ok, n1 + b.runs);
    }
    println!("total: p=0 {ok0}/{n0}, p=0.1 {ok1}/{n1}");
    println!("derived bounds:");
    for b in &bounds {
        println!("  {b}");
    }
    assert!(problems.is_empty(), "{problems:#?}");
    assert_eq!(ok0, n0);
    assert!(ok1 * 100 >= n1 * 95, "{ok1}/{n1} at fail rate 0.1");
}
