"""Evaluation by the paper's protocol: deterministic (mean) action, c = mu, a fresh history per episode,
on an environment object separate from the training one; success rate where `info` reports `success`,
and the context probe (`probe_r2`, lcsac.probe) where the env reports its hidden task."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from lcsac import envs
from lcsac.algorithms.base import Algorithm
from lcsac.config import Config, ConfigError
from lcsac.context.encoder import ContextEncoder
from lcsac.context.probe import probe_r2

EVAL_RESET_OFFSET = 1_000_003  # an evaluation env's first reset seed is the run's seed plus this


def eval_reset_seed(config: Config) -> int:
    return config.seed + EVAL_RESET_OFFSET


def make_eval_env(config: Config, env_id: str | None = None) -> gym.Env:
    """A run's evaluation environment: an object of its own on its own seeded streams (reset seed
    `seed + 1_000_003`, action space `seed + 1`), independent of training; on `env_id` where given
    (another id with the same spaces), else on the run's env."""
    env = envs.make(env_id or config.env, config.max_episode_steps)
    env.action_space.seed(config.seed + 1)
    env.reset(seed=eval_reset_seed(config))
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


@dataclass
class EpisodeRecord:
    """What `evaluate` can keep of each episode: the contexts computed step by step, and the return."""

    contexts: list[list[np.ndarray]] = field(default_factory=list)
    returns: list[float] = field(default_factory=list)


def evaluate(agent: Algorithm, env: gym.Env, episodes: int, samples: ContextSamples | None = None,
             record: EpisodeRecord | None = None, act_with: list[list[np.ndarray]] | None = None
             ) -> dict[str, float | None]:
    """Mean and std of the episode return over `episodes`; `success_mean` is None if the env has none,
    `probe_r2` is None without a context or a hidden task. `samples` (optional) receives the contexts.
    `record` (optional) keeps each episode's contexts and return; with `act_with` (a list like
    `record.contexts`) episode i acts with `act_with[i]`'s contexts instead of its own (the last past its end).

    `agent` needs only `history(training)` and `act(obs, context, deterministic)` (the SB3 baselines
    pass an adapter with no context)."""
    probed = False
    returns, successes = [], []
    samples = samples if samples is not None else ContextSamples()
    for episode in range(episodes):
        obs, info = env.reset()
        history = agent.history(training=False)
        context, probed = history.reset(), history.probed
        own = []
        floor = None
        if samples.floor is not None:  # the same protocol as the agent's own context (or episode mode)
            floor = history.like(samples.floor)
            floor_context = floor.reset()
        total, success, done, t = 0.0, None, False, 0
        while not done:
            if t >= 1 and floor is not None and "hidden_task" in info:
                samples.floor_contexts.append(floor_context)
            if t >= 1 and (probed or floor is not None) and "hidden_task" in info:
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
            context = history.push(obs, act, float(rew))
            if floor is not None:
                floor_context = floor.push(obs, act, float(rew))
            obs, done, t = next_obs, terminated or truncated, t + 1
        returns.append(total)
        if record is not None:
            record.contexts.append(own)
            record.returns.append(total)
        if success is not None:
            successes.append(success)
    r2 = probe_r2(*samples.arrays()) if samples.contexts and probed else None
    return {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
            "success_mean": float(np.mean(successes)) if successes else None,
            "probe_r2": None if r2 is None else round(r2, 4)}


def context_use(agent: Algorithm, env: gym.Env, episodes: int, reset_seed: int) -> dict:
    """Whether the policy acts on its context (`lcsac eval --swap-contexts`): `episodes` evaluated as
    usual, then the same episodes again (the env reset with `reset_seed` before each pass, so the same
    tasks in the same order) with each acting, step by step, on the contexts that the next episode of the
    first pass computed (another hidden task, in general) instead of its own. The loss is paired episode
    by episode: a policy that ignores its context, or whose context is dead, loses exactly nothing; one that
    acts on a context carrying the task loses what acting on the wrong task costs. The probe says whether
    the context carries the task; this, whether the policy uses it."""
    if agent.history(training=False).reset().size == 0:
        raise ConfigError("--swap-contexts: this run acts without a context (SAC): there is nothing to swap")
    if episodes < 2:
        raise ConfigError(f"--episodes={episodes}: swapping contexts between episodes needs at least 2")
    own, swapped = EpisodeRecord(), EpisodeRecord()
    env.reset(seed=reset_seed)
    result = evaluate(agent, env, episodes, record=own)
    env.reset(seed=reset_seed)
    other = evaluate(agent, env, episodes, record=swapped, act_with=own.contexts[1:] + own.contexts[:1])
    loss = np.array(own.returns) - np.array(swapped.returns)
    return {**result, "swapped": {k: other[k] for k in ("return_mean", "return_std", "success_mean")},
            "swap_loss_mean": float(loss.mean()), "swap_loss_se": float(loss.std(ddof=1) / np.sqrt(len(loss)))}
