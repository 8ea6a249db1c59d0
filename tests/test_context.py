"""One protocol for acting and training: the context the agent acted with at step t is the one the
encoder gives for t's window as D_c cuts it."""

import numpy as np
import pytest
import torch

from lcsac import Trainer
from lcsac.algorithms import losses
from lcsac.context.encoder import ContextEncoder
from lcsac.context.history import ContextHistory, StepWeights
from lcsac.context.refresh import window_contexts


def test_acting_context_equals_context_recomputed_from_buffer(tiny):
    # No updates (update_start > steps): the encoder is the same at collection time and now.
    model = Trainer(tiny(update_start=10_000, steps=400, window=8, eval_every=10_000))
    model.learn()
    agent = model.algorithm
    slots = np.arange(len(agent.rl_buffer))
    batch = agent.context_buffer.windows(slots, window=8)
    with torch.no_grad():
        recomputed = agent.encoder(torch.as_tensor(batch.seq[:, :8]))[0].mu[:, -1].numpy()
        # c' is the window shifted by one step, which ends with e_t
        following = agent.encoder(torch.as_tensor(batch.seq[:, 1:9]))[0].mu[:, -1].numpy()
    np.testing.assert_allclose(agent.rl_buffer.context[slots], recomputed, atol=1e-5)
    np.testing.assert_allclose(agent.rl_buffer.next_context[slots], following, atol=1e-5)
    # the context really depends on the history (not a constant)
    assert np.ptp(recomputed, axis=0).max() > 1e-3


def test_next_context_is_the_context_acted_with_at_the_next_step(tiny):
    model = Trainer(tiny(update_start=10_000, steps=300, eval_every=10_000))
    model.learn()
    rl, dc = model.algorithm.rl_buffer, model.algorithm.context_buffer
    n = len(rl)
    same_episode = dc.offset[1:n] == dc.offset[: n - 1] + 1
    np.testing.assert_array_equal(rl.next_context[: n - 1][same_episode], rl.context[1:n][same_episode])
    assert same_episode.sum() > 200


def test_first_context_of_an_episode_is_the_all_padding_context(tiny):
    model = Trainer(tiny(update_start=10_000, steps=200, eval_every=10_000))
    model.learn()
    rl, dc = model.algorithm.rl_buffer, model.algorithm.context_buffer
    starts = dc.offset[: len(rl)] == 0
    assert starts.sum() == 4  # 200 steps of 50-step episodes
    history = model.algorithm.history(training=False)
    np.testing.assert_allclose(rl.context[: len(rl)][starts], np.repeat(history.reset()[None], 4, 0),
                               atol=1e-6)


@pytest.mark.parametrize("mode", ["window", "episode"])  # LC-SAC's windows, rsac's carried state
def test_refresh_after_an_encoder_change_equals_recomputing_the_window(mode, tiny):
    model = Trainer(tiny(update_start=10_000, steps=1, window=6))
    encoder = model.algorithm.encoder
    history = ContextHistory(encoder, 6, mode)
    rng = np.random.default_rng(0)
    history.reset()
    steps = [(rng.standard_normal(2), rng.uniform(-1, 1, 2), float(rng.standard_normal())) for _ in range(9)]
    for obs, act, rew in steps:
        history.push(obs, act, rew)
    with torch.no_grad():  # an "encoder update"
        for p in encoder.parameters():
            p.add_(0.1 * torch.randn_like(p))
    refreshed = history.refresh()
    seq = np.array([np.concatenate([o, a, [r]]) for o, a, r in steps], dtype=np.float32)
    if mode == "window":
        seq = seq[-6:]
    else:
        seq = np.concatenate([np.zeros((1, 5), np.float32), seq])
    with torch.no_grad():
        expected = encoder(torch.as_tensor(seq)[None])[0].mu[0, -1].numpy()
    np.testing.assert_allclose(refreshed, expected, atol=1e-5)
    # and the next episode starts from the new encoder's all-padding context
    with torch.no_grad():
        pad = encoder(torch.zeros(1, 6 if mode == "window" else 1, 5))[0].mu[0, -1].numpy()
    np.testing.assert_allclose(history.reset(), pad, atol=1e-5)


def test_recomputed_contexts_equal_the_stored_ones_while_the_encoder_is_unchanged(tiny):
    model = Trainer(tiny(update_start=10_000, steps=300, eval_every=10_000))
    model.learn()
    agent = model.algorithm
    slots = np.arange(len(agent.rl_buffer))
    c, c_next = window_contexts(agent.encoder, agent.context_buffer, slots, agent.config.window, agent.device)
    np.testing.assert_allclose(c.numpy(), agent.rl_buffer.context[slots], atol=1e-5)
    np.testing.assert_allclose(c_next.numpy(), agent.rl_buffer.next_context[slots], atol=1e-5)


@pytest.mark.parametrize("bootstrap", ["next", "start"])
def test_bootstrap_context_picks_the_context_of_the_td_targets_next_state(tiny, bootstrap):
    model = Trainer(tiny(update_start=10_000, steps=300, eval_every=10_000, bootstrap_context=bootstrap))
    model.learn()
    agent = model.algorithm
    seen = list(agent.batches(20))  # as the SAC updates of a burst get them
    rl, starts = agent.rl_buffer, 0
    for batch in seen:
        # the batch's (obs, act) rows identify its slots; c is always the stored c of those slots
        rows = [int(np.flatnonzero((rl.obs[: len(rl)] == o).all(1) & (rl.act[: len(rl)] == a).all(1))[0])
                for o, a in zip(batch.obs.numpy(), batch.act.numpy(), strict=True)]
        np.testing.assert_array_equal(batch.context.numpy(), rl.context[rows])
        first = agent.context_buffer.offset[rows] == 0  # an episode's first step: c is the empty window's
        starts += int(first.sum())
        own = {"next": np.zeros_like(first), "start": first}[bootstrap]
        expected = np.where(own[:, None], rl.context[rows], rl.next_context[rows])
        np.testing.assert_array_equal(batch.next_context.numpy(), expected)
        assert bootstrap == "next" or not np.array_equal(rl.next_context[rows], rl.context[rows])
    assert starts > 0  # the draws hold episode starts, where "start" takes c
    if bootstrap == "start":  # ... and steps after them, where it takes c' (checked row by row above)
        assert starts < sum(len(b.obs) for b in seen)


def test_bootstrap_start_holds_in_the_encoders_critic_term(tiny, monkeypatch):
    # beta_critic's L_critic on D_c's windows takes c in V(s', .) at an episode's first step, c' elsewhere
    model = Trainer(tiny(update_start=10_000, steps=300, eval_every=10_000, beta_critic=0.5))
    model.learn()
    agent, length = model.algorithm, model.config.window
    state = agent.rng.bit_generator.state
    windows = agent.context_buffer.sample_windows(agent.config.batch_size, agent.rng, length, agent.objective.ahead)
    first = torch.as_tensor(windows.first)
    assert 0 < int(first.sum()) < len(first)
    with torch.no_grad():
        c = agent.encoder(torch.as_tensor(windows.seq[:, :length]))[0].mu[:, -1]
    seen = {}

    def capture(nets, b, next_context, next_critic_context):
        seen[agent.config.bootstrap_context] = next_context
        raise InterruptedError  # before the step: both calls see the same encoder

    monkeypatch.setattr(losses, "td_target", capture)
    for bootstrap in ("start", "next"):
        agent.config = agent.config.replace(bootstrap_context=bootstrap)
        agent.rng.bit_generator.state = state  # update_encoder draws the windows above
        with pytest.raises(InterruptedError):
            agent.update_encoder()
    start, after = seen["start"], seen["next"]
    torch.testing.assert_close(start[first], c[first])
    torch.testing.assert_close(start[~first], after[~first])
    assert not torch.allclose(after[first], c[first])  # c' differs from c there: the choice is seen


@pytest.mark.parametrize("probabilistic", [False, True])
def test_the_numpy_step_computes_the_encoders_own_equations(probabilistic):
    # StepWeights: embed, nn.LSTM's cell on slots sharing one input, and the heads, against the PyTorch modules
    torch.manual_seed(0)
    encoder = ContextEncoder(7, 3, hidden=16, probabilistic=probabilistic, squash=True)
    w = StepWeights(encoder)
    e = np.random.default_rng(1).normal(3.0, 2.0, 7).astype(np.float32)
    h, c = torch.randn(5, 16), torch.randn(5, 16)
    with torch.no_grad():
        x = encoder.embed(torch.from_numpy(e))
        lstm = encoder.lstm
        h_next, c_next = torch.lstm_cell(x.expand(5, -1), (h, c), lstm.weight_ih_l0, lstm.weight_hh_l0,
                                         lstm.bias_ih_l0, lstm.bias_hh_l0)
        dist = encoder.heads(h_next[-1])
    np.testing.assert_allclose(w.embed(e), x.numpy(), atol=1e-5)
    mine_h, mine_c = w.cell(x.numpy(), h.numpy(), c.numpy())
    np.testing.assert_allclose(mine_h, h_next.numpy(), atol=1e-5)
    np.testing.assert_allclose(mine_c, c_next.numpy(), atol=1e-5)
    mu, log_std = w.heads(h_next[-1].numpy())
    np.testing.assert_allclose(mu, dist.mu.numpy(), atol=1e-5)
    assert (log_std is None) == (not probabilistic)
    if probabilistic:
        np.testing.assert_allclose(log_std, dist.log_std.numpy(), atol=1e-5)
    # a copy, not a view: a later change of the encoder reaches it only through a new StepWeights (refresh)
    with torch.no_grad():
        encoder.mu.bias.add_(1.0)
    np.testing.assert_allclose(w.heads(h_next[-1].numpy())[0], mu)


def test_a_sampled_context_draws_its_noise_from_torchs_generator():
    torch.manual_seed(0)
    encoder = ContextEncoder(5, 3, hidden=8, probabilistic=True)
    history = ContextHistory(encoder, window=4, sample=True)
    history.reset()
    torch.manual_seed(7)
    sampled = history.push(np.ones(2), np.ones(2), 1.0)  # the window [pad, pad, pad, e], e all ones
    torch.manual_seed(7)
    noise = torch.randn(1, 3).numpy()[0]
    seq = torch.zeros(1, 4, 5)
    seq[0, -1] = 1.0
    with torch.no_grad():
        dist, _ = encoder(seq)
    expected = dist.mu[0, -1].numpy() + dist.log_std[0, -1].exp().numpy() * noise
    np.testing.assert_allclose(sampled, expected, atol=1e-5)
    assert np.abs(sampled - dist.mu[0, -1].numpy()).max() > 1e-3  # it was sampled, not the mean


def test_push_before_reset_says_what_to_do():
    history = ContextHistory(ContextEncoder(5, 3, hidden=8), window=4)
    with pytest.raises(RuntimeError, match="reset"):
        history.push(np.ones(2), np.ones(2), 1.0)
