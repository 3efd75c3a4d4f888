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
    /// Fact texts, `(pred a b)`, by id.
    pub facts: Vec<String>,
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

struct Interner {
    preds: FxHashMap<String, u32>,
    pred_names: Vec<String>,
    objs: FxHashMap<String, u32>,
    obj_names: Vec<String>,
    facts: FxHashMap<(u32, Vec<u32>), FactId>,
    fact_list: Vec<(u32, Vec<u32>)>,
}

impl Interner {
    fn fact(&mut self, pred: u32, args: Vec<u32>) -> FactId {
        if let Some(&f) = self.facts.get(&(pred, args.clone())) {
            return f;
        }
        let id = self.fact_list.len() as FactId;
        self.fact_list.push((pred, args.clone()));
        self.facts.insert((pred, args), id);
        id
    }
    fn text(&self, f: FactId) -> String {
        let (p, args) = &self.fact_list[f as usize];
        let mut s = format!("({}", self.pred_names[*p as usize]);
        for a in args {
            s.push(' ');
            s.push_str(&self.obj_names[*a as usize]);
        }
        s.push(')');
        s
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
    let ancestors = |t: &str| -> Vec<String> {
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
        fact_list: vec![],
    };
    for p in &domain.predicates {
        let id = it.pred_names.len() as u32;
        it.preds.insert(p.name.key(), id);
        it.pred_names.push(p.name.as_str().to_string());
    }
    let mut by_type: FxHashMap<String, Vec<u32>> = FxHashMap::default();
    for o in domain.constants.iter().chain(&problem.objects) {
        let key = o.name.key();
        if it.objs.contains_key(&key) {
            continue;
        }
        let id = it.obj_names.len() as u32;
        it.objs.insert(key, id);
        it.obj_names.push(o.name.as_str().to_string());
        for t in type_names(&o.ty) {
            for a in ancestors(&t) {
                let v = by_type.entry(a).or_default();
                if v.last() != Some(&id) {
                    v.push(id);
                }
            }
        }
    }
    let obj = |it: &Interner, n: &Name, ctx: &str| -> Result<u32, GroundError> {
        it.objs
            .get(&n.key())
            .copied()
            .ok_or_else(|| GroundError::Unknown {
                context: ctx.into(),
                kind: "object".into(),
                name: n.as_str().into(),
            })
    };
    let pred = |it: &Interner, n: &Name, ctx: &str| -> Result<u32, GroundError> {
        it.preds
            .get(&n.key())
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
                numeric.insert((n.function.function.key(), args), n.value);
            }
        }
    }

    // Semi-naive relaxed fixpoint.
    let mut reached: FxHashSet<FactId> = init.iter().copied().collect();
    let mut by_pred: FxHashMap<u32, Vec<FactId>> = FxHashMap::default();
    let mut by_arg: FxHashMap<(u32, usize, u32), Vec<FactId>> = FxHashMap::default();
    let index_fact = |f: FactId,
                      it: &Interner,
                      by_pred: &mut FxHashMap<u32, Vec<FactId>>,
                      by_arg: &mut FxHashMap<(u32, usize, u32), Vec<FactId>>| {
        let (p, args) = &it.fact_list[f as usize];
        by_pred.entry(*p).or_default().push(f);
        for (i, a) in args.iter().enumerate() {
            by_arg.entry((*p, i, *a)).or_default().push(f);
        }
    };
    let mut delta: Vec<FactId> = Vec::new();
    for &f in &init {
        if !delta.contains(&f) {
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
    let mut expanded: FxHashSet<(usize, Vec<Option<u32>>)> = FxHashSet::default();
    let relaxed: Vec<Schema> = schemas
        .iter()
        .map(|s| Schema {
            neq: Vec::new(),
            ..s.clone()
        })
        .collect();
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
                        if unify(pat, &it.fact_list[f as usize].1, &mut b) {
                            seeds.push((Some(pi), b));
                        }
                    }
                }
            }
            // Relaxed-only mode: a binding whose add-effect variables take
            // values already expanded adds nothing new (inequalities are
            // ignored there: an over-approximation, sound for proving a
            // goal unreachable).
            let add_vars: Vec<usize> = {
                let mut v: Vec<usize> = s
                    .add
                    .iter()
                    .flat_map(|p| p.args.iter())
                    .filter_map(|a| match a {
                        Arg::Var(i) => Some(*i),
                        Arg::Obj(_) => None,
                    })
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            };
            let memo_ok = !keep && s.eq.is_empty();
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
                        let key: Vec<Option<u32>> = add_vars.iter().map(|&v| b[v]).collect();
                        if memo_ok && expanded.contains(&(si, key.clone())) {
                            return;
                        }
                        let before = bindings.len();
                        let schema = if memo_ok { &relaxed[si] } else { s };
                        complete(schema, 0, b.to_vec(), &mut |full: Vec<u32>| {
                            bindings.push((si, full))
                        });
                        if memo_ok && bindings.len() > before {
                            expanded.insert((si, key));
                        }
                    },
                );
            }
        }
        first = false;
        let mut new_delta = Vec::new();
        for (si, full) in bindings {
            if !keep {
                instantiations += 1;
                for p in &schemas[si].add {
                    let args = p
                        .args
                        .iter()
                        .map(|a| match a {
                            Arg::Var(v) => full[*v],
                            Arg::Obj(o) => *o,
                        })
                        .collect();
                    let f = it.fact(p.pred, args);
                    if reached.insert(f) {
                        new_delta.push(f);
                    }
                }
                continue;
            }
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

    // Goal.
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
                    (Some(p), Some(args)) => it
                        .facts
                        .get(&(p, args))
                        .copied()
                        .filter(|f| reached.contains(f)),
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
    let facts = (0..it.fact_list.len() as FactId)
        .map(|f| it.text(f))
        .collect();
    let task = GroundTask {
        facts,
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
        if unify(pat, &it.fact_list[f as usize].1, b) {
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
    /// Whether every goal atom is relaxed reachable.
    pub fn goal_reachable(&self) -> bool {
        self.goal.iter().all(Option::is_some)
    }
}
