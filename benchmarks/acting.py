"""Cost of acting per env step: context (window mode, l = 20) plus policy, next to the policy alone.

    python benchmarks/acting.py [--env ID] [--steps N] [--threads T]

Target: context + policy <= 0.4 ms per env step in window mode on this machine (2 CPU cores).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from lcsac import Config, Trainer


def per_step_ms(fn, steps: int) -> float:
    for _ in range(50):
        fn()
    began = time.perf_counter()
    for _ in range(steps):
        fn()
    return (time.perf_counter() - began) / steps * 1e3


def time_mode(env_id: str, algo: str, steps: int, threads: int) -> dict[str, float]:
    """LC-SAC's window of contexts in flight, or rsac's carried LSTM state, with the paper's LSTM of 128."""
    model = Trainer(Config.from_dict({"preset": "paper", "algo": algo, "env": env_id, "steps": 1, "threads": threads}))
    agent, history = model.algorithm, model.algorithm.history(training=True)
    obs = model.env.observation_space.sample().astype(np.float32)
    act = model.env.action_space.sample()
    context = history.reset()
    torch.set_num_threads(threads)
    cases = {"context": lambda: history.push(obs, act, 0.5), "policy": lambda: agent.act(obs, context),
             "both": lambda: agent.act(obs, history.push(obs, act, 0.5))}
    return {name: min(per_step_ms(fn, steps) for _ in range(3)) for name, fn in cases.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="metaworld/push-v3-10")
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    print(f"{args.env}, {args.threads} thread(s), ms per env step (best of 3)")
    for algo, mode in (("lcsac", "window"), ("rsac", "episode")):
        t = time_mode(args.env, algo, args.steps, args.threads)
        print(f"  {mode:8} context {t['context']:.3f}  policy {t['policy']:.3f}  context + policy {t['both']:.3f}")


if __name__ == "__main__":
    main()
