"""The training loop of Algorithm 1 and the public `LCSAC` API.

Every env step: act with c_t from the current episode's history, store the step in D_c and D_rl, and
compute c_{t+1}. Every N_rl steps: N_rl · rl_updates_per_step SAC updates. Every N_c steps:
N_c · context_updates_per_step encoder updates. Every `eval_every` steps: evaluation on a separate env.

Checkpoints are taken at episode ends (the first one after every `checkpoint_every` steps, on Ctrl-C
or SIGTERM, and at the end), where the whole run state is plain data: networks, optimisers, buffers,
RNG states and counters. Resuming from one continues exactly as if the run had never stopped.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from lcsac import checkpoint, envs
from lcsac.agent import Agent
from lcsac.config import SB3_ALGOS, Config, ConfigError
from lcsac.evaluation import ContextSamples, evaluate
from lcsac.logger import RunLogger

RESUMABLE_CHANGES = ("steps", "device", "threads")  # config fields a resume may change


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


class LCSAC:
    """Train and evaluate LC-SAC (or plain SAC with `algo="sac"`) on a Gymnasium environment.

    >>> model = LCSAC(Config(env="lcsac/PointGoal-v0", steps=20_000))
    >>> model.learn(out="runs/demo")      # doctest: +SKIP
    >>> model.evaluate(episodes=10)       # doctest: +SKIP
    """

    def __init__(self, config: Config | None = None, **overrides) -> None:
        config = config or Config()
        self.config = cfg = config.replace(**overrides) if overrides else config
        if cfg.algo in SB3_ALGOS:
            raise ConfigError(f"algo={cfg.algo} is a Stable-Baselines3 baseline: use lcsac.baselines.Baseline")
        if cfg.device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError(f"device={cfg.device}: CUDA is not available on this machine (use cpu)")
        torch.set_num_threads(cfg.threads or available_cores())
        seed_everything(cfg.seed)
        self.env = envs.make_for_run(cfg.env, cfg.max_episode_steps, cfg.history_length)
        self.eval_env = envs.make_for_run(cfg.env, cfg.max_episode_steps, cfg.history_length)
        self.env.action_space.seed(cfg.seed)
        self.eval_env.action_space.seed(cfg.seed + 1)
        self.eval_env.reset(seed=cfg.seed + 1_000_003)  # its own stream, independent of training
        self.agent = Agent(cfg, self.env.observation_space, self.env.action_space)
        self.history = self.agent.history(training=True)
        # Run state (all of it is in a checkpoint).
        self.step = 0
        self.eval_history: list[dict] = []
        self.interrupted = False
        self._seeded = False  # the first reset of the training env uses config.seed
        self._needs_reset = True
        self._episode_return = 0.0
        self._episode_returns: list[float] = []
        self._stats: dict[str, list[torch.Tensor]] = defaultdict(list)
        self._next_checkpoint = cfg.checkpoint_every
        self._wall_offset = 0.0
        self._log_rows: tuple[int, int] | None = None
        self._stop = threading.Event()

    # ------------------------------------------------------------------ public API
    def nbytes(self) -> int:
        """About the size of one checkpoint."""
        return self.agent.nbytes()

    def evaluate(self, episodes: int | None = None, samples: ContextSamples | None = None
                 ) -> dict[str, float | None]:
        """Return mean and std, success rate and `probe_r2` (None where they do not apply); `samples`
        receives the contexts acted with and the hidden tasks (for `lcsac probe`)."""
        return evaluate(self.agent, self.eval_env, episodes or self.config.eval_episodes, samples)

    def learn(self, out: str | Path | None = None, progress: bool | None = None) -> list[dict]:
        """Train up to `config.steps` env steps; returns the evaluation rows (also in `out/eval.csv`).

        `progress=None` shows a progress bar only when stderr is a terminal. With `out`, a checkpoint is
        kept in `out/checkpoint` and Ctrl-C or SIGTERM stops at the next episode end after saving one.
        """
        cfg = self.config
        out = Path(out) if out is not None else None
        logger = self._start_logging(out) if out is not None else None
        self._start = time.perf_counter()
        bar = tqdm(total=cfg.steps, initial=self.step, unit="step", dynamic_ncols=True, smoothing=0.05,
                   disable=None if progress is None else not progress)
        if self.step == 0:
            self._evaluate(logger, bar)  # the untrained policy, step 0
        restore = _catch_stop_signals(self._stop) if out is not None else None
        try:
            while self.step < cfg.steps:
                if self._needs_reset:
                    self._reset_episode()
                self.step += 1
                self._env_step()
                self._updates()
                if logger and self.step % cfg.log_every == 0:
                    self._log_train(logger)
                if self.step % cfg.eval_every == 0 or self.step == cfg.steps:
                    self._evaluate(logger, bar)
                bar.update(1)
                if out is not None and self._needs_reset:  # an episode just ended
                    if self._stop.is_set():
                        self.interrupted = True
                        break
                    if self.step >= self._next_checkpoint:
                        self._next_checkpoint += cfg.checkpoint_every
                        self._save_run(out / "checkpoint", logger)
            if out is not None:
                self._save_run(out / "checkpoint", logger)
        finally:
            bar.close()
            if restore:
                restore()
            if logger:
                logger.close()
        return self.eval_history

    # ------------------------------------------------------------------ one step of Algorithm 1
    def _reset_episode(self) -> None:
        seed = None if self._seeded else self.config.seed
        self._seeded = True
        self.obs, _ = self._call_env(lambda: self.env.reset(seed=seed))
        self._check_finite("observation", self.obs)
        self.context = self.history.reset() if self.history is not None else np.zeros(0, np.float32)
        self._needs_reset = False

    def _env_step(self) -> None:
        cfg, agent = self.config, self.agent
        if self.step <= cfg.update_start:
            act = self.env.action_space.sample()
        else:
            act = agent.act(self.obs, self.context)
            self._check_finite("action", act)
        next_obs, rew, terminated, truncated, _ = self._call_env(lambda: self.env.step(act))
        rew = float(rew)
        self._check_finite("observation", next_obs)
        self._check_finite("reward", rew)
        next_context = self.history.push(self.obs, act, rew) if self.history is not None else self.context
        agent.store(self.obs, act, rew, next_obs, terminated, truncated, self.context, next_context)
        self.obs, self.context = next_obs, next_context
        self._episode_return += rew
        if terminated or truncated:
            self._episode_returns.append(self._episode_return)
            self._episode_return = 0.0
            self._needs_reset = True

    def _updates(self) -> None:
        cfg, agent = self.config, self.agent
        if self.step < cfg.update_start:
            return
        train_encoder = self.history is not None and not cfg.freeze_encoder
        if train_encoder and self.step == max(cfg.update_start, 1) and cfg.context_warmup_updates:
            self._train_encoder(cfg.context_warmup_updates)  # a context worth using before SAC starts
        if self.step % cfg.rl_update_every == 0:
            burst = agent.update_rl(cfg.burst(cfg.rl_update_every, cfg.rl_updates_per_step))
            self._collect(burst)
        if train_encoder and self.step % cfg.context_update_every == 0:
            self._train_encoder(cfg.burst(cfg.context_update_every, cfg.context_updates_per_step))

    def _train_encoder(self, updates: int) -> None:
        """A burst of encoder updates; then D_rl's contexts (with `refresh_contexts`) and the context in
        hand are recomputed, so that SAC learns from and acts with the encoder as it now is."""
        self._collect([self.agent.update_encoder() for _ in range(updates)])
        if self.config.refresh_contexts:
            self.agent.refresh_contexts()
        self.context = self.history.refresh()

    def _collect(self, burst: list[dict[str, torch.Tensor]]) -> None:
        """Keep a burst's statistics for train.csv; one host sync per burst checks they are finite."""
        stacked = {key: torch.stack([u[key] for u in burst]) for key in burst[0]}
        finite = torch.stack([v.isfinite().all() for v in stacked.values()]).cpu().numpy()
        if not finite.all():
            bad = [key for key, ok in zip(stacked, finite, strict=True) if not ok]
            raise TrainingError(f"step {self.step}: non-finite {', '.join(bad)} in an update")
        for key, values in stacked.items():
            self._stats[key].append(values)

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
        return self._wall_offset + time.perf_counter() - self._start

    def _evaluate(self, logger: RunLogger | None, bar: tqdm) -> None:
        result = self._call_env(self.evaluate, during=" (evaluation)")
        row = {"step": self.step, **result, "wall_s": round(self._wall(), 3)}
        self.eval_history.append(row)
        bar.set_postfix(eval_return=f"{row['return_mean']:.2f}", refresh=False)
        if logger:
            logger.eval_row(row)

    def _log_train(self, logger: RunLogger) -> None:
        row = {key: torch.cat(values).float().mean().item() for key, values in self._stats.items()}
        row["episode_return"] = float(np.mean(self._episode_returns)) if self._episode_returns else None
        row["steps_per_s"] = self.step / max(self._wall(), 1e-9)
        logger.train_row(self.step, row)
        self._stats.clear()
        self._episode_returns.clear()

    def _start_logging(self, out: Path) -> RunLogger:
        out.mkdir(parents=True, exist_ok=True)
        self.config.to_yaml(out / "config.yaml")
        columns = [*self.agent.stat_columns, "episode_return", "steps_per_s"]
        return RunLogger(out, columns, keep_rows=self._log_rows)

    # ------------------------------------------------------------------ checkpoints
    def _save_run(self, directory: Path, logger: RunLogger | None) -> None:
        """A full checkpoint (only at an episode end, or at the very end of the run)."""
        from lcsac import __version__

        if logger is not None:
            self._log_rows = tuple(logger.rows)
        state = {"agent": self.agent.state_dict(), "torch_rng": torch.get_rng_state(),
                 "stats": {key: torch.cat(values) for key, values in self._stats.items()}}
        rng = {"global": checkpoint.global_rng_state(), "agent": checkpoint.generator_state(self.agent.rng),
               **{name: checkpoint.generator_state(gen) for name, gen in self._generators().items()}}
        meta = {"lcsac_version": __version__, "step": self.step, "config": self.config.to_dict(),
                "complete": self.step >= self.config.steps, "mid_episode": not self._needs_reset,
                "seeded": self._seeded, "next_checkpoint": self._next_checkpoint,
                "episode_returns": self._episode_returns,
                "eval_history": self.eval_history, "log_rows": self._log_rows, "wall_s": self._wall(),
                "rng": rng}
        arrays = None
        if self.config.save_buffers:
            arrays = {f"rl/{k}": v for k, v in self.agent.rl_buffer.state_dict().items()}
            if self.agent.context_buffer is not None:
                arrays.update({f"dc/{k}": v for k, v in self.agent.context_buffer.state_dict().items()})
        checkpoint.save(directory, state, meta, arrays)

    def _generators(self) -> dict[str, np.random.Generator]:
        return {"env": self.env.unwrapped.np_random, "env_action": self.env.action_space.np_random,
                "eval_env": self.eval_env.unwrapped.np_random,
                "eval_action": self.eval_env.action_space.np_random}

    def save(self, directory: str | Path) -> None:
        """Save this model's full state (networks, optimisers, buffers, RNG states) to `directory`."""
        self._save_run(Path(directory), None)

    @classmethod
    def load(cls, run_dir: str | Path, device: str | None = None, resume: bool = False,
             **overrides) -> LCSAC:
        """The model of a run directory (its `config.yaml` and checkpoint).

        With `resume=True` everything is restored (buffers, RNG states, counters) so that `learn(out=run_dir)`
        continues the run exactly; `overrides` may change only steps, device and threads.
        """
        run_dir = Path(run_dir)
        if not (run_dir / "config.yaml").exists():
            raise ConfigError(f"{run_dir}: not a run directory (no config.yaml)")
        config = Config.from_yaml(run_dir / "config.yaml")
        changes = {k: v for k, v in {**overrides, "device": device}.items() if v is not None}
        if set(changes) - set(RESUMABLE_CHANGES):
            raise ConfigError(f"a resumed run may change only {', '.join(RESUMABLE_CHANGES)}; "
                              f"got {', '.join(sorted(set(changes) - set(RESUMABLE_CHANGES)))}")
        config = config.replace(**changes) if changes else config
        state, meta, arrays = checkpoint.load(run_dir / "checkpoint", config.device, with_arrays=resume)
        saved = Config.from_dict(meta["config"])
        differ = [f"{k}: checkpoint {v!r}, now {getattr(config, k)!r}" for k, v in saved.to_dict().items()
                  if k not in RESUMABLE_CHANGES and getattr(config, k) != v]
        if differ:
            raise checkpoint.CheckpointError(f"{run_dir}: config.yaml does not match the checkpoint "
                                             f"({'; '.join(differ)})")
        model = cls(config)
        try:
            model.agent.load_state_dict(state["agent"])
        except (KeyError, ValueError, RuntimeError) as e:
            raise checkpoint.CheckpointError(f"{run_dir}: checkpoint does not fit this config ({e})") from None
        model.step = int(meta["step"])
        if resume:
            model._restore_run(state, meta, arrays)
        return model

    def _restore_run(self, state: dict, meta: dict, arrays: dict | None) -> None:
        torch.set_rng_state(state["torch_rng"].cpu())  # map_location may have moved it to the GPU
        for key, values in state["stats"].items():
            self._stats[key] = [values]
        rng = meta["rng"]
        checkpoint.set_global_rng_state(rng["global"])
        checkpoint.set_generator_state(self.agent.rng, rng["agent"])
        for name, gen in self._generators().items():
            checkpoint.set_generator_state(gen, rng[name])
        if arrays is not None:
            self.agent.rl_buffer.load_state_dict({k[3:]: v for k, v in arrays.items() if k.startswith("rl/")})
            if self.agent.context_buffer is not None:
                self.agent.context_buffer.load_state_dict(
                    {k[3:]: v for k, v in arrays.items() if k.startswith("dc/")})
        # A checkpoint taken at the very end may be mid-episode: a longer run starts a new episode.
        self._needs_reset = True
        self._seeded = bool(meta["seeded"])
        self._next_checkpoint = int(meta["next_checkpoint"])
        self._episode_return = 0.0
        self._episode_returns = list(meta["episode_returns"])
        self.eval_history = list(meta["eval_history"])
        self._log_rows = tuple(meta["log_rows"]) if meta["log_rows"] is not None else None
        self._wall_offset = float(meta["wall_s"])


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
