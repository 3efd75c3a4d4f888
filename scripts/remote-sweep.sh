#!/usr/bin/env bash
# The closed-loop sweep of issue 14 through the remote skill protocol
# (issue 17): every world in examples/worlds/, seeds 0..9, fail rates 0 and
# 0.1, through the Rust server (`serve` over the simulator) and through the
# Python reference server (examples/robot/skill_server.py --world), over
# loopback. Each run must equal the in-process run with the same seed and
# execute each step once on the server; 100% success within the world's
# action bound at fail rate 0, at least 95% at 0.1. Prints the table of
# skills/README.md (runs, successes, mean actions, mean retries per server
# and fail rate). Needs python3. `cargo test` runs a smaller deterministic
# subset of it (seed 0 at fail rate 0, seeds 0 and 1 at 0.1).
#
#   scripts/remote-sweep.sh            # a few minutes on 2 cores
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v python3 >/dev/null; then
    echo "error: python3 is not on PATH (the sweep runs the Python reference server)" >&2
    exit 1
fi
start=$(date +%s)
# The servers log every request on standard error: keep only other lines.
cargo test -p momagraph-skills --test remote -- --ignored --exact \
    issue17_full_sweep_every_world_10_seeds_both_servers --nocapture \
    2> >(grep -v '^skill-server: ' >&2)
echo "sweep: $(( $(date +%s) - start )) s"
