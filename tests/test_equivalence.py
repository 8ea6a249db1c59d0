"""Speed must not change the numbers: the optimised updates (critic ensemble, fused Adam, actor-only
gradients, heads on anchors only) match straightforward reference updates on the same batch and seed."""

import copy

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from lcsac.agent import Agent
from lcsac.config import Config
from lcsac.envs import make
from lcsac.sac import SAC, Batch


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


def test_sac_update_matches_a_straightforward_reference():
    torch.manual_seed(0)
    sac = SAC(5, 2, 3, -2 * np.ones(2), 2 * np.ones(2), hidden_sizes=[32, 32], lr=1e-3, gamma=0.99, tau=0.05,
              alpha=0.2, autotune_alpha=False)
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
        sac.update(b)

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


def test_encoder_update_matches_a_straightforward_reference():
    env = make("lcsac/PointGoal-v0")
    torch.manual_seed(0)
    agent = Agent(Config(encoder_hidden=16, context_batch_size=32, buffer_size=2000, lr=1e-3), env.observation_space,
                  env.action_space)
    rng = np.random.default_rng(0)
    for t in range(600):
        agent.context_buffer.add(rng.standard_normal(2), rng.uniform(-1, 1, 2), -rng.random(), rng.standard_normal(2),
                                 False, t % 50 == 49)
    encoder, W = copy.deepcopy(agent.encoder), copy.deepcopy(agent.infonce.W)
    opt = torch.optim.Adam([*encoder.parameters(), W], lr=1e-3, foreach=False)
    for _ in range(3):
        windows = agent.context_buffer.sample_windows(32, rng, 20)
        agent.update_encoder(windows)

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
    torch.testing.assert_close(agent.infonce.W, W, atol=1e-5, rtol=0)
