//! Generated houses: task scene graphs of a whole home, for benchmarks and
//! property tests of the compiler's task focus (issue 20).
//!
//! A house is a grid of square rooms, 5 m wide, 6 m apart (so no two rooms'
//! objects are within reach of one standing pose). Every room holds the
//! same kinds of things at the same spots, with boxes on every node:
//!
//! - a ceiling lamp with its wall switch (`control`),
//! - a floor lamp with its switch (`control`) and the outlet it plugs into
//!   (`power_by`; plugged in or not),
//! - a TV with a remote (portable) on the coffee table in front of it
//!   (`control`), and a sofa,
//! - a cabinet, a window and a door, each with its handle (`open_or_close`),
//! - a heater with its knob (`adjust`), far from the TV,
//! - ten pieces of furniture scattered over the room, in no functional edge
//!   (the task-irrelevant clutter).
//!
//! That is 27 nodes and 11 edges a room (10,800 nodes and 4,400 edges for
//! 400 rooms). States are drawn per room from a seeded generator, so a room
//! is the same whatever the house's size: adding rooms at the end of the
//! grid changes no existing room. The goal (explicit, top-level) asks, in
//! each goal room, for the floor lamp and the TV on and the cabinet open.

use crate::model::{
    BBox, Edge, Extra, FunctionalRelation, GoalSpec, Node, NodeKind, NodeRef, NodeState, OnOff,
    OpenClosed, SpatialRelation, TaskGraph,
};

/// Distance between the origins of neighbouring rooms, metres.
pub const ROOM_PITCH_M: f64 = 6.0;

/// Nodes per room.
pub const NODES_PER_ROOM: usize = 27;

/// Edges per room.
pub const EDGES_PER_ROOM: usize = 11;

/// What to generate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct House {
    /// Number of rooms.
    pub rooms: usize,
    /// Rooms per grid row (`None`: the smallest square grid that holds them).
    pub columns: Option<usize>,
    /// The rooms the goal is in (indices below `rooms`).
    pub goal_rooms: Vec<usize>,
    /// Seed of the room states.
    pub seed: u64,
}

impl House {
    /// A house of `rooms` rooms with the goal in `k` rooms far apart
    /// ([`far_rooms`]).
    pub fn new(rooms: usize, k: usize) -> House {
        House {
            rooms,
            columns: None,
            goal_rooms: far_rooms(rooms, k),
            seed: 20,
        }
    }

    /// Rooms per grid row.
    pub fn columns(&self) -> usize {
        self.columns.unwrap_or_else(|| {
            let mut c = 1;
            while c * c < self.rooms {
                c += 1;
            }
            c
        })
    }

    /// The origin (south-west corner) of room `r`, metres.
    pub fn origin(&self, r: usize) -> [f64; 2] {
        let c = self.columns().max(1);
        [(r % c) as f64 * ROOM_PITCH_M, (r / c) as f64 * ROOM_PITCH_M]
    }
}

/// `k` rooms spread over the grid's row-major order: the first, the last
/// and evenly between them (one room: the last, farthest from the robot's
/// start at the origin).
pub fn far_rooms(rooms: usize, k: usize) -> Vec<usize> {
    if rooms == 0 || k == 0 {
        return Vec::new();
    }
    if k == 1 {
        return vec![rooms - 1];
    }
    let mut v: Vec<usize> = (0..k).map(|i| i * (rooms - 1) / (k - 1)).collect();
    v.dedup();
    v
}

/// The node id of thing `what` in room `r` (`r12_floor_lamp`).
pub fn node_id(r: usize, what: &str) -> String {
    format!("r{r}_{what}")
}

/// SplitMix64: a small, seeded, platform-independent generator.
#[derive(Debug, Clone)]
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn coin(&mut self) -> bool {
        self.next() & 1 == 1
    }
    /// Uniform in [-a, a].
    fn jitter(&mut self, a: f64) -> f64 {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * a
    }
}

struct Room<'a> {
    r: usize,
    o: [f64; 2],
    nodes: &'a mut Vec<Node>,
    edges: &'a mut Vec<Edge>,
    n_edges: usize,
}

impl Room<'_> {
    fn node(
        &mut self,
        what: &str,
        label: &str,
        part_of: Option<&str>,
        state: NodeState,
        at: [f64; 3],
        size: [f64; 3],
    ) {
        self.nodes.push(Node {
            id: node_id(self.r, what),
            label: label.into(),
            kind: if part_of.is_some() {
                NodeKind::Part
            } else {
                NodeKind::Object
            },
            part_of: part_of.map(|w| node_id(self.r, w)),
            state,
            bbox: Some(BBox {
                center: [self.o[0] + at[0], self.o[1] + at[1], at[2]],
                size,
            }),
            extra: Extra::default(),
        });
    }

    fn edge(
        &mut self,
        rel: Option<FunctionalRelation>,
        a: &str,
        b: &str,
        spatial: Vec<SpatialRelation>,
        touching: bool,
    ) {
        let end = |w: &str| NodeRef {
            id: node_id(self.r, w),
            label: String::new(),
        };
        self.edges.push(Edge {
            relation_id: format!("r{}_e{}", self.r, self.n_edges),
            functional: rel,
            object1: end(a),
            object2: end(b),
            spatial,
            is_touching: Some(touching),
            confidence: None,
            hypothesis: false,
            extra: Extra::default(),
        });
        self.n_edges += 1;
    }
}

fn power(on: bool) -> NodeState {
    NodeState {
        power: Some(if on { OnOff::On } else { OnOff::Off }),
        ..NodeState::default()
    }
}

fn door(open: bool) -> NodeState {
    NodeState {
        door: Some(if open {
            OpenClosed::Open
        } else {
            OpenClosed::Closed
        }),
        ..NodeState::default()
    }
}

const CLUTTER: [&str; 8] = [
    "chair",
    "plant",
    "bookshelf",
    "nightstand",
    "shelf",
    "rug",
    "wardrobe",
    "curtain",
];

/// Spots of the clutter (room coordinates), away from the functional things.
const SPOTS: [[f64; 2]; 10] = [
    [1.6, 1.7],
    [1.6, 3.4],
    [3.4, 3.4],
    [3.6, 2.0],
    [2.0, 2.6],
    [3.0, 2.9],
    [1.2, 2.9],
    [3.4, 4.3],
    [1.7, 4.3],
    [2.6, 3.6],
];

fn room(house: &House, r: usize, nodes: &mut Vec<Node>, edges: &mut Vec<Edge>) {
    use FunctionalRelation::{Adjust, Control, OpenOrClose, PowerBy};
    use SpatialRelation::{Close, Far, HigherThan, InFrontOf, Touching};
    let mut rng = Rng(house.seed ^ (r as u64).wrapping_mul(0xA24B_AED4_963E_E407));
    let mut rm = Room {
        r,
        o: house.origin(r),
        nodes,
        edges,
        n_edges: 0,
    };
    let small = [0.05, 0.05, 0.05];
    let def = NodeState::default;
    let on = rng.coin();
    rm.node(
        "ceiling_lamp",
        "lamp",
        None,
        power(on),
        [2.5, 2.5, 2.6],
        [0.4, 0.4, 0.2],
    );
    rm.node(
        "ceiling_switch",
        "switch",
        Some("ceiling_lamp"),
        def(),
        [0.7, 2.5, 1.2],
        small,
    );
    rm.edge(
        Some(Control),
        "ceiling_switch",
        "ceiling_lamp",
        vec![],
        false,
    );

    let plugged = rng.coin();
    let mut st = power(false);
    st.plugged = Some(plugged);
    rm.node(
        "floor_lamp",
        "lamp",
        None,
        st,
        [0.8, 0.8, 0.8],
        [0.3, 0.3, 1.6],
    );
    rm.node(
        "floor_switch",
        "switch",
        Some("floor_lamp"),
        def(),
        [0.8, 0.8, 1.2],
        small,
    );
    rm.node(
        "outlet",
        "outlet",
        None,
        def(),
        [0.7, 1.3, 0.3],
        [0.02, 0.08, 0.12],
    );
    rm.edge(
        Some(Control),
        "floor_switch",
        "floor_lamp",
        vec![Touching],
        true,
    );
    rm.edge(Some(PowerBy), "outlet", "floor_lamp", vec![Close], false);

    rm.node(
        "tv",
        "tv",
        None,
        power(false),
        [4.3, 2.5, 1.0],
        [0.1, 1.2, 0.7],
    );
    rm.node(
        "coffee_table",
        "table",
        None,
        def(),
        [2.8, 1.3, 0.25],
        [1.0, 0.6, 0.5],
    );
    rm.node(
        "remote",
        "remote",
        None,
        def(),
        [2.8, 1.3, 0.52],
        [0.15, 0.05, 0.03],
    );
    rm.node(
        "sofa",
        "sofa",
        None,
        def(),
        [2.8, 0.75, 0.4],
        [1.6, 0.6, 0.8],
    );
    rm.edge(Some(Control), "remote", "tv", vec![InFrontOf], false);
    rm.edge(
        None,
        "remote",
        "coffee_table",
        vec![HigherThan, Touching],
        true,
    );
    rm.edge(None, "sofa", "coffee_table", vec![Close], false);

    let open = rng.coin();
    rm.node(
        "cabinet",
        "cabinet",
        None,
        door(open && r % 3 == 0),
        [4.3, 4.3, 0.5],
        [0.6, 0.5, 1.0],
    );
    rm.node(
        "cabinet_handle",
        "handle",
        Some("cabinet"),
        def(),
        [4.0, 4.3, 0.7],
        small,
    );
    rm.edge(
        Some(OpenOrClose),
        "cabinet_handle",
        "cabinet",
        vec![Touching],
        true,
    );

    let open = rng.coin();
    rm.node(
        "window",
        "window",
        None,
        door(open),
        [2.5, 4.4, 1.5],
        [1.0, 0.05, 1.0],
    );
    rm.node(
        "window_handle",
        "handle",
        Some("window"),
        def(),
        [2.9, 4.38, 1.2],
        small,
    );
    rm.edge(
        Some(OpenOrClose),
        "window_handle",
        "window",
        vec![Touching],
        true,
    );

    rm.node(
        "door",
        "door",
        None,
        door(rng.coin()),
        [4.4, 0.9, 1.0],
        [0.05, 0.8, 2.0],
    );
    rm.node(
        "door_handle",
        "handle",
        Some("door"),
        def(),
        [4.37, 1.2, 1.0],
        small,
    );
    rm.edge(
        Some(OpenOrClose),
        "door_handle",
        "door",
        vec![Touching],
        true,
    );

    rm.node(
        "heater",
        "heater",
        None,
        power(false),
        [0.8, 4.2, 0.4],
        [0.6, 0.2, 0.6],
    );
    rm.node(
        "heater_knob",
        "knob",
        Some("heater"),
        def(),
        [1.0, 4.1, 0.6],
        small,
    );
    rm.edge(Some(Adjust), "heater_knob", "heater", vec![Touching], true);
    rm.edge(None, "heater", "tv", vec![Far], false);

    for (k, spot) in SPOTS.iter().enumerate() {
        let label = CLUTTER[(rng.next() % CLUTTER.len() as u64) as usize];
        let at = [spot[0] + rng.jitter(0.1), spot[1] + rng.jitter(0.1), 0.3];
        rm.node(
            &format!("{label}{k}"),
            label,
            None,
            def(),
            at,
            [0.3, 0.3, 0.6],
        );
    }
}

/// Generates the house.
pub fn house(spec: &House) -> TaskGraph {
    let mut nodes = Vec::with_capacity(spec.rooms * NODES_PER_ROOM);
    let mut edges = Vec::with_capacity(spec.rooms * EDGES_PER_ROOM);
    for r in 0..spec.rooms {
        room(spec, r, &mut nodes, &mut edges);
    }
    let mut goal = Vec::new();
    for &r in spec.goal_rooms.iter().filter(|&&r| r < spec.rooms) {
        goal.push(GoalSpec {
            node: node_id(r, "floor_lamp"),
            state: power(true),
        });
        goal.push(GoalSpec {
            node: node_id(r, "tv"),
            state: power(true),
        });
        goal.push(GoalSpec {
            node: node_id(r, "cabinet"),
            state: door(true),
        });
    }
    let rooms: Vec<String> = spec.goal_rooms.iter().map(|r| format!("r{r}")).collect();
    TaskGraph {
        task_instruction: format!(
            "Turn on the floor lamp and the TV and open the cabinet in rooms {}.",
            rooms.join(", ")
        ),
        action_type: None,
        function_type: None,
        nodes,
        edges,
        goal: Some(goal),
        subgraph_id: Some(format!("generated/house-{}", spec.rooms)),
        scene_id: None,
        extra: Extra::default(),
        uninterpreted: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_house_has_its_rooms_nodes_and_a_valid_graph() {
        let h = House::new(9, 3);
        assert_eq!(h.goal_rooms, [0, 4, 8]);
        assert_eq!(h.columns(), 3);
        let g = house(&h);
        assert_eq!(g.nodes.len(), 9 * NODES_PER_ROOM);
        assert_eq!(g.edges.len(), 9 * EDGES_PER_ROOM);
        assert!(g.nodes.iter().all(|n| n.bbox.is_some()));
        let d = crate::validate(&g);
        assert!(!crate::has_errors(&d), "{d:?}");
        assert_eq!(g.goal.as_ref().map(Vec::len), Some(9));
    }

    #[test]
    fn rooms_do_not_depend_on_the_house_size() {
        let mut small = House::new(4, 1);
        small.columns = Some(2);
        let mut big = small.clone();
        big.rooms = 10;
        let (a, b) = (house(&small), house(&big));
        assert_eq!(a.nodes[..], b.nodes[..a.nodes.len()]);
        assert_eq!(a.edges[..], b.edges[..a.edges.len()]);
        assert_eq!(a.goal, b.goal);
    }
}
