//! An independent reading of lifted PDDL for tests: replaying a plan, and
//! an optimal search over lifted states, both by substituting objects into
//! the action schemas directly. It shares no code with the compiler's or
//! the planner's grounders, successor generator or heuristics, so tests can
//! use it as an oracle for them. Derived predicates (`:derived` rules) are
//! recomputed in every state: derived atoms dropped, then per stratum
//! (computed here, not by the pddl crate) every rule applied to every
//! binding of its head until nothing changes. Used by the root package's tests
//! (`tests/compile_common`) and the planner's property tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use momagraph_pddl::{
    Atom, Domain, Effect, Formula, InitElem, NumExpr, Problem, Term, Type, Typed,
};

type Bind = BTreeMap<String, String>;

fn term(t: &Term, bind: &Bind) -> String {
    match t {
        Term::Var(v) => bind
            .get(&v.key())
            .cloned()
            .unwrap_or_else(|| panic!("unbound ?{v}")),
        Term::Const(c) => c.key(),
    }
}

fn ground_atom(a: &Atom, bind: &Bind) -> String {
    let args: Vec<String> = a.args.iter().map(|t| term(t, bind)).collect();
    format!("({} {})", a.predicate.key(), args.join(" "))
}

/// The world the replay evaluates quantifiers over.
struct World {
    /// Object → its type.
    obj_types: BTreeMap<String, String>,
    /// Type → its parent.
    parents: BTreeMap<String, String>,
}

impl World {
    /// The objects (constants too) with their types, and the type hierarchy.
    fn new(domain: &Domain, problem: &Problem) -> World {
        let named = |t: &Type| match t {
            Type::Named(n) => n.key(),
            other => panic!("unexpected type {other:?}"),
        };
        World {
            parents: domain
                .types
                .iter()
                .map(|t| (t.name.key(), named(&t.ty)))
                .collect(),
            obj_types: domain
                .constants
                .iter()
                .chain(&problem.objects)
                .map(|o| (o.name.key(), named(&o.ty)))
                .collect(),
        }
    }

    fn is_a(&self, obj_ty: &str, want: &str) -> bool {
        let mut t = obj_ty.to_string();
        loop {
            if t == want {
                return true;
            }
            match self.parents.get(&t) {
                Some(s) if *s != t => t = s.clone(),
                _ => return want == "object",
            }
        }
    }

    /// Every binding of `vars` over the objects of their types.
    fn bindings(&self, vars: &[Typed], bind: &Bind) -> Vec<Bind> {
        let mut out = vec![bind.clone()];
        for v in vars {
            let want = match &v.ty {
                Type::Named(n) => n.key(),
                other => panic!("unexpected type {other:?}"),
            };
            let objs: Vec<&String> = self
                .obj_types
                .iter()
                .filter(|(_, t)| self.is_a(t, &want))
                .map(|(o, _)| o)
                .collect();
            out = out
                .into_iter()
                .flat_map(|b| {
                    objs.iter().map(move |o| {
                        let mut b = b.clone();
                        b.insert(v.name.key(), (*o).clone());
                        b
                    })
                })
                .collect();
        }
        out
    }

    fn holds(&self, f: &Formula, s: &BTreeSet<String>, bind: &Bind) -> bool {
        match f {
            Formula::Atom(a) => s.contains(&ground_atom(a, bind)),
            Formula::And(v) => v.iter().all(|x| self.holds(x, s, bind)),
            Formula::Or(v) => v.iter().any(|x| self.holds(x, s, bind)),
            Formula::Not(x) => !self.holds(x, s, bind),
            Formula::Imply(a, b) => !self.holds(a, s, bind) || self.holds(b, s, bind),
            Formula::Eq(a, b) => term(a, bind) == term(b, bind),
            Formula::Forall(vars, x) => self
                .bindings(vars, bind)
                .iter()
                .all(|b| self.holds(x, s, b)),
            Formula::Exists(vars, x) => self
                .bindings(vars, bind)
                .iter()
                .any(|b| self.holds(x, s, b)),
        }
    }

    /// Collects the effects of `e` (conditions evaluated in the state
    /// before the action, as PDDL prescribes).
    #[allow(clippy::too_many_arguments)]
    fn apply(
        &self,
        e: &Effect,
        s: &BTreeSet<String>,
        bind: &Bind,
        add: &mut Vec<String>,
        del: &mut Vec<String>,
        cost: &mut f64,
        fluents: &BTreeMap<String, f64>,
    ) {
        match e {
            Effect::And(v) => v
                .iter()
                .for_each(|x| self.apply(x, s, bind, add, del, cost, fluents)),
            Effect::Add(a) => add.push(ground_atom(a, bind)),
            Effect::Del(a) => del.push(ground_atom(a, bind)),
            Effect::Forall(vars, x) => {
                for b in self.bindings(vars, bind) {
                    self.apply(x, s, &b, add, del, cost, fluents);
                }
            }
            Effect::When(c, x) => {
                if self.holds(c, s, bind) {
                    self.apply(x, s, bind, add, del, cost, fluents);
                }
            }
            Effect::Increase(_, NumExpr::Number(x)) => *cost += x,
            Effect::Increase(_, NumExpr::Function(ft)) => {
                let args: Vec<String> = ft.args.iter().map(|t| term(t, bind)).collect();
                let key = format!("({} {})", ft.function.key(), args.join(" "));
                *cost += fluents
                    .get(&key)
                    .unwrap_or_else(|| panic!("no value for {key}"));
            }
        }
    }
}

/// The stratum of each derived predicate: at least that of a derived
/// predicate its rules use, one more than one they use under a negation.
fn strata(domain: &Domain) -> BTreeMap<String, usize> {
    fn uses(f: &Formula, positive: bool, out: &mut Vec<(String, bool)>) {
        match f {
            Formula::Atom(a) => out.push((a.predicate.key(), positive)),
            Formula::Eq(..) => {}
            Formula::Not(x) => uses(x, !positive, out),
            Formula::And(v) | Formula::Or(v) => v.iter().for_each(|x| uses(x, positive, out)),
            Formula::Imply(a, b) => {
                uses(a, !positive, out);
                uses(b, positive, out);
            }
            Formula::Exists(_, x) | Formula::Forall(_, x) => uses(x, positive, out),
        }
    }
    let mut level: BTreeMap<String, usize> = domain
        .axioms
        .iter()
        .map(|a| (a.predicate.key(), 0))
        .collect();
    let bound = level.len() + 1;
    loop {
        let mut changed = false;
        for a in &domain.axioms {
            let mut u = Vec::new();
            uses(&a.body, true, &mut u);
            for (q, positive) in u {
                if let Some(&lq) = level.get(&q) {
                    let want = lq + usize::from(!positive);
                    let lp = level[&a.predicate.key()];
                    if lp < want {
                        assert!(want <= bound, "derived predicates are not stratified");
                        level.insert(a.predicate.key(), want);
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            return level;
        }
    }
}

impl World {
    /// Recomputes the derived atoms of `s` from its other atoms.
    fn derive(&self, domain: &Domain, s: &mut BTreeSet<String>) {
        if domain.axioms.is_empty() {
            return;
        }
        let level = strata(domain);
        s.retain(|a| {
            let p = a.trim_start_matches('(').split(' ').next().unwrap_or("");
            !level.contains_key(p.trim_end_matches(')'))
        });
        let top = level.values().copied().max().unwrap_or(0);
        for k in 0..=top {
            loop {
                let mut new = Vec::new();
                for a in domain
                    .axioms
                    .iter()
                    .filter(|a| level[&a.predicate.key()] == k)
                {
                    for b in self.bindings(&a.params, &Bind::new()) {
                        let head = Atom {
                            predicate: a.predicate.clone(),
                            args: a.params.iter().map(|p| Term::Var(p.name.clone())).collect(),
                        };
                        let h = ground_atom(&head, &b);
                        if !s.contains(&h) && self.holds(&a.body, s, &b) {
                            new.push(h);
                        }
                    }
                }
                if new.is_empty() {
                    break;
                }
                s.extend(new);
            }
        }
    }
}

/// The initial state (atoms) and numeric fluents of `problem`.
fn initial(problem: &Problem) -> (BTreeSet<String>, BTreeMap<String, f64>) {
    let mut state: BTreeSet<String> = BTreeSet::new();
    let mut fluents: BTreeMap<String, f64> = BTreeMap::new();
    for el in &problem.init {
        match el {
            InitElem::Atom(a) => {
                state.insert(ground_atom(a, &Bind::new()));
            }
            InitElem::Numeric(n) => {
                let args: Vec<String> = n.function.args.iter().map(|t| t.name().key()).collect();
                fluents.insert(
                    format!("({} {})", n.function.function.key(), args.join(" ")),
                    n.value,
                );
            }
        }
    }
    (state, fluents)
}

/// The optimal plan cost by uniform-cost search over lifted states: every
/// action applied with every binding of its parameters to objects of their
/// types, preconditions and effects evaluated on the schema. `None` when the
/// goal is unreachable; panics when more than `max_states` states would be
/// needed (the oracle is for small tasks). Costs are the metric's
/// increases when the problem has a `:metric`, else 1 per step.
pub fn optimal_cost(domain: &Domain, problem: &Problem, max_states: usize) -> Option<f64> {
    let world = World::new(domain, problem);
    let (mut init, fluents) = initial(problem);
    world.derive(domain, &mut init);
    let unit = problem.metric.is_none();
    // Ground steps once: (action, binding) for every typed binding.
    let steps: Vec<(&momagraph_pddl::Action, Bind)> = domain
        .actions
        .iter()
        .flat_map(|a| {
            world
                .bindings(&a.params, &Bind::new())
                .into_iter()
                .map(move |b| (a, b))
        })
        .collect();
    // Dijkstra on (cost in thousandths, insertion order) for determinism.
    let mut heap = BinaryHeap::new();
    let mut states: Vec<BTreeSet<String>> = vec![init.clone()];
    let mut seen: BTreeMap<BTreeSet<String>, usize> = BTreeMap::from([(init, 0)]);
    let mut best: Vec<u64> = vec![0];
    heap.push(std::cmp::Reverse((0u64, 0usize)));
    while let Some(std::cmp::Reverse((g, i))) = heap.pop() {
        if g > best[i] {
            continue;
        }
        let s = states[i].clone();
        if world.holds(&problem.goal, &s, &Bind::new()) {
            return Some(g as f64 / 1000.0);
        }
        for (a, b) in &steps {
            if let Some(pre) = &a.precondition
                && !world.holds(pre, &s, b)
            {
                continue;
            }
            let (mut add, mut del, mut cost) = (Vec::new(), Vec::new(), 0.0);
            if let Some(e) = &a.effect {
                world.apply(e, &s, b, &mut add, &mut del, &mut cost, &fluents);
            }
            let mut next = s.clone();
            for d in del {
                next.remove(&d);
            }
            for x in add {
                next.insert(x);
            }
            world.derive(domain, &mut next);
            let step_cost = if unit {
                1000
            } else {
                (cost * 1000.0).round() as u64
            };
            let ng = g + step_cost;
            let j = match seen.get(&next) {
                Some(&j) => j,
                None => {
                    assert!(states.len() < max_states, "more than {max_states} states");
                    seen.insert(next.clone(), states.len());
                    states.push(next);
                    best.push(u64::MAX);
                    states.len() - 1
                }
            };
            if ng < best[j] {
                best[j] = ng;
                heap.push(std::cmp::Reverse((ng, j)));
            }
        }
    }
    None
}

/// Replays `steps` on the lifted domain from the initial state, checking
/// types, preconditions (quantifiers over the objects of their types) and
/// finally the goal; returns the plan's cost. Independent of the
/// grounders: it substitutes into the schemas directly.
pub fn replay(
    domain: &Domain,
    problem: &Problem,
    steps: &[(String, Vec<String>)],
) -> Result<f64, String> {
    let (mut state, fluents) = initial(problem);
    let world = World::new(domain, problem);
    world.derive(domain, &mut state);
    let named = |t: &Type| match t {
        Type::Named(n) => n.key(),
        other => panic!("unexpected type {other:?}"),
    };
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
        let mut bind = Bind::new();
        for (p, v) in a.params.iter().zip(args) {
            let v = v.to_ascii_lowercase();
            let ty = world
                .obj_types
                .get(&v)
                .ok_or_else(|| format!("step {i}: unknown object {v}"))?;
            let want = named(&p.ty);
            if !world.is_a(ty, &want) {
                return Err(format!("step {i}: {v} is a {ty}, not a {want}"));
            }
            bind.insert(p.name.key(), v);
        }
        if let Some(pre) = &a.precondition {
            if !world.holds(pre, &state, &bind) {
                return Err(format!(
                    "step {i}: precondition of ({name} {}) does not hold",
                    args.join(" ")
                ));
            }
        }
        let (mut add, mut del) = (Vec::new(), Vec::new());
        if let Some(e) = &a.effect {
            world.apply(e, &state, &bind, &mut add, &mut del, &mut cost, &fluents);
        }
        for d in del {
            state.remove(&d);
        }
        for x in add {
            state.insert(x);
        }
        world.derive(domain, &mut state);
    }
    if !world.holds(&problem.goal, &state, &Bind::new()) {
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

/// Parses `(name a b)` lines into steps.
pub fn steps(lines: &[&str]) -> Vec<(String, Vec<String>)> {
    lines
        .iter()
        .map(|l| {
            let mut w = l
                .trim_start_matches('(')
                .trim_end_matches(')')
                .split_whitespace()
                .map(str::to_string);
            let n = w.next().unwrap();
            (n, w.collect())
        })
        .collect()
}
