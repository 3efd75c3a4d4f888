//! Costs: a task has `:action-costs` when the graph has boxes (navigation
//! costs the floor distance) or a hypothesis edge (the schemas of its
//! relation cost more for a less confident edge); this phase decides that
//! and, at the end, gives the numeric init facts.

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
    Costs { on, hyp_preds }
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

/// The numeric init facts of a task with costs, with their trace entries:
/// `(= (total-cost) 0)`, the edge costs, the travel costs between places
/// ([`places::travel_dm`]; `detour`: the whole task has a place of unknown
/// position).
pub(crate) fn numeric_init(
    cx: &Cx<'_>,
    costs: &Costs,
    uses: &[Use],
    objs: &Objects,
    placement: &Placement,
    detour: bool,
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
    let default_dm = cx.opts.default_distance_dm;
    let place_list = placement.place_list();
    for (p, pp) in &place_list {
        for (q, qp) in &place_list {
            if p == q {
                continue;
            }
            let d = places::travel_dm(*pp, *qp, default_dm, detour);
            let f = FunctionTerm {
                function: Name::new("distance"),
                args: vec![
                    Term::Const(Name::new(p.clone())),
                    Term::Const(Name::new(q.clone())),
                ],
            };
            let detail = if pp.is_some() && qp.is_some() {
                if d < places::distance_dm(*pp, *qp, default_dm) {
                    format!("through a place of unknown position: 2 x {default_dm} dm")
                } else {
                    "floor distance between place centres, decimetres".to_string()
                }
            } else {
                format!("no boxes: default distance {default_dm} dm")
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
        }
    }
    (elems, trace)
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
