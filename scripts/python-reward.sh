#!/usr/bin/env bash
# Builds the Python reward module (vlm/python, PyO3 + maturin from PyPI,
# pinned) into its own venv and tests it from Python against the Rust
# command line's numbers (`momagraph score`). Used by .ci/run.
#
#   scripts/python-reward.sh        # venv at ${MOMAGRAPH_REWARD_VENV:-$HOME/.cache/momagraph-reward-venv}
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${MOMAGRAPH_REWARD_VENV:-$HOME/.cache/momagraph-reward-venv}"
stamp="$venv/.momagraph-reward-v1"
if [ ! -f "$stamp" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "maturin==1.16.0" "pytest==9.2.0"
  touch "$stamp"
fi
target="${CARGO_TARGET_DIR:-$PWD/target}"
cargo build --quiet --bin momagraph
(cd vlm/python && VIRTUAL_ENV="$venv" PATH="$venv/bin:$PATH" maturin develop --quiet)
MOMAGRAPH_BIN="$target/debug/momagraph" "$venv/bin/python" -m pytest -q vlm/python/tests
