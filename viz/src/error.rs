//! The errors of pictures and statistics.

use std::path::PathBuf;

/// Why a recording, a plot or a statistic could not be made.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The recording could not be written.
    #[error("cannot write the recording {path}: {message}")]
    Record {
        /// The recording file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A recording could not be read back.
    #[error("cannot read the recording {path}: {message}")]
    ReadRecording {
        /// The recording file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// `--spawn` found no viewer.
    #[error(
        "no rerun viewer found: put `rerun` on PATH (`pip install rerun-sdk==0.36.3`, or run \
         scripts/rerun-venv.sh, which installs it in ~/.cache/momagraph-rerun-venv) or open the \
         recording elsewhere"
    )]
    NoViewer,
    /// The viewer would not start.
    #[error("cannot start the rerun viewer {exe}: {source}")]
    Spawn {
        /// The viewer executable.
        exe: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A plot could not be drawn or written.
    #[error("cannot write the plot {path}: {message}")]
    Plot {
        /// The plot file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A file or folder could not be read or created.
    #[error("cannot {what} {path}: {source}")]
    Io {
        /// `read`, `list`, `create`.
        what: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A graph file could not be read.
    #[error("cannot read the graph {path}: {message}")]
    Graph {
        /// The graph file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// No graph file among the inputs.
    #[error("no graph files (*.json) in {0}")]
    NoGraphs(String),
}

impl VizError {
    /// A stable machine-readable kind for the command line's `--json` errors.
    pub fn code(&self) -> &'static str {
        match self {
            VizError::Record { .. } => "write-recording",
            VizError::ReadRecording { .. } => "read-recording",
            VizError::NoViewer => "no-viewer",
            VizError::Spawn { .. } => "spawn-viewer",
            VizError::Plot { .. } => "write-plot",
            VizError::Io { .. } => "io",
            VizError::Graph { .. } => "unreadable-graph",
            VizError::NoGraphs(_) => "no-graphs",
        }
    }
}
