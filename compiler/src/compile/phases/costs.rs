//! Costs: a task has `:action-costs` when the graph has boxes (navigation
//! costs the floor distance) or a hypothesis edge (the schemas of its
//! relation cost more for a less confident edge); this phase decides that
//! and, at the end, gives the numeric init facts.

use std::sync::Arc;

use indexmap::IndexSet;

use super::super::places;
use super::super::rules::HYPOTHESIS_PENALTY;
use super::super::trace::{FactSource, TraceFact};
use super::Cx;
use super::edges::Use;
use super::objects::Objects;
use super::placement::Placement;
use crate::pddl::{FunctionTerm, InitElem, Name, NumericFact, Term};

/// The costs phase's result.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Costs {
    /// Whether the task has `:action-costs`.
    pub on: bool,
    /// The relation predicates with a hypothesis edge: their schemas cost
    /// `(edge-cost ?t ?x)`.
    pub hyp_preds: IndexSet<&'static str>,
    /// Whether `navigate` needs `(adjacent ?from ?to)`: the task drives
    /// over the place graph's links ([`Travel::links`]).
    pub links: bool,
}

/// Decides the cost model: the option, else boxes or hypotheses.
pub(crate) fn costs(cx: &Cx<'_>, uses: &[Use]) -> Costs {
    let graph = cx.graph;
    let mut hyp_preds: IndexSet<&'static str> = IndexSet::new();
    for u in uses {
        if graph.edges[u.edge].hypothesis {
            hyp_preds.insert(u.predicate);
        }
    }
    let on = cx
        .opts
        .action_costs
        .unwrap_or_else(|| !hyp_preds.is_empty() || graph.nodes.iter().any(|n| n.bbox.is_some()));
    Costs {
        on,
        hyp_preds,
        links: false,
    }
}

/// The cost of using edge `u` in a relation with hypotheses: 1 when it is
/// confirmed, `1 + round(HYPOTHESIS_PENALTY (1 - c))` for a hypothesis of
/// confidence `c` (unknown: 0.5), with the explanation.
pub(crate) fn edge_cost(cx: &Cx<'_>, u: &Use) -> (f64, String) {
    let e = &cx.graph.edges[u.edge];
    if e.hypothesis {
        let c = e.confidence.unwrap_or(0.5).clamp(0.0, 1.0);
        let v = 1.0 + (HYPOTHESIS_PENALTY * (1.0 - c)).round();
        (
            v,
            format!(
                "hypothesis edge {} with confidence {}{}: 1 + round({HYPOTHESIS_PENALTY} x (1 - {c})) = {v}",
                e.relation_id,
                c,
                if e.confidence.is_none() {
                    " (unknown: 0.5)"
                } else {
                    ""
                }
            ),
        )
    } else {
        (1.0, format!("confirmed edge {}: cost 1", e.relation_id))
    }
}

/// A task with more places than this drives over the place graph's links
/// (`(adjacent ?from ?to)`, linear in the places); one with at most this
/// many has a `distance` for every pair of its places (the shortest way
/// over the whole task's place graph), so a plan drives straight from one
/// place where it acts to the next.
pub(crate) const CLOSURE_MAX: usize = 128;

/// How the task's places are joined: the place graph of the whole task's
/// places ([`places::PlaceGraph`]) and which of them the task has.
#[derive(Debug, Clone)]
pub(crate) struct Travel {
    /// The place graph over the whole task's places: `start` (0), then the
    /// components that hold an object of the whole task, in node order.
    pub graph: Arc<places::PlaceGraph>,
    /// The whole task's place of each of the task's places, in
    /// [`Placement::place_list`] order.
    pub of_task: Vec<usize>,
    /// Whether navigation runs over the links (`adjacent`) instead of a
    /// `distance` for every pair of the task's places.
    pub links: bool,
    /// Without links: the shortest way between the task's places `a` and
    /// `b` (in `of_task` order) at `a * of_task.len() + b`.
    pub table: Vec<u32>,
}

/// The whole task's place graph and the shortest ways found on it, kept
/// between compilations of graphs with the same whole-task places (the
/// re-planning cache, `compile::cache`). A fresh memo keeps nothing a
/// compilation does not need.
#[derive(Debug, Default)]
pub(crate) struct PlaceMemo {
    /// Whether to keep whole searches for later compilations (else each
    /// search stops at its targets).
    keep: bool,
    /// The place positions and default distance the graph was built for.
    key: Option<(Vec<Option<[f64; 3]>>, u32)>,
    /// The place graph of `key`.
    graph: Option<Arc<places::PlaceGraph>>,
    /// The shortest ways from a place to every place, by source.
    from: rustc_hash::FxHashMap<usize, Vec<u32>>,
}

impl PlaceMemo {
    /// A memo that keeps the place graph and every search between
    /// compilations.
    pub fn kept() -> PlaceMemo {
        PlaceMemo {
            keep: true,
            ..PlaceMemo::default()
        }
    }

    /// The place graph over `pos`: the kept one when `pos` and
    /// `default_dm` are the same as before.
    fn graph(&mut self, pos: Vec<Option<[f64; 3]>>, default_dm: u32) -> Arc<places::PlaceGraph> {
        if let (Some((p, d)), Some(g)) = (&self.key, &self.graph) {
            if *p == pos && *d == default_dm {
                return Arc::clone(g);
            }
        }
        let g = Arc::new(places::PlaceGraph::new(&pos, default_dm));
        self.from.clear();
        if self.keep {
            self.key = Some((pos, default_dm));
            self.graph = Some(Arc::clone(&g));
        }
        g
    }

    /// The shortest way between every two of the places `of_task` over
    /// `graph`, as a table (`a * k + b`). Ways are symmetric (every link
    /// goes both ways at one cost), so a pair is read from a kept search
    /// from either end; a kept memo searches the whole graph from a new
    /// source once and keeps it.
    fn table(&mut self, graph: &places::PlaceGraph, of_task: &[usize]) -> Vec<u32> {
        let k = of_task.len();
        let mut table = vec![0u32; k * k];
        for a in 0..k {
            let (s, rest) = (of_task[a], &of_task[a + 1..]);
            let fresh;
            let dist: Option<&Vec<u32>> = if self.from.contains_key(&s) {
                self.from.get(&s)
            } else if rest.iter().all(|t| self.from.contains_key(t)) {
                None
            } else if self.keep {
                let all: Vec<usize> = (0..graph.place_count()).collect();
                self.from.insert(s, graph.distances_to(s, &all));
                self.from.get(&s)
            } else {
                fresh = graph.distances_to(s, rest);
                Some(&fresh)
            };
            for b in a + 1..k {
                let t = of_task[b];
                let d = match dist {
                    Some(v) => v[t],
                    None => self.from.get(&t).map_or(u32::MAX, |v| v[s]),
                };
                table[a * k + b] = d;
                table[b * k + a] = d;
            }
        }
        table
    }
}

/// The place graph of the whole task: its places are `start` and the
/// components of the nodes in `whole` (the whole task's objects, with what
/// the options keep and where the robot stands); the task's places are
/// those of `placement`. Links (`Travel::links`) when the task has more
/// than [`CLOSURE_MAX`] places; the task is then the whole task, since a
/// focused one with that many places is compiled whole (`rules::build_in`).
pub(crate) fn travel(
    cx: &Cx<'_>,
    placement: &Placement,
    whole: &[bool],
    memo: &mut PlaceMemo,
) -> Travel {
    let part = &placement.part;
    // The whole task's place of each component (`usize::MAX`: none).
    let mut index = vec![usize::MAX; part.position.len()];
    let mut pos = vec![Some([0.0; 3])];
    for (i, &w) in whole.iter().enumerate() {
        let c = part.component[i];
        if w && index[c] == usize::MAX {
            index[c] = pos.len();
            pos.push(part.position[c]);
        }
    }
    let mut of_task = vec![0];
    for c in placement.place_of_comp.keys() {
        let next = pos.len();
        if index[*c] == usize::MAX {
            index[*c] = next;
        }
        let k = index[*c];
        if k == next {
            // A place the whole task lacks (never: every object of the task
            // is one of the whole task's), kept reachable all the same.
            pos.push(part.position[*c]);
        }
        of_task.push(k);
    }
    let graph = memo.graph(pos, cx.opts.default_distance_dm);
    let links = of_task.len() > CLOSURE_MAX;
    let table = if links {
        Vec::new()
    } else {
        memo.table(&graph, &of_task)
    };
    Travel {
        graph,
        of_task,
        links,
        table,
    }
}

/// The numeric init facts of a task with costs, with their trace entries:
/// `(= (total-cost) 0)`, the edge costs, and the travel costs
/// ([`travel_facts`]).
pub(crate) fn numeric_init(
    cx: &Cx<'_>,
    costs: &Costs,
    uses: &[Use],
    objs: &Objects,
    placement: &Placement,
    travel: &Travel,
) -> (Vec<InitElem>, Vec<TraceFact>) {
    let mut elems = Vec::new();
    let mut trace = Vec::new();
    if !costs.on {
        return (elems, trace);
    }
    let graph = cx.graph;
    elems.push(InitElem::Numeric(NumericFact {
        function: FunctionTerm {
            function: Name::new("total-cost"),
            args: vec![],
        },
        value: 0.0,
    }));
    trace.push(TraceFact {
        fact: "(= (total-cost) 0)".into(),
        source: FactSource::Geometry,
        nodes: vec![],
        edges: vec![],
        detail: "the plan cost starts at 0".into(),
    });
    for u in uses
        .iter()
        .filter(|u| costs.hyp_preds.contains(&u.predicate))
    {
        let (value, detail) = edge_cost(cx, u);
        let f = FunctionTerm {
            function: Name::new("edge-cost"),
            args: vec![
                Term::Const(Name::new(objs.pn(u.trigger))),
                Term::Const(Name::new(objs.pn(u.target))),
            ],
        };
        trace.push(TraceFact {
            fact: format!("(= {f} {value})"),
            source: FactSource::Edge,
            nodes: vec![cx.id(u.trigger), cx.id(u.target)],
            edges: vec![graph.edges[u.edge].relation_id.clone()],
            detail,
        });
        elems.push(InitElem::Numeric(NumericFact { function: f, value }));
    }
    travel_facts(cx, placement, travel, &mut elems, &mut trace);
    (elems, trace)
}

/// The travel facts: with links, `(adjacent p q)` and its `distance` for
/// each link of the place graph; else the `distance` of every ordered pair
/// of the task's places, the shortest way over the whole task's place
/// graph.
fn travel_facts(
    cx: &Cx<'_>,
    placement: &Placement,
    travel: &Travel,
    elems: &mut Vec<InitElem>,
    trace: &mut Vec<TraceFact>,
) {
    let default_dm = cx.opts.default_distance_dm;
    let place_list = placement.place_list();
    let mut push = |p: &str, q: &str, d: u32, detail: String, link: bool| {
        let args = vec![
            Term::Const(Name::new(p.to_string())),
            Term::Const(Name::new(q.to_string())),
        ];
        if link {
            let a = crate::pddl::Atom {
                predicate: Name::new("adjacent"),
                args: args.clone(),
            };
            trace.push(TraceFact {
                fact: a.to_string(),
                source: FactSource::Geometry,
                nodes: vec![],
                edges: vec![],
                detail: detail.clone(),
            });
            elems.push(InitElem::Atom(a));
        }
        let f = FunctionTerm {
            function: Name::new("distance"),
            args,
        };
        trace.push(TraceFact {
            fact: format!("(= {f} {d})"),
            source: FactSource::Geometry,
            nodes: vec![],
            edges: vec![],
            detail,
        });
        elems.push(InitElem::Numeric(NumericFact {
            function: f,
            value: f64::from(d),
        }));
    };
    let direct = |pp: Option<[f64; 3]>, qp: Option<[f64; 3]>, d: u32| -> String {
        match (pp, qp) {
            (Some(_), Some(_)) if d == places::distance_dm(pp, qp, default_dm) => {
                "floor distance between place centres, decimetres".to_string()
            }
            (Some(_), Some(_)) if d == default_dm.saturating_mul(2) => {
                format!("through a place of unknown position: 2 x {default_dm} dm")
            }
            (Some(_), Some(_)) => format!(
                "shortest way over the place graph (places within {} m linked), decimetres",
                places::LINK_M
            ),
            _ => format!("no boxes: default distance {default_dm} dm"),
        }
    };
    if travel.links {
        // The task is the whole task: its places are the graph's.
        let mut name_of = vec![None; travel.graph.place_count()];
        for (k, (name, at)) in travel.of_task.iter().zip(&place_list) {
            name_of[*k] = Some((name.as_str(), *at));
        }
        for (u, nu) in name_of.iter().enumerate() {
            let Some((p, pp)) = *nu else { continue };
            for &(v, d) in travel.graph.links(u) {
                let Some((q, qp)) = name_of[v] else { continue };
                let detail = format!("place graph link: {}", direct(pp, qp, d));
                push(p, q, d, detail, true);
            }
        }
        return;
    }
    // The shortest ways between the task's places ([`PlaceMemo::table`]).
    let k = place_list.len();
    let table = &travel.table;
    for (a, (p, pp)) in place_list.iter().enumerate() {
        for (b, (q, qp)) in place_list.iter().enumerate() {
            if a != b {
                let d = table[a * k + b];
                push(p, q, d, direct(*pp, *qp, d), false);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::edges;
    use super::super::testing::{self, LAMP};
    use super::*;

    const KNOBS: &str = r#"{"task_instruction": "Light the burner.",
      "nodes": [{"id": "burner", "label": "burner"}, {"id": "knob1", "label": "knob"},
                {"id": "knob2", "label": "knob"}, {"id": "knob3", "label": "knob"}],
      "edges": [{"relation_id": "e1", "functional_relationship": "adjust", "hypothesis": true, "confidence": 0.7,
                 "object1": {"id": "knob1", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
                 "spatial_relations": ["close"], "is_touching": false},
                {"relation_id": "e2", "functional_relationship": "adjust", "hypothesis": true,
                 "object1": {"id": "knob2", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
                 "spatial_relations": ["close"], "is_touching": false},
                {"relation_id": "e3", "functional_relationship": "adjust",
                 "object1": {"id": "knob3", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
                 "spatial_relations": ["close"], "is_touching": false}]}"#;

    #[test]
    fn hypotheses_switch_costs_on_and_cost_by_confidence() {
        let g = testing::graph(KNOBS);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let c = costs(&cx, &e.uses);
        assert!(c.on);
        assert_eq!(c.hyp_preds.iter().copied().collect::<Vec<_>>(), ["adjusts"]);
        let values: Vec<f64> = e.uses.iter().map(|u| edge_cost(&cx, u).0).collect();
        assert_eq!(values, [4.0, 6.0, 1.0]);
        assert!(edge_cost(&cx, &e.uses[1]).1.contains("(unknown: 0.5)"));

        let g = testing::graph(LAMP);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let c = costs(&cx, &edges::classify(&cx).uses);
        assert_eq!(c, Costs::default());
    }
}
