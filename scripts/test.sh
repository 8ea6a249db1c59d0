#!/usr/bin/env bash
# Sets up .venv, runs the lint and the fast tests; with --slow, the slow tier instead (CI runs both).
#   bash scripts/test.sh [--slow] [pytest options]
set -euo pipefail
cd "$(dirname "$0")/.."
TIER=(-m "not slow")
if [ "${1:-}" = "--slow" ]; then
  TIER=(-m slow)
  shift
fi
bash scripts/setup.sh
. .venv/bin/activate
ruff check src tests benchmarks scripts
python -m pytest tests "${TIER[@]}" "$@"
