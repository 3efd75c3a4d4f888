//! Re-planning sessions for execution: the ground task is kept between
//! calls; a new current state, changed facts and removed or added actions
//! are applied to it without re-parsing (and without re-grounding unless a
//! fact or action outside the ground task is named).
//!
//! A re-plan tries three things, cheapest first ([`ReplanKind`]):
//!
//! 1. **Reuse.** The rest of the last plan (from the step the executed
//!    steps reached, then every other start, latest first) is simulated on
//!    the kept task from the current state; one that applies and reaches
//!    the goal is returned, with redundant steps eliminated. Optimal
//!    configurations reuse a rest only from the state the plan predicted
//!    there (a suffix of an optimal plan is optimal from its own state).
//! 2. **Repair** (satisficing configurations, plans without conditional
//!    effects or axioms). Regressing the goal through the last plan gives,
//!    for every start `k`, the literals `R_k` from which its rest `k..`
//!    reaches the goal. The starts are ranked by a delete-relaxed (h_add)
//!    estimate of reaching `R_k` from the current state plus the rest's
//!    cost; for the best few, the configuration's first search looks for a
//!    path to `R_k` on the kept task cut to the current state (reachable
//!    and relevant operators), on a small evaluation budget. The path, then
//!    the rest, is polished (plan-neighbourhood shortcuts, action
//!    elimination) and returned.
//! 3. **Search**: the configuration's whole search through the
//!    focus-levels driver, as [`crate::plan()`] runs it.
//!
//! Every plan a session returns has been simulated on the kept ground task
//! from the current state: each step applies and the goal holds at the end.

use std::time::{Duration, Instant};

use momagraph_pddl::{Atom, Domain, InitElem, Name, Problem, Term};
use rustc_hash::FxHashSet;

use crate::compose::Search;
use crate::drive::drive;
use crate::error::PlannerError;
use crate::focus::focus_levels;
use crate::ground::{GroundStats, ground};
use crate::outcome::{Outcome, PreparedTask, Stats};
use crate::plan::PlanStep;
use crate::postprocess::{eliminate_actions, shortcut};
use crate::registry::SearchConfig;
use crate::relevance::{prune_subset, reachable_ops};
use crate::search::{Budget, Limits, SearchResult};
use crate::task::{Condition, FactId, FactName, OpId, Task};

/// How many starts of the last plan a repair tries searching to.
const REPAIR_CANDIDATES: usize = 3;
/// The heuristic evaluations of one repair search.
const REPAIR_EVALUATIONS: u64 = 20_000;
/// The depth of the plan-neighbourhood shortcuts that polish a repair.
const REPAIR_SHORTCUT_DEPTH: usize = 2;

/// How the last [`Session::replan`] found its plan (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ReplanKind {
    /// No re-plan yet.
    #[default]
    None,
    /// The rest of the last plan still reaches the goal from the current state.
    Reused,
    /// A search reached a state from which a later part of the last plan works.
    Repaired,
    /// The configuration's whole search ran (it may have found no plan).
    Searched,
}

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
    /// The last plan returned, as operators of the kept task (empty when
    /// there is none or its steps could not be looked up).
    last_plan: Vec<OpId>,
    /// How many steps of `last_plan` [`Session::execute`] has advanced
    /// through in order (where its rest starts if all went as predicted).
    executed: usize,
    /// Latency of the last [`Session::replan`] (focusing, pruning, search
    /// and post-optimization).
    pub last_latency: Duration,
    /// How the last [`Session::replan`] found its plan.
    pub last_kind: ReplanKind,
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
            last_plan: Vec::new(),
            executed: 0,
            last_latency: Duration::ZERO,
            last_kind: ReplanKind::None,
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
        self.executed = usize::MAX;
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
        let mut executed = self.executed;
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
            // Still on the last plan's track?
            executed = match self.last_plan.get(executed) {
                Some(&o) if executed != usize::MAX && self.task.op(o).step == *step => executed + 1,
                _ => usize::MAX,
            };
        }
        self.state = state;
        self.executed = executed;
        Ok(())
    }

    /// Sets one fact's truth value in the current state.
    pub fn set_fact(&mut self, fact: &FactName, value: bool) -> Result<(), PlannerError> {
        self.executed = usize::MAX;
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
        // A plan that was optimal may not be with the action back.
        self.executed = usize::MAX;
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
        // The operators are numbered anew: look the last plan up again.
        let last: Vec<PlanStep> = self
            .last_plan
            .iter()
            .map(|&o| self.task.op(o).step.clone())
            .collect();
        self.problem = p;
        self.task = g.task;
        self.state = state;
        self.universal_conditions = g.universal_conditions;
        self.op_objects = op_objects(&self.domain, &self.problem, &self.task);
        self.last_plan = ops_of_steps(&self.task, &last).unwrap_or_default();
        if self.last_plan.is_empty() {
            self.executed = usize::MAX;
        }
        Ok(())
    }

    /// Plans from the current state; the latency is kept in `last_latency`
    /// and how the plan was found in `last_kind`.
    ///
    /// First the rest of the last plan is reused when it still reaches the
    /// goal, else (satisficing configurations) repaired from a later part
    /// of it (see the module docs). Otherwise through the focus-levels
    /// driver that [`crate::plan()`] uses:
    /// configurations with focusing first search the actions over the
    /// objects related to the goal in the current state (cut out of the
    /// kept ground task, not re-grounded; the statistics' grounding counts
    /// stay 0 and its time is the cutting's), widening until solved; only
    /// the whole task proves unsolvability. Satisficing plans are
    /// post-optimized as the configuration's search says.
    pub fn replan(&mut self, limits: Limits) -> Outcome {
        let start = Instant::now();
        let budget = Budget::for_call(start, limits);
        let (kind, ops, outcome) = if let Some(ops) = self.reuse() {
            let o = self.solved(&ops, Stats::default());
            (ReplanKind::Reused, ops, o)
        } else if let Some((ops, o)) = self.repair(&budget) {
            (ReplanKind::Repaired, ops, o)
        } else {
            let o = self.search(&budget);
            let ops = match &o {
                Outcome::Solved { plan, .. } => {
                    ops_of_steps(&self.task, &plan.steps).unwrap_or_default()
                }
                _ => Vec::new(),
            };
            (ReplanKind::Searched, ops, o)
        };
        self.last_plan = ops;
        self.executed = 0;
        self.last_kind = kind;
        self.last_latency = start.elapsed();
        outcome
    }

    /// The current state's true facts as ids.
    fn init_ids(&self) -> Vec<FactId> {
        (0..self.task.num_facts())
            .filter(|&i| self.state[i])
            .map(|i| FactId(i as u32))
            .collect()
    }

    /// Whether an operator may be used (not artificial, not removed).
    fn usable(&self, o: OpId) -> bool {
        let op = self.task.op(o);
        !op.artificial && (self.disabled.is_empty() || !self.disabled.contains(&op.step))
    }

    /// Applies an operator to a boolean state (in place when it has no
    /// conditional effects and the task no axioms).
    fn apply(&self, o: OpId, state: &mut [bool]) {
        let op = self.task.op(o);
        if op.cond.is_empty() && !self.task.has_axioms() {
            for &d in &op.del {
                state[d.index()] = false;
            }
            for &a in &op.add {
                state[a.index()] = true;
            }
        } else {
            self.task.apply_to_bools(o, state);
        }
    }

    /// Simulates `ops` from the current state: whether each applies and the
    /// goal holds at the end.
    fn reaches_goal(&self, ops: &[OpId]) -> bool {
        let mut state = self.state.clone();
        for &o in ops {
            if !self.usable(o) || !self.task.op(o).pre.holds(|f| state[f.index()]) {
                return false;
            }
            self.apply(o, &mut state);
        }
        self.task.goal.holds(|f| state[f.index()])
    }

    /// Plan reuse: the first rest of the last plan (the one after the
    /// executed steps, then from the latest start back) that applies from
    /// the current state and reaches the goal, redundant steps removed.
    fn reuse(&mut self) -> Option<Vec<OpId>> {
        if self.last_plan.is_empty() && !self.task.goal.holds(|f| self.state[f.index()]) {
            return None;
        }
        let n = self.last_plan.len();
        let first = (self.executed <= n).then_some(self.executed);
        let starts = first
            .into_iter()
            .chain((0..=n).rev().filter(|&k| Some(k) != first));
        let optimal = self.config.admissible;
        let mut found = None;
        for k in starts {
            // An optimal plan's rest is optimal only from its own state:
            // the one it reaches after the steps executed in order.
            if optimal && k != self.executed {
                continue;
            }
            if self.reaches_goal(&self.last_plan[k..]) {
                found = Some(k);
                break;
            }
        }
        let k = found?;
        let mut ops = self.last_plan[k..].to_vec();
        // On track (the executed steps were the plan's, nothing else
        // changed), the rest is as polished as the plan was.
        if !optimal && k != self.executed {
            ops = self.eliminate(&ops);
        }
        debug_assert!(self.reaches_goal(&ops));
        Some(ops)
    }

    /// Greedy action elimination (as [`eliminate_actions`]) on the kept
    /// task from the current state: each step is tried out together with
    /// every later step that then no longer applies; if the rest still
    /// reaches the goal at no higher cost, the removal is kept.
    fn eliminate(&self, plan: &[OpId]) -> Vec<OpId> {
        let mut cur = plan.to_vec();
        let mut i = 0;
        while i < cur.len() {
            match self.without(&cur, i) {
                Some(shorter) if self.task.cost_of(&shorter) <= self.task.cost_of(&cur) => {
                    cur = shorter;
                }
                _ => i += 1,
            }
        }
        cur
    }

    /// `plan` without step `skip` and the later steps that no longer apply,
    /// when it still reaches the goal from the current state.
    fn without(&self, plan: &[OpId], skip: usize) -> Option<Vec<OpId>> {
        let mut state = self.state.clone();
        let mut kept = Vec::with_capacity(plan.len());
        for (i, &o) in plan.iter().enumerate() {
            if i == skip {
                continue;
            }
            if self.task.op(o).pre.holds(|f| state[f.index()]) {
                self.apply(o, &mut state);
                kept.push(o);
            } else if i < skip {
                return None;
            }
        }
        self.task.goal.holds(|f| state[f.index()]).then_some(kept)
    }

    /// The outcome for a plan of kept-task operators.
    fn solved(&self, ops: &[OpId], stats: Stats) -> Outcome {
        Outcome::Solved {
            plan: self.task.plan_of(ops),
            cost: self.task.cost_of(ops),
            stats,
        }
    }

    /// Plan repair (see the module docs); `None` when the configuration is
    /// optimal, the last plan cannot be regressed, or no candidate start
    /// is reached on the repair's budget.
    fn repair(&mut self, budget: &Budget) -> Option<(Vec<OpId>, Outcome)> {
        if self.config.admissible || self.last_plan.is_empty() || self.task.has_axioms() {
            return None;
        }
        let t0 = Instant::now();
        let regressed = regress(&self.task, &self.last_plan);
        if regressed.is_empty() {
            return None;
        }
        // The kept task cut to the current state: operators reachable from
        // it (and not removed), then relevance pruning.
        let init = self.init_ids();
        // On the first focus level where the configuration focuses (the
        // objects related to the goal in the current state), as the search
        // would start.
        let level = (self.config.focus && !self.universal_conditions)
            .then(|| {
                focus_levels(&self.domain, &self.current_problem())
                    .into_iter()
                    .next()
            })
            .flatten();
        let keep = reachable_ops(&self.task, &self.allowed_ops(level.as_deref()), &init);
        let (mut cut, old_of, relevance) = prune_subset(&self.task, Some(&keep), &init);
        // The cut task's steps as kept-task operators.
        let in_kept: rustc_hash::FxHashMap<&PlanStep, OpId> = self
            .task
            .ops
            .iter()
            .enumerate()
            .filter(|(i, o)| keep[*i] && !o.artificial)
            .map(|(i, o)| (&o.step, OpId(i as u32)))
            .collect();
        let mut new_id = vec![u32::MAX; self.task.num_facts()];
        for (n, f) in old_of.iter().enumerate() {
            new_id[f.index()] = n as u32;
        }
        let h = relaxed_costs(&cut);
        let mut now = vec![false; cut.num_facts()];
        for &f in &cut.init {
            now[f.index()] = true;
        }
        // Rank the starts by estimated cost: reaching R_k, then the rest.
        let n = self.last_plan.len();
        let mut ranked: Vec<(f64, f64, usize, Condition)> = Vec::new();
        for (k, r) in regressed {
            let Some(goal) = map_condition(&r, &new_id) else {
                continue;
            };
            let Some(to_reach) = condition_cost(&goal, &h, &now) else {
                continue;
            };
            let rest = self.task.cost_of(&self.last_plan[k..n]);
            ranked.push((to_reach + rest, to_reach, k, goal));
        }
        ranked.sort_by(|a, b| {
            a.0.total_cmp(&b.0)
                .then(a.1.total_cmp(&b.1))
                .then(b.2.cmp(&a.2))
        });
        let first: &Search = match self.config.search {
            Search::PostOptimized { first, .. } => first,
            other => other,
        };
        let steps: rustc_hash::FxHashMap<&PlanStep, OpId> = cut
            .ops
            .iter()
            .enumerate()
            .filter(|(_, o)| !o.artificial)
            .map(|(i, o)| (&o.step, OpId(i as u32)))
            .collect();
        let rests: Vec<Option<Vec<OpId>>> = ranked
            .iter()
            .take(REPAIR_CANDIDATES)
            .map(|(_, _, k, _)| {
                self.last_plan[*k..]
                    .iter()
                    .map(|&o| steps.get(&self.task.op(o).step).copied())
                    .collect()
            })
            .collect();
        drop(steps);
        let real_goal = cut.goal.clone();
        let mut stats = Stats {
            relevance,
            ..Stats::default()
        };
        stats.ground_time_s = t0.elapsed().as_secs_f64();
        for ((_, _, _, goal), rest) in ranked.into_iter().take(REPAIR_CANDIDATES).zip(rests) {
            let Some(rest) = rest else { continue };
            if budget.expired() {
                return None;
            }
            cut.goal = goal;
            let t1 = Instant::now();
            let (result, s) = first.run(&mut cut, &budget.with_evaluations(REPAIR_EVALUATIONS));
            cut.goal = real_goal.clone();
            stats.search.add_counts(&s);
            let SearchResult::Solved(mut ops) = result else {
                stats.search_time_s += t1.elapsed().as_secs_f64();
                continue;
            };
            ops.extend(rest);
            let deadline = budget.post_deadline;
            let ops = shortcut(&cut, &ops, REPAIR_SHORTCUT_DEPTH, deadline);
            let ops = eliminate_actions(&cut, &ops, deadline);
            stats.search_time_s += t1.elapsed().as_secs_f64();
            if cut.simulate(&ops).is_err() {
                continue;
            }
            let plan = cut.plan_of(&ops);
            let Some(kept) = plan
                .steps
                .iter()
                .map(|st| in_kept.get(st).copied())
                .collect::<Option<Vec<OpId>>>()
            else {
                continue;
            };
            if self.reaches_goal(&kept) {
                let o = self.solved(&kept, stats);
                return Some((kept, o));
            }
        }
        None
    }

    /// The kept task's operators that are not removed and whose objects
    /// are all in `objects` (every object when `None`): a focus level.
    fn allowed_ops(&self, objects: Option<&[bool]>) -> Vec<bool> {
        self.task
            .ops
            .iter()
            .zip(&self.op_objects)
            .map(|(o, objs)| {
                objects.is_none_or(|a| objs.iter().all(|&x| a[x as usize]))
                    && (self.disabled.is_empty() || !self.disabled.contains(&o.step))
            })
            .collect()
    }

    /// The configuration's whole search from the current state.
    fn search(&self, budget: &Budget) -> Outcome {
        let init = self.init_ids();
        let now = (self.config.focus && !self.universal_conditions).then(|| self.current_problem());
        let focus = now.as_ref().map(|p| (&self.domain, p));
        let outcome = drive(self.config, focus, budget, |allowed| {
            let keep = reachable_ops(&self.task, &self.allowed_ops(allowed), &init);
            let (task, _, relevance) = prune_subset(&self.task, Some(&keep), &init);
            Ok::<_, std::convert::Infallible>(Some(PreparedTask {
                task,
                ground: GroundStats::default(),
                relevance,
                universal_conditions: self.universal_conditions,
            }))
        });
        match outcome {
            Ok(outcome) => outcome,
            Err(never) => match never {},
        }
    }
}

/// The operators of the task that print as `steps` (not artificial).
fn ops_of_steps(task: &Task, steps: &[PlanStep]) -> Option<Vec<OpId>> {
    let index: rustc_hash::FxHashMap<&PlanStep, OpId> = task
        .ops
        .iter()
        .enumerate()
        .filter(|(_, o)| !o.artificial)
        .map(|(i, o)| (&o.step, OpId(i as u32)))
        .collect();
    steps.iter().map(|s| index.get(s).copied()).collect()
}

/// The goal regressed through the plan's rests: `(k, R_k)` for each start
/// `k` (from the end back) such that the rest `plan[k..]` applies from
/// every state where the literals `R_k` hold and reaches the goal. Stops
/// at the first operator with conditional effects (whose regression is
/// not a conjunction) or at an inconsistency (the rest cannot work).
fn regress(task: &Task, plan: &[OpId]) -> Vec<(usize, Condition)> {
    let mut pos: FxHashSet<FactId> = task.goal.pos.iter().copied().collect();
    let mut neg: FxHashSet<FactId> = task.goal.neg.iter().copied().collect();
    let as_condition = |pos: &FxHashSet<FactId>, neg: &FxHashSet<FactId>| {
        let mut c = Condition {
            pos: pos.iter().copied().collect(),
            neg: neg.iter().copied().collect(),
        };
        c.pos.sort();
        c.neg.sort();
        c
    };
    let mut out = vec![(plan.len(), as_condition(&pos, &neg))];
    for (k, &o) in plan.iter().enumerate().rev() {
        let op = task.op(o);
        if !op.cond.is_empty() {
            break;
        }
        // Deletes come first, adds win: a needed fact the step deletes
        // without adding it back, or a needed-false fact it adds, cannot hold after it.
        if pos
            .iter()
            .any(|f| op.del.contains(f) && !op.add.contains(f))
            || neg.iter().any(|f| op.add.contains(f))
        {
            break;
        }
        pos.retain(|f| !op.add.contains(f));
        neg.retain(|f| !op.del.contains(f));
        pos.extend(op.pre.pos.iter().copied());
        neg.extend(op.pre.neg.iter().copied());
        if pos.iter().any(|f| neg.contains(f)) {
            break;
        }
        out.push((k, as_condition(&pos, &neg)));
    }
    out
}

/// A kept-task condition in a cut task's fact ids; `None` when a literal
/// the cut task lacks must be true (it cannot be reached). A negative
/// literal on a fact the cut task lacks holds (no operator there adds it)
/// only if it is false now, which the caller's estimate cannot see: such
/// conditions are dropped too, to stay exact.
fn map_condition(c: &Condition, new_id: &[u32]) -> Option<Condition> {
    let map = |v: &[FactId]| -> Option<Vec<FactId>> {
        v.iter()
            .map(|f| (new_id[f.index()] != u32::MAX).then(|| FactId(new_id[f.index()])))
            .collect()
    };
    Some(Condition {
        pos: map(&c.pos)?,
        neg: map(&c.neg)?,
    })
}

/// Delete-relaxed h_add cost of every fact from the task's initial state
/// (`f64::INFINITY`: unreachable), conditional effects and negative
/// preconditions ignored (an estimate for ranking, not a bound).
fn relaxed_costs(task: &Task) -> Vec<f64> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let nf = task.num_facts();
    let mut cost = vec![f64::INFINITY; nf];
    let mut pre_of: Vec<Vec<u32>> = vec![Vec::new(); nf];
    let mut unmet: Vec<u32> = Vec::with_capacity(task.num_ops());
    let mut sum: Vec<f64> = vec![0.0; task.num_ops()];
    for (i, o) in task.ops.iter().enumerate() {
        for &p in &o.pre.pos {
            pre_of[p.index()].push(i as u32);
        }
        unmet.push(o.pre.pos.len() as u32);
    }
    // Non-negative f64s order as their bits.
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let fire =
        |o: usize, at: f64, cost: &mut Vec<f64>, heap: &mut BinaryHeap<Reverse<(u64, u32)>>| {
            let c = at + task.ops[o].cost.max(0.0);
            for &a in &task.ops[o].add {
                if c < cost[a.index()] {
                    cost[a.index()] = c;
                    heap.push(Reverse((c.to_bits(), a.0)));
                }
            }
        };
    for &f in &task.init {
        cost[f.index()] = 0.0;
        heap.push(Reverse((0, f.0)));
    }
    for (o, &u) in unmet.iter().enumerate() {
        if u == 0 {
            fire(o, 0.0, &mut cost, &mut heap);
        }
    }
    let mut done = vec![false; nf];
    while let Some(Reverse((bits, f))) = heap.pop() {
        let f = f as usize;
        if done[f] || f64::from_bits(bits) > cost[f] {
            continue;
        }
        done[f] = true;
        for &o in &pre_of[f] {
            let o = o as usize;
            sum[o] += cost[f];
            unmet[o] -= 1;
            if unmet[o] == 0 {
                fire(o, sum[o], &mut cost, &mut heap);
            }
        }
    }
    cost
}

/// The h_add estimate of reaching `c` from the cut task's initial state
/// (`None`: a needed fact is unreachable); a literal that must become
/// false counts 1.
fn condition_cost(c: &Condition, h: &[f64], now: &[bool]) -> Option<f64> {
    let mut total = 0.0;
    for &f in &c.pos {
        let v = h[f.index()];
        if !v.is_finite() {
            return None;
        }
        total += v;
    }
    total += c.neg.iter().filter(|f| now[f.index()]).count() as f64;
    Some(total)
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
