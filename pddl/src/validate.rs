//! Independent plan validation on the lifted task.
//!
//! The validator never uses the grounder or the search's successor function:
//! it substitutes the plan's objects into the PDDL formulas of the AST and
//! evaluates them on a state that is a set of ground atoms (closed world)
//! plus numeric fluents (for `total-cost` and other `increase` targets).
//!
//! Semantics (PDDL 2.1, sequential plans, as VAL and Fast Downward read them):
//! - an action's arguments must be declared objects or constants whose type
//!   is the parameter's type or a subtype of it (`either` = any of its types);
//! - preconditions and `when` conditions are evaluated in the state before
//!   the action; `exists`/`forall` range over the declared objects of the
//!   quantified type, subtypes included;
//! - all effects are collected first; deletes are applied before adds, so an
//!   atom both deleted and added stays true;
//! - `(increase f v)` adds `v` (a number or a fluent looked up in the state
//!   before the action) to `f`; an undefined `total-cost` counts as 0;
//! - derived predicates (`:derived` rules, PDDL 2.2) are recomputed in
//!   every state from its basic atoms: predicate groups (those that depend
//!   on each other) in dependency order, each by evaluating every rule on
//!   every binding of its head, once for a group without a cycle and until
//!   nothing changes for a recursive one; `not` is negation as failure on
//!   earlier groups (stratification puts a negated predicate in an earlier
//!   group). Atoms of derived predicates in `:init` or effects are ignored;
//! - the plan's cost is the increase of the `:metric` expression (FD's "plan
//!   cost"); without a metric the task is unit cost and the cost is the
//!   number of steps, even when the domain has `increase` effects (as in
//!   Fast Downward).

use std::fmt::Write as _;

use crate::{
    Atom, Domain, Effect, Formula, FunctionTerm, InitElem, Name, NumExpr, Problem, Term, Type,
    Typed,
};
use indexmap::IndexMap;
use rustc_hash::{FxBuildHasher, FxHashMap, FxHashSet};

use crate::plan::{Plan, PlanStep, format_cost};

/// A plan that was checked and reaches the goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValidPlan {
    /// The plan's cost: the metric's increase, or the number of steps when unit cost.
    pub cost: f64,
    /// Whether the task is unit cost (no `:metric` in the problem).
    pub unit_cost: bool,
    /// The number of steps.
    pub steps: usize,
}

impl std::fmt::Display for ValidPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kind = if self.unit_cost {
            "unit cost"
        } else {
            "general cost"
        };
        write!(
            f,
            "plan valid: {} steps, cost {} ({kind})",
            self.steps,
            format_cost(self.cost)
        )
    }
}

/// Why a plan is not a valid solution of the task.
///
/// `step` is the 1-based index of the plan step; `action` is the step as
/// written in IPC form, e.g. `(pick ball1 rooma left)`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValidationError {
    /// The step names an action schema the domain does not have.
    #[error("step {step} {action}: unknown action {name}")]
    UnknownAction {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The unknown action name.
        name: String,
    },
    /// The step has a different number of arguments than the schema's parameters.
    #[error("step {step} {action}: action {name} takes {expected} arguments, got {found}")]
    WrongArity {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The action schema's name.
        name: String,
        /// The schema's parameter count.
        expected: usize,
        /// The step's argument count.
        found: usize,
    },
    /// An argument is neither a problem object nor a domain constant.
    #[error("step {step} {action}: unknown object {object}")]
    UnknownObject {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The unknown object name.
        object: String,
    },
    /// An argument's type does not match the parameter's type.
    #[error(
        "step {step} {action}: argument {object} for parameter ?{parameter} is not of type {expected}"
    )]
    BadArgumentType {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The parameter's name (without `?`).
        parameter: String,
        /// The object given.
        object: String,
        /// The parameter's type, in PDDL.
        expected: String,
    },
    /// The action's precondition does not hold in the state before the step.
    #[error("step {step} {action}: precondition not satisfied: {condition}")]
    PreconditionUnsatisfied {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The smallest failing part of the ground precondition, in PDDL.
        condition: String,
    },
    /// The goal does not hold after the last step.
    #[error("goal not satisfied after {steps} steps: {condition}")]
    GoalNotSatisfied {
        /// The plan's length.
        steps: usize,
        /// The smallest failing part of the goal, in PDDL.
        condition: String,
    },
    /// An effect reads or increases a numeric fluent that has no value.
    #[error("step {step} {action}: numeric fluent {fluent} is undefined")]
    UndefinedFluent {
        /// 1-based step index.
        step: usize,
        /// The step text.
        action: String,
        /// The ground fluent, in PDDL.
        fluent: String,
    },
    /// The derived predicates depend on each other through a negation.
    #[error(
        "derived predicates are not stratified: {predicates} depend on each other through a negation"
    )]
    NotStratified {
        /// The predicates of the cycle, comma-separated.
        predicates: String,
    },
    /// A formula uses a variable that no parameter or quantifier binds.
    #[error("{context}: variable ?{variable} is not bound")]
    UnboundVariable {
        /// Where: the action schema or "goal".
        context: String,
        /// The variable's name (without `?`).
        variable: String,
    },
}

/// Validates `plan` against the task given by `domain` and `problem`.
pub fn validate_plan(
    domain: &Domain,
    problem: &Problem,
    plan: &Plan,
) -> Result<ValidPlan, ValidationError> {
    Validator::new(domain, problem).validate(plan)
}

/// Object, predicate and function names of one task interned to integers.
/// Build it once to validate several plans of the same task.
#[derive(Debug)]
pub struct Validator<'t> {
    domain: &'t Domain,
    problem: &'t Problem,
    /// Object key → (spelling, declared, ancestor type keys incl. `object`).
    objects: IndexMap<String, ObjectInfo, FxBuildHasher>,
    /// Predicate and function keys → spelling (one interner for both).
    symbols: IndexMap<String, String, FxBuildHasher>,
    /// Named type key → declared objects of that type (subtypes included).
    by_type: FxHashMap<String, Vec<ObjId>>,
    init_atoms: FxHashSet<Key>,
    init_fluents: FxHashMap<Key, f64>,
    /// Symbol ids of derived predicates.
    derived: FxHashSet<u32>,
    /// The `:derived` rules by predicate group in evaluation order, with
    /// whether the group is recursive; `Err` names the predicates of a cycle
    /// through a negation.
    groups: Result<Vec<(Vec<&'t crate::Axiom>, bool)>, String>,
}

type ObjId = u32;
/// A ground atom or fluent: symbol id followed by object ids.
type Key = Vec<u32>;
/// A variable binding; `None` marks a quantified variable printed as `?x`.
type Binding<'t> = (&'t Name, Option<ObjId>);

#[derive(Debug)]
struct ObjectInfo {
    name: String,
    declared: bool,
    types: FxHashSet<String>,
}

/// Why a formula could not be evaluated (turned into a [`ValidationError`]).
enum EvalError {
    Unbound(String),
    Undefined(String),
}

struct State {
    atoms: FxHashSet<Key>,
    fluents: FxHashMap<Key, f64>,
}

impl<'t> Validator<'t> {
    /// Interns the task's names; cheap compared with validating a plan.
    pub fn new(domain: &'t Domain, problem: &'t Problem) -> Self {
        let mut v = Validator {
            domain,
            problem,
            objects: IndexMap::default(),
            symbols: IndexMap::default(),
            by_type: FxHashMap::default(),
            init_atoms: FxHashSet::default(),
            init_fluents: FxHashMap::default(),
            derived: FxHashSet::default(),
            groups: Ok(Vec::new()),
        };
        let parents = type_parents(&domain.types);
        for t in domain.constants.iter().chain(&problem.objects) {
            let declared_types: Vec<&Name> = match &t.ty {
                Type::Named(n) => vec![n],
                Type::Either(ns) => ns.iter().collect(),
            };
            let id = v.intern_object(&t.name);
            let info = &mut v.objects[id as usize];
            info.declared = true;
            info.types.insert("object".to_string());
            for n in declared_types {
                ancestors(&n.key(), &parents, &mut info.types);
            }
        }
        for (id, info) in v.objects.values().enumerate() {
            for t in &info.types {
                v.by_type.entry(t.clone()).or_default().push(id as ObjId);
            }
        }
        // Intern every constant and symbol the formulas use, so that
        // evaluation only looks names up.
        for a in &domain.actions {
            if let Some(p) = &a.precondition {
                v.intern_formula(p);
            }
            if let Some(e) = &a.effect {
                v.intern_effect(e);
            }
        }
        for ax in &domain.axioms {
            let id = v.intern_symbol(&ax.predicate);
            v.derived.insert(id);
            v.intern_formula(&ax.body);
        }
        v.groups = match crate::derived_strata(domain) {
            Ok(_) => Ok(rule_groups(domain)),
            Err(cycle) => Err(cycle
                .iter()
                .map(|n| n.as_str())
                .collect::<Vec<_>>()
                .join(", ")),
        };
        v.intern_formula(&problem.goal);
        if let Some(m) = &problem.metric {
            v.intern_num(&m.expr);
        }
        for elem in &problem.init {
            match elem {
                InitElem::Atom(a) => {
                    let key = v.intern_ground(&a.predicate, &a.args);
                    v.init_atoms.insert(key);
                }
                InitElem::Numeric(n) => {
                    let key = v.intern_ground(&n.function.function, &n.function.args);
                    v.init_fluents.insert(key, n.value);
                }
            }
        }
        v
    }

    fn intern_object(&mut self, name: &Name) -> ObjId {
        let entry = self.objects.entry(name.key());
        let id = entry.index();
        entry.or_insert_with(|| ObjectInfo {
            name: name.as_str().to_string(),
            declared: false,
            types: FxHashSet::default(),
        });
        id as ObjId
    }

    fn intern_symbol(&mut self, name: &Name) -> u32 {
        let entry = self.symbols.entry(name.key());
        let id = entry.index();
        entry.or_insert_with(|| name.as_str().to_string());
        id as u32
    }

    /// Interns a symbol applied to terms whose variables are ignored.
    fn intern_ground(&mut self, symbol: &Name, args: &[Term]) -> Key {
        let mut key = vec![self.intern_symbol(symbol)];
        for t in args {
            if let Term::Const(c) = t {
                key.push(self.intern_object(c));
            }
        }
        key
    }

    fn intern_formula(&mut self, f: &Formula) {
        match f {
            Formula::Atom(a) => {
                self.intern_ground(&a.predicate, &a.args);
            }
            Formula::Eq(a, b) => {
                for t in [a, b] {
                    if let Term::Const(c) = t {
                        self.intern_object(c);
                    }
                }
            }
            Formula::Not(g) => self.intern_formula(g),
            Formula::And(gs) | Formula::Or(gs) => gs.iter().for_each(|g| self.intern_formula(g)),
            Formula::Imply(a, b) => {
                self.intern_formula(a);
                self.intern_formula(b);
            }
            Formula::Exists(_, g) | Formula::Forall(_, g) => self.intern_formula(g),
        }
    }

    fn intern_effect(&mut self, e: &Effect) {
        match e {
            Effect::And(es) => es.iter().for_each(|e| self.intern_effect(e)),
            Effect::Add(a) | Effect::Del(a) => {
                self.intern_ground(&a.predicate, &a.args);
            }
            Effect::Forall(_, e) => self.intern_effect(e),
            Effect::When(c, e) => {
                self.intern_formula(c);
                self.intern_effect(e);
            }
            Effect::Increase(f, x) => {
                self.intern_ground(&f.function, &f.args);
                self.intern_num(x);
            }
        }
    }

    fn intern_num(&mut self, x: &NumExpr) {
        if let NumExpr::Function(f) = x {
            self.intern_ground(&f.function, &f.args);
        }
    }

    /// Recomputes the derived atoms of `atoms` from its basic atoms.
    fn settle(&self, atoms: &mut FxHashSet<Key>) -> Result<(), ValidationError> {
        if self.derived.is_empty() {
            return Ok(());
        }
        let groups = self
            .groups
            .as_ref()
            .map_err(|p| ValidationError::NotStratified {
                predicates: p.clone(),
            })?;
        atoms.retain(|k| !self.derived.contains(&k[0]));
        for (rules, recursive) in groups {
            loop {
                let mut changed = false;
                for ax in rules {
                    let mut heads = Vec::new();
                    let mut env: Vec<Binding<'t>> = Vec::new();
                    let head = head_terms(ax);
                    let mut key = Vec::with_capacity(head.len() + 1);
                    self.bindings(&ax.params, &mut env, &mut |env| {
                        self.write_key(&ax.predicate, &head, env, &mut key)?;
                        if !atoms.contains(&key) && self.eval(&ax.body, env, atoms)? {
                            heads.push(key.clone());
                        }
                        Ok(true)
                    })
                    .map_err(|e| {
                        self.eval_error(e, &format!("derived predicate {}", ax.predicate), 0, "")
                    })?;
                    for k in heads {
                        changed |= atoms.insert(k);
                    }
                }
                if !changed || !recursive {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Validates a plan from the problem's initial state.
    pub fn validate(&self, plan: &Plan) -> Result<ValidPlan, ValidationError> {
        let mut state = State {
            atoms: self.init_atoms.clone(),
            fluents: self.init_fluents.clone(),
        };
        self.settle(&mut state.atoms)?;
        let metric_key = self.metric_key();
        let metric_start = metric_key
            .as_ref()
            .map_or(0.0, |k| state.fluents.get(k).copied().unwrap_or(0.0));
        for (i, step) in plan.steps.iter().enumerate() {
            self.apply_step(i + 1, step, &mut state)?;
        }
        let mut env = Vec::new();
        let goal_ok = self
            .eval(&self.problem.goal, &mut env, &state.atoms)
            .map_err(|e| self.eval_error(e, "goal", 0, ""))?;
        if !goal_ok {
            return Err(ValidationError::GoalNotSatisfied {
                steps: plan.steps.len(),
                condition: self.explain(&self.problem.goal, &mut env, &state.atoms),
            });
        }
        let (cost, unit_cost) = match (&self.problem.metric, &metric_key) {
            (None, _) => (plan.steps.len() as f64, true),
            (Some(_), Some(k)) => (
                state.fluents.get(k).copied().unwrap_or(0.0) - metric_start,
                false,
            ),
            (Some(m), None) => match &m.expr {
                NumExpr::Number(n) => (*n, false),
                NumExpr::Function(_) => (0.0, false),
            },
        };
        Ok(ValidPlan {
            cost,
            unit_cost,
            steps: plan.steps.len(),
        })
    }

    /// The ground fluent the metric measures, if it is one.
    fn metric_key(&self) -> Option<Key> {
        match &self.problem.metric.as_ref()?.expr {
            NumExpr::Function(f) => self.ground_key(&f.function, &f.args, &[]).ok(),
            NumExpr::Number(_) => None,
        }
    }

    fn eval_error(
        &self,
        e: EvalError,
        context: &str,
        step: usize,
        action: &str,
    ) -> ValidationError {
        match e {
            EvalError::Unbound(variable) => ValidationError::UnboundVariable {
                context: context.to_string(),
                variable,
            },
            EvalError::Undefined(fluent) => ValidationError::UndefinedFluent {
                step,
                action: action.to_string(),
                fluent,
            },
        }
    }

    fn apply_step(
        &self,
        step: usize,
        ps: &PlanStep,
        state: &mut State,
    ) -> Result<(), ValidationError> {
        let text = ps.to_string();
        let Some(action) = self.domain.actions.iter().find(|a| a.name == ps.action) else {
            return Err(ValidationError::UnknownAction {
                step,
                action: text,
                name: ps.action.as_str().to_string(),
            });
        };
        if action.params.len() != ps.args.len() {
            return Err(ValidationError::WrongArity {
                step,
                action: text,
                name: action.name.as_str().to_string(),
                expected: action.params.len(),
                found: ps.args.len(),
            });
        }
        let mut env: Vec<Binding<'t>> = Vec::with_capacity(action.params.len());
        for (param, arg) in action.params.iter().zip(&ps.args) {
            let Some((id, _, info)) = self.objects.get_full(&arg.key()).filter(|o| o.2.declared)
            else {
                return Err(ValidationError::UnknownObject {
                    step,
                    action: text,
                    object: arg.as_str().to_string(),
                });
            };
            if !has_type(info, &param.ty) {
                return Err(ValidationError::BadArgumentType {
                    step,
                    action: text,
                    parameter: param.name.as_str().to_string(),
                    object: arg.as_str().to_string(),
                    expected: type_text(&param.ty),
                });
            }
            env.push((&param.name, Some(id as ObjId)));
        }
        let context = format!("action {}", action.name);
        if let Some(pre) = &action.precondition {
            let ok = self
                .eval(pre, &mut env, &state.atoms)
                .map_err(|e| self.eval_error(e, &context, step, &text))?;
            if !ok {
                return Err(ValidationError::PreconditionUnsatisfied {
                    step,
                    action: text,
                    condition: self.explain(pre, &mut env, &state.atoms),
                });
            }
        }
        let Some(effect) = &action.effect else {
            return Ok(());
        };
        let mut changes = Changes::default();
        self.collect(effect, &mut env, state, &mut changes)
            .map_err(|e| self.eval_error(e, &context, step, &text))?;
        for d in &changes.dels {
            state.atoms.remove(d);
        }
        for a in changes.adds {
            state.atoms.insert(a);
        }
        self.settle(&mut state.atoms)?;
        let total_cost = self.symbols.get_index_of("total-cost");
        for (key, delta) in changes.increases {
            match state.fluents.get_mut(&key) {
                Some(v) => *v += delta,
                None if key.len() == 1 && Some(key[0] as usize) == total_cost => {
                    state.fluents.insert(key, delta);
                }
                None => {
                    return Err(ValidationError::UndefinedFluent {
                        step,
                        action: text,
                        fluent: self.key_text(&key),
                    });
                }
            }
        }
        Ok(())
    }

    /// Resolves a term to an object id under `env`.
    fn term(&self, t: &Term, env: &[Binding<'t>]) -> Result<Option<ObjId>, EvalError> {
        match t {
            Term::Var(v) => match env.iter().rev().find(|(n, _)| *n == v) {
                Some((_, id)) => Ok(*id),
                None => Err(EvalError::Unbound(v.as_str().to_string())),
            },
            Term::Const(c) => Ok(index_of(&self.objects, c).map(|i| i as ObjId)),
        }
    }

    fn ground_key(
        &self,
        symbol: &Name,
        args: &[Term],
        env: &[Binding<'t>],
    ) -> Result<Key, EvalError> {
        let mut key = Vec::with_capacity(args.len() + 1);
        self.write_key(symbol, args, env, &mut key)?;
        Ok(key)
    }

    /// Writes the key of `symbol` applied to `args` under `env` into `key`
    /// (cleared first).
    fn write_key(
        &self,
        symbol: &Name,
        args: &[Term],
        env: &[Binding<'t>],
        key: &mut Vec<u32>,
    ) -> Result<(), EvalError> {
        key.clear();
        key.push(index_of(&self.symbols, symbol).unwrap_or(usize::MAX) as u32);
        for t in args {
            // Interning in `new` makes every constant known; a quantified
            // variable printed as `?x` never reaches evaluation.
            key.push(self.term(t, env)?.unwrap_or(u32::MAX));
        }
        Ok(())
    }

    /// Whether the ground atom `a` under `env` is in `atoms`, without
    /// allocating a key for atoms of up to 7 arguments.
    fn holds(
        &self,
        a: &Atom,
        env: &[Binding<'t>],
        atoms: &FxHashSet<Key>,
    ) -> Result<bool, EvalError> {
        const MAX: usize = 8;
        if a.args.len() >= MAX {
            return Ok(atoms.contains(&self.ground_key(&a.predicate, &a.args, env)?));
        }
        let mut buf = [0u32; MAX];
        buf[0] = index_of(&self.symbols, &a.predicate).unwrap_or(usize::MAX) as u32;
        for (slot, t) in buf[1..].iter_mut().zip(&a.args) {
            *slot = self.term(t, env)?.unwrap_or(u32::MAX);
        }
        Ok(atoms.contains(&buf[..=a.args.len()]))
    }

    fn eval(
        &self,
        f: &'t Formula,
        env: &mut Vec<Binding<'t>>,
        atoms: &FxHashSet<Key>,
    ) -> Result<bool, EvalError> {
        Ok(match f {
            Formula::Atom(a) => self.holds(a, env, atoms)?,
            Formula::Eq(a, b) => self.term(a, env)? == self.term(b, env)?,
            Formula::Not(g) => !self.eval(g, env, atoms)?,
            Formula::And(gs) => {
                for g in gs {
                    if !self.eval(g, env, atoms)? {
                        return Ok(false);
                    }
                }
                true
            }
            Formula::Or(gs) => {
                for g in gs {
                    if self.eval(g, env, atoms)? {
                        return Ok(true);
                    }
                }
                false
            }
            Formula::Imply(a, b) => !self.eval(a, env, atoms)? || self.eval(b, env, atoms)?,
            Formula::Exists(vars, g) => {
                let mut found = false;
                self.bindings(vars, env, &mut |env| {
                    found = self.eval(g, env, atoms)?;
                    Ok(!found)
                })?;
                found
            }
            Formula::Forall(vars, g) => {
                let mut all = true;
                self.bindings(vars, env, &mut |env| {
                    all = self.eval(g, env, atoms)?;
                    Ok(all)
                })?;
                all
            }
        })
    }

    /// Calls `visit` for every binding of `vars` to objects of their types,
    /// until it returns `false`.
    fn bindings(
        &self,
        vars: &'t [Typed],
        env: &mut Vec<Binding<'t>>,
        visit: &mut dyn FnMut(&mut Vec<Binding<'t>>) -> Result<bool, EvalError>,
    ) -> Result<bool, EvalError> {
        let Some((first, rest)) = vars.split_first() else {
            return visit(env);
        };
        for &id in self.objects_of(&first.ty).iter() {
            env.push((&first.name, Some(id)));
            let go_on = self.bindings(rest, env, visit);
            env.pop();
            if !go_on? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    fn objects_of(&self, ty: &Type) -> std::borrow::Cow<'_, [ObjId]> {
        use std::borrow::Cow;
        match ty {
            Type::Named(n) => Cow::Borrowed(
                match lowercase(n) {
                    Some(k) => self.by_type.get(k),
                    None => self.by_type.get(&n.key()),
                }
                .map_or(&[][..], Vec::as_slice),
            ),
            Type::Either(ns) => {
                let mut ids: Vec<ObjId> = ns
                    .iter()
                    .filter_map(|n| self.by_type.get(&n.key()))
                    .flatten()
                    .copied()
                    .collect();
                ids.sort_unstable();
                ids.dedup();
                Cow::Owned(ids)
            }
        }
    }

    /// The smallest failing part of a formula that evaluates to false, as
    /// ground PDDL: descends into `and`, `forall` instances and `imply`
    /// consequents; prints `or` and `exists` whole.
    fn explain(
        &self,
        f: &'t Formula,
        env: &mut Vec<Binding<'t>>,
        atoms: &FxHashSet<Key>,
    ) -> String {
        match f {
            Formula::And(gs) => {
                for g in gs {
                    if matches!(self.eval(g, env, atoms), Ok(false)) {
                        return self.explain(g, env, atoms);
                    }
                }
            }
            Formula::Imply(_, b) => return self.explain(b, env, atoms),
            Formula::Forall(vars, g) => {
                let mut failing = None;
                let _ = self.bindings(vars, env, &mut |env| {
                    if self.eval(g, env, atoms)? {
                        return Ok(true);
                    }
                    failing = Some(self.explain(g, env, atoms));
                    Ok(false)
                });
                if let Some(text) = failing {
                    return text;
                }
            }
            _ => {}
        }
        let mut out = String::new();
        self.print_formula(f, env, &mut out);
        out
    }

    fn print_term(&self, t: &Term, env: &[Binding<'t>], out: &mut String) {
        match self.term(t, env) {
            Ok(Some(id)) => out.push_str(&self.objects[id as usize].name),
            _ => {
                if matches!(t, Term::Var(_)) {
                    out.push('?');
                }
                out.push_str(t.name().as_str());
            }
        }
    }

    fn print_atom(&self, a: &Atom, env: &[Binding<'t>], out: &mut String) {
        out.push('(');
        out.push_str(a.predicate.as_str());
        for t in &a.args {
            out.push(' ');
            self.print_term(t, env, out);
        }
        out.push(')');
    }

    fn print_formula(&self, f: &'t Formula, env: &mut Vec<Binding<'t>>, out: &mut String) {
        match f {
            Formula::Atom(a) => self.print_atom(a, env, out),
            Formula::Eq(a, b) => {
                out.push_str("(= ");
                self.print_term(a, env, out);
                out.push(' ');
                self.print_term(b, env, out);
                out.push(')');
            }
            Formula::Not(g) => {
                out.push_str("(not ");
                self.print_formula(g, env, out);
                out.push(')');
            }
            Formula::And(gs) | Formula::Or(gs) => {
                out.push_str(if matches!(f, Formula::And(_)) {
                    "(and"
                } else {
                    "(or"
                });
                for g in gs {
                    out.push(' ');
                    self.print_formula(g, env, out);
                }
                out.push(')');
            }
            Formula::Imply(a, b) => {
                out.push_str("(imply ");
                self.print_formula(a, env, out);
                out.push(' ');
                self.print_formula(b, env, out);
                out.push(')');
            }
            Formula::Exists(vars, g) | Formula::Forall(vars, g) => {
                let word = if matches!(f, Formula::Exists(..)) {
                    "exists"
                } else {
                    "forall"
                };
                let _ = write!(out, "({word} (");
                for (i, v) in vars.iter().enumerate() {
                    if i > 0 {
                        out.push(' ');
                    }
                    let _ = write!(out, "?{} - {}", v.name, type_text(&v.ty));
                    env.push((&v.name, None));
                }
                out.push_str(") ");
                self.print_formula(g, env, out);
                env.truncate(env.len() - vars.len());
                out.push(')');
            }
        }
    }

    fn key_text(&self, key: &Key) -> String {
        let mut out = String::from("(");
        if let Some((_, spelling)) = key
            .first()
            .and_then(|&s| self.symbols.get_index(s as usize))
        {
            out.push_str(spelling);
        }
        for &o in &key[1..] {
            out.push(' ');
            if let Some((_, info)) = self.objects.get_index(o as usize) {
                out.push_str(&info.name);
            }
        }
        out.push(')');
        out
    }

    fn fluent(
        &self,
        f: &FunctionTerm,
        env: &[Binding<'t>],
        state: &State,
    ) -> Result<f64, EvalError> {
        let key = self.ground_key(&f.function, &f.args, env)?;
        state
            .fluents
            .get(&key)
            .copied()
            .ok_or_else(|| EvalError::Undefined(self.key_text(&key)))
    }

    fn collect(
        &self,
        e: &'t Effect,
        env: &mut Vec<Binding<'t>>,
        state: &State,
        changes: &mut Changes,
    ) -> Result<(), EvalError> {
        match e {
            Effect::And(es) => {
                for e in es {
                    self.collect(e, env, state, changes)?;
                }
            }
            Effect::Add(a) => changes
                .adds
                .push(self.ground_key(&a.predicate, &a.args, env)?),
            Effect::Del(a) => changes
                .dels
                .push(self.ground_key(&a.predicate, &a.args, env)?),
            Effect::Forall(vars, body) => {
                self.bindings(vars, env, &mut |env| {
                    self.collect(body, env, state, changes)?;
                    Ok(true)
                })?;
            }
            Effect::When(cond, body) => {
                if self.eval(cond, env, &state.atoms)? {
                    self.collect(body, env, state, changes)?;
                }
            }
            Effect::Increase(target, amount) => {
                let delta = match amount {
                    NumExpr::Number(n) => *n,
                    NumExpr::Function(f) => self.fluent(f, env, state)?,
                };
                let key = self.ground_key(&target.function, &target.args, env)?;
                changes.increases.push((key, delta));
            }
        }
        Ok(())
    }
}

#[derive(Default)]
struct Changes {
    adds: Vec<Key>,
    dels: Vec<Key>,
    increases: Vec<(Key, f64)>,
}

/// Type key → its declared supertypes' keys.
/// The derived predicates a formula mentions (any polarity).
fn mentioned<'a>(f: &'a Formula, out: &mut Vec<&'a Name>) {
    match f {
        Formula::Atom(a) => out.push(&a.predicate),
        Formula::Eq(..) => {}
        Formula::Not(g) | Formula::Exists(_, g) | Formula::Forall(_, g) => mentioned(g, out),
        Formula::And(gs) | Formula::Or(gs) => gs.iter().for_each(|g| mentioned(g, out)),
        Formula::Imply(a, b) => {
            mentioned(a, out);
            mentioned(b, out);
        }
    }
}

/// The rules of a stratified domain grouped by predicates that depend on
/// each other, groups in dependency order, each with whether it is recursive.
fn rule_groups(domain: &Domain) -> Vec<(Vec<&crate::Axiom>, bool)> {
    let mut preds: Vec<&Name> = Vec::new();
    for a in &domain.axioms {
        if !preds.contains(&&a.predicate) {
            preds.push(&a.predicate);
        }
    }
    let n = preds.len();
    let mut reach = vec![vec![false; n]; n];
    for a in &domain.axioms {
        let Some(i) = preds.iter().position(|p| *p == &a.predicate) else {
            continue;
        };
        let mut used = Vec::new();
        mentioned(&a.body, &mut used);
        for q in used {
            if let Some(j) = preds.iter().position(|p| *p == q) {
                reach[i][j] = true;
            }
        }
    }
    for k in 0..n {
        let row_k = reach[k].clone();
        for row in reach.iter_mut().filter(|row| row[k]) {
            for (x, &y) in row.iter_mut().zip(&row_k) {
                *x |= y;
            }
        }
    }
    let same = |i: usize, j: usize| i == j || (reach[i][j] && reach[j][i]);
    let mut done = vec![false; n];
    let mut out = Vec::new();
    while let Some(i) =
        (0..n).find(|&i| !done[i] && (0..n).all(|j| !reach[i][j] || same(i, j) || done[j]))
    {
        let members: Vec<usize> = (0..n).filter(|&j| same(i, j)).collect();
        let recursive = members.len() > 1 || reach[i][i];
        for &j in &members {
            done[j] = true;
        }
        let rules = domain
            .axioms
            .iter()
            .filter(|a| members.iter().any(|&j| preds[j] == &a.predicate))
            .collect();
        out.push((rules, recursive));
    }
    out
}

/// The text of `name` when it is already lowercase (its key, without
/// allocating one).
fn lowercase(name: &Name) -> Option<&str> {
    let t = name.as_str();
    (!t.bytes().any(|b| b.is_ascii_uppercase())).then_some(t)
}

/// The index of `name`'s key in an interner keyed by lowercase text.
fn index_of<V>(map: &IndexMap<String, V, FxBuildHasher>, name: &Name) -> Option<usize> {
    match lowercase(name) {
        Some(k) => map.get_index_of(k),
        None => map.get_index_of(&name.key()),
    }
}

/// The head of a `:derived` rule as terms (its variables).
fn head_terms(ax: &crate::Axiom) -> Vec<Term> {
    ax.params
        .iter()
        .map(|p| Term::Var(p.name.clone()))
        .collect()
}

fn type_parents(types: &[Typed]) -> FxHashMap<String, Vec<String>> {
    let mut parents: FxHashMap<String, Vec<String>> = FxHashMap::default();
    for t in types {
        let ps = parents.entry(t.name.key()).or_default();
        match &t.ty {
            Type::Named(n) => ps.push(n.key()),
            Type::Either(ns) => ps.extend(ns.iter().map(Name::key)),
        }
    }
    parents
}

/// Adds `ty` and all its ancestors to `out` (cycles in bad input terminate).
fn ancestors(ty: &str, parents: &FxHashMap<String, Vec<String>>, out: &mut FxHashSet<String>) {
    if !out.insert(ty.to_string()) {
        return;
    }
    for p in parents.get(ty).into_iter().flatten() {
        ancestors(p, parents, out);
    }
}

fn has_type(info: &ObjectInfo, ty: &Type) -> bool {
    match ty {
        Type::Named(n) => info.types.contains(&n.key()),
        Type::Either(ns) => ns.iter().any(|n| info.types.contains(&n.key())),
    }
}

fn type_text(ty: &Type) -> String {
    match ty {
        Type::Named(n) => n.as_str().to_string(),
        Type::Either(ns) => {
            let mut s = String::from("(either");
            for n in ns {
                s.push(' ');
                s.push_str(n.as_str());
            }
            s.push(')');
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Action, InitElem, Metric, NumericFact, Optimization};

    fn term(s: &str) -> Term {
        match s.strip_prefix('?') {
            Some(v) => Term::Var(Name::new(v)),
            None => Term::Const(Name::new(s)),
        }
    }
    fn atom(p: &str, args: &[&str]) -> Atom {
        Atom {
            predicate: Name::new(p),
            args: args.iter().map(|a| term(a)).collect(),
        }
    }
    fn fa(p: &str, args: &[&str]) -> Formula {
        Formula::Atom(atom(p, args))
    }
    fn ty(s: &str) -> Type {
        Type::Named(Name::new(s))
    }
    fn typed(name: &str, t: &str) -> Typed {
        Typed::new(name, ty(t))
    }
    fn fterm(f: &str, args: &[&str]) -> FunctionTerm {
        FunctionTerm {
            function: Name::new(f),
            args: args.iter().map(|a| term(a)).collect(),
        }
    }
    fn action(name: &str, params: &[(&str, &str)], pre: Formula, eff: Effect) -> Action {
        Action {
            name: Name::new(name),
            params: params.iter().map(|(n, t)| typed(n, t)).collect(),
            precondition: Some(pre),
            effect: Some(eff),
        }
    }
    fn domain(types: &[(&str, &str)], actions: Vec<Action>) -> Domain {
        Domain {
            name: Name::new("d"),
            requirements: Vec::new(),
            types: types.iter().map(|(n, t)| typed(n, t)).collect(),
            constants: vec![typed("depot", "place")],
            predicates: Vec::new(),
            functions: Vec::new(),
            axioms: Vec::new(),
            actions,
        }
    }
    fn problem(objects: &[(&str, &str)], init: &[Atom], goal: Formula) -> Problem {
        Problem {
            name: Name::new("p"),
            domain: Name::new("d"),
            requirements: Vec::new(),
            objects: objects.iter().map(|(n, t)| typed(n, t)).collect(),
            init: init.iter().cloned().map(InitElem::Atom).collect(),
            goal,
            metric: None,
        }
    }
    fn plan(text: &str) -> Plan {
        Plan::parse_ipc(text).unwrap()
    }

    /// A small logistics-like task: vehicles (cars, boats) move between places.
    fn transport() -> (Domain, Problem) {
        let drive = action(
            "drive",
            &[("v", "car"), ("from", "place"), ("to", "place")],
            Formula::And(vec![
                fa("at", &["?v", "?from"]),
                Formula::Not(Box::new(Formula::Eq(term("?from"), term("?to")))),
                Formula::Not(Box::new(fa("blocked", &["?to"]))),
            ]),
            Effect::And(vec![
                Effect::Del(atom("at", &["?v", "?from"])),
                Effect::Add(atom("at", &["?v", "?to"])),
                Effect::Increase(
                    fterm("total-cost", &[]),
                    NumExpr::Function(fterm("dist", &["?from", "?to"])),
                ),
            ]),
        );
        // Any vehicle (subtypes of vehicle) may wait; a wait deletes and adds
        // the same atom, which must stay true.
        let wait = action(
            "wait",
            &[("v", "vehicle"), ("p", "place")],
            fa("at", &["?v", "?p"]),
            Effect::And(vec![
                Effect::Add(atom("at", &["?v", "?p"])),
                Effect::Del(atom("at", &["?v", "?p"])),
                Effect::Increase(fterm("total-cost", &[]), NumExpr::Number(1.0)),
            ]),
        );
        // Conditional effects read the state before the action: a switch
        // that flips `lit` once, not twice.
        let toggle = Action {
            name: Name::new("toggle"),
            params: vec![Typed::new(
                "v",
                Type::Either(vec![Name::new("boat"), Name::new("car")]),
            )],
            precondition: None,
            effect: Some(Effect::And(vec![
                Effect::When(fa("lit", &[]), Box::new(Effect::Del(atom("lit", &[])))),
                Effect::When(
                    Formula::Not(Box::new(fa("lit", &[]))),
                    Box::new(Effect::Add(atom("lit", &[]))),
                ),
            ])),
        };
        // Ship every car at ?p: forall effect, forall precondition over a type.
        let ship = action(
            "ship",
            &[("p", "place")],
            Formula::Forall(
                vec![typed("c", "car")],
                Box::new(Formula::Imply(
                    Box::new(fa("at", &["?c", "?p"])),
                    Box::new(fa("ready", &["?c"])),
                )),
            ),
            Effect::Forall(
                vec![typed("c", "car")],
                Box::new(Effect::When(
                    fa("at", &["?c", "?p"]),
                    Box::new(Effect::Add(atom("shipped", &["?c"]))),
                )),
            ),
        );
        let d = domain(
            &[
                ("car", "vehicle"),
                ("boat", "vehicle"),
                ("vehicle", "object"),
                ("place", "object"),
            ],
            vec![drive, wait, toggle, ship],
        );
        let mut p = problem(
            &[
                ("c1", "car"),
                ("c2", "car"),
                ("b1", "boat"),
                ("a", "place"),
                ("b", "place"),
            ],
            &[
                atom("at", &["c1", "a"]),
                atom("at", &["c2", "depot"]),
                atom("at", &["b1", "a"]),
                atom("ready", &["c1"]),
            ],
            Formula::And(vec![fa("at", &["c1", "b"]), fa("at", &["c2", "depot"])]),
        );
        for (from, to, d) in [
            ("a", "b", 5.0),
            ("b", "a", 5.0),
            ("a", "depot", 2.0),
            ("depot", "b", 2.0),
        ] {
            p.init.push(InitElem::Numeric(NumericFact {
                function: fterm("dist", &[from, to]),
                value: d,
            }));
        }
        p.init.push(InitElem::Numeric(NumericFact {
            function: fterm("total-cost", &[]),
            value: 0.0,
        }));
        p.metric = Some(Metric {
            optimization: Optimization::Minimize,
            expr: NumExpr::Function(fterm("total-cost", &[])),
        });
        (d, p)
    }

    #[test]
    fn accepts_a_plan_and_sums_function_costs() {
        let (d, p) = transport();
        let ok = validate_plan(&d, &p, &plan("(drive c1 a depot)\n(drive c1 depot b)\n")).unwrap();
        assert_eq!(
            ok,
            ValidPlan {
                cost: 4.0,
                unit_cost: false,
                steps: 2
            }
        );
        let ok = validate_plan(&d, &p, &plan("(DRIVE C1 A B)\n(wait b1 a)\n")).unwrap();
        assert_eq!(ok.cost, 6.0);
        assert_eq!(ok.to_string(), "plan valid: 2 steps, cost 6 (general cost)");
    }

    #[test]
    fn without_metric_the_cost_is_the_step_count() {
        let (d, mut p) = transport();
        p.metric = None;
        let ok = validate_plan(
            &d,
            &p,
            &plan("(drive c1 a depot)\n(wait c1 depot)\n(drive c1 depot b)"),
        )
        .unwrap();
        assert_eq!(
            ok,
            ValidPlan {
                cost: 3.0,
                unit_cost: true,
                steps: 3
            }
        );
    }

    #[test]
    fn names_match_whatever_their_case_in_axioms_quantifiers_and_steps() {
        // Lowercase names take the look-up without a key; mixed-case ones
        // (in the domain, the problem and the plan) must find the same ids.
        let domain = crate::parse_domain(
            "(define (domain Lamps) (:requirements :typing :derived-predicates)
               (:types Lamp)
               (:predicates (On ?l - Lamp) (lit ?l - lamp) (all-lit))
               (:derived (LIT ?l - LAMP) (on ?l))
               (:derived (All-Lit) (forall (?l - lamp) (Lit ?l)))
               (:action switch :parameters (?l - LAMP) :precondition (not (ON ?l))
                 :effect (on ?l)))",
        )
        .unwrap();
        let problem = crate::parse_problem(
            "(define (problem p) (:domain lamps) (:objects A b - lamp) (:init (ON a))
               (:goal (ALL-LIT)))",
        )
        .unwrap();
        let v = Validator::new(&domain, &problem);
        assert_eq!(v.validate(&plan("(SWITCH B)\n")).unwrap().steps, 1);
        assert!(matches!(
            v.validate(&plan("(switch a)\n")),
            Err(ValidationError::PreconditionUnsatisfied { step: 1, .. })
        ));
        assert!(matches!(
            v.validate(&plan("")),
            Err(ValidationError::GoalNotSatisfied { .. })
        ));
    }

    #[test]
    fn delete_then_add_keeps_the_atom() {
        let (d, p) = transport();
        // `wait` deletes and adds (at c1 a); drive from a must still work.
        validate_plan(&d, &p, &plan("(wait c1 a)\n(drive c1 a b)")).unwrap();
    }

    #[test]
    fn conditional_effects_read_the_state_before_the_action() {
        let (d, mut p) = transport();
        p.goal = fa("lit", &[]);
        validate_plan(&d, &p, &plan("(drive c1 a b)\n(toggle b1)")).unwrap();
        let e = validate_plan(&d, &p, &plan("(toggle b1)\n(toggle c1)")).unwrap_err();
        assert_eq!(
            e,
            ValidationError::GoalNotSatisfied {
                steps: 2,
                condition: "(lit)".into()
            }
        );
    }

    #[test]
    fn subtypes_and_either_types_are_checked() {
        let (d, p) = transport();
        // b1 is a boat: a vehicle but not a car.
        let e = validate_plan(&d, &p, &plan("(drive b1 a b)")).unwrap_err();
        assert_eq!(
            e,
            ValidationError::BadArgumentType {
                step: 1,
                action: "(drive b1 a b)".into(),
                parameter: "v".into(),
                object: "b1".into(),
                expected: "car".into(),
            }
        );
        // A place is not in (either boat car).
        let e = validate_plan(&d, &p, &plan("(toggle a)")).unwrap_err();
        assert!(
            matches!(&e, ValidationError::BadArgumentType { expected, .. } if expected == "(either boat car)"),
            "{e}"
        );
        // Domain constants are objects too.
        validate_plan(
            &d,
            &p,
            &plan("(drive c1 a depot)\n(wait c1 depot)\n(drive c1 depot b)"),
        )
        .unwrap();
    }

    #[test]
    fn reports_the_first_failing_step_and_ground_condition() {
        let (d, p) = transport();
        let e = validate_plan(&d, &p, &plan("(drive c1 a b)\n(drive c1 a depot)")).unwrap_err();
        assert_eq!(
            e,
            ValidationError::PreconditionUnsatisfied {
                step: 2,
                action: "(drive c1 a depot)".into(),
                condition: "(at c1 a)".into(),
            }
        );
        let e = validate_plan(&d, &p, &plan("(drive c1 a a)")).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("precondition not satisfied: (not (= a a))"),
            "{e}"
        );
        let e = validate_plan(&d, &p, &plan("(drive c1 a depot)")).unwrap_err();
        assert_eq!(e.to_string(), "goal not satisfied after 1 steps: (at c1 b)");
    }

    #[test]
    fn forall_precondition_reports_the_failing_instance() {
        let (d, p) = transport();
        // At a only c1 is there and ready; at depot c2 is there and not ready.
        validate_plan(&d, &p, &plan("(ship a)\n(drive c1 a b)")).unwrap();
        let e = validate_plan(&d, &p, &plan("(ship depot)")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "step 1 (ship depot): precondition not satisfied: (ready c2)"
        );
    }

    #[test]
    fn forall_effects_apply_to_every_matching_object() {
        let (d, mut p) = transport();
        p.goal = Formula::And(vec![
            fa("shipped", &["c1"]),
            Formula::Not(Box::new(fa("shipped", &["c2"]))),
        ]);
        validate_plan(&d, &p, &plan("(ship a)")).unwrap();
        p.goal = fa("shipped", &["c2"]);
        let e = validate_plan(&d, &p, &plan("(ship a)")).unwrap_err();
        assert!(matches!(e, ValidationError::GoalNotSatisfied { .. }), "{e}");
    }

    #[test]
    fn rejects_unknown_actions_objects_and_wrong_arity() {
        let (d, p) = transport();
        let e = validate_plan(&d, &p, &plan("(drive c1 a depot)\n(fly c1 a b)")).unwrap_err();
        assert_eq!(
            e,
            ValidationError::UnknownAction {
                step: 2,
                action: "(fly c1 a b)".into(),
                name: "fly".into()
            }
        );
        let e = validate_plan(&d, &p, &plan("(drive c1 a)")).unwrap_err();
        assert!(
            matches!(
                e,
                ValidationError::WrongArity {
                    step: 1,
                    expected: 3,
                    found: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = validate_plan(&d, &p, &plan("(drive c9 a b)")).unwrap_err();
        assert!(
            matches!(&e, ValidationError::UnknownObject { object, .. } if object == "c9"),
            "{e}"
        );
    }

    #[test]
    fn undefined_cost_fluent_is_an_error() {
        let (d, p) = transport();
        // No (dist b depot) in init.
        let e = validate_plan(&d, &p, &plan("(drive c1 a b)\n(drive c1 b depot)")).unwrap_err();
        assert_eq!(
            e,
            ValidationError::UndefinedFluent {
                step: 2,
                action: "(drive c1 b depot)".into(),
                fluent: "(dist b depot)".into(),
            }
        );
    }

    #[test]
    fn quantified_or_and_exists_print_whole_with_variables() {
        let (mut d, p) = transport();
        d.actions[1].precondition = Some(Formula::Exists(
            vec![typed("q", "place")],
            Box::new(Formula::And(vec![
                fa("at", &["?v", "?q"]),
                fa("blocked", &["?q"]),
            ])),
        ));
        let e = validate_plan(&d, &p, &plan("(wait c1 a)")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "step 1 (wait c1 a): precondition not satisfied: (exists (?q - place) (and (at c1 ?q) (blocked ?q)))"
        );
    }
}
