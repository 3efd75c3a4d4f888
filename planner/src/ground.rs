//! Reachability-based grounding: only actions whose preconditions are
//! relaxed-reachable from the initial state are instantiated.
//!
//! Static predicates (in no effect) are looked up in `:init` and folded
//! away. The fixpoint is semi-naive: a new fact triggers only the schemas
//! with a positive precondition atom of its predicate, bound to that fact;
//! the remaining atoms are joined against the facts reached so far, most
//! bound atom first, through an index by (predicate, argument position,
//! object). Negative preconditions on fluents are treated as satisfiable
//! during the fixpoint (a sound over-approximation) and kept exactly in the
//! ground operators. Disjunctions are split into alternatives (one operator
//! per disjunct of the ground, simplified precondition); quantifiers are
//! expanded over their typed domains; conditional effects stay conditional.
//!
//! `:derived` rules take part in the fixpoint as schemas whose effect is
//! their head, so derived facts are relaxed-reachable like any other. Each
//! reachable head binding becomes ground axioms: one per disjunct of its
//! simplified body when there are few, else one per conjunct of a Tseitin
//! split in which every disjunction nested in a conjunction gets a fresh
//! derived fact of the same layer (linear in the body's size; PSR's bodies
//! would otherwise multiply out). Layers are the predicates' strata
//! ([`momagraph_pddl::derived_strata`]); a cycle through a negation is an
//! error naming its predicates.

use indexmap::IndexMap;
use momagraph_pddl::{Domain, InitElem, Name, Problem};
use rustc_hash::{FxHashMap, FxHashSet};

use crate::error::PlannerError;
use crate::normalize::{Arg, LAction, LAtom, LCost, LEffect, LForm, Normalizer, Symbols};
use crate::plan::PlanStep;
use crate::task::{Axiom, Axioms, CondEffect, Condition, FactId, FactName, Operator, Task};

const UNBOUND: u32 = u32::MAX;
/// The most disjuncts one ground precondition may expand to.
const MAX_DNF: usize = 4096;

/// Options for grounding.
#[derive(Debug, Clone, Default)]
pub struct GroundOptions {
    /// Restrict every type domain to these objects (focused grounding);
    /// `None` grounds over all objects.
    pub allowed_objects: Option<Vec<bool>>,
    /// Stop with [`PlannerError::TimeLimit`] once this instant has passed
    /// (checked every few facts and bindings).
    pub deadline: Option<std::time::Instant>,
}

/// Reads the clock every `every` calls; an error once `deadline` passed.
struct Clock {
    deadline: Option<std::time::Instant>,
    ticks: u32,
}

impl Clock {
    fn tick(&mut self, every: u32) -> Result<(), PlannerError> {
        let Some(d) = self.deadline else {
            return Ok(());
        };
        self.ticks = self.ticks.wrapping_add(1);
        if self.ticks % every == 0 && std::time::Instant::now() >= d {
            return Err(PlannerError::TimeLimit);
        }
        Ok(())
    }
}

/// Counts from one grounding run. Serializes as the `facts` and
/// `operators` of `plan --json`'s `statistics` (the bindings are left out).
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct GroundStats {
    /// Reachable fluent facts.
    pub facts: usize,
    /// Ground operators (after splitting disjunctions).
    #[serde(rename = "operators")]
    pub ops: usize,
    /// Relaxed-reachable action bindings found by the fixpoint.
    #[serde(skip)]
    pub bindings: usize,
}

/// A ground atom key: predicate id followed by object ids.
type Key = Box<[u32]>;

#[derive(Default)]
struct FactStore {
    map: FxHashMap<Key, u32>,
    keys: Vec<Key>,
    by_pred: Vec<Vec<u32>>,
    index: FxHashMap<(u32, u32, u32), Vec<u32>>,
    /// Dense fluent id of each stored fact (`UNBOUND` for static facts).
    fluent_id: Vec<u32>,
    fluents: Vec<u32>,
}

impl FactStore {
    fn insert(&mut self, key: Key, fluent: bool) -> (u32, bool) {
        if let Some(&id) = self.map.get(&key) {
            return (id, false);
        }
        let id = self.keys.len() as u32;
        let pred = key[0] as usize;
        if self.by_pred.len() <= pred {
            self.by_pred.resize(pred + 1, Vec::new());
        }
        self.by_pred[pred].push(id);
        for (pos, &o) in key[1..].iter().enumerate() {
            self.index
                .entry((key[0], pos as u32, o))
                .or_default()
                .push(id);
        }
        if fluent {
            self.fluent_id.push(self.fluents.len() as u32);
            self.fluents.push(id);
        } else {
            self.fluent_id.push(UNBOUND);
        }
        self.map.insert(key.clone(), id);
        self.keys.push(key);
        (id, true)
    }

    fn get(&self, key: &[u32]) -> Option<u32> {
        self.map.get(key).copied()
    }

    fn facts_of(&self, pred: u32) -> &[u32] {
        self.by_pred
            .get(pred as usize)
            .map(|v| v.as_slice())
            .unwrap_or(&[])
    }
}

struct Schema {
    action: LAction,
    /// The layer of a `:derived` rule's head; `None` for an action.
    axiom_layer: Option<u32>,
    core: Vec<LAtom>,
    seen: FxHashSet<Key>,
    bindings: Vec<Key>,
}

/// Keeps a schema's new bindings and queues the facts they add that are new.
fn record(
    s: &mut Schema,
    found: &mut Vec<Key>,
    adds: &mut Vec<Key>,
    store: &mut FactStore,
    queue: &mut Vec<u32>,
) {
    for f in found.drain(..) {
        if s.seen.insert(f.clone()) {
            s.bindings.push(f);
        }
    }
    for k in adds.drain(..) {
        let (id, new) = store.insert(k, true);
        if new {
            queue.push(id);
        }
    }
}

fn flatten_core(f: &LForm, out: &mut Vec<LAtom>) {
    match f {
        LForm::And(fs) => fs.iter().for_each(|g| flatten_core(g, out)),
        LForm::Atom(a, true) => out.push(a.clone()),
        _ => {}
    }
}

fn resolve(a: Arg, b: &[u32]) -> u32 {
    match a {
        Arg::Var(v) => b[v as usize],
        Arg::Obj(o) => o,
    }
}

fn key_of(a: &LAtom, b: &[u32]) -> Key {
    let mut k = Vec::with_capacity(a.args.len() + 1);
    k.push(a.pred);
    k.extend(a.args.iter().map(|&x| resolve(x, b)));
    k.into_boxed_slice()
}

struct Ctx<'a> {
    sym: &'a Symbols,
    store: &'a FactStore,
}

impl Ctx<'_> {
    /// Relaxed check: false only if the formula is false whatever the fluents.
    fn may_hold(&self, f: &LForm, b: &mut Vec<u32>) -> bool {
        match f {
            LForm::Atom(a, pos) => {
                if self.sym.is_static[a.pred as usize] {
                    (self.store.get(&key_of(a, b)).is_some()) == *pos
                } else {
                    true
                }
            }
            LForm::Eq(x, y, pos) => (resolve(*x, b) == resolve(*y, b)) == *pos,
            LForm::And(fs) => fs.iter().all(|g| self.may_hold(g, b)),
            LForm::Or(fs) => fs.iter().any(|g| self.may_hold(g, b)),
            LForm::Forall(slots, body) => {
                self.quantify(slots, 0, b, true, &mut |c, b| c.may_hold(body, b))
            }
            LForm::Exists(slots, body) => {
                self.quantify(slots, 0, b, false, &mut |c, b| c.may_hold(body, b))
            }
        }
    }

    /// For all (`all`) or for some binding of `slots[i..]`.
    fn quantify(
        &self,
        slots: &[(u32, u32)],
        i: usize,
        b: &mut Vec<u32>,
        all: bool,
        f: &mut dyn FnMut(&Self, &mut Vec<u32>) -> bool,
    ) -> bool {
        if i == slots.len() {
            return f(self, b);
        }
        let (slot, dom) = slots[i];
        for &o in &self.sym.domains[dom as usize] {
            b[slot as usize] = o;
            let r = self.quantify(slots, i + 1, b, all, f);
            if r != all {
                b[slot as usize] = UNBOUND;
                return r;
            }
        }
        b[slot as usize] = UNBOUND;
        all
    }

    fn collect_adds(&self, e: &LEffect, b: &mut Vec<u32>, out: &mut Vec<Key>) {
        match e {
            LEffect::And(es) => es.iter().for_each(|e| self.collect_adds(e, b, out)),
            LEffect::Add(a) => out.push(key_of(a, b)),
            LEffect::Del(_) | LEffect::Cost(_) => {}
            LEffect::Forall(slots, body) => {
                self.quantify(slots, 0, b, true, &mut |c, b| {
                    c.collect_adds(body, b, out);
                    true
                });
            }
            LEffect::When(c, body) => {
                if self.may_hold(c, b) {
                    self.collect_adds(body, b, out);
                }
            }
        }
    }

    /// Joins the remaining core atoms; calls `found` with full parameter bindings.
    fn join(
        &self,
        action: &LAction,
        core: &[LAtom],
        remaining: &mut Vec<usize>,
        b: &mut Vec<u32>,
        found: &mut Vec<Key>,
    ) {
        if remaining.is_empty() {
            self.enumerate_free(action, 0, b, found);
            return;
        }
        // Pick the atom with the most bound arguments, static first.
        let mut best = 0;
        let mut best_score = (0usize, false, usize::MAX);
        for (ri, &ai) in remaining.iter().enumerate() {
            let a = &core[ai];
            let bound = a.args.iter().filter(|&&x| resolve(x, b) != UNBOUND).count();
            let score = (
                bound,
                self.sym.is_static[a.pred as usize],
                usize::MAX - self.store.facts_of(a.pred).len(),
            );
            if ri == 0 || score > best_score {
                best = ri;
                best_score = score;
            }
        }
        let ai = remaining.swap_remove(best);
        let atom = &core[ai];
        let mut cands: &[u32] = self.store.facts_of(atom.pred);
        for (pos, &x) in atom.args.iter().enumerate() {
            let o = resolve(x, b);
            if o != UNBOUND {
                match self.store.index.get(&(atom.pred, pos as u32, o)) {
                    Some(l) if l.len() < cands.len() => cands = l,
                    Some(_) => {}
                    None => cands = &[],
                }
            }
        }
        let mut newly = Vec::with_capacity(atom.args.len());
        for &fid in cands {
            let key = &self.store.keys[fid as usize];
            newly.clear();
            let mut ok = true;
            for (pos, &x) in atom.args.iter().enumerate() {
                let o = key[pos + 1];
                match x {
                    Arg::Obj(c) => {
                        if c != o {
                            ok = false;
                            break;
                        }
                    }
                    Arg::Var(v) => {
                        let cur = b[v as usize];
                        if cur == UNBOUND {
                            if (v as usize) < action.params.len()
                                && !self.sym.domain_member[action.params[v as usize] as usize]
                                    [o as usize]
                            {
                                ok = false;
                                break;
                            }
                            b[v as usize] = o;
                            newly.push(v);
                        } else if cur != o {
                            ok = false;
                            break;
                        }
                    }
                }
            }
            if ok {
                self.join(action, core, remaining, b, found);
            }
            for &v in &newly {
                b[v as usize] = UNBOUND;
            }
        }
        remaining.push(ai);
        let last = remaining.len() - 1;
        remaining.swap(best, last);
    }

    fn enumerate_free(&self, action: &LAction, i: usize, b: &mut Vec<u32>, found: &mut Vec<Key>) {
        if i == action.params.len() {
            if self.may_hold(&action.pre, b) {
                found.push(b[..action.params.len()].to_vec().into_boxed_slice());
            }
            return;
        }
        if b[i] != UNBOUND {
            self.enumerate_free(action, i + 1, b, found);
            return;
        }
        for &o in &self.sym.domains[action.params[i] as usize] {
            b[i] = o;
            self.enumerate_free(action, i + 1, b, found);
        }
        b[i] = UNBOUND;
    }
}

/// A ground formula over stored fact ids.
#[derive(Debug, Clone, PartialEq)]
enum GF {
    True,
    False,
    Lit(u32, bool),
    And(Vec<GF>),
    Or(Vec<GF>),
}

fn mk_and(parts: Vec<GF>) -> GF {
    let mut out = Vec::new();
    for p in parts {
        match p {
            GF::True => {}
            GF::False => return GF::False,
            GF::And(qs) => out.extend(qs),
            q => out.push(q),
        }
    }
    match out.len() {
        0 => GF::True,
        1 => out.pop().unwrap_or(GF::True),
        _ => GF::And(out),
    }
}

fn mk_or(parts: Vec<GF>) -> GF {
    let mut out = Vec::new();
    for p in parts {
        match p {
            GF::False => {}
            GF::True => return GF::True,
            GF::Or(qs) => out.extend(qs),
            q => out.push(q),
        }
    }
    match out.len() {
        0 => GF::False,
        1 => out.pop().unwrap_or(GF::False),
        _ => GF::Or(out),
    }
}

type Conj = Vec<(u32, bool)>;

fn dnf(f: &GF) -> Result<Vec<Conj>, PlannerError> {
    Ok(match f {
        GF::True => vec![Vec::new()],
        GF::False => Vec::new(),
        GF::Lit(x, p) => vec![vec![(*x, *p)]],
        GF::Or(fs) => {
            let mut out = Vec::new();
            for g in fs {
                out.extend(dnf(g)?);
                if out.len() > MAX_DNF {
                    return Err(too_big());
                }
            }
            out
        }
        GF::And(fs) => {
            let mut acc: Vec<Conj> = vec![Vec::new()];
            for g in fs {
                let d = dnf(g)?;
                let mut next = Vec::new();
                for a in &acc {
                    for c in &d {
                        let mut m = a.clone();
                        m.extend_from_slice(c);
                        next.push(m);
                    }
                }
                if next.len() > MAX_DNF {
                    return Err(too_big());
                }
                acc = next;
            }
            acc
        }
    })
}

fn too_big() -> PlannerError {
    PlannerError::Unsupported(format!(
        "a ground precondition expands to more than {MAX_DNF} disjuncts"
    ))
}

/// Sorts, deduplicates and drops contradictory conjunctions.
fn clean(conjs: Vec<Conj>) -> Vec<Conj> {
    let mut out: Vec<Conj> = Vec::new();
    for mut c in conjs {
        c.sort_unstable();
        c.dedup();
        if c.windows(2).any(|w| w[0].0 == w[1].0) {
            continue;
        }
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

struct Instantiator<'a> {
    ctx: Ctx<'a>,
    numeric: &'a FxHashMap<(u32, Vec<u32>), f64>,
    function_names: Vec<Name>,
}

impl Instantiator<'_> {
    fn ground(&self, f: &LForm, b: &mut Vec<u32>) -> GF {
        match f {
            LForm::Atom(a, pos) => {
                let k = key_of(a, b);
                let stored = self.ctx.store.get(&k);
                if self.ctx.sym.is_static[a.pred as usize] {
                    if stored.is_some() == *pos {
                        GF::True
                    } else {
                        GF::False
                    }
                } else {
                    match stored {
                        Some(id) => GF::Lit(self.ctx.store.fluent_id[id as usize], *pos),
                        None if *pos => GF::False,
                        None => GF::True,
                    }
                }
            }
            LForm::Eq(x, y, pos) => {
                if (resolve(*x, b) == resolve(*y, b)) == *pos {
                    GF::True
                } else {
                    GF::False
                }
            }
            LForm::And(fs) => mk_and(fs.iter().map(|g| self.ground(g, b)).collect()),
            LForm::Or(fs) => mk_or(fs.iter().map(|g| self.ground(g, b)).collect()),
            LForm::Forall(slots, body) | LForm::Exists(slots, body) => {
                let mut parts = Vec::new();
                self.each(slots, 0, b, &mut |s, b| parts.push(s.ground(body, b)));
                if matches!(f, LForm::Forall(..)) {
                    mk_and(parts)
                } else {
                    mk_or(parts)
                }
            }
        }
    }

    fn each(
        &self,
        slots: &[(u32, u32)],
        i: usize,
        b: &mut Vec<u32>,
        f: &mut dyn FnMut(&Self, &mut Vec<u32>),
    ) {
        if i == slots.len() {
            f(self, b);
            return;
        }
        let (slot, dom) = slots[i];
        for &o in &self.ctx.sym.domains[dom as usize] {
            b[slot as usize] = o;
            self.each(slots, i + 1, b, f);
        }
        b[slot as usize] = UNBOUND;
    }

    /// Collects (condition, add?, fluent fact) triples and the cost.
    fn effects(
        &self,
        e: &LEffect,
        cond: &GF,
        b: &mut Vec<u32>,
        out: &mut Vec<(GF, bool, u32)>,
        cost: &mut f64,
    ) -> Result<(), PlannerError> {
        match e {
            LEffect::And(es) => {
                for e in es {
                    self.effects(e, cond, b, out, cost)?;
                }
            }
            LEffect::Add(a) | LEffect::Del(a) => {
                if let Some(id) = self.ctx.store.get(&key_of(a, b)) {
                    let fl = self.ctx.store.fluent_id[id as usize];
                    if fl != UNBOUND {
                        out.push((cond.clone(), matches!(e, LEffect::Add(_)), fl));
                    }
                }
            }
            LEffect::Forall(slots, body) => {
                let mut res = Ok(());
                self.each(slots, 0, b, &mut |s, b| {
                    if res.is_ok() {
                        res = s.effects(body, cond, b, out, cost);
                    }
                });
                res?;
            }
            LEffect::When(c, body) => {
                let g = mk_and(vec![cond.clone(), self.ground(c, b)]);
                if g != GF::False {
                    self.effects(body, &g, b, out, cost)?;
                }
            }
            LEffect::Cost(c) => {
                if *cond != GF::True {
                    return Err(PlannerError::Unsupported(
                        "conditional action costs".to_string(),
                    ));
                }
                *cost += match c {
                    LCost::Const(v) => *v,
                    LCost::Fact(f, args) => {
                        let objs: Vec<u32> = args.iter().map(|&x| resolve(x, b)).collect();
                        match self.numeric.get(&(*f, objs.clone())) {
                            Some(v) => *v,
                            None => {
                                let mut s = format!("({}", self.function_names[*f as usize]);
                                for o in objs {
                                    s.push(' ');
                                    s.push_str(self.ctx.sym.objects[o as usize].as_str());
                                }
                                s.push(')');
                                return Err(PlannerError::MissingNumericValue(s));
                            }
                        }
                    }
                };
            }
        }
        Ok(())
    }
}

/// The result of grounding: the task plus its symbol tables.
#[derive(Debug, Clone)]
pub struct Grounded {
    /// The ground task.
    pub task: Task,
    /// Counts.
    pub stats: GroundStats,
    /// Whether some condition is universally quantified (focused grounding
    /// is unsound then and is not used).
    pub universal_conditions: bool,
}

/// Grounds a task over all objects.
pub fn ground(domain: &Domain, problem: &Problem) -> Result<Grounded, PlannerError> {
    ground_with(domain, problem, &GroundOptions::default())
}

/// Grounds a task with options.
pub fn ground_with(
    domain: &Domain,
    problem: &Problem,
    opts: &GroundOptions,
) -> Result<Grounded, PlannerError> {
    let mut clock = Clock {
        deadline: opts.deadline,
        ticks: 0,
    };
    let mut sym = Symbols::new(domain, problem, opts.allowed_objects.as_deref())?;
    let mut universal = false;
    let mut schemas = Vec::new();
    for a in &domain.actions {
        let (la, u) = crate::normalize::normalize_action(&mut sym, a)?;
        universal |= u;
        let mut core = Vec::new();
        flatten_core(&la.pre, &mut core);
        schemas.push(Schema {
            action: la,
            axiom_layer: None,
            core,
            seen: FxHashSet::default(),
            bindings: Vec::new(),
        });
    }
    if !domain.axioms.is_empty() {
        let strata = momagraph_pddl::derived_strata(domain).map_err(|cycle| {
            let names: Vec<&str> = cycle.iter().map(|n| n.as_str()).collect();
            PlannerError::Unsupported(format!(
                "derived predicates that are not stratified: {} depend on each other through a negation",
                names.join(", ")
            ))
        })?;
        // Negation as failure over derived facts is not monotone in the
        // objects: focused grounding could derive what the full task does not.
        universal = true;
        for ax in &domain.axioms {
            let la = crate::normalize::normalize_axiom(&mut sym, ax)?;
            let layer = strata
                .iter()
                .find(|(n, _)| *n == ax.predicate)
                .map_or(0, |(_, k)| *k as u32);
            let mut core = Vec::new();
            flatten_core(&la.pre, &mut core);
            schemas.push(Schema {
                action: la,
                axiom_layer: Some(layer),
                core,
                seen: FxHashSet::default(),
                bindings: Vec::new(),
            });
        }
    }
    let (goal, goal_universal) = {
        let (mut n, _) = Normalizer::new(&mut sym, &[])?;
        let g = n.formula(&problem.goal, true)?;
        (g, n.saw_universal)
    };
    universal |= goal_universal;

    let mut store = FactStore::default();
    let mut numeric: FxHashMap<(u32, Vec<u32>), f64> = FxHashMap::default();
    let mut queue: Vec<u32> = Vec::new();
    for e in &problem.init {
        match e {
            // Derived atoms are computed in every state, never given.
            InitElem::Atom(a) if domain.is_derived(&a.predicate) => {}
            InitElem::Atom(a) => {
                let p = *sym.predicate_ids.get(&a.predicate).ok_or_else(|| {
                    PlannerError::Undeclared {
                        kind: "predicate",
                        name: a.predicate.to_string(),
                        span: a.predicate.span,
                    }
                })?;
                let mut k = vec![p];
                for t in &a.args {
                    k.push(sym.object(t.name())?);
                }
                let fluent = !sym.is_static[p as usize];
                let (id, new) = store.insert(k.into_boxed_slice(), fluent);
                if new && fluent {
                    queue.push(id);
                }
            }
            InitElem::Numeric(nf) => {
                if let Some(&f) = sym.functions.get(&nf.function.function) {
                    let objs = nf
                        .function
                        .args
                        .iter()
                        .map(|t| sym.object(t.name()))
                        .collect::<Result<Vec<_>, _>>()?;
                    numeric.insert((f as u32, objs), nf.value);
                }
            }
        }
    }
    let npred = sym.predicates.len();
    let mut triggers: Vec<Vec<(usize, usize)>> = vec![Vec::new(); npred];
    for (si, s) in schemas.iter().enumerate() {
        for (ai, a) in s.core.iter().enumerate() {
            if !sym.is_static[a.pred as usize] {
                triggers[a.pred as usize].push((si, ai));
            }
        }
    }
    let mut found: Vec<Key> = Vec::new();
    let mut adds: Vec<Key> = Vec::new();
    // Schemas without fluent core atoms: one full join.
    for s in schemas.iter_mut() {
        if s.core.iter().any(|a| !sym.is_static[a.pred as usize]) {
            continue;
        }
        let ctx = Ctx {
            sym: &sym,
            store: &store,
        };
        let mut b = vec![UNBOUND; s.action.num_slots.max(1)];
        let mut remaining: Vec<usize> = (0..s.core.len()).collect();
        found.clear();
        ctx.join(&s.action, &s.core, &mut remaining, &mut b, &mut found);
        adds.clear();
        for f in &found {
            b[..f.len()].copy_from_slice(f);
            ctx.collect_adds(&s.action.eff, &mut b, &mut adds);
        }
        record(s, &mut found, &mut adds, &mut store, &mut queue);
    }
    let mut qi = 0;
    while qi < queue.len() {
        let fid = queue[qi];
        qi += 1;
        let pred = store.keys[fid as usize][0] as usize;
        for &(si, ai) in &triggers[pred] {
            clock.tick(16)?;
            found.clear();
            adds.clear();
            {
                let s = &schemas[si];
                let ctx = Ctx {
                    sym: &sym,
                    store: &store,
                };
                let mut b = vec![UNBOUND; s.action.num_slots.max(1)];
                let atom = &s.core[ai];
                let key = &store.keys[fid as usize];
                let mut ok = true;
                for (pos, &x) in atom.args.iter().enumerate() {
                    let o = key[pos + 1];
                    match x {
                        Arg::Obj(c) => ok &= c == o,
                        Arg::Var(v) => {
                            let cur = b[v as usize];
                            if cur == UNBOUND {
                                if (v as usize) < s.action.params.len()
                                    && !sym.domain_member[s.action.params[v as usize] as usize]
                                        [o as usize]
                                {
                                    ok = false;
                                }
                                b[v as usize] = o;
                            } else {
                                ok &= cur == o;
                            }
                        }
                    }
                    if !ok {
                        break;
                    }
                }
                if !ok {
                    continue;
                }
                let mut remaining: Vec<usize> = (0..s.core.len()).filter(|&i| i != ai).collect();
                ctx.join(&s.action, &s.core, &mut remaining, &mut b, &mut found);
                found.retain(|f| !s.seen.contains(f));
                let mut b = vec![UNBOUND; s.action.num_slots.max(1)];
                for f in &found {
                    b[..f.len()].copy_from_slice(f);
                    ctx.collect_adds(&s.action.eff, &mut b, &mut adds);
                }
            }
            let s = &mut schemas[si];
            record(s, &mut found, &mut adds, &mut store, &mut queue);
        }
    }

    // Instantiate operators.
    let inst = Instantiator {
        ctx: Ctx {
            sym: &sym,
            store: &store,
        },
        numeric: &numeric,
        function_names: sym.functions.keys().cloned().collect(),
    };
    let has_metric = problem.metric.is_some();
    let mut ops: Vec<Operator> = Vec::new();
    let mut nbind = 0;
    let mut axioms: Vec<Axiom> = Vec::new();
    let mut aux = Aux {
        next: store.fluents.len() as u32,
        names: Vec::new(),
    };
    for s in &schemas {
        let mut b = vec![UNBOUND; s.action.num_slots.max(1)];
        for args in &s.bindings {
            clock.tick(64)?;
            nbind += 1;
            b[..args.len()].copy_from_slice(args);
            let pre = inst.ground(&s.action.pre, &mut b);
            if let Some(layer) = s.axiom_layer {
                let LEffect::Add(head) = &s.action.eff else {
                    continue;
                };
                let Some(id) = store.get(&key_of(head, &b)) else {
                    continue;
                };
                let head = store.fluent_id[id as usize];
                if head != UNBOUND {
                    axiom_rules(head, &pre, layer, &mut aux, &mut axioms);
                }
                continue;
            }
            let alts = clean(dnf(&pre)?);
            if alts.is_empty() {
                continue;
            }
            let mut effs = Vec::new();
            let mut cost = 0.0;
            inst.effects(&s.action.eff, &GF::True, &mut b, &mut effs, &mut cost)?;
            let mut add = Vec::new();
            let mut del = Vec::new();
            let mut cond: IndexMap<Conj, (Vec<FactId>, Vec<FactId>)> = IndexMap::new();
            for (c, is_add, f) in effs {
                let target = if c == GF::True {
                    if is_add { &mut add } else { &mut del }
                } else {
                    for conj in clean(dnf(&c)?) {
                        let e = cond.entry(conj).or_default();
                        if is_add {
                            e.0.push(FactId(f));
                        } else {
                            e.1.push(FactId(f));
                        }
                    }
                    continue;
                };
                target.push(FactId(f));
            }
            add.sort_unstable();
            add.dedup();
            del.sort_unstable();
            del.dedup();
            // Adds win over deletes.
            del.retain(|d| add.binary_search(d).is_err());
            let mut cond_effects = Vec::new();
            for (conj, (mut a, mut d)) in cond {
                if conj.is_empty() {
                    add.extend(a);
                    del.extend(d);
                    continue;
                }
                a.sort_unstable();
                a.dedup();
                d.sort_unstable();
                d.dedup();
                a.retain(|x| add.binary_search(x).is_err());
                cond_effects.push(CondEffect {
                    condition: to_condition(&conj),
                    add: a,
                    del: d,
                });
            }
            add.sort_unstable();
            add.dedup();
            del.sort_unstable();
            del.dedup();
            del.retain(|d| add.binary_search(d).is_err());
            let step = PlanStep {
                action: s.action.name.clone(),
                args: args
                    .iter()
                    .map(|&o| sym.objects[o as usize].clone())
                    .collect(),
            };
            let cost = if has_metric { cost } else { 1.0 };
            for alt in alts {
                ops.push(Operator {
                    step: step.clone(),
                    pre: to_condition(&alt),
                    add: add.clone(),
                    del: del.clone(),
                    cond: cond_effects.clone(),
                    cost,
                    artificial: false,
                });
            }
        }
    }
    let mut facts: Vec<FactName> = store
        .fluents
        .iter()
        .map(|&id| {
            let k = &store.keys[id as usize];
            FactName {
                predicate: sym.predicates[k[0] as usize].clone(),
                args: k[1..]
                    .iter()
                    .map(|&o| sym.objects[o as usize].clone())
                    .collect(),
            }
        })
        .collect();
    for k in 0..aux.names.len() {
        facts.push(FactName {
            predicate: Name::new(format!("__derived-{k}")),
            args: Vec::new(),
        });
    }
    let init: Vec<FactId> = problem
        .init
        .iter()
        .filter_map(|e| match e {
            InitElem::Atom(a) if domain.is_derived(&a.predicate) => None,
            InitElem::Atom(a) => {
                let p = *sym.predicate_ids.get(&a.predicate)?;
                let mut k = vec![p];
                for t in &a.args {
                    k.push(sym.object(t.name()).ok()?);
                }
                let id = store.get(&k)?;
                let fl = store.fluent_id[id as usize];
                (fl != UNBOUND).then_some(FactId(fl))
            }
            InitElem::Numeric(_) => None,
        })
        .collect::<FxHashSet<_>>()
        .into_iter()
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let mut b = vec![UNBOUND; sym.domains.len().max(64)];
    grow(&mut b, &goal);
    let goal_gf = inst.ground(&goal, &mut b);
    let goal_alts = clean(dnf(&goal_gf)?);
    let goal = match goal_alts.len() {
        1 => to_condition(&goal_alts[0]),
        _ => {
            // Unsatisfiable (no disjunct) or disjunctive: a made-up goal fact
            // reached by one zero-cost artificial operator per disjunct.
            let g = FactId(facts.len() as u32);
            facts.push(FactName {
                predicate: Name::new("__goal-reached"),
                args: Vec::new(),
            });
            for alt in goal_alts {
                ops.push(Operator {
                    step: PlanStep {
                        action: Name::new("__reach-goal"),
                        args: Vec::new(),
                    },
                    pre: to_condition(&alt),
                    add: vec![g],
                    del: Vec::new(),
                    cond: Vec::new(),
                    cost: 0.0,
                    artificial: true,
                });
            }
            Condition {
                pos: vec![g],
                neg: Vec::new(),
            }
        }
    };
    let unit_cost = ops.iter().all(|o| o.cost == 1.0 || o.artificial);
    let stats = GroundStats {
        facts: facts.len(),
        ops: ops.len(),
        bindings: nbind,
    };
    Ok(Grounded {
        task: Task {
            axioms: Axioms::new(facts.len(), axioms),
            facts,
            ops,
            init,
            goal,
            unit_cost,
        },
        stats,
        universal_conditions: universal,
    })
}

/// Fresh derived facts for disjunctions inside axiom bodies.
struct Aux {
    next: u32,
    names: Vec<u32>,
}

impl Aux {
    fn fresh(&mut self) -> u32 {
        let id = self.next;
        self.next += 1;
        self.names.push(id);
        id
    }
}

/// How many disjuncts `f`'s DNF has (saturating at `cap + 1`).
fn dnf_size(f: &GF, cap: usize) -> usize {
    match f {
        GF::True | GF::Lit(..) => 1,
        GF::False => 0,
        GF::Or(fs) => fs
            .iter()
            .map(|g| dnf_size(g, cap))
            .fold(0, |a, b| (a + b).min(cap + 1)),
        GF::And(fs) => fs
            .iter()
            .map(|g| dnf_size(g, cap))
            .fold(1, |a, b| (a * b).min(cap + 1)),
    }
}

/// Disjunctions an axiom body may expand to before it is split with fresh facts.
const AXIOM_DNF: usize = 16;

/// Ground axioms making `head` true when the ground formula `body` holds.
fn axiom_rules(head: u32, body: &GF, layer: u32, aux: &mut Aux, out: &mut Vec<Axiom>) {
    let rule = |lits: &[(u32, bool)]| Axiom {
        head: FactId(head),
        body: to_condition(lits),
        layer,
    };
    if dnf_size(body, AXIOM_DNF) <= AXIOM_DNF
        && let Ok(alts) = dnf(body)
    {
        for alt in clean(alts) {
            out.push(rule(&alt));
        }
        return;
    }
    match body {
        GF::False => {}
        GF::True => out.push(rule(&[])),
        GF::Lit(f, p) => out.push(rule(&[(*f, *p)])),
        GF::Or(fs) => {
            for g in fs {
                axiom_rules(head, g, layer, aux, out);
            }
        }
        GF::And(fs) => {
            let mut lits = Vec::new();
            for g in fs {
                match g {
                    GF::Lit(f, p) => lits.push((*f, *p)),
                    GF::True => {}
                    GF::False => return,
                    _ => {
                        let a = aux.fresh();
                        axiom_rules(a, g, layer, aux, out);
                        lits.push((a, true));
                    }
                }
            }
            out.push(rule(&lits));
        }
    }
}

/// Makes sure the binding array is large enough for the goal's quantifiers.
fn grow(b: &mut Vec<u32>, f: &LForm) {
    fn max_slot(f: &LForm) -> u32 {
        match f {
            LForm::And(fs) | LForm::Or(fs) => fs.iter().map(max_slot).max().unwrap_or(0),
            LForm::Forall(s, body) | LForm::Exists(s, body) => s
                .iter()
                .map(|x| x.0 + 1)
                .max()
                .unwrap_or(0)
                .max(max_slot(body)),
            _ => 0,
        }
    }
    let n = max_slot(f) as usize;
    if b.len() < n {
        b.resize(n, UNBOUND);
    }
}

fn to_condition(c: &[(u32, bool)]) -> Condition {
    let mut cond = Condition::default();
    for &(f, p) in c {
        if p {
            cond.pos.push(FactId(f));
        } else {
            cond.neg.push(FactId(f));
        }
    }
    cond
}
