//! Runs one world (`cargo run -p momagraph-skills --example trace_world -- WORLD [FAIL_RATE SEED]`)
//! and prints the timeline.

use std::path::Path;

use momagraph_skills::{RunConfig, SimConfig, Simulator, World, run};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = Path::new(
        args.get(1)
            .ok_or("usage: trace_world WORLD [FAIL_RATE SEED]")?,
    );
    let fail_rate = args.get(2).map_or(Ok(0.0), |s| s.parse())?;
    let seed = args.get(3).map_or(Ok(0), |s| s.parse())?;
    let world = World::load(path)?;
    let belief_path = path
        .parent()
        .ok_or("no folder")?
        .join(world.belief.as_deref().ok_or("the world names no belief")?);
    let belief = momagraph_graph::load_graph(&belief_path)?;
    let mut sim = Simulator::new(
        world,
        SimConfig {
            seed,
            fail_rate,
            ..SimConfig::default()
        },
    );
    let r = run(belief, "belief", &mut sim, &RunConfig::default())?;
    println!("{}", serde_json::to_string_pretty(&r)?);
    Ok(())
}
