//! The fast path of the reward: a model's `Answer:` JSON (or a ground-truth
//! graph) read straight into the reduced form the reward compares
//! ([`ScoreGraph`]), without a `serde_json::Value` tree or a
//! [`momagraph_graph::TaskGraph`] in between, borrowing labels from the
//! input where they need no change.
//!
//! The fast path gives exactly the result of the full path
//! ([`crate::parse::parse_output`], [`momagraph_graph::json::from_value`],
//! [`ScoreGraph::from_graph`]) or declines: it only takes outputs whose JSON
//! is strict (no repair needed) and whose graph the reader would accept, and
//! returns `None` for everything else (code fences, repairs, truncation, a
//! shape the reader refuses, numeric ids, a ground truth written as a JSON
//! string), which the callers then send through the full path. A property
//! test (`vlm/tests/fast_path.rs`) holds the two equal on generated,
//! repaired and malformed outputs.
//!
//! What it mirrors, rule by rule: the answer region (after the last
//! `Answer:`, else the whole text) and its first JSON value, read the way
//! serde_json reads a `Value` (the same deserializer, every value through
//! `deserialize_any`, so number ranges and the nesting limit are the same;
//! a repeated key keeps its last value); the required keys of the format
//! reward; derived node ids numbered for duplicates; edge ends resolved by
//! exact id, then by derived id; vocabulary words in canonical spelling,
//! unknown words by their normalized spelling, `none`/`null`/empty as
//! absent; spatial sets split into known relations and other words.

use std::borrow::Cow;
use std::fmt;
use std::sync::OnceLock;

use momagraph_graph::json::{ParseOptions, derive_id};
use momagraph_graph::model::{ActionType, FunctionalRelation, SpatialRelation};
use momagraph_graph::vocab::Vocabulary;
use serde::de::{self, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};

use crate::parse::answer_start;
use crate::reward::{ScoreEdge, ScoreGraph, normalize_cow, spatial_bit};

/// A model output reduced by the fast path.
#[derive(Debug, Clone, PartialEq)]
pub struct FastOutput<'a> {
    /// The reduced graph of the answer.
    pub graph: ScoreGraph<Cow<'a, str>>,
    /// The format reward's condition: all required keys present.
    pub well_formed: bool,
}

/// Reduces a raw model output, or `None` when the fast path does not apply
/// (the full path then gives the result).
pub fn reduce_output(text: &str) -> Option<FastOutput<'_>> {
    let region = match answer_start(text) {
        Some(at) => text.get(at..)?,
        None => text,
    };
    if region.contains("```") {
        return None;
    }
    let start = region.find(['{', '['])?;
    if region.len() as u64 > ParseOptions::default().max_bytes {
        return None;
    }
    let top: Top = serde_json::Deserializer::from_str(region.get(start..)?)
        .into_iter::<Top>()
        .next()?
        .ok()?;
    let well_formed = top.present == ALL_KEYS;
    Some(FastOutput {
        graph: top.reduce()?,
        well_formed,
    })
}

/// Reduces a ground-truth graph written as a JSON object (either form), or
/// `None` when the fast path does not apply (the full path then reads it,
/// and reports why it cannot when it cannot).
pub fn reduce_graph(json: &str) -> Option<ScoreGraph> {
    if json.trim_start().starts_with('"') {
        return None;
    }
    let top: Top = serde_json::from_str(json).ok()?;
    // The reader requires both arrays (a model output gets them added).
    if top.nodes.is_none() || top.edges.is_none() {
        return None;
    }
    top.reduce().map(|g| g.to_owned_graph())
}

/// Bits of [`Top::present`]: the required keys of [`crate::parse::REQUIRED_KEYS`].
const TASK: u8 = 1;
const NODES: u8 = 2;
const EDGES: u8 = 4;
const ACTION: u8 = 8;
const FUNCTION: u8 = 16;
const ALL_KEYS: u8 = TASK | NODES | EDGES | ACTION | FUNCTION;

/// A string, borrowed from the input when it has no escapes.
struct Text<'a>(Cow<'a, str>);

impl<'de> Deserialize<'de> for Text<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Text<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a string")
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Self::Value, E> {
                Ok(Text(Cow::Borrowed(s)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                Ok(Text(Cow::Owned(s.to_string())))
            }
            fn visit_string<E: de::Error>(self, s: String) -> Result<Self::Value, E> {
                Ok(Text(Cow::Owned(s)))
            }
        }
        d.deserialize_any(V)
    }
}

/// Any JSON value, read and dropped through `deserialize_any` (so the
/// checks of reading a `Value` apply: nesting limit, number range).
struct Skip;

impl<'de> Deserialize<'de> for Skip {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SkipVisitor)
    }
}

struct SkipVisitor;

impl<'de> Visitor<'de> for SkipVisitor {
    type Value = Skip;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any value")
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_unit<E: de::Error>(self) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_none<E: de::Error>(self) -> Result<Skip, E> {
        Ok(Skip)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Skip, A::Error> {
        while seq.next_element::<Skip>()?.is_some() {}
        Ok(Skip)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Skip, A::Error> {
        while map.next_entry::<Skip, Skip>()?.is_some() {}
        Ok(Skip)
    }
}

/// A value that is read as a word when it is a string; any other value
/// (which the graph reader keeps raw and the reward ignores) is `None`.
struct Word<'a>(Option<Cow<'a, str>>);

impl<'de> Deserialize<'de> for Word<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Word<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any value")
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Self::Value, E> {
                Ok(Word(Some(Cow::Borrowed(s))))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                Ok(Word(Some(Cow::Owned(s.to_string()))))
            }
            fn visit_bool<E: de::Error>(self, _: bool) -> Result<Self::Value, E> {
                Ok(Word(None))
            }
            fn visit_i64<E: de::Error>(self, _: i64) -> Result<Self::Value, E> {
                Ok(Word(None))
            }
            fn visit_u64<E: de::Error>(self, _: u64) -> Result<Self::Value, E> {
                Ok(Word(None))
            }
            fn visit_f64<E: de::Error>(self, _: f64) -> Result<Self::Value, E> {
                Ok(Word(None))
            }
            fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
                Ok(Word(None))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                SkipVisitor.visit_seq(seq).map(|_| Word(None))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                SkipVisitor.visit_map(map).map(|_| Word(None))
            }
        }
        d.deserialize_any(V)
    }
}

/// A string field of a node or node reference (`id`, `label`).
#[derive(Default)]
enum Field<'a> {
    /// The key is absent.
    #[default]
    Absent,
    /// `null`.
    Null,
    /// A string.
    Str(Cow<'a, str>),
}

impl<'de> Deserialize<'de> for Field<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Field<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a string or null")
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Self::Value, E> {
                Ok(Field::Str(Cow::Borrowed(s)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                Ok(Field::Str(Cow::Owned(s.to_string())))
            }
            fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
                Ok(Field::Null)
            }
            // Numbers (ids the reader writes out as text) and every other
            // kind (a structure error of the reader) are declined.
        }
        d.deserialize_any(V)
    }
}

/// A node, or an edge's end: a label string or an object.
enum NodeIn<'a> {
    /// A label string.
    Label(Cow<'a, str>),
    /// An object with its `id` and `label` (other keys do not matter here).
    Object { id: Field<'a>, label: Field<'a> },
}

impl<'de> Deserialize<'de> for NodeIn<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NodeIn<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a label or a node object")
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Self::Value, E> {
                Ok(NodeIn::Label(Cow::Borrowed(s)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                Ok(NodeIn::Label(Cow::Owned(s.to_string())))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let (mut id, mut label) = (Field::Absent, Field::Absent);
                while let Some(Text(k)) = map.next_key::<Text>()? {
                    match k.as_ref() {
                        "id" => id = map.next_value()?,
                        "label" => label = map.next_value()?,
                        _ => {
                            map.next_value::<Skip>()?;
                        }
                    }
                }
                Ok(NodeIn::Object { id, label })
            }
        }
        d.deserialize_any(V)
    }
}

/// The spatial relations of an edge: known ones as bits, other words
/// normalized (non-strings are ignored, as the reward ignores them).
#[derive(Default)]
struct Spatial<'a> {
    bits: u16,
    other: Vec<Cow<'a, str>>,
}

impl<'a> Spatial<'a> {
    fn push(&mut self, s: Cow<'a, str>) {
        match lookup::<SpatialRelation>(&s) {
            Some(r) => self.bits |= spatial_bit(r),
            None => {
                let n = normalize_owned(s);
                if !n.is_empty() {
                    self.other.push(n);
                }
            }
        }
    }
}

impl<'de> Deserialize<'de> for Spatial<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Spatial<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any value")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut sp = Spatial::default();
                while let Some(Word(w)) = seq.next_element::<Word>()? {
                    if let Some(s) = w {
                        sp.push(s);
                    }
                }
                Ok(sp)
            }
            fn visit_borrowed_str<E: de::Error>(self, s: &'de str) -> Result<Self::Value, E> {
                let mut sp = Spatial::default();
                sp.push(Cow::Borrowed(s));
                Ok(sp)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                let mut sp = Spatial::default();
                sp.push(Cow::Owned(s.to_string()));
                Ok(sp)
            }
            fn visit_bool<E: de::Error>(self, _: bool) -> Result<Self::Value, E> {
                Ok(Spatial::default())
            }
            fn visit_i64<E: de::Error>(self, _: i64) -> Result<Self::Value, E> {
                Ok(Spatial::default())
            }
            fn visit_u64<E: de::Error>(self, _: u64) -> Result<Self::Value, E> {
                Ok(Spatial::default())
            }
            fn visit_f64<E: de::Error>(self, _: f64) -> Result<Self::Value, E> {
                Ok(Spatial::default())
            }
            fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
                Ok(Spatial::default())
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                SkipVisitor.visit_map(map).map(|_| Spatial::default())
            }
        }
        d.deserialize_any(V)
    }
}

/// An edge: the fields the reward reads.
struct EdgeIn<'a> {
    functional: Option<Cow<'a, str>>,
    object1: Option<NodeIn<'a>>,
    object2: Option<NodeIn<'a>>,
    spatial: Spatial<'a>,
}

impl<'de> Deserialize<'de> for EdgeIn<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = EdgeIn<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an edge object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut e = EdgeIn {
                    functional: None,
                    object1: None,
                    object2: None,
                    spatial: Spatial::default(),
                };
                while let Some(Text(k)) = map.next_key::<Text>()? {
                    match k.as_ref() {
                        "functional_relationship" => {
                            e.functional = map.next_value::<Word>()?.0;
                        }
                        "object1" => e.object1 = Some(map.next_value()?),
                        "object2" => e.object2 = Some(map.next_value()?),
                        "spatial_relations" => e.spatial = map.next_value()?,
                        _ => {
                            map.next_value::<Skip>()?;
                        }
                    }
                }
                Ok(e)
            }
        }
        d.deserialize_any(V)
    }
}

/// An array of `T`; any other value is declined (the reader refuses it).
struct List<T>(Vec<T>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for List<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = List<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(4));
                while let Some(x) = seq.next_element()? {
                    out.push(x);
                }
                Ok(List(out))
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// The top-level object: which required keys are present and what the
/// reward reads.
struct Top<'a> {
    present: u8,
    action: Option<Cow<'a, str>>,
    nodes: Option<Vec<NodeIn<'a>>>,
    edges: Option<Vec<EdgeIn<'a>>>,
}

impl<'de> Deserialize<'de> for Top<'de> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Top<'de>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a graph object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut t = Top {
                    present: 0,
                    action: None,
                    nodes: None,
                    edges: None,
                };
                while let Some(Text(k)) = map.next_key::<Text>()? {
                    match k.as_ref() {
                        "task_instruction" => {
                            t.present |= TASK;
                            map.next_value::<Skip>()?;
                        }
                        "function_type" => {
                            t.present |= FUNCTION;
                            map.next_value::<Skip>()?;
                        }
                        "action_type" => {
                            t.present |= ACTION;
                            t.action = map.next_value::<Word>()?.0;
                        }
                        "nodes" => {
                            t.present |= NODES;
                            t.nodes = Some(map.next_value::<List<NodeIn>>()?.0);
                        }
                        "edges" => {
                            t.present |= EDGES;
                            t.edges = Some(map.next_value::<List<EdgeIn>>()?.0);
                        }
                        _ => {
                            map.next_value::<Skip>()?;
                        }
                    }
                }
                Ok(t)
            }
        }
        d.deserialize_any(V)
    }
}

/// The vocabulary word `s` means, without allocating its key: `None` for
/// an unknown word (and for an empty key, as `parse_lenient`).
fn lookup<V: Vocabulary>(s: &str) -> Option<V> {
    let mut buf = [0u8; 40];
    let k = key_into(s, &mut buf)?;
    if k.is_empty() {
        return None;
    }
    V::TABLE
        .iter()
        .find(|(t, _)| t.as_bytes() == k)
        .map(|&(_, v)| v)
}

/// The vocabulary key of `s` ([`momagraph_graph::vocab::key`]) in `buf`;
/// `None` when it is longer than `buf`, hence longer than every key of
/// every table and no none-word.
fn key_into<'b>(s: &str, buf: &'b mut [u8; 40]) -> Option<&'b [u8]> {
    let mut n = 0;
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() {
            *buf.get_mut(n)? = b.to_ascii_lowercase();
            n += 1;
        }
    }
    buf.get(..n)
}

/// Whether a word reads as absent (`""`, `none`, `null`, in any spelling).
fn is_none_word(s: &str) -> bool {
    let mut buf = [0u8; 40];
    matches!(key_into(s, &mut buf), Some(b"" | b"none" | b"null"))
}

/// A vocabulary word as the reward compares it: the canonical spelling,
/// normalized, when the word is known; else its own normalized spelling
/// (absent when that is empty).
fn word<'a, V: Vocabulary>(w: Option<Cow<'a, str>>) -> Option<Cow<'a, str>> {
    let s = w?;
    if is_none_word(&s) {
        return None;
    }
    match lookup::<V>(&s) {
        Some(v) => Some(canonical_normalized(v.canonical())),
        None => Some(normalize_owned(s)).filter(|n| !n.is_empty()),
    }
}

/// The normalized canonical spelling of a functional relation or action type.
fn canonical_normalized(c: &'static str) -> Cow<'static, str> {
    static TABLE: OnceLock<Vec<(&'static str, String)>> = OnceLock::new();
    let table = TABLE.get_or_init(|| {
        FunctionalRelation::ALL
            .iter()
            .map(|v| v.canonical())
            .chain(ActionType::ALL.iter().map(|v| v.canonical()))
            .map(|c| (c, crate::reward::normalize_label(c)))
            .collect()
    });
    match table.iter().find(|(k, _)| *k == c) {
        Some((_, n)) => Cow::Borrowed(n.as_str()),
        None => Cow::Owned(crate::reward::normalize_label(c)),
    }
}

/// Normalizes a label, keeping it borrowed when it needs no change.
fn normalize_owned(s: Cow<'_, str>) -> Cow<'_, str> {
    match s {
        Cow::Borrowed(b) => normalize_cow(b),
        Cow::Owned(o) => match normalize_cow(&o) {
            Cow::Borrowed(_) => Cow::Owned(o),
            Cow::Owned(n) => Cow::Owned(n),
        },
    }
}

impl<'a> Top<'a> {
    /// The reduced graph, or `None` where the graph reader would refuse the
    /// graph (the full path then reports it).
    fn reduce(self) -> Option<ScoreGraph<Cow<'a, str>>> {
        let nodes = self.nodes.unwrap_or_default();
        // Derived ids, numbered when several nodes derive the same one.
        let bases: Vec<Option<String>> = nodes
            .iter()
            .map(|n| match n {
                NodeIn::Label(s) => Some(derive_id(s)),
                NodeIn::Object {
                    id: Field::Absent,
                    label: Field::Str(l),
                } => Some(derive_id(l)),
                NodeIn::Object { .. } => None,
            })
            .collect();
        let mut ids: Vec<Cow<'a, str>> = Vec::with_capacity(nodes.len());
        let mut labels: Vec<Cow<'a, str>> = Vec::with_capacity(nodes.len());
        for (i, (node, base)) in nodes.into_iter().zip(&bases).enumerate() {
            let derived = base.as_ref().map(|b| {
                let same = |o: &Option<String>| o.as_ref() == Some(b);
                if bases.iter().filter(|o| same(o)).count() > 1 {
                    let n = bases[..=i].iter().filter(|o| same(o)).count();
                    format!("{b}{n}")
                } else {
                    b.clone()
                }
            });
            match node {
                NodeIn::Label(s) => {
                    ids.push(Cow::Owned(derived?));
                    labels.push(normalize_owned(s));
                }
                NodeIn::Object { id, label } => {
                    let id = match id {
                        Field::Str(s) => s,
                        Field::Null | Field::Absent => Cow::Owned(derived?),
                    };
                    let label = match label {
                        Field::Str(s) => s,
                        Field::Null | Field::Absent => id.clone(),
                    };
                    ids.push(id);
                    labels.push(normalize_owned(label));
                }
            }
        }
        let by_id = |s: &str| ids.iter().position(|i| i == s);
        // The normalized label an edge end stands for.
        let end = |r: NodeIn<'a>| -> Option<Cow<'a, str>> {
            let resolve = |s: &str| by_id(s).or_else(|| by_id(&derive_id(s)));
            let (id_hit, fallback) = match r {
                NodeIn::Label(s) => (resolve(&s), s),
                NodeIn::Object { id, label } => {
                    let label = match label {
                        Field::Str(s) => s,
                        Field::Null | Field::Absent => Cow::Borrowed(""),
                    };
                    match id {
                        Field::Str(i) => {
                            let hit = by_id(&i);
                            (hit, if label.is_empty() { i } else { label })
                        }
                        Field::Null | Field::Absent if !label.is_empty() => {
                            (resolve(&label), label)
                        }
                        Field::Null | Field::Absent => return None,
                    }
                }
            };
            Some(match id_hit {
                Some(i) => labels[i].clone(),
                None => normalize_owned(fallback),
            })
        };
        let mut edges = Vec::new();
        for e in self.edges.unwrap_or_default() {
            let (from, to) = (end(e.object1?)?, end(e.object2?)?);
            let mut spatial_other = e.spatial.other;
            spatial_other.sort_unstable();
            spatial_other.dedup();
            edges.push(ScoreEdge {
                from,
                to,
                functional: word::<FunctionalRelation>(e.functional),
                spatial: e.spatial.bits,
                spatial_other,
            });
        }
        labels.sort_unstable();
        labels.dedup();
        Some(ScoreGraph {
            action: word::<ActionType>(self.action),
            nodes: labels,
            edges,
        })
    }
}
