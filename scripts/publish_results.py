"""Publish a results directory as a tidy table: every evaluation of its complete runs, one row each
(env, algorithm = the grid's variant, seed, step, metric, value), into docs/results/tables/NAME.csv.

    python scripts/publish_results.py results/suite_point suite-point

Runs still partial or failed are left out (and said so), so that every published curve reached its last
step; `--partial` keeps the partial ones, for a long run carried across sittings (its curve so far).
With `--suite ENV_DIR=ROW` (repeatable) the complete runs of the variants named by `--variant` also
replace those cells' rows in docs/results/suite.csv, the README's table (ROW: the table's env, after the
last "=", e.g. `lcsac_PointDynamics-v0_every=25=PointDynamics, every 25 steps`).
With `--merge` only the published runs' rows are replaced, in both tables, and the others kept: a grid's
runs trained in several results directories, or a table that holds runs whose directories are gone.
`lcsac report` then regenerates the tables and figures that read them.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

from lcsac.experiments.plotting import run_dirs
from lcsac.experiments.report import SUITE_VARIANTS, read_table, tidy_rows, write_table

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", type=Path)
    parser.add_argument("name", help="the table's name: docs/results/tables/NAME.csv")
    parser.add_argument("--partial", action="store_true", help="keep runs still in progress (not failed ones)")
    parser.add_argument("--suite", action="append", default=[], metavar="ENV_DIR=ROW",
                        help="put this env's complete runs into the suite table as row ROW")
    parser.add_argument("--variant", action="append", default=[], help="the variants --suite puts in")
    parser.add_argument("--merge", action="store_true",
                        help="replace only these runs' rows (env, algorithm, seed), in the table and in the suite "
                             "cells, and keep the others: runs of one grid trained in several results directories")
    args = parser.parse_args()
    suite = dict(item.rsplit("=", 1) for item in args.suite)  # env directories hold "=" themselves
    unknown = [v for v in args.variant if v not in SUITE_VARIANTS]
    if unknown or bool(suite) != bool(args.variant):
        parser.error(f"--suite needs --variant, one of {', '.join(SUITE_VARIANTS)} (got {unknown or 'none'})")
    done = set()  # (env, variant, seed) of the complete runs
    with tempfile.TemporaryDirectory() as tmp:  # the runs' eval.csv, in the same layout
        for env, variant, run in run_dirs(args.results):
            meta = run / "checkpoint" / "meta.json"
            if meta.exists() and json.loads(meta.read_text()).get("complete"):
                done.add((env, variant, int(run.name.removeprefix("seed"))))
            elif not args.partial:
                print(f"publish: leaving out {env}/{variant}/{run.name} (not complete)", file=sys.stderr)
                continue
            (Path(tmp) / env / variant / run.name).mkdir(parents=True)
            shutil.copy(run / "eval.csv", Path(tmp) / env / variant / run.name / "eval.csv")
        variants = {variant for _, variant, _ in run_dirs(Path(tmp))}
        rows = tidy_rows(Path(tmp), {v: v for v in variants})
    cells = [{**r, "env": suite[r["env"]], "algorithm": SUITE_VARIANTS[r["algorithm"]]} for r in rows
             if r["env"] in suite and r["algorithm"] in args.variant and (r["env"], r["algorithm"], r["seed"]) in done]
    out = ROOT / "docs" / "results" / "tables" / f"{args.name}.csv"
    kept = _others(out, rows) if args.merge and out.exists() else []
    write_table(out, kept + rows)
    print(f"publish: {len(rows)} rows to {out.relative_to(ROOT)}" + (f" beside {len(kept)} kept" if kept else ""))
    missing = sorted(set(suite.values()) - {r["env"] for r in cells})
    if missing:
        sys.exit(f"publish: no complete {'/'.join(args.variant)} run for the suite rows {missing}; "
                 "suite.csv left as it was")
    if cells:
        table = ROOT / "docs" / "results" / "suite.csv"
        replaced = {(r["env"], r["algorithm"]) for r in cells}
        kept = _others(table, cells, ("env", "algorithm", "seed") if args.merge else ("env", "algorithm"))
        write_table(table, kept + cells)
        print(f"publish: suite.csv cells {sorted(replaced)} from {len(cells)} rows")


def _others(table: Path, rows: list[dict], fields: tuple[str, ...] = ("env", "algorithm", "seed")) -> list[dict]:
    """The rows of `table` whose `fields` match none of `rows`' (by default: none of their runs)."""
    taken = {tuple(r[f] for f in fields) for r in rows}
    return [r for r in read_table(table) if tuple(r[f] for f in fields) not in taken]


if __name__ == "__main__":
    main()
