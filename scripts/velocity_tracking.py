"""Does a cheetah-vel agent run at the velocity it is asked for? Per evaluation episode, the hidden target
against the mean forward velocity the agent reached, and their least-squares slope.

    python scripts/velocity_tracking.py RUN [RUN ...] [--episodes 20]

A slope near 1 is an agent that reads the hidden target (the oracle sees it); near 0, one that runs at
one speed whatever it is asked (memoryless SAC's best guess, or a context the policy does not use). A high
correlation with a small slope is an agent that has read the target but not yet learned to run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from lcsac import Trainer
from lcsac.evaluation import rollout


def tracking(run: Path, episodes: int) -> dict:
    """Targets, mean velocities, their slope and correlation, and the return over `episodes` episodes of the
    run's policy on its own evaluation env."""
    model = Trainer.load(run)
    played = rollout.run_episodes(model.policy(), model.eval_env, episodes)
    if not played[0].tasks or "x_velocity" not in played[0].infos[-1]:
        raise SystemExit(f"{run}: not a target-velocity task (no hidden task or no x_velocity in info)")
    target = np.array([e.tasks[0][0] for e in played])
    velocity = np.array([np.mean([info["x_velocity"] for info in e.infos[1:]]) for e in played])
    return {"run": str(run), "step": model.step, "return": float(np.mean([e.total for e in played])),
            "slope": float(np.polyfit(target, velocity, 1)[0]), "corr": float(np.corrcoef(target, velocity)[0, 1]),
            "error": float(np.mean(np.abs(velocity - target))), "target": target, "velocity": velocity}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    print("run | step | return | slope | corr | mean abs(velocity - target)")
    for run in args.runs:
        t = tracking(run, args.episodes)
        print(f"{t['run']} | {t['step']} | {t['return']:.1f} | {t['slope']:.2f} | {t['corr']:.2f} | {t['error']:.2f}")


if __name__ == "__main__":
    main()
