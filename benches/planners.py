#!/usr/bin/env python3
"""Side-by-side planner benchmark: momagraph against Fast Downward and LAPKT.

For each benchmark set (Taskography v2/v3 tiny10/medium10, the IPC subset)
this runs every planner on every problem, one core each (`taskset -c`), with
the same time limit, validates every plan with momagraph's independent
validator (`momagraph validate-plan`) and with unified-planning's
`SequentialPlanValidator`, and writes a Markdown report with coverage, wall
times, plan lengths/costs, expansions and momagraph/peer ratios.

Python 3.11 standard library only; the peers come from the venv that
`scripts/peers.sh` installs. See benches/README.md.

    benches/planners.py --sets v2-tiny10,ipc --limit-problems 5 --time-limit 30
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import platform
import queue
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field, asdict
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_BENCHMARKS = REPO.parent / "shared" / "benchmarks"

# name -> (manifest relative to the benchmark root, domain_name filter or None)
SETS = {
    "v2-tiny10": ("taskography/manifest.csv", "taskography-v2-tiny10"),
    "v2-medium10": ("taskography/manifest.csv", "taskography-v2-medium10"),
    "v3-tiny10": ("taskography/manifest.csv", "taskography-v3-tiny10"),
    "v3-medium10": ("taskography/manifest.csv", "taskography-v3-medium10"),
    "ipc": ("ipc/manifest.csv", None),
    # PDDL 2.2 derived predicates: optical-telegraphs, philosophers, psr-middle, psr-large.
    "ipc-axioms": ("ipc-axioms/manifest.csv", None),
}

PLANNERS = ["mg-lama", "mg-astar-lmcut", "mg-astar-blind", "fd-lama-first", "fd-astar-lmcut",
            "fd-astar-blind", "bfws"]
# The planners run when --planners is not given (the blind ones are for
# optimal costs where FD's LM-cut refuses the task, e.g. axioms).
DEFAULT_PLANNERS = ["mg-lama", "mg-astar-lmcut", "fd-lama-first", "fd-astar-lmcut", "bfws"]
MOMAGRAPH_PLANNERS = {"mg-lama": "lama", "mg-astar-lmcut": "astar-lmcut", "mg-astar-blind": "astar-blind"}
# Which peer each momagraph configuration is compared with first.
PEERS_OF = {
    "mg-lama": ["fd-lama-first", "bfws"],
    "mg-astar-lmcut": ["fd-astar-lmcut", "fd-astar-blind"],
    "mg-astar-blind": ["fd-astar-blind"],
}

UP_VALIDATE = r"""
import json, sys, warnings
warnings.filterwarnings("ignore")
import unified_planning.shortcuts as up
from unified_planning.io import PDDLReader
from unified_planning.engines import SequentialPlanValidator
env = up.get_environment()
env.credits_stream = None
env.error_used_name = False
domain, problem, plans = sys.argv[1], sys.argv[2], sys.argv[3:]
out = []
try:
    reader = PDDLReader(env)
    task = reader.parse_problem(domain, problem)
except Exception as e:
    print(json.dumps([{"status": "error", "detail": "parse: " + str(e).splitlines()[-1][:200] if str(e) else type(e).__name__}] * len(plans)))
    sys.exit(0)
validator = SequentialPlanValidator(environment=env)
validator.error_on_failed_checks = False
for path in plans:
    try:
        plan = reader.parse_plan(task, path)
        res = validator.validate(task, plan)
        metric = None
        if res.metric_evaluations:
            metric = float(list(res.metric_evaluations.values())[0])
        detail = str(res.reason) if res.reason is not None else ""
        if res.inapplicable_action is not None:
            detail += " at " + str(res.inapplicable_action)
        out.append({"status": res.status.name.lower(), "metric": metric, "detail": detail[:200]})
    except Exception as e:
        msg = str(e).splitlines()[-1] if str(e) else type(e).__name__
        out.append({"status": "error", "detail": msg[:200]})
print(json.dumps(out))
"""


@dataclass
class Problem:
    set: str
    family: str
    domain: Path
    problem: Path

    @property
    def name(self) -> str:
        return self.problem.stem if self.set != "ipc" else f"{self.family}/{self.problem.stem}"


@dataclass
class Run:
    set: str
    problem: str
    planner: str
    status: str = "absent"  # solved | unsolved | limit | unsupported | failed | absent
    wall_s: float = 0.0
    length: int | None = None
    reported_cost: float | None = None
    expansions: int | None = None
    ground_actions: int | None = None
    ours: str = ""  # valid | invalid | error | ""
    ours_cost: float | None = None
    ours_detail: str = ""
    up: str = ""  # valid | invalid | error | unknown | ""
    up_cost: float | None = None
    up_detail: str = ""
    note: str = ""
    plan_path: str = field(default="", repr=False)
    domain_path: str = field(default="", repr=False)
    problem_path: str = field(default="", repr=False)


CSV_FIELDS = [
    "set", "problem", "planner", "status", "wall_s", "length", "reported_cost",
    "expansions", "ground_actions", "ours", "ours_cost", "ours_detail", "up",
    "up_cost", "up_detail", "note",
]


def load_problems(root: Path, sets: list[str], limit: int | None) -> list[Problem]:
    problems: list[Problem] = []
    for s in sets:
        manifest, family_filter = SETS[s]
        base = (root / manifest).parent
        per_family: dict[str, int] = {}
        with open(root / manifest, newline="") as f:
            for row in csv.DictReader(f):
                family = row["domain_name"]
                if family_filter is not None and family != family_filter:
                    continue
                n = per_family.get(family, 0)
                if limit is not None and n >= limit:
                    continue
                per_family[family] = n + 1
                problems.append(Problem(s, family, base / row["domain_path"], base / row["problem_path"]))
    return problems


def last_int(pattern: str, text: str) -> int | None:
    found = re.findall(pattern, text)
    return int(found[-1]) if found else None


def last_float(pattern: str, text: str) -> float | None:
    found = re.findall(pattern, text)
    return float(found[-1]) if found else None


def plan_length(text: str) -> int:
    return sum(1 for line in text.splitlines() if line.split(";", 1)[0].strip().startswith("("))


class Planners:
    """Builds command lines and reads results for each planner."""

    def __init__(self, args: argparse.Namespace):
        self.venv = Path(args.venv)
        self.python = self.venv / "bin" / "python"
        # The venv's Python version is found, not assumed.
        drivers = sorted(self.venv.glob("lib/python3*/site-packages/up_fast_downward/downward/fast-downward.py"))
        self.fd = drivers[-1] if drivers else self.venv / "lib/python3/site-packages/up_fast_downward/downward/fast-downward.py"
        self.lapkt = self.venv / "bin" / "lapkt_cmd.py"
        self.momagraph = Path(args.momagraph) if args.momagraph else None
        self.limit = args.time_limit
        self.absent: dict[str, str] = {}
        if not self.fd.is_file():
            for p in ("fd-lama-first", "fd-astar-lmcut", "fd-astar-blind"):
                self.absent[p] = f"Fast Downward driver not found at {self.fd}"
        if not self.lapkt.is_file():
            self.absent["bfws"] = f"lapkt_cmd.py not found at {self.lapkt}"
        why = self._momagraph_plan_absent()
        if why:
            for p in MOMAGRAPH_PLANNERS:
                self.absent[p] = why

    def _momagraph_plan_absent(self) -> str:
        if self.momagraph is None or not self.momagraph.is_file():
            return f"momagraph binary not found ({self.momagraph}); build it with cargo build --release -p momagraph"
        try:
            r = subprocess.run([str(self.momagraph), "plan", "--help"], capture_output=True, text=True, timeout=30)
        except OSError as e:
            return f"momagraph cannot run: {e}"
        if r.returncode != 0:
            return "momagraph has no `plan` verb yet"
        return ""

    def command(self, planner: str, p: Problem, work: Path) -> list[str]:
        lim = str(self.limit)
        if planner in MOMAGRAPH_PLANNERS:
            return [str(self.momagraph), "plan", "--domain", str(p.domain), "--problem", str(p.problem),
                    "--search", MOMAGRAPH_PLANNERS[planner], "--time-limit", lim, "--json"]
        if planner == "fd-lama-first":
            return [str(self.python), str(self.fd), "--overall-time-limit", f"{lim}s", "--plan-file", "sas_plan",
                    "--alias", "lama-first", str(p.domain), str(p.problem)]
        if planner == "fd-astar-lmcut":
            return [str(self.python), str(self.fd), "--overall-time-limit", f"{lim}s", "--plan-file", "sas_plan",
                    str(p.domain), str(p.problem), "--search", "astar(lmcut())"]
        if planner == "fd-astar-blind":
            return [str(self.python), str(self.fd), "--overall-time-limit", f"{lim}s", "--plan-file", "sas_plan",
                    str(p.domain), str(p.problem), "--search", "astar(blind())"]
        if planner == "bfws":
            return [str(self.python), str(self.lapkt), "BFWS", "-d", str(p.domain), "-p", str(p.problem),
                    "--search_type", "DUAL-BFWS", "--plan_file", "plan.ipc"]
        raise ValueError(planner)

    def read(self, planner: str, run: Run, work: Path, rc: int | None, stdout: str, stderr: str) -> None:
        """Fills status, plan, expansions from the planner's files and output."""
        plan_text = None
        out = stdout + stderr
        if planner in MOMAGRAPH_PLANNERS:
            plan_text = self._read_momagraph(run, stdout) if rc == 0 else None
            if rc == 4:
                run.status = "limit"
            elif rc == 3:
                run.status = "unsolved"
                run.note = "proven unsolvable"
        elif planner.startswith("fd-"):
            f = work / "sas_plan"
            plan_text = f.read_text() if f.is_file() else None
            run.expansions = last_int(r"Expanded (\d+) state", out)
            run.reported_cost = last_float(r"Plan cost: ([0-9.]+)", out)
            run.ground_actions = last_int(r"Translator operators: (\d+)", out)
            if rc in (23, 24) or "time limit has been reached" in out.lower():
                run.status = "limit"
            elif rc in (11, 12):
                run.status = "unsolved"
            elif rc == 34:
                run.status = "unsupported"
                run.note = "FD: configuration does not support a feature of the task (exit 34)"
        elif planner == "bfws":
            f = work / "plan.ipc"
            plan_text = f.read_text() if f.is_file() and "SUCCESS" in out else None
            exp = re.findall(r"Nodes expanded during search: (\d+)", out)
            run.expansions = sum(int(x) for x in exp) if exp else None
            run.reported_cost = last_float(r"Plan found with cost: ([0-9.]+)", out)
            run.ground_actions = last_int(r"#Actions: (\d+)", out)
        if plan_text is not None:
            path = work / "plan.final"
            path.write_text(plan_text)
            run.plan_path = str(path)
            run.length = plan_length(plan_text)
            run.status = "solved"
        elif run.status == "absent":
            run.status = "failed"
            tail = " | ".join(out.strip().splitlines()[-3:])
            run.note = f"exit {rc}: {tail[-200:]}"

    def _read_momagraph(self, run: Run, out: str) -> str | None:
        try:
            obj = json.loads(out)
        except ValueError:
            obj = None
        if not isinstance(obj, dict):
            lines = [l for l in out.splitlines() if l.strip().startswith("(")]
            return "\n".join(lines) + "\n" if lines else None
        run.expansions = find_key(obj, ("expanded", "expansions", "expanded_states", "states_expanded"))
        run.ground_actions = find_key(obj, ("ground_actions", "operators", "actions_grounded", "grounded_actions"))
        cost = obj.get("cost")
        run.reported_cost = float(cost) if isinstance(cost, (int, float)) else None
        plan = obj.get("plan")
        if isinstance(plan, dict):
            plan = plan.get("steps", plan.get("plan"))
        if isinstance(plan, str):
            return plan if plan.endswith("\n") else plan + "\n"
        if isinstance(plan, list):
            steps = []
            for s in plan:
                if isinstance(s, str):
                    steps.append(s if s.startswith("(") else f"({s})")
                elif isinstance(s, dict):
                    args = s.get("args", s.get("arguments", []))
                    steps.append("(" + " ".join([str(s.get("action", s.get("name", "")))] + [str(a) for a in args]) + ")")
            return "".join(x + "\n" for x in steps)
        return None


def find_key(obj, keys) -> int | None:
    """The first integer under one of `keys`, searching nested objects."""
    if isinstance(obj, dict):
        for k in keys:
            v = obj.get(k)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                return int(v)
        for v in obj.values():
            found = find_key(v, keys)
            if found is not None:
                return found
    return None


def run_one(planners: Planners, planner: str, p: Problem, core: int | None, scratch: Path) -> Run:
    run = Run(p.set, p.name, planner, domain_path=str(p.domain), problem_path=str(p.problem))
    if planner in planners.absent:
        run.note = planners.absent[planner]
        return run
    work = Path(tempfile.mkdtemp(prefix=f"{planner}-", dir=scratch))
    cmd = planners.command(planner, p, work)
    if core is not None and shutil.which("taskset"):
        cmd = ["taskset", "-c", str(core)] + cmd
    start = time.monotonic()
    rc: int | None
    with open(work / "stdout.txt", "w") as out_f, open(work / "stderr.txt", "w") as err_f:
        proc = subprocess.Popen(cmd, cwd=work, stdout=out_f, stderr=err_f, start_new_session=True)
        try:
            rc = proc.wait(timeout=planners.limit + 2)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            rc = None
    run.wall_s = round(time.monotonic() - start, 3)
    stdout = (work / "stdout.txt").read_text(errors="replace")
    stderr = (work / "stderr.txt").read_text(errors="replace")
    planners.read(planner, run, work, rc, stdout, stderr)
    if run.status == "solved" and run.wall_s > planners.limit:
        run.status = "limit"
        run.note = "plan found after the time limit"
    if rc is None and run.status != "solved":
        run.status = "limit"
        run.note = "killed at the time limit"
    return run


def parallel(jobs, workers: int) -> None:
    """Runs the callables in `jobs` on `workers` threads (validation is not timed)."""
    q: queue.Queue = queue.Queue()
    for j in jobs:
        q.put(j)

    def work() -> None:
        while True:
            try:
                job = q.get_nowait()
            except queue.Empty:
                return
            job()

    threads = [threading.Thread(target=work) for _ in range(max(1, workers))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def validate_ours(momagraph: Path | None, runs: list[Run], workers: int) -> None:
    parallel([lambda r=r: validate_one_ours(momagraph, r) for r in runs if r.plan_path], workers)


def validate_one_ours(momagraph: Path | None, r: Run) -> None:
    if momagraph is None or not momagraph.is_file():
        r.ours, r.ours_detail = "error", "momagraph binary not found"
        return
    try:
        res = subprocess.run([str(momagraph), "validate-plan", "--domain", r.domain_path, "--problem",
                              r.problem_path, "--plan", r.plan_path], capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        r.ours, r.ours_detail = "error", "validator timed out"
        return
    if res.returncode == 0:
        r.ours = "valid"
        m = re.search(r"cost ([0-9.eE+-]+)", res.stdout)
        r.ours_cost = float(m.group(1)) if m else None
    else:
        text = (res.stderr or res.stdout).strip()
        r.ours = "invalid" if "plan invalid" in text else "error"
        r.ours_detail = text.splitlines()[0][:200] if text else f"exit {res.returncode}"


def validate_up(python: Path, runs: list[Run], workers: int) -> None:
    if not python.is_file():
        for r in runs:
            if r.plan_path:
                r.up, r.up_detail = "error", "unified-planning venv not found"
        return
    by_problem: dict[tuple[str, str], list[Run]] = {}
    for r in runs:
        if r.plan_path:
            by_problem.setdefault((r.domain_path, r.problem_path), []).append(r)
    parallel([lambda d=d, p=p, rs=rs: validate_up_problem(python, d, p, rs)
              for (d, p), rs in by_problem.items()], workers)


def validate_up_problem(python: Path, d: str, p: str, rs: list[Run]) -> None:
    try:
        res = subprocess.run([str(python), "-c", UP_VALIDATE, d, p] + [r.plan_path for r in rs],
                             capture_output=True, text=True, timeout=600)
        verdicts = json.loads(res.stdout.strip().splitlines()[-1])
    except (subprocess.TimeoutExpired, ValueError, IndexError) as e:
        verdicts = [{"status": "error", "detail": f"validator failed: {type(e).__name__}"}] * len(rs)
    for r, v in zip(rs, verdicts):
        r.up = v.get("status", "error")
        r.up_cost = v.get("metric")
        r.up_detail = v.get("detail", "")


def run_all(args: argparse.Namespace, problems: list[Problem], planners: Planners) -> list[Run]:
    cores = [int(c) for c in args.cores.split(",")] if args.cores else list(range(os.cpu_count() or 1))
    tasks: queue.Queue = queue.Queue()
    order = 0
    for p in problems:
        for pl in args.planners:
            tasks.put((order, pl, p))
            order += 1
    results: dict[int, Run] = {}
    lock = threading.Lock()
    scratch = Path(tempfile.mkdtemp(prefix="momagraph-bench-"))
    total = order

    def worker(core: int) -> None:
        while True:
            try:
                i, pl, p = tasks.get_nowait()
            except queue.Empty:
                return
            r = run_one(planners, pl, p, core, scratch)
            with lock:
                results[i] = r
                if r.status != "absent":
                    print(f"[{len(results)}/{total}] core {core} {p.set} {p.name} {pl}: {r.status} "
                          f"{r.wall_s:.2f}s len={r.length} exp={r.expansions}", file=sys.stderr, flush=True)

    threads = [threading.Thread(target=worker, args=(c,)) for c in cores]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    runs = [results[i] for i in sorted(results)]
    print("validating plans (momagraph validate-plan, unified-planning) ...", file=sys.stderr, flush=True)
    validate_ours(planners.momagraph, runs, len(cores))
    if args.skip_up:
        for r in runs:
            if r.plan_path:
                r.up, r.up_detail = "skipped", "--skip-up"
    else:
        validate_up(planners.python, runs, len(cores))
    if not args.keep_scratch:
        shutil.rmtree(scratch, ignore_errors=True)
    return runs


# ---------------------------------------------------------------- report

def fmt(x, digits=2) -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        if x != x:
            return "–"
        return f"{x:.{digits}f}"
    return str(x)


def med(xs):
    return statistics.median(xs) if xs else None


def mean(xs):
    return statistics.fmean(xs) if xs else None


def accepted(r: Run) -> bool:
    """Solved within the limit and accepted by our validator."""
    return r.status == "solved" and r.ours == "valid"


def cost_of(r: Run) -> float | None:
    return r.ours_cost if r.ours_cost is not None else r.reported_cost


def report(runs: list[Run], meta: dict, title: str, level: int = 1) -> str:
    out: list[str] = []
    w = out.append
    h = "#" * level
    w(f"{h} {title}\n")
    w("Generated by `benches/planners.py` (see `benches/README.md`). Re-run the command below to check.\n")
    w("| | |\n|---|---|")
    for k, v in meta.items():
        w(f"| {k} | {v} |")
    w("")
    w("Columns: **solved** = plan found within the time limit (wall clock) *and* accepted by momagraph's validator "
      "(a plan our validator rejects counts as unsolved and is listed below). **median / total wall**: "
      "whole process (parse, ground, search), over solved problems; **median all** counts unsolved "
      "problems at the time limit. **length**, **cost**, **expansions**: over solved problems. "
      "**ours valid** / **UP valid**: plans accepted by momagraph's validator / by unified-planning's "
      "SequentialPlanValidator, out of all plans the planner wrote (`UP n/a` = UP could not parse or check the task). "
      "**unsupported**: the planner refused the task's features (e.g. FD's LM-cut and conditional effects).\n")
    limit = float(meta.get("time limit (s)", 60))
    sets = list(dict.fromkeys(r.set for r in runs))
    planners = list(dict.fromkeys(r.planner for r in runs))
    for s in sets:
        srs = [r for r in runs if r.set == s]
        problems = list(dict.fromkeys(r.problem for r in srs))
        w(f"{h}# {s} ({len(problems)} problems)\n")
        w("| planner | solved | coverage | median wall s | median all s | total wall s | mean length | mean cost | median expansions | ours valid | UP valid | UP n/a |")
        w("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for pl in planners:
            rs = [r for r in srs if r.planner == pl]
            if all(r.status == "absent" for r in rs):
                note = rs[0].note if rs else ""
                w(f"| {pl} | absent | – | – | – | – | – | – | – | – | – | – |  <!-- {note} -->")
                continue
            ok = [r for r in rs if accepted(r)]
            walls = [r.wall_s for r in ok]
            all_walls = [r.wall_s if accepted(r) else limit for r in rs]
            exps = [r.expansions for r in ok if r.expansions is not None]
            costs = [c for c in (cost_of(r) for r in ok) if c is not None]
            with_plan = [r for r in rs if r.plan_path or r.ours]
            up_ok = sum(1 for r in with_plan if r.up == "valid")
            up_na = sum(1 for r in with_plan if r.up in ("error", "unknown", "skipped", ""))
            unsup = sum(1 for r in rs if r.status == "unsupported")
            w(f"| {pl} | {len(ok)}/{len(rs)}{f' ({unsup} unsupported)' if unsup else ''} | {100 * len(ok) / len(rs):.0f}% | {fmt(med(walls))} | "
              f"{fmt(med(all_walls))} | {fmt(sum(walls))} | {fmt(mean([r.length for r in ok]), 1)} | "
              f"{fmt(mean(costs), 1)} | {fmt(med(exps), 0) if exps else '–'} | "
              f"{sum(1 for r in with_plan if r.ours == 'valid')}/{len(with_plan)} | {up_ok}/{len(with_plan)} | {up_na} |")
        w("")
        ratio_rows = []
        for mg, peers in PEERS_OF.items():
            for peer in peers:
                a = {r.problem: r for r in srs if r.planner == mg and accepted(r)}
                b = {r.problem: r for r in srs if r.planner == peer and accepted(r)}
                if not any(r.planner == mg and r.status != "absent" for r in srs) or \
                        not any(r.planner == peer and r.status != "absent" for r in srs):
                    continue
                common = [p for p in problems if p in a and p in b]
                if not common:
                    ratio_rows.append(f"| {mg} / {peer} | 0 | – | – | – | – | – |")
                    continue
                t_ratio = med([a[p].wall_s for p in common]) / max(med([b[p].wall_s for p in common]), 1e-9)
                per_t = med([a[p].wall_s / max(b[p].wall_s, 1e-9) for p in common])
                l_ratio = mean([a[p].length for p in common]) / max(mean([b[p].length for p in common]), 1e-9)
                ca = [cost_of(a[p]) for p in common]
                cb = [cost_of(b[p]) for p in common]
                c_ratio = (sum(ca) / sum(cb)) if None not in ca and None not in cb and sum(cb) > 0 else None
                same_cost = sum(1 for x, y in zip(ca, cb) if x is not None and x == y)
                ea = [a[p].expansions for p in common]
                eb = [b[p].expansions for p in common]
                e_ratio = (med([x / max(y, 1) for x, y in zip(ea, eb)])
                           if None not in ea and None not in eb else None)
                ratio_rows.append(
                    f"| {mg} / {peer} | {len(common)} | {fmt(t_ratio, 3)} | {fmt(per_t, 3)} | {fmt(l_ratio, 3)} | "
                    f"{fmt(c_ratio, 3)} ({same_cost}/{len(common)} equal) | {fmt(e_ratio, 3)} |")
        if ratio_rows:
            w("Ratios momagraph / peer on the problems both solved (below 1 = momagraph lower):\n")
            w("| pair | common solved | median wall ratio | median per-problem wall ratio | mean length ratio | total cost ratio | median per-problem expansions ratio |")
            w("|---|---|---|---|---|---|---|")
            out.extend(ratio_rows)
            w("")
    problems_rows = [r for r in runs if r.plan_path and (r.ours != "valid" or r.up == "invalid")]
    w(f"{h}# Plans rejected by a validator\n")
    if not problems_rows:
        w("None: every plan was accepted by momagraph's validator and not rejected by unified-planning.\n")
    else:
        w("| set | problem | planner | ours | UP | detail |")
        w("|---|---|---|---|---|---|")
        for r in problems_rows:
            detail = (r.ours_detail or r.up_detail).replace("|", "/")
            w(f"| {r.set} | {r.problem} | {r.planner} | {r.ours} | {r.up} | {detail} |")
        w("")
    disagree = [r for r in runs if r.ours == "valid" and r.up == "valid" and r.ours_cost is not None
                and r.up_cost is not None and abs(r.ours_cost - r.up_cost) > 1e-6]
    if disagree:
        w("Cost disagreements between the validators:\n")
        for r in disagree:
            w(f"- {r.set} {r.problem} {r.planner}: ours {r.ours_cost}, UP {r.up_cost}")
        w("")
    up_na = {}
    for r in runs:
        if r.plan_path and r.up in ("error", "unknown"):
            up_na.setdefault(r.up_detail[:120], set()).add(r.problem.split("/")[0] if r.set == "ipc" else r.set)
    if up_na:
        w("unified-planning could not check some plans:\n")
        for detail, where in sorted(up_na.items()):
            w(f"- {', '.join(sorted(where))}: {detail}")
        w("")
    absent = {r.planner: r.note for r in runs if r.status == "absent"}
    if absent:
        w("Planners not run:\n")
        for pl, why in absent.items():
            w(f"- {pl}: {why}")
        w("")
    failed = [r for r in runs if r.status == "failed"]
    if failed:
        w("Runs that failed (no plan, not a limit):\n")
        for r in failed[:40]:
            w(f"- {r.set} {r.problem} {r.planner}: {r.note.replace('|', '/')}")
        if len(failed) > 40:
            w(f"- ... and {len(failed) - 40} more (see the runs CSV)")
        w("")
    return "\n".join(out) + "\n"


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB RAM"
    except (OSError, ValueError, IndexError):
        pass
    return f"{model}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}"


def git_commit() -> str:
    try:
        r = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True).stdout.strip()
        return r.stdout.strip() + (" (working tree modified)" if dirty else "")
    except OSError:
        return "unknown"


def write_csv(path: Path, runs: list[Run]) -> None:
    with open(path, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        wr.writeheader()
        for r in runs:
            d = asdict(r)
            wr.writerow({k: "" if d[k] is None else d[k] for k in CSV_FIELDS})


def read_csv(path: Path) -> list[Run]:
    runs = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            def num(k, conv):
                return conv(row[k]) if row.get(k) not in (None, "") else None
            r = Run(row["set"], row["problem"], row["planner"], row["status"], float(row["wall_s"] or 0),
                    num("length", int), num("reported_cost", float), num("expansions", int),
                    num("ground_actions", int), row["ours"], num("ours_cost", float), row["ours_detail"],
                    row["up"], num("up_cost", float), row["up_detail"], row["note"])
            # The plan file is gone; keep "had a plan" for the report.
            r.plan_path = "(csv)" if r.status == "solved" or r.ours else ""
            runs.append(r)
    return runs


def default_momagraph() -> str | None:
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for p in (target / "release" / "momagraph", REPO / "target" / "release" / "momagraph"):
        if p.is_file():
            return str(p)
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sets", default=",".join(SETS), help=f"comma-separated, from {', '.join(SETS)}")
    ap.add_argument("--planners", default=",".join(DEFAULT_PLANNERS),
                    help=f"comma-separated, from {', '.join(PLANNERS)} (default: {', '.join(DEFAULT_PLANNERS)})")
    ap.add_argument("--limit-problems", type=int, default=None,
                    help="first N problems of each Taskography set, and first N of each IPC domain")
    ap.add_argument("--time-limit", type=int, default=60, help="seconds per planner run (default 60)")
    ap.add_argument("--cores", default=None, help="comma-separated core ids to pin runs to (default: all)")
    ap.add_argument("--benchmarks", default=str(DEFAULT_BENCHMARKS), help="benchmark root folder")
    ap.add_argument("--venv", default=os.environ.get("MOMAGRAPH_VENV", str(Path.home() / ".cache/momagraph-venv")))
    ap.add_argument("--momagraph", default=default_momagraph(), help="momagraph binary (default: target/release)")
    ap.add_argument("--results", default=str(REPO / "benches" / "RESULTS.md"), help="Markdown report to write")
    ap.add_argument("--runs-csv", default=str(REPO / "benches" / "planners-runs.csv"), help="per-run CSV to write")
    ap.add_argument("--report-only", nargs="+", metavar="CSV", help="only render the report from run CSVs")
    ap.add_argument("--note", default="", help="a note to put in the report header")
    ap.add_argument("--title", default="Planner benchmarks: momagraph vs Fast Downward and LAPKT BFWS")
    ap.add_argument("--append", action="store_true",
                    help="append the report (one heading level down) to --results instead of replacing it")
    ap.add_argument("--skip-up", action="store_true",
                    help="validate with momagraph only, not with unified-planning (faster on large sweeps)")
    ap.add_argument("--keep-scratch", action="store_true", help="keep the scratch folders with plans and logs")
    args = ap.parse_args()
    args.planners = [p for p in args.planners.split(",") if p]
    sets = [s for s in args.sets.split(",") if s]
    for s in sets:
        if s not in SETS:
            ap.error(f"unknown set {s!r}")
    for p in args.planners:
        if p not in PLANNERS:
            ap.error(f"unknown planner {p!r}")
    command = "benches/planners.py " + " ".join(sys.argv[1:])
    meta = {
        "date (UTC)": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "machine": machine(),
        "commit": git_commit(),
        "command": f"`{command}`",
        "time limit (s)": str(args.time_limit),
    }
    if args.report_only:
        runs = [r for p in args.report_only for r in read_csv(Path(p))]
        meta["command"] = (f"`benches/planners.py --report-only {' '.join(args.report_only)}` "
                           "(rendered from saved runs; the note gives the commands of the runs)")
        meta["rendered (UTC)"] = meta.pop("date (UTC)")
    else:
        planners = Planners(args)
        problems = load_problems(Path(args.benchmarks), sets, args.limit_problems)
        meta["problems"] = ", ".join(f"{s}: {sum(1 for p in problems if p.set == s)}" for s in sets)
        meta["cores"] = args.cores or f"all ({os.cpu_count()}), one run per core"
        meta["momagraph"] = str(planners.momagraph)
        runs = run_all(args, problems, planners)
        write_csv(Path(args.runs_csv), runs)
    if args.note:
        meta["note"] = args.note
    if args.append and Path(args.results).is_file():
        text = Path(args.results).read_text().rstrip("\n") + "\n\n" + report(runs, meta, args.title, level=2)
    else:
        text = report(runs, meta, args.title)
    Path(args.results).write_text(text)
    print(f"wrote {args.results}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
