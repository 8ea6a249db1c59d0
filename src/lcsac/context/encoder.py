"""The context encoder q_ω(c | e): Linear → ReLU → LSTM → Linear → ReLU → head(s).

Without heads (`head=False`, recurrent SAC's encoders) the context is the LSTM's output itself, at the
LSTM's width, as Ni et al. feed a recurrent SAC's memory on.

Input per step is e_t = concat(s_t, a_t, r_t). The deterministic context is the `mu` head; the
probabilistic one adds a `log_std` head (clamped to [-20, 2]) and samples c = mu + σ·ε while training.
With `squash`, mu = tanh(head): InfoNCE alone lets the context norm grow without bound, which shifts the
inputs of the actor and critics so far that SAC diverges (docs/decisions.md); W can still scale the scores.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from lcsac.ops.fast_linear import data_linear

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
# LC-SAC's hinge penalises the squash's input beyond ±this (|c| = tanh 2 ≈ 0.96, where tanh' ≈ 0.07): an
# entry inside costs nothing, so the hinge cannot shrink a live context (an L2 penalty would), only hold it
# off the flat ends.
PRESQUASH_MARGIN = 2.0


@dataclass
class ContextDistribution:
    """Per-step context statistics, shape [..., d]; `log_std` is None for a deterministic context, `pre` the
    squash's input (mu = tanh(pre)) or None without a squash."""

    mu: Tensor
    log_std: Tensor | None
    pre: Tensor | None = None

    def sample(self) -> Tensor:
        """c = mu + exp(log_std)·ε (reparameterised), or mu for a deterministic context."""
        if self.log_std is None:
            return self.mu
        return self.mu + self.log_std.exp() * torch.randn_like(self.mu)

    def kl_to_standard_normal(self) -> Tensor:
        """KL(N(mu, σ²) ‖ N(0, I)) summed over the context dimensions, shape [...]."""
        if self.log_std is None:
            raise ValueError("the KL term needs a probabilistic context (context_type=probabilistic)")
        var = (2 * self.log_std).exp()
        return 0.5 * (self.mu**2 + var - 1.0 - 2 * self.log_std).sum(-1)

    def presquash_excess(self) -> Tensor:
        """E[max(|pre| − PRESQUASH_MARGIN, 0)²] over every entry: LC-SAC's hinge (squashed contexts)."""
        if self.pre is None:
            raise ValueError("the presquash term needs a squashed context (context_squash=tanh)")
        return (self.pre.abs() - PRESQUASH_MARGIN).clamp(min=0).pow(2).mean()

    def __getitem__(self, index) -> ContextDistribution:
        log_std, pre = (None if x is None else x[index] for x in (self.log_std, self.pre))
        return ContextDistribution(self.mu[index], log_std, pre)


class ContextEncoder(nn.Module):
    """Maps a sequence of transitions [B, T, |s|+|a|+1] to a context for every prefix, [B, T, d]; with
    `head=False`, d is `hidden` and the context is the LSTM's output (`context_dim` must then equal it)."""

    def __init__(self, transition_dim: int, context_dim: int, hidden: int = 128,
                 probabilistic: bool = False, squash: bool = False, head: bool = True) -> None:
        super().__init__()
        if not head and (context_dim != hidden or probabilistic or squash):
            raise ValueError("an encoder without heads gives its LSTM's output: context_dim = hidden, "
                             "deterministic and unsquashed")
        self.transition_dim, self.context_dim, self.probabilistic = transition_dim, context_dim, probabilistic
        self.squash, self.hidden = squash, hidden
        self.input = nn.Linear(transition_dim, hidden)
        self.lstm = nn.LSTM(hidden, hidden, num_layers=1, batch_first=True)
        self.output = nn.Linear(hidden, hidden) if head else None
        self.mu = nn.Linear(hidden, context_dim) if head else None
        self.log_std = nn.Linear(hidden, context_dim) if probabilistic else None

    def like(self) -> ContextEncoder:
        """A freshly initialised encoder of the same shape (the probe's random floor)."""
        return ContextEncoder(self.transition_dim, self.context_dim, self.hidden, self.probabilistic,
                              self.squash, head=self.mu is not None)

    def forward(self, transitions: Tensor, state: tuple[Tensor, Tensor] | None = None
                ) -> tuple[ContextDistribution, tuple[Tensor, Tensor]]:
        """Contexts after each step of `transitions`, starting from `state` (zeros when None)."""
        h, state = self.recurrent(transitions, state)
        return self.heads(h), state

    def recurrent(self, transitions: Tensor, state: tuple[Tensor, Tensor] | None = None
                  ) -> tuple[Tensor, tuple[Tensor, Tensor]]:
        """LSTM outputs [B, T, hidden]; the heads can then run on the anchor steps only."""
        return self.lstm(self.embed(transitions), state)  # one input projection for the whole sequence

    def embed(self, transitions: Tensor) -> Tensor:
        """The LSTM's input, relu(Linear(e)), for transitions [..., |e|] (training and acting alike)."""
        return torch.relu(data_linear(transitions, self.input.weight, self.input.bias))

    def heads(self, h: Tensor) -> ContextDistribution:
        """The context heads on LSTM outputs h [..., hidden] (h itself without heads)."""
        if self.mu is None:
            return ContextDistribution(h, None)
        z = torch.relu(self.output(h))
        log_std = None
        if self.log_std is not None:
            log_std = self.log_std(z).clamp(LOG_STD_MIN, LOG_STD_MAX)
        mu = self.mu(z)
        if self.squash:
            return ContextDistribution(torch.tanh(mu), log_std, pre=mu)
        return ContextDistribution(mu, log_std)
