//! Fluents: the state variables each node has because of the edges that
//! use it (a switched device is on or off, a container open or closed, ...),
//! and which nodes are outlets.

use indexmap::IndexSet;
use rustc_hash::FxHashMap;

use super::super::goal::Fluent;
use super::edges::{Group, Use};

/// The fluents phase's result.
#[derive(Debug, Clone, Default)]
pub(crate) struct Fluents {
    /// Node index → its fluents, in the order the edges gave them.
    pub of: FxHashMap<usize, Vec<Fluent>>,
    /// The outlets (the source end of a used `power_by` edge), in use order.
    pub outlets: IndexSet<usize>,
}

impl Fluents {
    /// The fluents of node `n` (none: empty).
    pub fn get(&self, n: usize) -> &[Fluent] {
        self.of.get(&n).map_or(&[], Vec::as_slice)
    }

    /// Whether node `n` has fluent `f`.
    pub fn has(&self, n: usize, f: Fluent) -> bool {
        self.get(n).contains(&f)
    }

    fn add(&mut self, n: usize, f: Fluent) {
        let v = self.of.entry(n).or_default();
        if !v.contains(&f) {
            v.push(f);
        }
    }
}

/// Gives each used edge's target the fluents of its schema family.
pub(crate) fn collect(uses: &[Use]) -> Fluents {
    let mut fl = Fluents::default();
    for u in uses {
        match u.group {
            Group::Switch | Group::Remote | Group::Start => fl.add(u.target, Fluent::OnOff),
            Group::Door => fl.add(u.target, Fluent::Door),
            Group::Power => {
                fl.add(u.target, Fluent::Power);
                fl.outlets.insert(u.trigger);
            }
            Group::Water => fl.add(u.target, Fluent::Water),
            Group::Drain => fl.add(u.target, Fluent::Drain),
            Group::Knob | Group::RemoteKnob => fl.add(u.target, Fluent::Setting),
            Group::Burner => {
                fl.add(u.target, Fluent::Burner);
                fl.add(u.target, Fluent::Setting);
            }
            Group::Pair => {}
        }
    }
    fl
}

/// The used pairings as (portable, target) node indices, for the goal.
pub(crate) fn pairs(uses: &[Use]) -> Vec<(usize, usize)> {
    uses.iter()
        .filter(|u| u.group == Group::Pair)
        .map(|u| (u.trigger, u.target))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::testing::{self, STRIP};
    use super::super::{Cx, edges};
    use super::*;

    #[test]
    fn a_strip_is_switched_and_powered_and_an_outlet() {
        let g = testing::graph(STRIP);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let fl = collect(&edges::classify(&cx).uses);
        let (lamp, strip, wall) = (cx.index["lamp"], cx.index["strip"], cx.index["wall"]);
        assert_eq!(fl.get(lamp), [Fluent::Power, Fluent::OnOff]);
        assert_eq!(fl.get(strip), [Fluent::OnOff, Fluent::Power]);
        assert!(fl.get(wall).is_empty());
        assert!(fl.has(strip, Fluent::Power) && !fl.has(wall, Fluent::OnOff));
        assert_eq!(
            fl.outlets.iter().copied().collect::<Vec<_>>(),
            [strip, wall]
        );
    }
}
