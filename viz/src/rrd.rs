//! Writing [`Story`]s to a rerun recording (`.rrd`), and opening one in a
//! viewer.
//!
//! Entities, under each story's root (see [`Story::path`]):
//!
//! | entity | archetype | when |
//! |---|---|---|
//! | `graph` | `GraphNodes` + `GraphEdges` (directed) | every frame |
//! | `world` | `ViewCoordinates` FLU (x forward, y left, z up) | static |
//! | `world/places` | `Points3D` with labels | static |
//! | `world/boxes` | `Boxes3D` with labels, coloured by state | every frame |
//! | `world/robot` | `Points3D` | frame 0 and when the robot moves |
//! | `world/path` | `LineStrips3D` | when the robot moves |
//! | `plan` | `TextDocument` (markdown) | when the plan or its step changes |
//! | `log/plan`, `log/skill`, `log/observation`, `log/update`, `log/replan` | `TextLog` | their lines |
//!
//! Timelines: the story's sequence timeline (`step` for runs and graphs,
//! `plan_step` for plans) and, for runs, `sim_time` (simulated seconds).
//! Wall-clock `log_time` is not recorded, so that recordings of the same
//! run differ only in their ids.

use std::path::{Path, PathBuf};

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::VizError;
use crate::scene::{Level, Story};

/// The application id of momagraph's recordings.
pub const APP_ID: &str = "momagraph";

fn f32s(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn level(l: Level) -> &'static str {
    match l {
        Level::Info => rerun::TextLogLevel::INFO,
        Level::Warn => rerun::TextLogLevel::WARN,
        Level::Error => rerun::TextLogLevel::ERROR,
    }
}

/// Logs `story` to `rec`.
pub fn record(rec: &RecordingStream, story: &Story) -> Result<(), rerun::RecordingStreamError> {
    rec.log_static(story.path("world"), &rerun::ViewCoordinates::FLU())?;
    if !story.places.is_empty() {
        rec.log_static(
            story.path("world/places"),
            &rerun::Points3D::new(story.places.iter().map(|p| f32s(p.center)))
                .with_labels(story.places.iter().map(|p| p.name.clone()))
                .with_colors([crate::scene::PLACE])
                .with_radii([0.03]),
        )?;
    }
    for f in &story.frames {
        rec.set_time_sequence(story.timeline, f.index);
        if let Some(t) = f.time_s {
            rec.set_duration_secs(crate::scene::SIM_TIME, t);
        }
        if let Some(g) = &f.graph {
            rec.log(
                story.path("graph"),
                &[
                    &rerun::GraphNodes::new(g.nodes.iter().map(|n| n.id.clone()))
                        .with_labels(g.nodes.iter().map(|n| n.label.clone()))
                        .with_colors(g.nodes.iter().map(|n| n.color))
                        .with_radii(g.nodes.iter().map(|n| n.radius))
                        .with_show_labels(true) as &dyn rerun::AsComponents,
                    &rerun::GraphEdges::new(g.edges.iter().cloned()).with_directed_edges(),
                ],
            )?;
        }
        if let Some(b) = &f.boxes {
            rec.log(
                story.path("world/boxes"),
                &rerun::Boxes3D::from_centers_and_sizes(
                    b.iter().map(|b| f32s(b.center)),
                    b.iter().map(|b| f32s(b.size)),
                )
                .with_labels(b.iter().map(|b| b.id.clone()))
                .with_colors(b.iter().map(|b| b.color)),
            )?;
        }
        if let Some(p) = f.robot {
            rec.log(
                story.path("world/robot"),
                &rerun::Points3D::new([f32s(p)])
                    .with_labels(["robot"])
                    .with_colors([crate::scene::ROBOT])
                    .with_radii([0.08]),
            )?;
        }
        if let Some(path) = &f.path {
            rec.log(
                story.path("world/path"),
                &rerun::LineStrips3D::new([path.iter().map(|p| f32s(*p)).collect::<Vec<_>>()])
                    .with_colors([crate::scene::ROBOT]),
            )?;
        }
        if let Some(md) = &f.plan {
            rec.log(
                story.path("plan"),
                &rerun::TextDocument::from_markdown(md.clone()),
            )?;
        }
        for l in &f.log {
            rec.log(
                story.path(&format!("log/{}", l.channel.name())),
                &rerun::TextLog::new(l.text.clone()).with_level(level(l.level)),
            )?;
        }
    }
    rec.reset_time();
    Ok(())
}

fn builder() -> RecordingStreamBuilder {
    RecordingStreamBuilder::new(APP_ID)
}

fn no_wall_clock(rec: &RecordingStream) {
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
}

/// Writes `stories` to the recording file `path`. The file is written
/// beside it first and renamed at the end, so that a failure leaves an
/// earlier file of that name as it was.
pub fn write_rrd(path: &Path, stories: &[Story]) -> Result<(), VizError> {
    let err = |message: String| VizError::Record {
        path: path.to_path_buf(),
        message,
    };
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(err(format!("the folder {} does not exist", dir.display())));
        }
    }
    let result = (|| {
        let rec = builder().save(&partial).map_err(|e| err(e.to_string()))?;
        no_wall_clock(&rec);
        for s in stories {
            record(&rec, s).map_err(|e| err(e.to_string()))?;
        }
        rec.flush_blocking().map_err(|e| err(e.to_string()))?;
        // Dropping the file sink writes the footer and closes the file.
        rec.disconnect();
        drop(rec);
        std::fs::rename(&partial, path).map_err(|e| err(e.to_string()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result
}

/// Records `stories` in memory and returns the messages (for tests and
/// tools that inspect a recording without a file).
pub fn record_in_memory(stories: &[Story]) -> Result<Vec<rerun::log::LogMsg>, VizError> {
    let err = |e: &dyn std::fmt::Display| VizError::Record {
        path: PathBuf::from("<memory>"),
        message: e.to_string(),
    };
    let (rec, storage) = builder().memory().map_err(|e| err(&e))?;
    no_wall_clock(&rec);
    for s in stories {
        record(&rec, s).map_err(|e| err(&e))?;
    }
    rec.flush_blocking().map_err(|e| err(&e))?;
    Ok(storage.take())
}

/// The chunks of recorded messages: entity path, timeline names and the
/// number of rows, in order (for tests).
pub fn chunks(msgs: &[rerun::log::LogMsg]) -> Vec<rerun::log::Chunk> {
    msgs.iter()
        .filter_map(|m| match m {
            rerun::log::LogMsg::ArrowMsg(_, a) => rerun::log::Chunk::from_arrow_msg(a).ok(),
            _ => None,
        })
        .collect()
}

/// The rerun viewer to open recordings with: `rerun` on `PATH`, else the
/// one in the venv of `scripts/rerun-venv.sh`.
pub fn find_viewer() -> Option<PathBuf> {
    let on_path = std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join("rerun"))
            .find(|c| c.is_file())
    });
    on_path.or_else(|| {
        let home = std::env::var_os("HOME")?;
        let c = Path::new(&home).join(".cache/momagraph-rerun-venv/bin/rerun");
        c.is_file().then_some(c)
    })
}

/// Opens the recording `path` in a rerun viewer (a separate process that
/// outlives this one).
pub fn spawn_viewer(path: &Path) -> Result<PathBuf, VizError> {
    let exe = find_viewer().ok_or(VizError::NoViewer)?;
    std::process::Command::new(&exe)
        .arg(path)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .map_err(|source| VizError::Spawn {
            exe: exe.clone(),
            source,
        })?;
    Ok(exe)
}
