"""Evaluation by the paper's protocol: deterministic (mean) action, c = mu, a fresh history per episode,
on an environment object separate from the training one; success rate where `info` reports `success`,
and the context probe (`probe_r2`, lcsac.probe) where the env reports its hidden task."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from lcsac import envs
from lcsac.agent import Agent
from lcsac.config import Config, ConfigError
from lcsac.context import ContextHistory
from lcsac.encoder import ContextEncoder
from lcsac.probe import probe_r2


def make_eval_env(config: Config, env_id: str | None = None) -> gym.Env:
    """A run's evaluation environment: an object of its own on its own seeded streams (reset seed
    `seed + 1_000_003`, action space `seed + 1`), independent of training; on `env_id` where given
    (another id with the same spaces), else on the run's env."""
    env = envs.make_for_run(env_id or config.env, config.max_episode_steps, config.history_length)
    env.action_space.seed(config.seed + 1)
    env.reset(seed=config.seed + 1_000_003)
    return env


@dataclass
class ContextSamples:
    """The contexts acted with from each episode's 2nd step on, with the hidden task then in force."""

    contexts: list[np.ndarray] = field(default_factory=list)
    tasks: list[np.ndarray] = field(default_factory=list)
    episodes: list[int] = field(default_factory=list)
    # With `floor`: a frozen random encoder of the same shape fed the same transitions, and its contexts
    floor: ContextEncoder | None = None
    floor_contexts: list[np.ndarray] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.array(self.contexts), np.array(self.tasks), np.array(self.episodes)

    def floor_r2(self) -> float | None:
        """The probe of the random encoder's contexts on the same steps: what a context gives away without
        any training (on cheetah-vel a single (s, r) pair names the target velocity)."""
        if not self.floor_contexts:
            return None
        r2 = probe_r2(np.array(self.floor_contexts), np.array(self.tasks), np.array(self.episodes))
        return None if r2 is None else round(r2, 4)


def evaluate(agent: Agent, env: gym.Env, episodes: int, samples: ContextSamples | None = None,
             record: list[list[np.ndarray]] | None = None, act_with: list[list[np.ndarray]] | None = None
             ) -> dict[str, float | None]:
    """Mean and std of the episode return over `episodes`; `success_mean` is None if the env has none,
    `probe_r2` is None without a context or a hidden task. `samples` (optional) receives the contexts.
    `record` (optional) receives each episode's contexts step by step; with `act_with` (such a list)
    episode i acts with `act_with[i]`'s contexts instead of its own (its last one past its end).

    `agent` needs only `history(training)` and `act(obs, context, deterministic)` (the SB3 baselines
    pass an adapter with no context)."""
    returns, successes = [], []
    samples = samples if samples is not None else ContextSamples()
    for episode in range(episodes):
        obs, info = env.reset()
        history = agent.history(training=False)
        context = history.reset() if history is not None else np.zeros(0, np.float32)
        own = []
        floor = None
        if samples.floor is not None:  # the same protocol as the agent's own context (or episode mode)
            mode = agent.config.context_mode if agent.config.uses_context else "episode"
            floor = ContextHistory(samples.floor, agent.config.window, mode)
            floor_context = floor.reset()
        total, success, done, t = 0.0, None, False, 0
        while not done:
            if t >= 1 and floor is not None and "hidden_task" in info:
                samples.floor_contexts.append(floor_context)
            if t >= 1 and (context.size or floor is not None) and "hidden_task" in info:
                samples.contexts.append(context)
                samples.tasks.append(np.ravel(info["hidden_task"]).astype(np.float32))
                samples.episodes.append(episode)
            own.append(context)
            acted = context if act_with is None else act_with[episode][min(t, len(act_with[episode]) - 1)]
            act = agent.act(obs, acted, deterministic=True)
            next_obs, rew, terminated, truncated, info = env.step(act)
            total += float(rew)
            if "success" in info:
                success = max(success or 0.0, float(info["success"]))
            if history is not None:
                context = history.push(obs, act, float(rew))
            if floor is not None:
                floor_context = floor.push(obs, act, float(rew))
            obs, done, t = next_obs, terminated or truncated, t + 1
        returns.append(total)
        if record is not None:
            record.append(own)
        if success is not None:
            successes.append(success)
    r2 = probe_r2(*samples.arrays()) if samples.contexts and context.size else None
    return {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
            "success_mean": float(np.mean(successes)) if successes else None,
            "probe_r2": None if r2 is None else round(r2, 4)}


def context_use(agent: Agent, env: gym.Env, episodes: int) -> dict:
    """Whether the policy acts on its context (`lcsac eval --swap-contexts`): the evaluation over `episodes`,
    then as many more in which each episode acts, step by step, with the contexts that another episode of
    the first pass computed (another hidden task, in general) instead of its own. A policy that ignores its
    context, or whose context is dead, loses nothing; one that acts on a context carrying the task loses
    what acting on the wrong task costs. The probe says whether the context carries the task; this, whether
    the policy uses it."""
    if agent.history(training=False) is None:
        raise ConfigError("--swap-contexts: this run acts without a context (SAC): there is nothing to swap")
    if episodes < 2:
        raise ConfigError(f"--episodes={episodes}: swapping contexts between episodes needs at least 2")
    record: list[list[np.ndarray]] = []
    own = evaluate(agent, env, episodes, record=record)
    swapped = evaluate(agent, env, episodes, act_with=record[1:] + record[:1])  # episode i: i + 1's contexts
    return {**own, "swapped": {k: swapped[k] for k in ("return_mean", "return_std", "success_mean")}}

