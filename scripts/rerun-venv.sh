#!/usr/bin/env bash
# Installs the rerun viewer and SDK of the version momagraph records with
# (PyPI rerun-sdk, pinned to the Rust crate's 0.36.3) into a virtual
# environment and prints its path.
#
#   scripts/rerun-venv.sh      # venv at ${MOMAGRAPH_RERUN_VENV:-$HOME/.cache/momagraph-rerun-venv}
#
# Its `bin/rerun` opens recordings (`rerun OUT.rrd`, `momagraph viz --spawn`)
# and verifies them (`rerun rrd verify`); the viz tests use it to read back
# a recording (viz/tests/rrd_peer.rs).
set -euo pipefail
venv="${MOMAGRAPH_RERUN_VENV:-$HOME/.cache/momagraph-rerun-venv}"
stamp="$venv/.momagraph-rerun-v1"
if [ ! -f "$stamp" ]; then
  python3 -m venv "$venv" >&2
  "$venv/bin/pip" install --quiet --disable-pip-version-check "rerun-sdk==0.36.3" >&2
  # The viewer and `rerun rrd` collect usage data unless told not to.
  "$venv/bin/rerun" analytics disable >&2 || true
  touch "$stamp"
fi
echo "$venv"
