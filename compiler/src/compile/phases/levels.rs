//! Setting levels: a goal `(setting X L)` gives X its levels, the current
//! one (`state.setting`, else `unknown`) first, then the goal's; the knob
//! schemas then turn X from one level to another.

use indexmap::IndexMap;
use momagraph_graph::TaskGraph;

use super::super::goal::GoalPlan;
use super::super::state;

/// The levels phase's result.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Levels {
    /// Node index → its level keys, the current one first (empty map: the
    /// goal asks for no level, and there are no level objects).
    pub of: IndexMap<usize, Vec<String>>,
    /// The goal asks for `(adjusted X)`: the knob schemas keep adding it.
    pub keep_adjusted: bool,
    /// The goal asks for a setting at all (a burner then needs the knob schema).
    pub goal_needs_setting: bool,
}

/// The levels of every node the goal adjusts or sets, when some goal atom
/// asks for a level.
pub(crate) fn levels(graph: &TaskGraph, goal: &GoalPlan) -> Levels {
    let has = |p: &str| goal.atoms.iter().any(|a| a.predicate == p);
    let mut of: IndexMap<usize, Vec<String>> = IndexMap::new();
    if has("setting") {
        for a in &goal.atoms {
            if a.predicate != "setting" && a.predicate != "adjusted" {
                continue;
            }
            let d = a.args[0];
            let v = of
                .entry(d)
                .or_insert_with(|| vec![state::current_level(&graph.nodes[d].state)]);
            if let Some(l) = &a.level {
                if !v.contains(l) {
                    v.push(l.clone());
                }
            }
        }
    }
    Levels {
        of,
        keep_adjusted: has("adjusted"),
        goal_needs_setting: has("adjusted") || has("setting"),
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::goal::GoalAtom;
    use super::super::super::trace::GoalSource;
    use super::super::testing;
    use super::*;

    #[test]
    fn the_current_level_comes_first_then_the_goals() {
        let g = testing::graph(
            r#"{"task_instruction": "Put the burner on low.",
              "nodes": [{"id": "burner", "label": "burner", "state": {"setting": "High"}},
                        {"id": "heater", "label": "heater"}], "edges": []}"#,
        );
        let atom = |predicate, n, level: Option<&str>| GoalAtom {
            predicate,
            args: vec![n],
            level: level.map(String::from),
        };
        let mut goal = testing::goal_of(
            vec![
                atom(
                    super::super::super::goal::Predicate::Setting,
                    0,
                    Some("low"),
                ),
                atom(super::super::super::goal::Predicate::Adjusted, 1, None),
                atom(
                    super::super::super::goal::Predicate::Setting,
                    0,
                    Some("high"),
                ),
            ],
            GoalSource::Explicit,
        );
        let l = levels(&g, &goal);
        let of: Vec<(usize, Vec<String>)> = l.of.clone().into_iter().collect();
        assert_eq!(
            of,
            [
                (0, vec!["high".to_string(), "low".to_string()]),
                (1, vec!["unknown".to_string()])
            ]
        );
        assert!(l.keep_adjusted && l.goal_needs_setting);

        // Without a level in the goal, `adjusted` alone makes no levels.
        goal.atoms.retain(|a| a.predicate == "adjusted");
        let l = levels(&g, &goal);
        assert!(l.of.is_empty() && l.keep_adjusted && l.goal_needs_setting);
    }
}
