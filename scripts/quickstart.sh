#!/usr/bin/env bash
# Sets up .venv, then trains LC-SAC (the defaults), SAC and the oracle (SAC shown the goal) on the built-in
# hidden-goal task lcsac/PointGoal-v0 with the same seed and steps, two at a time on one core each, and
# prints their final evaluations side by side.
# Usage: bash scripts/quickstart.sh [STEPS] [SEED]      (runs land in runs/quickstart-*)
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${1:-20000}
SEED=${2:-0}
bash scripts/setup.sh
. .venv/bin/activate
mkdir -p runs
COMMON=(--steps "$STEPS" --seed "$SEED" --force --quiet --set threads=1 --set eval_every=2000 --set eval_episodes=20)
echo "Training LC-SAC, and SAC then the oracle beside it, for $STEPS steps, seed $SEED ..."
( lcsac train --algo sac --env lcsac/PointGoal-v0 --out runs/quickstart-sac "${COMMON[@]}" > runs/sac.json
  lcsac train --algo sac --env "lcsac/PointGoal-v0?reveal=true" --out runs/quickstart-oracle "${COMMON[@]}" \
    > runs/oracle.json ) &
OTHERS=$!
lcsac train --algo lcsac --env lcsac/PointGoal-v0 --out runs/quickstart-lcsac "${COMMON[@]}" > runs/lcsac.json
wait "$OTHERS"
python - <<'PY'
import json
names = {"lcsac": "LC-SAC", "sac": "SAC", "oracle": "oracle"}
print(f"\n{'run':8} {'steps':>7} {'return_mean':>12} {'return_std':>11} {'probe_r2':>9} {'wall_s':>8}")
for key, name in names.items():
    r = json.loads(open(f"runs/{key}.json").read().strip().splitlines()[-1])
    probe = "-" if r.get("probe_r2") is None else f"{r['probe_r2']:.2f}"
    print(f"{name:8} {r['step']:>7} {r['return_mean']:>12.2f} {r['return_std']:>11.2f} {probe:>9} {r['wall_s']:>8.0f}")
print("\nreturn: the mean over 20 evaluation episodes (-50 standing still, about -39 the best without knowing the")
print("goal, about -4 knowing it). oracle: SAC shown the goal. probe_r2: how well the goal can be read off")
print("LC-SAC's contexts (1 = exactly). Runs: runs/quickstart-{lcsac,sac,oracle} (eval.csv, train.csv, tb/)")
PY
