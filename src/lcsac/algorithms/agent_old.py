"""The LC-SAC agent: encoder, contrastive loss, SAC and both buffers, with the two update rules.

`update_rl` is Phase 2 of the paper (SAC on D_rl with stored contexts) and `update_encoder` is Phase 3
(paper eq. 5 on windows from D_c). With `algo=sac` no encoder, InfoNCE or D_c is built at all. With
`algo=rsac` (recurrent SAC) the actor and critics have encoders of their own trained by the SAC losses on
segments of D_c (`lcsac.rsac`), and there is no D_rl.
"""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import torch
from torch import Tensor

from lcsac.context import objectives
from lcsac.replay_buffers import ContextBuffer, RLBuffer, SegmentBatch, WindowBatch
from lcsac.config import Config
from lcsac.context.history import ContextHistory
from lcsac.context.encoder import ContextEncoder
from lcsac.algorithms.fused import FusedUpdate
from lcsac.ops.kernels import adam, adam_step, lerp_
from lcsac.context.probe import SATURATION
from lcsac.algorithms.rsac import RecurrentSAC
from lcsac.algorithms.networks import SAC, Batch


class Agent:
    """Networks, optimisers and replay buffers of one run, built from a `Config` and the env's spaces."""

    def __init__(self, config: Config, observation_space: gym.spaces.Box, action_space: gym.spaces.Box
                 ) -> None:
        self.config = cfg = config
        self.device = torch.device(cfg.device)
        self.obs_dim = int(np.prod(observation_space.shape))
        self.act_dim = int(np.prod(action_space.shape))
        self.context_dim = cfg.context_dim if cfg.uses_context or cfg.recurrent else 0
        self.rng = np.random.default_rng(cfg.seed)  # mini-batch sampling

        self.sac = SAC(self.obs_dim, self.act_dim, self.context_dim, action_space.low, action_space.high,
                       hidden_sizes=cfg.hidden_sizes, lr=cfg.lr, gamma=cfg.gamma, tau=cfg.tau,
                       alpha=cfg.alpha, autotune_alpha=cfg.autotune_alpha,
                       critic_layer_norm=cfg.critic_norm).to(self.device)
        transition_dim = self.obs_dim + self.act_dim + 1
        self.rsac: RecurrentSAC | None = None
        self.rl_buffer: RLBuffer | None = None
        if cfg.recurrent:
            self.rsac = RecurrentSAC(self.sac, transition_dim, cfg.context_dim, cfg.encoder_hidden,
                                     squash=cfg.squash == "tanh",
                                     separate_critics=cfg.critic_encoder == "separate", lr=cfg.lr).to(self.device)
        else:
            fused = cfg.sac_update == "fused"
            self._sac_update = FusedUpdate(self.sac, compile=cfg.compile) if fused else self.sac.update
            self.rl_buffer = RLBuffer(cfg.buffer_size, self.obs_dim, self.act_dim, self.context_dim)

        self.encoder: ContextEncoder | None = None
        self.objective: objectives.EncoderObjective | None = None
        self.context_buffer: ContextBuffer | None = (ContextBuffer(cfg.buffer_size, self.obs_dim, self.act_dim)
                                                     if cfg.recurrent else None)
        if cfg.uses_context:
            self.encoder = ContextEncoder(transition_dim, cfg.context_dim, cfg.encoder_hidden,
                                          probabilistic=cfg.context_type == "probabilistic",
                                          squash=cfg.squash == "tanh",
                                          normalize=cfg.encoder_input_norm).to(self.device)
            objective = objectives.build(cfg, self.obs_dim, self.act_dim).to(self.device)
            self.objective = objective
            self.encoder_parameters = [*self.encoder.parameters(), *objective.parameters()]
            self.encoder_optimizer = adam(self.encoder_parameters, cfg.encoder_lr)
            self.context_buffer = ContextBuffer(cfg.buffer_size, self.obs_dim, self.act_dim)
        # The encoder whose contexts the agent acts with and SAC learns from: the trained one, or with
        # `encoder_ema` a slowly moving average of it (so that a burst moves SAC's inputs a little, not all).
        self.encoder_ema = (copy.deepcopy(self.encoder).requires_grad_(False)
                            if self.encoder is not None and cfg.encoder_ema > 0 else None)
        self.context_encoder = self.encoder_ema if self.encoder_ema is not None else self.encoder

    @property
    def stat_columns(self) -> list[str]:
        """The names of the statistics its updates return (train.csv's columns), in order."""
        columns = list(SAC.STATS)
        if self.rsac is not None:
            columns += self.spread_columns
        if self.objective is not None:
            columns += self.objective.columns
            columns += ["loss_kl"] if self.config.beta_kl > 0 else []
            columns += ["loss_presquash"] if self.config.presquash_weight > 0 else []
            columns += ["loss_critic_encoder"] if self.config.beta_critic > 0 else []
            columns += self.spread_columns
        return columns

    @property
    def spread_columns(self) -> list[str]:
        """How much the contexts of an update vary (`probe.context_spread`): a dead encoder shows here."""
        encoder = self.acting_encoder
        return ["context_std", "saturated"] if encoder is not None and encoder.squash else ["context_std"]

    def spread(self, contexts: Tensor) -> dict[str, Tensor]:
        """`probe.context_spread` of an update's contexts, in torch (no host sync in the update): context_std
        (per-dimension std over the batch, mean over dimensions) and saturated (|c| > SATURATION)."""
        c = contexts.detach().reshape(-1, contexts.shape[-1])
        stats = {"context_std": c.std(0).mean()}
        if "saturated" in self.spread_columns:
            stats["saturated"] = (c.abs() > SATURATION).float().mean()
        return stats

    # ------------------------------------------------------------------ acting
    @property
    def acting_encoder(self) -> ContextEncoder | None:
        """The encoder whose context the actor takes: LC-SAC's, rsac's actor encoder, or None (SAC)."""
        return self.rsac.actor_encoder if self.rsac is not None else self.context_encoder

    def history(self, training: bool) -> ContextHistory | None:
        """A fresh acting-time context tracker (sampled c while training, c = mu in evaluation); rsac's
        carries its actor encoder's LSTM state from the episode start."""
        if self.rsac is not None:
            return ContextHistory(self.rsac.actor_encoder, self.config.window, "episode", False, self.device)
        if self.encoder is None:
            return None
        sample = training and self.config.context_type == "probabilistic"
        return ContextHistory(self.context_encoder, self.config.window, self.config.context_mode, sample,
                              self.device)

    @torch.inference_mode()
    def act(self, obs: np.ndarray, context: np.ndarray, deterministic: bool = False) -> np.ndarray:
        o = torch.as_tensor(obs, dtype=torch.float32, device=self.device).reshape(1, -1)
        c = torch.as_tensor(context, dtype=torch.float32, device=self.device).reshape(1, -1)
        a = self.sac.actor.deterministic(o, c) if deterministic else self.sac.actor.explore(o, c)
        return a[0].cpu().numpy()

    def store(self, obs, act, rew: float, next_obs, terminated: bool, truncated: bool,
              context: np.ndarray, next_context: np.ndarray) -> None:
        """Add one env step to D_c (transition) and D_rl (with the contexts used at collection time)."""
        if self.context_buffer is not None:
            self.context_buffer.add(obs, act, rew, next_obs, terminated, truncated)
        if self.rl_buffer is not None:
            self.rl_buffer.add(context, obs, act, rew, next_context, next_obs, terminated)

    # ------------------------------------------------------------------ learning
    def _tensor(self, x: np.ndarray) -> Tensor:
        return torch.as_tensor(x, device=self.device)

    def update_rl(self, updates: int = 1) -> list[dict[str, Tensor]]:
        """Phase 2: `updates` SAC steps, each on a uniform D_rl mini-batch (contexts as stored, by default).

        The whole burst's mini-batches are drawn and gathered at once (one copy to the device), in the
        order the steps would draw them one by one. rsac: each step on its own batch of D_c segments.
        """
        if self.rsac is not None:
            return [self.rsac.update(self.segment_tensors(self.sample_segments()), self.spread)
                    for _ in range(updates)]
        size = self.config.batch_size
        slots = self.rl_buffer.sample_slots(updates * size, self.rng).reshape(updates, size)
        b = self.rl_buffer.batch(slots)
        arrays = [self._tensor(x) for x in (b.context, b.obs, b.act, b.rew, b.next_context, b.next_obs,
                                            b.terminated)]
        bootstrap, starts = self.config.bootstrap_context, None
        if bootstrap == "start" and self.context_buffer is not None:  # the slots of an episode's first step
            starts = self._tensor(self.context_buffer.offset[slots] == 0).bool()[..., None]
        stats = []
        for i in range(updates):
            batch = Batch(*(x[i] for x in arrays))
            if self.config.recompute_context and self.encoder is not None:
                batch.context, batch.next_context = self.recompute_contexts(slots[i])
            if bootstrap == "current":
                batch.next_context = batch.context  # V(s', c): one context for both ends of the backup
            elif starts is not None:  # V(s_1, c_0) after an empty window, V(s', c') elsewhere
                batch.next_context = torch.where(starts[i], batch.context, batch.next_context)
            stats.append(self._sac_update(batch))
        return stats

    def sample_segments(self) -> SegmentBatch:
        cfg = self.config
        return self.context_buffer.sample_segments(cfg.segment_batch_size, self.rng, cfg.segment_length,
                                                   cfg.burn_in)

    def segment_tensors(self, seg: SegmentBatch) -> SegmentBatch:
        """The same segments as tensors on the agent's device."""
        return SegmentBatch(**{k: self._tensor(v) for k, v in vars(seg).items()})

    @torch.no_grad()
    def recompute_contexts(self, slots: np.ndarray) -> tuple[Tensor, Tensor]:
        """c and c' of D_rl slots from D_c's windows with the current encoder (the two buffers share slots)."""
        length = self.config.window
        seq = self._tensor(self.context_buffer.windows(slots, length, 1, "window").seq)
        contexts = self.context_encoder(torch.cat([seq[:, :length], seq[:, 1:]]))[0].mu[:, -1]
        return contexts[: len(slots)], contexts[len(slots):]

    @torch.no_grad()
    def refresh_contexts(self, chunk: int = 4096) -> None:
        """Recompute every c and c' stored in D_rl with the current encoder.

        Window mode, one window per stored step: c'_t = q(e_{t-l+1..t}) is computed, and c_t is c'_{t-1}
        of the same episode (or the all-padding context at an episode start); only a step whose predecessor
        has left the FIFO has its c_t computed from its own window. Episode mode: one LSTM run per episode.
        """
        rl, dc, length = self.rl_buffer, self.context_buffer, self.config.window
        n = len(rl)
        if n == 0:
            return
        if self.config.context_mode == "episode":
            return self._refresh_episodes(chunk // 16)
        slots = np.arange(n)
        for start in range(0, n, chunk):
            part = slots[start : start + chunk]
            seq = self._tensor(dc.windows(part, length, 1, "window").seq[:, 1:])
            rl.next_context[part] = self.context_encoder(seq)[0].mu[:, -1].cpu().numpy()
        step, offset = dc.global_step(slots), dc.offset[slots]
        has_prev = (offset > 0) & (step - 1 >= dc.total - n)
        rl.context[slots[has_prev]] = rl.next_context[(slots[has_prev] - 1) % dc.capacity]
        encoder = self.context_encoder
        pad = encoder(torch.zeros(1, length, encoder.transition_dim, device=self.device))[0].mu[:, -1]
        rl.context[slots[offset == 0]] = pad.cpu().numpy()
        orphans = slots[(offset > 0) & ~has_prev]
        if len(orphans):
            rl.context[orphans] = self.recompute_contexts(orphans)[0].cpu().numpy()

    @torch.no_grad()
    def _refresh_episodes(self, chunk: int) -> None:
        """Episode mode: c_t is the encoder's output after [0, e_0, …, e_{t-1}], c'_t the one after e_t, so
        one run over each stored episode gives both. An episode whose start has left the FIFO keeps the
        contexts it was stored with (there is nothing to recompute them from)."""
        rl, dc = self.rl_buffer, self.context_buffer
        n = len(rl)
        slots = (np.arange(dc.total - n, dc.total) % dc.capacity)  # oldest first
        starts = np.flatnonzero(dc.offset[slots] == 0)
        ends = np.append(starts[1:], n)
        for first in range(0, len(starts), chunk):
            begin, stop = starts[first : first + chunk], ends[first : first + chunk]
            longest = int((stop - begin).max())
            seq = np.zeros((len(begin), longest + 1, dc.transition.shape[1]), dtype=np.float32)
            for row, (a, b) in enumerate(zip(begin, stop, strict=True)):
                seq[row, 1 : b - a + 1] = dc.transition[slots[a:b]]
            mu = self.context_encoder(self._tensor(seq))[0].mu.cpu().numpy()  # [E, longest + 1, d]
            for row, (a, b) in enumerate(zip(begin, stop, strict=True)):
                rl.context[slots[a:b]] = mu[row, : b - a]
                rl.next_context[slots[a:b]] = mu[row, 1 : b - a + 1]

    def update_input_statistics(self) -> None:
        """With `encoder_input_norm`: the encoder's input statistics from everything D_c holds now (before a
        burst; contexts are refreshed after it, so acting and D_rl always use one set)."""
        if self.encoder is not None and self.encoder.normalize and len(self.context_buffer):
            stored = self.context_buffer.transition[: len(self.context_buffer)]
            stored = self._tensor(stored)
            self.encoder.set_input_statistics(stored)
            if self.encoder_ema is not None:
                self.encoder_ema.set_input_statistics(stored)

    def update_encoder(self, windows: WindowBatch | None = None) -> dict[str, Tensor]:
        """Phase 3: one step on J_q(ω) = L_CP + β1·L_critic + β2·KL(q(c|e) ‖ N(0, I)) (eq. 5), plus lcsac's
        `beta_presquash`·E[max(|z| − 2, 0)²] on the tanh's input (the hinge)."""
        cfg, encoder = self.config, self.encoder
        assert encoder is not None and self.context_buffer is not None
        if windows is None:
            windows = self.context_buffer.sample_windows(cfg.context_batch_size, self.rng, cfg.window,
                                                         self.objective.ahead, cfg.context_mode)
        seq, valid = self._tensor(windows.seq), self._tensor(windows.valid)
        anchor = self._tensor(windows.anchor)
        n, length = seq.shape[0], cfg.window
        rows = torch.arange(n, device=self.device)

        # Contexts at the anchors: the last step of each window, or every step.
        needs_next = cfg.beta_critic > 0 and cfg.context_mode == "episode"
        h = self._recurrent(seq[:, : length + 1 if needs_next else length])
        if cfg.anchors == "last":
            position = anchor[:, None]
        else:
            position = torch.arange(length, device=self.device).expand(n, length)
        if cfg.anchors == "last" and cfg.context_mode == "window":
            h_anchor = h[:, length - 1 :]  # every window's anchor is its last step: a view, not a gather
        else:
            h_anchor = h[rows[:, None], position]
        dist = encoder.heads(h_anchor)  # [N, J, d]
        context = dist.sample()

        loss, stats = self.objective.loss(context, seq, valid, position)  # L_CP, or what replaces it
        stats.update(self.spread(dist.mu))

        if cfg.beta_critic > 0:  # L_critic with encoder contexts, so its gradient reaches ω
            c_t = context[:, -1] if cfg.anchors == "last" else context[rows, anchor]
            with torch.no_grad():
                if cfg.bootstrap_context == "current":
                    c_next = c_t.detach()
                elif cfg.context_mode == "window":
                    c_next = encoder.heads(self._recurrent(seq[:, 1 : length + 1])[:, -1]).mu
                else:
                    c_next = encoder.heads(h[rows, anchor + 1]).mu
                if cfg.bootstrap_context == "start":  # c at an episode's first step, as in update_rl
                    c_next = torch.where(self._tensor(windows.first).bool()[:, None], c_t.detach(), c_next)
            b = [self._tensor(x) for x in (windows.obs, windows.act, windows.rew, windows.next_obs,
                                           windows.terminated.astype(np.float32))]
            loss_critic = self.sac.critic_loss(b[0], c_t, b[1], b[2], b[3], c_next, b[4])
            loss = loss + cfg.beta_critic * loss_critic
            stats["loss_critic_encoder"] = loss_critic.detach()
        if cfg.beta_kl > 0:
            loss_kl = dist.kl_to_standard_normal().mean()
            loss = loss + cfg.beta_kl * loss_kl
            stats["loss_kl"] = loss_kl.detach()
        if cfg.presquash_weight > 0:  # E[max(|z| − 2, 0)²] on the tanh's input z: nothing while |c| < tanh 2
            loss_presquash = dist.presquash_excess()
            loss = loss + cfg.presquash_weight * loss_presquash
            stats["loss_presquash"] = loss_presquash.detach()

        # Gradients for ω and W only (the critics are not trained here), straight into the Adam kernel.
        adam_step(self.encoder_optimizer, torch.autograd.grad(loss, self.encoder_parameters))
        if self.encoder_ema is not None:  # ω̄ ← τ_e ω + (1 − τ_e) ω̄
            with torch.no_grad():
                lerp_(list(self.encoder_ema.parameters()), list(encoder.parameters()), cfg.encoder_ema)
        return stats

    def _recurrent(self, seq: Tensor) -> Tensor:
        """The encoder's LSTM outputs for the update, in float32 (heads, InfoNCE and the critic term run in
        float32); computed under bfloat16 autocast when `encoder_precision=bfloat16`."""
        with torch.autocast(self.device.type, dtype=torch.bfloat16,
                            enabled=self.config.encoder_precision == "bfloat16"):
            h, _ = self.encoder.recurrent(seq)
        return h.float()

    # ------------------------------------------------------------------ checkpoints
    def nbytes(self) -> int:
        """About the size of a checkpoint: parameters (with Adam's two moments) and both buffers."""
        params = sum(p.numel() * p.element_size() for m in self.modules().values()
                     if isinstance(m, torch.nn.Module) for p in m.parameters())
        buffers = [self.rl_buffer, self.context_buffer] if self.config.save_buffers else []
        arrays = sum(getattr(b, name).nbytes for b in buffers if b is not None for name in b.ARRAYS)
        return 3 * params + arrays

    def modules(self) -> dict[str, torch.nn.Module | torch.optim.Optimizer]:
        parts: dict = {"sac": self.sac, "q_optimizer": self.sac.q_optimizer,
                       "pi_optimizer": self.sac.pi_optimizer}
        if self.sac.alpha_optimizer is not None:
            parts["alpha_optimizer"] = self.sac.alpha_optimizer
        if self.rsac is not None:
            parts["rsac_encoders"] = self.rsac.encoders
        if self.encoder is not None:
            parts.update(encoder=self.encoder, encoder_optimizer=self.encoder_optimizer)
            if self.encoder_ema is not None:
                parts["encoder_ema"] = self.encoder_ema
            parts[self.objective.state_key] = self.objective
        return parts

    def state_dict(self) -> dict:
        return {name: part.state_dict() for name, part in self.modules().items()}

    def load_state_dict(self, state: dict) -> None:
        parts = self.modules()
        if set(state) != set(parts):
            raise ValueError(f"checkpoint holds {sorted(state)}, this config builds {sorted(parts)}")
        for name, part in parts.items():
            part.load_state_dict(state[name])
