#!/usr/bin/env bash
# Creates the venv used to make the tiny Qwen2.5-VL fixture
# (scripts/make_qwen_fixture.py) and to run the transformers side of the
# qwen benchmark: PyPI torch + transformers, pinned. Run by a developer,
# not by CI (torch is the CUDA build, about 5 GB installed).
#
#   scripts/qwen-fixture-venv.sh   # venv at ${MOMAGRAPH_QWEN_VENV:-$HOME/.cache/momagraph-qwen-venv}
set -euo pipefail
venv="${MOMAGRAPH_QWEN_VENV:-$HOME/.cache/momagraph-qwen-venv}"
stamp="$venv/.momagraph-qwen-v1"
if [ ! -f "$stamp" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check \
    "torch==2.14.1" "torchvision==0.29.2" "transformers==5.27.1" \
    "tokenizers==0.23.3" "safetensors==0.8.0" "pillow==13.0.0" "numpy==2.4.6"
  touch "$stamp"
fi
echo "$venv"
