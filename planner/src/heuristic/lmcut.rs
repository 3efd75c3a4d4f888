//! The LM-cut heuristic (Helmert and Domshlak 2009): repeatedly computes
//! h_max with a precondition choice function, finds a cut of operators
//! between the initial facts and the goal zone, adds its minimum cost and
//! reduces the cut's costs. Admissible. Operators that h^2 proves never
//! applicable (two preconditions never true together) are left out of the
//! relaxation, as Fast Downward's translator drops them. After the first
//! round h_max is updated incrementally, and zero-cost operators in the goal
//! zone prefer border and in-zone preconditions, both as in Fast Downward's
//! `lmcut()`: without that tie-breaking scanalyzer p02 got h = 19 where FD
//! gets 20, and A* expanded 4.3 times as many states. Other ties in the
//! precondition choice go to the precondition grounding reached last
//! (preconditions are kept in falling fact id order): Fast Downward's order
//! comes from its translator's variable numbering, and on satellite p06 the
//! first-reached choice expanded 2.8 times FD's states, the last-reached 1.4.

use std::time::Instant;

use super::relaxed::{CostQueue, RelaxedTask};
use super::{Estimate, Heuristic};
use crate::task::{OpId, Task};

const EPS: f64 = 1e-9;
const NONE: u32 = u32::MAX;

/// Lowers the h_max value of each of an operator's effects to `cost` where
/// that is cheaper, queueing the facts it lowers.
fn lower_effects(eff: &[u32], cost: f64, h: &mut [f64], heap: &mut CostQueue) {
    for &e in eff {
        if cost < h[e as usize] {
            h[e as usize] = cost;
            heap.push(cost, e);
        }
    }
}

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
    /// Per operator, the h_max value of its chosen precondition.
    supp_cost: Vec<f64>,
    in_zone: Vec<bool>,
    /// Per fact, how many operators adding it cost zero now.
    zero_adders: Vec<u32>,
    base_zero_adders: Vec<u32>,
    zone_stack: Vec<(u32, u32)>,
    reached: Vec<bool>,
    heap: CostQueue,
    rt: RelaxedTask,
    state_facts: Vec<u32>,
    deadline: Option<Instant>,
    interrupted: bool,
    /// Per operator, the relaxed operators that are copies of the same real
    /// operator (one per conditional effect, plus the unconditional part),
    /// itself included; `None` when it is the only one. Copies share one
    /// cost: a cut reduces each real operator once, however many of its
    /// copies it holds, or LM-cut would count one application several times
    /// and overestimate.
    copies: Vec<Option<std::rc::Rc<[u32]>>>,
    /// The operators whose costs the last cut changed (the cut and the other
    /// copies of its real operators), for the incremental h_max.
    changed: Vec<u32>,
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
    if task.has_axioms() {
        // h^2 over the operators alone never reaches derived facts.
        return None;
    }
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
        let mut real = Vec::new();
        let possible = applicable_ops_h2(task);
        for r in &rt.ops {
            if possible.as_ref().is_some_and(|p| !p[r.op as usize]) {
                // Never applicable in a reachable state: leaving it out of the
                // relaxation keeps LM-cut admissible and makes it stronger.
                continue;
            }
            // Preconditions in falling fact id order: ties in the precondition
            // choice go to the fact grounding reached last, usually the one
            // deeper in the causal chain (satellite: `calibrated` before the
            // `power_on` it needs). In rising order A* expanded 1573 states
            // on satellite p06 where FD expands 564; falling: 786.
            pre.push(if r.pre.is_empty() {
                vec![init]
            } else {
                r.pre.iter().rev().copied().collect()
            });
            eff.push(r.eff.clone());
            base_cost.push(r.cost);
            real.push(r.op);
        }
        // Group the copies of each real operator (conditional effects).
        let mut by_real: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
        for (i, &r) in real.iter().enumerate() {
            by_real.entry(r).or_default().push(i as u32);
        }
        let mut copies: Vec<Option<std::rc::Rc<[u32]>>> = vec![None; real.len() + 1];
        for group in by_real.into_values().filter(|g| g.len() > 1) {
            let shared: std::rc::Rc<[u32]> = group.into();
            for &i in shared.iter() {
                copies[i as usize] = Some(shared.clone());
            }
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
        let mut base_zero_adders = vec![0u32; nf];
        for i in 0..no {
            if base_cost[i] < EPS {
                for &e in &eff[i] {
                    base_zero_adders[e as usize] += 1;
                }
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
            supp_cost: vec![f64::INFINITY; no],
            in_zone: vec![false; nf],
            zero_adders: base_zero_adders.clone(),
            base_zero_adders,
            zone_stack: Vec::new(),
            reached: vec![false; nf],
            heap: CostQueue::new(rt.integral),
            rt,
            state_facts: Vec::new(),
            deadline: None,
            interrupted: false,
            copies,
            changed: Vec::new(),
        }
    }

    fn hmax(&mut self, state: &[u64]) {
        self.h.fill(f64::INFINITY);
        self.heap.clear();
        for (i, p) in self.pre.iter().enumerate() {
            self.unsat[i] = p.len() as u32;
            self.pcf[i] = NONE;
        }
        // The queue pops equal costs last in, first out; with the artificial
        // precondition pushed last, its operators are seen first.
        self.rt.true_in(state, &mut self.state_facts);
        for &f in &self.state_facts {
            self.h[f as usize] = 0.0;
            self.heap.push(0.0, f);
        }
        let init = (self.nf - 2) as u32;
        self.h[init as usize] = 0.0;
        self.heap.push(0.0, init);
        while let Some((k, f)) = self.heap.pop() {
            let c = self.h[f as usize];
            if c != k {
                continue;
            }
            for &oi in &self.pre_of[f as usize] {
                let oi = oi as usize;
                self.unsat[oi] -= 1;
                if self.unsat[oi] == 0 {
                    // Facts pop in cost order: the last precondition is an argmax.
                    self.pcf[oi] = f;
                    self.supp_cost[oi] = c;
                    let nc = c + self.cost[oi];
                    lower_effects(&self.eff[oi], nc, &mut self.h, &mut self.heap);
                }
            }
        }
    }

    /// Brings h_max up to date after the costs of the operators in `cut`
    /// went down, touching only the facts whose value drops (Fast Downward's
    /// incremental exploration). An operator keeps its precondition choice
    /// unless that precondition got cheaper; then the choice moves to the
    /// first precondition costlier than it, if any.
    fn hmax_incremental(&mut self, cut: &[u32]) {
        self.heap.clear();
        for &o in cut {
            let o = o as usize;
            let nc = self.supp_cost[o] + self.cost[o];
            lower_effects(&self.eff[o], nc, &mut self.h, &mut self.heap);
        }
        while let Some((k, f)) = self.heap.pop() {
            let c = self.h[f as usize];
            if c != k {
                continue;
            }
            for &oi in &self.pre_of[f as usize] {
                let o = oi as usize;
                if self.pcf[o] != f || self.supp_cost[o] <= c {
                    continue;
                }
                let old = self.supp_cost[o];
                let mut p = f;
                for &q in &self.pre[o] {
                    if self.h[q as usize] > self.h[p as usize] {
                        p = q;
                    }
                }
                let new = self.h[p as usize];
                self.pcf[o] = p;
                self.supp_cost[o] = new;
                if new < old {
                    let nc = new + self.cost[o];
                    lower_effects(&self.eff[o], nc, &mut self.h, &mut self.heap);
                }
            }
        }
    }

    /// Test check: the incrementally updated h_max values equal those of
    /// a fresh exploration under the current costs.
    #[cfg(test)]
    fn assert_incremental_hmax(&self, state: &[u64]) {
        let mut fresh = self.clone();
        fresh.hmax(state);
        for (f, (a, b)) in self.h.iter().zip(&fresh.h).enumerate() {
            assert!(
                a == b || (a - b).abs() < EPS,
                "fact {f}: incremental h_max {a}, fresh {b}"
            );
        }
    }

    /// Marks the goal zone: the facts from which the goal is reached
    /// through zero-cost operators along their precondition choices, depth
    /// first from the artificial goal. A zero-cost operator's choice among
    /// its equally expensive preconditions is moved to the first that is in
    /// the zone already, else to the first that no zero-cost operator adds
    /// (the zone's border): the tie-breaking of Fickert, HSDIP 2020, as in
    /// Fast Downward's `lmcut()` defaults. The zone then stays small and the
    /// cut in front of it does not merge what separate cuts would count
    /// separately.
    fn mark_goal_zone(&mut self, goal: u32) {
        self.in_zone.fill(false);
        self.in_zone[goal as usize] = true;
        self.zone_stack.clear();
        self.zone_stack.push((goal, 0));
        while let Some(top) = self.zone_stack.last_mut() {
            let (f, next) = *top;
            let Some(&oi) = self.adders[f as usize].get(next as usize) else {
                self.zone_stack.pop();
                continue;
            };
            top.1 += 1;
            let o = oi as usize;
            if self.unsat[o] != 0 || self.cost[o] >= EPS {
                continue;
            }
            let supp = self.pcf[o];
            let hs = self.h[supp as usize];
            let tie = |p: u32| (self.h[p as usize] - hs).abs() < EPS;
            // In the zone first, then on its border: preferring a
            // precondition already in the zone keeps the zone smallest (on
            // rovers p03 taking the first of either kind expanded 44 states
            // where FD expands 29; in-zone first: 35, 1.21x).
            let better = self.pre[o]
                .iter()
                .copied()
                .find(|&p| tie(p) && self.in_zone[p as usize])
                .or_else(|| {
                    self.pre[o]
                        .iter()
                        .copied()
                        .find(|&p| tie(p) && self.zero_adders[p as usize] == 0)
                });
            let p = better.unwrap_or(supp);
            self.pcf[o] = p;
            if !self.in_zone[p as usize] {
                self.in_zone[p as usize] = true;
                self.zone_stack.push((p, 0));
            }
        }
    }
}

impl Heuristic for LmCut {
    fn evaluate(&mut self, _task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate {
        preferred.clear();
        self.interrupted = false;
        self.cost.copy_from_slice(&self.base_cost);
        self.zero_adders.copy_from_slice(&self.base_zero_adders);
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
            if first {
                self.hmax(state);
            } else {
                let changed = std::mem::take(&mut self.changed);
                self.hmax_incremental(&changed);
                self.changed = changed;
                #[cfg(test)]
                self.assert_incremental_hmax(state);
            }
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
            self.mark_goal_zone(goal);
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
            // The cut's real operators each pay `m` once: every copy of a
            // real operator in the cut is reduced (copies keep equal costs).
            self.changed.clear();
            for &o in &cut {
                match &self.copies[o as usize] {
                    Some(group) => self.changed.extend(group.iter().copied()),
                    None => self.changed.push(o),
                }
            }
            self.changed.sort_unstable();
            self.changed.dedup();
            for &o in &self.changed {
                let o = o as usize;
                self.cost[o] -= m;
                if self.cost[o] < EPS {
                    for &e in &self.eff[o] {
                        self.zero_adders[e as usize] += 1;
                    }
                }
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
    use momagraph_pddl::{parse_domain, parse_problem};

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

    /// Evaluates LM-cut on the initial state and its successors of IPC
    /// tasks with unit and with other costs; `evaluate` checks every
    /// incremental h_max round against a fresh exploration.
    #[test]
    fn incremental_hmax_equals_a_fresh_exploration() {
        // The repository's benchmark subset, found at run time (a target
        // directory shared between checkouts must not bake the path in).
        let root = std::path::PathBuf::from(
            std::env::var_os("CARGO_MANIFEST_DIR")
                .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
        )
        .join("../tests/data/benchmarks/ipc");
        for (dom, prob) in [
            (
                "scanalyzer-08-strips/domain.pddl",
                "scanalyzer-08-strips/p02.pddl",
            ),
            (
                "elevators-sat08-strips/domain.pddl",
                "elevators-sat08-strips/p01.pddl",
            ),
            ("driverlog/domain.pddl", "driverlog/p02.pddl"),
        ] {
            let read = |f: &str| {
                std::fs::read_to_string(root.join(f))
                    .unwrap_or_else(|e| panic!("{}: {e}", root.join(f).display()))
            };
            let d = parse_domain(&read(dom)).unwrap();
            let p = parse_problem(&read(prob)).unwrap();
            let t = crate::api::ground_task(&d, &p, None).unwrap().task;
            let mut h = LmCut::new(&t);
            let s0 = initial_state(&t);
            let mut pref = Vec::new();
            let mut next = Vec::new();
            let mut rounds = 0;
            assert!(matches!(h.evaluate(&t, &s0, &mut pref), Estimate::Value(v) if v > 1.0));
            for o in t.ops.iter().filter(|o| crate::state::applicable(o, &s0)) {
                crate::state::apply(&t, o, &s0, &mut next);
                assert!(
                    matches!(h.evaluate(&t, &next, &mut pref), Estimate::Value(_)),
                    "{prob}"
                );
                rounds += 1;
            }
            assert!(rounds > 0, "{prob}: no successor");
        }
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

    /// Found by the typed property test: one application of `a1` adds
    /// `(u i0)` and, through its conditional effect, `(r i1 r0)`. The two
    /// are copies of one real operator in the relaxation; a cut holding both
    /// must pay for `a1` once. Before, h0 was 3 and A* returned a plan of
    /// cost 3 where 2 is optimal.
    #[test]
    fn copies_of_one_operator_with_conditional_effects_pay_once() {
        let d = parse_domain(
            "(define (domain typed) (:requirements :adl) (:types item room)
               (:predicates (u ?i - item) (r ?i - item ?r - room) (z))
               (:action a0 :parameters (?p0 - room) :precondition (and) :effect (not (z)))
               (:action a1 :parameters (?p0 - item ?p1 - room) :precondition (and)
                 :effect (and (u ?p0) (forall (?w - item) (when (u ?w) (r ?w ?p1))))))",
        )
        .unwrap();
        let p = parse_problem(
            "(define (problem t) (:domain typed) (:objects i0 i1 - item r0 r1 - room)
               (:init) (:goal (and (u i0) (r i1 r0))))",
        )
        .unwrap();
        let t = crate::api::ground_task(&d, &p, None).unwrap().task;
        let mut h = LmCut::new(&t);
        let mut pref = Vec::new();
        let Estimate::Value(h0) = h.evaluate(&t, &initial_state(&t), &mut pref) else {
            panic!("dead end");
        };
        assert!(h0 <= 2.0 + 1e-9, "h0 = {h0} overestimates the optimum 2");
        assert!(h0 >= 1.0, "h0 = {h0}");
    }
}
