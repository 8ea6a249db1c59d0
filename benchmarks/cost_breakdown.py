"""Where LC-SAC's time per env step goes, against SAC's: CPU ms per env step of each part of Algorithm 1.

    python benchmarks/cost_breakdown.py [--env lcsac/PointDynamics-v0] [--steps 5000] [--start 2000]
                                        [--set KEY=VALUE ...]

Each configuration (SAC, LC-SAC with its defaults, LC-SAC without LayerNorm, SAC with it) trains
in a fresh child process from `--start` random steps to `--start + --steps`, as in `context_cost.py`, one thread, with
the algorithm's parts wrapped in timers: the SAC updates (`sac_update`), the encoder updates, the refresh of
D_rl's contexts, the context in hand (`ContextHistory.push`, `refresh`), and the rest (acting, the env,
the buffers). Times are CPU time of the process (`time.process_time`), so that other work on the machine
changes them less than wall time; read them as shares and ratios, each within one invocation.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import time

from context_cost import RUNS, check_window, started  # the same runs and the same start as context_cost.py
from whole_run import Timers

DEFAULT_RUNS = ("sac", "lcsac", "lcsac-no-ln", "sac-ln")
PARTS = ("sac updates", "encoder updates", "refresh D_rl", "context in hand", "rest")


def breakdown(env: str, fields: dict, start: int, steps: int) -> dict[str, float]:
    """CPU seconds of each part over `steps` env steps after `start` random ones (learning on)."""
    model = started(env, fields, start, 1, steps)  # the random steps and the first bursts: untimed
    timers = Timers()
    totals, timed = timers.totals, timers.wrap
    from lcsac.algorithms import lcsac

    algorithm, history = model.algorithm, model.history
    if hasattr(algorithm, "sac_update"):  # the mini-batches' draw and gather count with the updates
        algorithm.sac_update = timed("sac updates", algorithm.sac_update)
        rl = algorithm.rl_buffer
        rl.sample_slots, rl.batch = (timed("sac updates", f) for f in (rl.sample_slots, rl.batch))
    else:  # rsac
        algorithm.update_segments = timed("sac updates", algorithm.update_segments)
    if hasattr(algorithm, "update_encoder"):
        algorithm.update_encoder = timed("encoder updates", algorithm.update_encoder)
        lcsac.refresh_contexts = timed("refresh D_rl", lcsac.refresh_contexts)
    history.push = timed("context in hand", history.push)
    history.refresh = timed("context in hand", history.refresh)
    began = time.process_time()
    model.learn(progress=False)
    totals["rest"] = time.process_time() - began - sum(totals.values())
    return dict(totals)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="lcsac/PointDynamics-v0")
    parser.add_argument("--steps", type=int, default=5000, help="timed env steps after learning starts")
    parser.add_argument("--start", type=int, default=2000, help="random steps before learning starts")
    parser.add_argument("--only", nargs="*", default=list(DEFAULT_RUNS), choices=list(RUNS))
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config fields for every run")
    args = parser.parse_args()
    from lcsac import Config

    common = dict(Config.parse_assignment(text) for text in args.set)
    names = args.only
    problem = check_window({name: {**common, **RUNS[name]} for name in names}, args.start, args.steps)
    if problem:
        parser.error(problem)
    found = {}
    ctx = multiprocessing.get_context("spawn")
    for name in names:  # one at a time, each in a fresh process
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as pool:
            found[name] = pool.submit(breakdown, args.env, {**common, **RUNS[name]}, args.start,
                                      args.steps).result()
    base = sum(found["sac"].values()) / args.steps if "sac" in found else None
    print(f"{args.env}{''.join(' ' + t for t in args.set)}: CPU ms per env step over {args.steps} steps after "
          f"{args.start} random ones, one thread" + ("; in brackets, × SAC's whole step" if base else ""))
    print(f"{'part':16}" + "".join(f"{name:>20}" for name in names))
    for part in (*PARTS, "total"):
        cells = []
        for name in names:
            seconds = sum(found[name].values()) if part == "total" else found[name].get(part, 0.0)
            ms = 1e3 * seconds / args.steps
            cells.append(f"{ms:8.2f}" + (f" ({ms / (1e3 * base):5.2f}x)" if base else ""))
        print(f"{part:16}" + "".join(f"{cell:>20}" for cell in cells))


if __name__ == "__main__":
    main()
