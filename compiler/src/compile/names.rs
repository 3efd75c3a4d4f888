//! The bijective name table: graph ids (and generated place names) to
//! PDDL-safe object names and back.
//!
//! A PDDL name here is lowercase ASCII letters, digits and `-`, starting
//! with a letter; PDDL compares names case-insensitively, so two graph ids
//! that differ only in case get different PDDL names. Reserved words
//! (keywords, type names, the `robot` constant, the `start` place) are
//! never given to a node.

use indexmap::IndexMap;
use rustc_hash::{FxBuildHasher, FxHashSet};

/// Names no node may take: PDDL keywords, our type names and constants.
pub const RESERVED: &[&str] = &[
    "and",
    "or",
    "not",
    "imply",
    "exists",
    "forall",
    "when",
    "either",
    "define",
    "domain",
    "problem",
    "object",
    "number",
    "increase",
    "decrease",
    "total-cost",
    "agent",
    "place",
    "item",
    "portable",
    "fixed",
    "part",
    "appliance",
    "container",
    "fixture",
    "robot",
    "start",
];

/// A bijection between source identifiers and PDDL names.
#[derive(Debug, Clone, Default)]
pub struct NameTable {
    to_pddl: IndexMap<String, String, FxBuildHasher>,
    to_source: IndexMap<String, String, FxBuildHasher>,
    /// Names taken without a source: reserved words and [`NameTable::reserve`]
    /// (the names in `to_source` are taken too).
    taken: FxHashSet<String>,
}

/// Turns any identifier into a PDDL-safe stem: lowercase, runs of other
/// characters become one `-`, a leading letter is ensured.
pub fn sanitize(id: &str) -> String {
    let mut out = String::with_capacity(id.len() + 2);
    let mut dash = false;
    for c in id.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
            dash = false;
        } else if !out.is_empty() && !dash {
            out.push('-');
            dash = true;
        }
    }
    while out.ends_with('-') {
        out.pop();
    }
    if out.is_empty() {
        out.push_str("node");
    } else if !out.as_bytes()[0].is_ascii_alphabetic() {
        out.insert(0, 'n');
    }
    out
}

impl NameTable {
    /// An empty table with the reserved words taken.
    pub fn new() -> NameTable {
        let mut t = NameTable::default();
        for r in RESERVED {
            t.taken.insert((*r).to_string());
        }
        t
    }

    /// Gives `source` a PDDL name derived from `stem` (or returns the one it
    /// has). A taken stem gets the smallest free numeric suffix.
    pub fn intern(&mut self, source: &str, stem: &str) -> String {
        if let Some(n) = self.to_pddl.get(source) {
            return n.clone();
        }
        let base = sanitize(stem);
        let mut name = base;
        if self.is_taken(&name) {
            let base = std::mem::take(&mut name);
            let mut k = 2usize;
            loop {
                name = format!("{base}-{k}");
                if !self.is_taken(&name) {
                    break;
                }
                k += 1;
            }
        }
        self.to_pddl.insert(source.to_string(), name.clone());
        self.to_source.insert(name.clone(), source.to_string());
        name
    }

    fn is_taken(&self, name: &str) -> bool {
        self.taken.contains(name) || self.to_source.contains_key(name)
    }

    /// Takes `name` (as [`sanitize`] leaves it) without a source: no later
    /// [`NameTable::intern`] gives it out.
    pub fn reserve(&mut self, name: &str) {
        self.taken.insert(name.to_string());
    }

    /// The PDDL name of a source id.
    pub fn pddl(&self, source: &str) -> Option<&str> {
        self.to_pddl.get(source).map(String::as_str)
    }

    /// The source id of a PDDL name (case-insensitive).
    pub fn source(&self, pddl: &str) -> Option<&str> {
        self.to_source
            .get(&pddl.to_ascii_lowercase())
            .map(String::as_str)
    }

    /// All (source, pddl) pairs in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &str)> {
        self.to_pddl.iter().map(|(a, b)| (a.as_str(), b.as_str()))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.to_pddl.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.to_pddl.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitizes_and_keeps_the_table_bijective() {
        assert_eq!(sanitize("Stove Knob (2)"), "stove-knob-2");
        assert_eq!(sanitize("2nd_handle"), "n2nd-handle");
        assert_eq!(sanitize("__"), "node");
        let mut t = NameTable::new();
        let a = t.intern("Fridge", "Fridge");
        let b = t.intern("fridge", "fridge");
        let c = t.intern("robot", "robot");
        let d = t.intern("fridge_", "fridge_");
        assert_eq!(a, "fridge");
        assert_eq!(b, "fridge-2");
        assert_eq!(c, "robot-2");
        assert_eq!(d, "fridge-3");
        assert_eq!(t.source("FRIDGE-2"), Some("fridge"));
        assert_eq!(t.pddl("Fridge"), Some("fridge"));
        assert_eq!(t.intern("Fridge", "other"), "fridge");
        assert_eq!(t.len(), 4);
        t.reserve("near-fridge");
        assert_eq!(t.intern("place:0", "near fridge"), "near-fridge-2");
        assert_eq!(t.source("near-fridge"), None);
        assert_eq!(t.len(), 5);
    }
}
