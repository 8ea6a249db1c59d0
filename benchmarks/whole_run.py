"""What a whole run costs, by part, against what its training steps alone cost.

    python benchmarks/whole_run.py [--env "metaworld/push-v3-10?object=fixed"] [--steps 20000]
                                  [--only sac lcsac] [--set eval_every=10000 ...] [--project 1000000]

Each algorithm trains one whole run through `Trainer.learn(out=...)` (evaluations, checkpoints and logs
included) in a fresh process, one thread, with every part wrapped in a CPU timer (`time.process_time`; a
part called inside another counts for the outer one): the env step, acting, the context in hand, storing,
the updates (their mini-batches' draw included), LC-SAC's refresh of D_rl, then evaluation, checkpoints and
logs. *Steps alone* is what `step_cost.py` times: every part but evaluation, checkpoints and logs. The whole
run over its steps alone is the overhead ratio. *Start* is the steps alone up to the first step after the
first bursts (the random steps, LC-SAC's encoder warm-up), *ms a step after* the rest of them per step:
`step_cost.py`'s figure, and LC-SAC's over SAC's its target.

`--project N` reads the same run as one of N steps: the start, then N − update_start steps at its ms a step
after; evaluation at its cost an episode on `--schedule`, a checkpoint's scaled by how full the buffers
would be (its cost is the buffers' bytes).
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import functools
import multiprocessing
import tempfile
import time

TRAINING = ("env step", "acting", "context in hand", "storing", "sac updates", "encoder updates", "refresh D_rl")
OVERHEAD = ("evaluation", "checkpoints", "logs")
PARTS = (*TRAINING, *OVERHEAD, "rest")
RUNS = {"sac": {"algo": "sac"}, "lcsac": {"algo": "lcsac"}, "rsac": {"algo": "rsac"}}


class Timers:
    """CPU seconds per part; only the outermost timed call counts, so that nothing is counted twice."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = collections.defaultdict(float)
        self.calls: dict[str, int] = collections.defaultdict(int)
        self._depth = 0

    def wrap(self, part: str, fn):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            if self._depth:
                return fn(*args, **kwargs)
            self._depth += 1
            began = time.process_time()
            try:
                return fn(*args, **kwargs)
            finally:
                self.totals[part] += time.process_time() - began
                self.calls[part] += 1
                self._depth -= 1
        return wrapper


def whole_run(env: str, fields: dict, steps: int) -> dict:
    """One run of `steps` steps into a temporary directory: CPU seconds and calls per part."""
    import torch

    from lcsac import Config, Trainer
    from lcsac.training import logger

    cfg = Config.from_dict({**fields, "env": env, "steps": steps, "seed": 0, "threads": 1})
    torch.set_num_threads(1)
    model = Trainer(cfg)
    timers = Timers()
    t = timers.wrap
    algorithm, history = model.algorithm, model.history
    start: dict[str, float] = {}
    env_step = t("env step", model.env.step)

    def step_and_mark(action):  # the training CPU seconds up to the first step after the first bursts
        if not start and model.run.step > cfg.update_start + 1:
            start["seconds"] = time.process_time() - began - sum(timers.totals.get(p, 0.0) for p in OVERHEAD)
        return env_step(action)

    model.env.step = step_and_mark
    model.env.reset = t("env step", model.env.reset)
    algorithm.act = t("acting", algorithm.act)
    history.push = t("context in hand", history.push)
    history.refresh = t("context in hand", history.refresh)
    algorithm.store = t("storing", algorithm.store)
    for name in ("sac_update", "update_segments", "sample_segments"):  # the draws count with the updates
        if hasattr(algorithm, name):
            setattr(algorithm, name, t("sac updates", getattr(algorithm, name)))
    if hasattr(algorithm, "rl_buffer"):
        rl = algorithm.rl_buffer
        rl.sample_slots, rl.batch = (t("sac updates", f) for f in (rl.sample_slots, rl.batch))
    if hasattr(algorithm, "update_encoder"):
        from lcsac.algorithms import lcsac

        algorithm.update_encoder = t("encoder updates", algorithm.update_encoder)
        lcsac.refresh_contexts = t("refresh D_rl", lcsac.refresh_contexts)
    model._evaluate = t("evaluation", model._evaluate)  # the training tasks, and the held-out ones
    model._save = t("checkpoints", model._save)
    model._log_train = t("logs", model._log_train)
    logger.RunLogger.eval_row = t("logs", logger.RunLogger.eval_row)
    with tempfile.TemporaryDirectory() as out:
        began, wall = time.process_time(), time.perf_counter()
        model.learn(out=out, progress=False)
        total, wall = time.process_time() - began, time.perf_counter() - wall
    totals = dict(timers.totals)
    totals["rest"] = total - sum(totals.values())
    return {"totals": totals, "calls": dict(timers.calls), "buffer_size": cfg.buffer_size, "wall": wall,
            "start": start["seconds"], "update_start": cfg.update_start}


def steps_alone(found: dict) -> float:
    """CPU seconds of the run's training steps: every part but evaluation, checkpoints and logs."""
    return sum(found["totals"].get(p, 0.0) for p in (*TRAINING, "rest"))


def steady_ms(found: dict, steps: int) -> float:
    """CPU ms a training step after the start (what `step_cost.py` times)."""
    return 1e3 * (steps_alone(found) - found["start"]) / (steps - found["update_start"])


def project(found: dict, steps: int, n: int, episodes: int, schedule: tuple[int, int, int]) -> dict[str, float]:
    """CPU seconds per part of a run of `n` steps evaluated every `schedule[0]` steps on `schedule[1]`
    episodes and checkpointed every `schedule[2]`, from a run of `steps` with `episodes` an evaluation."""
    totals, calls = found["totals"], found["calls"]
    eval_every, eval_episodes, checkpoint_every = schedule
    per_episode = totals.get("evaluation", 0.0) / (max(calls.get("evaluation", 1), 1) * episodes)
    # a checkpoint's cost grows with the stored steps: scale the measured mean by the mean fill
    fill_here = min(steps, found["buffer_size"]) / 2
    fill_there = min(n, found["buffer_size"]) / 2
    per_ckpt = totals.get("checkpoints", 0.0) / max(calls.get("checkpoints", 1), 1) * fill_there / fill_here
    return {"steps alone": found["start"] + 1e-3 * steady_ms(found, steps) * (n - found["update_start"]),
            "evaluation": per_episode * eval_episodes * (n // eval_every + 1),
            "checkpoints": per_ckpt * (n // checkpoint_every + 1), "logs": totals.get("logs", 0.0) / steps * n}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="metaworld/push-v3-10?object=fixed")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--only", nargs="*", default=["sac", "lcsac"], choices=list(RUNS))
    parser.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="config fields for every run")
    parser.add_argument("--parallel", action="store_true", help="the runs at once, one core each (else in turn)")
    parser.add_argument("--project", type=int, default=None, metavar="N", help="read as a run of N steps")
    parser.add_argument("--schedule", default=None, metavar="EVAL_EVERY,EPISODES,CHECKPOINT_EVERY",
                        help="the projected run's schedule (default: this run's)")
    args = parser.parse_args()
    from lcsac import Config

    common = dict(Config.parse_assignment(text) for text in args.set)
    cfg = Config.from_dict({**common, "env": args.env, "steps": args.steps})
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(len(args.only) if args.parallel else 1, mp_context=ctx,
                                                max_tasks_per_child=1) as pool:  # each run in a fresh process
        futures = {name: pool.submit(whole_run, args.env, {**common, **RUNS[name]}, args.steps) for name in args.only}
        found = {name: future.result() for name, future in futures.items()}
    print(f"{args.env}{''.join(' ' + s for s in args.set)}: a whole run of {args.steps} steps (eval_every "
          f"{cfg.eval_every}, {cfg.eval_episodes} episodes; checkpoint_every {cfg.checkpoint_every}), one thread, "
          "CPU seconds by part")
    print(f"{'part':18}" + "".join(f"{name:>12}" for name in found))
    for part in PARTS:
        print(f"{part:18}" + "".join(f"{f['totals'].get(part, 0.0):12.1f}" for f in found.values()))
    alone = {name: steps_alone(f) for name, f in found.items()}
    whole = {name: sum(f["totals"].values()) for name, f in found.items()}
    print(f"{'steps alone':18}" + "".join(f"{alone[n]:12.1f}" for n in found))
    print(f"{'whole run':18}" + "".join(f"{whole[n]:12.1f}" for n in found))
    print(f"{'whole / steps':18}" + "".join(f"{whole[n] / alone[n]:11.3f}x" for n in found))
    print(f"{'wall s':18}" + "".join(f"{f['wall']:12.1f}" for f in found.values()))
    print(f"{'start':18}" + "".join(f"{f['start']:12.1f}" for f in found.values()))
    steady = {name: steady_ms(f, args.steps) for name, f in found.items()}
    print(f"{'ms a step after':18}" + "".join(f"{steady[n]:12.2f}" for n in found))
    if "sac" in found:
        print(f"{'step / SAC step':18}" + "".join(f"{steady[n] / steady['sac']:11.3f}x" for n in found))
    if args.project:
        n = args.project
        schedule = tuple(int(x) for x in args.schedule.split(",")) if args.schedule else \
            (cfg.eval_every, cfg.eval_episodes, cfg.checkpoint_every)
        print(f"\nprojected to {n} steps, evaluated every {schedule[0]} steps on {schedule[1]} episodes, "
              f"checkpointed every {schedule[2]}: CPU hours")
        parts = {name: project(f, args.steps, n, cfg.eval_episodes, schedule) for name, f in found.items()}
        for part in ("steps alone", *OVERHEAD):
            print(f"{part:18}" + "".join(f"{p[part] / 3600:12.2f}" for p in parts.values()))
        print(f"{'whole / steps':18}" + "".join(f"{sum(p.values()) / p['steps alone']:11.3f}x" for p in parts.values()))


if __name__ == "__main__":
    main()
