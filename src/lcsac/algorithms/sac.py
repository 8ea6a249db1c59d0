"""Soft Actor-Critic (`algo=sac`): the actor and twin critics on s, or with `history_length` K on
concat(s, the last K transitions) (raw-history SAC, the simplest baseline that could carry a hidden task).

Every `rl_update_every` env steps, that many SAC updates, each on a uniform D_rl mini-batch. LC-SAC
(`lcsac.algorithms.lcsac`) is this algorithm with a learned context in place of the raw one.
"""

from __future__ import annotations

from collections.abc import Iterator

import gymnasium as gym
import numpy as np
from torch import Tensor, nn

from lcsac.algorithms import losses
from lcsac.algorithms.base import Algorithm, register
from lcsac.algorithms.fused import FusedUpdate
from lcsac.algorithms.losses import Batch, Optimizers
from lcsac.config import Config
from lcsac.context.history import History, NoContext, RawHistory
from lcsac.replay_buffers import RLBuffer


@register
class SoftActorCritic(Algorithm):
    """SAC; `context_dim` is what the actor and critics see besides s (0, or the raw history's size)."""

    name = "sac"

    def __init__(self, config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        super().__init__(config, observation_space, action_space)
        cfg = config
        self.context_dim = self.context_size()
        self.nets = self.sac_networks(self.context_dim, action_space)
        self.actor = self.nets.actor
        self.optimizers = Optimizers.adam(self.nets, cfg.lr)
        self.sac_update = FusedUpdate(self.nets, self.optimizers)  # `losses.update`, faster; equal to it
        self.rl_buffer = RLBuffer(cfg.buffer_size, self.obs_dim, self.act_dim, self.context_dim)

    def context_size(self) -> int:
        return self.config.history_length * (self.obs_dim + self.act_dim + 1)

    def new_history(self, training: bool) -> History:
        if self.config.history_length:
            return RawHistory(self.obs_dim, self.act_dim, self.config.history_length)
        return NoContext()

    def store(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool,
              context: np.ndarray, next_context: np.ndarray) -> None:
        self.rl_buffer.add(context, obs, act, rew, next_context, next_obs, terminated)

    def update(self, step: int) -> list[list[dict[str, Tensor]]]:
        every = self.config.rl_update_every
        return [[self.sac_update(b) for b in self.batches(every)]] if step % every == 0 else []

    def batches(self, updates: int) -> Iterator[Batch]:
        """`updates` uniform D_rl mini-batches, drawn and gathered at once (one copy to the device) in the
        order one-by-one draws would take them."""
        size = self.config.batch_size
        slots = self.rl_buffer.sample_slots(updates * size, self.rng).reshape(updates, size)
        b = self.rl_buffer.batch(slots)
        arrays = [self.tensor(x) for x in (b.context, b.obs, b.act, b.rew, b.next_context, b.next_obs,
                                           b.terminated)]
        for i in range(updates):
            yield self.bootstrap(Batch(*(x[i] for x in arrays)), slots[i])

    def bootstrap(self, batch: Batch, slots: np.ndarray) -> Batch:
        """The batch as the TD target reads it (LC-SAC chooses the context of V(s', ·) here)."""
        return batch

    @property
    def stat_columns(self) -> list[str]:
        return list(losses.STATS)

    def modules(self) -> dict[str, nn.Module | object]:
        parts: dict = {"sac": self.nets, "q_optimizer": self.optimizers.q, "pi_optimizer": self.optimizers.pi}
        if self.optimizers.alpha is not None:
            parts["alpha_optimizer"] = self.optimizers.alpha
        return parts

    def replay_buffers(self) -> dict[str, object]:
        return {"rl": self.rl_buffer}
