//! Delete-relaxation heuristics: h_max, h_add and h_FF (with helpful
//! actions), computed by one generalized Dijkstra exploration over unary
//! relaxed operators (conditional effects become extra relaxed operators).
//!
//! Axioms are zero-cost relaxed operators from their bodies to their heads
//! (`op` at `num_ops + k`, never a plan step nor a preferred operator).
//! Negated derived facts are left out of every relaxed condition: true in
//! some states whatever the relaxed facts, they are dropped as a sound
//! relaxation (h_max and LM-cut stay admissible), where Fast Downward's
//! translator computes negated axioms instead.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{Estimate, Heuristic};
use crate::state::{applicable, test, true_facts};

const NONE: u32 = u32::MAX;
use crate::task::{FactId, OpId, Task};

/// Which relaxed heuristic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RelaxedKind {
    /// h_max (admissible).
    Max,
    /// h_add.
    Add,
    /// h_FF: cost of a relaxed plan extracted from h_add's best supporters.
    FF,
}

/// One relaxed operator: positive preconditions, adds, cost, its real op.
#[derive(Debug, Clone)]
pub(crate) struct ROp {
    pub pre: Vec<u32>,
    pub eff: Vec<u32>,
    pub cost: f64,
    pub op: u32,
}

/// The relaxed task shared by the relaxed heuristics and LM-cut.
#[derive(Debug, Clone)]
pub(crate) struct RelaxedTask {
    pub ops: Vec<ROp>,
    pub pre_of: Vec<Vec<u32>>,
    pub goal: Vec<u32>,
    pub goal_mask: Vec<bool>,
    /// Relaxed facts: task facts then complements.
    pub num_facts: usize,
    pub base_facts: usize,
    pub comp_of: Vec<u32>,
    pub integral: bool,
    /// The task's operator count: relaxed operators with `op` at or above
    /// it are axioms.
    pub num_real_ops: usize,
    /// Per fact, whether it is derived (empty without axioms).
    pub derived: Vec<bool>,
    /// Per relaxed operator, its number of preconditions (the counters an
    /// exploration starts from).
    pub pre_len: Vec<u32>,
    /// The relaxed operators without preconditions.
    pub no_pre: Vec<u32>,
}

impl RelaxedTask {
    /// Builds the relaxed task. Negated conditions become positive
    /// conditions on complement facts (`not-f`, id `num_facts + k`), true
    /// where `f` is false and added by the operators deleting `f`, as in
    /// Fast Downward's translator: the relaxation then still sees, e.g.,
    /// that a hand must be emptied before it grasps again.
    pub fn new(task: &Task) -> Self {
        let nf = task.num_facts();
        let mut derived = vec![false; if task.has_axioms() { nf } else { 0 }];
        for &d in task.axioms.derived() {
            derived[d.index()] = true;
        }
        let is_derived = |f: FactId| derived.get(f.index()).copied().unwrap_or(false);
        let mut comp = vec![NONE; nf];
        let mut comp_of = Vec::new();
        let mut note = |f: FactId, comp: &mut Vec<u32>| {
            if comp[f.index()] == NONE && !is_derived(f) {
                comp[f.index()] = (nf + comp_of.len()) as u32;
                comp_of.push(f.0);
            }
        };
        for o in &task.ops {
            for &f in &o.pre.neg {
                note(f, &mut comp);
            }
            for c in &o.cond {
                for &f in &c.condition.neg {
                    note(f, &mut comp);
                }
            }
        }
        for &f in &task.goal.neg {
            note(f, &mut comp);
        }
        for r in task.axioms.rules() {
            for &f in &r.body.neg {
                note(f, &mut comp);
            }
        }
        let lits = |c: &crate::task::Condition| -> Vec<u32> {
            let mut v: Vec<u32> = c.pos.iter().map(|f| f.0).collect();
            v.extend(c.neg.iter().map(|f| comp[f.index()]).filter(|&x| x != NONE));
            v
        };
        let effs = |add: &[FactId], del: &[FactId]| -> Vec<u32> {
            let mut v: Vec<u32> = add.iter().map(|f| f.0).collect();
            v.extend(del.iter().map(|f| comp[f.index()]).filter(|&c| c != NONE));
            v
        };
        let mut ops = Vec::new();
        for (i, o) in task.ops.iter().enumerate() {
            let pre = lits(&o.pre);
            let eff = effs(&o.add, &o.del);
            if !eff.is_empty() {
                ops.push(ROp {
                    pre: pre.clone(),
                    eff,
                    cost: o.cost,
                    op: i as u32,
                });
            }
            for c in &o.cond {
                let eff = effs(&c.add, &c.del);
                if eff.is_empty() {
                    continue;
                }
                let mut p = pre.clone();
                p.extend(lits(&c.condition));
                p.sort_unstable();
                p.dedup();
                ops.push(ROp {
                    pre: p,
                    eff,
                    cost: o.cost,
                    op: i as u32,
                });
            }
        }
        for (k, r) in task.axioms.rules().iter().enumerate() {
            let mut pre = lits(&r.body);
            pre.sort_unstable();
            pre.dedup();
            ops.push(ROp {
                pre,
                eff: vec![r.head.0],
                cost: 0.0,
                op: (task.num_ops() + k) as u32,
            });
        }
        let total = nf + comp_of.len();
        let mut pre_of = vec![Vec::new(); total];
        for (i, r) in ops.iter().enumerate() {
            for &p in &r.pre {
                pre_of[p as usize].push(i as u32);
            }
        }
        let goal = lits(&task.goal);
        let mut goal_mask = vec![false; total];
        for &g in &goal {
            goal_mask[g as usize] = true;
        }
        let integral = ops
            .iter()
            .all(|r| r.cost.fract() == 0.0 && r.cost >= 0.0 && r.cost < 1e6);
        let pre_len = ops.iter().map(|r| r.pre.len() as u32).collect();
        let no_pre = (0..ops.len() as u32)
            .filter(|&i| ops[i as usize].pre.is_empty())
            .collect();
        RelaxedTask {
            pre_len,
            no_pre,
            ops,
            pre_of,
            goal_mask,
            goal,
            num_facts: total,
            base_facts: nf,
            comp_of,
            integral,
            num_real_ops: task.num_ops(),
            derived,
        }
    }

    /// Whether relaxed operator `r` is an axiom.
    #[inline]
    pub fn is_axiom(&self, r: &ROp) -> bool {
        r.op as usize >= self.num_real_ops
    }

    /// Whether relaxed fact `p` (a fact or a complement) holds in `state`.
    #[inline]
    pub fn holds(&self, state: &[u64], p: u32) -> bool {
        if (p as usize) < self.base_facts {
            test(state, FactId(p))
        } else {
            !test(state, FactId(self.comp_of[p as usize - self.base_facts]))
        }
    }

    /// The relaxed facts true in `state`.
    pub fn true_in(&self, state: &[u64], out: &mut Vec<u32>) {
        out.clear();
        out.extend(true_facts(state).map(|f| f.0));
        for (k, &f) in self.comp_of.iter().enumerate() {
            if !test(state, FactId(f)) {
                out.push((self.base_facts + k) as u32);
            }
        }
    }
}

/// A priority queue of (cost, fact): buckets for small integral costs
/// (the common case), a binary heap for the rest.
#[derive(Debug, Clone)]
pub(crate) struct CostQueue {
    integral: bool,
    buckets: Vec<Vec<u32>>,
    cur: usize,
    top: usize,
    in_buckets: usize,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
}

const BUCKETS: usize = 1024;

impl CostQueue {
    pub fn new(integral: bool) -> Self {
        CostQueue {
            integral,
            buckets: vec![Vec::new(); if integral { BUCKETS } else { 0 }],
            cur: 0,
            top: 0,
            in_buckets: 0,
            heap: BinaryHeap::new(),
        }
    }
    pub fn clear(&mut self) {
        for b in &mut self.buckets[..self.top.min(BUCKETS)] {
            b.clear();
        }
        if self.top >= BUCKETS {
            for b in &mut self.buckets {
                b.clear();
            }
        }
        self.cur = 0;
        self.top = 0;
        self.in_buckets = 0;
        self.heap.clear();
    }
    #[inline]
    pub fn push(&mut self, c: f64, f: u32) {
        if self.integral && c < BUCKETS as f64 {
            let i = c as usize;
            self.buckets[i].push(f);
            self.top = self.top.max(i + 1);
            self.in_buckets += 1;
        } else {
            self.heap.push(Reverse((key(c), f)));
        }
    }
    /// Pops the cheapest entry: (cost, fact).
    #[inline]
    pub fn pop(&mut self) -> Option<(f64, u32)> {
        if self.in_buckets > 0 {
            while self.buckets[self.cur].is_empty() {
                self.cur += 1;
            }
            self.in_buckets -= 1;
            return self.buckets[self.cur].pop().map(|f| (self.cur as f64, f));
        }
        self.heap
            .pop()
            .map(|Reverse((k, f))| (f64::from_bits(k), f))
    }
}

/// Orders non-negative costs by their bit patterns.
#[inline]
pub(crate) fn key(c: f64) -> u64 {
    c.to_bits()
}

/// h_max, h_add or h_FF.
#[derive(Debug, Clone)]
pub struct RelaxedHeuristic {
    kind: RelaxedKind,
    unit_cost: bool,
    rt: RelaxedTask,
    fact_cost: Vec<f64>,
    supporter: Vec<u32>,
    unsat: Vec<u32>,
    op_cost: Vec<f64>,
    heap: CostQueue,
    init: Vec<u32>,
    goal_done: Vec<bool>,
    marked_op: Vec<bool>,
    marked_fact: Vec<bool>,
}

impl RelaxedHeuristic {
    /// A relaxed heuristic for `task`.
    pub fn new(task: &Task, kind: RelaxedKind) -> Self {
        let rt = RelaxedTask::new(task);
        let nf = rt.num_facts;
        let no = rt.ops.len();
        RelaxedHeuristic {
            kind,
            unit_cost: false,
            fact_cost: vec![f64::INFINITY; nf],
            supporter: vec![NONE; nf],
            unsat: vec![0; no],
            op_cost: vec![0.0; no],
            heap: CostQueue::new(rt.integral),
            init: Vec::new(),
            goal_done: vec![false; nf],
            marked_op: vec![false; task.num_ops()],
            marked_fact: vec![false; nf],
            rt,
        }
    }

    /// The same heuristic with every operator costing 1 (Fast Downward's
    /// `adapt_costs(one)`, as lama-first uses it): it estimates plan length.
    pub fn with_unit_costs(task: &Task, kind: RelaxedKind) -> Self {
        let mut h = Self::new(task, kind);
        let real = h.rt.num_real_ops;
        for r in &mut h.rt.ops {
            if (r.op as usize) < real {
                r.cost = 1.0;
            }
        }
        h.rt.integral = true;
        h.heap = CostQueue::new(true);
        h.unit_cost = true;
        h
    }

    /// Replaces the goal this heuristic estimates (the task's operators
    /// stay). `false`, and the goal unchanged, when a negative goal literal
    /// has no complement fact in the relaxed task (it was built without it).
    pub fn set_goal(&mut self, goal: &crate::task::Condition) -> bool {
        let mut lits: Vec<u32> = goal.pos.iter().map(|f| f.0).collect();
        for f in &goal.neg {
            match self.rt.comp_of.iter().position(|&c| c == f.0) {
                Some(k) => lits.push((self.rt.base_facts + k) as u32),
                // A negated derived fact is dropped (see the module docs).
                None if self.rt.derived.get(f.index()).copied().unwrap_or(false) => {}
                None => return false,
            }
        }
        lits.sort_unstable();
        lits.dedup();
        for &g in &self.rt.goal {
            self.rt.goal_mask[g as usize] = false;
        }
        for &g in &lits {
            self.rt.goal_mask[g as usize] = true;
        }
        self.rt.goal = lits;
        true
    }

    fn explore(&mut self, state: &[u64]) -> bool {
        let rt = &self.rt;
        self.fact_cost.fill(f64::INFINITY);
        self.supporter.fill(NONE);
        self.heap.clear();
        self.unsat.copy_from_slice(&rt.pre_len);
        self.op_cost.fill(0.0);
        rt.true_in(state, &mut self.init);
        for &f in &self.init {
            self.fact_cost[f as usize] = 0.0;
            self.heap.push(0.0, f);
        }
        for &i in &rt.no_pre {
            let r = &rt.ops[i as usize];
            for &e in &r.eff {
                let c = r.cost;
                if c < self.fact_cost[e as usize] {
                    self.fact_cost[e as usize] = c;
                    self.supporter[e as usize] = i;
                    self.heap.push(c, e);
                }
            }
        }
        let max = self.kind == RelaxedKind::Max;
        if rt.goal.is_empty() {
            return true;
        }
        let mut goals_left = rt.goal.len();
        // Plain slices in the loop: the compiler keeps them in registers
        // instead of reloading each field through `self` on every step.
        let fact_cost = &mut self.fact_cost[..];
        let supporter = &mut self.supporter[..];
        let unsat = &mut self.unsat[..];
        let op_cost = &mut self.op_cost[..];
        let goal_done = &mut self.goal_done[..];
        let heap = &mut self.heap;
        for &g in &rt.goal {
            goal_done[g as usize] = false;
        }
        while let Some((k, f)) = heap.pop() {
            let c = fact_cost[f as usize];
            if c != k {
                continue;
            }
            if rt.goal_mask[f as usize] && !goal_done[f as usize] {
                goal_done[f as usize] = true;
                goals_left -= 1;
                if goals_left == 0 {
                    return true;
                }
            }
            for &oi in &rt.pre_of[f as usize] {
                let oi = oi as usize;
                let oc = if max {
                    op_cost[oi].max(c)
                } else {
                    op_cost[oi] + c
                };
                op_cost[oi] = oc;
                unsat[oi] -= 1;
                if unsat[oi] == 0 {
                    let r = &rt.ops[oi];
                    let nc = oc + r.cost;
                    for &e in &r.eff {
                        if nc < fact_cost[e as usize] {
                            fact_cost[e as usize] = nc;
                            supporter[e as usize] = oi as u32;
                            heap.push(nc, e);
                        }
                    }
                }
            }
        }
        false
    }
}

impl Heuristic for RelaxedHeuristic {
    fn evaluate(&mut self, task: &Task, state: &[u64], preferred: &mut Vec<OpId>) -> Estimate {
        preferred.clear();
        if !self.explore(state) {
            return Estimate::DeadEnd;
        }
        match self.kind {
            RelaxedKind::Max => Estimate::Value(
                self.rt
                    .goal
                    .iter()
                    .map(|&g| self.fact_cost[g as usize])
                    .fold(0.0, f64::max),
            ),
            RelaxedKind::Add => Estimate::Value(
                self.rt
                    .goal
                    .iter()
                    .map(|&g| self.fact_cost[g as usize])
                    .sum(),
            ),
            RelaxedKind::FF => {
                self.marked_fact.fill(false);
                self.marked_op.fill(false);
                let mut stack: Vec<u32> = self.rt.goal.clone();
                let mut h = 0.0;
                while let Some(f) = stack.pop() {
                    if self.marked_fact[f as usize] {
                        continue;
                    }
                    self.marked_fact[f as usize] = true;
                    let s = self.supporter[f as usize];
                    if s == NONE {
                        continue;
                    }
                    let r = &self.rt.ops[s as usize];
                    if self.rt.is_axiom(r) {
                        stack.extend(r.pre.iter().copied());
                        continue;
                    }
                    if !self.marked_op[r.op as usize] {
                        self.marked_op[r.op as usize] = true;
                        h += if self.unit_cost {
                            1.0
                        } else {
                            task.ops[r.op as usize].cost
                        };
                        if r.pre.iter().all(|&p| self.rt.holds(state, p))
                            && applicable(&task.ops[r.op as usize], state)
                        {
                            preferred.push(OpId(r.op));
                        }
                    }
                    stack.extend(r.pre.iter().copied());
                }
                preferred.sort_unstable();
                preferred.dedup();
                Estimate::Value(h)
            }
        }
    }

    fn bytes(&self) -> usize {
        self.rt
            .ops
            .iter()
            .map(|r| (r.pre.len() + r.eff.len()) * 4 + 64)
            .sum::<usize>()
            + self.rt.num_facts * 40
    }
}
