"""The encoder must really learn (the authors' released code never stepped its optimizer)."""

import numpy as np
import pytest
import torch

from lcsac.algorithms import build, lcsac
from lcsac.config import Config
from lcsac.envs import make


def predictable_agent(**fields):
    """An agent whose D_c holds episodes with a hidden per-episode action vector g: a_t = g, so the
    next transition is predictable from the window (and only from it)."""
    cfg = Config(**{"encoder_hidden": 32, "batch_size": 64, "buffer_size": 4000, "encoder_lr": 3e-3,
                    "encoder_objective": "infonce", "refresh_contexts": False, **fields})
    env = make("lcsac/PointGoal-v0")
    torch.manual_seed(0)
    agent = build(cfg, env.observation_space, env.action_space)
    rng = np.random.default_rng(0)
    for _ in range(100):
        g = rng.uniform(-1, 1, size=2)
        obs = np.zeros(2)
        for t in range(20):
            next_obs = obs + 0.1 * g
            agent.context_buffer.add(obs, g, -np.linalg.norm(next_obs), next_obs, False, t == 19)
            obs = next_obs
    return agent


def run(agent, updates: int) -> tuple[list[float], list[float]]:
    losses, accs = [], []
    for _ in range(updates):
        s = agent.update_encoder()
        losses.append(s["loss_infonce"].item())
        accs.append(s["infonce_acc"].item())
    return losses, accs


def test_encoder_and_W_learn_to_predict_the_next_transition():
    agent = predictable_agent()
    before = {k: v.clone() for k, v in agent.encoder.state_dict().items()}
    W_before = agent.objective.W.detach().clone()
    losses, accs = run(agent, 150)
    for name, value in agent.encoder.state_dict().items():
        assert not torch.equal(value, before[name]), f"encoder weight {name} did not move"
    assert not torch.equal(agent.objective.W.detach(), W_before)
    assert np.mean(losses[-10:]) < np.mean(losses[:10]) - 1.0
    chance = 1 / 64
    assert np.mean(accs[-10:]) > 10 * chance


def test_every_option_trains():
    for fields in (dict(context_type="probabilistic", beta_kl=0.2), dict(beta_critic=0.5),
                   dict(context_squash="none", beta_critic=0.5, bootstrap_context="next")):
        agent = predictable_agent(**fields)
        W_before = agent.objective.W.detach().clone()
        losses, _ = run(agent, 30)
        assert np.isfinite(losses).all(), fields
        assert not torch.equal(agent.objective.W.detach(), W_before), fields
        assert np.mean(losses[-5:]) < np.mean(losses[:5]), fields


def test_refresh_budget_skips_encoder_bursts_whose_refresh_it_cannot_afford(tiny, monkeypatch):
    from lcsac.training.trainer import Trainer as Model

    # bursts every 200 steps from step 200; the k-th refresh covers 200k stored steps. With budget 2 a
    # burst runs while 200(1 + … + k) <= 2 · 200k, i.e. k <= 3: bursts at 200, 400, 600, then skipped until
    # the budget has grown again (at step 1200: 1200 + 1200 <= 2 · 1200)
    monkeypatch.setattr(lcsac, "REFRESH_BUDGET", 2.0)
    model = Model(tiny(steps=1400, context_warmup_updates=0, context_update_every=200))
    bursts = []
    algorithm = model.algorithm
    train = algorithm.encoder_burst
    algorithm.encoder_burst = lambda n: (bursts.append(model.step), train(n))[1]
    model.learn()
    assert bursts == [200, 400, 600, 1200]
    assert algorithm.refreshed == 200 + 400 + 600 + 1200 and algorithm.skipped_bursts == 3
    monkeypatch.setattr(lcsac, "REFRESH_BUDGET", 1e9)
    unbounded = Model(tiny(steps=1400, context_warmup_updates=0, context_update_every=200))
    unbounded.learn()
    assert unbounded.algorithm.skipped_bursts == 0
    assert unbounded.algorithm.refreshed == sum(range(200, 1401, 200))


def _anchor_contexts(agent, windows):
    """The encoder's context heads at the windows' last steps."""
    h, _ = agent.encoder.recurrent(torch.as_tensor(windows.seq)[:, : agent.config.window])
    return agent.encoder.heads(h[:, -1])


def test_the_presquash_penalty_holds_the_context_off_tanh_s_flat_ends_without_shrinking_it(monkeypatch):
    """8 context entries for a 2-d hidden vector at a high encoder lr: without the penalty the unused entries
    drift into tanh's flat ends (measured: 44 % of entries beyond ±0.99 after 300 updates); with
    beta_presquash=1 none do, the contexts' spread stays (0.58 against 0.64) and InfoNCE learns as well."""
    fields = dict(context_squash="tanh", context_dim=8, encoder_lr=1e-2)
    result, agents = {}, {}
    for beta in (0.0, 1.0):
        monkeypatch.setattr(lcsac, "PRESQUASH_WEIGHT", beta)
        agents[beta] = agent = predictable_agent(**fields)
        losses, _ = run(agent, 300)
        windows = agent.context_buffer.sample_windows(256, np.random.default_rng(5), agent.config.window,
                                                      agent.objective.ahead)
        with torch.no_grad():
            mu = _anchor_contexts(agent, windows).mu
        result[beta] = (mu.abs() > 0.99).float().mean().item(), mu.std(0).mean().item(), np.mean(losses[-10:])
    (sat_free, std_free, loss_free), (sat_pen, std_pen, loss_pen) = result[0.0], result[1.0]
    assert sat_free > 0.2 and sat_pen < 0.02, result
    assert std_pen > 0.8 * std_free and loss_pen < loss_free + 0.2, result

    # the term is E[max(|z| - 2, 0)^2] on the tanh's input, here on the saturated encoder's windows
    agent = agents[0.0]
    state = agent.rng.bit_generator.state
    windows = agent.context_buffer.sample_windows(64, agent.rng, agent.config.window, agent.objective.ahead)
    agent.rng.bit_generator.state = state  # update_encoder draws these windows
    with torch.no_grad():
        z = agent.encoder.mu(torch.relu(agent.encoder.output(
            agent.encoder.recurrent(torch.as_tensor(windows.seq)[:, : agent.config.window])[0][:, -1])))
        assert torch.allclose(_anchor_contexts(agent, windows).mu, torch.tanh(z))
    expected = (z.abs() - 2).clamp(min=0).pow(2).mean().item()
    assert expected > 0.1
    assert agent.update_encoder()["loss_presquash"].item() == pytest.approx(expected, rel=1e-5)
