#!/usr/bin/env bash
# Creates .venv (once) and installs lcsac with its test tools. torch is pinned to the local CPU wheel
# first, so that pip never resolves torch itself (which would pull a multi-GB CUDA build).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
. .venv/bin/activate
python -m pip install -q --upgrade pip
python -m pip install -q "torch==2.13.0"
python -m pip install -q -e ".[test]"
