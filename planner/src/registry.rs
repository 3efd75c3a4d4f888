//! The one table of named search configurations: name, one-line doc,
//! admissibility, engine and heuristic. `--search NAME`, `--list-searches`
//! and the docs all read it.

use crate::error::PlannerError;
use crate::search::{Engine, HeuristicKind};

/// A named search configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchConfig {
    /// The name used on the command line.
    pub name: &'static str,
    /// A one-line description.
    pub doc: &'static str,
    /// Whether plans are optimal (admissible heuristic with A*).
    pub admissible: bool,
    /// The search engine.
    pub engine: Engine,
    /// The heuristic.
    pub heuristic: HeuristicKind,
    /// Whether preferred operators are used.
    pub preferred: bool,
    /// Whether focused grounding (goal-related objects first, widened until
    /// solved or proven unsolvable over all objects) is used.
    pub focus: bool,
    /// After the first plan, spend up to this many times its heuristic
    /// evaluations on weighted A* (w = 3) for a cheaper plan (0: never).
    pub improve: u32,
}

/// All search configurations; the first is the default.
pub static SEARCHES: &[SearchConfig] = &[
    SearchConfig {
        name: "lama",
        doc: "enforced hill-climbing with h_FF helpful actions, then lazy-portfolio (lama-first's lazy-ff-lm in turns with lazy-lm) if stuck; focused grounding; plans post-optimized (default)",
        admissible: false,
        engine: Engine::HillClimbingThenLazyFfLandmarks,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "astar-lmcut",
        doc: "A* with LM-cut: optimal plans",
        admissible: true,
        engine: Engine::Astar,
        heuristic: HeuristicKind::LmCut,
        preferred: false,
        focus: false,
        improve: 0,
    },
    SearchConfig {
        name: "gbfs-ff",
        doc: "eager greedy best-first search, h_FF, preferred operators in a second queue",
        admissible: false,
        engine: Engine::EagerGreedy,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "ehc-ff",
        doc: "enforced hill-climbing with h_FF helpful actions, greedy search when stuck",
        admissible: false,
        engine: Engine::HillClimbing,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "wastar-ff",
        doc: "weighted A* (w = 3) with h_FF and preferred operators",
        admissible: false,
        engine: Engine::WeightedAstar(3.0),
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "lama-quality",
        doc: "lama, then weighted A* (w = 3) for a cheaper plan with 10x the first search's evaluations",
        admissible: false,
        engine: Engine::HillClimbingThenLazyFfLandmarks,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 10,
    },
    SearchConfig {
        name: "lazy-ff",
        doc: "lazy greedy best-first search, h_FF, boosted preferred operators (lama-first without landmarks)",
        admissible: false,
        engine: Engine::LazyGreedy,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "lazy-ff-lm",
        doc: "lama-first: lazy greedy search alternating h_FF and landmark-count (h_LM) queues, each with a boosted queue of h_FF's helpful actions",
        admissible: false,
        engine: Engine::LazyFfLandmarks,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "lazy-portfolio",
        doc: "lazy-ff-lm and lazy-lm run in turns (evaluation slices: 32k each, then doubling), each resumed where it stopped; the first plan wins",
        admissible: false,
        engine: Engine::LazyPortfolio,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "lazy-lm",
        doc: "lazy greedy search with the landmark-count heuristic, boosted preferred operators (achievers of the next landmarks and h_FF's helpful actions)",
        admissible: false,
        engine: Engine::LazyLandmarks,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "ehc-lazy-ff",
        doc: "enforced hill-climbing with h_FF helpful actions, then lazy-ff if stuck (lama before landmarks)",
        admissible: false,
        engine: Engine::HillClimbingThenLazy,
        heuristic: HeuristicKind::FF,
        preferred: true,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "astar-blind",
        doc: "A* with the blind heuristic (uniform-cost search): optimal, baseline",
        admissible: true,
        engine: Engine::Astar,
        heuristic: HeuristicKind::Blind,
        preferred: false,
        focus: false,
        improve: 0,
    },
    SearchConfig {
        name: "astar-hmax",
        doc: "A* with h_max: optimal",
        admissible: true,
        engine: Engine::Astar,
        heuristic: HeuristicKind::Max,
        preferred: false,
        focus: false,
        improve: 0,
    },
    SearchConfig {
        name: "gbfs-add",
        doc: "eager greedy best-first search with h_add",
        admissible: false,
        engine: Engine::EagerGreedy,
        heuristic: HeuristicKind::Add,
        preferred: false,
        focus: true,
        improve: 0,
    },
    SearchConfig {
        name: "gbfs-goalcount",
        doc: "eager greedy best-first search with the goal-count heuristic",
        admissible: false,
        engine: Engine::EagerGreedy,
        heuristic: HeuristicKind::GoalCount,
        preferred: false,
        focus: true,
        improve: 0,
    },
];

/// The default configuration (`lama`).
pub fn default_search() -> &'static SearchConfig {
    &SEARCHES[0]
}

/// Looks a configuration up by name (case-insensitive).
pub fn find_search(name: &str) -> Result<&'static SearchConfig, PlannerError> {
    SEARCHES
        .iter()
        .find(|c| c.name.eq_ignore_ascii_case(name))
        .ok_or_else(|| PlannerError::UnknownSearch(name.to_string()))
}
