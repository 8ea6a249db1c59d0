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
# Offscreen rendering for `lcsac rollout` on MuJoCo and Meta-World (MuJoCo's EGL backend on Mesa's software
# renderer). The rollout tests need it; without it everything else works and rollout says in one line what
# is missing.
if ! MUJOCO_GL=egl python -c "import mujoco; mujoco.GLContext(8, 8).make_current()" >/dev/null 2>&1; then
  GL_PACKAGES="libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6"
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    apt-get install -y -q $GL_PACKAGES >/dev/null 2>&1 \
      || { apt-get update -q >/dev/null 2>&1 && apt-get install -y -q $GL_PACKAGES >/dev/null 2>&1; } \
      || echo "setup: could not install $GL_PACKAGES: lcsac rollout cannot render MuJoCo tasks here"
  else
    echo "setup: no EGL for offscreen rendering; lcsac rollout of MuJoCo tasks needs: $GL_PACKAGES"
  fi
fi
