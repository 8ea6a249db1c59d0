import numpy as np
import pytest
import torch
from conftest import RefSAC as SAC

from lcsac import Trainer
from lcsac.algorithms.losses import Batch
from lcsac.algorithms.networks import TwinCritic


def make_sac(context_dim=3, **kw) -> SAC:
    torch.manual_seed(0)
    return SAC(4, 2, context_dim, -np.ones(2), np.ones(2), hidden_sizes=[16, 16], lr=1e-3, gamma=0.9,
               tau=0.5, alpha=0.2, autotune_alpha=kw.get("autotune_alpha", False))


def batch(n=8, context_dim=3, terminated=0.0, requires_grad=False) -> Batch:
    g = torch.Generator().manual_seed(1)
    c = torch.randn(n, context_dim, generator=g).requires_grad_(requires_grad)
    c2 = torch.randn(n, context_dim, generator=g).requires_grad_(requires_grad)
    obs, act = torch.randn(n, 4, generator=g), torch.rand(n, 2, generator=g) * 2 - 1
    rew, next_obs = torch.randn(n, generator=g), torch.randn(n, 4, generator=g)
    return Batch(c, obs, act, rew, c2, next_obs, torch.full((n,), terminated))


def test_termination_stops_bootstrapping_and_truncation_does_not():
    sac, b = make_sac(), batch()
    torch.manual_seed(5)
    terminal = sac.td_target(b.rew, b.next_obs, b.next_context, torch.ones(8))
    assert torch.equal(terminal, b.rew)  # y = r exactly
    torch.manual_seed(5)
    bootstrapped = sac.td_target(b.rew, b.next_obs, b.next_context, torch.zeros(8))
    torch.manual_seed(5)
    a2, logp2 = sac.actor.sample(b.next_obs, b.next_context)
    q2 = sac.critic_target(b.next_obs, b.next_context, a2).min(0).values
    torch.testing.assert_close(bootstrapped, b.rew + 0.9 * (q2 - 0.2 * logp2))


def test_time_limit_truncation_is_stored_as_not_terminal(tiny):
    model = Trainer(tiny(steps=120, algo="sac", eval_every=10_000))
    model.learn()
    dc_free = model.algorithm.rl_buffer
    assert dc_free.terminated[:120].sum() == 0  # PointGoal only truncates (at t = 50, 100)


def test_stored_contexts_receive_no_gradient_from_the_rl_losses():
    sac, b = make_sac(), batch(requires_grad=True)
    sac.update(b)
    assert b.context.grad is None and b.next_context.grad is None


def test_update_trains_actor_and_critics_and_moves_targets_by_tau():
    sac, b = make_sac(), batch()
    actor0 = [p.clone() for p in sac.actor.parameters()]
    critic0 = [p.clone() for p in sac.critic.parameters()]
    target0 = [p.clone() for p in sac.critic_target.parameters()]
    sac.update(b)
    assert all(not torch.equal(a, p) for a, p in zip(actor0, sac.actor.parameters(), strict=True))
    assert all(not torch.equal(a, p) for a, p in zip(critic0, sac.critic.parameters(), strict=True))
    for t0, t1, p in zip(target0, sac.critic_target.parameters(), sac.critic.parameters(), strict=True):
        torch.testing.assert_close(t1, 0.5 * t0 + 0.5 * p)


def test_autotune_alpha_moves_alpha_and_fixed_alpha_does_not():
    fixed, tuned = make_sac(), make_sac(autotune_alpha=True)
    start = fixed.alpha.item()
    assert abs(start - 0.2) < 1e-6 and tuned.alpha.item() == start
    for _ in range(3):
        fixed.update(batch())
        tuned.update(batch())
    assert fixed.alpha.item() == start
    assert abs(tuned.alpha.item() - start) > 1e-4


def test_plain_sac_builds_no_encoder(tiny):
    model = Trainer(tiny(algo="sac"))
    assert set(model.algorithm.replay_buffers()) == {"rl"} and not hasattr(model.algorithm, "encoder")
    assert model.algorithm.context_dim == 0 and model.algorithm.rl_buffer.context.shape[1] == 0
    assert set(model.algorithm.state_dict()) == {"sac", "q_optimizer", "pi_optimizer"}
    first = model.algorithm.actor.trunk[0]
    assert first.in_features == 2  # the observation only


def test_a_burst_of_updates_equals_the_same_updates_one_by_one(tiny):
    """A burst draws and gathers all n mini-batches at once, in the order n single draws take them."""
    models = [Trainer(tiny(algo="sac", steps=300, update_start=10_000, eval_every=10_000)) for _ in range(2)]
    for model in models:
        model.learn()  # the same seed fills the same buffers
    torch.manual_seed(3)
    first, second = (m.algorithm for m in models)
    burst = [first.sac_update(b) for b in first.batches(4)]
    torch.manual_seed(3)
    single = [second.sac_update(next(second.batches(1))) for _ in range(4)]
    for mine, ref in zip(burst, single, strict=True):
        torch.testing.assert_close(mine, ref, atol=1e-6, rtol=0)
    for p, q in zip(first.nets.state_dict().values(), second.nets.state_dict().values(), strict=True):
        torch.testing.assert_close(p, q, atol=1e-6, rtol=0)
    assert models[0].algorithm.rng.integers(10**9) == models[1].algorithm.rng.integers(10**9)


def test_critic_layer_norm_on_one_layer_normalises_that_layer_only():
    ln = torch.nn.functional.layer_norm
    for mode, layer in (("first", 0), ("last", 2)):
        critic = TwinCritic(5, [8, 6, 4], layer_norm=mode)
        assert critic.norm_layers == (layer,) and len(critic.norms) == 1
        assert [norm is not None for norm in critic.norm_at] == [i == layer for i in range(3)]
        z = []
        for hidden in critic.layers:
            hidden.register_forward_hook(lambda m, inp, out, z=z: z.append(out.detach()))
        with torch.no_grad():
            q = critic(torch.randn(32, 3), torch.zeros(32, 0), torch.randn(32, 2))
            for i in range(3):  # each layer's input: relu(x̂) after the normed layer, relu(z) after the others
                h = torch.relu(ln(z[i], z[i].shape[-1:]) if i == layer else z[i])
                torch.testing.assert_close(z[i + 1], critic.layers[i + 1](h), atol=1e-5, rtol=0)
        torch.testing.assert_close(q, z[3].squeeze(-1))
    with pytest.raises(ValueError, match="layer_norm"):
        TwinCritic(5, [8], layer_norm="middle")


def test_critic_layer_norm_normalises_each_hidden_layer_per_critic():
    critic = TwinCritic(5, [8, 8], layer_norm=True)
    seen = []
    for norm in critic.norms:
        norm.register_forward_hook(lambda m, i, out: seen.append(out.detach()))
    with torch.no_grad():
        critic.norms[0].weight[1] *= 3.0  # critic 2's gain: its own parameters
        q = critic(torch.randn(64, 3), torch.zeros(64, 0), torch.randn(64, 2))
    assert q.shape == (2, 64)
    first = seen[0]
    torch.testing.assert_close(first[0].mean(-1), torch.zeros(64), atol=1e-5, rtol=0)
    torch.testing.assert_close(first[0].std(-1, unbiased=False), torch.ones(64), atol=1e-3, rtol=0)
    torch.testing.assert_close(first[1].std(-1, unbiased=False), 3 * torch.ones(64), atol=3e-3, rtol=0)
