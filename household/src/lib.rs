//! One typed household vocabulary, at the bottom of the stack: the Q5
//! primitive [`Skill`]s, what an instruction asks for ([`Intent`]), the
//! state variables the compiler gives a node ([`Fluent`]), and every PDDL
//! predicate of the household domain ([`Predicate`]) with its one spelling.
//!
//! The instruction parser, the compiler, the executor, the simulator and
//! the wire protocol all use these types, so no crate decides a meaning by
//! reading a name back (a substring test on an action or skill name). This
//! crate knows nothing of scene graphs, PDDL syntax or search.

#[macro_use]
mod strenum;

/// A name that is none of an enum's spellings.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} {name:?}")]
pub struct UnknownName {
    /// The enum (`Skill`, `Predicate`, ...).
    pub kind: &'static str,
    /// The name given.
    pub name: String,
}

str_enum! {
    /// A Q5 primitive skill (`domains/skills.json`, `skills`; the wire
    /// protocol's `skill`).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
    pub enum Skill {
        /// Move the base to a place.
        Navigate = "navigate",
        /// Grasp and lift a portable object.
        Grasp = "grasp",
        /// Press a button, switch or remote key.
        Press = "press",
        /// Rotate a knob or faucet handle.
        Rotate = "rotate",
        /// Pull a handle.
        Pull = "pull",
        /// Push a handle or door.
        Push = "push",
        /// Insert a plug into an outlet.
        Insert = "insert",
        /// Put the held object down or onto another.
        Place = "place",
    }
}

str_enum! {
    /// What an instruction asks for (`trace.json`, `goal.intent`, in words).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
    pub enum Intent {
        /// Switch on, start, light, turn water on.
        On = "switch on",
        /// Switch off, stop, put out, turn water off.
        Off = "switch off",
        /// Open (a container, door, window; a tap; a drain).
        Open = "open",
        /// Close or shut.
        Close = "close",
        /// Fill: water on, drains closed.
        Fill = "fill",
        /// Set or change a parameter.
        Adjust = "adjust",
        /// Plug in, connect, charge.
        Plug = "plug in",
        /// Put A on or into B.
        Pair = "put together",
    }
}

/// A state variable the compiler gives a node because of its edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Fluent {
    /// `(on X)` / `(off X)`: a device switched by control or activate.
    OnOff,
    /// `(open X)` / `(closed X)`: opened by open_or_close.
    Door,
    /// `(water-on X)` / `(water-off X)`: a water outlet activated.
    Water,
    /// `(drain-open X)` / `(drain-closed X)`.
    Drain,
    /// `(lit X)` / `(unlit X)`: a burner adjusted by a knob.
    Burner,
    /// `(adjusted X)`, or `(setting X L)` with levels: anything a knob adjusts.
    Setting,
    /// `(plugged X)` / `(powered X)`: a device with a power_by edge.
    Power,
}

impl Fluent {
    /// The predicates the facts of the fluent can use.
    pub fn predicates(self) -> &'static [Predicate] {
        use Predicate as P;
        match self {
            Fluent::OnOff => &[P::On, P::Off],
            Fluent::Door => &[P::Open, P::Closed],
            Fluent::Water => &[P::WaterOn, P::WaterOff],
            Fluent::Drain => &[P::DrainOpen, P::DrainClosed],
            Fluent::Burner => &[P::Lit, P::Unlit],
            Fluent::Setting => &[P::Setting],
            Fluent::Power => &[P::Plugged, P::Powered],
        }
    }
}

str_enum! {
    /// A predicate of the household domain, spelled as in PDDL: those of
    /// `domains/templates/*.pddl` and the few the compiler declares itself
    /// ([`Predicate::COMPILER_DECLARED`]). A test keeps the list equal to
    /// the templates' plus those.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
    pub enum Predicate {
        /// `(at ?a ?p)`: the robot stands at a place.
        At = "at",
        /// `(located ?x ?p)`: an item is at a place.
        Located = "located",
        /// `(hand-free ?a)`: the robot holds nothing.
        HandFree = "hand-free",
        /// `(holding ?a ?x)`: the robot holds an item.
        Holding = "holding",
        /// `(in-view ?x ?p)`: an item can be seen from a place.
        InView = "in-view",
        /// `(controls ?t ?d)`: a control edge (static).
        Controls = "controls",
        /// `(opens ?h ?c)`: an open_or_close edge (static).
        Opens = "opens",
        /// `(activates ?t ?d)`: an activate edge (static).
        Activates = "activates",
        /// `(adjusts ?k ?x)`: an adjust edge (static).
        Adjusts = "adjusts",
        /// `(powers ?o ?d)`: a power_by edge (static).
        Powers = "powers",
        /// `(pairs ?a ?b)`: a pair_with edge (static).
        Pairs = "pairs",
        /// `(fills ?w ?b)`: a water outlet pours into a basin (static).
        Fills = "fills",
        /// `(on ?d)`: a device is on.
        On = "on",
        /// `(off ?d)`: a device is off.
        Off = "off",
        /// `(open ?c)`: a container, door or window is open.
        Open = "open",
        /// `(closed ?c)`: it is closed.
        Closed = "closed",
        /// `(water-on ?w)`: a water outlet runs.
        WaterOn = "water-on",
        /// `(water-off ?w)`: it does not.
        WaterOff = "water-off",
        /// `(drain-open ?d)`: a basin's drain lets water out.
        DrainOpen = "drain-open",
        /// `(drain-closed ?d)`: it holds the water.
        DrainClosed = "drain-closed",
        /// `(lit ?b)`: a burner burns.
        Lit = "lit",
        /// `(unlit ?b)`: it does not.
        Unlit = "unlit",
        /// `(adjusted ?x)`: a parameter was set (no levels known).
        Adjusted = "adjusted",
        /// `(setting ?x ?l)`: the current level of a setting.
        Setting = "setting",
        /// `(plugged ?d)`: a device is plugged in.
        Plugged = "plugged",
        /// `(powered ?d)`: a device has power.
        Powered = "powered",
        /// `(paired ?a ?b)`: A is on or in B.
        Paired = "paired",
        /// `(filled ?b)`: a basin holds water.
        Filled = "filled",
        /// `(level-of ?x ?l)`: a level belongs to a device's setting
        /// (declared by the compiler, not a template).
        LevelOf = "level-of",
        /// `(needs-paired ?d ?a ?b)`: a device runs only with A paired to B
        /// (declared by the compiler).
        NeedsPaired = "needs-paired",
        /// `(adjacent ?from ?to)`: a link of the place graph (declared by
        /// the compiler).
        Adjacent = "adjacent",
    }
}

impl Predicate {
    /// The predicates the compiler declares in code rather than in a
    /// template (levels, pairing requirements, the place graph).
    pub const COMPILER_DECLARED: &'static [Predicate] = &[
        Predicate::Setting,
        Predicate::LevelOf,
        Predicate::NeedsPaired,
        Predicate::Adjacent,
    ];

    /// The fluent whose facts use the predicate, if it is a node state.
    pub fn fluent(self) -> Option<Fluent> {
        [
            Fluent::OnOff,
            Fluent::Door,
            Fluent::Water,
            Fluent::Drain,
            Fluent::Burner,
            Fluent::Setting,
            Fluent::Power,
        ]
        .into_iter()
        .find(|f| f.predicates().contains(&self))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn spellings_round_trip_and_unknown_names_are_errors() {
        for s in Skill::ALL {
            assert_eq!(s.as_str().parse::<Skill>(), Ok(*s));
        }
        for p in Predicate::ALL {
            assert_eq!(Predicate::parse(p.as_str()), Some(*p));
            assert_eq!(serde_json::to_string(p).unwrap(), format!("\"{p}\""));
        }
        let e = "wave".parse::<Skill>().unwrap_err();
        assert_eq!(e.to_string(), "unknown Skill \"wave\"");
        assert_eq!(Predicate::parse("On"), None);
        assert!(Predicate::WaterOn == "water-on");
    }

    #[test]
    fn each_state_predicate_belongs_to_one_fluent() {
        assert_eq!(Predicate::Lit.fluent(), Some(Fluent::Burner));
        assert_eq!(Predicate::DrainClosed.fluent(), Some(Fluent::Drain));
        assert_eq!(Predicate::Controls.fluent(), None);
        assert_eq!(Predicate::Paired.fluent(), None);
    }

    #[test]
    fn the_enum_lists_exactly_the_templates_predicates() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../domains/templates");
        let mut found = std::collections::BTreeSet::new();
        for e in std::fs::read_dir(dir).unwrap() {
            let text = std::fs::read_to_string(e.unwrap().path()).unwrap();
            let Some(start) = text.find("(:predicates") else {
                continue;
            };
            // The block's lines until the closing paren of `(:predicates`.
            let mut depth = 0i32;
            let mut block = String::new();
            for c in text[start..].chars() {
                depth += match c {
                    '(' => 1,
                    ')' => -1,
                    _ => 0,
                };
                block.push(c);
                if depth == 0 {
                    break;
                }
            }
            for piece in block.split('(').skip(2) {
                if let Some(name) = piece.split_whitespace().next() {
                    found.insert(name.trim_end_matches(')').to_string());
                }
            }
        }
        for p in Predicate::COMPILER_DECLARED {
            assert!(!found.contains(p.as_str()), "{p} is in a template");
            found.insert(p.to_string());
        }
        let ours: std::collections::BTreeSet<String> =
            Predicate::ALL.iter().map(|p| p.to_string()).collect();
        assert_eq!(found, ours);
    }
}
