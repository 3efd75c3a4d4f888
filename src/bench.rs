//! The MomaGraph-Bench harness: multiple-choice items through a VLM backend,
//! accuracy per tier and capability, results appended to a resumable file.
//!
//! Items are JSON lines: `idx` (number or string), `images` (a list of
//! paths, relative to the items file) or `image` (one path),
//! `task_instruction`, `question`, `options` (a list, lettered `(A)`, `(B)`,
//! ... in order, or one string written out), `correct_answer` (`(C)` or
//! `C`), and optionally `tier` (`T1`–`T4`) and `capability`.
//!
//! Modes: **direct** asks the multiple-choice question of the views;
//! **graph-then-answer** first asks for the task scene graph (request id
//! `IDX:graph`), then asks the question with that graph as context (request
//! id `IDX`). The model's choice is the letter of the last `Final Choice:
//! (X)`, else of the last `(X)`.
//!
//! Each finished item is appended to the results file at once (one JSON
//! line, flushed), so a killed run loses at most the item in progress; a run
//! with the same results file skips the items already there for its mode.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use momagraph_graph::json::to_canonical_json;
use momagraph_vlm::backend::{Backend, Image, Request};
use momagraph_vlm::parse::{extract_choice, normalize_choice, parse_output};
use momagraph_vlm::prompt::{Options, choice_prompt, graph_prompt};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// How the question is asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// The question of the views directly.
    Direct,
    /// A scene graph first, then the question with the graph as context.
    GraphThenAnswer,
}

impl Mode {
    /// The mode's name (`direct`, `graph-then-answer`).
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Direct => "direct",
            Mode::GraphThenAnswer => "graph-then-answer",
        }
    }
}

/// One bench item.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// The item's id.
    pub idx: String,
    /// The views, resolved against the items file's folder.
    pub images: Vec<PathBuf>,
    /// The task instruction.
    pub task: String,
    /// The question.
    pub question: String,
    /// The options.
    pub options: Options,
    /// The correct letter.
    pub correct: char,
    /// Tier `T1`–`T4`, if given.
    pub tier: Option<String>,
    /// Capability, if given.
    pub capability: Option<String>,
}

/// Why a bench could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// An item line is not an item.
    #[error("{}:{line}: {message}", path.display())]
    Item {
        /// The items file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The results file has a line that is not a result.
    #[error("{}:{line}: not a result line: {message}", path.display())]
    Results {
        /// The results file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn id_of(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

fn item_from(v: &Value, base: &Path) -> Result<Item, String> {
    let s = |k: &str| -> Result<String, String> {
        v.get(k)
            .and_then(Value::as_str)
            .map(str::to_string)
            .ok_or_else(|| format!("'{k}' must be a string"))
    };
    let idx = v
        .get("idx")
        .and_then(id_of)
        .ok_or("'idx' must be a number or a string")?;
    let images = match (v.get("images"), v.get("image")) {
        (Some(Value::Array(a)), _) => a
            .iter()
            .map(|p| p.as_str().map(|p| base.join(p)))
            .collect::<Option<Vec<_>>>()
            .ok_or("'images' must be a list of paths")?,
        (_, Some(Value::String(p))) => vec![base.join(p)],
        (None, None) => Vec::new(),
        _ => return Err("'images' must be a list of paths, 'image' a path".into()),
    };
    let options = match v.get("options") {
        Some(Value::Array(a)) => Options::List(
            a.iter()
                .map(|o| o.as_str().map(str::to_string))
                .collect::<Option<Vec<_>>>()
                .ok_or("'options' must be strings")?,
        ),
        Some(Value::String(t)) => Options::Text(t.clone()),
        _ => return Err("'options' must be a list or a string".into()),
    };
    let answer = s("correct_answer")?;
    let correct = normalize_choice(&answer)
        .ok_or_else(|| format!("'correct_answer' '{answer}' is not a letter like (C) or C"))?;
    Ok(Item {
        idx,
        images,
        task: s("task_instruction")?,
        question: s("question")?,
        options,
        correct,
        tier: v.get("tier").and_then(Value::as_str).map(str::to_string),
        capability: v
            .get("capability")
            .and_then(Value::as_str)
            .map(str::to_string),
    })
}

/// Reads an items file.
pub fn load_items(path: &Path) -> Result<Vec<Item>, BenchError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut items = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let err = |message: String| BenchError::Item {
            path: path.to_path_buf(),
            line: i + 1,
            message,
        };
        let v: Value = serde_json::from_str(line).map_err(|e| err(e.to_string()))?;
        items.push(item_from(&v, base).map_err(err)?);
    }
    Ok(items)
}

/// The result of one item, as a line of the results file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ItemResult {
    /// The item's id.
    pub idx: String,
    /// The mode it was run in.
    pub mode: Mode,
    /// Tier, if the item has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tier: Option<String>,
    /// Capability, if the item has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub capability: Option<String>,
    /// The correct letter.
    pub correct: String,
    /// The model's letter, if one could be read.
    pub predicted: Option<String>,
    /// Whether the model was right.
    pub is_correct: bool,
    /// In graph-then-answer mode: whether the graph answer was well formed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph_well_formed: Option<bool>,
    /// Why the item has no answer (a backend error), if so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Reads the results already in `path` (none when it does not exist).
pub fn load_results(path: &Path) -> Result<Vec<ItemResult>, BenchError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path)(e)),
    };
    let mut out = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        match serde_json::from_str(line) {
            Ok(r) => out.push(r),
            // A last line cut off by a kill is dropped and redone.
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {}
            Err(e) => {
                return Err(BenchError::Results {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: e.to_string(),
                });
            }
        }
    }
    Ok(out)
}

/// Runs one item.
pub fn run_item(backend: &dyn Backend, item: &Item, mode: Mode) -> ItemResult {
    let mut result = ItemResult {
        idx: item.idx.clone(),
        mode,
        tier: item.tier.clone(),
        capability: item.capability.clone(),
        correct: item.correct.to_string(),
        predicted: None,
        is_correct: false,
        graph_well_formed: None,
        error: None,
    };
    let images = if backend.uses_images() {
        match item
            .images
            .iter()
            .map(|p| Image::load(p))
            .collect::<Result<Vec<_>, _>>()
        {
            Ok(i) => i,
            Err(e) => {
                result.error = Some(e.to_string());
                return result;
            }
        }
    } else {
        Vec::new()
    };
    let views = item.images.len();
    let graph_json = if mode == Mode::GraphThenAnswer {
        let p = graph_prompt(&item.task, views);
        let answer = backend.complete(&Request {
            id: Some(format!("{}:graph", item.idx)),
            system: p.system,
            user: p.user,
            images: images.clone(),
        });
        match answer {
            Ok(c) => {
                let parsed = parse_output(&c.text);
                result.graph_well_formed = Some(parsed.well_formed());
                parsed.graph.as_ref().map(to_canonical_json)
            }
            Err(e) => {
                result.error = Some(e.to_string());
                return result;
            }
        }
    } else {
        None
    };
    let p = choice_prompt(
        &item.task,
        &item.question,
        &item.options,
        views,
        graph_json.as_deref(),
    );
    match backend.complete(&Request {
        id: Some(item.idx.clone()),
        system: p.system,
        user: p.user,
        images,
    }) {
        Ok(c) => {
            let choice = extract_choice(&c.text);
            result.is_correct = choice == Some(item.correct);
            result.predicted = choice.map(|c| c.to_string());
        }
        Err(e) => result.error = Some(e.to_string()),
    }
    result
}

/// Accuracy of a group of results.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Accuracy {
    /// Items.
    pub items: usize,
    /// Items answered correctly.
    pub correct: usize,
    /// Items without a readable choice.
    pub unanswered: usize,
}

impl Accuracy {
    fn add(&mut self, r: &ItemResult) {
        self.items += 1;
        self.correct += usize::from(r.is_correct);
        self.unanswered += usize::from(r.predicted.is_none());
    }

    /// correct / items (0 when empty).
    pub fn rate(&self) -> f64 {
        if self.items == 0 {
            0.0
        } else {
            self.correct as f64 / self.items as f64
        }
    }
}

/// Accuracy overall, per tier and per capability.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Summary {
    /// All items.
    pub overall: Accuracy,
    /// Per tier (`-` for items without one).
    pub tiers: BTreeMap<String, Accuracy>,
    /// Per capability (`-` for items without one).
    pub capabilities: BTreeMap<String, Accuracy>,
}

/// Summarizes the results of one mode.
pub fn summarize<'a>(results: impl IntoIterator<Item = &'a ItemResult>) -> Summary {
    let mut s = Summary::default();
    for r in results {
        s.overall.add(r);
        let tier = r.tier.clone().unwrap_or_else(|| "-".into());
        s.tiers.entry(tier).or_default().add(r);
        let cap = r.capability.clone().unwrap_or_else(|| "-".into());
        s.capabilities.entry(cap).or_default().add(r);
    }
    s
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Items skipped because the results file had them.
    pub resumed: usize,
    /// Items run now.
    pub ran: usize,
    /// The results of this mode for the items of the file, old and new.
    pub results: Vec<ItemResult>,
}

/// Runs every item not yet in the results file, appending each result as it
/// finishes; `progress(done, total)` is called after each item.
pub fn run_bench(
    backend: &dyn Backend,
    items: &[Item],
    mode: Mode,
    results_path: &Path,
    mut progress: impl FnMut(usize, usize),
) -> Result<RunReport, BenchError> {
    let kept = load_results(results_path)?;
    let mut done: BTreeMap<String, ItemResult> = kept
        .iter()
        .filter(|r| r.mode == mode)
        .map(|r| (r.idx.clone(), r.clone()))
        .collect();
    // Rewrite the file without a cut-off last line before appending.
    let mut text = String::new();
    for r in &kept {
        text.push_str(&serde_json::to_string(r).map_err(|e| BenchError::Results {
            path: results_path.to_path_buf(),
            line: 0,
            message: e.to_string(),
        })?);
        text.push('\n');
    }
    std::fs::write(results_path, text).map_err(io_err(results_path))?;
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(results_path)
        .map_err(io_err(results_path))?;
    let total = items.len();
    let resumed = items.iter().filter(|i| done.contains_key(&i.idx)).count();
    let mut finished = resumed;
    progress(finished, total);
    let mut ran = 0;
    for item in items {
        if done.contains_key(&item.idx) {
            continue;
        }
        let r = run_item(backend, item, mode);
        let mut line = serde_json::to_string(&r).map_err(|e| BenchError::Results {
            path: results_path.to_path_buf(),
            line: 0,
            message: e.to_string(),
        })?;
        line.push('\n');
        file.write_all(line.as_bytes())
            .and_then(|()| file.flush())
            .map_err(io_err(results_path))?;
        done.insert(item.idx.clone(), r);
        ran += 1;
        finished += 1;
        progress(finished, total);
    }
    let results = items
        .iter()
        .filter_map(|i| done.get(&i.idx).cloned())
        .collect();
    Ok(RunReport {
        resumed,
        ran,
        results,
    })
}
