//! Heuristics behind one trait. Every heuristic maps a packed state to an
//! [`Estimate`] and may report preferred (helpful) operators.
//!
//! The delete relaxation ignores deletes and negative preconditions, so the
//! relaxed heuristics stay admissible where the relaxation is (h_max, LM-cut).
//! The landmark-count heuristic ([`LandmarkCount`]) is path-dependent: it
//! has its own interface, used by the alternating lazy search.

pub mod landmarks;
pub mod lmcut;
pub mod relaxed;

use std::time::Instant;

use crate::state::test;
use crate::task::{OpId, Task};

pub use landmarks::{Landmark, LandmarkCount, LandmarkGraph, LandmarkOrdering, OrderingKind};
pub use lmcut::LmCut;
pub use relaxed::{RelaxedHeuristic, RelaxedKind};

/// A heuristic value: a cost-to-go estimate, or a proven dead end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimate {
    /// The estimated cost to reach the goal.
    Value(f64),
    /// No plan exists from this state.
    DeadEnd,
}

impl Estimate {
    /// The value, or `None` for a dead end.
    pub fn value(self) -> Option<f64> {
        match self {
            Estimate::Value(v) => Some(v),
            Estimate::DeadEnd => None,
        }
    }
}

/// A state evaluator.
pub trait Heuristic {
    /// Evaluates `state`; fills `preferred` with helpful operators when the
    /// heuristic computes them (and leaves it empty otherwise).
    fn evaluate(&mut self, task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate;

    /// Approximate bytes of working memory.
    fn bytes(&self) -> usize {
        0
    }

    /// Sets a deadline that long evaluations (LM-cut) honour: once it has
    /// passed, an evaluation stops early, returns a value that is still a
    /// valid (weaker) estimate and makes [`Heuristic::interrupted`] true.
    fn set_deadline(&mut self, _deadline: Option<Instant>) {}

    /// Whether an evaluation stopped early because the deadline passed; the
    /// search then stops with the time limit.
    fn interrupted(&self) -> bool {
        false
    }
}

/// The number of goal facts not yet true (0 exactly in goal states).
#[derive(Debug, Clone, Default)]
pub struct GoalCount;

impl Heuristic for GoalCount {
    fn evaluate(&mut self, task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate {
        preferred.clear();
        let missing = task.goal.pos.iter().filter(|&&f| !test(state, f)).count()
            + task.goal.neg.iter().filter(|&&f| test(state, f)).count();
        Estimate::Value(missing as f64)
    }
}

/// The blind heuristic: 0 in goal states, the cheapest operator cost elsewhere.
#[derive(Debug, Clone, Default)]
pub struct Blind {
    min_cost: Option<f64>,
}

impl Heuristic for Blind {
    fn evaluate(&mut self, task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate {
        preferred.clear();
        if task.goal.holds(|f| test(state, f)) {
            return Estimate::Value(0.0);
        }
        let m = *self.min_cost.get_or_insert_with(|| {
            task.ops
                .iter()
                .map(|o| o.cost)
                .fold(f64::INFINITY, f64::min)
        });
        Estimate::Value(if m.is_finite() { m } else { 0.0 })
    }
}
