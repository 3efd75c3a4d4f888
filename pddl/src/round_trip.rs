//! The round trip: print, parse the printed text again, compare the ASTs
//! (spans take no part in equality). Compile verification and
//! `momagraph pddl check` both run this one check.

use std::fmt;

use crate::{Domain, ParseError, PddlFile, Problem, parse_domain, parse_problem};

/// A value [`round_trip`] can check: it prints with `Display` and parses back.
pub trait RoundTrip: fmt::Display + PartialEq + Sized {
    /// Parses `printed` (this value's printed form) as the same kind of file.
    fn reparse(&self, printed: &str) -> Result<Self, ParseError>;
}

impl RoundTrip for Domain {
    fn reparse(&self, printed: &str) -> Result<Self, ParseError> {
        parse_domain(printed)
    }
}

impl RoundTrip for Problem {
    fn reparse(&self, printed: &str) -> Result<Self, ParseError> {
        parse_problem(printed)
    }
}

impl RoundTrip for PddlFile {
    fn reparse(&self, printed: &str) -> Result<Self, ParseError> {
        match self {
            PddlFile::Domain(_) => parse_domain(printed).map(PddlFile::Domain),
            PddlFile::Problem(_) => parse_problem(printed).map(PddlFile::Problem),
        }
    }
}

/// Why a value does not survive [`round_trip`] (a printer or parser bug).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RoundTripError {
    /// The printed form does not parse.
    #[error("the printed form does not parse again: {error}")]
    Reparse {
        /// The printed text, to render the error against.
        printed: String,
        /// The parse error in `printed`.
        error: Box<ParseError>,
    },
    /// The printed form parses to a different AST.
    #[error("printing and re-parsing gives a different AST")]
    Differs,
}

/// Prints `x`, parses the text as the same kind of file and compares.
pub fn round_trip<T: RoundTrip>(x: &T) -> Result<(), RoundTripError> {
    let printed = x.to_string();
    match x.reparse(&printed) {
        Ok(again) if again == *x => Ok(()),
        Ok(_) => Err(RoundTripError::Differs),
        Err(error) => Err(RoundTripError::Reparse {
            printed,
            error: Box::new(error),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Name, parse_file};

    #[test]
    fn parsed_domains_and_problem_files_round_trip() {
        let d = parse_domain(
            "(define (domain d) (:predicates (p ?x))
               (:action a :parameters (?x) :precondition (p ?x) :effect (not (p ?x))))",
        )
        .expect("domain parses");
        assert_eq!(round_trip(&d), Ok(()));
        let f =
            parse_file("(define (problem q) (:domain d) (:objects o) (:init (p o)) (:goal (p o)))")
                .expect("problem parses");
        assert!(matches!(f, PddlFile::Problem(_)));
        assert_eq!(round_trip(&f), Ok(()));
    }

    #[test]
    fn an_unprintable_name_fails_to_reparse_with_the_printed_text() {
        let mut d = parse_domain("(define (domain d) (:predicates (p)))").expect("domain parses");
        // A name the parser cannot read back: the printer writes it as is.
        d.name = Name::new("two words");
        match round_trip(&d) {
            Err(RoundTripError::Reparse { printed, error }) => {
                assert!(printed.contains("two words"), "{printed}");
                assert_eq!(error.line(), 1);
            }
            other => panic!("expected a re-parse failure, got {other:?}"),
        }
    }
}
