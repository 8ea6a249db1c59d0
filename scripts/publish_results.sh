#!/usr/bin/env bash
# Copy a results directory's small files (experiment.yaml; each run's config.yaml, eval.csv, train.csv,
# probe.json, failed.json) under docs/results/..., without checkpoints, and summarize the copy there.
#   bash scripts/publish_results.sh results/suite_point docs/results/suite/runs [lcsac summarize options]
set -euo pipefail
src=${1:?results directory}; dest=${2:?destination}; shift 2
mkdir -p "$dest"
find "$dest" -name failed.json -delete  # a retried run is failed no more
[ -f "$src/experiment.yaml" ] && cp "$src/experiment.yaml" "$dest/"
(cd "$src" && find . -mindepth 4 -maxdepth 4 \( -name config.yaml -o -name eval.csv -o -name train.csv \
    -o -name probe.json -o -name failed.json \) -print0) | while IFS= read -r -d '' f; do
  mkdir -p "$dest/$(dirname "$f")"
  cp "$src/$f" "$dest/$f"
done
lcsac summarize "$dest" "$@"
