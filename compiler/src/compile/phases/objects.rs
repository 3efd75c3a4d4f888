//! Objects: the nodes that take part in a used edge or the goal become
//! PDDL objects with names from the bijective name table; the others are
//! listed with the reason.

use momagraph_graph::TaskGraph;

use super::super::goal::GoalPlan;
use super::super::names::NameTable;
use super::super::trace::OmittedNode;
use super::edges::Use;

/// The objects phase's result.
#[derive(Debug, Clone)]
pub(crate) struct Objects {
    /// Whether each node is an object.
    pub is_object: Vec<bool>,
    /// Node id → PDDL name, for the objects.
    pub names: NameTable,
    /// The nodes that are no objects, with the reason, in node order.
    pub omitted: Vec<OmittedNode>,
    /// The PDDL name of each node (`None` for a node that is no object:
    /// a whole house has many, and a re-plan names only the objects).
    pub pnames: Vec<Option<String>>,
}

impl Objects {
    /// The PDDL name of node `i` (`?` for a node that is no object).
    pub fn pn(&self, i: usize) -> String {
        self.pnames[i].clone().unwrap_or_else(|| "?".to_string())
    }

    /// The object nodes' indices, in node order.
    pub fn nodes(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.is_object.len()).filter(|&i| self.is_object[i])
    }
}

/// Picks and names the objects.
#[cfg(test)]
pub(crate) fn select(graph: &TaskGraph, uses: &[Use], goal: &GoalPlan) -> Objects {
    select_with(graph, uses, goal, &[])
}

/// Whether each node is an object: an end of a use, a goal node or one of
/// `extra` ([`select_with`] without the names).
pub(crate) fn chosen(
    graph: &TaskGraph,
    uses: &[Use],
    goal: &GoalPlan,
    extra: &[usize],
) -> Vec<bool> {
    let mut is_object = vec![false; graph.nodes.len()];
    for &i in extra {
        is_object[i] = true;
    }
    for u in uses {
        // The touched part is named in the trace, not an object.
        is_object[u.trigger] = true;
        is_object[u.target] = true;
    }
    for a in &goal.atoms {
        for &i in &a.args {
            is_object[i] = true;
        }
    }
    is_object
}

/// Picks and names the objects, `extra` among them (what the robot holds,
/// where it stands).
pub(crate) fn select_with(
    graph: &TaskGraph,
    uses: &[Use],
    goal: &GoalPlan,
    extra: &[usize],
) -> Objects {
    let n = graph.nodes.len();
    let is_object = chosen(graph, uses, goal, extra);
    let mut names = NameTable::new();
    for (i, node) in graph.nodes.iter().enumerate() {
        if is_object[i] {
            names.intern(&node.id, &node.id);
        }
    }
    let mut touched = vec![false; n];
    for t in uses.iter().filter_map(|u| u.touched) {
        touched[t] = true;
    }
    let omitted = graph
        .nodes
        .iter()
        .enumerate()
        .filter(|(i, _)| !is_object[*i])
        .map(|(i, node)| OmittedNode {
            node: node.id.clone(),
            reason: if touched[i] {
                "a part of a held object: pressed through its whole".into()
            } else {
                "takes part in no functional edge and no goal".into()
            },
        })
        .collect();
    // Only objects have names in the table.
    let pnames = graph
        .nodes
        .iter()
        .enumerate()
        .map(|(i, node)| {
            is_object[i]
                .then(|| names.pddl(&node.id).map(str::to_string))
                .flatten()
        })
        .collect();
    Objects {
        is_object,
        names,
        omitted,
        pnames,
    }
}

#[cfg(test)]
mod tests {

    use super::super::super::trace::GoalSource;
    use super::super::testing;
    use super::super::{Cx, edges};
    use super::*;

    #[test]
    fn used_nodes_are_objects_with_pddl_names_and_the_rest_is_explained() {
        let g = testing::graph(
            r#"{"task_instruction": "Turn on the TV.",
              "nodes": [{"id": "TV (1)", "label": "tv"}, {"id": "remote", "label": "remote"},
                        {"id": "power_button", "label": "button", "kind": "part", "part_of": "remote"},
                        {"id": "sofa", "label": "sofa"}],
              "edges": [{"relation_id": "e1", "functional_relationship": "control",
                         "object1": {"id": "power_button", "label": "button"}, "object2": {"id": "TV (1)", "label": "tv"},
                         "spatial_relations": ["far"], "is_touching": false}]}"#,
        );
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let goal = testing::goal_of(Vec::new(), GoalSource::Derived);
        let o = select(&g, &e.uses, &goal);
        assert_eq!(o.is_object, [true, true, false, false]);
        let pnames: Vec<String> = (0..4).map(|i| o.pn(i)).collect();
        assert_eq!(pnames, ["tv-1", "remote", "?", "?"]);
        assert_eq!(o.nodes().collect::<Vec<_>>(), [0, 1]);
        let omitted: Vec<(&str, &str)> = o
            .omitted
            .iter()
            .map(|x| (x.node.as_str(), x.reason.as_str()))
            .collect();
        assert_eq!(
            omitted,
            [
                (
                    "power_button",
                    "a part of a held object: pressed through its whole"
                ),
                ("sofa", "takes part in no functional edge and no goal")
            ]
        );
    }
}
