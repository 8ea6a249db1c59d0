"""The encoder must really learn (the authors' released code never stepped its optimizer)."""

import numpy as np
import pytest
import torch

from lcsac.algorithms.agent_old import Agent
from lcsac.config import Config
from lcsac.envs import make


def predictable_agent(**fields) -> Agent:
    """An agent whose D_c holds episodes with a hidden per-episode action vector g: a_t = g, so the
    next transition is predictable from the window (and only from it)."""
    cfg = Config(**{"encoder_hidden": 32, "context_batch_size": 64, "buffer_size": 4000, "encoder_lr": 3e-3,
                    "encoder_objective": "infonce", "refresh_contexts": False, **fields})
    env = make("lcsac/PointGoal-v0")
    torch.manual_seed(0)
    agent = Agent(cfg, env.observation_space, env.action_space)
    rng = np.random.default_rng(0)
    for _ in range(100):
        g = rng.uniform(-1, 1, size=2)
        obs = np.zeros(2)
        for t in range(20):
            next_obs = obs + 0.1 * g
            agent.context_buffer.add(obs, g, -np.linalg.norm(next_obs), next_obs, False, t == 19)
            obs = next_obs
    return agent


def run(agent: Agent, updates: int) -> tuple[list[float], list[float]]:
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
    for fields in (dict(anchors="all", horizon=2), dict(positive="s"), dict(context_mode="episode"),
                   dict(context_type="probabilistic", beta_kl=0.2), dict(beta_critic=0.5),
                   dict(context_mode="episode", beta_critic=0.5, anchors="all"),
                   dict(encoder_precision="bfloat16", beta_critic=0.5)):
        agent = predictable_agent(**fields)
        W_before = agent.objective.W.detach().clone()
        losses, _ = run(agent, 30)
        assert np.isfinite(losses).all(), fields
        assert not torch.equal(agent.objective.W.detach(), W_before), fields
        assert np.mean(losses[-5:]) < np.mean(losses[:5]), fields


def test_a_bfloat16_encoder_update_learns_like_the_float32_one():
    """bfloat16 autocast changes the numbers a little, not what is learned."""
    results = {}
    for precision in ("float32", "bfloat16"):
        agent = predictable_agent(encoder_precision=precision)
        results[precision] = run(agent, 150)
        assert agent.encoder.lstm.weight_hh_l0.dtype == torch.float32  # float32 master weights
    (loss32, _), (loss16, acc16) = results["float32"], results["bfloat16"]
    assert np.mean(loss16[-10:]) < np.mean(loss16[:10]) - 1.0
    assert np.mean(acc16[-10:]) > 10 / 64
    assert abs(np.mean(loss16[-10:]) - np.mean(loss32[-10:])) < 0.3
    assert loss16[0] != loss32[0]  # it really ran in another precision


def test_input_normalisation_uses_d_c_statistics_and_keeps_acting_and_training_one_protocol(tiny, tmp_path):
    from lcsac.training.trainer import LCSAC as Model

    model = Model(tiny(steps=700, encoder_input_norm=True, context_update_every=300, refresh_contexts=True))
    model.learn(out=tmp_path / "run")
    enc, dc = model.agent.encoder, model.agent.context_buffer
    stored = dc.transition[:600]  # the statistics were set before the last burst, at step 600
    np.testing.assert_allclose(enc.input_mean.numpy(), stored.mean(0), atol=1e-5)
    np.testing.assert_allclose(enc.input_std.numpy(), np.maximum(stored.std(0, ddof=1), 1e-2), rtol=1e-4)
    assert enc.input_std[-1] < 1.0  # rewards of -3 to 0: their std is below 1
    # saved with the weights: a loaded model acts with the same statistics
    loaded = Model.load(tmp_path / "run")
    torch.testing.assert_close(loaded.agent.encoder.input_mean, enc.input_mean)
    # D_rl's contexts were refreshed with these statistics: recomputing one window gives the stored context
    slot = np.array([650])
    with torch.no_grad():
        seq = torch.as_tensor(dc.windows(slot, model.config.window, 1, "window").seq[:, : model.config.window])
        c = enc(seq)[0].mu[:, -1].numpy()
    np.testing.assert_allclose(model.agent.rl_buffer.context[slot], c, atol=1e-5)


def test_refresh_budget_skips_encoder_bursts_whose_refresh_it_cannot_afford(tiny):
    from lcsac.training.trainer import LCSAC as Model

    # bursts every 200 steps from step 200; the k-th refresh covers 200k stored steps. With budget 2 a
    # burst runs while 200(1 + … + k) <= 2 · 200k, i.e. k <= 3: bursts at 200, 400, 600, then skipped until
    # the budget has grown again (at step 1200: 1200 + 1200 <= 2 · 1200)
    model = Model(tiny(steps=1400, context_warmup_updates=0, context_update_every=200, refresh_budget=2.0))
    bursts = []
    train = model._train_encoder
    model._train_encoder = lambda n: (bursts.append(model.step), train(n))
    model.learn()
    assert bursts == [200, 400, 600, 1200]
    assert model.run.refreshed == 200 + 400 + 600 + 1200 and model.run.skipped_bursts == 3
    unbounded = Model(tiny(steps=1400, context_warmup_updates=0, context_update_every=200, refresh_budget=0))
    unbounded.learn()
    assert unbounded.run.skipped_bursts == 0 and unbounded.run.refreshed == sum(range(200, 1401, 200))


def test_encoder_ema_is_what_acting_and_d_rl_use_and_moves_by_tau_per_update(tiny):
    from lcsac.training.trainer import LCSAC as Model

    model = Model(tiny(steps=1, encoder_ema=0.1))
    agent = model.agent
    assert agent.acting_encoder is agent.encoder_ema and agent.encoder_ema is not agent.encoder
    model = Model(tiny(steps=400, encoder_ema=0.1, context_update_every=200))
    model.learn()
    agent = model.agent
    # D_rl's contexts are the average encoder's: recompute one window with it
    dc, slot = agent.context_buffer, np.array([350])
    seq = torch.as_tensor(dc.windows(slot, model.config.window, 1, "window").seq[:, : model.config.window])
    with torch.no_grad():
        np.testing.assert_allclose(agent.rl_buffer.context[slot], agent.encoder_ema(seq)[0].mu[:, -1].numpy(),
                                   atol=1e-5)
    assert "encoder_ema" in agent.state_dict()
    before = [p.clone() for p in agent.encoder_ema.parameters()]
    agent.update_encoder()
    for old, ema, trained in zip(before, agent.encoder_ema.parameters(), agent.encoder.parameters(), strict=True):
        torch.testing.assert_close(ema, old + 0.1 * (trained - old))
    assert any(not torch.equal(e, t) for e, t in zip(agent.encoder_ema.parameters(), agent.encoder.parameters(),
                                                      strict=True))


def _anchor_contexts(agent: Agent, windows):
    """The encoder's context heads at the windows' last steps (window mode, anchors=last)."""
    h = agent._recurrent(torch.as_tensor(windows.seq)[:, : agent.config.window])
    return agent.encoder.heads(h[:, -1])


def test_the_presquash_penalty_holds_the_context_off_tanh_s_flat_ends_without_shrinking_it():
    """8 context entries for a 2-d hidden vector at a high encoder lr: without the penalty the unused entries
    drift into tanh's flat ends (measured: 44 % of entries beyond ±0.99 after 300 updates); with
    beta_presquash=1 none do, the contexts' spread stays (0.58 against 0.64) and InfoNCE learns as well."""
    fields = dict(context_squash="tanh", context_dim=8, encoder_lr=1e-2)
    result, agents = {}, {}
    for beta in (0.0, 1.0):
        agents[beta] = agent = predictable_agent(**fields, beta_presquash=beta)
        losses, _ = run(agent, 300)
        windows = agent.context_buffer.sample_windows(256, np.random.default_rng(5), agent.config.window,
                                                      agent.objective.ahead, "window")
        with torch.no_grad():
            mu = _anchor_contexts(agent, windows).mu
        result[beta] = (mu.abs() > 0.99).float().mean().item(), mu.std(0).mean().item(), np.mean(losses[-10:])
    (sat_free, std_free, loss_free), (sat_pen, std_pen, loss_pen) = result[0.0], result[1.0]
    assert sat_free > 0.2 and sat_pen < 0.02, result
    assert std_pen > 0.8 * std_free and loss_pen < loss_free + 0.2, result

    # the term is E[max(|z| - 2, 0)^2] on the tanh's input, here on the saturated encoder's windows
    agent = agents[0.0]
    agent.config = agent.config.replace(beta_presquash=1.0)
    windows = agent.context_buffer.sample_windows(256, np.random.default_rng(6), agent.config.window,
                                                  agent.objective.ahead, "window")
    with torch.no_grad():
        z = agent.encoder.mu(torch.relu(agent.encoder.output(
            agent._recurrent(torch.as_tensor(windows.seq)[:, : agent.config.window])[:, -1])))
        assert torch.allclose(_anchor_contexts(agent, windows).mu, torch.tanh(z))
    expected = (z.abs() - 2).clamp(min=0).pow(2).mean().item()
    assert expected > 0.1
    assert agent.update_encoder(windows)["loss_presquash"].item() == pytest.approx(expected, rel=1e-5)
