"""Validates plans with unified-planning's PlanValidator (test support of
planner/tests/up_crosscheck.rs, run with the peer venv's Python).

Reads a JSON list of jobs on stdin, each {"domain": D, "problem": P, "plans": [F, ...]},
and prints a JSON list of verdicts: for each job, for each plan, {"valid": bool|null,
"status": ..., "error": ...}: valid is null when UP cannot read the task or the plan;
an error about the task (unreadable, or no validator for its features) starts with "task:".
"""
import sys, json
from unified_planning.io import PDDLReader
from unified_planning.shortcuts import get_environment, PlanValidator

get_environment().credits_stream = None
jobs = json.load(sys.stdin)
out = []
for job in jobs:
    verdicts = []
    try:
        reader = PDDLReader()
        problem = reader.parse_problem(job["domain"], job["problem"])
    except Exception as e:  # a task UP cannot read: every plan unknown
        out.append([{"valid": None, "error": f"task: {type(e).__name__}: {e}"} for _ in job["plans"]])
        continue
    for f in job["plans"]:
        try:
            plan = reader.parse_plan(problem, f)
            with PlanValidator(problem_kind=problem.kind, plan_kind=plan.kind) as v:
                r = v.validate(problem, plan)
            verdicts.append({"valid": r.status.name == "VALID", "status": r.status.name})
        except Exception as e:
            # No validator for the task's features (e.g. undefined initial
            # numeric values) is about the task, not the plan.
            kind = "task: " if type(e).__name__ == "UPNoSuitableEngineAvailableException" else ""
            verdicts.append({"valid": None, "error": f"{kind}{type(e).__name__}: {e}"})
    out.append(verdicts)
print(json.dumps(out))
