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
        axioms: Vec::new(),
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

/// A generated typed task with parameters, quantified and negative
/// preconditions, conditional effects and universally quantified effects,
/// written as PDDL text: items and rooms, predicates `(u ?i - item)`,
/// `(v ?r - room)`, `(r ?i - item ?r - room)` and `(z)`.
#[derive(Debug, Clone)]
struct TypedTask {
    items: usize,
    rooms: usize,
    /// Per action: parameter types (true = item), precondition literals,
    /// effect literals, and optional quantified parts.
    actions: Vec<TypedAction>,
    /// Init atoms, indices into [`TypedTask::ground_atoms`].
    init: Vec<usize>,
    /// Goal literals: (atom index, positive).
    goal: Vec<(usize, bool)>,
    /// The goal is made of init atoms (it already holds).
    goal_holds: bool,
}

#[derive(Debug, Clone)]
struct TypedAction {
    params: Vec<bool>,
    pre: Vec<(u8, bool)>,
    eff: Vec<(u8, bool)>,
    /// `(exists (?w - room) (v ?w))` (1) or `(forall (?w - item) (u ?w))` (2) in the precondition.
    quantified_pre: u8,
    /// `(forall (?w - item) (when (u ?w) (r ?w P)))` with P the first room parameter.
    conditional: bool,
}

impl TypedTask {
    fn ground_atoms(&self) -> Vec<String> {
        let mut v = Vec::new();
        for i in 0..self.items {
            v.push(format!("(u i{i})"));
        }
        for r in 0..self.rooms {
            v.push(format!("(v r{r})"));
        }
        for i in 0..self.items {
            for r in 0..self.rooms {
                v.push(format!("(r i{i} r{r})"));
            }
        }
        v.push("(z)".to_string());
        v
    }

    /// The literals over an action's parameters that `code` can name.
    fn literal(params: &[bool], code: u8) -> String {
        let item = params.iter().position(|&p| p).map(|i| format!("?p{i}"));
        let room = params.iter().position(|&p| !p).map(|i| format!("?p{i}"));
        match (code % 4, item, room) {
            (0, Some(i), _) => format!("(u {i})"),
            (1, _, Some(r)) => format!("(v {r})"),
            (2, Some(i), Some(r)) => format!("(r {i} {r})"),
            _ => "(z)".to_string(),
        }
    }

    fn to_text(&self) -> (String, String) {
        let mut d = String::from(
            "(define (domain typed)\n (:requirements :adl)\n (:types item room - object)\n \
             (:predicates (u ?i - item) (v ?r - room) (r ?i - item ?r - room) (z))\n",
        );
        for (k, a) in self.actions.iter().enumerate() {
            let params: Vec<String> = a
                .params
                .iter()
                .enumerate()
                .map(|(i, &item)| format!("?p{i} - {}", if item { "item" } else { "room" }))
                .collect();
            let lit = |&(c, pos): &(u8, bool)| {
                let l = Self::literal(&a.params, c);
                if pos { l } else { format!("(not {l})") }
            };
            let mut pre: Vec<String> = a.pre.iter().map(lit).collect();
            match a.quantified_pre {
                1 => pre.push("(exists (?w - room) (v ?w))".into()),
                2 => pre.push("(forall (?w - item) (u ?w))".into()),
                _ => {}
            }
            let mut eff: Vec<String> = a.eff.iter().map(lit).collect();
            if a.conditional
                && let Some(r) = a.params.iter().position(|&p| !p)
            {
                eff.push(format!("(forall (?w - item) (when (u ?w) (r ?w ?p{r})))"));
            }
            if eff.is_empty() {
                eff.push("(z)".into());
            }
            d.push_str(&format!(
                " (:action a{k} :parameters ({}) :precondition (and {}) :effect (and {}))\n",
                params.join(" "),
                pre.join(" "),
                eff.join(" ")
            ));
        }
        d.push(')');
        let atoms = self.ground_atoms();
        let objects: Vec<String> = (0..self.items)
            .map(|i| format!("i{i} - item"))
            .chain((0..self.rooms).map(|r| format!("r{r} - room")))
            .collect();
        let init: Vec<&str> = self
            .init
            .iter()
            .map(|&i| atoms[i % atoms.len()].as_str())
            .collect();
        let goal: Vec<String> = if self.goal_holds {
            init.iter().take(2).map(|s| s.to_string()).collect()
        } else {
            self.goal
                .iter()
                .map(|&(i, pos)| {
                    let a = &atoms[i % atoms.len()];
                    if pos { a.clone() } else { format!("(not {a})") }
                })
                .collect()
        };
        let p = format!(
            "(define (problem t) (:domain typed)\n (:objects {})\n (:init {})\n (:goal (and {})))",
            objects.join(" "),
            init.join(" "),
            goal.join(" ")
        );
        (d, p)
    }
}

fn gen_typed_task() -> impl Strategy<Value = TypedTask> {
    let lits = || proptest::collection::vec((0u8..4, any::<bool>()), 0..3);
    let action = (
        proptest::collection::vec(any::<bool>(), 1..3),
        lits(),
        proptest::collection::vec((0u8..4, proptest::bool::weighted(0.75)), 1..4),
        0u8..4,
        any::<bool>(),
    )
        .prop_map(|(params, pre, eff, q, conditional)| TypedAction {
            params,
            pre,
            eff,
            quantified_pre: q,
            conditional,
        });
    (
        1usize..3,
        1usize..3,
        proptest::collection::vec(action, 3..7),
        proptest::collection::vec(0usize..16, 0..4),
        proptest::collection::vec((0usize..16, proptest::bool::weighted(0.85)), 1..4),
        proptest::bool::weighted(0.15),
    )
        .prop_map(
            |(items, rooms, actions, init, goal, goal_holds)| TypedTask {
                items,
                rooms,
                actions,
                init,
                goal,
                goal_holds,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 150, ..ProptestConfig::default() })]

    /// Typed, parameterized ADL tasks (quantifiers, conditional effects,
    /// goals that already hold): every optimal configuration finds the
    /// lifted search's optimum, satisficing ones agree on solvability.
    #[test]
    fn typed_adl_tasks_match_the_independent_lifted_search(t in gen_typed_task()) {
        let (dt, pt) = t.to_text();
        let d = momagraph_pddl::parse_domain(&dt).expect("generated domain parses");
        let p = momagraph_pddl::parse_problem(&pt).expect("generated problem parses");
        let best = lifted::optimal_cost(&d, &p, 1 << 14);
        if t.goal_holds {
            prop_assert_eq!(best, Some(0.0), "the goal holds initially:\n{}\n{}", dt, pt);
        }
        for s in ["astar-blind", "astar-lmcut", "astar-hmax"] {
            prop_assert_eq!(optimal_cost(s, &d, &p), best, "{}:\n{}\n{}", s, dt, pt);
        }
        for s in ["lama", "gbfs-ff", "lazy-ff"] {
            let c = optimal_cost(s, &d, &p);
            prop_assert_eq!(c.is_some(), best.is_some(), "{}:\n{}\n{}", s, dt, pt);
            if let (Some(c), Some(b)) = (c, best) {
                prop_assert!(c >= b - 1e-9, "{} found {} below the optimum {}", s, c, b);
            }
        }
    }
}
