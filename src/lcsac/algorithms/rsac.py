"""Recurrent SAC (`algo=rsac`): the strongest simple peer of LC-SAC (Ni, Eysenbach and Salakhutdinov,
ICML 2022, "Recurrent Model-Free RL Can Be a Strong Baseline for Many POMDPs").

The actor and the critics each have their own encoder of the episode's history (the same
Linear-LSTM-Linear `ContextEncoder` as LC-SAC's, over the transitions before t from a zero start step),
and nothing trains the encoders but the SAC losses (eqs. 6-8): the critic loss the critics' encoder, the
actor loss the actor's. The target critics include their encoders, Polyak-averaged like the rest.
Training runs on segments of L consecutive steps (`ContextBuffer.segments`); every step of a segment is
one SAC sample, the TD target computed along it, steps past the episode's end masked out.

The actor encoder's output is the context the agent acts with (and the one `probe_r2` reads).
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn

from lcsac.ops import kernels
from lcsac.context.encoder import ContextEncoder
from lcsac.algorithms.networks import SAC


def masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    """Mean of x over the entries where mask is 1 (padding contributes nothing)."""
    return (x * mask).sum(-1) / mask.sum().clamp(min=1.0)


def _flat(x: Tensor) -> Tensor:
    """[B, L, …] -> [B·L, …]: every step of every segment one SAC sample."""
    return x.flatten(0, 1)


def _per_critic(c: Tensor) -> Tensor:
    """Critic contexts [n, B, L, d] as the twin critic takes them: [B·L, d] when shared, else [n, B·L, d]."""
    c = c.flatten(1, 2)
    return c[0] if len(c) == 1 else c


class RecurrentSAC:
    """The encoders of recurrent SAC around an existing `SAC` (whose actor and critics take concat(s, c)).

    `encoders` is the one module a checkpoint needs besides the SAC's: actor, critic(s), target critic(s).
    The SAC's two optimisers are rebuilt to step each encoder with the networks whose loss trains it.
    """

    def __init__(self, sac: SAC, transition_dim: int, context_dim: int, hidden: int, squash: bool,
                 separate_critics: bool, lr: float) -> None:
        self.sac = sac

        def encoder() -> ContextEncoder:
            return ContextEncoder(transition_dim, context_dim, hidden, squash=squash)

        critics = nn.ModuleList(encoder() for _ in range(2 if separate_critics else 1))
        self.encoders = nn.ModuleDict({"actor": encoder(), "critic": critics,
                                       "critic_target": copy.deepcopy(critics).requires_grad_(False)})
        sac.q_optimizer = kernels.adam([*sac.critic.parameters(), *critics.parameters()], lr)
        self.actor_parameters = [*sac.actor.parameters(), *self.encoders["actor"].parameters()]
        sac.pi_optimizer = kernels.adam(self.actor_parameters, lr)

    @property
    def actor_encoder(self) -> ContextEncoder:
        return self.encoders["actor"]

    def to(self, device: torch.device) -> RecurrentSAC:
        self.encoders.to(device)
        return self

    @staticmethod
    def contexts(encoder: ContextEncoder, seq: Tensor, position: Tensor) -> Tensor:
        """c_{t0} … c_{t0+L} of each segment, [B, L+1, d]: the encoder's outputs at `position`."""
        mu = encoder(seq)[0].mu
        return mu.gather(1, position[..., None].expand(-1, -1, mu.shape[-1]))

    def critic_contexts(self, seq: Tensor, position: Tensor, target: bool = False) -> Tensor:
        """The critics' contexts, [n, B, L+1, d] with n = 1 (shared) or 2 (one per critic)."""
        encoders = self.encoders["critic_target" if target else "critic"]
        return torch.stack([self.contexts(e, seq, position) for e in encoders])

    def td_target(self, seg, c_pi: Tensor) -> Tensor:
        """Q̂ at every step of the segments, [B·L] (eq. 7): r + γ(1 − d)(min_i Q̄_i(s', a', c̄'_i) − α log π(a'|s', c')).

        c' of step t is c_{t+1}, the encoders' output one position later (after consuming e_t); the target
        critics use their target encoders, a' ~ π(·|s', c') the actor's contexts `c_pi` [B, L+1, d].
        """
        sac, flat = self.sac, _flat
        with torch.no_grad():
            c_q_next = _per_critic(self.critic_contexts(seg.seq, seg.position, target=True)[:, :, 1:])
            next_obs = flat(seg.next_obs)
            next_act, next_log_pi = sac.actor.sample(next_obs, flat(c_pi[:, 1:].detach()))
            next_q = sac.critic_target(next_obs, c_q_next, next_act).min(dim=0).values
            return flat(seg.rew) + sac.gamma * (1.0 - flat(seg.terminated)) * (next_q - sac.alpha * next_log_pi)

    def critic_loss(self, seg, c_pi: Tensor) -> tuple[Tensor, Tensor]:
        """J_Q(φ1) + J_Q(φ2) over the segments' valid steps (eq. 6), and the critics' Q [2, B·L]; its
        gradient reaches the critics and their encoder(s) only."""
        target = self.td_target(seg, c_pi)
        c_q = _per_critic(self.critic_contexts(seg.seq, seg.position)[:, :, :-1])
        q = self.sac.critic(_flat(seg.obs), c_q, _flat(seg.act))
        return 0.5 * masked_mean((q - target) ** 2, _flat(seg.valid).float()).sum(), q

    def actor_loss(self, seg, c_pi: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """J_π = E[α log π(a|s, c) − min_i Q_φi(s, a, c_i)] over the valid steps (eq. 8), with log π and
        min Q [B·L]; the critics' contexts are inputs only, so its gradient reaches the actor's side only."""
        sac = self.sac
        with torch.no_grad():
            c_q = _per_critic(self.critic_contexts(seg.seq, seg.position)[:, :, :-1])
        obs = _flat(seg.obs)
        act, log_pi = sac.actor.sample(obs, _flat(c_pi[:, :-1]))
        q_pi = sac.critic(obs, c_q, act).min(dim=0).values
        return masked_mean(sac.alpha * log_pi - q_pi, _flat(seg.valid).float()), log_pi, q_pi

    def update(self, seg, spread=None) -> dict[str, Tensor]:
        """One SAC step on a batch of segments (tensors shaped as `buffers.SegmentBatch`); `spread(contexts)`
        (optional) adds statistics of the actor encoder's contexts on the valid steps."""
        sac, mask = self.sac, _flat(seg.valid).float()
        c_pi = self.contexts(self.actor_encoder, seg.seq, seg.position)  # c_{t0} … c_{t0+L}, with gradient

        # Soft policy evaluation (eqs. 6-7).
        loss_q, _ = self.critic_loss(seg, c_pi)
        sac.q_optimizer.zero_grad(set_to_none=True)
        loss_q.backward()
        sac.q_optimizer.step()

        # Soft policy improvement (eq. 8), with the critics as they now are; the actor's encoder has not
        # changed, so its contexts are reused.
        loss_pi, log_pi, q_pi = self.actor_loss(seg, c_pi)
        sac.pi_optimizer.zero_grad(set_to_none=True)
        loss_pi.backward(inputs=self.actor_parameters)
        sac.pi_optimizer.step()

        if sac.alpha_optimizer is not None:
            loss_alpha = -masked_mean(sac.log_alpha * (log_pi.detach() + sac.target_entropy), mask)
            sac.alpha_optimizer.zero_grad(set_to_none=True)
            loss_alpha.backward()
            sac.alpha_optimizer.step()

        sac.soft_update()
        with torch.no_grad():
            kernels.lerp_(list(self.encoders["critic_target"].parameters()),
                          list(self.encoders["critic"].parameters()), sac.tau)
        stats = {"loss_q": loss_q.detach(), "loss_pi": loss_pi.detach(), "alpha": sac.alpha,
                 "q_mean": masked_mean(q_pi.detach(), mask), "entropy": -masked_mean(log_pi.detach(), mask)}
        if spread is not None:
            stats.update(spread(_flat(c_pi[:, :-1])[mask.bool()]))
        return stats
