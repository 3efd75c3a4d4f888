//! The trace map: every PDDL action schema, object and init fact of a
//! compiled task back to graph nodes and edges (`trace.json`), plus the
//! mapping of plan steps to graph nodes and Q5 skills.

use serde::{Deserialize, Serialize};

use super::knowledge::SkillSpec;
use momagraph_household::{Intent, Predicate, Skill};

str_enum! {
    /// Where an init fact comes from (`trace.json`, `init[].source`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum FactSource {
        /// A functional edge (or its spatial relations) of the graph.
        Edge = "edge",
        /// A node's `state`.
        NodeState = "node_state",
        /// A documented default where the graph says nothing.
        Assumption = "assumption",
        /// Where nodes stand (places, what is in view).
        Place = "place",
        /// The robot's start.
        Robot = "robot",
        /// Distances and the plan cost.
        Geometry = "geometry",
        /// The goal (a setting level the goal asks for).
        Goal = "goal",
    }
}

str_enum! {
    /// The PDDL type of an object (`trace.json`, `objects[].type`; the
    /// `type` of a category in `domains/categories.json`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum ObjectType {
        /// Can be grasped and carried.
        Portable = "portable",
        /// Stays where it is (the supertype of the four below).
        Fixed = "fixed",
        /// An interactive part: handle, knob, button, switch, plug.
        Part = "part",
        /// A container, door or window.
        Container = "container",
        /// A device: tv, lamp, toaster.
        Appliance = "appliance",
        /// Outlet, faucet, drain, burner, furniture.
        Fixture = "fixture",
        /// A place the robot stands at.
        Place = "place",
        /// A setting level.
        Level = "level",
    }
}

str_enum! {
    /// Where the goal comes from (`trace.json`, `goal.source`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum GoalSource {
        /// The graph's `goal`.
        Explicit = "explicit",
        /// Derived from the instruction, action and function type.
        Derived = "derived",
    }
}

str_enum! {
    /// The compilation rule an action schema comes from (`trace.json`,
    /// `actions[].rule`): a functional relation, navigation or grasping.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
    pub enum Rule {
        /// `navigate` (template `base`).
        Navigation = "navigation",
        /// `pick-up`, `put-down` (template `grasp`).
        Grasp = "grasp",
        /// Template `control`.
        Control = "control",
        /// Template `open_or_close`.
        OpenOrClose = "open_or_close",
        /// Template `power_by`.
        PowerBy = "power_by",
        /// Template `activate`.
        Activate = "activate",
        /// Template `adjust`.
        Adjust = "adjust",
        /// Template `pair_with`.
        PairWith = "pair_with",
    }
}

impl Rule {
    /// The rule of a template (`domains/templates/NAME.pddl`).
    pub fn of_template(template: &str) -> Option<Rule> {
        match template {
            "base" => Some(Rule::Navigation),
            other => Rule::ALL.iter().copied().find(|r| *r == other),
        }
    }
}

/// The full trace of one compilation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// The PDDL domain name.
    pub domain: String,
    /// The PDDL problem name.
    pub problem: String,
    /// Whether the task is unit cost (no `:action-costs`).
    pub unit_cost: bool,
    /// The bijective name table: PDDL name ↔ graph node id.
    pub names: Vec<NameEntry>,
    /// Every PDDL object.
    pub objects: Vec<TraceObject>,
    /// Every action schema.
    pub actions: Vec<TraceAction>,
    /// Every init fact (numeric ones too).
    pub init: Vec<TraceFact>,
    /// The goal and how it was found.
    pub goal: GoalTrace,
    /// Functional edges that are hypotheses, with the fact they became.
    pub hypotheses: Vec<HypothesisEntry>,
    /// Every functional edge of the graph (relation ids), used or not.
    pub functional_edges: Vec<String>,
    /// Functional edges no action uses, with the reason.
    pub unused_edges: Vec<UnusedEdge>,
    /// Nodes that did not become objects, with the reason.
    pub omitted_nodes: Vec<OmittedNode>,
    /// Labels the category table does not know, with the fallback used.
    pub unknown_labels: Vec<UnknownLabel>,
    /// Other remarks (assumptions, conflicts).
    pub notes: Vec<String>,
}

/// One row of the name table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NameEntry {
    /// The PDDL name.
    pub pddl: String,
    /// The graph node id.
    pub node: String,
}

/// What a PDDL object stands for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceObject {
    /// The PDDL name.
    pub name: String,
    /// Its PDDL type.
    #[serde(rename = "type")]
    pub pddl_type: ObjectType,
    /// The graph node, for objects made from nodes.
    pub node: Option<String>,
    /// The node's label.
    pub label: Option<String>,
    /// The node's categories.
    pub categories: Vec<String>,
    /// For places: the nodes standing there.
    pub place_of: Vec<String>,
    /// For places: why those nodes share it.
    pub place_reasons: Vec<String>,
    /// The box (centre, size) of a node, or the centre of a place.
    pub pose: Option<Pose>,
}

/// A box pose in the robot frame, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Centre.
    pub center: [f64; 3],
    /// Extent (zero for a place).
    pub size: [f64; 3],
}

/// What an action schema comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceAction {
    /// The schema name.
    pub name: String,
    /// The template file it comes from (`domains/templates/NAME.pddl`).
    pub template: String,
    /// The compilation rule (a functional relation, `navigation` or `grasp`).
    pub rule: Rule,
    /// Its parameters, without `?`.
    pub params: Vec<String>,
    /// The static relation atom it reads, as (predicate, parameter names).
    pub relation: Option<(String, Vec<String>)>,
    /// The functional edges (relation ids) whose facts it can use.
    pub edges: Vec<String>,
    /// The Q5 skill that executes it.
    pub skill: SkillSpec,
}

/// Where an init fact comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceFact {
    /// The fact as PDDL text.
    pub fact: String,
    /// `edge`, `node_state`, `assumption`, `place`, `robot`, `geometry` or `goal`.
    pub source: FactSource,
    /// Graph nodes involved.
    pub nodes: Vec<String>,
    /// Graph edges involved (relation ids).
    pub edges: Vec<String>,
    /// A short explanation.
    pub detail: String,
}

/// The goal of the task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalTrace {
    /// The goal atoms, typed, in the problem's order.
    pub facts: Vec<GoalFact>,
    /// `explicit` (the graph's `goal`) or `derived`.
    pub source: GoalSource,
    /// The intent (`switch on`, `open`, ...) for derived goals.
    pub intent: Option<Intent>,
    /// How the goal was derived, in words.
    pub derivation: String,
    /// The graph nodes the goal is about.
    pub nodes: Vec<String>,
    /// How each noun phrase of the instruction was grounded (derived goals).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub groundings: Vec<super::refer::Grounding>,
}

impl GoalTrace {
    /// The goal atoms as PDDL text, separated by spaces.
    pub fn text(&self) -> String {
        let v: Vec<&str> = self.facts.iter().map(|f| f.fact.as_str()).collect();
        v.join(" ")
    }
}

/// One goal atom of a compiled task: its predicate, the graph nodes it is
/// about and, for a setting, the level; compares equal to its PDDL text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalFact {
    /// The atom as PDDL text, as `problem.pddl` has it (`(on tv)`).
    pub fact: String,
    /// The predicate.
    pub predicate: Predicate,
    /// The graph ids of its node arguments, in order.
    pub nodes: Vec<String>,
    /// A `setting` atom's level key, its last argument.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub level: Option<String>,
}

impl std::fmt::Display for GoalFact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.fact)
    }
}

impl PartialEq<str> for GoalFact {
    fn eq(&self, other: &str) -> bool {
        self.fact == other
    }
}

impl PartialEq<&str> for GoalFact {
    fn eq(&self, other: &&str) -> bool {
        self.fact == *other
    }
}

impl PartialEq<String> for GoalFact {
    fn eq(&self, other: &String) -> bool {
        &self.fact == other
    }
}

/// A hypothesis edge and the fact it became.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HypothesisEntry {
    /// The edge's relation id.
    pub edge: String,
    /// Its confidence, when given.
    pub confidence: Option<f64>,
    /// The static fact it compiled to.
    pub fact: String,
}

/// A functional edge no action uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnusedEdge {
    /// The relation id.
    pub edge: String,
    /// The functional relation.
    pub relation: String,
    /// Why no action uses it.
    pub reason: String,
}

/// A node that is not a PDDL object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OmittedNode {
    /// The node id.
    pub node: String,
    /// Why.
    pub reason: String,
}

/// A label the category table does not know.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnknownLabel {
    /// The node id.
    pub node: String,
    /// The label.
    pub label: String,
    /// The categories taken from its edges (empty: none).
    pub fallback: Vec<String>,
}

impl Trace {
    /// The graph node id of a PDDL object name, if it is a node.
    pub fn node_of(&self, pddl: &str) -> Option<&str> {
        self.names
            .iter()
            .find(|e| e.pddl.eq_ignore_ascii_case(pddl))
            .map(|e| e.node.as_str())
    }

    /// The PDDL name of a graph node id.
    pub fn pddl_of(&self, node: &str) -> Option<&str> {
        self.names
            .iter()
            .find(|e| e.node == node)
            .map(|e| e.pddl.as_str())
    }

    /// The trace entry of an action schema.
    pub fn action(&self, name: &str) -> Option<&TraceAction> {
        self.actions
            .iter()
            .find(|a| a.name.eq_ignore_ascii_case(name))
    }

    /// The trace entry of an object.
    pub fn object(&self, name: &str) -> Option<&TraceObject> {
        self.objects
            .iter()
            .find(|o| o.name.eq_ignore_ascii_case(name))
    }

    /// The trace as pretty JSON (`trace.json`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// What one plan step means on the graph and for the robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepMeaning {
    /// The action schema.
    pub action: String,
    /// The Q5 primitive skill that executes it.
    pub skill: Skill,
    /// The affected graph node (or the place, for navigation).
    pub target: Option<String>,
    /// The graph node the hand touches.
    pub part: Option<String>,
    /// The box pose the skill moves to.
    pub pose: Option<Pose>,
    /// Each parameter with the graph node (or place) bound to it.
    pub bindings: Vec<(String, String)>,
    /// The functional edge the step uses, if any.
    pub edge: Option<String>,
    /// The edge's confidence when it is a hypothesis.
    pub hypothesis_confidence: Option<f64>,
    /// One line for people: `pull handle to open fridge`.
    pub text: String,
}

/// A plan step the trace cannot explain.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MapBackError {
    /// No action schema of that name.
    #[error("unknown action {0}")]
    UnknownAction(String),
    /// Wrong number of arguments.
    #[error("action {action} takes {expected} arguments, the step has {found}")]
    Arity {
        /// The action.
        action: String,
        /// Parameters of the schema.
        expected: usize,
        /// Arguments in the step.
        found: usize,
    },
    /// An argument that is no object of the task.
    #[error("unknown object {0}")]
    UnknownObject(String),
}

/// Maps one plan step, `(action args...)`, back to graph nodes and the Q5
/// skill that executes it.
pub fn map_back(trace: &Trace, action: &str, args: &[&str]) -> Result<StepMeaning, MapBackError> {
    let a = trace
        .action(action)
        .ok_or_else(|| MapBackError::UnknownAction(action.to_string()))?;
    if a.params.len() != args.len() {
        return Err(MapBackError::Arity {
            action: a.name.clone(),
            expected: a.params.len(),
            found: args.len(),
        });
    }
    let mut bindings = Vec::new();
    for (p, arg) in a.params.iter().zip(args) {
        let o = trace
            .object(arg)
            .ok_or_else(|| MapBackError::UnknownObject(arg.to_string()))?;
        bindings.push((p.clone(), o.node.clone().unwrap_or_else(|| o.name.clone())));
    }
    let bound = |param: &Option<String>| -> Option<(String, &str)> {
        let p = param.as_ref()?;
        let i = a.params.iter().position(|x| x == p)?;
        Some((bindings[i].1.clone(), args[i]))
    };
    let target = bound(&a.skill.target).map(|x| x.0);
    let part = bound(&a.skill.part).map(|x| x.0);
    let pose = bound(&a.skill.pose).and_then(|(_, obj)| trace.object(obj)?.pose);
    // The edge: the hypothesis or functional fact matching the relation atom.
    let mut edge = None;
    let mut hypothesis_confidence = None;
    if let Some((pred, ps)) = &a.relation {
        let atom_args: Vec<&str> = ps
            .iter()
            .filter_map(|p| a.params.iter().position(|x| x == p).map(|i| args[i]))
            .collect();
        let text = format!("({pred} {})", atom_args.join(" "));
        if let Some(f) = trace
            .init
            .iter()
            .find(|f| f.fact.eq_ignore_ascii_case(&text))
        {
            edge = f.edges.first().cloned();
        }
        if let Some(h) = trace
            .hypotheses
            .iter()
            .find(|h| h.fact.eq_ignore_ascii_case(&text))
        {
            hypothesis_confidence = Some(h.confidence.unwrap_or(0.5));
        }
    }
    let text = match (&part, &target) {
        _ if a.skill.skill == Skill::Navigate => {
            format!("navigate to {}", target.as_deref().unwrap_or("?"))
        }
        (Some(p), Some(t)) if a.skill.skill == Skill::Insert && p != t => {
            format!("insert the plug of {t} into {p} ({})", a.name)
        }
        (Some(p), Some(t)) if p != t => format!("{} {p} ({} {t})", a.skill.skill, a.name),
        (_, Some(t)) => format!("{} {t} ({})", a.skill.skill, a.name),
        _ => format!("{} ({})", a.skill.skill, a.name),
    };
    Ok(StepMeaning {
        action: a.name.clone(),
        skill: a.skill.skill,
        target,
        part,
        pose,
        bindings,
        edge,
        hypothesis_confidence,
        text,
    })
}
