//! `momagraph demo`: the main job on built-in data.

use clap::Args;

/// Arguments of `momagraph demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {}

/// Runs the demo and returns the process exit code.
pub fn run(_args: DemoArgs) -> u8 {
    // Filled in as the pipeline lands: validate, compile, plan the examples.
    0
}
