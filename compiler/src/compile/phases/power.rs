//! Power chains: outlets that can be dead (a strip switched off or not
//! plugged in). With one, plugging in needs no live outlet and power
//! arrives through conditional effects; switching such an outlet on (or
//! plugging it in) powers what is already plugged into it.

use super::super::goal::Fluent;
use super::edges::{Group, Use};
use super::fluents::Fluents;

/// The power-chains phase's result.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub(crate) struct PowerChains {
    /// Outlets with a switch or a `power_by` edge of their own, in outlet order.
    pub dead_outlets: Vec<usize>,
    /// Some such outlet is itself plugged in: `plug-in` passes power on.
    pub chained: bool,
    /// The families among switch, remote, start (0, 1, 2) that switch an
    /// outlet that can be dead.
    pub switched_groups: Vec<usize>,
}

impl PowerChains {
    /// Whether the on/off schemas of family `j` (0 switch, 1 remote, 2
    /// start) must pass power on.
    pub fn propagates(&self, j: usize) -> bool {
        self.switched_groups.contains(&j)
    }
}

/// Finds the outlets that can be dead and what switches them.
pub(crate) fn chains(uses: &[Use], fluents: &Fluents) -> PowerChains {
    let dead_outlets: Vec<usize> = fluents
        .outlets
        .iter()
        .copied()
        .filter(|&o| fluents.has(o, Fluent::OnOff) || fluents.has(o, Fluent::Power))
        .collect();
    let chained = dead_outlets.iter().any(|&o| fluents.has(o, Fluent::Power));
    let switched_groups = uses
        .iter()
        .filter(|u| dead_outlets.contains(&u.target))
        .filter_map(|u| match u.group {
            Group::Switch => Some(0),
            Group::Remote => Some(1),
            Group::Start => Some(2),
            _ => None,
        })
        .collect();
    PowerChains {
        dead_outlets,
        chained,
        switched_groups,
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{self, LAMP, STRIP};
    use super::super::{Cx, edges, fluents};
    use super::*;

    #[test]
    fn a_switched_plugged_strip_is_a_dead_outlet_in_a_chain() {
        let g = testing::graph(STRIP);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        let p = chains(&e.uses, &fluents::collect(&e.uses));
        assert_eq!(p.dead_outlets, [cx.index["strip"]]);
        assert!(p.chained);
        assert!(p.propagates(0) && !p.propagates(1) && !p.propagates(2));

        let g = testing::graph(LAMP);
        let cx = Cx::new(&g, testing::opts()).unwrap();
        let e = edges::classify(&cx);
        assert_eq!(
            chains(&e.uses, &fluents::collect(&e.uses)),
            PowerChains::default()
        );
    }
}
