//! The graph reward of MomaGraph-R1 (the paper's Eq. 2).
//!
//! ```text
//! overall = w_a·(R_action + R_edges + R_nodes)/3 + w_f·R_format + w_l·R_length
//! ```
//!
//! with the defaults w_a = 0.8, w_f = 0.2, w_l = 0.5 ([`Weights`]).
//!
//! * Labels are normalized ([`normalize_label`]): lowercased, trimmed,
//!   `_` → space, runs of white space → one space. Vocabulary words (relations,
//!   types) are first put in canonical spelling by the graph crate, so
//!   synonyms (`providepower`, `left of`) score as their canonical word;
//!   words outside the vocabulary are compared by their normalized spelling.
//! * R_action = 1 when both graphs have the same action type, else 0 (also 0
//!   when either has none).
//! * R_nodes = |N_pred ∩ N_gt| / |N_pred ∪ N_gt| over the sets of normalized
//!   node labels; 1 when both are empty.
//! * An edge's ends are the normalized labels of the nodes it names (so a
//!   model's `handle1` is the node labelled `handle`). S_edge(e_i, e_j) = 0
//!   unless both ends match in the same direction; else 0.5·[functional
//!   relations equal] + 0.5·Jaccard(spatial sets), where two edges without a
//!   functional relation count as equal and two empty spatial sets have
//!   Jaccard 1.
//! * R_edges = mean over ground-truth edges of the best S_edge among the
//!   predicted edges; 1 when neither graph has edges, 0 when only one has.
//! * R_format = 1 when the output parses into a graph with all required keys
//!   and is not truncated ([`crate::parse::ParsedOutput::well_formed`]).
//! * R_length ∈ [−1, 0] is DAPO's soft overlong penalty ([`LengthPenalty`]):
//!   0 up to L_max − L_buffer, then falling linearly to −1 at L_max, and −1
//!   beyond; defaults L_max = 2048, L_buffer = 512.
//! * When the output holds no readable graph, R_action = R_nodes = R_edges = 0.

use momagraph_graph::TaskGraph;
use momagraph_graph::model::{Edge, SpatialRelation};
use momagraph_graph::vocab::Vocabulary;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::parse::{ParsedOutput, parse_output};

/// The weights of Eq. 2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// Weight of the mean of the action, edge and node rewards (w_a).
    pub accuracy: f64,
    /// Weight of the format reward (w_f).
    pub format: f64,
    /// Weight of the length penalty (w_l).
    pub length: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            accuracy: 0.8,
            format: 0.2,
            length: 0.5,
        }
    }
}

/// DAPO's soft overlong penalty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LengthPenalty {
    /// L_max: at and beyond this length the penalty is −1.
    pub max_len: f64,
    /// L_buffer: the penalty falls linearly over the last this many units.
    pub buffer: f64,
}

impl Default for LengthPenalty {
    fn default() -> Self {
        LengthPenalty {
            max_len: 2048.0,
            buffer: 512.0,
        }
    }
}

impl LengthPenalty {
    /// The penalty in [−1, 0] of an output of length `len`.
    pub fn penalty(&self, len: f64) -> f64 {
        let free = self.max_len - self.buffer;
        if len <= free {
            0.0
        } else if len <= self.max_len && self.buffer > 0.0 {
            (free - len) / self.buffer
        } else {
            -1.0
        }
    }
}

/// The reward's settings.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardConfig {
    /// The weights of the terms.
    pub weights: Weights,
    /// The length penalty.
    pub length: LengthPenalty,
}

/// The reward of one output, term by term.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reward {
    /// R_action ∈ {0, 1}.
    pub action: f64,
    /// R_nodes ∈ [0, 1].
    pub nodes: f64,
    /// R_edges ∈ [0, 1].
    pub edges: f64,
    /// R_format ∈ {0, 1}.
    pub format: f64,
    /// R_length ∈ [−1, 0].
    pub length: f64,
    /// The weighted sum.
    pub overall: f64,
}

/// Normalizes a label: lowercase, trim, `_` → space, white space collapsed.
pub fn normalize_label(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for word in s.split(|c: char| c.is_whitespace() || c == '_') {
        if word.is_empty() {
            continue;
        }
        if !out.is_empty() {
            out.push(' ');
        }
        for c in word.chars() {
            out.extend(c.to_lowercase());
        }
    }
    out
}

/// [`normalize_label`], borrowing `s` when it is already normalized.
pub fn normalize_cow(s: &str) -> std::borrow::Cow<'_, str> {
    let mut prev_space = true;
    let mut clean = true;
    for c in s.chars() {
        let ok = if c == ' ' {
            !prev_space
        } else if c.is_ascii() {
            !c.is_ascii_uppercase() && c != '_' && !c.is_whitespace()
        } else {
            let mut l = c.to_lowercase();
            !c.is_whitespace() && l.next() == Some(c) && l.next().is_none()
        };
        if !ok {
            clean = false;
            break;
        }
        prev_space = c == ' ';
    }
    if clean && (!prev_space || s.is_empty()) {
        std::borrow::Cow::Borrowed(s)
    } else {
        std::borrow::Cow::Owned(normalize_label(s))
    }
}

/// One edge reduced to what the reward compares; `S` is the string type
/// (owned for a ground truth kept across lines, borrowed by the fast path).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ScoreEdge<S> {
    pub(crate) from: S,
    pub(crate) to: S,
    pub(crate) functional: Option<S>,
    /// Known spatial relations as a bit set (bit = position in `SpatialRelation::ALL`).
    pub(crate) spatial: u16,
    /// Spatial words outside the vocabulary, normalized, sorted, unique.
    pub(crate) spatial_other: Vec<S>,
}

/// A graph reduced to what the reward compares: normalized labels and words.
///
/// `S` is the string type: `String` (the default) for graphs read once and
/// kept, such as a ground truth; the fast path of [`score_text`] borrows from
/// the model output instead ([`crate::fast`]).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ScoreGraph<S = String> {
    pub(crate) action: Option<S>,
    /// Sorted, unique.
    pub(crate) nodes: Vec<S>,
    pub(crate) edges: Vec<ScoreEdge<S>>,
}

impl<S: AsRef<str>> ScoreGraph<S> {
    /// The same graph with owned strings.
    pub fn to_owned_graph(&self) -> ScoreGraph {
        let own = |s: &S| s.as_ref().to_string();
        ScoreGraph {
            action: self.action.as_ref().map(own),
            nodes: self.nodes.iter().map(own).collect(),
            edges: self
                .edges
                .iter()
                .map(|e| ScoreEdge {
                    from: own(&e.from),
                    to: own(&e.to),
                    functional: e.functional.as_ref().map(own),
                    spatial: e.spatial,
                    spatial_other: e.spatial_other.iter().map(own).collect(),
                })
                .collect(),
        }
    }
}

pub(crate) fn spatial_bit(r: SpatialRelation) -> u16 {
    SpatialRelation::ALL
        .iter()
        .position(|&x| x == r)
        .map_or(0, |i| 1 << i)
}

/// A vocabulary word: the canonical spelling when the graph crate knew it,
/// else the raw spelling it kept in `extra`, normalized.
fn word<V: Vocabulary>(
    typed: Option<V>,
    extra: &momagraph_graph::Extra,
    key: &str,
) -> Option<String> {
    match typed {
        Some(v) => Some(normalize_label(v.canonical())),
        None => match extra.get(key) {
            Some(Value::String(s)) => Some(normalize_label(s)).filter(|s| !s.is_empty()),
            _ => None,
        },
    }
}

impl ScoreGraph<String> {
    /// Reduces a graph for scoring.
    pub fn from_graph(g: &TaskGraph) -> ScoreGraph {
        let labels: Vec<(&str, String)> = g
            .nodes
            .iter()
            .map(|n| (n.id.as_str(), normalize_label(&n.label)))
            .collect();
        let end = |r: &momagraph_graph::NodeRef| -> String {
            match labels.iter().find(|(id, _)| *id == r.id) {
                Some((_, l)) => l.clone(),
                None if !r.label.is_empty() => normalize_label(&r.label),
                None => normalize_label(&r.id),
            }
        };
        let mut nodes: Vec<String> = labels.iter().map(|(_, l)| l.clone()).collect();
        nodes.sort_unstable();
        nodes.dedup();
        let edges = g
            .edges
            .iter()
            .map(|e| ScoreEdge {
                from: end(&e.object1),
                to: end(&e.object2),
                functional: word(e.functional, &e.extra, "functional_relationship"),
                spatial: e.spatial.iter().fold(0, |m, &r| m | spatial_bit(r)),
                spatial_other: unknown_spatial(e),
            })
            .collect();
        ScoreGraph {
            action: word(g.action_type, &g.extra, "action_type"),
            nodes,
            edges,
        }
    }
}

/// The spatial words of an edge that are outside the vocabulary (the graph
/// crate keeps the raw list in `extra` when any word is unknown).
fn unknown_spatial(e: &Edge) -> Vec<String> {
    let mut out = Vec::new();
    let push = |out: &mut Vec<String>, s: &str| {
        if SpatialRelation::parse_lenient(s).is_none() {
            let n = normalize_label(s);
            if !n.is_empty() {
                out.push(n);
            }
        }
    };
    match e.extra.get("spatial_relations") {
        Some(Value::Array(items)) => {
            for it in items {
                if let Value::String(s) = it {
                    push(&mut out, s);
                }
            }
        }
        Some(Value::String(s)) => push(&mut out, s),
        _ => {}
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// |a ∩ b| and |a ∪ b| of two sorted, unique lists.
fn overlap<A: AsRef<str>, B: AsRef<str>>(a: &[A], b: &[B]) -> (usize, usize) {
    let (mut i, mut j, mut inter) = (0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].as_ref().cmp(b[j].as_ref()) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                inter += 1;
                i += 1;
                j += 1;
            }
        }
    }
    (inter, a.len() + b.len() - inter)
}

/// R_action.
pub fn action_reward<P: AsRef<str>, G: AsRef<str>>(
    pred: &ScoreGraph<P>,
    gt: &ScoreGraph<G>,
) -> f64 {
    match (&pred.action, &gt.action) {
        (Some(p), Some(g)) if p.as_ref() == g.as_ref() => 1.0,
        _ => 0.0,
    }
}

/// R_nodes: Jaccard of the normalized label sets (1 when both are empty).
pub fn nodes_reward<P: AsRef<str>, G: AsRef<str>>(pred: &ScoreGraph<P>, gt: &ScoreGraph<G>) -> f64 {
    let (inter, union) = overlap(&pred.nodes, &gt.nodes);
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

fn spatial_jaccard<P: AsRef<str>, G: AsRef<str>>(a: &ScoreEdge<P>, b: &ScoreEdge<G>) -> f64 {
    let inter_bits = (a.spatial & b.spatial).count_ones() as usize;
    let union_bits = (a.spatial | b.spatial).count_ones() as usize;
    let (inter_o, union_o) = overlap(&a.spatial_other, &b.spatial_other);
    let (inter, union) = (inter_bits + inter_o, union_bits + union_o);
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

fn edge_similarity<P: AsRef<str>, G: AsRef<str>>(p: &ScoreEdge<P>, g: &ScoreEdge<G>) -> f64 {
    if p.from.as_ref() != g.from.as_ref() || p.to.as_ref() != g.to.as_ref() {
        return 0.0;
    }
    let same = match (&p.functional, &g.functional) {
        (None, None) => true,
        (Some(a), Some(b)) => a.as_ref() == b.as_ref(),
        _ => false,
    };
    let functional = if same { 1.0 } else { 0.0 };
    0.5 * functional + 0.5 * spatial_jaccard(p, g)
}

/// R_edges: mean over ground-truth edges of the best match among predicted edges.
pub fn edges_reward<P: AsRef<str>, G: AsRef<str>>(pred: &ScoreGraph<P>, gt: &ScoreGraph<G>) -> f64 {
    match (pred.edges.is_empty(), gt.edges.is_empty()) {
        (true, true) => 1.0,
        (true, false) | (false, true) => 0.0,
        (false, false) => {
            let total: f64 = gt
                .edges
                .iter()
                .map(|g| {
                    pred.edges
                        .iter()
                        .map(|p| edge_similarity(p, g))
                        .fold(0.0, f64::max)
                })
                .sum();
            total / gt.edges.len() as f64
        }
    }
}

/// The reward of a parsed output of length `len` (in the penalty's unit).
pub fn reward<G: AsRef<str>>(
    parsed: &ParsedOutput,
    gt: &ScoreGraph<G>,
    len: f64,
    cfg: &RewardConfig,
) -> Reward {
    let p = parsed.graph.as_ref().map(ScoreGraph::from_graph);
    combine(p.as_ref(), parsed.well_formed(), gt, len, cfg)
}

/// The reward of a reduced prediction (`None`: no readable graph) with its
/// format flag, against a reduced ground truth.
pub(crate) fn combine<P: AsRef<str>, G: AsRef<str>>(
    pred: Option<&ScoreGraph<P>>,
    well_formed: bool,
    gt: &ScoreGraph<G>,
    len: f64,
    cfg: &RewardConfig,
) -> Reward {
    let (action, nodes, edges) = match pred {
        Some(p) => (
            action_reward(p, gt),
            nodes_reward(p, gt),
            edges_reward(p, gt),
        ),
        None => (0.0, 0.0, 0.0),
    };
    let format = if well_formed { 1.0 } else { 0.0 };
    let length = cfg.length.penalty(len);
    let w = cfg.weights;
    Reward {
        action,
        nodes,
        edges,
        format,
        length,
        overall: w.accuracy * ((action + edges + nodes) / 3.0)
            + w.format * format
            + w.length * length,
    }
}

/// Parses a raw model output and scores it; the length is `len` units.
///
/// Takes the fast path of [`crate::fast`] (the answer read straight into
/// its reduced form) when it applies, which is the common case of a strict
/// JSON answer; otherwise, and always with the same result, the full path
/// of [`score_text_full`].
pub fn score_text<G: AsRef<str>>(
    output: &str,
    gt: &ScoreGraph<G>,
    len: f64,
    cfg: &RewardConfig,
) -> Reward {
    match crate::fast::reduce_output(output) {
        Some(fast) => combine(Some(&fast.graph), fast.well_formed, gt, len, cfg),
        None => score_text_full(output, gt, len, cfg),
    }
}

/// Scores a raw model output through the full parse ([`parse_output`], a
/// [`TaskGraph`], its reduction): the reference the fast path is tested
/// against.
pub fn score_text_full<G: AsRef<str>>(
    output: &str,
    gt: &ScoreGraph<G>,
    len: f64,
    cfg: &RewardConfig,
) -> Reward {
    reward(&parse_output(output), gt, len, cfg)
}
