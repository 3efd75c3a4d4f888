//! The household simulator over world files.
//!
//! A world file is a task scene graph that holds the truth (see
//! `skills/README.md`): true functional edges, true states, and objects the
//! belief lacks; behaviour only a simulator needs sits under a node's `sim`
//! key. The [`Simulator`] applies the true effect of each skill call, reports
//! only what a robot would observe (the nodes it touched, what they truly
//! affect, their wholes, and what lies within its view radius), models a
//! duration per skill and injects failures reproducibly from a seed.

use std::path::Path;

use indexmap::{IndexMap, IndexSet};
use momagraph_graph::update::Observation;
use momagraph_graph::validate::{Diagnostic, has_errors, validate};
use momagraph_graph::{Edge, FunctionalRelation, GoalSpec, Node, NodeState, OnOff, TaskGraph};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use serde_json::Value;

use crate::adapter::{Outcome, SkillAdapter, Status};
use crate::effects;
use crate::skill::{Primitive, SkillCall};

/// The key of simulator-only behaviour on a node and at the top level.
pub const SIM_KEY: &str = "sim";

/// Why a world file cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// The file is not a readable graph.
    #[error("{source_name}: cannot be read as a world file")]
    Unreadable {
        /// The file name.
        source_name: String,
        /// Each problem, with its JSON path.
        diagnostics: Vec<Diagnostic>,
    },
    /// The file is a graph the validator rejects.
    #[error("{source_name} is not a valid world graph")]
    Invalid {
        /// The file name.
        source_name: String,
        /// Every problem, with its JSON path.
        diagnostics: Vec<Diagnostic>,
    },
    /// A `sim` key holds something the simulator does not understand.
    #[error("{source_name}: {path}: {message}")]
    Malformed {
        /// The file name.
        source_name: String,
        /// The JSON path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The world contradicts the belief graph's ids.
    #[error("{source_name}: {path}: {message}")]
    Contradicts {
        /// The world file's name.
        source_name: String,
        /// The JSON path in the world file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

impl WorldError {
    /// The problems with their JSON paths.
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            WorldError::Unreadable { diagnostics, .. }
            | WorldError::Invalid { diagnostics, .. } => diagnostics.clone(),
            WorldError::Malformed { path, message, .. } => {
                vec![Diagnostic::error(
                    path.clone(),
                    "malformed-sim",
                    message.clone(),
                )]
            }
            WorldError::Contradicts { path, message, .. } => {
                vec![Diagnostic::error(
                    path.clone(),
                    "world-contradicts-belief",
                    message.clone(),
                )]
            }
        }
    }

    /// A short machine-readable name of the error kind.
    pub fn code(&self) -> &'static str {
        match self {
            WorldError::Unreadable { .. } => "unreadable-world",
            WorldError::Invalid { .. } => "invalid-world",
            WorldError::Malformed { .. } => "malformed-world",
            WorldError::Contradicts { .. } => "world-contradicts-belief",
        }
    }
}

/// Simulator-only behaviour of one node (its `sim` key).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeSim {
    /// How many pulls or pushes fail before the door opens (a stuck door).
    pub stuck: u32,
    /// Durations of skills on this node, overriding the defaults (seconds).
    pub durations: IndexMap<String, f64>,
}

/// A world: the true graph with its simulator-only behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// Where it came from.
    pub source_name: String,
    /// The truth.
    pub graph: TaskGraph,
    /// Simulator behaviour per node id.
    pub sim: IndexMap<String, NodeSim>,
    /// The belief graph this world goes with (top-level `sim.belief`, a
    /// path relative to the world file), if named.
    pub belief: Option<String>,
    /// The most actions a run should need (top-level `sim.max_actions`).
    pub max_actions: Option<usize>,
}

fn malformed(source_name: &str, path: impl Into<String>, message: impl Into<String>) -> WorldError {
    WorldError::Malformed {
        source_name: source_name.to_string(),
        path: path.into(),
        message: message.into(),
    }
}

impl World {
    /// Reads a world file.
    pub fn load(path: &Path) -> Result<World, WorldError> {
        let source_name = path.display().to_string();
        match momagraph_graph::load_graph(path) {
            Ok(g) => World::from_graph(g, &source_name),
            Err(e) => Err(WorldError::Unreadable {
                source_name,
                diagnostics: e.diagnostics(),
            }),
        }
    }

    /// Parses world-file text.
    pub fn parse(text: &str, source_name: &str) -> Result<World, WorldError> {
        match momagraph_graph::parse_graph(text) {
            Ok(g) => World::from_graph(g, source_name),
            Err(e) => Err(WorldError::Unreadable {
                source_name: source_name.to_string(),
                diagnostics: e.diagnostics(),
            }),
        }
    }

    /// Checks a graph as a world and reads its `sim` keys.
    pub fn from_graph(mut graph: TaskGraph, source_name: &str) -> Result<World, WorldError> {
        let diagnostics = validate(&graph);
        if has_errors(&diagnostics) {
            return Err(WorldError::Invalid {
                source_name: source_name.to_string(),
                diagnostics,
            });
        }
        if let Some(i) = graph.edges.iter().position(|e| e.hypothesis) {
            return Err(malformed(
                source_name,
                format!("edges[{i}].hypothesis"),
                "a world holds the truth: its edges cannot be hypotheses",
            ));
        }
        let mut sim = IndexMap::new();
        for (i, n) in graph.nodes.iter_mut().enumerate() {
            if let Some(v) = n.extra.shift_remove(SIM_KEY) {
                sim.insert(
                    n.id.clone(),
                    node_sim(&v, &format!("nodes[{i}].sim"), source_name)?,
                );
            }
        }
        let (mut belief, mut max_actions) = (None, None);
        if let Some(v) = graph.extra.shift_remove(SIM_KEY) {
            let Value::Object(m) = v else {
                return Err(malformed(source_name, "sim", "expected an object"));
            };
            for (k, v) in m {
                match (k.as_str(), v) {
                    ("belief", Value::String(s)) => belief = Some(s),
                    ("max_actions", Value::Number(n)) if n.as_u64().is_some() => {
                        max_actions = n.as_u64().and_then(|n| usize::try_from(n).ok());
                    }
                    ("note", _) => {}
                    (k, _) => {
                        return Err(malformed(
                            source_name,
                            format!("sim.{k}"),
                            "expected 'belief' (a path), 'max_actions' (a count) or 'note'",
                        ));
                    }
                }
            }
        }
        Ok(World {
            source_name: source_name.to_string(),
            graph,
            sim,
            belief,
            max_actions,
        })
    }

    /// Checks that the world agrees with the belief graph on the ids both
    /// have: the same label and the same whole.
    pub fn check_against(&self, belief: &TaskGraph) -> Result<(), WorldError> {
        let err = |path: String, message: String| WorldError::Contradicts {
            source_name: self.source_name.clone(),
            path,
            message,
        };
        for (i, n) in self.graph.nodes.iter().enumerate() {
            let Some(b) = belief.node(&n.id) else {
                continue;
            };
            if norm(&b.label) != norm(&n.label) {
                return Err(err(
                    format!("nodes[{i}].label"),
                    format!(
                        "node {:?} is a {:?} in the world but a {:?} in the belief graph",
                        n.id, n.label, b.label
                    ),
                ));
            }
            if let (Some(w), Some(bw)) = (&n.part_of, &b.part_of) {
                if w != bw {
                    return Err(err(
                        format!("nodes[{i}].part_of"),
                        format!(
                            "node {:?} is part of {w:?} in the world but of {bw:?} in the belief graph",
                            n.id
                        ),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn norm(s: &str) -> String {
    s.trim().to_ascii_lowercase().replace(['_', '-'], " ")
}

fn node_sim(v: &Value, path: &str, source_name: &str) -> Result<NodeSim, WorldError> {
    let Value::Object(m) = v else {
        return Err(malformed(source_name, path, "expected an object"));
    };
    let mut out = NodeSim::default();
    for (k, v) in m {
        let here = format!("{path}.{k}");
        match k.as_str() {
            "stuck" => {
                out.stuck = v
                    .as_u64()
                    .and_then(|n| u32::try_from(n).ok())
                    .ok_or_else(|| {
                        malformed(source_name, &here, "expected a count of failed pulls")
                    })?;
            }
            "durations" => {
                let Value::Object(d) = v else {
                    return Err(malformed(source_name, &here, "expected skill → seconds"));
                };
                for (skill, s) in d {
                    let secs = s
                        .as_f64()
                        .filter(|s| s.is_finite() && *s >= 0.0)
                        .ok_or_else(|| {
                            malformed(
                                source_name,
                                format!("{here}.{skill}"),
                                "expected seconds ≥ 0",
                            )
                        })?;
                    out.durations.insert(skill.clone(), secs);
                }
            }
            "note" => {}
            _ => {
                return Err(malformed(
                    source_name,
                    &here,
                    "unknown simulator key (expected 'stuck', 'durations' or 'note')",
                ));
            }
        }
    }
    Ok(out)
}

/// How the simulator behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// Seed of the failure injection.
    pub seed: u64,
    /// Probability that a skill fails without effect.
    pub fail_rate: f64,
    /// How far the robot sees from where it stands, metres.
    pub view_radius_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 0,
            fail_rate: 0.0,
            view_radius_m: 1.5,
        }
    }
}

/// Default duration of each skill, seconds (navigation adds its distance).
pub fn default_duration(skill: &str) -> f64 {
    match skill {
        "navigate" => 3.0,
        "grasp" => 3.0,
        "press" => 1.5,
        "rotate" => 2.0,
        "pull" => 3.0,
        "push" => 2.5,
        "insert" => 4.0,
        _ => 2.5,
    }
}

/// The household simulator: a world and the robot in it.
#[derive(Debug, Clone)]
pub struct Simulator {
    world: World,
    cfg: SimConfig,
    rng: ChaCha8Rng,
    robot: [f64; 3],
    holding: Option<String>,
}

impl Simulator {
    /// A simulator over `world`; the robot starts at the origin, hands free.
    pub fn new(world: World, cfg: SimConfig) -> Simulator {
        Simulator {
            world,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed),
            cfg,
            robot: [0.0; 3],
            holding: None,
        }
    }

    /// The true graph now.
    pub fn truth(&self) -> &TaskGraph {
        &self.world.graph
    }

    /// Whether every goal spec holds in the truth.
    pub fn goal_reached(&self, goal: &[GoalSpec]) -> bool {
        goal.iter().all(|s| {
            self.world
                .graph
                .node(&s.node)
                .is_some_and(|n| crate::executor::state_satisfies(&n.state, &s.state))
        })
    }

    fn chance(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn duration(&self, call: &SkillCall) -> f64 {
        let over = call
            .part
            .as_ref()
            .and_then(|p| self.world.sim.get(p))
            .and_then(|s| s.durations.get(&call.skill).copied());
        let base = over.unwrap_or_else(|| default_duration(&call.skill));
        match &call.primitive {
            Primitive::Navigate { pose: Some(p), .. } => {
                let d = ((p[0] - self.robot[0]).powi(2) + (p[1] - self.robot[1]).powi(2)).sqrt();
                base + d / 0.5
            }
            _ => base,
        }
    }

    /// Whether a device has power through its true `power_by` chain.
    fn powered(&self, id: &str, depth: usize) -> bool {
        let g = &self.world.graph;
        let sources: Vec<&Edge> = g
            .edges
            .iter()
            .filter(|e| e.functional == Some(FunctionalRelation::PowerBy) && e.object2.id == id)
            .collect();
        if sources.is_empty() || depth > 8 {
            return true;
        }
        let plugged = g.node(id).is_none_or(|n| n.state.plugged != Some(false));
        plugged
            && sources.iter().any(|e| {
                g.node(&e.object1.id)
                    .is_some_and(|s| s.state.power != Some(OnOff::Off))
                    && self.powered(&e.object1.id, depth + 1)
            })
    }

    /// The true targets of a part: where its functional edges point, and
    /// those of its own parts (a remote is pressed through its buttons).
    fn true_edges(&self, part: &str) -> Vec<Edge> {
        let g = &self.world.graph;
        let from: Vec<&str> = std::iter::once(part)
            .chain(
                g.nodes
                    .iter()
                    .filter(|n| n.part_of.as_deref() == Some(part))
                    .map(|n| n.id.as_str()),
            )
            .collect();
        g.edges
            .iter()
            .filter(|e| {
                from.contains(&e.object1.id.as_str())
                    && e.functional.is_some()
                    && e.functional != Some(FunctionalRelation::PowerBy)
            })
            .cloned()
            .collect()
    }

    /// Applies the intended state to a true target; whether anything changed.
    fn apply(&mut self, target: &str, st: &NodeState) -> bool {
        if st.power == Some(OnOff::On) && !self.powered(target, 0) {
            return false;
        }
        let Some(n) = self.world.graph.nodes.iter_mut().find(|n| n.id == target) else {
            return false;
        };
        let before = n.state.clone();
        if st.power.is_some() {
            n.state.power = st.power;
        }
        if st.door.is_some() {
            n.state.door = st.door;
        }
        if st.water.is_some() {
            n.state.water = st.water;
        }
        if st.setting.is_some() {
            n.state.setting.clone_from(&st.setting);
        }
        if st.plugged.is_some() {
            n.state.plugged = st.plugged;
        }
        n.state != before
    }

    /// What the robot sees: `focus` nodes, their wholes and parts' wholes,
    /// and boxes within the view radius; `caused` edges it saw take effect.
    fn observe(
        &self,
        focus: &[String],
        missing: Vec<String>,
        caused: Vec<Edge>,
        step: &str,
    ) -> Observation {
        let g = &self.world.graph;
        let mut ids: IndexSet<String> = focus
            .iter()
            .filter(|id| g.node(id).is_some())
            .cloned()
            .collect();
        for n in &g.nodes {
            if let Some(b) = &n.bbox {
                let d = ((b.center[0] - self.robot[0]).powi(2)
                    + (b.center[1] - self.robot[1]).powi(2))
                .sqrt();
                if d <= self.cfg.view_radius_m {
                    ids.insert(n.id.clone());
                }
            }
        }
        // Wholes of what is seen, so new parts come with their objects.
        let mut i = 0;
        while i < ids.len() {
            if let Some(w) = g.node(&ids[i]).and_then(|n| n.part_of.clone()) {
                ids.insert(w);
            }
            i += 1;
        }
        let nodes: Vec<Node> = ids.iter().filter_map(|id| g.node(id)).cloned().collect();
        Observation {
            states: nodes
                .iter()
                .filter(|n| !n.state.is_empty())
                .map(|n| {
                    let mut st = n.state.clone();
                    st.extra.clear();
                    (n.id.clone(), st)
                })
                .collect(),
            missing,
            new_nodes: nodes,
            new_edges: caused,
            source: step.to_string(),
        }
    }

    fn failure(
        &self,
        reason: String,
        focus: &[String],
        missing: Vec<String>,
        dur: f64,
        step: &str,
    ) -> Outcome {
        Outcome {
            status: Status::Failure { reason },
            observation: self.observe(focus, missing, Vec::new(), step),
            duration_s: dur,
        }
    }
}

impl SkillAdapter for Simulator {
    fn execute(&mut self, call: &SkillCall) -> Outcome {
        let dur = self.duration(call);
        let step = format!("observed after {}", call.text);
        let touched = call.touched();
        let injected = self.cfg.fail_rate > 0.0 && self.chance() < self.cfg.fail_rate;
        if let Primitive::Navigate { pose, place } = &call.primitive {
            if injected {
                return self.failure(
                    format!("navigation to {place} was blocked"),
                    &[],
                    Vec::new(),
                    dur,
                    &step,
                );
            }
            if let Some(p) = pose {
                self.robot = *p;
            }
            return Outcome {
                status: Status::Success,
                observation: self.observe(&[], Vec::new(), Vec::new(), &step),
                duration_s: dur,
            };
        }
        let missing: Vec<String> = touched
            .iter()
            .filter(|id| self.world.graph.node(id).is_none())
            .cloned()
            .collect();
        if let Some(m) = missing.first() {
            let reason = format!("{m} not found");
            return self.failure(reason, &touched, missing, dur, &step);
        }
        if injected {
            return self.failure(
                format!("the {} skill failed", call.skill),
                &touched,
                Vec::new(),
                dur,
                &step,
            );
        }
        let mut focus = touched.clone();
        let mut caused = Vec::new();
        match &call.primitive {
            Primitive::Grasp { part } => self.holding = Some(part.clone()),
            Primitive::Place { .. } | Primitive::Release => self.holding = None,
            Primitive::Insert { plug, .. } => {
                let st = NodeState {
                    plugged: Some(true),
                    ..NodeState::default()
                };
                self.apply(plug, &st);
            }
            Primitive::Press { part }
            | Primitive::Rotate { part, .. }
            | Primitive::Pull { part }
            | Primitive::Push { part } => {
                if let Some(st) = effects::intended(&call.action, call.level.as_deref()) {
                    let edges = self.true_edges(part);
                    for e in &edges {
                        focus.push(e.object2.id.clone());
                    }
                    for e in edges {
                        let x = e.object2.id.clone();
                        if st.door.is_some() {
                            if let Some(s) = self.world.sim.get_mut(&x).filter(|s| s.stuck > 0) {
                                s.stuck -= 1;
                                return self.failure(
                                    format!("{x} is stuck"),
                                    &focus,
                                    Vec::new(),
                                    dur,
                                    &step,
                                );
                            }
                        }
                        if self.apply(&x, &st) {
                            caused.push(e);
                        }
                    }
                }
            }
            Primitive::Navigate { .. } | Primitive::Reach { .. } => {}
        }
        Outcome {
            status: Status::Success,
            observation: self.observe(&focus, Vec::new(), caused, &step),
            duration_s: dur,
        }
    }
}

/// The most skill calls a fail-free run of a belief on a world should take,
/// derived from the world's truth and the belief's hypotheses
/// ([`World::implied_actions`]), with what each count comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ImpliedActions {
    /// The steps of the plan on the truth (the world graph as the belief).
    pub true_plan: usize,
    /// Failed pulls or pushes of stuck doors the true plan opens.
    pub stuck: usize,
    /// Actions spent on wrong first choices, one entry each: a hypothesis
    /// more confident than the true edge (its navigation when it stands
    /// elsewhere, its manipulation, and turning back what it changed), or
    /// the belief plan's steps up to one touching a node the truth lacks.
    pub tries: Vec<(String, usize)>,
}

impl ImpliedActions {
    /// The bound: the true plan, the stuck pulls and every try.
    pub fn total(&self) -> usize {
        self.true_plan + self.stuck + self.tries.iter().map(|(_, n)| n).sum::<usize>()
    }
}

/// The place the robot stands at to touch `node` (or a whole of it) in a
/// compiled task.
fn place_in(
    trace: &momagraph_compiler::compile::Trace,
    graph: &TaskGraph,
    node: &str,
) -> Option<String> {
    let mut chain = vec![node.to_string()];
    let mut at = graph.node(node);
    while let Some(w) = at.and_then(|n| n.part_of.clone()) {
        if chain.contains(&w) {
            break;
        }
        chain.push(w.clone());
        at = graph.node(&w);
    }
    trace
        .objects
        .iter()
        .filter(|o| o.pddl_type == momagraph_compiler::compile::ObjectType::Place)
        .find(|o| o.place_of.iter().any(|n| chain.contains(n)))
        .map(|o| o.name.clone())
}

/// The plan of a graph as skill calls, with its compiled trace.
fn calls_of(
    graph: &TaskGraph,
    source_name: &str,
) -> Result<(Vec<SkillCall>, momagraph_compiler::compile::Trace), crate::ExecError> {
    use momagraph_pipeline::{Solution, prepare};
    let prepared = prepare(graph.clone(), source_name)?;
    let solution = prepared.solve_as_compiled(
        momagraph_planner::default_search(),
        momagraph_planner::Limits::default(),
    )?;
    let s = match solution {
        Solution::Solved(s) => s,
        Solution::Unsolvable { .. } => {
            return Err(crate::ExecError::NoPlan {
                source_name: source_name.to_string(),
                status: "unsolvable".into(),
            });
        }
        Solution::LimitReached { which, .. } => {
            return Err(crate::ExecError::NoPlan {
                source_name: source_name.to_string(),
                status: format!("{which}-limit"),
            });
        }
    };
    let trace = prepared.compiled.trace.clone();
    let calls = s
        .steps
        .iter()
        .map(|m| SkillCall::from_step(m, &trace))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((calls, trace))
}

impl World {
    /// The most skill calls a fail-free run of `belief` on this world
    /// should take: the plan on the truth, each stuck door's failed pulls,
    /// and for every target the true plan acts on through an edge, each
    /// hypothesis of the belief on that target more confident than the
    /// true one (tried first, in confidence order): its manipulation, a
    /// navigation when its part stands at another place than the true
    /// part, and one action per other node the truth says it changes (to
    /// turn it back). When the belief's own plan touches a node the truth
    /// lacks (a missing first choice), its steps up to that one count too.
    pub fn implied_actions(&self, belief: &TaskGraph) -> Result<ImpliedActions, crate::ExecError> {
        let (truth_calls, _) = calls_of(&self.graph, &self.source_name)?;
        let (belief_calls, belief_trace) = calls_of(belief, &self.source_name)?;
        let mut out = ImpliedActions {
            true_plan: truth_calls.len(),
            ..ImpliedActions::default()
        };
        for c in &truth_calls {
            for n in c.touched() {
                out.stuck += self.sim.get(&n).map_or(0, |s| s.stuck as usize);
            }
        }
        for c in truth_calls.iter().filter(|c| c.edge.is_some()) {
            let (Some(x), Some(part)) = (&c.target, &c.part) else {
                continue;
            };
            let group: Vec<&Edge> = belief
                .edges
                .iter()
                .filter(|e| e.hypothesis && &e.object2.id == x)
                .collect();
            let Some(truth_edge) = group.iter().find(|e| &e.object1.id == part) else {
                continue;
            };
            let true_place = place_in(&belief_trace, belief, part);
            let conf = |e: &Edge| e.confidence.unwrap_or(0.0);
            let mut tried: Vec<&&Edge> = group
                .iter()
                .filter(|e| conf(e) > conf(truth_edge))
                .collect();
            tried.sort_by(|a, b| conf(b).total_cmp(&conf(a)));
            for h in tried {
                let p = &h.object1.id;
                let nav = usize::from(
                    true_place.is_none() || place_in(&belief_trace, belief, p) != true_place,
                );
                let undo = self
                    .graph
                    .edges
                    .iter()
                    .filter(|e| &e.object1.id == p && &e.object2.id != x && e.functional.is_some())
                    .count();
                out.tries.push((format!("{p} for {x}"), nav + 1 + undo));
            }
        }
        if let Some(i) = belief_calls
            .iter()
            .position(|c| c.touched().iter().any(|n| self.graph.node(n).is_none()))
        {
            let gone: Vec<String> = belief_calls[i]
                .touched()
                .into_iter()
                .filter(|n| self.graph.node(n).is_none())
                .collect();
            out.tries
                .push((format!("missing {}", gone.join(", ")), i + 1));
        }
        Ok(out)
    }
}
