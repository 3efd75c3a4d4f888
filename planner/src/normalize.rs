//! Normalization of the PDDL AST for grounding: objects and typed domains
//! (subtypes and `either`), predicates with their static flag, and formulas
//! and effects with variables turned into slot indices, in negation normal
//! form (`imply` rewritten, `not` pushed down to atoms and equalities).

use indexmap::IndexMap;
use momagraph_pddl::{
    Action, Atom, Domain, Effect, Formula, FunctionTerm, Name, NumExpr, Problem, Term, Type, Typed,
};

use crate::error::PlannerError;

/// A term after normalization: a variable slot or an object id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arg {
    /// A variable slot in the binding array.
    Var(u32),
    /// An object id.
    Obj(u32),
}

/// A lifted atom with normalized arguments.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct LAtom {
    /// The predicate id.
    pub pred: u32,
    /// The arguments.
    pub args: Vec<Arg>,
}

/// A lifted formula in negation normal form.
#[derive(Debug, Clone, PartialEq)]
pub enum LForm {
    /// An atom, positive (`true`) or negated.
    Atom(LAtom, bool),
    /// An equality, positive or negated.
    Eq(Arg, Arg, bool),
    /// A conjunction.
    And(Vec<LForm>),
    /// A disjunction.
    Or(Vec<LForm>),
    /// Universal quantification over the slots with their object domains.
    Forall(Vec<(u32, u32)>, Box<LForm>),
    /// Existential quantification over the slots with their object domains.
    Exists(Vec<(u32, u32)>, Box<LForm>),
}

/// A lifted effect.
#[derive(Debug, Clone, PartialEq)]
pub enum LEffect {
    /// Conjunction.
    And(Vec<LEffect>),
    /// Atom made true.
    Add(LAtom),
    /// Atom made false.
    Del(LAtom),
    /// Universal effect over the slots with their domains.
    Forall(Vec<(u32, u32)>, Box<LEffect>),
    /// Conditional effect.
    When(LForm, Box<LEffect>),
    /// Cost increase: constant or a static numeric fact.
    Cost(LCost),
}

/// The amount of a `(increase (total-cost) ...)` effect.
#[derive(Debug, Clone, PartialEq)]
pub enum LCost {
    /// A constant.
    Const(f64),
    /// A numeric fact `(f args)` looked up in `:init`.
    Fact(u32, Vec<Arg>),
}

/// An action schema after normalization.
#[derive(Debug, Clone)]
pub struct LAction {
    /// The schema's name.
    pub name: Name,
    /// Parameter domains (type-domain ids), one per parameter slot.
    pub params: Vec<u32>,
    /// Number of slots in the binding array (parameters + quantified vars).
    pub num_slots: usize,
    /// Precondition in NNF.
    pub pre: LForm,
    /// Effect.
    pub eff: LEffect,
}

/// Objects, types, predicates and functions of a task.
#[derive(Debug, Clone)]
pub struct Symbols {
    /// Object names, indexed by object id.
    pub objects: Vec<Name>,
    /// Object ids by name.
    pub object_ids: IndexMap<Name, u32>,
    /// Each object's declared types (more than one for `either`).
    pub object_types: Vec<Vec<Name>>,
    /// Predicate names, indexed by predicate id.
    pub predicates: Vec<Name>,
    /// Predicate ids by name.
    pub predicate_ids: IndexMap<Name, u32>,
    /// Predicate arities.
    pub arity: Vec<usize>,
    /// Whether a predicate appears in no effect (its truth never changes).
    pub is_static: Vec<bool>,
    /// Function names by id.
    pub functions: IndexMap<Name, usize>,
    /// Type domains: the objects of each distinct type expression, sorted.
    pub domains: Vec<Vec<u32>>,
    /// Membership tables for `domains`.
    pub domain_member: Vec<Vec<bool>>,
    domain_ids: IndexMap<Vec<Name>, u32>,
    /// Supertypes (transitive, including itself and `object`) of each type.
    ancestors: IndexMap<Name, Vec<Name>>,
    /// Which objects type domains may contain.
    pub object_allowed: Vec<bool>,
}

impl Symbols {
    /// Builds the tables; `allowed`, when given, restricts every type domain
    /// to those objects (used by focused grounding).
    pub fn new(
        domain: &Domain,
        problem: &Problem,
        allowed: Option<&[bool]>,
    ) -> Result<Symbols, PlannerError> {
        let mut parents: IndexMap<Name, Vec<Name>> = IndexMap::new();
        parents.insert(Name::new("object"), Vec::new());
        for t in &domain.types {
            let sup = match &t.ty {
                Type::Named(n) => vec![n.clone()],
                Type::Either(ns) => ns.clone(),
            };
            parents.entry(t.name.clone()).or_default().extend(sup);
        }
        let mut ancestors = IndexMap::new();
        for t in parents.keys() {
            let mut seen = vec![t.clone()];
            let mut i = 0;
            while i < seen.len() {
                if let Some(ps) = parents.get(&seen[i]) {
                    for p in ps {
                        if !seen.contains(p) {
                            seen.push(p.clone());
                        }
                    }
                }
                i += 1;
            }
            if !seen.iter().any(|n| n.is("object")) {
                seen.push(Name::new("object"));
            }
            ancestors.insert(t.clone(), seen);
        }
        let mut s = Symbols {
            objects: Vec::new(),
            object_ids: IndexMap::new(),
            object_types: Vec::new(),
            predicates: Vec::new(),
            predicate_ids: IndexMap::new(),
            arity: Vec::new(),
            is_static: Vec::new(),
            functions: IndexMap::new(),
            domains: Vec::new(),
            domain_member: Vec::new(),
            domain_ids: IndexMap::new(),
            ancestors,
            object_allowed: Vec::new(),
        };
        for o in domain.constants.iter().chain(&problem.objects) {
            let tys = match &o.ty {
                Type::Named(n) => vec![n.clone()],
                Type::Either(ns) => ns.clone(),
            };
            for t in &tys {
                if !s.ancestors.contains_key(t) {
                    return Err(PlannerError::Undeclared {
                        kind: "type",
                        name: t.to_string(),
                        span: t.span,
                    });
                }
            }
            if let Some(&id) = s.object_ids.get(&o.name) {
                s.object_types[id as usize].extend(tys);
            } else {
                s.object_ids.insert(o.name.clone(), s.objects.len() as u32);
                s.objects.push(o.name.clone());
                s.object_types.push(tys);
            }
        }
        if let Some(allowed) = allowed {
            s.object_allowed = allowed.to_vec();
        } else {
            s.object_allowed = vec![true; s.objects.len()];
        }
        for p in &domain.predicates {
            if s.predicate_ids.contains_key(&p.name) {
                continue;
            }
            s.predicate_ids
                .insert(p.name.clone(), s.predicates.len() as u32);
            s.predicates.push(p.name.clone());
            s.arity.push(p.params.len());
            s.is_static.push(true);
        }
        for f in &domain.functions {
            let n = s.functions.len();
            s.functions.entry(f.name.clone()).or_insert(n);
        }
        for a in &domain.actions {
            if let Some(e) = &a.effect {
                s.mark_fluents(e);
            }
        }
        // Derived predicates change with the facts their rules read.
        for ax in &domain.axioms {
            if let Some(&p) = s.predicate_ids.get(&ax.predicate) {
                s.is_static[p as usize] = false;
            }
        }
        Ok(s)
    }

    fn mark_fluents(&mut self, e: &Effect) {
        match e {
            Effect::And(es) => es.iter().for_each(|e| self.mark_fluents(e)),
            Effect::Add(a) | Effect::Del(a) => {
                if let Some(&p) = self.predicate_ids.get(&a.predicate) {
                    self.is_static[p as usize] = false;
                }
            }
            Effect::Forall(_, e) | Effect::When(_, e) => self.mark_fluents(e),
            Effect::Increase(..) => {}
        }
    }

    /// The domain id of a type expression (created on first use).
    pub fn domain_of(&mut self, ty: &Type) -> Result<u32, PlannerError> {
        let mut names = match ty {
            Type::Named(n) => vec![n.clone()],
            Type::Either(ns) => ns.clone(),
        };
        names.sort();
        names.dedup();
        if let Some(&d) = self.domain_ids.get(&names) {
            return Ok(d);
        }
        for n in &names {
            if !self.ancestors.contains_key(n) {
                return Err(PlannerError::Undeclared {
                    kind: "type",
                    name: n.to_string(),
                    span: n.span,
                });
            }
        }
        let mut member = vec![false; self.objects.len()];
        let mut objs = Vec::new();
        for (o, tys) in self.object_types.iter().enumerate() {
            if !self.object_allowed[o] {
                continue;
            }
            let ok = tys.iter().any(|t| {
                self.ancestors
                    .get(t)
                    .is_some_and(|anc| anc.iter().any(|a| names.contains(a)))
            });
            if ok {
                member[o] = true;
                objs.push(o as u32);
            }
        }
        let id = self.domains.len() as u32;
        self.domains.push(objs);
        self.domain_member.push(member);
        self.domain_ids.insert(names, id);
        Ok(id)
    }

    /// The predicate id of an atom, checking its arity.
    fn pred_of(&self, a: &Atom) -> Result<u32, PlannerError> {
        let p = *self
            .predicate_ids
            .get(&a.predicate)
            .ok_or_else(|| PlannerError::Undeclared {
                kind: "predicate",
                name: a.predicate.to_string(),
                span: a.predicate.span,
            })?;
        if self.arity[p as usize] != a.args.len() {
            return Err(PlannerError::Arity {
                name: a.predicate.to_string(),
                expected: self.arity[p as usize],
                found: a.args.len(),
                span: a.predicate.span,
            });
        }
        Ok(p)
    }

    /// The object id of a constant.
    pub fn object(&self, n: &Name) -> Result<u32, PlannerError> {
        self.object_ids
            .get(n)
            .copied()
            .ok_or_else(|| PlannerError::Undeclared {
                kind: "object",
                name: n.to_string(),
                span: n.span,
            })
    }
}

/// Variable scopes while normalizing one action or the goal.
struct Scope {
    vars: Vec<(Name, u32)>,
    next: u32,
}

impl Scope {
    fn lookup(&self, n: &Name) -> Option<u32> {
        self.vars
            .iter()
            .rev()
            .find(|(v, _)| v == n)
            .map(|(_, s)| *s)
    }
    fn push(&mut self, n: &Name) -> u32 {
        let s = self.next;
        self.next += 1;
        self.vars.push((n.clone(), s));
        s
    }
}

/// Normalizes formulas and effects of one scope.
pub struct Normalizer<'a> {
    /// The symbol tables (type domains are created on demand).
    pub sym: &'a mut Symbols,
    scope: Scope,
    /// Whether a universally quantified condition was seen (focus grounding
    /// is unsound for those).
    pub saw_universal: bool,
    max_slots: u32,
}

impl<'a> Normalizer<'a> {
    /// A normalizer with the given parameters in slots `0..params.len()`.
    pub fn new(sym: &'a mut Symbols, params: &[Typed]) -> Result<(Self, Vec<u32>), PlannerError> {
        let mut scope = Scope {
            vars: Vec::new(),
            next: 0,
        };
        let mut doms = Vec::new();
        for p in params {
            doms.push(sym.domain_of(&p.ty)?);
            scope.push(&p.name);
        }
        let n = scope.next;
        Ok((
            Normalizer {
                sym,
                scope,
                saw_universal: false,
                max_slots: n,
            },
            doms,
        ))
    }

    /// The number of binding slots needed so far.
    pub fn num_slots(&self) -> usize {
        self.max_slots as usize
    }

    fn term(&self, t: &Term) -> Result<Arg, PlannerError> {
        match t {
            Term::Var(v) => {
                self.scope
                    .lookup(v)
                    .map(Arg::Var)
                    .ok_or_else(|| PlannerError::Undeclared {
                        kind: "variable",
                        name: format!("?{v}"),
                        span: v.span,
                    })
            }
            Term::Const(c) => self.sym.object(c).map(Arg::Obj),
        }
    }

    fn atom(&self, a: &Atom) -> Result<LAtom, PlannerError> {
        let pred = self.sym.pred_of(a)?;
        let args = a
            .args
            .iter()
            .map(|t| self.term(t))
            .collect::<Result<_, _>>()?;
        Ok(LAtom { pred, args })
    }

    fn bind(&mut self, vars: &[Typed]) -> Result<Vec<(u32, u32)>, PlannerError> {
        let mut out = Vec::new();
        for v in vars {
            let d = self.sym.domain_of(&v.ty)?;
            let s = self.scope.push(&v.name);
            out.push((s, d));
        }
        self.max_slots = self.max_slots.max(self.scope.next);
        Ok(out)
    }

    fn unbind(&mut self, n: usize) {
        for _ in 0..n {
            self.scope.vars.pop();
        }
        // Slots are not reused: each quantifier keeps its own slots.
    }

    /// Normalizes a formula into NNF with polarity `positive`.
    pub fn formula(&mut self, f: &Formula, positive: bool) -> Result<LForm, PlannerError> {
        Ok(match f {
            Formula::Atom(a) => LForm::Atom(self.atom(a)?, positive),
            Formula::Eq(a, b) => LForm::Eq(self.term(a)?, self.term(b)?, positive),
            Formula::Not(g) => self.formula(g, !positive)?,
            Formula::And(fs) | Formula::Or(fs) => {
                let parts = fs
                    .iter()
                    .map(|g| self.formula(g, positive))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(f, Formula::And(_)) == positive {
                    LForm::And(parts)
                } else {
                    LForm::Or(parts)
                }
            }
            Formula::Imply(a, b) => {
                let na = self.formula(a, !positive)?;
                let pb = self.formula(b, positive)?;
                if positive {
                    LForm::Or(vec![na, pb])
                } else {
                    LForm::And(vec![na, pb])
                }
            }
            Formula::Exists(vars, g) | Formula::Forall(vars, g) => {
                let slots = self.bind(vars)?;
                let body = self.formula(g, positive);
                self.unbind(vars.len());
                let body = Box::new(body?);
                if matches!(f, Formula::Forall(..)) == positive {
                    self.saw_universal = true;
                    LForm::Forall(slots, body)
                } else {
                    LForm::Exists(slots, body)
                }
            }
        })
    }

    /// Normalizes an effect.
    pub fn effect(&mut self, e: &Effect) -> Result<LEffect, PlannerError> {
        Ok(match e {
            Effect::And(es) => LEffect::And(
                es.iter()
                    .map(|e| self.effect(e))
                    .collect::<Result<_, _>>()?,
            ),
            Effect::Add(a) => LEffect::Add(self.atom(a)?),
            Effect::Del(a) => LEffect::Del(self.atom(a)?),
            Effect::Forall(vars, e) => {
                let slots = self.bind(vars)?;
                let body = self.effect(e);
                self.unbind(vars.len());
                LEffect::Forall(slots, Box::new(body?))
            }
            Effect::When(c, e) => {
                let c = self.formula(c, true)?;
                LEffect::When(c, Box::new(self.effect(e)?))
            }
            Effect::Increase(ft, amount) => {
                if !ft.function.is("total-cost") {
                    return Err(PlannerError::Unsupported(format!(
                        "numeric effect on ({}), only (increase (total-cost) ...) is supported",
                        ft.function
                    )));
                }
                LEffect::Cost(match amount {
                    NumExpr::Number(v) => LCost::Const(*v),
                    NumExpr::Function(g) => {
                        let (f, args) = self.function_term(g)?;
                        LCost::Fact(f, args)
                    }
                })
            }
        })
    }

    fn function_term(&self, g: &FunctionTerm) -> Result<(u32, Vec<Arg>), PlannerError> {
        let f = *self
            .sym
            .functions
            .get(&g.function)
            .ok_or_else(|| PlannerError::Undeclared {
                kind: "function",
                name: g.function.to_string(),
                span: g.function.span,
            })?;
        let args = g
            .args
            .iter()
            .map(|t| self.term(t))
            .collect::<Result<_, _>>()?;
        Ok((f as u32, args))
    }
}

/// Normalizes a `:derived` rule as a schema whose parameters are the head's
/// variables, precondition the body and effect the head atom (grounding
/// treats it as an action for relaxed reachability).
pub fn normalize_axiom(
    sym: &mut Symbols,
    a: &momagraph_pddl::Axiom,
) -> Result<LAction, PlannerError> {
    let head = Atom {
        predicate: a.predicate.clone(),
        args: a.params.iter().map(|p| Term::Var(p.name.clone())).collect(),
    };
    let (mut n, params) = Normalizer::new(sym, &a.params)?;
    let pre = n.formula(&a.body, true)?;
    let eff = LEffect::Add(n.atom(&head)?);
    let num_slots = n.num_slots();
    Ok(LAction {
        name: a.predicate.clone(),
        params,
        num_slots,
        pre,
        eff,
    })
}

/// Normalizes an action schema.
pub fn normalize_action(sym: &mut Symbols, a: &Action) -> Result<(LAction, bool), PlannerError> {
    let (mut n, params) = Normalizer::new(sym, &a.params)?;
    let pre = match &a.precondition {
        Some(f) => n.formula(f, true)?,
        None => LForm::And(Vec::new()),
    };
    let eff = match &a.effect {
        Some(e) => n.effect(e)?,
        None => LEffect::And(Vec::new()),
    };
    let universal = n.saw_universal;
    let num_slots = n.num_slots();
    Ok((
        LAction {
            name: a.name.clone(),
            params,
            num_slots,
            pre,
            eff,
        },
        universal,
    ))
}
