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

/// Any finite float: tiny, huge, negative zero, subnormal; what a model or a
/// point-cloud pipeline can write, not only the 0.001 grid of annotations.
fn finite() -> BoxedStrategy<f64> {
    any::<f64>()
        .prop_filter("JSON has no NaN or infinity", |x| x.is_finite())
        .boxed()
}

/// A coordinate: on the annotation grid (canonical input), or any finite float (raw).
fn coord(range: std::ops::RangeInclusive<i32>, raw: bool) -> BoxedStrategy<f64> {
    if raw { finite() } else { milli(range).boxed() }
}

fn arb_bbox(raw: bool) -> impl Strategy<Value = BBox> {
    (
        [
            coord(-5000..=5000, raw),
            coord(-5000..=5000, raw),
            coord(0..=3000, raw),
        ],
        [
            coord(0..=2000, raw),
            coord(0..=2000, raw),
            coord(0..=2000, raw),
        ],
    )
        .prop_map(|(center, size)| BBox { center, size })
}

fn arb_graph() -> impl Strategy<Value = TaskGraph> {
    arb_graph_with(false)
}

/// Task graphs. Canonical (`raw` false): ids `n{i}`, spatial lists sorted and
/// without duplicates, floats on a 0.001 grid. Raw: arbitrary (possibly
/// repeated) ids, spatial lists in any order with duplicates, any finite
/// float; the reader must bring these to canonical form.
fn arb_graph_with(raw: bool) -> impl Strategy<Value = TaskGraph> {
    let id = if raw {
        ".{0,6}".boxed()
    } else {
        Just(String::new()).boxed()
    };
    let node = (
        ".{0,12}",
        select(vec![NodeKind::Object, NodeKind::Part]),
        prop::option::of("[a-z]{1,4}"),
        arb_state(),
        prop::option::of(arb_bbox(raw)),
        arb_extra(),
        id,
    );
    let spatial = if raw {
        prop::collection::vec(select(SpatialRelation::ALL.to_vec()), 0..7).boxed()
    } else {
        prop::collection::vec(select(SpatialRelation::ALL.to_vec()), 0..4)
            .prop_map(|mut s| {
                s.sort();
                s.dedup();
                s
            })
            .boxed()
    };
    let confidence = if raw {
        finite()
    } else {
        milli(1..=1000).boxed()
    };
    let edge = (
        "[a-z0-9]{1,4}",
        prop::option::of(select(FunctionalRelation::ALL.to_vec())),
        (".{0,3}", ".{0,6}", ".{0,3}", ".{0,6}"),
        spatial,
        prop::option::of(any::<bool>()),
        prop::option::of(confidence),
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
            move |(task, action, function, nodes, edges, goal, subgraph_id, scene_id, extra)| {
                TaskGraph {
                    task_instruction: task,
                    action_type: action,
                    function_type: function,
                    nodes: nodes
                        .into_iter()
                        .enumerate()
                        .map(|(i, (label, kind, part_of, state, bbox, extra, id))| Node {
                            id: if raw { id } else { format!("n{i}") },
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
                                spatial,
                                touch,
                                conf,
                                hyp,
                                extra,
                            )| {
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
    fn raw_graphs_read_back_in_canonical_form(g in arb_graph_with(true)) {
        // The reference, written here: the only normalization a read makes
        // to a graph the writer wrote is sorting and deduplicating spatial lists.
        let mut want = g.clone();
        for e in &mut want.edges {
            e.spatial.sort();
            e.spatial.dedup();
        }
        let text = to_canonical_json(&g);
        let back = parse_graph(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back, &want, "{}", text);
        // Bit for bit: no coordinate or confidence moves by an ulp.
        for (b, w) in back.nodes.iter().zip(&want.nodes) {
            if let (Some(bb), Some(wb)) = (&b.bbox, &w.bbox) {
                for k in 0..3 {
                    prop_assert_eq!(bb.center[k].to_bits(), wb.center[k].to_bits());
                    prop_assert_eq!(bb.size[k].to_bits(), wb.size[k].to_bits());
                }
            }
        }
        // The canonical form is a fixed point, and the findings are the same.
        prop_assert_eq!(to_canonical_json(&back), to_canonical_json(&want));
        let findings = |g: &TaskGraph| {
            let mut d: Vec<String> = validate(g).iter().map(ToString::to_string).collect();
            d.sort();
            d
        };
        prop_assert_eq!(findings(&back), findings(&want));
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

/// The project's annotation-form example graphs as JSON values (model-output
/// ones are left out: their edge ends are strings).
fn example_values() -> &'static [Value] {
    static EXAMPLES: std::sync::OnceLock<Vec<Value>> = std::sync::OnceLock::new();
    EXAMPLES.get_or_init(|| {
        let dir = std::path::PathBuf::from(
            std::env::var_os("CARGO_MANIFEST_DIR")
                .unwrap_or_else(|| env!("CARGO_MANIFEST_DIR").into()),
        )
        .join("../examples/graphs");
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                p.extension().is_some_and(|x| x == "json")
                    && !p
                        .file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("model_output"))
            })
            .collect();
        files.sort();
        let values: Vec<Value> = files
            .iter()
            .map(|f| {
                let text =
                    std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()))
            })
            .collect();
        assert!(values.len() >= 50, "only {} examples", values.len());
        values
    })
}

/// One structure-aware mutation of a valid graph, and what validation must
/// then say at which JSON path.
#[derive(Debug, Clone)]
enum Mutation {
    /// An edge's spatial relation becomes an unknown word.
    UnknownSpatial { edge: usize, word: String },
    /// An edge's functional relation becomes an unknown word.
    UnknownFunctional { edge: usize, word: String },
    /// An edge end names a node that does not exist.
    DanglingEnd { edge: usize },
    /// A node's id is duplicated onto another node.
    DuplicateId { node: usize },
    /// A confidence outside (0, 1].
    BadConfidence { edge: usize, value: f64 },
    /// Any value of the graph replaced by arbitrary JSON: only "no panic".
    Replace { pick: usize, with: Value },
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    let word = "[qxz]{3,8}";
    prop_oneof![
        (any::<usize>(), word).prop_map(|(edge, word)| Mutation::UnknownSpatial { edge, word }),
        (any::<usize>(), word).prop_map(|(edge, word)| Mutation::UnknownFunctional { edge, word }),
        any::<usize>().prop_map(|edge| Mutation::DanglingEnd { edge }),
        any::<usize>().prop_map(|node| Mutation::DuplicateId { node }),
        (
            any::<usize>(),
            prop_oneof![Just(0.0), Just(-0.5), Just(1.5), Just(7.0)]
        )
            .prop_map(|(edge, value)| Mutation::BadConfidence { edge, value }),
        (any::<usize>(), messy_leaf()).prop_map(|(pick, with)| Mutation::Replace { pick, with }),
    ]
}

/// Every value of `v` in a fixed order, as JSON pointers.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    out.push(at.clone());
    match v {
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| pointers(x, format!("{at}/{k}"), out)),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| pointers(x, format!("{at}/{i}"), out)),
        _ => {}
    }
}

/// Applies `m` to `g`; returns the (path, code) validation must report, or
/// `None` when the mutation does not apply or only "no panic" is promised.
fn mutate(g: &mut Value, m: &Mutation) -> Option<(String, &'static str)> {
    let edges = g["edges"].as_array().map_or(0, Vec::len);
    let nodes = g["nodes"].as_array().map_or(0, Vec::len);
    match m {
        Mutation::UnknownSpatial { edge, word } if edges > 0 => {
            let e = edge % edges;
            let list = g["edges"][e]["spatial_relations"].as_array_mut()?;
            if list.is_empty() {
                return None;
            }
            let j = edge % list.len();
            list[j] = Value::String(word.clone());
            Some((
                format!("edges[{e}].spatial_relations[{j}]"),
                "unknown-vocabulary",
            ))
        }
        Mutation::UnknownFunctional { edge, word } if edges > 0 => {
            let e = edge % edges;
            g["edges"][e].get("functional_relationship")?;
            g["edges"][e]["functional_relationship"] = Value::String(word.clone());
            Some((
                format!("edges[{e}].functional_relationship"),
                "unknown-vocabulary",
            ))
        }
        Mutation::DanglingEnd { edge } if edges > 0 => {
            let e = edge % edges;
            g["edges"][e]["object2"]["id"] = Value::String("no_such_node_anywhere".into());
            Some((format!("edges[{e}].object2.id"), "unknown-node"))
        }
        Mutation::DuplicateId { node } if nodes > 1 => {
            let i = node % nodes;
            let j = (i + 1) % nodes;
            let id = g["nodes"][i]["id"].clone();
            g["nodes"][j]["id"] = id;
            // The later of the two nodes is the duplicate.
            Some((format!("nodes[{}].id", i.max(j)), "duplicate-id"))
        }
        Mutation::BadConfidence { edge, value } if edges > 0 => {
            let e = edge % edges;
            g["edges"][e]["confidence"] = serde_json::json!(value);
            Some((format!("edges[{e}].confidence"), "confidence-range"))
        }
        Mutation::Replace { pick, with } => {
            let mut ptrs = Vec::new();
            pointers(g, String::new(), &mut ptrs);
            let p = &ptrs[pick % ptrs.len()];
            if let Some(slot) = g.pointer_mut(p) {
                *slot = with.clone();
            }
            None
        }
        _ => None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Random bytes almost never reach `validate`; mutations of the real
    /// example graphs do. Each targeted mutation must be reported with its
    /// code at its JSON path; any mutation leaves parsing and validation
    /// panic-free, and a refused graph names at least one problem.
    #[test]
    fn mutated_examples_are_reported_at_the_mutated_path(
        pick in any::<usize>(),
        muts in prop::collection::vec(arb_mutation(), 1..3),
    ) {
        let examples = example_values();
        let mut v = examples[pick % examples.len()].clone();
        let mut expected = Vec::new();
        // At most one targeted mutation (two could undo or shift each
        // other's finding), applied first on the valid graph; arbitrary
        // replacements last.
        let mut muts = muts;
        muts.sort_by_key(|m| matches!(m, Mutation::Replace { .. }));
        let targeted = muts.iter().filter(|m| !matches!(m, Mutation::Replace { .. })).count();
        if targeted > 1 {
            muts.drain(1..targeted);
        }
        for m in &muts {
            if let Some(e) = mutate(&mut v, m) {
                expected.push(e);
            }
        }
        let replaced = muts.iter().any(|m| matches!(m, Mutation::Replace { .. }));
        match from_value(v.clone()) {
            Ok(g) => {
                let diags = validate(&g);
                if !replaced {
                    for (path, code) in &expected {
                        prop_assert!(
                            diags.iter().any(|d| &d.path == path && d.code == *code),
                            "expected {} at {}, got {:?}\n{}", code, path, diags, v
                        );
                    }
                }
            }
            Err(e) => {
                // Only an arbitrary replacement may make the graph unreadable.
                prop_assert!(replaced, "a targeted mutation made it unreadable: {}\n{}", e, v);
                prop_assert!(!e.diagnostics().is_empty());
            }
        }
    }
}
