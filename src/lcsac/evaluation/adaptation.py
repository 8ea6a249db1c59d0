"""How fast an agent adapts: its reward at each step after a hidden change, and the steps it takes to act
like the oracle.

A change is a step whose hidden task (`info["hidden_task"]`, the task in force at that step) differs from
the step before's; an episode's first step counts as one. Every agent runs the same seeded episodes
(`reset(seed=seed + i)`), so that its changes fall where every other agent's do (`paired` checks it). The
rewards after each change, aligned at 0, give a curve per agent; the adaptation time is the first step k
after a change from which the agent's mean reward closes `share` of the gap from SAC's curve to the
oracle's and keeps it for `hold` steps. Steps where the oracle is no better than SAC (no gap to close)
count as closed where the agent is as good as the oracle. Its spread over episodes comes from resampling
the paired episodes (`interval`): a gap small against the per-step noise shows as a wide range.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from lcsac.evaluation.policy import Policy

KINDS = ("start", "within")  # a change at an episode's start, or within an episode
SHARE, HOLD = 0.9, 5
RESAMPLES, LEVEL = 200, 0.9  # bootstrap resamples of the episodes, and the central share of their times


@dataclass
class Trace:
    """One episode: the reward of every step and the hidden task in force at it."""
    rewards: np.ndarray  # [T]
    tasks: np.ndarray  # [T, d]

    def changes(self) -> list[int]:
        """The steps where a new task is in force: 0, then every step whose task differs from the last's."""
        moved = np.any(~np.isclose(self.tasks[1:], self.tasks[:-1], rtol=0, atol=1e-6), axis=1)
        return [0, *(np.flatnonzero(moved) + 1).tolist()]


def run_episodes(policy: Policy, env: gym.Env, episodes: int, seed: int) -> list[Trace]:
    """`episodes` episodes of `policy` (deterministic, as evaluated), episode i reset with `seed + i`."""
    traces = []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        if "hidden_task" not in info:
            raise ValueError("the env reports no info['hidden_task']: it has no hidden change to adapt to")
        policy.reset(obs)
        rewards, tasks, done = [], [], False
        while not done:
            tasks.append(np.ravel(info["hidden_task"]).astype(np.float64))
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            rewards.append(float(reward))
            done = terminated or truncated
            if not done:
                policy.observe(reward, obs)
        traces.append(Trace(np.array(rewards), np.array(tasks)))
    return traces


def paired(a: list[Trace], b: list[Trace]) -> int | None:
    """The first episode whose hidden tasks differ between two agents' traces (None: all paired)."""
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        if x.tasks.shape != y.tasks.shape or not np.allclose(x.tasks, y.tasks, rtol=0, atol=1e-6):
            return i
    return None


def segments(traces: list[Trace]) -> dict[str, list[np.ndarray]]:
    """The rewards from each change to the next (or the episode's end), by kind of change."""
    out: dict[str, list[np.ndarray]] = {kind: [] for kind in KINDS}
    for trace in traces:
        marks = [*trace.changes(), len(trace.rewards)]
        for start, end in zip(marks[:-1], marks[1:], strict=True):
            out["start" if start == 0 else "within"].append(trace.rewards[start:end])
    return out


def mean_curve(parts: list[np.ndarray]) -> np.ndarray:
    """Mean reward at each step after the change, over the segments that reach it."""
    if not parts:
        return np.zeros(0)
    length = max(len(p) for p in parts)
    stacked = np.full((len(parts), length), np.nan)
    for row, part in zip(stacked, parts, strict=True):
        row[: len(part)] = part
    counts = np.sum(~np.isnan(stacked), axis=0)
    return np.nansum(stacked, axis=0) / counts


def adaptation_time(agent: np.ndarray, sac: np.ndarray, oracle: np.ndarray, share: float = SHARE,
                    hold: int = HOLD) -> int | None:
    """The first step k after a change from which `agent` closes `share` of the gap from `sac` to `oracle`
    at every step of k … k + hold - 1 (None: never, within the curves' common length). The clock runs
    at least until the gap first opens: while SAC's reward equals the oracle's (early steps of a reach,
    where every arm is still on its way) a match says nothing of what the agent has found out."""
    n = min(len(agent), len(sac), len(oracle))
    agent, sac, oracle = agent[:n], sac[:n], oracle[:n]
    gap = oracle - sac
    tol = 0.05 * max(float(np.max(np.abs(gap))) if n else 0.0, 1e-12)  # no gap: within 5 % of the largest
    closed = np.where(gap > tol, agent - sac >= share * gap, agent >= oracle - tol)
    opens = np.flatnonzero(gap > tol)
    for k in range(int(opens[0]) if len(opens) else 0, n - hold + 1):
        if closed[k:k + hold].all():
            return k
    return None


def settled_share(agent: np.ndarray, sac: np.ndarray, oracle: np.ndarray) -> float:
    """The share of the SAC-to-oracle gap `agent` closes over the second half of the curves (summed reward
    over SAC's, over the oracle's over SAC's): where it settles, which a time alone does not say (an agent
    can close the gap for a while early on and then fall back). NaN where the oracle is not ahead there."""
    n = min(len(agent), len(sac), len(oracle))
    gap = float((oracle[n // 2:n] - sac[n // 2:n]).sum())
    return float((agent[n // 2:n] - sac[n // 2:n]).sum()) / gap if gap > 0 else float("nan")


def interval(times: list[int | None], level: float = LEVEL) -> tuple[float, float]:
    """The central `level` range of resampled adaptation times (never as inf): from the (1 − level)/2
    quantile to the (1 + level)/2 one, each a time that some resample gave."""
    x = np.array([np.inf if t is None else t for t in times], dtype=np.float64)
    lo, hi = np.quantile(x, [(1 - level) / 2, (1 + level) / 2], method="inverted_cdf")
    return float(lo), float(hi)
