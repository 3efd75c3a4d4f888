//! The LM-cut heuristic (Helmert and Domshlak 2009): repeatedly computes
//! h_max with a precondition choice function, finds a cut of operators
//! between the initial facts and the goal zone, adds its minimum cost and
//! reduces the cut's costs. Admissible. Operators that h^2 proves never
//! applicable (two preconditions never true together) are left out of the
//! relaxation, as Fast Downward's translator drops them.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::time::Instant;

use super::relaxed::{RelaxedTask, key};
use super::{Estimate, Heuristic};
use crate::task::{OpId, Task};

const EPS: f64 = 1e-9;
const NONE: u32 = u32::MAX;

/// LM-cut.
#[derive(Debug, Clone)]
pub struct LmCut {
    pre: Vec<Vec<u32>>,
    eff: Vec<Vec<u32>>,
    base_cost: Vec<f64>,
    pre_of: Vec<Vec<u32>>,
    adders: Vec<Vec<u32>>,
    nf: usize,
    cost: Vec<f64>,
    h: Vec<f64>,
    unsat: Vec<u32>,
    pcf: Vec<u32>,
    in_zone: Vec<bool>,
    reached: Vec<bool>,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    rt: RelaxedTask,
    state_facts: Vec<u32>,
    deadline: Option<Instant>,
    interrupted: bool,
}

/// Above this many operators times facts the pair analysis is skipped.
const H2_MAX_WORK: usize = 1_000_000;

/// Which operators can be applicable in some reachable state, by h^2
/// reachability (Haslum and Geffner 2000) on the task from its initial
/// state: an operator two of whose preconditions are never true together is
/// never applicable. Negative preconditions are ignored and conditional
/// effects make the analysis give up (`None`), so every answer `false` is
/// a proof. `None` too on tasks too large for the quadratic analysis.
pub(crate) fn applicable_ops_h2(task: &Task) -> Option<Vec<bool>> {
    let n = task.num_facts();
    if n.saturating_mul(task.num_ops()) > H2_MAX_WORK || task.ops.iter().any(|o| !o.cond.is_empty())
    {
        return None;
    }
    let mut pair = vec![false; n * n];
    let mut one = vec![false; n];
    let set = |pair: &mut Vec<bool>, a: usize, b: usize| {
        let new = !pair[a * n + b];
        pair[a * n + b] = true;
        pair[b * n + a] = true;
        new
    };
    for &a in &task.init {
        one[a.index()] = true;
        for &b in &task.init {
            set(&mut pair, a.index(), b.index());
        }
    }
    let mut applicable = vec![false; task.num_ops()];
    let mut del = vec![false; n];
    loop {
        let mut changed = false;
        for (i, o) in task.ops.iter().enumerate() {
            let pre = &o.pre.pos;
            if !applicable[i] {
                let ok = pre.iter().all(|p| one[p.index()])
                    && pre
                        .iter()
                        .all(|p| pre.iter().all(|q| pair[p.index() * n + q.index()]));
                if !ok {
                    continue;
                }
                applicable[i] = true;
                changed = true;
            }
            for &a in &o.add {
                if !one[a.index()] {
                    one[a.index()] = true;
                    changed = true;
                }
                for &b in &o.add {
                    changed |= set(&mut pair, a.index(), b.index());
                }
            }
            for &d in &o.del {
                del[d.index()] = true;
            }
            for &a in &o.add {
                del[a.index()] = true; // added facts are paired above
            }
            for q in 0..n {
                if !one[q] || del[q] || !pre.iter().all(|p| pair[p.index() * n + q]) {
                    continue;
                }
                for &a in &o.add {
                    changed |= set(&mut pair, a.index(), q);
                }
            }
            for &d in o.del.iter().chain(&o.add) {
                del[d.index()] = false;
            }
        }
        if !changed {
            break;
        }
    }
    Some(applicable)
}

impl LmCut {
    /// LM-cut for `task`.
    pub fn new(task: &Task) -> Self {
        let rt = RelaxedTask::new(task);
        let nf = rt.num_facts + 2;
        let init = rt.num_facts as u32;
        let goal = init + 1;
        let mut pre = Vec::new();
        let mut eff = Vec::new();
        let mut base_cost = Vec::new();
        let possible = applicable_ops_h2(task);
        for r in &rt.ops {
            if possible.as_ref().is_some_and(|p| !p[r.op as usize]) {
                // Never applicable in a reachable state: leaving it out of the
                // relaxation keeps LM-cut admissible and makes it stronger.
                continue;
            }
            pre.push(if r.pre.is_empty() {
                vec![init]
            } else {
                r.pre.clone()
            });
            eff.push(r.eff.clone());
            base_cost.push(r.cost);
        }
        pre.push(if rt.goal.is_empty() {
            vec![init]
        } else {
            rt.goal.clone()
        });
        eff.push(vec![goal]);
        base_cost.push(0.0);
        let no = pre.len();
        let mut pre_of = vec![Vec::new(); nf];
        let mut adders = vec![Vec::new(); nf];
        for i in 0..no {
            for &p in &pre[i] {
                pre_of[p as usize].push(i as u32);
            }
            for &e in &eff[i] {
                adders[e as usize].push(i as u32);
            }
        }
        LmCut {
            pre,
            eff,
            base_cost,
            pre_of,
            adders,
            nf,
            cost: vec![0.0; no],
            h: vec![f64::INFINITY; nf],
            unsat: vec![0; no],
            pcf: vec![NONE; no],
            in_zone: vec![false; nf],
            reached: vec![false; nf],
            heap: BinaryHeap::new(),
            rt,
            state_facts: Vec::new(),
            deadline: None,
            interrupted: false,
        }
    }

    fn hmax(&mut self, state: &[u64]) {
        self.h.fill(f64::INFINITY);
        self.heap.clear();
        for (i, p) in self.pre.iter().enumerate() {
            self.unsat[i] = p.len() as u32;
            self.pcf[i] = NONE;
        }
        let init = (self.nf - 2) as u32;
        self.h[init as usize] = 0.0;
        self.heap.push(Reverse((key(0.0), init)));
        self.rt.true_in(state, &mut self.state_facts);
        for &f in &self.state_facts {
            self.h[f as usize] = 0.0;
            self.heap.push(Reverse((key(0.0), f)));
        }
        while let Some(Reverse((k, f))) = self.heap.pop() {
            let c = self.h[f as usize];
            if key(c) != k {
                continue;
            }
            for &oi in &self.pre_of[f as usize] {
                let oi = oi as usize;
                self.unsat[oi] -= 1;
                if self.unsat[oi] == 0 {
                    // Facts pop in cost order: the last precondition is an argmax.
                    self.pcf[oi] = f;
                    let nc = c + self.cost[oi];
                    for &e in &self.eff[oi] {
                        if nc < self.h[e as usize] {
                            self.h[e as usize] = nc;
                            self.heap.push(Reverse((key(nc), e)));
                        }
                    }
                }
            }
        }
    }
}

impl Heuristic for LmCut {
    fn evaluate(&mut self, _task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate {
        preferred.clear();
        self.interrupted = false;
        self.cost.copy_from_slice(&self.base_cost);
        let goal = (self.nf - 1) as u32;
        let init = (self.nf - 2) as u32;
        let mut total = 0.0;
        let mut first = true;
        let mut stack = Vec::new();
        let mut cut = Vec::new();
        loop {
            // One round is a full h_max exploration; on large tasks one
            // evaluation runs many rounds, so the deadline is checked per
            // round. The sum so far is still an admissible estimate.
            if !first
                && let Some(d) = self.deadline
                && Instant::now() >= d
            {
                self.interrupted = true;
                return Estimate::Value(total);
            }
            self.hmax(state);
            let hg = self.h[goal as usize];
            if hg.is_infinite() {
                return if first {
                    Estimate::DeadEnd
                } else {
                    Estimate::Value(total)
                };
            }
            first = false;
            if hg < EPS {
                break;
            }
            // Goal zone: facts reaching the goal through zero-cost operators.
            self.in_zone.fill(false);
            self.in_zone[goal as usize] = true;
            stack.clear();
            stack.push(goal);
            while let Some(f) = stack.pop() {
                for &oi in &self.adders[f as usize] {
                    let oi = oi as usize;
                    if self.unsat[oi] == 0 && self.cost[oi] < EPS {
                        let p = self.pcf[oi];
                        if p != NONE && !self.in_zone[p as usize] {
                            self.in_zone[p as usize] = true;
                            stack.push(p);
                        }
                    }
                }
            }
            // Forward from the state without entering the zone; collect the cut.
            self.reached.fill(false);
            stack.clear();
            self.reached[init as usize] = true;
            stack.push(init);
            for &f in &self.state_facts {
                if !self.reached[f as usize] {
                    self.reached[f as usize] = true;
                    stack.push(f);
                }
            }
            cut.clear();
            while let Some(f) = stack.pop() {
                for &oi in &self.pre_of[f as usize] {
                    let o = oi as usize;
                    if self.pcf[o] != f || self.unsat[o] != 0 {
                        continue;
                    }
                    // An operator reaching the zone is in the cut; its other
                    // effects are not reached through it (the part before the
                    // zone ends at the cut), as in Helmert and Domshlak's
                    // definition: smaller cuts, stronger estimates.
                    if self.eff[o].iter().any(|&e| self.in_zone[e as usize]) {
                        cut.push(oi);
                        continue;
                    }
                    for &e in &self.eff[o] {
                        if !self.reached[e as usize] {
                            self.reached[e as usize] = true;
                            stack.push(e);
                        }
                    }
                }
            }
            cut.sort_unstable();
            cut.dedup();
            let m = cut
                .iter()
                .map(|&o| self.cost[o as usize])
                .fold(f64::INFINITY, f64::min);
            if !m.is_finite() || m < EPS {
                // Cannot happen with non-negative costs; stop rather than loop.
                break;
            }
            total += m;
            for &o in &cut {
                self.cost[o as usize] -= m;
            }
        }
        Estimate::Value(total)
    }

    fn bytes(&self) -> usize {
        let lists = |v: &[Vec<u32>]| v.iter().map(|l| l.len() * 4 + 24).sum::<usize>();
        lists(&self.pre)
            + lists(&self.eff)
            + lists(&self.pre_of)
            + lists(&self.adders)
            + self.nf * 10
            + self.cost.len() * 24
    }

    fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    fn interrupted(&self) -> bool {
        self.interrupted
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)] // test code: a panic is the failure report

    use super::*;
    use crate::state::initial_state;
    use momagraph_compiler::pddl::{parse_domain, parse_problem};

    // One object moves between a and b. `cheat` needs it at both places at
    // once, which no reachable state has; without it the cheapest plan is
    // go-ab, finish, go-ba (cost 3) and h+ of the initial state is 2.
    const DOMAIN: &str = "
(define (domain two-places)
  (:requirements :strips :typing :action-costs)
  (:types thing place)
  (:constants a b - place)
  (:predicates (at ?x - thing ?p - place) (done))
  (:functions (total-cost))
  (:action go-ab :parameters (?x - thing)
    :precondition (at ?x a)
    :effect (and (at ?x b) (not (at ?x a)) (increase (total-cost) 1)))
  (:action go-ba :parameters (?x - thing)
    :precondition (at ?x b)
    :effect (and (at ?x a) (not (at ?x b)) (increase (total-cost) 1)))
  (:action finish :parameters (?x - thing)
    :precondition (at ?x b)
    :effect (and (done) (increase (total-cost) 1)))
  (:action cheat :parameters (?x - thing)
    :precondition (and (at ?x a) (at ?x b))
    :effect (and (done))))";
    const PROBLEM: &str = "
(define (problem p) (:domain two-places)
  (:objects o - thing)
  (:init (at o a) (= (total-cost) 0))
  (:goal (and (done) (at o a)))
  (:metric minimize (total-cost)))";

    fn task() -> Task {
        let d = parse_domain(DOMAIN).unwrap();
        let p = parse_problem(PROBLEM).unwrap();
        crate::api::ground_task(&d, &p, None).unwrap().task
    }

    #[test]
    fn h2_finds_the_operator_with_mutex_preconditions() {
        let t = task();
        let possible = applicable_ops_h2(&t).expect("small task without conditional effects");
        for (o, ok) in t.ops.iter().zip(&possible) {
            assert_eq!(*ok, !o.step.action.is("cheat"), "{}", o.step);
        }
        assert!(
            t.ops.iter().any(|o| o.step.action.is("cheat")),
            "cheat was grounded"
        );
    }

    #[test]
    fn lmcut_ignores_never_applicable_operators() {
        // With `cheat` in the relaxation the estimate would be 1 (go-ab, cheat).
        let t = task();
        let mut h = LmCut::new(&t);
        let mut pref = Vec::new();
        assert_eq!(
            h.evaluate(&t, &initial_state(&t), &mut pref),
            Estimate::Value(2.0)
        );
    }
}
