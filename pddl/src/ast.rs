//! The PDDL abstract syntax tree shared by the parser, the printer, the static
//! checks, the graph compiler and the planner.
//!
//! Names keep the user's spelling for printing but compare, hash and order
//! case-insensitively (PDDL is case-insensitive). Every [`Name`] carries the
//! [`Span`] it was read from so that checks can point at the source; spans
//! never take part in equality, so `parse(print(ast)) == ast` holds.

use std::cmp::Ordering;
use std::fmt;
use std::hash::{Hash, Hasher};

/// A byte range in the source text plus its 1-based line and column of the start.
#[derive(Debug, Clone, Copy, Default)]
pub struct Span {
    /// Byte offset of the first byte.
    pub start: usize,
    /// Byte offset one past the last byte.
    pub end: usize,
    /// 1-based line of `start`; 0 when the node was built in code.
    pub line: u32,
    /// 1-based column (in characters) of `start`; 0 when built in code.
    pub column: u32,
}

impl Span {
    /// A span for nodes that were built in code rather than parsed.
    pub const SYNTHETIC: Span = Span {
        start: 0,
        end: 0,
        line: 0,
        column: 0,
    };

    /// Whether this span points into real source text.
    pub fn is_known(&self) -> bool {
        self.line > 0
    }
}

impl PartialEq for Span {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}
impl Eq for Span {}

/// A PDDL name (identifier): user spelling kept, compared case-insensitively.
///
/// Variables are stored without their leading `?`.
#[derive(Debug, Clone)]
pub struct Name {
    text: String,
    /// Where the name was read from ([`Span::SYNTHETIC`] when built in code).
    pub span: Span,
}

impl Name {
    /// A name built in code, without a source position.
    pub fn new(text: impl Into<String>) -> Self {
        Name {
            text: text.into(),
            span: Span::SYNTHETIC,
        }
    }

    /// A name read from source at `span`.
    pub fn with_span(text: impl Into<String>, span: Span) -> Self {
        Name {
            text: text.into(),
            span,
        }
    }

    /// The name as the user spelled it.
    pub fn as_str(&self) -> &str {
        &self.text
    }

    /// The lowercase form used for comparison.
    pub fn key(&self) -> String {
        self.text.to_ascii_lowercase()
    }

    /// Case-insensitive comparison with a plain string.
    pub fn is(&self, other: &str) -> bool {
        self.text.eq_ignore_ascii_case(other)
    }
}

impl PartialEq for Name {
    fn eq(&self, other: &Self) -> bool {
        self.text.eq_ignore_ascii_case(&other.text)
    }
}
impl Eq for Name {}

impl Hash for Name {
    fn hash<H: Hasher>(&self, state: &mut H) {
        for b in self.text.bytes() {
            state.write_u8(b.to_ascii_lowercase());
        }
        state.write_u8(0xff);
    }
}

impl PartialOrd for Name {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Name {
    fn cmp(&self, other: &Self) -> Ordering {
        let a = self.text.bytes().map(|b| b.to_ascii_lowercase());
        let b = other.text.bytes().map(|b| b.to_ascii_lowercase());
        a.cmp(b)
    }
}

impl fmt::Display for Name {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl From<&str> for Name {
    fn from(s: &str) -> Self {
        Name::new(s)
    }
}

/// A `:requirements` flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Requirement {
    /// `:strips`
    Strips,
    /// `:typing`
    Typing,
    /// `:negative-preconditions`
    NegativePreconditions,
    /// `:disjunctive-preconditions`
    DisjunctivePreconditions,
    /// `:equality`
    Equality,
    /// `:existential-preconditions`
    ExistentialPreconditions,
    /// `:universal-preconditions`
    UniversalPreconditions,
    /// `:quantified-preconditions`
    QuantifiedPreconditions,
    /// `:conditional-effects`
    ConditionalEffects,
    /// `:adl`
    Adl,
    /// `:action-costs`
    ActionCosts,
    /// `:derived-predicates` (PDDL 2.2 axioms)
    DerivedPredicates,
}

impl Requirement {
    /// All supported requirement flags, in canonical order.
    pub const ALL: [Requirement; 12] = [
        Requirement::Strips,
        Requirement::Typing,
        Requirement::NegativePreconditions,
        Requirement::DisjunctivePreconditions,
        Requirement::Equality,
        Requirement::ExistentialPreconditions,
        Requirement::UniversalPreconditions,
        Requirement::QuantifiedPreconditions,
        Requirement::ConditionalEffects,
        Requirement::Adl,
        Requirement::ActionCosts,
        Requirement::DerivedPredicates,
    ];

    /// The keyword as written in PDDL, with its leading colon.
    pub fn keyword(self) -> &'static str {
        match self {
            Requirement::Strips => ":strips",
            Requirement::Typing => ":typing",
            Requirement::NegativePreconditions => ":negative-preconditions",
            Requirement::DisjunctivePreconditions => ":disjunctive-preconditions",
            Requirement::Equality => ":equality",
            Requirement::ExistentialPreconditions => ":existential-preconditions",
            Requirement::UniversalPreconditions => ":universal-preconditions",
            Requirement::QuantifiedPreconditions => ":quantified-preconditions",
            Requirement::ConditionalEffects => ":conditional-effects",
            Requirement::Adl => ":adl",
            Requirement::ActionCosts => ":action-costs",
            Requirement::DerivedPredicates => ":derived-predicates",
        }
    }

    /// Looks up a keyword (with its colon, any case).
    pub fn from_keyword(s: &str) -> Option<Requirement> {
        Requirement::ALL
            .into_iter()
            .find(|r| r.keyword().eq_ignore_ascii_case(s))
    }
}

/// A type expression: a single type name or `(either t1 t2 ...)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Type {
    /// A named type (`object` when a typed list gives none).
    Named(Name),
    /// `(either t1 t2 ...)`.
    Either(Vec<Name>),
}

impl Type {
    /// The implicit root type `object`.
    pub fn object() -> Type {
        Type::Named(Name::new("object"))
    }

    /// Whether this is exactly the root type `object`.
    pub fn is_object(&self) -> bool {
        matches!(self, Type::Named(n) if n.is("object"))
    }
}

/// One entry of a typed list: `x - t` (the type is `object` when omitted).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Typed {
    /// The declared name (a variable's name without `?`).
    pub name: Name,
    /// Its type.
    pub ty: Type,
}

impl Typed {
    /// A typed entry built in code.
    pub fn new(name: impl Into<Name>, ty: Type) -> Self {
        Typed {
            name: name.into(),
            ty,
        }
    }
}

impl From<String> for Name {
    fn from(s: String) -> Self {
        Name::new(s)
    }
}

/// A term: a variable (`?x`, stored without `?`) or a constant/object name.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Term {
    /// A variable; the name is stored without the leading `?`.
    Var(Name),
    /// A constant or object.
    Const(Name),
}

impl Term {
    /// The name of the variable or constant.
    pub fn name(&self) -> &Name {
        match self {
            Term::Var(n) | Term::Const(n) => n,
        }
    }
}

/// A predicate applied to terms: `(on ?x b)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Atom {
    /// The predicate name.
    pub predicate: Name,
    /// The arguments.
    pub args: Vec<Term>,
}

/// A goal description / precondition formula.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Formula {
    /// A predicate atom.
    Atom(Atom),
    /// `(= t1 t2)`.
    Eq(Term, Term),
    /// `(not f)`.
    Not(Box<Formula>),
    /// `(and f...)`; `(and)` is true.
    And(Vec<Formula>),
    /// `(or f...)`; `(or)` is false.
    Or(Vec<Formula>),
    /// `(imply a b)`.
    Imply(Box<Formula>, Box<Formula>),
    /// `(exists (vars) f)`.
    Exists(Vec<Typed>, Box<Formula>),
    /// `(forall (vars) f)`.
    Forall(Vec<Typed>, Box<Formula>),
}

impl Formula {
    /// The empty conjunction (always true).
    pub fn truth() -> Formula {
        Formula::And(Vec::new())
    }
}

/// A numeric function applied to terms: `(total-cost)`, `(road-length ?a ?b)`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FunctionTerm {
    /// The function name.
    pub function: Name,
    /// The arguments.
    pub args: Vec<Term>,
}

/// A numeric expression, as far as action costs need it.
#[derive(Debug, Clone, PartialEq)]
pub enum NumExpr {
    /// A numeric literal.
    Number(f64),
    /// The value of a function term.
    Function(FunctionTerm),
}

/// An action effect.
#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// `(and e...)`.
    And(Vec<Effect>),
    /// An atom made true.
    Add(Atom),
    /// `(not atom)`: an atom made false.
    Del(Atom),
    /// `(forall (vars) e)`.
    Forall(Vec<Typed>, Box<Effect>),
    /// `(when condition e)`.
    When(Formula, Box<Effect>),
    /// `(increase (f ...) expr)`, e.g. `(increase (total-cost) 3)`.
    Increase(FunctionTerm, NumExpr),
}

/// A predicate declaration in `:predicates`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct PredicateDecl {
    /// The predicate name.
    pub name: Name,
    /// Typed parameters (names without `?`).
    pub params: Vec<Typed>,
}

/// A function declaration in `:functions` (result type `number`).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FunctionDecl {
    /// The function name.
    pub name: Name,
    /// Typed parameters (names without `?`).
    pub params: Vec<Typed>,
}

/// An action schema.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// The action name.
    pub name: Name,
    /// Typed parameters (names without `?`).
    pub params: Vec<Typed>,
    /// The precondition; `None` when the action has none.
    pub precondition: Option<Formula>,
    /// The effect; `None` when the action has none.
    pub effect: Option<Effect>,
}

/// A derived-predicate rule (PDDL 2.2 axiom): `(:derived (p ?x - t ...) body)`.
///
/// The head atom holds in a state exactly when some rule for its predicate
/// has a true body; a predicate with rules is derived and appears in no
/// effect and no `:init`. Variables of the body that are not in the head
/// must be quantified.
#[derive(Debug, Clone, PartialEq)]
pub struct Axiom {
    /// The derived predicate.
    pub predicate: Name,
    /// The head's typed variables (names without `?`).
    pub params: Vec<Typed>,
    /// The rule's body.
    pub body: Formula,
}

/// A PDDL domain.
#[derive(Debug, Clone, PartialEq)]
pub struct Domain {
    /// `(domain NAME)`.
    pub name: Name,
    /// `:requirements`, in source order.
    pub requirements: Vec<Requirement>,
    /// `:types`: each declared type with its supertype(s).
    pub types: Vec<Typed>,
    /// `:constants`.
    pub constants: Vec<Typed>,
    /// `:predicates`.
    pub predicates: Vec<PredicateDecl>,
    /// `:functions`.
    pub functions: Vec<FunctionDecl>,
    /// `:derived` rules in source order.
    pub axioms: Vec<Axiom>,
    /// `:action` schemas in source order.
    pub actions: Vec<Action>,
}

impl Domain {
    /// Whether `predicate` is derived (the head of some `:derived` rule).
    pub fn is_derived(&self, predicate: &Name) -> bool {
        self.axioms.iter().any(|a| &a.predicate == predicate)
    }
}

/// A ground numeric fact in `:init`: `(= (f o...) v)`.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericFact {
    /// The function term (arguments are objects).
    pub function: FunctionTerm,
    /// The value.
    pub value: f64,
}

/// One element of `:init`.
#[derive(Debug, Clone, PartialEq)]
pub enum InitElem {
    /// A true ground atom.
    Atom(Atom),
    /// A numeric fluent value.
    Numeric(NumericFact),
}

/// Whether the metric is minimized or maximized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Optimization {
    /// `minimize`.
    Minimize,
    /// `maximize`.
    Maximize,
}

/// `(:metric minimize expr)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Metric {
    /// The direction.
    pub optimization: Optimization,
    /// The expression.
    pub expr: NumExpr,
}

/// A PDDL problem.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// `(problem NAME)`.
    pub name: Name,
    /// `(:domain NAME)`.
    pub domain: Name,
    /// `:requirements` of the problem, if any.
    pub requirements: Vec<Requirement>,
    /// `:objects`.
    pub objects: Vec<Typed>,
    /// `:init`.
    pub init: Vec<InitElem>,
    /// `:goal`.
    pub goal: Formula,
    /// `:metric`, if any.
    pub metric: Option<Metric>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    #[test]
    fn names_compare_case_insensitively_but_keep_spelling() {
        let a = Name::new("Pick-Up");
        let b = Name::new("pick-up");
        assert_eq!(a, b);
        assert_eq!(a.as_str(), "Pick-Up");
        assert_eq!(a.to_string(), "Pick-Up");
        let set: BTreeSet<Name> = [a, b].into_iter().collect();
        assert_eq!(set.len(), 1);
    }

    #[test]
    fn spans_do_not_take_part_in_equality() {
        let s = Span {
            start: 3,
            end: 5,
            line: 1,
            column: 4,
        };
        assert_eq!(Name::with_span("x", s), Name::new("X"));
        assert!(s.is_known());
        assert!(!Span::SYNTHETIC.is_known());
    }

    #[test]
    fn requirement_keywords_round_trip() {
        for r in Requirement::ALL {
            assert_eq!(Requirement::from_keyword(r.keyword()), Some(r));
        }
        assert_eq!(Requirement::from_keyword(":ADL"), Some(Requirement::Adl));
        assert_eq!(Requirement::from_keyword(":durative-actions"), None);
        assert_eq!(
            Requirement::from_keyword(":Derived-Predicates"),
            Some(Requirement::DerivedPredicates)
        );
    }
}
