//! Searches composed from parts, as Fast Downward composes `iterated`,
//! `lazy_greedy([h1, h2], preferred=...)` from registered components: a
//! [`Search`] is a tree of engines (leaves) and combinators (enforced
//! hill-climbing falling back to another search when stuck, a portfolio of
//! resumable searches, post-optimization of a first plan), run on one
//! ground task with one [`Budget`] passed by reference to every part. The
//! registry ([`crate::registry`]) names such trees.

use crate::heuristic::Heuristic;
use crate::postprocess::post_optimize;
use crate::search::{
    AlternationParams, Budget, EagerParams, EhcResult, HeuristicKind, SearchResult, SearchStats,
    alternation_search, eager_search, ehc_search, lazy_search, portfolio_search,
};
use crate::task::Task;

/// A search configuration as a tree of parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Search {
    /// Eager best-first search with one heuristic: A*, weighted A* or
    /// greedy search, as `params` say ([`eager_search`]).
    Eager {
        /// The heuristic.
        heuristic: HeuristicKind,
        /// Weights, re-opening, preferred operators, successor order.
        params: EagerParams,
    },
    /// Lazy greedy best-first search with one heuristic, preferred
    /// operators in a boosted second queue ([`lazy_search`]).
    Lazy {
        /// The heuristic.
        heuristic: HeuristicKind,
        /// Whether the heuristic's preferred operators are used.
        preferred: bool,
    },
    /// Lazy search alternating h_FF and landmark-count queues
    /// ([`alternation_search`]).
    Alternation(AlternationParams),
    /// Alternating searches run in turns of doubling evaluation slices,
    /// each resumed where it stopped; the first plan wins
    /// ([`portfolio_search`]).
    Portfolio {
        /// The members, in the order of their turns.
        members: &'static [AlternationParams],
        /// The evaluations of each member's first turn.
        first_slice: u64,
    },
    /// Enforced hill-climbing with a heuristic's helpful actions
    /// ([`ehc_search`]); when it gets stuck (which proves nothing), `then`
    /// runs on the rest of the budget (the evaluations the climb left) and
    /// shares the heuristic where it uses the same one.
    HillClimbing {
        /// The heuristic (and its helpful actions).
        heuristic: HeuristicKind,
        /// The search run when hill-climbing gets stuck.
        then: &'static Search,
    },
    /// `first`, then post-optimization of its plan ([`post_optimize`]:
    /// shortcuts, action elimination, the goal agenda and, with
    /// `improve > 0`, weighted A* on `improve` times the first search's
    /// evaluations), on [`Budget::for_post_optimization`].
    PostOptimized {
        /// The search that finds the first plan.
        first: &'static Search,
        /// Weighted A*'s share of evaluations (0: no weighted A*).
        improve: u32,
    },
}

impl Search {
    /// Runs the tree on a ground task. `task` is borrowed mutably for the
    /// goal agenda of post-optimization, which swaps its initial state and
    /// goal per stage and restores both.
    pub fn run(&self, task: &mut Task, budget: &Budget) -> (SearchResult, SearchStats) {
        self.run_sharing(task, budget, &mut Heuristics::default())
    }

    fn run_sharing(
        &self,
        task: &mut Task,
        budget: &Budget,
        hs: &mut Heuristics,
    ) -> (SearchResult, SearchStats) {
        match *self {
            Search::Eager { heuristic, params } => {
                eager_search(task, hs.get(task, heuristic), params, budget)
            }
            Search::Lazy {
                heuristic,
                preferred,
            } => lazy_search(task, hs.get(task, heuristic), preferred, budget),
            Search::Alternation(p) => alternation_search(task, p, budget),
            Search::Portfolio {
                members,
                first_slice,
            } => portfolio_search(task, members, first_slice, budget),
            Search::HillClimbing { heuristic, then } => {
                let (r, climb) = ehc_search(task, hs.get(task, heuristic), budget);
                match r {
                    EhcResult::Ended(r) => (r, climb),
                    EhcResult::Stuck => {
                        // The fallback gets the evaluations the climb left.
                        let rest = Budget {
                            evaluations: budget
                                .evaluations
                                .map(|m| m.saturating_sub(climb.evaluated)),
                            ..*budget
                        };
                        let (r, mut s) = then.run_sharing(task, &rest, hs);
                        // The fallback's statistics, with the climb's work
                        // added (its states and dead ends are not).
                        s.expanded += climb.expanded;
                        s.generated += climb.generated;
                        s.evaluated += climb.evaluated;
                        (r, s)
                    }
                }
            }
            Search::PostOptimized { first, improve } => {
                let (r, mut s) = first.run_sharing(task, budget, hs);
                let SearchResult::Solved(ops) = r else {
                    return (r, s);
                };
                let post = budget.for_post_optimization();
                let (ops, extra) = post_optimize(task, ops, improve, &s, &post);
                s.add_counts(&extra);
                (SearchResult::Solved(ops), s)
            }
        }
    }

    /// Whether the tree post-optimizes its plans.
    pub fn post_optimizes(&self) -> bool {
        matches!(self, Search::PostOptimized { .. })
    }
}

/// The heuristics built so far in one run of a tree, one per kind, so that
/// the parts of a tree that use the same kind share one instance (hill-climbing
/// and its fallback).
#[derive(Default)]
struct Heuristics(Vec<(HeuristicKind, Box<dyn Heuristic>)>);

impl Heuristics {
    /// The heuristic of `kind`, built for `task` on first use.
    fn get(&mut self, task: &Task, kind: HeuristicKind) -> &mut dyn Heuristic {
        let i = match self.0.iter().position(|(k, _)| *k == kind) {
            Some(i) => i,
            None => {
                self.0.push((kind, kind.build(task)));
                self.0.len() - 1
            }
        };
        self.0[i].1.as_mut()
    }
}
