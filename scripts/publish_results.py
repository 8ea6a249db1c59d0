"""Publish a results directory as a tidy table: every evaluation of its complete runs, one row each
(env, algorithm = the grid's variant, seed, step, metric, value), into docs/results/tables/NAME.csv.

    python scripts/publish_results.py results/suite_point suite-point

Runs still partial or failed are left out (and said so), so that every published curve reached its last
step. `lcsac report` then regenerates the tables and figures that read it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

from lcsac.experiments.plotting import run_dirs
from lcsac.experiments.report import tidy_rows, write_table

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", type=Path)
    parser.add_argument("name", help="the table's name: docs/results/tables/NAME.csv")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:  # the complete runs' eval.csv, in the same layout
        for env, variant, run in run_dirs(args.results):
            meta = run / "checkpoint" / "meta.json"
            if not (meta.exists() and json.loads(meta.read_text()).get("complete")):
                print(f"publish: leaving out {env}/{variant}/{run.name} (not complete)", file=sys.stderr)
                continue
            (Path(tmp) / env / variant / run.name).mkdir(parents=True)
            shutil.copy(run / "eval.csv", Path(tmp) / env / variant / run.name / "eval.csv")
        variants = {variant for _, variant, _ in run_dirs(Path(tmp))}
        rows = tidy_rows(Path(tmp), {v: v for v in variants})
    out = ROOT / "docs" / "results" / "tables" / f"{args.name}.csv"
    write_table(out, rows)
    print(f"publish: {len(rows)} rows to {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
