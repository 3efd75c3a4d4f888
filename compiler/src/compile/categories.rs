//! Object categories of graph nodes: from the label through the category
//! table, or, for labels the table does not know, from the functional edges
//! the node takes part in.

use momagraph_graph::{FunctionalRelation, NodeKind, TaskGraph};

use super::knowledge::CategoryTable;
use super::trace::ObjectType;

/// Where a node's categories came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CategorySource {
    /// The label (or a synonym, numbered or plural form) is in the table.
    Label,
    /// The label is unknown; the categories follow from the node's edges.
    Relations,
    /// Unknown label and no functional edge: no category.
    Unknown,
}

/// The categorization of one node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Categorized {
    /// The canonical label the lookup found, if any.
    pub canonical: Option<String>,
    /// Categories, most specific first.
    pub categories: Vec<String>,
    /// How they were found.
    pub source: CategorySource,
}

/// Normalizes a label: lowercase, separators to `_`, no brackets.
pub fn normalize(label: &str) -> String {
    let mut out = String::with_capacity(label.len());
    for c in label.chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    out
}

fn strip_numbering(s: &str) -> &str {
    s.trim_end_matches(|c: char| c.is_ascii_digit() || c == '_')
}

fn singulars(s: &str) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(stem) = s.strip_suffix("ies") {
        v.push(format!("{stem}y"));
    }
    if let Some(stem) = s.strip_suffix("es") {
        v.push(stem.to_string());
    }
    if let Some(stem) = s.strip_suffix('s') {
        v.push(stem.to_string());
    }
    v
}

impl CategoryTable {
    /// The canonical label for a spelling, trying exact, numbered, plural
    /// forms, then the words of a compound label by the documented
    /// precedence (`domains/categories.json`, `_doc`): the longest trailing
    /// run of words ("oven door handle" → handle), unless an `overriding`
    /// word comes before the head ("drain stopper button", "drain button" →
    /// drain); then
    /// any other word, from the right.
    pub fn canonical(&self, label: &str) -> Option<String> {
        if let Some(c) = self.canonical_whole(label) {
            return Some(c);
        }
        let n = normalize(label);
        let stripped = strip_numbering(&n);
        let words: Vec<&str> = stripped.split('_').filter(|w| !w.is_empty()).collect();
        if words.len() < 2 {
            return None;
        }
        let lookup = |w: &str| -> Option<String> {
            let mut forms = vec![w.to_string()];
            forms.extend(singulars(w));
            forms.into_iter().find_map(|f| {
                if self.labels.contains_key(&f) {
                    Some(f)
                } else {
                    self.synonyms.get(&f).cloned()
                }
            })
        };
        // An overriding word before the head.
        for w in &words[..words.len() - 1] {
            if let Some(c) = lookup(w) {
                if self.overriding.contains(&c) {
                    return Some(c);
                }
            }
        }
        // The longest trailing run ("door_handle" before "handle").
        for start in 1..words.len() {
            if let Some(c) = lookup(&words[start..].join("_")) {
                return Some(c);
            }
        }
        // Any other word, from the right ("stopper thing" → stopper).
        words[..words.len() - 1]
            .iter()
            .rev()
            .find_map(|w| lookup(w))
    }

    /// The canonical label of the whole spelling (exact, numbered, plural).
    fn canonical_whole(&self, label: &str) -> Option<String> {
        let n = normalize(label);
        let mut forms = vec![n.clone()];
        let stripped = strip_numbering(&n).to_string();
        if stripped != n && !stripped.is_empty() {
            forms.push(stripped.clone());
        }
        for f in forms.clone() {
            forms.extend(singulars(&f));
        }
        for f in forms {
            if self.labels.contains_key(&f) {
                return Some(f);
            }
            if let Some(c) = self.synonyms.get(&f) {
                return Some(c.clone());
            }
        }
        None
    }

    /// The spellings that mean `canonical`: itself and its synonyms.
    pub fn spellings(&self, canonical: &str) -> Vec<String> {
        let mut v = vec![canonical.to_string()];
        v.extend(
            self.synonyms
                .iter()
                .filter(|(_, c)| c.as_str() == canonical)
                .map(|(s, _)| s.clone()),
        );
        v
    }

    /// The PDDL type for a set of categories (by the precedence list).
    pub fn pddl_type(&self, categories: &[String], kind: NodeKind) -> ObjectType {
        let types: Vec<ObjectType> = categories
            .iter()
            .filter_map(|c| self.categories.get(c))
            .map(|c| c.pddl_type)
            .collect();
        for t in &self.type_precedence {
            if types.contains(t) {
                return *t;
            }
        }
        if kind == NodeKind::Part {
            ObjectType::Part
        } else {
            ObjectType::Fixture
        }
    }
}

/// The category a node gets from one functional edge when its label is
/// unknown: as the trigger (object1) or the affected object (object2).
pub fn category_from_relation(rel: FunctionalRelation, trigger: bool) -> &'static str {
    use FunctionalRelation::*;
    match (rel, trigger) {
        (OpenOrClose, true) => "handle",
        (OpenOrClose, false) => "openable_container",
        (Adjust, true) => "knob",
        (Adjust, false) => "thermostat",
        (Control, true) => "switch",
        (Control, false) => "electric_device",
        (Activate, true) => "button",
        (Activate, false) => "electric_device",
        (PowerBy, true) => "outlet",
        (PowerBy, false) => "electric_device",
        (PairWith, true) => "lid",
        (PairWith, false) => "base",
    }
}

/// Categorizes every node of the graph, in node order.
pub fn categorize(table: &CategoryTable, graph: &TaskGraph) -> Vec<Categorized> {
    let mut by_node: rustc_hash::FxHashMap<&str, Vec<usize>> = rustc_hash::FxHashMap::default();
    for (i, e) in graph.edges.iter().enumerate() {
        by_node.entry(e.object1.id.as_str()).or_default().push(i);
        if e.object2.id != e.object1.id {
            by_node.entry(e.object2.id.as_str()).or_default().push(i);
        }
    }
    // Homes repeat labels: look each one up once.
    let mut canonical: rustc_hash::FxHashMap<&str, Option<String>> =
        rustc_hash::FxHashMap::default();
    graph
        .nodes
        .iter()
        .map(|node| {
            let canon = canonical
                .entry(node.label.as_str())
                .or_insert_with_key(|l| table.canonical(l))
                .clone();
            if let Some(canon) = canon {
                return Categorized {
                    categories: table.labels.get(&canon).cloned().unwrap_or_default(),
                    canonical: Some(canon),
                    source: CategorySource::Label,
                };
            }
            let mut cats: Vec<String> = Vec::new();
            for &ei in by_node.get(node.id.as_str()).into_iter().flatten() {
                let e = &graph.edges[ei];
                let Some(rel) = e.functional else { continue };
                let roles = [
                    (e.object1.id == node.id, true),
                    (e.object2.id == node.id, false),
                ];
                for (is, trigger) in roles {
                    let c = category_from_relation(rel, trigger);
                    if is && !cats.iter().any(|x| x == c) {
                        cats.push(c.to_string());
                    }
                }
            }
            let source = if cats.is_empty() {
                CategorySource::Unknown
            } else {
                CategorySource::Relations
            };
            Categorized {
                canonical: None,
                categories: cats,
                source,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::knowledge::Knowledge;

    #[test]
    fn finds_numbered_plural_synonym_and_head_noun_forms() {
        let t = &Knowledge::get().expect("knowledge").categories;
        assert_eq!(t.canonical("handle2").as_deref(), Some("handle"));
        assert_eq!(t.canonical("Knobs").as_deref(), Some("knob"));
        assert_eq!(t.canonical("stove_knob_3").as_deref(), Some("knob"));
        assert_eq!(t.canonical("Refrigerator").as_deref(), Some("fridge"));
        assert_eq!(t.canonical("fridge handle").as_deref(), Some("handle"));
        assert_eq!(t.canonical("TV remote").as_deref(), Some("remote"));
        assert_eq!(t.canonical("boxes").as_deref(), Some("box"));
        assert_eq!(t.canonical("gizmo"), None);
        assert_eq!(t.canonical("blue gizmo"), None);
    }

    #[test]
    fn compound_labels_follow_the_documented_precedence() {
        let t = &Knowledge::get().expect("knowledge").categories;
        let cats = |l: &str| {
            t.canonical(l)
                .and_then(|c| t.labels.get(&c).cloned())
                .unwrap_or_default()
        };
        // An overriding word before the head: the button is the drain's.
        assert_eq!(
            t.canonical("drain stopper button").as_deref(),
            Some("drain")
        );
        assert_eq!(cats("drain stopper button"), ["drain"]);
        assert_eq!(
            t.canonical("sink stopper lever").as_deref(),
            Some("stopper")
        );
        assert_eq!(cats("sink stopper lever"), ["drain"]);
        // The longest trailing run, else the head noun.
        assert_eq!(t.canonical("faucet lever").as_deref(), Some("lever"));
        assert_eq!(cats("faucet lever"), ["faucet_handle"]);
        assert_eq!(t.canonical("stove knob").as_deref(), Some("knob"));
        assert_eq!(t.canonical("light switch").as_deref(), Some("switch"));
        assert_eq!(t.canonical("power strip switch").as_deref(), Some("switch"));
        assert_eq!(t.canonical("oven door handle").as_deref(), Some("handle"));
        assert_eq!(
            t.canonical("kitchen ceiling light").as_deref(),
            Some("light")
        );
        // A button of a drain is the drain's too (the precedence).
        assert_eq!(t.canonical("drain button").as_deref(), Some("drain"));
        assert_eq!(cats("drain button"), ["drain"]);
        // Another word when the head is unknown.
        assert_eq!(t.canonical("stopper thingy").as_deref(), Some("stopper"));
    }

    #[test]
    fn the_table_covers_the_household_vocabulary_of_four_rooms() {
        let t = &Knowledge::get().expect("knowledge").categories;
        assert!(t.labels.len() >= 150, "{} canonical labels", t.labels.len());
        for l in [
            "fridge",
            "stove",
            "dishwasher",
            "toilet",
            "bathtub",
            "mirror",
            "wardrobe",
            "nightstand",
            "dresser",
            "sofa",
            "coffee_table",
            "tv",
            "bookshelf",
        ] {
            assert!(t.labels.contains_key(l), "{l}");
        }
        for (s, c) in [
            ("bedside table", "nightstand"),
            ("tap", "faucet"),
            ("light bulb", "light"),
        ] {
            assert_eq!(t.canonical(s).as_deref(), Some(c), "{s}");
        }
        assert!(t.spellings("tv").contains(&"television".to_string()));
    }
}
