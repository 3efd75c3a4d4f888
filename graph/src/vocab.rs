//! Lenient parsing of the graph vocabularies and did-you-mean suggestions.
//!
//! Every vocabulary word is matched on its *key*: the input lowercased with
//! everything but ASCII letters and digits removed, so `OPEN OR CLOSE`,
//! `open_or_close`, `[open-or-close]` and `openorclose` are one word. Each
//! enum has a table of accepted keys (its canonical spelling plus the
//! synonyms seen in the MomaGraph paper, its prompts and its data); output
//! always uses the canonical spelling (`as_str`). An unknown word gets a
//! suggestion: the canonical spelling whose key is nearest in edit distance,
//! when it is near enough to be a plausible typo.

use crate::model::{ActionType, FunctionType, FunctionalRelation, NodeKind, SpatialRelation};

/// The matching key of a spelling: lowercase ASCII letters and digits only.
///
/// `key(key(s)) == key(s)` for every `s`.
pub fn key(s: &str) -> String {
    s.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// A vocabulary enum: canonical spellings, accepted synonyms, lenient parsing.
pub trait Vocabulary: Sized + Copy + 'static {
    /// What the vocabulary is called in messages (`functional relation`).
    const WHAT: &'static str;
    /// Every accepted key (see [`key`]) and the value it means.
    const TABLE: &'static [(&'static str, Self)];
    /// The canonical spelling.
    fn canonical(self) -> &'static str;

    /// Parses any accepted spelling; `None` for an unknown word.
    fn parse_lenient(s: &str) -> Option<Self> {
        let k = key(s);
        if k.is_empty() {
            return None;
        }
        Self::TABLE.iter().find(|(t, _)| *t == k).map(|&(_, v)| v)
    }

    /// The canonical spelling nearest to an unknown word, if it is a plausible typo.
    fn suggest(s: &str) -> Option<&'static str> {
        let k = key(s);
        if k.is_empty() {
            return None;
        }
        let (best, dist) = Self::TABLE
            .iter()
            .map(|&(t, v)| (v, strsim::levenshtein(&k, t)))
            .min_by_key(|&(_, d)| d)?;
        // Allow about one edit in three characters, at least two.
        let allowed = (k.chars().count() / 3).max(2);
        (dist <= allowed).then(|| best.canonical())
    }

    /// All canonical spellings, for messages (`one of: a, b, c`).
    fn canonical_list() -> String {
        let mut seen: Vec<&'static str> = Vec::new();
        for &(_, v) in Self::TABLE {
            let c = v.canonical();
            if !seen.contains(&c) {
                seen.push(c);
            }
        }
        seen.join(", ")
    }
}

/// Formats the message for an unknown word: what it is, a suggestion or the list.
pub fn unknown_word_message<V: Vocabulary>(word: &str) -> String {
    match V::suggest(word) {
        Some(s) => format!("unknown {} '{word}' (did you mean '{s}'?)", V::WHAT),
        None => format!(
            "unknown {} '{word}' (expected one of: {})",
            V::WHAT,
            V::canonical_list()
        ),
    }
}

impl Vocabulary for FunctionalRelation {
    const WHAT: &'static str = "functional relation";
    const TABLE: &'static [(&'static str, Self)] = &[
        ("openorclose", FunctionalRelation::OpenOrClose),
        ("openclose", FunctionalRelation::OpenOrClose),
        ("openandclose", FunctionalRelation::OpenOrClose),
        ("adjust", FunctionalRelation::Adjust),
        ("adjusts", FunctionalRelation::Adjust),
        ("control", FunctionalRelation::Control),
        ("controls", FunctionalRelation::Control),
        ("activate", FunctionalRelation::Activate),
        ("activates", FunctionalRelation::Activate),
        ("powerby", FunctionalRelation::PowerBy),
        ("poweredby", FunctionalRelation::PowerBy),
        ("providepower", FunctionalRelation::PowerBy),
        ("providespower", FunctionalRelation::PowerBy),
        ("powersupply", FunctionalRelation::PowerBy),
        ("pairwith", FunctionalRelation::PairWith),
        ("pairedwith", FunctionalRelation::PairWith),
        ("pair", FunctionalRelation::PairWith),
    ];
    fn canonical(self) -> &'static str {
        self.as_str()
    }
}

impl Vocabulary for SpatialRelation {
    const WHAT: &'static str = "spatial relation";
    const TABLE: &'static [(&'static str, Self)] = &[
        ("leftof", SpatialRelation::LeftOf),
        ("left", SpatialRelation::LeftOf),
        ("toleftof", SpatialRelation::LeftOf),
        ("totheleftof", SpatialRelation::LeftOf),
        ("rightof", SpatialRelation::RightOf),
        ("right", SpatialRelation::RightOf),
        ("torightof", SpatialRelation::RightOf),
        ("totherightof", SpatialRelation::RightOf),
        ("infrontof", SpatialRelation::InFrontOf),
        ("infront", SpatialRelation::InFrontOf),
        ("front", SpatialRelation::InFrontOf),
        ("frontof", SpatialRelation::InFrontOf),
        ("behind", SpatialRelation::Behind),
        ("back", SpatialRelation::Behind),
        ("backof", SpatialRelation::Behind),
        ("inbackof", SpatialRelation::Behind),
        ("higherthan", SpatialRelation::HigherThan),
        ("higher", SpatialRelation::HigherThan),
        ("above", SpatialRelation::HigherThan),
        ("lowerthan", SpatialRelation::LowerThan),
        ("lower", SpatialRelation::LowerThan),
        ("below", SpatialRelation::LowerThan),
        ("close", SpatialRelation::Close),
        ("closeto", SpatialRelation::Close),
        ("near", SpatialRelation::Close),
        ("nearby", SpatialRelation::Close),
        ("far", SpatialRelation::Far),
        ("farfrom", SpatialRelation::Far),
        ("touching", SpatialRelation::Touching),
        ("touch", SpatialRelation::Touching),
        ("touches", SpatialRelation::Touching),
        ("incontact", SpatialRelation::Touching),
    ];
    fn canonical(self) -> &'static str {
        self.as_str()
    }
}

impl Vocabulary for ActionType {
    const WHAT: &'static str = "action type";
    const TABLE: &'static [(&'static str, Self)] = &[
        ("press", ActionType::Press),
        ("rotate", ActionType::Rotate),
        ("turn", ActionType::Rotate),
        ("twist", ActionType::Rotate),
        ("pull", ActionType::Pull),
        ("push", ActionType::Push),
        ("open", ActionType::Open),
        ("close", ActionType::Close),
        ("insert", ActionType::Insert),
        ("plugin", ActionType::Insert),
    ];
    fn canonical(self) -> &'static str {
        self.as_str()
    }
}

impl Vocabulary for FunctionType {
    const WHAT: &'static str = "function type";
    const TABLE: &'static [(&'static str, Self)] = &[
        ("parameteradjustment", FunctionType::ParameterAdjustment),
        ("devicecontrol", FunctionType::DeviceControl),
        ("openclosecontrol", FunctionType::OpenCloseControl),
        ("openorclosecontrol", FunctionType::OpenCloseControl),
        ("waterflowcontrol", FunctionType::WaterFlowControl),
        ("powersupply", FunctionType::PowerSupply),
        ("specialfunction", FunctionType::SpecialFunction),
        ("assembly", FunctionType::Assembly),
    ];
    fn canonical(self) -> &'static str {
        self.as_str()
    }
}

impl Vocabulary for NodeKind {
    const WHAT: &'static str = "node kind";
    const TABLE: &'static [(&'static str, Self)] =
        &[("object", NodeKind::Object), ("part", NodeKind::Part)];
    fn canonical(self) -> &'static str {
        self.as_str()
    }
}

impl NodeKind {
    /// The canonical spelling used on output.
    pub fn as_str(self) -> &'static str {
        match self {
            NodeKind::Object => "object",
            NodeKind::Part => "part",
        }
    }
}

impl std::fmt::Display for FunctionalRelation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for SpatialRelation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for ActionType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for FunctionType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl SpatialRelation {
    /// The relation that cannot hold together with this one on one edge, if any.
    pub fn opposite(self) -> Option<SpatialRelation> {
        match self {
            SpatialRelation::LeftOf => Some(SpatialRelation::RightOf),
            SpatialRelation::RightOf => Some(SpatialRelation::LeftOf),
            SpatialRelation::InFrontOf => Some(SpatialRelation::Behind),
            SpatialRelation::Behind => Some(SpatialRelation::InFrontOf),
            SpatialRelation::HigherThan => Some(SpatialRelation::LowerThan),
            SpatialRelation::LowerThan => Some(SpatialRelation::HigherThan),
            SpatialRelation::Close => Some(SpatialRelation::Far),
            SpatialRelation::Far => Some(SpatialRelation::Close),
            SpatialRelation::Touching => None,
        }
    }

    /// The relation seen from object2 (`left_of` becomes `right_of`).
    pub fn reversed(self) -> SpatialRelation {
        self.opposite().unwrap_or(self)
    }
}

/// Parses a functional relation in any accepted spelling.
pub fn parse_functional(s: &str) -> Option<FunctionalRelation> {
    FunctionalRelation::parse_lenient(s)
}

/// Parses a spatial relation in any accepted spelling.
pub fn parse_spatial(s: &str) -> Option<SpatialRelation> {
    SpatialRelation::parse_lenient(s)
}

/// Parses an action type in any accepted spelling.
pub fn parse_action_type(s: &str) -> Option<ActionType> {
    ActionType::parse_lenient(s)
}

/// Parses a function type in any accepted spelling.
pub fn parse_function_type(s: &str) -> Option<FunctionType> {
    FunctionType::parse_lenient(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn functional_spellings_from_the_paper() {
        for s in [
            "openorclose",
            "open_or_close",
            "OPEN OR CLOSE",
            "Open-Or-Close",
            "[open or close]",
        ] {
            assert_eq!(
                parse_functional(s),
                Some(FunctionalRelation::OpenOrClose),
                "{s}"
            );
        }
        assert_eq!(
            parse_functional("providepower"),
            Some(FunctionalRelation::PowerBy)
        );
        assert_eq!(
            parse_functional("power_by"),
            Some(FunctionalRelation::PowerBy)
        );
        assert_eq!(
            parse_functional("pairwith"),
            Some(FunctionalRelation::PairWith)
        );
        assert_eq!(
            parse_functional("PAIR WITH"),
            Some(FunctionalRelation::PairWith)
        );
        assert_eq!(
            parse_functional("Control"),
            Some(FunctionalRelation::Control)
        );
        assert_eq!(parse_functional(""), None);
        assert_eq!(parse_functional("open"), None);
    }

    #[test]
    fn spatial_spellings() {
        assert_eq!(parse_spatial("left of"), Some(SpatialRelation::LeftOf));
        assert_eq!(
            parse_spatial("in front of"),
            Some(SpatialRelation::InFrontOf)
        );
        assert_eq!(
            parse_spatial("IN_FRONT_OF"),
            Some(SpatialRelation::InFrontOf)
        );
        assert_eq!(parse_spatial("higher"), Some(SpatialRelation::HigherThan));
        assert_eq!(
            parse_spatial("lower than"),
            Some(SpatialRelation::LowerThan)
        );
        assert_eq!(parse_spatial("(touching)"), Some(SpatialRelation::Touching));
        assert_eq!(parse_spatial("near"), Some(SpatialRelation::Close));
        assert_eq!(parse_spatial("sideways"), None);
    }

    #[test]
    fn type_spellings() {
        assert_eq!(parse_action_type("Press"), Some(ActionType::Press));
        assert_eq!(parse_action_type("plug in"), Some(ActionType::Insert));
        assert_eq!(
            parse_function_type("Parameter Adjustment"),
            Some(FunctionType::ParameterAdjustment)
        );
        assert_eq!(
            parse_function_type("open/close control"),
            Some(FunctionType::OpenCloseControl)
        );
        assert_eq!(
            parse_function_type("water-flow-control"),
            Some(FunctionType::WaterFlowControl)
        );
    }

    #[test]
    fn canonical_spellings_parse_to_themselves() {
        for r in FunctionalRelation::ALL {
            assert_eq!(parse_functional(r.as_str()), Some(r));
        }
        for r in SpatialRelation::ALL {
            assert_eq!(parse_spatial(r.as_str()), Some(r));
        }
        for r in ActionType::ALL {
            assert_eq!(parse_action_type(r.as_str()), Some(r));
        }
        for r in FunctionType::ALL {
            assert_eq!(parse_function_type(r.as_str()), Some(r));
        }
    }

    #[test]
    fn suggestions_for_typos() {
        assert_eq!(FunctionalRelation::suggest("contrl"), Some("control"));
        assert_eq!(
            FunctionalRelation::suggest("open_or_clsoe"),
            Some("open_or_close")
        );
        assert_eq!(FunctionalRelation::suggest("powr by"), Some("power_by"));
        assert_eq!(SpatialRelation::suggest("left_off"), Some("left_of"));
        assert_eq!(SpatialRelation::suggest("behnd"), Some("behind"));
        assert_eq!(
            FunctionType::suggest("device_contol"),
            Some("device_control")
        );
        assert_eq!(FunctionalRelation::suggest("xylophone"), None);
        let msg = unknown_word_message::<SpatialRelation>("sideways");
        assert!(msg.contains("expected one of: left_of, right_of"), "{msg}");
        let msg = unknown_word_message::<FunctionalRelation>("contrl");
        assert_eq!(
            msg,
            "unknown functional relation 'contrl' (did you mean 'control'?)"
        );
    }

    #[test]
    fn opposites_are_symmetric() {
        for r in SpatialRelation::ALL {
            if let Some(o) = r.opposite() {
                assert_eq!(o.opposite(), Some(r));
                assert_ne!(o, r);
            }
        }
    }
}
