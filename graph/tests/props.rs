//! Property tests: serialize → parse is the identity, arbitrary input never
//! panics, vocabulary normalization is idempotent.

use indexmap::IndexMap;
use momagraph_graph::json::{from_value, parse_graph, parse_graph_bytes, to_canonical_json};
use momagraph_graph::model::*;
use momagraph_graph::validate::validate;
use momagraph_graph::vocab::{self, Vocabulary};
use proptest::prelude::*;
use proptest::sample::select;
use serde_json::Value;

fn milli(range: std::ops::RangeInclusive<i32>) -> impl Strategy<Value = f64> {
    range.prop_map(|k| f64::from(k) / 1000.0)
}

fn arb_extra() -> impl Strategy<Value = Extra> {
    prop::collection::vec(
        (
            "x_[a-z]{1,6}",
            prop_oneof![
                any::<i64>().prop_map(Value::from),
                ".{0,8}".prop_map(Value::from),
                any::<bool>().prop_map(Value::from),
                Just(Value::Null),
                prop::collection::vec(any::<i32>().prop_map(Value::from), 0..3)
                    .prop_map(Value::from),
            ],
        ),
        0..3,
    )
    .prop_map(|kv| kv.into_iter().collect::<IndexMap<_, _>>())
}

fn arb_state() -> impl Strategy<Value = NodeState> {
    (
        prop::option::of(select(vec![OnOff::On, OnOff::Off])),
        prop::option::of(select(vec![OpenClosed::Open, OpenClosed::Closed])),
        prop::option::of(select(vec![OnOff::On, OnOff::Off])),
        prop::option::of("[a-z0-9 ]{0,6}"),
        prop::option::of(any::<bool>()),
        arb_extra(),
    )
        .prop_map(|(power, door, water, setting, plugged, extra)| NodeState {
            power,
            door,
            water,
            setting,
            plugged,
            extra,
        })
}

fn arb_bbox() -> impl Strategy<Value = BBox> {
    (
        [milli(-5000..=5000), milli(-5000..=5000), milli(0..=3000)],
        [milli(0..=2000), milli(0..=2000), milli(0..=2000)],
    )
        .prop_map(|(center, size)| BBox { center, size })
}

fn arb_graph() -> impl Strategy<Value = TaskGraph> {
    let node = (
        ".{0,12}",
        select(vec![NodeKind::Object, NodeKind::Part]),
        prop::option::of("[a-z]{1,4}"),
        arb_state(),
        prop::option::of(arb_bbox()),
        arb_extra(),
    );
    let edge = (
        "[a-z0-9]{1,4}",
        prop::option::of(select(FunctionalRelation::ALL.to_vec())),
        (".{0,3}", ".{0,6}", ".{0,3}", ".{0,6}"),
        prop::collection::vec(select(SpatialRelation::ALL.to_vec()), 0..4),
        prop::option::of(any::<bool>()),
        prop::option::of(milli(1..=1000)),
        any::<bool>(),
        arb_extra(),
    );
    let goal = prop::option::of(prop::collection::vec(("[a-z]{1,4}", arb_state()), 0..3));
    (
        ".{0,30}",
        prop::option::of(select(ActionType::ALL.to_vec())),
        prop::option::of(select(FunctionType::ALL.to_vec())),
        prop::collection::vec(node, 0..6),
        prop::collection::vec(edge, 0..6),
        goal,
        prop::option::of("[a-z_/0-9]{0,10}"),
        prop::option::of("[a-z_0-9]{0,10}"),
        arb_extra(),
    )
        .prop_map(
            |(task, action, function, nodes, edges, goal, subgraph_id, scene_id, extra)| {
                TaskGraph {
                    task_instruction: task,
                    action_type: action,
                    function_type: function,
                    nodes: nodes
                        .into_iter()
                        .enumerate()
                        .map(|(i, (label, kind, part_of, state, bbox, extra))| Node {
                            id: format!("n{i}"),
                            label,
                            kind,
                            part_of,
                            state,
                            bbox,
                            extra,
                        })
                        .collect(),
                    edges: edges
                        .into_iter()
                        .map(
                            |(
                                rid,
                                functional,
                                (i1, l1, i2, l2),
                                mut spatial,
                                touch,
                                conf,
                                hyp,
                                extra,
                            )| {
                                spatial.sort();
                                spatial.dedup();
                                Edge {
                                    relation_id: rid,
                                    functional,
                                    object1: NodeRef { id: i1, label: l1 },
                                    object2: NodeRef { id: i2, label: l2 },
                                    spatial,
                                    is_touching: touch,
                                    confidence: conf,
                                    hypothesis: hyp,
                                    extra,
                                }
                            },
                        )
                        .collect(),
                    goal: goal.map(|g| {
                        g.into_iter()
                            .map(|(node, state)| GoalSpec { node, state })
                            .collect()
                    }),
                    subgraph_id,
                    scene_id,
                    extra,
                    uninterpreted: Uninterpreted::default(),
                }
            },
        )
}

fn messy_leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        (-3i32..3).prop_map(Value::from),
        (-2.0f64..2.0).prop_map(Value::from),
        select(vec![
            "control",
            "OPEN OR CLOSE",
            "providepower",
            "left of",
            "higher",
            "contrl",
            "part",
            "object",
            "on",
            "off",
            "open",
            "closed",
            "maybe",
            "",
            "handle",
            "tv",
            "n0",
            "n1",
            "Handle",
            "TV",
            "touching",
            "far",
            "close",
        ])
        .prop_map(Value::from),
        ".{0,4}".prop_map(Value::from),
    ]
}

fn messy_value() -> impl Strategy<Value = Value> {
    let keys = select(vec![
        "center", "size", "power", "door", "setting", "plugged", "node", "state", "x", "id",
        "label",
    ]);
    messy_leaf().prop_recursive(3, 24, 4, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::from),
            prop::collection::vec((keys.clone(), inner), 0..4).prop_map(|kv| {
                Value::Object(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
            }),
        ]
    })
}

fn messy_object(keys: &'static [&'static str]) -> impl Strategy<Value = Value> {
    prop::collection::vec((select(keys.to_vec()), messy_value()), 0..7)
        .prop_map(|kv| Value::Object(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect()))
}

const NODE_FIELDS: &[&str] = &[
    "id", "label", "kind", "part_of", "state", "bbox", "x_color", "lable",
];
const EDGE_FIELDS: &[&str] = &[
    "relation_id",
    "functional_relationship",
    "spatial_relations",
    "is_touching",
    "confidence",
    "hypothesis",
    "x_note",
    "spatial_relation",
];
const TOP_FIELDS: &[&str] = &[
    "task_instruction",
    "action_type",
    "function_type",
    "goal",
    "subgraph_id",
    "scene_id",
    "x_v",
];

/// JSON shaped like a graph whose fields hold arbitrary, often wrong, values.
fn arb_messy_value() -> impl Strategy<Value = Value> {
    let name = select(vec![
        "handle",
        "tv",
        "n0",
        "Handle",
        "TV",
        "handle2",
        "lamp switch",
    ]);
    let node = prop_oneof![
        1 => messy_leaf(),
        3 => name.clone().prop_map(Value::from),
        6 => (name.clone(), messy_object(NODE_FIELDS)).prop_map(|(id, mut o)| {
            o["id"] = Value::from(id);
            o
        }),
    ];
    let end = prop_oneof![
        1 => messy_leaf(),
        4 => name.clone().prop_map(Value::from),
        4 => (name, messy_object(&["label", "x_ref"])).prop_map(|(id, mut o)| {
            o["id"] = Value::from(id);
            o
        }),
    ];
    let edge = (messy_object(EDGE_FIELDS), end.clone(), end).prop_map(|(mut e, a, b)| {
        e["object1"] = a;
        e["object2"] = b;
        e
    });
    (
        messy_object(TOP_FIELDS),
        prop::collection::vec(node, 0..5),
        prop::collection::vec(edge, 0..5),
    )
        .prop_map(|(mut top, nodes, edges)| {
            top["nodes"] = Value::from(nodes);
            top["edges"] = Value::from(edges);
            top
        })
}

fn respell(canonical: &str, seps: &[&str], upper: &[bool]) -> String {
    let mut out = String::new();
    for (i, part) in canonical.split('_').enumerate() {
        if i > 0 {
            out.push_str(seps[i % seps.len()]);
        }
        if upper[i % upper.len()] {
            out.push_str(&part.to_uppercase());
        } else {
            out.push_str(part);
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn serialize_then_parse_is_identity(g in arb_graph()) {
        let text = to_canonical_json(&g);
        let back = parse_graph(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back, &g, "{}", text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..256)) {
        if let Ok(g) = parse_graph_bytes(&bytes) {
            let _ = validate(&g);
        }
    }

    #[test]
    fn json_like_text_never_panics(text in r#"[\[\]{}":,0-9a-z_ .\-\\]{0,200}"#) {
        if let Ok(g) = parse_graph(&text) {
            let _ = validate(&g);
        }
    }

    #[test]
    fn messy_graphs_never_panic_and_round_trip(v in arb_messy_value()) {
        if let Ok(g) = from_value(v) {
            let _ = validate(&g);
            let text = to_canonical_json(&g);
            let back = parse_graph(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
            prop_assert_eq!(&back, &g, "{}", text);
            // The same problems (raw fields may come back in canonical field order).
            let sorted = |g: &TaskGraph| {
                let mut d: Vec<String> = validate(g).iter().map(ToString::to_string).collect();
                d.sort();
                d
            };
            prop_assert_eq!(sorted(&back), sorted(&g));
        }
    }

    #[test]
    fn key_normalization_is_idempotent(s in ".{0,20}") {
        let k = vocab::key(&s);
        prop_assert_eq!(vocab::key(&k), k.clone());
        if let Some(r) = FunctionalRelation::parse_lenient(&s) {
            prop_assert_eq!(FunctionalRelation::parse_lenient(r.as_str()), Some(r));
            prop_assert_eq!(FunctionalRelation::parse_lenient(&k), Some(r));
        }
        if let Some(r) = SpatialRelation::parse_lenient(&s) {
            prop_assert_eq!(SpatialRelation::parse_lenient(r.as_str()), Some(r));
        }
    }

    #[test]
    fn respelt_vocabulary_normalizes_to_canonical(
        seps in prop::collection::vec(select(vec!["_", " ", "-", "", "  ", "/"]), 1..4),
        upper in prop::collection::vec(any::<bool>(), 1..4),
        brackets in any::<bool>(),
    ) {
        let wrap = |s: String| if brackets { format!("[{s}]") } else { s };
        for r in FunctionalRelation::ALL {
            let s = wrap(respell(r.as_str(), &seps, &upper));
            prop_assert_eq!(FunctionalRelation::parse_lenient(&s), Some(r), "{}", s);
        }
        for r in SpatialRelation::ALL {
            let s = wrap(respell(r.as_str(), &seps, &upper));
            prop_assert_eq!(SpatialRelation::parse_lenient(&s), Some(r), "{}", s);
        }
        for r in FunctionType::ALL {
            let s = wrap(respell(r.as_str(), &seps, &upper));
            prop_assert_eq!(FunctionType::parse_lenient(&s), Some(r), "{}", s);
        }
    }
}
