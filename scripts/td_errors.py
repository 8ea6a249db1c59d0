"""Where a run's critic misses its TD targets: the mean squared TD error over D_rl's recent transitions, by the
step of the episode, and with V(s', .) taking the stored c' (`bootstrap_context=next`), or c in its place
(`current`); the run's own is marked (trained; a `start` run's c at an episode's first step, c' after it).

    python scripts/td_errors.py RUN [RUN ...] [--recent 20000] [--samples 8192]

A run with a context (LC-SAC) whose error falls a lot with c in place of c' has a critic that reads the
small step-to-step change of its context as noise (the reach screen, issue 18; `bootstrap_context`).
Needs a run with its buffers in the checkpoint (`save_buffers`, the default).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from lcsac import Trainer
from lcsac.algorithms import losses

OFFSETS = [(0, 1), (1, 20), (20, 100), (100, 400), (400, 10**9)]


def td_errors(agent, b, next_context: np.ndarray) -> np.ndarray:
    """(Q_i − y)² averaged over the twin critics, per transition of the D_rl batch `b`, with y's context
    `next_context` (its mean over a batch is train.csv's loss_q)."""
    t = agent.tensor
    batch = losses.Batch(t(b.context), t(b.obs), t(b.act), t(b.rew), t(next_context), t(b.next_obs), t(b.terminated))
    with torch.no_grad():
        target = losses.td_target(agent.nets, batch, batch.next_context, batch.next_context)
        q = agent.nets.critic(batch.obs, batch.context, batch.act)
    return ((q - target) ** 2).mean(0).cpu().numpy().ravel()


def report(run: Path, recent: int, samples: int) -> None:
    model = Trainer.load(run, resume=True)
    agent = model.algorithm
    n = len(agent.rl_buffer)
    slots = np.random.default_rng(0).integers(max(0, n - recent), n, samples)
    b = agent.rl_buffer.batch(slots)
    stored = td_errors(agent, b, b.next_context)
    dc = agent.replay_buffers().get("dc")  # D_c, where an episode's steps are numbered (LC-SAC)
    trained = agent.config.bootstrap_context if dc is not None else "next"
    marks = {"next": (" (trained)", ""), "start": (" (trained after step 0)", " (trained at step 0)")}[trained]
    with_next, with_current = "with c'" + marks[0], "with c" + marks[1]
    print(f"{run}: step {model.step}, mean squared TD error {with_next} {stored.mean():.2f} "
          f"(median {np.median(stored):.2f})")
    if dc is None:
        return
    same = td_errors(agent, b, b.context)
    offset = dc.offset[slots]
    print(f"  {with_current} in place of c': {same.mean():.2f}")
    print(f"  episode steps | transitions | {with_next} | share of that error | {with_current}")
    for lo, hi in OFFSETS:
        k = (offset >= lo) & (offset < hi)
        if k.any():
            print(f"  {lo}-{min(hi, offset.max() + 1) - 1} | {k.sum()} | {stored[k].mean():.2f} | "
                  f"{stored[k].sum() / stored.sum():.0%} | {same[k].mean():.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--recent", type=int, default=20_000, help="sample among the newest this many steps")
    parser.add_argument("--samples", type=int, default=8192)
    args = parser.parse_args()
    torch.set_num_threads(1)
    for run in args.runs:
        report(run, args.recent, args.samples)


if __name__ == "__main__":
    main()
