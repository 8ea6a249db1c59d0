"""Evaluation by the paper's protocol: deterministic (mean) action, c = mu, a fresh history per episode,
on an environment object separate from the training one; success rate where `info` reports `success`."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from lcsac.agent import Agent


def evaluate(agent: Agent, env: gym.Env, episodes: int) -> dict[str, float | None]:
    """Mean and std of the episode return over `episodes`; `success_mean` is None if the env has none.

    `agent` needs only `history(training)` and `act(obs, context, deterministic)` (the SB3 baselines
    pass an adapter with no context)."""
    returns, successes = [], []
    for _ in range(episodes):
        obs, _ = env.reset()
        history = agent.history(training=False)
        context = history.reset() if history is not None else np.zeros(0, np.float32)
        total, success, done = 0.0, None, False
        while not done:
            act = agent.act(obs, context, deterministic=True)
            next_obs, rew, terminated, truncated, info = env.step(act)
            total += float(rew)
            if "success" in info:
                success = max(success or 0.0, float(info["success"]))
            if history is not None:
                context = history.push(obs, act, float(rew))
            obs, done = next_obs, terminated or truncated
        returns.append(total)
        if success is not None:
            successes.append(success)
    return {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
            "success_mean": float(np.mean(successes)) if successes else None}
