"""The training loop of Algorithm 1 and the public `LCSAC` API.

Every env step: act with c_t from the current episode's history, store the step in D_c and D_rl, and
compute c_{t+1}. Every N_rl steps: N_rl · rl_updates_per_step SAC updates. Every N_c steps:
N_c · context_updates_per_step encoder updates. Every `eval_every` steps: evaluation on a separate env.
"""

from __future__ import annotations

import os
import random
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from lcsac import checkpoint, envs
from lcsac.agent import Agent
from lcsac.config import Config, ConfigError
from lcsac.evaluation import evaluate
from lcsac.logger import RunLogger


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def seed_everything(seed: int) -> None:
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
        if cfg.device.startswith("cuda") and not torch.cuda.is_available():
            raise ConfigError(f"device={cfg.device}: CUDA is not available on this machine (use cpu)")
        torch.set_num_threads(cfg.threads or available_cores())
        seed_everything(cfg.seed)
        self.env = envs.make(cfg.env, cfg.max_episode_steps)
        self.eval_env = envs.make(cfg.env, cfg.max_episode_steps)
        self.env.action_space.seed(cfg.seed)
        self.eval_env.action_space.seed(cfg.seed + 1)
        self.eval_env.reset(seed=cfg.seed + 1_000_003)  # its own stream, independent of training
        self.agent = Agent(cfg, self.env.observation_space, self.env.action_space)
        self.step = 0
        self.eval_history: list[dict] = []

    # ------------------------------------------------------------------ public API
    def evaluate(self, episodes: int | None = None) -> dict[str, float | None]:
        return evaluate(self.agent, self.eval_env, episodes or self.config.eval_episodes)

    def learn(self, out: str | Path | None = None, progress: bool | None = None) -> list[dict]:
        """Train for `config.steps` env steps; returns the evaluation rows (also in `out/eval.csv`).

        `progress=None` shows a progress bar only when stderr is a terminal.
        """
        cfg, agent = self.config, self.agent
        out = Path(out) if out is not None else None
        logger = self._start_run(out) if out is not None else None
        start = time.perf_counter()
        bar = tqdm(total=cfg.steps, unit="step", disable=None if progress is None else not progress,
                   dynamic_ncols=True, smoothing=0.05)
        stats: dict[str, list] = defaultdict(list)
        episode_returns: list[float] = []

        def log_eval() -> None:
            row = {"step": self.step, **self.evaluate(), "wall_s": round(time.perf_counter() - start, 3)}
            self.eval_history.append(row)
            bar.set_postfix(eval_return=f"{row['return_mean']:.2f}", refresh=False)
            if logger:
                logger.eval_row(row)

        history = agent.history(training=True)
        obs, _ = self.env.reset(seed=cfg.seed)
        context = history.reset() if history is not None else np.zeros(0, np.float32)
        episode_return = 0.0
        log_eval()  # the untrained policy, step 0
        try:
            while self.step < cfg.steps:
                self.step += 1
                if self.step <= cfg.update_start:
                    act = self.env.action_space.sample()
                else:
                    act = agent.act(obs, context)
                next_obs, rew, terminated, truncated, _ = self.env.step(act)
                rew = float(rew)
                next_context = history.push(obs, act, rew) if history is not None else context
                agent.store(obs, act, rew, next_obs, terminated, truncated, context, next_context)
                obs, context = next_obs, next_context
                episode_return += rew
                if terminated or truncated:
                    episode_returns.append(episode_return)
                    episode_return = 0.0
                    obs, _ = self.env.reset()
                    context = history.reset() if history is not None else context

                if self.step >= cfg.update_start:
                    if self.step % cfg.rl_update_every == 0:
                        for _ in range(cfg.burst(cfg.rl_update_every, cfg.rl_updates_per_step)):
                            _append(stats, agent.update_rl())
                    train_encoder = history is not None and not cfg.freeze_encoder
                    if train_encoder and self.step % cfg.context_update_every == 0:
                        for _ in range(cfg.burst(cfg.context_update_every, cfg.context_updates_per_step)):
                            _append(stats, agent.update_encoder())
                        context = history.refresh()  # act with the updated encoder from now on
                if logger and self.step % cfg.log_every == 0:
                    row = _means(stats)
                    row["episode_return"] = float(np.mean(episode_returns)) if episode_returns else None
                    row["steps_per_s"] = self.step / (time.perf_counter() - start)
                    logger.train_row(self.step, row)
                    stats.clear()
                    episode_returns.clear()
                if self.step % cfg.eval_every == 0 or self.step == cfg.steps:
                    log_eval()
                bar.update(1)
        finally:
            bar.close()
            if logger:
                self.save(out / "checkpoint")
                logger.close()
        return self.eval_history

    # ------------------------------------------------------------------ checkpoints
    def save(self, directory: str | Path) -> None:
        checkpoint.save(Path(directory), self.agent.state_dict(),
                        {"step": self.step, "config": self.config.to_dict()})

    @classmethod
    def load(cls, run_dir: str | Path, device: str | None = None) -> LCSAC:
        """The model of a run directory (its `config.yaml` and final checkpoint)."""
        run_dir = Path(run_dir)
        config = Config.from_yaml(run_dir / "config.yaml")
        if device is not None:
            config = config.replace(device=device)
        model = cls(config)
        state, meta = checkpoint.load(run_dir / "checkpoint", config.device)
        model.agent.load_state_dict(state)
        model.step = int(meta["step"])
        return model

    def _start_run(self, out: Path) -> RunLogger:
        out.mkdir(parents=True, exist_ok=True)
        self.config.to_yaml(out / "config.yaml")
        columns = ["loss_q", "loss_pi", "alpha", "q_mean", "entropy"]
        if self.agent.encoder is not None:
            columns += ["loss_infonce", "infonce_acc"]
            columns += ["loss_kl"] if self.config.beta_kl > 0 else []
            columns += ["loss_critic_encoder"] if self.config.beta_critic > 0 else []
        return RunLogger(out, [*columns, "episode_return", "steps_per_s"])


def _append(stats: dict[str, list], update: dict[str, torch.Tensor]) -> None:
    for key, value in update.items():
        stats[key].append(value)


def _means(stats: dict[str, list]) -> dict[str, float]:
    """One host sync per logged row: the mean of every statistic since the last row."""
    return {key: torch.stack(values).float().mean().item() for key, values in stats.items() if values}
