"""How much of the hidden task the context carries: a held-out ridge-regression probe, and its picture.

At an evaluation the agent's contexts (from the 2nd step of each episode on) are paired with the hidden
task in force at that step (`info["hidden_task"]`). A ridge regression from the context and its
second-order terms (so a task encoded nonlinearly still counts) to the task is fitted on half of the
episodes and scored on the other half (split by episode, so a context cannot be matched to its own
episode's label; stratified by task, so each of a few discrete tasks is in both halves where it can be).
`probe_r2` is the held-out R² (1 − held-out squared error / the task's variance over all episodes), the
mean over the task's dimensions (each floored at -1): about 1 when the context determines the task, about
0 (or below) when it says nothing about it.
"""

from __future__ import annotations

import numpy as np
import torch

from lcsac.figures import pyplot

RIDGE = 1e-2  # on standardised features, relative to the number of samples
# Each dimension's R² is floored here: with few episodes a probe that extrapolates to a task the fitting half
# never saw can score -50, and one such evaluation would swamp a mean over seeds; -1 already means "useless".
R2_FLOOR = -1.0


def quadratic_features(x: np.ndarray) -> np.ndarray:
    """[x, x_i·x_j for i ≤ j], shape [n, d + d(d+1)/2]."""
    i, j = np.triu_indices(x.shape[1])
    return np.concatenate([x, x[:, i] * x[:, j]], axis=1)


def ridge(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The weights w minimising |a w - y|² + RIDGE·n·|w|², for centred columns of `a` (n rows) and centred y:
    the unshrunk intercept of the probe is then y's mean. Solved in the dual, a^T (a a^T + λI)^-1 y, where
    there are more features than samples (a 128-wide context has 8,384 with its second-order terms): the
    same weights at a fraction of the cost."""
    n, p = a.shape
    if p <= n:
        return np.linalg.solve(a.T @ a + RIDGE * n * np.eye(p), a.T @ y)
    return a.T @ np.linalg.solve(a @ a.T + RIDGE * n * np.eye(n), y)


def _fitting_episodes(episodes: np.ndarray, tasks: np.ndarray) -> list | None:
    """Every other episode of each task (by the task at the episode's first sample, in order of appearance),
    then every other one of the tasks seen once; None with fewer than 2 episodes. Stratified so that a task
    drawn from a small set is not left out of the fitting half by chance: a probe that extrapolates to a
    context cluster it never saw measures its own luck, not the context."""
    first = dict(zip(episodes.tolist()[::-1], map(tuple, np.round(tasks[::-1], 6)), strict=True))
    order = list(dict.fromkeys(episodes.tolist()))
    if len(order) < 2:
        return None
    by_task: dict[tuple, list] = {}
    for e in order:
        by_task.setdefault(first[e], []).append(e)
    repeated = [group for group in by_task.values() if len(group) > 1]
    singles = [group[0] for group in by_task.values() if len(group) == 1]
    return [e for group in repeated for e in group[::2]] + singles[::2]


def probe_r2(contexts: np.ndarray, tasks: np.ndarray, episodes: np.ndarray) -> float | None:
    """Held-out R² of the ridge probe; None when it cannot be measured (no context, no task, < 2 episodes).

    contexts [n, d], tasks [n, k], episodes [n] (the episode each sample came from). Half of the episodes
    fit the probe and the other half score it, every other episode of each task (`_fitting_episodes`).
    """
    contexts, tasks = np.asarray(contexts, np.float64), np.asarray(tasks, np.float64).reshape(len(contexts), -1)
    if contexts.ndim != 2 or contexts.shape[1] == 0 or tasks.shape[1] == 0:
        return None
    episodes = np.asarray(episodes)
    fitting = _fitting_episodes(episodes, tasks)
    if fitting is None:
        return None
    fit = np.isin(episodes, fitting)
    x = quadratic_features(contexts)
    mean, std = x[fit].mean(0), x[fit].std(0) + 1e-8
    x = (x - mean) / std
    intercept = tasks[fit].mean(0)  # unshrunk: the fitting half's mean, the features being centred there
    pred, truth = x[~fit] @ ridge(x[fit], tasks[fit] - intercept) + intercept, tasks[~fit]
    # The held-out error against the task's variance over all episodes: with a few discrete tasks the scored
    # half alone may vary little in some dimension, and its own variance would turn a small error into -50.
    variance = tasks.var(0)
    informative = variance > 1e-12  # a task dimension that varies at all
    if not informative.any():
        return None
    r2 = 1.0 - ((truth - pred) ** 2).mean(0)[informative] / variance[informative]
    return float(np.maximum(r2, R2_FLOOR).mean())


SATURATION = 0.99  # a tanh-squashed context entry beyond ±this is saturated (no gradient left)


def context_spread(contexts: np.ndarray, squashed: bool = True) -> dict[str, float]:
    """How much the contexts vary at all: `context_std`, the per-dimension std over samples (mean over the
    dimensions), and `saturated`, the fraction of entries with |c| > 0.99 (tanh-squashed contexts only).
    A probe near 0 with `context_std` near 0 is a dead encoder (every context the same), not a weak one."""
    contexts = np.asarray(contexts, np.float64)
    out = {"context_std": round(float(contexts.std(0).mean()), 4)}
    if squashed:
        out["saturated"] = round(float((np.abs(contexts) > SATURATION).mean()), 4)
    return out


def plot_contexts(contexts: np.ndarray, tasks: np.ndarray, title: str = ""):
    """The contexts in two dimensions (PCA), coloured by hidden task: do contexts separate tasks?"""
    plt = pyplot()
    x = contexts - contexts.mean(0)
    if x.shape[1] >= 2:
        _, _, vt = np.linalg.svd(x, full_matrices=False)
        xy = x @ vt[:2].T
    else:
        xy = np.concatenate([x, np.zeros_like(x)], axis=1)
    tasks = tasks.reshape(len(tasks), -1)
    unique, label = np.unique(np.round(tasks, 6), axis=0, return_inverse=True)
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    if len(unique) <= 20:  # a few discrete tasks: one colour each
        cmap = plt.get_cmap("tab20" if len(unique) > 10 else "tab10")
        for k, task in enumerate(unique):
            mask = label.ravel() == k
            ax.scatter(xy[mask, 0], xy[mask, 1], s=6, color=cmap(k), label=np.array2string(task, precision=2))
        ax.legend(title="hidden task", fontsize=6, markerscale=2, loc="best")
    else:  # a continuum: colour by the task's first principal direction
        t = tasks - tasks.mean(0)
        value = t @ np.linalg.svd(t, full_matrices=False)[2][0] if t.shape[1] > 1 else t[:, 0]
        points = ax.scatter(xy[:, 0], xy[:, 1], s=6, c=value, cmap="viridis")
        fig.colorbar(points, ax=ax, label="hidden task" + (" (1st principal direction)" if t.shape[1] > 1 else ""))
    ax.set_xlabel("context PC 1")
    ax.set_ylabel("context PC 2")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def spread_columns(squashed: bool) -> list[str]:
    """The statistics `spread_stats` gives (train.csv's columns): `saturated` only for a squashed context."""
    return ["context_std", "saturated"] if squashed else ["context_std"]


def spread_stats(contexts: torch.Tensor, squashed: bool) -> dict[str, torch.Tensor]:
    """`context_spread` of an update's contexts, in torch (no host sync inside an update)."""
    c = contexts.detach().reshape(-1, contexts.shape[-1])
    stats = {"context_std": c.std(0).mean()}
    if squashed:
        stats["saturated"] = (c.abs() > SATURATION).float().mean()
    return stats
