"""Experiment files (`experiments/*.yaml`) and the local runner behind `lcsac run`.

An experiment names environments, variants (config fields that differ between curves), seeds and a
step budget. It expands into one ordinary run directory per (environment, variant, seed):
`OUT/<env>/<variant>/seed<k>/`. `--scale S` multiplies `steps` and `eval_every` for a quick look; the
scale is recorded in `OUT/experiment.yaml`. The runner skips complete runs (extends them if `steps` grew)
and resumes interrupted ones. A run that raises does not stop the grid: its error is recorded in its `failed.json`,
the others go on, and running the grid again retries it. One runner per results dir, one writer per run (`lcsac.lock`).

    name: fig6_metaworld
    steps: 1000000
    eval_every: 10000
    seeds: 5                      # or a list: [0, 1, 2]
    base: {eval_episodes: 10}     # fields shared by every run (optional)
    envs: [metaworld/push-v3-10]
    variants:
      LC-SAC: {algo: lcsac}
      SAC: {algo: sac}
      oracle: {algo: sac, env_options: reveal=true}   # env options added to each env id
      paper: {algo: lcsac, preset: paper, seeds: 3}    # a preset first, then the grid's steps and evaluation;
                                                       # a variant may run its own seeds
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import fnmatch
import json
import multiprocessing
import os
import re
import signal
import socket
import threading
import time
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import yaml

from lcsac import atomic
from lcsac.config import Config, ConfigError
from lcsac.experiments.grid_state import checkpoint_meta, config_mismatch, record_failure, shorter, state_of
from lcsac.training import lock
from lcsac.training import run_dir as run_files

KEYS = {"name", "steps", "eval_every", "seeds", "base", "envs", "variants", "description", "roles"}


@dataclass(frozen=True)
class Run:
    env: str
    variant: str
    seed: int
    config: Config

    @property
    def path(self) -> Path:
        return Path(slug(self.env)) / slug(self.variant) / f"seed{self.seed}"


def slug(text: str) -> str:
    """A directory name for an env id or variant name ('metaworld/push-v3-10' -> 'metaworld_push-v3-10')."""
    return re.sub(r"[^A-Za-z0-9._=-]+", "_", text).strip("_")


def load(path: str | Path) -> dict:
    try:
        spec = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: cannot read the experiment ({e.__class__.__name__})") from None
    if not isinstance(spec, dict):
        raise ConfigError(f"{path}: expected a mapping with envs, variants, seeds, steps")
    unknown = set(spec) - KEYS
    if unknown:
        raise ConfigError(f"{path}: unknown key '{sorted(unknown)[0]}'; allowed: {', '.join(sorted(KEYS))}")
    for key in ("envs", "variants", "steps"):
        if key not in spec:
            raise ConfigError(f"{path}: missing '{key}'")
    return spec


def expand(spec: dict, scale: float = 1.0) -> list[Run]:
    """Every run the experiment names, with `steps` and `eval_every` multiplied by `scale`."""
    if not 0 < scale <= 1e6:
        raise ConfigError(f"--scale {scale}: must be > 0")
    seeds = spec.get("seeds", 5)
    seeds = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    steps = max(1, round(spec["steps"] * scale))
    eval_every = max(1, round(spec.get("eval_every", 10_000) * scale))
    shared = {**spec.get("base", {}), "steps": steps, "eval_every": eval_every}
    runs = []
    for env in spec["envs"]:
        for variant, fields in spec["variants"].items():
            fields = dict(fields or {})
            preset = fields.pop("preset", None)  # applied first, so the grid's steps and evaluation still hold
            options = fields.pop("env_options", None)  # e.g. reveal=true: the same task, in env's panel
            env_id = f"{env}{'&' if '?' in env else '?'}{options}" if options else env
            own = fields.pop("seeds", None)  # a slow variant may run fewer seeds
            for seed in seeds if own is None else (list(range(own)) if isinstance(own, int) else list(own)):
                try:
                    base = Config.from_dict(shared, base=Config.from_dict({"preset": preset}) if preset else None)
                    config = Config.from_dict({"env": env_id, **fields, "seed": seed}, base=base)
                except ConfigError as e:
                    raise ConfigError(f"variant {variant}: {e}") from None
                runs.append(Run(env, variant, seed, config))
    return runs


def select(runs: list[Run], patterns: list[str]) -> list[Run]:
    """The runs whose path (ENV/VARIANT/seedK, as `--dry-run` lists it) matches one of the shell patterns,
    e.g. `*/LC-SAC/seed1`: a part of a grid run on its own (another core, another machine) into the same layout."""
    if not patterns:
        return runs
    kept = [r for r in runs if any(fnmatch.fnmatchcase(str(r.path), p) for p in patterns)]
    if not kept:
        raise ConfigError(f"--only {' '.join(patterns)}: matches none of the {len(runs)} runs "
                          f"(ENV/VARIANT/seedK; `lcsac run FILE --out DIR --dry-run` lists them)")
    return kept


def run_one(run_dir: str, config: dict, threads: int) -> str:
    """Train (or resume) one run in its own process; returns its final status: trained, resumed, skipped,
    or failed (the error recorded in the run's failed.json, under the run's lock; nothing is raised, so no
    grid stops for it).

    A run locked by a live process of this host is `busy`, unless that process is a worker of a grid whose
    runner is gone, on its way out: it is waited for (`STOPPING_WAIT_S`). One locked from another host may be
    the lock of a node that died (Ray then retries its task here at once): it is waited for until its
    heartbeat is stale (`lock.STALE_S`), then taken over."""
    path = Path(run_dir)
    if _stopped():  # queued to this worker before the grid was stopped, or its runner is gone
        return "stopped"
    patience = time.monotonic() + lock.STALE_S + 2 * lock.HEARTBEAT_S
    grace = time.monotonic() + 2 * WATCH_S + 1  # a fresh orphan may not have said it is stopping yet
    waiting, retries = None, 0
    while True:
        try:
            with lock.hold(path) as held:
                _TRAINING.set()
                try:
                    return _train_or_resume(path, config, threads, held)
                finally:
                    _TRAINING.clear()
        except lock.LockError as e:  # another process is writing this run: not ours to record anything in
            found = lock.inspect(path / lock.LOCK_FILE)
            local = found.holder is not None and found.holder.get("host") == socket.gethostname()
            if found.stopping and waiting is None:
                waiting = time.monotonic() + STOPPING_WAIT_S
                print(f"lcsac: {path}: held by {lock.describe(found.holder)}, a worker of a stopped grid that "
                      f"checkpoints on its way out; waiting for it (at most {STOPPING_WAIT_S:.0f} s)", flush=True)
            retries += 1
            released = found.kind == "free" and retries < 10  # (an unwritable directory is free too)
            if released or (waiting is not None and time.monotonic() < waiting) or (
                    local and found.kind == "live" and waiting is None and time.monotonic() < grace):
                time.sleep(0.5)
                continue
            if found.holder and not local and time.monotonic() < patience:
                time.sleep(lock.HEARTBEAT_S)
                continue
            return f"busy: {e}"


def _train_or_resume(path: Path, config: dict, threads: int, held: lock.DirectoryLock) -> str:
    """`run_one`'s work, under the run's lock (`held`); an error is recorded while the lock is still ours."""
    from lcsac.experiments.sb3 import make_trainer
    from lcsac.training.trainer import Trainer

    try:
        meta = checkpoint_meta(path)
        state, config = state_of(meta), Config.from_dict({**config, "threads": threads})
        mismatch = config_mismatch(meta, config)  # a partial run would resume with its own configuration
        if mismatch:
            raise ConfigError(mismatch)
        longer = {"steps": config.steps} if shorter(meta, config) else {}
        if state == "complete" and not longer:
            return "skipped"
        held.check()
        (path / run_files.FAILED).unlink(missing_ok=True)  # a retry
        model = make_trainer(config) if state == "new" else Trainer.load(path, resume=True, threads=threads,
                                                                          **longer)
        model.learn(out=path, progress=False)
    except lock.LockError:
        raise
    except Exception as e:  # a bad checkpoint, an env that cannot be made, a run that raised
        held.check()
        record_failure(path, e)
        return "failed"
    if model.interrupted:  # a stop signal: checkpointed at an episode end, to be resumed
        return "stopped"
    return "trained" if state == "new" else "resumed"


def _count(counts: dict, out: Path, run: Run, result: str, bar=None) -> None:
    """Add a run's result to the counts; failures (and busy runs) go to counts['failures'] with why. With a
    progress `bar`, advance it; where it is off for want of a terminal (a log file), print one line instead."""
    if result == "failed":
        why = json.loads((out / run.path / run_files.FAILED).read_text())["error"]
        counts["failures"].append((str(run.path), why))
    elif result.startswith("busy"):
        counts["failures"].append((str(run.path), result))
    counts[result.split(":")[0]] += 1
    if bar is not None:
        bar.update(1)
        if bar.disable and bar.lines:  # tqdm neither draws nor counts then
            done = sum(n for kind, n in counts.items() if kind != "failures")  # every result counted so far
            print(f"lcsac: {time.strftime('%H:%M:%S')} {done}/{bar.total} {run.path}: {result}", flush=True)


def _plan(runs: list[Run], out: Path, progress: bool | None):
    """The runs to do (complete ones are skipped unless the grid has more steps), the counts so far and a bar;
    a run made with another configuration fails (in its failed.json, nothing touched) until they agree."""
    from tqdm import tqdm

    counts = {"trained": 0, "resumed": 0, "skipped": 0, "failed": 0, "busy": 0, "stopped": 0, "failures": []}
    todo = []
    for run in runs:
        path = out / run.path
        meta = checkpoint_meta(path)
        complete = state_of(meta) == "complete"
        mismatch = config_mismatch(meta, run.config) if complete else None  # else: the worker decides
        if not complete or (not mismatch and shorter(meta, run.config)):  # new, partial, to extend
            todo.append(run)
            continue
        try:
            with lock.hold(path):  # the run's failure record is written by its lock's holder only
                if mismatch:
                    record_failure(path, ConfigError(mismatch))
                else:
                    (path / run_files.FAILED).unlink(missing_ok=True)
        except lock.LockError as e:
            _count(counts, out, run, f"busy: {e}")
            continue
        if mismatch:
            _count(counts, out, run, "failed")
        else:
            counts["skipped"] += 1
    bar = tqdm(total=len(runs), initial=len(runs) - len(todo), unit="run",
               disable=None if progress is None else not progress)
    bar.lines = progress is None  # no terminal to draw on (a log file): one line per finished run instead
    return todo, counts, bar


_STOP = None  # in a local grid's worker: the runner's stop event (set: start no further run)
_ORPHANED = threading.Event()  # in a worker: its runner is gone (start no further run)
_TRAINING = threading.Event()  # in a worker: a run is training
WATCH_S = 1.0  # how often a worker looks whether its runner is still there
STOPPING_WAIT_S = 600.0  # how long a rerun waits for an orphaned worker to checkpoint its run and exit


def _stopped() -> bool:
    return _ORPHANED.is_set() or (_STOP is not None and _STOP.is_set())


def _init_worker(stop) -> None:
    """Pool initializer: a worker leaves the terminal's process group, so a Ctrl-C reaches the runner alone,
    which passes it on as SIGTERM exactly once per Ctrl-C (the trainer's first signal checkpoints, a second
    stops at once), and sets `stop` so that a run already queued to the worker does not start. A watchdog
    ends the worker when the runner is gone (killed): it starts no further run, and a run in progress
    first stops as on a Ctrl-C, its lock marked as stopping so that a rerun waits for it."""
    global _STOP
    os.setpgrp()
    _STOP = stop
    threading.Thread(target=_watch_runner, args=(os.getppid(),), daemon=True).start()


def _watch_runner(runner: int) -> None:
    signalled = False
    while True:
        time.sleep(WATCH_S)
        if os.getppid() == runner:
            continue
        _ORPHANED.set()
        if not _TRAINING.is_set():  # idle, or the run has checkpointed and returned: nobody waits for us
            os._exit(0)
        if not signalled:
            for held in lock.held_locks():
                held.mark_stopping()
            os.kill(os.getpid(), signal.SIGTERM)  # the trainer finishes the episode and checkpoints
            signalled = True


def _raise_interrupt(signum, frame):
    """SIGINT or SIGTERM to the grid's runner: stop as Ctrl-C does."""
    raise KeyboardInterrupt


def run_local(runs: list[Run], out: Path, workers: int, cores: int, progress: bool | None = None) -> dict[str, int]:
    """Run the grid `workers` at a time in local processes, each with cores // workers torch threads.

    Ctrl-C (SIGINT, even where it was inherited ignored) or SIGTERM stops the grid: runs not started are
    cancelled, runs in progress finish their episode and checkpoint (a second Ctrl-C stops them at once);
    they count as `stopped` and the next `lcsac run` resumes them."""
    threads = max(1, cores // workers)
    todo, counts, bar = _plan(runs, out, progress)
    ctx = multiprocessing.get_context("spawn")
    # SIGINT too, explicitly: a runner started in a script's background (`nohup lcsac run ... &`) inherits
    # SIGINT ignored, and `kill -INT` must stop it as it stops `lcsac train`
    stop = ctx.Event()
    previous = {s: signal.signal(s, _raise_interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                                    initargs=(stop,)) as pool:
            futures = {pool.submit(run_one, str(out / r.path), r.config.to_dict(), threads): r for r in todo}
            pending, stops = set(futures), 0
            while pending:
                try:
                    done, pending = concurrent.futures.wait(pending, return_when=concurrent.futures.FIRST_COMPLETED)
                except KeyboardInterrupt:
                    stops += 1
                    stop.set()
                    _stop_workers(pool, pending, stops)
                    continue
                for future in done:
                    _count(counts, out, futures[future], _result(future), bar)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        bar.close()
    return counts


def _result(future: concurrent.futures.Future) -> str:
    if future.cancelled():
        return "stopped"
    try:
        return future.result()
    except KeyboardInterrupt:  # a second stop signal ended the run at once, without a checkpoint
        return "stopped"
    except BrokenProcessPool:  # a worker process died (killed from outside)
        return "busy: its worker process died (killed?); running the grid again resumes it"


def _stop_workers(pool: concurrent.futures.ProcessPoolExecutor, pending: set, stops: int) -> None:
    """Cancel the runs not started and pass the stop on to every worker as one SIGTERM."""
    for future in pending:
        future.cancel()
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError):  # it may have exited meanwhile
            os.kill(process.pid, signal.SIGTERM)
    print("\nlcsac: stopping the grid: runs in progress finish their episode and checkpoint"
          + (" (again to stop them at once)" if stops == 1 else "; stopping them at once"), flush=True)


def run_ray(runs: list[Run], out: Path, workers: int, cores_per_run: int = 1, address: str | None = None,
            progress: bool | None = None) -> dict[str, int]:
    """The same grid on a Ray cluster (`address`), or on a local Ray instance when it is None; the result
    layout is the same as `run_local`'s. `out` must be reachable from every node (a shared filesystem)."""
    try:
        import ray
    except ImportError:
        raise ConfigError("--backend ray needs Ray: pip install 'lcsac[ray]'") from None

    started = not ray.is_initialized()
    if started:
        if address is None:  # Ray runs its workers at nice 15: a local grid would yield to any other process
            os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(address=address, num_cpus=None if address else workers * cores_per_run,
                 include_dashboard=False, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=cores_per_run)(run_one)
        todo, counts, bar = _plan(runs, out, progress)
        # run_one records a run's exception and returns "failed", so no task error reaches the driver; a lost
        # worker (a killed process or node) is retried by Ray and resumes from the run's checkpoint
        refs = {remote.remote(str((out / r.path).resolve()), r.config.to_dict(), cores_per_run): r for r in todo}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            _count(counts, out, refs[done[0]], ray.get(done[0]), bar)
        bar.close()
        return counts
    finally:
        if started:
            ray.shutdown()


def write_record(spec: dict, scale: float, out: Path, only: list[str] | None = None) -> None:
    out.mkdir(parents=True, exist_ok=True)
    record = {**spec, "scale": scale, **({"only": list(only)} if only else {})}
    atomic.write_text(out / "experiment.yaml", yaml.safe_dump(record, sort_keys=False))
