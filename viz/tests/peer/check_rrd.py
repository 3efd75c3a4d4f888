"""Reads a momagraph recording back with PyPI rerun-sdk and checks it.

    python check_rrd.py FILE.rrd [--entity PATH]... [--timeline NAME]...

Exits 1, naming what is missing, unless the file holds exactly one
recording of the application `momagraph` with every `--entity` (a path
without its leading slash) and every `--timeline`. Prints a JSON summary on
stdout either way: the recordings, each entity's rows, whether it is
static and its timelines, and the graph node ids logged to `graph` at each
`step` (for the caller to check the graph updates).
"""

import argparse
import json
import sys

import rerun.experimental as rrx


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("rrd")
    ap.add_argument("--entity", action="append", default=[])
    ap.add_argument("--timeline", action="append", default=[])
    args = ap.parse_args()

    reader = rrx.RrdReader(args.rrd)
    recordings = reader.recordings()
    entities: dict[str, dict] = {}
    graph_nodes: dict[int, list[str]] = {}
    for chunk in reader.stream().to_chunks():
        path = chunk.entity_path.lstrip("/")
        e = entities.setdefault(path, {"rows": 0, "static": True, "timelines": []})
        e["rows"] += chunk.num_rows
        e["static"] = e["static"] and chunk.is_static
        e["timelines"] = sorted(set(e["timelines"]) | set(chunk.timeline_names))
        if path == "graph":
            batch = chunk.to_record_batch()
            if "step" in batch.schema.names and "GraphNodes:node_ids" in batch.schema.names:
                steps = batch.column("step").to_pylist()
                nodes = batch.column("GraphNodes:node_ids").to_pylist()
                for step, ids in zip(steps, nodes):
                    if ids is not None:
                        graph_nodes[int(step)] = sorted(ids)

    problems = []
    if len(recordings) != 1:
        problems.append(f"expected one recording, found {len(recordings)}")
    elif recordings[0].application_id != "momagraph":
        problems.append(f"application id {recordings[0].application_id!r}, not 'momagraph'")
    for want in args.entity:
        if want not in entities:
            problems.append(f"entity {want} missing")
    timelines = set()
    for e in entities.values():
        timelines |= set(e["timelines"])
    for want in args.timeline:
        if want not in timelines:
            problems.append(f"timeline {want} missing")

    json.dump(
        {
            "recordings": [r.application_id for r in recordings],
            "entities": entities,
            "timelines": sorted(timelines),
            "graph_nodes": {str(k): v for k, v in sorted(graph_nodes.items())},
            "problems": problems,
        },
        sys.stdout,
    )
    print()
    for p in problems:
        print(f"check_rrd: {p}", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
