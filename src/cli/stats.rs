//! `momagraph stats`: dataset statistics of task scene graphs, as a table
//! and as SVG and PNG plots.

use std::path::PathBuf;

use clap::Args;
use momagraph_viz::Stats;
use momagraph_viz::stats::{expand_inputs, read_graph};
use serde_json::json;

use super::output::{Failure, emit};

/// Arguments of `momagraph stats`.
#[derive(Debug, Args)]
#[command(
    long_about = "Count what a set of task scene graphs holds and draw it: graphs per room \
type and tier (from the file names `<room>_t<N>_<task>.json`, else the scene id), graphs by \
action type and function type (a heat map), edges per functional and spatial relation, nodes \
per object label (the top N), and nodes and edges per graph. Prints a table (or --json) and \
writes each plot as SVG and PNG into --out. A folder stands for its *.json files (not \
recursive).",
    after_help = "Exit status: 0 the statistics were printed and the plots written, 1 a graph \
could not be read (nothing is counted unless --skip-unreadable) or a plot could not be \
written, 2 usage error."
)]
pub struct StatsArgs {
    /// Graph files, or folders of them.
    #[arg(value_name = "GRAPHS", required = true)]
    pub graphs: Vec<PathBuf>,
    /// The folder the plots go to (created if needed).
    #[arg(long, value_name = "DIR", default_value = "momagraph-stats")]
    pub out: PathBuf,
    /// Print the table only; write no plots.
    #[arg(long, conflicts_with = "out")]
    pub no_plots: bool,
    /// How many of the most frequent labels to show.
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = clap::value_parser!(u16).range(1..))]
    pub top: u16,
    /// Leave out graphs that cannot be read (each is named on stderr).
    #[arg(long)]
    pub skip_unreadable: bool,
    /// Print one JSON object (all counts, the plots written) instead; errors too.
    #[arg(long)]
    pub json: bool,
}

/// Runs the verb and returns the exit code.
pub fn run(args: StatsArgs) -> u8 {
    match execute(&args) {
        Ok(code) => code,
        Err(f) => f.report(args.json),
    }
}

fn execute(args: &StatsArgs) -> Result<u8, Failure> {
    let fail = |e: &momagraph_viz::VizError| Failure::from_error(e.code(), e);
    let files = expand_inputs(&args.graphs).map_err(|e| fail(&e))?;
    let mut graphs = Vec::new();
    let mut skipped = Vec::new();
    for f in files {
        match read_graph(&f) {
            Ok(g) => graphs.push((f, g)),
            Err(e) if args.skip_unreadable => {
                eprintln!("skipped: {e}");
                skipped.push(f.display().to_string());
            }
            Err(e) => return Err(fail(&e).at(f.display().to_string())),
        }
    }
    let stats = Stats::collect(&graphs);
    let top = usize::from(args.top);
    let plots = if args.no_plots {
        Vec::new()
    } else {
        plots(args, &stats, top)?
    };
    Ok(emit(
        args.json,
        || {
            let mut v =
                serde_json::to_value(&stats).unwrap_or_else(|e| json!({"error": e.to_string()}));
            v["status"] = json!("ok");
            v["skipped"] = json!(skipped);
            v["plots"] = json!(
                plots
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
            );
            v
        },
        || {
            let mut t = stats.table(top);
            if !skipped.is_empty() {
                t.push_str(&format!("\nskipped (unreadable): {}\n", skipped.len()));
            }
            if !plots.is_empty() {
                t.push_str(&format!(
                    "\n{} plots written to {}\n",
                    plots.len(),
                    args.out.display()
                ));
            }
            t
        },
    ))
}

#[cfg(feature = "plots")]
fn plots(args: &StatsArgs, stats: &Stats, top: usize) -> Result<Vec<PathBuf>, Failure> {
    momagraph_viz::plots::write_plots(&args.out, stats, top)
        .map_err(|e| Failure::from_error(e.code(), &e).at(args.out.display().to_string()))
}

#[cfg(not(feature = "plots"))]
fn plots(args: &StatsArgs, _stats: &Stats, _top: usize) -> Result<Vec<PathBuf>, Failure> {
    Err(Failure::usage(
        "this momagraph was built without plots (cargo feature `plots`); use --no-plots",
    )
    .at(args.out.display().to_string()))
}
