"""Where a finished run's wall time went, read off its own logs: plain steps, encoder bursts, evaluation.

    python scripts/run_cost.py RUN [RUN ...] [--baseline SAC_RUN]

train.csv has a row every `Config.log_every` steps whose `steps_per_s` is cumulative (env steps over the run's
wall seconds so far), so row i's interval took step_i / sps_i − step_(i−1) / sps_(i−1) seconds. The trainer
runs an encoder burst (and its refresh of D_rl) at every `context_update_every`-th step before that step's
row is written, and evaluates after it, so an evaluation's time lands in the next row. A *plain* row holds
neither, and is past `update_start` and the warm-up burst; each other kind's excess over the plain median
is what that kind cost. Checkpoints fall in whichever row they happen in (noise on a few rows).

With `--baseline`, every run's figures are also given against that run's (a SAC run of the same env,
ideally run side by side: only figures taken side by side compare).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lcsac.config import ALGORITHMS, Config
from lcsac.experiments.plotting import read_eval
from lcsac.training import run_dir as run_files


def row_seconds(train_csv: Path) -> tuple[np.ndarray, np.ndarray]:
    """(step, seconds) of every train.csv row's interval."""
    steps, steps_per_s = read_eval(train_csv, "steps_per_s")
    return steps, np.diff(steps / steps_per_s, prepend=0.0)


def breakdown(run: Path) -> dict:
    """Seconds per part of one run (and the plain rows' median per 1000 steps)."""
    missing = [name for name in (run_files.CONFIG, run_files.TRAIN, run_files.EVAL) if not (run / name).exists()]
    if missing:
        raise SystemExit(f"{run}: no {', '.join(missing)} (not a run directory written by lcsac train?)")
    config = Config.from_yaml(run / run_files.CONFIG)
    steps, seconds = row_seconds(run / run_files.TRAIN)
    every = config.log_every
    after_eval = np.isin(steps - every, read_eval(run / run_files.EVAL, "step")[0])
    encoder_bursts = hasattr(ALGORITHMS[config.algo], "encoder_burst")  # LC-SAC trains its encoder in bursts
    bursts = (steps % config.context_update_every == 0) & encoder_bursts & (steps > config.update_start)
    start = steps <= config.update_start + every  # random acting, then the row of the warm-up burst
    plain = ~(after_eval | bursts | start)
    median = float(np.median(seconds[plain]))
    excess = seconds - median  # what a row took beyond a plain one
    return {"run": str(run), "steps": int(steps[-1]), "total": float(seconds.sum()),
            "plain_per_1000": median * 1000 / every, "n_bursts": int(bursts.sum()),
            "bursts": float(excess[bursts & ~after_eval].sum()),  # a row with both is left in neither
            "evaluation": float(excess[after_eval & ~bursts & ~start].sum()),  # step 0's is in the start
            "start": float(seconds[start].sum())}


def table(parts: list[dict], baseline: dict | None) -> str:
    head = ["run", "steps", "wall s", "plain s / 1000 steps", "bursts s (share)", "evaluation s", "start s"]
    if baseline:
        head += ["wall × baseline", "plain × baseline"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for p in parts:
        cells = [p["run"], f"{p['steps']:,}", f"{p['total']:.0f}", f"{p['plain_per_1000']:.2f}",
                 f"{p['bursts']:.0f} ({p['n_bursts']}, {100 * p['bursts'] / p['total']:.0f} %)",
                 f"{p['evaluation']:.0f}", f"{p['start']:.0f}"]
        if baseline:
            cells += [f"{p['total'] / baseline['total']:.2f}",
                      f"{p['plain_per_1000'] / baseline['plain_per_1000']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--baseline", type=Path, help="a run to give every figure against (SAC, side by side)")
    args = parser.parse_args()
    baseline = breakdown(args.baseline) if args.baseline else None
    parts = [breakdown(run) for run in args.runs]
    print(table(([baseline] if baseline else []) + parts, baseline))


if __name__ == "__main__":
    main()
