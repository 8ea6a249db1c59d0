import numpy as np

from lcsac.replay_buffers import ContextBuffer, RLBuffer


def fill(buffer: ContextBuffer, lengths: list[int]) -> list[tuple[int, int]]:
    """Episodes of the given lengths; obs = [episode, t], act = [t], rew = episode*100 + t."""
    ids = []
    for ep, length in enumerate(lengths):
        for t in range(length):
            done = t == length - 1
            buffer.add([ep, t], [t], ep * 100 + t, [ep, t + 1], terminated=done and ep % 2 == 0,
                       truncated=done and ep % 2 == 1)
            ids.append((ep, t))
    return ids


def test_windows_never_cross_episode_boundaries_and_pad_with_zeros():
    buffer = ContextBuffer(1000, obs_dim=2, act_dim=1)
    ids = fill(buffer, [3, 7, 1, 12, 5])
    slots = np.arange(len(ids))
    batch = buffer.windows(slots, window=4, horizon=2)
    assert batch.seq.shape == (len(ids), 6, 4)
    for i, (ep, t) in enumerate(ids):
        length = [3, 7, 1, 12, 5][ep]
        for p in range(6):
            src_t = t - 4 + p
            real = 0 <= src_t < length
            assert batch.valid[i, p] == real
            if real:
                assert np.array_equal(batch.seq[i, p], [ep, src_t, src_t, ep * 100 + src_t])
            else:
                assert not batch.seq[i, p].any()  # zero padding, never another episode's step
        # the positive right after the window is the sampled transition itself
        assert np.array_equal(batch.seq[i, 4], [ep, t, t, ep * 100 + t])
        assert batch.anchor[i] == 3
        assert np.array_equal(batch.next_obs[i], [ep, t + 1])


def test_fifo_overwrites_oldest_and_windows_stay_in_episode():
    buffer = ContextBuffer(10, obs_dim=2, act_dim=1)
    fill(buffer, [6, 6, 6])  # 18 steps into 10 slots: steps 8..17 remain
    assert len(buffer) == 10
    batch = buffer.windows(np.arange(10), window=5)
    for i in range(10):
        ep, t = batch.seq[i, 5, :2]  # the positive
        for p in range(5):
            if batch.valid[i, p]:
                assert batch.seq[i, p, 0] == ep and batch.seq[i, p, 1] == t - 5 + p
    # step 8 is episode 1, t = 2: its t = 0, 1 were overwritten and are padding
    i = int(np.flatnonzero((batch.seq[:, 5, 0] == 1) & (batch.seq[:, 5, 1] == 2))[0])
    assert not batch.valid[i, :5].any()


def test_sampling_is_uniform_and_rl_buffer_keeps_contexts():
    rl = RLBuffer(50, obs_dim=1, act_dim=1, context_dim=2)
    for k in range(80):
        rl.add([k, k], [k], [k], float(k), [k, -k], [k + 1], terminated=k % 3 == 0)
    assert len(rl) == 50
    b = rl.sample(10_000, np.random.default_rng(0))
    assert set(np.unique(b.rew)) == set(np.arange(30, 80, dtype=np.float32))
    assert np.array_equal(b.context[:, 0], b.rew) and np.array_equal(b.next_context[:, 1], -b.rew)
    assert np.array_equal(b.terminated, (b.rew % 3 == 0).astype(np.float32))
