//! The one table of named search configurations: name, one-line doc,
//! admissibility, focusing and the composed search ([`Search`], a tree of
//! engines, heuristics and post-steps). `--search NAME`, `--list-searches`
//! and the docs all read it.

use crate::compose::Search;
use crate::error::PlannerError;
use crate::search::{AlternationParams, EagerParams, HeuristicKind, PORTFOLIO_FIRST_SLICE};

/// A named search configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchConfig {
    /// The name used on the command line.
    pub name: &'static str,
    /// A one-line description.
    pub doc: &'static str,
    /// Whether plans are optimal (admissible heuristic with A*); listed as
    /// `optimal` or `satisficing`. Whether plans are post-optimized is the
    /// search's business ([`Search::PostOptimized`]), not this flag's.
    pub admissible: bool,
    /// Whether focused grounding (goal-related objects first, widened until
    /// solved or proven unsolvable over all objects) is used.
    pub focus: bool,
    /// The search, composed from parts.
    pub search: &'static Search,
}

/// h_FF with its helpful actions.
const FF: HeuristicKind = HeuristicKind::FF;

/// lama-first: lazy search alternating h_FF and h_LM queues.
const LAZY_FF_LM: Search = Search::Alternation(AlternationParams::FF_LANDMARKS);
/// Lazy search on landmark-count queues only.
const LAZY_LM: Search = Search::Alternation(AlternationParams::LANDMARKS);
/// [`LAZY_FF_LM`] and [`LAZY_LM`] in turns of doubling evaluation slices.
const LAZY_PORTFOLIO: Search = Search::Portfolio {
    members: &[
        AlternationParams::FF_LANDMARKS,
        AlternationParams::LANDMARKS,
    ],
    first_slice: PORTFOLIO_FIRST_SLICE,
};
/// Lazy greedy search with h_FF, boosted preferred operators.
const LAZY_FF: Search = Search::Lazy {
    heuristic: FF,
    preferred: true,
};
/// Eager greedy search with h_FF, preferred operators in a second queue.
const GBFS_FF: Search = Search::Eager {
    heuristic: FF,
    params: EagerParams::greedy(true),
};
/// Enforced hill-climbing with h_FF, then [`LAZY_PORTFOLIO`] when stuck.
const EHC_PORTFOLIO: Search = Search::HillClimbing {
    heuristic: FF,
    then: &LAZY_PORTFOLIO,
};

/// `search`, then post-optimization without weighted A*.
const fn post_optimized(search: &'static Search) -> Search {
    Search::PostOptimized {
        first: search,
        improve: 0,
    }
}

/// A* with a heuristic.
const fn astar(heuristic: HeuristicKind) -> Search {
    Search::Eager {
        heuristic,
        params: EagerParams::ASTAR,
    }
}

/// All search configurations; the first is the default.
pub static SEARCHES: &[SearchConfig] = &[
    SearchConfig {
        name: "lama",
        doc: "enforced hill-climbing with h_FF helpful actions, then lazy-portfolio (lama-first's lazy-ff-lm in turns with lazy-lm) if stuck; focused grounding; plans post-optimized (default)",
        admissible: false,
        focus: true,
        search: &post_optimized(&EHC_PORTFOLIO),
    },
    SearchConfig {
        name: "astar-lmcut",
        doc: "A* with LM-cut: optimal plans",
        admissible: true,
        focus: false,
        search: &astar(HeuristicKind::LmCut),
    },
    SearchConfig {
        name: "gbfs-ff",
        doc: "eager greedy best-first search, h_FF, preferred operators in a second queue",
        admissible: false,
        focus: true,
        search: &post_optimized(&GBFS_FF),
    },
    SearchConfig {
        name: "ehc-ff",
        doc: "enforced hill-climbing with h_FF helpful actions, greedy search when stuck",
        admissible: false,
        focus: true,
        search: &post_optimized(&Search::HillClimbing {
            heuristic: FF,
            then: &GBFS_FF,
        }),
    },
    SearchConfig {
        name: "wastar-ff",
        doc: "weighted A* (w = 3) with h_FF and preferred operators",
        admissible: false,
        focus: true,
        search: &post_optimized(&Search::Eager {
            heuristic: FF,
            params: EagerParams::weighted(3.0, true),
        }),
    },
    SearchConfig {
        name: "lama-quality",
        doc: "lama, then weighted A* (w = 3) for a cheaper plan with 10x the first search's evaluations",
        admissible: false,
        focus: true,
        search: &Search::PostOptimized {
            first: &EHC_PORTFOLIO,
            improve: 10,
        },
    },
    SearchConfig {
        name: "lazy-ff",
        doc: "lazy greedy best-first search, h_FF, boosted preferred operators (lama-first without landmarks)",
        admissible: false,
        focus: true,
        search: &post_optimized(&LAZY_FF),
    },
    SearchConfig {
        name: "lazy-ff-lm",
        doc: "lama-first: lazy greedy search alternating h_FF and landmark-count (h_LM) queues, each with a boosted queue of h_FF's helpful actions",
        admissible: false,
        focus: true,
        search: &post_optimized(&LAZY_FF_LM),
    },
    SearchConfig {
        name: "lazy-portfolio",
        doc: "lazy-ff-lm and lazy-lm run in turns (evaluation slices: 32k each, then doubling), each resumed where it stopped; the first plan wins",
        admissible: false,
        focus: true,
        search: &post_optimized(&LAZY_PORTFOLIO),
    },
    SearchConfig {
        name: "lazy-lm",
        doc: "lazy greedy search with the landmark-count heuristic, boosted preferred operators (achievers of the next landmarks and h_FF's helpful actions)",
        admissible: false,
        focus: true,
        search: &post_optimized(&LAZY_LM),
    },
    SearchConfig {
        name: "ehc-lazy-ff",
        doc: "enforced hill-climbing with h_FF helpful actions, then lazy-ff if stuck (lama before landmarks)",
        admissible: false,
        focus: true,
        search: &post_optimized(&Search::HillClimbing {
            heuristic: FF,
            then: &LAZY_FF,
        }),
    },
    SearchConfig {
        name: "astar-blind",
        doc: "A* with the blind heuristic (uniform-cost search): optimal, baseline",
        admissible: true,
        focus: false,
        search: &astar(HeuristicKind::Blind),
    },
    SearchConfig {
        name: "astar-hmax",
        doc: "A* with h_max: optimal",
        admissible: true,
        focus: false,
        search: &astar(HeuristicKind::Max),
    },
    SearchConfig {
        name: "gbfs-add",
        doc: "eager greedy best-first search with h_add",
        admissible: false,
        focus: true,
        search: &post_optimized(&Search::Eager {
            heuristic: HeuristicKind::Add,
            params: EagerParams::greedy(false),
        }),
    },
    SearchConfig {
        name: "gbfs-goalcount",
        doc: "eager greedy best-first search with the goal-count heuristic",
        admissible: false,
        focus: true,
        search: &post_optimized(&Search::Eager {
            heuristic: HeuristicKind::GoalCount,
            params: EagerParams::greedy(false),
        }),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn satisficing_configurations_post_optimize_and_optimal_ones_do_not() {
        for c in SEARCHES {
            assert_eq!(c.search.post_optimizes(), !c.admissible, "{}", c.name);
        }
    }

    #[test]
    fn lama_is_hill_climbing_then_the_portfolio_then_post_optimization() {
        let lama = default_search();
        assert_eq!(lama.name, "lama");
        let Search::PostOptimized { first, improve: 0 } = lama.search else {
            panic!("{:?}", lama.search);
        };
        let Search::HillClimbing {
            heuristic: HeuristicKind::FF,
            then:
                Search::Portfolio {
                    members,
                    first_slice,
                },
        } = first
        else {
            panic!("{first:?}");
        };
        assert_eq!(
            *members,
            [
                AlternationParams::FF_LANDMARKS,
                AlternationParams::LANDMARKS
            ]
        );
        assert_eq!(*first_slice, PORTFOLIO_FIRST_SLICE);
        let quality = find_search("LAMA-quality").expect("registered");
        assert_eq!(
            *quality.search,
            Search::PostOptimized { first, improve: 10 }
        );
    }

    #[test]
    fn names_are_unique() {
        for (i, a) in SEARCHES.iter().enumerate() {
            assert!(SEARCHES[..i].iter().all(|b| b.name != a.name), "{}", a.name);
        }
        assert!(find_search("no-such-search").is_err());
    }
}
