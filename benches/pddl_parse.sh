#!/usr/bin/env bash
# Parses all Taskography v2 medium10 problems with momagraph's PDDL parser and
# with the Python `pddl` package (pinned 0.4.3, installed by scripts/peers.sh)
# in the same run; prints MB/s of both and the ratio (target: ours >= 50x).
#
#   benches/pddl_parse.sh [DIR] [--python-files N]
set -euo pipefail
cd "$(dirname "$0")/.."
venv="$(scripts/peers.sh)"
exec cargo bench -p momagraph --bench pddl_parse -- --python "$venv/bin/python" "$@"
