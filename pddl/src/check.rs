//! Static checks of domains and problems: undeclared types, predicates,
//! functions, constants and objects; arity and argument type mismatches;
//! duplicate declarations; unbound variables; unused action parameters
//! (warning); requirements used but not declared (warning); a problem whose
//! `:domain` does not match; derived predicates (`:derived` rules) that
//! are undeclared, changed by an effect, given in `:init`, or not
//! stratified (a cycle through a negation, named by its predicates).
//!
//! Type compatibility: an argument whose type is a subtype of the parameter
//! type is fine. In a schema (action or goal), an argument whose type merely
//! overlaps the parameter type (a supertype, as in untyped STRIPS-style
//! encodings) is a warning; a type that can never match is an error. In
//! `:init`, objects have concrete types, so anything but a subtype is an error.

use std::fmt;

use indexmap::{IndexMap, IndexSet};

type Map<K, V> = IndexMap<K, V>;
type Set<T> = IndexSet<T>;

use super::ast::*;
use super::error::render_snippet;

/// How serious a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The file is wrong: planners would reject it or misread it.
    Error,
    /// Suspicious but accepted (unused parameter, undeclared requirement, ...).
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

/// One finding of the static checks, pointing at a source position.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Lowercase message without trailing period.
    pub message: String,
    /// Where (the name the finding is about); [`Span::SYNTHETIC`] for built ASTs.
    pub span: Span,
}

impl Diagnostic {
    fn error(span: Span, message: String) -> Self {
        Diagnostic {
            severity: Severity::Error,
            message,
            span,
        }
    }

    fn warning(span: Span, message: String) -> Self {
        Diagnostic {
            severity: Severity::Warning,
            message,
            span,
        }
    }

    /// Whether this is an error (not a warning).
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Renders the diagnostic with a source snippet (the same style as parse errors).
    pub fn render(&self, src: &str, filename: &str) -> String {
        render_snippet(
            &self.severity.to_string(),
            &self.message,
            "",
            "",
            self.span,
            src,
            filename,
        )
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.span.is_known() {
            write!(f, "{}:{}: ", self.span.line, self.span.column)?;
        }
        write!(f, "{}: {}", self.severity, self.message)
    }
}

/// Whether any diagnostic is an error.
pub fn has_errors(diags: &[Diagnostic]) -> bool {
    diags.iter().any(Diagnostic::is_error)
}

// ---------------------------------------------------------------------------

/// The type hierarchy of a domain.
struct Types<'d> {
    parents: Map<&'d Name, Vec<&'d Name>>,
}

impl<'d> Types<'d> {
    fn declared(&self, n: &Name) -> bool {
        n.is("object") || self.parents.contains_key(n)
    }

    /// `a` is a subtype of (or equal to) `b`.
    fn name_le(&self, a: &Name, b: &Name) -> bool {
        if b.is("object") || a == b {
            return true;
        }
        let mut stack: Vec<&Name> = vec![a];
        let mut seen: Set<&Name> = Set::default();
        while let Some(t) = stack.pop() {
            if t == b {
                return true;
            }
            if !seen.insert(t) {
                continue;
            }
            if let Some(ps) = self.parents.get(t) {
                stack.extend(ps.iter().copied());
            }
        }
        false
    }

    fn members(t: &Type) -> &[Name] {
        match t {
            Type::Named(n) => std::slice::from_ref(n),
            Type::Either(ns) => ns,
        }
    }

    /// Every member of `a` is below some member of `b`.
    fn le(&self, a: &Type, b: &Type) -> bool {
        Self::members(a)
            .iter()
            .all(|x| Self::members(b).iter().any(|y| self.name_le(x, y)))
    }

    /// Some member of `a` is comparable with some member of `b`.
    fn overlaps(&self, a: &Type, b: &Type) -> bool {
        Self::members(a).iter().any(|x| {
            Self::members(b)
                .iter()
                .any(|y| self.name_le(x, y) || self.name_le(y, x))
        })
    }
}

/// Which requirement flags the contents use, with the first place of use.
#[derive(Default)]
struct Used {
    first: Vec<(Requirement, Span, String)>,
}

impl Used {
    fn note(&mut self, r: Requirement, span: Span, what: &str) {
        if !self.first.iter().any(|(x, _, _)| *x == r) {
            self.first.push((r, span, what.to_string()));
        }
    }
}

/// Requirements implied by the declared ones (PDDL 1.2/3.1 semantics, with
/// `:disjunctive-preconditions` covering negated literals as `(not GD)` does).
fn closure(declared: &[Requirement]) -> Vec<Requirement> {
    use Requirement::*;
    let mut out: Vec<Requirement> = declared.to_vec();
    let mut k = 0;
    while k < out.len() {
        let implied: &[Requirement] = match out[k] {
            Adl => &[
                Strips,
                Typing,
                DisjunctivePreconditions,
                Equality,
                QuantifiedPreconditions,
                ConditionalEffects,
            ],
            QuantifiedPreconditions => &[ExistentialPreconditions, UniversalPreconditions],
            DisjunctivePreconditions => &[NegativePreconditions],
            _ => &[],
        };
        for r in implied {
            if !out.contains(r) {
                out.push(*r);
            }
        }
        k += 1;
    }
    out
}

fn requirement_warnings(declared: &[Requirement], used: &Used, out: &mut Vec<Diagnostic>) {
    let have = closure(declared);
    for (r, span, what) in &used.first {
        if !have.contains(r) {
            out.push(Diagnostic::warning(
                *span,
                format!("{what} needs `{}`, which is not declared", r.keyword()),
            ));
        }
    }
}

fn duplicate_requirements(reqs: &[Requirement], at: Span, out: &mut Vec<Diagnostic>) {
    for (k, r) in reqs.iter().enumerate() {
        if reqs[..k].contains(r) {
            out.push(Diagnostic::warning(
                at,
                format!("requirement `{}` is declared twice", r.keyword()),
            ));
        }
    }
}

/// Name tables of a domain, shared by the domain and problem checks.
struct Env<'d> {
    types: Types<'d>,
    predicates: Map<&'d Name, &'d PredicateDecl>,
    functions: Map<&'d Name, &'d FunctionDecl>,
    /// Domain constants and (for problems) objects, with their types.
    consts: Map<&'d Name, &'d Type>,
    /// Whether `consts` holds problem objects too (changes the wording).
    problem: bool,
}

impl<'d> Env<'d> {
    /// Builds the tables, reporting duplicates and undeclared types.
    fn new(d: &'d Domain, out: &mut Vec<Diagnostic>) -> Self {
        let mut parents: Map<&Name, Vec<&Name>> = Map::default();
        for t in &d.types {
            if t.name.is("object") {
                continue;
            }
            if parents.contains_key(&t.name) {
                out.push(Diagnostic::error(
                    t.name.span,
                    format!("duplicate type `{}`", t.name),
                ));
                continue;
            }
            parents.insert(&t.name, Types::members(&t.ty).iter().collect());
        }
        let types = Types { parents };
        for t in &d.types {
            for sup in Types::members(&t.ty) {
                if !types.declared(sup) {
                    out.push(Diagnostic::error(
                        sup.span,
                        format!("undeclared type `{sup}` (supertype of `{}`)", t.name),
                    ));
                }
            }
        }
        // Cycles: a type strictly below itself.
        for t in &d.types {
            if t.name.is("object") {
                continue;
            }
            let supers = Types::members(&t.ty);
            if supers
                .iter()
                .any(|s| !s.is("object") && types.name_le(s, &t.name))
            {
                out.push(Diagnostic::error(
                    t.name.span,
                    format!(
                        "type `{}` is its own supertype (cyclic type hierarchy)",
                        t.name
                    ),
                ));
            }
        }
        let mut env = Env {
            types,
            predicates: Map::default(),
            functions: Map::default(),
            consts: Map::default(),
            problem: false,
        };
        for c in &d.constants {
            env.check_type(&c.ty, &format!("constant `{}`", c.name), out);
            if env.consts.insert(&c.name, &c.ty).is_some() {
                out.push(Diagnostic::error(
                    c.name.span,
                    format!("duplicate constant `{}`", c.name),
                ));
            }
        }
        for p in &d.predicates {
            env.check_params(&p.params, &format!("predicate `{}`", p.name), out);
            if env.predicates.insert(&p.name, p).is_some() {
                out.push(Diagnostic::error(
                    p.name.span,
                    format!("duplicate predicate `{}`", p.name),
                ));
            }
        }
        for f in &d.functions {
            env.check_params(&f.params, &format!("function `{}`", f.name), out);
            if env.functions.insert(&f.name, f).is_some() {
                out.push(Diagnostic::error(
                    f.name.span,
                    format!("duplicate function `{}`", f.name),
                ));
            }
        }
        env
    }

    fn check_type(&self, ty: &Type, owner: &str, out: &mut Vec<Diagnostic>) {
        for n in Types::members(ty) {
            if !self.types.declared(n) {
                out.push(Diagnostic::error(
                    n.span,
                    format!("undeclared type `{n}` (in {owner})"),
                ));
            }
        }
    }

    /// Parameter types declared, names distinct (for declarations, whose
    /// parameter names are mere placeholders, a repeat is only a warning).
    fn check_params(&self, params: &[Typed], owner: &str, out: &mut Vec<Diagnostic>) {
        let declaration = owner.starts_with("predicate") || owner.starts_with("function");
        for (k, p) in params.iter().enumerate() {
            self.check_type(&p.ty, owner, out);
            if params[..k].iter().any(|q| q.name == p.name) {
                let msg = format!("duplicate parameter `?{}` in {owner}", p.name);
                out.push(if declaration {
                    Diagnostic::warning(p.name.span, msg)
                } else {
                    Diagnostic::error(p.name.span, msg)
                });
            }
        }
    }

    fn note_typing(&self, ty: &Type, span: Span, used: &mut Used) {
        if !ty.is_object() {
            used.note(Requirement::Typing, span, "a typed declaration");
        }
    }

    /// The type of a term, or an error when it is unbound/undeclared.
    fn term_type<'s>(
        &'s self,
        t: &Term,
        scope: &[(&'s Name, &'s Type)],
        out: &mut Vec<Diagnostic>,
    ) -> Option<&'s Type> {
        match t {
            Term::Var(v) => match scope.iter().rev().find(|(n, _)| *n == v) {
                Some((_, ty)) => Some(ty),
                None => {
                    out.push(Diagnostic::error(
                        v.span,
                        format!("unbound variable `?{v}`"),
                    ));
                    None
                }
            },
            Term::Const(c) => match self.consts.get(c) {
                Some(ty) => Some(ty),
                None => {
                    let what = if self.problem {
                        "object or constant"
                    } else {
                        "constant"
                    };
                    out.push(Diagnostic::error(
                        c.span,
                        format!("undeclared {what} `{c}`"),
                    ));
                    None
                }
            },
        }
    }

    /// Checks one argument against a parameter type. `strict`: only subtypes pass.
    fn check_arg<'s>(
        &'s self,
        arg: &Term,
        param: &Typed,
        owner: &Name,
        scope: &[(&'s Name, &'s Type)],
        strict: bool,
        out: &mut Vec<Diagnostic>,
    ) {
        let Some(ty) = self.term_type(arg, scope, out) else {
            return;
        };
        if self.types.le(ty, &param.ty) {
            return;
        }
        let span = arg.name().span;
        let msg = format!(
            "argument `{arg}` of `{owner}` has type `{ty}`, but parameter `?{}` needs `{}`",
            param.name, param.ty
        );
        if !strict && self.types.overlaps(ty, &param.ty) {
            out.push(Diagnostic::warning(span, msg));
        } else {
            out.push(Diagnostic::error(span, msg));
        }
    }

    fn check_atom<'s>(
        &'s self,
        a: &Atom,
        scope: &[(&'s Name, &'s Type)],
        strict: bool,
        out: &mut Vec<Diagnostic>,
    ) {
        let Some(decl) = self.predicates.get(&a.predicate) else {
            out.push(Diagnostic::error(
                a.predicate.span,
                format!("undeclared predicate `{}`", a.predicate),
            ));
            for t in &a.args {
                self.term_type(t, scope, out);
            }
            return;
        };
        if decl.params.len() != a.args.len() {
            out.push(Diagnostic::error(
                a.predicate.span,
                format!(
                    "predicate `{}` takes {} argument{}, but {} {} given",
                    a.predicate,
                    decl.params.len(),
                    if decl.params.len() == 1 { "" } else { "s" },
                    a.args.len(),
                    if a.args.len() == 1 { "is" } else { "are" },
                ),
            ));
            for t in &a.args {
                self.term_type(t, scope, out);
            }
            return;
        }
        for (arg, p) in a.args.iter().zip(&decl.params) {
            self.check_arg(arg, p, &a.predicate, scope, strict, out);
        }
    }

    fn check_fterm<'s>(
        &'s self,
        f: &FunctionTerm,
        scope: &[(&'s Name, &'s Type)],
        strict: bool,
        out: &mut Vec<Diagnostic>,
    ) {
        let Some(decl) = self.functions.get(&f.function) else {
            out.push(Diagnostic::error(
                f.function.span,
                format!("undeclared function `{}`", f.function),
            ));
            return;
        };
        if decl.params.len() != f.args.len() {
            out.push(Diagnostic::error(
                f.function.span,
                format!(
                    "function `{}` takes {} arguments, but {} are given",
                    f.function,
                    decl.params.len(),
                    f.args.len()
                ),
            ));
            return;
        }
        for (arg, p) in f.args.iter().zip(&decl.params) {
            self.check_arg(arg, p, &f.function, scope, strict, out);
        }
    }

    /// Checks a formula; `at` names the place for requirement warnings.
    fn check_formula<'s>(
        &'s self,
        f: &'s Formula,
        scope: &mut Vec<(&'s Name, &'s Type)>,
        at: (Span, &str),
        used: &mut Used,
        out: &mut Vec<Diagnostic>,
    ) {
        use Requirement::*;
        match f {
            Formula::Atom(a) => self.check_atom(a, scope, false, out),
            Formula::Eq(a, b) => {
                used.note(Equality, at.0, &format!("`=` in {}", at.1));
                self.term_type(a, scope, out);
                self.term_type(b, scope, out);
            }
            Formula::Not(g) => {
                match g.as_ref() {
                    Formula::Atom(_) | Formula::Eq(..) => used.note(
                        NegativePreconditions,
                        at.0,
                        &format!("a negated literal in {}", at.1),
                    ),
                    _ => used.note(
                        DisjunctivePreconditions,
                        at.0,
                        &format!("`not` over a compound formula in {}", at.1),
                    ),
                }
                self.check_formula(g, scope, at, used, out);
            }
            Formula::And(gs) => {
                for g in gs {
                    self.check_formula(g, scope, at, used, out);
                }
            }
            Formula::Or(gs) => {
                used.note(DisjunctivePreconditions, at.0, &format!("`or` in {}", at.1));
                for g in gs {
                    self.check_formula(g, scope, at, used, out);
                }
            }
            Formula::Imply(a, b) => {
                used.note(
                    DisjunctivePreconditions,
                    at.0,
                    &format!("`imply` in {}", at.1),
                );
                self.check_formula(a, scope, at, used, out);
                self.check_formula(b, scope, at, used, out);
            }
            Formula::Exists(vs, g) | Formula::Forall(vs, g) => {
                let (r, kw) = if matches!(f, Formula::Exists(..)) {
                    (ExistentialPreconditions, "exists")
                } else {
                    (UniversalPreconditions, "forall")
                };
                used.note(r, at.0, &format!("`{kw}` in {}", at.1));
                self.check_params(vs, &format!("`{kw}` in {}", at.1), out);
                let base = scope.len();
                for v in vs {
                    self.note_typing(&v.ty, v.name.span, used);
                    scope.push((&v.name, &v.ty));
                }
                self.check_formula(g, scope, at, used, out);
                scope.truncate(base);
            }
        }
    }

    fn check_effect<'s>(
        &'s self,
        e: &'s Effect,
        scope: &mut Vec<(&'s Name, &'s Type)>,
        at: (Span, &str),
        used: &mut Used,
        out: &mut Vec<Diagnostic>,
    ) {
        use Requirement::*;
        match e {
            Effect::Add(a) | Effect::Del(a) => self.check_atom(a, scope, false, out),
            Effect::And(es) => {
                for e in es {
                    self.check_effect(e, scope, at, used, out);
                }
            }
            Effect::Forall(vs, e) => {
                used.note(
                    ConditionalEffects,
                    at.0,
                    &format!("`forall` effect in {}", at.1),
                );
                self.check_params(vs, &format!("`forall` in {}", at.1), out);
                let base = scope.len();
                for v in vs {
                    self.note_typing(&v.ty, v.name.span, used);
                    scope.push((&v.name, &v.ty));
                }
                self.check_effect(e, scope, at, used, out);
                scope.truncate(base);
            }
            Effect::When(c, e) => {
                used.note(ConditionalEffects, at.0, &format!("`when` in {}", at.1));
                self.check_formula(c, scope, at, used, out);
                self.check_effect(e, scope, at, used, out);
            }
            Effect::Increase(f, v) => {
                used.note(ActionCosts, at.0, &format!("`increase` in {}", at.1));
                if !f.function.is("total-cost") {
                    out.push(Diagnostic::warning(
                        f.function.span,
                        format!(
                            "`increase` of `{}`: only `total-cost` is supported as a numeric effect",
                            f.function
                        ),
                    ));
                }
                self.check_fterm(f, scope, false, out);
                match v {
                    NumExpr::Number(x) if *x < 0.0 => out.push(Diagnostic::error(
                        f.function.span,
                        format!("action cost must not be negative, got {x}"),
                    )),
                    NumExpr::Number(_) => {}
                    NumExpr::Function(g) => self.check_fterm(g, scope, false, out),
                }
            }
        }
    }
}

fn collect_formula_vars<'a>(f: &'a Formula, out: &mut Set<&'a Name>) {
    match f {
        Formula::Atom(a) => collect_terms(&a.args, out),
        Formula::Eq(a, b) => {
            collect_terms(std::slice::from_ref(a), out);
            collect_terms(std::slice::from_ref(b), out);
        }
        Formula::Not(g) => collect_formula_vars(g, out),
        Formula::And(gs) | Formula::Or(gs) => gs.iter().for_each(|g| collect_formula_vars(g, out)),
        Formula::Imply(a, b) => {
            collect_formula_vars(a, out);
            collect_formula_vars(b, out);
        }
        Formula::Exists(_, g) | Formula::Forall(_, g) => collect_formula_vars(g, out),
    }
}

fn collect_terms<'a>(ts: &'a [Term], out: &mut Set<&'a Name>) {
    for t in ts {
        if let Term::Var(v) = t {
            out.insert(v);
        }
    }
}

fn collect_effect_vars<'a>(e: &'a Effect, out: &mut Set<&'a Name>) {
    match e {
        Effect::Add(a) | Effect::Del(a) => {
            collect_terms(&a.args, out);
        }
        Effect::And(es) => es.iter().for_each(|e| collect_effect_vars(e, out)),
        Effect::Forall(_, e) => collect_effect_vars(e, out),
        Effect::When(c, e) => {
            collect_formula_vars(c, out);
            collect_effect_vars(e, out);
        }
        Effect::Increase(f, v) => {
            collect_terms(&f.args, out);
            if let NumExpr::Function(g) = v {
                collect_terms(&g.args, out);
            }
        }
    }
}

/// Atoms of `f` with their polarity (`true` = positive), `imply`'s
/// antecedent and `not` flipping it.
fn atoms_with_polarity<'a>(f: &'a Formula, pos: bool, out: &mut Vec<(&'a Atom, bool)>) {
    match f {
        Formula::Atom(a) => out.push((a, pos)),
        Formula::Eq(..) => {}
        Formula::Not(g) => atoms_with_polarity(g, !pos, out),
        Formula::And(gs) | Formula::Or(gs) => {
            gs.iter().for_each(|g| atoms_with_polarity(g, pos, out))
        }
        Formula::Imply(a, b) => {
            atoms_with_polarity(a, !pos, out);
            atoms_with_polarity(b, pos, out);
        }
        Formula::Exists(_, g) | Formula::Forall(_, g) => atoms_with_polarity(g, pos, out),
    }
}

/// The stratum of every derived predicate of `d` (in order of first rule):
/// a predicate's stratum is at least that of each derived predicate in its
/// rules' bodies, and greater than that of each one it uses negated. `Err`
/// names the predicates of a cycle through a negation (sorted), which has no
/// stratification.
pub fn derived_strata(d: &Domain) -> Result<Vec<(Name, usize)>, Vec<Name>> {
    let mut preds: Vec<&Name> = Vec::new();
    for a in &d.axioms {
        if !preds.contains(&&a.predicate) {
            preds.push(&a.predicate);
        }
    }
    let index = |n: &Name| preds.iter().position(|p| *p == n);
    // (head, body predicate, negated)
    let mut edges: Vec<(usize, usize, bool)> = Vec::new();
    for a in &d.axioms {
        let Some(h) = index(&a.predicate) else {
            continue;
        };
        let mut atoms = Vec::new();
        atoms_with_polarity(&a.body, true, &mut atoms);
        for (atom, pos) in atoms {
            if let Some(q) = index(&atom.predicate) {
                edges.push((h, q, !pos));
            }
        }
    }
    let n = preds.len();
    let mut reach = vec![vec![false; n]; n];
    for &(h, q, _) in &edges {
        reach[h][q] = true;
    }
    for k in 0..n {
        let row_k = reach[k].clone();
        for row in reach.iter_mut().filter(|row| row[k]) {
            for (x, &y) in row.iter_mut().zip(&row_k) {
                *x |= y;
            }
        }
    }
    if let Some(&(h, q, _)) = edges
        .iter()
        .find(|&&(h, q, neg)| neg && (h == q || reach[q][h]))
    {
        let mut cycle: Vec<Name> = (0..n)
            .filter(|&r| r == h || r == q || (reach[h][r] && reach[r][h]))
            .map(|r| preds[r].clone())
            .collect();
        cycle.sort();
        return Err(cycle);
    }
    let mut stratum = vec![0usize; n];
    loop {
        let mut changed = false;
        for &(h, q, neg) in &edges {
            let want = stratum[q] + usize::from(neg);
            if stratum[h] < want {
                stratum[h] = want;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    Ok(preds.into_iter().cloned().zip(stratum).collect())
}

/// Checks the `:derived` rules of `d`.
fn check_axioms(d: &Domain, env: &Env<'_>, used: &mut Used, out: &mut Vec<Diagnostic>) {
    for ax in &d.axioms {
        used.note(
            Requirement::DerivedPredicates,
            ax.predicate.span,
            "`:derived`",
        );
        let owner = format!("derived predicate `{}`", ax.predicate);
        env.check_params(&ax.params, &owner, out);
        let mut scope: Vec<(&Name, &Type)> = Vec::new();
        for p in &ax.params {
            env.note_typing(&p.ty, p.name.span, used);
            scope.push((&p.name, &p.ty));
        }
        match env.predicates.get(&ax.predicate) {
            None => out.push(Diagnostic::error(
                ax.predicate.span,
                format!(
                    "`:derived` rule for undeclared predicate `{}` (declare it in `:predicates`)",
                    ax.predicate
                ),
            )),
            Some(decl) if decl.params.len() != ax.params.len() => out.push(Diagnostic::error(
                ax.predicate.span,
                format!(
                    "`:derived` rule for `{}` has {} parameter{}, but the predicate takes {}",
                    ax.predicate,
                    ax.params.len(),
                    if ax.params.len() == 1 { "" } else { "s" },
                    decl.params.len()
                ),
            )),
            Some(decl) => {
                for (p, q) in ax.params.iter().zip(&decl.params) {
                    if !env.types.overlaps(&p.ty, &q.ty) {
                        out.push(Diagnostic::error(
                            p.name.span,
                            format!(
                                "parameter `?{}` of the `:derived` rule for `{}` has type `{}`, \
                                 which never matches the predicate's `{}`",
                                p.name, ax.predicate, p.ty, q.ty
                            ),
                        ));
                    }
                }
            }
        }
        let at = (ax.predicate.span, owner.as_str());
        env.check_formula(&ax.body, &mut scope, at, used, out);
    }
    for a in &d.actions {
        if let Some(e) = &a.effect {
            let mut atoms = Vec::new();
            effect_atoms(e, &mut atoms);
            for atom in atoms {
                if d.is_derived(&atom.predicate) {
                    out.push(Diagnostic::error(
                        atom.predicate.span,
                        format!(
                            "action `{}` changes derived predicate `{}`; derived predicates \
                             are computed by their `:derived` rules and appear in no effect",
                            a.name, atom.predicate
                        ),
                    ));
                }
            }
        }
    }
    if let Err(cycle) = derived_strata(d) {
        let names: Vec<String> = cycle.iter().map(|n| format!("`{n}`")).collect();
        let at = d
            .axioms
            .iter()
            .find(|a| a.predicate == cycle[0])
            .map_or(d.name.span, |a| a.predicate.span);
        out.push(Diagnostic::error(
            at,
            format!(
                "derived predicates are not stratified: {} depend on each other through a \
                 negation, so their rules have no defined meaning",
                names.join(", ")
            ),
        ));
    }
}

fn effect_atoms<'a>(e: &'a Effect, out: &mut Vec<&'a Atom>) {
    match e {
        Effect::Add(a) | Effect::Del(a) => out.push(a),
        Effect::And(es) => es.iter().for_each(|e| effect_atoms(e, out)),
        Effect::Forall(_, e) | Effect::When(_, e) => effect_atoms(e, out),
        Effect::Increase(..) => {}
    }
}

/// Static checks of a domain on its own.
pub fn check_domain(d: &Domain) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    duplicate_requirements(&d.requirements, d.name.span, &mut out);
    let env = Env::new(d, &mut out);
    let mut used = Used::default();
    for t in d
        .types
        .iter()
        .chain(&d.constants)
        .chain(d.predicates.iter().flat_map(|p| &p.params))
        .chain(d.functions.iter().flat_map(|f| &f.params))
    {
        env.note_typing(&t.ty, t.name.span, &mut used);
    }
    if let Some(t) = d.types.first() {
        used.note(Requirement::Typing, t.name.span, "`:types`");
    }
    if let Some(f) = d.functions.first() {
        used.note(Requirement::ActionCosts, f.name.span, "`:functions`");
    }
    let mut names: Set<&Name> = Set::default();
    for a in &d.actions {
        if !names.insert(&a.name) {
            out.push(Diagnostic::error(
                a.name.span,
                format!("duplicate action `{}`", a.name),
            ));
        }
        let owner = format!("action `{}`", a.name);
        env.check_params(&a.params, &owner, &mut out);
        let mut scope: Vec<(&Name, &Type)> = Vec::new();
        for p in &a.params {
            env.note_typing(&p.ty, p.name.span, &mut used);
            scope.push((&p.name, &p.ty));
        }
        let at = (a.name.span, owner.as_str());
        if let Some(pre) = &a.precondition {
            env.check_formula(pre, &mut scope, at, &mut used, &mut out);
        }
        if let Some(eff) = &a.effect {
            env.check_effect(eff, &mut scope, at, &mut used, &mut out);
        }
        let mut mentioned: Set<&Name> = Set::default();
        if let Some(pre) = &a.precondition {
            collect_formula_vars(pre, &mut mentioned);
        }
        if let Some(eff) = &a.effect {
            collect_effect_vars(eff, &mut mentioned);
        }
        for p in &a.params {
            if !mentioned.contains(&p.name) {
                out.push(Diagnostic::warning(
                    p.name.span,
                    format!(
                        "parameter `?{}` of action `{}` is never used",
                        p.name, a.name
                    ),
                ));
            }
        }
    }
    check_axioms(d, &env, &mut used, &mut out);
    requirement_warnings(&d.requirements, &used, &mut out);
    out
}

/// Static checks of a problem against its domain (the domain's own
/// declaration errors are reported by [`check_domain`], not here).
pub fn check_problem(p: &Problem, d: &Domain) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let mut env = Env::new(d, &mut scratch);
    env.problem = true;
    if p.domain != d.name {
        out.push(Diagnostic::error(
            p.domain.span,
            format!(
                "problem `{}` is for domain `{}`, but the domain is `{}`",
                p.name, p.domain, d.name
            ),
        ));
    }
    duplicate_requirements(&p.requirements, p.name.span, &mut out);
    let mut used = Used::default();
    for o in &p.objects {
        env.check_type(&o.ty, &format!("object `{}`", o.name), &mut out);
        env.note_typing(&o.ty, o.name.span, &mut used);
        if d.constants.iter().any(|c| c.name == o.name) {
            out.push(Diagnostic::warning(
                o.name.span,
                format!("object `{}` is also declared as a domain constant", o.name),
            ));
            continue;
        }
        if env.consts.insert(&o.name, &o.ty).is_some() {
            out.push(Diagnostic::error(
                o.name.span,
                format!("duplicate object `{}`", o.name),
            ));
        }
    }
    let mut facts: Set<&Atom> = Set::default();
    let mut values: Set<&FunctionTerm> = Set::default();
    for e in &p.init {
        match e {
            InitElem::Atom(a) => {
                env.check_atom(a, &[], true, &mut out);
                if d.is_derived(&a.predicate) {
                    out.push(Diagnostic::error(
                        a.predicate.span,
                        format!(
                            "initial fact `{a}` is of derived predicate `{}`, which its \
                             `:derived` rules compute in every state",
                            a.predicate
                        ),
                    ));
                }
                if !facts.insert(a) {
                    out.push(Diagnostic::warning(
                        a.predicate.span,
                        format!("duplicate initial fact `{a}`"),
                    ));
                }
            }
            InitElem::Numeric(n) => {
                used.note(
                    Requirement::ActionCosts,
                    n.function.function.span,
                    "a numeric initial value",
                );
                env.check_fterm(&n.function, &[], true, &mut out);
                if n.value < 0.0 {
                    out.push(Diagnostic::error(
                        n.function.function.span,
                        format!("cost value must not be negative, got {}", n.value),
                    ));
                }
                if !values.insert(&n.function) {
                    out.push(Diagnostic::error(
                        n.function.function.span,
                        format!("value of `{}` is given twice", n.function),
                    ));
                }
            }
        }
    }
    let mut scope = Vec::new();
    let at = (p.name.span, "the goal");
    env.check_formula(&p.goal, &mut scope, at, &mut used, &mut out);
    if let Some(m) = &p.metric {
        used.note(Requirement::ActionCosts, p.name.span, "`:metric`");
        if let NumExpr::Function(f) = &m.expr {
            env.check_fterm(f, &[], true, &mut out);
        }
    }
    let mut declared = d.requirements.clone();
    declared.extend(p.requirements.iter().copied());
    requirement_warnings(&declared, &used, &mut out);
    out
}
