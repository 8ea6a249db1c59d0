"""Steps per second of lcsac/PointGoal-v0, raw and through gymnasium.make's wrappers.

    python benchmarks/point_goal_speed.py [--steps N]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from lcsac.envs import POINT_GOAL_ID, PointGoalEnv


def steps_per_second(env: gym.Env, steps: int) -> float:
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, 2)).astype(np.float32)
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=200_000)
    args = parser.parse_args()
    raw = steps_per_second(PointGoalEnv(), args.steps)
    made = steps_per_second(gym.make(POINT_GOAL_ID), args.steps)
    print(f"{'environment':36} {'steps/s':>10}")
    print(f"{'PointGoalEnv (raw)':36} {raw:>10,.0f}")
    print(f"{'gymnasium.make(lcsac/PointGoal-v0)':36} {made:>10,.0f}   ({made / raw:.2f}x raw)")


if __name__ == "__main__":
    main()
