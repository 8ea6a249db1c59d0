"""LC-SAC's whole env step against SAC's, interleaved in one process: the cost target's figure (issue 18).

    python benchmarks/step_cost.py [--env lcsac/PointDynamics-v0 ...] [--rounds 4] [--chunk 5000]
                                   [--set max_episode_steps=200 ...]

Both models start as in the other benchmarks (`context_cost.started`: 2000 random steps, the encoder's
warm-up burst, a SAC burst); then they take turns to train `--chunk` env steps each through the whole loop
of Algorithm 1 (acting, both buffers, SAC and encoder bursts, refreshes), in ABBA order so that a drift of
the machine's speed within a round cancels. A chunk holds whole encoder bursts (`check_window`). Each
round gives a ratio of CPU times (`time.process_time`, one thread); the median round and the range are
printed. Separate processes (`context_cost.py`, `cost_breakdown.py`) have given the same code's ratio
±0.15 apart on 2 CPU cores; side by side in one process that drift is shared by both models.

The start is timed too (CPU seconds of `started`): LC-SAC's holds the encoder's warm-up burst
(`context_warmup_updates`), a fixed cost of every run. `--run-steps N` prints the ratio of a whole run of N
steps with it: (start + (N − 2000) · ms a step) for LC-SAC over the same for SAC, from the median ms (the
start holds the run's first 2000 steps).
"""

from __future__ import annotations

import argparse
import statistics
import time

from context_cost import check_window, started

MODELS = {"SAC": {"algo": "sac"}, "LC-SAC": {"algo": "lcsac"}}
START_STEPS = 2000  # random steps before the first updates: the default update_start


def train_chunk(model, steps: int) -> float:
    """CPU seconds for the model's next `steps` env steps."""
    model.config = model.config.replace(steps=model.config.steps + steps)
    began = time.process_time()
    model.learn(progress=False)
    return time.process_time() - began


def ratios(env: str, common: dict, rounds: int, chunk: int
           ) -> tuple[list[float], dict[str, list[float]], dict[str, float]]:
    """Per round, LC-SAC's CPU time over SAC's for `chunk` steps each, each model's ms per step, and each
    model's CPU seconds to start (START_STEPS random steps, then its first bursts)."""
    models, start = {}, {}
    for name, fields in MODELS.items():
        began = time.process_time()
        models[name] = started(env, {**common, **fields}, START_STEPS, 1, 0)
        start[name] = time.process_time() - began
    ms: dict[str, list[float]] = {name: [] for name in MODELS}
    found = []
    for r in range(rounds):
        order = list(MODELS) if r % 2 == 0 else list(reversed(MODELS))  # ABBA over two rounds
        seconds = {name: train_chunk(models[name], chunk) for name in order}
        for name, s in seconds.items():
            ms[name].append(1e3 * s / chunk)
        found.append(seconds["LC-SAC"] / seconds["SAC"])
    return found, ms, start


def run_ratio(ms: dict[str, float], start: dict[str, float], steps: int) -> float:
    """LC-SAC's CPU time over SAC's for a whole run of `steps` env steps: the start (its first START_STEPS
    steps) and the rest at each model's ms a step."""
    rest = steps - START_STEPS
    return (start["LC-SAC"] + rest * ms["LC-SAC"] / 1e3) / (start["SAC"] + rest * ms["SAC"] / 1e3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", nargs="+", default=["lcsac/PointDynamics-v0"])
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--chunk", type=int, default=5000, help="env steps of one model per turn")
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config fields for both models")
    parser.add_argument("--run-steps", type=int, default=50_000,
                        help="also print the ratio of a whole run this long, the start included")
    args = parser.parse_args()
    if args.run_steps <= START_STEPS:
        parser.error(f"--run-steps must exceed the start's {START_STEPS} steps")
    import torch

    from lcsac import Config

    torch.set_num_threads(1)
    common = dict(Config.parse_assignment(text) for text in args.set)
    problem = check_window({name: {**common, **fields} for name, fields in MODELS.items()}, START_STEPS, args.chunk)
    if problem:
        parser.error(problem.replace("--steps", "--chunk"))
    print(f"CPU time per env step, one thread, {args.rounds} interleaved rounds of {args.chunk} steps per model")
    print(f"{'env':40} {'SAC ms':>7} {'LC-SAC ms':>10} {'ratio':>6} {'range':>13}  "
          f"{'start s SAC/LC':>15} {'run of ' + str(args.run_steps):>12}  rounds")
    for env in args.env:
        found, ms, start = ratios(env, common, args.rounds, args.chunk)
        median = {name: statistics.median(values) for name, values in ms.items()}
        low, high = min(found), max(found)
        print(f"{env:40} {median['SAC']:7.2f} {median['LC-SAC']:10.2f} {statistics.median(found):5.2f}x "
              f"{low:5.2f}-{high:.2f}x  {start['SAC']:9.1f}/{start['LC-SAC']:<5.1f} "
              f"{run_ratio(median, start, args.run_steps):11.2f}x  {' '.join(f'{r:.2f}' for r in found)}",
              flush=True)


if __name__ == "__main__":
    main()
