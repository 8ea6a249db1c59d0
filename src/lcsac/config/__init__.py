"""One place for every option: the `Config` dataclass, its defaults (SPEC §1), and its validation.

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


SB3_ALGOS = ("sb3-ppo", "sb3-ddpg", "sb3-td3", "sb3-sac")  # Stable-Baselines3 baselines (lcsac.baselines)

# SPEC §1, the paper's algorithm and hyperparameters: `preset: paper` starts from these instead of the
# lcsac defaults (which differ where a measurement said so; README, "Defaults").
PAPER = {
    "batch_size": 128, "lr": 3e-4, "gamma": 0.99, "tau": 0.005, "alpha": 0.2, "autotune_alpha": False,
    "hidden_sizes": [256, 256], "buffer_size": 1_000_000, "update_start": 2000, "rl_update_every": 50,
    "rl_updates_per_step": 1.0, "history_length": 0,
    "context_dim": 5, "context_type": "deterministic", "context_mode": "window", "context_squash": "none",
    "window": 20, "positive": "sar", "encoder_objective": "infonce", "anchors": "last", "horizon": 1,
    "beta_critic": 0.0, "beta_kl": 0.0, "beta_presquash": 0.0, "beta_state": 0.0, "freeze_encoder": False,
    "recompute_context": False, "refresh_contexts": False, "bootstrap_context": "next", "critic_layer_norm": "false",
    "encoder_lr": 3e-4, "encoder_hidden": 128,
    "context_batch_size": 128, "context_warmup_updates": 0, "context_update_every": 5000,
    "context_updates_per_step": 1.0, "eval_every": 10_000, "eval_episodes": 10,
}
PRESETS: dict[str, dict[str, Any]] = {"lcsac": {}, "paper": PAPER}
# Fields whose default changed after they were added: the value a run saved before they existed ran with.
LEGACY = {"beta_state": 0.0, "state_var_floor": 0.0, "state_targets": "raw", "critic_layer_norm": "false",
          "beta_presquash": 0.0, "bootstrap_context": "next"}
# Fields read only where another setting asks for them: field -> the property that says whether a config reads
# it. Two configs that differ in such a field where neither reads it make the same run (`config_changes`).
READ_WHERE = {"beta_state": "decodes_rewards", "state_var_floor": "decodes_states", "state_targets": "decodes_states",
              "bootstrap_context": "uses_context"}
# Fields compared by what they resolve to (a property), not by their value: critic_layer_norm=auto is false for sac.
# A run saves them resolved (`Config.saved_dict`), so that a run keeps what it ran with when auto's meaning changes.
RESOLVED = {"critic_layer_norm": "critic_norm", "context_squash": "squash", "beta_presquash": "presquash_weight"}
# What auto meant for a run that saved it unresolved (before runs saved RESOLVED fields resolved): algo -> value.
SAVED_AUTO = {"critic_layer_norm": {"lcsac": "true"}}
# critic_layer_norm's values where the network's spelling (`sac.LAYER_NORM_CHOICES`) differs; first, last: the same
CRITIC_NORM_OF = {"true": "all", "false": "none"}


@dataclass
class Config:
    """Everything a run needs; `config.yaml` in a run directory is this, fully resolved."""

    # --- the run ---
    preset: str = _opt("lcsac", "where the defaults come from: lcsac (the best measured configuration) or "
                       "paper (exactly SPEC §1, the published LC-SAC); fields set explicitly still win",
                       choices=tuple(PRESETS))
    algo: str = _opt("lcsac", "algorithm: lcsac (with context), sac (context off, no encoder), rsac (recurrent "
                     "SAC: actor and critics each with their own encoder of the episode, trained by the SAC "
                     "losses alone), or a Stable-Baselines3 baseline with its defaults",
                     choices=("lcsac", "sac", "rsac", *SB3_ALGOS))
    env: str = _opt("lcsac/PointGoal-v0", "Gymnasium environment id")
    steps: int = _opt(100_000, "environment steps to train for", low=1)
    seed: int = _opt(0, "seed for torch, numpy, the environments and the action space", low=0)
    device: str = _opt("cpu", "torch device: cpu, cuda, cuda:N", pattern=r"cpu|cuda(:\d+)?")
    threads: int = _opt(0, "torch CPU threads (0: one per available core)", low=0)

    # --- SAC (paper eqs. 6-8) ---
    batch_size: int = _opt(128, "SAC mini-batch size", low=1)
    lr: float = _opt(3e-4, "Adam learning rate of actor and critics", low=0, low_open=True)
    gamma: float = _opt(0.99, "discount factor", low=0, high=1, low_open=True)
    tau: float = _opt(0.005, "Polyak coefficient of the target critics", low=0, high=1, low_open=True)
    alpha: float = _opt(0.2, "entropy coefficient (initial value when autotune_alpha)", low=0)
    autotune_alpha: bool = _opt(False, "tune alpha towards entropy -|A| instead of keeping it fixed")
    hidden_sizes: list = _opt([256, 256], "hidden layer sizes of the actor and critic MLPs")
    history_length: int = _opt(0, "K: SAC sees concat(s, the last K transitions (s, a, r)), zeros before the "
                               "episode start (the raw-history baseline; 0: off)", low=0)
    buffer_size: int = _opt(1_000_000, "capacity (transitions) of each replay buffer, D_c and D_rl (rlbs)",
                            low=1)
    sac_update: str = _opt("fused", "fused: hand-written gradients (same numbers, faster); autograd: the "
                           "readable reference", choices=("fused", "autograd"))
    compile: bool = _opt(False, "torch.compile the fused SAC update: about 20% faster on CPU, about 5 s to "
                         "compile, needs a C++ compiler (without one: a warning, then uncompiled)")

    # --- context encoder and its objective (paper eqs. 4-5) ---
    context_dim: int = _opt(5, "d: context vector size", low=1)
    context_type: str = _opt("deterministic", "deterministic (mu) or probabilistic (mu, log_std)",
                             choices=("deterministic", "probabilistic"))
    context_mode: str = _opt("window", "window: last l transitions, fresh LSTM state; episode: LSTM "
                             "state carried from the episode start", choices=("window", "episode"))
    context_squash: str = _opt("auto", "tanh bounds mu to [-1, 1] (an lcsac addition: unbounded contexts "
                               "make SAC diverge); none is the paper's linear head; auto: tanh, but none for "
                               "rsac (as Ni et al. feed the LSTM's output on)", choices=("auto", "tanh", "none"))
    window: int = _opt(20, "l: transitions per context window", low=1)
    positive: str = _opt("sar", "what the context predicts: next (s, a, r) or next s alone",
                         choices=("sar", "s"))
    encoder_objective: str = _opt("reward", "infonce: predict the next transition against in-batch "
                                  "negatives (paper eq. 4); reward: decode the reward at every step of the "
                                  "window and `decode_horizon` steps after it from (c, s, a) (task-discriminative)",
                                  choices=("infonce", "reward"))
    anchors: str = _opt("last", "InfoNCE anchors: last step of each window, or every step",
                        choices=("last", "all"))
    horizon: int = _opt(1, "k: InfoNCE predicts the next k transitions (one W_k each)", low=1)
    decode_horizon: int = _opt(30, "reward objective: decode the rewards of the window and of this many steps "
                               "after it", low=0)
    beta_critic: float = _opt(0.0, "beta_1: weight of the critic loss in the encoder objective", low=0)
    beta_kl: float = _opt(0.0, "beta_2: weight of KL(q(c|e) || N(0, I)) (probabilistic context)", low=0)
    beta_presquash: float = _opt(1.0, "weight of E[max(|z| - 2, 0)^2] on the tanh's input z (an lcsac addition; "
                                 "nothing without the tanh: context_squash=none, rsac): holds entries off tanh's "
                                 "flat ends (|c| > 0.99, no gradient left) without shrinking those inside", low=0)
    beta_state: float = _opt(1.0, "reward objective: weight of decoding each step's change of state too "
                             "(per-dimension variance-normalised; hidden dynamics; unused by infonce)", low=0)
    state_var_floor: float = _opt(0.01, "beta_state: floor each dimension's Var(delta s) at this fraction of the "
                                  "mean over the changing ones, so one that hardly ever moves (an untouched "
                                  "object on Meta-World) cannot swamp the loss (0: no floor)", low=0)
    state_targets: str = _opt("standardized", "beta_state: the decoder outputs delta s in its own units (raw; the "
                              "error is divided by the variance) or as z-scores of the batch (standardized: the same "
                              "loss, but gradients that do not grow as a dimension's variance shrinks)",
                              choices=("raw", "standardized"))
    freeze_encoder: bool = _opt(False, "never train the encoder (reproduces the authors' released code)")
    recompute_context: bool = _opt(False, "recompute c and c' of each SAC batch with the current encoder "
                                   "(window mode; the paper found it unstable, so off by default)")
    refresh_contexts: bool = _opt(True, "after every encoder burst recompute every c, c' stored in D_rl with "
                                  "the new encoder: SAC sees one encoder's contexts at a time")
    bootstrap_context: str = _opt("start", "the context of V(s', .) in the TD target: start (c at an episode's "
                                  "first step, c' elsewhere: at the first step c' already names the task the empty "
                                  "window did not, and the task's whole spread of values lands in that one target); "
                                  "next (c' at every step, the paper's); current (c at every step, as PEARL's one z "
                                  "for s and s')", choices=("start", "next", "current"))
    refresh_budget: float = _opt(16.0, "with refresh_contexts: skip an encoder burst whose refresh would take the "
                                 "stored steps refreshed so far above this many per env step (bounds the "
                                 "refresh's cost, quadratic in a long run's length otherwise; at the default "
                                 "schedule the first burst skipped is at 155k steps; 0: never skip)", low=0)
    encoder_lr: float = _opt(3e-3, "Adam learning rate of the encoder (and W or the reward decoder)",
                             low=0, low_open=True)
    encoder_hidden: int = _opt(64, "width of the encoder's Linear-LSTM-Linear layers", low=1)
    encoder_precision: str = _opt("float32", "bfloat16 runs the encoder update's Linear and LSTM under "
                                  "autocast (about 2x faster on CPUs with AMX; slightly different numbers); "
                                  "acting and the SAC contexts stay float32",
                                  choices=("float32", "bfloat16"))
    context_batch_size: int = _opt(128, "N: windows per encoder update (InfoNCE batch)", low=2)
    encoder_ema: float = _opt(0.0, "tau_e of a moving average of the encoder that acting and D_rl's contexts "
                              "use (updated after every encoder update; 0: the trained encoder itself)",
                              low=0, high=1)
    encoder_input_norm: bool = _opt(False, "standardise the encoder's inputs (s, a, r) by their mean and std "
                                    "over D_c, set before every encoder burst (LC-SAC)")
    critic_layer_norm: str = _opt("auto", "LayerNorm in the critics' hidden layers (as RLPD and BRO): true "
                                  "(after every one), first or last (after that one only), false, or auto "
                                  "(first where a context is learned by its own objective, algo=lcsac, whose "
                                  "critic is steep in c; false for sac and rsac)",
                                  choices=("auto", "true", "false", "first", "last"))

    # --- recurrent SAC (algo=rsac; the encoders use context_dim, encoder_hidden, context_squash) ---
    segment_length: int = _opt(64, "rsac: L, env steps per training segment (masked past the episode end)", low=1)
    burn_in: int = _opt(64, "rsac: at most this many steps of the episode before a segment are fed to the "
                        "encoders first (from the episode start where it is closer: then exactly how the "
                        "agent acts)", low=0)
    segment_batch_size: int = _opt(8, "rsac: segments per SAC update (8 of 50 steps: about 3x the samples of "
                                   "a SAC batch, 4.7x its time an update)", low=1)
    critic_encoder: str = _opt("shared", "rsac: one encoder for both twin critics (shared) or one each "
                               "(separate); the actor always has its own", choices=("shared", "separate"))

    # --- schedule (Algorithm 1) ---
    update_start: int = _opt(2000, "random actions and no updates for this many steps", low=0)
    rl_update_every: int = _opt(50, "N_rl: run SAC updates every this many env steps", low=1)
    rl_updates_per_step: float = _opt(1.0, "SAC updates per env step in each burst", low=0, low_open=True)
    context_warmup_updates: int = _opt(2000, "encoder updates run once at update_start, before the first SAC "
                                       "update, so SAC starts from a context that already carries the task", low=0)
    context_update_every: int = _opt(5000, "N_c: run encoder updates every this many env steps", low=1)
    context_updates_per_step: float = _opt(0.1, "encoder updates per env step in each burst",
                                           low=0, low_open=True)

    # --- evaluation, logs and checkpoints ---
    eval_every: int = _opt(10_000, "evaluate every this many env steps", low=1)
    eval_episodes: int = _opt(10, "episodes per evaluation (deterministic action, c = mu)", low=1)
    max_episode_steps: int = _opt(0, "truncate episodes after this many steps (0: the env's own limit)",
                                  low=0)
    log_every: int = _opt(1000, "write a train.csv row every this many env steps", low=1)
    checkpoint_every: int = _opt(50_000, "checkpoint at the first episode end after every this many steps",
                                 low=1)
    save_buffers: bool = _opt(True, "include both replay buffers in checkpoints (needed for an exact resume)")

    def __post_init__(self) -> None:
        self.validate()

    # ------------------------------------------------------------------ validation
    def validate(self) -> None:
        """Check every field's type and range, then the cross-field rules; report all errors at once."""
        errors = [msg for f in fields(self) if (msg := check_field(f, getattr(self, f.name)))]
        if not errors:
            if self.buffer_size < max(self.batch_size, self.context_batch_size):
                errors.append(f"buffer_size={self.buffer_size}: must be >= batch_size and "
                              f"context_batch_size ({max(self.batch_size, self.context_batch_size)})")
            if self.autotune_alpha and self.alpha <= 0:
                errors.append(f"alpha={self.alpha}: autotune_alpha needs an initial alpha > 0")
            if self.recompute_context and self.context_mode != "window":
                errors.append("recompute_context=True: needs context_mode=window")
            if self.compile and self.sac_update != "fused":
                errors.append("compile=True: compiles the fused update; needs sac_update=fused")
            if self.encoder_objective == "reward" and self.anchors != "last":
                errors.append("encoder_objective=reward (the default) decodes from one context per window: needs "
                              "anchors=last; anchors=all is for encoder_objective=infonce")
            if self.encoder_input_norm and not self.uses_context:
                errors.append(f"encoder_input_norm=True: only LC-SAC's encoder (algo=lcsac) has input statistics; "
                              f"algo={self.algo}")
            if self.beta_kl > 0 and self.context_type != "probabilistic":
                errors.append(f"beta_kl={self.beta_kl}: the KL term needs context_type=probabilistic")
        if errors:
            raise ConfigError("; ".join(errors))

    @property
    def uses_context(self) -> bool:
        """An encoder trained by its own objective (LC-SAC), with D_c and the contexts in D_rl."""
        return self.algo == "lcsac"

    @property
    def critic_norm(self) -> str:
        """Which hidden layers of the critics have LayerNorm: all, none, first or last (`critic_layer_norm`,
        with auto resolved by the algorithm; `sac.norm_layers` reads it)."""
        setting = self.critic_layer_norm
        if setting == "auto":
            setting = "first" if self.uses_context else "false"
        return CRITIC_NORM_OF.get(setting, setting)

    @property
    def squash(self) -> str:
        """What bounds the context: tanh or none (`context_squash`, auto resolved: none for rsac, whose
        tanh head died on cheetah-vel, as the SAC losses alone drove it to ±1; tanh for the rest)."""
        if self.context_squash == "auto":
            return "none" if self.recurrent else "tanh"
        return self.context_squash

    @property
    def presquash_weight(self) -> float:
        """The hinge's weight as trained: `beta_presquash` where LC-SAC's encoder has the tanh, else 0 (no
        squash input to hold off its flat ends: context_squash=none, the paper's preset, rsac, SAC)."""
        return self.beta_presquash if self.uses_context and self.squash == "tanh" else 0.0

    @property
    def decodes_rewards(self) -> bool:
        """LC-SAC's encoder trained by the reward decoder (`encoder_objective=reward`): what reads `beta_state`."""
        return self.uses_context and self.encoder_objective == "reward"

    @property
    def decodes_states(self) -> bool:
        """The decoder decodes each step's change of state too (`beta_state` > 0): what reads `state_var_floor`
        and `state_targets`."""
        return self.decodes_rewards and self.beta_state > 0

    @property
    def recurrent(self) -> bool:
        """Recurrent SAC: encoders trained end to end by the SAC losses on segments of D_c."""
        return self.algo == "rsac"

    @staticmethod
    def burst(every: int, per_step: float) -> int:
        """Updates in one burst: every · per_step, at least one."""
        return max(1, round(every * per_step))

    # ------------------------------------------------------------------ conversion
    @classmethod
    def from_dict(cls, values: dict[str, Any], base: Config | None = None, saved: bool = False) -> Config:
        """`base` (or the defaults) updated with `values`; unknown keys and bad values raise ConfigError.

        A `preset` among `values` is applied first (its fields replace those of `base`), then the other values.
        `saved`: `values` is a run's whole config as saved (config.yaml, a checkpoint): a LEGACY field it lacks
        ran with its LEGACY value, not with today's default, and an unresolved auto with what auto meant then."""
        if saved:
            values = {**{k: v for k, v in LEGACY.items() if k not in values}, **values}
            values.update({k: meaning.get(values.get("algo", "lcsac"), "false") for k, meaning in SAVED_AUTO.items()
                           if values.get(k) == "auto"})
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
        """`to_dict` with every RESOLVED field as it resolved (auto written out): what a run saves."""
        setting = {norm: value for value, norm in CRITIC_NORM_OF.items()}.get(self.critic_norm, self.critic_norm)
        return {**self.to_dict(), "critic_layer_norm": setting, "context_squash": self.squash,
                "beta_presquash": self.presquash_weight}

    def to_yaml(self, path: str | Path) -> None:
        """A run's config.yaml: `saved_dict`, read back with `from_yaml(path, saved=True)`."""
        Path(path).write_text(yaml.safe_dump(self.saved_dict(), sort_keys=False))

    @classmethod
    def from_yaml(cls, path: str | Path, base: Config | None = None, saved: bool = False) -> Config:
        try:
            data = yaml.safe_load(Path(path).read_text()) or {}
        except yaml.YAMLError as e:
            raise ConfigError(f"{path}: not valid YAML ({e.__class__.__name__})") from None
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: expected a mapping of config keys to values")
        return cls.from_dict(data, base, saved)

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
