"""Recurrent SAC (algo=rsac): segments, the TD target along them, where each loss's gradient goes, masking,
and the one protocol for acting and training."""

import gymnasium as gym
import numpy as np
import pytest
import torch

from lcsac import Config, Trainer
from lcsac.algorithms import build, losses
from lcsac.algorithms.rsac import EncoderContexts, RecurrentSAC, segment_batch, segment_contexts
from lcsac.replay_buffers import ContextBuffer, SegmentBatch

OBS, ACT = 2, 1


def filled_buffer(episodes=((3, True), (6, False))) -> ContextBuffer:
    """Episodes of the given lengths, each ending terminated (True) or truncated (False); random data."""
    rng = np.random.default_rng(0)
    buf = ContextBuffer(100, OBS, ACT)
    for length, terminal in episodes:
        for t in range(length):
            last = t == length - 1
            buf.add(rng.normal(size=OBS), rng.uniform(-1, 1, ACT), rng.normal(), rng.normal(size=OBS),
                    terminated=last and terminal, truncated=last and not terminal)
    return buf


def rsac_of(seed=0) -> RecurrentSAC:
    torch.manual_seed(seed)
    cfg = Config(algo="rsac", hidden_sizes=[8], lr=1e-2, gamma=0.9, tau=0.5, rnn_hidden=8)
    box = gym.spaces.Box(-1.0, 1.0, (OBS,)), gym.spaces.Box(-1.0, 1.0, (ACT,))
    return build(cfg, *box)


def seg_losses(agent: RecurrentSAC, t: SegmentBatch):
    """The batch, its contexts, and the TD target, J_Q and J_π of one update on segments `t`."""
    b, contexts = segment_batch(t), EncoderContexts(agent, t)
    target = losses.td_target(agent.nets, b, contexts.actor()[1].detach(), contexts.target_next())
    loss_q = losses.critic_loss(agent.nets, b, contexts.critic(), target)
    loss_pi = losses.actor_loss(agent.nets, b, contexts.actor()[0], contexts.critic_detached())[0]
    return target, loss_q, loss_pi


def tensors(seg: SegmentBatch) -> SegmentBatch:
    return SegmentBatch(**{k: torch.as_tensor(v) for k, v in vars(seg).items()})


def test_segments_start_at_the_episode_start_and_mask_what_follows_its_end():
    buf = filled_buffer()  # episode A: global steps 0-2 (terminated), episode B: steps 3-8
    seg = buf.segments(np.array([0, 5]), length=3)
    np.testing.assert_array_equal(seg.valid, [[True, True, True], [True, True, True]])
    seg = buf.segments(np.array([1, 4]), length=3)
    np.testing.assert_array_equal(seg.valid, [[True, True, False], [True, True, True]])
    np.testing.assert_array_equal(seg.seq[1, 1:5], buf.transition[3:7])  # fed from B's start
    assert seg.obs[0, 2].sum() == 0 and seg.rew[0, 2] == 0  # padding is zero
    # a column that is padding in every segment is cut off
    seg = buf.segments(np.array([1, 7]), length=3)
    assert seg.valid.shape == (2, 2)
    # segment 0 starts at step 1, fed from step 0 (A's start): seq = [0, e0, e1, e2, then zeros]
    np.testing.assert_array_equal(seg.seq[0, 0], 0)
    np.testing.assert_array_equal(seg.seq[0, 1:4], buf.transition[0:3])
    np.testing.assert_array_equal(seg.seq[0, 4:], 0)
    np.testing.assert_array_equal(seg.position[0], [1, 2, 3])
    # segment 1 starts at step 7 (offset 4), fed from step 3 (B's start): seq = [0, e3 … e8]
    np.testing.assert_array_equal(seg.seq[1, 1:7], buf.transition[3:9])
    np.testing.assert_array_equal(seg.position[1], [4, 5, 6])


def test_sampled_segments_are_chunks_of_their_episode():
    buf = filled_buffer(((7, False),) * 14)  # 98 steps: nothing has left the FIFO
    seg = buf.sample_segments(200, np.random.default_rng(1), length=3)
    # every segment's first step has an offset that is a multiple of L, and it is fed from the episode's
    # start, so position[:, 0] is that offset
    assert set(np.unique(seg.position[:, 0])) == {0, 3, 6}
    assert (seg.valid.sum(1) == np.where(seg.position[:, 0] == 6, 1, 3)).all()


def test_td_target_along_segments_equals_a_hand_computation(monkeypatch):
    """2 segments of 3 steps; the first runs into the end of its (terminated) episode."""
    buf, agent = filled_buffer(), rsac_of()
    seg = buf.segments(np.array([1, 4]), length=3)  # A: steps 1, 2 (end), pad; B: steps 4-6
    t = tensors(seg)
    # a' = tanh of the actor's mean, log π(a'|·) = the mean of a' (deterministic, so the hand path matches)
    def sample(obs, c):
        a = torch.tanh(agent.nets.actor(obs, c)[0])
        return a, a.sum(-1)
    monkeypatch.setattr(agent.nets.actor, "sample", sample)
    target = seg_losses(agent, t)[0].reshape(2, 3)

    enc, enc_q = agent.encoders["actor"], agent.encoders["critic_target"]
    for row, (first, steps) in enumerate([(0, [1, 2]), (3, [4, 5, 6])]):
        for k, step in enumerate(steps):
            history = np.concatenate([np.zeros((1, OBS + ACT + 1)), buf.transition[first : step + 1]])
            h = torch.as_tensor(history, dtype=torch.float32)[None]
            with torch.no_grad():
                c_next, cq_next = enc(h)[0].mu[0, -1:], enc_q(h)[0].mu[0, -1:]
                s_next = torch.as_tensor(buf.next_obs[step : step + 1])
                a_next, logp = sample(s_next, c_next)
                q_next = agent.nets.critic_target(s_next, cq_next, a_next).min(0).values
            done = float(buf.terminated[step])
            expected = buf.transition[step, -1] + 0.9 * (1 - done) * (q_next.item() - 0.2 * logp.item())
            assert target[row, k].item() == pytest.approx(expected, abs=1e-5), (row, k)
    assert buf.terminated[2] and not buf.terminated[4:7].any()


def test_each_loss_reaches_its_own_encoder_only():
    buf, agent = filled_buffer(), rsac_of()
    t = tensors(buf.segments(np.array([0, 3, 5]), length=3))
    actor_side = list(agent.actor_parameters)
    critic_encoders = list(agent.encoders["critic"].parameters())

    def grads(loss, params):
        return [g for g in torch.autograd.grad(loss, params, allow_unused=True, retain_graph=True)]

    def reached(gs):
        return any(g is not None and g.abs().sum() > 0 for g in gs)

    _, loss_q, loss_pi = seg_losses(agent, t)
    assert reached(grads(loss_q, critic_encoders)) and not reached(grads(loss_q, actor_side))
    actor_encoder = list(agent.encoders["actor"].parameters())
    # the critics' encoders get nothing from the actor loss (their contexts are inputs only); the critic
    # MLPs appear in it through Q(s, a(θ)), but `update` steps only the actor's side with it
    assert reached(grads(loss_pi, actor_encoder)) and not reached(grads(loss_pi, critic_encoders))


def test_padding_contributes_nothing_to_either_loss():
    buf, agent = filled_buffer(), rsac_of()
    seg = buf.segments(np.array([1, 4]), length=3)
    assert not seg.valid.all()
    noisy = SegmentBatch(**{k: v.copy() for k, v in vars(seg).items()})
    rng = np.random.default_rng(3)
    pad = ~seg.valid
    for name in ("obs", "act", "next_obs"):
        getattr(noisy, name)[pad] = rng.normal(size=getattr(noisy, name)[pad].shape) * 10
    noisy.rew[pad] = 100.0
    noisy.terminated[pad] = 1.0
    # the encoder input after each segment's last valid step (another episode, or nothing)
    for row in range(2):
        last = seg.position[row, int(seg.valid[row].sum())]
        noisy.seq[row, last + 1 :] = rng.normal(size=noisy.seq[row, last + 1 :].shape)
    found = []
    for s in (seg, noisy):
        torch.manual_seed(0)
        _, loss_q, loss_pi = seg_losses(agent, tensors(s))
        found.append((loss_q.item(), loss_pi.item()))
    assert found[0] == pytest.approx(found[1], abs=1e-6)


def test_acting_context_equals_the_one_recomputed_from_the_buffer(tiny):
    """Record the contexts acted with after the last update burst (steps 1021-1039, the second half of an
    episode) and recompute them from D_c's segments with the final encoder: the refresh after a burst
    keeps acting and training one protocol."""
    model = Trainer(tiny(algo="rsac", steps=1039, update_start=900, rl_update_every=20, segment_batch_size=2,
                       eval_every=100_000))
    acted = []
    act = model.algorithm.act

    def recording(obs, context, deterministic=False):
        if model.step > 1020 and not deterministic:  # training steps, not the final evaluation
            acted.append((model.step, context.copy()))
        return act(obs, context, deterministic)

    model.algorithm.act = recording
    model.learn()
    dc = model.algorithm.context_buffer
    steps = np.array([s for s, _ in acted]) - 1  # global step ids (step 1 is id 0)
    seg = tensors(dc.segments(steps % dc.capacity, length=1))
    with torch.no_grad():
        recomputed = segment_contexts(model.algorithm.encoders["actor"], seg.seq, seg.position)[:, 0].numpy()
    np.testing.assert_allclose(np.array([c for _, c in acted]), recomputed, atol=1e-5)
    assert np.ptp(recomputed, axis=0).max() > 1e-3  # the context depends on the history


def test_rsac_config_builds_no_d_rl_and_probes_its_actor_encoder(tiny):
    model = Trainer(tiny(algo="rsac", steps=300, update_start=200, segment_batch_size=2, eval_every=300))
    rows = model.learn()
    assert set(model.algorithm.replay_buffers()) == {"dc"}
    assert rows[-1]["probe_r2"] is not None
    assert set(model.algorithm.state_dict()) == {"sac", "rsac_encoders", "q_optimizer", "pi_optimizer"}


@pytest.mark.slow
def test_a_short_rsac_run_improves_on_the_untrained_policy(tiny):
    """Learning happens through the segment losses (the 50k-step PointGoal study shows how far: README)."""
    model = Trainer(tiny(algo="rsac", steps=3000, update_start=500, eval_every=3000, eval_episodes=20,
                       hidden_sizes=[64, 64], lr=1e-3, segment_batch_size=4))
    rows = model.learn()
    first, last = rows[0]["return_mean"], rows[-1]["return_mean"]
    # untrained: about -46 to -50; the best memoryless policy about -39 in expectation
    assert last > first + 3.0 and last > -42.0, (first, last)
    assert rows[-1]["probe_r2"] > 0.1  # its actor encoder has begun to carry the goal


def test_every_stored_step_is_trained_on_equally_often():
    """Four 200-step episodes, L = 64: each episode is chunks 0-63, 64-127, 128-191 and the short 192-199.
    Counted over many sampled segments, every step lies in a valid position of one about as often as any
    other (drawing a step, then its chunk, trained the short chunk's steps 8 times less)."""
    buf = ContextBuffer(1000, OBS, ACT)
    for t in range(800):  # the observation is the step's own id
        buf.add(np.array([t, 0.0]), np.zeros(ACT), 0.0, np.zeros(OBS), False, t % 200 == 199)
    counts = np.zeros(800)
    rng = np.random.default_rng(0)
    for _ in range(300):
        seg = buf.sample_segments(64, rng, length=64)
        for start, valid in zip(seg.obs[:, 0, 0].astype(int), seg.valid, strict=True):
            counts[start:start + valid.sum()] += 1
    mean = counts.mean()
    assert counts.min() > 0.85 * mean and counts.max() < 1.15 * mean, (counts[:192].mean(), counts[192:200].mean())


@pytest.mark.parametrize("burn_in, same", [(None, True), (64, False)])
def test_a_segments_first_lstm_state_is_the_one_acting_had_there(tiny, burn_in, same):
    """200-step episodes, L = 64: the LSTM state (h, c) a segment starts from, recomputed from D_c with the
    final encoder, equals the one acting had at that step (late in its episode) when the segment is fed
    from the episode's start (as `segments` feeds it), and not with a burn-in of 64 steps (the LSTM started
    from zeros 64 steps before the segment, as rsac's first version trained)."""
    model = Trainer(tiny(algo="rsac", env="lcsac/PointGoal-v0?episode_steps=200", steps=1199, update_start=900,
                         rl_update_every=20, segment_batch_size=2, eval_every=100_000))
    acted = []
    act = model.algorithm.act

    def recording(obs, context, deterministic=False):
        if model.step > 1180 and not deterministic:  # steps 181-199 of the sixth episode, after the last burst
            h, c = model.history.state
            acted.append((model.step, torch.cat([h, c], -1).numpy().ravel()))
        return act(obs, context, deterministic)

    model.algorithm.act = recording
    model.learn()
    dc, encoder = model.algorithm.context_buffer, model.algorithm.encoders["actor"]
    steps = np.array([s for s, _ in acted]) - 1
    assert (dc.offset[steps % dc.capacity] >= 128).all()  # late in the episode: past two chunks
    seg = tensors(dc.segments(steps % dc.capacity, length=64))
    trained = []
    with torch.no_grad():
        for seq, position in zip(seg.seq, seg.position[:, 0], strict=True):  # the state after c_{t0}'s inputs
            fed = seq[: int(position) + 1]  # the zero start step, then the episode's steps before t0
            if burn_in is not None:
                fed = torch.cat([fed[:1], fed[-burn_in:]])
            _, (h, c) = encoder.recurrent(fed[None])
            trained.append(torch.cat([h, c], -1).numpy().ravel())
    gap = np.abs(np.array([x for _, x in acted]) - np.array(trained)).max()
    assert (gap < 1e-5) == same, gap


def _structure(module: torch.nn.Module) -> list[tuple[str, str, tuple[int, ...]]]:
    return [(f"{name}.{key}", type(m).__name__, tuple(p.shape)) for name, m in module.named_modules()
            for key, p in m.named_parameters(recurse=False)]


def test_rsac_has_lc_sacs_critics_and_feeds_its_lstm_output_on_at_its_width(tiny):
    """The critics (and their targets) have the same layers as LC-SAC's, LayerNorm included, but for the
    first layer's input width; the context is the 128-unit LSTM's output, with no head squeezing it."""
    env = gym.make("lcsac/PointGoal-v0")
    lc = build(tiny(algo="lcsac"), env.observation_space, env.action_space)
    rs = build(tiny(algo="rsac"), env.observation_space, env.action_space)
    d_lc, d_rs = lc.config.context_dim, rs.config.rnn_hidden
    assert d_rs == 128 and rs.config.critic_norm == "first"
    for part in ("critic", "critic_target"):
        mine, theirs = _structure(getattr(rs.nets, part)), _structure(getattr(lc.nets, part))
        widened = [(n, t, tuple(s + d_rs - d_lc if (n, i) == ("layers.0.weight", 1) else s
                                for i, s in enumerate(shape))) for n, t, shape in theirs]
        assert mine == widened
        assert any(t == "EnsembleLayerNorm" for _, t, _ in mine)
    for encoder in rs.encoders.values():
        assert encoder.lstm.hidden_size == 128 and encoder.mu is None and encoder.output is None
    seq = torch.randn(3, 7, rs.obs_dim + rs.act_dim + 1)
    dist, _ = rs.encoders["actor"](seq)
    torch.testing.assert_close(dist.mu, rs.encoders["actor"].recurrent(seq)[0])  # the LSTM's output itself
    assert rs.nets.actor.trunk[0].in_features == rs.obs_dim + 128
