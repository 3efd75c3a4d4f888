//! Backward relevance analysis on the ground task.
//!
//! It computes a set `L` of relevant literals (fact, polarity): the goal's
//! literals, the precondition literals of relevant operators and, for a
//! conditional effect of a relevant operator that touches an atom of `L`,
//! both polarities of its condition's atoms. An operator is relevant when
//! one of its effects makes a literal of `L` true. Everything else goes.
//!
//! Why it is safe (never removes an operator some plan needs): take any
//! plan and drop its irrelevant operators. By induction, every literal of
//! `L` true in a state of the original run is true in the corresponding
//! state of the shortened run: a dropped operator only makes `L`-literals
//! false; a kept operator has its precondition in `L`, and its conditional
//! effects that touch `L` see the same values of their condition atoms in
//! both runs (both polarities are in `L`). The goal is in `L`, so the
//! shortened plan is a plan, and it is no more expensive. Optimal cost and
//! solvability are therefore unchanged. Facts with no literal in `L` are
//! removed together with all effects on them.
//!
//! Axioms: a derived fact with a literal in `L` makes every axiom with that
//! head relevant and both polarities of its body's atoms (the derived
//! fact's value is a function of them), so every kept derived fact has the
//! same value in both runs too.

use crate::task::{Axiom, Axioms, CondEffect, Condition, FactId, Operator, Task};

/// What relevance analysis removed. Serializes as the
/// `relevant_operators` of `plan --json`'s `statistics` (the counts before
/// pruning are the grounding's; the relevant facts are left out).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct RelevanceStats {
    /// Facts before.
    #[serde(skip)]
    pub facts_before: usize,
    /// Facts after.
    #[serde(skip)]
    pub facts_after: usize,
    /// Operators before.
    #[serde(skip)]
    pub ops_before: usize,
    /// Operators after.
    #[serde(rename = "relevant_operators")]
    pub ops_after: usize,
}

struct Marks {
    pos: Vec<bool>,
    neg: Vec<bool>,
    queue: Vec<(u32, bool)>,
}

impl Marks {
    fn mark(&mut self, f: FactId, positive: bool) {
        let v = if positive {
            &mut self.pos[f.index()]
        } else {
            &mut self.neg[f.index()]
        };
        if !*v {
            *v = true;
            self.queue.push((f.0, positive));
        }
    }
    fn any(&self, f: FactId) -> bool {
        self.pos[f.index()] || self.neg[f.index()]
    }
    fn mark_condition_both(&mut self, c: &Condition) {
        for &f in c.pos.iter().chain(&c.neg) {
            self.mark(f, true);
            self.mark(f, false);
        }
    }
}

fn touches(c: &CondEffect, m: &Marks) -> bool {
    c.add.iter().chain(&c.del).any(|&f| m.any(f))
}

/// Which operators can ever apply from `init` (relaxed reachability over
/// the operators `keep` marks: positive preconditions only, every effect
/// counted, so the result over-approximates; an operator it leaves out can
/// never apply). A re-planning session runs it from each new state, as the
/// grounder does from the initial one.
pub fn reachable_ops(task: &Task, keep: &[bool], init: &[FactId]) -> Vec<bool> {
    let nf = task.num_facts();
    let mut pre_of: Vec<Vec<u32>> = vec![Vec::new(); nf];
    let mut missing: Vec<u32> = vec![0; task.num_ops()];
    let mut reached = vec![false; nf];
    let mut ops = vec![false; task.num_ops()];
    let mut queue: Vec<FactId> = Vec::new();
    let fire = |o: usize, reached: &mut Vec<bool>, queue: &mut Vec<FactId>, ops: &mut Vec<bool>| {
        ops[o] = true;
        let op = &task.ops[o];
        for &f in op.add.iter().chain(op.cond.iter().flat_map(|c| &c.add)) {
            if !reached[f.index()] {
                reached[f.index()] = true;
                queue.push(f);
            }
        }
    };
    for &f in init {
        if !reached[f.index()] {
            reached[f.index()] = true;
            queue.push(f);
        }
    }
    for (i, o) in task.ops.iter().enumerate() {
        if !keep[i] {
            continue;
        }
        // A repeated precondition is counted and listed once per
        // occurrence, so the count still reaches zero.
        missing[i] = o.pre.pos.len() as u32;
        for f in &o.pre.pos {
            pre_of[f.index()].push(i as u32);
        }
        if missing[i] == 0 {
            fire(i, &mut reached, &mut queue, &mut ops);
        }
    }
    // Axioms fire like operators, adding their heads.
    let rules = task.axioms.rules();
    let mut ax_missing: Vec<u32> = rules.iter().map(|r| r.body.pos.len() as u32).collect();
    let mut ax_of: Vec<Vec<u32>> = vec![Vec::new(); if rules.is_empty() { 0 } else { nf }];
    for (k, r) in rules.iter().enumerate() {
        for f in &r.body.pos {
            ax_of[f.index()].push(k as u32);
        }
        if r.body.pos.is_empty() && !reached[r.head.index()] {
            reached[r.head.index()] = true;
            queue.push(r.head);
        }
    }
    while let Some(f) = queue.pop() {
        for &o in &pre_of[f.index()] {
            let o = o as usize;
            missing[o] -= 1;
            if missing[o] == 0 {
                fire(o, &mut reached, &mut queue, &mut ops);
            }
        }
        if let Some(ks) = ax_of.get(f.index()) {
            for &k in ks {
                let k = k as usize;
                ax_missing[k] -= 1;
                if ax_missing[k] == 0 && !reached[rules[k].head.index()] {
                    reached[rules[k].head.index()] = true;
                    queue.push(rules[k].head);
                }
            }
        }
    }
    ops
}

/// Removes irrelevant operators and facts; returns the smaller task and a
/// map from new fact ids to old ones.
pub fn prune(task: &Task) -> (Task, Vec<FactId>, RelevanceStats) {
    prune_subset(task, None, &task.init)
}

/// [`prune`] of the task with only the operators `keep` marks (all when
/// `None`) and `init` as its initial state, without copying the task first
/// (a re-planning session cuts focused tasks out of a large kept one).
pub fn prune_subset(
    task: &Task,
    keep: Option<&[bool]>,
    init: &[FactId],
) -> (Task, Vec<FactId>, RelevanceStats) {
    let nf = task.num_facts();
    let mut adders: Vec<Vec<u32>> = vec![Vec::new(); nf];
    let mut deleters: Vec<Vec<u32>> = vec![Vec::new(); nf];
    let mut cond_touch: Vec<Vec<(u32, u32)>> = vec![Vec::new(); nf];
    let kept = |i: usize| keep.is_none_or(|k| k[i]);
    for (i, o) in task.ops.iter().enumerate() {
        if !kept(i) {
            continue;
        }
        let i = i as u32;
        // An effect that keeps a precondition's value (communicate in
        // rovers deletes and adds back `channel_free`) makes no literal
        // true that was not: it does not make the operator relevant, as
        // Fast Downward's translator makes such effects prevail conditions.
        for &a in o.add.iter().filter(|a| !o.pre.pos.contains(a)) {
            adders[a.index()].push(i);
        }
        for &d in o.del.iter().filter(|d| !o.pre.neg.contains(d)) {
            deleters[d.index()].push(i);
        }
        for (ci, c) in o.cond.iter().enumerate() {
            for &a in &c.add {
                adders[a.index()].push(i);
            }
            for &d in &c.del {
                deleters[d.index()].push(i);
            }
            for &f in c.add.iter().chain(&c.del) {
                cond_touch[f.index()].push((i, ci as u32));
            }
        }
    }
    let mut m = Marks {
        pos: vec![false; nf],
        neg: vec![false; nf],
        queue: Vec::new(),
    };
    let mut relevant = vec![false; task.num_ops()];
    let rules = task.axioms.rules();
    let mut rules_of: Vec<Vec<u32>> = vec![Vec::new(); if rules.is_empty() { 0 } else { nf }];
    for (k, r) in rules.iter().enumerate() {
        rules_of[r.head.index()].push(k as u32);
    }
    let mut relevant_rule = vec![false; rules.len()];
    for &g in &task.goal.pos {
        m.mark(g, true);
    }
    for &g in &task.goal.neg {
        m.mark(g, false);
    }
    while let Some((f, positive)) = m.queue.pop() {
        let f = FactId(f);
        if let Some(ks) = rules_of.get(f.index()) {
            for &k in ks {
                if !relevant_rule[k as usize] {
                    relevant_rule[k as usize] = true;
                    m.mark_condition_both(&rules[k as usize].body);
                }
            }
        }
        let achievers = if positive {
            &adders[f.index()]
        } else {
            &deleters[f.index()]
        };
        for &o in achievers {
            if !relevant[o as usize] {
                relevant[o as usize] = true;
                let op = &task.ops[o as usize];
                for &p in &op.pre.pos {
                    m.mark(p, true);
                }
                for &p in &op.pre.neg {
                    m.mark(p, false);
                }
                for c in &op.cond {
                    if touches(c, &m) {
                        m.mark_condition_both(&c.condition);
                    }
                }
            }
        }
        for &(o, ci) in &cond_touch[f.index()] {
            if relevant[o as usize] {
                m.mark_condition_both(&task.ops[o as usize].cond[ci as usize].condition);
            }
        }
    }
    let mut new_id = vec![u32::MAX; nf];
    let mut old_of = Vec::new();
    for (f, id) in new_id.iter_mut().enumerate() {
        if m.pos[f] || m.neg[f] {
            *id = old_of.len() as u32;
            old_of.push(FactId(f as u32));
        }
    }
    let map = |v: &[FactId]| -> Vec<FactId> {
        v.iter()
            .filter(|f| new_id[f.index()] != u32::MAX)
            .map(|f| FactId(new_id[f.index()]))
            .collect()
    };
    let map_cond = |c: &Condition| Condition {
        pos: map(&c.pos),
        neg: map(&c.neg),
    };
    let ops: Vec<Operator> = task
        .ops
        .iter()
        .zip(&relevant)
        .filter(|(_, r)| **r)
        .map(|(o, _)| Operator {
            step: o.step.clone(),
            pre: map_cond(&o.pre),
            add: map(&o.add),
            del: map(&o.del),
            cond: o
                .cond
                .iter()
                .map(|c| CondEffect {
                    condition: map_cond(&c.condition),
                    add: map(&c.add),
                    del: map(&c.del),
                })
                .filter(|c| !c.add.is_empty() || !c.del.is_empty())
                .collect(),
            cost: o.cost,
            artificial: o.artificial,
        })
        .collect();
    let axioms: Vec<Axiom> = rules
        .iter()
        .zip(&relevant_rule)
        .filter(|(_, r)| **r)
        .map(|(a, _)| Axiom {
            head: FactId(new_id[a.head.index()]),
            body: map_cond(&a.body),
            layer: a.layer,
        })
        .collect();
    let out = Task {
        axioms: Axioms::new(old_of.len(), axioms),
        facts: old_of
            .iter()
            .map(|f| task.facts[f.index()].clone())
            .collect(),
        init: map(init),
        goal: map_cond(&task.goal),
        unit_cost: task.unit_cost,
        ops,
    };
    let stats = RelevanceStats {
        facts_before: nf,
        facts_after: out.num_facts(),
        ops_before: (0..task.num_ops()).filter(|&i| kept(i)).count(),
        ops_after: out.num_ops(),
    };
    (out, old_of, stats)
}
