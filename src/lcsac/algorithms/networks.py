"""The networks of Soft Actor-Critic on concat(s, c) (paper eqs. 6-8); with context_dim = 0, plain SAC's.

The twin critics are one ensemble evaluated with a single batched matrix product per layer; the
actor's loss only accumulates gradients into the actor, so the critic weight-gradients it would
throw away are never computed.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from lcsac.ops import kernels

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers += [nn.Linear(sizes[i], sizes[i + 1]), nn.ReLU()]
    return nn.Sequential(*layers)


class EnsembleLinear(nn.Module):
    """`n` independent linear layers, [n, B, in] -> [n, B, out], initialised like nn.Linear."""

    def __init__(self, n: int, in_dim: int, out_dim: int) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(in_dim)
        self.weight = nn.Parameter(torch.empty(n, in_dim, out_dim).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, 1, out_dim).uniform_(-bound, bound))

    def forward(self, x: Tensor) -> Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleLayerNorm(nn.Module):
    """LayerNorm over the features of each of `n` members, each with its own gain and bias."""

    eps = 1e-5  # added to the variance (torch's default; the fused update reads it from here)

    def __init__(self, n: int, dim: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.ones(n, 1, dim))
        self.bias = nn.Parameter(torch.zeros(n, 1, dim))

    def forward(self, x: Tensor) -> Tensor:
        return torch.nn.functional.layer_norm(x, x.shape[-1:], eps=self.eps) * self.weight + self.bias


LAYER_NORM_CHOICES = ("none", "all", "first", "last")  # which hidden layers of a critic have LayerNorm


def norm_layers(layer_norm: bool | str, n_hidden: int) -> tuple[int, ...]:
    """The hidden layers (0-based) with LayerNorm: "all" (True), "none" (False), or only the "first" or "last"."""
    mode = ("all" if layer_norm else "none") if isinstance(layer_norm, bool) else layer_norm
    if mode not in LAYER_NORM_CHOICES:
        raise ValueError(f"layer_norm must be one of {LAYER_NORM_CHOICES}, not {layer_norm!r}")
    return {"none": (), "all": tuple(range(n_hidden)), "first": (0,), "last": (n_hidden - 1,)}[mode]


class TwinCritic(nn.Module):
    """Q_φ1, Q_φ2 (s, a, c) as one ensemble; returns [2, B]. With `layer_norm`, each hidden layer it names
    (`norm_layers`) is Linear → LayerNorm → ReLU (RLPD, BRO: it keeps Q estimates from running away);
    `norms` holds their LayerNorms in layer order, `norm_at[i]` the one of hidden layer i, if any."""

    def __init__(self, in_dim: int, hidden_sizes: list[int], n: int = 2, layer_norm: bool | str = False) -> None:
        super().__init__()
        sizes = [in_dim, *hidden_sizes, 1]
        pairs = zip(sizes[:-1], sizes[1:], strict=True)
        self.layers = nn.ModuleList(EnsembleLinear(n, a, b) for a, b in pairs)
        self.norm_layers = norm_layers(layer_norm, len(hidden_sizes))
        self.norms = nn.ModuleList(EnsembleLayerNorm(n, hidden_sizes[i]) for i in self.norm_layers) \
            if self.norm_layers else None
        self.n = n

    @property
    def norm_at(self) -> list[EnsembleLayerNorm | None]:
        """Per hidden layer, its LayerNorm or None."""
        found = dict(zip(self.norm_layers, self.norms or [], strict=True))
        return [found.get(i) for i in range(len(self.layers) - 1)]

    def forward(self, obs: Tensor, context: Tensor, act: Tensor) -> Tensor:
        """obs [B, |s|], act [B, |a|]; context [B, d], or [n, B, d] for one context per critic."""
        if context.dim() == 3:
            x = torch.cat([obs.expand(self.n, -1, -1), context, act.expand(self.n, -1, -1)], dim=-1)
        else:
            x = torch.cat([obs, context, act], dim=-1).expand(self.n, -1, -1)
        for layer, norm in zip(self.layers[:-1], self.norm_at, strict=True):
            x = layer(x)
            x = torch.relu(norm(x) if norm is not None else x)
        return self.layers[-1](x).squeeze(-1)


class Actor(nn.Module):
    """π_θ(a | s, c): tanh-squashed diagonal Gaussian, rescaled to the action bounds."""

    def __init__(self, in_dim: int, act_dim: int, hidden_sizes: list[int],
                 act_low: Tensor, act_high: Tensor) -> None:
        super().__init__()
        self.trunk = mlp([in_dim, *hidden_sizes])
        self.mean = nn.Linear(hidden_sizes[-1], act_dim)
        self.log_std = nn.Linear(hidden_sizes[-1], act_dim)
        self.register_buffer("act_scale", (act_high - act_low) / 2)
        self.register_buffer("act_bias", (act_high + act_low) / 2)

    def forward(self, obs: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        h = self.trunk(torch.cat([obs, context], dim=-1))
        log_std = torch.tanh(self.log_std(h))
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (log_std + 1)
        return self.mean(h), log_std

    def sample(self, obs: Tensor, context: Tensor) -> tuple[Tensor, Tensor]:
        """a ~ π(·|s, c) (reparameterised) and log π(a|s, c) with the tanh change of variables."""
        mean, log_std = self(obs, context)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        y = torch.tanh(u)
        log_prob = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        log_prob = log_prob - torch.log(self.act_scale * (1 - y.pow(2)) + 1e-6).sum(-1)
        return y * self.act_scale + self.act_bias, log_prob

    def explore(self, obs: Tensor, context: Tensor) -> Tensor:
        """a ~ π(·|s, c) without its log-probability (acting)."""
        mean, log_std = self(obs, context)
        return torch.tanh(mean + log_std.exp() * torch.randn_like(mean)) * self.act_scale + self.act_bias

    def deterministic(self, obs: Tensor, context: Tensor) -> Tensor:
        mean, _ = self(obs, context)
        return torch.tanh(mean) * self.act_scale + self.act_bias


class SACNetworks(nn.Module):
    """SAC's networks: the actor, twin critics with Polyak-averaged targets, and log α (fixed, or tuned towards
    entropy −|A|). The losses that train them are `lcsac.algorithms.losses`; their optimisers belong to the
    algorithm, which decides what else each loss trains (an encoder, for recurrent SAC)."""

    def __init__(self, obs_dim: int, act_dim: int, context_dim: int, act_low, act_high, *,
                 hidden_sizes: list[int], gamma: float, tau: float, alpha: float,
                 autotune_alpha: bool, critic_layer_norm: bool | str = False) -> None:
        super().__init__()
        low = torch.as_tensor(act_low, dtype=torch.float32)
        high = torch.as_tensor(act_high, dtype=torch.float32)
        self.actor = Actor(obs_dim + context_dim, act_dim, hidden_sizes, low, high)
        self.critic = TwinCritic(obs_dim + context_dim + act_dim, hidden_sizes, layer_norm=critic_layer_norm)
        self.critic_target = TwinCritic(obs_dim + context_dim + act_dim, hidden_sizes, layer_norm=critic_layer_norm)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.requires_grad_(False)
        self.gamma, self.tau, self.autotune = gamma, tau, autotune_alpha
        self.log_alpha = nn.Parameter(torch.tensor(math.log(alpha) if alpha > 0 else -math.inf),
                                      requires_grad=autotune_alpha)
        self.target_entropy = -float(act_dim)

    @property
    def alpha(self) -> Tensor:
        return self.log_alpha.detach().exp()

    @torch.no_grad()
    def soft_update(self) -> None:
        """Polyak averaging of the target critics: φ̄ ← τ φ + (1 − τ) φ̄ (one fused call for all tensors)."""
        kernels.lerp_(list(self.critic_target.parameters()), list(self.critic.parameters()), self.tau)
