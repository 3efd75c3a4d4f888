//! Property tests of the PDDL layer: `parse(print(ast)) == ast` for generated
//! domains and problems; arbitrary bytes, token soup and mutated benchmark
//! files never panic, and errors point inside the input.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is a test failure

use momagraph_pddl::*;
use proptest::prelude::*;

fn name() -> impl Strategy<Value = Name> {
    "[a-zA-Z][a-zA-Z0-9_-]{0,6}"
        .prop_filter("reserved word", |s| {
            !RESERVED_WORDS.iter().any(|r| r.eq_ignore_ascii_case(s))
        })
        .prop_map(Name::new)
}

fn ty() -> impl Strategy<Value = Type> {
    prop_oneof![
        3 => name().prop_map(Type::Named),
        1 => Just(Type::object()),
        1 => prop::collection::vec(name(), 1..3).prop_map(Type::Either),
    ]
}

fn typed_list(max: usize) -> impl Strategy<Value = Vec<Typed>> {
    prop::collection::vec(
        (name(), ty()).prop_map(|(n, t)| Typed { name: n, ty: t }),
        0..max,
    )
}

fn term() -> impl Strategy<Value = Term> {
    prop_oneof![name().prop_map(Term::Var), name().prop_map(Term::Const)]
}

fn atom() -> impl Strategy<Value = Atom> {
    (name(), prop::collection::vec(term(), 0..4))
        .prop_map(|(predicate, args)| Atom { predicate, args })
}

fn ground_atom() -> impl Strategy<Value = Atom> {
    (
        name(),
        prop::collection::vec(name().prop_map(Term::Const), 0..4),
    )
        .prop_map(|(predicate, args)| Atom { predicate, args })
}

fn formula() -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        4 => atom().prop_map(Formula::Atom),
        1 => (term(), term()).prop_map(|(a, b)| Formula::Eq(a, b)),
    ];
    leaf.prop_recursive(4, 32, 4, |inner| {
        prop_oneof![
            inner.clone().prop_map(|f| Formula::Not(Box::new(f))),
            prop::collection::vec(inner.clone(), 0..4).prop_map(Formula::And),
            prop::collection::vec(inner.clone(), 0..4).prop_map(Formula::Or),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Imply(Box::new(a), Box::new(b))),
            (typed_list(3), inner.clone()).prop_map(|(v, f)| Formula::Exists(v, Box::new(f))),
            (typed_list(3), inner).prop_map(|(v, f)| Formula::Forall(v, Box::new(f))),
        ]
    })
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        (0u32..1000).prop_map(f64::from),
        prop::num::f64::NORMAL,
        Just(0.5),
    ]
}

fn fterm(ground: bool) -> impl Strategy<Value = FunctionTerm> {
    let arg = if ground {
        name().prop_map(Term::Const).boxed()
    } else {
        term().boxed()
    };
    (name(), prop::collection::vec(arg, 0..3))
        .prop_map(|(function, args)| FunctionTerm { function, args })
}

fn num_expr() -> impl Strategy<Value = NumExpr> {
    prop_oneof![
        number().prop_map(NumExpr::Number),
        fterm(false).prop_map(NumExpr::Function),
    ]
}

fn effect() -> impl Strategy<Value = Effect> {
    let leaf = prop_oneof![
        3 => atom().prop_map(Effect::Add),
        3 => atom().prop_map(Effect::Del),
        1 => (fterm(false), num_expr()).prop_map(|(f, v)| Effect::Increase(f, v)),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Effect::And),
            (typed_list(3), inner.clone()).prop_map(|(v, e)| Effect::Forall(v, Box::new(e))),
            (formula(), inner).prop_map(|(c, e)| Effect::When(c, Box::new(e))),
        ]
    })
}

fn requirements() -> impl Strategy<Value = Vec<Requirement>> {
    prop::collection::vec(prop::sample::select(Requirement::ALL.to_vec()), 0..4)
}

fn action() -> impl Strategy<Value = Action> {
    (
        name(),
        typed_list(4),
        prop::option::of(formula()),
        prop::option::of(effect()),
    )
        .prop_map(|(name, params, precondition, effect)| Action {
            name,
            params,
            precondition,
            effect,
        })
}

fn domain() -> impl Strategy<Value = Domain> {
    (
        name(),
        requirements(),
        typed_list(5),
        typed_list(4),
        prop::collection::vec(
            (name(), typed_list(4)).prop_map(|(name, params)| PredicateDecl { name, params }),
            0..5,
        ),
        prop::collection::vec(
            (name(), typed_list(3)).prop_map(|(name, params)| FunctionDecl { name, params }),
            0..3,
        ),
        prop::collection::vec(
            (name(), typed_list(3), formula()).prop_map(|(predicate, params, body)| Axiom {
                predicate,
                params,
                body,
            }),
            0..3,
        ),
        prop::collection::vec(action(), 0..4),
    )
        .prop_map(
            |(name, requirements, types, constants, predicates, functions, axioms, actions)| {
                Domain {
                    name,
                    requirements,
                    types,
                    constants,
                    predicates,
                    functions,
                    axioms,
                    actions,
                }
            },
        )
}

fn problem() -> impl Strategy<Value = Problem> {
    let init = prop_oneof![
        4 => ground_atom().prop_map(InitElem::Atom),
        1 => (fterm(true), number())
            .prop_map(|(function, value)| InitElem::Numeric(NumericFact { function, value })),
    ];
    let metric = (
        prop::sample::select(vec![Optimization::Minimize, Optimization::Maximize]),
        num_expr(),
    )
        .prop_map(|(optimization, expr)| Metric { optimization, expr });
    (
        name(),
        name(),
        requirements(),
        typed_list(8),
        prop::collection::vec(init, 0..10),
        formula(),
        prop::option::of(metric),
    )
        .prop_map(
            |(name, domain, requirements, objects, init, goal, metric)| Problem {
                name,
                domain,
                requirements,
                objects,
                init,
                goal,
                metric,
            },
        )
}

/// PDDL-ish tokens for "token soup" inputs that get past the first checks.
const TOKENS: [&str; 30] = [
    "(",
    "(",
    "(",
    ")",
    ")",
    ")",
    "define",
    "domain",
    "problem",
    ":action",
    ":parameters",
    ":precondition",
    ":effect",
    ":predicates",
    ":types",
    ":init",
    ":goal",
    ":objects",
    "?x",
    "-",
    "and",
    "not",
    "forall",
    "when",
    "=",
    "increase",
    "(total-cost)",
    "3",
    "p",
    "either",
];

fn assert_error_inside(e: &ParseError, src: &str) {
    assert!(e.line() >= 1 && e.column() >= 1, "{e:?}");
    assert!(e.span.start <= src.len(), "{e:?}");
    assert!((e.line() as usize) <= src.split('\n').count(), "{e:?}");
    let _ = e.render(src, "input.pddl");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn domains_round_trip(d in domain()) {
        let printed = d.to_string();
        let again = parse_domain(&printed);
        prop_assert!(again.is_ok(), "{}\n{printed}", again.unwrap_err());
        prop_assert_eq!(again.unwrap(), d, "{}", printed);
    }

    #[test]
    fn problems_round_trip(p in problem()) {
        let printed = p.to_string();
        let again = parse_problem(&printed);
        prop_assert!(again.is_ok(), "{}\n{printed}", again.unwrap_err());
        prop_assert_eq!(again.unwrap(), p, "{}", printed);
    }

    #[test]
    fn formulas_and_effects_print_as_they_parse_inside_an_action(f in formula(), e in effect()) {
        let d = Domain {
            name: Name::new("d"),
            requirements: vec![],
            types: vec![],
            constants: vec![],
            predicates: vec![],
            functions: vec![],
            axioms: vec![],
            actions: vec![Action {
                name: Name::new("a"),
                params: vec![],
                precondition: Some(f.clone()),
                effect: Some(e.clone()),
            }],
        };
        let again = parse_domain(&d.to_string()).unwrap();
        prop_assert_eq!(again.actions[0].precondition.as_ref(), Some(&f));
        prop_assert_eq!(again.actions[0].effect.as_ref(), Some(&e));
        // Display of the node alone is the same text as inside the action
        // (up to line breaks and indentation).
        let flat = |t: &str| t.split_whitespace().collect::<Vec<_>>().join(" ");
        let domain_text = flat(&d.to_string());
        prop_assert!(domain_text.contains(&flat(&f.to_string())), "{} not in {}", f, domain_text);
        prop_assert!(domain_text.contains(&flat(&e.to_string())), "{} not in {}", e, domain_text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        if let Err(e) = parse_bytes(&bytes) {
            assert_error_inside(&e, &String::from_utf8_lossy(&bytes));
        }
    }

    #[test]
    fn token_soup_never_panics_and_round_trips_when_it_parses(
        toks in prop::collection::vec(prop::sample::select(TOKENS.to_vec()), 0..60)
    ) {
        let src = toks.join(" ");
        match parse_file(&src) {
            Ok(f) => {
                let again = parse_file(&f.to_string()).unwrap();
                prop_assert_eq!(again, f);
            }
            Err(e) => assert_error_inside(&e, &src),
        }
    }

    #[test]
    fn mutated_benchmark_files_never_panic(
        which in 0usize..3,
        at in any::<prop::sample::Index>(),
        byte in any::<u8>(),
        delete in any::<bool>(),
    ) {
        let root = std::path::PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into())).join("tests/data/pddl/ok");
        let file = ["blocks/domain.pddl", "airport-adl/domain.pddl", "elevators-sat08-strips/p01.pddl"][which];
        let mut bytes = std::fs::read(root.join(file)).unwrap();
        let i = at.index(bytes.len());
        if delete { bytes.remove(i); } else { bytes.insert(i, byte); }
        match parse_bytes(&bytes) {
            Ok(PddlFile::Domain(d)) => {
                let _ = check_domain(&d);
                prop_assert_eq!(parse_domain(&d.to_string()).unwrap(), d);
            }
            Ok(PddlFile::Problem(p)) => {
                prop_assert_eq!(parse_problem(&p.to_string()).unwrap(), p);
            }
            Err(e) => assert_error_inside(&e, &String::from_utf8_lossy(&bytes)),
        }
    }
}
