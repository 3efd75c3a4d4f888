//! Reading a model's output: the graph after the last `Answer:`, and the
//! choice of a multiple-choice answer.
//!
//! [`parse_output`] never fails and never panics: it returns what it could
//! read plus [`Note`]s that say what was repaired, what is missing and why a
//! graph could not be read. The JSON is taken from after the last `Answer:`
//! (any case, markdown emphasis allowed), else from the last fenced code
//! block, else from the first `{` of the text; code fences are stripped; the
//! JSON is repaired leniently ([`crate::repair`]); the graph is then read by
//! the graph crate ([`momagraph_graph::json::from_value`]), which matches the
//! vocabulary and its synonyms and derives node ids from labels.

use momagraph_graph::TaskGraph;
use momagraph_graph::json::{ParseOptions, from_value, parse_value_with};
use serde_json::Value;

use crate::repair::{Repair, repair_json};

/// The keys an answer must have to count as well formed.
pub const REQUIRED_KEYS: [&str; 5] = [
    "task_instruction",
    "nodes",
    "edges",
    "action_type",
    "function_type",
];

/// What parsing noticed about an output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Note {
    /// No `Answer:` marker; the JSON was looked for elsewhere (where is said).
    NoAnswerMarker {
        /// Where the JSON was taken from instead.
        fallback: &'static str,
    },
    /// The JSON was inside a markdown code fence.
    CodeFence,
    /// A lenient repair was needed.
    Repaired(Repair),
    /// The output holds no JSON object at all.
    NoJson,
    /// The JSON could not be read even after repair.
    Json(String),
    /// The JSON is not an object.
    NotAnObject,
    /// A required key is missing.
    MissingKey(&'static str),
    /// An unfinished last edge (without both ends) was dropped after truncation.
    DroppedUnfinishedEdge(usize),
    /// The graph crate refused the JSON's shape (each problem with its path).
    Graph(String),
}

impl Note {
    /// Whether the note makes the answer malformed (format reward 0).
    pub fn is_fatal(&self) -> bool {
        !matches!(
            self,
            Note::NoAnswerMarker { .. }
                | Note::CodeFence
                | Note::Repaired(
                    Repair::SingleQuotes
                        | Repair::SmartQuotes
                        | Repair::TrailingComma
                        | Repair::ControlCharacter
                        | Repair::PythonLiteral
                        | Repair::BareWord
                )
        )
    }
}

impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Note::NoAnswerMarker { fallback } => {
                write!(f, "no 'Answer:' line; used {fallback}")
            }
            Note::CodeFence => f.write_str("the JSON was inside a code fence"),
            Note::Repaired(r) => f.write_str(r.describe()),
            Note::NoJson => f.write_str("the output holds no JSON object"),
            Note::Json(m) => write!(f, "the JSON cannot be read: {m}"),
            Note::NotAnObject => f.write_str("the answer is not a JSON object"),
            Note::MissingKey(k) => write!(f, "missing key '{k}'"),
            Note::DroppedUnfinishedEdge(i) => {
                write!(f, "edges[{i}] was unfinished (truncated) and was dropped")
            }
            Note::Graph(m) => write!(f, "{m}"),
        }
    }
}

/// A parsed model output: the graph if one could be read, and notes.
#[derive(Debug, Clone, PartialEq)]
pub struct ParsedOutput {
    /// The graph, if the JSON could be read as one (even with missing keys).
    pub graph: Option<TaskGraph>,
    /// Everything noticed, in order.
    pub notes: Vec<Note>,
}

impl ParsedOutput {
    /// Whether the output is a graph with all required keys and nothing
    /// fatal (truncation, missing keys, unreadable JSON): the format reward.
    pub fn well_formed(&self) -> bool {
        self.graph.is_some() && !self.notes.iter().any(Note::is_fatal)
    }

    /// Whether the output was truncated inside the JSON.
    pub fn truncated(&self) -> bool {
        self.notes.contains(&Note::Repaired(Repair::Truncated))
    }
}

/// The byte offset just after the last `Answer:` marker (case-insensitive,
/// with optional `*`/`_`/space emphasis between the word and the colon and
/// `*`/`_` after it), if any.
///
/// Scans backwards from the end without copying the text: the last marker
/// is usually near the end of an output.
pub fn answer_start(text: &str) -> Option<usize> {
    const WORD: &[u8] = b"answer";
    let bytes = text.as_bytes();
    let mut end = text.len();
    // Each colon from the back (a vectorized search): a marker is "answer"
    // right before the run of `*`, `_` and spaces that precedes it (the
    // run cannot swallow the word's final `r`, so it ends where the word
    // must); the last such colon belongs to the last marker.
    while let Some(colon) = text[..end].rfind(':') {
        end = colon;
        let mut k = colon;
        while k > 0 && matches!(bytes[k - 1], b'*' | b'_' | b' ') {
            k -= 1;
        }
        if k >= WORD.len() && bytes[k - WORD.len()..k].eq_ignore_ascii_case(WORD) {
            let mut j = colon + 1;
            while j < bytes.len() && matches!(bytes[j], b'*' | b'_') {
                j += 1;
            }
            return Some(j);
        }
    }
    None
}

/// The body of the last fenced code block (```` ``` ```` or ```` ```json ````),
/// or of an unclosed last fence, if any.
fn last_fence(text: &str) -> Option<&str> {
    let mut fences = text
        .match_indices("```")
        .map(|(i, _)| i)
        .collect::<Vec<_>>();
    if fences.is_empty() {
        return None;
    }
    let (open, close) = if fences.len() % 2 == 0 {
        let close = fences.pop()?;
        (fences.pop()?, Some(close))
    } else {
        (fences.pop()?, None)
    };
    let body_start = open + 3;
    let body = match close {
        Some(c) => &text[body_start..c],
        None => &text[body_start..],
    };
    // Skip a language tag such as `json` on the opening line.
    let body = match body.find('\n') {
        Some(nl) if !body[..nl].contains(['{', '[']) => &body[nl + 1..],
        _ => body,
    };
    Some(body)
}

/// Where the answer's JSON is taken from, with notes on how it was found.
fn locate(text: &str, notes: &mut Vec<Note>) -> String {
    let (region, marker) = match answer_start(text) {
        Some(at) => (&text[at..], true),
        None => (text, false),
    };
    if region.contains("```") {
        if let Some(body) = last_fence(region).filter(|b| b.contains('{')) {
            notes.push(if marker {
                Note::CodeFence
            } else {
                Note::NoAnswerMarker {
                    fallback: "the last code block",
                }
            });
            return body.to_string();
        }
    }
    if !marker {
        notes.push(Note::NoAnswerMarker {
            fallback: "the first JSON object of the text",
        });
    }
    region.to_string()
}

/// The first JSON value of `region` when it is strict JSON already (the
/// common case, read without the repair pass); text after it is ignored.
fn strict_value(region: &str) -> Option<Value> {
    let start = region.find(['{', '['])?;
    if region.len() as u64 > ParseOptions::default().max_bytes {
        return None;
    }
    serde_json::Deserializer::from_str(&region[start..])
        .into_iter::<Value>()
        .next()?
        .ok()
}

/// Parses a model output (reasoning, then `Answer: {json}`), or a bare graph.
pub fn parse_output(text: &str) -> ParsedOutput {
    let mut notes = Vec::new();
    let region = locate(text, &mut notes);
    let (mut value, truncated) = match strict_value(&region) {
        Some(v) => (v, false),
        None => {
            let Some(repaired) = repair_json(&region) else {
                notes.push(Note::NoJson);
                return ParsedOutput { graph: None, notes };
            };
            notes.extend(repaired.repairs.iter().copied().map(Note::Repaired));
            let truncated = repaired.repairs.contains(&Repair::Truncated);
            match parse_value_with(&repaired.json, &ParseOptions::default()) {
                Ok(v) => (v, truncated),
                Err(e) => {
                    notes.push(Note::Json(e.to_string()));
                    return ParsedOutput { graph: None, notes };
                }
            }
        }
    };
    let Some(map) = value.as_object_mut() else {
        notes.push(Note::NotAnObject);
        return ParsedOutput { graph: None, notes };
    };
    for key in REQUIRED_KEYS {
        if !map.contains_key(key) {
            notes.push(Note::MissingKey(key));
        }
    }
    if truncated {
        if let Some(Value::Array(edges)) = map.get_mut("edges") {
            let unfinished = edges
                .last()
                .is_some_and(|e| e.get("object1").is_none() || e.get("object2").is_none());
            if unfinished {
                edges.pop();
                notes.push(Note::DroppedUnfinishedEdge(edges.len()));
            }
        }
    }
    // `from_value` needs the keys it requires; the missing ones are noted.
    for key in ["nodes", "edges"] {
        map.entry(key).or_insert_with(|| Value::Array(Vec::new()));
    }
    map.entry("task_instruction")
        .or_insert_with(|| Value::String(String::new()));
    let graph = match from_value(value) {
        Ok(g) => Some(g),
        Err(e) => {
            notes.push(Note::Graph(e.to_string()));
            None
        }
    };
    ParsedOutput { graph, notes }
}

/// The letter of a multiple-choice answer: from the last `Final Choice: (X)`
/// (or `Final Choice: X`), else from the last `(X)` of the text; `X` is an
/// uppercase ASCII letter.
pub fn extract_choice(text: &str) -> Option<char> {
    let lower = text.to_ascii_lowercase();
    if let Some(pos) = lower.rfind("final choice") {
        let rest = &text[pos + "final choice".len()..];
        let rest = rest.trim_start_matches(['*', '_', ' ', ':', '\t']);
        let rest = rest.trim_start_matches(['*', '_', ' ', '(', '[']);
        if let Some(c) = rest.chars().next() {
            let after = rest[c.len_utf8()..].chars().next();
            if c.is_ascii_alphabetic() && !after.is_some_and(|a| a.is_ascii_alphanumeric()) {
                return Some(c.to_ascii_uppercase());
            }
        }
    }
    last_parenthesized_letter(text)
}

fn last_parenthesized_letter(text: &str) -> Option<char> {
    let b = text.as_bytes();
    (0..b.len().saturating_sub(2))
        .rev()
        .find(|&i| b[i] == b'(' && b[i + 1].is_ascii_uppercase() && b[i + 2] == b')')
        .map(|i| b[i + 1] as char)
}

/// Reads a correct answer written `(C)`, `C` or `C)`; `None` if it is not one letter.
pub fn normalize_choice(s: &str) -> Option<char> {
    let t = s
        .trim()
        .trim_start_matches('(')
        .trim_end_matches(')')
        .trim();
    let mut it = t.chars();
    match (it.next(), it.next()) {
        (Some(c), None) if c.is_ascii_alphabetic() => Some(c.to_ascii_uppercase()),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use momagraph_graph::{FunctionalRelation, SpatialRelation};

    const GOOD: &str = r#"The outlet powers the toaster.
Answer: {"task_instruction": "Power on the toaster.", "nodes": ["electric outlet", "toaster"],
"edges": [{"functional_relationship": "providepower", "object1": "electric outlet",
"object2": "toaster", "spatial_relations": ["higher than", "close"]}],
"action_type": "insert", "function_type": "power_supply"}"#;

    #[test]
    fn reads_the_answer_with_synonyms() {
        let p = parse_output(GOOD);
        assert!(p.well_formed(), "{:?}", p.notes);
        assert!(p.notes.is_empty(), "{:?}", p.notes);
        let g = p.graph.unwrap();
        assert_eq!(g.nodes.len(), 2);
        assert_eq!(g.edges[0].functional, Some(FunctionalRelation::PowerBy));
        assert_eq!(g.edges[0].object1.id, "electric_outlet");
        assert_eq!(
            g.edges[0].spatial,
            vec![SpatialRelation::HigherThan, SpatialRelation::Close]
        );
    }

    #[test]
    fn uses_the_last_answer_and_fences() {
        let text = "Answer: {\"nodes\": [\"wrong\"]}\nwait, again.\n**Answer:**\n```json\n{\"task_instruction\": \"t\", \"nodes\": [\"a\",], \"edges\": [], \"action_type\": \"press\", \"function_type\": \"device_control\"}\n```\n";
        let p = parse_output(text);
        assert!(p.well_formed(), "{:?}", p.notes);
        assert_eq!(p.graph.unwrap().nodes[0].label, "a");
        assert_eq!(
            p.notes,
            vec![Note::CodeFence, Note::Repaired(Repair::TrailingComma)]
        );
    }

    #[test]
    fn truncation_is_reported_and_not_well_formed() {
        let cut = &GOOD[..GOOD.find("\"object2\"").unwrap() + 5];
        let p = parse_output(cut);
        assert!(p.truncated());
        assert!(!p.well_formed());
        assert!(
            p.notes.contains(&Note::DroppedUnfinishedEdge(0)),
            "{:?}",
            p.notes
        );
        assert!(p.notes.contains(&Note::MissingKey("action_type")));
        let g = p.graph.unwrap();
        assert_eq!(g.nodes.len(), 2);
        assert!(g.edges.is_empty());
    }

    #[test]
    fn missing_keys_and_garbage() {
        let p = parse_output("Answer: {\"nodes\": [\"a\"]}");
        assert!(!p.well_formed());
        assert!(p.graph.is_some());
        assert_eq!(
            p.notes,
            vec![
                Note::MissingKey("task_instruction"),
                Note::MissingKey("edges"),
                Note::MissingKey("action_type"),
                Note::MissingKey("function_type")
            ]
        );
        let p = parse_output("I cannot see anything.");
        assert!(p.graph.is_none());
        assert!(p.notes.contains(&Note::NoJson));
        let p = parse_output("Answer: [1, 2]");
        assert!(p.notes.contains(&Note::NotAnObject));
        let p = parse_output("Answer: {\"nodes\": 3}");
        assert!(
            matches!(p.notes.last(), Some(Note::Graph(_))),
            "{:?}",
            p.notes
        );
    }

    #[test]
    fn bare_graph_without_marker() {
        let p = parse_output(&GOOD[GOOD.find('{').unwrap()..]);
        assert!(p.well_formed());
        assert_eq!(
            p.notes,
            vec![Note::NoAnswerMarker {
                fallback: "the first JSON object of the text"
            }]
        );
    }

    /// The first version of [`answer_start`] (a lowercased copy searched
    /// forwards), the reference for the backward scan.
    fn answer_start_forward(text: &str) -> Option<usize> {
        let lower = text.to_ascii_lowercase();
        let mut best = None;
        let mut from = 0;
        while let Some(pos) = lower[from..].find("answer") {
            let at = from + pos;
            let mut j = at + "answer".len();
            let bytes = lower.as_bytes();
            while j < bytes.len() && matches!(bytes[j], b'*' | b'_' | b' ') {
                j += 1;
            }
            if j < bytes.len() && bytes[j] == b':' {
                j += 1;
                while j < bytes.len() && matches!(bytes[j], b'*' | b'_') {
                    j += 1;
                }
                best = Some(j);
            }
            from = at + "answer".len();
        }
        best
    }

    proptest::proptest! {
        #[test]
        fn backward_answer_scan_equals_the_forward_one(
            parts in proptest::collection::vec(
                proptest::prop_oneof![
                    proptest::strategy::Just("Answer".to_string()),
                    proptest::strategy::Just("ANSWER".to_string()),
                    proptest::strategy::Just("answeranswer".to_string()),
                    "[*_ :]{0,3}",
                    "[a-zé\\n]{0,4}",
                ],
                0..12,
            )
        ) {
            let text = parts.concat();
            proptest::prop_assert_eq!(answer_start(&text), answer_start_forward(&text));
        }
    }

    #[test]
    fn answer_marker_positions() {
        assert_eq!(answer_start("x Answer: {}"), Some(9));
        assert_eq!(answer_start("**Answer:** {} answer : y"), Some(23));
        assert_eq!(answer_start("answer"), None);
        assert_eq!(answer_start("Answer :"), Some(8));
        assert_eq!(answer_start("no marker"), None);
        assert_eq!(answer_start(""), None);
    }

    #[test]
    fn choices() {
        assert_eq!(extract_choice("so... Final Choice: (C)"), Some('C'));
        assert_eq!(extract_choice("**Final Choice:** B"), Some('B'));
        assert_eq!(extract_choice("(A) no, (D) yes"), Some('D'));
        assert_eq!(extract_choice("Final choice: (b) then (A)"), Some('B'));
        assert_eq!(extract_choice("Final Choice: none. (A) maybe"), Some('A'));
        assert_eq!(extract_choice("no letter"), None);
        assert_eq!(normalize_choice("(C)"), Some('C'));
        assert_eq!(normalize_choice(" c "), Some('C'));
        assert_eq!(normalize_choice("CD"), None);
    }
}
