#!/usr/bin/env bash
# Sets up .venv, then trains LC-SAC and SAC side by side (one core each) on the built-in hidden-goal
# task lcsac/PointGoal-v0 with the same seed and steps, and prints their final evaluations.
# Usage: bash scripts/quickstart.sh [STEPS] [SEED]      (runs land in runs/quickstart-*)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${1:-20000}
SEED=${2:-0}
bash scripts/setup.sh
. .venv/bin/activate
# Fewer encoder updates per step than the paper's 1 keeps this under 10 minutes on 2 cores.
COMMON=(--env lcsac/PointGoal-v0 --steps "$STEPS" --seed "$SEED" --force
        --set threads=1 --set eval_every=2000 --set eval_episodes=20)
echo "Training SAC (in the background) and LC-SAC for $STEPS steps, seed $SEED ..."
lcsac train --algo sac --out runs/quickstart-sac --quiet "${COMMON[@]}" > runs-sac.json.tmp &
SAC_PID=$!
lcsac train --algo lcsac --out runs/quickstart-lcsac "${COMMON[@]}" --set context_updates_per_step=0.2 \
  > runs-lcsac.json.tmp
wait "$SAC_PID"
python - <<'PY'
import json, os
rows = [json.loads(open(f).read().strip().splitlines()[-1]) for f in ("runs-lcsac.json.tmp", "runs-sac.json.tmp")]
print(f"\n{'algo':8} {'steps':>7} {'return_mean':>12} {'return_std':>11} {'wall_s':>8}")
for r in rows:
    print(f"{r['algo']:8} {r['step']:>7} {r['return_mean']:>12.2f} {r['return_std']:>11.2f} {r['wall_s']:>8.0f}")
print("\nrun directories: runs/quickstart-lcsac, runs/quickstart-sac (eval.csv, train.csv, tb/)")
for f in ("runs-lcsac.json.tmp", "runs-sac.json.tmp"):
    os.remove(f)
PY
