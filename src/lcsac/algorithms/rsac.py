"""Recurrent SAC (`algo=rsac`): the strongest simple peer of LC-SAC (Ni, Eysenbach and Salakhutdinov,
ICML 2022, "Recurrent Model-Free RL Can Be a Strong Baseline for Many POMDPs").

The actor and the critics each have their own encoder of the episode's history (LC-SAC's `ContextEncoder`
without heads, over the transitions before t from a zero start step: its LSTM's output, `rnn_hidden` wide,
is the context, as Ni et al. feed the memory on), and nothing trains the encoders but SAC's losses
(`losses`, eqs. 6-8): J_Q the critics' encoder, J_π the actor's. The target critics include their
encoder, Polyak-averaged like the rest; the critics are LC-SAC's, LayerNorm included. Training runs on
segments of L consecutive steps (`ContextBuffer.sample_segments`, every stored step equally often), each
fed from its episode's start so that it starts from the LSTM state acting had; every step of a segment is
one SAC sample, the TD target computed along it, steps past the episode's end masked out.

The actor encoder's output is the context the agent acts with (and the one `probe_r2` reads).
"""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from lcsac.algorithms import losses
from lcsac.algorithms.base import Algorithm, register
from lcsac.algorithms.losses import Batch, Optimizers
from lcsac.config import Config
from lcsac.context.encoder import ContextEncoder
from lcsac.context.history import ContextHistory
from lcsac.context.probe import spread_columns, spread_stats
from lcsac.ops.kernels import lerp_
from lcsac.replay_buffers import ContextBuffer, SegmentBatch


def _flat(x: Tensor) -> Tensor:
    """[B, L, …] -> [B·L, …]: every step of every segment one SAC sample."""
    return x.flatten(0, 1)


def segment_batch(seg: SegmentBatch) -> Batch:
    """A batch of segments as SAC samples, [B·L], with the mask of the valid steps (contexts: the encoders')."""
    return Batch(None, _flat(seg.obs), _flat(seg.act), _flat(seg.rew), None, _flat(seg.next_obs),
                 _flat(seg.terminated), _flat(seg.valid).float())


def segment_contexts(encoder: ContextEncoder, seq: Tensor, position: Tensor) -> Tensor:
    """c_{t0} … c_{t0+L} of each segment, [B, L+1, d]: the encoder's outputs at `position`."""
    mu = encoder(seq)[0].mu
    return mu.gather(1, position[..., None].expand(-1, -1, mu.shape[-1]))


class EncoderContexts:
    """`losses.Contexts` of one batch of segments: the actor's from its encoder (with gradient), the
    critics' from theirs (with gradient in J_Q), the targets' from the target encoder."""

    def __init__(self, algo: RecurrentSAC, seg: SegmentBatch) -> None:
        self.algo, self.seg = algo, seg
        self.c_pi = segment_contexts(algo.encoders["actor"], seg.seq, seg.position)  # [B, L+1, d]

    def _critic(self, which: str) -> Tensor:
        return segment_contexts(self.algo.encoders[which], self.seg.seq, self.seg.position)

    def actor(self) -> tuple[Tensor, Tensor]:
        return _flat(self.c_pi[:, :-1]), _flat(self.c_pi[:, 1:])

    def critic(self) -> Tensor:
        return _flat(self._critic("critic")[:, :-1])

    def critic_detached(self) -> Tensor:
        with torch.no_grad():
            return self.critic()

    def target_next(self) -> Tensor:
        with torch.no_grad():
            return _flat(self._critic("critic_target")[:, 1:])

    def soft_update(self) -> None:
        with torch.no_grad():
            lerp_(list(self.algo.encoders["critic_target"].parameters()),
                  list(self.algo.encoders["critic"].parameters()), self.algo.nets.tau)


@register
class RecurrentSAC(Algorithm):
    """SAC with encoders of the episode trained end to end by SAC's losses; D_c only (no D_rl)."""

    name = "rsac"
    critic_layer_norm = "first"  # the same critics as LC-SAC's, so that only what trains the context differs
    context_squash = "none"  # its context is the LSTM's output (no head)

    def __init__(self, config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        super().__init__(config, observation_space, action_space)
        cfg = config
        self.nets = self.sac_networks(cfg.rnn_hidden, action_space)
        self.actor = self.nets.actor

        def encoder() -> ContextEncoder:
            return ContextEncoder(self.obs_dim + self.act_dim + 1, cfg.rnn_hidden, cfg.rnn_hidden, head=False)

        critic = encoder()
        self.encoders = nn.ModuleDict({"actor": encoder(), "critic": critic,
                                       "critic_target": copy.deepcopy(critic).requires_grad_(False)}).to(self.device)
        self.actor_parameters = [*self.nets.actor.parameters(), *self.encoders["actor"].parameters()]
        self.optimizers = Optimizers.adam(self.nets, cfg.lr, critic=list(critic.parameters()),
                                          actor=list(self.encoders["actor"].parameters()))
        self.context_buffer = ContextBuffer(cfg.buffer_size, self.obs_dim, self.act_dim)

    def new_history(self, training: bool) -> ContextHistory:
        return ContextHistory(self.encoders["actor"], self.config.window, "episode", False, self.device)

    def store(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool,
              context: np.ndarray, next_context: np.ndarray) -> None:
        self.context_buffer.add(obs, act, rew, next_obs, terminated, truncated)

    def update(self, step: int) -> list[list[dict[str, Tensor]]]:
        if step % self.config.rl_update_every:
            return []
        burst = [self.update_segments(self.sample_segments()) for _ in range(self.config.rl_update_every)]
        self.followers.changed()  # the actor's encoder has changed: act with its context as it now is
        return [burst]

    def sample_segments(self) -> SegmentBatch:
        cfg = self.config
        seg = self.context_buffer.sample_segments(cfg.segment_batch_size, self.rng, cfg.segment_length)
        return SegmentBatch(**{k: self.tensor(v) for k, v in vars(seg).items()})

    def update_segments(self, seg: SegmentBatch) -> dict[str, Tensor]:
        """One SAC step (`losses.update`) on a batch of segments, with the contexts of the encoders."""
        b, contexts = segment_batch(seg), EncoderContexts(self, seg)
        stats = losses.update(self.nets, self.optimizers, b, contexts, self.actor_parameters)
        stats.update(spread_stats(contexts.actor()[0][b.mask.bool()], self.encoders["actor"].squash))
        return stats

    @property
    def stat_columns(self) -> list[str]:
        return [*losses.STATS, *spread_columns(self.encoders["actor"].squash)]

    def modules(self) -> dict[str, nn.Module | object]:
        parts: dict = {"sac": self.nets, "q_optimizer": self.optimizers.q, "pi_optimizer": self.optimizers.pi,
                       "rsac_encoders": self.encoders}
        if self.optimizers.alpha is not None:
            parts["alpha_optimizer"] = self.optimizers.alpha
        return parts

    def replay_buffers(self) -> dict[str, object]:
        return {"dc": self.context_buffer}
