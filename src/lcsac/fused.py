"""`SAC.update` with its backward passes written out by hand: the same step, about twice as fast on a CPU.

Eager autograd spends as long dispatching its ~150 small operations per SAC step as the matrix products
take. This module computes the same gradients directly (paper eqs. 6-8, with the chain rule spelled out
below), writes them into gradient tensors that live as long as the parameters, and lets the same fused
Adam optimisers step them. It also runs the actor once on [s'; s] (the actor does not change between the
target and the policy step) and skips every gradient nobody uses: no input gradients for the first layers,
no critic weight-gradients in the policy step, only the action columns of the critic's input gradient.

`tests/test_equivalence.py` checks that it gives the parameters of `SAC.update` and of a textbook
reference to 1e-5. Config `sac_update=autograd` selects the readable version instead.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from lcsac.sac import LOG_STD_MAX, LOG_STD_MIN, SAC, Batch

_relu_backward = torch.ops.aten.threshold_backward  # grad * (h > 0), from the ReLU's output h


class FusedUpdate:
    """Callable like `SAC.update`; shares (does not copy) the SAC module's parameters and optimisers."""

    def __init__(self, sac: SAC) -> None:
        self.sac = sac
        actor = sac.actor
        self.trunk = [m for m in actor.trunk if isinstance(m, torch.nn.Linear)]
        self.heads = [actor.mean, actor.log_std]
        self.critic = list(sac.critic.layers)
        self.target = list(sac.critic_target.layers)
        # Gradients are written in place into these, and handed to Adam directly (p.grad stays untouched).
        self.grad = {p: torch.zeros_like(p) for p in [*actor.parameters(), *sac.critic.parameters(), sac.log_alpha]}
        for opt in (sac.q_optimizer, sac.pi_optimizer, sac.alpha_optimizer):
            if opt is not None:
                group = opt.param_groups[0]
                assert group["fused"] and not group["amsgrad"] and group["weight_decay"] == 0, "plain fused Adam"

    # ------------------------------------------------------------------ the step
    @torch.no_grad()  # no autograd graph at all: every gradient below is explicit
    def __call__(self, b: Batch) -> dict[str, Tensor]:
        sac, actor = self.sac, self.sac.actor
        n_batch = b.obs.shape[0]
        alpha = sac.alpha
        w = alpha / n_batch  # dJ_pi / d log pi per sample

        # The actor on [s'; s] at once: a' for the TD target, a_pi for the policy step.
        x_pi = torch.cat([torch.cat([b.next_obs, b.next_context], 1),
                          torch.cat([b.obs, b.context], 1)])
        h_pi = self._trunk_forward(x_pi)
        mean, raw = (torch.addmm(head.bias, h_pi[-1], head.weight.t()) for head in self.heads)
        eps = torch.empty_like(mean)
        eps[:n_batch].normal_()  # the draws of SAC.update, in its order
        eps[n_batch:].normal_()
        squashed = torch.tanh(raw)
        log_std = LOG_STD_MIN + 0.5 * (LOG_STD_MAX - LOG_STD_MIN) * (squashed + 1)
        std = log_std.exp()
        y = torch.tanh(mean + std * eps)
        one_minus_y2 = 1 - y * y
        jacobian = actor.act_scale * one_minus_y2 + 1e-6
        log_pi = (-0.5 * eps * eps - log_std).sum(1) - 0.5 * math.log(2 * math.pi) * y.shape[1]
        log_pi = log_pi - jacobian.log().sum(1)
        act_pi = y * actor.act_scale + actor.act_bias
        next_act, act = act_pi[:n_batch], act_pi[n_batch:]
        next_log_pi, log_pi_s = log_pi[:n_batch], log_pi[n_batch:]

        # Soft policy evaluation (eqs. 6-7): Q_hat = r + γ(1 − d)(min_i Q̄_i(s', a') − α log π(a'|s')).
        x_next = torch.cat([b.next_obs, b.next_context, next_act], 1)
        q_next = self._critic_forward(self.target, x_next)[0].min(0).values
        target = b.rew + sac.gamma * (1.0 - b.terminated) * (q_next - alpha * next_log_pi)
        x = torch.cat([b.obs, b.context, b.act], 1)
        q, h_q = self._critic_forward(self.critic, x)
        error = q - target  # [2, B]; J_Q = Σ_i ½ mean_b error², so dJ_Q/dq = error / B
        loss_q = 0.5 * (error * error).mean(1).sum()
        self._critic_backward(h_q, (error / n_batch).unsqueeze(-1))
        _adam_step(sac.q_optimizer, self.grad)

        # Soft policy improvement (eq. 8): J_π = mean_b(α log π(a|s) − min_i Q_i(s, a)), with the new critics.
        x_act = torch.cat([b.obs, b.context, act], 1)
        q_pi_all, h_act = self._critic_forward(self.critic, x_act)
        q_pi, which = q_pi_all.min(0)
        grad_q = torch.zeros_like(q_pi_all).scatter_(0, which[None], -1.0 / n_batch).unsqueeze(-1)
        grad_act = self._critic_action_grad(h_act, grad_q, act.shape[1])  # dJ/da, [B, |a|]
        s = slice(n_batch, None)  # the policy step's rows of the [s'; s] batch
        scale = actor.act_scale
        grad_y = grad_act * scale + w * 2 * scale * y[s] / jacobian[s]  # a = y·scale + bias; −log(scale(1−y²))
        grad_pre = grad_y * one_minus_y2[s]  # y = tanh(mean + std·eps)
        grad_log_std = grad_pre * std[s] * eps[s] - w  # and the −log σ term of log π
        grad_raw = grad_log_std * (0.5 * (LOG_STD_MAX - LOG_STD_MIN)) * (1 - squashed[s] ** 2)
        self._actor_backward([h[s] for h in h_pi], x_pi[s], grad_pre, grad_raw)
        _adam_step(sac.pi_optimizer, self.grad)
        loss_pi = (alpha * log_pi_s - q_pi).mean()

        if sac.alpha_optimizer is not None:  # J(α) = −mean(log α (log π + H̄)), gradient in closed form
            self.grad[sac.log_alpha].copy_(-(log_pi_s + sac.target_entropy).mean())
            _adam_step(sac.alpha_optimizer, self.grad)

        torch._foreach_lerp_(sac._target_params, sac._params, sac.tau)
        return {"loss_q": loss_q, "loss_pi": loss_pi, "alpha": sac.alpha, "q_mean": q_pi.mean(),
                "entropy": -log_pi_s.mean()}

    # ------------------------------------------------------------------ networks and their gradients
    def _trunk_forward(self, x: Tensor) -> list[Tensor]:
        hs = []
        for layer in self.trunk:
            x = torch.addmm(layer.bias, x, layer.weight.t()).relu_()
            hs.append(x)
        return hs

    def _actor_backward(self, hs: list[Tensor], x: Tensor, grad_mean: Tensor, grad_raw: Tensor) -> None:
        """Weight gradients of the actor from dJ/d mean and dJ/d (pre-tanh log σ)."""
        h = hs[-1]
        g = None
        for head, grad in zip(self.heads, (grad_mean, grad_raw), strict=True):
            torch.mm(grad.t(), h, out=self.grad[head.weight])
            torch.sum(grad, 0, out=self.grad[head.bias])
            g = torch.mm(grad, head.weight) if g is None else g.addmm_(grad, head.weight)
        for k in reversed(range(len(self.trunk))):
            g = _relu_backward(g, hs[k], 0.0)
            layer = self.trunk[k]
            torch.mm(g.t(), hs[k - 1] if k > 0 else x, out=self.grad[layer.weight])
            torch.sum(g, 0, out=self.grad[layer.bias])
            if k > 0:
                g = torch.mm(g, layer.weight)

    @staticmethod
    def _critic_forward(layers, x: Tensor) -> tuple[Tensor, list[Tensor]]:
        """Q_i(x) for every ensemble member, [n, B], and the layer inputs [x, h1, h2, ...]."""
        hs = [x.expand(layers[0].weight.shape[0], -1, -1)]
        for layer in layers[:-1]:
            hs.append(torch.baddbmm(layer.bias, hs[-1], layer.weight).relu_())
        last = layers[-1]
        return torch.baddbmm(last.bias, hs[-1], last.weight).squeeze(-1), hs

    def _critic_backward(self, hs: list[Tensor], g: Tensor) -> None:
        """Weight gradients of the critics from dJ/dq ([n, B, 1]); no gradient for their input."""
        for k in reversed(range(len(self.critic))):
            layer = self.critic[k]
            torch.bmm(hs[k].mT, g, out=self.grad[layer.weight])
            torch.sum(g, 1, keepdim=True, out=self.grad[layer.bias])
            if k > 0:
                g = _relu_backward(torch.bmm(g, layer.weight.mT), hs[k], 0.0)

    def _critic_action_grad(self, hs: list[Tensor], g: Tensor, act_dim: int) -> Tensor:
        """d(Σ_i g_i·Q_i)/da for the last `act_dim` input columns, summed over the ensemble: [B, |a|]."""
        for k in reversed(range(1, len(self.critic))):
            g = _relu_backward(torch.bmm(g, self.critic[k].weight.mT), hs[k], 0.0)
        return torch.bmm(g, self.critic[0].weight[:, -act_dim:].mT).sum(0)


def _adam_step(optimizer: torch.optim.Adam, grad: dict[Tensor, Tensor]) -> None:
    """`optimizer.step()` with gradients `grad[p]` for one plain fused-Adam group, without the Python
    wrapping around the kernel (hooks, regrouping by device): it costs as much as the kernel here."""
    group = optimizer.param_groups[0]
    params = group["params"]
    states = [optimizer.state[p] for p in params]
    if not states[0]:  # the first step creates the state
        for p in params:
            p.grad = grad[p]
        optimizer.step()
        for p in params:
            p.grad = None
        return
    steps = [s["step"] for s in states]
    torch._foreach_add_(steps, 1)
    beta1, beta2 = group["betas"]
    torch._fused_adam_(params, [grad[p] for p in params], [s["exp_avg"] for s in states],
                       [s["exp_avg_sq"] for s in states], [], steps, amsgrad=False, lr=group["lr"], beta1=beta1,
                       beta2=beta2, weight_decay=0.0, eps=group["eps"], maximize=False, grad_scale=None,
                       found_inf=None)
