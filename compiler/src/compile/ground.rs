//! A small grounder with relaxed reachability (delete relaxation) for the
//! STRIPS fragment the compiler emits: conjunctions of atoms and
//! (in)equalities, add/delete effects and `(increase (total-cost) ...)`.
//!
//! Verification uses it to prove the goal relaxed-reachable and to name the
//! missing link when it is not; tests use the ground task for a small exact
//! search. It is no planner: the planner crate grounds and searches on its own.

use rustc_hash::{FxHashMap, FxHashSet};

use crate::pddl::*;

/// A ground fact id.
pub type FactId = u32;

/// A ground action.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundAction {
    /// The schema name.
    pub name: String,
    /// Object names bound to the parameters.
    pub args: Vec<String>,
    /// Precondition facts.
    pub pre: Vec<FactId>,
    /// Add effects.
    pub add: Vec<FactId>,
    /// Delete effects.
    pub del: Vec<FactId>,
    /// Cost (1 when the task is unit cost).
    pub cost: f64,
}

/// The relaxed-reachable ground task.
#[derive(Debug, Clone)]
pub struct GroundTask {
    /// The interned facts ([`GroundTask::fact_text`]).
    facts: Interner,
    /// Initial facts.
    pub init: Vec<FactId>,
    /// Goal facts; `None` for a goal atom that no reachable fact matches.
    pub goal: Vec<Option<FactId>>,
    /// The goal atoms as text.
    pub goal_text: Vec<String>,
    /// Ground actions whose preconditions are relaxed reachable.
    pub actions: Vec<GroundAction>,
    /// Relaxed-reachable facts.
    pub reachable: FxHashSet<FactId>,
    /// Number of relaxed layers until the fixpoint.
    pub layers: usize,
    /// Action instances applied by the fixpoint.
    pub instantiations: usize,
}

/// The task uses something outside the supported fragment.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum GroundError {
    /// A formula or effect kind the grounder does not handle.
    #[error("action {action}: unsupported {what}")]
    Unsupported {
        /// The action (or `goal`).
        action: String,
        /// What.
        what: String,
    },
    /// A name that is not declared.
    #[error("{context}: unknown {kind} {name}")]
    Unknown {
        /// Where.
        context: String,
        /// `object`, `type` or `predicate`.
        kind: String,
        /// The name.
        name: String,
    },
    /// An action cost whose value the init does not give.
    #[error("action {action}: cost {term} has no value in :init")]
    UndefinedCost {
        /// The ground action.
        action: String,
        /// The function term.
        term: String,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Arg {
    Var(usize),
    Obj(u32),
}

#[derive(Debug, Clone)]
struct Pat {
    pred: u32,
    args: Vec<Arg>,
}

#[derive(Debug, Clone)]
enum CostPat {
    Zero,
    Number(f64),
    Function(String, Vec<Arg>),
}

#[derive(Debug, Clone)]
struct Schema {
    name: String,
    param_types: Vec<Vec<u32>>, // objects allowed per parameter
    pre: Vec<Pat>,
    neq: Vec<(Arg, Arg)>,
    eq: Vec<(Arg, Arg)>,
    add: Vec<Pat>,
    del: Vec<Pat>,
    cost: CostPat,
}

#[derive(Debug, Clone)]
struct Interner {
    preds: FxHashMap<String, u32>,
    pred_names: Vec<String>,
    objs: FxHashMap<String, u32>,
    obj_names: Vec<String>,
    /// Fact key `[pred, args...]` → id.
    facts: FxHashMap<Box<[u32]>, FactId>,
    /// Predicate of each fact.
    fact_pred: Vec<u32>,
    /// Where each fact's arguments start in `fact_args` (one more entry
    /// than facts).
    fact_start: Vec<u32>,
    /// The arguments of all facts, one after the other.
    fact_args: Vec<u32>,
    /// Scratch space for a key.
    key: Vec<u32>,
}

impl Interner {
    fn fact(&mut self, pred: u32, args: Vec<u32>) -> FactId {
        if let Some(f) = self.lookup(pred, &args) {
            return f;
        }
        self.insert_new(pred, &args)
    }
    /// The number of facts.
    fn len(&self) -> usize {
        self.fact_pred.len()
    }
    /// The arguments of fact `f`.
    fn args(&self, f: FactId) -> &[u32] {
        let f = f as usize;
        &self.fact_args[self.fact_start[f] as usize..self.fact_start[f + 1] as usize]
    }
    /// The id of a fact, if interned.
    fn lookup(&mut self, pred: u32, args: &[u32]) -> Option<FactId> {
        self.key.clear();
        self.key.push(pred);
        self.key.extend_from_slice(args);
        self.facts.get(self.key.as_slice()).copied()
    }
    /// Interns a fact [`Interner::lookup`] just missed (its key is in `key`).
    fn insert_new(&mut self, pred: u32, args: &[u32]) -> FactId {
        let id = self.len() as FactId;
        self.fact_pred.push(pred);
        self.fact_args.extend_from_slice(args);
        self.fact_start.push(self.fact_args.len() as u32);
        self.facts.insert(self.key.as_slice().into(), id);
        id
    }
    fn text(&self, f: FactId) -> String {
        let (p, args) = (self.fact_pred[f as usize], self.args(f));
        let mut s = format!("({}", self.pred_names[p as usize]);
        for a in args {
            s.push(' ');
            s.push_str(&self.obj_names[*a as usize]);
        }
        s.push(')');
        s
    }
}

/// A name's lookup key (lowercase) without allocating when it is lowercase
/// already, as printed names are.
fn key(n: &Name) -> std::borrow::Cow<'_, str> {
    let s = n.as_str();
    if s.bytes().any(|b| b.is_ascii_uppercase()) {
        std::borrow::Cow::Owned(s.to_ascii_lowercase())
    } else {
        std::borrow::Cow::Borrowed(s)
    }
}

fn type_names(t: &Type) -> Vec<String> {
    match t {
        Type::Named(n) => vec![n.key()],
        Type::Either(v) => v.iter().map(Name::key).collect(),
    }
}

/// Grounds the task by relaxed reachability from the initial state, with
/// every reachable ground action.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<GroundTask, GroundError> {
    ground_impl(domain, problem, true)
}

/// Relaxed reachability only: the reachable facts and the goal, without
/// materializing ground actions (`actions` stays empty; `instantiations`
/// counts the action instances the fixpoint applied).
pub fn relaxed_reachability(domain: &Domain, problem: &Problem) -> Result<GroundTask, GroundError> {
    ground_impl(domain, problem, false)
}

fn ground_impl(domain: &Domain, problem: &Problem, keep: bool) -> Result<GroundTask, GroundError> {
    // Types: object → all its types (with ancestors).
    let mut parent: FxHashMap<String, Vec<String>> = FxHashMap::default();
    for t in &domain.types {
        parent
            .entry(t.name.key())
            .or_default()
            .extend(type_names(&t.ty));
    }
    let ancestors_of = |t: &str| -> Vec<String> {
        let mut out = vec![t.to_string(), "object".to_string()];
        let mut stack = vec![t.to_string()];
        while let Some(x) = stack.pop() {
            for p in parent.get(&x).into_iter().flatten() {
                if !out.contains(p) {
                    out.push(p.clone());
                    stack.push(p.clone());
                }
            }
        }
        out
    };
    let mut it = Interner {
        preds: FxHashMap::default(),
        pred_names: vec![],
        objs: FxHashMap::default(),
        obj_names: vec![],
        facts: FxHashMap::default(),
        fact_pred: vec![],
        fact_start: vec![0],
        fact_args: vec![],
        key: vec![],
    };
    for p in &domain.predicates {
        let id = it.pred_names.len() as u32;
        it.preds.insert(p.name.key(), id);
        it.pred_names.push(p.name.as_str().to_string());
    }
    let mut by_type: FxHashMap<String, Vec<u32>> = FxHashMap::default();
    let mut ancestors: FxHashMap<String, Vec<String>> = FxHashMap::default();
    for o in domain.constants.iter().chain(&problem.objects) {
        let key = o.name.key();
        if it.objs.contains_key(&key) {
            continue;
        }
        let id = it.obj_names.len() as u32;
        it.objs.insert(key, id);
        it.obj_names.push(o.name.as_str().to_string());
        for t in type_names(&o.ty) {
            let up = ancestors.entry(t).or_insert_with_key(|t| ancestors_of(t));
            for a in up.iter() {
                match by_type.get_mut(a) {
                    Some(v) if v.last() == Some(&id) => {}
                    Some(v) => v.push(id),
                    None => {
                        by_type.insert(a.clone(), vec![id]);
                    }
                }
            }
        }
    }
    let obj = |it: &Interner, n: &Name, ctx: &str| -> Result<u32, GroundError> {
        it.objs
            .get(key(n).as_ref())
            .copied()
            .ok_or_else(|| GroundError::Unknown {
                context: ctx.into(),
                kind: "object".into(),
                name: n.as_str().into(),
            })
    };
    let pred = |it: &Interner, n: &Name, ctx: &str| -> Result<u32, GroundError> {
        it.preds
            .get(key(n).as_ref())
            .copied()
            .ok_or_else(|| GroundError::Unknown {
                context: ctx.into(),
                kind: "predicate".into(),
                name: n.as_str().into(),
            })
    };

    // Schemas.
    let mut schemas = Vec::new();
    for a in &domain.actions {
        let ctx = format!("action {}", a.name);
        let vars: Vec<String> = a.params.iter().map(|p| p.name.key()).collect();
        let arg = |it: &Interner, t: &Term| -> Result<Arg, GroundError> {
            match t {
                Term::Var(v) => vars
                    .iter()
                    .position(|x| *x == v.key())
                    .map(Arg::Var)
                    .ok_or_else(|| GroundError::Unknown {
                        context: ctx.clone(),
                        kind: "variable".into(),
                        name: v.as_str().into(),
                    }),
                Term::Const(c) => Ok(Arg::Obj(obj(it, c, &ctx)?)),
            }
        };
        let mut param_types = Vec::new();
        for p in &a.params {
            let mut allowed: Vec<u32> = Vec::new();
            for t in type_names(&p.ty) {
                allowed.extend(by_type.get(&t).into_iter().flatten());
            }
            allowed.sort_unstable();
            allowed.dedup();
            param_types.push(allowed);
        }
        let mut s = Schema {
            name: a.name.as_str().into(),
            param_types,
            pre: vec![],
            neq: vec![],
            eq: vec![],
            add: vec![],
            del: vec![],
            cost: CostPat::Zero,
        };
        let mut stack: Vec<&Formula> = a.precondition.iter().collect();
        while let Some(f) = stack.pop() {
            match f {
                Formula::And(v) => stack.extend(v.iter().rev()),
                Formula::Atom(at) => {
                    let p = pred(&it, &at.predicate, &ctx)?;
                    let args = at
                        .args
                        .iter()
                        .map(|t| arg(&it, t))
                        .collect::<Result<_, _>>()?;
                    s.pre.push(Pat { pred: p, args });
                }
                Formula::Eq(x, y) => s.eq.push((arg(&it, x)?, arg(&it, y)?)),
                Formula::Not(inner) => match inner.as_ref() {
                    Formula::Eq(x, y) => s.neq.push((arg(&it, x)?, arg(&it, y)?)),
                    _ => {
                        return Err(GroundError::Unsupported {
                            action: a.name.as_str().into(),
                            what: "negative precondition".into(),
                        });
                    }
                },
                _ => {
                    return Err(GroundError::Unsupported {
                        action: a.name.as_str().into(),
                        what: "precondition formula".into(),
                    });
                }
            }
        }
        let mut estack: Vec<&Effect> = a.effect.iter().collect();
        while let Some(e) = estack.pop() {
            match e {
                Effect::And(v) => estack.extend(v.iter().rev()),
                Effect::Add(at) | Effect::Del(at) => {
                    let p = pred(&it, &at.predicate, &ctx)?;
                    let args = at
                        .args
                        .iter()
                        .map(|t| arg(&it, t))
                        .collect::<Result<_, _>>()?;
                    let pat = Pat { pred: p, args };
                    if matches!(e, Effect::Add(_)) {
                        s.add.push(pat);
                    } else {
                        s.del.push(pat);
                    }
                }
                Effect::Increase(f, amount) if f.function.is("total-cost") => {
                    s.cost = match amount {
                        NumExpr::Number(x) => CostPat::Number(*x),
                        NumExpr::Function(ft) => CostPat::Function(
                            ft.function.key(),
                            ft.args
                                .iter()
                                .map(|t| arg(&it, t))
                                .collect::<Result<_, _>>()?,
                        ),
                    };
                }
                _ => {
                    return Err(GroundError::Unsupported {
                        action: a.name.as_str().into(),
                        what: "effect".into(),
                    });
                }
            }
        }
        schemas.push(s);
    }
    let unit_cost = problem.metric.is_none();
    let mut numeric: FxHashMap<(String, Vec<u32>), f64> = FxHashMap::default();
    let mut init = Vec::new();
    for el in &problem.init {
        match el {
            InitElem::Atom(a) => {
                let p = pred(&it, &a.predicate, "init")?;
                let args = a
                    .args
                    .iter()
                    .map(|t| obj(&it, t.name(), "init"))
                    .collect::<Result<_, _>>()?;
                init.push(it.fact(p, args));
            }
            InitElem::Numeric(n) => {
                let args = n
                    .function
                    .args
                    .iter()
                    .map(|t| obj(&it, t.name(), "init"))
                    .collect::<Result<_, _>>()?;
                // Only ground actions have costs.
                if keep {
                    numeric.insert((n.function.function.key(), args), n.value);
                }
            }
        }
    }

    if !keep {
        let (layers, instantiations) = relaxed_fixpoint(&schemas, &mut it);
        let reached = (0..it.len() as FactId).collect();
        return finish(
            problem,
            it,
            init,
            Vec::new(),
            reached,
            layers,
            instantiations,
        );
    }

    // Semi-naive relaxed fixpoint, with every ground action.
    let mut reached: FxHashSet<FactId> = init.iter().copied().collect();
    let mut by_pred: FxHashMap<u32, Vec<FactId>> = FxHashMap::default();
    let mut by_arg: FxHashMap<(u32, usize, u32), Vec<FactId>> = FxHashMap::default();
    let index_fact = |f: FactId,
                      it: &Interner,
                      by_pred: &mut FxHashMap<u32, Vec<FactId>>,
                      by_arg: &mut FxHashMap<(u32, usize, u32), Vec<FactId>>| {
        let (p, args) = (&it.fact_pred[f as usize], it.args(f));
        by_pred.entry(*p).or_default().push(f);
        for (i, a) in args.iter().enumerate() {
            by_arg.entry((*p, i, *a)).or_default().push(f);
        }
    };
    let mut delta: Vec<FactId> = Vec::new();
    let mut in_delta: FxHashSet<FactId> = FxHashSet::default();
    for &f in &init {
        if in_delta.insert(f) {
            delta.push(f);
        }
    }
    for &f in &delta {
        index_fact(f, &it, &mut by_pred, &mut by_arg);
    }
    let mut seen_actions: FxHashSet<(usize, Vec<u32>)> = FxHashSet::default();
    let mut actions: Vec<GroundAction> = Vec::new();
    let mut layers = 0usize;
    let mut instantiations = 0usize;
    let mut first = true;
    loop {
        let delta_set: FxHashSet<FactId> = delta.iter().copied().collect();
        let mut bindings: Vec<(usize, Vec<u32>)> = Vec::new();
        for (si, s) in schemas.iter().enumerate() {
            let n = s.param_types.len();
            let mut seeds: Vec<(Option<usize>, Vec<Option<u32>>)> = Vec::new();
            if s.pre.is_empty() {
                if first {
                    seeds.push((None, vec![None; n]));
                }
            } else {
                for (pi, pat) in s.pre.iter().enumerate() {
                    for &f in by_pred.get(&pat.pred).into_iter().flatten() {
                        if !delta_set.contains(&f) {
                            continue;
                        }
                        let mut b = vec![None; n];
                        if unify(pat, it.args(f), &mut b) {
                            seeds.push((Some(pi), b));
                        }
                    }
                }
            }
            for (pi, mut seed) in seeds {
                let mut remaining: Vec<usize> =
                    (0..s.pre.len()).filter(|&i| Some(i) != pi).collect();
                join(
                    s,
                    &mut remaining,
                    &mut seed,
                    &it,
                    &by_pred,
                    &by_arg,
                    &mut |b: &[Option<u32>]| {
                        complete(s, 0, b.to_vec(), &mut |full: Vec<u32>| {
                            bindings.push((si, full))
                        });
                    },
                );
            }
        }
        first = false;
        let mut new_delta = Vec::new();
        for (si, full) in bindings {
            if !seen_actions.insert((si, full.clone())) {
                continue;
            }
            instantiations += 1;
            let s = &schemas[si];
            let inst = |pats: &[Pat], it: &mut Interner| -> Vec<FactId> {
                pats.iter()
                    .map(|p| {
                        let args = p
                            .args
                            .iter()
                            .map(|a| match a {
                                Arg::Var(v) => full[*v],
                                Arg::Obj(o) => *o,
                            })
                            .collect();
                        it.fact(p.pred, args)
                    })
                    .collect()
            };
            let pre = inst(&s.pre, &mut it);
            let add = inst(&s.add, &mut it);
            let del = inst(&s.del, &mut it);
            let args: Vec<String> = full
                .iter()
                .map(|&o| it.obj_names[o as usize].clone())
                .collect();
            let cost = match &s.cost {
                _ if unit_cost => 1.0,
                CostPat::Zero => 0.0,
                CostPat::Number(x) => *x,
                CostPat::Function(f, fargs) => {
                    let key: Vec<u32> = fargs
                        .iter()
                        .map(|a| match a {
                            Arg::Var(v) => full[*v],
                            Arg::Obj(o) => *o,
                        })
                        .collect();
                    match numeric.get(&(f.clone(), key.clone())) {
                        Some(v) => *v,
                        None => {
                            return Err(GroundError::UndefinedCost {
                                action: format!("({} {})", s.name, args.join(" ")),
                                term: format!(
                                    "({f} {})",
                                    key.iter()
                                        .map(|&o| it.obj_names[o as usize].clone())
                                        .collect::<Vec<_>>()
                                        .join(" ")
                                ),
                            });
                        }
                    }
                }
            };
            for &f in &add {
                if reached.insert(f) {
                    new_delta.push(f);
                }
            }
            actions.push(GroundAction {
                name: s.name.clone(),
                args,
                pre,
                add,
                del,
                cost,
            });
        }
        if new_delta.is_empty() {
            break;
        }
        layers += 1;
        for &f in &new_delta {
            index_fact(f, &it, &mut by_pred, &mut by_arg);
        }
        delta = new_delta;
    }
    finish(problem, it, init, actions, reached, layers, instantiations)
}

/// The goal and the fact texts of a grounded task.
fn finish(
    problem: &Problem,
    mut it: Interner,
    init: Vec<FactId>,
    actions: Vec<GroundAction>,
    reached: FxHashSet<FactId>,
    layers: usize,
    instantiations: usize,
) -> Result<GroundTask, GroundError> {
    let mut goal = Vec::new();
    let mut goal_text = Vec::new();
    let mut stack: Vec<&Formula> = vec![&problem.goal];
    while let Some(f) = stack.pop() {
        match f {
            Formula::And(v) => stack.extend(v.iter().rev()),
            Formula::Atom(a) => {
                goal_text.push(a.to_string());
                let p = it.preds.get(&a.predicate.key()).copied();
                let args: Option<Vec<u32>> = a
                    .args
                    .iter()
                    .map(|t| it.objs.get(&t.name().key()).copied())
                    .collect();
                let id = match (p, args) {
                    (Some(p), Some(args)) => it.lookup(p, &args).filter(|f| reached.contains(f)),
                    _ => None,
                };
                goal.push(id);
            }
            _ => {
                return Err(GroundError::Unsupported {
                    action: "goal".into(),
                    what: "goal formula".into(),
                });
            }
        }
    }
    let task = GroundTask {
        facts: it,
        init,
        goal,
        goal_text,
        actions,
        reachable: reached,
        layers,
        instantiations,
    };
    Ok(task)
}

/// A parameter not bound yet (relaxed fixpoint).
const FREE: u32 = u32::MAX;

/// The facts of the relaxed fixpoint, indexed.
#[derive(Default)]
struct FactIndex {
    /// Facts by predicate.
    by_pred: Vec<Vec<FactId>>,
    /// Facts by (predicate, argument position, object).
    by_arg: FxHashMap<(u32, u32, u32), Vec<FactId>>,
}

impl FactIndex {
    fn add(&mut self, f: FactId, pred: u32, args: &[u32]) {
        let p = pred as usize;
        if self.by_pred.len() <= p {
            self.by_pred.resize_with(p + 1, Vec::new);
        }
        self.by_pred[p].push(f);
        for (i, &a) in args.iter().enumerate() {
            self.by_arg.entry((pred, i as u32, a)).or_default().push(f);
        }
    }
    fn pred(&self, pred: u32) -> &[FactId] {
        self.by_pred.get(pred as usize).map_or(&[], Vec::as_slice)
    }
}

/// One join of the relaxed fixpoint: a schema's preconditions seeded by a
/// new fact for atom `seed`; the atoms before `seed` match old facts only
/// (ids below `old_end`), so a binding is found from its first new fact
/// and never twice.
struct Join<'a> {
    s: &'a Schema,
    facts: &'a Interner,
    index: &'a FactIndex,
    seed: usize,
    old_end: FactId,
}

impl Join<'_> {
    /// Binds the arguments of atom `ai` to fact `f` (types checked); the
    /// variables it binds go on `trail`.
    fn bind(&self, ai: usize, f: FactId, b: &mut [u32], trail: &mut Vec<usize>) -> bool {
        let pat = &self.s.pre[ai];
        for (a, &o) in pat.args.iter().zip(self.facts.args(f)) {
            match *a {
                Arg::Obj(x) if x != o => return false,
                Arg::Obj(_) => {}
                Arg::Var(v) if b[v] == FREE => {
                    if self.s.param_types[v].binary_search(&o).is_err() {
                        return false;
                    }
                    b[v] = o;
                    trail.push(v);
                }
                Arg::Var(v) if b[v] != o => return false,
                Arg::Var(_) => {}
            }
        }
        true
    }

    /// The candidate facts of atom `ai` under binding `b`.
    fn candidates(&self, ai: usize, b: &[u32]) -> &[FactId] {
        let pat = &self.s.pre[ai];
        let mut best: Option<&[FactId]> = None;
        for (pos, a) in pat.args.iter().enumerate() {
            let o = match *a {
                Arg::Obj(o) => o,
                Arg::Var(v) => b[v],
            };
            if o != FREE {
                let c = self
                    .index
                    .by_arg
                    .get(&(pat.pred, pos as u32, o))
                    .map_or(&[][..], Vec::as_slice);
                if best.is_none_or(|old| c.len() < old.len()) {
                    best = Some(c);
                }
            }
        }
        let c = best.unwrap_or_else(|| self.index.pred(pat.pred));
        if ai < self.seed {
            // Lists are in id order: the old facts are a prefix.
            &c[..c.partition_point(|&f| f < self.old_end)]
        } else {
            c
        }
    }

    /// Extends `b` over the `remaining` atoms, most selective first, and
    /// calls `out` with each complete binding of the precondition.
    fn run(
        &self,
        remaining: &mut Vec<usize>,
        b: &mut [u32],
        trail: &mut Vec<usize>,
        out: &mut dyn FnMut(&[u32]),
    ) {
        if remaining.is_empty() {
            out(b);
            return;
        }
        let mut best: Option<(usize, &[FactId])> = None;
        for (k, &ai) in remaining.iter().enumerate() {
            let c = self.candidates(ai, b);
            if best.is_none_or(|(_, old)| c.len() < old.len()) {
                best = Some((k, c));
                if c.is_empty() {
                    return;
                }
            }
        }
        let Some((k, cands)) = best else { return };
        let ai = remaining.swap_remove(k);
        for &f in cands {
            let mark = trail.len();
            if self.bind(ai, f, b, trail) {
                self.run(remaining, b, trail, out);
            }
            for v in trail.drain(mark..) {
                b[v] = FREE;
            }
        }
        remaining.push(ai);
        let last = remaining.len() - 1;
        remaining.swap(k, last);
    }
}

/// What a schema needs in the relaxed fixpoint.
struct RelaxedSchema {
    /// Parameters no precondition atom binds.
    free: Vec<usize>,
    /// Parameters of the add effects.
    add_vars: Vec<usize>,
    /// Whether projections onto `add_vars` may be memoized (no `=`
    /// precondition; inequalities are then ignored: an over-approximation,
    /// sound for proving a goal unreachable).
    memo: bool,
    /// Projections already expanded.
    expanded: FxHashSet<Box<[u32]>>,
}

/// The delete-relaxed fixpoint without ground actions, by semi-naive
/// evaluation: every layer joins each schema once per new fact matching
/// one of its precondition atoms (see [`Join`]), and a binding whose
/// projection onto the add-effect variables was expanded before adds
/// nothing new. Every interned fact is reached: new facts get the next
/// ids. Returns the layers and the action instances applied.
fn relaxed_fixpoint(schemas: &[Schema], it: &mut Interner) -> (usize, usize) {
    let mut rs: Vec<RelaxedSchema> = schemas
        .iter()
        .map(|s| {
            let n = s.param_types.len();
            let mut bound = vec![false; n];
            for a in s.pre.iter().flat_map(|p| &p.args) {
                if let Arg::Var(v) = a {
                    bound[*v] = true;
                }
            }
            let mut add_vars: Vec<usize> = s
                .add
                .iter()
                .flat_map(|p| &p.args)
                .filter_map(|a| match a {
                    Arg::Var(i) => Some(*i),
                    Arg::Obj(_) => None,
                })
                .collect();
            add_vars.sort_unstable();
            add_vars.dedup();
            RelaxedSchema {
                free: (0..n).filter(|&v| !bound[v]).collect(),
                add_vars,
                memo: s.eq.is_empty(),
                expanded: FxHashSet::default(),
            }
        })
        .collect();
    let mut index = FactIndex::default();
    let (mut start, mut end) = (0 as FactId, it.len() as FactId);
    let mut layers = 0usize;
    let mut instantiations = 0usize;
    let mut delta_by_pred: Vec<Vec<FactId>> = Vec::new();
    // Add facts of the expanded bindings, flat: pred, arity, args.
    let mut pending: Vec<u32> = Vec::new();
    let mut key: Vec<u32> = Vec::new();
    let mut trail: Vec<usize> = Vec::new();
    loop {
        for v in &mut delta_by_pred {
            v.clear();
        }
        for f in start..end {
            let p = it.fact_pred[f as usize];
            index.add(f, p, it.args(f));
            let p = p as usize;
            if delta_by_pred.len() <= p {
                delta_by_pred.resize_with(p + 1, Vec::new);
            }
            delta_by_pred[p].push(f);
        }
        for (s, r) in schemas.iter().zip(rs.iter_mut()) {
            let n = s.param_types.len();
            let mut expand = |b: &[u32]| {
                if r.memo {
                    key.clear();
                    key.extend(r.add_vars.iter().map(|&v| b[v]));
                    if r.expanded.contains(key.as_slice()) {
                        return;
                    }
                }
                let mut full = b.to_vec();
                let before = instantiations;
                complete_free(s, &r.free, 0, !r.memo, &mut full, &mut |full| {
                    instantiations += 1;
                    for p in &s.add {
                        pending.push(p.pred);
                        pending.push(p.args.len() as u32);
                        pending.extend(p.args.iter().map(|a| match *a {
                            Arg::Var(v) => full[v],
                            Arg::Obj(o) => o,
                        }));
                    }
                });
                if r.memo && instantiations > before {
                    r.expanded.insert(key.as_slice().into());
                }
            };
            if s.pre.is_empty() {
                if layers == 0 {
                    expand(&vec![FREE; n]);
                }
                continue;
            }
            let mut b = vec![FREE; n];
            for seed in 0..s.pre.len() {
                if seed > 0 && start == 0 {
                    // No old facts yet: seed 0 finds every binding.
                    break;
                }
                let j = Join {
                    s,
                    facts: &*it,
                    index: &index,
                    seed,
                    old_end: start,
                };
                let Some(delta) = delta_by_pred.get(s.pre[seed].pred as usize) else {
                    continue;
                };
                let mut remaining: Vec<usize> = (0..s.pre.len()).filter(|&i| i != seed).collect();
                for &f in delta {
                    trail.clear();
                    if j.bind(seed, f, &mut b, &mut trail) {
                        j.run(&mut remaining, &mut b, &mut trail, &mut expand);
                    }
                    for &v in &trail {
                        b[v] = FREE;
                    }
                }
            }
        }
        let mut k = 0;
        while k < pending.len() {
            let (pred, arity) = (pending[k], pending[k + 1] as usize);
            let args = &pending[k + 2..k + 2 + arity];
            if it.lookup(pred, args).is_none() {
                it.insert_new(pred, args);
            }
            k += 2 + arity;
        }
        pending.clear();
        let next = it.len() as FactId;
        if next == end {
            break;
        }
        layers += 1;
        (start, end) = (end, next);
    }
    (layers, instantiations)
}

/// Binds the `free` parameters from `k` on over their types and calls
/// `out` with each full binding that passes the `=` (and, with `neq`,
/// the `not =`) preconditions.
fn complete_free(
    s: &Schema,
    free: &[usize],
    k: usize,
    neq: bool,
    b: &mut [u32],
    out: &mut dyn FnMut(&[u32]),
) {
    let Some(&v) = free.get(k) else {
        let val = |a: &Arg| match *a {
            Arg::Var(i) => b[i],
            Arg::Obj(o) => o,
        };
        if (neq && s.neq.iter().any(|(x, y)| val(x) == val(y)))
            || s.eq.iter().any(|(x, y)| val(x) != val(y))
        {
            return;
        }
        out(b);
        return;
    };
    for &o in &s.param_types[v] {
        b[v] = o;
        complete_free(s, free, k + 1, neq, b, out);
    }
    b[v] = FREE;
}

fn unify(pat: &Pat, args: &[u32], b: &mut [Option<u32>]) -> bool {
    for (a, &o) in pat.args.iter().zip(args) {
        match a {
            Arg::Obj(x) if *x != o => return false,
            Arg::Obj(_) => {}
            Arg::Var(v) => match b[*v] {
                Some(y) if y != o => return false,
                Some(_) => {}
                None => b[*v] = Some(o),
            },
        }
    }
    true
}

/// Extends a binding over the `remaining` precondition atoms, most
/// selective atom first (the one with the fewest candidate facts given the
/// variables bound so far).
fn join(
    s: &Schema,
    remaining: &mut Vec<usize>,
    b: &mut Vec<Option<u32>>,
    it: &Interner,
    by_pred: &FxHashMap<u32, Vec<FactId>>,
    by_arg: &FxHashMap<(u32, usize, u32), Vec<FactId>>,
    out: &mut dyn FnMut(&[Option<u32>]),
) {
    if remaining.is_empty() {
        out(b);
        return;
    }
    let empty: Vec<FactId> = Vec::new();
    let mut best: Option<(usize, &Vec<FactId>)> = None;
    for (k, &ai) in remaining.iter().enumerate() {
        let pat = &s.pre[ai];
        let mut cands: Option<&Vec<FactId>> = None;
        for (pos, a) in pat.args.iter().enumerate() {
            let bound = match a {
                Arg::Obj(o) => Some(*o),
                Arg::Var(v) => b[*v],
            };
            if let Some(o) = bound {
                let c = by_arg.get(&(pat.pred, pos, o)).unwrap_or(&empty);
                if cands.is_none_or(|old| c.len() < old.len()) {
                    cands = Some(c);
                }
            }
        }
        let cands = cands.unwrap_or_else(|| by_pred.get(&pat.pred).unwrap_or(&empty));
        if best.is_none_or(|(_, old)| cands.len() < old.len()) {
            best = Some((k, cands));
        }
    }
    let Some((k, cands)) = best else { return };
    let ai = remaining.swap_remove(k);
    let pat = &s.pre[ai];
    for &f in cands {
        let saved = b.clone();
        if unify(pat, it.args(f), b) {
            join(s, remaining, b, it, by_pred, by_arg, out);
        }
        *b = saved;
    }
    remaining.push(ai);
    let last = remaining.len() - 1;
    remaining.swap(k, last);
}

/// Binds the remaining parameters over their types and checks types and
/// (in)equalities.
fn complete(s: &Schema, v: usize, mut b: Vec<Option<u32>>, out: &mut dyn FnMut(Vec<u32>)) {
    if v == b.len() {
        let full: Vec<u32> = b.iter().map(|x| x.unwrap_or(u32::MAX)).collect();
        let val = |a: &Arg| match a {
            Arg::Var(i) => full[*i],
            Arg::Obj(o) => *o,
        };
        if s.neq.iter().any(|(x, y)| val(x) == val(y)) || s.eq.iter().any(|(x, y)| val(x) != val(y))
        {
            return;
        }
        out(full);
        return;
    }
    match b[v] {
        Some(o) => {
            if s.param_types[v].binary_search(&o).is_ok() {
                complete(s, v + 1, b, out);
            }
        }
        None => {
            for &o in &s.param_types[v] {
                b[v] = Some(o);
                complete(s, v + 1, b.clone(), out);
            }
        }
    }
}

impl GroundTask {
    /// The text of a fact, `(pred a b)`.
    pub fn fact_text(&self, f: FactId) -> String {
        self.facts.text(f)
    }

    /// The number of facts (ids are `0..fact_count()`).
    pub fn fact_count(&self) -> usize {
        self.facts.len()
    }

    /// Whether every goal atom is relaxed reachable.
    pub fn goal_reachable(&self) -> bool {
        self.goal.iter().all(Option::is_some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pddl::{parse_domain, parse_problem};

    /// Reachable facts as sorted texts.
    fn reached(g: &GroundTask) -> Vec<String> {
        let mut v: Vec<String> = g.reachable.iter().map(|&f| g.fact_text(f)).collect();
        v.sort();
        v
    }

    const DOMAIN: &str = "(define (domain keys)
      (:requirements :strips :typing :equality)
      (:types place key door)
      (:predicates (at ?p - place) (conn ?a ?b - place) (key-at ?k - key ?p - place)
                   (have ?k - key) (door-at ?d - door ?p - place) (opens ?k - key ?d - door)
                   (open ?d - door) (visited ?p - place) (ready))
      (:action move :parameters (?a ?b - place)
        :precondition (and (at ?a) (conn ?a ?b)) :effect (and (at ?b) (not (at ?a))))
      (:action pick :parameters (?k - key ?p - place)
        :precondition (and (at ?p) (key-at ?k ?p)) :effect (have ?k))
      (:action unlock :parameters (?d - door ?k - key ?p - place)
        :precondition (and (opens ?k ?d) (door-at ?d ?p) (have ?k) (at ?p))
        :effect (open ?d))
      (:action mark :parameters (?a ?b - place)
        :precondition (and (at ?a) (= ?a ?b)) :effect (visited ?b))
      (:action wake :parameters () :precondition (and) :effect (ready)))";

    // The key for d1 lies at p3 beside d1, so `unlock d1` joins two facts
    // that are new in the same layer; d2's key is behind a missing link.
    const PROBLEM: &str = "(define (problem keys-1) (:domain keys)
      (:objects p1 p2 p3 p4 - place k1 k2 - key d1 d2 - door)
      (:init (at p1) (conn p1 p2) (conn p2 p3) (conn p4 p1)
             (key-at k1 p3) (key-at k2 p4) (door-at d1 p3) (door-at d2 p3)
             (opens k1 d1) (opens k2 d2))
      (:goal (and (open d1) (open d2) (visited p3) (ready))))";

    #[test]
    fn relaxed_fixpoint_reaches_what_the_full_grounder_reaches() {
        let d = parse_domain(DOMAIN).expect("domain");
        let p = parse_problem(PROBLEM).expect("problem");
        let full = ground(&d, &p).expect("ground");
        let relaxed = relaxed_reachability(&d, &p).expect("relaxed");
        assert_eq!(reached(&relaxed), reached(&full));
        assert_eq!(relaxed.layers, full.layers);
        assert!(relaxed.actions.is_empty());
        let texts = reached(&relaxed);
        for f in [
            "(at p3)",
            "(have k1)",
            "(open d1)",
            "(visited p3)",
            "(ready)",
        ] {
            assert!(texts.iter().any(|t| t == f), "{f} not reached: {texts:?}");
        }
        for f in ["(at p4)", "(have k2)", "(open d2)", "(visited p4)"] {
            assert!(!texts.iter().any(|t| t == f), "{f} reached: {texts:?}");
        }
        // open d1, open d2, visited p3, ready: only d2 is unreachable.
        let found: Vec<bool> = relaxed.goal.iter().map(Option::is_some).collect();
        assert_eq!(found, [true, false, true, true]);
        assert_eq!(
            found,
            full.goal.iter().map(Option::is_some).collect::<Vec<_>>()
        );
        // Layers: p2, then p3, then k1 (and the marks), then d1.
        assert_eq!(relaxed.layers, 4);
    }

    #[test]
    fn relaxed_fixpoint_reaches_the_full_grounders_facts_on_compiled_examples() {
        let dir = std::path::PathBuf::from(
            std::env::var_os("CARGO_MANIFEST_DIR")
                .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
        )
        .join("../examples/graphs");
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .expect("examples/graphs")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        files.sort();
        let mut compared = 0;
        for f in &files {
            let g = momagraph_graph::json::load_graph(f).expect("graph");
            let Ok(c) = crate::compile::compile(&g) else {
                continue;
            };
            let view = crate::compile::adl::strips_relaxation(&c.domain, &c.problem);
            let d = view.as_ref().unwrap_or(&c.domain);
            let (Ok(full), Ok(relaxed)) =
                (ground(d, &c.problem), relaxed_reachability(d, &c.problem))
            else {
                continue;
            };
            assert_eq!(reached(&relaxed), reached(&full), "{}", f.display());
            // Ignoring inequalities may reach a fact a layer earlier.
            assert!(relaxed.layers <= full.layers, "{}", f.display());
            compared += 1;
        }
        assert!(compared >= 40, "compared only {compared} example tasks");
    }
}
