//! Verification of every compiled task: print → re-parse → equal, static
//! checks, traceability, and relaxed reachability of the goal with the
//! missing link named when it fails.

use rustc_hash::FxHashSet;

use super::Compiled;
use super::ground::{self, GroundError, GroundTask};
use crate::pddl::{self, Domain, Effect, Formula, InitElem};

/// What verification found for a task that passed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VerifyReport {
    /// Action instances the relaxed fixpoint applied (an upper bound on the
    /// relaxed-reachable ground actions).
    pub ground_actions: usize,
    /// Relaxed-reachable facts.
    pub reachable_facts: usize,
    /// Relaxed layers until the fixpoint.
    pub layers: usize,
    /// Init facts mapped to the graph by the trace.
    pub traced_facts: usize,
}

/// A compiled task that fails verification.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum VerifyError {
    /// The printed PDDL does not parse, or parses to something else.
    #[error("{file} does not round-trip: {message}")]
    RoundTrip {
        /// `domain.pddl` or `problem.pddl`.
        file: String,
        /// What differs.
        message: String,
    },
    /// A static check of the PDDL layer fails.
    #[error("static check of {file} fails: {message}")]
    Static {
        /// The file.
        file: String,
        /// The diagnostics.
        message: String,
    },
    /// A PDDL element the trace does not map back to the graph.
    #[error("traceability: {0}")]
    Untraced(String),
    /// The grounder cannot handle the task.
    #[error("grounding: {0}")]
    Ground(#[from] GroundError),
    /// The goal is not reachable even ignoring delete effects.
    #[error("goal {goal} is unreachable (delete relaxation): {missing}")]
    Unreachable {
        /// The goal atom.
        goal: String,
        /// The missing link.
        missing: String,
    },
}

/// Verifies a compiled task.
pub fn verify(c: &Compiled) -> Result<VerifyReport, VerifyError> {
    // 1. Round trip.
    round_trip(&c.domain, "domain.pddl", "domain")?;
    round_trip(&c.problem, "problem.pddl", "problem")?;
    // 2. Static checks.
    static_checks(&c.domain, &c.problem)?;
    // 3. Traceability.
    let t = &c.trace;
    let actions: FxHashSet<String> = t
        .actions
        .iter()
        .map(|a| a.name.to_ascii_lowercase())
        .collect();
    for a in &c.domain.actions {
        if !actions.contains(&a.name.key()) {
            return Err(VerifyError::Untraced(format!(
                "action {} has no trace entry",
                a.name
            )));
        }
    }
    let objects: rustc_hash::FxHashMap<String, &super::trace::TraceObject> = t
        .objects
        .iter()
        .map(|o| (o.name.to_ascii_lowercase(), o))
        .collect();
    for o in &c.problem.objects {
        let Some(to) = objects.get(&o.name.key()) else {
            return Err(VerifyError::Untraced(format!(
                "object {} has no trace entry",
                o.name
            )));
        };
        if to.node.is_none()
            && to.pddl_type != super::trace::ObjectType::Place
            && to.pddl_type != super::trace::ObjectType::Level
        {
            return Err(VerifyError::Untraced(format!(
                "object {} maps to no node",
                o.name
            )));
        }
    }
    let traced: FxHashSet<&str> = t.init.iter().map(|f| f.fact.as_str()).collect();
    let mut text = String::new();
    for el in &c.problem.init {
        use std::fmt::Write as _;
        text.clear();
        let _ = match el {
            InitElem::Atom(a) => write!(text, "{a}"),
            InitElem::Numeric(n) => write!(text, "{n}"),
        };
        if !traced.contains(text.as_str()) {
            return Err(VerifyError::Untraced(format!(
                "init fact {text} has no trace entry"
            )));
        }
    }
    let edge_used: FxHashSet<&str> = t
        .init
        .iter()
        .filter(|f| f.source == super::trace::FactSource::Edge)
        .flat_map(|f| f.edges.iter().map(String::as_str))
        .collect();
    let edge_in_action: FxHashSet<&str> = t
        .actions
        .iter()
        .flat_map(|a| a.edges.iter().map(String::as_str))
        .collect();
    let explained: FxHashSet<&str> = t.unused_edges.iter().map(|u| u.edge.as_str()).collect();
    for e in &t.functional_edges {
        let used = edge_used.contains(e.as_str());
        if !used && !explained.contains(e.as_str()) {
            return Err(VerifyError::Untraced(format!(
                "functional edge {e} is neither used nor explained"
            )));
        }
        if used && !edge_in_action.contains(e.as_str()) {
            return Err(VerifyError::Untraced(format!(
                "functional edge {e} feeds no action"
            )));
        }
    }
    // 4. Relaxed reachability.
    let view = super::adl::strips_relaxation(&c.domain, &c.problem);
    let g = ground::relaxed_reachability(view.as_ref().unwrap_or(&c.domain), &c.problem)?;
    if let Some(i) = g.goal.iter().position(Option::is_none) {
        return Err(VerifyError::Unreachable {
            goal: g.goal_text[i].clone(),
            missing: missing_link(&c.domain, &g, &g.goal_text[i]),
        });
    }
    Ok(VerifyReport {
        ground_actions: g.instantiations,
        reachable_facts: g.reachable.len(),
        layers: g.layers,
        traced_facts: t.init.len(),
    })
}

/// The PDDL layer's round trip of one compiled file, as a [`VerifyError`].
fn round_trip<T: pddl::RoundTrip>(x: &T, file: &str, what: &str) -> Result<(), VerifyError> {
    pddl::round_trip(x).map_err(|e| VerifyError::RoundTrip {
        file: file.into(),
        message: match e {
            pddl::RoundTripError::Reparse { error, .. } => error.to_string(),
            pddl::RoundTripError::Differs => {
                format!("re-parsed {what} differs from the compiled one")
            }
        },
    })
}

fn split_fact(text: &str) -> (String, Vec<String>) {
    let inner = text.trim_start_matches('(').trim_end_matches(')');
    let mut w = inner.split_whitespace().map(|s| s.to_ascii_lowercase());
    let p = w.next().unwrap_or_default();
    (p, w.collect())
}

/// Explains why a goal atom is unreachable: the actions that could add it
/// and, for each, the preconditions no reachable fact satisfies.
fn missing_link(domain: &Domain, g: &GroundTask, goal: &str) -> String {
    let (gp, gargs) = split_fact(goal);
    let reach: Vec<(String, Vec<String>)> = g
        .reachable
        .iter()
        .map(|&f| split_fact(&g.fact_text(f)))
        .collect();
    let mut parts = Vec::new();
    for a in &domain.actions {
        let mut adds = Vec::new();
        collect_adds(a.effect.as_ref(), &mut adds);
        for add in adds.iter().filter(|x| x.predicate.is(&gp)) {
            // Bind the action's variables from the goal atom.
            let mut bind: Vec<(String, String)> = Vec::new();
            let mut ok = add.args.len() == gargs.len();
            for (t, v) in add.args.iter().zip(&gargs) {
                match t {
                    pddl::Term::Var(n) => bind.push((n.key(), v.clone())),
                    pddl::Term::Const(c) => ok &= c.key() == *v,
                }
            }
            if !ok {
                continue;
            }
            let mut pres = Vec::new();
            collect_pre(a.precondition.as_ref(), &mut pres);
            let mut failing = Vec::new();
            for p in pres {
                let pattern: Vec<Option<String>> = p
                    .args
                    .iter()
                    .map(|t| match t {
                        pddl::Term::Var(n) => bind
                            .iter()
                            .find(|(k, _)| *k == n.key())
                            .map(|(_, v)| v.clone()),
                        pddl::Term::Const(c) => Some(c.key()),
                    })
                    .collect();
                let satisfied = reach.iter().any(|(rp, ra)| {
                    p.predicate.is(rp)
                        && ra.len() == pattern.len()
                        && ra
                            .iter()
                            .zip(&pattern)
                            .all(|(x, y)| y.as_ref().is_none_or(|y| y == x))
                });
                if !satisfied {
                    let shown: Vec<String> = p
                        .args
                        .iter()
                        .zip(&pattern)
                        .map(|(t, v)| v.clone().unwrap_or_else(|| format!("?{}", t.name())))
                        .collect();
                    failing.push(format!("({} {})", p.predicate, shown.join(" ")));
                }
            }
            if !failing.is_empty() {
                parts.push(format!("{} needs {}", a.name, failing.join(" and ")));
            }
        }
    }
    if parts.is_empty() {
        format!("no action adds ({gp} ...)")
    } else {
        parts.join("; ")
    }
}

fn collect_adds<'a>(e: Option<&'a Effect>, out: &mut Vec<&'a pddl::Atom>) {
    match e {
        Some(Effect::Add(a)) => out.push(a),
        Some(Effect::And(v)) => v.iter().for_each(|x| collect_adds(Some(x), out)),
        _ => {}
    }
}

fn collect_pre<'a>(f: Option<&'a Formula>, out: &mut Vec<&'a pddl::Atom>) {
    match f {
        Some(Formula::Atom(a)) => out.push(a),
        Some(Formula::And(v)) => v.iter().for_each(|x| collect_pre(Some(x), out)),
        _ => {}
    }
}

/// The PDDL layer's static checks; warnings are allowed, errors are not.
fn static_checks(domain: &Domain, problem: &pddl::Problem) -> Result<(), VerifyError> {
    let d = pddl::check_domain(domain);
    if pddl::has_errors(&d) {
        return Err(VerifyError::Static {
            file: "domain.pddl".into(),
            message: d
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; "),
        });
    }
    let p = pddl::check_problem(problem, domain);
    if pddl::has_errors(&p) {
        return Err(VerifyError::Static {
            file: "problem.pddl".into(),
            message: p
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; "),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unreachable_goal_names_the_precondition_no_reachable_fact_gives() {
        let d = pddl::parse_domain(
            "(define (domain walk) (:requirements :strips)
               (:predicates (at ?p) (conn ?a ?b))
               (:action move :parameters (?a ?b)
                 :precondition (and (at ?a) (conn ?a ?b))
                 :effect (and (at ?b) (not (at ?a)))))",
        )
        .expect("domain");
        let p = pddl::parse_problem(
            "(define (problem walk-1) (:domain walk) (:objects p1 p2 p3)
               (:init (at p1) (conn p1 p2) (conn p3 p1))
               (:goal (and (at p2) (at p3))))",
        )
        .expect("problem");
        let g = ground::relaxed_reachability(&d, &p).expect("grounds");
        assert!(g.goal[0].is_some());
        assert!(g.goal[1].is_none());
        assert_eq!(g.goal_text[1], "(at p3)");
        assert_eq!(
            missing_link(&d, &g, &g.goal_text[1]),
            "move needs (conn ?a p3)"
        );
    }
}
