//! Search engines on the ground task: A* and weighted A*, eager and lazy
//! greedy best-first search with a second queue for preferred operators,
//! enforced hill-climbing with helpful actions, LAMA-first-style lazy search
//! alternating between h_FF and landmark-count queues, each run on one
//! [`Budget`] (deadline, memory, evaluations) checked while searching.
//! [`crate::compose`] builds the registry's configurations from them.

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
pub use ehc::{EHC_MAX_EVALUATIONS, EHC_MAX_STEP_STATES, EhcResult, ehc_search};
pub use lazy::lazy_search;

/// Resource limits for one planner call, as a user gives them (durations
/// from the start of the call); [`Budget::for_call`] turns them into
/// instants.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Limits {
    /// Wall-clock limit (whole call: grounding and search).
    pub time: Option<Duration>,
    /// Approximate memory limit in bytes (states, open lists, heuristic data).
    pub memory_bytes: Option<usize>,
}

/// What one search may spend, passed by reference to every engine and
/// post-step: stop at the deadline, above the memory or after the
/// evaluations.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Budget {
    /// Stop once this instant has passed ([`LimitKind::Time`]).
    pub deadline: Option<Instant>,
    /// Stop once the search's estimated memory exceeds this many bytes
    /// ([`LimitKind::Memory`]).
    pub memory: Option<usize>,
    /// Stop after about this many heuristic evaluations
    /// ([`LimitKind::Evaluations`]).
    pub evaluations: Option<u64>,
    /// When post-optimization stops: a little before `deadline`, so that a
    /// plan found late is still validated and printed within the limit
    /// ([`Budget::for_post_optimization`]).
    pub post_deadline: Option<Instant>,
    /// Live counters another thread may read to report progress.
    pub progress: Option<&'static Progress>,
}

/// What a planner call is doing, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Not started, or between steps.
    Idle,
    /// Grounding (and pruning) a focus level.
    Grounding,
    /// Searching (the first plan or a post-optimization step).
    Searching,
}

/// Live counters of a running planner call: the searches write them at
/// their limit checks, a watcher thread reads them (the command line prints
/// a progress line every second, as Fast Downward does). Counts are those of
/// the search running now; `best_h` is the lowest heuristic value any
/// evaluation of the call has seen.
#[derive(Debug)]
pub struct Progress {
    phase: std::sync::atomic::AtomicU8,
    expanded: std::sync::atomic::AtomicU64,
    evaluated: std::sync::atomic::AtomicU64,
    states: std::sync::atomic::AtomicU64,
    best_h: std::sync::atomic::AtomicU64,
}

/// One reading of [`Progress`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgressSnapshot {
    /// What the call is doing.
    pub phase: Phase,
    /// States expanded by the running search.
    pub expanded: u64,
    /// Heuristic evaluations of the running search.
    pub evaluated: u64,
    /// States stored by the running search.
    pub states: u64,
    /// The lowest heuristic value seen so far (`None`: none yet).
    pub best_h: Option<f64>,
}

impl Default for Progress {
    fn default() -> Self {
        Progress::new()
    }
}

impl PartialEq for Progress {
    /// Two boards are equal when they are the same board.
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self, other)
    }
}

impl Progress {
    /// A fresh board: idle, no counts.
    pub const fn new() -> Self {
        use std::sync::atomic::{AtomicU8, AtomicU64};
        Progress {
            phase: AtomicU8::new(0),
            expanded: AtomicU64::new(0),
            evaluated: AtomicU64::new(0),
            states: AtomicU64::new(0),
            best_h: AtomicU64::new(f64::INFINITY.to_bits()),
        }
    }

    /// The counters now.
    pub fn snapshot(&self) -> ProgressSnapshot {
        use std::sync::atomic::Ordering::Relaxed;
        let h = f64::from_bits(self.best_h.load(Relaxed));
        ProgressSnapshot {
            phase: match self.phase.load(Relaxed) {
                1 => Phase::Grounding,
                2 => Phase::Searching,
                _ => Phase::Idle,
            },
            expanded: self.expanded.load(Relaxed),
            evaluated: self.evaluated.load(Relaxed),
            states: self.states.load(Relaxed),
            best_h: h.is_finite().then_some(h),
        }
    }

    /// Records what the call is doing.
    pub fn set_phase(&self, phase: Phase) {
        let v = match phase {
            Phase::Idle => 0,
            Phase::Grounding => 1,
            Phase::Searching => 2,
        };
        self.phase.store(v, std::sync::atomic::Ordering::Relaxed);
    }

    fn record(&self, stats: &SearchStats, states: u64) {
        use std::sync::atomic::Ordering::Relaxed;
        self.phase.store(2, Relaxed);
        self.expanded.store(stats.expanded, Relaxed);
        self.evaluated.store(stats.evaluated, Relaxed);
        self.states.store(states, Relaxed);
    }

    fn note_h(&self, h: f64) {
        use std::sync::atomic::Ordering::Relaxed;
        let _ = self.best_h.fetch_update(Relaxed, Relaxed, |b| {
            (h < f64::from_bits(b)).then(|| h.to_bits())
        });
    }
}

impl Budget {
    /// The budget of a planner call that started at `start`: the time limit
    /// as a deadline, post-optimization stopping 5% of the limit (at most a
    /// second) before it; no evaluation limit.
    pub fn for_call(start: Instant, limits: Limits) -> Budget {
        Budget {
            deadline: limits.time.map(|t| start + t),
            memory: limits.memory_bytes,
            evaluations: None,
            post_deadline: limits
                .time
                .map(|t| start + t - (t / 20).min(Duration::from_secs(1))),
            progress: None,
        }
    }

    /// This budget with at most `evaluations` heuristic evaluations.
    pub fn with_evaluations(&self, evaluations: u64) -> Budget {
        Budget {
            evaluations: Some(evaluations),
            ..*self
        }
    }

    /// The budget of the steps after a first plan: until the post deadline,
    /// with this memory, no evaluation limit (each step sets its own).
    pub fn for_post_optimization(&self) -> Budget {
        Budget {
            deadline: self.post_deadline,
            evaluations: None,
            ..*self
        }
    }

    /// Whether the deadline has passed.
    pub fn expired(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Whether `evaluated` evaluations exceed the evaluation limit.
    pub fn over_evaluations(&self, evaluated: u64) -> bool {
        self.evaluations.is_some_and(|m| evaluated > m)
    }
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
    /// The evaluation limit of a [`Budget`] (set on post-optimization's
    /// searches, never on a call's main search).
    Evaluations,
}

impl std::fmt::Display for LimitKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LimitKind::Time => "time",
            LimitKind::Memory => "memory",
            LimitKind::Evaluations => "evaluations",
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

impl SearchStats {
    /// Adds the counts of a later search of the same task (a fallback or an
    /// improvement step); the initial state's heuristic value stays this
    /// search's, the memory is the larger of the two.
    pub fn add_counts(&mut self, b: &SearchStats) {
        self.expanded += b.expanded;
        self.generated += b.generated;
        self.evaluated += b.evaluated;
        self.dead_ends += b.dead_ends;
        self.states += b.states;
        self.memory_bytes = self.memory_bytes.max(b.memory_bytes);
    }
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
    budget: Budget,
    pub heuristic_bytes: usize,
    ticks: u32,
}

impl<'t> Space<'t> {
    /// A search space; its heuristic gets the same deadline.
    pub fn new(task: &'t Task, h: &mut dyn Heuristic, budget: &Budget) -> Self {
        h.set_deadline(budget.deadline);
        let heuristic_bytes = h.bytes();
        Space {
            task,
            succ: SuccessorGenerator::new(task),
            reg: StateRegistry::new(words_for(task.num_facts())),
            nodes: Vec::new(),
            stats: SearchStats::default(),
            budget: *budget,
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

    /// Records a heuristic estimate for progress reports.
    pub fn note(&self, e: &Estimate) {
        if let (Some(p), Estimate::Value(h)) = (self.budget.progress, e) {
            p.note_h(*h);
        }
    }

    /// Checks the limits now (and updates the progress board).
    pub fn check_now(&mut self, open_entries: usize) -> Option<LimitKind> {
        if let Some(p) = self.budget.progress {
            p.record(&self.stats, self.reg.len() as u64);
        }
        if self.budget.expired() {
            return Some(LimitKind::Time);
        }
        if let Some(m) = self.budget.memory
            && self.bytes(open_entries) > m
        {
            return Some(LimitKind::Memory);
        }
        None
    }

    /// Whether the evaluations so far exceed the budget's evaluation limit
    /// (engines check it once per expansion).
    pub fn over_evaluations(&self) -> bool {
        self.budget.over_evaluations(self.stats.evaluated)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn post_optimization_stops_before_the_time_limit() {
        let start = Instant::now();
        let at = |secs: f64| {
            let limits = Limits {
                time: Some(Duration::from_secs_f64(secs)),
                memory_bytes: Some(1 << 20),
            };
            let budget = Budget::for_call(start, limits);
            assert_eq!(budget.deadline, Some(start + Duration::from_secs_f64(secs)));
            assert_eq!(budget.memory, Some(1 << 20));
            assert_eq!(budget.evaluations, None);
            let post = budget.for_post_optimization();
            assert_eq!(post.deadline, budget.post_deadline);
            assert_eq!(post.memory, budget.memory);
            post.deadline.map(|d| (d - start).as_secs_f64())
        };
        assert_eq!(at(60.0), Some(59.0));
        assert_eq!(at(10.0), Some(9.5));
        assert_eq!(at(0.0), Some(0.0));
        let unlimited = Budget::for_call(start, Limits::default());
        assert_eq!(unlimited, Budget::default());
        assert!(!unlimited.expired());
    }

    #[test]
    fn the_evaluation_limit_is_exceeded_only_above_it() {
        let b = Budget::default().with_evaluations(10);
        assert!(!b.over_evaluations(10));
        assert!(b.over_evaluations(11));
        assert!(!Budget::default().over_evaluations(u64::MAX));
        assert_eq!(b.for_post_optimization().evaluations, None);
    }
}
