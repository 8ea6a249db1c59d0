"""What the context costs: env steps/s of LC-SAC (defaults, and `--preset paper`) and of recurrent SAC
(rsac, its shared and separate critic encoders) against lcsac SAC.

    python benchmarks/context_cost.py [--env lcsac/PointGoal-v0] [--steps 10000] [--threads 1] [--repeats 2]
                                      [--set max_episode_steps=200 ...]

Each configuration trains in a fresh child process through the whole loop of Algorithm 1 (acting, both
buffers, SAC bursts, encoder bursts, context refreshes), with evaluation off, from `--start` random steps to
`--start + --steps`; only the steps after learning starts are timed. Runs alternate and the best of
`--repeats` is reported, as a ratio to SAC per env step (the machine's speed drifts: compare one invocation).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import time

RUNS = {
    "sac": {"algo": "sac"},
    "lcsac": {"algo": "lcsac"},
    "lcsac-no-ln": {"algo": "lcsac", "critic_layer_norm": "none"},  # the defaults less the LayerNorm critic
    "sac-ln": {"algo": "sac", "critic_layer_norm": "first"},  # SAC with LC-SAC's critic
    "lcsac-paper": {"algo": "lcsac", "preset": "paper"},
    "lcsac-updates-0.05": {"algo": "lcsac", "context_updates_per_step": 0.05},  # half the encoder's updates
    "rsac": {"algo": "rsac"},
}


def check_window(runs: dict[str, dict], start: int, steps: int) -> str | None:
    """Why the timed window (`start`, `start + steps`] would misprice a run, or None: it must hold whole
    encoder bursts (one every `context_update_every` steps), or the encoder's updates and the refresh are
    counted at another rate than a run's (4000 steps after 2000 hold the burst at 5000: 1.25x its share)."""
    from lcsac import Config

    for name, fields in runs.items():
        cfg = Config.from_dict({**fields, "env": "lcsac/PointGoal-v0"})
        every = cfg.context_update_every
        if cfg.algo == "lcsac" and steps % every:
            bursts = (start + steps) // every - start // every
            return (f"--steps {steps}: {name} trains its encoder every {every} steps, so {steps} steps after "
                    f"{start} hold {bursts} burst(s), {bursts * every / steps:.2f}x a run's share; use a "
                    f"multiple of {every}")
    return None


def started(env: str, fields: dict, start: int, threads: int, steps: int):
    """A model trained through `start` random steps and its first updates (the encoder warm-up burst and a
    SAC burst), evaluation off, set to go on to `start + steps`: the benchmarks' common start."""
    from lcsac import Config, Trainer

    cfg = Config.from_dict({**fields, "env": env, "steps": start, "seed": 0, "threads": threads,
                            "update_start": start, "eval_every": 10**9, "eval_episodes": 1})
    model = Trainer(cfg)
    model.learn(progress=False)
    model.config = cfg.replace(steps=start + steps)
    return model


def timed_run(env: str, fields: dict, start: int, steps: int, threads: int) -> tuple[float, float]:
    """Seconds for `steps` env steps after `start` random ones (learning on), and the seconds of the
    untimed start (random steps, then the first updates: the encoder warm-up burst and a SAC burst)."""
    began = time.perf_counter()
    model = started(env, fields, start, threads, steps)
    warmup = time.perf_counter() - began
    began = time.perf_counter()
    model.learn(progress=False)
    return time.perf_counter() - began, warmup


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="lcsac/PointGoal-v0")
    parser.add_argument("--steps", type=int, default=10_000, help="timed env steps after learning starts")
    parser.add_argument("--start", type=int, default=2000, help="random steps before learning starts")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=None, choices=list(RUNS))
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="config fields for every run, e.g. max_episode_steps=200 (cheetah-vel's protocol)")
    args = parser.parse_args()
    from lcsac import Config

    common = dict(Config.parse_assignment(text) for text in args.set)
    names = args.only or list(RUNS)
    problem = check_window({name: {**common, **RUNS[name]} for name in names}, args.start, args.steps)
    if problem:
        parser.error(problem)
    best: dict[str, float] = {}
    warmup: dict[str, float] = {}
    ctx = multiprocessing.get_context("spawn")
    for _ in range(args.repeats):
        for name in names:  # alternating, one at a time, each in a fresh process
            with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as pool:
                seconds, start_s = pool.submit(timed_run, args.env, {**common, **RUNS[name]}, args.start, args.steps,
                                               args.threads).result()
            best[name] = min(best.get(name, float("inf")), seconds)
            warmup[name] = min(warmup.get(name, float("inf")), start_s)
    print(f"{args.env}{''.join(' ' + t for t in args.set)}, {args.steps} timed steps after {args.start} random "
          f"ones, {args.threads} thread(s), best of {args.repeats}")
    print(f"{'run':12} {'env steps/s':>12} {'ms/step':>8} {'vs sac':>7} {'start s':>8}")
    for name in names:
        ratio = f"{best[name] / best['sac']:.2f}x" if "sac" in best else "-"
        print(f"{name:12} {args.steps / best[name]:>12.1f} {1e3 * best[name] / args.steps:>8.2f} {ratio:>7} "
              f"{warmup[name]:>8.1f}")
    print("start s: the untimed random steps, then the first updates (LC-SAC's warm-up burst among them)")


if __name__ == "__main__":
    main()
