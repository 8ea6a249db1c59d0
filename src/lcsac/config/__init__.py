"""One place for every option: the `Config` dataclass, its defaults, the paper's preset, and validation.

Every field is typed and range-checked before anything runs; `--set key=value`, YAML files and the
Python API all go through `Config.from_dict`, so a bad value is rejected the same way everywhere.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from lcsac.config.field_checks import check_annotations, check_field, coerce


class ConfigError(ValueError):
    """A config key or value that is not allowed; the message names the key and what is allowed."""


def _opt(default: Any, help: str, *, choices: tuple[str, ...] | None = None,
         low: float | None = None, high: float | None = None,
         low_open: bool = False, pattern: str | None = None) -> Any:
    meta = {"help": help, "choices": choices, "low": low, "high": high, "low_open": low_open, "pattern": pattern}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


# The algorithms by name, filled by `lcsac.algorithms.base.register` (an algorithm class says what `auto`
# means for it: its `critic_layer_norm` and `context_squash`).
ALGORITHMS: dict[str, Any] = {}
SB3_ALGOS = ("sb3-ppo", "sb3-ddpg", "sb3-td3", "sb3-sac")  # Stable-Baselines3 baselines (lcsac.experiments.sb3)

# The paper's algorithm and hyperparameters: `preset: paper` starts from these instead of the lcsac defaults
# (which differ where a measurement said so: docs/decisions.md).
PAPER = {
    "batch_size": 128, "lr": 3e-4, "gamma": 0.99, "tau": 0.005, "alpha": 0.2, "autotune_alpha": False,
    "hidden_sizes": [256, 256], "buffer_size": 1_000_000, "update_start": 2000, "rl_update_every": 50,
    "history_length": 0, "critic_layer_norm": "none",
    "context_dim": 5, "context_type": "deterministic", "context_squash": "none", "window": 20,
    "encoder_objective": "infonce", "beta_critic": 0.0, "beta_kl": 0.0, "refresh_contexts": False,
    "bootstrap_context": "next", "encoder_lr": 3e-4, "encoder_hidden": 128, "context_warmup_updates": 0,
    "context_update_every": 5000, "context_updates_per_step": 1.0, "eval_every": 10_000, "eval_episodes": 10,
}
PRESETS: dict[str, dict[str, Any]] = {"lcsac": {}, "paper": PAPER}


@dataclass
class Config:
    """Everything a run needs; `config.yaml` in a run directory is this, with `auto` resolved."""

    # --- the run ---
    preset: str = _opt("lcsac", "where the defaults come from: lcsac (the defaults below) or paper (the "
                       "published LC-SAC); fields set explicitly still win", choices=tuple(PRESETS))
    algo: str = _opt("lcsac", "algorithm: lcsac (with a learned context), sac (no context), rsac (recurrent "
                     "SAC: encoders of the episode trained by SAC's losses), or a Stable-Baselines3 baseline "
                     "(sb3-ppo, sb3-ddpg, sb3-td3, sb3-sac) with its own defaults")
    env: str = _opt("lcsac/PointGoal-v0", "environment id (`lcsac envs` lists the families and their options)")
    steps: int = _opt(100_000, "environment steps to train for", low=1)
    seed: int = _opt(0, "seed for torch, numpy, the environments and the action space", low=0)
    device: str = _opt("cpu", "torch device: cpu, cuda, cuda:N", pattern=r"cpu|cuda(:\d+)?")
    threads: int = _opt(0, "torch CPU threads (0: one per available core)", low=0)

    # --- SAC (paper eqs. 6-8) ---
    batch_size: int = _opt(128, "mini-batch size of SAC and of the encoder (windows per update, N)", low=2)
    lr: float = _opt(3e-4, "Adam learning rate of the actor and critics", low=0, low_open=True)
    gamma: float = _opt(0.99, "discount factor", low=0, high=1, low_open=True)
    tau: float = _opt(0.005, "Polyak coefficient of the target critics", low=0, high=1, low_open=True)
    alpha: float = _opt(0.2, "entropy coefficient (the initial value with autotune_alpha)", low=0)
    autotune_alpha: bool = _opt(False, "tune alpha towards entropy -|A| instead of keeping it fixed")
    hidden_sizes: list = _opt([256, 256], "hidden layer sizes of the actor and critic MLPs")
    buffer_size: int = _opt(1_000_000, "capacity in transitions of each replay buffer, D_c and D_rl", low=2)
    critic_layer_norm: str = _opt("auto", "LayerNorm after the critics' first hidden layer: first, none, or "
                                  "auto (first for lcsac, none for sac and rsac)", choices=("auto", "first", "none"))
    history_length: int = _opt(0, "sac: K, the actor and critics see concat(s, the last K transitions (s, a, r)), "
                               "zeros before the episode start (raw-history SAC; 0: off)", low=0)

    # --- context encoder and its objective (paper eqs. 4-5) ---
    context_dim: int = _opt(5, "d: context vector size (lcsac; rsac's is rnn_hidden)", low=1)
    context_type: str = _opt("deterministic", "deterministic (mu) or probabilistic (mu, log_std)",
                             choices=("deterministic", "probabilistic"))
    context_squash: str = _opt("auto", "tanh bounds mu to [-1, 1], none is the paper's linear head; auto: "
                               "tanh for lcsac (rsac's context is its LSTM's output: none)",
                               choices=("auto", "tanh", "none"))
    window: int = _opt(20, "l: transitions per context window", low=1)
    encoder_objective: str = _opt("reward", "what trains the encoder: reward (decode the rewards and state "
                                  "changes around the window from (c, s, a)) or infonce (predict the next "
                                  "transition against in-batch negatives, paper eq. 4; infonce-s: the next s alone)",
                                  choices=("infonce", "infonce-s", "reward"))
    beta_critic: float = _opt(0.0, "beta_1: weight of the critic loss in the encoder objective", low=0)
    beta_kl: float = _opt(0.0, "beta_2: weight of KL(q(c|e) || N(0, I)) (probabilistic context)", low=0)
    refresh_contexts: bool = _opt(True, "after every encoder burst recompute the contexts stored in D_rl with "
                                  "the new encoder (false: as stored at collection time, the paper's)")
    bootstrap_context: str = _opt("start", "the context of V(s', .) in the TD target: start (c at an episode's "
                                  "first step, where the window was empty, c' elsewhere) or next (c' at every "
                                  "step, the paper's)", choices=("start", "next"))
    encoder_lr: float = _opt(3e-3, "Adam learning rate of the encoder and its objective", low=0, low_open=True)
    encoder_hidden: int = _opt(64, "width of LC-SAC's encoder's Linear-LSTM-Linear layers", low=1)

    # --- recurrent SAC (algo=rsac; its encoders are fed from each episode's start) ---
    segment_length: int = _opt(64, "rsac: L, env steps per training segment (masked past the episode end)", low=1)
    rnn_hidden: int = _opt(128, "rsac: width of each encoder's LSTM, whose output (at this width) is the "
                           "context the actor and critics see", low=1)
    segment_batch_size: int = _opt(8, "rsac: segments per SAC update", low=1)

    # --- schedule (Algorithm 1) ---
    update_start: int = _opt(2000, "random actions and no updates for this many steps", low=0)
    rl_update_every: int = _opt(50, "N_rl: every this many env steps, as many SAC updates", low=1)
    context_warmup_updates: int = _opt(2000, "encoder updates run once at update_start, before the first SAC "
                                       "update, so that SAC starts from a context that carries the task", low=0)
    context_update_every: int = _opt(5000, "N_c: run encoder updates every this many env steps", low=1)
    context_updates_per_step: float = _opt(0.1, "encoder updates per env step in each burst", low=0, low_open=True)

    # --- evaluation and checkpoints ---
    eval_every: int = _opt(10_000, "evaluate every this many env steps (and write train.csv rows every "
                           "1000 steps, or every eval_every if that is less)", low=1)
    eval_episodes: int = _opt(10, "episodes per evaluation (deterministic action, c = mu)", low=1)
    max_episode_steps: int = _opt(0, "truncate episodes after this many steps (0: the env's own limit)", low=0)
    checkpoint_every: int = _opt(50_000, "checkpoint at the first episode end after every this many steps", low=1)

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check every field's type and range, then the cross-field rules; report all errors at once."""
        errors = [msg for f in fields(self) if (msg := check_field(f, getattr(self, f.name)))]
        if self.algo not in ALGORITHMS and self.algo not in SB3_ALGOS:
            errors.append(f"algo={self.algo!r}: allowed values are {', '.join([*ALGORITHMS, *SB3_ALGOS])}")
        if not errors:
            if self.buffer_size < self.batch_size:
                errors.append(f"buffer_size={self.buffer_size}: must be >= batch_size ({self.batch_size})")
            if self.autotune_alpha and self.alpha <= 0:
                errors.append(f"alpha={self.alpha}: autotune_alpha needs an initial alpha > 0")
            if self.beta_kl > 0 and self.context_type != "probabilistic":
                errors.append(f"beta_kl={self.beta_kl}: the KL term needs context_type=probabilistic")
            if self.algo == "rsac" and self.context_squash == "tanh":
                errors.append("context_squash=tanh: rsac's context is its LSTM's output, with no head to squash")
            if self.history_length and self.algo != "sac":
                errors.append(f"history_length={self.history_length}: raw history is for algo=sac, not {self.algo}")
        if errors:
            raise ConfigError("; ".join(errors))

    def _auto(self, name: str) -> str:
        """What `auto` means for this algorithm (its class says; none for an SB3 baseline)."""
        return getattr(ALGORITHMS.get(self.algo), name, "none")

    @property
    def critic_norm(self) -> str:
        """Which hidden layers of the critics have LayerNorm: first or none (`critic_layer_norm` resolved)."""
        return self._auto("critic_layer_norm") if self.critic_layer_norm == "auto" else self.critic_layer_norm

    @property
    def squash(self) -> str:
        """What bounds the context: tanh or none (`context_squash` resolved)."""
        return self._auto("context_squash") if self.context_squash == "auto" else self.context_squash

    @property
    def log_every(self) -> int:
        """A train.csv row every this many env steps."""
        return min(1000, self.eval_every)

    @staticmethod
    def burst(every: int, per_step: float) -> int:
        """Updates in one burst: every · per_step, at least one."""
        return max(1, round(every * per_step))

    # ------------------------------------------------------------------ conversion
    @classmethod
    def from_dict(cls, values: dict[str, Any], base: Config | None = None) -> Config:
        """`base` (or the defaults) updated with `values`; unknown keys and bad values raise ConfigError.

        A `preset` among `values` is applied first (its fields replace those of `base`), then the other values."""
        known = {f.name: f for f in fields(cls)}
        unknown = [k for k in values if k not in known]
        if unknown:
            key = unknown[0]
            close = difflib.get_close_matches(key, known, n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise ConfigError(f"unknown config key '{key}'{hint}; known keys: {', '.join(known)}")
        merged = dataclasses.asdict(base) if base is not None else {}
        if "preset" in values:
            preset = values["preset"]
            if preset not in PRESETS:
                raise ConfigError(f"preset={preset!r}: allowed values are {', '.join(PRESETS)}")
            merged.update(PRESETS[preset])
        for key, raw in values.items():
            merged[key] = coerce(known[key], raw)
        return cls(**merged)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def saved_dict(self) -> dict[str, Any]:
        """`to_dict` with `auto` written out as it resolved: what a run saves (and keeps, whatever auto means later)."""
        return {**self.to_dict(), "critic_layer_norm": self.critic_norm, "context_squash": self.squash}

    def to_yaml(self, path: str | Path) -> None:
        """A run's config.yaml: `saved_dict`."""
        from lcsac.atomic import write_text

        write_text(path, yaml.safe_dump(self.saved_dict(), sort_keys=False))

    @classmethod
    def from_yaml(cls, path: str | Path, base: Config | None = None) -> Config:
        try:
            data = yaml.safe_load(Path(path).read_text()) or {}
        except yaml.YAMLError as e:
            raise ConfigError(f"{path}: not valid YAML ({e.__class__.__name__})") from None
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: expected a mapping of config keys to values")
        return cls.from_dict(data, base)

    def replace(self, **values: Any) -> Config:
        return Config.from_dict(values, base=self)

    @staticmethod
    def parse_assignment(text: str) -> tuple[str, Any]:
        """'key=value' from the command line, the value read as YAML (so 1e-3, true, [64, 64] work)."""
        key, sep, value = text.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set expects key=value, got '{text}'")
        try:
            parsed = yaml.safe_load(value) if value.strip() else value
        except yaml.YAMLError:
            parsed = value
        return key.strip(), parsed


def defaults() -> dict[str, Any]:
    """Every field's lcsac default."""
    return {f.name: f.default if f.default is not dataclasses.MISSING else f.default_factory() for f in fields(Config)}


PRESETS["lcsac"] = {key: defaults()[key] for key in PAPER}  # switching back from paper restores these

check_annotations(Config)
