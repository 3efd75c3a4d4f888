//! Re-planning sessions for execution: the ground task is kept between
//! calls; a new current state, changed facts and removed or added actions
//! are applied to it without re-parsing (and without re-grounding unless a
//! fact or action outside the ground task is named).

use std::time::{Duration, Instant};

use momagraph_pddl::{Atom, Domain, InitElem, Name, Problem, Term};
use rustc_hash::FxHashSet;

use crate::drive::drive;
use crate::error::PlannerError;
use crate::ground::{GroundStats, ground};
use crate::outcome::{Outcome, PreparedTask};
use crate::plan::PlanStep;
use crate::registry::SearchConfig;
use crate::relevance::{prune_subset, reachable_ops};
use crate::search::{Budget, Limits};
use crate::task::{FactId, FactName, OpId, Task};

/// A re-planning session on one task.
#[derive(Debug, Clone)]
pub struct Session {
    domain: Domain,
    problem: Problem,
    task: Task,
    state: Vec<bool>,
    disabled: FxHashSet<PlanStep>,
    config: &'static SearchConfig,
    /// Whether some condition is universally quantified (focusing is then
    /// unsound and skipped, as in [`crate::plan()`]).
    universal_conditions: bool,
    /// Each operator's objects, as indices into the domain's constants
    /// followed by the problem's objects (the order focusing numbers them).
    op_objects: Vec<Vec<u32>>,
    /// Latency of the last [`Session::replan`] (focusing, pruning, search
    /// and post-optimization).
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
        let state = g.task.initial_bools();
        let op_objects = op_objects(domain, problem, &g.task);
        Ok(Session {
            domain: domain.clone(),
            problem: problem.clone(),
            task: g.task,
            state,
            disabled: FxHashSet::default(),
            config,
            universal_conditions: g.universal_conditions,
            op_objects,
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

    /// Advances the current state by executed plan steps, in order (the
    /// robot did them). A step that is not an action of the task, or whose
    /// precondition does not hold when it comes, is an error and leaves the
    /// state as it was.
    pub fn execute(&mut self, steps: &[PlanStep]) -> Result<(), PlannerError> {
        let mut state = self.state.clone();
        for (index, step) in steps.iter().enumerate() {
            let Some(i) = self
                .task
                .ops
                .iter()
                .position(|o| o.step == *step && !o.artificial)
            else {
                return Err(PlannerError::UnknownAction(step.to_string()));
            };
            let op = OpId(i as u32);
            if !self.task.op(op).pre.holds(|f| state[f.index()]) {
                return Err(PlannerError::NotApplicable {
                    index,
                    step: step.to_string(),
                });
            }
            self.task.apply_to_bools(op, &mut state);
        }
        self.state = state;
        Ok(())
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

    /// The PDDL problem with the current state as its initial state (static
    /// and numeric initial facts kept): what planning from scratch now
    /// would start from.
    pub fn current_problem(&self) -> Problem {
        self.problem_with(&self.current_state())
    }

    fn problem_with(&self, facts: &[FactName]) -> Problem {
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
        // Derived facts (and the grounder's helper facts for them) are
        // computed from the others, never given.
        for f in facts.iter().filter(|f| {
            !self.domain.is_derived(&f.predicate) && !f.predicate.as_str().starts_with("__derived-")
        }) {
            p.init.push(InitElem::Atom(Atom {
                predicate: f.predicate.clone(),
                args: f.args.iter().cloned().map(Term::Const).collect(),
            }));
        }
        p
    }

    fn reground(&mut self, facts: &[FactName]) -> Result<(), PlannerError> {
        let p = self.problem_with(facts);
        let g = ground(&self.domain, &p)?;
        let state = g.task.initial_bools();
        for f in facts {
            if g.task.find_fact(f).is_none() {
                return Err(PlannerError::UnknownFact(f.to_string()));
            }
        }
        self.problem = p;
        self.task = g.task;
        self.state = state;
        self.universal_conditions = g.universal_conditions;
        self.op_objects = op_objects(&self.domain, &self.problem, &self.task);
        Ok(())
    }

    /// Plans from the current state; the latency is kept in `last_latency`.
    ///
    /// Through the focus-levels driver that [`crate::plan()`] uses:
    /// configurations with focusing first search the actions over the
    /// objects related to the goal in the current state (cut out of the
    /// kept ground task, not re-grounded; the statistics' grounding counts
    /// stay 0 and its time is the cutting's), widening until solved; only
    /// the whole task proves unsolvability. Satisficing plans are
    /// post-optimized as the configuration's search says.
    pub fn replan(&mut self, limits: Limits) -> Outcome {
        let start = Instant::now();
        let budget = Budget::for_call(start, limits);
        let init: Vec<FactId> = (0..self.task.num_facts())
            .filter(|&i| self.state[i])
            .map(|i| FactId(i as u32))
            .collect();
        let now = (self.config.focus && !self.universal_conditions).then(|| self.current_problem());
        let focus = now.as_ref().map(|p| (&self.domain, p));
        let outcome = drive(self.config, focus, &budget, |allowed| {
            let keep: Vec<bool> = self
                .task
                .ops
                .iter()
                .zip(&self.op_objects)
                .map(|(o, objs)| {
                    allowed.is_none_or(|a| objs.iter().all(|&x| a[x as usize]))
                        && (self.disabled.is_empty() || !self.disabled.contains(&o.step))
                })
                .collect();
            let keep = reachable_ops(&self.task, &keep, &init);
            let (task, _, relevance) = prune_subset(&self.task, Some(&keep), &init);
            Ok::<_, std::convert::Infallible>(Some(PreparedTask {
                task,
                ground: GroundStats::default(),
                relevance,
                universal_conditions: self.universal_conditions,
            }))
        });
        self.last_latency = start.elapsed();
        match outcome {
            Ok(outcome) => outcome,
            Err(never) => match never {},
        }
    }
}

/// Each operator's objects as indices into the domain's constants followed
/// by the problem's objects (an argument that is neither is left out).
fn op_objects(domain: &Domain, problem: &Problem, task: &Task) -> Vec<Vec<u32>> {
    let index: rustc_hash::FxHashMap<&Name, u32> = domain
        .constants
        .iter()
        .chain(&problem.objects)
        .enumerate()
        .map(|(i, t)| (&t.name, i as u32))
        .collect();
    task.ops
        .iter()
        .map(|o| {
            o.step
                .args
                .iter()
                .filter_map(|a| index.get(a).copied())
                .collect()
        })
        .collect()
}
