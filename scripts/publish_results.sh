#!/usr/bin/env bash
# Copy a results directory's complete runs, their small files only (each run's config.yaml, eval.csv,
# train.csv, probe.json, and the 40-episode readings final40.json, swap40.json, heldout.json that
# `lcsac eval RUN --episodes 40 --out RUN/NAME.json` writes; no checkpoints), and experiment.yaml under
# docs/results/..., then summarize there. With STUDY=path/to/study.yaml in the environment, experiment.yaml
# is that file with its comments (and `scale: 1.0`) instead of the grid's record of it.
# Runs still partial or failed are left out (and said so), so every published curve reached its last step.
#   bash scripts/publish_results.sh results/suite_point docs/results/suite/runs [lcsac summarize options]
set -euo pipefail
src=${1:?results directory}; dest=${2:?destination}; shift 2
mkdir -p "$dest"
if [ -n "${STUDY:-}" ]; then
  { cat "$STUDY"; echo "scale: 1.0"; } > "$dest/experiment.yaml"
elif [ -f "$src/experiment.yaml" ]; then
  cp "$src/experiment.yaml" "$dest/"
fi
for run in "$src"/*/*/seed*/; do
  rel=${run#"$src"/}
  if ! grep -qs '"complete": true' "$run/checkpoint/meta.json"; then
    echo "publish: leaving out $rel (not complete)" >&2
    continue
  fi
  mkdir -p "$dest/$rel"
  for f in config.yaml eval.csv train.csv probe.json final40.json swap40.json heldout.json; do
    if [ -f "$run/$f" ]; then cp "$run/$f" "$dest/$rel/$f"; fi
  done
done
lcsac summarize "$dest" "$@"
