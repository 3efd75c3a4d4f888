#!/usr/bin/env python3
"""Reference server of the momagraph remote skill protocol, version 1.

Standard library only, one file. The protocol is specified in
skills/PROTOCOL.md: newline-delimited JSON over TCP, a hello with a token,
capabilities, requests with unique increasing ids whose outcomes the server
remembers until the client acknowledges them, progress, results, cancel,
heartbeats, errors, and a query for the outcome of a request after a lost
connection.

A robot team fills in the table SKILLS: one handler per Q5 primitive that
the robot offers (for example a ROS 2 action client: send the goal, poll
`ctx.cancelled` and call `ctx.progress(...)` while it runs, return when it
ends). A handler gets the checked parameters and the plan step, and returns
a dict:

    {"status": "success"}                       # or "failure" with "reason"
    {"status": "failure", "reason": "knob1 not found",
     "observation": {"states": {...}, "missing": [...], "nodes": [...],
                     "edges": [...], "source": "..."},
     "duration_s": 2.0}

Only the skills in SKILLS are offered in `capabilities`; a request for
another is refused with `unknown-skill` and nothing runs. Run it with your
own handlers from a wrapper script:

    import skill_server
    skill_server.SKILLS["press"] = my_press      # def my_press(params, step, ctx)
    skill_server.main()

A handler should watch `ctx.cancelled`: it is set when the client cancels
the request and when the request's `timeout_s` (or `--handler-timeout`)
passes. A handler that has not returned by then gets `--cancel-grace`
seconds to stop; one that returns a non-success status is reported as
`timeout`. One that has still not returned is reported as `timeout`
("the robot may still be moving"), logged with `"executed": null`
(unknown), and the robot stays busy (requests get `in-progress`) until it
returns. Python cannot stop a thread: only the handler itself can stop.

Without handlers of your own, `--world WORLD.json` forwards every call to
WorldSim, a small state machine over a momagraph world file (the truth:
functional edges, states, missing objects, stuck doors, power chains and
devices believed plugged in that are not, durations per skill, what a
robot standing somewhere would see). It follows the Rust simulator
(skills/src/sim.rs) rule by rule, failure injection included: `--seed N
--fail-rate P` makes a skill fail without effect with probability P
("navigation to X was blocked", "the press skill failed"), drawn from a
port of the Rust simulator's ChaCha8 generator, so the same seed gives the
same failures as `momagraph run --world W --seed N --fail-rate P` and the
same report; momagraph's tests check that every example world does.
`--time-scale X` makes each skill wait X wall seconds per second of its
default duration before its effect (simulated motion): cancel and
time-outs act only during that wait; at the default 0 a skill takes effect
at once and cannot be interrupted. WorldSim is for testing the protocol and
the executor, not a robot.

    python3 examples/robot/skill_server.py --world examples/worlds/kitchen_t1_open_microwave.json \\
        --token-file robot.token --bind 127.0.0.1:7878 --seed 3 --fail-rate 0.1

The first line on standard output is `listening on HOST:PORT`; log lines go
to standard error (never a token). `--log FILE` appends one JSON line per
finished request (session, id, skill, text, status, executed: true, false,
or null when a handler ignored its time-out).
"""

import argparse
import collections
import copy
import hmac
import json
import math
import os
import select
import socket
import sys
import threading
import time

PROTOCOL_VERSION = 1
MAX_MESSAGE_BYTES = 1 << 20
MAX_REMEMBERED = 1024
MAX_ID = 1 << 53
SERVER_NAME = "momagraph-python-reference-server/1"

# ---------------------------------------------------------------------------
# The skills: schemas (as in skills/src/remote/wire.rs) and handlers.

STR, NUM, POSE, DIR = "string", "number", "pose", "direction"

SCHEMAS = {
    "navigate": ("move the base to a place", [("place", STR, True), ("pose", POSE, False)]),
    "reach": ("move the hand to a pose", [("pose", POSE, True)]),
    "grasp": ("grasp a part or portable object", [("part", STR, True)]),
    "release": ("open the hand", []),
    "press": ("press a button, switch or remote key", [("part", STR, True)]),
    "rotate": ("rotate a knob or handle",
               [("part", STR, True), ("angle_deg", NUM, True), ("direction", DIR, True)]),
    "pull": ("pull a handle", [("part", STR, True)]),
    "push": ("push a handle or door", [("part", STR, True)]),
    "insert": ("insert the held plug into a socket", [("plug", STR, True), ("into", STR, True)]),
    "place": ("put the held object down, or onto another", [("object", STR, True), ("on", STR, False)]),
}

# Skill name -> handler(params, step, ctx) -> result dict. Fill this in for a
# robot; with --world and no handlers of your own every skill goes to WorldSim.
SKILLS = {}


def json_schema(params):
    props, required = {}, []
    for name, kind, req in params:
        props[name] = {
            STR: {"type": "string"},
            NUM: {"type": "number"},
            POSE: {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
            DIR: {"enum": ["clockwise", "counterclockwise"]},
        }[kind]
        if req:
            required.append(name)
    return {"type": "object", "properties": props, "required": required}


def check_params(skill, params):
    """The error message for parameters that do not fit the schema, or None."""
    _, spec = SCHEMAS[skill]
    known = {p for p, _, _ in spec}
    for k in params:
        if k not in known:
            return "request.params.%s: %s takes no such parameter" % (k, skill)
    for name, kind, req in spec:
        v = params.get(name)
        if v is None:
            if req:
                return "request.params.%s: expected a value (required)" % name
            continue
        ok = {
            STR: lambda v: isinstance(v, str),
            NUM: lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
            POSE: lambda v: isinstance(v, list) and len(v) == 3 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v),
            DIR: lambda v: v in ("clockwise", "counterclockwise"),
        }[kind](v)
        if not ok:
            return "request.params.%s: expected %s" % (name, kind)
    return None


class Context:
    """What a handler can use while it runs.

    `cancelled` is set when the client sends cancel and when the request's
    time-out passes (then `timed_out` is True too): the handler should stop
    the robot and return {"status": "cancelled", "executed": False} if the
    skill had no effect (or its usual result if it had)."""

    def __init__(self, send_progress):
        self.cancelled = threading.Event()
        self.timed_out = False
        self._send = send_progress

    def progress(self, fraction=None, message=""):
        """Tells the client the skill is alive (fraction 0..1 or None)."""
        self._send(fraction, message)


# ---------------------------------------------------------------------------
# WorldSim: the Rust simulator's rules over a world file.

MASK32 = 0xFFFFFFFF
MASK64 = 0xFFFFFFFFFFFFFFFF


class ChaCha8:
    """The Rust simulator's generator: rand_chacha's ChaCha8Rng seeded with
    rand_core's seed_from_u64 (PCG32 expands the u64 into the 256-bit key;
    block counter and stream start at 0), read as next_u64 (two 32-bit
    words, low first). The same seed gives the same draws as skills/src/sim.rs."""

    CONSTANTS = (0x61707865, 0x3320646E, 0x79622D32, 0x6B206574)

    def __init__(self, seed):
        state = seed & MASK64
        key = []
        for _ in range(8):
            state = (state * 6364136223846793005 + 11634580027462260723) & MASK64
            x = (((state >> 18) ^ state) >> 27) & MASK32
            rot = state >> 59
            key.append(((x >> rot) | (x << (32 - rot))) & MASK32)
        self.key = key
        self.counter = 0
        self.words = []

    @staticmethod
    def block(state, double_rounds):
        """The ChaCha block function on 16 words."""
        x = list(state)

        def qr(a, b, c, d):
            x[a] = (x[a] + x[b]) & MASK32
            x[d] ^= x[a]
            x[d] = ((x[d] << 16) | (x[d] >> 16)) & MASK32
            x[c] = (x[c] + x[d]) & MASK32
            x[b] ^= x[c]
            x[b] = ((x[b] << 12) | (x[b] >> 20)) & MASK32
            x[a] = (x[a] + x[b]) & MASK32
            x[d] ^= x[a]
            x[d] = ((x[d] << 8) | (x[d] >> 24)) & MASK32
            x[c] = (x[c] + x[d]) & MASK32
            x[b] ^= x[c]
            x[b] = ((x[b] << 7) | (x[b] >> 25)) & MASK32

        for _ in range(double_rounds):
            qr(0, 4, 8, 12)
            qr(1, 5, 9, 13)
            qr(2, 6, 10, 14)
            qr(3, 7, 11, 15)
            qr(0, 5, 10, 15)
            qr(1, 6, 11, 12)
            qr(2, 7, 8, 13)
            qr(3, 4, 9, 14)
        return [(a + b) & MASK32 for a, b in zip(x, state)]

    def next_u64(self):
        if not self.words:
            c = self.counter
            state = list(self.CONSTANTS) + self.key + [c & MASK32, c >> 32, 0, 0]
            self.words = self.block(state, 4)
            self.counter = (c + 1) & MASK64
        lo, hi = self.words[0], self.words[1]
        del self.words[:2]
        return (hi << 32) | lo

    def chance(self):
        """A uniform draw in [0, 1) from the top 53 bits, as sim.rs draws it."""
        return (self.next_u64() >> 11) / float(1 << 53)


FUNCTIONAL = {
    "openorclose": "open_or_close", "adjust": "adjust", "control": "control",
    "activate": "activate", "powerby": "power_by", "providepower": "power_by",
    "pairwith": "pair_with",
}
STATE_KEYS = ("power", "door", "water", "setting", "plugged")
DEFAULT_DURATIONS = {"navigate": 3.0, "grasp": 3.0, "press": 1.5, "rotate": 2.0,
                     "pull": 3.0, "push": 2.5, "insert": 4.0}


def default_duration(skill):
    """Seconds a skill takes by default (sim.rs default_duration)."""
    return DEFAULT_DURATIONS.get(skill, 2.5)


def functional(edge):
    s = "".join(c for c in str(edge.get("functional_relationship", "")).lower() if c.isalpha())
    return FUNCTIONAL.get(s)


def intended(action, level):
    """The state an action schema is meant to give its target (effects.rs)."""
    if action in ("switch-on", "remote-on", "press-start", "light-burner"):
        return {"power": "on"}
    if action in ("switch-off", "remote-off", "press-stop", "extinguish-burner"):
        return {"power": "off"}
    if action in ("pull-open", "push-open"):
        return {"door": "open"}
    if action in ("pull-close", "push-close"):
        return {"door": "closed"}
    if action in ("turn-on-water", "open-drain"):
        return {"water": "on"}
    if action in ("turn-off-water", "close-drain"):
        return {"water": "off"}
    if action == "plug-in":
        return {"plugged": True}
    if action in ("rotate-knob", "remote-adjust"):
        return {"setting": level} if level is not None else None
    return None


class WorldError(Exception):
    """A world file WorldSim cannot use; the message names the JSON path."""


def is_seconds(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0


def node_sim(v, path):
    """A node's `sim` key, checked as sim.rs checks it."""
    if not isinstance(v, dict):
        raise WorldError("%s: expected an object" % path)
    out = {"stuck": 0, "durations": {}}
    for k, x in v.items():
        here = "%s.%s" % (path, k)
        if k == "stuck":
            if not (is_int(x) and 0 <= x <= MASK32):
                raise WorldError("%s: expected a count of failed pulls" % here)
            out["stuck"] = x
        elif k == "durations":
            if not isinstance(x, dict):
                raise WorldError("%s: expected skill -> seconds" % here)
            for skill, secs in x.items():
                if not is_seconds(secs):
                    raise WorldError("%s.%s: expected seconds >= 0" % (here, skill))
                out["durations"][skill] = float(secs)
        elif k != "note":
            raise WorldError("%s: unknown simulator key (expected 'stuck', 'durations' or 'note')" % here)
    return out


class WorldSim:
    """The truth of a world file and a robot in it (see skills/README.md).

    Failure injection follows sim.rs: when fail_rate > 0 every call draws
    one number from ChaCha8(seed); below fail_rate the skill fails without
    effect (navigation "was blocked", any other skill "failed"), after the
    check for missing objects, which fail first."""

    VIEW_RADIUS_M = 1.5

    def __init__(self, path, seed=0, fail_rate=0.0):
        try:
            with open(path, encoding="utf-8") as f:
                g = json.load(f)
        except (OSError, ValueError) as e:
            raise WorldError("%s: cannot be read as a world file: %s" % (path, e))
        if not isinstance(g, dict) or not isinstance(g.get("nodes"), list):
            raise WorldError("%s: nodes: expected a list of nodes" % path)
        edges = g.get("edges", [])
        if not isinstance(edges, list):
            raise WorldError("%s: edges: expected a list of edges" % path)
        self.nodes = collections.OrderedDict()
        self.sim = {}
        for i, n in enumerate(g["nodes"]):
            if not isinstance(n, dict) or not isinstance(n.get("id"), str):
                raise WorldError("%s: nodes[%d].id: expected a string" % (path, i))
            if not isinstance(n.get("state", {}), dict):
                raise WorldError("%s: nodes[%d].state: expected an object" % (path, i))
            n = dict(n)
            if "sim" in n:
                try:
                    self.sim[n["id"]] = node_sim(n.pop("sim"), "nodes[%d].sim" % i)
                except WorldError as e:
                    raise WorldError("%s: %s" % (path, e))
            self.nodes[n["id"]] = n
        for i, e in enumerate(edges):
            ok = isinstance(e, dict) and all(
                isinstance(e.get(k), dict) and isinstance(e[k].get("id"), str) for k in ("object1", "object2"))
            if not ok:
                raise WorldError("%s: edges[%d]: expected object1 and object2 with ids" % (path, i))
            if e.get("hypothesis") is True:
                raise WorldError("%s: edges[%d].hypothesis: a world holds the truth: "
                                 "its edges cannot be hypotheses" % (path, i))
        top = g.get("sim", {})
        if not isinstance(top, dict):
            raise WorldError("%s: sim: expected an object" % path)
        for k in top:
            if k not in ("belief", "max_actions", "note"):
                raise WorldError("%s: sim.%s: expected 'belief' (a path), 'max_actions' (a count) "
                                 "or 'note'" % (path, k))
        self.edges = list(edges)
        self.robot = [0.0, 0.0, 0.0]
        self.holding = None
        self.fail_rate = fail_rate
        self.rng = ChaCha8(seed)

    def duration(self, skill, part, pose):
        over = self.sim.get(part, {}).get("durations", {}).get(skill) if part else None
        base = over if over is not None else default_duration(skill)
        if skill == "navigate" and pose is not None:
            dx, dy = pose[0] - self.robot[0], pose[1] - self.robot[1]
            return base + math.sqrt(dx * dx + dy * dy) / 0.5
        return base

    def powered(self, node_id, depth=0):
        sources = [e for e in self.edges
                   if functional(e) == "power_by" and e["object2"]["id"] == node_id]
        if not sources or depth > 8:
            return True
        n = self.nodes.get(node_id)
        plugged = n is None or n.get("state", {}).get("plugged") is not False
        return plugged and any(
            e["object1"]["id"] in self.nodes
            and self.nodes[e["object1"]["id"]].get("state", {}).get("power") != "off"
            and self.powered(e["object1"]["id"], depth + 1)
            for e in sources)

    def true_edges(self, part):
        sources = [part] + [n["id"] for n in self.nodes.values() if n.get("part_of") == part]
        return [e for e in self.edges
                if e["object1"]["id"] in sources and functional(e) not in (None, "power_by")]

    def apply(self, target, st):
        if st.get("power") == "on" and not self.powered(target):
            return False
        n = self.nodes.get(target)
        if n is None:
            return False
        state = n.setdefault("state", {})
        before = dict(state)
        state.update(st)
        return state != before

    def observe(self, focus, missing, caused, source):
        ids = collections.OrderedDict((i, None) for i in focus if i in self.nodes)
        for n in self.nodes.values():
            b = n.get("bbox")
            if b:
                dx, dy = b["center"][0] - self.robot[0], b["center"][1] - self.robot[1]
                if math.sqrt(dx * dx + dy * dy) <= self.VIEW_RADIUS_M:
                    ids[n["id"]] = None
        order = list(ids)
        i = 0
        while i < len(order):
            whole = self.nodes[order[i]].get("part_of")
            if whole is not None and whole in self.nodes and whole not in ids:
                ids[whole] = None
                order.append(whole)
            i += 1
        seen = [self.nodes[i] for i in order]
        states = {}
        for n in seen:
            st = {k: v for k, v in n.get("state", {}).items() if k in STATE_KEYS}
            if n.get("state"):
                states[n["id"]] = st
        return {"states": states, "missing": missing, "nodes": [dict(n) for n in seen],
                "edges": caused, "source": source}

    def execute(self, skill, params, step):
        """One skill call, as skills/src/sim.rs executes it."""
        part, target = step.get("part"), step.get("target")
        text = step.get("text", "")
        source = "observed after %s" % text
        dur = self.duration(skill, part, params.get("pose"))

        def result(status, obs, reason=None):
            # A copy: the world goes on changing after the result is remembered.
            r = {"status": status, "observation": copy.deepcopy(obs), "duration_s": dur}
            if reason is not None:
                r["reason"] = reason
            return r

        injected = self.fail_rate > 0 and self.rng.chance() < self.fail_rate
        if skill == "navigate":
            if injected:
                return result("failure", self.observe([], [], [], source),
                              "navigation to %s was blocked" % params.get("place", ""))
            if params.get("pose") is not None:
                self.robot = list(params["pose"])
            return result("success", self.observe([], [], [], source))
        touched = [part] if part else []
        if target and target not in touched:
            touched.append(target)
        missing = [i for i in touched if i not in self.nodes]
        if missing:
            return result("failure", self.observe(touched, missing, [], source),
                          "%s not found" % missing[0])
        if injected:
            return result("failure", self.observe(touched, [], [], source),
                          "the %s skill failed" % skill)
        focus, caused = list(touched), []
        if skill == "grasp":
            self.holding = params.get("part")
        elif skill in ("place", "release"):
            self.holding = None
        elif skill == "insert":
            self.apply(params["plug"], {"plugged": True})
        elif skill in ("press", "rotate", "pull", "push"):
            st = intended(step.get("action", ""), step.get("level"))
            if st is not None:
                edges = self.true_edges(params["part"])
                focus += [e["object2"]["id"] for e in edges]
                for e in edges:
                    x = e["object2"]["id"]
                    if "door" in st and self.sim.get(x, {}).get("stuck", 0) > 0:
                        self.sim[x]["stuck"] -= 1
                        return result("failure", self.observe(focus, [], [], source),
                                      "%s is stuck" % x)
                    if self.apply(x, st):
                        caused.append(e)
        return result("success", self.observe(focus, [], caused, source))


def world_handlers(world, time_scale=0.0):
    """A handler table that forwards every Q5 skill to a WorldSim.

    With time_scale > 0 each skill first waits time_scale wall seconds per
    second of its default duration (simulated motion, as `momagraph
    skill-server --time-scale`), sending progress; a cancel or the
    request's time-out during that wait stops it before it takes effect.
    After the wait the effect is applied at once and cannot be stopped."""
    lock = threading.Lock()

    def handler(skill):
        def run(params, step, ctx):
            pace = default_duration(skill) * time_scale
            start = time.monotonic()
            next_progress = 0.0
            while True:
                t = time.monotonic() - start
                if ctx.cancelled.is_set():
                    return {"status": "cancelled", "executed": False, "duration_s": t,
                            "reason": "cancelled by the client before the skill took effect"}
                if t >= pace:
                    break
                if t >= next_progress:
                    ctx.progress(min(1.0, t / pace), "%s running" % skill)
                    next_progress = t + 0.5
                ctx.cancelled.wait(min(0.02, pace - t))
            with lock:
                return world.execute(skill, params, step)
        return run
    return {name: handler(name) for name in SCHEMAS}


# ---------------------------------------------------------------------------
# The protocol.

def line(obj):
    return (json.dumps(obj, separators=(",", ":")) + "\n").encode("utf-8")


def error(code, message, rid=None):
    e = {"type": "error", "code": code, "message": message}
    if rid is not None:
        e["id"] = rid
    return e


def is_int(v):
    return isinstance(v, int) and not isinstance(v, bool)


class Peer:
    """One connection: a socket with a send lock and a bounded line reader."""

    def __init__(self, sock, addr):
        self.sock, self.addr = sock, "%s:%s" % addr[:2]
        self.send_lock = threading.Lock()
        self.buf = bytearray()
        self.discarding = False
        self.client = None

    def send(self, obj):
        try:
            with self.send_lock:
                self.sock.sendall(line(obj))
            return True
        except OSError:
            return False

    def lines(self, chunk):
        """Splits received bytes into ('line', text) / ('too-large',) / ('not-utf8',)."""
        out = []
        while chunk:
            nl = chunk.find(b"\n")
            part, chunk = (chunk, b"") if nl < 0 else (chunk[:nl], chunk[nl + 1:])
            if not self.discarding:
                if len(self.buf) + len(part) > MAX_MESSAGE_BYTES + 1:
                    self.buf = bytearray()
                    self.discarding = True
                    out.append(("too-large",))
                else:
                    self.buf += part
            if nl >= 0:
                if self.discarding:
                    self.discarding = False
                    continue
                raw = bytes(self.buf).rstrip(b"\r")
                self.buf = bytearray()
                if len(raw) > MAX_MESSAGE_BYTES:
                    out.append(("too-large",))
                elif raw.strip():
                    try:
                        out.append(("line", raw.decode("utf-8")))
                    except UnicodeDecodeError:
                        out.append(("not-utf8",))
        return out


class Server:
    def __init__(self, handlers, token, idle_timeout, log_file, handler_timeout=120.0, cancel_grace=5.0):
        self.handlers = handlers
        self.handler_timeout = handler_timeout
        self.cancel_grace = cancel_grace
        self.token = token
        self.idle_timeout = idle_timeout
        self.log_file = log_file
        self.lock = threading.Lock()
        self.session = None          # {"id", "last_id", "outcomes": OrderedDict}
        self.controller = None       # Peer
        self.running = None          # (id, Context)
        self.sessions_made = 0

    def log(self, text):
        print("skill-server: " + text, file=sys.stderr, flush=True)

    def record(self, entry):
        if self.log_file:
            with open(self.log_file, "a", encoding="utf-8") as f:
                f.write(json.dumps(entry) + "\n")

    def serve(self, listener):
        while True:
            sock, addr = listener.accept()
            threading.Thread(target=self.connection, args=(sock, addr), daemon=True).start()

    def connection(self, sock, addr):
        sock.settimeout(5.0)
        peer = Peer(sock, addr)
        last_rx = time.monotonic()
        why = "closed the connection"
        try:
            while True:
                ready, _, _ = select.select([sock], [], [], 0.1)
                if not ready:
                    if time.monotonic() - last_rx > self.idle_timeout:
                        why = "silent for %.1f s (idle time-out)" % (time.monotonic() - last_rx)
                        break
                    continue
                chunk = sock.recv(65536)
                if not chunk:
                    break
                last_rx = time.monotonic()
                close = False
                for item in peer.lines(chunk):
                    if item[0] == "too-large":
                        peer.send(error("too-large", "a message is at most %d bytes; the line was discarded"
                                        % MAX_MESSAGE_BYTES))
                    elif item[0] == "not-utf8":
                        peer.send(error("not-utf8", "a message must be UTF-8"))
                    elif self.message(peer, item[1]) == "close":
                        close, why = True, "closed by the server"
                        break
                if close:
                    break
        except OSError as e:
            why = "connection failed: %s" % e
        with self.lock:
            if self.controller is peer:
                self.controller = None
        if peer.client is not None:
            self.log("client %s from %s left: %s" % (json.dumps(peer.client), peer.addr, why))
        else:
            self.log("connection from %s ended without a session: %s" % (peer.addr, why))
        try:
            sock.close()
        except OSError:
            pass

    def message(self, peer, text):
        try:
            m = json.loads(text)
        except ValueError as e:
            peer.send(error("malformed", "not JSON: %s" % e))
            return None
        if not isinstance(m, dict):
            peer.send(error("malformed", "a message must be a JSON object"))
            return None
        t = m.get("type")
        if not isinstance(t, str):
            peer.send(error("malformed", "message.type: expected a string"))
            return None
        if t in ("welcome", "capabilities", "progress", "result", "running", "unknown", "forgotten"):
            peer.send(error("unexpected", "a client does not send %s messages" % json.dumps(t)))
            return None
        if t not in ("hello", "request", "cancel", "query", "heartbeat", "bye", "error"):
            peer.send(error("unknown-type", "unknown message type %s" % json.dumps(t)))
            return None
        if t == "error":
            self.log("client from %s reported %s: %s" % (peer.addr, m.get("code"), str(m.get("message"))[:200]))
            return None
        if t == "hello":
            if peer.client is not None:
                peer.send(error("already-greeted", "this connection said hello already"))
                return None
            return self.hello(peer, m)
        if peer.client is None:
            peer.send(error("hello-first", "the first message must be hello"))
            return None
        if t == "heartbeat":
            seq = m.get("seq", 0)
            peer.send({"type": "heartbeat", "seq": seq if is_int(seq) else 0})
            return None
        if t == "bye":
            with self.lock:
                if self.controller is peer:
                    self.controller = None
                    self.log("session %s ended by the client" % (self.session or {}).get("id"))
                    self.session = None
            return "close"
        rid = m.get("id")
        if not (is_int(rid) and 1 <= rid <= MAX_ID):
            peer.send(error("malformed", "%s.id: expected an integer from 1 to 2^53" % t))
            return None
        if t == "request":
            self.request(peer, m, rid)
        elif t == "cancel":
            with self.lock:
                running = self.running
            if running and running[0] == rid:
                running[1].cancelled.set()
            else:
                peer.send(error("unknown-id", "request %d is not running" % rid, rid))
        elif t == "query":
            with self.lock:
                s = self.session
                o = s["outcomes"].get(rid) if s else None
                last = s["last_id"] if s else None
            if o == "running":
                peer.send({"type": "running", "id": rid})
            elif o is not None:
                peer.send(dict(o, replay=True))
            elif last is not None and rid <= last:
                peer.send({"type": "forgotten", "id": rid})
            else:
                peer.send({"type": "unknown", "id": rid})
        return None

    def hello(self, peer, m):
        client = str(m.get("client") or "unnamed")[:80]
        version = m.get("version")
        if not is_int(version):
            peer.send(error("malformed", "hello.version: expected an integer"))
            return None
        if version != PROTOCOL_VERSION:
            self.log("refused client %s from %s: protocol version %s" % (json.dumps(client), peer.addr, version))
            peer.send(error("unsupported-version", "this server speaks protocol version %d, not %d"
                            % (PROTOCOL_VERSION, version)))
            return "close"
        if self.token is not None:
            given = m.get("token")
            why = "no token" if not isinstance(given, str) else None
            if why is None and not hmac_equal(given, self.token):
                why = "wrong token"
            if why:
                self.log("refused client %s from %s: %s" % (json.dumps(client), peer.addr, why))
                peer.send(error("unauthorized", "a valid token is required"))
                return "close"
        resume = m.get("resume")
        with self.lock:
            resumable = isinstance(resume, str) and self.session is not None and self.session["id"] == resume
            if resumable:
                old = self.controller
                if old is not None and old is not peer:
                    try:
                        old.sock.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
                    self.log("client %s from %s took over its session from %s" % (json.dumps(client), peer.addr, old.addr))
            else:
                if self.controller is not None:
                    c = self.controller
                    self.log("refused client %s from %s: another client controls the robot" % (json.dumps(client), peer.addr))
                    peer.send(error("busy", "another client (%s from %s) controls this robot; one controlling "
                                    "client at a time" % (json.dumps(c.client), c.addr)))
                    return "close"
                if self.running is not None:
                    self.log("refused client %s from %s: a skill of the previous session still runs" % (json.dumps(client), peer.addr))
                    peer.send(error("busy", "a skill of the previous session is still running; try again when it ends"))
                    return "close"
                self.sessions_made += 1
                sid = "py-%s-%d" % (os.urandom(8).hex(), self.sessions_made)
                self.session = {"id": sid, "last_id": None, "outcomes": collections.OrderedDict()}
            self.controller = peer
            session = self.session
            self.log("client %s from %s %s session %s" % (json.dumps(client), peer.addr,
                                                          "resumed" if resumable else "opened", session["id"]))
        peer.client = client
        peer.send({"type": "welcome", "version": PROTOCOL_VERSION, "server": SERVER_NAME,
                   "session": session["id"], "resumed": resumable, "last_id": session["last_id"],
                   "idle_timeout_s": self.idle_timeout, "max_message_bytes": MAX_MESSAGE_BYTES})
        peer.send({"type": "capabilities", "skills": [
            {"name": name, "doc": SCHEMAS[name][0], "params": json_schema(SCHEMAS[name][1])}
            for name in SCHEMAS if name in self.handlers]})
        return None

    def request(self, peer, m, rid):
        skill, params, step = m.get("skill"), m.get("params", {}), m.get("step") or {}
        timeout = m.get("timeout_s")
        if not isinstance(skill, str):
            return peer.send(error("malformed", "request.skill: expected a string", rid))
        if params is None:
            params = {}
        if not isinstance(params, dict):
            return peer.send(error("malformed", "request.params: expected an object", rid))
        if not isinstance(step, dict) or any(
                step.get(k) is not None and not isinstance(step.get(k), str)
                for k in ("action", "target", "part", "edge", "level", "text")):
            return peer.send(error("malformed", "request.step: expected an object of strings", rid))
        if timeout is not None and not (isinstance(timeout, (int, float)) and not isinstance(timeout, bool)
                                        and math.isfinite(timeout) and timeout >= 0):
            return peer.send(error("malformed", "request.timeout_s: expected seconds (a number >= 0)", rid))
        ack = m.get("ack")
        if ack is not None and not is_int(ack):
            return peer.send(error("malformed", "request.ack: expected an integer", rid))
        if skill not in SCHEMAS or skill not in self.handlers:
            return peer.send(error("unknown-skill", "no skill %s (see capabilities)" % json.dumps(skill), rid))
        problem = check_params(skill, params)
        if problem:
            return peer.send(error("bad-params", problem, rid))
        with self.lock:
            if self.controller is not peer:
                return peer.send(error("busy", "this connection no longer controls the robot", rid))
            s = self.session
            if s["last_id"] is not None and rid <= s["last_id"]:
                return peer.send(error("stale-id", "request ids must increase: %d is not greater than %d"
                                       % (rid, s["last_id"]), rid))
            if self.running is not None:
                return peer.send(error("in-progress", "request %d is still running; one request at a time"
                                       % self.running[0], rid))
            if ack is not None:
                for k in [k for k, v in s["outcomes"].items() if k <= ack and v != "running"]:
                    del s["outcomes"][k]
            s["last_id"] = rid
            s["outcomes"][rid] = "running"
            while len(s["outcomes"]) > MAX_REMEMBERED:
                oldest = next((k for k, v in s["outcomes"].items() if v != "running"), None)
                if oldest is None:
                    break
                del s["outcomes"][oldest]
            ctx = Context(lambda f, msg: self.to_controller(
                {"type": "progress", "id": rid, "fraction": f, "message": msg}))
            self.running = (rid, ctx)
            sid = s["id"]
        threading.Thread(target=self.work, args=(sid, rid, skill, params, step, timeout, ctx),
                         daemon=True).start()
        return None

    def to_controller(self, obj):
        with self.lock:
            c = self.controller
        if c is not None:
            c.send(obj)

    def work(self, sid, rid, skill, params, step, timeout, ctx):
        start = time.monotonic()
        box = {}
        done = threading.Event()

        def call():
            try:
                box["out"] = self.handlers[skill](params, step, ctx) or {}
            except Exception as e:  # a crashing handler is the robot's failure, not the server's
                box["error"] = e
            done.set()

        threading.Thread(target=call, daemon=True).start()
        limit = timeout if timeout is not None else self.handler_timeout
        timed_out = not done.wait(limit)
        if timed_out:
            # Past its time-out: ask the handler to stop, give it a grace period.
            ctx.timed_out = True
            ctx.cancelled.set()
            self.log("request %d: past its time-out of %s s; cancelling the handler" % (rid, limit))
            done.wait(self.cancel_grace)
        hung = not done.is_set()
        out = box.get("out", {})
        status = out.get("status") if isinstance(out, dict) else None
        if "error" not in box and not hung and status not in ("success", "failure", "cancelled", "timeout"):
            box["error"] = ValueError("the handler returned %r" % (out,))
        executed = True
        if hung:
            # Neither finished nor stopped: what the robot did is not known, and
            # no other skill may start until the handler returns.
            status, executed = "timeout", None
            reason = ("the skill did not finish in %s s and did not stop when cancelled; "
                      "the robot may still be moving" % limit)
            out = {}
        elif "error" in box:
            self.log("request %d: the %s handler failed: %s" % (rid, skill, box["error"]))
            self.to_controller(error("internal", "the skill handler crashed", rid))
            out = {}
            status, reason = "failure", "internal: the skill handler crashed"
        elif timed_out and status != "success":
            executed = status == "failure" or bool(out.get("executed", False))
            status, reason = "timeout", "the skill did not finish in %s s" % limit
        else:
            if timed_out:
                # It finished in its grace period: its effect happened, so it is reported as it is.
                self.log("request %d finished after its time-out of %s s" % (rid, limit))
            reason = str(out.get("reason") or "")
            if status in ("cancelled", "timeout"):
                executed = bool(out.get("executed", False))
        outcome = {"status": status}
        if status != "success":
            outcome["reason"] = reason
        duration = out.get("duration_s")
        if not is_seconds(duration):
            duration = time.monotonic() - start
        observation = out.get("observation", {})
        result = {"type": "result", "id": rid, "outcome": outcome,
                  "observation": observation if isinstance(observation, dict) else {},
                  "duration_s": float(duration), "replay": False}
        with self.lock:
            if not hung:
                self.running = None
            if self.session is not None and self.session["id"] == sid:
                self.session["outcomes"][rid] = result
            c = self.controller
            text = step.get("text") or skill
            self.log("request %d (%s): %s" % (rid, text, status))
            self.record({"session": sid, "id": rid, "skill": skill, "text": step.get("text", ""),
                         "status": status, "executed": executed})
        if c is not None:
            c.send(result)
        if hung:
            done.wait()
            with self.lock:
                if self.running is not None and self.running[0] == rid:
                    self.running = None
            self.log("request %d: the %s handler returned after its time-out" % (rid, skill))


def hmac_equal(a, b):
    return hmac.compare_digest(a.encode("utf-8"), b.encode("utf-8"))


def read_token(path):
    with open(path, encoding="utf-8") as f:
        token = (f.readline() or "").strip()
    if not token:
        raise SystemExit("error: %s: the token file is empty" % path)
    return token


def probability(text):
    try:
        p = float(text)
    except ValueError:
        p = math.nan
    if not 0.0 <= p <= 1.0:
        raise argparse.ArgumentTypeError("expected a probability from 0 to 1, not %r" % text)
    return p


def seconds(text):
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not is_seconds(v):
        raise argparse.ArgumentTypeError("expected seconds (a number >= 0), not %r" % text)
    return v


def seed_arg(text):
    try:
        v = int(text)
    except ValueError:
        v = -1
    if not 0 <= v <= MASK64:
        raise argparse.ArgumentTypeError("expected an integer from 0 to 2^64-1, not %r" % text)
    return v


def main(argv=None, handlers=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--world", help="forward every skill to WorldSim over this world file")
    ap.add_argument("--token-file", help="a file holding the token clients must send")
    ap.add_argument("--bind", default="127.0.0.1:7878", help="HOST:PORT to listen on (port 0: any)")
    ap.add_argument("--idle-timeout", type=float, default=15.0, help="seconds of silence before a client is dropped")
    ap.add_argument("--log", help="append one JSON line per finished request to this file")
    ap.add_argument("--handler-timeout", type=seconds, default=120.0, metavar="SECS",
                    help="time-out of a request that gives none (default 120)")
    ap.add_argument("--cancel-grace", type=seconds, default=5.0, metavar="SECS",
                    help="how long a handler past its time-out may take to stop (default 5)")
    sim = ap.add_argument_group("WorldSim (with --world)")
    sim.add_argument("--seed", type=seed_arg, default=0, help="seed of the failure injection (default 0)")
    sim.add_argument("--fail-rate", type=probability, default=0.0, metavar="P",
                     help="probability that a skill fails without effect (0 to 1, default 0)")
    sim.add_argument("--time-scale", type=seconds, default=0.0, metavar="X",
                     help="wall seconds each skill takes per simulated second before its effect "
                          "(default 0: at once); cancel and time-outs apply during that time")
    args = ap.parse_args(argv)
    table = dict(handlers if handlers is not None else SKILLS)
    if args.world:
        if table:
            raise SystemExit("error: --world forwards every skill to WorldSim; do not combine it with handlers")
        try:
            world = WorldSim(args.world, seed=args.seed, fail_rate=args.fail_rate)
        except WorldError as e:
            raise SystemExit("error: %s" % e)
        table = world_handlers(world, args.time_scale)
    elif args.seed or args.fail_rate or args.time_scale:
        raise SystemExit("error: --seed, --fail-rate and --time-scale act on WorldSim: give --world")
    if not table:
        raise SystemExit("error: no skill handlers: fill in SKILLS (see the top of this file) or give --world")
    token = read_token(args.token_file) if args.token_file else None
    host, _, port = args.bind.rpartition(":")
    host = host.strip("[]")
    try:
        infos = socket.getaddrinfo(host, int(port), type=socket.SOCK_STREAM)
    except (OSError, ValueError) as e:
        raise SystemExit("error: cannot listen on %s: %s" % (args.bind, e))
    family, _, _, _, sockaddr = infos[0]
    listener = socket.socket(family, socket.SOCK_STREAM)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind(sockaddr)
    except OSError as e:
        raise SystemExit("error: cannot listen on %s: %s" % (args.bind, e))
    bound = listener.getsockname()
    loopback = bound[0].startswith("127.") or bound[0] == "::1"
    if token is None and not loopback:
        raise SystemExit("error: %s is reachable from other hosts: a token is required (--token-file), "
                         "or bind 127.0.0.1" % args.bind)
    listener.listen(16)
    addr = ("[%s]:%d" if ":" in bound[0] else "%s:%d") % (bound[0], bound[1])
    print("listening on %s" % addr, flush=True)
    server = Server(table, token, args.idle_timeout, args.log, args.handler_timeout, args.cancel_grace)
    server.log("listening on %s (%s)" % (addr, "token required" if token else "no token"))
    try:
        server.serve(listener)
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
