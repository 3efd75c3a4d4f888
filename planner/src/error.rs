//! The planner's error type.

use momagraph_pddl::Span;

/// Why a task could not be grounded or planned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerError {
    /// A name used in the task is not declared.
    #[error("{}undeclared {kind} `{name}`", at(.span))]
    Undeclared {
        /// What kind of name (type, predicate, object, variable, function).
        kind: &'static str,
        /// The name as written.
        name: String,
        /// Where it was written.
        span: Span,
    },
    /// A predicate or function is applied to the wrong number of arguments.
    #[error("{}`{name}` takes {expected} arguments, got {found}", at(.span))]
    Arity {
        /// The predicate or function.
        name: String,
        /// Its declared arity.
        expected: usize,
        /// The number of arguments written.
        found: usize,
        /// Where it was written.
        span: Span,
    },
    /// A construct the planner does not support.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// An action cost refers to a numeric fact the problem does not define.
    #[error("no value in :init for {0}")]
    MissingNumericValue(String),
    /// A fact name given to a session is not a fact of the task.
    #[error("unknown fact {0}")]
    UnknownFact(String),
    /// A plan step given to a session is not an action of the task.
    #[error("unknown action {0}")]
    UnknownAction(String),
    /// A step given to [`crate::Session::execute`] whose precondition does
    /// not hold in the session's current state.
    #[error("step {index} {step} is not applicable in the current state")]
    NotApplicable {
        /// The step's position in the steps given (0-based).
        index: usize,
        /// The step.
        step: String,
    },
    /// A search configuration name not in the registry.
    #[error("unknown search configuration `{0}` (see --list-searches)")]
    UnknownSearch(String),
    /// The deadline of [`crate::ground::GroundOptions`] passed while
    /// grounding ([`crate::plan()`] reports it as a reached time limit).
    #[error("time limit reached while grounding")]
    TimeLimit,
}

fn at(span: &Span) -> String {
    if span.is_known() {
        format!("line {}:{}: ", span.line, span.column)
    } else {
        String::new()
    }
}
