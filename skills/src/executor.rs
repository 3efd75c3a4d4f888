//! The executor: the closed loop of act, observe, update, re-plan.
//!
//! [`run`] plans for the belief graph through the pipeline, then for each
//! step checks the believed preconditions (the plan was validated from the
//! belief and every earlier step had its predicted effect, so what is left
//! to check is that no node the step touches is known missing), executes
//! the skill call
//! through a [`SkillAdapter`], applies the graph update U(G, a, s) to the
//! observation, and detects divergence: the skill failed, an expected
//! effect is missing, the action changed something else (a wrong knob lit
//! another burner), or the observation corrected the belief. On divergence
//! it re-plans from the current belief: through the planner's [`Session`]
//! (the ground task kept, its state set to the updated belief's facts) when
//! only facts changed, else by recompiling the updated graph (each re-plan
//! prepares the belief through one [`Preparer`]: validation checks only the
//! nodes whose states the updates since the last re-plan set, and the
//! compiler keeps the structure-only work while the graph's structure
//! stays the same); either way
//! with the robot's place and what it holds carried into the task, and the
//! plan checked by the validator against the updated belief's task. Unintended changes are undone: the goal is
//! pinned to explicit node states at the start, and each side effect adds
//! the goal of restoring the node's earlier state. Failures are counted per
//! edge (or per action and node for steps without an edge); more than
//! `max_retries` failed attempts on one, an unsolvable belief, or the action
//! budget spent end the run with a safe stop whose report says why. Every
//! step is kept in a timeline: skill call, outcome, observation, graph
//! update, divergence and re-plan. A status that leaves the robot's state
//! unknown (a remote robot's lost connection whose outcome could not be
//! learned, an unreachable robot, a cancel: [`Status::stop_reason`]) stops
//! the run safely at once, without updating the graph from it.

use std::time::{Duration, Instant};

use indexmap::IndexMap;
use momagraph_compiler::compile::CompileOptions;
use momagraph_compiler::compile::{ObjectType, Trace};
use momagraph_compiler::pddl::{Atom, InitElem, Name, Term};
use momagraph_graph::update::{
    Change, Executed, Observation, is_missing, state_fields, update_in_place,
};
use momagraph_graph::{Delta, GoalSpec, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph_pipeline::{
    PipelineError, Prepared, Preparer, Solution, Solved, explain_plan, prepare,
};
use momagraph_planner::task::FactName;
use momagraph_planner::{Limits, Outcome, Session, default_search, validate_plan};

use crate::adapter::{SkillAdapter, Status};
use crate::effects;
use crate::skill::{Primitive, SkillCall, SkillError};

/// How the executor behaves.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Failed attempts allowed per edge (or per action and node) before a
    /// safe stop; the edge gets `max_retries + 1` tries in all.
    pub max_retries: u32,
    /// The most skill calls of one run.
    pub max_actions: usize,
    /// Time limit of each planner call.
    pub plan_time: Duration,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            max_retries: 3,
            max_actions: 60,
            plan_time: Duration::from_secs(10),
        }
    }
}

/// Why a run could not start or went wrong inside.
#[derive(Debug, thiserror::Error)]
pub enum ExecError {
    /// The belief graph cannot be prepared.
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    /// A plan step does not make a skill call: a bug in the domain knowledge.
    #[error("internal: {0}")]
    Skill(#[from] SkillError),
    /// A graph has no plan where one was needed (the truth of a world, for
    /// [`crate::World::implied_actions`]).
    #[error("{source_name}: no plan ({status})")]
    NoPlan {
        /// The graph's name.
        source_name: String,
        /// How planning ended (`unsolvable`, `time-limit`).
        status: String,
    },
}

/// What the robot saw after one step, in words.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct ObservationSummary {
    /// States seen (`tv.power = on`).
    pub states: Vec<String>,
    /// Nodes not found.
    pub missing: Vec<String>,
    /// Effects seen (`knob1 adjust burner_back_left`).
    pub effects: Vec<String>,
}

/// One step of the timeline.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TimelineEntry {
    /// 1-based step number (skill calls so far).
    pub step: usize,
    /// The skill call.
    pub call: SkillCall,
    /// Success or failure with its reason.
    pub outcome: Status,
    /// Simulated or measured duration, seconds.
    pub duration_s: f64,
    /// What was observed.
    pub observation: ObservationSummary,
    /// The graph update's changes, in words.
    pub update: Vec<String>,
    /// Why the executor re-plans after this step (empty: it goes on).
    pub divergence: Vec<String>,
    /// The re-plan that followed, in words.
    pub replan: Option<String>,
    /// The steps of that re-plan (empty when there was none or the goal
    /// held), for pictures of the run; the JSON has them in `replan`.
    #[serde(skip)]
    pub replan_steps: Vec<String>,
    /// The belief graph after this step's update, for pictures of the run.
    #[serde(skip)]
    pub belief: TaskGraph,
}

/// The report of a run (compare runs by their JSON: latencies differ).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// Whether the goal was reached.
    pub success: bool,
    /// Why the run stopped safely (absent on success).
    pub reason: Option<String>,
    /// Steps executed (timeline entries).
    pub steps: usize,
    /// Plans made after the first.
    pub replans: usize,
    /// Of those, the re-plans made through the planner's session (only
    /// facts changed: the ground task was kept); the others recompiled.
    pub session_replans: usize,
    /// Skill calls made.
    pub actions: usize,
    /// Graph changes made by updates.
    pub updates: usize,
    /// Sum of skill durations, seconds.
    pub simulated_time: f64,
    /// The goal the run pursued at the end (`tv.power = on`).
    pub goal: Vec<String>,
    /// The first plan, one step a line.
    pub first_plan: Vec<String>,
    /// Every step.
    pub timeline: Vec<TimelineEntry>,
    /// The belief graph the run started from (its goal pinned to node
    /// states where the compiled goal is), for pictures of the run.
    #[serde(skip)]
    pub initial: TaskGraph,
    /// The belief graph at the end.
    #[serde(skip)]
    pub belief: TaskGraph,
    /// Wall time of each re-plan: the graph update that led to it plus
    /// preparing (validate, compile, verify) and solving the updated graph.
    #[serde(skip)]
    pub replan_latency: Vec<Duration>,
}

/// The planner's limits for one call (one place to adapt when they change).
fn limits(cfg: &RunConfig) -> Limits {
    Limits {
        time: Some(cfg.plan_time),
        memory_bytes: None,
    }
}

/// The compiled goal as explicit node states, when every atom is one.
fn goal_specs(trace: &Trace) -> Option<Vec<GoalSpec>> {
    use momagraph_compiler::compile::Predicate as P;
    let mut out: Vec<GoalSpec> = Vec::new();
    for f in &trace.goal.facts {
        let [node] = f.nodes.as_slice() else {
            return None;
        };
        let mut st = NodeState::default();
        match f.predicate {
            P::On | P::Lit => st.power = Some(OnOff::On),
            P::Off | P::Unlit => st.power = Some(OnOff::Off),
            P::Open => st.door = Some(OpenClosed::Open),
            P::Closed => st.door = Some(OpenClosed::Closed),
            P::WaterOn | P::DrainOpen => st.water = Some(OnOff::On),
            P::WaterOff | P::DrainClosed => st.water = Some(OnOff::Off),
            P::Plugged => st.plugged = Some(true),
            P::Setting => st.setting = Some(f.level.clone()?),
            _ => return None,
        }
        out.push(GoalSpec {
            node: node.clone(),
            state: st,
        });
    }
    (!out.is_empty()).then_some(out)
}

fn describe_state(node: &str, st: &NodeState) -> Vec<String> {
    state_fields(st)
        .into_iter()
        .map(|(f, v)| format!("{node}.{f} = {v}"))
        .collect()
}

/// Where the robot is and what it holds, carried across re-compilations.
#[derive(Debug, Clone, Default)]
struct Robot {
    /// The graph nodes at the robot's place.
    at: Vec<String>,
    /// The node in the hand.
    holding: Option<String>,
}

fn konst(s: &str) -> Term {
    Term::Const(Name::new(s))
}

fn is_atom(e: &InitElem, pred: &str, first: Option<&str>) -> bool {
    matches!(e, InitElem::Atom(a) if a.predicate.as_str().eq_ignore_ascii_case(pred)
        && first.is_none_or(|f| matches!(a.args.first(), Some(Term::Const(n)) if n.as_str().eq_ignore_ascii_case(f))))
}

/// Puts the robot where it stands and gives it what it holds in a freshly
/// compiled task (which starts at `start` with free hands).
fn carry_robot(p: &mut Prepared, robot: &Robot) {
    let trace = &p.compiled.trace;
    let place = trace
        .objects
        .iter()
        .find(|o| {
            o.pddl_type == ObjectType::Place && o.place_of.iter().any(|n| robot.at.contains(n))
        })
        .map(|o| o.name.clone());
    let held = robot
        .holding
        .as_deref()
        .and_then(|h| trace.pddl_of(h))
        .map(str::to_string);
    let init = &mut p.compiled.problem.init;
    if let Some(place) = place {
        if let Some(InitElem::Atom(a)) = init.iter_mut().find(|e| is_atom(e, "at", Some("robot"))) {
            a.args = vec![konst("robot"), konst(&place)];
        }
    }
    if let Some(x) = held {
        if init.iter().any(|e| is_atom(e, "hand-free", Some("robot"))) {
            init.retain(|e| {
                !is_atom(e, "hand-free", Some("robot")) && !is_atom(e, "located", Some(&x))
            });
            init.push(InitElem::Atom(Atom {
                predicate: Name::new("holding"),
                args: vec![konst("robot"), konst(&x)],
            }));
        }
    }
}

/// Solves the carried task; when the planner proves a focused task
/// unsolvable, compiles the whole graph, carries the robot over again and
/// solves that, so a safe stop for "no plan" is the whole graph's verdict.
fn solve_carried(
    prepared: &mut Prepared,
    robot: &Robot,
    cfg: &RunConfig,
) -> Result<Solution, PipelineError> {
    let solution = prepared.solve_as_compiled(default_search(), limits(cfg))?;
    if matches!(solution, Solution::Unsolvable { .. }) && prepared.unfocus()? {
        carry_robot(prepared, robot);
        return prepared.solve_as_compiled(default_search(), limits(cfg));
    }
    Ok(solution)
}

struct Loop<'a> {
    cfg: &'a RunConfig,
    belief: TaskGraph,
    pinned: bool,
    robot: Robot,
    failures: IndexMap<String, u32>,
    timeline: Vec<TimelineEntry>,
    actions: usize,
    replans: usize,
    updates: usize,
    time: f64,
    first_plan: Vec<String>,
    latency: Vec<Duration>,
    /// Wall time of the last graph update.
    last_update: Duration,
    /// Whether the last step changed the graph's structure or the goal.
    structural: bool,
    session_replans: usize,
    /// Prepares each re-plan's belief, keeping the structure-only work
    /// between re-plans.
    preparer: Preparer,
    /// What changed in the belief since the last re-plan's.
    delta: Delta,
}

enum Stop {
    Success,
    Safe(String),
}

/// Runs the closed loop on `belief` with `adapter` until the goal is reached
/// or a safe stop.
pub fn run(
    belief: TaskGraph,
    source_name: &str,
    adapter: &mut dyn SkillAdapter,
    cfg: &RunConfig,
) -> Result<Report, ExecError> {
    let first = prepare(belief.clone(), source_name)?;
    let mut belief = belief;
    let pinned = belief.goal.is_some() || {
        let specs = goal_specs(&first.compiled.trace);
        let ok = specs.is_some();
        belief.goal = specs;
        ok
    };
    let initial = belief.clone();
    let mut lp = Loop {
        cfg,
        belief,
        pinned,
        robot: Robot::default(),
        failures: IndexMap::new(),
        timeline: Vec::new(),
        actions: 0,
        replans: 0,
        updates: 0,
        time: 0.0,
        first_plan: Vec::new(),
        latency: Vec::new(),
        last_update: Duration::ZERO,
        structural: true,
        session_replans: 0,
        preparer: Preparer::new(),
        delta: Delta::Unknown,
    };
    let stop = lp.go(source_name, adapter)?;
    let goal = lp
        .belief
        .goal
        .iter()
        .flatten()
        .flat_map(|s| describe_state(&s.node, &s.state))
        .collect();
    let (success, reason) = match stop {
        Stop::Success => (true, None),
        Stop::Safe(r) => (false, Some(r)),
    };
    Ok(Report {
        success,
        reason,
        steps: lp.timeline.len(),
        replans: lp.replans,
        session_replans: lp.session_replans,
        actions: lp.actions,
        updates: lp.updates,
        simulated_time: (lp.time * 1000.0).round() / 1000.0,
        goal,
        first_plan: lp.first_plan,
        timeline: lp.timeline,
        initial,
        belief: lp.belief,
        replan_latency: lp.latency,
    })
}

/// Re-plans through the session when `now` (the updated belief, compiled)
/// is the session's task with other facts: the same domain, objects, goal
/// and static facts. Sets the session's state to `now`'s fluent facts,
/// searches, and checks the plan with the validator against `now`'s task;
/// `None` (recompile instead) when anything differs or fails.
fn session_replan(
    s: &mut Session,
    old: &Prepared,
    now: &Prepared,
    cfg: &RunConfig,
) -> Option<Solved> {
    let (oc, nc) = (&old.compiled, &now.compiled);
    if oc.domain != nc.domain
        || oc.problem.objects != nc.problem.objects
        || oc.problem.goal != nc.problem.goal
    {
        return None;
    }
    let mut facts = Vec::new();
    for e in &nc.problem.init {
        match e {
            InitElem::Atom(a) => {
                let args: Option<Vec<Name>> = a
                    .args
                    .iter()
                    .map(|t| match t {
                        Term::Const(n) => Some(n.clone()),
                        _ => None,
                    })
                    .collect();
                let f = FactName {
                    predicate: a.predicate.clone(),
                    args: args?,
                };
                if s.task().find_fact(&f).is_some() {
                    facts.push(f);
                } else if !oc.problem.init.contains(e) {
                    // A fact the kept task does not know and that was not
                    // static before: the task changed.
                    return None;
                }
            }
            InitElem::Numeric(_) => {
                if !oc.problem.init.contains(e) {
                    return None;
                }
            }
        }
    }
    s.set_state(&facts).ok()?;
    let Outcome::Solved { plan, cost, stats } = s.replan(limits(cfg)) else {
        return None;
    };
    let valid = validate_plan(&nc.domain, &nc.problem, &plan).ok()?;
    let unit_cost = nc.problem.metric.is_none();
    let cost = if unit_cost {
        plan.steps.len() as f64
    } else {
        cost
    };
    if (valid.cost - cost).abs() > 1e-6 {
        return None;
    }
    let steps = explain_plan(nc, &plan).ok()?;
    Some(Solved {
        plan,
        cost,
        unit_cost,
        stats,
        steps,
    })
}

/// Whether `have` has every field of `want` (settings compared as level keys).
pub fn state_satisfies(have: &NodeState, want: &NodeState) -> bool {
    let key = |(f, v): &(&str, String)| (f.to_string(), v.trim().to_ascii_lowercase());
    let have = state_fields(have);
    state_fields(want)
        .iter()
        .all(|w| have.iter().any(|h| key(h) == key(w)))
}

impl Loop<'_> {
    fn goal_holds(&self) -> bool {
        self.belief.goal.iter().flatten().all(|g| {
            self.belief
                .node(&g.node)
                .is_some_and(|n| state_satisfies(&n.state, &g.state))
        })
    }

    fn go(&mut self, source_name: &str, adapter: &mut dyn SkillAdapter) -> Result<Stop, ExecError> {
        let mut plans = 0usize;
        // The session over the last compiled task, for re-plans where only
        // facts changed.
        let mut session: Option<(Session, Prepared)> = None;
        loop {
            let started = Instant::now();
            // The task focus keeps what the robot holds and where it stands.
            let options = CompileOptions {
                keep: self.robot.holding.iter().cloned().collect(),
                stand: self.robot.at.clone(),
                ..CompileOptions::default()
            };
            // Only what the updates since the last re-plan changed is
            // validated again, and the compiler keeps the structure-only
            // work while the structure stays (`Preparer`).
            let delta = std::mem::replace(&mut self.delta, Delta::none());
            let prepared = self
                .preparer
                .prepare(self.belief.clone(), source_name, options, &delta);
            let mut prepared = match prepared {
                Ok(p) => p,
                Err(e) => {
                    return Ok(Stop::Safe(format!(
                        "the updated belief graph cannot be planned for: {e}"
                    )));
                }
            };
            carry_robot(&mut prepared, &self.robot);
            let through_session = match session.as_mut() {
                Some((s, old)) if plans > 0 && !self.structural => {
                    session_replan(s, old, &prepared, self.cfg)
                }
                _ => None,
            };
            let used_session = through_session.is_some();
            let solved = match through_session {
                Some(s) => s,
                None => match solve_carried(&mut prepared, &self.robot, self.cfg) {
                    Ok(Solution::Solved(s)) => s,
                    Ok(Solution::Unsolvable { .. }) => {
                        return Ok(Stop::Safe(
                            "no plan reaches the goal on the current belief graph".into(),
                        ));
                    }
                    Ok(Solution::LimitReached { .. }) => {
                        return Ok(Stop::Safe("the planner reached its time limit".into()));
                    }
                    Err(e) => return Ok(Stop::Safe(format!("planning failed: {e}"))),
                },
            };
            if !used_session {
                let c = &prepared.compiled;
                session = Session::new(&c.domain, &c.problem, default_search())
                    .ok()
                    .map(|s| (s, prepared.clone()));
            } else {
                self.session_replans += 1;
            }
            plans += 1;
            if plans > 1 {
                self.latency.push(self.last_update + started.elapsed());
            }
            let text: Vec<String> = solved.plan.steps.iter().map(ToString::to_string).collect();
            if plans == 1 {
                self.first_plan.clone_from(&text);
            } else {
                self.replans += 1;
                if let Some(last) = self.timeline.last_mut() {
                    last.replan_steps.clone_from(&text);
                    let how = if used_session {
                        " through the session"
                    } else {
                        ""
                    };
                    last.replan = Some(if text.is_empty() {
                        format!("re-planned{how}: the goal holds")
                    } else {
                        format!("re-planned{how} ({} steps): {}", text.len(), text.join(" "))
                    });
                }
            }
            if solved.steps.is_empty() {
                return Ok(Stop::Success);
            }
            let mut diverged = false;
            for m in &solved.steps {
                if self.actions >= self.cfg.max_actions {
                    return Ok(Stop::Safe(format!(
                        "the action budget ({}) is spent",
                        self.cfg.max_actions
                    )));
                }
                let call = SkillCall::from_step(m, &prepared.compiled.trace)?;
                // The believed preconditions: the plan was validated from the
                // belief's state and every step so far had its predicted
                // effect, so the PDDL preconditions hold in the belief; what
                // the graph can still say against a step is a node it
                // touches being known missing.
                if let Some(gone) = call
                    .touched()
                    .into_iter()
                    .find(|id| self.belief.node(id).is_some_and(is_missing))
                {
                    return Ok(Stop::Safe(format!(
                        "the plan step {} needs {gone}, which is missing",
                        call.text
                    )));
                }
                if let Some(stop) = self.step(&call, &prepared.compiled.trace, adapter) {
                    return Ok(stop);
                }
                if self
                    .timeline
                    .last()
                    .is_some_and(|t| !t.divergence.is_empty())
                {
                    diverged = true;
                    break;
                }
            }
            // The plan ran as predicted: done when the goal holds on the
            // belief (a goal that is not node states is trusted to the plan).
            if !diverged && (!self.pinned || self.goal_holds()) {
                return Ok(Stop::Success);
            }
        }
    }

    /// Executes one call, updates the belief; a stop if the retries are spent.
    fn step(
        &mut self,
        call: &SkillCall,
        trace: &Trace,
        adapter: &mut dyn SkillAdapter,
    ) -> Option<Stop> {
        let touched = call.touched();
        let outcome = adapter.execute(call);
        if let Some(why) = outcome.status.stop_reason() {
            return Some(self.stop_unknown(call, &outcome, why));
        }
        self.actions += 1;
        self.time += outcome.duration_s;
        let target = call
            .target
            .clone()
            .filter(|t| self.belief.node(t).is_some());
        let intended = effects::intended(&call.action, call.level.as_deref());
        let expected: IndexMap<String, NodeState> = match (&target, &intended) {
            (Some(t), Some(st)) => [(t.clone(), st.clone())].into_iter().collect(),
            _ => IndexMap::new(),
        };
        let edge_was_hypothesis = call
            .edge
            .as_ref()
            .and_then(|e| self.belief.edges.iter().find(|x| &x.relation_id == e))
            .is_some_and(|e| e.hypothesis);
        let ex = Executed {
            attempt: u32::try_from(self.actions).unwrap_or(u32::MAX),
            skill: call.skill.clone(),
            nodes: touched.clone(),
            edge: call.edge.clone(),
            expected: expected.clone(),
            succeeded: outcome.succeeded(),
        };
        let obs = &outcome.observation;
        let goal_before = self.belief.goal.clone();
        // The states before the update of the nodes a side effect may have
        // changed (to turn them back); not a copy of the whole belief.
        let before: Vec<(String, NodeState)> = obs
            .new_edges
            .iter()
            .filter_map(|e| {
                let y = &e.object2.id;
                self.belief.node(y).map(|n| (y.clone(), n.state.clone()))
            })
            .collect();
        let t0 = Instant::now();
        let rec = update_in_place(&mut self.belief, &ex, obs);
        self.last_update = t0.elapsed();
        self.delta = std::mem::take(&mut self.delta).then(rec.delta());
        self.updates += rec.changes.len();
        let mut divergence = Vec::new();
        let mut failed = false;
        if let Status::Failure { reason } = &outcome.status {
            divergence.push(format!("the skill failed: {reason}"));
            failed = true;
        } else {
            match &call.primitive {
                Primitive::Navigate { .. } => {
                    if let Some(o) = call.target.as_deref().and_then(|p| trace.object(p)) {
                        self.robot.at.clone_from(&o.place_of);
                    }
                }
                Primitive::Grasp { part } => self.robot.holding = Some(part.clone()),
                Primitive::Place { .. } | Primitive::Release => self.robot.holding = None,
                _ => {}
            }
        }
        for (node, want) in &expected {
            let seen = obs.states.get(node).map(state_fields).unwrap_or_default();
            for (f, v) in state_fields(want) {
                match seen.iter().find(|(g, _)| *g == f) {
                    Some((_, s)) if *s == v => {}
                    Some((_, s)) if outcome.succeeded() => {
                        divergence.push(format!("expected {node}.{f} = {v}, saw {s}"));
                        failed |= !edge_was_hypothesis;
                    }
                    _ => {}
                }
            }
        }
        // Side effects: what the touched part changed besides the target.
        for e in &obs.new_edges {
            if Some(&e.object1.id) != call.part.as_ref() || Some(&e.object2.id) == target.as_ref() {
                continue;
            }
            let y = &e.object2.id;
            divergence.push(format!("unexpected: {} also changed {y}", e.object1.id));
            if let (true, Some(st)) = (self.pinned, &intended) {
                let prior = before
                    .iter()
                    .find(|(n, _)| n == y)
                    .map(|(_, st)| st.clone())
                    .unwrap_or_default();
                let restore = effects::undo(st, &prior);
                let goal = self.belief.goal.get_or_insert_with(Vec::new);
                if !goal.iter().any(|g| &g.node == y) {
                    goal.push(GoalSpec {
                        node: y.clone(),
                        state: restore,
                    });
                    divergence.push(format!("goal: turn {y} back"));
                }
            }
        }
        // Confirming a hypothesis removes the rest of its group: expected,
        // and no reason to re-plan.
        let confirmed_now = rec
            .changes
            .iter()
            .any(|c| matches!(c, Change::Confirmed { .. }));
        for c in &rec.changes {
            match c {
                Change::Pruned { edge, .. }
                    if confirmed_now && Some(edge) != call.edge.as_ref() => {}
                Change::StateSet {
                    node,
                    from: Some(from),
                    to,
                    field,
                } if Some(node) != target.as_ref()
                    && !obs.new_edges.iter().any(|e| &e.object2.id == node) =>
                {
                    divergence.push(format!(
                        "belief corrected: {node}.{field} is {to}, not {from}"
                    ));
                }
                Change::MarkedMissing { .. }
                | Change::EdgeDropped { .. }
                | Change::Pruned { .. } => {
                    divergence.push(c.to_string());
                }
                _ => {}
            }
        }
        let goal_changed = goal_before != self.belief.goal;
        self.structural = rec.structural() || goal_changed;
        let mut stop = None;
        if failed {
            let key = call.edge.clone().unwrap_or_else(|| {
                format!(
                    "{} {}",
                    call.action,
                    call.part
                        .as_deref()
                        .or(call.target.as_deref())
                        .unwrap_or("")
                )
            });
            let n = self.failures.entry(key.clone()).or_insert(0);
            *n += 1;
            if *n > self.cfg.max_retries {
                stop = Some(Stop::Safe(format!(
                    "gave up on {key} after {n} failed attempts (max retries {})",
                    self.cfg.max_retries
                )));
            }
        }
        let summary = summarize(obs);
        self.timeline.push(TimelineEntry {
            step: self.actions,
            call: call.clone(),
            outcome: outcome.status.clone(),
            duration_s: outcome.duration_s,
            observation: summary,
            update: rec.changes.iter().map(ToString::to_string).collect(),
            divergence,
            replan: None,
            replan_steps: Vec::new(),
            belief: self.belief.clone(),
        });
        stop
    }
}

impl Loop<'_> {
    /// A step whose outcome leaves the robot's state unknown (connection
    /// lost, cancelled, unreachable): no graph update, a safe stop.
    fn stop_unknown(&mut self, call: &SkillCall, outcome: &crate::Outcome, why: String) -> Stop {
        // A skill that may have run counts as a call made.
        let sent = !matches!(outcome.status, Status::Unreachable { .. });
        if sent {
            self.actions += 1;
        }
        self.time += outcome.duration_s;
        self.timeline.push(TimelineEntry {
            step: self.actions + usize::from(!sent),
            call: call.clone(),
            outcome: outcome.status.clone(),
            duration_s: outcome.duration_s,
            observation: ObservationSummary::default(),
            update: Vec::new(),
            divergence: vec![why.clone()],
            replan: None,
            replan_steps: Vec::new(),
            belief: self.belief.clone(),
        });
        Stop::Safe(format!("stopped at {}: {why}", call.text))
    }
}

fn summarize(obs: &Observation) -> ObservationSummary {
    ObservationSummary {
        states: obs
            .states
            .iter()
            .flat_map(|(n, s)| describe_state(n, s))
            .collect(),
        missing: obs.missing.clone(),
        effects: obs
            .new_edges
            .iter()
            .map(|e| {
                format!(
                    "{} {} {}",
                    e.object1.id,
                    e.functional.map_or("?", |f| f.as_str()),
                    e.object2.id
                )
            })
            .collect(),
    }
}
