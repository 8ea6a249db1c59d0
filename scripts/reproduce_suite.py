"""Reproduce the README's results table: run every grid of the hidden-task suite (it resumes), gather
their evaluations into docs/results/suite.csv, and regenerate the table and figure (`lcsac report`).

    python scripts/reproduce_suite.py [--out results] [--scale 1.0] [--workers 2]

At full scale this is days of one 2-core machine (the cheetah and Meta-World rows are 150k-300k steps);
`--scale 0.02` runs every row briefly, to see that the pipeline works. The table then reads the grids'
own runs: LC-SAC with today's defaults, SAC, the oracle, SAC + history and rsac, as each grid names them
(the table's *rsac (old)* column, the first rsac, is not rerun: that version is gone).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from lcsac.experiments.report import RETIRED, SUITE_VARIANTS, read_table, report, tidy_rows, write_table

ROOT = Path(__file__).resolve().parents[1]
# grid file -> {env directory: the table's env}
GRIDS = {
    "pointgoal.yaml": {"lcsac_PointGoal-v0": "PointGoal"},
    "suite/point.yaml": {"lcsac_PointDynamics-v0": "PointDynamics",
                         "lcsac_PointDynamics-v0_every=25": "PointDynamics, every 25 steps"},
    "suite/reach_fixed.yaml": {"metaworld_reach-v3-10_object=fixed": "reach, object fixed"},
    "suite/cheetah_vel.yaml": {"metarl_cheetah-vel-v5": "cheetah-vel"},
    "suite/cheetah_dynamics.yaml": {"nonstationary_HalfCheetah-v5_params=gear_scale=0.1_1":
                                    "HalfCheetah, motors weakened"},
    "suite/mujoco_plain.yaml": {"HalfCheetah-v5": "HalfCheetah-v5", "Hopper-v5": "Hopper-v5"},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=ROOT / "results")
    parser.add_argument("--scale", type=float, default=1.0)
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args()
    table = ROOT / "docs" / "results" / "suite.csv"
    rows = [r for r in read_table(table) if r["algorithm"] in RETIRED] if table.exists() else []
    for grid, envs in GRIDS.items():
        results = args.out / Path(grid).stem
        command = [sys.executable, "-m", "lcsac.cli", "run", str(ROOT / "experiments" / grid), "--out", str(results),
                   "--scale", str(args.scale), *(["--workers", str(args.workers)] if args.workers else [])]
        subprocess.run(command, check=True)
        rows += tidy_rows(results, SUITE_VARIANTS, envs)
    write_table(table, rows)
    for name in report(ROOT, check=False):
        print(f"reproduce: {name} regenerated")


if __name__ == "__main__":
    main()
