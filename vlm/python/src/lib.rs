//! Python bindings of the graph reward: the same scorer as `momagraph score`.
//!
//! ```python
//! import momagraph_reward as mr
//! r = mr.score(model_output, gt_json)      # dict: action, nodes, edges, format, length, overall
//! rs = mr.score_batch(outputs, gt_jsons)    # one dict per pair
//! ```

use momagraph_graph::json::parse_graph;
use momagraph_vlm::length::LengthMeasure;
use momagraph_vlm::reward::{LengthPenalty, RewardConfig, ScoreGraph, Weights, score_text};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn config(
    w_accuracy: f64,
    w_format: f64,
    w_length: f64,
    max_len: f64,
    buffer: f64,
) -> RewardConfig {
    RewardConfig {
        weights: Weights {
            accuracy: w_accuracy,
            format: w_format,
            length: w_length,
        },
        length: LengthPenalty { max_len, buffer },
    }
}

fn gt_graph(gt: &str) -> PyResult<ScoreGraph> {
    parse_graph(gt)
        .map(|g| ScoreGraph::from_graph(&g))
        .map_err(|e| PyValueError::new_err(format!("ground truth: {e}")))
}

fn one(
    py: Python<'_>,
    pred: &str,
    gt: &ScoreGraph,
    length: Option<f64>,
    cfg: &RewardConfig,
) -> PyResult<Py<PyDict>> {
    let len = match length {
        Some(n) => n,
        None => LengthMeasure::CharsOver4
            .measure(pred)
            .map_err(|e| PyValueError::new_err(e.to_string()))?,
    };
    let r = score_text(pred, gt, len, cfg);
    let d = PyDict::new(py);
    d.set_item("action", r.action)?;
    d.set_item("nodes", r.nodes)?;
    d.set_item("edges", r.edges)?;
    d.set_item("format", r.format)?;
    d.set_item("length", r.length)?;
    d.set_item("overall", r.overall)?;
    Ok(d.unbind())
}

/// Scores one model output against a ground-truth graph (JSON text, either form).
///
/// `length` is the output's length in tokens; without it, characters / 4.
#[pyfunction]
#[pyo3(signature = (pred, gt, length=None, w_accuracy=0.8, w_format=0.2, w_length=0.5, max_len=2048.0, buffer=512.0))]
#[allow(clippy::too_many_arguments)]
fn score(
    py: Python<'_>,
    pred: &str,
    gt: &str,
    length: Option<f64>,
    w_accuracy: f64,
    w_format: f64,
    w_length: f64,
    max_len: f64,
    buffer: f64,
) -> PyResult<Py<PyDict>> {
    let cfg = config(w_accuracy, w_format, w_length, max_len, buffer);
    one(py, pred, &gt_graph(gt)?, length, &cfg)
}

/// Scores pairs of outputs and ground truths; `lengths` optional, one per pair.
#[pyfunction]
#[pyo3(signature = (preds, gts, lengths=None, w_accuracy=0.8, w_format=0.2, w_length=0.5, max_len=2048.0, buffer=512.0))]
#[allow(clippy::too_many_arguments)]
fn score_batch(
    py: Python<'_>,
    preds: Vec<String>,
    gts: Vec<String>,
    lengths: Option<Vec<f64>>,
    w_accuracy: f64,
    w_format: f64,
    w_length: f64,
    max_len: f64,
    buffer: f64,
) -> PyResult<Vec<Py<PyDict>>> {
    if preds.len() != gts.len() || lengths.as_ref().is_some_and(|l| l.len() != preds.len()) {
        return Err(PyValueError::new_err(
            "preds, gts and lengths must have the same length",
        ));
    }
    let cfg = config(w_accuracy, w_format, w_length, max_len, buffer);
    let mut out = Vec::with_capacity(preds.len());
    let mut last: Option<(&str, ScoreGraph)> = None;
    for (i, (pred, gt)) in preds.iter().zip(&gts).enumerate() {
        // Consecutive equal ground truths (a group's rollouts) are read once.
        if last.as_ref().is_none_or(|(k, _)| *k != gt.as_str()) {
            last = Some((gt.as_str(), gt_graph(gt)?));
        }
        let Some((_, g)) = &last else {
            return Err(PyValueError::new_err("internal: no ground truth"));
        };
        out.push(one(py, pred, g, lengths.as_ref().map(|l| l[i]), &cfg)?);
    }
    Ok(out)
}

/// The label normalization of the reward (lowercase, trim, `_` → space, collapsed blanks).
#[pyfunction]
fn normalize_label(s: &str) -> String {
    momagraph_vlm::reward::normalize_label(s)
}

/// The module.
#[pymodule]
fn momagraph_reward(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(score, m)?)?;
    m.add_function(wrap_pyfunction!(score_batch, m)?)?;
    m.add_function(wrap_pyfunction!(normalize_label, m)?)?;
    Ok(())
}
