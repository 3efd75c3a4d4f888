//! Property tests on generated small STRIPS tasks (with negative
//! preconditions and action costs), written as PDDL ASTs so that the whole
//! pipeline runs: A* with LM-cut, with h_max and blind find the optimum that
//! an independent uniform-cost search over lifted states finds
//! (`tests/lifted`, sharing no code with the planner's grounder, successor
//! generator or heuristics); relevance pruning changes neither solvability
//! nor optimal cost; every plan of every configuration validates.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use momagraph_pddl::{
    Action, Atom, Domain, Effect, Formula, FunctionTerm, InitElem, Metric, Name, NumExpr,
    Optimization, PredicateDecl, Problem, Requirement,
};
use momagraph_planner::ground::ground;
use momagraph_planner::relevance::prune;
use momagraph_planner::search::{Budget, EagerParams, HeuristicKind, SearchResult, eager_search};
use momagraph_planner::{Limits, Outcome, find_search, plan, validate_plan};
use proptest::prelude::*;

#[path = "../../tests/lifted/mod.rs"]
mod lifted;

#[derive(Debug, Clone)]
struct GenOp {
    pre: Vec<usize>,
    neg: Vec<usize>,
    add: Vec<usize>,
    del: Vec<usize>,
    cost: u8,
}

#[derive(Debug, Clone)]
struct GenTask {
    facts: usize,
    ops: Vec<GenOp>,
    init: Vec<usize>,
    goal: Vec<usize>,
    costs: bool,
}

fn atom(i: usize) -> Atom {
    Atom {
        predicate: Name::new(format!("f{i}")),
        args: Vec::new(),
    }
}

fn to_pddl(t: &GenTask) -> (Domain, Problem) {
    let actions = t
        .ops
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let mut pre: Vec<Formula> = o.pre.iter().map(|&f| Formula::Atom(atom(f))).collect();
            pre.extend(
                o.neg
                    .iter()
                    .map(|&f| Formula::Not(Box::new(Formula::Atom(atom(f))))),
            );
            let mut eff: Vec<Effect> = o.add.iter().map(|&f| Effect::Add(atom(f))).collect();
            eff.extend(o.del.iter().map(|&f| Effect::Del(atom(f))));
            if t.costs {
                eff.push(Effect::Increase(
                    FunctionTerm {
                        function: Name::new("total-cost"),
                        args: Vec::new(),
                    },
                    NumExpr::Number(f64::from(o.cost)),
                ));
            }
            Action {
                name: Name::new(format!("op{i}")),
                params: Vec::new(),
                precondition: Some(Formula::And(pre)),
                effect: Some(Effect::And(eff)),
            }
        })
        .collect();
    let domain = Domain {
        name: Name::new("gen"),
        requirements: vec![Requirement::Strips, Requirement::NegativePreconditions],
        types: Vec::new(),
        constants: Vec::new(),
        predicates: (0..t.facts)
            .map(|i| PredicateDecl {
                name: Name::new(format!("f{i}")),
                params: Vec::new(),
            })
            .collect(),
        functions: if t.costs {
            vec![momagraph_pddl::FunctionDecl {
                name: Name::new("total-cost"),
                params: Vec::new(),
            }]
        } else {
            Vec::new()
        },
        actions,
    };
    let mut init: Vec<InitElem> = t.init.iter().map(|&f| InitElem::Atom(atom(f))).collect();
    if t.costs {
        init.push(InitElem::Numeric(momagraph_pddl::NumericFact {
            function: FunctionTerm {
                function: Name::new("total-cost"),
                args: Vec::new(),
            },
            value: 0.0,
        }));
    }
    let problem = Problem {
        name: Name::new("p"),
        domain: Name::new("gen"),
        requirements: Vec::new(),
        objects: Vec::new(),
        init,
        goal: Formula::And(t.goal.iter().map(|&f| Formula::Atom(atom(f))).collect()),
        metric: t.costs.then(|| Metric {
            optimization: Optimization::Minimize,
            expr: NumExpr::Function(FunctionTerm {
                function: Name::new("total-cost"),
                args: Vec::new(),
            }),
        }),
    };
    (domain, problem)
}

fn subset(n: usize, max: usize) -> impl Strategy<Value = Vec<usize>> {
    proptest::collection::btree_set(0..n, 0..=max).prop_map(|s| s.into_iter().collect())
}

fn gen_task() -> impl Strategy<Value = GenTask> {
    (3usize..7, any::<bool>()).prop_flat_map(|(n, costs)| {
        let op = (
            subset(n, 2),
            subset(n, 1),
            subset(n, 2),
            subset(n, 2),
            1u8..4,
        )
            .prop_map(|(pre, neg, add, del, cost)| GenOp {
                pre,
                neg,
                add,
                del,
                cost,
            });
        (
            proptest::collection::vec(op, 2..9),
            subset(n, 2),
            proptest::collection::btree_set(0..n, 1..=3).prop_map(|s| s.into_iter().collect()),
        )
            .prop_map(move |(ops, init, goal)| GenTask {
                facts: n,
                ops,
                init,
                goal,
                costs,
            })
    })
}

fn optimal_cost(search: &str, d: &Domain, p: &Problem) -> Option<f64> {
    let config = find_search(search).expect("registered");
    match plan(d, p, config, Limits::default()).expect("plans") {
        Outcome::Solved { plan, cost, .. } => {
            let v = validate_plan(d, p, &plan).expect("valid plan");
            // Every cost is checked: without a :metric the cost is the plan's
            // length, for the planner and for the validator alike.
            let expected = if p.metric.is_some() {
                v.cost
            } else {
                plan.steps.len() as f64
            };
            assert!(
                (v.cost - expected).abs() < 1e-9 && (cost - expected).abs() < 1e-9,
                "{search}: validator cost {}, planner cost {cost}, expected {expected}",
                v.cost
            );
            Some(v.cost)
        }
        Outcome::Unsolvable { .. } => None,
        Outcome::LimitReached { .. } => panic!("no limit was set"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn optimal_searches_match_an_independent_lifted_search(t in gen_task()) {
        let (d, p) = to_pddl(&t);
        // The reference: uniform-cost search on the lifted task (at most 2^6 states).
        let blind = lifted::optimal_cost(&d, &p, 1 << 12);
        prop_assert_eq!(optimal_cost("astar-blind", &d, &p), blind);
        prop_assert_eq!(optimal_cost("astar-lmcut", &d, &p), blind);
        prop_assert_eq!(optimal_cost("astar-hmax", &d, &p), blind);
        // Satisficing configurations agree on solvability and never beat the optimum.
        for s in ["lama", "gbfs-ff", "ehc-ff", "wastar-ff", "lazy-ff"] {
            let c = optimal_cost(s, &d, &p);
            prop_assert_eq!(c.is_some(), blind.is_some(), "{}", s);
            if let (Some(c), Some(b)) = (c, blind) {
                prop_assert!(c >= b - 1e-9, "{} found {} below the optimum {}", s, c, b);
            }
        }
    }

    #[test]
    fn relevance_pruning_keeps_solvability_and_optimal_cost(t in gen_task()) {
        let (d, p) = to_pddl(&t);
        let full = ground(&d, &p).expect("grounds").task;
        let (pruned, _, stats) = prune(&full);
        prop_assert!(stats.ops_after <= stats.ops_before);
        let solve = |task: &momagraph_planner::task::Task| {
            let mut h = HeuristicKind::Blind.build(task);
            match eager_search(task, h.as_mut(), EagerParams::ASTAR, &Budget::default()).0 {
                SearchResult::Solved(ops) => {
                    prop_assert_eq!(task.simulate(&ops), Ok(()));
                    Ok(Some(task.cost_of(&ops)))
                }
                SearchResult::Unsolvable => Ok(None),
                SearchResult::Limit(_) => panic!("no limit was set"),
            }
        };
        prop_assert_eq!(solve(&full)?, solve(&pruned)?);
    }
}
