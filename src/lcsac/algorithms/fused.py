"""The SAC step of `losses.update` with its backward passes written out by hand: the same numbers, fewer
operations (a guarded accelerator; `losses` stays the readable reference).

Eager autograd spends almost as long recording and dispatching its ~150 small operations per SAC step as
the matrix products take. This module computes the same gradients directly (paper eqs. 6-8, with the
chain rule spelled out below) and hands them to the same fused Adam kernel without the optimiser's
Python wrapping. It also runs the actor once on [s'; s] (the actor does not change between the target and
the policy step) and skips every gradient nobody uses: no input gradients for the first layers, no critic
weight-gradients in the policy step, only the action columns of the critic's input gradient.
`tests/test_equivalence.py` checks it against `losses.update` and a textbook reference to 1e-5.

Guarded: it knows one network layout (Linear-ReLU actor trunk with mean and log-σ heads, ensemble
critics on concat(s, c, a), with or without LayerNorm before each hidden ReLU) and contexts stored in the
batch. At construction it checks the networks are that layout, numerically as well (a probe batch through
both forwards); if not, it warns once and every call runs `losses.update`. The private PyTorch kernels it
uses sit behind `lcsac.ops.kernels`, which falls back to public API.
"""

from __future__ import annotations

import math
import warnings

import torch
from torch import Tensor

from lcsac.algorithms import losses
from lcsac.algorithms.losses import Batch, Optimizers
from lcsac.algorithms.networks import (
    LOG_STD_MAX,
    LOG_STD_MIN,
    Actor,
    EnsembleLayerNorm,
    EnsembleLinear,
    SACNetworks,
    TwinCritic,
)
from lcsac.ops.fast_linear import weight_grad
from lcsac.ops.kernels import adam_step, is_plain_adam, layer_norm, layer_norm_backward, relu_backward


class FusedUpdate:
    """Callable like `losses.update` on a batch with stored contexts; shares (does not copy) the networks'
    parameters and the optimisers.

    `unsupported` is None, or why these networks are not the layout the hand-written gradients are for
    (then every call runs `losses.update`).
    """

    def __init__(self, nets: SACNetworks, optimizers: Optimizers) -> None:
        self.sac, self.optimizers = nets, optimizers
        self.unsupported = _layout_problem(nets, optimizers)
        if self.unsupported is None:
            actor = nets.actor
            self.trunk = [m for m in actor.trunk if isinstance(m, torch.nn.Linear)]
            self.heads = [actor.mean, actor.log_std]
            self.critic, self.critic_norms = list(nets.critic.layers), nets.critic.norm_at
            self.target, self.target_norms = list(nets.critic_target.layers), nets.critic_target.norm_at
            self.unsupported = self._forward_mismatch()
        if self.unsupported is not None:
            warnings.warn(f"fused SAC update: {self.unsupported}; running the autograd SAC update instead "
                          "(same maths, slower)", RuntimeWarning, stacklevel=2)

    @torch.no_grad()
    def _forward_mismatch(self) -> str | None:
        """None if a probe batch gives the same outputs through the modules' forwards and through this
        class's (which also catches another input order or activation). The probe has its own generator:
        the run's random streams are untouched."""
        actor = self.sac.actor
        g = torch.Generator(device=actor.mean.weight.device).manual_seed(0)
        in_actor, act_dim = actor.trunk[0].in_features, actor.mean.out_features
        x = torch.randn(5, in_actor + act_dim, generator=g, device=g.device)
        split = in_actor // 2  # an obs part and a context part, so that their order is tested
        obs, context, act = x[:, :split], x[:, split:in_actor], x[:, in_actor:]
        mean, log_std = actor(obs, context)
        _, my_mean, _, my_log_std = self._actor_forward(x[:, :in_actor])
        pairs = [(mean, my_mean), (log_std, my_log_std)]
        for module, layers, norms in ((self.sac.critic, self.critic, self.critic_norms),
                                      (self.sac.critic_target, self.target, self.target_norms)):
            pairs.append((module(obs, context, act), self._critic_forward(layers, norms, x)[0]))
        if all(a.shape == b.shape and torch.allclose(a, b, atol=1e-5) for a, b in pairs):
            return None
        return "a probe batch gives other outputs through the networks' own forwards (input order, activation?)"

    def __call__(self, b: Batch) -> dict[str, Tensor]:
        if self.unsupported is not None:
            return losses.update(self.sac, self.optimizers, b, losses.StoredContexts(b),
                                 list(self.sac.actor.parameters()))
        return self._step(b)

    @torch.no_grad()  # no autograd graph at all: every gradient below is explicit
    def _step(self, b: Batch) -> dict[str, Tensor]:
        sac, optimizers = self.sac, self.optimizers
        n_batch, act_dim = b.act.shape
        alpha = sac.alpha
        eps = b.act.new_empty(2 * n_batch, act_dim)  # noise for a' ~ π(s') and a ~ π(s)
        eps[:n_batch].normal_()  # the draws of losses.update, in its order
        eps[n_batch:].normal_()

        loss_q, critic_grads, saved = self._policy_evaluation(b.context, b.obs, b.act, b.rew, b.next_context,
                                                              b.next_obs, b.terminated, eps, alpha)
        adam_step(optimizers.q, critic_grads)
        loss_pi, actor_grads, q_pi, log_pi = self._policy_improvement(b.context, b.obs, eps, alpha, *saved)
        adam_step(optimizers.pi, actor_grads)
        if optimizers.alpha is not None:  # J(α) = −mean(log α (log π + H̄)), gradient in closed form
            adam_step(optimizers.alpha, [-(log_pi + sac.target_entropy).mean()])
        sac.soft_update()  # φ̄ ← τ φ + (1 − τ) φ̄
        return {"loss_q": loss_q, "loss_pi": loss_pi, "alpha": sac.alpha, "q_mean": q_pi.mean(),
                "entropy": -log_pi.mean()}

    def _policy_evaluation(self, context, obs, act, rew, next_context, next_obs, terminated, eps, alpha):
        """J_Q and its critic gradients (eqs. 6-7), with the actor run once on [s'; s] (it does not change
        before the policy step): Q_hat = r + γ(1 − d)(min_i Q̄_i(s', a') − α log π(a'|s'))."""
        actor, n_batch = self.sac.actor, obs.shape[0]
        x_pi = torch.cat([torch.cat([next_obs, next_context], 1), torch.cat([obs, context], 1)])
        h_pi, mean, squashed, log_std = self._actor_forward(x_pi)
        std = log_std.exp()
        y = torch.tanh(mean + std * eps)
        one_minus_y2 = 1 - y * y
        jacobian = actor.act_scale * one_minus_y2 + 1e-6
        log_pi = (-0.5 * eps * eps - log_std).sum(1) - 0.5 * math.log(2 * math.pi) * y.shape[1]
        log_pi = log_pi - jacobian.log().sum(1)
        act_pi = y * actor.act_scale + actor.act_bias

        x_next = torch.cat([next_obs, next_context, act_pi[:n_batch]], 1)
        q_next = self._critic_forward(self.target, self.target_norms, x_next)[0].min(0).values
        target = rew + self.sac.gamma * (1.0 - terminated) * (q_next - alpha * log_pi[:n_batch])
        q, h_q, normed_q = self._critic_forward(self.critic, self.critic_norms, torch.cat([obs, context, act], 1))
        error = q - target  # [2, B]; J_Q = Σ_i ½ mean_b error², so dJ_Q/dq = error / B
        loss_q = 0.5 * (error * error).mean(1).sum()
        grads = self._critic_backward(h_q, normed_q, (error / n_batch).unsqueeze(-1))
        s = slice(n_batch, None)  # the policy step's rows of the [s'; s] batch
        saved = ([h[s] for h in h_pi], x_pi[s], act_pi[s], y[s], one_minus_y2[s], jacobian[s], std[s],
                 squashed[s], log_pi[s])
        return loss_q, grads, saved

    def _policy_improvement(self, context, obs, eps, alpha, h_pi, x_pi, act, y, one_minus_y2, jacobian, std,
                            squashed, log_pi):
        """J_π = mean_b(α log π(a|s) − min_i Q_i(s, a)) with the updated critics (eq. 8), and its actor
        gradients by the chain rule through a = scale·tanh(mean + σ·ε) + bias."""
        n_batch, scale = obs.shape[0], self.sac.actor.act_scale
        w = alpha / n_batch  # dJ_π / d log π per sample
        q_pi_all, h_act, normed_act = self._critic_forward(self.critic, self.critic_norms,
                                                           torch.cat([obs, context, act], 1))
        q_pi, which = q_pi_all.min(0)
        grad_q = torch.zeros_like(q_pi_all).scatter_(0, which[None], -1.0 / n_batch).unsqueeze(-1)
        grad_act = self._critic_action_grad(h_act, normed_act, grad_q, act.shape[1])  # dJ/da, [B, |a|]
        grad_y = grad_act * scale + w * 2 * scale * y / jacobian  # a = y·scale + bias; −log(scale(1−y²))
        grad_pre = grad_y * one_minus_y2  # y = tanh(mean + std·eps)
        grad_log_std = grad_pre * std * eps[n_batch:] - w  # and the −log σ term of log π
        grad_raw = grad_log_std * (0.5 * (LOG_STD_MAX - LOG_STD_MIN)) * (1 - squashed * squashed)
        grads = self._actor_backward(h_pi, x_pi, grad_pre, grad_raw)
        return (alpha * log_pi - q_pi).mean(), grads, q_pi, log_pi

    # ------------------------------------------------------------------ networks and their gradients
    def _actor_forward(self, x: Tensor) -> tuple[list[Tensor], Tensor, Tensor, Tensor]:
        """The trunk's layer outputs, the mean, tanh of the raw log σ head, and log σ, from x = [s, c]."""
        hs = []
        for layer in self.trunk:
            x = torch.addmm(layer.bias, x, layer.weight.t()).relu_()
            hs.append(x)
        mean, raw = (torch.addmm(head.bias, hs[-1], head.weight.t()) for head in self.heads)
        squashed = torch.tanh(raw)
        return hs, mean, squashed, LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (squashed + 1)

    def _actor_backward(self, hs: list[Tensor], x: Tensor, grad_mean: Tensor, grad_raw: Tensor) -> list[Tensor]:
        """Gradients of the actor's parameters (in `actor.parameters()` order) from dJ/d mean and
        dJ/d (pre-tanh log σ)."""
        h = hs[-1]
        head_grads = [grad_mean.t() @ h, grad_mean.sum(0), grad_raw.t() @ h, grad_raw.sum(0)]
        g = torch.addmm(torch.mm(grad_mean, self.heads[0].weight), grad_raw, self.heads[1].weight)
        trunk_grads: list[Tensor] = []
        for k in reversed(range(len(self.trunk))):
            g = relu_backward(g, hs[k])
            # the first layer's input x = [s, c] is narrow: (xᵀ g)ᵀ, not gᵀ x (lcsac.layers says why)
            trunk_grads[:0] = [g.t() @ hs[k - 1] if k > 0 else weight_grad(x, g), g.sum(0)]
            if k > 0:
                g = g @ self.trunk[k].weight
        return trunk_grads + head_grads

    @staticmethod
    def _critic_forward(layers, norms, x: Tensor) -> tuple[Tensor, list[Tensor], list[tuple[Tensor, ...] | None]]:
        """Q_i(x) for every ensemble member, [n, B], the layer inputs [x, h1, h2, ...] and, with LayerNorm
        (`norms`: per hidden layer its norm or None, `TwinCritic.norm_at`), each hidden layer's z,
        x̂ = (z − mean z)/σ, mean z and 1/σ, or None where it has no norm: h = relu(γ x̂ + β), not relu(z)."""
        hs, normed = [x.expand(layers[0].weight.shape[0], -1, -1)], []
        for k, layer in enumerate(layers[:-1]):
            z = torch.baddbmm(layer.bias, hs[-1], layer.weight)
            norm = norms[k]
            if norm is None:
                normed.append(None)
            else:
                x_hat, mean, inv_std = layer_norm(z, norm.eps)
                normed.append((z, x_hat, mean, inv_std))
                z = torch.addcmul(norm.bias, x_hat, norm.weight)
            hs.append(z.relu_())
        last = layers[-1]
        return torch.baddbmm(last.bias, hs[-1], last.weight).squeeze(-1), hs, normed

    def _critic_backward(self, hs: list[Tensor], normed: list[tuple[Tensor, ...] | None], g: Tensor) -> list[Tensor]:
        """Gradients of the critics' parameters (weight, bias per layer, then the LayerNorms' gain and bias)
        from dJ/dq ([n, B, 1]); none for their input."""
        grads: list[Tensor] = []
        norm_grads: list[Tensor] = []
        for k in reversed(range(len(self.critic))):
            grads[:0] = [hs[k].mT @ g, g.sum(1, keepdim=True)]
            if k > 0:
                g, g_norm = self._hidden_backward(g, k, hs, normed)
                if normed[k - 1] is not None:
                    x_hat = normed[k - 1][1]
                    norm_grads[:0] = [(g_norm * x_hat).sum(1, keepdim=True), g_norm.sum(1, keepdim=True)]
        return grads + norm_grads

    def _critic_action_grad(self, hs: list[Tensor], normed: list[tuple[Tensor, ...] | None], g: Tensor,
                            act_dim: int) -> Tensor:
        """d(Σ_i g_i·Q_i)/da for the last `act_dim` input columns, summed over the ensemble: [B, |a|]."""
        for k in reversed(range(1, len(self.critic))):
            g = self._hidden_backward(g, k, hs, normed)[0]
        return torch.bmm(g, self.critic[0].weight[:, -act_dim:].mT).sum(0)

    def _hidden_backward(self, g: Tensor, k: int, hs: list[Tensor],
                         normed: list[tuple[Tensor, ...] | None]) -> tuple[Tensor, Tensor]:
        """dJ/dz of the hidden layer whose output is hs[k], from dJ/d(output of critic layer k): back through
        layer k's weights, the ReLU and, with LayerNorm, the norm; with it dJ/d(γ x̂ + β), which gives the
        norm's gain and bias gradients."""
        g_norm = relu_backward(g @ self.critic[k].weight.mT, hs[k])
        if normed[k - 1] is None:
            return g_norm, g_norm
        return layer_norm_backward(g_norm * self.critic_norms[k - 1].weight, *normed[k - 1]), g_norm


def _layout_problem(sac: SACNetworks, optimizers: Optimizers) -> str | None:
    """None if `sac` has the network and optimiser types and layer lists the hand-written gradients are
    for; else what differs (`FusedUpdate._forward_mismatch` then checks the numbers)."""
    actor, critics = sac.actor, (sac.critic, sac.critic_target)
    if type(actor) is not Actor or any(type(c) is not TwinCritic for c in critics):
        return f"the networks are {type(actor).__name__} and {type(sac.critic).__name__}, not Actor and TwinCritic"
    kinds = [type(m) for m in actor.trunk]
    if not kinds or kinds != [torch.nn.Linear, torch.nn.ReLU] * (len(kinds) // 2):
        return f"the actor's trunk is {[k.__name__ for k in kinds]}, not Linear-ReLU pairs"
    if type(actor.mean) is not torch.nn.Linear or type(actor.log_std) is not torch.nn.Linear:
        return "the actor's heads are not Linear layers"
    if any(type(layer) is not EnsembleLinear for c in critics for layer in c.layers):
        return "the critics' layers are not EnsembleLinear"
    if any(c.norms is not None and any(type(m) is not EnsembleLayerNorm for m in c.norms) for c in critics):
        return "the critics' norms are not EnsembleLayerNorm"
    if sac.critic.norm_layers != sac.critic_target.norm_layers:
        return "the critic and its target differ in LayerNorm"
    for name in ("q", "pi", "alpha"):
        opt = getattr(optimizers, name)
        if opt is not None and not is_plain_adam(opt):
            return f"the {name} optimiser is not plain one-group Adam"
    for opt, module in ((optimizers.q, sac.critic), (optimizers.pi, sac.actor)):
        if [id(p) for p in opt.param_groups[0]["params"]] != [id(p) for p in module.parameters()]:
            return "an optimiser's parameters are not its network's, in order"
    return None
