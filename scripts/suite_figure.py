"""The suite at a glance: one panel per hidden-task row, the learning curves of the oracle, SAC, SAC +
history, rsac and LC-SAC with today's defaults, from the published runs (the README's suite figure).

    python scripts/suite_figure.py [--out docs/results/suite/today.png]

Today's LC-SAC runs sit in the screen that made its last default (`bootstrap-start`, screen 15); the
references (the oracle, SAC and the peers) in each row's suite directory. Mean ± ½ std over seeds, on the
steps every seed reached (rsac's cheetah-vel seeds stopped at 220k).
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

from lcsac import figures
from lcsac.experiments.plotting import Curve, collect, plot

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
SCREEN = RESULTS / "screens"
# (panel, env directory, metric, the references' directory, today's LC-SAC's directory)
ROWS = [
    ("PointGoal: a hidden goal", "lcsac_PointGoal-v0", "return", RESULTS / "pointgoal/runs",
     SCREEN / "bootstrap_points"),
    ("PointDynamics: hidden dynamics", "lcsac_PointDynamics-v0", "return", RESULTS / "suite/runs",
     SCREEN / "bootstrap_points"),
    ("PointDynamics, redrawn every 25 steps", "lcsac_PointDynamics-v0_every=25", "return",
     RESULTS / "suite/runs", SCREEN / "bootstrap_points"),
    ("reach, object fixed: a hidden goal", "metaworld_reach-v3-10_object=fixed", "success",
     RESULTS / "suite/reach", SCREEN / "bootstrap_reach"),
    ("cheetah-vel: a hidden target velocity", "metarl_cheetah-vel-v5", "return", RESULTS / "suite/cheetah_vel",
     SCREEN / "critic_gradient_vel"),
    ("HalfCheetah, each motor weakened", "nonstationary_HalfCheetah-v5_params=gear_scale=0.1_1", "return",
     RESULTS / "suite/cheetah_gear", SCREEN / "bootstrap_gear"),
]
REFERENCES = {"oracle": "oracle (task revealed)", "SAC": "SAC", "SAC-history-3": "SAC + history 3",
              "rsac": "rsac"}
TODAY = ("bootstrap-start", "LC-SAC")  # the variant of today's defaults, and its label
read = functools.cache(collect)  # rows share directories (three rows read bootstrap_points): read each once


def row_curves(env: str, metric: str, references: Path, today: Path) -> dict[str, Curve]:
    """{label: Curve} of one row: the references' variants under REFERENCES' labels (their own LC-SAC,
    an older default, left out), then today's LC-SAC; a variant with no runs is left out."""
    found = read(references, metric).get(env, {})
    curves = {label: found[name] for name, label in REFERENCES.items() if name in found}
    own = read(today, metric).get(env, {})
    if TODAY[0] in own:
        curves[TODAY[1]] = own[TODAY[0]]
    return curves


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=RESULTS / "suite" / "today.png")
    args = parser.parse_args()
    panels = {title: row_curves(env, metric, references, today)
              for title, env, metric, references, today in ROWS}
    metrics = {title: metric for title, _, metric, _, _ in ROWS}
    fig = plot(panels, metrics, title="The hidden-task suite: LC-SAC with today's defaults against its references")
    print(f"figure: {figures.save(fig, args.out, dpi=110)}")


if __name__ == "__main__":
    main()
