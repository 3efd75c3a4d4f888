"""The Python module gives the same numbers as the Rust command line.

Needs the module installed (`maturin develop`) and the `momagraph` binary:
$MOMAGRAPH_BIN, else target/debug/momagraph under $CARGO_TARGET_DIR or the
repository.
"""
import json
import os
import subprocess
from pathlib import Path

import momagraph_reward as mr

ROOT = Path(__file__).resolve().parents[3]
DATA = ROOT / "tests" / "data" / "vlm"
BENCH = ROOT / "examples" / "bench" / "replay"
TERMS = ["action", "nodes", "edges", "format", "length", "overall"]


def binary():
    env = os.environ.get("MOMAGRAPH_BIN")
    if env:
        return env
    for target in [os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")]:
        if target and (Path(target) / "debug" / "momagraph").exists():
            return str(Path(target) / "debug" / "momagraph")
    raise RuntimeError("set MOMAGRAPH_BIN to the momagraph binary")


def test_worked_example():
    pred = (DATA / "toaster_pred.txt").read_text()
    gt = (DATA / "toaster_gt.json").read_text()
    r = mr.score(pred, gt)
    assert r["action"] == 0.0
    assert abs(r["nodes"] - 2 / 3) < 1e-12
    assert r["edges"] == 0.75
    assert r["format"] == 1.0
    assert abs(r["overall"] - 0.577778) < 1e-6
    cli = subprocess.run(
        [binary(), "score", "--pred", str(DATA / "toaster_pred.txt"), "--gt", str(DATA / "toaster_gt.json"), "--json"],
        check=True, capture_output=True, text=True,
    )
    rust = json.loads(cli.stdout)
    assert [r[t] for t in TERMS] == [rust[t] for t in TERMS]


def test_normalize_label():
    assert mr.normalize_label("  Electric_Outlet \t Cover ") == "electric outlet cover"


def cases():
    """Every recorded graph answer of the bench replays against the good one."""
    good = {}
    for line in (BENCH / "good.jsonl").read_text().splitlines():
        v = json.loads(line)
        if str(v["id"]).endswith(":graph"):
            out = v["output"]
            good[v["id"]] = out[out.index("Answer:") + len("Answer:"):].strip()
    preds, gts = [], []
    for quality in ["good", "mixed", "poor"]:
        for line in (BENCH / f"{quality}.jsonl").read_text().splitlines():
            v = json.loads(line)
            if v["id"] in good:
                preds.append(v["output"])
                gts.append(good[v["id"]])
    return preds, gts


def test_batch_matches_the_rust_batch(tmp_path):
    preds, gts = cases()
    assert len(preds) == 120
    py = mr.score_batch(preds, gts)
    batch = tmp_path / "batch.jsonl"
    batch.write_text("".join(json.dumps({"id": i, "pred": p, "gt": g}) + "\n" for i, (p, g) in enumerate(zip(preds, gts))))
    out = tmp_path / "scores.jsonl"
    subprocess.run([binary(), "score", "--batch", str(batch), "--out", str(out)], check=True, capture_output=True)
    rust = [json.loads(l) for l in out.read_text().splitlines()]
    assert len(rust) == len(py)
    for i, (a, b) in enumerate(zip(py, rust)):
        assert [a[t] for t in TERMS] == [b[t] for t in TERMS], (i, a, b)
    # The poor replay's truncated graphs score below the well-formed ones.
    overall = [r["overall"] for r in py]
    assert max(overall) == 1.0 and min(overall) < 0.5
    # With explicit lengths the penalty applies: 1792 is halfway into the buffer.
    r = mr.score_batch(preds[:1], gts[:1], lengths=[1792.0])[0]
    assert r["length"] == -0.5


def test_bad_ground_truth_is_a_value_error():
    try:
        mr.score("Answer: {}", "not json")
    except ValueError as e:
        assert "ground truth" in str(e)
    else:
        raise AssertionError("expected ValueError")
