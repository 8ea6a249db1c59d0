"""The training loop of Algorithm 1, the same for every algorithm, and the public API on top of it.

Every env step: act with the context in hand (the algorithm's `History`), store the step, compute the next
context, and run whatever updates the algorithm's schedule has due (`Algorithm.update`). Every `eval_every`
steps: evaluation on a separate env. `SAC`, `LCSAC` and `RSAC` (`lcsac.training.models`) are this trainer
with their algorithm.

Checkpoints are taken at episode ends (the first one after every `checkpoint_every` steps, on Ctrl-C
or SIGTERM, and at the end), where the whole run state is plain data: networks, optimisers, buffers,
RNG states and the counters of `RunState` (lcsac/run_state.py, which saves and restores all of it).
Resuming from one continues exactly as if the run had never stopped.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from lcsac import algorithms, envs
from lcsac.config import ALGORITHMS, Config, ConfigError
from lcsac.evaluation.evaluate import ContextSamples, evaluate, make_eval_env
from lcsac.evaluation.policy import Policy
from lcsac.training import checkpoint, lock
from lcsac.training import run_dir as run_files
from lcsac.training.logger import EVAL_COLUMNS, HELD_OUT_COLUMNS, RunLogger
from lcsac.training.run_state import RunState, restore_run, save_run

RESUMABLE_CHANGES = ("steps", "device", "threads")  # config fields a resume may change


def config_changes(saved: Config, now: Config, ignore=RESUMABLE_CHANGES) -> dict[str, tuple[Any, Any]]:
    """field -> (saved value, value now) for every field outside `ignore` where a run's saved config and the
    config it is resumed (or re-run) with differ (`auto` compared as it resolves)."""
    before, after = saved.saved_dict(), now.saved_dict()
    return {k: (v, after[k]) for k, v in before.items() if k not in ignore and after[k] != v}


DEAD_SATURATED, DEAD_STD = 0.95, 1e-3  # a context this saturated, or with this little spread, is dead


class TrainingError(RuntimeError):
    """The run cannot go on (non-finite values, a failing environment); the last checkpoint is kept."""


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def seed_everything(seed: int) -> None:
    import random

    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


class Trainer:
    """Train and evaluate one algorithm (`config.algo`) on a Gymnasium environment.

    >>> model = Trainer(Config(env="lcsac/PointGoal-v0", steps=20_000))
    >>> model.learn(out="runs/demo")      # doctest: +SKIP
    >>> model.evaluate(episodes=10)       # doctest: +SKIP
    """

    algo: str | None = None  # set by the public classes (`lcsac.training.models`): the algorithm they train

    def __init__(self, config: Config | None = None, **overrides) -> None:
        config = config or Config()
        if self.algo is not None and config.algo != self.algo:
            overrides = {"algo": self.algo, **overrides}
        self.config = cfg = config.replace(**overrides) if overrides else config
        if cfg.algo not in ALGORITHMS:
            raise ConfigError(f"algo={cfg.algo} is not one of lcsac's algorithms ({', '.join(ALGORITHMS)}): "
                              "a Stable-Baselines3 baseline runs through lcsac.experiments.sb3.Baseline")
        if cfg.device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError(f"device={cfg.device}: CUDA is not available on this machine (use cpu)")
        torch.set_num_threads(cfg.threads or available_cores())
        seed_everything(cfg.seed)
        self.env = envs.make(cfg.env, cfg.max_episode_steps)
        self.eval_env = make_eval_env(cfg)
        held_out = envs.held_out_id(cfg.env)  # evaluated beside the training tasks, where the env has them
        self.held_out_env = make_eval_env(cfg, held_out) if held_out else None
        self.env.action_space.seed(cfg.seed)
        self.algorithm = algorithms.build(cfg, self.env.observation_space, self.env.action_space)
        self.history = self.algorithm.history(training=True)
        self.run = RunState(next_checkpoint=cfg.checkpoint_every)  # everything a checkpoint's meta holds
        self.interrupted = False  # the last `learn` stopped early on a signal
        self._warned_dead = False
        self._stop = threading.Event()
        self._start = time.perf_counter()

    # ------------------------------------------------------------------ public API
    @property
    def step(self) -> int:
        """Env steps taken so far."""
        return self.run.step

    @property
    def eval_history(self) -> list[dict]:
        """Every evaluation row so far (the rows of eval.csv)."""
        return self.run.eval_history

    def policy(self, deterministic: bool = True) -> Policy:
        """The agent acting step by step in a loop of your own: `reset(obs)`, `act(obs)`, `observe(reward,
        next_obs)` (lcsac.policy); its actions are those of `evaluate`."""
        return Policy(self.algorithm, deterministic)

    def nbytes(self) -> int:
        """About the size of one checkpoint."""
        return self.algorithm.nbytes()

    def evaluate(self, episodes: int | None = None, samples: ContextSamples | None = None
                 ) -> dict[str, float | None]:
        """Return mean and std, success rate and `probe_r2` (None where they do not apply); `samples`
        receives the contexts acted with and the hidden tasks (for `lcsac probe`)."""
        return evaluate(self.algorithm, self.eval_env, episodes or self.config.eval_episodes, samples)

    def learn(self, out: str | Path | None = None, progress: bool | None = None) -> list[dict]:
        """Train up to `config.steps` env steps; returns the evaluation rows (also in `out/eval.csv`).

        `progress=None` shows a progress bar only when stderr is a terminal. With `out`, a checkpoint is
        kept in `out/checkpoint` and Ctrl-C or SIGTERM stops at the next episode end after saving one.
        `out` is locked for as long as it is written to: a second writer gets `lock.LockError` first.
        """
        if out is None:
            return self._learn(None, progress)
        with lock.hold(out) as held:
            return self._learn(Path(out), progress, held.check)

    def _learn(self, out: Path | None, progress: bool | None, guard=None) -> list[dict]:
        """`guard`: raises unless `out`'s lock is still this process's; called before every write there."""
        cfg, run = self.config, self.run
        logger = self._start_logging(out, guard) if out is not None else None
        self._start = time.perf_counter()
        bar = tqdm(total=cfg.steps, initial=run.step, unit="step", dynamic_ncols=True, smoothing=0.05,
                   disable=None if progress is None else not progress)
        if run.step == 0:
            self._evaluate(logger, bar)  # the untrained policy, step 0
        restore = _catch_stop_signals(self._stop) if out is not None else None
        try:
            while run.step < cfg.steps:
                if run.needs_reset:
                    self._reset_episode()
                run.step += 1
                self._env_step()
                self._updates()
                if logger and run.step % cfg.log_every == 0:
                    self._log_train(logger)
                if run.step % cfg.eval_every == 0 or run.step == cfg.steps:
                    self._evaluate(logger, bar)
                bar.update(1)
                if out is not None and run.needs_reset:  # an episode just ended
                    if self._stop.is_set():
                        self.interrupted = True
                        break
                    if run.step >= run.next_checkpoint:
                        run.next_checkpoint += cfg.checkpoint_every
                        self._save(out / run_files.CHECKPOINT, logger, guard)
            if out is not None:
                self._save(out / run_files.CHECKPOINT, logger, guard)
        finally:
            bar.close()
            if restore:
                restore()
            if logger:
                logger.close()
        return self.eval_history

    # ------------------------------------------------------------------ one step of Algorithm 1
    def _reset_episode(self) -> None:
        seed = None if self.run.seeded else self.config.seed
        self.run.seeded = True
        self.obs, _ = self._call_env(lambda: self.env.reset(seed=seed))
        self._check_finite("observation", self.obs)
        self.history.reset()
        self.run.needs_reset = False

    def _env_step(self) -> None:
        cfg, algorithm, run = self.config, self.algorithm, self.run
        context = self.history.context  # c_t, as the algorithm last left it
        if run.step <= cfg.update_start:
            act = self.env.action_space.sample()
        else:
            act = algorithm.act(self.obs, context)
            self._check_finite("action", act)
        next_obs, rew, terminated, truncated, _ = self._call_env(lambda: self.env.step(act))
        rew = float(rew)
        self._check_finite("observation", next_obs)
        self._check_finite("reward", rew)
        next_context = self.history.push(self.obs, act, rew)
        algorithm.store(self.obs, act, rew, next_obs, terminated, truncated, context, next_context)
        self.obs = next_obs
        run.episode_return += rew
        if terminated or truncated:
            run.episode_returns.append(run.episode_return)
            run.episode_return = 0.0
            run.needs_reset = True

    def _updates(self) -> None:
        if self.run.step >= self.config.update_start:
            for burst in self.algorithm.update(self.run.step):
                self._collect(burst)

    def _collect(self, burst: list[dict[str, torch.Tensor]]) -> None:
        """Keep a burst's statistics for train.csv; one host sync per burst checks they are finite."""
        if not burst:
            return
        stacked = {key: torch.stack([u[key] for u in burst]) for key in burst[0]}
        finite = torch.stack([v.isfinite().all() for v in stacked.values()]).cpu().numpy()
        if not finite.all():
            bad = [key for key, ok in zip(stacked, finite, strict=True) if not ok]
            raise TrainingError(f"step {self.step}: non-finite {', '.join(bad)} in an update")
        for key, values in stacked.items():
            self.run.stats.setdefault(key, []).append(values)

    def _check_finite(self, quantity: str, value) -> None:
        if not np.isfinite(value).all():
            raise TrainingError(f"step {self.step}: non-finite {quantity} {np.asarray(value).tolist()!r}")

    def _call_env(self, fn, during: str = ""):
        try:
            return fn()
        except (TrainingError, KeyboardInterrupt):
            raise
        except Exception as e:
            raise TrainingError(f"environment {self.config.env} raised at step {self.step}{during}: "
                                f"{type(e).__name__}: {e}") from e

    # ------------------------------------------------------------------ evaluation and logs
    def _wall(self) -> float:
        """Training wall-clock seconds, over every session of the run."""
        return self.run.wall_s + time.perf_counter() - self._start

    def _evaluate(self, logger: RunLogger | None, bar: tqdm) -> None:
        result = self._call_env(self.evaluate, during=" (evaluation)")
        if self.held_out_env is not None:
            held = self._call_env(lambda: evaluate(self.algorithm, self.held_out_env, self.config.eval_episodes),
                                  during=" (evaluation on the held-out tasks)")
            result.update(held_out_return_mean=held["return_mean"], held_out_success_mean=held["success_mean"])
        row = {"step": self.step, **result, "wall_s": round(self._wall(), 3)}
        self.eval_history.append(row)
        bar.set_postfix(eval_return=f"{row['return_mean']:.2f}", refresh=False)
        if logger:
            logger.eval_row(row)

    def _log_train(self, logger: RunLogger) -> None:
        run = self.run
        row = {key: torch.cat(values).float().mean().item() for key, values in run.stats.items()}
        row["episode_return"] = float(np.mean(run.episode_returns)) if run.episode_returns else None
        row["steps_per_s"] = run.step / max(self._wall(), 1e-9)
        logger.train_row(run.step, row)
        self._warn_if_dead(row)
        run.stats.clear()
        run.episode_returns.clear()

    def _warn_if_dead(self, row: dict) -> None:
        """Once a run: say so when the context has died (every entry at ±1, or no spread left), so that
        nobody finds out at the end; it is then SAC with constant inputs."""
        saturated, std = row.get("saturated"), row.get("context_std")
        dead = (saturated is not None and saturated > DEAD_SATURATED) or (std is not None and std < DEAD_STD)
        if dead and not self._warned_dead:
            self._warned_dead = True
            print(f"lcsac: warning: step {self.step}: the context looks dead (saturated {saturated}, context_std "
                  f"{std:.2g}): the actor and critics get near-constant inputs; see README, 'A tanh context can "
                  "die'", file=sys.stderr)

    def _start_logging(self, out: Path, guard) -> RunLogger:
        out.mkdir(parents=True, exist_ok=True)
        guard()
        self.config.to_yaml(out / run_files.CONFIG)
        columns = [*self.algorithm.stat_columns, "episode_return", "steps_per_s"]
        evals = EVAL_COLUMNS + (HELD_OUT_COLUMNS if self.held_out_env is not None else [])
        return RunLogger(out, columns, keep_rows=self.run.log_rows, guard=guard, eval_columns=evals)

    # ------------------------------------------------------------------ checkpoints
    def _save(self, directory: Path, logger: RunLogger | None, guard) -> None:
        """A full checkpoint (only at an episode end, or at the very end of the run), written only while
        `guard` finds the lock held."""
        if logger is not None:
            self.run.log_rows = list(logger.rows)
        self.run.wall_s, self._start = self._wall(), time.perf_counter()  # fold this session's time in
        save_run(directory, self.run, self.algorithm, self.config, self._generators(), guard)

    def _generators(self) -> dict[str, np.random.Generator]:
        found = {"env": self.env.unwrapped.np_random, "env_action": self.env.action_space.np_random,
                 "eval_env": self.eval_env.unwrapped.np_random,
                 "eval_action": self.eval_env.action_space.np_random}
        if self.held_out_env is not None:
            found.update(held_out_env=self.held_out_env.unwrapped.np_random,
                         held_out_action=self.held_out_env.action_space.np_random)
        return found

    def save(self, directory: str | Path) -> None:
        """Save this model's full state (networks, optimisers, buffers, RNG states) to `directory`, under
        the lock of the run it is in (`RUN/checkpoint`) or else its own (beside it: the save replaces it)."""
        directory = Path(directory)
        if (directory / run_files.CONFIG).exists():
            raise ConfigError(f"{directory}: is a run directory, which a checkpoint would replace; save into "
                              f"{directory / run_files.CHECKPOINT}")
        in_run = (directory.parent / run_files.CONFIG).exists()
        with (lock.hold(directory.parent) if in_run else
              lock.DirectoryLock(directory.parent, name=f".{directory.name}{lock.LOCK_FILE}")) as held:
            self._save(directory, None, held.check)

    @classmethod
    def load(cls, run_dir: str | Path, device: str | None = None, resume: bool = False,
             **overrides) -> Trainer:
        """The model of a run directory (its `config.yaml` and checkpoint).

        With `resume=True` everything is restored (buffers, RNG states, counters) so that `learn(out=run_dir)`
        continues the run exactly; `overrides` may change only steps, device and threads.
        """
        run_dir = Path(run_dir)
        if not (run_dir / run_files.CONFIG).exists():
            raise ConfigError(f"{run_dir}: not a run directory (no {run_files.CONFIG})")
        config = Config.from_yaml(run_dir / run_files.CONFIG)
        changes = {k: v for k, v in {**overrides, "device": device}.items() if v is not None}
        if set(changes) - set(RESUMABLE_CHANGES):
            raise ConfigError(f"a resumed run may change only {', '.join(RESUMABLE_CHANGES)}; "
                              f"got {', '.join(sorted(set(changes) - set(RESUMABLE_CHANGES)))}")
        config = config.replace(**changes) if changes else config
        state, meta, arrays = checkpoint.load(run_dir / run_files.CHECKPOINT, config.device, with_arrays=resume)
        saved = Config.from_dict(meta["config"])
        differ = [f"{k}: checkpoint {v!r}, now {x!r}" for k, (v, x) in config_changes(saved, config).items()]
        if differ:
            raise checkpoint.CheckpointError(f"{run_dir}: {run_files.CONFIG} does not match the checkpoint "
                                             f"({'; '.join(differ)})")
        if cls.algo is not None and cls.algo != config.algo:
            raise ConfigError(f"{run_dir}: the run is algo={config.algo}; load it with {cls.__name__}'s base, "
                              "Trainer.load")
        model = cls(config)
        try:
            model.algorithm.load_state_dict(state["agent"])
        except (KeyError, ValueError, RuntimeError) as e:
            raise checkpoint.CheckpointError(f"{run_dir}: checkpoint does not fit this config ({e})") from None
        if resume:
            model.run = restore_run(state, meta, arrays, model.algorithm, model._generators())
        else:
            model.run.step = int(meta["step"])
        return model


def _catch_stop_signals(stop: threading.Event):
    """First Ctrl-C / SIGTERM: stop at the next episode end with a checkpoint. Second: stop now."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()
        print(f"\nlcsac: {signal.Signals(signum).name}: finishing the episode and saving a checkpoint "
              "(again to stop at once)", flush=True)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    return lambda: [signal.signal(s, h) for s, h in previous.items()]

