//! The LM-cut heuristic (Helmert and Domshlak 2009): repeatedly computes
//! h_max with a precondition choice function, finds a cut of operators
//! between the initial facts and the goal zone, adds its minimum cost and
//! reduces the cut's costs. Admissible.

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
        for r in &rt.ops {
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
                    let mut hits_zone = false;
                    for &e in &self.eff[o] {
                        if self.in_zone[e as usize] {
                            hits_zone = true;
                        } else if !self.reached[e as usize] {
                            self.reached[e as usize] = true;
                            stack.push(e);
                        }
                    }
                    if hits_zone {
                        cut.push(oi);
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
