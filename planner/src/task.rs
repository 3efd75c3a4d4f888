//! The grounded task: facts and operators with integer ids, in the style of
//! Fast Downward's `task_proxy.h`. The search and the heuristics work on this
//! representation only, never on the PDDL AST.

use std::fmt;

use crate::plan::{Plan, PlanStep};
use momagraph_pddl::Name;

/// The id of a ground fact (a fluent atom) of one [`Task`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FactId(pub u32);

/// The id of a ground operator of one [`Task`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct OpId(pub u32);

impl FactId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl OpId {
    /// The id as a vector index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A ground atom: predicate and object names, for printing and look-ups.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FactName {
    /// The predicate.
    pub predicate: Name,
    /// The object arguments.
    pub args: Vec<Name>,
}

impl fmt::Display for FactName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}", self.predicate)?;
        for a in &self.args {
            write!(f, " {a}")?;
        }
        write!(f, ")")
    }
}

/// A conjunction of fact literals.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct Condition {
    /// Facts that must be true.
    pub pos: Vec<FactId>,
    /// Facts that must be false.
    pub neg: Vec<FactId>,
}

impl Condition {
    /// Whether the condition holds in a state given as a fact predicate.
    pub fn holds(&self, is_true: impl Fn(FactId) -> bool) -> bool {
        self.pos.iter().all(|&f| is_true(f)) && self.neg.iter().all(|&f| !is_true(f))
    }

    /// Whether the condition is the empty conjunction.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty() && self.neg.is_empty()
    }
}

/// A conditional effect `(when condition (and add... (not del)...))`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Hash)]
pub struct CondEffect {
    /// When this holds in the state before the operator ...
    pub condition: Condition,
    /// ... these facts become true ...
    pub add: Vec<FactId>,
    /// ... and these false (adds win over deletes, as in PDDL).
    pub del: Vec<FactId>,
}

/// A ground operator.
#[derive(Debug, Clone, PartialEq)]
pub struct Operator {
    /// The plan step it prints as (schema name and object arguments).
    pub step: PlanStep,
    /// The precondition (one disjunct of the schema's precondition).
    pub pre: Condition,
    /// Unconditional adds.
    pub add: Vec<FactId>,
    /// Unconditional deletes.
    pub del: Vec<FactId>,
    /// Conditional effects.
    pub cond: Vec<CondEffect>,
    /// The cost (1 in unit-cost tasks).
    pub cost: f64,
    /// Whether this operator was made up by the grounder (a disjunctive
    /// goal's achiever): it never prints as a plan step.
    pub artificial: bool,
}

/// A ground axiom (derived-predicate rule): `head` is true in a state when
/// `body` holds there. Axioms cost nothing and never print as plan steps.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Axiom {
    /// The derived fact.
    pub head: FactId,
    /// The body; its negative literals are basic facts or derived facts of
    /// a lower layer.
    pub body: Condition,
    /// The evaluation layer (the stratum of the head's predicate): positive
    /// body facts that are derived have this layer or a lower one.
    pub layer: u32,
}

/// Bit access to a state, packed or as booleans.
trait Bits {
    fn get(&self, f: FactId) -> bool;
    fn put(&mut self, f: FactId, v: bool);
}

impl Bits for [u64] {
    #[inline]
    fn get(&self, f: FactId) -> bool {
        crate::state::test(self, f)
    }
    #[inline]
    fn put(&mut self, f: FactId, v: bool) {
        if v {
            crate::state::set(self, f)
        } else {
            crate::state::clear(self, f)
        }
    }
}

impl Bits for [bool] {
    #[inline]
    fn get(&self, f: FactId) -> bool {
        self[f.index()]
    }
    #[inline]
    fn put(&mut self, f: FactId, v: bool) {
        self[f.index()] = v;
    }
}

/// The axioms of a task with their evaluation order, as in Fast Downward's
/// axiom evaluator: derived facts are recomputed from the basic facts of a
/// state, layer by layer; within a layer a counter per rule counts its
/// positive same-layer body facts not yet derived, and `not` is negation as
/// failure on facts of lower layers, which are final by then.
#[derive(Debug, Clone, Default)]
pub struct Axioms {
    /// The rules, sorted by layer.
    rules: Vec<Axiom>,
    /// Rules of layer `k`: `layer_start[k]..layer_start[k + 1]`.
    layer_start: Vec<usize>,
    /// Derived facts (heads), sorted.
    derived: Vec<FactId>,
    /// Per rule, the body literals fixed before its layer starts.
    fixed: Vec<Condition>,
    /// Per rule, its positive same-layer body facts.
    pending: Vec<u32>,
    /// Per fact, the rules with it as a positive same-layer body fact.
    trigger: Vec<Vec<u32>>,
}

impl Axioms {
    /// Indexes `rules` for a task of `num_facts` facts.
    pub fn new(num_facts: usize, mut rules: Vec<Axiom>) -> Self {
        rules.sort_by_key(|r| r.layer);
        for r in &mut rules {
            r.body.pos.sort_unstable();
            r.body.pos.dedup();
            r.body.neg.sort_unstable();
            r.body.neg.dedup();
        }
        let mut layer_of = vec![u32::MAX; num_facts];
        for r in &rules {
            layer_of[r.head.index()] = r.layer;
        }
        let mut derived: Vec<FactId> = rules.iter().map(|r| r.head).collect();
        derived.sort_unstable();
        derived.dedup();
        let top = rules.last().map_or(0, |r| r.layer as usize + 1);
        let layer_start: Vec<usize> = (0..=top)
            .map(|k| rules.partition_point(|r| (r.layer as usize) < k))
            .collect();
        let mut fixed = Vec::with_capacity(rules.len());
        let mut pending = Vec::with_capacity(rules.len());
        let mut trigger = vec![Vec::new(); num_facts];
        for (i, r) in rules.iter().enumerate() {
            let mut c = Condition {
                pos: Vec::new(),
                neg: r.body.neg.clone(),
            };
            let mut n = 0;
            for &f in &r.body.pos {
                if layer_of[f.index()] == r.layer {
                    trigger[f.index()].push(i as u32);
                    n += 1;
                } else {
                    c.pos.push(f);
                }
            }
            fixed.push(c);
            pending.push(n);
        }
        Axioms {
            rules,
            layer_start,
            derived,
            fixed,
            pending,
            trigger,
        }
    }

    /// The rules, sorted by layer.
    pub fn rules(&self) -> &[Axiom] {
        &self.rules
    }

    /// Whether the task has no axioms.
    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// The derived facts (heads of rules), sorted.
    pub fn derived(&self) -> &[FactId] {
        &self.derived
    }

    /// Recomputes the derived facts of a packed state from its basic facts.
    #[inline]
    pub fn evaluate(&self, state: &mut [u64]) {
        if !self.rules.is_empty() {
            self.run(state);
        }
    }

    /// Recomputes the derived facts of a state given as booleans.
    pub fn evaluate_bools(&self, state: &mut [bool]) {
        if !self.rules.is_empty() {
            self.run(state);
        }
    }

    fn run<B: Bits + ?Sized>(&self, s: &mut B) {
        // The counters and the queue reuse one buffer per thread: an
        // evaluation per generated state should not allocate.
        thread_local! {
            static SCRATCH: std::cell::RefCell<(Vec<u32>, Vec<FactId>)> =
                const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
        }
        SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
            Ok(mut b) => {
                let (count, queue) = &mut *b;
                self.run_with(s, count, queue);
            }
            Err(_) => self.run_with(s, &mut Vec::new(), &mut Vec::new()),
        });
    }

    fn run_with<B: Bits + ?Sized>(&self, s: &mut B, count: &mut Vec<u32>, queue: &mut Vec<FactId>) {
        for &d in &self.derived {
            s.put(d, false);
        }
        count.clear();
        count.extend_from_slice(&self.pending);
        queue.clear();
        for k in 0..self.layer_start.len().saturating_sub(1) {
            let range = self.layer_start[k]..self.layer_start[k + 1];
            for ((c, n), r) in self.fixed[range.clone()]
                .iter()
                .zip(&mut count[range.clone()])
                .zip(&self.rules[range])
            {
                if c.pos.iter().all(|&f| s.get(f)) && c.neg.iter().all(|&f| !s.get(f)) {
                    if *n == 0 {
                        queue.push(r.head);
                    }
                } else {
                    *n = u32::MAX;
                }
            }
            while let Some(f) = queue.pop() {
                if s.get(f) {
                    continue;
                }
                s.put(f, true);
                for &r in &self.trigger[f.index()] {
                    let r = r as usize;
                    if count[r] != u32::MAX {
                        count[r] -= 1;
                        if count[r] == 0 {
                            queue.push(self.rules[r].head);
                        }
                    }
                }
            }
        }
    }
}

/// A ground planning task.
#[derive(Debug, Clone)]
pub struct Task {
    /// Fact names, indexed by [`FactId`].
    pub facts: Vec<FactName>,
    /// Operators, indexed by [`OpId`].
    pub ops: Vec<Operator>,
    /// Facts true in the initial state (all others are false).
    pub init: Vec<FactId>,
    /// The goal (a conjunction of literals).
    pub goal: Condition,
    /// Whether every operator costs 1 (no `:metric`, or all costs 1).
    pub unit_cost: bool,
    /// The axioms (derived predicates); empty for most tasks. `init` holds
    /// basic facts only: [`crate::state::initial_state`] derives the rest.
    pub axioms: Axioms,
}

impl Task {
    /// The number of facts.
    pub fn num_facts(&self) -> usize {
        self.facts.len()
    }

    /// The number of operators.
    pub fn num_ops(&self) -> usize {
        self.ops.len()
    }

    /// The operator with id `op`.
    pub fn op(&self, op: OpId) -> &Operator {
        &self.ops[op.index()]
    }

    /// Finds a fact by predicate and argument names (case-insensitive).
    pub fn find_fact(&self, name: &FactName) -> Option<FactId> {
        self.facts
            .iter()
            .position(|f| f == name)
            .map(|i| FactId(i as u32))
    }

    /// The plan the given operator sequence prints as (artificial operators
    /// left out).
    pub fn plan_of(&self, ops: &[OpId]) -> Plan {
        Plan {
            steps: ops
                .iter()
                .map(|&o| self.op(o))
                .filter(|o| !o.artificial)
                .map(|o| o.step.clone())
                .collect(),
        }
    }

    /// The total cost of an operator sequence.
    pub fn cost_of(&self, ops: &[OpId]) -> f64 {
        ops.iter().map(|&o| self.op(o).cost).sum()
    }

    /// Whether the task has derived predicates (axioms).
    pub fn has_axioms(&self) -> bool {
        !self.axioms.is_empty()
    }

    /// The initial state as booleans, derived facts included.
    pub fn initial_bools(&self) -> Vec<bool> {
        let mut state = vec![false; self.num_facts()];
        for &f in &self.init {
            state[f.index()] = true;
        }
        self.axioms.evaluate_bools(&mut state);
        state
    }

    /// Applies `op` to a state given as a boolean vector (for simulation and
    /// tests; the search uses packed states); derived facts are recomputed.
    pub fn apply_to_bools(&self, op: OpId, state: &mut [bool]) {
        let o = self.op(op);
        let before: Vec<bool> = state.to_vec();
        let fire: Vec<&CondEffect> = o
            .cond
            .iter()
            .filter(|c| c.condition.holds(|f| before[f.index()]))
            .collect();
        for &d in &o.del {
            state[d.index()] = false;
        }
        for c in &fire {
            for &d in &c.del {
                state[d.index()] = false;
            }
        }
        for &a in &o.add {
            state[a.index()] = true;
        }
        for c in &fire {
            for &a in &c.add {
                state[a.index()] = true;
            }
        }
        self.axioms.evaluate_bools(state);
    }

    /// Simulates an operator sequence from the initial state; `Err(i)` names
    /// the first step whose precondition fails, `Err(len)` a missed goal.
    pub fn simulate(&self, ops: &[OpId]) -> Result<(), usize> {
        let mut state = self.initial_bools();
        for (i, &o) in ops.iter().enumerate() {
            if !self.op(o).pre.holds(|f| state[f.index()]) {
                return Err(i);
            }
            self.apply_to_bools(o, &mut state);
        }
        if self.goal.holds(|f| state[f.index()]) {
            Ok(())
        } else {
            Err(ops.len())
        }
    }
}
