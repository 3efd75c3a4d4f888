//! What a recording shows, as plain data: a [`Story`] of [`Frame`]s on one
//! timeline, each with the pictures that change at that point (the graph,
//! the boxes, the robot, the plan, log lines). Built from a graph, a plan
//! or an executor [`Report`]; [`crate::rrd`] writes a story to rerun, and
//! tests read the story without a viewer.
//!
//! The graph picture: each node is a graph node coloured by its state
//! (see [`state_color`]); each functional edge is a small relation node
//! between its trigger and its affected object (`knob1 → adjust → burner`),
//! labelled and coloured by the relation, faded with its confidence and
//! marked `?` when it is a hypothesis (rerun's graph edges carry no label
//! or colour); plain arrows link parts to their wholes. Edges with only
//! spatial relations are shown by the boxes, not in the graph.

use momagraph_compiler::compile::{ObjectType, StepMeaning, Trace};
use momagraph_graph::update::{is_missing, state_fields};
use momagraph_graph::{FunctionalRelation, NodeKind, NodeState, OnOff, OpenClosed, TaskGraph};
use momagraph_skills::{Primitive, Report, SkillCall, Status, effects};

/// A colour, red, green, blue, alpha.
pub type Rgba = [u8; 4];

/// The colour of a node known missing.
pub const MISSING: Rgba = [214, 48, 49, 255];
/// The colour of a node whose state is on or open.
pub const ACTIVE: Rgba = [253, 203, 110, 255];
/// The colour of a node whose state is off or closed.
pub const INACTIVE: Rgba = [99, 110, 114, 255];
/// The colour of a whole object with no known state.
pub const OBJECT: Rgba = [223, 230, 233, 255];
/// The colour of a part with no known state.
pub const PART: Rgba = [116, 185, 255, 255];
/// The colour of the robot and its path.
pub const ROBOT: Rgba = [0, 206, 201, 255];
/// The colour of the places the robot can stand at.
pub const PLACE: Rgba = [162, 155, 254, 255];

/// The colour of a functional relation.
pub fn relation_color(f: FunctionalRelation) -> Rgba {
    match f {
        FunctionalRelation::OpenOrClose => [225, 112, 85, 255],
        FunctionalRelation::Adjust => [162, 89, 222, 255],
        FunctionalRelation::Control => [9, 132, 227, 255],
        FunctionalRelation::Activate => [0, 184, 148, 255],
        FunctionalRelation::PowerBy => [232, 67, 147, 255],
        FunctionalRelation::PairWith => [225, 177, 44, 255],
    }
}

/// The colour of a node: missing, active (power or water on, door open,
/// plugged in), inactive (off or closed), or unknown by kind.
pub fn state_color(kind: NodeKind, st: &NodeState, missing: bool) -> Rgba {
    if missing {
        return MISSING;
    }
    let on = st.power == Some(OnOff::On)
        || st.water == Some(OnOff::On)
        || st.door == Some(OpenClosed::Open);
    let off = st.power == Some(OnOff::Off)
        || st.water == Some(OnOff::Off)
        || st.door == Some(OpenClosed::Closed);
    if on {
        ACTIVE
    } else if off {
        INACTIVE
    } else if st.plugged == Some(true) {
        ACTIVE
    } else if kind == NodeKind::Part {
        PART
    } else {
        OBJECT
    }
}

/// The alpha of a hypothesis of confidence `c` (unknown: half): faint for
/// unlikely ones, opaque for confirmed edges.
pub fn confidence_alpha(c: Option<f64>) -> u8 {
    let c = c.unwrap_or(0.5).clamp(0.0, 1.0);
    (70.0 + 185.0 * c).round() as u8
}

/// What a graph node is in the picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// A whole object.
    Object,
    /// A part of another node.
    Part,
    /// A functional edge drawn as a node between its two ends.
    Relation,
}

/// One node of the graph picture.
#[derive(Debug, Clone, PartialEq)]
pub struct NodePicture {
    /// The picture's node id: the graph node's id, or `edge:<relation_id>`.
    pub id: String,
    /// The text shown (`tv [power=off]`, `adjust? 0.50`).
    pub label: String,
    /// Its colour.
    pub color: Rgba,
    /// Its radius (larger for the nodes the current step touches).
    pub radius: f32,
    /// What it stands for.
    pub role: Role,
}

/// The graph as rerun graph nodes and directed edges.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GraphPicture {
    /// The nodes.
    pub nodes: Vec<NodePicture>,
    /// Directed edges between picture node ids.
    pub edges: Vec<(String, String)>,
}

impl GraphPicture {
    /// The picture node with this id.
    pub fn node(&self, id: &str) -> Option<&NodePicture> {
        self.nodes.iter().find(|n| n.id == id)
    }
}

/// The picture node id of a functional edge.
pub fn relation_node_id(relation_id: &str) -> String {
    format!("edge:{relation_id}")
}

/// A node's state in words (`power=off setting=low`), empty when unknown.
pub fn state_text(st: &NodeState) -> String {
    state_fields(st)
        .iter()
        .map(|(f, v)| format!("{f}={v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The graph picture of `g`; the nodes in `focus` are drawn larger.
pub fn graph_picture(g: &TaskGraph, focus: &[String]) -> GraphPicture {
    let mut p = GraphPicture::default();
    for n in &g.nodes {
        let missing = is_missing(n);
        let st = state_text(&n.state);
        let label = match (missing, st.is_empty()) {
            (true, _) => format!("{} [missing]", n.id),
            (false, true) => n.id.clone(),
            (false, false) => format!("{} [{st}]", n.id),
        };
        let base = if n.kind == NodeKind::Part { 6.0 } else { 9.0 };
        p.nodes.push(NodePicture {
            id: n.id.clone(),
            label,
            color: state_color(n.kind, &n.state, missing),
            radius: if focus.contains(&n.id) {
                base * 1.8
            } else {
                base
            },
            role: if n.kind == NodeKind::Part {
                Role::Part
            } else {
                Role::Object
            },
        });
    }
    let known = |id: &str| g.node(id).is_some();
    for n in &g.nodes {
        if let Some(whole) = n.part_of.as_deref().filter(|w| known(w)) {
            p.edges.push((n.id.clone(), whole.to_string()));
        }
    }
    for e in &g.edges {
        let Some(f) = e.functional else { continue };
        if !known(&e.object1.id) || !known(&e.object2.id) {
            continue;
        }
        let id = relation_node_id(&e.relation_id);
        let mut color = relation_color(f);
        let label = if e.hypothesis {
            color[3] = confidence_alpha(e.confidence);
            match e.confidence {
                Some(c) => format!("{}? {c:.2}", f.as_str()),
                None => format!("{}?", f.as_str()),
            }
        } else {
            f.as_str().to_string()
        };
        p.nodes.push(NodePicture {
            id: id.clone(),
            label,
            color,
            radius: 3.5,
            role: Role::Relation,
        });
        p.edges.push((e.object1.id.clone(), id.clone()));
        p.edges.push((id, e.object2.id.clone()));
    }
    p
}

/// One node's box in the robot frame.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxPicture {
    /// The node id, shown as the label.
    pub id: String,
    /// Centre, metres.
    pub center: [f64; 3],
    /// Full extent along x, y, z, metres.
    pub size: [f64; 3],
    /// The node's state colour.
    pub color: Rgba,
}

/// The boxes of the nodes that have one.
pub fn boxes(g: &TaskGraph) -> Vec<BoxPicture> {
    g.nodes
        .iter()
        .filter_map(|n| {
            let b = n.bbox?;
            Some(BoxPicture {
                id: n.id.clone(),
                center: b.center,
                size: b.size,
                color: state_color(n.kind, &n.state, is_missing(n)),
            })
        })
        .collect()
}

/// A place the robot can stand at (from the compiled task).
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// The PDDL name (`start`, `near-tv`).
    pub name: String,
    /// Its centre in the robot frame.
    pub center: [f64; 3],
}

/// The places of a compiled task that have a position.
pub fn places(trace: &Trace) -> Vec<Place> {
    trace
        .objects
        .iter()
        .filter(|o| o.pddl_type == ObjectType::Place)
        .filter_map(|o| {
            Some(Place {
                name: o.name.clone(),
                center: o.pose?.center,
            })
        })
        .collect()
}

/// How important a log line is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// Normal progress.
    Info,
    /// Something diverged from the prediction.
    Warn,
    /// A skill failed or the run stopped.
    Error,
}

/// Which log a line goes to (its entity under `log/`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Plans and plan steps.
    Plan,
    /// Skill calls and their outcome.
    Skill,
    /// What was observed.
    Observation,
    /// Graph updates.
    Update,
    /// Divergence and re-plans.
    Replan,
}

impl Channel {
    /// The entity name under `log/`.
    pub fn name(self) -> &'static str {
        match self {
            Channel::Plan => "plan",
            Channel::Skill => "skill",
            Channel::Observation => "observation",
            Channel::Update => "update",
            Channel::Replan => "replan",
        }
    }
}

/// One log line.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Where it goes.
    pub channel: Channel,
    /// How important.
    pub level: Level,
    /// The text.
    pub text: String,
}

/// What changes at one point of the timeline (`None`: unchanged).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// The position on the story's timeline.
    pub index: i64,
    /// Simulated time at the end of the frame, seconds (runs only).
    pub time_s: Option<f64>,
    /// The graph.
    pub graph: Option<GraphPicture>,
    /// The boxes.
    pub boxes: Option<Vec<BoxPicture>>,
    /// Where the robot is.
    pub robot: Option<[f64; 3]>,
    /// The robot's path so far.
    pub path: Option<Vec<[f64; 3]>>,
    /// The current plan as markdown.
    pub plan: Option<String>,
    /// Log lines.
    pub log: Vec<LogLine>,
}

/// A recording's content: frames on one timeline under one entity root.
#[derive(Debug, Clone, PartialEq)]
pub struct Story {
    /// The entity path prefix (`""` for the recording's root, else
    /// `loops/<name>`).
    pub root: String,
    /// The sequence timeline the frames are on (`step` or `plan_step`).
    pub timeline: &'static str,
    /// The places (logged once, static).
    pub places: Vec<Place>,
    /// The frames in timeline order.
    pub frames: Vec<Frame>,
}

/// The timeline of executions: 0 before the first skill call, then one
/// tick per skill call.
pub const STEP: &str = "step";
/// The timeline of plans: 0 the initial graph, then one tick per plan step.
pub const PLAN_STEP: &str = "plan_step";
/// The duration timeline of simulated time in runs.
pub const SIM_TIME: &str = "sim_time";

fn start_of(places: &[Place]) -> [f64; 3] {
    places
        .iter()
        .find(|p| p.name == "start")
        .map_or([0.0; 3], |p| p.center)
}

fn first_frame(g: &TaskGraph, places: &[Place], plan: Option<String>) -> Frame {
    let start = start_of(places);
    Frame {
        index: 0,
        time_s: None,
        graph: Some(graph_picture(g, &[])),
        boxes: Some(boxes(g)),
        robot: Some(start),
        path: Some(vec![start]),
        plan,
        log: Vec::new(),
    }
}

/// The story of a graph alone: one frame at step 0.
pub fn graph_story(g: &TaskGraph, places: Vec<Place>) -> Story {
    let mut f = first_frame(g, &places, None);
    f.log.push(LogLine {
        channel: Channel::Plan,
        level: Level::Info,
        text: format!("task: {}", g.task_instruction),
    });
    Story {
        root: String::new(),
        timeline: STEP,
        frames: vec![f],
        places,
    }
}

/// The plan as markdown: done steps struck through, the current one marked.
pub fn plan_markdown(title: &str, steps: &[String], current: Option<usize>) -> String {
    let mut s = format!("### {title}\n\n");
    if steps.is_empty() {
        s.push_str("(empty: the goal holds)\n");
    }
    for (i, t) in steps.iter().enumerate() {
        let line = match current {
            Some(c) if i < c => format!("{}. ~~`{t}`~~\n", i + 1),
            Some(c) if i == c => format!("{}. **→ `{t}`**\n", i + 1),
            _ => format!("{}. `{t}`\n", i + 1),
        };
        s.push_str(&line);
    }
    s
}

/// Sets every known field of `want` on `st`.
fn overlay(st: &mut NodeState, want: &NodeState) {
    if want.power.is_some() {
        st.power = want.power;
    }
    if want.door.is_some() {
        st.door = want.door;
    }
    if want.water.is_some() {
        st.water = want.water;
    }
    if want.setting.is_some() {
        st.setting.clone_from(&want.setting);
    }
    if want.plugged.is_some() {
        st.plugged = want.plugged;
    }
}

fn pose_of(call: &SkillCall, places: &[Place]) -> Option<[f64; 3]> {
    let Primitive::Navigate { place, pose } = &call.primitive else {
        return None;
    };
    pose.or_else(|| places.iter().find(|p| &p.name == place).map(|p| p.center))
}

/// The story of a plan: frame 0 the graph, then one frame per step with
/// the nodes it touches enlarged, its predicted effect on the target's
/// state (the colour changes), and the robot moved by navigation.
/// `texts` are the steps in IPC form (`(navigate start near-tv)`).
pub fn plan_story(
    g: &TaskGraph,
    trace: &Trace,
    meanings: &[StepMeaning],
    texts: &[String],
) -> Story {
    let places = places(trace);
    let title = format!("plan ({} steps)", texts.len());
    let mut frames = vec![first_frame(
        g,
        &places,
        Some(plan_markdown(&title, texts, None)),
    )];
    frames[0].log.push(LogLine {
        channel: Channel::Plan,
        level: Level::Info,
        text: format!("{title}: {}", texts.join(" ")),
    });
    let mut belief = g.clone();
    let mut path = vec![start_of(&places)];
    for (i, m) in meanings.iter().enumerate() {
        let call = SkillCall::from_step(m, trace).ok();
        let mut f = Frame {
            index: i as i64 + 1,
            plan: Some(plan_markdown(&title, texts, Some(i))),
            ..Frame::default()
        };
        let mut line = format!(
            "step {}/{}: {} [{}]",
            i + 1,
            meanings.len(),
            m.text,
            m.skill
        );
        if let Some(c) = m.hypothesis_confidence {
            line.push_str(&format!(" (hypothesis, confidence {c:.2})"));
        }
        f.log.push(LogLine {
            channel: Channel::Plan,
            level: Level::Info,
            text: line,
        });
        let focus = call.as_ref().map(SkillCall::touched).unwrap_or_default();
        if let Some(c) = &call {
            if let (Some(t), Some(want)) = (
                c.target.as_deref(),
                effects::intended(&c.action, c.level.as_deref()),
            ) {
                if let Some(n) = belief.nodes.iter_mut().find(|n| n.id == t) {
                    overlay(&mut n.state, &want);
                }
            }
            if let Some(p) = pose_of(c, &places) {
                path.push(p);
                f.robot = Some(p);
                f.path = Some(path.clone());
            }
        }
        f.graph = Some(graph_picture(&belief, &focus));
        f.boxes = Some(boxes(&belief));
        frames.push(f);
    }
    Story {
        root: String::new(),
        timeline: PLAN_STEP,
        places,
        frames,
    }
}

/// The story of a run: frame 0 the initial belief and the first plan,
/// then one frame per skill call: the call and its outcome, what was
/// observed, the graph update (the belief after it: pruned hypotheses
/// gone, states recoloured, missing nodes red), divergence and the
/// re-plan; the robot moves on successful navigation. `initial` is the
/// belief the run started from, `places` those of its compiled task.
pub fn run_story(initial: &TaskGraph, places: Vec<Place>, r: &Report) -> Story {
    let mut plan: Vec<String> = r.first_plan.clone();
    let mut title = format!("first plan ({} steps)", plan.len());
    let mut frames = vec![first_frame(
        initial,
        &places,
        Some(plan_markdown(&title, &plan, Some(0))),
    )];
    frames[0].time_s = Some(0.0);
    frames[0].log.push(LogLine {
        channel: Channel::Plan,
        level: Level::Info,
        text: format!("{title}: {}", plan.join(" ")),
    });
    let mut at = 0usize;
    let mut path = vec![start_of(&places)];
    let mut time = 0.0;
    for t in &r.timeline {
        time += t.duration_s;
        at += 1;
        let mut f = Frame {
            index: t.step as i64,
            time_s: Some((time * 1000.0_f64).round() / 1000.0),
            graph: Some(graph_picture(&t.belief, &t.call.touched())),
            boxes: Some(boxes(&t.belief)),
            ..Frame::default()
        };
        let mut log = |channel, level, text: String| {
            f.log.push(LogLine {
                channel,
                level,
                text,
            })
        };
        let (outcome, level) = match &t.outcome {
            Status::Success => ("ok".to_string(), Level::Info),
            Status::Failure { reason } => (format!("FAILED: {reason}"), Level::Error),
            Status::Unknown { reason } => (format!("OUTCOME UNKNOWN: {reason}"), Level::Error),
            Status::Unreachable { reason } => (format!("NOT SENT: {reason}"), Level::Error),
            Status::Cancelled { reason } => (format!("CANCELLED: {reason}"), Level::Warn),
        };
        log(
            Channel::Skill,
            level,
            format!(
                "{}. {} [{}] {outcome} ({:.1} s)",
                t.step, t.call.text, t.call.skill, t.duration_s
            ),
        );
        for s in &t.observation.states {
            log(Channel::Observation, Level::Info, format!("state {s}"));
        }
        for s in &t.observation.missing {
            log(Channel::Observation, Level::Warn, format!("not found: {s}"));
        }
        for s in &t.observation.effects {
            log(Channel::Observation, Level::Info, format!("saw {s}"));
        }
        for u in &t.update {
            log(Channel::Update, Level::Info, u.clone());
        }
        for d in &t.divergence {
            log(Channel::Replan, Level::Warn, format!("divergence: {d}"));
        }
        if let Some(p) = &t.replan {
            log(Channel::Replan, Level::Info, p.clone());
            plan.clone_from(&t.replan_steps);
            title = format!("re-plan after step {} ({} steps)", t.step, plan.len());
            at = 0;
        }
        if t.outcome == Status::Success {
            if let Some(p) = pose_of(&t.call, &places) {
                path.push(p);
                f.robot = Some(p);
                f.path = Some(path.clone());
            }
        }
        f.plan = Some(plan_markdown(&title, &plan, Some(at)));
        frames.push(f);
    }
    if let Some(last) = frames.last_mut() {
        let (level, text) = match &r.reason {
            None => (
                Level::Info,
                format!(
                    "success: goal reached with {} actions, {} re-plans, {} graph changes",
                    r.actions, r.replans, r.updates
                ),
            ),
            Some(why) => (
                Level::Error,
                format!("safe stop after {} actions: {why}", r.actions),
            ),
        };
        last.log.push(LogLine {
            channel: Channel::Replan,
            level,
            text,
        });
    }
    Story {
        root: String::new(),
        timeline: STEP,
        places,
        frames,
    }
}

impl Story {
    /// The same story under the entity root `root` (`loops/kitchen`).
    pub fn under(mut self, root: &str) -> Story {
        self.root = root.trim_matches('/').to_string();
        self
    }

    /// The entity path of `name` (`graph`, `world/boxes`) in this story.
    pub fn path(&self, name: &str) -> String {
        if self.root.is_empty() {
            name.to_string()
        } else {
            format!("{}/{name}", self.root)
        }
    }
}

/// The places of `g`'s compiled task; empty when it does not compile
/// (a graph alone is still drawn), with the reason.
pub fn places_of_graph(g: &TaskGraph, source_name: &str) -> (Vec<Place>, Option<String>) {
    match momagraph_pipeline::prepare(g.clone(), source_name) {
        Ok(p) => (places(&p.compiled.trace), None),
        Err(e) => (Vec::new(), Some(e.to_string())),
    }
}

/// The story of a run, its places from the compiled initial belief.
pub fn run_story_of(r: &Report, source_name: &str) -> Story {
    let (places, _) = places_of_graph(&r.initial, source_name);
    run_story(&r.initial, places, r)
}
