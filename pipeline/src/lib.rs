//! momagraph-pipeline: the Graph-then-Plan pipeline as a library: read a task scene graph,
//! validate it, compile and verify it ([`prepare`]), then plan, validate the
//! plan independently and explain each step on the graph ([`Prepared::solve`]).
//!
//! A closed loop prepares each updated belief graph through a [`Preparer`],
//! which keeps the work that reads only the graph's structure between
//! versions and gives [`prepare_with`]'s result.
//!
//! The command line (`plan`, `compile`, `demo`), the executor (`skills`) and
//! the benchmark harness call these functions; they print nothing. Failures are
//! a typed [`PipelineError`]; a search that ends without a plan is an
//! [`Solution`] variant, not an error.

use std::path::Path;

mod again;
pub use again::Preparer;

use momagraph_compiler::compile::depots::{self, DepotRelaxation};
use momagraph_compiler::compile::{
    CompileOptions, Compiled, MapBackError, ObjectType, StepMeaning, compile_with, map_back,
};
use momagraph_graph::TaskGraph;
use momagraph_graph::json::{load_graph, parse_graph};
use momagraph_graph::validate::{Diagnostic, has_errors, validate};
use momagraph_pddl::{Domain, Problem};
use momagraph_planner::api::Stats;
use momagraph_planner::plan::format_cost;
use momagraph_planner::{
    LimitKind, Limits, Outcome, Plan, PlannerError, Progress, SearchConfig, ValidationError,
    validate_plan,
};

/// The largest graph (in nodes) whose whole task an optimal search is asked
/// to plan for when the focused task's optimum is not certified equal to
/// the whole graph's ([`Prepared::solve`]); above it the focused optimum is
/// returned with the certified bounds in a note.
pub const WHOLE_OPTIMAL_MAX_NODES: usize = 500;

/// Why the pipeline stopped before a plan could be searched for or trusted.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The graph could not be read or is not shaped like a graph.
    #[error("{source_name}: cannot be read as a task scene graph")]
    Unreadable {
        /// The file name (or `<stdin>`, or a built-in name).
        source_name: String,
        /// Each problem, with its JSON path.
        diagnostics: Vec<Diagnostic>,
    },
    /// The graph was read but the validator found errors.
    #[error("{source_name} is not a valid task scene graph; nothing compiled")]
    Invalid {
        /// The file name.
        source_name: String,
        /// Every problem found (errors and warnings), with its JSON path.
        diagnostics: Vec<Diagnostic>,
    },
    /// The graph is valid but cannot be compiled (no goal, failed verification, ...).
    #[error("cannot compile {source_name}")]
    Compile {
        /// The file name.
        source_name: String,
        /// What the compiler said.
        #[source]
        error: momagraph_compiler::compile::CompileError,
    },
    /// The planner refused the task.
    #[error("{source_name}: {error}")]
    Planner {
        /// The file name.
        source_name: String,
        /// What the planner said.
        #[source]
        error: PlannerError,
    },
    /// The planner's plan does not validate: a bug, never a user error.
    #[error("internal: the planner's plan does not validate: {0}")]
    PlanInvalid(#[source] ValidationError),
    /// The validator's cost differs from the planner's: a bug.
    #[error("internal: validator cost {validated} differs from planner cost {planned}")]
    CostMismatch {
        /// The validator's cost.
        validated: String,
        /// The planner's cost.
        planned: String,
    },
    /// A plan step does not map back to the graph: a bug.
    #[error("internal: plan step {index} {step} does not map back: {error}")]
    MapBack {
        /// 1-based step number.
        index: usize,
        /// The step.
        step: String,
        /// Why.
        #[source]
        error: MapBackError,
    },
}

impl PipelineError {
    /// The graph diagnostics that explain the error (empty for other kinds).
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            PipelineError::Unreadable { diagnostics, .. }
            | PipelineError::Invalid { diagnostics, .. } => diagnostics,
            _ => &[],
        }
    }

    /// A short machine-readable name of the error kind (`invalid-graph`, ...).
    pub fn code(&self) -> &'static str {
        match self {
            PipelineError::Unreadable { .. } => "unreadable-graph",
            PipelineError::Invalid { .. } => "invalid-graph",
            PipelineError::Compile { .. } => "compile",
            PipelineError::Planner { .. } => "planner",
            PipelineError::PlanInvalid(_)
            | PipelineError::CostMismatch { .. }
            | PipelineError::MapBack { .. } => "internal",
        }
    }
}

/// A graph that was read, validated, compiled and verified.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// Where the graph came from (file name, `<stdin>`, built-in name).
    pub source_name: String,
    /// The graph as read.
    pub graph: TaskGraph,
    /// The validator's warnings (a prepared graph has no errors).
    pub warnings: Vec<Diagnostic>,
    /// The compiled task: domain, problem, trace, verification report.
    pub compiled: Compiled,
    /// The options it was compiled with.
    pub options: CompileOptions,
    /// What solving changed about the task, for people: a fallback to the
    /// whole graph and why ([`Prepared::solve`]).
    pub notes: Vec<String>,
}

/// Reads the graph file at `path` and prepares it.
pub fn prepare_file(path: &Path) -> Result<Prepared, PipelineError> {
    let source_name = path.display().to_string();
    match load_graph(path) {
        Ok(g) => prepare(g, &source_name),
        Err(e) => Err(PipelineError::Unreadable {
            source_name,
            diagnostics: e.diagnostics(),
        }),
    }
}

/// Parses graph JSON `text` (from `source_name`) and prepares it.
pub fn prepare_text(text: &str, source_name: &str) -> Result<Prepared, PipelineError> {
    match parse_graph(text) {
        Ok(g) => prepare(g, source_name),
        Err(e) => Err(PipelineError::Unreadable {
            source_name: source_name.to_string(),
            diagnostics: e.diagnostics(),
        }),
    }
}

/// Validates a graph, then compiles (focused on the goal) and verifies it.
pub fn prepare(graph: TaskGraph, source_name: &str) -> Result<Prepared, PipelineError> {
    prepare_with(graph, source_name, CompileOptions::default())
}

/// [`prepare`] with compile options (an executor's re-plan keeps what the
/// robot holds and where it stands: [`CompileOptions::keep`],
/// [`CompileOptions::stand`]).
pub fn prepare_with(
    graph: TaskGraph,
    source_name: &str,
    options: CompileOptions,
) -> Result<Prepared, PipelineError> {
    let diagnostics = validate(&graph);
    if has_errors(&diagnostics) {
        return Err(PipelineError::Invalid {
            source_name: source_name.to_string(),
            diagnostics,
        });
    }
    let compiled = compile_with(&graph, &options);
    Prepared::of(source_name, graph, diagnostics, compiled, options)
}

/// A plan that passed the independent validator.
#[derive(Debug, Clone)]
pub struct Solved {
    /// The plan.
    pub plan: Plan,
    /// Its cost: the number of steps for a task without `:metric`, else the
    /// metric's value (the validator's and the planner's agree).
    pub cost: f64,
    /// Whether the task has unit costs (no `:metric`).
    pub unit_cost: bool,
    /// The planner's statistics.
    pub stats: Stats,
    /// What each step means on the graph (empty for a PDDL task).
    pub steps: Vec<StepMeaning>,
}

/// How a search ended.
#[derive(Debug, Clone)]
pub enum Solution {
    /// A validated plan.
    Solved(Solved),
    /// The task is proven unsolvable.
    Unsolvable {
        /// Statistics.
        stats: Stats,
    },
    /// A limit was reached first.
    LimitReached {
        /// Which limit.
        which: LimitKind,
        /// Statistics so far.
        stats: Stats,
    },
}

impl Solution {
    /// The statistics of any outcome.
    pub fn stats(&self) -> &Stats {
        match self {
            Solution::Solved(s) => &s.stats,
            Solution::Unsolvable { stats } | Solution::LimitReached { stats, .. } => stats,
        }
    }
}

impl Prepared {
    /// A prepared graph from what validation and compilation gave (the
    /// compiler's error named with `source_name`).
    pub(crate) fn of(
        source_name: &str,
        graph: TaskGraph,
        warnings: Vec<Diagnostic>,
        compiled: Result<Compiled, momagraph_compiler::compile::CompileError>,
        options: CompileOptions,
    ) -> Result<Prepared, PipelineError> {
        let compiled = compiled.map_err(|error| PipelineError::Compile {
            source_name: source_name.to_string(),
            error,
        })?;
        Ok(Prepared {
            source_name: source_name.to_string(),
            graph,
            warnings,
            compiled,
            options,
            notes: Vec::new(),
        })
    }

    /// Whether the compiled task leaves out part of the graph (the task
    /// focus, `momagraph_compiler::compile::focus`).
    pub fn is_focused(&self) -> bool {
        self.compiled
            .focus
            .as_ref()
            .is_some_and(|f| f.left_out_anything())
    }

    /// Compiles the whole graph instead of the focused task; `false` (and
    /// nothing changed) when the task was the whole graph already.
    pub fn unfocus(&mut self) -> Result<bool, PipelineError> {
        if !self.is_focused() {
            return Ok(false);
        }
        let options = self.options.unfocused();
        self.compiled =
            compile_with(&self.graph, &options).map_err(|error| PipelineError::Compile {
                source_name: self.source_name.clone(),
                error,
            })?;
        self.options = options;
        Ok(true)
    }

    /// Plans with `config` within `limits`, validates the plan and explains
    /// each step on the graph. When the planner proves a focused task
    /// unsolvable, the whole graph is compiled ([`Prepared::unfocus`]) and
    /// planned for, so an unsolvable verdict is always the whole graph's;
    /// `self.compiled` is then the whole graph's task, the one the
    /// solution is for. (By the focus's proof the verdict stays the same.)
    ///
    /// An optimal search (`config.admissible`) on a focused task searches
    /// the task's depot relaxation (`momagraph_compiler::compile::depots`),
    /// whose optimal cost `L` is at most the whole graph's: a plan of it
    /// that needs no place outside the focus is optimal for the whole
    /// graph. Otherwise the focused task is searched too: a plan of cost
    /// `L` is optimal for the whole graph; a dearer one is replaced by the
    /// whole graph's optimal plan, unless the graph has more than
    /// [`WHOLE_OPTIMAL_MAX_NODES`] nodes, where the focused plan is kept
    /// and [`Prepared::notes`] gives the whole graph's optimum's bounds.
    pub fn solve(
        &mut self,
        config: &SearchConfig,
        limits: Limits,
    ) -> Result<Solution, PipelineError> {
        self.solve_observed(config, limits, None)
    }

    /// [`Prepared::solve`], with the planner writing live counters to
    /// `progress` for a reporter.
    pub fn solve_observed(
        &mut self,
        config: &SearchConfig,
        limits: Limits,
        progress: Option<&'static Progress>,
    ) -> Result<Solution, PipelineError> {
        if config.admissible && self.is_focused() {
            match depots::relax(&self.compiled.domain) {
                Ok(r) if !r.copies.is_empty() => {
                    return self.solve_relaxed(&r, config, limits, progress);
                }
                Ok(_) => {}
                Err(e) => self.notes.push(format!(
                    "{e}; the focused task's optimal plan may cost more than the whole graph's"
                )),
            }
        }
        let solution = self.solve_as_compiled_observed(config, limits, progress)?;
        if matches!(solution, Solution::Unsolvable { .. }) && self.unfocus()? {
            self.notes.push(
                "the focused task is unsolvable: planned for the whole graph, whose verdict this is"
                    .into(),
            );
            return self.solve_as_compiled_observed(config, limits, progress);
        }
        Ok(solution)
    }

    /// An optimal search on the depot relaxation `r` of the focused task
    /// (see [`Prepared::solve`]).
    fn solve_relaxed(
        &mut self,
        r: &DepotRelaxation,
        config: &SearchConfig,
        limits: Limits,
        progress: Option<&'static Progress>,
    ) -> Result<Solution, PipelineError> {
        let c = &self.compiled;
        let outcome =
            momagraph_planner::plan_observed(&r.domain, &c.problem, config, limits, progress)
                .map_err(|error| PipelineError::Planner {
                    source_name: self.source_name.clone(),
                    error,
                })?;
        let why = match outcome {
            Outcome::Solved { plan, cost, stats } => {
                let plan = if r.uses_depot(&plan) {
                    // Set down at the robot's place instead, when that is a
                    // plan of the focused task.
                    r.realize(&c.problem, &plan)
                        .filter(|p| validate_plan(&c.domain, &c.problem, p).is_ok())
                } else {
                    Some(plan)
                };
                if let Some(plan) = plan {
                    // A plan of the focused task: validated on it.
                    let outcome = Outcome::Solved { plan, cost, stats };
                    let mut solution = finish(&c.domain, &c.problem, outcome)?;
                    if let Solution::Solved(s) = &mut solution {
                        s.steps = explain_plan(c, &s.plan)?;
                    }
                    return Ok(solution);
                }
                // The relaxed plan fetches a portable from a depot it
                // could not have passed; the focused task's own optimum
                // may still meet the bound.
                let focused = self.solve_as_compiled_observed(config, limits, progress)?;
                match &focused {
                    Solution::Solved(s) if s.cost <= cost + 1e-9 => return Ok(focused),
                    Solution::Solved(s) if self.graph.nodes.len() > WHOLE_OPTIMAL_MAX_NODES => {
                        self.notes.push(format!(
                            "the plan is optimal for the task focus; the whole graph's optimum lies between {} and {} (a portable might be set down at a place outside the focus), and the whole graph ({} nodes, more than {WHOLE_OPTIMAL_MAX_NODES}) is not searched optimally",
                            format_cost(cost),
                            format_cost(s.cost),
                            self.graph.nodes.len()
                        ));
                        return Ok(focused);
                    }
                    Solution::Solved(_) => {
                        "the focused task's optimal plan costs more than its depot relaxation's (a portable might be set down at a place outside the task focus)"
                    }
                    Solution::LimitReached { .. } => return Ok(focused),
                    Solution::Unsolvable { .. } => "the focused task is unsolvable",
                }
            }
            Outcome::Unsolvable { .. } => "the focused task is unsolvable",
            Outcome::LimitReached { which, stats } => {
                return Ok(Solution::LimitReached { which, stats });
            }
        };
        self.unfocus()?;
        self.notes.push(format!(
            "{why}: planned for the whole graph, whose optimal plan (or verdict) this is"
        ));
        self.solve_as_compiled_observed(config, limits, progress)
    }

    /// Plans for the compiled task as it is (no fallback to the whole
    /// graph), validates the plan and explains each step on the graph.
    pub fn solve_as_compiled(
        &self,
        config: &SearchConfig,
        limits: Limits,
    ) -> Result<Solution, PipelineError> {
        self.solve_as_compiled_observed(config, limits, None)
    }

    /// [`Prepared::solve_as_compiled`] with live counters in `progress`.
    pub fn solve_as_compiled_observed(
        &self,
        config: &SearchConfig,
        limits: Limits,
        progress: Option<&'static Progress>,
    ) -> Result<Solution, PipelineError> {
        let c = &self.compiled;
        let mut solution = solve_pddl_observed(
            &c.domain,
            &c.problem,
            config,
            limits,
            &self.source_name,
            progress,
        )?;
        if let Solution::Solved(s) = &mut solution {
            s.steps = explain_plan(c, &s.plan)?;
        }
        Ok(solution)
    }
}

/// Plans for a PDDL task and validates the plan with the lifted validator.
pub fn solve_pddl(
    domain: &Domain,
    problem: &Problem,
    config: &SearchConfig,
    limits: Limits,
    source_name: &str,
) -> Result<Solution, PipelineError> {
    solve_pddl_observed(domain, problem, config, limits, source_name, None)
}

/// [`solve_pddl`], with the planner writing live counters to `progress`
/// for a reporter (the command line's progress lines).
pub fn solve_pddl_observed(
    domain: &Domain,
    problem: &Problem,
    config: &SearchConfig,
    limits: Limits,
    source_name: &str,
    progress: Option<&'static Progress>,
) -> Result<Solution, PipelineError> {
    let outcome = momagraph_planner::plan_observed(domain, problem, config, limits, progress)
        .map_err(|error| PipelineError::Planner {
            source_name: source_name.to_string(),
            error,
        })?;
    finish(domain, problem, outcome)
}

/// Validates a planner outcome's plan on `domain` and `problem` with the
/// lifted validator and checks its cost.
fn finish(domain: &Domain, problem: &Problem, outcome: Outcome) -> Result<Solution, PipelineError> {
    Ok(match outcome {
        Outcome::Solved { plan, cost, stats } => {
            let valid =
                validate_plan(domain, problem, &plan).map_err(PipelineError::PlanInvalid)?;
            let unit_cost = problem.metric.is_none();
            let cost = if unit_cost {
                plan.steps.len() as f64
            } else {
                cost
            };
            if (valid.cost - cost).abs() > 1e-6 {
                return Err(PipelineError::CostMismatch {
                    validated: format_cost(valid.cost),
                    planned: format_cost(cost),
                });
            }
            Solution::Solved(Solved {
                plan,
                cost,
                unit_cost,
                stats,
                steps: Vec::new(),
            })
        }
        Outcome::Unsolvable { stats } => Solution::Unsolvable { stats },
        Outcome::LimitReached { which, stats } => Solution::LimitReached { which, stats },
    })
}

/// What each plan step means on the robot: graph nodes and Q5 skill. Plans
/// come from the compiled task, so every step maps back; one that does not
/// is an internal error naming the step.
pub fn explain_plan(compiled: &Compiled, plan: &Plan) -> Result<Vec<StepMeaning>, PipelineError> {
    plan.steps
        .iter()
        .enumerate()
        .map(|(i, step)| {
            let args: Vec<&str> = step.args.iter().map(|a| a.as_str()).collect();
            let mut m =
                map_back(&compiled.trace, step.action.as_str(), &args).map_err(|error| {
                    PipelineError::MapBack {
                        index: i + 1,
                        step: step.to_string(),
                        error,
                    }
                })?;
            // A knob turned to a setting level: say which level.
            let level = |p: &str| {
                let (_, obj) = m.bindings.iter().find(|(q, _)| q == p)?;
                let o = compiled.trace.object(obj)?;
                (o.pddl_type == ObjectType::Level)
                    .then(|| o.label.clone().unwrap_or_else(|| o.name.clone()))
            };
            if let (Some(from), Some(to)) = (level("from"), level("to")) {
                m.text.push_str(&format!(" from {from} to {to}"));
            }
            Ok(m)
        })
        .collect()
}

/// Renders step meanings as IPC comment lines: `; 1. pull handle to open fridge [skill pull]`.
pub fn meanings_as_comments(meanings: &[StepMeaning]) -> String {
    let mut out = String::new();
    for (i, m) in meanings.iter().enumerate() {
        out.push_str(&format!("; {}. {} [skill {}]\n", i + 1, m.text, m.skill));
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use momagraph_planner::default_search;

    const FRIDGE: &str = include_str!("../../examples/graphs/kitchen_t1_open_fridge_handle.json");

    #[test]
    fn a_prepared_graph_solves_to_a_validated_explained_plan() {
        let mut p = prepare_text(FRIDGE, "fridge.json").unwrap();
        let Solution::Solved(s) = p.solve(default_search(), Limits::default()).unwrap() else {
            panic!("not solved");
        };
        assert_eq!(s.steps.len(), s.plan.steps.len());
        assert!(s.cost >= 1.0);
        let last = s.steps.last().unwrap();
        assert_eq!(last.skill.to_string(), "pull", "{last:?}");
        assert!(last.text.contains("fridge"), "{}", last.text);
    }

    #[test]
    fn unreadable_and_invalid_graphs_are_typed_errors_with_diagnostics() {
        let e = prepare_text("{\"nodes\": [", "broken.json").unwrap_err();
        assert_eq!(e.code(), "unreadable-graph");
        assert!(e.to_string().starts_with("broken.json: "), "{e}");
        assert!(!e.diagnostics().is_empty());
        let bad = FRIDGE.replacen("\"fridge_handle\"", "\"fridge_handel\"", 1);
        let e = prepare_text(&bad, "bad.json").unwrap_err();
        assert_eq!(e.code(), "invalid-graph", "{e}");
        assert!(
            e.diagnostics()
                .iter()
                .any(|d| d.code == "unknown-node" || d.code == "part-without-whole"),
            "{:?}",
            e.diagnostics()
        );
    }
}
