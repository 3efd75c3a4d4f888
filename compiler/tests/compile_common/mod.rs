//! Helpers shared by the compiler's integration tests: an exact search over
//! the ground task, and an independent replay of a plan on the lifted PDDL.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use momagraph_compiler::compile::Compiled;
use momagraph_compiler::compile::ground::{GroundTask, ground};
use momagraph_compiler::pddl::{Atom, Domain, Effect, Formula, InitElem, NumExpr, Problem, Term};

/// An optimal plan as (action, args) steps plus its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Found {
    pub steps: Vec<(String, Vec<String>)>,
    pub cost: f64,
}

/// Uniform-cost search (Dijkstra; BFS for unit cost) over the ground task.
pub fn optimal_plan(c: &Compiled) -> Option<Found> {
    let g: GroundTask = ground(&c.domain, &c.problem).expect("grounds");
    let goal: Vec<u32> = g
        .goal
        .iter()
        .map(|x| x.expect("goal relaxed-reachable"))
        .collect();
    let start: BTreeSet<u32> = g.init.iter().copied().collect();
    // Costs are integers in our tasks: compare as i64 for a total order.
    let mut dist: BTreeMap<BTreeSet<u32>, i64> = BTreeMap::new();
    let mut parent: BTreeMap<BTreeSet<u32>, (BTreeSet<u32>, usize)> = BTreeMap::new();
    let mut heap = BinaryHeap::new();
    dist.insert(start.clone(), 0);
    heap.push(std::cmp::Reverse((0i64, 0u64, start.clone())));
    let mut tie = 0u64;
    while let Some(std::cmp::Reverse((d, _, s))) = heap.pop() {
        if dist.get(&s).is_some_and(|&x| x < d) {
            continue;
        }
        if goal.iter().all(|f| s.contains(f)) {
            let mut steps = Vec::new();
            let mut cur = s.clone();
            while let Some((prev, a)) = parent.get(&cur) {
                let act = &g.actions[*a];
                steps.push((act.name.clone(), act.args.clone()));
                cur = prev.clone();
            }
            steps.reverse();
            return Some(Found {
                steps,
                cost: d as f64,
            });
        }
        assert!(
            dist.len() < 2_000_000,
            "state space too large for the test search"
        );
        for (ai, a) in g.actions.iter().enumerate() {
            if !a.pre.iter().all(|f| s.contains(f)) {
                continue;
            }
            let mut n = s.clone();
            for f in &a.del {
                n.remove(f);
            }
            for f in &a.add {
                n.insert(*f);
            }
            let nd = d + a.cost.round() as i64;
            if dist.get(&n).is_none_or(|&x| nd < x) {
                dist.insert(n.clone(), nd);
                parent.insert(n.clone(), (s.clone(), ai));
                tie += 1;
                heap.push(std::cmp::Reverse((nd, tie, n)));
            }
        }
    }
    None
}

fn ground_atom(a: &Atom, bind: &BTreeMap<String, String>) -> String {
    let args: Vec<String> = a
        .args
        .iter()
        .map(|t| match t {
            Term::Var(v) => bind
                .get(&v.key())
                .cloned()
                .unwrap_or_else(|| panic!("unbound ?{v}")),
            Term::Const(c) => c.key(),
        })
        .collect();
    format!("({} {})", a.predicate.key(), args.join(" "))
}

fn holds(f: &Formula, s: &BTreeSet<String>, bind: &BTreeMap<String, String>) -> bool {
    let term = |t: &Term| match t {
        Term::Var(v) => bind[&v.key()].clone(),
        Term::Const(c) => c.key(),
    };
    match f {
        Formula::Atom(a) => s.contains(&ground_atom(a, bind)),
        Formula::And(v) => v.iter().all(|x| holds(x, s, bind)),
        Formula::Not(x) => !holds(x, s, bind),
        Formula::Eq(a, b) => term(a) == term(b),
        other => panic!("replay: unsupported formula {other:?}"),
    }
}

fn apply(
    e: &Effect,
    bind: &BTreeMap<String, String>,
    add: &mut Vec<String>,
    del: &mut Vec<String>,
    cost: &mut f64,
    fluents: &BTreeMap<String, f64>,
) {
    match e {
        Effect::And(v) => v
            .iter()
            .for_each(|x| apply(x, bind, add, del, cost, fluents)),
        Effect::Add(a) => add.push(ground_atom(a, bind)),
        Effect::Del(a) => del.push(ground_atom(a, bind)),
        Effect::Increase(_, NumExpr::Number(x)) => *cost += x,
        Effect::Increase(_, NumExpr::Function(ft)) => {
            let args: Vec<String> = ft
                .args
                .iter()
                .map(|t| match t {
                    Term::Var(v) => bind[&v.key()].clone(),
                    Term::Const(c) => c.key(),
                })
                .collect();
            let key = format!("({} {})", ft.function.key(), args.join(" "));
            *cost += fluents
                .get(&key)
                .unwrap_or_else(|| panic!("no value for {key}"));
        }
        other => panic!("replay: unsupported effect {other:?}"),
    }
}

/// Replays `steps` on the lifted domain from the initial state, checking
/// types, preconditions and finally the goal; returns the plan's cost.
/// Independent of the grounder: it substitutes into the schemas directly.
pub fn replay(
    domain: &Domain,
    problem: &Problem,
    steps: &[(String, Vec<String>)],
) -> Result<f64, String> {
    let mut state: BTreeSet<String> = BTreeSet::new();
    let mut fluents: BTreeMap<String, f64> = BTreeMap::new();
    for el in &problem.init {
        match el {
            InitElem::Atom(a) => {
                state.insert(ground_atom(a, &BTreeMap::new()));
            }
            InitElem::Numeric(n) => {
                let args: Vec<String> = n.function.args.iter().map(|t| t.name().key()).collect();
                let key = if args.is_empty() {
                    format!("({} )", n.function.function.key())
                } else {
                    format!("({} {})", n.function.function.key(), args.join(" "))
                };
                fluents.insert(key, n.value);
            }
        }
    }
    let types: BTreeMap<String, String> = domain
        .types
        .iter()
        .map(|t| {
            let sup = match &t.ty {
                momagraph_compiler::pddl::Type::Named(n) => n.key(),
                other => panic!("unexpected type {other:?}"),
            };
            (t.name.key(), sup)
        })
        .collect();
    let is_a = |obj_ty: &str, want: &str| {
        let mut t = obj_ty.to_string();
        loop {
            if t == want {
                return true;
            }
            match types.get(&t) {
                Some(s) if *s != t => t = s.clone(),
                _ => return want == "object",
            }
        }
    };
    let obj_types: BTreeMap<String, String> = domain
        .constants
        .iter()
        .chain(&problem.objects)
        .map(|o| match &o.ty {
            momagraph_compiler::pddl::Type::Named(n) => (o.name.key(), n.key()),
            other => panic!("unexpected type {other:?}"),
        })
        .collect();
    let mut cost = 0.0;
    for (i, (name, args)) in steps.iter().enumerate() {
        let a = domain
            .actions
            .iter()
            .find(|a| a.name.is(name))
            .ok_or_else(|| format!("step {i}: unknown action {name}"))?;
        if a.params.len() != args.len() {
            return Err(format!("step {i}: arity"));
        }
        let mut bind = BTreeMap::new();
        for (p, v) in a.params.iter().zip(args) {
            let v = v.to_ascii_lowercase();
            let ty = obj_types
                .get(&v)
                .ok_or_else(|| format!("step {i}: unknown object {v}"))?;
            let want = match &p.ty {
                momagraph_compiler::pddl::Type::Named(n) => n.key(),
                other => panic!("unexpected type {other:?}"),
            };
            if !is_a(ty, &want) {
                return Err(format!("step {i}: {v} is a {ty}, not a {want}"));
            }
            bind.insert(p.name.key(), v);
        }
        if let Some(pre) = &a.precondition {
            if !holds(pre, &state, &bind) {
                return Err(format!(
                    "step {i}: precondition of ({name} {}) does not hold",
                    args.join(" ")
                ));
            }
        }
        let (mut add, mut del) = (Vec::new(), Vec::new());
        if let Some(e) = &a.effect {
            apply(e, &bind, &mut add, &mut del, &mut cost, &fluents);
        }
        for d in del {
            state.remove(&d);
        }
        for x in add {
            state.insert(x);
        }
    }
    if !holds(&problem.goal, &state, &BTreeMap::new()) {
        return Err("the goal does not hold after the plan".into());
    }
    Ok(if problem.metric.is_some() {
        cost
    } else {
        steps.len() as f64
    })
}

/// Steps as `(name a b)` lines, for readable assertions.
pub fn show(steps: &[(String, Vec<String>)]) -> Vec<String> {
    steps
        .iter()
        .map(|(n, a)| format!("({n} {})", a.join(" ")))
        .collect()
}
