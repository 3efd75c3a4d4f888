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
//! **graph-then-plan** asks only for the graph (request id `IDX:graph`) and
//! executes it: items name a world file (`world`, relative to the items
//! file; the simulator's truth, see `skills/README.md`) whose `goal` is the
//! task's true goal. The prediction is scored by the graph reward against
//! the world's graph; an output that is not well formed (format reward 0)
//! is a format failure; otherwise its nodes are grounded in the world by
//! label ([`ground`]), and the graph is validated, compiled, planned and run
//! in the simulator by the closed loop (`skills::run`, re-planning on what
//! it observes). The item succeeds when the world then satisfies its true
//! goal, whatever goal the predicted graph led the planner to pursue.
//!
//! Each finished item is appended to the results file at once (one JSON
//! line, flushed), so a killed run loses at most the item in progress; a run
//! with the same results file skips the items already there for its mode.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use std::time::Duration;

use momagraph_graph::json::to_canonical_json;
use momagraph_graph::{GoalSpec, Severity, TaskGraph};
use momagraph_skills::{ExecError, RunConfig, SimConfig, Simulator, World};
use momagraph_vlm::backend::{Backend, Image, Request};
use momagraph_vlm::length::LengthMeasure;
use momagraph_vlm::parse::{extract_choice, normalize_choice, parse_output};
use momagraph_vlm::prompt::{Options, choice_prompt, graph_prompt};
use momagraph_vlm::reward::{Reward, RewardConfig, ScoreGraph, normalize_label, reward};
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
    /// A scene graph, compiled, planned and run in the item's world.
    GraphThenPlan,
}

impl Mode {
    /// The mode's name (`direct`, `graph-then-answer`, `graph-then-plan`).
    pub fn as_str(self) -> &'static str {
        match self {
            Mode::Direct => "direct",
            Mode::GraphThenAnswer => "graph-then-answer",
            Mode::GraphThenPlan => "graph-then-plan",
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
    /// The world file (the truth for graph-then-plan), resolved against the
    /// items file's folder, if given.
    pub world: Option<PathBuf>,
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
        world: match v.get("world") {
            None | Some(Value::Null) => None,
            Some(Value::String(p)) => Some(base.join(p)),
            Some(_) => return Err("'world' must be a path".into()),
        },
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
    /// In graph-then-plan mode: the graph reward of the prediction against
    /// the world's graph.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward: Option<Reward>,
    /// In graph-then-plan mode: how executing the prediction ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub outcome: Option<PlanOutcome>,
    /// In graph-then-plan mode: why it ended so (the stop reason, the
    /// pipeline's error, the goal pursued), if there is more to say.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detail: Option<String>,
}

/// How executing a predicted graph ended (graph-then-plan).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanOutcome {
    /// The world satisfies the item's true goal after the run.
    Success,
    /// The run ended as it meant to, but the world does not satisfy the
    /// true goal (the graph led to another goal, or believed it done).
    GoalNotReached,
    /// The closed loop stopped safely (a failed skill retried too often, no
    /// plan after an update, the action budget).
    SafeStop,
    /// The graph could not be validated, compiled or planned for at all.
    NotPlanned,
    /// The output is not a well-formed graph (format reward 0).
    FormatFailure,
    /// The item names no world, so it cannot be executed.
    NoWorld,
}

impl PlanOutcome {
    /// The outcome's name (`success`, `goal-not-reached`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            PlanOutcome::Success => "success",
            PlanOutcome::GoalNotReached => "goal-not-reached",
            PlanOutcome::SafeStop => "safe-stop",
            PlanOutcome::NotPlanned => "not-planned",
            PlanOutcome::FormatFailure => "format-failure",
            PlanOutcome::NoWorld => "no-world",
        }
    }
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
        reward: None,
        outcome: None,
        detail: None,
    };
    if mode == Mode::GraphThenPlan && item.world.is_none() {
        result.outcome = Some(PlanOutcome::NoWorld);
        return result;
    }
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
    if mode == Mode::GraphThenPlan {
        run_plan_item(backend, item, images, &mut result);
        return result;
    }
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

/// The planner's time limit per call in graph-then-plan.
const PLAN_TIME: Duration = Duration::from_secs(5);

/// Graph-then-plan for one item that names a world: asks for the graph,
/// scores it, grounds it and runs it (see the module documentation).
fn run_plan_item(backend: &dyn Backend, item: &Item, images: Vec<Image>, result: &mut ItemResult) {
    let Some(world_path) = &item.world else {
        result.outcome = Some(PlanOutcome::NoWorld);
        return;
    };
    let world = match World::load(world_path) {
        Ok(w) => w,
        Err(e) => {
            result.error = Some(format!("world: {e}"));
            return;
        }
    };
    let Some(goal) = world.graph.goal.clone() else {
        result.error = Some(format!(
            "world {}: no 'goal' (graph-then-plan needs the true goal)",
            world_path.display()
        ));
        return;
    };
    let p = graph_prompt(&item.task, item.images.len());
    let output = match backend.complete(&Request {
        id: Some(format!("{}:graph", item.idx)),
        system: p.system,
        user: p.user,
        images,
    }) {
        Ok(c) => c.text,
        Err(e) => {
            result.error = Some(e.to_string());
            return;
        }
    };
    let parsed = parse_output(&output);
    let len = LengthMeasure::CharsOver4.measure(&output).unwrap_or(0.0);
    let gt = ScoreGraph::from_graph(&world.graph);
    result.reward = Some(reward(&parsed, &gt, len, &RewardConfig::default()));
    result.graph_well_formed = Some(parsed.well_formed());
    let graph = match parsed.graph {
        Some(g) if parsed.well_formed() => g,
        _ => {
            result.outcome = Some(PlanOutcome::FormatFailure);
            result.detail = parsed
                .notes
                .iter()
                .find(|n| n.is_fatal())
                .map(ToString::to_string);
            return;
        }
    };
    let (outcome, detail) = execute(ground(graph, &world.graph), &item.idx, world, &goal);
    result.is_correct = outcome == PlanOutcome::Success;
    result.outcome = Some(outcome);
    result.detail = detail;
}

/// Runs a grounded belief graph in its world with the closed loop and
/// judges the end against the true goal.
fn execute(
    belief: TaskGraph,
    idx: &str,
    world: World,
    goal: &[GoalSpec],
) -> (PlanOutcome, Option<String>) {
    if let Err(e) = world.check_against(&belief) {
        return (PlanOutcome::NotPlanned, Some(e.to_string()));
    }
    let mut sim = Simulator::new(world, SimConfig::default());
    let cfg = RunConfig {
        plan_time: PLAN_TIME,
        ..RunConfig::default()
    };
    let name = format!("{idx}:graph");
    match momagraph_skills::run(belief, &name, &mut sim, &cfg) {
        Ok(report) => {
            if sim.goal_reached(goal) {
                (PlanOutcome::Success, None)
            } else if report.success {
                (
                    PlanOutcome::GoalNotReached,
                    Some(format!("pursued: {}", report.goal.join(", "))),
                )
            } else {
                (PlanOutcome::SafeStop, report.reason)
            }
        }
        Err(ExecError::Pipeline(e)) => {
            let mut why = format!("{}: {}", e.code(), with_sources(&e));
            if let Some(d) = e
                .diagnostics()
                .iter()
                .find(|d| d.severity == Severity::Error)
            {
                why.push_str(&format!(" ({}: {})", d.path, d.message));
            }
            (PlanOutcome::NotPlanned, Some(why))
        }
        Err(e) => (PlanOutcome::NotPlanned, Some(with_sources(&e))),
    }
}

/// An error's message followed by those of its sources.
fn with_sources(e: &dyn std::error::Error) -> String {
    let mut out = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        out.push_str(": ");
        out.push_str(&s.to_string());
        src = s.source();
    }
    out
}

/// Grounds a predicted graph in a world: each predicted node whose
/// normalized label ([`normalize_label`]) is a world node's takes that
/// node's id (in order, each world node once), and edges, `part_of` and
/// goals follow. A node the world lacks keeps its id (with a `_pred` suffix
/// should it clash with a world id), so the simulator reports it missing
/// when a skill touches it.
pub fn ground(mut pred: TaskGraph, world: &TaskGraph) -> TaskGraph {
    let world_labels: Vec<String> = world
        .nodes
        .iter()
        .map(|n| normalize_label(&n.label))
        .collect();
    let mut used = vec![false; world.nodes.len()];
    let mut map: BTreeMap<String, String> = BTreeMap::new();
    let mut grounded = vec![false; pred.nodes.len()];
    for (i, n) in pred.nodes.iter().enumerate() {
        let label = normalize_label(&n.label);
        if let Some(w) = (0..world.nodes.len()).find(|&w| !used[w] && world_labels[w] == label) {
            used[w] = true;
            grounded[i] = true;
            map.entry(n.id.clone())
                .or_insert_with(|| world.nodes[w].id.clone());
        }
    }
    // Ids an ungrounded node must not keep: the grounded ones and every
    // world id (a world node it was not matched to, by label, is another
    // object).
    let taken: std::collections::BTreeSet<&str> = map
        .values()
        .map(String::as_str)
        .chain(world.nodes.iter().map(|n| n.id.as_str()))
        .collect();
    let mut renames = Vec::new();
    for (i, n) in pred.nodes.iter().enumerate() {
        if !grounded[i] && taken.contains(n.id.as_str()) && !map.contains_key(&n.id) {
            renames.push((n.id.clone(), format!("{}_pred", n.id)));
        }
    }
    map.extend(renames);
    let rename = |id: &mut String| {
        if let Some(new) = map.get(id.as_str()) {
            id.clone_from(new);
        }
    };
    for n in &mut pred.nodes {
        rename(&mut n.id);
        if let Some(p) = &mut n.part_of {
            rename(p);
        }
    }
    for e in &mut pred.edges {
        rename(&mut e.object1.id);
        rename(&mut e.object2.id);
    }
    if let Some(goal) = &mut pred.goal {
        for g in goal {
            rename(&mut g.node);
        }
    }
    pred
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

/// Executable-plan success of a group of graph-then-plan results, with the
/// mean graph reward of the predictions beside it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanStats {
    /// Items.
    pub items: usize,
    /// Items whose world reached the true goal.
    pub success: usize,
    /// Items whose run ended without the true goal.
    pub goal_not_reached: usize,
    /// Items whose run stopped safely.
    pub safe_stop: usize,
    /// Items whose graph could not be compiled or planned for.
    pub not_planned: usize,
    /// Items whose output was not a well-formed graph.
    pub format_failure: usize,
    /// Items without a world.
    pub no_world: usize,
    /// Items without an outcome (a backend or world-file error).
    pub errors: usize,
    /// Mean overall graph reward of the items that have one (0 when none).
    pub mean_reward: f64,
    /// Items with a graph reward.
    pub scored: usize,
}

impl PlanStats {
    fn add(&mut self, r: &ItemResult) {
        self.items += 1;
        match r.outcome {
            Some(PlanOutcome::Success) => self.success += 1,
            Some(PlanOutcome::GoalNotReached) => self.goal_not_reached += 1,
            Some(PlanOutcome::SafeStop) => self.safe_stop += 1,
            Some(PlanOutcome::NotPlanned) => self.not_planned += 1,
            Some(PlanOutcome::FormatFailure) => self.format_failure += 1,
            Some(PlanOutcome::NoWorld) => self.no_world += 1,
            None => self.errors += 1,
        }
        if let Some(w) = &r.reward {
            self.mean_reward =
                (self.mean_reward * self.scored as f64 + w.overall) / (self.scored + 1) as f64;
            self.scored += 1;
        }
    }

    /// success / items that have a world (0 when none).
    pub fn rate(&self) -> f64 {
        let n = self.items - self.no_world;
        if n == 0 {
            0.0
        } else {
            self.success as f64 / n as f64
        }
    }
}

/// Executable-plan success overall, per tier and per capability.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct PlanSummary {
    /// All items.
    pub overall: PlanStats,
    /// Per tier (`-` for items without one).
    pub tiers: BTreeMap<String, PlanStats>,
    /// Per capability (`-` for items without one).
    pub capabilities: BTreeMap<String, PlanStats>,
}

/// Summarizes graph-then-plan results.
pub fn summarize_plan<'a>(results: impl IntoIterator<Item = &'a ItemResult>) -> PlanSummary {
    let mut s = PlanSummary::default();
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use momagraph_graph::json::parse_graph;

    #[test]
    fn grounding_maps_labels_to_world_ids_once_each_and_keeps_the_rest_apart() {
        let world = parse_graph(
            r#"{"task_instruction": "t", "nodes": [{"id": "h_left", "label": "Handle"},
                {"id": "h_right", "label": "handle"}, {"id": "sofa", "label": "couch"}],
               "edges": []}"#,
        )
        .unwrap();
        // Two handles take the world's two in order; "sofa" is not the
        // world's couch, so it must not take the couch's id; "h left"
        // derives h_left, which the first handle now holds.
        let pred = parse_graph(
            r#"{"task_instruction": "t", "nodes": ["handle", "handle", "sofa", "h left"],
               "edges": [{"object1": "handle2", "object2": "sofa"},
                         {"object1": "h left", "object2": "handle1"}]}"#,
        )
        .unwrap();
        let g = ground(pred, &world);
        let ids: Vec<&str> = g.nodes.iter().map(|n| n.id.as_str()).collect();
        assert_eq!(ids, ["h_left", "h_right", "sofa_pred", "h_left_pred"]);
        assert_eq!(
            (
                g.edges[0].object1.id.as_str(),
                g.edges[0].object2.id.as_str()
            ),
            ("h_right", "sofa_pred")
        );
        assert_eq!(
            (
                g.edges[1].object1.id.as_str(),
                g.edges[1].object2.id.as_str()
            ),
            ("h_left_pred", "h_left")
        );
    }
}
