"""Speed must not change the numbers: the optimised updates (critic ensemble, fused Adam, actor-only
gradients, heads on anchors only) match straightforward reference updates on the same batch and seed."""

import copy

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from conftest import RefSAC as SAC
from torch import nn

from lcsac.algorithms import build
from lcsac.algorithms.losses import Batch
from lcsac.config import Config
from lcsac.envs import make


def linear_from_ensemble(layer, i: int) -> nn.Linear:
    w = layer.weight[i].detach()
    lin = nn.Linear(w.shape[0], w.shape[1])
    with torch.no_grad():
        lin.weight.copy_(w.t())
        lin.bias.copy_(layer.bias[i, 0].detach())
    return lin


def critic_modules(twin) -> list[nn.Sequential]:
    nets = []
    for i in range(2):
        layers = [linear_from_ensemble(layer, i) for layer in twin.layers]
        nets.append(nn.Sequential(layers[0], nn.ReLU(), layers[1], nn.ReLU(), layers[2]))
    return nets


@pytest.mark.parametrize("path", ["fused", "autograd"])
def test_sac_update_matches_a_straightforward_reference(path):
    torch.manual_seed(0)
    sac = SAC(5, 2, 3, -2 * np.ones(2), 2 * np.ones(2), hidden_sizes=[32, 32], lr=1e-3, gamma=0.99, tau=0.05,
              alpha=0.2, autotune_alpha=False)
    update = sac.fused() if path == "fused" else sac.update
    q, q_target = critic_modules(sac.critic), critic_modules(sac.critic_target)
    actor = copy.deepcopy(sac.actor)
    q_opt = torch.optim.Adam([p for net in q for p in net.parameters()], lr=1e-3, foreach=False)
    pi_opt = torch.optim.Adam(actor.parameters(), lr=1e-3, foreach=False)
    g = torch.Generator().manual_seed(1)
    for step in range(3):
        b = Batch(*(torch.randn(64, d, generator=g) for d in (3, 5)), torch.rand(64, 2, generator=g) * 4 - 2,
                  torch.randn(64, generator=g), torch.randn(64, 3, generator=g), torch.randn(64, 5, generator=g),
                  (torch.rand(64, generator=g) < 0.2).float())
        torch.manual_seed(100 + step)
        update(b)

        torch.manual_seed(100 + step)  # the reference, as a textbook would write it
        with torch.no_grad():
            a2, logp2 = actor.sample(b.next_obs, b.next_context)
            x2 = torch.cat([b.next_obs, b.next_context, a2], 1)
            q2 = torch.min(q_target[0](x2), q_target[1](x2)).squeeze(1)
            y = b.rew + 0.99 * (1 - b.terminated) * (q2 - 0.2 * logp2)
        x = torch.cat([b.obs, b.context, b.act], 1)
        loss_q = 0.5 * (F.mse_loss(q[0](x).squeeze(1), y) + F.mse_loss(q[1](x).squeeze(1), y))
        q_opt.zero_grad()
        loss_q.backward()
        q_opt.step()
        a, logp = actor.sample(b.obs, b.context)
        xa = torch.cat([b.obs, b.context, a], 1)
        loss_pi = (0.2 * logp - torch.min(q[0](xa), q[1](xa)).squeeze(1)).mean()
        pi_opt.zero_grad()
        loss_pi.backward()
        pi_opt.step()
        with torch.no_grad():
            for net, target in zip(q, q_target, strict=True):
                for p, p_t in zip(net.parameters(), target.parameters(), strict=True):
                    p_t.mul_(0.95).add_(0.05 * p)

    for mine, ref in zip(sac.actor.parameters(), actor.parameters(), strict=True):
        torch.testing.assert_close(mine, ref, atol=1e-5, rtol=0)
    for twin, nets in ((sac.critic, q), (sac.critic_target, q_target)):
        for i, net in enumerate(nets):
            for k, layer in enumerate(twin.layers):
                torch.testing.assert_close(layer.weight[i].t(), net[2 * k].weight, atol=1e-5, rtol=0)
                torch.testing.assert_close(layer.bias[i, 0], net[2 * k].bias, atol=1e-5, rtol=0)


@pytest.mark.parametrize(("context_dim", "hidden", "autotune", "layer_norm"), [
    (0, [16], True, False), (4, [24, 16, 8], True, False), (2, [32, 32], False, False),
    (2, [32, 32], True, True), (4, [24, 16, 8], False, True), (4, [24, 16, 8], True, "first"),
    (2, [32, 32], False, "last"),
])
def test_fused_sac_update_equals_the_autograd_one(context_dim, hidden, autotune, layer_norm):
    """Same parameters, optimiser moments, alpha and statistics over several steps, for any depth and width,
    with or without the LayerNorm critic."""
    torch.manual_seed(0)
    low, high = np.array([-1.0, 0.0, -3.0]), np.array([1.0, 2.0, 1.0])  # asymmetric bounds: scale and bias matter
    fused = SAC(6, 3, context_dim, low, high, hidden_sizes=hidden, lr=3e-3, gamma=0.9, tau=0.1, alpha=0.3,
                autotune_alpha=autotune, critic_layer_norm=layer_norm)
    if layer_norm:  # gains and biases away from 1 and 0, each member its own, so that their gradients show
        with torch.no_grad():
            for norm in [*fused.critic.norms, *fused.critic_target.norms]:
                norm.weight.uniform_(0.5, 1.5)
                norm.bias.uniform_(-0.3, 0.3)
    plain = copy.deepcopy(fused)
    for name in ("q_optimizer", "pi_optimizer", "alpha_optimizer"):  # deepcopy's optimisers point at the old params
        if getattr(fused, name) is not None:
            params = [dict(plain.named_parameters())[n] for n, p in fused.named_parameters()
                      if any(p is q for q in getattr(fused, name).param_groups[0]["params"])]
            setattr(plain, name, torch.optim.Adam(params, lr=3e-3, fused=True))
    update = fused.fused()
    g = torch.Generator().manual_seed(1)
    for step in range(6):
        b = Batch(torch.randn(48, context_dim, generator=g), torch.randn(48, 6, generator=g),
                  torch.rand(48, 3, generator=g) * 2 - 1, torch.randn(48, generator=g),
                  torch.randn(48, context_dim, generator=g), torch.randn(48, 6, generator=g),
                  (torch.rand(48, generator=g) < 0.3).float())
        torch.manual_seed(step)
        mine = update(b)
        torch.manual_seed(step)
        ref = plain.update(b)
        for key in ref:
            torch.testing.assert_close(mine[key], ref[key], atol=1e-5, rtol=1e-5)
    for (name, p), q in zip(fused.nets.state_dict().items(), plain.nets.state_dict().values(), strict=True):
        torch.testing.assert_close(p, q, atol=1e-5, rtol=0, msg=name)
    for name in ("q_optimizer", "pi_optimizer"):
        for sp, sq in zip(getattr(fused, name).state.values(), getattr(plain, name).state.values(), strict=True):
            torch.testing.assert_close(sp["exp_avg"], sq["exp_avg"], atol=1e-6, rtol=0)
            torch.testing.assert_close(sp["step"], sq["step"])
    if autotune:
        assert fused.log_alpha.item() != pytest.approx(np.log(0.3))  # alpha moved, and equally in both
    assert all(p.grad is None for p in fused.parameters())  # the fused path leaves .grad alone
    assert update.unsupported is None  # the hand-written gradients ran, not the fallback


def test_encoder_update_matches_a_straightforward_reference():
    env = make("lcsac/PointGoal-v0")
    torch.manual_seed(0)
    agent = build(Config(encoder_hidden=16, batch_size=32, buffer_size=2000, encoder_lr=1e-3,
                         encoder_objective="infonce", context_squash="none"), env.observation_space,
                  env.action_space)
    rng = np.random.default_rng(0)
    for t in range(600):
        agent.context_buffer.add(rng.standard_normal(2), rng.uniform(-1, 1, 2), -rng.random(), rng.standard_normal(2),
                                 False, t % 50 == 49)
    encoder, W = copy.deepcopy(agent.encoder), copy.deepcopy(agent.objective.W)
    opt = torch.optim.Adam([*encoder.parameters(), W], lr=1e-3, foreach=False)
    for _ in range(3):
        state = agent.rng.bit_generator.state
        windows = agent.context_buffer.sample_windows(32, agent.rng, 20)
        agent.rng.bit_generator.state = state  # update_encoder draws the same windows
        agent.update_encoder()

        seq = torch.as_tensor(windows.seq)
        dist, _ = encoder(seq[:, :20])  # heads on every step, then take the last
        c = dist.mu[:, -1]  # [N, d]
        e = seq[:, 20]  # the positive right after each window
        logits = c @ (e @ W[0]).t()  # row n: anchor n against every window's positive
        loss = -torch.log_softmax(logits, dim=1).diagonal().mean()
        opt.zero_grad()
        loss.backward()
        opt.step()

    for mine, ref in zip(agent.encoder.parameters(), encoder.parameters(), strict=True):
        torch.testing.assert_close(mine, ref, atol=1e-5, rtol=0)
    torch.testing.assert_close(agent.objective.W, W, atol=1e-5, rtol=0)
