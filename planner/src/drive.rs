//! The one focus-levels driver of [`crate::plan`] and
//! [`crate::Session::replan`]: for each focus level ([`crate::focus`],
//! smallest first, then the whole task) it asks its caller for the level's
//! ground task, runs the configuration's search on it and widens while a
//! focused level has no plan; only the whole task proves unsolvability.
//! The callers differ only in how a level's task is made: `plan` grounds
//! the PDDL task over the level's objects, a session cuts the level out of
//! its kept ground task.

use std::time::Instant;

use momagraph_pddl::{Domain, Problem};

use crate::focus::focus_levels;
use crate::outcome::{Outcome, PreparedTask, Stats};
use crate::registry::SearchConfig;
use crate::search::{Budget, LimitKind, SearchResult, SearchStats};

/// Plans with `config` on `budget`, level by level. `focus` is the task
/// the focus levels are computed from (`None`, or a configuration without
/// focusing: the whole task only). `prepare` makes the ground task of a
/// level (`None`: over all objects): `Ok(None)` when the deadline passed
/// while making it, `Err` when it cannot be made. A focused level whose
/// task has universally quantified conditions (focusing is then unsound)
/// sends the driver straight to the whole task.
pub(crate) fn drive<E>(
    config: &SearchConfig,
    focus: Option<(&Domain, &Problem)>,
    budget: &Budget,
    mut prepare: impl FnMut(Option<&[bool]>) -> Result<Option<PreparedTask>, E>,
) -> Result<Outcome, E> {
    let mut stats = Stats::default();
    let mut levels: Vec<Option<Vec<bool>>> = Vec::new();
    if config.focus
        && let Some((domain, problem)) = focus
    {
        levels.extend(focus_levels(domain, problem).into_iter().map(Some));
    }
    levels.push(None);
    let mut i = 0;
    while i < levels.len() {
        let t0 = Instant::now();
        let focused = levels[i].is_some();
        let Some(mut prepared) = prepare(levels[i].as_deref())? else {
            stats.ground_time_s += t0.elapsed().as_secs_f64();
            return Ok(Outcome::LimitReached {
                which: LimitKind::Time,
                stats,
            });
        };
        if focused && prepared.universal_conditions {
            i = levels.len() - 1;
            continue;
        }
        stats.focus_levels += usize::from(focused);
        stats.ground = std::mem::take(&mut prepared.ground);
        stats.relevance = prepared.relevance;
        stats.ground_time_s += t0.elapsed().as_secs_f64();
        if budget.expired() {
            return Ok(Outcome::LimitReached {
                which: LimitKind::Time,
                stats,
            });
        }
        let t1 = Instant::now();
        let (result, s) = config.search.run(&mut prepared.task, budget);
        stats.search_time_s += t1.elapsed().as_secs_f64();
        add_level(&mut stats.search, &s);
        match result {
            SearchResult::Solved(ops) => {
                let task = &prepared.task;
                return Ok(Outcome::Solved {
                    plan: task.plan_of(&ops),
                    cost: task.cost_of(&ops),
                    stats,
                });
            }
            SearchResult::Limit(which) => return Ok(Outcome::LimitReached { which, stats }),
            SearchResult::Unsolvable if focused => i += 1,
            SearchResult::Unsolvable => return Ok(Outcome::Unsolvable { stats }),
        }
    }
    Ok(Outcome::Unsolvable { stats })
}

/// Adds the statistics of the search of another focus level: its initial
/// heuristic value replaces the earlier one (the last level is the one
/// that solved or proved the task).
fn add_level(a: &mut SearchStats, b: &SearchStats) {
    a.add_counts(b);
    a.initial_h = b.initial_h;
}
