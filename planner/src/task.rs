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

    /// Applies `op` to a state given as a boolean vector (for simulation and
    /// tests; the search uses packed states).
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
    }

    /// Simulates an operator sequence from the initial state; `Err(i)` names
    /// the first step whose precondition fails, `Err(len)` a missed goal.
    pub fn simulate(&self, ops: &[OpId]) -> Result<(), usize> {
        let mut state = vec![false; self.num_facts()];
        for &f in &self.init {
            state[f.index()] = true;
        }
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
