//! Referring expressions: the noun phrases of an instruction ("the front
//! left burner", "both lamps", "the third knob from the left", "the lamp on
//! the right nightstand") parsed into a [`Phrase`] and resolved against the
//! graph to exactly the nodes they name.
//!
//! Evidence, in order: the nodes' boxes (robot frame: x forward, y left,
//! z up; front = smaller x; a part without a box stands where its whole
//! does), then the spatial relations stated on edges (between candidates,
//! or of two candidates to a shared reference), then `part_of` and the
//! edges to a named reference object. Node ids are never evidence. A
//! singular phrase that still matches several nodes is an error that names
//! the candidates and what would tell them apart.

use momagraph_graph::{SpatialRelation, TaskGraph};
use serde::{Deserialize, Serialize};

/// A spatial modifier.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Larger y.
    Left,
    /// Smaller y.
    Right,
    /// Smaller x (nearer the robot).
    Front,
    /// Larger x.
    Back,
    /// Larger z.
    Top,
    /// Smaller z.
    Bottom,
    /// Between the extremes along the axis of largest spread.
    Middle,
    /// Smallest distance from the robot.
    Nearest,
    /// Largest distance from the robot.
    Farthest,
}

impl Side {
    fn from_word(w: &str) -> Option<Side> {
        Some(match w {
            "left" | "leftmost" => Side::Left,
            "right" | "rightmost" => Side::Right,
            "front" | "frontmost" | "forward" => Side::Front,
            "back" | "rear" | "rearmost" | "backmost" => Side::Back,
            "top" | "upper" | "uppermost" | "topmost" | "highest" => Side::Top,
            "bottom" | "lower" | "lowest" | "bottommost" => Side::Bottom,
            "middle" | "center" | "centre" | "central" => Side::Middle,
            "nearest" | "closest" | "near" => Side::Nearest,
            "farthest" | "furthest" | "far" => Side::Farthest,
            _ => return None,
        })
    }

    /// The axis and the sign of the preferred direction.
    fn axis(self) -> Option<(usize, f64)> {
        match self {
            Side::Left => Some((1, 1.0)),
            Side::Right => Some((1, -1.0)),
            Side::Front => Some((0, -1.0)),
            Side::Back => Some((0, 1.0)),
            Side::Top => Some((2, 1.0)),
            Side::Bottom => Some((2, -1.0)),
            Side::Middle | Side::Nearest | Side::Farthest => None,
        }
    }

    /// The stated relation that puts object1 further this way than object2.
    fn relation(self) -> Option<SpatialRelation> {
        match self {
            Side::Left => Some(SpatialRelation::LeftOf),
            Side::Right => Some(SpatialRelation::RightOf),
            Side::Front => Some(SpatialRelation::InFrontOf),
            Side::Back => Some(SpatialRelation::Behind),
            Side::Top => Some(SpatialRelation::HigherThan),
            Side::Bottom => Some(SpatialRelation::LowerThan),
            Side::Middle | Side::Nearest | Side::Farthest => None,
        }
    }

    fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Front => "front",
            Side::Back => "back",
            Side::Top => "top",
            Side::Bottom => "bottom",
            Side::Middle => "middle",
            Side::Nearest => "nearest",
            Side::Farthest => "farthest",
        }
    }
}

/// How a phrase relates its head to another object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Prep {
    /// on, on top of, above, over.
    On,
    /// under, below, beneath.
    Under,
    /// next to, by, near, beside, close to.
    Near,
    /// of, in, inside, at: a part of, or held by.
    Of,
}

impl Prep {
    fn word(self) -> &'static str {
        match self {
            Prep::On => "on",
            Prep::Under => "under",
            Prep::Near => "next to",
            Prep::Of => "of",
        }
    }
}

/// An ordinal modifier: "the second drawer", "the third knob from the left".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ordinal {
    /// 1-based position; 0 means the last.
    pub n: usize,
    /// Counted from this side (default: top, else left, else front, by the
    /// axis of largest spread).
    pub from: Option<Side>,
}

/// A noun phrase of a clause.
#[derive(Debug, Clone, PartialEq)]
pub struct Phrase {
    /// The phrase's words as written (lowercase).
    pub text: String,
    /// The head noun span `[start, end)` in the clause's words.
    pub head: (usize, usize),
    /// A plural or quantified phrase names all that match.
    pub plural: bool,
    /// "both", "all", "every", "each", a number.
    pub quantifier: Option<String>,
    /// Spatial modifiers in order.
    pub sides: Vec<Side>,
    /// An ordinal.
    pub ordinal: Option<Ordinal>,
    /// Other modifier words, matched against label words.
    pub attributes: Vec<String>,
    /// A relation to another object: the preposition and the words of the
    /// reference phrase `[start, end)`.
    pub relation: Option<(Prep, (usize, usize))>,
}

/// How one phrase was grounded (`trace.json`, `goal.groundings`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grounding {
    /// The clause the phrase is in.
    pub clause: String,
    /// The phrase.
    pub phrase: String,
    /// What the clause asks for.
    pub intent: String,
    /// Whether the phrase names all that match (plural or quantified).
    pub plural: bool,
    /// The nodes the head noun matched (ids, node order).
    pub candidates: Vec<String>,
    /// The nodes picked (ids, node order).
    pub picked: Vec<String>,
    /// The evidence, one item per modifier: which words, which boxes or edges.
    pub evidence: Vec<String>,
}

impl Grounding {
    /// One line for people: `"the front left burner" → b1 (of b1, b2, b3, b4): ...`.
    pub fn line(&self) -> String {
        let phrase = if self.phrase.is_empty() {
            format!("({})", self.clause)
        } else {
            format!("{:?}", self.phrase)
        };
        let mut s = format!("{phrase} → {}", self.picked.join(", "));
        if self.candidates.len() > self.picked.len() {
            s.push_str(&format!(" (of {})", self.candidates.join(", ")));
        }
        if !self.evidence.is_empty() {
            s.push_str(": ");
            s.push_str(&self.evidence.join("; "));
        }
        s
    }
}

/// Why a phrase names no node, or not exactly one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferError {
    /// A singular phrase matches several nodes nothing tells apart.
    #[error(
        "{phrase:?} names one node but {} match: {}; {distinguish}",
        .candidates.len(),
        .candidates.join(", ")
    )]
    Ambiguous {
        /// The phrase.
        phrase: String,
        /// The nodes still matching (ids).
        candidates: Vec<String>,
        /// What would distinguish them.
        distinguish: String,
    },
    /// The modifiers exclude every candidate.
    #[error("{phrase:?} matches no node: {reason}")]
    NoMatch {
        /// The phrase.
        phrase: String,
        /// Why.
        reason: String,
    },
}

const QUANTIFIERS: &[&str] = &[
    "both", "all", "every", "each", "two", "three", "four", "five",
];
const DETERMINERS: &[&str] = &[
    "the", "a", "an", "this", "that", "these", "those", "my", "its", "their", "some", "one",
];

fn ordinal_word(w: &str) -> Option<usize> {
    Some(match w {
        "first" | "1st" => 1,
        "second" | "2nd" => 2,
        "third" | "3rd" => 3,
        "fourth" | "4th" => 4,
        "fifth" | "5th" => 5,
        "last" => 0,
        _ => return None,
    })
}

fn prep_at(words: &[String], i: usize) -> Option<(Prep, usize)> {
    let w = |k: usize| words.get(i + k).map(String::as_str);
    Some(match (w(0)?, w(1), w(2)) {
        ("on", Some("top"), Some("of")) => (Prep::On, 3),
        ("next" | "close", Some("to"), _) => (Prep::Near, 2),
        ("on" | "above" | "over" | "atop", _, _) => (Prep::On, 1),
        ("under" | "below" | "beneath" | "underneath", _, _) => (Prep::Under, 1),
        ("by" | "near" | "beside", _, _) => (Prep::Near, 1),
        ("of" | "in" | "inside" | "at", _, _) => (Prep::Of, 1),
        _ => return None,
    })
}

/// Words that end a noun phrase after its head.
fn ends_phrase(w: &str) -> bool {
    matches!(
        w,
        "and" | "then" | "with" | "for" | "to" | "so" | "it" | "using" | "until" | "from"
    )
}

/// Parses the phrase whose head noun spans `[start, end)` of `words`;
/// `plural_head` says whether the head was matched in a plural form.
pub fn parse(words: &[String], start: usize, end: usize, plural_head: bool) -> Phrase {
    let mut sides = Vec::new();
    let mut attributes = Vec::new();
    let mut ordinal = None;
    let mut quantifier = None;
    let mut first = start;
    // Pre-modifiers, walking back to the determiner.
    let mut i = start;
    while i > 0 {
        let w = words[i - 1].as_str();
        if DETERMINERS.contains(&w) {
            first = i - 1;
            if i >= 2 && QUANTIFIERS.contains(&words[i - 2].as_str()) {
                quantifier = Some(words[i - 2].clone());
                first = i - 2;
            }
            break;
        }
        if QUANTIFIERS.contains(&w) {
            quantifier = Some(w.to_string());
            first = i - 1;
            break;
        }
        if let Some(s) = Side::from_word(w) {
            sides.insert(0, s);
        } else if let Some(n) = ordinal_word(w) {
            ordinal = Some(Ordinal { n, from: None });
        } else if w.chars().all(char::is_alphabetic) && !is_verbish(w) {
            attributes.insert(0, w.to_string());
        } else {
            break;
        }
        first = i - 1;
        i -= 1;
    }
    // Post-modifiers.
    let mut last = end;
    let mut relation = None;
    let mut j = end;
    if words.get(j).map(String::as_str) == Some("from") {
        if let Some(s) = words
            .get(j + 1..(j + 3).min(words.len()))
            .into_iter()
            .flatten()
            .find_map(|w| Side::from_word(w))
        {
            if let Some(o) = ordinal.as_mut() {
                o.from = Some(s);
            }
            j += if words.get(j + 1).map(String::as_str) == Some("the") {
                3
            } else {
                2
            };
            last = j;
        }
    }
    if let Some((prep, len)) = prep_at(words, j) {
        let mut k = j + len;
        let ref_start = k;
        while k < words.len() && !ends_phrase(&words[k]) && prep_at(words, k).is_none() {
            k += 1;
        }
        let inner: Vec<&str> = words[ref_start..k]
            .iter()
            .map(String::as_str)
            .filter(|w| !DETERMINERS.contains(w))
            .collect();
        if !inner.is_empty() && inner.iter().all(|w| Side::from_word(w).is_some()) {
            // "on the left", "at the top": a side of the phrase itself.
            sides.extend(inner.iter().filter_map(|w| Side::from_word(w)));
            last = k;
        } else if !inner.is_empty() {
            relation = Some((prep, (ref_start, k)));
            last = k;
        }
    }
    let plural = plural_head || quantifier.as_deref().is_some_and(|q| q != "one");
    Phrase {
        text: words[first..last].join(" "),
        head: (start, end),
        plural,
        quantifier,
        sides,
        ordinal,
        attributes,
        relation,
    }
}

fn is_verbish(w: &str) -> bool {
    matches!(
        w,
        "on" | "off"
            | "up"
            | "down"
            | "turn"
            | "switch"
            | "open"
            | "close"
            | "shut"
            | "light"
            | "start"
            | "stop"
            | "put"
            | "fill"
            | "set"
            | "plug"
            | "charge"
            | "and"
            | "then"
            | "please"
            | "out"
            | "power"
    )
}

/// The scene as the resolver sees it: positions and stated relations.
pub struct Scene<'a> {
    graph: &'a TaskGraph,
    pos: Vec<Option<[f64; 3]>>,
    size: Vec<Option<[f64; 3]>>,
    whole: Vec<Option<usize>>,
}

impl<'a> Scene<'a> {
    /// The scene of a graph; `index` maps ids to node indices.
    pub fn new(graph: &'a TaskGraph, index: &super::NodeIndex) -> Scene<'a> {
        let whole: Vec<Option<usize>> = graph
            .nodes
            .iter()
            .map(|n| n.part_of.as_deref().and_then(|w| index.get(w).copied()))
            .collect();
        let own = |i: usize| graph.nodes[i].bbox.as_ref();
        let pos = (0..graph.nodes.len())
            .map(|i| own(i).or_else(|| whole[i].and_then(own)).map(|b| b.center))
            .collect();
        let size = (0..graph.nodes.len())
            .map(|i| own(i).or_else(|| whole[i].and_then(own)).map(|b| b.size))
            .collect();
        Scene {
            graph,
            pos,
            size,
            whole,
        }
    }

    /// The whole a node is part of.
    pub fn whole_of(&self, i: usize) -> Option<usize> {
        self.whole.get(i).copied().flatten()
    }

    /// Whether water from `outlet` flows into `basin`, with the evidence:
    /// `part_of` either way, an edge between them, or boxes (the outlet
    /// above the basin's footprint, within 0.5 m of its top).
    pub fn feeds(&self, outlet: usize, basin: usize) -> Option<String> {
        self.attached(outlet, basin).or_else(|| {
            let (o, b, bs) = (self.pos[outlet]?, self.pos[basin]?, self.size[basin]?);
            let top = b[2] + bs[2] / 2.0;
            let over = (o[0] - b[0]).abs() <= bs[0] / 2.0 + 0.15
                && (o[1] - b[1]).abs() <= bs[1] / 2.0 + 0.15;
            (over && o[2] >= top - 0.1 && o[2] <= top + 0.5).then(|| {
                format!(
                    "inferred from boxes: {} at ({:.2}, {:.2}, {:.2}) is above {} (top at z {:.2}) and close to it",
                    self.id(outlet),
                    o[0],
                    o[1],
                    o[2],
                    self.id(basin),
                    top
                )
            })
        })
    }

    /// Whether `drain` drains `basin`: `part_of`, an edge, or its box
    /// inside the basin's.
    pub fn drains(&self, drain: usize, basin: usize) -> Option<String> {
        self.attached(drain, basin).or_else(|| {
            let (d, b, bs) = (self.pos[drain]?, self.pos[basin]?, self.size[basin]?);
            let inside = (0..3).all(|k| (d[k] - b[k]).abs() <= bs[k] / 2.0 + 0.05);
            inside.then(|| {
                format!(
                    "inferred from boxes: {} lies inside {}",
                    self.id(drain),
                    self.id(basin)
                )
            })
        })
    }

    fn attached(&self, a: usize, b: usize) -> Option<String> {
        if self.whole[a] == Some(b) {
            return Some(format!(
                "{} is part of {} (part_of)",
                self.id(a),
                self.id(b)
            ));
        }
        if self.whole[b] == Some(a) {
            return Some(format!(
                "{} is part of {} (part_of)",
                self.id(b),
                self.id(a)
            ));
        }
        self.edges_between(a, b).first().map(|e| {
            format!(
                "edge {} joins {} and {}",
                e.relation_id,
                self.id(a),
                self.id(b)
            )
        })
    }

    fn id(&self, i: usize) -> &str {
        &self.graph.nodes[i].id
    }

    fn ids(&self, v: &[usize]) -> Vec<String> {
        v.iter().map(|&i| self.id(i).to_string()).collect()
    }

    /// Whether a stated relation says `a REL b` (directly or as the inverse
    /// on an edge from b to a), with the edge's relation id.
    fn states(&self, a: usize, rel: SpatialRelation, b: usize) -> Option<&str> {
        let (ia, ib) = (self.id(a), self.id(b));
        self.graph.edges.iter().find_map(|e| {
            let fwd = e.object1.id == ia && e.object2.id == ib && e.spatial.contains(&rel);
            let inv = e.object1.id == ib
                && e.object2.id == ia
                && inverse(rel).is_some_and(|r| e.spatial.contains(&r));
            (fwd || inv).then_some(e.relation_id.as_str())
        })
    }

    /// Edges between a and b (either way), by relation id.
    fn edges_between(&self, a: usize, b: usize) -> Vec<&momagraph_graph::Edge> {
        let (ia, ib) = (self.id(a), self.id(b));
        self.graph
            .edges
            .iter()
            .filter(|e| {
                (e.object1.id == ia && e.object2.id == ib)
                    || (e.object1.id == ib && e.object2.id == ia)
            })
            .collect()
    }

    /// Resolves `phrase` among `cands` (node indices, node order);
    /// `reference` holds the resolved reference of its relation.
    pub fn resolve(
        &self,
        phrase: &Phrase,
        cands: &[usize],
        reference: Option<&[usize]>,
    ) -> Result<(Vec<usize>, Vec<String>), ReferError> {
        let mut set: Vec<usize> = cands.to_vec();
        let mut evidence = Vec::new();
        let no_match = |reason: String| ReferError::NoMatch {
            phrase: phrase.text.clone(),
            reason,
        };
        // Attributes carried in labels.
        for a in &phrase.attributes {
            let with: Vec<usize> = set
                .iter()
                .copied()
                .filter(|&i| {
                    label_words(&self.graph.nodes[i].label).any(|w| w.eq_ignore_ascii_case(a))
                })
                .collect();
            if !with.is_empty() && with.len() < set.len() {
                evidence.push(format!(
                    "'{a}': the label of {} has it",
                    self.ids(&with).join(", ")
                ));
                set = with;
            }
        }
        // A relation to another object.
        if let (Some((prep, _)), Some(refs)) = (phrase.relation, reference) {
            let (kept, why) = self.related(prep, &set, refs);
            if kept.is_empty() {
                return Err(no_match(format!(
                    "none of {} is {} {}",
                    self.ids(&set).join(", "),
                    prep.word(),
                    self.ids(refs).join(", ")
                )));
            }
            if kept.len() < set.len() || !why.is_empty() {
                evidence.extend(why);
            }
            set = kept;
        }
        // Spatial modifiers, in order ("front left": front row, then left).
        for &s in &phrase.sides {
            if set.len() < 2 {
                break;
            }
            let (kept, why) = self.side(s, &set);
            if let Some(why) = why {
                evidence.push(why);
                set = kept;
            }
        }
        if let Some(o) = phrase.ordinal {
            if set.len() > 1 {
                match self.ordinal(o, &set) {
                    Some((k, why)) => {
                        evidence.push(why);
                        set = vec![k];
                    }
                    None => {
                        return Err(ReferError::Ambiguous {
                            phrase: phrase.text.clone(),
                            candidates: self.ids(&set),
                            distinguish: format!(
                                "an ordinal needs boxes on all of them ({} lack one) and a spread along an axis, or stated spatial relations (left_of/right_of, higher_than/lower_than, in_front_of/behind) that put them in one chain",
                                self.ids(
                                    &set.iter()
                                        .copied()
                                        .filter(|&i| self.pos[i].is_none())
                                        .collect::<Vec<_>>()
                                )
                                .join(", ")
                            ),
                        });
                    }
                }
            } else if set.len() == 1 && o.n > 1 {
                return Err(no_match(format!(
                    "only {} matches, there is no {}",
                    self.id(set[0]),
                    phrase.text
                )));
            }
        }
        if !phrase.plural && set.len() > 1 {
            return Err(ReferError::Ambiguous {
                phrase: phrase.text.clone(),
                candidates: self.ids(&set),
                distinguish: self.distinguish(&set),
            });
        }
        if let Some(q) = phrase.quantifier.as_deref() {
            let want = match q {
                "both" | "two" => Some(2),
                "three" => Some(3),
                "four" => Some(4),
                "five" => Some(5),
                _ => None,
            };
            if want.is_some_and(|n| n != set.len()) {
                return Err(no_match(format!(
                    "'{q}' but {} match: {}",
                    set.len(),
                    self.ids(&set).join(", ")
                )));
            }
        }
        Ok((set, evidence))
    }

    /// The candidates `prep` the reference, with the evidence.
    fn related(&self, prep: Prep, set: &[usize], refs: &[usize]) -> (Vec<usize>, Vec<String>) {
        let mut kept = Vec::new();
        let mut why = Vec::new();
        let ids = |v: &[usize]| self.ids(v).join(", ");
        for &c in set {
            let mut found = None;
            for &r in refs {
                let selfs = [Some(c), self.whole[c]];
                for s in selfs.into_iter().flatten() {
                    if self.whole[s] == Some(r) || self.whole[r] == Some(s) {
                        let (part, whole) = if self.whole[s] == Some(r) {
                            (s, r)
                        } else {
                            (r, s)
                        };
                        found = Some(format!(
                            "{} is part of {} (part_of)",
                            self.id(part),
                            self.id(whole)
                        ));
                    }
                    if found.is_some() {
                        break;
                    }
                    let want = match prep {
                        Prep::On => Some(SpatialRelation::HigherThan),
                        Prep::Under => Some(SpatialRelation::LowerThan),
                        Prep::Near | Prep::Of => None,
                    };
                    for e in self.edges_between(s, r) {
                        let ok = match want {
                            Some(rel) => {
                                self.states(s, rel, r) == Some(e.relation_id.as_str())
                                    || (prep == Prep::On && e.is_touching == Some(true))
                            }
                            None => true,
                        };
                        if ok {
                            found = Some(format!(
                                "{} {} {}: edge {}",
                                self.id(s),
                                prep.word(),
                                self.id(r),
                                e.relation_id
                            ));
                            break;
                        }
                    }
                    if found.is_some() {
                        break;
                    }
                }
                if found.is_some() {
                    break;
                }
            }
            if let Some(f) = found {
                kept.push(c);
                why.push(f);
            }
        }
        if !kept.is_empty() {
            return (kept, why);
        }
        // Boxes: on/under within the reference's footprint; near: closest.
        let all_boxed = set.iter().chain(refs).all(|&i| self.pos[i].is_some());
        if !all_boxed {
            return (Vec::new(), Vec::new());
        }
        for &c in set {
            for &r in refs {
                let (Some(pc), Some(pr), Some(sr)) = (self.pos[c], self.pos[r], self.size[r])
                else {
                    continue;
                };
                let inside = (pc[0] - pr[0]).abs() <= sr[0] / 2.0 + 0.1
                    && (pc[1] - pr[1]).abs() <= sr[1] / 2.0 + 0.1;
                let ok = match prep {
                    Prep::On => inside && pc[2] > pr[2],
                    Prep::Under => inside && pc[2] < pr[2],
                    Prep::Of => inside && (pc[2] - pr[2]).abs() <= sr[2] / 2.0 + 0.1,
                    Prep::Near => false,
                };
                if ok {
                    kept.push(c);
                    why.push(format!(
                        "{} {} {}: box centre ({:.2}, {:.2}, {:.2}) against ({:.2}, {:.2}, {:.2})",
                        self.id(c),
                        prep.word(),
                        self.id(r),
                        pc[0],
                        pc[1],
                        pc[2],
                        pr[0],
                        pr[1],
                        pr[2]
                    ));
                    break;
                }
            }
        }
        if prep == Prep::Near {
            let d = |c: usize| {
                refs.iter()
                    .filter_map(|&r| Some(dist(self.pos[c]?, self.pos[r]?)))
                    .fold(f64::INFINITY, f64::min)
            };
            let best = set.iter().map(|&c| d(c)).fold(f64::INFINITY, f64::min);
            for &c in set {
                if d(c) <= best + 0.05 {
                    kept.push(c);
                    why.push(format!(
                        "{} is nearest to {} ({:.2} m between box centres)",
                        self.id(c),
                        ids(refs),
                        d(c)
                    ));
                }
            }
        }
        (kept, why)
    }

    /// The candidates furthest toward `s`, with the evidence (None: no
    /// evidence tells them apart this way).
    fn side(&self, s: Side, set: &[usize]) -> (Vec<usize>, Option<String>) {
        let boxed = set.iter().all(|&i| self.pos[i].is_some());
        let ids = |v: &[usize]| self.ids(v).join(", ");
        if boxed {
            let p = |i: usize| self.pos[i].unwrap_or_default();
            let tol = 0.05;
            let (key, what): (Box<dyn Fn(usize) -> f64>, String) = match s {
                Side::Nearest => (Box::new(|i| -norm(p(i))), "distance from the robot".into()),
                Side::Farthest => (Box::new(|i| norm(p(i))), "distance from the robot".into()),
                Side::Middle => {
                    let ax = spread_axis(set, &p);
                    let vals: Vec<f64> = set.iter().map(|&i| p(i)[ax]).collect();
                    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let mid = (lo + hi) / 2.0;
                    (
                        Box::new(move |i| -(p(i)[ax] - mid).abs()),
                        format!("{} between the extremes", axis_name(ax)),
                    )
                }
                _ => {
                    let (ax, sign) = s.axis().unwrap_or((1, 1.0));
                    (
                        Box::new(move |i| sign * p(i)[ax]),
                        axis_name(ax).to_string(),
                    )
                }
            };
            let best = set
                .iter()
                .map(|&i| key(i))
                .fold(f64::NEG_INFINITY, f64::max);
            let kept: Vec<usize> = set
                .iter()
                .copied()
                .filter(|&i| key(i) >= best - tol)
                .collect();
            if kept.len() == set.len() {
                return (kept, None);
            }
            let coords: Vec<String> = set
                .iter()
                .map(|&i| {
                    let c = p(i);
                    format!("{} ({:.2}, {:.2}, {:.2})", self.id(i), c[0], c[1], c[2])
                })
                .collect();
            let why = format!(
                "'{}': {} by box centres, {} of {}",
                s.word(),
                ids(&kept),
                what,
                coords.join(", ")
            );
            return (kept, Some(why));
        }
        // Stated relations: between candidates, or to a shared reference.
        let Some(rel) = s.relation() else {
            return (set.to_vec(), None);
        };
        let opp = inverse(rel).unwrap_or(rel);
        let mut beaten: Vec<(usize, String)> = Vec::new();
        for &b in set {
            for &a in set {
                if a == b {
                    continue;
                }
                if let Some(e) = self.states(a, rel, b) {
                    beaten.push((
                        b,
                        format!("{} {} {} (edge {e})", self.id(a), rel.as_str(), self.id(b)),
                    ));
                    break;
                }
                let shared = (0..self.graph.nodes.len()).find_map(|r| {
                    if r == a || r == b {
                        return None;
                    }
                    let e1 = self.states(a, rel, r)?;
                    let e2 = self.states(b, opp, r)?;
                    Some((r, e1, e2))
                });
                if let Some((r, e1, e2)) = shared {
                    beaten.push((
                        b,
                        format!(
                            "{} {} {} (edge {e1}) and {} {} it (edge {e2})",
                            self.id(a),
                            rel.as_str(),
                            self.id(r),
                            self.id(b),
                            opp.as_str()
                        ),
                    ));
                    break;
                }
            }
        }
        let kept: Vec<usize> = set
            .iter()
            .copied()
            .filter(|i| !beaten.iter().any(|(b, _)| b == i))
            .collect();
        if kept.is_empty() || kept.len() == set.len() {
            return (set.to_vec(), None);
        }
        let why: Vec<String> = beaten.into_iter().map(|(_, w)| w).collect();
        (
            kept.clone(),
            Some(format!(
                "'{}': {} by stated relations: {}",
                s.word(),
                ids(&kept),
                why.join("; ")
            )),
        )
    }

    /// The ordinal's node when boxes are missing: the stated relations
    /// between the candidates (left_of/right_of, higher_than/lower_than,
    /// in_front_of/behind, either way round) must order them in one chain
    /// counted from `o.from` (default: top, else left, else front, the
    /// first that orders them). `None` when no side's relations do.
    fn ordinal_by_relations(&self, o: Ordinal, set: &[usize]) -> Option<(usize, String)> {
        let sides = match o.from {
            Some(s) => vec![s],
            None => vec![Side::Top, Side::Left, Side::Front],
        };
        for from in sides {
            let Some(rel) = from.relation() else {
                continue;
            };
            // a → b: a is stated to be further toward `from` than b.
            let mut beats: Vec<(usize, usize, String)> = Vec::new();
            for &a in set {
                for &b in set {
                    if a != b {
                        if let Some(e) = self.states(a, rel, b) {
                            beats.push((a, b, e.to_string()));
                        }
                    }
                }
            }
            // The order must be the only one the relations allow: one
            // candidate with nothing before it at each step.
            let mut left: Vec<usize> = set.to_vec();
            let mut order = Vec::new();
            while !left.is_empty() {
                let sources: Vec<usize> = left
                    .iter()
                    .copied()
                    .filter(|&x| !beats.iter().any(|(a, b, _)| *b == x && left.contains(a)))
                    .collect();
                let [first] = sources.as_slice() else {
                    break;
                };
                order.push(*first);
                left.retain(|x| x != first);
            }
            if !left.is_empty() {
                continue;
            }
            let k = if o.n == 0 {
                *order.last()?
            } else {
                *order.get(o.n - 1)?
            };
            let chain: Vec<String> = order
                .windows(2)
                .filter_map(|w| {
                    beats
                        .iter()
                        .find(|(a, b, _)| *a == w[0] && *b == w[1])
                        .map(|(a, b, e)| {
                            format!(
                                "{} {} {} (edge {e})",
                                self.id(*a),
                                rel.as_str(),
                                self.id(*b)
                            )
                        })
                })
                .collect();
            return Some((
                k,
                format!(
                    "ordinal {}: {} counted from the {} by stated relations ({}): {}",
                    if o.n == 0 {
                        "last".to_string()
                    } else {
                        o.n.to_string()
                    },
                    self.id(k),
                    from.word(),
                    self.ids(&order).join(", then "),
                    chain.join("; ")
                ),
            ));
        }
        None
    }

    fn ordinal(&self, o: Ordinal, set: &[usize]) -> Option<(usize, String)> {
        if !set.iter().all(|&i| self.pos[i].is_some()) {
            return self.ordinal_by_relations(o, set);
        }
        let p = |i: usize| self.pos[i].unwrap_or_default();
        let from = o.from.unwrap_or_else(|| match spread_axis(set, &p) {
            2 => Side::Top,
            1 => Side::Left,
            _ => Side::Front,
        });
        let (ax, sign) = from.axis()?;
        let mut sorted = set.to_vec();
        sorted.sort_by(|&a, &b| (sign * p(b)[ax]).total_cmp(&(sign * p(a)[ax])));
        let k = if o.n == 0 {
            *sorted.last()?
        } else {
            *sorted.get(o.n - 1)?
        };
        // Two at the same position along the axis make the count unclear.
        let vals: Vec<f64> = sorted.iter().map(|&i| p(i)[ax]).collect();
        if vals.windows(2).any(|w| (w[0] - w[1]).abs() < 0.02) {
            return None;
        }
        Some((
            k,
            format!(
                "ordinal {}: {} counted from the {} by box centres along {} ({})",
                if o.n == 0 {
                    "last".to_string()
                } else {
                    o.n.to_string()
                },
                self.id(k),
                from.word(),
                axis_name(ax),
                self.ids(&sorted).join(", then ")
            ),
        ))
    }

    /// What would tell the candidates apart.
    fn distinguish(&self, set: &[usize]) -> String {
        let mut out = Vec::new();
        if set.iter().all(|&i| self.pos[i].is_some()) {
            let p = |i: usize| self.pos[i].unwrap_or_default();
            let words = [("front/back", 0), ("left/right", 1), ("top/bottom", 2)];
            let differ: Vec<&str> = words
                .iter()
                .filter(|(_, ax)| {
                    let v: Vec<f64> = set.iter().map(|&i| p(i)[*ax]).collect();
                    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    hi - lo > 0.05
                })
                .map(|(w, _)| *w)
                .collect();
            if differ.is_empty() {
                out.push("their boxes do not tell them apart".to_string());
            } else {
                out.push(format!(
                    "their boxes differ by {}: say which, e.g. the {} one",
                    differ.join(" and "),
                    differ[0].split('/').next().unwrap_or("left")
                ));
            }
        } else {
            out.push(
                "not all have boxes and no stated spatial relation orders them: add boxes or spatial relations"
                    .to_string(),
            );
        }
        let mut own: Vec<String> = Vec::new();
        for &i in set {
            for w in label_words(&self.graph.nodes[i].label) {
                let n = set
                    .iter()
                    .filter(|&&j| label_words(&self.graph.nodes[j].label).any(|x| x == w))
                    .count();
                if n < set.len() && !own.iter().any(|x| x == w) {
                    own.push(w.to_string());
                }
            }
        }
        if !own.is_empty() {
            out.push(format!(
                "or a label word only some have: {}",
                own.join(", ")
            ));
        }
        out.push("or say 'both'/'all' to mean every one".to_string());
        out.join("; ")
    }
}

fn label_words(label: &str) -> impl Iterator<Item = &str> {
    label
        .split(|c: char| !c.is_alphanumeric())
        .map(|w| w.trim_end_matches(|c: char| c.is_ascii_digit()))
        .filter(|w| !w.is_empty())
}

fn inverse(r: SpatialRelation) -> Option<SpatialRelation> {
    use SpatialRelation::*;
    Some(match r {
        LeftOf => RightOf,
        RightOf => LeftOf,
        InFrontOf => Behind,
        Behind => InFrontOf,
        HigherThan => LowerThan,
        LowerThan => HigherThan,
        _ => return None,
    })
}

fn axis_name(ax: usize) -> &'static str {
    match ax {
        0 => "x (front/back)",
        1 => "y (left/right)",
        _ => "z (up/down)",
    }
}

fn spread_axis(set: &[usize], p: &dyn Fn(usize) -> [f64; 3]) -> usize {
    let spread = |ax: usize| {
        let v: Vec<f64> = set.iter().map(|&i| p(i)[ax]).collect();
        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - v.iter().copied().fold(f64::INFINITY, f64::min)
    };
    // Ties go to z, then y: drawers count from the top, knobs from the left.
    let mut best = 2;
    for ax in [1, 0] {
        if spread(ax) > spread(best) + 1e-9 {
            best = ax;
        }
    }
    best
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use momagraph_graph::json::parse_graph;

    fn w(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    /// Nodes `(id, label, [x, y, z] or none)` and spatial-only edges
    /// `(a, relation, b)`.
    fn scene_graph(
        nodes: &[(&str, &str, Option<[f64; 3]>)],
        edges: &[(&str, &str, &str)],
    ) -> TaskGraph {
        let nodes: Vec<serde_json::Value> = nodes
            .iter()
            .map(|(id, label, c)| {
                let mut n = serde_json::json!({"id": id, "label": label});
                if let Some(c) = c {
                    n["bbox"] = serde_json::json!({"center": c, "size": [0.2, 0.2, 0.2]});
                }
                n
            })
            .collect();
        let edges: Vec<serde_json::Value> = edges
            .iter()
            .enumerate()
            .map(|(i, (a, r, b))| {
                serde_json::json!({"relation_id": format!("s{i}"),
                    "object1": {"id": a, "label": a}, "object2": {"id": b, "label": b},
                    "spatial_relations": [r], "is_touching": false})
            })
            .collect();
        let g = serde_json::json!({"task_instruction": "t", "nodes": nodes, "edges": edges});
        parse_graph(&g.to_string()).expect("graph")
    }

    fn pick(
        g: &TaskGraph,
        text: &str,
        head: (usize, usize),
        plural: bool,
        cands: &[usize],
    ) -> Result<Vec<String>, ReferError> {
        let index: crate::compile::NodeIndex = g
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id.as_str().into(), i))
            .collect();
        let s = Scene::new(g, &index);
        let p = parse(&w(text), head.0, head.1, plural);
        let (set, _) = s.resolve(&p, cands, None)?;
        Ok(s.ids(&set))
    }

    fn four() -> TaskGraph {
        scene_graph(
            &[
                ("a", "burner", Some([1.15, 0.2, 0.9])),
                ("b", "burner", Some([1.15, -0.2, 0.9])),
                ("c", "burner", Some([1.45, 0.2, 0.9])),
                ("d", "burner", Some([1.45, -0.2, 0.9])),
            ],
            &[],
        )
    }

    #[test]
    fn parses_quantifiers_sides_ordinals_attributes_and_relations() {
        let p = parse(&w("turn on the front left burner"), 5, 6, false);
        assert_eq!(p.sides, [Side::Front, Side::Left]);
        assert_eq!(p.text, "the front left burner");
        assert!(!p.plural);
        let p = parse(&w("turn on all the lights"), 4, 5, true);
        assert_eq!(p.quantifier.as_deref(), Some("all"));
        assert!(p.plural);
        let p = parse(&w("open every window"), 2, 3, false);
        assert!(p.plural, "every makes it plural");
        let p = parse(&w("turn the third knob from the left"), 3, 4, false);
        assert_eq!(
            p.ordinal,
            Some(Ordinal {
                n: 3,
                from: Some(Side::Left)
            })
        );
        let p = parse(&w("turn off the lamp on the right nightstand"), 3, 4, false);
        assert_eq!(p.relation, Some((Prep::On, (5, 8))));
        let p = parse(&w("turn on the lamp on the left"), 3, 4, false);
        assert_eq!((p.sides.as_slice(), p.relation), (&[Side::Left][..], None));
        let p = parse(&w("switch on the red kettle"), 4, 5, false);
        assert_eq!(p.attributes, ["red"]);
        let p = parse(&w("open the drawer under the sink"), 2, 3, false);
        assert_eq!(p.relation.map(|r| r.0), Some(Prep::Under));
        let p = parse(&w("switch on the kettle next to the toaster"), 3, 4, false);
        assert_eq!(p.relation, Some((Prep::Near, (6, 8))));
    }

    #[test]
    fn combined_sides_pick_one_of_a_grid_and_one_side_alone_is_ambiguous() {
        let g = four();
        let all = [0, 1, 2, 3];
        assert_eq!(
            pick(&g, "the front left burner", (3, 4), false, &all).unwrap(),
            ["a"]
        );
        assert_eq!(
            pick(&g, "the back right burner", (3, 4), false, &all).unwrap(),
            ["d"]
        );
        assert_eq!(
            pick(&g, "both front burners", (2, 3), true, &all).unwrap(),
            ["a", "b"]
        );
        match pick(&g, "the left burner", (2, 3), false, &all) {
            Err(ReferError::Ambiguous {
                candidates,
                distinguish,
                ..
            }) => {
                assert_eq!(candidates, ["a", "c"]);
                assert!(distinguish.contains("front/back"), "{distinguish}");
                assert!(!distinguish.contains("left/right"), "{distinguish}");
            }
            other => panic!("{other:?}"),
        }
        // "both" must name exactly two.
        assert!(matches!(
            pick(&g, "both burners", (1, 2), true, &all),
            Err(ReferError::NoMatch { .. })
        ));
    }

    #[test]
    fn middle_ordinals_nearest_and_farthest_use_box_centres() {
        let g = scene_graph(
            &[
                ("x", "drawer", Some([1.0, 0.0, 0.8])),
                ("y", "drawer", Some([1.0, 0.0, 0.4])),
                ("z", "drawer", Some([1.0, 0.0, 0.6])),
            ],
            &[],
        );
        let all = [0, 1, 2];
        assert_eq!(
            pick(&g, "the middle drawer", (2, 3), false, &all).unwrap(),
            ["z"]
        );
        assert_eq!(
            pick(&g, "the second drawer", (2, 3), false, &all).unwrap(),
            ["z"]
        );
        assert_eq!(
            pick(&g, "the last drawer", (2, 3), false, &all).unwrap(),
            ["y"]
        );
        assert_eq!(
            pick(&g, "the upper drawer", (2, 3), false, &all).unwrap(),
            ["x"]
        );
        let g = scene_graph(
            &[
                ("p", "lamp", Some([3.0, 1.0, 0.5])),
                ("q", "lamp", Some([1.0, -1.0, 0.5])),
            ],
            &[],
        );
        assert_eq!(
            pick(&g, "the nearest lamp", (2, 3), false, &[0, 1]).unwrap(),
            ["q"]
        );
        assert_eq!(
            pick(&g, "the farthest lamp", (2, 3), false, &[0, 1]).unwrap(),
            ["p"]
        );
    }

    #[test]
    fn without_boxes_stated_relations_decide_directly_or_through_a_shared_reference() {
        let g = scene_graph(
            &[("p", "lamp", None), ("q", "lamp", None)],
            &[("p", "left_of", "q")],
        );
        assert_eq!(
            pick(&g, "the right lamp", (2, 3), false, &[0, 1]).unwrap(),
            ["q"]
        );
        assert_eq!(
            pick(&g, "the left lamp", (2, 3), false, &[0, 1]).unwrap(),
            ["p"]
        );
        let g = scene_graph(
            &[
                ("p", "lamp", None),
                ("q", "lamp", None),
                ("bed", "bed", None),
            ],
            &[("p", "right_of", "bed"), ("q", "left_of", "bed")],
        );
        assert_eq!(
            pick(&g, "the left lamp", (2, 3), false, &[0, 1]).unwrap(),
            ["q"]
        );
        let g = scene_graph(&[("p", "lamp", None), ("q", "lamp", None)], &[]);
        match pick(&g, "the left lamp", (2, 3), false, &[0, 1]) {
            Err(ReferError::Ambiguous { distinguish, .. }) => {
                assert!(
                    distinguish.contains("add boxes or spatial relations"),
                    "{distinguish}"
                )
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn ordinals_without_boxes_count_along_a_chain_of_stated_relations() {
        // a left of b, c right of b (the inverse), c left of d: a, b, c, d.
        let g = scene_graph(
            &[
                ("c", "knob", None),
                ("a", "knob", None),
                ("d", "knob", None),
                ("b", "knob", None),
            ],
            &[
                ("a", "left_of", "b"),
                ("c", "right_of", "b"),
                ("c", "left_of", "d"),
            ],
        );
        let all = [0, 1, 2, 3];
        let p = |t: &str| pick(&g, t, (2, 3), false, &all);
        assert_eq!(p("the third knob from the left").unwrap(), ["c"]);
        assert_eq!(p("the first knob from the right").unwrap(), ["d"]);
        assert_eq!(
            pick(&g, "the second knob", (2, 3), false, &all).unwrap(),
            ["b"]
        );
        assert_eq!(
            pick(&g, "the last knob", (2, 3), false, &all).unwrap(),
            ["d"]
        );
        // Drawers stated one above the other count from the top.
        let g = scene_graph(
            &[
                ("x", "drawer", None),
                ("y", "drawer", None),
                ("z", "drawer", None),
            ],
            &[("z", "lower_than", "y"), ("x", "higher_than", "y")],
        );
        assert_eq!(
            pick(&g, "the second drawer", (2, 3), false, &[0, 1, 2]).unwrap(),
            ["y"]
        );
        // a left of b and of c, nothing between b and c: no one chain.
        let g = scene_graph(
            &[
                ("a", "knob", None),
                ("b", "knob", None),
                ("c", "knob", None),
            ],
            &[("a", "left_of", "b"), ("a", "left_of", "c")],
        );
        match pick(
            &g,
            "the second knob from the left",
            (2, 3),
            false,
            &[0, 1, 2],
        ) {
            Err(ReferError::Ambiguous { distinguish, .. }) => {
                assert!(
                    distinguish.contains("put them in one chain"),
                    "{distinguish}"
                )
            }
            other => panic!("{other:?}"),
        }
        // The first from the left is still one.
        assert_eq!(
            pick(&g, "the first knob from the left", (2, 3), false, &[0, 1, 2]),
            Err(ReferError::Ambiguous {
                phrase: "the first knob from the left".into(),
                candidates: vec!["a".into(), "b".into(), "c".into()],
                distinguish: "an ordinal needs boxes on all of them (a, b, c lack one) and a spread along an axis, or stated spatial relations (left_of/right_of, higher_than/lower_than, in_front_of/behind) that put them in one chain".into(),
            }),
            "a partial order counts nothing: the whole chain must be stated"
        );
    }

    #[test]
    fn attributes_match_label_words_and_relations_use_boxes_or_edges() {
        let g = scene_graph(
            &[
                ("p", "red cup", Some([1.0, 0.5, 0.9])),
                ("q", "blue cup", Some([1.0, -0.5, 0.9])),
                ("sink", "sink", Some([1.0, -0.5, 0.8])),
            ],
            &[],
        );
        assert_eq!(
            pick(&g, "the red cup", (2, 3), false, &[0, 1]).unwrap(),
            ["p"]
        );
        let index: crate::compile::NodeIndex = g
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id.as_str().into(), i))
            .collect();
        let s = Scene::new(&g, &index);
        let p = parse(&w("the cup on the sink"), 1, 2, false);
        let (set, ev) = s.resolve(&p, &[0, 1], Some(&[2])).unwrap();
        assert_eq!(s.ids(&set), ["q"]);
        assert!(ev[0].contains("box centre"), "{ev:?}");
        let p = parse(&w("the cup next to the sink"), 1, 2, false);
        assert_eq!(s.ids(&s.resolve(&p, &[0, 1], Some(&[2])).unwrap().0), ["q"]);
        let p = parse(&w("the cup under the sink"), 1, 2, false);
        assert!(matches!(
            s.resolve(&p, &[0, 1], Some(&[2])),
            Err(ReferError::NoMatch { .. })
        ));
    }
}
