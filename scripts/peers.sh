#!/usr/bin/env bash
# Installs the pinned peer tools (Fast Downward, LAPKT BFWS, unified-planning,
# the Python `pddl` parser) into a virtual environment and prints its path.
#
#   scripts/peers.sh            # venv at ${MOMAGRAPH_VENV:-$HOME/.cache/momagraph-venv}
#
# Used by .ci/run (interop tests) and by the benchmark scripts in benches/.
set -euo pipefail
venv="${MOMAGRAPH_VENV:-$HOME/.cache/momagraph-venv}"
stamp="$venv/.momagraph-peers-v1"
if [ ! -f "$stamp" ]; then
  python3 -m venv "$venv" >&2
  "$venv/bin/pip" install --quiet --disable-pip-version-check \
    "up-fast-downward==1.0.0" "unified-planning==1.3.0" "pddl==0.4.3" \
    "lapkt==0.2.1" "clingo==5.8.3" >&2
  touch "$stamp"
fi
echo "$venv"
