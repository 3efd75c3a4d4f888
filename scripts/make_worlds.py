#!/usr/bin/env python3
"""Writes the simulator's world files under examples/worlds/ (and the belief
graphs under examples/worlds/beliefs/ that the example graphs lack).

Each world is a belief graph turned into the truth: hypothesis groups keep
only their true edge (no hypotheses), nodes can be dropped (missing objects),
states changed (a strip that is off, a device that is unplugged), nodes and
edges added (the burners a wrong knob lights), and `sim` keys set (a stuck
door). Run from the repository root: python3 scripts/make_worlds.py
"""
import copy
import json
import os

W = "examples/worlds"
G = "examples/graphs"
B = W + "/beliefs"


def load(path):
    with open(path) as f:
        return json.load(f)


def dump(obj, path):
    with open(path, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")


def node(id, label, kind="object", part_of=None, state=None, bbox=None):
    n = {"id": id, "label": label, "kind": kind}
    if part_of:
        n["part_of"] = part_of
    if state:
        n["state"] = state
    if bbox:
        n["bbox"] = {"center": bbox[0], "size": bbox[1]}
    return n


def edge(rid, rel, a, al, b, bl, spatial=("close",), conf=None, hyp=False):
    e = {"relation_id": rid, "functional_relationship": rel,
         "object1": {"id": a, "label": al}, "object2": {"id": b, "label": bl},
         "spatial_relations": list(spatial), "is_touching": False}
    if conf is not None:
        e["confidence"] = conf
    if hyp:
        e["hypothesis"] = True
    return e


def beliefs():
    """Belief graphs the examples lack."""
    stove = node("stove", "stove", bbox=([1.3, 0.0, 0.45], [0.6, 0.76, 0.9]))
    fl = node("burner_front_left", "burner", "part", "stove", {"power": "off"},
              ([1.15, 0.2, 0.91], [0.2, 0.2, 0.02]))
    knobs = {"knob1": [0.98, 0.3, 0.8], "knob2": [0.98, 0.1, 0.8],
             "knob3": [0.98, -0.1, 0.8], "knob4": [0.98, -0.3, 0.8]}
    kn = [node(k, "knob", "part", "stove", None, (c, [0.04, 0.05, 0.05])) for k, c in knobs.items()]
    dump({"task_instruction": "Light the front left burner.", "action_type": "rotate",
          "function_type": "parameter_adjustment", "nodes": [stove, fl] + kn,
          "edges": [edge(f"e{i + 1}", "adjust", k, "knob", "burner_front_left", "burner",
                         ("in_front_of", "lower_than", "close"), c, True)
                    for i, (k, c) in enumerate(zip(knobs, [0.4, 0.3, 0.2, 0.1]))],
          "subgraph_id": "kitchen_03/light_burner_four_knobs", "scene_id": "kitchen_03"},
         B + "/kitchen_t4_light_burner_four_knobs.json")
    r = load(G + "/living_room_t1_turn_on_tv_remote.json")
    m = load(G + "/living_room_t4_turn_on_tv_remote_missing.json")
    dump({"task_instruction": "Turn on the TV.", "action_type": "press", "function_type": "device_control",
          "nodes": [r["nodes"][0], r["nodes"][1], m["nodes"][1]],
          "edges": [r["edges"][0], dict(m["edges"][0], relation_id="e2")],
          "subgraph_id": "living_room_01/turn_on_tv_remote_or_button", "scene_id": "living_room_01"},
         B + "/living_room_t4_turn_on_tv_remote_or_button.json")
    # Beliefs that are wrong about a state.
    for name, base, states in [
        ("bedroom_t3_lamp_strip_believed_on", "bedroom_t3_lamp_via_power_strip",
         {"power_strip": {"power": "on", "plugged": True}}),
        ("bedroom_t3_lamp_believed_plugged", "bedroom_t3_lamp_via_power_strip",
         {"power_strip": {"power": "on", "plugged": True}, "lamp": {"power": "off", "plugged": True}}),
        ("kitchen_t2_toaster_believed_plugged", "kitchen_t2_power_on_toaster",
         {"toaster": {"power": "off", "plugged": True}}),
    ]:
        g = load(G + f"/{base}.json")
        for n in g["nodes"]:
            if n["id"] in states:
                n["state"] = states[n["id"]]
        if name == "kitchen_t2_toaster_believed_plugged":
            g["goal"] = [{"node": "toaster", "state": {"power": "on"}}]
        dump(g, B + f"/{name}.json")


def world(belief_rel, truth=None, drop=(), states=None, sim=None, add_nodes=(), add_edges=(), note=None,
          max_actions=None):
    """A world from the belief at examples/worlds/BELIEF_REL."""
    g = copy.deepcopy(load(os.path.join(W, belief_rel)))
    truth = truth or {}
    edges = []
    groups = {}
    for e in g["edges"]:
        if e.get("hypothesis"):
            groups.setdefault(e["object2"]["id"], []).append(e)
        else:
            edges.append(e)
    for target, es in groups.items():
        true = truth.get(target) or max(es, key=lambda e: e.get("confidence", 0))["object1"]["id"]
        for e in es:
            if e["object1"]["id"] == true:
                e = dict(e)
                e.pop("hypothesis", None)
                e.pop("confidence", None)
                edges.append(e)
    g["edges"] = [e for e in edges if e["object1"]["id"] not in drop and e["object2"]["id"] not in drop]
    g["nodes"] = [n for n in g["nodes"] if n["id"] not in drop and n.get("part_of") not in drop]
    for n in g["nodes"]:
        if states and n["id"] in states:
            n["state"] = dict(n.get("state", {}), **states[n["id"]])
        if sim and n["id"] in sim:
            n["sim"] = sim[n["id"]]
    g["nodes"] += list(add_nodes)
    g["edges"] += list(add_edges)
    meta = {"belief": belief_rel}
    if max_actions is not None:
        # What the truth and the confidence order imply (without one, the
        # run must take exactly its first plan's steps).
        meta["max_actions"] = max_actions
    if note:
        meta["note"] = note
    g["sim"] = meta
    g.pop("goal", None)
    return g


def burner(id, c):
    return node(id, "burner", "part", "stove", {"power": "off"}, (c, [0.2, 0.2, 0.02]))


def worlds():
    back = {"burner_back_left": [1.45, 0.2, 0.91], "burner_back_right": [1.45, -0.2, 0.91],
            "burner_front_right": [1.15, -0.2, 0.91]}
    yield "kitchen_t4_true_knob_third", world(
        "beliefs/kitchen_t4_light_burner_four_knobs.json", truth={"burner_front_left": "knob3"},
        add_nodes=[burner(b, c) for b, c in back.items()],
        add_edges=[edge("t1", "adjust", "knob1", "knob", "burner_back_left", "burner", ("in_front_of", "lower_than", "close")),
                   edge("t2", "adjust", "knob2", "knob", "burner_back_right", "burner", ("in_front_of", "lower_than", "close")),
                   edge("t4", "adjust", "knob4", "knob", "burner_front_right", "burner", ("in_front_of", "lower_than", "close"))],
        note="the true knob (knob3) is the third most likely; knob1 and knob2 light the back burners",
        max_actions=6)  # navigate, knob1, knob2, knob3, turn knob1 and knob2 back
    yield "kitchen_t4_three_knobs_true_second", world(
        "../graphs/kitchen_t4_light_burner_three_knobs.json", truth={"burner_front_left": "knob2"},
        add_nodes=[burner("burner_back_left", back["burner_back_left"])],
        add_edges=[edge("t1", "adjust", "knob1", "knob", "burner_back_left", "burner", ("in_front_of", "lower_than", "close"))],
        note="knob1 lights the back-left burner; knob2 is the true one",
        max_actions=4)  # navigate, knob1, knob2, turn knob1 back
    yield "kitchen_t4_three_knobs_true_first", world("../graphs/kitchen_t4_light_burner_three_knobs.json", max_actions=2)
    yield "living_room_t4_remote_missing_use_button", world(
        "beliefs/living_room_t4_turn_on_tv_remote_or_button.json", drop=["remote"],
        note="the remote is not where the graph says: the TV's own button",
        max_actions=4)  # navigate, grasp (not found), navigate, press the button
    yield "living_room_t4_remote_present", world("beliefs/living_room_t4_turn_on_tv_remote_or_button.json")
    yield "kitchen_t1_stuck_fridge_door", world(
        "../graphs/kitchen_t1_open_fridge_handle.json", sim={"fridge": {"stuck": 1}},
        note="the fridge door opens on the second pull",
        max_actions=3)  # navigate, pull (stuck), pull
    yield "bedroom_t1_stuck_wardrobe_door", world(
        "../graphs/bedroom_t1_open_wardrobe.json", sim={"wardrobe": {"stuck": 1, "durations": {"pull": 4.5}}}, max_actions=3)
    yield "bedroom_t3_power_strip_off", world(
        "beliefs/bedroom_t3_lamp_strip_believed_on.json", states={"power_strip": {"power": "off"}},
        note="the belief says the strip is on; it is off",
        max_actions=4)  # navigate, switch (no light), strip switch, switch
    yield "bedroom_t3_lamp_unplugged", world(
        "beliefs/bedroom_t3_lamp_believed_plugged.json", states={"lamp": {"plugged": False}},
        note="the belief says the lamp is plugged in; it is not",
        max_actions=3)  # navigate (the unplugged plug is in view), plug in, switch
    yield "kitchen_t2_toaster_unplugged", world(
        "beliefs/kitchen_t2_toaster_believed_plugged.json", states={"toaster": {"plugged": False}}, max_actions=3)  # as above
    yield "kitchen_t4_ceiling_light_second_switch", world(
        "../graphs/kitchen_t4_ceiling_light_two_switches.json", truth={"ceiling_light": "switch2"}, max_actions=3)  # navigate, switch1, switch2 (one place)
    yield "bathroom_t4_exhaust_fan_least_likely_switch", world(
        "../graphs/bathroom_t4_exhaust_fan_three_switches.json", truth={"exhaust_fan": "switch1"}, max_actions=4)  # navigate, switch3, switch2, switch1
    yield "bedroom_t4_bedside_lamp_wall_switch", world(
        "../graphs/bedroom_t4_bedside_lamp_two_switches.json", truth={"lamp": "wall_switch"}, max_actions=4)  # lamp switch, then walk to the wall switch
    yield "living_room_t4_ceiling_light_first_switch", world(
        "../graphs/living_room_t4_ceiling_light_two_switches.json")
    for base in ["kitchen_t1_open_fridge_handle", "kitchen_t1_open_microwave", "kitchen_t1_turn_off_faucet",
                 "kitchen_t1_put_lid_on_pot", "kitchen_t2_preheat_oven", "kitchen_t2_power_on_toaster",
                 "bathroom_t1_drain_bathtub", "bathroom_t1_flush_toilet", "bathroom_t1_turn_on_light",
                 "bathroom_t2_fill_bathtub", "bathroom_t4_wall_heater_remote_missing",
                 "bedroom_t1_open_window", "bedroom_t1_close_curtains", "bedroom_t2_charge_phone",
                 "bedroom_t4_ceiling_fan_pull_chain", "living_room_t1_adjust_thermostat",
                 "living_room_t1_turn_on_tv_remote", "living_room_t1_turn_on_fan",
                 "living_room_t2_air_conditioner_remote", "living_room_t3_watch_tv_power_strip",
                 "kitchen_t3_make_coffee"]:
        yield base, world(f"../graphs/{base}.json")


if __name__ == "__main__":
    os.makedirs(B, exist_ok=True)
    beliefs()
    for name, g in worlds():
        dump(g, f"{W}/{name}.json")
