//! Places: the robot stands at places, one per connected component of the
//! close / touching / part-of / box links among the objects, named after the
//! component's first whole object (`near-fridge`); setting levels get their
//! PDDL names from the same table.

use std::sync::Arc;

use indexmap::IndexMap;
use momagraph_graph::NodeKind;

use super::super::names::{self, NameTable};
use super::super::places::Partition;
use super::Cx;
use super::levels::Levels;
use super::objects::Objects;

/// The places phase's result.
#[derive(Debug, Clone)]
pub(crate) struct Placement {
    /// The place partition of all nodes (shared with the re-planning
    /// cache, `compile::cache`).
    pub part: Arc<Partition>,
    /// Component → place name, for the components that hold an object, in
    /// order of their first object.
    pub place_of_comp: IndexMap<usize, String>,
    /// Level key → PDDL object name.
    pub level_names: IndexMap<String, String>,
    /// Remarks (`far` edges inside one place).
    pub notes: Vec<String>,
}

impl Placement {
    /// The place of node `i`, when its component holds an object.
    pub fn place_of(&self, i: usize) -> Option<String> {
        self.place_of_comp.get(&self.part.component[i]).cloned()
    }

    /// Every place with its centre: `start` (the origin) first, then the
    /// places in order.
    pub fn place_list(&self) -> Vec<(String, Option<[f64; 3]>)> {
        let mut v = vec![("start".to_string(), Some([0.0; 3]))];
        v.extend(
            self.place_of_comp
                .iter()
                .map(|(c, name)| (name.clone(), self.part.position[*c])),
        );
        v
    }
}

/// Partitions the nodes into places and names the places and levels.
#[cfg(test)]
pub(crate) fn place(cx: &Cx<'_>, objs: &Objects, levels: &Levels) -> Placement {
    place_with(
        cx,
        objs,
        levels,
        Arc::new(super::super::places::partition(cx.graph, cx.index)),
    )
}

/// Names the places of partition `part` that hold an object, and the levels.
pub(crate) fn place_with(
    cx: &Cx<'_>,
    objs: &Objects,
    levels: &Levels,
    part: Arc<Partition>,
) -> Placement {
    let graph = cx.graph;
    let mut place_names = NameTable::new();
    for (_, pddl) in objs.names.iter() {
        place_names.reserve(pddl);
    }
    // Components in order of their first object node; named after their
    // first whole object.
    let mut comp_members: IndexMap<usize, Vec<usize>> = IndexMap::new();
    for i in objs.nodes() {
        comp_members.entry(part.component[i]).or_default().push(i);
    }
    let mut place_of_comp = IndexMap::new();
    for (c, members) in &comp_members {
        let rep = members
            .iter()
            .find(|&&m| graph.nodes[m].kind == NodeKind::Object && graph.nodes[m].part_of.is_none())
            .unwrap_or(&members[0]);
        let name = place_names.intern(&format!("place:{c}"), &format!("near-{}", objs.pn(*rep)));
        place_of_comp.insert(*c, name);
    }
    let mut level_names: IndexMap<String, String> = IndexMap::new();
    for l in levels.of.values().flatten() {
        if !level_names.contains_key(l) {
            let stem = names::sanitize(l);
            let stem = if l.starts_with(|c: char| c.is_ascii_alphabetic()) {
                stem
            } else {
                format!("level-{}", stem.trim_start_matches('n'))
            };
            let n = place_names.intern(&format!("level:{l}"), &stem);
            level_names.insert(l.clone(), n);
        }
    }
    let notes = part
        .far_conflicts
        .iter()
        .map(|id| {
            format!(
                "far edge {id} joins nodes that share a place through close/touching links or boxes"
            )
        })
        .collect();
    Placement {
        part,
        place_of_comp,
        level_names,
        notes,
    }
}

#[cfg(test)]
mod tests {

    use super::super::super::trace::GoalSource;
    use super::super::testing::{self, LAMP, TV};
    use super::super::{edges, objects};
    use super::*;

    fn run(json: &str, levels: &Levels) -> (Vec<String>, Placement, Objects) {
        let g = testing::graph(json);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let goal = testing::goal_of(Vec::new(), GoalSource::Derived);
        let o = objects::select(&g, &e.uses, &goal);
        let p = place(&cx, &o, levels);
        let at = (0..g.nodes.len())
            .map(|i| p.place_of(i).unwrap_or_default())
            .collect();
        (at, p, o)
    }

    #[test]
    fn a_part_shares_its_wholes_place_and_far_nodes_stand_apart() {
        let (at, p, _) = run(LAMP, &Levels::default());
        assert_eq!(at, ["near-lamp", "near-lamp"]);
        assert_eq!(p.place_list().len(), 2);
        let (at, p, _) = run(TV, &Levels::default());
        // The sofa is no object, so it has no place.
        assert_eq!(at, ["near-tv", "near-remote", ""]);
        let names: Vec<String> = p.place_list().into_iter().map(|(n, _)| n).collect();
        assert_eq!(names, ["start", "near-tv", "near-remote"]);
        assert!(p.notes.is_empty());
    }

    #[test]
    fn levels_get_pddl_safe_names() {
        let mut levels = Levels::default();
        levels
            .of
            .insert(0, vec!["22c".into(), "low".into(), "lamp".into()]);
        let (_, p, _) = run(LAMP, &levels);
        let names: Vec<(&str, &str)> = p
            .level_names
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        // `lamp` is taken by the object, so the level is `lamp-2`.
        assert_eq!(
            names,
            [("22c", "level-22c"), ("low", "low"), ("lamp", "lamp-2")]
        );
    }
}
