"""SAC's losses (paper eqs. 6-8) and its gradient step, written once for every algorithm.

Each loss is a function of the networks and a batch, with an optional mask (recurrent SAC trains on padded
segments) and the contexts the actor and the critics see besides s. Plain SAC's contexts are empty, LC-SAC's
are stored in D_rl, recurrent SAC's come from encoders that the same losses train: a `Contexts` object says
which, so that `update` reads top to bottom like the paper whatever the algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import torch
from torch import Tensor

from lcsac.algorithms.networks import SACNetworks
from lcsac.ops.kernels import adam

STATS = ("loss_q", "loss_pi", "alpha", "q_mean", "entropy")  # what `update` returns, in order


@dataclass
class Batch:
    """A mini-batch as tensors. `context`, `next_context`: c and c' as stored in D_rl ([B, 0] for plain SAC;
    None where an encoder computes them); `mask`: 1 for a real sample, 0 for padding (None: all real)."""

    context: Tensor | None
    obs: Tensor
    act: Tensor
    rew: Tensor
    next_context: Tensor | None
    next_obs: Tensor
    terminated: Tensor
    mask: Tensor | None = None


@dataclass
class Optimizers:
    """The optimisers of one SAC: the critics' (and whatever J_Q trains besides), the actor's, α's or None."""

    q: torch.optim.Optimizer
    pi: torch.optim.Optimizer
    alpha: torch.optim.Optimizer | None = None

    @classmethod
    def adam(cls, nets: SACNetworks, lr: float, critic: list[Tensor] = (), actor: list[Tensor] = ()) -> Optimizers:
        """Adam for J_Q over the critics and `critic`, for J_π over the actor and `actor`, for α if it is tuned."""
        return cls(adam([*nets.critic.parameters(), *critic], lr), adam([*nets.actor.parameters(), *actor], lr),
                   adam([nets.log_alpha], lr) if nets.autotune else None)


class Contexts(Protocol):
    """What the actor and the critics see besides s, for one update."""

    def actor(self) -> tuple[Tensor, Tensor]:
        """The actor's c at s and c' at s' (with gradient where an encoder of the actor trains)."""

    def critic(self) -> Tensor:
        """The critics' c at s, with gradient where their encoder trains ([B, d], or [2, B, d], one per critic)."""

    def critic_detached(self) -> Tensor:
        """The critics' c at s as inputs only, after the critic step (J_π does not train them)."""

    def target_next(self) -> Tensor:
        """The target critics' c' at s'."""

    def soft_update(self) -> None:
        """Polyak-average whatever the target critics' contexts come from (nothing, for stored contexts)."""


class StoredContexts:
    """Contexts that are inputs only: those of a D_rl batch (empty for plain SAC); no gradient reaches them."""

    def __init__(self, b: Batch) -> None:
        self.c, self.c_next = b.context.detach(), b.next_context.detach()

    def actor(self) -> tuple[Tensor, Tensor]:
        return self.c, self.c_next

    def critic(self) -> Tensor:
        return self.c

    def critic_detached(self) -> Tensor:
        return self.c

    def target_next(self) -> Tensor:
        return self.c_next

    def soft_update(self) -> None:
        pass


def mean(x: Tensor, mask: Tensor | None) -> Tensor:
    """The mean over the last dimension, or over its entries where `mask` is 1 (padding counts nothing)."""
    return x.mean(-1) if mask is None else (x * mask).sum(-1) / mask.sum().clamp(min=1.0)


def td_target(nets: SACNetworks, b: Batch, next_context: Tensor, next_critic_context: Tensor) -> Tensor:
    """Q̂ = r + γ(1 − terminated)(min_i Q̄_i(s', a', c̄') − α log π(a'|s', c')), a' ~ π(·|s', c') (eq. 7).

    Truncation is not termination: a time-limited step still bootstraps."""
    with torch.no_grad():
        next_act, next_log_pi = nets.actor.sample(b.next_obs, next_context)
        next_q = nets.critic_target(b.next_obs, next_critic_context, next_act).min(dim=0).values
        return b.rew + nets.gamma * (1.0 - b.terminated) * (next_q - nets.alpha * next_log_pi)


def critic_loss(nets: SACNetworks, b: Batch, critic_context: Tensor, target: Tensor) -> Tensor:
    """J_Q(φ1) + J_Q(φ2), each ½ E[(Q_φi(s, a, c) − Q̂)²] (eq. 6)."""
    q = nets.critic(b.obs, critic_context, b.act)
    return 0.5 * mean((q - target) ** 2, b.mask).sum()


def actor_loss(nets: SACNetworks, b: Batch, context: Tensor, critic_context: Tensor
               ) -> tuple[Tensor, Tensor, Tensor]:
    """J_π = E[α log π(a|s, c) − min_i Q_φi(s, a, c)], a ~ π(·|s, c) reparameterised (eq. 8); with log π and
    min Q of the batch."""
    act, log_pi = nets.actor.sample(b.obs, context)
    q_pi = nets.critic(b.obs, critic_context, act).min(dim=0).values
    return mean(nets.alpha * log_pi - q_pi, b.mask), log_pi, q_pi


def alpha_loss(nets: SACNetworks, log_pi: Tensor, mask: Tensor | None) -> Tensor:
    """J(α) = E[−log α (log π + H̄)] with the target entropy H̄ = −|A|."""
    return -mean(nets.log_alpha * (log_pi.detach() + nets.target_entropy), mask)


def _step(optimizer: torch.optim.Optimizer, loss: Tensor, inputs: list[Tensor] | None = None) -> None:
    optimizer.zero_grad(set_to_none=True)
    loss.backward(inputs=inputs)
    optimizer.step()


def update(nets: SACNetworks, optimizers: Optimizers, b: Batch, contexts: Contexts,
           actor_parameters: list[Tensor]) -> dict[str, Tensor]:
    """One SAC step: soft policy evaluation, then improvement with the critics as they now are, α, and the
    targets' Polyak averaging. `actor_parameters`: what J_π trains (the actor, and its encoder if any)."""
    c, c_next = contexts.actor()

    # Soft policy evaluation (eqs. 6-7).
    target = td_target(nets, b, c_next.detach(), contexts.target_next())
    loss_q = critic_loss(nets, b, contexts.critic(), target)
    _step(optimizers.q, loss_q)

    # Soft policy improvement (eq. 8); the critics' contexts are inputs only.
    loss_pi, log_pi, q_pi = actor_loss(nets, b, c, contexts.critic_detached())
    _step(optimizers.pi, loss_pi, actor_parameters)

    if optimizers.alpha is not None:
        _step(optimizers.alpha, alpha_loss(nets, log_pi, b.mask))

    nets.soft_update()
    contexts.soft_update()
    return {"loss_q": loss_q.detach(), "loss_pi": loss_pi.detach(), "alpha": nets.alpha,
            "q_mean": mean(q_pi.detach(), b.mask), "entropy": -mean(log_pi.detach(), b.mask)}
