"""The one interface every algorithm implements, and the registry the trainer finds them in by name.

The trainer owns the loop (act, store, update on schedule, evaluate, checkpoint); an algorithm owns what is
its own (Stable-Baselines3's split between `OffPolicyAlgorithm` and each algorithm's `train()`):

    history(training)           a fresh `History`: the context it acts with, step by step
    act(obs, context, det.)     an action
    store(s, a, r, s', ...)     one env step into its replay buffers
    update(step)                the bursts of updates its schedule runs at this env step (their statistics)
    modules(), replay_buffers() what a checkpoint holds; extra_state() its counters
    acting_step()               one acting step as a torch module, for `lcsac export`

`docs/ARCHITECTURE.md` has the recipe for a new one: subclass `Algorithm`, decorate it with `@register`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from lcsac.algorithms.networks import Actor, SACNetworks
from lcsac.config import ALGORITHMS, Config
from lcsac.context.history import Followers, History


def register(cls: type[Algorithm]) -> type[Algorithm]:
    """Make `cls` available as `Config(algo=cls.name)`."""
    ALGORITHMS[cls.name] = cls
    return cls


def build(config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> Algorithm:
    """The algorithm `config.algo`, built for these spaces."""
    return ALGORITHMS[config.algo](config, observation_space, action_space)


class Algorithm(ABC):
    """Networks, optimisers and replay buffers of one run, with the rules for acting and learning."""

    name: ClassVar[str]
    critic_layer_norm: ClassVar[str] = "none"  # what critic_layer_norm=auto means for it: none or first
    context_squash: ClassVar[str] = "tanh"  # what context_squash=auto means for it: tanh or none
    actor: Actor  # the policy network, π(a | s, c)

    def __init__(self, config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        self.config = config
        self.device = torch.device(config.device)
        self.observation_space, self.action_space = observation_space, action_space
        self.obs_dim = int(np.prod(observation_space.shape))
        self.act_dim = int(np.prod(action_space.shape))
        self.rng = np.random.default_rng(config.seed)  # mini-batch sampling
        self.followers = Followers()  # the histories training acts with: refreshed after its encoder changes

    # ------------------------------------------------------------------ acting
    @abstractmethod
    def new_history(self, training: bool) -> History:
        """A fresh acting-time context tracker (sampled c while training, c = mu in evaluation)."""

    def history(self, training: bool) -> History:
        """`new_history`; one for training follows every change of the weights it acts on."""
        history = self.new_history(training)
        return self.followers.add(history) if training else history

    @torch.inference_mode()
    def act(self, obs: np.ndarray, context: np.ndarray, deterministic: bool = False) -> np.ndarray:
        o = torch.as_tensor(obs, dtype=torch.float32, device=self.device).reshape(1, -1)
        c = torch.as_tensor(context, dtype=torch.float32, device=self.device).reshape(1, -1)
        a = self.actor.deterministic(o, c) if deterministic else self.actor.explore(o, c)
        return a[0].cpu().numpy()

    def acting_step(self) -> nn.Module:
        """One deterministic acting step in torch: (obs, prev, h, c, first) -> (action, h, c) (`lcsac export`)."""
        return ActingStep(self.actor, self.new_history(training=False).torch_step())

    # ------------------------------------------------------------------ learning
    @abstractmethod
    def store(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool,
              context: np.ndarray, next_context: np.ndarray) -> None:
        """One env step, with the contexts acted with at s and s'."""

    @abstractmethod
    def update(self, step: int) -> list[list[dict[str, Tensor]]]:
        """The bursts of updates due at env step `step` (called from `update_start` on), each a list of the
        statistics of its updates (columns `stat_columns`)."""

    @property
    @abstractmethod
    def stat_columns(self) -> list[str]:
        """The names of the statistics its updates return (train.csv's columns), in order."""

    # ------------------------------------------------------------------ checkpoints
    @abstractmethod
    def modules(self) -> dict[str, nn.Module | torch.optim.Optimizer]:
        """Every module and optimiser a checkpoint must hold, by name."""

    def replay_buffers(self) -> dict[str, object]:
        """Its replay buffers by name (their `state_dict` goes into buffers.npz)."""
        return {}

    def extra_state(self) -> dict:
        """Counters of its own schedule (JSON), saved in a checkpoint's meta.json."""
        return {}

    def load_extra_state(self, state: dict) -> None:  # noqa: B027 (most algorithms have no counters)
        """Put back what `extra_state` saved."""

    def state_dict(self) -> dict:
        return {name: part.state_dict() for name, part in self.modules().items()}

    def load_state_dict(self, state: dict) -> None:
        parts = self.modules()
        if set(state) != set(parts):
            raise ValueError(f"checkpoint holds {sorted(state)}, this config builds {sorted(parts)}")
        for name, part in parts.items():
            part.load_state_dict(state[name])

    def nbytes(self) -> int:
        """About the size of a checkpoint: parameters (with Adam's two moments) and the replay buffers."""
        params = sum(p.numel() * p.element_size() for m in self.modules().values()
                     if isinstance(m, nn.Module) for p in m.parameters())
        arrays = sum(a.nbytes for b in self.replay_buffers().values() for a in b.state_dict().values())
        return 3 * params + arrays

    def sac_networks(self, context_dim: int, action_space: gym.spaces.Box) -> SACNetworks:
        """SAC's networks on concat(s, c) for a context of `context_dim`, as the config sets them."""
        cfg = self.config
        return SACNetworks(self.obs_dim, self.act_dim, context_dim, action_space.low, action_space.high,
                           hidden_sizes=cfg.hidden_sizes, gamma=cfg.gamma, tau=cfg.tau, alpha=cfg.alpha,
                           autotune_alpha=cfg.autotune_alpha, critic_layer_norm=cfg.critic_norm).to(self.device)

    def tensor(self, x: np.ndarray) -> Tensor:
        return torch.as_tensor(x, device=self.device)


class ActingStep(nn.Module):
    """A history's torch step, then the actor's deterministic action on (s, c)."""

    def __init__(self, actor: Actor, context_step: nn.Module) -> None:
        super().__init__()
        self.actor, self.context_step = actor, context_step

    @property
    def state_shape(self) -> tuple[int, ...]:
        return tuple(self.context_step.start_h.shape)

    def forward(self, obs: Tensor, prev: Tensor, h: Tensor, c: Tensor, first: Tensor
                ) -> tuple[Tensor, Tensor, Tensor]:
        context, h, c = self.context_step(prev, h, c, first)
        return self.actor.deterministic(obs, context), h, c
