//! Pairings a device's start needs: the `pair_with` edges that end at a
//! device the goal switches on (or at one of its parts) belong to the task,
//! so the cup and the water go in before the coffee machine starts. Per
//! device, the static `(needs-paired D A B)`; the start schema asks for
//! `(paired A B)` of every need of its device.

use momagraph_graph::TaskGraph;

use super::super::goal::GoalPlan;
use super::edges::{Edges, Group};

/// A device and the pairings its start needs: (portable A, target B, edge
/// index) each.
pub(crate) type DeviceNeeds = (usize, Vec<(usize, usize, usize)>);

/// The devices one start schema switches on that need pairings.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct StartNeeds {
    /// The start schema: `press-start`, `switch-on` or `remote-on`.
    pub schema: &'static str,
    /// Its devices that need pairings, in node order.
    pub devices: Vec<DeviceNeeds>,
}

/// The start schemas whose devices need pairings, when the goal switches
/// one of those devices on.
pub(crate) fn start_needs(graph: &TaskGraph, edges: &Edges, goal: &GoalPlan) -> Vec<StartNeeds> {
    let needs_of = |d: usize| -> Vec<(usize, usize, usize)> {
        edges
            .of(Group::Pair)
            .filter(|u| {
                u.target == d
                    || graph.nodes[u.target].part_of.as_deref() == Some(graph.nodes[d].id.as_str())
            })
            .map(|u| (u.trigger, u.target, u.edge))
            .collect()
    };
    let in_goal = |d: usize| {
        goal.atoms
            .iter()
            .any(|a| a.predicate == "on" && a.args.contains(&d))
    };
    let mut out = Vec::new();
    for (g, schema) in [
        (Group::Start, "press-start"),
        (Group::Switch, "switch-on"),
        (Group::Remote, "remote-on"),
    ] {
        let mut devices: Vec<usize> = edges.of(g).map(|u| u.target).collect();
        devices.sort_unstable();
        devices.dedup();
        let per: Vec<DeviceNeeds> = devices
            .iter()
            .map(|&d| (d, needs_of(d)))
            .filter(|(_, n)| !n.is_empty())
            .collect();
        if per.iter().any(|(d, _)| in_goal(*d)) {
            out.push(StartNeeds {
                schema,
                devices: per,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::super::goal::GoalAtom;
    use super::super::super::trace::GoalSource;
    use super::super::testing;
    use super::super::{Cx, edges};
    use super::*;

    const COFFEE: &str = r#"{"task_instruction": "Start the coffee machine.",
      "nodes": [{"id": "coffee_machine", "label": "coffee machine"},
                {"id": "brew_button", "label": "button", "kind": "part", "part_of": "coffee_machine"},
                {"id": "tank", "label": "water tank", "kind": "part", "part_of": "coffee_machine"},
                {"id": "cup", "label": "cup"}, {"id": "pitcher", "label": "pitcher"},
                {"id": "toaster", "label": "toaster"},
                {"id": "toast_button", "label": "button", "kind": "part", "part_of": "toaster"}],
      "edges": [{"relation_id": "e1", "functional_relationship": "activate",
                 "object1": {"id": "brew_button", "label": "button"}, "object2": {"id": "coffee_machine", "label": "coffee machine"},
                 "spatial_relations": ["touching"], "is_touching": true},
                {"relation_id": "e2", "functional_relationship": "pair_with",
                 "object1": {"id": "cup", "label": "cup"}, "object2": {"id": "coffee_machine", "label": "coffee machine"},
                 "spatial_relations": ["far"], "is_touching": false},
                {"relation_id": "e3", "functional_relationship": "pair_with",
                 "object1": {"id": "pitcher", "label": "pitcher"}, "object2": {"id": "tank", "label": "water tank"},
                 "spatial_relations": ["far"], "is_touching": false},
                {"relation_id": "e4", "functional_relationship": "activate",
                 "object1": {"id": "toast_button", "label": "button"}, "object2": {"id": "toaster", "label": "toaster"},
                 "spatial_relations": ["touching"], "is_touching": true}]}"#;

    fn goal_on(n: usize) -> GoalPlan {
        testing::goal_of(
            vec![GoalAtom {
                predicate: super::super::super::goal::Predicate::On,
                args: vec![n],
                level: None,
            }],
            GoalSource::Explicit,
        )
    }

    #[test]
    fn a_started_device_needs_the_pairings_of_itself_and_its_parts() {
        let g = testing::graph(COFFEE);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let i = |id: &str| cx.index[id];
        let needs = start_needs(&g, &e, &goal_on(i("coffee_machine")));
        assert_eq!(
            needs,
            [StartNeeds {
                schema: "press-start",
                devices: vec![(
                    i("coffee_machine"),
                    vec![
                        (i("cup"), i("coffee_machine"), 1),
                        (i("pitcher"), i("tank"), 2)
                    ]
                )],
            }]
        );
        // Toasting needs no pairing, so no start schema changes.
        assert!(start_needs(&g, &e, &goal_on(i("toaster"))).is_empty());
    }
}
