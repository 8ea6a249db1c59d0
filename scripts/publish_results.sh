#!/usr/bin/env bash
# Copy a results directory's complete runs, their small files only (each run's config.yaml, eval.csv,
# train.csv, probe.json, heldout.json from `lcsac eval RUN --out RUN/heldout.json`; no checkpoints), and
# experiment.yaml under docs/results/..., then summarize there.
# Runs still partial or failed are left out (and said so), so every published curve reached its last step.
#   bash scripts/publish_results.sh results/suite_point docs/results/suite/runs [lcsac summarize options]
set -euo pipefail
src=${1:?results directory}; dest=${2:?destination}; shift 2
mkdir -p "$dest"
if [ -f "$src/experiment.yaml" ]; then cp "$src/experiment.yaml" "$dest/"; fi
for run in "$src"/*/*/seed*/; do
  rel=${run#"$src"/}
  if ! grep -qs '"complete": true' "$run/checkpoint/meta.json"; then
    echo "publish: leaving out $rel (not complete)" >&2
    continue
  fi
  mkdir -p "$dest/$rel"
  for f in config.yaml eval.csv train.csv probe.json heldout.json; do
    if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/$rel/$f"; fi
  done
done
lcsac summarize "$dest" "$@"
