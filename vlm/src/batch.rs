//! The reward over JSON lines, for RL loops.
//!
//! Each input line is an object `{"id": ..., "pred": "<model output>", "gt":
//! <graph>, "length": N}`: `id` is optional and copied to the output (any
//! JSON value), `pred` is the raw model output (reasoning and `Answer:`
//! line), `gt` is the ground-truth graph as a JSON object (either form) or as
//! a string holding one, and `length` optionally gives the output's length in
//! the penalty's unit (tokens) when the caller counted it; otherwise the
//! [`LengthMeasure`] measures `pred`. Blank lines are skipped. Consecutive
//! lines with the same `gt` text (the rollouts of one prompt in an RL loop)
//! read and reduce it once.
//!
//! Each output line is `{"id", "action", "nodes", "edges", "format",
//! "length", "overall"}`, or `{"id", "line", "error"}` for a line that cannot
//! be scored (not JSON, no `pred`, an unreadable ground truth): one bad line
//! never stops the batch.

use std::borrow::Cow;
use std::io::{BufRead, Write};

use momagraph_graph::json::{from_value, parse_graph};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use serde_json::value::RawValue;

use crate::length::LengthMeasure;
use crate::reward::{Reward, RewardConfig, ScoreGraph, score_text, score_text_full};

/// Why a batch stopped (only I/O; bad lines are reported in the output).
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// Reading the input failed.
    #[error("cannot read line {line}: {source}")]
    Read {
        /// 1-based line number.
        line: usize,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// Writing the output failed.
    #[error("cannot write the scores: {0}")]
    Write(#[source] std::io::Error),
}

/// Counts of a finished batch.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BatchSummary {
    /// Lines scored.
    pub scored: usize,
    /// Lines that could not be scored.
    pub errors: usize,
    /// Mean overall reward of the scored lines (0 when none).
    pub mean_overall: f64,
}

#[derive(Deserialize)]
struct Line<'a> {
    #[serde(default)]
    id: Option<Value>,
    #[serde(borrow)]
    pred: Cow<'a, str>,
    #[serde(borrow)]
    gt: &'a RawValue,
    #[serde(default)]
    length: Option<f64>,
}

/// Which way lines are scored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ScorePath {
    /// The fast path ([`crate::fast`]) where it applies, else the full one.
    #[default]
    Fast,
    /// Always the full path (a `Value`, a `TaskGraph`, its reduction): the
    /// reference the fast path is tested and benchmarked against.
    Full,
}

/// The ground truth of the previous line, reduced, keyed by its raw text;
/// and the path lines are scored by.
#[derive(Default)]
pub struct GtCache {
    last: Option<(String, ScoreGraph)>,
    path: ScorePath,
}

impl GtCache {
    /// An empty cache for lines scored by `path`.
    pub fn new(path: ScorePath) -> GtCache {
        GtCache { last: None, path }
    }

    fn get(&mut self, raw: &str) -> Result<&ScoreGraph, String> {
        let hit = self.last.as_ref().is_some_and(|(k, _)| k == raw);
        if !hit {
            let fast = match self.path {
                ScorePath::Fast => crate::fast::reduce_graph(raw),
                ScorePath::Full => None,
            };
            let g = match fast {
                Some(g) => g,
                None => {
                    let v: Value = serde_json::from_str(raw).map_err(|e| e.to_string())?;
                    let g = match v {
                        Value::String(s) => parse_graph(&s),
                        v => from_value(v),
                    }
                    .map_err(|e| e.to_string())?;
                    ScoreGraph::from_graph(&g)
                }
            };
            match &mut self.last {
                // Reuse the key's buffer.
                Some((k, cached)) => {
                    k.clear();
                    k.push_str(raw);
                    *cached = g;
                }
                None => self.last = Some((raw.to_string(), g)),
            }
        }
        match &self.last {
            Some((_, g)) => Ok(g),
            None => Err("internal: ground truth cache is empty".into()),
        }
    }
}

/// Writes `{"id", "action", "nodes", "edges", "format", "length",
/// "overall"}` (no `id` when the line had none), as serde_json writes the
/// struct, without going through a flattened map.
fn write_scored(buf: &mut Vec<u8>, id: Option<&Value>, r: &Reward) -> serde_json::Result<()> {
    buf.push(b'{');
    if let Some(id) = id {
        buf.extend_from_slice(b"\"id\":");
        serde_json::to_writer(&mut *buf, id)?;
        buf.push(b',');
    }
    let terms = [
        ("action", r.action),
        ("nodes", r.nodes),
        ("edges", r.edges),
        ("format", r.format),
        ("length", r.length),
        ("overall", r.overall),
    ];
    for (i, (name, v)) in terms.into_iter().enumerate() {
        if i > 0 {
            buf.push(b',');
        }
        buf.push(b'"');
        buf.extend_from_slice(name.as_bytes());
        buf.extend_from_slice(b"\":");
        serde_json::to_writer(&mut *buf, &v)?;
    }
    buf.push(b'}');
    Ok(())
}

#[derive(Serialize)]
struct Failed<'a> {
    #[serde(skip_serializing_if = "Option::is_none")]
    id: Option<&'a Value>,
    line: usize,
    error: String,
}

/// Scores one input line (see the module documentation); the id comes back
/// with the result.
pub fn score_line(
    line: &str,
    cache: &mut GtCache,
    measure: &LengthMeasure,
    cfg: &RewardConfig,
) -> Result<(Option<Value>, Reward), (Option<Value>, String)> {
    let l: Line =
        serde_json::from_str(line).map_err(|e| (None, format!("not a score line: {e}")))?;
    let path = cache.path;
    let gt = match cache.get(l.gt.get()) {
        Ok(g) => g,
        Err(e) => return Err((l.id, format!("gt: {e}"))),
    };
    let len = match l.length {
        Some(n) => n,
        None => match measure.measure(&l.pred) {
            Ok(n) => n,
            Err(e) => return Err((l.id, e.to_string())),
        },
    };
    let reward = match path {
        ScorePath::Fast => score_text(&l.pred, gt, len, cfg),
        ScorePath::Full => score_text_full(&l.pred, gt, len, cfg),
    };
    Ok((l.id, reward))
}

/// Scores every line of `input`, writing one JSON line per input line.
pub fn score_jsonl(
    input: impl BufRead,
    out: impl Write,
    measure: &LengthMeasure,
    cfg: &RewardConfig,
) -> Result<BatchSummary, BatchError> {
    score_jsonl_with(input, out, measure, cfg, ScorePath::Fast)
}

/// [`score_jsonl`] by the given path (the output is the same either way).
pub fn score_jsonl_with(
    mut input: impl BufRead,
    mut out: impl Write,
    measure: &LengthMeasure,
    cfg: &RewardConfig,
    path: ScorePath,
) -> Result<BatchSummary, BatchError> {
    let mut summary = BatchSummary::default();
    let mut total = 0.0;
    let mut buf = Vec::with_capacity(256);
    let mut cache = GtCache::new(path);
    let mut text = String::with_capacity(4096);
    for i in 0.. {
        text.clear();
        let read = input
            .read_line(&mut text)
            .map_err(|source| BatchError::Read {
                line: i + 1,
                source,
            })?;
        if read == 0 {
            break;
        }
        // As `BufRead::lines`: without the `\n` or `\r\n` ending.
        let line = match text.strip_suffix('\n') {
            Some(l) => l.strip_suffix('\r').unwrap_or(l),
            None => &text,
        };
        if line.trim().is_empty() {
            continue;
        }
        buf.clear();
        let written = match score_line(line, &mut cache, measure, cfg) {
            Ok((id, reward)) => {
                summary.scored += 1;
                total += reward.overall;
                write_scored(&mut buf, id.as_ref(), &reward)
            }
            Err((id, error)) => {
                summary.errors += 1;
                serde_json::to_writer(
                    &mut buf,
                    &Failed {
                        id: id.as_ref(),
                        line: i + 1,
                        error,
                    },
                )
            }
        };
        written.map_err(|e| BatchError::Write(e.into()))?;
        buf.push(b'\n');
        out.write_all(&buf).map_err(BatchError::Write)?;
    }
    out.flush().map_err(BatchError::Write)?;
    if summary.scored > 0 {
        summary.mean_overall = total / summary.scored as f64;
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn scores_lines_reports_bad_ones_and_keeps_going() {
        let gt = r#"{"task_instruction": "t", "action_type": "press", "function_type": "device_control", "nodes": ["switch", "lamp"], "edges": []}"#;
        let pred = format!("Answer: {gt}");
        let input = format!(
            "{}\n\nnot json\n{}\n{}\n",
            serde_json::json!({"id": "a", "pred": pred, "gt": serde_json::from_str::<Value>(gt).unwrap()}),
            serde_json::json!({"id": 2, "pred": pred, "gt": gt, "length": 3000}),
            serde_json::json!({"id": 3, "pred": pred, "gt": "{\"nodes\": 1}"}),
        );
        let mut out = Vec::new();
        let s = score_jsonl(
            input.as_bytes(),
            &mut out,
            &LengthMeasure::CharsOver4,
            &RewardConfig::default(),
        )
        .unwrap();
        assert_eq!((s.scored, s.errors), (2, 2));
        let lines: Vec<Value> = String::from_utf8(out)
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0]["id"], "a");
        assert_eq!(lines[0]["overall"], 1.0);
        assert_eq!(lines[1]["line"], 3);
        assert!(
            lines[1]["error"]
                .as_str()
                .unwrap()
                .starts_with("not a score line")
        );
        // Over the maximum length: 1 − 0.5 = 0.5.
        assert_eq!(lines[2]["length"], -1.0);
        assert_eq!(lines[2]["overall"], 0.5);
        assert_eq!(lines[3]["id"], 3);
        assert!(lines[3]["error"].as_str().unwrap().starts_with("gt:"));
        assert_eq!(s.mean_overall, 0.75);
    }

    #[test]
    fn scored_lines_are_written_as_the_flattened_struct() {
        #[derive(Serialize)]
        struct Scored<'a> {
            #[serde(skip_serializing_if = "Option::is_none")]
            id: Option<&'a Value>,
            #[serde(flatten)]
            reward: Reward,
        }
        let r = Reward {
            action: 0.0,
            nodes: 2.0 / 3.0,
            edges: 0.75,
            format: 1.0,
            length: -0.125,
            overall: 0.577_777_777_777_777_8,
        };
        for id in [
            None,
            Some(serde_json::json!(7)),
            Some(serde_json::json!({"a": "b\"c"})),
        ] {
            let mut buf = Vec::new();
            write_scored(&mut buf, id.as_ref(), &r).unwrap();
            let want = serde_json::to_vec(&Scored {
                id: id.as_ref(),
                reward: r,
            })
            .unwrap();
            assert_eq!(
                String::from_utf8(buf).unwrap(),
                String::from_utf8(want).unwrap()
            );
        }
    }

    #[test]
    fn consecutive_lines_share_the_cached_ground_truth_only_while_it_is_equal() {
        let a =
            r#"{"task_instruction": "t", "action_type": "press", "nodes": ["lamp"], "edges": []}"#;
        let b =
            r#"{"task_instruction": "t", "action_type": "press", "nodes": ["tv"], "edges": []}"#;
        let pred = format!("Answer: {a}");
        let line = |gt: &str| {
            serde_json::json!({"pred": pred, "gt": serde_json::from_str::<Value>(gt).unwrap()})
                .to_string()
        };
        let mut cache = GtCache::default();
        let m = LengthMeasure::CharsOver4;
        let cfg = RewardConfig::default();
        let nodes =
            |gt: &str, cache: &mut GtCache| score_line(&line(gt), cache, &m, &cfg).unwrap().1.nodes;
        assert_eq!(nodes(a, &mut cache), 1.0);
        assert_eq!(nodes(a, &mut cache), 1.0);
        // {lamp} vs {tv}: 0/2.
        assert_eq!(nodes(b, &mut cache), 0.0);
        assert_eq!(nodes(a, &mut cache), 1.0);
    }
}
