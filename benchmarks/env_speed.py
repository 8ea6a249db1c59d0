"""Steps per second of one id of every environment family next to the raw environment underneath.

    python benchmarks/env_speed.py [--steps N]

The wrappers' overhead (the last column) should stay under 5 %.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from lcsac import envs
from lcsac.envs.point_goal import PointGoalEnv


def steps_per_second(env: gym.Env, steps: int) -> float:
    """One timing of `steps` random steps (resetting at episode ends)."""
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, *env.action_space.shape))
    actions = actions.astype(env.action_space.dtype)
    env.reset(seed=0)
    start = time.perf_counter()
    for action in actions:
        *_, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)


def raw_metaworld(task: str) -> gym.Env:
    """The Meta-World env itself with one fixed task (what `metaworld/...` wraps)."""
    import metaworld

    ml1 = metaworld.ML1(f"{task}-v3", seed=0)
    env = ml1.train_classes[f"{task}-v3"]()
    env.set_task(ml1.train_tasks[0])
    env.max_path_length = 10**9  # our wrapper truncates at 500; keep the raw env going as long
    return gym.wrappers.TimeLimit(env, 500)


CASES = [  # (id through lcsac.envs.make, the environment it wraps, steps); MuJoCo: gymnasium.make's own
    ("lcsac/PointGoal-v0", lambda: PointGoalEnv(), 100_000),
    ("mujoco/HalfCheetah-v5", lambda: gym.make("HalfCheetah-v5"), 20_000),
    # scale=1:1 draws factors of exactly 1: the same physics as the raw env, so only the wrapper's cost shows
    ("nonstationary/HalfCheetah-v5?scale=1:1", lambda: gym.make("HalfCheetah-v5"), 20_000),
    ("nonstationary/HalfCheetah-v5?scale=1:1&every=200", lambda: gym.make("HalfCheetah-v5"), 20_000),
    ("nonstationary/HalfCheetah-v5", lambda: gym.make("HalfCheetah-v5"), 20_000),
    ("nonstationary/HalfCheetah-v5?every=200", lambda: gym.make("HalfCheetah-v5"), 20_000),
    ("metarl/cheetah-vel-v5", lambda: gym.make("HalfCheetah-v5"), 20_000),
    ("metaworld/push-v3-10", lambda: raw_metaworld("push"), 5_000),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scale", type=float, default=1.0, help="multiply every step count")
    parser.add_argument("--rounds", type=int, default=5, help="alternating timing rounds per environment")
    args = parser.parse_args()
    print(f"{'environment id':42} {'lcsac steps/s':>14} {'raw steps/s':>12} {'overhead':>9}")
    for env_id, raw, steps in CASES:
        n = max(100, int(steps * args.scale))
        # Alternate raw and wrapped rounds; the best of each absorbs noise from the machine.
        raw_env, wrapped_env = raw(), envs.make(env_id)
        raw_rate = wrapped_rate = 0.0
        for _ in range(args.rounds):
            raw_rate = max(raw_rate, steps_per_second(raw_env, n))
            wrapped_rate = max(wrapped_rate, steps_per_second(wrapped_env, n))
        print(f"{env_id:42} {wrapped_rate:>14,.0f} {raw_rate:>12,.0f} {1 - wrapped_rate / raw_rate:>9.1%}")


if __name__ == "__main__":
    main()
