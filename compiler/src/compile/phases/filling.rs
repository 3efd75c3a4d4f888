//! Filling: a goal with water on and a drain closed fills the basin, so the
//! water must be turned on while the drain holds it. Each such (water
//! outlet, drain) pair becomes `(fills W D)`, turning the water on needs
//! `(drain-closed D)` and adds `(filled D)`, and the goal asks for
//! `(filled D)`.

use super::super::goal::{GoalAtom, GoalPlan, Predicate};

/// The (water outlet, drain) pairs the goal fills; adds `(filled D)` to the
/// goal for each drain, in node order.
pub(crate) fn fills(goal: &mut GoalPlan) -> Vec<(usize, usize)> {
    let of = |p: Predicate| -> Vec<usize> {
        goal.atoms
            .iter()
            .filter(|a| a.predicate == p)
            .filter_map(|a| a.args.first().copied())
            .collect()
    };
    let (waters, drains) = (of(Predicate::WaterOn), of(Predicate::DrainClosed));
    let fills: Vec<(usize, usize)> = waters
        .iter()
        .flat_map(|&w| drains.iter().map(move |&d| (w, d)))
        .collect();
    let mut filled_drains: Vec<usize> = fills.iter().map(|&(_, d)| d).collect();
    filled_drains.sort_unstable();
    filled_drains.dedup();
    for d in filled_drains {
        goal.atoms.push(GoalAtom {
            level: None,
            predicate: Predicate::Filled,
            args: vec![d],
        });
    }
    fills
}

#[cfg(test)]
mod tests {
    use super::super::super::trace::GoalSource;
    use super::super::testing;
    use super::*;

    fn atom(predicate: Predicate, n: usize) -> GoalAtom {
        GoalAtom {
            predicate,
            args: vec![n],
            level: None,
        }
    }

    #[test]
    fn water_on_and_drains_closed_fill_each_drain_once() {
        let mut goal = testing::goal_of(
            vec![
                atom(Predicate::WaterOn, 3),
                atom(Predicate::DrainClosed, 5),
                atom(Predicate::WaterOn, 1),
                atom(Predicate::DrainClosed, 2),
            ],
            GoalSource::Explicit,
        );
        assert_eq!(fills(&mut goal), [(3, 5), (3, 2), (1, 5), (1, 2)]);
        let added: Vec<&GoalAtom> = goal.atoms[4..].iter().collect();
        assert_eq!(
            added,
            [&atom(Predicate::Filled, 2), &atom(Predicate::Filled, 5)]
        );

        let mut dry = GoalPlan {
            atoms: vec![atom(Predicate::WaterOn, 3)],
            ..goal
        };
        assert!(fills(&mut dry).is_empty());
        assert_eq!(dry.atoms.len(), 1);
    }
}
