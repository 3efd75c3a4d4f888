//! What each action schema of the household domain is meant to do to its
//! target node, as a node state: the belief's prediction, which the
//! executor compares with what it observes, and the effect the simulator
//! applies to the nodes the touched part truly affects.

use momagraph_graph::{NodeState, OnOff, OpenClosed};

/// The state an action is meant to give its target (`None`: no state
/// change, e.g. navigation or picking up).
pub fn intended(action: &str, level: Option<&str>) -> Option<NodeState> {
    let mut st = NodeState::default();
    match action {
        "switch-on" | "remote-on" | "press-start" | "light-burner" => st.power = Some(OnOff::On),
        "switch-off" | "remote-off" | "press-stop" | "extinguish-burner" => {
            st.power = Some(OnOff::Off)
        }
        "pull-open" | "push-open" => st.door = Some(OpenClosed::Open),
        "pull-close" | "push-close" => st.door = Some(OpenClosed::Closed),
        "turn-on-water" | "open-drain" => st.water = Some(OnOff::On),
        "turn-off-water" | "close-drain" => st.water = Some(OnOff::Off),
        "plug-in" => st.plugged = Some(true),
        "rotate-knob" | "remote-adjust" => st.setting = Some(level?.to_string()),
        _ => return None,
    }
    Some(st)
}

/// The state that undoes `st` on a node that was `before` (the fields of
/// `st` with the values of `before`, or the opposite value when unknown).
pub fn undo(st: &NodeState, before: &NodeState) -> NodeState {
    let flip = |v: OnOff| match v {
        OnOff::On => OnOff::Off,
        OnOff::Off => OnOff::On,
    };
    NodeState {
        power: st.power.map(|v| before.power.unwrap_or(flip(v))),
        door: st.door.map(|v| {
            before.door.unwrap_or(match v {
                OpenClosed::Open => OpenClosed::Closed,
                OpenClosed::Closed => OpenClosed::Open,
            })
        }),
        water: st.water.map(|v| before.water.unwrap_or(flip(v))),
        setting: st.setting.as_ref().and(before.setting.clone()),
        plugged: st.plugged.map(|v| before.plugged.unwrap_or(!v)),
        extra: Default::default(),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;

    #[test]
    fn effects_follow_the_schema_names_and_undo_restores_the_prior_value() {
        assert_eq!(
            intended("light-burner", None).unwrap().power,
            Some(OnOff::On)
        );
        assert_eq!(
            intended("pull-open", None).unwrap().door,
            Some(OpenClosed::Open)
        );
        assert_eq!(
            intended("rotate-knob", Some("high"))
                .unwrap()
                .setting
                .as_deref(),
            Some("high")
        );
        assert!(intended("rotate-knob", None).is_none());
        assert!(intended("navigate", None).is_none());
        let on = intended("switch-on", None).unwrap();
        assert_eq!(undo(&on, &NodeState::default()).power, Some(OnOff::Off));
        let was_on = NodeState {
            power: Some(OnOff::On),
            ..NodeState::default()
        };
        assert_eq!(undo(&on, &was_on).power, Some(OnOff::On));
    }
}
