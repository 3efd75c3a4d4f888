//! Focused grounding: ground first over the objects that look related to
//! the goal, and widen only when that smaller task has no plan.
//!
//! Scene-graph tasks have hundreds of objects of which few matter. Level 1
//! keeps the goal's objects, the constants, every object of a type no goal
//! object has (agents, rooms, places, ...) and the objects that share an
//! `:init` atom with a goal object; level 2 adds one more hop; the last
//! level is the whole task.
//!
//! Why plans stay correct: without universally quantified conditions
//! (checked; focusing is skipped otherwise), restricting objects only
//! removes ground actions and the effects of quantified effects on facts
//! about removed objects, which no remaining action reads and the goal does
//! not mention. So a plan of a restricted task is a plan of the full task
//! (and every printed plan is validated on the lifted task anyway). Proofs
//! of unsolvability come only from the full task.

use momagraph_pddl::{Domain, Formula, InitElem, Name, Problem, Term, Type};
use rustc_hash::FxHashSet;

/// The object sets to try, smallest first, each strictly larger than the
/// previous one; the full object set is not included.
pub fn focus_levels(domain: &Domain, problem: &Problem) -> Vec<Vec<bool>> {
    let objects: Vec<(&Name, &Type)> = domain
        .constants
        .iter()
        .chain(&problem.objects)
        .map(|t| (&t.name, &t.ty))
        .collect();
    let ids: rustc_hash::FxHashMap<&Name, usize> = objects
        .iter()
        .enumerate()
        .map(|(i, (m, _))| (*m, i))
        .collect();
    let index_of = |n: &Name| ids.get(n).copied();
    let n = objects.len();
    let mut goal_objs = FxHashSet::default();
    collect_consts(&problem.goal, &mut goal_objs);
    let mut allowed = vec![false; n];
    let mut goal_types: Vec<&Type> = Vec::new();
    for (i, (name, ty)) in objects.iter().enumerate() {
        if goal_objs.contains(*name) {
            allowed[i] = true;
            if !goal_types.contains(ty) {
                goal_types.push(ty);
            }
        }
    }
    for (i, (_, ty)) in objects.iter().enumerate() {
        if !goal_types.contains(ty) {
            allowed[i] = true;
        }
    }
    for c in &domain.constants {
        if let Some(i) = index_of(&c.name) {
            allowed[i] = true;
        }
    }
    // Co-occurrence in init atoms.
    let atoms: Vec<Vec<usize>> = problem
        .init
        .iter()
        .filter_map(|e| match e {
            InitElem::Atom(a) => Some(a.args.iter().filter_map(|t| index_of(t.name())).collect()),
            InitElem::Numeric(_) => None,
        })
        .collect();
    let mut frontier: Vec<bool> = (0..n).map(|i| goal_objs.contains(objects[i].0)).collect();
    let mut levels = Vec::new();
    for _ in 0..2 {
        let mut next = frontier.clone();
        for a in &atoms {
            if a.iter().any(|&i| frontier[i]) {
                for &i in a {
                    next[i] = true;
                }
            }
        }
        for i in 0..n {
            if next[i] {
                allowed[i] = true;
            }
        }
        frontier = next;
        if allowed.iter().all(|&a| a) {
            break;
        }
        if levels.last() != Some(&allowed) {
            levels.push(allowed.clone());
        }
    }
    levels
}

fn collect_consts(f: &Formula, out: &mut FxHashSet<Name>) {
    match f {
        Formula::Atom(a) => {
            for t in &a.args {
                if let Term::Const(c) = t {
                    out.insert(c.clone());
                }
            }
        }
        Formula::Eq(a, b) => {
            for t in [a, b] {
                if let Term::Const(c) = t {
                    out.insert(c.clone());
                }
            }
        }
        Formula::Not(g) | Formula::Exists(_, g) | Formula::Forall(_, g) => collect_consts(g, out),
        Formula::And(fs) | Formula::Or(fs) => fs.iter().for_each(|g| collect_consts(g, out)),
        Formula::Imply(a, b) => {
            collect_consts(a, out);
            collect_consts(b, out);
        }
    }
}
