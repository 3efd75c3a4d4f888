//! `momagraph viz`: a rerun recording of a graph alone; and the `--rrd` /
//! `--spawn` flags that `plan`, `run` and `demo` share ([`RecordArgs`]).
//! What a recording holds is documented in viz/README.md.

use std::path::PathBuf;

use clap::Args;
use momagraph_viz::Story;
use serde_json::json;

use super::output::{EXIT_BAD_INPUT, Failure, emit, input_name};

/// The recording flags of `plan`, `run` and `demo`.
#[derive(Debug, Clone, Args)]
pub struct RecordArgs {
    /// Write a rerun recording (.rrd) of the graph, the plan and, for runs,
    /// the execution timeline (viz/README.md).
    #[arg(long, value_name = "OUT.rrd")]
    pub rrd: Option<PathBuf>,
    /// Open the recording in a rerun viewer (`rerun` on PATH or the venv of
    /// scripts/rerun-venv.sh); without --rrd it is written to a temporary file.
    #[arg(long)]
    pub spawn: bool,
}

impl RecordArgs {
    /// Whether a recording was asked for.
    pub fn wanted(&self) -> bool {
        self.rrd.is_some() || self.spawn
    }
}

/// Arguments of `momagraph viz`.
#[derive(Debug, Args)]
#[command(
    long_about = "Write a rerun recording of a task scene graph: the graph as rerun graph \
nodes and edges (each functional edge a node labelled and coloured by its relation, \
hypotheses faded with their confidence, arrows from parts to their wholes, objects coloured \
by state), the boxes in 3-D in the robot frame with labels, and the places the robot can \
stand at (from the compiled task, when the graph compiles). `plan`, `run` and `demo` take \
--rrd too, for the plan and the execution timeline. Open a recording with `rerun OUT.rrd` \
(pip install rerun-sdk==0.36.3, or scripts/rerun-venv.sh).",
    after_help = "Exit status: 0 the recording was written, 1 bad input or the recording \
could not be written (or no viewer for --spawn), 2 usage error."
)]
pub struct VizArgs {
    /// The task scene graph (JSON); `-` reads standard input.
    #[arg(value_name = "GRAPH.json")]
    pub graph: PathBuf,
    /// Where to write the recording, and whether to open it.
    #[command(flatten)]
    pub record: RecordArgs,
    /// Print one JSON object (the file written, entities) instead; errors too.
    #[arg(long)]
    pub json: bool,
}

/// Runs the verb and returns the exit code.
pub fn run(args: VizArgs) -> u8 {
    if !args.record.wanted() {
        return Failure::usage("nothing to do: give --rrd OUT.rrd, --spawn, or both")
            .report(args.json);
    }
    let name = input_name(&args.graph);
    let text = match super::output::read_input(&args.graph, "graph") {
        Ok(t) => t,
        Err(f) => return f.report(args.json),
    };
    let g = match momagraph_graph::json::parse_graph(&text) {
        Ok(g) => g,
        Err(e) => {
            return Failure::new(EXIT_BAD_INPUT, "parse", format!("cannot read {name}: {e}"))
                .at(name)
                .report(args.json);
        }
    };
    let (places, why) = momagraph_viz::scene::places_of_graph(&g, &name);
    if let (Some(why), false) = (&why, args.json) {
        eprintln!("note: no places drawn, the graph does not compile: {why}");
    }
    let story = momagraph_viz::graph_story(&g, places);
    match write(&args.record, &[story], "viz") {
        Ok(done) => emit(
            args.json,
            || {
                json!({
                    "status": "written",
                    "rrd": done.path.display().to_string(),
                    "bytes": done.bytes,
                    "viewer": done.viewer.as_ref().map(|v| v.display().to_string()),
                    "nodes": g.nodes.len(),
                    "edges": g.edges.len(),
                    "places_note": why,
                })
            },
            || done.text(),
        ),
        Err(f) => f.report(args.json),
    }
}

/// A recording written (and perhaps opened).
pub struct Written {
    /// The file.
    pub path: PathBuf,
    /// Its size.
    pub bytes: u64,
    /// The viewer started on it, for --spawn.
    pub viewer: Option<PathBuf>,
}

impl Written {
    /// One line for people.
    pub fn text(&self) -> String {
        let mut s = format!(
            "recording written to {} ({} bytes)\n",
            self.path.display(),
            self.bytes
        );
        if let Some(v) = &self.viewer {
            s.push_str(&format!("opened in {}\n", v.display()));
        }
        s
    }
}

fn target(record: &RecordArgs, verb: &str) -> PathBuf {
    record.rrd.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("momagraph-{verb}-{}.rrd", std::process::id()))
    })
}

/// Writes `stories` where `record` says and opens a viewer for --spawn.
#[cfg(feature = "rerun")]
pub fn write(record: &RecordArgs, stories: &[Story], verb: &str) -> Result<Written, Failure> {
    let path = target(record, verb);
    let fail = |e: &momagraph_viz::VizError, p: &std::path::Path| {
        Failure::from_error(e.code(), e).at(p.display().to_string())
    };
    momagraph_viz::rrd::write_rrd(&path, stories).map_err(|e| fail(&e, &path))?;
    let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    let viewer = if record.spawn {
        Some(momagraph_viz::rrd::spawn_viewer(&path).map_err(|e| fail(&e, &path))?)
    } else {
        None
    };
    Ok(Written {
        path,
        bytes,
        viewer,
    })
}

/// Without the cargo feature `rerun` there are no recordings.
#[cfg(not(feature = "rerun"))]
pub fn write(record: &RecordArgs, _stories: &[Story], verb: &str) -> Result<Written, Failure> {
    let path = target(record, verb);
    Err(Failure::usage(
        "this momagraph was built without rerun recordings (cargo feature `rerun`, on by \
         default): rebuild with `--features rerun` (viz/README.md)",
    )
    .at(path.display().to_string()))
}

/// For `run` and `demo`: writes the recording of the reports (each under
/// its own root when there are several) and says so on stderr, unless
/// `quiet`; an error is reported by the caller.
pub fn record_runs(
    record: &RecordArgs,
    runs: &[(&str, &momagraph::skills::Report)],
    verb: &str,
    quiet: bool,
) -> Result<(), Failure> {
    if !record.wanted() {
        return Ok(());
    }
    let stories: Vec<Story> = runs
        .iter()
        .map(|(name, r)| {
            let s = momagraph_viz::scene::run_story_of(r, name);
            if runs.len() > 1 {
                s.under(&format!("loops/{name}"))
            } else {
                s
            }
        })
        .collect();
    let done = write(record, &stories, verb)?;
    if !quiet {
        eprint!("{}", done.text());
    }
    Ok(())
}
