"""PPO, DDPG, TD3 and SAC baselines from Stable-Baselines3 (`--algo sb3-ppo|sb3-ddpg|sb3-td3|sb3-sac`).

The paper took its baselines from Spinning Up with their defaults; these use Stable-Baselines3's defaults.
They train on the same environments and are evaluated by exactly lcsac's protocol (a separate env, the
deterministic action, `eval_episodes` every `eval_every` steps), writing the same `eval.csv`, so every
curve in a figure is comparable. Their final weights are saved as a plain tensor file (no pickles);
baseline runs cannot be resumed.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from lcsac import envs
from lcsac.config import SB3_ALGOS, Config, ConfigError
from lcsac.context.history import NoContext
from lcsac.evaluation.evaluate import evaluate, make_eval_env
from lcsac.training import checkpoint, lock
from lcsac.training import run_dir as run_files
from lcsac.training.logger import RunLogger


class _Predictor:
    """Adapts an SB3 model to what `evaluate` needs: no context, deterministic actions."""

    def __init__(self, model) -> None:
        self.model = model

    def history(self, training: bool) -> NoContext:
        return NoContext()

    def act(self, obs, context, deterministic: bool = True) -> np.ndarray:
        return self.model.predict(obs, deterministic=deterministic)[0]


def _sb3_class(algo: str):
    try:
        import stable_baselines3 as sb3
    except ImportError:
        raise ConfigError(f"algo={algo} needs Stable-Baselines3: pip install 'lcsac[bench]' "
                          "(or pip install stable-baselines3)") from None
    return {"sb3-ppo": sb3.PPO, "sb3-ddpg": sb3.DDPG, "sb3-td3": sb3.TD3, "sb3-sac": sb3.SAC}[algo]


def make_trainer(config: Config):
    """The trainer for `config.algo`: a `Trainer` for lcsac's own algorithms, a `Baseline` for sb3-*."""
    if config.algo in SB3_ALGOS:
        return Baseline(config)
    from lcsac.training.trainer import Trainer

    return Trainer(config)


class Baseline:
    """Train an SB3 algorithm in chunks of `eval_every` steps, evaluating after each chunk."""

    def __init__(self, config: Config) -> None:
        self.config = cfg = config
        cls = _sb3_class(cfg.algo)
        torch.set_num_threads(cfg.threads or 1)
        self.env = envs.make(cfg.env, cfg.max_episode_steps)
        self.eval_env = make_eval_env(cfg)
        self.model = cls("MlpPolicy", self.env, seed=cfg.seed, device=cfg.device, verbose=0)
        self.step = 0
        self.interrupted = False
        self.eval_history: list[dict] = []

    def evaluate(self, episodes: int | None = None) -> dict:
        return evaluate(_Predictor(self.model), self.eval_env, episodes or self.config.eval_episodes)

    def nbytes(self) -> int:
        return 0  # SB3 keeps its own buffers; only the policy weights are saved

    def learn(self, out: str | Path | None = None, progress: bool | None = None) -> list[dict]:
        """Train and evaluate; `out` (locked while written) receives the same files as an lcsac run."""
        if out is None:
            return self._learn(None)
        with lock.hold(out) as held:
            return self._learn(Path(out), held.check)

    def _learn(self, out: Path | None, guard=None) -> list[dict]:
        cfg = self.config
        logger = None
        if out is not None:
            out = Path(out)
            out.mkdir(parents=True, exist_ok=True)
            guard()
            cfg.to_yaml(out / run_files.CONFIG)
            logger = RunLogger(out, ["steps_per_s"], guard=guard)
        start = time.perf_counter()

        def log_eval() -> None:
            row = {"step": self.step, **self.evaluate(), "wall_s": round(time.perf_counter() - start, 3)}
            self.eval_history.append(row)
            if logger:
                logger.eval_row(row)

        log_eval()
        while self.step < cfg.steps:
            chunk = min(cfg.eval_every - self.step % cfg.eval_every, cfg.steps - self.step)
            self.model.learn(total_timesteps=chunk, reset_num_timesteps=self.step == 0, progress_bar=False)
            self.step = int(self.model.num_timesteps)  # PPO finishes its rollout, so it may run past
            log_eval()
            if logger:
                logger.train_row(self.step, {"steps_per_s": self.step / (time.perf_counter() - start)})
        if logger:
            weights = {k: v.detach().cpu() for k, v in self.model.policy.state_dict().items()}
            checkpoint.save(out / run_files.CHECKPOINT, {"policy": weights},  # the same atomic, pickle-free format
                            {"step": self.step, "complete": True, "config": cfg.saved_dict(), "baseline": cfg.algo},
                            guard=guard)
            logger.close()
        return self.eval_history
