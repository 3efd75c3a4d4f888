#!/usr/bin/env python3
"""Writes the built-in bench set: items.jsonl (40 MomaGraph-Bench-style
multiple-choice items, each with one small schematic view in images/) and replay outputs of three qualities in
replay/: good (every answer right, well-formed graphs), mixed (about 60 %
right, some choices only as a last "(X)", some missing, some graphs naming a
wrong trigger), poor (about 25 % right, broken and truncated graphs, some
without their edge). Also the worlds of graph-then-plan in
worlds/: one per scene (the air conditioner's excepted: turning it up is a
setting the goal format cannot state), the scene's truth with its states and
its true `goal`. Deterministic: run it again and the files do not change.

    python3 examples/bench/make_builtin.py
"""
import json
import random
import struct
import zlib
from pathlib import Path

HERE = Path(__file__).parent

# (task, trigger, target, functional, spatial of trigger to target, action, function type, goal state)
SCENES = [
    ("Power on the toaster.", "electric outlet", "toaster", "power_by", ["higher_than", "close"], "insert", "power_supply", "powered on"),
    ("Turn on the TV.", "remote control", "tv", "control", ["in_front_of", "far"], "press", "device_control", "on"),
    ("Open the fridge.", "handle", "fridge", "open_or_close", ["touching", "in_front_of"], "pull", "open_close_control", "open"),
    ("Turn on the ceiling light.", "light switch", "ceiling light", "control", ["lower_than", "far"], "press", "device_control", "on"),
    ("Light the front left burner.", "knob", "burner", "adjust", ["in_front_of", "lower_than", "close"], "rotate", "parameter_adjustment", "lit"),
    ("Turn on the kitchen tap.", "faucet handle", "faucet", "control", ["touching", "higher_than"], "rotate", "water_flow_control", "running"),
    ("Open the left cabinet door.", "handle", "cabinet door", "open_or_close", ["touching", "right_of"], "pull", "open_close_control", "open"),
    ("Turn up the air conditioner.", "remote control", "air conditioner", "adjust", ["lower_than", "far"], "press", "parameter_adjustment", "cooler"),
    ("Close the microwave.", "microwave door", "microwave", "open_or_close", ["touching", "in_front_of"], "push", "open_close_control", "closed"),
    ("Charge the phone.", "charger", "phone", "power_by", ["close", "left_of"], "insert", "power_supply", "charging"),
]
# The true initial state of each scene's target and the true goal (None:
# the scene has no world). The goals are what the task means in this
# system's domain: "power on the toaster" with an insert action is its plug;
# "turn on the kitchen tap" runs its water (the handle's control edge into a
# water outlet is read as activate: there is no power to switch).
TRUTH = [
    ({"power": "off", "plugged": False}, {"plugged": True}),
    ({"power": "off"}, {"power": "on"}),
    ({"door": "closed"}, {"door": "open"}),
    ({"power": "off"}, {"power": "on"}),
    ({"power": "off"}, {"power": "on"}),
    ({"water": "off"}, {"water": "on"}),
    ({"door": "closed"}, {"door": "open"}),
    None,
    ({"door": "open"}, {"door": "closed"}),
    ({"plugged": False}, {"plugged": True}),
]
DISTRACTORS = ["sofa", "dining table", "window", "rug", "book shelf", "plant", "mirror", "trash can"]
ACTIONS = ["press", "rotate", "pull", "push", "open", "close", "insert"]
SPATIAL_WORDS = {
    "higher_than": "above", "lower_than": "below", "left_of": "to the left of",
    "right_of": "to the right of", "in_front_of": "in front of", "touching": "attached to",
    "close": "next to", "far": "far from",
}
CAPABILITIES = ["functional relation", "action type", "spatial relation", "state"]
LETTERS = "ABCD"


def png(width, height, pixel):
    """A truecolour PNG of `pixel(x, y) -> (r, g, b)`, written with zlib only."""
    rows = b"".join(
        b"\x00" + b"".join(bytes(pixel(x, y)) for x in range(width)) for y in range(height)
    )

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b""))


def view(k):
    """A small schematic view of scene k: the trigger (a small box) and the
    target (a large one) on a floor, placed by the scene's first spatial
    relation. Not a photograph: it gives the image path real PNGs."""
    _, _, _, _, spatial, *_ = SCENES[k]
    w, h = 64, 48
    target = (30, 14, 56, 40)
    trigger = {"higher_than": (8, 4, 18, 12), "lower_than": (8, 36, 18, 44),
               "left_of": (4, 22, 14, 32), "right_of": (4, 22, 14, 32),
               "in_front_of": (8, 30, 20, 42), "touching": (24, 20, 31, 30),
               "close": (18, 24, 28, 34), "far": (2, 2, 10, 10)}[spatial[0]]
    hue = [(200, 60, 60), (60, 160, 60), (60, 90, 200), (200, 160, 40), (150, 60, 170)][k % 5]

    def inside(box, x, y):
        return box[0] <= x < box[2] and box[1] <= y < box[3]

    def pixel(x, y):
        if inside(trigger, x, y):
            return (30, 30, 30)
        if inside(target, x, y):
            return hue
        return (225, 225, 215) if y < 36 else (160, 130, 100)

    return png(w, h, pixel)


def node_id(label):
    return "_".join("".join(c if c.isalnum() else " " for c in label.lower()).split())


def world_name(k):
    task = SCENES[k][0]
    return f"worlds/scene{k}_{node_id(task)}.json"


def world(k):
    task, trig, tgt, func, spatial, action, ftype, _ = SCENES[k]
    state, goal = TRUTH[k]
    ref = lambda label: {"id": node_id(label), "label": label}
    return {
        "task_instruction": task,
        "action_type": action,
        "function_type": ftype,
        "nodes": [ref(trig), dict(ref(tgt), state=state)],
        "edges": [{"relation_id": "e1", "functional_relationship": func,
                   "object1": ref(trig), "object2": ref(tgt),
                   "spatial_relations": spatial, "is_touching": "touching" in spatial}],
        "goal": [{"node": node_id(tgt), "state": goal}],
    }


def items(rng):
    out = []
    for i in range(40):
        task, trig, tgt, func, spatial, action, ftype, state = SCENES[i % len(SCENES)]
        cap = CAPABILITIES[i // 10]
        tier = f"T{(i % 4) + 1}"
        if cap == "functional relation":
            q = f"Which object must the robot interact with to carry out the task?"
            right = f"the {trig}"
            wrong = [f"the {d}" for d in rng.sample(DISTRACTORS, 3)]
        elif cap == "action type":
            q = f"Which primitive action should the robot perform on the {trig}?"
            right = action
            wrong = rng.sample([a for a in ACTIONS if a != action], 3)
        elif cap == "spatial relation":
            word = SPATIAL_WORDS[spatial[0]]
            q = f"Where is the {trig} relative to the {tgt}?"
            right = f"{word} the {tgt}"
            others = [w for k, w in SPATIAL_WORDS.items() if k not in spatial]
            wrong = [f"{w} the {tgt}" for w in rng.sample(others, 3)]
        else:
            q = f"What state should the {tgt} be in when the task is done?"
            right = state
            wrong = rng.sample([s for *_, s in SCENES if s != state], 3)
        options = wrong[:]
        pos = rng.randrange(4)
        options.insert(pos, right)
        item = {
            "idx": i,
            "images": [f"images/scene{i % len(SCENES)}.png"],
            "task_instruction": task,
            "question": q,
            "options": options if i % 5 else " ".join(f"({LETTERS[k]}) {o}" for k, o in enumerate(options)),
            "correct_answer": f"({LETTERS[pos]})" if i % 2 else LETTERS[pos],
            "tier": tier,
            "capability": cap,
        }
        if TRUTH[i % len(SCENES)] is not None:
            item["world"] = world_name(i % len(SCENES))
        out.append((item, SCENES[i % len(SCENES)]))
    return out


def graph(scene, quality, rng, prng):
    task, trig, tgt, func, spatial, action, ftype, _ = scene
    # Errors that matter to execution (drawn from their own generator, so
    # the other outputs stay as they were): mixed names a wrong trigger now
    # and then, poor sometimes leaves the edge out.
    wrong_trigger = quality == "mixed" and prng.random() < 0.2
    no_edge = quality == "poor" and prng.random() < 0.3
    if wrong_trigger:
        trig = prng.choice(DISTRACTORS)
    g = {
        "task_instruction": task,
        "nodes": [trig, tgt],
        "edges": [{"functional_relationship": func, "object1": trig, "object2": tgt,
                   "spatial_relations": spatial, "is_touching": "touching" in spatial}],
        "action_type": action,
        "function_type": ftype,
    }
    if no_edge:
        g["edges"] = []
    text = json.dumps(g)
    if quality == "poor" and rng.random() < 0.5:
        return f"The {trig} is probably relevant.\nAnswer: {text[: len(text) // 2]}"
    if quality == "mixed" and rng.random() < 0.3:
        single = text.replace('"', "'")
        return f"Looking at the scene.\nAnswer: ```json\n{single}\n```"
    return f"The {trig} {func.replace('_', ' ')} the {tgt}.\nAnswer: {text}"


def answer(item, quality, rng):
    correct = item["correct_answer"].strip("()")
    p_right = {"good": 1.0, "mixed": 0.6, "poor": 0.25}[quality]
    letter = correct if rng.random() < p_right else rng.choice([l for l in LETTERS if l != correct])
    style = rng.random()
    if quality == "good" or style < 0.6:
        return f"Considering the task and the options, option ({letter}) fits.\nFinal Choice: ({letter})"
    if style < 0.85:
        return f"I think the answer is ({letter})"
    return "I cannot tell from the views."


def main():
    rng = random.Random(15)
    (HERE / "worlds").mkdir(exist_ok=True)
    (HERE / "images").mkdir(exist_ok=True)
    for k in range(len(SCENES)):
        (HERE / "images" / f"scene{k}.png").write_bytes(view(k))
    for k in range(len(SCENES)):
        if TRUTH[k] is not None:
            with open(HERE / world_name(k), "w") as f:
                f.write(json.dumps(world(k), indent=1) + "\n")
    its = items(rng)
    with open(HERE / "items.jsonl", "w") as f:
        for item, _ in its:
            f.write(json.dumps(item) + "\n")
    for quality in ["good", "mixed", "poor"]:
        qrng = random.Random(f"{quality}-15")
        prng = random.Random(f"{quality}-plan-15")
        with open(HERE / "replay" / f"{quality}.jsonl", "w") as f:
            for item, scene in its:
                f.write(json.dumps({"id": f"{item['idx']}:graph", "output": graph(scene, quality, qrng, prng)}) + "\n")
                f.write(json.dumps({"id": item["idx"], "output": answer(item, quality, qrng)}) + "\n")


if __name__ == "__main__":
    main()
