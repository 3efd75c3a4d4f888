//! Writing [`Story`]s to a rerun recording (`.rrd`), reading one back, and
//! opening one in a viewer.
//!
//! The recording is made without rerun's logging SDK (which brings a gRPC
//! client, TLS and ~380 crates): the rows are collected into rerun chunks
//! (`re_chunk`, archetypes of `re_sdk_types`), one chunk per entity and
//! set of timelines, and the file is encoded with `re_log_encoding`: the
//! stream header, the recording's store info, the chunks, and the footer
//! with its manifest. The format is that of rerun 0.36.3; its viewer and
//! `rerun rrd verify` read it.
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

use indexmap::IndexMap;
use re_chunk::{RowId, TimePoint, Timeline};
use re_log_encoding::{CrateVersion, DecoderApp, EncodingOptions};
use re_log_types::{LogMsg, SetStoreInfo, StoreId, StoreInfo, StoreKind, StoreSource};
use re_sdk_types::archetypes as arch;
use re_sdk_types::components::TextLogLevel;
use re_sdk_types::{AsComponents, SerializedComponentBatch};

use crate::error::VizError;
use crate::scene::{Level, Story};

pub use re_chunk::Chunk;

/// The rerun crates recordings are made with, for callers that inspect
/// recorded chunks (component descriptors, component types).
pub mod external {
    pub use {re_chunk, re_log_encoding, re_log_types, re_sdk_types};
}

/// The application id of momagraph's recordings.
pub const APP_ID: &str = "momagraph";

/// The rerun version whose format recordings are written in.
pub const RERUN_VERSION: &str = "0.36.3";

/// The largest recording [`read_rrd`] reads (bytes): recordings of runs
/// are a few hundred kilobytes.
pub const MAX_READ_BYTES: u64 = 1 << 30;

fn f32s(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn level(l: Level) -> &'static str {
    match l {
        Level::Info => TextLogLevel::INFO,
        Level::Warn => TextLogLevel::WARN,
        Level::Error => TextLogLevel::ERROR,
    }
}

/// One row: its id, its time and its component columns.
type Row = (RowId, TimePoint, Vec<SerializedComponentBatch>);

/// Rows collected per entity and set of timelines, in the order the
/// entities first appear; each becomes one chunk.
#[derive(Default)]
struct Rows {
    chunks: IndexMap<(String, Vec<String>), Vec<Row>>,
}

impl Rows {
    fn add(&mut self, entity: String, time: &TimePoint, batches: Vec<SerializedComponentBatch>) {
        let timelines = time.timeline_names().map(|t| t.to_string()).collect();
        self.chunks.entry((entity, timelines)).or_default().push((
            RowId::new(),
            time.clone(),
            batches,
        ));
    }

    fn log(&mut self, entity: String, time: &TimePoint, what: &dyn AsComponents) {
        self.add(entity, time, what.as_serialized_batches());
    }
}

/// The rows of `story`, at the times of its frames.
fn collect(rows: &mut Rows, story: &Story) {
    let fixed = TimePoint::STATIC;
    rows.log(story.path("world"), &fixed, &arch::ViewCoordinates::FLU());
    if !story.places.is_empty() {
        rows.log(
            story.path("world/places"),
            &fixed,
            &arch::Points3D::new(story.places.iter().map(|p| f32s(p.center)))
                .with_labels(story.places.iter().map(|p| p.name.clone()))
                .with_colors([crate::scene::PLACE])
                .with_radii([0.03])
                .with_show_labels(true),
        );
    }
    let step = Timeline::new_sequence(story.timeline);
    let sim_time = Timeline::new_duration(crate::scene::SIM_TIME);
    for f in &story.frames {
        let mut t = TimePoint::default().with(step, f.index);
        if let Some(s) = f.time_s {
            // Durations are nanoseconds; simulated time is never negative.
            t.insert(sim_time, (s.max(0.0) * 1e9).round() as i64);
        }
        if let Some(g) = &f.graph {
            let mut batches = arch::GraphNodes::new(g.nodes.iter().map(|n| n.id.clone()))
                .with_labels(g.nodes.iter().map(|n| n.label.clone()))
                .with_colors(g.nodes.iter().map(|n| n.color))
                .with_radii(g.nodes.iter().map(|n| n.radius))
                .with_show_labels(true)
                .as_serialized_batches();
            batches.extend(
                arch::GraphEdges::new(g.edges.iter().cloned())
                    .with_directed_edges()
                    .as_serialized_batches(),
            );
            rows.add(story.path("graph"), &t, batches);
        }
        if let Some(b) = &f.boxes {
            rows.log(
                story.path("world/boxes"),
                &t,
                &arch::Boxes3D::from_centers_and_sizes(
                    b.iter().map(|b| f32s(b.center)),
                    b.iter().map(|b| f32s(b.size)),
                )
                .with_labels(b.iter().map(|b| b.id.clone()))
                .with_colors(b.iter().map(|b| b.color))
                .with_show_labels(true),
            );
        }
        if let Some(p) = f.robot {
            rows.log(
                story.path("world/robot"),
                &t,
                &arch::Points3D::new([f32s(p)])
                    .with_labels(["robot"])
                    .with_colors([crate::scene::ROBOT])
                    .with_radii([0.08]),
            );
        }
        if let Some(path) = &f.path {
            rows.log(
                story.path("world/path"),
                &t,
                &arch::LineStrips3D::new([path.iter().map(|p| f32s(*p)).collect::<Vec<_>>()])
                    .with_colors([crate::scene::ROBOT]),
            );
        }
        if let Some(md) = &f.plan {
            rows.log(
                story.path("plan"),
                &t,
                &arch::TextDocument::from_markdown(md.clone()),
            );
        }
        for l in &f.log {
            rows.log(
                story.path(&format!("log/{}", l.channel.name())),
                &t,
                &arch::TextLog::new(l.text.clone()).with_level(level(l.level)),
            );
        }
    }
}

/// The messages of a recording of `stories`: the store info of a new
/// recording of [`APP_ID`], then one chunk per entity and set of
/// timelines.
pub fn record(stories: &[Story]) -> Result<Vec<LogMsg>, VizError> {
    let err = |e: &dyn std::fmt::Display| VizError::Record {
        path: PathBuf::from("<memory>"),
        message: e.to_string(),
    };
    let store_id = StoreId::random(StoreKind::Recording, APP_ID);
    let source = StoreSource::Other(format!("momagraph {}", env!("CARGO_PKG_VERSION")));
    let mut msgs = vec![LogMsg::SetStoreInfo(SetStoreInfo {
        row_id: *RowId::new(),
        info: StoreInfo::new(store_id.clone(), source),
    })];
    let mut rows = Rows::default();
    for s in stories {
        collect(&mut rows, s);
    }
    for ((entity, _), rows) in rows.chunks {
        let builder = rows
            .into_iter()
            .fold(Chunk::builder(entity.as_str()), |b, (id, time, batches)| {
                b.with_serialized_batches(id, time, batches)
            });
        let chunk = builder.build().map_err(|e| err(&e))?;
        let arrow = chunk.to_arrow_msg().map_err(|e| err(&e))?;
        msgs.push(LogMsg::ArrowMsg(store_id.clone(), arrow));
    }
    Ok(msgs)
}

/// Encodes `msgs` as an `.rrd` stream (compressed, with a footer) into `out`.
fn encode_into(msgs: &[LogMsg], out: impl std::io::Write) -> Result<(), String> {
    let mut enc = re_log_encoding::Encoder::new_eager(
        CrateVersion::LOCAL,
        EncodingOptions::PROTOBUF_COMPRESSED,
        out,
    )
    .map_err(|e| e.to_string())?;
    for m in msgs {
        enc.append(m).map_err(|e| e.to_string())?;
    }
    enc.finish().map_err(|e| e.to_string())?;
    enc.flush_blocking().map_err(|e| e.to_string())?;
    let _ = enc.into_inner().map_err(|e| e.to_string())?;
    Ok(())
}

/// The bytes of an `.rrd` file of `msgs`.
pub fn encode(msgs: &[LogMsg]) -> Result<Vec<u8>, VizError> {
    let mut out = Vec::new();
    encode_into(msgs, &mut out).map_err(|message| VizError::Record {
        path: PathBuf::from("<memory>"),
        message,
    })?;
    Ok(out)
}

/// Writes `stories` to the recording file `path`. The file is written
/// beside it first and renamed at the end, so that a failure leaves an
/// earlier file of that name as it was.
pub fn write_rrd(path: &Path, stories: &[Story]) -> Result<(), VizError> {
    let err = |message: String| VizError::Record {
        path: path.to_path_buf(),
        message,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty())
        && !dir.is_dir()
    {
        return Err(err(format!("the folder {} does not exist", dir.display())));
    }
    if path.is_dir() {
        return Err(err("it is a folder".to_string()));
    }
    let msgs = record(stories).map_err(|e| match e {
        VizError::Record { message, .. } => err(message),
        other => other,
    })?;
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let result = (|| {
        let file = std::fs::File::create(&partial).map_err(|e| err(e.to_string()))?;
        let mut out = std::io::BufWriter::new(file);
        encode_into(&msgs, &mut out).map_err(err)?;
        let file = out.into_inner().map_err(|e| err(e.error().to_string()))?;
        file.sync_all().map_err(|e| err(e.to_string()))?;
        drop(file);
        std::fs::rename(&partial, path).map_err(|e| err(e.to_string()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    result
}

/// Decodes an `.rrd` stream into its messages; `what` names it in errors.
/// A stream with chunks but no footer manifest (a file cut short) is an
/// error.
pub fn decode(bytes: &[u8], what: &Path) -> Result<Vec<LogMsg>, VizError> {
    let err = |message: String| VizError::ReadRecording {
        path: what.to_path_buf(),
        message,
    };
    let mut decoder = DecoderApp::decode_eager(bytes).map_err(|e| err(e.to_string()))?;
    let msgs = decoder
        .by_ref()
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(e.to_string()))?;
    let manifests = decoder.rrd_manifests().map_err(|e| err(e.to_string()))?;
    let has_chunks = msgs.iter().any(|m| matches!(m, LogMsg::ArrowMsg(..)));
    if has_chunks && manifests.is_empty() {
        return Err(err(
            "the stream ends before its footer: the file was cut short".to_string(),
        ));
    }
    Ok(msgs)
}

/// Reads the recording file `path` back into its messages (at most
/// [`MAX_READ_BYTES`]).
pub fn read_rrd(path: &Path) -> Result<Vec<LogMsg>, VizError> {
    let io = |source| VizError::Io {
        what: "read",
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_READ_BYTES {
        return Err(VizError::ReadRecording {
            path: path.to_path_buf(),
            message: format!("{len} bytes, more than the {MAX_READ_BYTES} read"),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    decode(&bytes, path)
}

/// The chunks of recorded messages, in order.
pub fn chunks(msgs: &[LogMsg]) -> Result<Vec<Chunk>, VizError> {
    msgs.iter()
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(_, a) => {
                Some(
                    Chunk::from_arrow_msg(a).map_err(|e| VizError::ReadRecording {
                        path: PathBuf::from("<memory>"),
                        message: e.to_string(),
                    }),
                )
            }
            _ => None,
        })
        .collect()
}

/// The application ids of the recordings whose store info `msgs` hold.
pub fn recordings(msgs: &[LogMsg]) -> Vec<String> {
    msgs.iter()
        .filter_map(|m| match m {
            LogMsg::SetStoreInfo(s) if s.info.store_id.kind() == StoreKind::Recording => {
                Some(s.info.application_id().as_str().to_string())
            }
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
        let venv = std::env::var_os("MOMAGRAPH_RERUN_VENV")
            .map(PathBuf::from)
            .or_else(|| {
                std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/momagraph-rerun-venv"))
            })?;
        let c = venv.join("bin/rerun");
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unreadable_bytes_are_an_error_naming_the_file() {
        let e = decode(b"not a recording", Path::new("x.rrd")).unwrap_err();
        assert!(e.to_string().contains("x.rrd"), "{e}");
        assert_eq!(e.code(), "read-recording");
    }

    #[test]
    fn a_truncated_recording_is_an_error() {
        let story = Story {
            root: String::new(),
            timeline: crate::scene::STEP,
            places: Vec::new(),
            frames: vec![crate::scene::Frame {
                log: vec![crate::scene::LogLine {
                    channel: crate::scene::Channel::Skill,
                    level: Level::Info,
                    text: "navigate start near-stove: ok".to_string(),
                }],
                ..Default::default()
            }],
        };
        let bytes = encode(&record(&[story]).unwrap()).unwrap();
        assert_eq!(&bytes[..4], b"RRF2");
        let whole = decode(&bytes, Path::new("whole.rrd")).unwrap();
        assert_eq!(chunks(&whole).unwrap().len(), 2, "world and log/skill");
        // Cut in a chunk or in the footer's manifest. (A cut in the last
        // few bytes, the fixed-size stream footer after the manifest, is
        // not noticed: the messages and the manifest are whole.)
        for cut in [bytes.len() / 3, bytes.len() / 2, 2 * bytes.len() / 3] {
            let e = decode(&bytes[..cut], Path::new("cut.rrd")).unwrap_err();
            assert!(e.to_string().contains("cut.rrd"), "{e}");
        }
    }
}
