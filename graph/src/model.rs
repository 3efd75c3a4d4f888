//! The task scene graph (MomaGraph) data model.
//!
//! These types are the in-memory form of a graph after parsing and
//! normalization: vocabulary is canonical enums, node references are ids.
//! The JSON forms (annotation and model-output) are read and written by the
//! `json` module; unknown extra fields are kept in `extra` maps so that a
//! round trip does not drop them, and so are known fields whose value the
//! reader could not interpret, with the reader's reasons in
//! [`TaskGraph::uninterpreted`].

use indexmap::IndexMap;

use crate::diagnostic::Diagnostic;

/// Extra JSON fields a tool does not know, kept verbatim for round trips.
pub type Extra = IndexMap<String, serde_json::Value>;

/// Known fields that the reader kept raw in an `extra` map because it could
/// not interpret their values, each with the problems it found there.
///
/// Keyed by the JSON path of the field (`edges[0].confidence`,
/// `nodes[1].state.power`); a field has one problem, or one per bad element
/// of a list (`edges[0].spatial_relations[2]`). The reader records each
/// problem once; validation reports those of the fields still kept raw,
/// without interpreting the values again. Graphs built in code start empty.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Uninterpreted {
    by_field: IndexMap<String, Vec<Diagnostic>>,
}

impl Uninterpreted {
    /// Records the problems of the field at `path` (replacing earlier ones).
    pub fn insert(&mut self, path: impl Into<String>, problems: Vec<Diagnostic>) {
        self.by_field.insert(path.into(), problems);
    }

    /// The problems of the field at `path`; empty when it has none.
    pub fn get(&self, path: &str) -> &[Diagnostic] {
        self.by_field.get(path).map_or(&[], Vec::as_slice)
    }

    /// Forgets the problems of the field at `path` (for code that fixes it).
    pub fn remove(&mut self, path: &str) -> Option<Vec<Diagnostic>> {
        self.by_field.shift_remove(path)
    }

    /// Whether no field is recorded.
    pub fn is_empty(&self) -> bool {
        self.by_field.is_empty()
    }

    /// How many fields are recorded.
    pub fn len(&self) -> usize {
        self.by_field.len()
    }

    /// The recorded fields in reading order, each with its problems.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &[Diagnostic])> {
        self.by_field
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_slice()))
    }
}

/// A functional relation: how the trigger (object1) affects object2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FunctionalRelation {
    /// Open or close a container, door or window (e.g. a handle opens a fridge).
    OpenOrClose,
    /// Adjust a parameter (a knob adjusts a burner or thermostat).
    Adjust,
    /// Control a device (a remote or switch controls a TV or light).
    Control,
    /// Activate a function (a button activates a drain, a faucet handle water).
    Activate,
    /// Provide power (an outlet powers a toaster); written `power_by`.
    PowerBy,
    /// Pair or assemble (a lid pairs with a pot).
    PairWith,
}

impl FunctionalRelation {
    /// All relations in canonical order.
    pub const ALL: [FunctionalRelation; 6] = [
        FunctionalRelation::OpenOrClose,
        FunctionalRelation::Adjust,
        FunctionalRelation::Control,
        FunctionalRelation::Activate,
        FunctionalRelation::PowerBy,
        FunctionalRelation::PairWith,
    ];

    /// The canonical spelling used on output.
    pub fn as_str(self) -> &'static str {
        match self {
            FunctionalRelation::OpenOrClose => "open_or_close",
            FunctionalRelation::Adjust => "adjust",
            FunctionalRelation::Control => "control",
            FunctionalRelation::Activate => "activate",
            FunctionalRelation::PowerBy => "power_by",
            FunctionalRelation::PairWith => "pair_with",
        }
    }
}

/// A spatial relation between the two objects of an edge (object1 REL object2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SpatialRelation {
    /// object1 is left of object2 (larger y in the robot frame).
    LeftOf,
    /// object1 is right of object2.
    RightOf,
    /// object1 is in front of object2 (smaller x: nearer the robot).
    InFrontOf,
    /// object1 is behind object2.
    Behind,
    /// object1 is higher than object2.
    HigherThan,
    /// object1 is lower than object2.
    LowerThan,
    /// the two are within reach of each other.
    Close,
    /// the two are far apart (navigation needed between them).
    Far,
    /// the two touch.
    Touching,
}

impl SpatialRelation {
    /// All relations in canonical order.
    pub const ALL: [SpatialRelation; 9] = [
        SpatialRelation::LeftOf,
        SpatialRelation::RightOf,
        SpatialRelation::InFrontOf,
        SpatialRelation::Behind,
        SpatialRelation::HigherThan,
        SpatialRelation::LowerThan,
        SpatialRelation::Close,
        SpatialRelation::Far,
        SpatialRelation::Touching,
    ];

    /// The canonical spelling used on output.
    pub fn as_str(self) -> &'static str {
        match self {
            SpatialRelation::LeftOf => "left_of",
            SpatialRelation::RightOf => "right_of",
            SpatialRelation::InFrontOf => "in_front_of",
            SpatialRelation::Behind => "behind",
            SpatialRelation::HigherThan => "higher_than",
            SpatialRelation::LowerThan => "lower_than",
            SpatialRelation::Close => "close",
            SpatialRelation::Far => "far",
            SpatialRelation::Touching => "touching",
        }
    }
}

/// The primitive action type a task needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ActionType {
    /// Press a button, switch or remote.
    Press,
    /// Rotate a knob or faucet handle.
    Rotate,
    /// Pull a handle or drawer.
    Pull,
    /// Push a door or drawer.
    Push,
    /// Open (generic).
    Open,
    /// Close (generic).
    Close,
    /// Insert (a plug into an outlet).
    Insert,
}

impl ActionType {
    /// All action types in canonical order.
    pub const ALL: [ActionType; 7] = [
        ActionType::Press,
        ActionType::Rotate,
        ActionType::Pull,
        ActionType::Push,
        ActionType::Open,
        ActionType::Close,
        ActionType::Insert,
    ];

    /// The canonical spelling used on output.
    pub fn as_str(self) -> &'static str {
        match self {
            ActionType::Press => "press",
            ActionType::Rotate => "rotate",
            ActionType::Pull => "pull",
            ActionType::Push => "push",
            ActionType::Open => "open",
            ActionType::Close => "close",
            ActionType::Insert => "insert",
        }
    }
}

/// The kind of function a task exercises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FunctionType {
    /// Change a setting (temperature, heat level).
    ParameterAdjustment,
    /// Switch a device on or off.
    DeviceControl,
    /// Open or close something.
    OpenCloseControl,
    /// Start or stop water.
    WaterFlowControl,
    /// Give a device power.
    PowerSupply,
    /// Anything else a device does (flush, brew).
    SpecialFunction,
    /// Put parts together (lid on pot).
    Assembly,
}

impl FunctionType {
    /// All function types in canonical order.
    pub const ALL: [FunctionType; 7] = [
        FunctionType::ParameterAdjustment,
        FunctionType::DeviceControl,
        FunctionType::OpenCloseControl,
        FunctionType::WaterFlowControl,
        FunctionType::PowerSupply,
        FunctionType::SpecialFunction,
        FunctionType::Assembly,
    ];

    /// The canonical spelling used on output.
    pub fn as_str(self) -> &'static str {
        match self {
            FunctionType::ParameterAdjustment => "parameter_adjustment",
            FunctionType::DeviceControl => "device_control",
            FunctionType::OpenCloseControl => "open_close_control",
            FunctionType::WaterFlowControl => "water_flow_control",
            FunctionType::PowerSupply => "power_supply",
            FunctionType::SpecialFunction => "special_function",
            FunctionType::Assembly => "assembly",
        }
    }
}

/// Whether a node is a whole object or an interactive part of one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum NodeKind {
    /// A whole object (fridge, TV, remote).
    #[default]
    Object,
    /// An interactive part (handle, knob, button) of another node.
    Part,
}

/// On/off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OnOff {
    /// On.
    On,
    /// Off.
    Off,
}

/// Open/closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OpenClosed {
    /// Open.
    Open,
    /// Closed.
    Closed,
}

/// The observable state of a node; every field is optional (unknown).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeState {
    /// Power on/off (devices, lights).
    pub power: Option<OnOff>,
    /// Door open/closed (containers, doors, windows).
    pub door: Option<OpenClosed>,
    /// Water flowing on/off (faucets, drains closed = water stays).
    pub water: Option<OnOff>,
    /// A setting level (`"high"`, `"22C"`, ...).
    pub setting: Option<String>,
    /// Whether a plug is in its outlet.
    pub plugged: Option<bool>,
    /// Other state fields, kept verbatim.
    pub extra: Extra,
}

impl NodeState {
    /// Whether no state field is known.
    pub fn is_empty(&self) -> bool {
        self.power.is_none()
            && self.door.is_none()
            && self.water.is_none()
            && self.setting.is_none()
            && self.plugged.is_none()
            && self.extra.is_empty()
    }
}

/// An axis-aligned 3-D box in the robot frame (x forward, y left, z up), metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BBox {
    /// Centre point.
    pub center: [f64; 3],
    /// Extent along x, y, z (all non-negative).
    pub size: [f64; 3],
}

/// A node: an object or an interactive part.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Unique id within the graph (`fridge`, `handle2`).
    pub id: String,
    /// Category label as the annotator or model wrote it (`handle`).
    pub label: String,
    /// Object or part.
    pub kind: NodeKind,
    /// For parts: the id of the whole.
    pub part_of: Option<String>,
    /// Known state.
    pub state: NodeState,
    /// Optional 3-D box.
    pub bbox: Option<BBox>,
    /// Unknown fields, kept verbatim.
    pub extra: Extra,
}

/// A reference from an edge to a node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeRef {
    /// The node id.
    pub id: String,
    /// The label as written on the edge (may be empty in model-output form).
    pub label: String,
}

/// An edge from a trigger (object1) to an affected object (object2).
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    /// The edge's id as given (annotation form) or derived (`e1`, ...).
    pub relation_id: String,
    /// The functional relation, if any.
    pub functional: Option<FunctionalRelation>,
    /// The trigger.
    pub object1: NodeRef,
    /// The affected object.
    pub object2: NodeRef,
    /// Spatial relations, object1 REL object2, canonical order, no duplicates.
    pub spatial: Vec<SpatialRelation>,
    /// Whether the two touch (the dataset's `is_touching`).
    pub is_touching: Option<bool>,
    /// Confidence in (0, 1] of a hypothesised functional edge.
    pub confidence: Option<f64>,
    /// Whether the functional edge is a hypothesis not yet confirmed.
    pub hypothesis: bool,
    /// Unknown fields, kept verbatim.
    pub extra: Extra,
}

/// A desired state of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct GoalSpec {
    /// The node id.
    pub node: String,
    /// The state it must reach (only the given fields matter).
    pub state: NodeState,
}

/// A task scene graph: the instruction plus task-relevant nodes and edges.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TaskGraph {
    /// The natural-language task.
    pub task_instruction: String,
    /// The primitive action type, if given.
    pub action_type: Option<ActionType>,
    /// The function type, if given.
    pub function_type: Option<FunctionType>,
    /// Nodes.
    pub nodes: Vec<Node>,
    /// Edges.
    pub edges: Vec<Edge>,
    /// An explicit goal; derived from the instruction when absent.
    pub goal: Option<Vec<GoalSpec>>,
    /// Dataset subgraph id.
    pub subgraph_id: Option<String>,
    /// Dataset scene id.
    pub scene_id: Option<String>,
    /// Unknown top-level fields, kept verbatim.
    pub extra: Extra,
    /// Known fields at any level kept raw because they could not be
    /// interpreted, with the reader's problems (see [`Uninterpreted`]).
    pub uninterpreted: Uninterpreted,
}

impl TaskGraph {
    /// The node with this id, if any.
    pub fn node(&self, id: &str) -> Option<&Node> {
        self.nodes.iter().find(|n| n.id == id)
    }
}
