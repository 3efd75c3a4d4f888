#!/usr/bin/env python3
"""Writes the referring-expression graphs of this folder (one JSON each).

The graphs are small on purpose: a few candidates of one head noun that
differ only in where they are (boxes, or stated spatial relations when
boxes are missing), in a label word, or in what they stand on. Node ids are
neutral (b1, b2, ...) so that nothing but boxes, relations, labels and
part_of can tell the candidates apart. The expected goals are in
expected.json, written by hand.
"""
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
GRAPHS = {}


def node(i, label, kind="object", part_of=None, box=None, state=None):
    n = {"id": i, "label": label, "kind": kind}
    if part_of:
        n["part_of"] = part_of
    if state:
        n["state"] = state
    if box:
        n["bbox"] = {"center": list(box[0]), "size": list(box[1])}
    return n


def edge(rid, rel, a, b, spatial=(), touching=False):
    e = {
        "relation_id": rid,
        "object1": {"id": a[0], "label": a[1]},
        "object2": {"id": b[0], "label": b[1]},
        "spatial_relations": list(spatial),
        "is_touching": touching,
    }
    if rel:
        e["functional_relationship"] = rel
    return e


def graph(name, instruction, nodes, edges, action=None, function=None):
    g = {"task_instruction": instruction}
    if action:
        g["action_type"] = action
    if function:
        g["function_type"] = function
    g["nodes"] = nodes
    g["edges"] = edges
    g["subgraph_id"] = "referring/" + name
    g["scene_id"] = "referring_" + name.split("_")[0]
    GRAPHS[name] = g


# --- kitchen: a four-burner stove, knobs in a row in front -----------------
BURNERS = {  # id: (x, y) of the burner; front = smaller x, left = larger y
    "b1": (1.15, 0.2),  # front left
    "b2": (1.15, -0.2),  # front right
    "b3": (1.45, 0.2),  # back left
    "b4": (1.45, -0.2),  # back right
}
KNOB_Y = {"b1": 0.3, "b3": 0.1, "b4": -0.1, "b2": -0.3}


def stove(boxes=True, burners=BURNERS):
    nodes = [node("stove", "stove", box=((1.3, 0.0, 0.45), (0.6, 0.76, 0.9)) if boxes else None)]
    edges = []
    for k, (i, (x, y)) in enumerate(burners.items(), start=1):
        nodes.append(node(i, "burner", "part", "stove",
                          ((x, y, 0.91), (0.2, 0.2, 0.02)) if boxes else None,
                          {"power": "off"}))
        nodes.append(node(f"k{k}", "knob", "part", "stove",
                          ((0.98, KNOB_Y.get(i, 0.0), 0.8), (0.04, 0.05, 0.05)) if boxes else None))
        edges.append(edge(f"e{k}", "adjust", (f"k{k}", "knob"), (i, "burner"),
                          ["in_front_of", "lower_than", "close"]))
    return nodes, edges


for name, text in [
    ("kitchen_front_left_burner", "Turn on the front left burner."),
    ("kitchen_back_right_burner", "Light the back right burner."),
    ("kitchen_left_burner_ambiguous", "Turn on the left burner."),
    ("kitchen_both_front_burners", "Turn on both front burners."),
    ("kitchen_all_burners", "Turn on all the burners."),
    ("kitchen_burner_ambiguous", "Turn on the burner."),
    ("kitchen_nearest_burner_left", "Turn on the nearest burner on the left."),
]:
    n, e = stove()
    graph(name, text, n, e, "rotate", "device_control")

# A row of four burners (a wide cooktop), left to right b1..b4.
ROW = {"b1": (1.2, 0.45), "b2": (1.2, 0.15), "b3": (1.2, -0.15), "b4": (1.2, -0.45)}
for name, text in [
    ("kitchen_third_burner_from_left", "Turn on the third burner from the left."),
    ("kitchen_second_burner_from_right", "Turn on the second burner from the right."),
    ("kitchen_rightmost_burner", "Light the rightmost burner."),
]:
    n, e = stove(burners=ROW)
    graph(name, text, n, e, "rotate", "device_control")

# Two burners without boxes: only stated relations tell them apart.
TWO = {"b1": (0, 0), "b2": (0, 0)}
n, e = stove(boxes=False, burners=TWO)
e.append(edge("s1", None, ("b1", "burner"), ("b2", "burner"), ["left_of", "close"]))
graph("kitchen_right_burner_relations", "Turn on the right burner.", n, e, "rotate", "device_control")

n, e = stove(boxes=False, burners=TWO)
graph("kitchen_left_burner_no_evidence", "Turn on the left burner.", n, e, "rotate", "device_control")

# Shared reference: b1 is left of the pot, b2 right of it.
n, e = stove(boxes=False, burners=TWO)
n.append(node("pot", "pot"))
e.append(edge("s1", None, ("b1", "burner"), ("pot", "pot"), ["left_of"]))
e.append(edge("s2", None, ("b2", "burner"), ("pot", "pot"), ["right_of"]))
graph("kitchen_left_burner_shared_reference", "Turn on the left burner.", n, e, "rotate", "device_control")


# --- kitchen: a chest of three drawers, each with its handle ----------------
def drawers(boxes=True, zs=(0.8, 0.6, 0.4), y=0.0, whole="chest", prefix="d", first=1,
            whole_label="chest of drawers", whole_box=True):
    nodes = [] if whole is None else [
        node(whole, whole_label, box=((1.0, y, 0.5), (0.5, 0.6, 1.0)) if boxes and whole_box else None)]
    edges = []
    for k, z in enumerate(zs, start=first):
        d, h = f"{prefix}{k}", f"{prefix}h{k}"
        nodes.append(node(d, "drawer", "part", whole,
                          ((1.0, y, z), (0.5, 0.55, 0.18)) if boxes else None, {"door": "closed"}))
        nodes.append(node(h, "handle", "part", d,
                          ((0.74, y, z), (0.03, 0.15, 0.03)) if boxes else None))
        edges.append(edge(f"e{prefix}{k}", "open_or_close", (h, "handle"), (d, "drawer"),
                          ["in_front_of", "touching"], True))
    return nodes, edges


for name, text in [
    ("kitchen_top_drawer", "Open the top drawer."),
    ("kitchen_middle_drawer", "Open the middle drawer."),
    ("kitchen_second_drawer", "Open the second drawer."),
    ("kitchen_bottom_drawer", "Open the bottom drawer."),
    ("kitchen_drawer_ambiguous", "Open the drawer."),
    ("kitchen_all_drawers", "Open all the drawers."),
]:
    n, e = drawers()
    graph(name, text, n, e, "pull", "open_close_control")

# Drawer under the sink: two single drawers, one below the sink's box.
n = [node("sink", "sink", box=((1.2, 0.5, 0.9), (0.6, 0.5, 0.2))),
     node("counter", "counter", box=((1.2, -0.5, 0.9), (0.6, 0.8, 0.05)))]
e = []
for k, y in [(1, -0.5), (2, 0.5)]:
    n.append(node(f"d{k}", "drawer", "object", None, ((1.2, y, 0.6), (0.5, 0.45, 0.2)), {"door": "closed"}))
    n.append(node(f"h{k}", "handle", "part", f"d{k}", ((0.94, y, 0.6), (0.03, 0.15, 0.03))))
    e.append(edge(f"e{k}", "open_or_close", (f"h{k}", "handle"), (f"d{k}", "drawer"), ["in_front_of"], True))
graph("kitchen_drawer_under_sink", "Open the drawer under the sink.", n, e, "pull", "open_close_control")

# Two kettles: next to the toaster, and a red one.
def kettles(labels=("kettle", "kettle")):
    n = [node("toaster", "toaster", box=((1.0, -0.6, 0.95), (0.3, 0.2, 0.2)))]
    e = []
    for k, (y, lab) in enumerate(zip((-0.3, 0.5), labels), start=1):
        n.append(node(f"t{k}", lab, box=((1.0, y, 0.98), (0.2, 0.2, 0.25)), state={"power": "off"}))
        n.append(node(f"s{k}", "switch", "part", f"t{k}", ((0.92, y, 0.88), (0.03, 0.03, 0.02))))
        e.append(edge(f"e{k}", "control", (f"s{k}", "switch"), (f"t{k}", lab), ["lower_than", "touching"], True))
    return n, e


n, e = kettles()
graph("kitchen_kettle_next_to_toaster", "Switch on the kettle next to the toaster.", n, e, "press", "device_control")
n, e = kettles(("white kettle", "red kettle"))
graph("kitchen_red_kettle", "Switch on the red kettle.", n, e, "press", "device_control")

# Two cabinets, small and large.
n, e = [], []
for k, (y, lab) in enumerate([(0.4, "large cabinet"), (-0.4, "small cabinet")], start=1):
    n.append(node(f"c{k}", lab, box=((1.2, y, 1.6), (0.4, 0.6, 0.6)), state={"door": "closed"}))
    n.append(node(f"h{k}", "handle", "part", f"c{k}", ((0.99, y, 1.45), (0.03, 0.03, 0.12))))
    e.append(edge(f"e{k}", "open_or_close", (f"h{k}", "handle"), (f"c{k}", lab), ["in_front_of"], True))
graph("kitchen_small_cabinet", "Open the small cabinet.", n, e, "pull", "open_close_control")

# Several clauses over the stove and the drawers.
def stove_and_drawers():
    n1, e1 = stove()
    n2, e2 = drawers(y=0.9)
    return n1 + n2, e1 + e2


for name, text in [
    ("kitchen_drawer_and_burner", "Open the top drawer and turn on the front right burner."),
    ("kitchen_burner_then_drawer", "Turn on the front right burner, then open the top drawer."),
    ("kitchen_clause_ungroundable", "Open the top drawer and turn on the dishwasher."),
    ("kitchen_second_clause_ambiguous", "Open the bottom drawer and turn on the left burner."),
]:
    n, e = stove_and_drawers()
    graph(name, text, n, e)


# --- bedroom: two nightstands with a lamp each ------------------------------
def nightstands(boxes=True):
    n, e = [], []
    for k, y in [(1, 0.8), (2, -0.8)]:  # n1 on the left, n2 on the right
        n.append(node(f"n{k}", "nightstand", box=((1.5, y, 0.3), (0.4, 0.4, 0.6)) if boxes else None))
        n.append(node(f"l{k}", "lamp", box=((1.5, y, 0.8), (0.2, 0.2, 0.4)) if boxes else None,
                      state={"power": "on"}))
        n.append(node(f"w{k}", "switch", "part", f"l{k}", ((1.45, y, 0.62), (0.03, 0.03, 0.02)) if boxes else None))
        e.append(edge(f"e{k}", "control", (f"w{k}", "switch"), (f"l{k}", "lamp"), ["lower_than", "touching"], True))
    return n, e


n, e = nightstands()
graph("bedroom_lamp_on_right_nightstand", "Turn off the lamp on the right nightstand.", n, e, "press", "device_control")
n, e = nightstands()
graph("bedroom_both_lamps", "Turn off both lamps.", n, e, "press", "device_control")
n, e = nightstands()
graph("bedroom_lamp_ambiguous", "Turn off the lamp.", n, e, "press", "device_control")
n, e = nightstands()
graph("bedroom_left_lamp", "Switch off the left lamp.", n, e, "press", "device_control")
n, e = nightstands(boxes=False)
e += [edge("s1", None, ("l1", "lamp"), ("n1", "nightstand"), ["higher_than"], True),
      edge("s2", None, ("l2", "lamp"), ("n2", "nightstand"), ["higher_than"], True),
      edge("s3", None, ("n1", "nightstand"), ("n2", "nightstand"), ["left_of", "far"])]
graph("bedroom_lamp_on_right_nightstand_relations", "Turn off the lamp on the right nightstand.", n, e,
      "press", "device_control")
n, e = nightstands(boxes=False)
graph("bedroom_lamp_on_right_nightstand_no_evidence", "Turn off the lamp on the right nightstand.", n, e,
      "press", "device_control")

# A wardrobe with two doors (boxes), handles on each.
def two_doors(whole, whole_label, x=1.4, boxes=True):
    n = [node(whole, whole_label, box=((x, 0.0, 1.0), (0.6, 1.2, 2.0)) if boxes else None)]
    e = []
    for k, y in [(1, 0.3), (2, -0.3)]:
        n.append(node(f"door{k}", "door", "part", whole, ((x - 0.3, y, 1.0), (0.03, 0.6, 2.0)) if boxes else None,
                      {"door": "closed"}))
        n.append(node(f"h{k}", "handle", "part", f"door{k}", ((x - 0.33, -y * 0.1, 1.0), (0.03, 0.03, 0.2)) if boxes else None))
        e.append(edge(f"e{k}", "open_or_close", (f"h{k}", "handle"), (f"door{k}", "door"), ["in_front_of"], True))
    return n, e


n, e = two_doors("wardrobe", "wardrobe")
graph("bedroom_left_wardrobe_door", "Open the left door of the wardrobe.", n, e, "pull", "open_close_control")
n, e = two_doors("wardrobe", "wardrobe")
graph("bedroom_both_wardrobe_doors", "Open both wardrobe doors.", n, e, "pull", "open_close_control")
n, e = two_doors("wardrobe", "wardrobe", boxes=False)
graph("bedroom_wardrobe_door_no_boxes", "Open the right door of the wardrobe.", n, e, "pull", "open_close_control")


def windows(spec):
    n, e = [], []
    for k, (x, y, z) in enumerate(spec, start=1):
        n.append(node(f"win{k}", "window", box=((x, y, z), (0.1, 0.8, 1.0)), state={"door": "closed"}))
        n.append(node(f"wh{k}", "handle", "part", f"win{k}", ((x - 0.06, y, z - 0.3), (0.03, 0.1, 0.03))))
        e.append(edge(f"e{k}", "open_or_close", (f"wh{k}", "handle"), (f"win{k}", "window"), ["in_front_of"], True))
    return n, e


n, e = windows([(2.5, 1.0, 1.4), (2.5, 0.0, 1.4), (2.5, -1.0, 1.4)])
graph("bedroom_every_window", "Open every window.", n, e, "open", "open_close_control")
n, e = windows([(2.5, 1.0, 1.4), (4.0, 0.0, 1.4)])
graph("bedroom_farthest_window", "Open the farthest window.", n, e, "open", "open_close_control")

# Two curtains: plural.
n, e = [], []
for k, y in [(1, 0.5), (2, -0.5)]:
    n.append(node(f"c{k}", "curtain", box=((2.5, y, 1.5), (0.05, 0.9, 2.0)), state={"door": "open"}))
    n.append(node(f"cord{k}", "cord", "part", f"c{k}", ((2.4, y * 1.8, 1.2), (0.02, 0.02, 0.5))))
    e.append(edge(f"e{k}", "open_or_close", (f"cord{k}", "cord"), (f"c{k}", "curtain"), ["in_front_of"], True))
graph("bedroom_close_curtains", "Close the curtains.", n, e, "pull", "open_close_control")

# A lamp by the window, another by the bed.
n, e = [node("window", "window", box=((3.0, 1.2, 1.4), (0.1, 1.0, 1.2))),
        node("bed", "bed", box=((2.0, -1.0, 0.3), (2.0, 1.6, 0.6)))], []
for k, (x, y) in enumerate([(2.0, 0.2), (2.8, 1.0)], start=1):
    n.append(node(f"l{k}", "lamp", box=((x, y, 0.8), (0.3, 0.3, 1.6)), state={"power": "off"}))
    n.append(node(f"w{k}", "switch", "part", f"l{k}", ((x, y, 0.9), (0.03, 0.03, 0.02))))
    e.append(edge(f"e{k}", "control", (f"w{k}", "switch"), (f"l{k}", "lamp"), ["touching"], True))
graph("bedroom_lamp_by_window", "Turn on the lamp by the window.", n, e, "press", "device_control")


# --- living room -------------------------------------------------------------
n, e = windows([(3.0, 1.0, 1.4), (3.0, -1.0, 1.4)])
graph("living_room_left_window", "Open the left window.", n, e, "open", "open_close_control")
n, e = windows([(3.0, 0.6, 2.0), (3.0, -0.6, 2.0), (3.0, 0.6, 0.9), (3.0, -0.6, 0.9)])
graph("living_room_top_right_window", "Open the top right window.", n, e, "open", "open_close_control")
n, e = windows([(3.0, 0.6, 2.0), (3.0, -0.6, 2.0), (3.0, 0.6, 0.9), (3.0, -0.6, 0.9)])
graph("living_room_all_windows", "Open all the windows.", n, e, "open", "open_close_control")
n, e = windows([(3.0, 0.6, 2.0), (3.0, -0.6, 2.0)])
for x in n:
    x.pop("bbox", None)
graph("living_room_window_no_boxes_ambiguous", "Open the window.", n, e, "open", "open_close_control")
n, e = windows([(3.0, 0.6, 2.0), (3.0, -0.6, 2.0)])
for x in n:
    x.pop("bbox", None)
e.append(edge("s1", None, ("win2", "window"), ("win1", "window"), ["right_of"]))
graph("living_room_left_window_relations", "Open the left window.", n, e, "open", "open_close_control")


def lights_with_switches(spec, extra=()):
    n, e = list(extra), []
    for k, (x, y, z) in enumerate(spec, start=1):
        n.append(node(f"l{k}", "lamp", box=((x, y, z), (0.3, 0.3, 1.5)), state={"power": "off"}))
        n.append(node(f"s{k}", "switch", "part", f"l{k}", ((x, y, z), (0.03, 0.03, 0.02))))
        e.append(edge(f"e{k}", "control", (f"s{k}", "switch"), (f"l{k}", "lamp"), ["touching"], True))
    return n, e


sofa = node("sofa", "sofa", box=((2.5, -1.0, 0.4), (0.9, 2.0, 0.8)))
n, e = lights_with_switches([(2.5, 0.4, 0.75), (2.5, -2.6, 0.75), (1.0, 2.0, 0.75)], [sofa])
graph("living_room_lamp_next_to_sofa", "Turn on the lamp next to the sofa.", n, e, "press", "device_control")
n, e = lights_with_switches([(1.5, 1.5, 0.75), (3.5, -0.5, 0.75)])
graph("living_room_nearest_lamp", "Turn on the nearest lamp.", n, e, "press", "device_control")
n, e = lights_with_switches([(2.0, 1.2, 0.75), (2.0, -1.2, 0.75)])
graph("living_room_lamp_on_the_left", "Turn on the lamp on the left.", n, e, "press", "device_control")
n, e = lights_with_switches([(2.0, 1.2, 0.75), (2.0, -1.2, 0.75)])
n.append(node("fan", "fan", box=((2.0, 0.0, 0.5), (0.4, 0.4, 1.0)), state={"power": "off"}))
n.append(node("fb", "button", "part", "fan", ((1.85, 0.0, 0.9), (0.03, 0.03, 0.02))))
e.append(edge("e9", "activate", ("fb", "button"), ("fan", "fan"), ["touching"], True))
graph("living_room_fan_and_right_lamp", "Turn on the fan and the right lamp.", n, e)


# --- bathroom: a double vanity ----------------------------------------------
def vanity(extra=True):
    n, e = [], []
    for k, y in [(1, 0.5), (2, -0.5)]:
        n.append(node(f"sink{k}", "sink", box=((1.0, y, 0.85), (0.45, 0.5, 0.15))))
        n.append(node(f"f{k}", "faucet", box=((1.2, y, 1.0), (0.1, 0.05, 0.2)), state={"water": "off"}))
        n.append(node(f"fh{k}", "handle", "part", f"f{k}", ((1.2, y, 1.1), (0.08, 0.03, 0.03))))
        e.append(edge(f"e{k}", "activate", (f"fh{k}", "handle"), (f"f{k}", "faucet"), ["higher_than", "touching"], True))
        if extra:
            n.append(node(f"cab{k}", "cabinet", box=((1.0, y, 0.4), (0.5, 0.55, 0.7)), state={"door": "closed"}))
            n.append(node(f"ch{k}", "handle", "part", f"cab{k}", ((0.74, y, 0.6), (0.03, 0.03, 0.12))))
            e.append(edge(f"c{k}", "open_or_close", (f"ch{k}", "handle"), (f"cab{k}", "cabinet"), ["in_front_of"], True))
    return n, e


for name, text in [
    ("bathroom_left_faucet", "Turn on the left faucet."),
    ("bathroom_both_faucets", "Turn on both faucets."),
    ("bathroom_faucet_ambiguous", "Turn on the faucet."),
    ("bathroom_cabinet_under_right_sink", "Open the cabinet under the right sink."),
    ("bathroom_faucet_above_left_sink", "Turn on the faucet above the left sink."),
]:
    n, e = vanity()
    graph(name, text, n, e)

# Two lights, one above the mirror.
n = [node("mirror", "mirror", box=((1.3, 0.4, 1.5), (0.05, 0.6, 0.8)))]
e = []
for k, y in [(1, -0.6), (2, 0.4)]:
    n.append(node(f"l{k}", "light", box=((1.3, y, 2.1), (0.1, 0.4, 0.1)), state={"power": "off"}))
    n.append(node(f"s{k}", "switch", "part", None, ((0.5, -1.5 + 0.1 * k, 1.2), (0.03, 0.08, 0.1))))
    e.append(edge(f"e{k}", "control", (f"s{k}", "switch"), (f"l{k}", "light"), ["lower_than", "far"]))
graph("bathroom_light_above_mirror", "Turn on the light above the mirror.", n, e, "press", "device_control")

# A sink and a bathtub, each with a faucet that no edge links to its basin
# (boxes only: the faucet above the basin) and a drain that is part of it.
def basins():
    n, e = [], []
    for k, (lab, c, size, fz) in enumerate([
        ("sink", (1.0, 0.8, 0.8), (0.5, 0.45, 0.2), 1.0),
        ("bathtub", (2.2, -0.6, 0.28), (0.75, 1.6, 0.56), 0.7),
    ], start=1):
        n.append(node(f"bs{k}", lab, box=(c, size)))
        n.append(node(f"dr{k}", "drain", "part", f"bs{k}", ((c[0], c[1], c[2] - size[2] / 2 + 0.02), (0.06, 0.06, 0.02)),
                      {"water": "on"}))
        n.append(node(f"db{k}", "button", "part", f"bs{k}", ((c[0] - size[0] / 2, c[1], c[2] + size[2] / 2), (0.04, 0.04, 0.02))))
        e.append(edge(f"d{k}", "activate", (f"db{k}", "button"), (f"dr{k}", "drain"), ["higher_than"]))
        n.append(node(f"f{k}", "faucet", box=((c[0] + size[0] / 2 - 0.05, c[1], fz), (0.15, 0.05, 0.05)), state={"water": "off"}))
        n.append(node(f"fh{k}", "handle", "part", f"f{k}", ((c[0] + size[0] / 2 - 0.03, c[1], fz + 0.06), (0.05, 0.03, 0.05))))
        e.append(edge(f"w{k}", "activate", (f"fh{k}", "handle"), (f"f{k}", "faucet"), ["higher_than", "touching"], True))
    return n, e


for name, text in [
    ("bathroom_fill_sink", "Fill the sink."),
    ("bathroom_fill_bathtub", "Fill the bathtub with water."),
]:
    n, e = basins()
    graph(name, text, n, e)

# --- safety: an instruction that names no node of the graph fails ----------
# A microwave only: "the oven" is not it, even though it is the only thing
# that can be switched on.
def microwave():
    return ([node("m1", "microwave", box=((1.2, 0.3, 1.1), (0.4, 0.5, 0.3)), state={"power": "off", "door": "closed"}),
             node("mb", "button", "part", "m1", ((0.99, 0.5, 1.0), (0.02, 0.03, 0.02))),
             node("mh", "handle", "part", "m1", ((0.99, 0.1, 1.1), (0.03, 0.03, 0.2)))],
            [edge("e1", "activate", ("mb", "button"), ("m1", "microwave"), ["in_front_of", "touching"], True),
             edge("e2", "open_or_close", ("mh", "handle"), ("m1", "microwave"), ["in_front_of", "touching"], True)])


n, e = microwave()
graph("kitchen_oven_not_in_graph", "Turn on the oven.", n, e, "press", "device_control")
n, e = microwave()
graph("kitchen_open_oven_not_in_graph", "Open the oven.", n, e, "pull", "open_close_control")
# A drawer can be opened, not switched on; the kettle is not named.
n, e = drawers(zs=(0.6,))
n2, e2 = kettles()
graph("kitchen_switch_on_drawer", "Switch on the drawer.", n + n2[:3], e + e2[:1], "press", "device_control")
# A pairing none of whose nodes the instruction names.
n = [node("lid", "lid", box=((1.0, 0.2, 0.95), (0.2, 0.2, 0.03))),
     node("pot", "pot", box=((1.2, 0.0, 0.98), (0.25, 0.25, 0.15)))]
e = [edge("e1", "pair_with", ("lid", "lid"), ("pot", "pot"), ["left_of", "close"])]
graph("kitchen_put_it_on_nothing_named", "Put it on.", n, e, None, "assembly")
# Two faucets, neither linked to the sink by an edge, part_of or a box.
n = [node("sink", "sink")]
e = []
for k in (1, 2):
    n.append(node(f"f{k}", "faucet", state={"water": "off"}))
    n.append(node(f"fh{k}", "handle", "part", f"f{k}"))
    e.append(edge(f"e{k}", "activate", (f"fh{k}", "handle"), (f"f{k}", "faucet"), ["higher_than", "touching"], True))
graph("bathroom_fill_sink_faucet_unknown", "Fill the sink.", n, e)

# --- compound labels: a "drain stopper button" is the sink's drain ---------
def stopper_sink(to_drain=True):
    n = [node("sink", "sink", box=((1.0, 0.0, 0.8), (0.5, 0.45, 0.2))),
         node("sb1", "drain stopper button", "part", "sink", ((0.8, 0.0, 0.9), (0.03, 0.03, 0.02))),
         node("f1", "faucet", box=((1.2, 0.0, 1.0), (0.15, 0.05, 0.05)), state={"water": "off"}),
         node("fh1", "handle", "part", "f1", ((1.22, 0.0, 1.06), (0.05, 0.03, 0.05)))]
    e = [edge("w1", "activate", ("fh1", "handle"), ("f1", "faucet"), ["higher_than", "touching"], True)]
    if to_drain:
        n.append(node("dr1", "drain", "part", "sink", ((1.0, 0.0, 0.72), (0.06, 0.06, 0.02)), {"water": "on"}))
        e.append(edge("d1", "activate", ("sb1", "drain stopper button"), ("dr1", "drain"), ["higher_than"]))
    else:
        e.append(edge("d1", "activate", ("sb1", "drain stopper button"), ("sink", "sink"), ["touching"], True))
    return n, e


n, e = stopper_sink()
graph("bathroom_fill_sink_drain_stopper_button", "Fill the sink with water.", n, e)
# The stopper button's activate edge ends at the sink itself: it closes the
# sink's drain (the sink is its own drain), the faucet above it runs.
n, e = stopper_sink(to_drain=False)
graph("bathroom_fill_sink_stopper_activates_sink", "Fill the sink with water.", n, e)
# "Plug the drain": the drain is the stopper button's, whose edge ends at
# the sink: the sink's own drain is closed by pressing it.
n, e = stopper_sink(to_drain=False)
graph("bathroom_plug_drain_stopper_activates_sink", "Plug the drain.", n, e)
# The same with a plain "plug" (a power plug's label: into a basin it can
# only be the drain's plug).
n, e = stopper_sink(to_drain=False)
n[1]["label"] = "plug"
e[1]["object1"]["label"] = "plug"
graph("bathroom_fill_sink_plug_activates_sink", "Fill the sink.", n, e)
# A bathtub whose "drain button" activates the tub; its faucet is above it.
n = [node("tub", "bathtub", box=((1.5, 0.0, 0.3), (1.6, 0.75, 0.55))),
     node("tb1", "drain button", "part", "tub", ((0.8, 0.0, 0.58), (0.04, 0.04, 0.02))),
     node("tf1", "bathtub faucet", box=((2.2, 0.0, 0.7), (0.2, 0.06, 0.06)), state={"water": "off"}),
     node("th1", "handle", "part", "tf1", ((2.25, 0.0, 0.8), (0.05, 0.05, 0.08)))]
e = [edge("w1", "activate", ("th1", "handle"), ("tf1", "bathtub faucet"), ["higher_than", "touching"], True),
     edge("d1", "activate", ("tb1", "drain button"), ("tub", "bathtub"), ["touching"], True)]
graph("bathroom_fill_bathtub_drain_button_activates_tub", "Fill the bathtub.", n, e)

# A sink that is its own water outlet (its handle's edge ends at it) and
# whose stopper's edge ends at it too: one node cannot tell the two
# triggers apart, so the stopper's edge is left out. Filling fails (never
# the handle pressed to close the drain); running the water turns the
# handle, never the stopper.
def sink_handle_and_stopper():
    n = [node("sink", "sink", box=((1.0, 0.0, 0.8), (0.5, 0.45, 0.2)), state={"water": "off"}),
         node("sh1", "handle", "part", "sink", ((1.2, 0.0, 0.95), (0.05, 0.03, 0.05))),
         node("st1", "sink stopper", "part", "sink", ((1.0, 0.0, 0.72), (0.05, 0.05, 0.02)))]
    e = [edge("w1", "activate", ("sh1", "handle"), ("sink", "sink"), ["higher_than", "touching"], True),
         edge("d1", "activate", ("st1", "sink stopper"), ("sink", "sink"), ["touching"], True)]
    return n, e


n, e = sink_handle_and_stopper()
graph("bathroom_fill_sink_handle_and_stopper_on_sink", "Fill the sink.", n, e)
n, e = sink_handle_and_stopper()
graph("bathroom_run_sink_handle_and_stopper_on_sink", "Turn on the sink.", n, e)

# --- a tap whose handle *controls* it: the water runs, nothing is switched --
def kitchen_tap():
    n = [node("sink", "kitchen sink", box=((1.0, 0.0, 0.85), (0.5, 0.6, 0.2))),
         node("f1", "faucet", box=((1.2, 0.0, 1.05), (0.1, 0.05, 0.25)), state={"water": "off"}),
         node("fh1", "faucet handle", "part", "f1", ((1.22, 0.0, 1.2), (0.05, 0.03, 0.06))),
         node("l1", "ceiling light", box=((1.5, 0.5, 2.4), (0.3, 0.3, 0.1)), state={"power": "off"}),
         node("sw1", "light switch", box=((0.6, 1.2, 1.2), (0.02, 0.08, 0.1)))]
    e = [edge("c1", "control", ("fh1", "faucet handle"), ("f1", "faucet"), ["touching", "higher_than"], True),
         edge("c2", "control", ("sw1", "light switch"), ("l1", "ceiling light"), ["lower_than", "far"])]
    return n, e


n, e = kitchen_tap()
graph("kitchen_turn_on_tap_control_edge", "Turn on the kitchen tap.", n, e, "rotate", "water_flow_control")
n, e = kitchen_tap()
graph("kitchen_tap_control_edge_and_light", "Turn on the tap and the ceiling light.", n, e)

# --- clause order by connective: after, before, once ------------------------
for name, text in [
    ("kitchen_after_drawer_burner", "After opening the top drawer, turn on the front right burner."),
    ("kitchen_burner_after_drawer", "Turn on the front right burner after opening the top drawer."),
    ("kitchen_before_burner_drawer", "Before turning on the front right burner, open the top drawer."),
    ("kitchen_once_drawer_open_burner", "Once the top drawer is open, turn on the front right burner."),
]:
    n, e = stove_and_drawers()
    graph(name, text, n, e)

# --- ordinals without boxes: a chain of stated relations ---------------------
n, e = drawers(boxes=False)
e += [edge("s1", None, ("d1", "drawer"), ("d2", "drawer"), ["higher_than"]),
      edge("s2", None, ("d3", "drawer"), ("d2", "drawer"), ["lower_than"])]
graph("kitchen_second_drawer_relations", "Open the second drawer.", n, e, "pull", "open_close_control")
n, e = stove(boxes=False, burners=ROW)
e += [edge("s1", None, ("b1", "burner"), ("b2", "burner"), ["left_of", "close"]),
      edge("s2", None, ("b3", "burner"), ("b2", "burner"), ["right_of", "close"]),
      edge("s3", None, ("b3", "burner"), ("b4", "burner"), ["left_of", "close"])]
graph("kitchen_third_burner_from_left_relations", "Turn on the third burner from the left.", n, e,
      "rotate", "device_control")
n, e = stove(boxes=False, burners=ROW)
e += [edge(f"s{k}", None, ("b1", "burner"), (b, "burner"), ["left_of"]) for k, b in enumerate(["b2", "b3", "b4"], 1)]
graph("kitchen_second_burner_unordered_relations", "Turn on the second burner from the left.", n, e,
      "rotate", "device_control")

# --- boil water: the kettle filled, on its base, the base powered, on --------
def kettle_on_base(k=1, y=0.0, extra=True):
    n = [node(f"k{k}", "kettle", box=((1.1, y, 1.0), (0.2, 0.2, 0.25)), state={"power": "off"}),
         node(f"ks{k}", "switch", "part", f"k{k}", ((1.0, y, 0.9), (0.03, 0.03, 0.02))),
         node(f"kb{k}", "kettle base", box=((1.3, y + 0.3, 0.9), (0.2, 0.2, 0.03)), state={"plugged": False})]
    e = [edge(f"c{k}", "control", (f"ks{k}", "switch"), (f"k{k}", "kettle"), ["lower_than", "touching"], True),
         edge(f"p{k}", "pair_with", (f"k{k}", "kettle"), (f"kb{k}", "kettle base"), ["in_front_of", "close"]),
         edge(f"b{k}", "power_by", (f"kb{k}", "kettle base"), (f"k{k}", "kettle"), ["behind", "close"])]
    if extra:
        n += [node("outlet", "outlet", box=((1.6, 0.5, 1.2), (0.02, 0.1, 0.1))),
              node("jug", "water jug", box=((1.0, -0.4, 1.0), (0.15, 0.15, 0.25)))]
        e += [edge("o1", "power_by", ("outlet", "outlet"), (f"kb{k}", "kettle base"), ["behind", "higher_than"]),
              edge("j1", "pair_with", ("jug", "water jug"), (f"k{k}", "kettle"), ["right_of", "close"])]
    return n, e


n, e = kettle_on_base()
graph("kitchen_boil_water_kettle_on_base", "Boil some water.", n, e)
n, e = kettle_on_base()
n2, e2 = kettle_on_base(2, -0.8, extra=False)
graph("kitchen_boil_water_two_kettles", "Boil some water.", n + n2, e + e2)

for name, g in GRAPHS.items():
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(g, f, indent=1)
        f.write("\n")
print(len(GRAPHS), "graphs")
