//! The PDDL parser, written with nom.
//!
//! Grammar (PDDL 3.1, the subset this layer supports):
//!
//! ```text
//! file        ::= domain | problem
//! domain      ::= "(" "define" "(" "domain" NAME ")" dsection* ")"
//! dsection    ::= "(" ":requirements" REQ* ")" | "(" ":types" typed(NAME) ")"
//!               | "(" ":constants" typed(NAME) ")" | "(" ":predicates" ("(" NAME typed(VAR) ")")* ")"
//!               | "(" ":functions" fdecls ")" | derived | action
//! derived     ::= "(" ":derived" "(" NAME typed(VAR) ")" gd ")"
//! action      ::= "(" ":action" NAME [":parameters" "(" typed(VAR) ")"]
//!                 [":precondition" gd] [":effect" effect] ")"
//! gd          ::= "(" "and" gd* ")" | "(" "or" gd* ")" | "(" "not" gd ")" | "(" "imply" gd gd ")"
//!               | "(" ("exists"|"forall") "(" typed(VAR) ")" gd ")" | "(" "=" term term ")" | atom
//! effect      ::= "(" "and" effect* ")" | "(" "not" atom ")" | "(" "forall" "(" typed(VAR) ")" effect ")"
//!               | "(" "when" gd effect ")" | "(" "increase" fterm numexpr ")" | atom
//! problem     ::= "(" "define" "(" "problem" NAME ")" psection* ")"
//! psection    ::= "(" ":domain" NAME ")" | "(" ":requirements" REQ* ")" | "(" ":objects" typed(NAME) ")"
//!               | "(" ":init" (atom | "(" "=" fterm NUMBER ")")* ")" | "(" ":goal" gd ")"
//!               | "(" ":metric" ("minimize"|"maximize") numexpr ")"
//! typed(X)    ::= (X+ "-" type)* X*        type ::= NAME | "(" "either" NAME+ ")"
//! ```
//!
//! Keywords match case-insensitively (`tag_no_case`); after a keyword the
//! parser commits (`cut`), so errors point at the real place. Formulas and
//! effects carry a depth counter: nesting deeper than [`MAX_DEPTH`] is an
//! error, never a stack overflow.

use std::cell::Cell;

use nom::bytes::complete::{tag_no_case, take_while1};
use nom::combinator::{all_consuming, cut};
use nom::error::ErrorKind;
use nom::{IResult, Parser};

use super::ast::*;
use super::error::{ParseError, ParseErrorKind, describe_token};

/// The deepest nesting of formulas and effects the parser accepts.
pub const MAX_DEPTH: usize = 128;

/// A parsed PDDL file: either a domain or a problem.
#[derive(Debug, Clone, PartialEq)]
pub enum PddlFile {
    /// A `(define (domain ...))` file.
    Domain(Domain),
    /// A `(define (problem ...))` file.
    Problem(Problem),
}

/// Parses a domain file.
pub fn parse_domain(src: &str) -> Result<Domain, ParseError> {
    match run(src, Want::Domain)? {
        PddlFile::Domain(d) => Ok(d),
        PddlFile::Problem(_) => unreachable_kind(src),
    }
}

/// Parses a problem file.
pub fn parse_problem(src: &str) -> Result<Problem, ParseError> {
    match run(src, Want::Problem)? {
        PddlFile::Problem(p) => Ok(p),
        PddlFile::Domain(_) => unreachable_kind(src),
    }
}

/// Parses a domain or a problem file, whichever it is.
pub fn parse_file(src: &str) -> Result<PddlFile, ParseError> {
    run(src, Want::Any)
}

/// Parses raw bytes (checks UTF-8 first, reporting the first bad byte's position).
pub fn parse_bytes(bytes: &[u8]) -> Result<PddlFile, ParseError> {
    match std::str::from_utf8(bytes) {
        Ok(src) => parse_file(src),
        Err(e) => {
            let good = e.valid_up_to();
            // Safe: the prefix up to `valid_up_to` is valid UTF-8.
            let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
            let cx = Cx::new(prefix);
            let (line, column) = cx.line_col(good);
            let bad = bytes.get(good).copied().unwrap_or(0);
            Err(ParseError {
                kind: ParseErrorKind::NotUtf8,
                message: format!("invalid UTF-8 (byte 0x{bad:02x})"),
                span: Span {
                    start: good,
                    end: good + 1,
                    line,
                    column,
                },
                found: format!("byte 0x{bad:02x}"),
                expected: "UTF-8 text".to_string(),
                context: Box::default(),
            })
        }
    }
}

/// Never reached: `run` checks the kind; kept total instead of panicking.
fn unreachable_kind<T>(src: &str) -> Result<T, ParseError> {
    Err(ParseError {
        kind: ParseErrorKind::Syntax,
        message: "internal error: wrong file kind".to_string(),
        span: Span {
            start: 0,
            end: src.len().min(1),
            line: 1,
            column: 1,
        },
        found: String::new(),
        expected: String::new(),
        context: Box::default(),
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Want {
    Domain,
    Problem,
    Any,
}

fn run(src: &str, want: Want) -> Result<PddlFile, ParseError> {
    let cx = Cx::new(src);
    let res = all_consuming(|i| {
        let (i, f) = cx.file(i, want)?;
        Ok((ws(i), f))
    })
    .parse(src);
    match res {
        Ok((_, f)) => Ok(f),
        Err(nom::Err::Error(e)) | Err(nom::Err::Failure(e)) => Err(cx.convert(e)),
        Err(nom::Err::Incomplete(_)) => {
            Err(cx.convert(PErr::expected(&src[src.len()..], "more input")))
        }
    }
}

// ---------------------------------------------------------------------------
// Errors inside the parser

#[derive(Debug)]
enum Ek {
    Expected(String),
    Unsupported(String),
    TooDeep,
    Message(String),
}

/// The nom error type: a position (the remaining input), what went wrong and
/// the breadcrumb frames collected while the error propagates outwards.
#[derive(Debug)]
pub(crate) struct PErr<'a> {
    at: &'a str,
    kind: Ek,
    frames: Vec<String>,
}

impl<'a> PErr<'a> {
    fn expected(at: &'a str, what: impl Into<String>) -> Self {
        PErr {
            at,
            kind: Ek::Expected(what.into()),
            frames: Vec::new(),
        }
    }
}

impl<'a> nom::error::ParseError<&'a str> for PErr<'a> {
    fn from_error_kind(at: &'a str, kind: ErrorKind) -> Self {
        let what = match kind {
            ErrorKind::Eof => "end of input",
            ErrorKind::Tag => "a keyword",
            ErrorKind::TakeWhile1 => "a name",
            _ => "valid PDDL",
        };
        PErr::expected(at, what)
    }

    fn append(_: &'a str, _: ErrorKind, other: Self) -> Self {
        other
    }
}

type Res<'a, T> = IResult<&'a str, T, PErr<'a>>;

fn fail<'a, T>(at: &'a str, what: impl Into<String>) -> Res<'a, T> {
    Err(nom::Err::Failure(PErr::expected(at, what)))
}

/// Enters a parenthesised form at nesting `depth`: the text after its `(`,
/// or an error when there is no `(` or the nesting is deeper than [`MAX_DEPTH`].
fn enter<'a>(i: &'a str, depth: usize, expected: &str) -> Res<'a, ()> {
    let j = ws(i);
    let Some(inner) = j.strip_prefix('(') else {
        return fail(j, expected);
    };
    if depth >= MAX_DEPTH {
        return Err(nom::Err::Failure(PErr {
            at: j,
            kind: Ek::TooDeep,
            frames: Vec::new(),
        }));
    }
    Ok((inner, ()))
}

fn fail_msg<'a, T>(at: &'a str, msg: impl Into<String>) -> Res<'a, T> {
    Err(nom::Err::Failure(PErr {
        at,
        kind: Ek::Message(msg.into()),
        frames: Vec::new(),
    }))
}

fn unsupported<'a, T>(at: &'a str, feature: impl Into<String>) -> Res<'a, T> {
    Err(nom::Err::Failure(PErr {
        at,
        kind: Ek::Unsupported(feature.into()),
        frames: Vec::new(),
    }))
}

/// Adds a breadcrumb frame to an error passing through.
fn frame<'a, T>(r: Res<'a, T>, f: impl FnOnce() -> String) -> Res<'a, T> {
    r.map_err(|e| {
        e.map(|mut pe| {
            pe.frames.push(f());
            pe
        })
    })
}

// ---------------------------------------------------------------------------
// Lexical helpers

fn is_delim(b: u8) -> bool {
    b.is_ascii_whitespace() || b == b'(' || b == b')' || b == b';' || b == b'?'
}

fn is_name_start(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// Skips whitespace and `;` comments.
fn ws(mut i: &str) -> &str {
    loop {
        let b = i.as_bytes();
        let mut k = 0;
        while k < b.len() && b[k].is_ascii_whitespace() {
            k += 1;
        }
        if k < b.len() && b[k] == b';' {
            while k < b.len() && b[k] != b'\n' {
                k += 1;
            }
            i = &i[k..];
            continue;
        }
        return &i[k..];
    }
}

/// The next word (up to a delimiter) after whitespace: (its position, the word, the rest).
fn word(i: &str) -> (&str, &str, &str) {
    let at = ws(i);
    let n = at.bytes().position(is_delim).unwrap_or(at.len());
    (at, &at[..n], &at[n..])
}

fn open(i: &str) -> Res<'_, ()> {
    let i = ws(i);
    match i.strip_prefix('(') {
        Some(r) => Ok((r, ())),
        None => fail(i, "`(`"),
    }
}

fn close(i: &str) -> Res<'_, ()> {
    let i = ws(i);
    match i.strip_prefix(')') {
        Some(r) => Ok((r, ())),
        None => fail(i, "`)`"),
    }
}

fn at_close(i: &str) -> bool {
    ws(i).starts_with(')')
}

/// A keyword (case-insensitive) that must end at a delimiter.
fn keyword<'a>(i: &'a str, kw: &'static str) -> Res<'a, &'a str> {
    let i = ws(i);
    let r: Res<'a, &'a str> = tag_no_case(kw)(i);
    match r {
        Ok((rest, m)) if rest.as_bytes().first().is_none_or(|&b| is_delim(b)) => Ok((rest, m)),
        _ => fail(i, format!("`{kw}`")),
    }
}

/// Words that cannot be predicate names because they start formulas/effects.
pub const RESERVED_WORDS: [&str; 16] = [
    "and",
    "or",
    "not",
    "imply",
    "exists",
    "forall",
    "when",
    "increase",
    "decrease",
    "assign",
    "scale-up",
    "scale-down",
    "either",
    "preference",
    "define",
    "=",
];

fn is_reserved(w: &str) -> bool {
    RESERVED_WORDS.iter().any(|r| r.eq_ignore_ascii_case(w))
}

/// Numeric literal: `-?[0-9]+(.[0-9]+)?`.
fn number(i: &str) -> Res<'_, f64> {
    let i = ws(i);
    let b = i.as_bytes();
    let mut k = 0;
    if b.first() == Some(&b'-') {
        k = 1;
    }
    let digits_start = k;
    while k < b.len() && b[k].is_ascii_digit() {
        k += 1;
    }
    if k == digits_start {
        return fail(i, "a number");
    }
    if k < b.len() && b[k] == b'.' {
        let frac = k + 1;
        k = frac;
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
        if k == frac {
            return fail(i, "a number");
        }
    }
    if k < b.len() && !is_delim(b[k]) {
        return fail(i, "a number");
    }
    match i[..k].parse::<f64>() {
        Ok(v) if v.is_finite() => Ok((&i[k..], v)),
        _ => fail(i, "a finite number"),
    }
}

// ---------------------------------------------------------------------------
// The grammar

/// Parser state: the whole source (for positions) and a line/column cursor.
struct Cx<'a> {
    src: &'a str,
    /// (byte offset, line, column) of the last position computed.
    cursor: Cell<(usize, u32, u32)>,
}

impl<'a> Cx<'a> {
    fn new(src: &'a str) -> Self {
        Cx {
            src,
            cursor: Cell::new((0, 1, 1)),
        }
    }

    fn offset(&self, rest: &str) -> usize {
        self.src.len() - rest.len()
    }

    /// Line and column of a byte offset; amortized linear for increasing offsets.
    fn line_col(&self, off: usize) -> (u32, u32) {
        let (o, line, col) = self.cursor.get();
        let (line, col) = if off < o {
            // Backwards (a backtracking parser, or a span computed after
            // an inner one): from the cursor, not from the start of the
            // file, which made every variable's span a scan of the file.
            line_col_back(self.src.as_bytes(), (o, line, col), off)
        } else {
            line_col_forward(self.src.as_bytes(), (o, line, col), off)
        };
        self.cursor.set((off, line, col));
        (line, col)
    }

    fn span(&self, at: &str, len: usize) -> Span {
        let start = self.offset(at);
        let (line, column) = self.line_col(start);
        Span {
            start,
            end: start + len,
            line,
            column,
        }
    }

    fn convert(&self, e: PErr<'a>) -> ParseError {
        let (found, len) = describe_token(e.at);
        let span = self.span(e.at, len);
        let mut context = e.frames;
        context.reverse();
        let (kind, message, expected) = match e.kind {
            Ek::Expected(what) => (
                ParseErrorKind::Syntax,
                format!("expected {what}, found {found}"),
                what,
            ),
            Ek::Unsupported(feature) => (
                ParseErrorKind::Unsupported,
                format!("unsupported: {feature}"),
                String::new(),
            ),
            Ek::TooDeep => (
                ParseErrorKind::TooDeep,
                format!("nesting deeper than {MAX_DEPTH} levels"),
                String::new(),
            ),
            Ek::Message(m) => (ParseErrorKind::Syntax, m, String::new()),
        };
        ParseError {
            kind,
            message,
            span,
            found,
            expected,
            context: context.into_boxed_slice(),
        }
    }

    fn name(&self, i: &'a str, what: &str) -> Res<'a, Name> {
        let i = ws(i);
        if !i.chars().next().is_some_and(is_name_start) {
            return fail(i, what);
        }
        let (rest, text) = take_while1(is_name_char).parse(i)?;
        if rest.as_bytes().first().is_some_and(|&b| !is_delim(b)) {
            return fail(i, what);
        }
        Ok((rest, Name::with_span(text, self.span(i, text.len()))))
    }

    fn var(&self, i: &'a str) -> Res<'a, Name> {
        let i = ws(i);
        match i.strip_prefix('?') {
            Some(r) if r.chars().next().is_some_and(is_name_start) => {
                let (rest, n) = self.name(r, "a variable (`?name`)")?;
                Ok((
                    rest,
                    Name::with_span(n.as_str(), self.span(i, n.as_str().len() + 1)),
                ))
            }
            _ => fail(i, "a variable (`?name`)"),
        }
    }

    fn term(&self, i: &'a str, allow_vars: bool) -> Res<'a, Term> {
        let j = ws(i);
        if j.starts_with('?') {
            if !allow_vars {
                return fail(j, "an object name");
            }
            let (r, v) = self.var(j)?;
            return Ok((r, Term::Var(v)));
        }
        if j.starts_with('(') {
            return unsupported(j, "function terms as arguments (numeric fluents)");
        }
        let what = if allow_vars {
            "a term (`?var` or a name) or `)`"
        } else {
            "an object name or `)`"
        };
        let (r, n) = self.name(j, what)?;
        Ok((r, Term::Const(n)))
    }

    fn terms(&self, mut i: &'a str, allow_vars: bool) -> Res<'a, Vec<Term>> {
        let mut out = Vec::new();
        while !at_close(i) {
            let (r, t) = self.term(i, allow_vars)?;
            out.push(t);
            i = r;
        }
        Ok((i, out))
    }

    fn type_expr(&self, i: &'a str) -> Res<'a, Type> {
        let j = ws(i);
        if let Some(r) = j.strip_prefix('(') {
            let (r, _) = keyword(r, "either")?;
            let (mut r, first) = cut(|x| self.name(x, "a type name")).parse(r)?;
            let mut names = vec![first];
            while !at_close(r) {
                let (r2, n) = self.name(r, "a type name or `)`")?;
                names.push(n);
                r = r2;
            }
            let (r, _) = close(r)?;
            return Ok((r, Type::Either(names)));
        }
        let (r, n) = self.name(j, "a type (a name or `(either ...)`)")?;
        Ok((r, Type::Named(n)))
    }

    /// `typed(X)`: items then optional `- type`, repeated, until `)` (not consumed).
    fn typed_list(&self, mut i: &'a str, vars: bool) -> Res<'a, Vec<Typed>> {
        let mut out: Vec<Typed> = Vec::new();
        let mut untyped_from = 0;
        loop {
            let j = ws(i);
            match j.as_bytes().first() {
                Some(b')') | None => return Ok((j, out)),
                Some(b'-') => {
                    if untyped_from == out.len() {
                        return fail(j, if vars { "a variable" } else { "a name" });
                    }
                    let (r, ty) = self.type_expr(&j[1..])?;
                    for t in &mut out[untyped_from..] {
                        t.ty = ty.clone();
                    }
                    untyped_from = out.len();
                    i = r;
                }
                _ => {
                    let (r, n) = if vars {
                        self.var(j)?
                    } else {
                        self.name(j, "a name, `-` or `)`")?
                    };
                    out.push(Typed {
                        name: n,
                        ty: Type::object(),
                    });
                    i = r;
                }
            }
        }
    }

    fn requirements(&self, mut i: &'a str, out: &mut Vec<Requirement>) -> Res<'a, ()> {
        loop {
            if at_close(i) {
                return Ok((i, ()));
            }
            let (at, w, rest) = word(i);
            if !w.starts_with(':') {
                return fail(at, "a requirement flag (`:strips`, `:typing`, ...) or `)`");
            }
            if let Some(r) = Requirement::from_keyword(w) {
                out.push(r);
            } else if let Some(feature) = unsupported_requirement(w) {
                return unsupported(at, feature);
            } else {
                return fail_msg(at, format!("unknown requirement `{}`", w.escape_debug()));
            }
            i = rest;
        }
    }

    fn file(&self, i: &'a str, want: Want) -> Res<'a, PddlFile> {
        let (i, _) = open(i)?;
        let (i, _) = keyword(i, "define")?;
        cut(|i| {
            let (i, _) = open(i)?;
            let (at, w, rest) = word(i);
            let is_domain = w.eq_ignore_ascii_case("domain");
            let is_problem = w.eq_ignore_ascii_case("problem");
            match want {
                Want::Domain if !is_domain => return fail(at, "`domain`"),
                Want::Problem if !is_problem => return fail(at, "`problem`"),
                _ if !is_domain && !is_problem => return fail(at, "`domain` or `problem`"),
                _ => {}
            }
            let (i, name) = self.name(rest, "a name")?;
            let (i, _) = close(i)?;
            if is_domain {
                let (i, d) = frame(self.domain_body(i, name.clone()), || {
                    format!("(define (domain {name}))")
                })?;
                Ok((i, PddlFile::Domain(d)))
            } else {
                let (i, p) = frame(self.problem_body(i, name.clone()), || {
                    format!("(define (problem {name}))")
                })?;
                Ok((i, PddlFile::Problem(p)))
            }
        })
        .parse(i)
    }

    fn domain_body(&self, mut i: &'a str, name: Name) -> Res<'a, Domain> {
        let mut d = Domain {
            name,
            requirements: Vec::new(),
            types: Vec::new(),
            constants: Vec::new(),
            predicates: Vec::new(),
            functions: Vec::new(),
            axioms: Vec::new(),
            actions: Vec::new(),
        };
        let mut seen: Vec<&'static str> = Vec::new();
        loop {
            let j = ws(i);
            if let Some(r) = j.strip_prefix(')') {
                return Ok((r, d));
            }
            let Some(j2) = j.strip_prefix('(') else {
                return fail(j, "`(` starting a domain section, or `)`");
            };
            let (at, w, rest) = word(j2);
            let section = DOMAIN_SECTIONS
                .iter()
                .copied()
                .find(|s| s.eq_ignore_ascii_case(w));
            if let Some(s) = section
                && s != ":action"
                && s != ":derived"
            {
                if seen.contains(&s) {
                    return fail_msg(at, format!("duplicate `{s}` section"));
                }
                seen.push(s);
            }
            let rest = match section {
                Some(":requirements") => {
                    let (r, _) = frame(self.requirements(rest, &mut d.requirements), || {
                        "(:requirements ...)".into()
                    })?;
                    r
                }
                Some(":types") => {
                    let (r, t) = frame(self.typed_list(rest, false), || "(:types ...)".into())?;
                    d.types = t;
                    r
                }
                Some(":constants") => {
                    let (r, t) = frame(self.typed_list(rest, false), || "(:constants ...)".into())?;
                    d.constants = t;
                    r
                }
                Some(":predicates") => {
                    let (r, p) = frame(self.predicates(rest), || "(:predicates ...)".into())?;
                    d.predicates = p;
                    r
                }
                Some(":functions") => {
                    let (r, f) = frame(self.functions(rest), || "(:functions ...)".into())?;
                    d.functions = f;
                    r
                }
                Some(":derived") => {
                    let (r, a) = self.axiom(rest)?;
                    d.axioms.push(a);
                    r
                }
                Some(_) => {
                    let (r, a) = self.action(rest)?;
                    d.actions.push(a);
                    r
                }
                None => {
                    let feature = if w.eq_ignore_ascii_case(":durative-action") {
                        Some("durative actions")
                    } else if w.eq_ignore_ascii_case(":constraints") {
                        Some("constraints")
                    } else if w.eq_ignore_ascii_case(":process") || w.eq_ignore_ascii_case(":event")
                    {
                        Some("processes and events")
                    } else {
                        None
                    };
                    return match feature {
                        Some(f) => unsupported(at, f),
                        None => fail(
                            at,
                            "a domain section (`:requirements`, `:types`, `:constants`, \
                             `:predicates`, `:functions`, `:derived` or `:action`)",
                        ),
                    };
                }
            };
            let (r, _) = close(rest)?;
            i = r;
        }
    }

    fn predicates(&self, mut i: &'a str) -> Res<'a, Vec<PredicateDecl>> {
        let mut out = Vec::new();
        while !at_close(i) {
            let (r, _) = open(i)?;
            let (r, name) = self.name(r, "a predicate name")?;
            let (r, params) = frame(self.typed_list(r, true), || format!("({name} ...)"))?;
            let (r, _) = close(r)?;
            out.push(PredicateDecl { name, params });
            i = r;
        }
        Ok((i, out))
    }

    fn functions(&self, mut i: &'a str) -> Res<'a, Vec<FunctionDecl>> {
        let mut out = Vec::new();
        loop {
            let j = ws(i);
            if j.starts_with(')') {
                return Ok((j, out));
            }
            if let Some(r) = j.strip_prefix('-') {
                if out.is_empty() {
                    return fail(j, "`(` starting a function declaration");
                }
                let (r, ty) = self.type_expr(r)?;
                if !matches!(&ty, Type::Named(n) if n.is("number")) {
                    return unsupported(
                        ws(&j[1..]),
                        "object fluents (function type other than `number`)",
                    );
                }
                i = r;
                continue;
            }
            let (r, _) = open(j)?;
            let (r, name) = self.name(r, "a function name")?;
            let (r, params) = frame(self.typed_list(r, true), || format!("({name} ...)"))?;
            let (r, _) = close(r)?;
            out.push(FunctionDecl { name, params });
            i = r;
        }
    }

    /// `"(" NAME typed(VAR) ")" gd` after `:derived`.
    fn axiom(&self, i: &'a str) -> Res<'a, Axiom> {
        let (r, _) = open(i)?;
        let (r, predicate) = self.name(r, "a derived predicate name")?;
        let label = predicate.clone();
        frame(
            (|r| {
                let (r, params) = self.typed_list(r, true)?;
                let (r, _) = close(r)?;
                let (r, body) = self.formula(r, 0)?;
                Ok((ws(r), (params, body)))
            })(r),
            || format!("(:derived ({label} ...))"),
        )
        .map(|(r, (params, body))| {
            (
                r,
                Axiom {
                    predicate,
                    params,
                    body,
                },
            )
        })
    }

    fn action(&self, i: &'a str) -> Res<'a, Action> {
        let (i, name) = self.name(i, "an action name")?;
        let label = name.clone();
        frame(self.action_body(i, name), || format!("(:action {label})"))
    }

    fn action_body(&self, mut i: &'a str, name: Name) -> Res<'a, Action> {
        let mut a = Action {
            name,
            params: Vec::new(),
            precondition: None,
            effect: None,
        };
        let (mut have_params, mut have_pre, mut have_eff) = (false, false, false);
        loop {
            if at_close(i) {
                return Ok((ws(i), a));
            }
            let (at, w, rest) = word(i);
            if w.eq_ignore_ascii_case(":parameters") {
                if have_params {
                    return fail_msg(at, "duplicate `:parameters`");
                }
                have_params = true;
                let (r, params) = frame(
                    cut(|r| {
                        let (r, _) = open(r)?;
                        let (r, p) = self.typed_list(r, true)?;
                        let (r, _) = close(r)?;
                        Ok((r, p))
                    })
                    .parse(rest),
                    || ":parameters".into(),
                )?;
                a.params = params;
                i = r;
            } else if w.eq_ignore_ascii_case(":precondition") {
                if have_pre {
                    return fail_msg(at, "duplicate `:precondition`");
                }
                have_pre = true;
                let (r, f) = frame(self.optional_formula(rest), || ":precondition".into())?;
                a.precondition = f;
                i = r;
            } else if w.eq_ignore_ascii_case(":effect") {
                if have_eff {
                    return fail_msg(at, "duplicate `:effect`");
                }
                have_eff = true;
                let (r, e) = frame(
                    if is_empty_list(rest) {
                        empty_list(rest).map(|(r, _)| (r, None))
                    } else {
                        self.effect(rest, 0).map(|(r, e)| (r, Some(e)))
                    },
                    || ":effect".into(),
                )?;
                a.effect = e;
                i = r;
            } else {
                return fail(at, "`:parameters`, `:precondition`, `:effect` or `)`");
            }
        }
    }

    /// A formula, or `()` meaning none.
    fn optional_formula(&self, i: &'a str) -> Res<'a, Option<Formula>> {
        if is_empty_list(i) {
            let (r, _) = empty_list(i)?;
            return Ok((r, None));
        }
        let (r, f) = self.formula(i, 0)?;
        Ok((r, Some(f)))
    }

    fn formula(&self, i: &'a str, depth: usize) -> Res<'a, Formula> {
        let (inner, _) = enter(i, depth, "`(` starting a formula")?;
        let d = depth + 1;
        let (at, w, rest) = word(inner);
        let is = |k: &str| w.eq_ignore_ascii_case(k);
        if is("and") || is("or") {
            let conj = is("and");
            let r = frame(self.formula_list(rest, d), || {
                if conj { "(and ...)" } else { "(or ...)" }.into()
            })?;
            let (r, fs) = r;
            let (r, _) = close(r)?;
            Ok((
                r,
                if conj {
                    Formula::And(fs)
                } else {
                    Formula::Or(fs)
                },
            ))
        } else if is("not") {
            let (r, f) = frame(self.formula(rest, d), || "(not ...)".into())?;
            let (r, _) = frame(close(r), || "(not ...)".into())?;
            Ok((r, Formula::Not(Box::new(f))))
        } else if is("imply") {
            let (r, (a, b)) = frame(
                (|x| self.formula(x, d), |x| self.formula(x, d)).parse(rest),
                || "(imply ...)".into(),
            )?;
            let (r, _) = frame(close(r), || "(imply ...)".into())?;
            Ok((r, Formula::Imply(Box::new(a), Box::new(b))))
        } else if is("exists") || is("forall") {
            let ex = is("exists");
            let label = if ex { "(exists ...)" } else { "(forall ...)" };
            let (r, (vars, body)) =
                frame(self.quantified(rest, d, |s, x, d| s.formula(x, d)), || {
                    label.into()
                })?;
            Ok((
                r,
                if ex {
                    Formula::Exists(vars, Box::new(body))
                } else {
                    Formula::Forall(vars, Box::new(body))
                },
            ))
        } else if is("=") {
            if ws(rest).starts_with('(') {
                return unsupported(ws(rest), "numeric conditions");
            }
            let (r, a) = frame(self.term(rest, true), || "(= ...)".into())?;
            if ws(r).starts_with('(') {
                return unsupported(ws(r), "numeric conditions");
            }
            let (r, b) = frame(self.term(r, true), || "(= ...)".into())?;
            let (r, _) = frame(close(r), || "(= ...)".into())?;
            Ok((r, Formula::Eq(a, b)))
        } else if is("<") || is(">") || is("<=") || is(">=") {
            unsupported(at, "numeric conditions")
        } else if is("preference") {
            unsupported(at, "preferences")
        } else {
            let (r, atom) = self.atom_after_paren(inner, true)?;
            Ok((r, Formula::Atom(atom)))
        }
    }

    fn formula_list(&self, mut i: &'a str, depth: usize) -> Res<'a, Vec<Formula>> {
        let mut out = Vec::new();
        while !at_close(i) {
            let (r, f) = self.formula(i, depth)?;
            out.push(f);
            i = r;
        }
        Ok((i, out))
    }

    /// `"(" typed(VAR) ")" body ")"` after a quantifier keyword.
    fn quantified<T>(
        &self,
        i: &'a str,
        depth: usize,
        body: impl Fn(&Self, &'a str, usize) -> Res<'a, T>,
    ) -> Res<'a, (Vec<Typed>, T)> {
        let (r, _) = open(i)?;
        let (r, vars) = self.typed_list(r, true)?;
        let (r, _) = close(r)?;
        let (r, b) = body(self, r, depth)?;
        let (r, _) = close(r)?;
        Ok((r, (vars, b)))
    }

    /// An atom whose `(` was already consumed: `NAME term* ")"`.
    fn atom_after_paren(&self, i: &'a str, allow_vars: bool) -> Res<'a, Atom> {
        let (at, w, _) = word(i);
        if is_reserved(w) {
            return fail_msg(
                at,
                format!(
                    "expected a predicate name, found keyword `{}`",
                    w.escape_debug()
                ),
            );
        }
        let (r, predicate) = self.name(i, "a predicate name or a formula keyword")?;
        let (r, args) = frame(self.terms(r, allow_vars), || format!("({predicate} ...)"))?;
        let (r, _) = close(r)?;
        Ok((r, Atom { predicate, args }))
    }

    fn effect(&self, i: &'a str, depth: usize) -> Res<'a, Effect> {
        let (inner, _) = enter(i, depth, "`(` starting an effect")?;
        let d = depth + 1;
        let (at, w, rest) = word(inner);
        let is = |k: &str| w.eq_ignore_ascii_case(k);
        if is("and") {
            let mut r = rest;
            let mut es = Vec::new();
            while !at_close(r) {
                let (r2, e) = frame(self.effect(r, d), || "(and ...)".into())?;
                es.push(e);
                r = r2;
            }
            let (r, _) = close(r)?;
            Ok((r, Effect::And(es)))
        } else if is("not") {
            let (r, atom) = frame(
                (|x| {
                    let (x, _) = open(x)?;
                    self.atom_after_paren(x, true)
                })
                .parse(rest),
                || "(not ...)".into(),
            )?;
            let (r, _) = frame(close(r), || "(not ...)".into())?;
            Ok((r, Effect::Del(atom)))
        } else if is("forall") {
            let (r, (vars, body)) =
                frame(self.quantified(rest, d, |s, x, d| s.effect(x, d)), || {
                    "(forall ...)".into()
                })?;
            Ok((r, Effect::Forall(vars, Box::new(body))))
        } else if is("when") {
            let (r, (c, e)) = frame(
                (|x| self.formula(x, d), |x| self.effect(x, d)).parse(rest),
                || "(when ...)".into(),
            )?;
            let (r, _) = frame(close(r), || "(when ...)".into())?;
            Ok((r, Effect::When(c, Box::new(e))))
        } else if is("increase") {
            let (r, (f, v)) = frame(
                (|x| self.fterm(x, true), |x| self.num_expr(x)).parse(rest),
                || "(increase ...)".into(),
            )?;
            let (r, _) = frame(close(r), || "(increase ...)".into())?;
            Ok((r, Effect::Increase(f, v)))
        } else if is("decrease") || is("assign") || is("scale-up") || is("scale-down") {
            unsupported(
                at,
                format!(
                    "numeric fluents beyond action costs (`{}`)",
                    w.to_ascii_lowercase()
                ),
            )
        } else {
            let (r, atom) = self.atom_after_paren(inner, true)?;
            Ok((r, Effect::Add(atom)))
        }
    }

    /// `"(" NAME term* ")"` for a numeric function.
    fn fterm(&self, i: &'a str, allow_vars: bool) -> Res<'a, FunctionTerm> {
        let (r, _) = open(i)?;
        let (r, function) = self.name(r, "a function name")?;
        let (r, args) = self.terms(r, allow_vars)?;
        let (r, _) = close(r)?;
        Ok((r, FunctionTerm { function, args }))
    }

    fn num_expr(&self, i: &'a str) -> Res<'a, NumExpr> {
        let j = ws(i);
        if let Some(inner) = j.strip_prefix('(') {
            let (at, w, _) = word(inner);
            if ["+", "-", "*", "/"].contains(&w) {
                return unsupported(at, "numeric expressions beyond action costs");
            }
            let (r, f) = self.fterm(j, true)?;
            return Ok((r, NumExpr::Function(f)));
        }
        if number(j).is_err() {
            return fail(j, "a number or a function term `(f ...)`");
        }
        let (r, v) = number(j)?;
        Ok((r, NumExpr::Number(v)))
    }

    fn problem_body(&self, mut i: &'a str, name: Name) -> Res<'a, Problem> {
        let mut domain: Option<Name> = None;
        let mut requirements = Vec::new();
        let mut objects = Vec::new();
        let mut init = Vec::new();
        let mut goal: Option<Formula> = None;
        let mut metric = None;
        let mut seen: Vec<&'static str> = Vec::new();
        loop {
            let j = ws(i);
            if let Some(r) = j.strip_prefix(')') {
                let Some(domain) = domain else {
                    return fail_msg(j, "missing `(:domain ...)` in problem");
                };
                let Some(goal) = goal else {
                    return fail_msg(j, "missing `(:goal ...)` in problem");
                };
                return Ok((
                    r,
                    Problem {
                        name,
                        domain,
                        requirements,
                        objects,
                        init,
                        goal,
                        metric,
                    },
                ));
            }
            let Some(j2) = j.strip_prefix('(') else {
                return fail(j, "`(` starting a problem section, or `)`");
            };
            let (at, w, rest) = word(j2);
            let Some(section) = PROBLEM_SECTIONS
                .iter()
                .copied()
                .find(|s| s.eq_ignore_ascii_case(w))
            else {
                if w.eq_ignore_ascii_case(":constraints") {
                    return unsupported(at, "constraints");
                }
                return fail(
                    at,
                    "a problem section (`:domain`, `:requirements`, `:objects`, `:init`, \
                     `:goal` or `:metric`)",
                );
            };
            if seen.contains(&section) {
                return fail_msg(at, format!("duplicate `{section}` section"));
            }
            seen.push(section);
            let rest = match section {
                ":domain" => {
                    let (r, n) = cut(|x| self.name(x, "a domain name")).parse(rest)?;
                    domain = Some(n);
                    r
                }
                ":requirements" => {
                    let (r, _) = frame(self.requirements(rest, &mut requirements), || {
                        "(:requirements ...)".into()
                    })?;
                    r
                }
                ":objects" => {
                    let (r, o) = frame(self.typed_list(rest, false), || "(:objects ...)".into())?;
                    objects = o;
                    r
                }
                ":init" => {
                    let (r, e) = frame(self.init(rest), || "(:init ...)".into())?;
                    init = e;
                    r
                }
                ":goal" => {
                    let (r, g) = frame(self.formula(rest, 0), || "(:goal ...)".into())?;
                    goal = Some(g);
                    r
                }
                _ => {
                    let (r, m) = frame(self.metric(rest), || "(:metric ...)".into())?;
                    metric = Some(m);
                    r
                }
            };
            let (r, _) = close(rest)?;
            i = r;
        }
    }

    fn init(&self, mut i: &'a str) -> Res<'a, Vec<InitElem>> {
        let mut out = Vec::new();
        loop {
            let j = ws(i);
            if j.starts_with(')') {
                return Ok((j, out));
            }
            let Some(inner) = j.strip_prefix('(') else {
                return fail(j, "`(` starting an initial fact, or `)`");
            };
            let (at, w, rest) = word(inner);
            if w == "=" {
                let (r, (function, value)) =
                    frame((|x| self.fterm(x, false), number).parse(rest), || {
                        "(= ...)".into()
                    })?;
                let (r, _) = frame(close(r), || "(= ...)".into())?;
                out.push(InitElem::Numeric(NumericFact { function, value }));
                i = r;
                continue;
            }
            if w.eq_ignore_ascii_case("at")
                && let Ok((after, _)) = number(rest)
                && ws(after).starts_with('(')
            {
                return unsupported(at, "timed initial literals");
            }
            if w.eq_ignore_ascii_case("not") {
                return fail_msg(
                    at,
                    "negative facts are not allowed in `:init` (the initial state is closed-world)",
                );
            }
            let (r, atom) = self.atom_after_paren(inner, false)?;
            out.push(InitElem::Atom(atom));
            i = r;
        }
    }

    fn metric(&self, i: &'a str) -> Res<'a, Metric> {
        let (at, w, rest) = word(i);
        let optimization = if w.eq_ignore_ascii_case("minimize") {
            Optimization::Minimize
        } else if w.eq_ignore_ascii_case("maximize") {
            Optimization::Maximize
        } else {
            return fail(at, "`minimize` or `maximize`");
        };
        let (r, expr) = cut(|x| self.num_expr(x)).parse(rest)?;
        Ok((r, Metric { optimization, expr }))
    }
}

const DOMAIN_SECTIONS: [&str; 7] = [
    ":requirements",
    ":types",
    ":constants",
    ":predicates",
    ":functions",
    ":derived",
    ":action",
];

const PROBLEM_SECTIONS: [&str; 6] = [
    ":domain",
    ":requirements",
    ":objects",
    ":init",
    ":goal",
    ":metric",
];

fn is_empty_list(i: &str) -> bool {
    ws(i)
        .strip_prefix('(')
        .is_some_and(|r| ws(r).starts_with(')'))
}

fn empty_list(i: &str) -> Res<'_, ()> {
    let (r, _) = open(i)?;
    close(r)
}

fn unsupported_requirement(w: &str) -> Option<&'static str> {
    const TABLE: [(&str, &str); 10] = [
        (
            ":durative-actions",
            "durative actions (`:durative-actions`)",
        ),
        (":duration-inequalities", "duration inequalities"),
        (":continuous-effects", "continuous effects"),
        (
            ":numeric-fluents",
            "numeric fluents beyond action costs (`:numeric-fluents`)",
        ),
        (
            ":fluents",
            "numeric fluents beyond action costs (`:fluents`)",
        ),
        (":object-fluents", "object fluents"),
        (":preferences", "preferences"),
        (":constraints", "constraints"),
        (":timed-initial-literals", "timed initial literals"),
        (":time", "processes and events (`:time`)"),
    ];
    TABLE
        .iter()
        .find(|(k, _)| k.eq_ignore_ascii_case(w))
        .map(|(_, f)| *f)
}

/// Line and column (1-based, in characters) of byte offset `off`, from a
/// known `(offset, line, column)` at or before it.
fn line_col_forward(
    src: &[u8],
    (o, mut line, mut col): (usize, u32, u32),
    off: usize,
) -> (u32, u32) {
    for &b in &src[o..off] {
        if b == b'\n' {
            line += 1;
            col = 1;
        } else if b & 0xC0 != 0x80 {
            col += 1;
        }
    }
    (line, col)
}

/// Line and column of byte offset `off`, from a known `(offset, line,
/// column)` after it: the lines between are counted back, and the column
/// is counted from the start of `off`'s line.
fn line_col_back(src: &[u8], (o, line, col): (usize, u32, u32), off: usize) -> (u32, u32) {
    let between = &src[off..o];
    let newlines = between.iter().filter(|&&b| b == b'\n').count();
    let back = |n: usize, from: u32| from.saturating_sub(u32::try_from(n).unwrap_or(u32::MAX));
    if newlines == 0 {
        let chars = between.iter().filter(|&&b| b & 0xC0 != 0x80).count();
        return (line, back(chars, col));
    }
    let line_start = src[..off]
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |k| k + 1);
    let (_, c) = line_col_forward(src, (line_start, 1, 1), off);
    (back(newlines, line), c)
}

#[cfg(test)]
mod line_col_tests {
    use super::{line_col_back, line_col_forward};
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn positions_found_in_any_order_are_those_counted_from_the_start(
            text in "[a-z ()?\n\u{e9}\u{4e2d}]{0,200}",
            picks in prop::collection::vec(0usize..=200, 1..20),
        ) {
            let src = text.as_bytes();
            // Offsets at character boundaries, visited in the given order.
            let bounds: Vec<usize> = (0..=src.len()).filter(|&k| text.is_char_boundary(k)).collect();
            let mut cursor = (0usize, 1u32, 1u32);
            for p in picks {
                let off = bounds[p % bounds.len()];
                let want = line_col_forward(src, (0, 1, 1), off);
                let got = if off < cursor.0 {
                    line_col_back(src, cursor, off)
                } else {
                    line_col_forward(src, cursor, off)
                };
                prop_assert_eq!(got, want, "offset {} from cursor {:?}", off, cursor);
                cursor = (off, got.0, got.1);
            }
        }
    }
}
