//! Re-planning sessions for execution: the ground task is kept between
//! calls; a new current state, changed facts and removed or added actions
//! are applied to it without re-parsing (and without re-grounding unless a
//! fact or action outside the ground task is named).

use std::time::{Duration, Instant};

use momagraph_compiler::pddl::{Atom, Domain, InitElem, Name, Problem, Term};
use rustc_hash::FxHashSet;

use crate::api::{Outcome, Stats, search_task};
use crate::error::PlannerError;
use crate::ground::ground;
use crate::plan::PlanStep;
use crate::registry::SearchConfig;
use crate::relevance::prune;
use crate::search::{Limits, SearchResult};
use crate::task::{FactId, FactName, Task};

/// A re-planning session on one task.
#[derive(Debug, Clone)]
pub struct Session {
    domain: Domain,
    problem: Problem,
    task: Task,
    state: Vec<bool>,
    disabled: FxHashSet<PlanStep>,
    config: &'static SearchConfig,
    /// Latency of the last [`Session::replan`] (pruning and search).
    pub last_latency: Duration,
}

impl Session {
    /// Grounds the task once (over all objects) and keeps it.
    pub fn new(
        domain: &Domain,
        problem: &Problem,
        config: &'static SearchConfig,
    ) -> Result<Session, PlannerError> {
        let g = ground(domain, problem)?;
        let mut state = vec![false; g.task.num_facts()];
        for f in &g.task.init {
            state[f.index()] = true;
        }
        Ok(Session {
            domain: domain.clone(),
            problem: problem.clone(),
            task: g.task,
            state,
            disabled: FxHashSet::default(),
            config,
            last_latency: Duration::ZERO,
        })
    }

    /// The kept ground task (before pruning; all reachable facts and actions).
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The facts true in the current state.
    pub fn current_state(&self) -> Vec<FactName> {
        self.task
            .facts
            .iter()
            .zip(&self.state)
            .filter(|(_, t)| **t)
            .map(|(f, _)| f.clone())
            .collect()
    }

    /// Replaces the current state by the given true fluent facts.
    pub fn set_state(&mut self, facts: &[FactName]) -> Result<(), PlannerError> {
        let ids: Option<Vec<FactId>> = facts.iter().map(|f| self.task.find_fact(f)).collect();
        match ids {
            Some(ids) => {
                self.state.fill(false);
                for f in ids {
                    self.state[f.index()] = true;
                }
                Ok(())
            }
            None => self.reground(facts),
        }
    }

    /// Sets one fact's truth value in the current state.
    pub fn set_fact(&mut self, fact: &FactName, value: bool) -> Result<(), PlannerError> {
        match self.task.find_fact(fact) {
            Some(f) => {
                self.state[f.index()] = value;
                Ok(())
            }
            None if !value => Ok(()),
            None => {
                let mut facts = self.current_state();
                facts.push(fact.clone());
                self.reground(&facts)
            }
        }
    }

    /// Forbids an action (e.g. an edge disappeared from the scene graph);
    /// returns how many ground operators it disables.
    pub fn remove_action(&mut self, step: &PlanStep) -> Result<usize, PlannerError> {
        let n = self.task.ops.iter().filter(|o| o.step == *step).count();
        if n == 0 {
            return Err(PlannerError::UnknownAction(step.to_string()));
        }
        self.disabled.insert(step.clone());
        Ok(n)
    }

    /// Allows an action again, or grounds it from its schema when it was not
    /// reachable before (re-grounding from the current state).
    pub fn add_action(&mut self, step: &PlanStep) -> Result<(), PlannerError> {
        self.disabled.remove(step);
        if self.task.ops.iter().any(|o| o.step == *step) {
            return Ok(());
        }
        let facts = self.current_state();
        self.reground(&facts)?;
        if self.task.ops.iter().any(|o| o.step == *step) {
            Ok(())
        } else {
            Err(PlannerError::UnknownAction(step.to_string()))
        }
    }

    fn reground(&mut self, facts: &[FactName]) -> Result<(), PlannerError> {
        let fluent: FxHashSet<Name> = self
            .task
            .facts
            .iter()
            .map(|f| f.predicate.clone())
            .collect();
        let mut p = self.problem.clone();
        // Keep static and numeric init, replace fluent atoms by the state.
        p.init.retain(|e| match e {
            InitElem::Atom(a) => !fluent.contains(&a.predicate),
            InitElem::Numeric(_) => true,
        });
        for f in facts {
            p.init.push(InitElem::Atom(Atom {
                predicate: f.predicate.clone(),
                args: f.args.iter().cloned().map(Term::Const).collect(),
            }));
        }
        let g = ground(&self.domain, &p)?;
        let mut state = vec![false; g.task.num_facts()];
        for f in &g.task.init {
            state[f.index()] = true;
        }
        for f in facts {
            if g.task.find_fact(f).is_none() {
                return Err(PlannerError::UnknownFact(f.to_string()));
            }
        }
        self.problem = p;
        self.task = g.task;
        self.state = state;
        Ok(())
    }

    /// Plans from the current state; the latency is kept in `last_latency`.
    pub fn replan(&mut self, limits: Limits) -> Outcome {
        let start = Instant::now();
        let mut t = self.task.clone();
        t.init = (0..t.num_facts())
            .filter(|&i| self.state[i])
            .map(|i| FactId(i as u32))
            .collect();
        if !self.disabled.is_empty() {
            t.ops.retain(|o| !self.disabled.contains(&o.step));
        }
        let (pruned, _, relevance) = prune(&t);
        let deadline = limits.time.map(|d| start + d);
        let (result, search) = search_task(&pruned, self.config, deadline, limits.memory_bytes);
        let stats = Stats {
            search,
            relevance,
            search_time_s: start.elapsed().as_secs_f64(),
            ..Stats::default()
        };
        self.last_latency = start.elapsed();
        match result {
            SearchResult::Solved(ops) => Outcome::Solved {
                plan: pruned.plan_of(&ops),
                cost: pruned.cost_of(&ops),
                stats,
            },
            SearchResult::Unsolvable => Outcome::Unsolvable { stats },
            SearchResult::Limit(which) => Outcome::LimitReached { which, stats },
        }
    }
}
