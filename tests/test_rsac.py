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
    cfg = Config(algo="rsac", hidden_sizes=[8], lr=1e-2, gamma=0.9, tau=0.5, context_dim=3, encoder_hidden=8,
                 context_squash="tanh")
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
    seg = buf.segments(np.array([0, 5]), length=3, burn_in=1)
    np.testing.assert_array_equal(seg.valid, [[True, True, True], [True, True, True]])
    seg = buf.segments(np.array([1, 4]), length=3, burn_in=1)
    np.testing.assert_array_equal(seg.valid, [[True, True, False], [True, True, True]])
    np.testing.assert_array_equal(seg.seq[1, 1:5], buf.transition[3:7])  # from B's start: burn-in 1
    assert seg.obs[0, 2].sum() == 0 and seg.rew[0, 2] == 0  # padding is zero
    # a column that is padding in every segment is cut off
    assert buf.segments(np.array([1, 7]), length=3, burn_in=1).valid.shape == (2, 2)
    seg = buf.segments(np.array([1, 7]), length=3, burn_in=1)
    # segment 0 starts at step 1 with one burn-in step (step 0, the episode start): seq = [0, e0, e1, e2]
    np.testing.assert_array_equal(seg.seq[0, 0], 0)
    np.testing.assert_array_equal(seg.seq[0, 1:4], buf.transition[0:3])
    np.testing.assert_array_equal(seg.position[0], [1, 2, 3])
    # segment 1 starts at step 7 (offset 4) with one burn-in step: seq = [0, e6, e7, e8]
    np.testing.assert_array_equal(seg.seq[1, 1:4], buf.transition[6:9])
    np.testing.assert_array_equal(seg.position[1], [1, 2, 3])


def test_sampled_segments_are_chunks_of_their_episode():
    buf = filled_buffer(((7, False),) * 14)  # 98 steps: nothing has left the FIFO
    seg = buf.sample_segments(200, np.random.default_rng(1), length=3, burn_in=100)
    # every segment's first step has an offset that is a multiple of L: its burn-in reaches the episode
    # start exactly (burn_in is larger), so position[:, 0] is that offset
    assert set(np.unique(seg.position[:, 0])) == {0, 3, 6}
    assert (seg.valid.sum(1) == np.where(seg.position[:, 0] == 6, 1, 3)).all()


def test_td_target_along_segments_equals_a_hand_computation(monkeypatch):
    """2 segments of 3 steps; the first runs into the end of its (terminated) episode."""
    buf, agent = filled_buffer(), rsac_of()
    seg = buf.segments(np.array([1, 4]), length=3, burn_in=10)  # A: steps 1, 2 (end), pad; B: steps 4-6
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
    t = tensors(buf.segments(np.array([0, 3, 5]), length=3, burn_in=10))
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
    seg = buf.segments(np.array([1, 4]), length=3, burn_in=10)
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
                       burn_in=100, eval_every=100_000))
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
    seg = tensors(dc.segments(steps % dc.capacity, length=1, burn_in=100))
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
