//! Search engines on the ground task: A* and weighted A*, eager and lazy
//! greedy best-first search with a second queue for preferred operators,
//! enforced hill-climbing with helpful actions, LAMA-first-style lazy search
//! alternating between h_FF and landmark-count queues, all with time and
//! memory limits checked while searching.

mod alternation;
mod eager;
mod ehc;
mod lazy;

use std::time::{Duration, Instant};

use crate::heuristic::{
    Blind, Estimate, GoalCount, Heuristic, LmCut, RelaxedHeuristic, RelaxedKind,
};
use crate::state::{StateId, StateRegistry, SuccessorGenerator, initial_state, words_for};
use crate::task::{OpId, Task};

pub use alternation::{
    AlternationParams, PORTFOLIO_FIRST_SLICE, alternation_search, portfolio_search,
};
pub use eager::{EagerParams, eager_search};
pub use ehc::{EHC_MAX_EVALUATIONS, EHC_MAX_STEP_STATES, ehc_search};
pub use lazy::lazy_search;

/// Resource limits for one planner call.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// Wall-clock limit (whole call: grounding and search).
    pub time: Option<Duration>,
    /// Approximate memory limit in bytes (states, open lists, heuristic data).
    pub memory_bytes: Option<usize>,
}

/// Which limit stopped the search; serializes as its [`std::fmt::Display`]
/// text (`"time"`, `"memory"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitKind {
    /// The time limit.
    Time,
    /// The memory limit.
    Memory,
}

impl std::fmt::Display for LimitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LimitKind::Time => "time",
            LimitKind::Memory => "memory",
        })
    }
}

/// Search statistics. Serializes as the search counts of `plan --json`'s
/// `statistics`, in its order (the initial heuristic value is left out).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SearchStats {
    /// States expanded.
    pub expanded: u64,
    /// Heuristic evaluations.
    pub evaluated: u64,
    /// Successor states generated.
    pub generated: u64,
    /// States recognized as dead ends.
    pub dead_ends: u64,
    /// States stored in the visited-state registry.
    pub states: u64,
    /// The estimated memory at the end, in bytes.
    pub memory_bytes: u64,
    /// The heuristic value of the initial state (`None`: dead end).
    #[serde(skip)]
    pub initial_h: Option<f64>,
}

/// How a search ended, as operator ids of the searched task.
#[derive(Debug, Clone, PartialEq)]
pub enum SearchResult {
    /// A plan.
    Solved(Vec<OpId>),
    /// The search space was exhausted: no plan exists.
    Unsolvable,
    /// A limit was reached.
    Limit(LimitKind),
}

/// The engines of the registry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Engine {
    /// A* (`f = g + h`), re-opening states reached more cheaply.
    Astar,
    /// Weighted A* (`f = g + w h`).
    WeightedAstar(f64),
    /// Eager greedy best-first search (`f = h`), preferred operators in a
    /// second queue when the configuration uses them.
    EagerGreedy,
    /// Lazy greedy best-first search (successors get their parent's value,
    /// evaluated when expanded), preferred operators in a boosted second queue.
    LazyGreedy,
    /// Enforced hill-climbing with helpful actions, falling back to eager
    /// greedy search when it gets stuck.
    HillClimbing,
    /// Enforced hill-climbing first (FF style), then lazy greedy search with
    /// boosted preferred operators (lama-first style) when it gets stuck.
    HillClimbingThenLazy,
    /// Lazy greedy search alternating between h_FF and landmark-count
    /// (h_LM) queues, each with a boosted preferred-operator queue (the
    /// lama-first search); the configuration's heuristic is not used.
    LazyFfLandmarks,
    /// Lazy greedy search on landmark-count queues only (h_FF still prunes
    /// dead ends and contributes helpful actions).
    LazyLandmarks,
    /// [`Engine::LazyFfLandmarks`] and [`Engine::LazyLandmarks`] run in
    /// turns, each resumed where it stopped ([`portfolio_search`]).
    LazyPortfolio,
    /// Enforced hill-climbing with h_FF first, then [`Engine::LazyPortfolio`]
    /// when it gets stuck.
    HillClimbingThenLazyFfLandmarks,
}

/// The heuristics of the registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeuristicKind {
    /// 0 in goal states, the cheapest action cost elsewhere.
    Blind,
    /// Number of unsatisfied goal literals.
    GoalCount,
    /// h_max.
    Max,
    /// h_add.
    Add,
    /// h_FF with helpful actions.
    FF,
    /// LM-cut.
    LmCut,
}

impl HeuristicKind {
    /// Builds the heuristic for a task.
    pub fn build(self, task: &Task) -> Box<dyn Heuristic> {
        match self {
            HeuristicKind::Blind => Box::new(Blind::default()),
            HeuristicKind::GoalCount => Box::new(GoalCount),
            HeuristicKind::Max => Box::new(RelaxedHeuristic::new(task, RelaxedKind::Max)),
            HeuristicKind::Add => Box::new(RelaxedHeuristic::new(task, RelaxedKind::Add)),
            HeuristicKind::FF => Box::new(RelaxedHeuristic::new(task, RelaxedKind::FF)),
            HeuristicKind::LmCut => Box::new(LmCut::new(task)),
        }
    }
}

/// Per-state bookkeeping of a search: how it was reached.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub parent: u32,
    pub op: u32,
    pub g: f64,
    pub closed: bool,
}

const NO_PARENT: u32 = u32::MAX;
/// How many [`Space::check`] calls share one reading of the clock.
const CHECK_EVERY: u32 = 16;

/// What every engine shares: the task, states, nodes, limits, statistics.
pub(crate) struct Space<'t> {
    pub task: &'t Task,
    pub succ: SuccessorGenerator,
    pub reg: StateRegistry,
    pub nodes: Vec<Node>,
    pub stats: SearchStats,
    deadline: Option<Instant>,
    memory: Option<usize>,
    pub heuristic_bytes: usize,
    ticks: u32,
}

impl<'t> Space<'t> {
    /// A search space; its heuristic gets the same deadline.
    pub fn new(
        task: &'t Task,
        h: &mut dyn Heuristic,
        deadline: Option<Instant>,
        memory: Option<usize>,
    ) -> Self {
        h.set_deadline(deadline);
        let heuristic_bytes = h.bytes();
        Space {
            task,
            succ: SuccessorGenerator::new(task),
            reg: StateRegistry::new(words_for(task.num_facts())),
            nodes: Vec::new(),
            stats: SearchStats::default(),
            deadline,
            memory,
            heuristic_bytes,
            ticks: 0,
        }
    }

    /// Registers the initial state.
    pub fn root(&mut self) -> (StateId, Vec<u64>) {
        let s = initial_state(self.task);
        let (id, _) = self.reg.insert(&s);
        self.nodes.push(Node {
            parent: NO_PARENT,
            op: 0,
            g: 0.0,
            closed: false,
        });
        (id, s)
    }

    /// Registers and evaluates the initial state: its id, the state and its
    /// heuristic value, or the search's result when the heuristic ran out of
    /// time (limit) or calls it a dead end (unsolvable). Preferred operators
    /// of the initial state are left in `pref`.
    pub fn evaluate_root(
        &mut self,
        h: &mut dyn Heuristic,
        pref: &mut Vec<OpId>,
    ) -> Result<(StateId, Vec<u64>, f64), SearchResult> {
        let (root, s0) = self.root();
        let e0 = h.evaluate(self.task, &s0, pref);
        self.stats.evaluated = 1;
        self.stats.initial_h = e0.value();
        if h.interrupted() {
            self.finish(0);
            return Err(SearchResult::Limit(LimitKind::Time));
        }
        let Estimate::Value(h0) = e0 else {
            self.finish(0);
            return Err(SearchResult::Unsolvable);
        };
        Ok((root, s0, h0))
    }

    /// Registers a state reached from `parent` by `op`; `Some(id)` if new.
    pub fn add(&mut self, s: &[u64], parent: StateId, op: OpId, g: f64) -> (StateId, bool) {
        let (id, new) = self.reg.insert(s);
        if new {
            self.nodes.push(Node {
                parent: parent.0,
                op: op.0,
                g,
                closed: false,
            });
        }
        (id, new)
    }

    pub fn is_goal(&self, s: &[u64]) -> bool {
        self.task.goal.holds(|f| crate::state::test(s, f))
    }

    pub fn path_to(&self, id: StateId) -> Vec<OpId> {
        let mut ops = Vec::new();
        let mut cur = id.0;
        while self.nodes[cur as usize].parent != NO_PARENT {
            ops.push(OpId(self.nodes[cur as usize].op));
            cur = self.nodes[cur as usize].parent;
        }
        ops.reverse();
        ops
    }

    pub fn bytes(&self, open_entries: usize) -> usize {
        self.reg.bytes()
            + self.nodes.capacity() * std::mem::size_of::<Node>()
            + open_entries * 32
            + self.heuristic_bytes
    }

    /// Checks the limits every few calls. Engines call it once per
    /// expansion and once per heuristic evaluation, so that the clock is
    /// read every few evaluations even when each expansion evaluates
    /// hundreds of successors with an expensive heuristic.
    pub fn check(&mut self, open_entries: usize) -> Option<LimitKind> {
        self.ticks += 1;
        if self.ticks % CHECK_EVERY != 0 {
            return None;
        }
        self.check_now(open_entries)
    }

    /// Checks the limits after a heuristic evaluation: an evaluation that
    /// stopped at the deadline ends the search at once.
    pub fn check_after_eval(
        &mut self,
        h: &dyn Heuristic,
        open_entries: usize,
    ) -> Option<LimitKind> {
        if h.interrupted() {
            return Some(LimitKind::Time);
        }
        self.check(open_entries)
    }

    /// Checks the limits now.
    pub fn check_now(&mut self, open_entries: usize) -> Option<LimitKind> {
        if let Some(d) = self.deadline
            && Instant::now() >= d
        {
            return Some(LimitKind::Time);
        }
        if let Some(m) = self.memory
            && self.bytes(open_entries) > m
        {
            return Some(LimitKind::Memory);
        }
        None
    }

    pub fn finish(&mut self, open_entries: usize) {
        self.stats.states = self.stats.states.max(self.reg.len() as u64);
        self.stats.memory_bytes = self.bytes(open_entries) as u64;
    }
}

/// A total order on finite and infinite non-negative floats for queues.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Key(pub f64);
impl Eq for Key {}
impl PartialOrd for Key {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Key {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Runs one engine with one heuristic on a task.
pub fn run_search(
    task: &Task,
    engine: Engine,
    heuristic: HeuristicKind,
    preferred: bool,
    deadline: Option<Instant>,
    memory: Option<usize>,
) -> (SearchResult, SearchStats) {
    let mut h = heuristic.build(task);
    let params = |wg: f64, wh: f64, reopen: bool, preferred: bool| EagerParams {
        weight_g: wg,
        weight_h: wh,
        reopen,
        preferred,
        max_evaluations: None,
        name_order: false,
    };
    match engine {
        Engine::Astar => eager_search(
            task,
            h.as_mut(),
            EagerParams {
                name_order: true,
                ..params(1.0, 1.0, true, false)
            },
            deadline,
            memory,
        ),
        Engine::WeightedAstar(w) => eager_search(
            task,
            h.as_mut(),
            params(1.0, w, true, preferred),
            deadline,
            memory,
        ),
        Engine::EagerGreedy => eager_search(
            task,
            h.as_mut(),
            params(0.0, 1.0, false, preferred),
            deadline,
            memory,
        ),
        Engine::LazyGreedy => lazy_search(task, h.as_mut(), preferred, deadline, memory),
        Engine::LazyFfLandmarks | Engine::LazyLandmarks => alternation_search(
            task,
            AlternationParams {
                ff: engine == Engine::LazyFfLandmarks,
                landmarks: true,
                preferred,
                landmark_preferred: engine == Engine::LazyLandmarks,
            },
            deadline,
            memory,
        ),
        Engine::LazyPortfolio => portfolio_search(task, PORTFOLIO_FIRST_SLICE, deadline, memory),
        Engine::HillClimbing
        | Engine::HillClimbingThenLazy
        | Engine::HillClimbingThenLazyFfLandmarks => {
            let (r, s1) = ehc_search(task, h.as_mut(), deadline, memory);
            match r {
                SearchResult::Unsolvable if s1.initial_h.is_some() => {
                    // Stuck is not a proof: fall back to a complete search.
                    let (r2, mut s2) = match engine {
                        Engine::HillClimbing => eager_search(
                            task,
                            h.as_mut(),
                            params(0.0, 1.0, false, true),
                            deadline,
                            memory,
                        ),
                        Engine::HillClimbingThenLazyFfLandmarks => {
                            portfolio_search(task, PORTFOLIO_FIRST_SLICE, deadline, memory)
                        }
                        _ => lazy_search(task, h.as_mut(), true, deadline, memory),
                    };
                    s2.expanded += s1.expanded;
                    s2.generated += s1.generated;
                    s2.evaluated += s1.evaluated;
                    (r2, s2)
                }
                r => (r, s1),
            }
        }
    }
}
