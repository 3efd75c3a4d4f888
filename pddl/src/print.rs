//! The canonical PDDL printer: `Display` for every AST node.
//!
//! Layout rules (stable, so the output can be diffed and snapshot-tested):
//! two-space indentation; one section, declaration, action field or initial
//! fact per line; typed lists group consecutive entries of the same type
//! (`?x ?y - block`) and omit `- object`; a formula or effect is printed on
//! one line when it fits in [`WIDTH`] columns, otherwise `and`/`or` put each
//! operand on its own line and other forms break their operands; numbers use
//! the shortest text that reads back as the same value.

use std::fmt::{self, Display, Write as _};

use super::ast::*;

/// The line width the printer tries to stay within.
pub const WIDTH: usize = 80;

impl Display for Requirement {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.keyword())
    }
}

impl Display for Type {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Type::Named(n) => write!(f, "{n}"),
            Type::Either(ns) => {
                f.write_str("(either")?;
                for n in ns {
                    write!(f, " {n}")?;
                }
                f.write_str(")")
            }
        }
    }
}

/// Writes a typed list, grouping runs of equal types; `vars` adds `?`.
fn write_typed(out: &mut impl fmt::Write, items: &[Typed], vars: bool) -> fmt::Result {
    let mut first = true;
    for (k, t) in items.iter().enumerate() {
        if !first {
            out.write_char(' ')?;
        }
        first = false;
        if vars {
            out.write_char('?')?;
        }
        out.write_str(t.name.as_str())?;
        let last_of_group = items.get(k + 1).is_none_or(|n| n.ty != t.ty);
        // `- object` may be omitted only at the very end of the list.
        if last_of_group && (k + 1 < items.len() || !t.ty.is_object()) {
            write!(out, " - {}", t.ty)?;
        }
    }
    Ok(())
}

/// Writes a typed list with each type group starting on its own line, and
/// long groups filled up to [`WIDTH`] columns (for `:objects` and friends).
fn write_typed_lines(out: &mut String, items: &[Typed], indent: usize) {
    let mut start = 0;
    while start < items.len() {
        let ty = &items[start].ty;
        let end = items[start..]
            .iter()
            .position(|t| &t.ty != ty)
            .map_or(items.len(), |p| start + p);
        out.push('\n');
        push_indent(out, indent);
        let mut col = indent;
        for (k, t) in items[start..end].iter().enumerate() {
            let w = t.name.as_str().len();
            if k > 0 {
                if col + 1 + w > WIDTH {
                    out.push('\n');
                    push_indent(out, indent);
                    col = indent;
                } else {
                    out.push(' ');
                    col += 1;
                }
            }
            out.push_str(t.name.as_str());
            col += w;
        }
        if end < items.len() || !ty.is_object() {
            let _ = write!(out, " - {ty}");
        }
        start = end;
    }
}

/// A display adapter for a typed list of variables (`?x ?y - t`).
pub struct TypedVars<'a>(pub &'a [Typed]);

impl Display for TypedVars<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_typed(f, self.0, true)
    }
}

impl Display for Typed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_typed(f, std::slice::from_ref(self), false)
    }
}

impl Display for Term {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_term(f, self)
    }
}

// Plain `write_str` calls rather than `write!`: init sections of big tasks
// print tens of thousands of atoms.
fn write_term(f: &mut impl fmt::Write, t: &Term) -> fmt::Result {
    if let Term::Var(_) = t {
        f.write_char('?')?;
    }
    f.write_str(t.name().as_str())
}

fn write_app(f: &mut impl fmt::Write, head: &Name, args: &[Term]) -> fmt::Result {
    f.write_char('(')?;
    f.write_str(head.as_str())?;
    for a in args {
        f.write_char(' ')?;
        write_term(f, a)?;
    }
    f.write_char(')')
}

impl Display for Atom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_app(f, &self.predicate, &self.args)
    }
}

impl Display for FunctionTerm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_app(f, &self.function, &self.args)
    }
}

/// Formats a number so that it reads back as the same `f64` (`3`, `0.5`).
fn write_number(f: &mut impl fmt::Write, v: f64) -> fmt::Result {
    if v == 0.0 {
        // Also maps -0 to 0: the parser never produces -0 from "0".
        return f.write_char('0');
    }
    write!(f, "{v}")
}

impl Display for NumExpr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NumExpr::Number(v) => write_number(f, *v),
            NumExpr::Function(t) => write!(f, "{t}"),
        }
    }
}

/// A node that the pretty printer can lay out flat or broken over lines.
trait Layout {
    /// The one-line form.
    fn flat(&self, out: &mut String);
    /// The broken form at `indent` (the first line is already positioned).
    fn broken(&self, out: &mut String, indent: usize);
}

fn push_indent(out: &mut String, indent: usize) {
    for _ in 0..indent {
        out.push(' ');
    }
}

/// Lays out `node` flat when it fits in the remaining width, else broken.
fn layout(node: &impl Layout, out: &mut String, indent: usize) {
    let mut flat = String::new();
    node.flat(&mut flat);
    if indent + flat.len() <= WIDTH {
        out.push_str(&flat);
    } else {
        node.broken(out, indent);
    }
}

/// `(head` + each child on its own line at indent+2 + `)`.
fn broken_list<T: Layout>(out: &mut String, head: &str, items: &[T], indent: usize) {
    out.push('(');
    out.push_str(head);
    for it in items {
        out.push('\n');
        push_indent(out, indent + 2);
        layout(it, out, indent + 2);
    }
    out.push(')');
}

impl Layout for Formula {
    fn flat(&self, out: &mut String) {
        let _ = match self {
            Formula::Atom(a) => write!(out, "{a}"),
            Formula::Eq(a, b) => write!(out, "(= {a} {b})"),
            Formula::Not(g) => {
                out.push_str("(not ");
                g.flat(out);
                write!(out, ")")
            }
            Formula::And(gs) | Formula::Or(gs) => {
                out.push_str(if matches!(self, Formula::And(_)) {
                    "(and"
                } else {
                    "(or"
                });
                for g in gs {
                    out.push(' ');
                    g.flat(out);
                }
                write!(out, ")")
            }
            Formula::Imply(a, b) => {
                out.push_str("(imply ");
                a.flat(out);
                out.push(' ');
                b.flat(out);
                write!(out, ")")
            }
            Formula::Exists(vs, g) | Formula::Forall(vs, g) => {
                let kw = if matches!(self, Formula::Exists(..)) {
                    "exists"
                } else {
                    "forall"
                };
                let _ = write!(out, "({kw} ({}) ", TypedVars(vs));
                g.flat(out);
                write!(out, ")")
            }
        };
    }

    fn broken(&self, out: &mut String, indent: usize) {
        match self {
            Formula::Atom(_) | Formula::Eq(..) => self.flat(out),
            Formula::And(gs) => broken_list(out, "and", gs, indent),
            Formula::Or(gs) => broken_list(out, "or", gs, indent),
            Formula::Not(g) => {
                out.push_str("(not ");
                layout(g.as_ref(), out, indent + 5);
                out.push(')');
            }
            Formula::Imply(a, b) => {
                out.push_str("(imply");
                for g in [a, b] {
                    out.push('\n');
                    push_indent(out, indent + 2);
                    layout(g.as_ref(), out, indent + 2);
                }
                out.push(')');
            }
            Formula::Exists(vs, g) | Formula::Forall(vs, g) => {
                let kw = if matches!(self, Formula::Exists(..)) {
                    "exists"
                } else {
                    "forall"
                };
                let _ = write!(out, "({kw} ({})", TypedVars(vs));
                out.push('\n');
                push_indent(out, indent + 2);
                layout(g.as_ref(), out, indent + 2);
                out.push(')');
            }
        }
    }
}

impl Layout for Effect {
    fn flat(&self, out: &mut String) {
        let _ = match self {
            Effect::Add(a) => write!(out, "{a}"),
            Effect::Del(a) => write!(out, "(not {a})"),
            Effect::And(es) => {
                out.push_str("(and");
                for e in es {
                    out.push(' ');
                    e.flat(out);
                }
                write!(out, ")")
            }
            Effect::Forall(vs, e) => {
                let _ = write!(out, "(forall ({}) ", TypedVars(vs));
                e.flat(out);
                write!(out, ")")
            }
            Effect::When(c, e) => {
                out.push_str("(when ");
                c.flat(out);
                out.push(' ');
                e.flat(out);
                write!(out, ")")
            }
            Effect::Increase(t, v) => write!(out, "(increase {t} {v})"),
        };
    }

    fn broken(&self, out: &mut String, indent: usize) {
        match self {
            Effect::Add(_) | Effect::Del(_) | Effect::Increase(..) => self.flat(out),
            Effect::And(es) => broken_list(out, "and", es, indent),
            Effect::Forall(vs, e) => {
                let _ = write!(out, "(forall ({})", TypedVars(vs));
                out.push('\n');
                push_indent(out, indent + 2);
                layout(e.as_ref(), out, indent + 2);
                out.push(')');
            }
            Effect::When(c, e) => {
                out.push_str("(when");
                out.push('\n');
                push_indent(out, indent + 2);
                layout(c, out, indent + 2);
                out.push('\n');
                push_indent(out, indent + 2);
                layout(e.as_ref(), out, indent + 2);
                out.push(')');
            }
        }
    }
}

impl Display for Formula {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        layout(self, &mut s, 0);
        f.write_str(&s)
    }
}

impl Display for Effect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        layout(self, &mut s, 0);
        f.write_str(&s)
    }
}

impl Display for PredicateDecl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        if !self.params.is_empty() {
            write!(f, " {}", TypedVars(&self.params))?;
        }
        f.write_str(")")
    }
}

impl Display for FunctionDecl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.name)?;
        if !self.params.is_empty() {
            write!(f, " {}", TypedVars(&self.params))?;
        }
        f.write_str(") - number")
    }
}

impl Axiom {
    fn write(&self, out: &mut String, indent: usize) {
        push_indent(out, indent);
        let _ = write!(out, "(:derived ({}", self.predicate);
        if !self.params.is_empty() {
            let _ = write!(out, " {}", TypedVars(&self.params));
        }
        out.push(')');
        out.push('\n');
        push_indent(out, indent + 2);
        layout(&self.body, out, indent + 2);
        out.push(')');
    }
}

impl Display for Axiom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        self.write(&mut s, 0);
        f.write_str(&s)
    }
}

impl Action {
    fn write(&self, out: &mut String, indent: usize) {
        push_indent(out, indent);
        let _ = write!(out, "(:action {}", self.name);
        let field = indent + 2;
        out.push('\n');
        push_indent(out, field);
        let _ = write!(out, ":parameters ({})", TypedVars(&self.params));
        if let Some(p) = &self.precondition {
            out.push('\n');
            push_indent(out, field);
            out.push_str(":precondition ");
            layout(p, out, field + ":precondition ".len());
        }
        if let Some(e) = &self.effect {
            out.push('\n');
            push_indent(out, field);
            out.push_str(":effect ");
            layout(e, out, field + ":effect ".len());
        }
        out.push(')');
    }
}

impl Display for Action {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        self.write(&mut s, 0);
        f.write_str(&s)
    }
}

fn write_requirements(out: &mut String, reqs: &[Requirement]) {
    if reqs.is_empty() {
        return;
    }
    out.push_str("\n  (:requirements");
    for r in reqs {
        let _ = write!(out, " {r}");
    }
    out.push(')');
}

/// Writes `(:section items)` on one line when short, else a group per line.
fn write_typed_section(out: &mut String, section: &str, items: &[Typed]) {
    let mut flat = String::new();
    let _ = write_typed(&mut flat, items, false);
    let _ = write!(out, "\n  ({section}");
    if 2 + section.len() + 3 + flat.len() <= WIDTH {
        let _ = write!(out, " {flat})");
    } else {
        write_typed_lines(out, items, 4);
        out.push(')');
    }
}

impl Display for Domain {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = String::new();
        let _ = write!(out, "(define (domain {})", self.name);
        write_requirements(&mut out, &self.requirements);
        if !self.types.is_empty() {
            write_typed_section(&mut out, ":types", &self.types);
        }
        if !self.constants.is_empty() {
            write_typed_section(&mut out, ":constants", &self.constants);
        }
        if !self.predicates.is_empty() {
            out.push_str("\n  (:predicates");
            for p in &self.predicates {
                let _ = write!(out, "\n    {p}");
            }
            out.push(')');
        }
        if !self.functions.is_empty() {
            out.push_str("\n  (:functions");
            for p in &self.functions {
                let _ = write!(out, "\n    {p}");
            }
            out.push(')');
        }
        for a in &self.axioms {
            out.push_str("\n\n");
            a.write(&mut out, 2);
        }
        for a in &self.actions {
            out.push_str("\n\n");
            a.write(&mut out, 2);
        }
        out.push_str(")\n");
        f.write_str(&out)
    }
}

impl Display for NumericFact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "(= {} ", self.function)?;
        write_number(f, self.value)?;
        f.write_str(")")
    }
}

impl Display for InitElem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitElem::Atom(a) => write!(f, "{a}"),
            InitElem::Numeric(n) => write!(f, "{n}"),
        }
    }
}

impl Display for Optimization {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Optimization::Minimize => "minimize",
            Optimization::Maximize => "maximize",
        })
    }
}

impl Display for Metric {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "(:metric {} {})", self.optimization, self.expr)
    }
}

impl Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = String::new();
        let _ = write!(out, "(define (problem {})", self.name);
        let _ = write!(out, "\n  (:domain {})", self.domain);
        write_requirements(&mut out, &self.requirements);
        if !self.objects.is_empty() {
            write_typed_section(&mut out, ":objects", &self.objects);
        }
        out.push_str("\n  (:init");
        for e in &self.init {
            let _ = write!(out, "\n    {e}");
        }
        out.push(')');
        out.push_str("\n  (:goal ");
        layout(&self.goal, &mut out, 10);
        out.push(')');
        if let Some(m) = &self.metric {
            let _ = write!(out, "\n  {m}");
        }
        out.push_str(")\n");
        f.write_str(&out)
    }
}

impl Display for super::parse::PddlFile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            super::parse::PddlFile::Domain(d) => write!(f, "{d}"),
            super::parse::PddlFile::Problem(p) => write!(f, "{p}"),
        }
    }
}
