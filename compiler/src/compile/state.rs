//! Node states → init facts: what a node's `state` (power, door, water,
//! setting, plugged) says about it in PDDL, given the fluents the compiled
//! task gives the node.
//!
//! The compiler calls this for every object node of the graph; the
//! executor calls it with the state it observed for a node, to replace
//! that node's facts after a skill ran. The contract:
//!
//! - The input is one node's [`NodeState`] (from the graph, or observed)
//!   and the node's fluents in the compiled task (see [`Fluent`]; a node
//!   has the fluents of the edges that use it, and they do not change when
//!   its state does). Facts are about that node only: `(pred NODE)`, or
//!   `(setting NODE LEVEL)` for [`setting_fact`].
//! - Every fluent gives exactly one fact: from the state field when it is
//!   known ([`FactSource::NodeState`]), else the documented default
//!   ([`FactSource::Assumption`]): power off, door closed, water off, drain
//!   open, burner unlit, setting `unknown`. A state field the node has no
//!   fluent for gives nothing.
//! - [`predicates`] names, per fluent, every predicate its facts can use:
//!   to update a node, drop its facts over those predicates and add what
//!   [`node_facts`] returns for the new state.
//! - Power facts (`plugged`, `powered`, `on` of an outlet without switch)
//!   need the node's power links ([`PowerLinks`]) and are asked for only in
//!   tasks with a `power_by` edge. Whether an outlet has power is
//!   [`outlet_live`] of the outlet's own state.
//! - Output order is fixed (fluent order, then power facts), and the detail
//!   strings are the ones `trace.json` shows.

use momagraph_graph::{NodeState, OnOff, OpenClosed};

use super::goal::level_key;
use super::trace::{FactSource, ObjectType, Trace};
use crate::pddl::{Atom, Name, Term};
pub use momagraph_household::{Fluent, Predicate};

/// One init fact about a node, before its PDDL name is known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StateFact {
    /// The predicate; the node is its first argument.
    pub predicate: Predicate,
    /// For `setting`: the level key (lowercase, as [`level_key`] gives it),
    /// the second argument.
    pub level: Option<String>,
    /// Whether the state said so or the default was assumed.
    pub source: FactSource,
    /// A short explanation for the trace.
    pub detail: String,
}

impl StateFact {
    /// The fact as a PDDL atom, given the node's PDDL name and, for a
    /// `setting`, the level's.
    pub fn atom(&self, node: &str, level: Option<&str>) -> Atom {
        let mut args = vec![Term::Const(Name::new(node))];
        args.extend(level.map(|l| Term::Const(Name::new(l))));
        Atom {
            predicate: Name::new(self.predicate.as_str()),
            args,
        }
    }

    /// The fact as a PDDL atom of a compiled task, naming the node (a graph
    /// id) and the level through the trace; `None` when the task has no
    /// object for the node, or no level object for the setting.
    pub fn atom_in(&self, trace: &Trace, node: &str) -> Option<Atom> {
        let n = trace.pddl_of(node)?;
        let level = match &self.level {
            None => None,
            Some(key) => Some(
                trace
                    .objects
                    .iter()
                    .find(|o| o.pddl_type == ObjectType::Level && o.label.as_deref() == Some(key))?
                    .name
                    .as_str(),
            ),
        };
        Some(self.atom(n, level))
    }

    fn new(predicate: Predicate, source: FactSource, detail: impl Into<String>) -> StateFact {
        StateFact {
            predicate,
            level: None,
            source,
            detail: detail.into(),
        }
    }

    fn known(predicate: Predicate, field: &str, value: &str) -> StateFact {
        StateFact::new(
            predicate,
            FactSource::NodeState,
            format!("state.{field} = {value}"),
        )
    }

    fn assumed(predicate: Predicate, detail: &str) -> StateFact {
        StateFact::new(predicate, FactSource::Assumption, detail)
    }
}

/// The predicates the facts of a fluent can use.
pub fn predicates(fluent: Fluent) -> &'static [Predicate] {
    fluent.predicates()
}

/// The fact of one two-valued fluent (`OnOff`, `Door`, `Water`, `Drain`,
/// `Burner`); `None` for `Setting` and `Power`, which have their own
/// functions.
pub fn fluent_fact(fluent: Fluent, st: &NodeState) -> Option<StateFact> {
    Some(match fluent {
        Fluent::OnOff => match st.power {
            Some(OnOff::On) => StateFact::known(Predicate::On, "power", "on"),
            Some(OnOff::Off) => StateFact::known(Predicate::Off, "power", "off"),
            None => StateFact::assumed(Predicate::Off, "power unknown: assumed off"),
        },
        Fluent::Door => match st.door {
            Some(OpenClosed::Open) => StateFact::known(Predicate::Open, "door", "open"),
            Some(OpenClosed::Closed) => StateFact::known(Predicate::Closed, "door", "closed"),
            None => StateFact::assumed(Predicate::Closed, "door unknown: assumed closed"),
        },
        Fluent::Water => match st.water {
            Some(OnOff::On) => StateFact::known(Predicate::WaterOn, "water", "on"),
            Some(OnOff::Off) => StateFact::known(Predicate::WaterOff, "water", "off"),
            None => StateFact::assumed(Predicate::WaterOff, "water unknown: assumed off"),
        },
        Fluent::Drain => match (st.water, st.door) {
            (Some(OnOff::Off), _) | (None, Some(OpenClosed::Closed)) => StateFact::new(
                Predicate::DrainClosed,
                FactSource::NodeState,
                "the drain holds the water (state.water = off)",
            ),
            (Some(OnOff::On), _) | (None, Some(OpenClosed::Open)) => StateFact::new(
                Predicate::DrainOpen,
                FactSource::NodeState,
                "the drain lets water out (state.water = on)",
            ),
            (None, None) => {
                StateFact::assumed(Predicate::DrainOpen, "drain state unknown: assumed open")
            }
        },
        Fluent::Burner => match st.power {
            Some(OnOff::On) => StateFact::known(Predicate::Lit, "power", "on"),
            Some(OnOff::Off) => StateFact::known(Predicate::Unlit, "power", "off"),
            None => StateFact::assumed(Predicate::Unlit, "burner state unknown: assumed unlit"),
        },
        Fluent::Setting | Fluent::Power => return None,
    })
}

/// How a node is wired, from the task's `power_by` edges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PowerLinks {
    /// The node is an outlet (the source end of a used `power_by` edge).
    pub outlet: bool,
    /// One of the `power_by` edges ending at the node is touching: it is
    /// plugged in when `state.plugged` is unknown.
    pub edge_touching: bool,
    /// Some outlet the node is plugged into has power ([`outlet_live`]).
    pub upstream_live: bool,
}

/// Whether a node is plugged in: `state.plugged`, else its edge touching.
pub fn plugged(st: &NodeState, edge_touching: bool) -> bool {
    st.plugged.unwrap_or(edge_touching)
}

/// Whether an outlet with these fluents and state has power: it is on (or
/// has no switch) and plugged in (or needs no plug: a wall outlet).
pub fn outlet_live(fluents: &[Fluent], st: &NodeState, edge_touching: bool) -> bool {
    let needs_plug = fluents.contains(&Fluent::Power);
    let on = !fluents.contains(&Fluent::OnOff) || st.power == Some(OnOff::On);
    (!needs_plug || plugged(st, edge_touching)) && on
}

/// The power facts of a node in a task with `power_by` edges: `(plugged X)`
/// when plugged in, `(powered X)` when it has power (assumed for a device
/// without a `power_by` edge that needs it), `(on X)` of an outlet without
/// a switch.
pub fn power_facts(fluents: &[Fluent], st: &NodeState, links: &PowerLinks) -> Vec<StateFact> {
    let mut out = Vec::new();
    let has_power_edge = fluents.contains(&Fluent::Power);
    let is_plugged = plugged(st, links.edge_touching);
    if has_power_edge && is_plugged {
        let why = if st.plugged.is_some() {
            "state.plugged = true"
        } else {
            "its power_by edge is touching: plugged"
        };
        out.push(StateFact::new(
            Predicate::Plugged,
            FactSource::NodeState,
            why,
        ));
    }
    // Powered: no power_by edge (on mains), or plugged into an outlet that
    // has power from the start.
    let needs_powered = fluents.contains(&Fluent::OnOff) || links.outlet;
    if !has_power_edge && needs_powered {
        out.push(StateFact::assumed(
            Predicate::Powered,
            "no power_by edge: assumed to have power",
        ));
    } else if has_power_edge && is_plugged && links.upstream_live {
        out.push(StateFact::new(
            Predicate::Powered,
            FactSource::NodeState,
            "plugged into an outlet that has power",
        ));
    }
    if links.outlet && !fluents.contains(&Fluent::OnOff) {
        out.push(StateFact::assumed(
            Predicate::On,
            "an outlet without a switch is on",
        ));
    }
    out
}

/// All facts of a node: one per two-valued fluent, in fluent order, then
/// the power facts when the task has `power_by` edges (`power`).
pub fn node_facts(
    fluents: &[Fluent],
    st: &NodeState,
    power: Option<&PowerLinks>,
) -> Vec<StateFact> {
    let mut out: Vec<StateFact> = fluents.iter().filter_map(|&f| fluent_fact(f, st)).collect();
    if let Some(links) = power {
        out.extend(power_facts(fluents, st, links));
    }
    out
}

/// The level key of a node's current setting (`unknown` when not known).
pub fn current_level(st: &NodeState) -> String {
    st.setting
        .as_deref()
        .map_or_else(|| "unknown".to_string(), level_key)
}

/// `(setting X CUR)`: the node's current level, for a node with levels.
pub fn setting_fact(st: &NodeState) -> StateFact {
    let (source, detail) = match &st.setting {
        Some(s) => (FactSource::NodeState, format!("state.setting = {s}")),
        None => (
            FactSource::Assumption,
            "setting unknown: some other level".to_string(),
        ),
    };
    StateFact {
        predicate: Predicate::Setting,
        level: Some(current_level(st)),
        source,
        detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preds(v: &[StateFact]) -> Vec<(&str, FactSource)> {
        v.iter().map(|f| (f.predicate.as_str(), f.source)).collect()
    }

    #[test]
    fn known_fields_give_node_state_facts_and_unknown_ones_defaults() {
        let st = NodeState {
            power: Some(OnOff::On),
            door: None,
            ..NodeState::default()
        };
        let facts = node_facts(&[Fluent::OnOff, Fluent::Door, Fluent::Setting], &st, None);
        assert_eq!(
            preds(&facts),
            [
                ("on", FactSource::NodeState),
                ("closed", FactSource::Assumption)
            ]
        );
        assert_eq!(facts[0].detail, "state.power = on");
        assert_eq!(facts[1].detail, "door unknown: assumed closed");
        // A field the node has no fluent for gives nothing.
        assert!(
            node_facts(&[Fluent::Water], &NodeState::default(), None)[0].predicate == "water-off"
        );
        assert!(node_facts(&[], &st, None).is_empty());
    }

    #[test]
    fn a_drain_reads_water_then_door_and_a_burner_reads_power() {
        let drain = |water, door| {
            let st = NodeState {
                water,
                door,
                ..NodeState::default()
            };
            fluent_fact(Fluent::Drain, &st).map(|f| f.predicate.as_str())
        };
        assert_eq!(
            drain(Some(OnOff::Off), Some(OpenClosed::Open)),
            Some("drain-closed")
        );
        assert_eq!(drain(None, Some(OpenClosed::Closed)), Some("drain-closed"));
        assert_eq!(drain(Some(OnOff::On), None), Some("drain-open"));
        assert_eq!(drain(None, None), Some("drain-open"));
        let lit = NodeState {
            power: Some(OnOff::On),
            ..NodeState::default()
        };
        assert_eq!(
            fluent_fact(Fluent::Burner, &lit).map(|f| f.predicate.as_str()),
            Some("lit")
        );
        assert_eq!(fluent_fact(Fluent::Power, &lit), None);
        for f in [
            Fluent::OnOff,
            Fluent::Door,
            Fluent::Water,
            Fluent::Drain,
            Fluent::Burner,
        ] {
            for st in [NodeState::default(), lit.clone()] {
                let p = fluent_fact(f, &st).map(|x| x.predicate);
                assert!(
                    p.is_some_and(|p| predicates(f).contains(&p)),
                    "{f:?} gave {p:?}"
                );
            }
        }
    }

    #[test]
    fn power_needs_a_plug_and_a_live_outlet() {
        let plugged_off = NodeState {
            power: Some(OnOff::Off),
            plugged: Some(true),
            ..NodeState::default()
        };
        // A strip: switched (OnOff) and plugged in itself (Power).
        let strip = [Fluent::OnOff, Fluent::Power];
        assert!(!outlet_live(&strip, &plugged_off, false));
        let on = NodeState {
            power: Some(OnOff::On),
            ..plugged_off.clone()
        };
        assert!(outlet_live(&strip, &on, false));
        // A wall outlet: no switch, no plug.
        assert!(outlet_live(&[], &NodeState::default(), false));

        let links = PowerLinks {
            outlet: false,
            edge_touching: false,
            upstream_live: true,
        };
        let lamp = [Fluent::Power, Fluent::OnOff];
        assert_eq!(
            preds(&power_facts(&lamp, &plugged_off, &links)),
            [
                ("plugged", FactSource::NodeState),
                ("powered", FactSource::NodeState)
            ]
        );
        let dead = PowerLinks {
            upstream_live: false,
            ..links
        };
        assert_eq!(preds(&power_facts(&lamp, &plugged_off, &dead)).len(), 1);
        // Unplugged by state, even with a touching edge.
        let out = NodeState {
            plugged: Some(false),
            ..NodeState::default()
        };
        let touching = PowerLinks {
            edge_touching: true,
            ..links
        };
        assert!(power_facts(&lamp, &out, &touching).is_empty());
        let facts = power_facts(&lamp, &NodeState::default(), &touching);
        assert_eq!(facts[0].detail, "its power_by edge is touching: plugged");
        // No power_by edge: a switched device and an outlet are assumed powered.
        let wall = PowerLinks {
            outlet: true,
            ..PowerLinks::default()
        };
        assert_eq!(
            preds(&power_facts(&[], &NodeState::default(), &wall)),
            [
                ("powered", FactSource::Assumption),
                ("on", FactSource::Assumption)
            ]
        );
    }

    #[test]
    fn facts_name_their_node_and_level_through_the_trace() {
        let g = momagraph_graph::parse_graph(
            r#"{"task_instruction": "Put the burner on low.",
              "nodes": [{"id": "burner", "label": "burner", "state": {"power": "off", "setting": "off"}},
                        {"id": "knob", "label": "knob"}],
              "edges": [{"relation_id": "e1", "functional_relationship": "adjust",
                         "object1": {"id": "knob", "label": "knob"}, "object2": {"id": "burner", "label": "burner"},
                         "spatial_relations": ["close"], "is_touching": false}],
              "goal": [{"node": "burner", "state": {"power": "on", "setting": "low"}}]}"#,
        )
        .unwrap();
        let c = super::super::compile(&g).unwrap();
        let mut observed = g.nodes[0].state.clone();
        observed.power = Some(OnOff::On);
        observed.setting = Some("low".into());
        let lit = node_facts(&[Fluent::Burner], &observed, None);
        let atom = lit[0].atom_in(&c.trace, "burner").unwrap();
        assert_eq!(atom.to_string(), "(lit burner)");
        let low = setting_fact(&observed).atom_in(&c.trace, "burner").unwrap();
        assert_eq!(low.to_string(), "(setting burner low)");
        // The compiled init holds the facts of the graph's own state.
        let init: Vec<String> = c.trace.init.iter().map(|f| f.fact.clone()).collect();
        let off = setting_fact(&g.nodes[0].state)
            .atom_in(&c.trace, "burner")
            .unwrap();
        assert!(init.contains(&off.to_string()), "{init:?}");
        // A level the task has no object for, or a node that is no object.
        observed.setting = Some("high".into());
        assert_eq!(setting_fact(&observed).atom_in(&c.trace, "burner"), None);
        assert_eq!(lit[0].atom_in(&c.trace, "stove"), None);
    }

    #[test]
    fn the_setting_is_a_level_key() {
        let st = NodeState {
            setting: Some(" 22C".into()),
            ..NodeState::default()
        };
        let f = setting_fact(&st);
        assert_eq!(
            (f.level.as_deref(), f.source),
            (Some("22c"), FactSource::NodeState)
        );
        assert_eq!(f.detail, "state.setting =  22C");
        let f = setting_fact(&NodeState::default());
        assert_eq!(
            (f.level.as_deref(), f.source),
            (Some("unknown"), FactSource::Assumption)
        );
    }
}
