"""What refreshing D_rl's contexts costs, and what LC-SAC's refresh budget bounds it to over a long run.

    python benchmarks/refresh_cost.py [--sizes 10000 50000 200000] [--threads 1] [--steps 1000000]

Fills both buffers with random transitions of Meta-World's sizes (39-dim observations, 4-dim actions,
500-step episodes), times `Agent.refresh_contexts` (window mode, the defaults' encoder) at each size, fits
the cost per stored step, and projects the seconds spent refreshing over a `--steps` run with a 1e6 buffer
and an encoder burst every 5000 steps: unbounded, and with the budget (`lcsac.algorithms.lcsac.REFRESH_BUDGET`).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np


def timed_refresh(size: int, threads: int) -> float:
    import torch

    from lcsac.algorithms import build
    from lcsac.config import Config
    from lcsac.context.refresh import refresh_contexts

    torch.set_num_threads(threads)
    obs_space = gym.spaces.Box(-1.0, 1.0, shape=(39,), dtype=np.float32)
    act_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    agent = build(Config(buffer_size=max(size, 1000), threads=threads), obs_space, act_space)
    rng = np.random.default_rng(0)
    c = np.zeros(5, np.float32)
    for t in range(size):
        end = (t + 1) % 500 == 0
        agent.store(rng.normal(size=39), rng.uniform(-1, 1, 4), float(rng.uniform(0, 10)), rng.normal(size=39),
                    False, end, c, c)
    def refresh() -> None:
        refresh_contexts(agent.encoder, agent.rl_buffer, agent.context_buffer, agent.config.window, agent.device)

    refresh()  # warm
    began = time.perf_counter()
    refresh()
    return time.perf_counter() - began


def projected(per_step_s: float, steps: int, buffer: int, every: int, warmup_at: int, budget: float
              ) -> tuple[float, int, int]:
    """Seconds refreshing over a run, bursts run, bursts in all (LC-SAC's rule, `_refresh_affordable`)."""
    refreshed, ran, total = warmup_at, 0, 0
    for step in range(every, steps + 1, every):
        total += 1
        n = min(step, buffer)
        if not budget or refreshed + n <= budget * step:
            refreshed += n
            ran += 1
    return refreshed * per_step_s, ran, total


def main() -> None:
    from lcsac.algorithms.lcsac import REFRESH_BUDGET
    from lcsac.config import defaults

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 50_000, 200_000])
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--steps", type=int, default=1_000_000)
    args = parser.parse_args()
    seconds = {n: timed_refresh(n, args.threads) for n in args.sizes}
    print(f"refresh_contexts, window mode, Meta-World sizes, {args.threads} thread(s)")
    print(f"{'stored steps':>12} {'seconds':>8} {'us/step':>8}")
    for n, s in seconds.items():
        print(f"{n:>12} {s:>8.2f} {1e6 * s / n:>8.1f}")
    per_step = float(np.polyfit(list(seconds), list(seconds.values()), 1)[0])
    d = defaults()
    print(f"\nover a {args.steps:,}-step run, buffer 1e6, a burst every {d['context_update_every']} steps "
          f"({1e6 * per_step:.1f} us a stored step):")
    for budget in (0.0, REFRESH_BUDGET):
        s, ran, total = projected(per_step, args.steps, 1_000_000, d["context_update_every"], d["update_start"],
                                  budget)
        name = "unbounded" if not budget else f"budget {budget:g}"
        print(f"  {name:>20}: {s:7.0f} s refreshing ({s / 3600:.2f} h), {ran} of {total} encoder bursts run")


if __name__ == "__main__":
    main()
