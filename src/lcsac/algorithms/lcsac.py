"""LC-SAC (`algo=lcsac`): SAC on concat(s, c) with c from an LSTM context encoder of the last l transitions,
trained by its own objective (Algorithm 1 of the paper).

Phase 1, acting: c_t from the current episode's window (`ContextHistory`). Phase 2, every N_rl steps: SAC
updates on D_rl with the contexts stored there. Phase 3, every N_c steps: encoder updates on windows from
D_c (eq. 5: the objective, plus β1·L_critic and β2·KL), then D_rl's contexts and the context in hand are
recomputed with the new encoder (`refresh_contexts`; the paper keeps them as stored).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor, nn

from lcsac.algorithms import losses
from lcsac.algorithms.base import register
from lcsac.algorithms.losses import Batch
from lcsac.algorithms.sac import SoftActorCritic
from lcsac.config import Config
from lcsac.context import objectives
from lcsac.context.encoder import ContextEncoder
from lcsac.context.history import ContextHistory
from lcsac.context.probe import spread_columns, spread_stats
from lcsac.context.refresh import refresh_contexts
from lcsac.ops.kernels import adam, adam_step
from lcsac.replay_buffers import ContextBuffer

# A refresh costs one window per stored step, so over a long run its cost grows with the square of the run's
# length; an encoder burst runs only while the stored steps refreshed so far stay within this many per env
# step (at the default schedule the first burst skipped is at 155k steps).
REFRESH_BUDGET = 16.0
PRESQUASH_WEIGHT = 1.0  # of E[max(|z| − 2, 0)²] on the tanh's input z: keeps entries off tanh's flat ends


@register
class LatentContextSAC(SoftActorCritic):
    """SAC with a learned context: the encoder, its objective, D_c beside D_rl, and the two schedules."""

    name = "lcsac"
    critic_layer_norm = "first"  # its critic is steep in c: LayerNorm after the first hidden layer

    def __init__(self, config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box) -> None:
        super().__init__(config, observation_space, action_space)
        cfg = config
        self.encoder = ContextEncoder(self.obs_dim + self.act_dim + 1, cfg.context_dim, cfg.encoder_hidden,
                                      probabilistic=cfg.context_type == "probabilistic",
                                      squash=cfg.squash == "tanh").to(self.device)
        self.objective = objectives.build(cfg, self.obs_dim, self.act_dim).to(self.device)
        self.encoder_parameters = [*self.encoder.parameters(), *self.objective.parameters()]
        self.encoder_optimizer = adam(self.encoder_parameters, cfg.encoder_lr)
        self.context_buffer = ContextBuffer(cfg.buffer_size, self.obs_dim, self.act_dim)
        self.refreshed = 0  # stored steps whose contexts were refreshed, over the run (REFRESH_BUDGET)
        self.skipped_bursts = 0  # encoder bursts skipped because their refresh was over REFRESH_BUDGET

    def context_size(self) -> int:
        return self.config.context_dim

    def new_history(self, training: bool) -> ContextHistory:
        sample = training and self.config.context_type == "probabilistic"
        return ContextHistory(self.encoder, self.config.window, "window", sample, self.device)

    def store(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool,
              context: np.ndarray, next_context: np.ndarray) -> None:
        self.context_buffer.add(obs, act, rew, next_obs, terminated, truncated)
        super().store(obs, act, rew, next_obs, terminated, truncated, context, next_context)

    # ------------------------------------------------------------------ the schedule (Algorithm 1)
    def update(self, step: int) -> list[list[dict[str, Tensor]]]:
        cfg, bursts = self.config, []
        if step == max(cfg.update_start, 1) and cfg.context_warmup_updates:
            bursts.append(self.encoder_burst(cfg.context_warmup_updates))  # a context worth using first
        bursts += super().update(step)
        if step % cfg.context_update_every == 0 and self._refresh_affordable(step):
            bursts.append(self.encoder_burst(cfg.burst(cfg.context_update_every, cfg.context_updates_per_step)))
        return bursts

    def _refresh_affordable(self, step: int) -> bool:
        """Whether the refresh after a burst keeps the stored steps refreshed within REFRESH_BUDGET per env step."""
        if not self.config.refresh_contexts or self.refreshed + len(self.rl_buffer) <= REFRESH_BUDGET * step:
            return True
        self.skipped_bursts += 1
        return False

    def encoder_burst(self, updates: int) -> list[dict[str, Tensor]]:
        """Encoder updates; then D_rl's contexts (with `refresh_contexts`) and the contexts in hand are
        recomputed, so that SAC learns from and acts with the encoder as it now is."""
        stats = [self.update_encoder() for _ in range(updates)]
        if self.config.refresh_contexts:
            refresh_contexts(self.encoder, self.rl_buffer, self.context_buffer, self.config.window, self.device)
            self.refreshed += len(self.rl_buffer)
        self.followers.changed()
        return stats

    def bootstrap(self, batch: Batch, slots: np.ndarray) -> Batch:
        """`bootstrap_context=start`: V(s_1, c_0) at an episode's first step, where the window was empty and
        c' already names the task (the task's whole spread of values would land in that one target)."""
        if self.config.bootstrap_context == "start":
            starts = self.tensor(self.context_buffer.offset[slots] == 0).bool()[..., None]
            batch.next_context = torch.where(starts, batch.context, batch.next_context)
        return batch

    # ------------------------------------------------------------------ Phase 3: the encoder's objective
    def update_encoder(self) -> dict[str, Tensor]:
        """One step on J_q(ω) = L_CP + β1·L_critic + β2·KL(q(c|e) ‖ N(0, I)) (eq. 5), plus lcsac's hinge
        E[max(|z| − 2, 0)²] on the tanh's input."""
        cfg, encoder, length = self.config, self.encoder, self.config.window
        windows = self.context_buffer.sample_windows(cfg.batch_size, self.rng, length, self.objective.ahead)
        seq, valid = self.tensor(windows.seq), self.tensor(windows.valid)
        position = self.tensor(windows.anchor)[:, None]  # each window's anchor is its last step

        h, _ = encoder.recurrent(seq[:, :length])
        dist = encoder.heads(h[:, length - 1 :])  # [N, 1, d]
        context = dist.sample()
        loss, stats = self.objective.loss(context, seq, valid, position)  # L_CP, or what replaces it
        stats.update(spread_stats(dist.mu, encoder.squash))

        if cfg.beta_critic > 0:  # L_critic with encoder contexts, so its gradient reaches ω
            c_t = context[:, -1]
            with torch.no_grad():
                c_next = encoder.heads(encoder.recurrent(seq[:, 1 : length + 1])[0][:, -1]).mu
                if cfg.bootstrap_context == "start":  # c at an episode's first step, as in `bootstrap`
                    c_next = torch.where(self.tensor(windows.first).bool()[:, None], c_t.detach(), c_next)
            b = Batch(None, *(self.tensor(x) for x in (windows.obs, windows.act, windows.rew)), None,
                      self.tensor(windows.next_obs), self.tensor(windows.terminated.astype(np.float32)))
            loss_critic = losses.critic_loss(self.nets, b, c_t, losses.td_target(self.nets, b, c_next, c_next))
            loss = loss + cfg.beta_critic * loss_critic
            stats["loss_critic_encoder"] = loss_critic.detach()
        if cfg.beta_kl > 0:
            loss_kl = dist.kl_to_standard_normal().mean()
            loss = loss + cfg.beta_kl * loss_kl
            stats["loss_kl"] = loss_kl.detach()
        if encoder.squash:
            loss_presquash = dist.presquash_excess()
            loss = loss + PRESQUASH_WEIGHT * loss_presquash
            stats["loss_presquash"] = loss_presquash.detach()

        # Gradients for ω and the objective's own parameters only (the critics are not trained here).
        adam_step(self.encoder_optimizer, torch.autograd.grad(loss, self.encoder_parameters))
        return stats

    @property
    def stat_columns(self) -> list[str]:
        cfg = self.config
        return [*losses.STATS, *self.objective.columns, *(["loss_kl"] if cfg.beta_kl > 0 else []),
                *(["loss_presquash"] if self.encoder.squash else []),
                *(["loss_critic_encoder"] if cfg.beta_critic > 0 else []),
                *spread_columns(self.encoder.squash)]

    # ------------------------------------------------------------------ checkpoints
    def modules(self) -> dict[str, nn.Module | object]:
        return {**super().modules(), "encoder": self.encoder, "encoder_optimizer": self.encoder_optimizer,
                self.objective.state_key: self.objective}

    def replay_buffers(self) -> dict[str, object]:
        return {**super().replay_buffers(), "dc": self.context_buffer}

    def extra_state(self) -> dict:
        return {"refreshed": self.refreshed, "skipped_bursts": self.skipped_bursts}

    def load_extra_state(self, state: dict) -> None:
        self.refreshed, self.skipped_bursts = int(state["refreshed"]), int(state["skipped_bursts"])
