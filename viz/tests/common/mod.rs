//! The several-knobs stove run (the true knob is the third most likely of
//! four hypotheses for the front left burner), shared by the viz tests.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use momagraph_graph::load_graph;
use momagraph_skills::{Report, RunConfig, SimConfig, Simulator, World, run};

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The world of the several-knobs stove run.
pub const KNOBS_WORLD: &str = "kitchen_t4_true_knob_third.json";

/// Runs the closed loop on `examples/worlds/<name>` from its belief.
pub fn run_world(name: &str) -> Report {
    let wpath = root().join("examples/worlds").join(name);
    let world = World::load(&wpath).unwrap();
    let bpath = wpath
        .parent()
        .unwrap()
        .join(world.belief.as_deref().unwrap());
    let belief = load_graph(&bpath).unwrap();
    world.check_against(&belief).unwrap();
    let mut sim = Simulator::new(world, SimConfig::default());
    run(belief, "belief", &mut sim, &RunConfig::default()).unwrap()
}

/// A scratch folder of this test process.
pub fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("momagraph-viz-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
