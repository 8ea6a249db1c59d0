"""The fused SAC update is guarded: it runs only on the networks it knows, and its private PyTorch kernels
have public fallbacks that give the same numbers."""

import warnings

import numpy as np
import pytest
import torch
from conftest import RefSAC as SAC
from torch import nn

from lcsac.algorithms.fused import FusedUpdate
from lcsac.algorithms.losses import Batch
from lcsac.algorithms.networks import TwinCritic
from lcsac.ops import kernels


def make_sac(seed: int = 0, **kwargs) -> SAC:
    torch.manual_seed(seed)
    options = {"hidden_sizes": [32, 16], "lr": 3e-3, "gamma": 0.9, "tau": 0.1, "alpha": 0.3,
               "autotune_alpha": True, **kwargs}
    return SAC(5, 2, 3, np.array([-1.0, 0.0]), np.array([1.0, 2.0]), **options)


def batches(n: int, context_dim: int = 3):
    g = torch.Generator().manual_seed(7)
    for _ in range(n):
        yield Batch(torch.randn(40, context_dim, generator=g), torch.randn(40, 5, generator=g),
                    torch.rand(40, 2, generator=g) * 2 - 1, torch.randn(40, generator=g),
                    torch.randn(40, context_dim, generator=g), torch.randn(40, 5, generator=g),
                    (torch.rand(40, generator=g) < 0.2).float())


def run_updates(update, sac: SAC, steps: int = 5) -> list[dict]:
    stats = []
    for step, b in enumerate(batches(steps)):
        torch.manual_seed(100 + step)
        stats.append({k: v.clone() for k, v in update(b).items()})
    return stats


def test_the_public_fallbacks_give_the_fast_paths_parameters():
    fast, public = make_sac(), make_sac()
    fast_stats = run_updates(fast.fused(), fast)
    with kernels.use_public():
        assert not any(kernels.available().values())
        public_stats = run_updates(public.fused(), public)
    assert any(kernels.available().values())  # the block restores the kernels
    for (name, p), q in zip(fast.state_dict().items(), public.state_dict().values(), strict=True):
        torch.testing.assert_close(p, q, atol=1e-5, rtol=0, msg=name)
    for a, b in zip(fast_stats, public_stats, strict=True):
        for key in a:
            torch.testing.assert_close(a[key], b[key], atol=1e-5, rtol=1e-5)
    assert not torch.equal(fast.critic.layers[0].weight, make_sac().critic.layers[0].weight)  # it did learn


def test_relu_backward_and_lerp_fallbacks_equal_the_kernels():
    g, out = torch.randn(6, 4), torch.randn(6, 4).relu()
    sources = [torch.randn(3), torch.randn(2, 2)]
    start = [torch.randn(3), torch.randn(2, 2)]
    expected = [t + 0.25 * (s - t) for t, s in zip(start, sources, strict=True)]
    fast, public = [t.clone() for t in start], [t.clone() for t in start]
    kernels.lerp_(fast, sources, 0.25)
    with kernels.use_public():
        torch.testing.assert_close(kernels.relu_backward(g, out), g * (out > 0))
        kernels.lerp_(public, sources, 0.25)
    torch.testing.assert_close(kernels.relu_backward(g, out), g * (out > 0))
    for a, b, e in zip(fast, public, expected, strict=True):
        torch.testing.assert_close(a, e)
        torch.testing.assert_close(b, e)


def test_layer_norm_and_its_backward_equal_autograds_with_and_without_the_kernels():
    z = (torch.randn(2, 7, 5) * 3 + 1).requires_grad_()
    g = torch.randn(2, 7, 5)
    expected = torch.nn.functional.layer_norm(z, (5,))
    (expected_grad,) = torch.autograd.grad(expected, z, g)
    for public in (False, True):
        with kernels.use_public(public), torch.no_grad():
            x_hat, mean, inv_std = kernels.layer_norm(z, 1e-5)
            grad = kernels.layer_norm_backward(g, z, x_hat, mean, inv_std)
        torch.testing.assert_close(x_hat, expected, atol=1e-5, rtol=0)
        torch.testing.assert_close(mean, z.mean(-1, keepdim=True).detach(), atol=1e-6, rtol=0)
        torch.testing.assert_close(grad, expected_grad, atol=1e-5, rtol=0)


def guarded_update(sac: SAC, match: str) -> FusedUpdate:
    with pytest.warns(RuntimeWarning, match=match) as caught:
        update = sac.fused()
    assert len(caught) == 1 and update.unsupported is not None
    return update


def test_an_unknown_activation_runs_the_autograd_update_with_one_warning():
    sac, reference = make_sac(), make_sac()
    for net in (sac, reference):
        net.actor.trunk[1] = nn.Tanh()
    update = guarded_update(sac, "not Linear-ReLU pairs.*autograd")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no further warning per call
        mine = run_updates(update, sac)
    ref = run_updates(reference.update, reference)
    for a, b in zip(mine, ref, strict=True):
        for key in a:
            torch.testing.assert_close(a[key], b[key])


def test_another_critic_input_order_is_caught_by_the_probe(monkeypatch):
    def forward(self, obs, context, act):  # the same layers on concat(c, s, a)
        x = torch.cat([context, obs, act], dim=-1).expand(self.n, -1, -1)
        for layer in self.layers[:-1]:
            x = torch.relu(layer(x))
        return self.layers[-1](x).squeeze(-1)

    monkeypatch.setattr(TwinCritic, "forward", forward)
    guarded_update(make_sac(), "probe batch")


def test_an_optimiser_the_kernel_cannot_run_is_refused():
    sac = make_sac()
    sac.q_optimizer = torch.optim.Adam(sac.critic.parameters(), lr=1e-3, weight_decay=1e-4)
    guarded_update(sac, "the q optimiser is not plain one-group Adam")


def test_the_known_networks_take_the_fast_path_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert make_sac(autotune_alpha=False).fused().unsupported is None
