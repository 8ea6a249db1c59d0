"""The fast forms of the encoder's and decoder's first layers compute what the modules declare."""

import torch
import torch.nn.functional as F

from lcsac.context.reward_decoder import RewardDecoder
from lcsac.ops.fast_linear import data_linear


def test_data_linear_gives_linear_values_and_gradients():
    torch.manual_seed(0)
    x = torch.randn(6, 5, 3)  # data: no gradient
    weight = torch.randn(4, 3, requires_grad=True)
    bias = torch.randn(4, requires_grad=True)
    upstream = torch.randn(6, 5, 4)
    for b in (bias, None):
        fast = data_linear(x, weight, b)
        plain = F.linear(x, weight, b)
        assert fast.shape == (6, 5, 4) and torch.allclose(fast, plain, atol=1e-6)
        params = [weight] + ([b] if b is not None else [])
        grads_fast = torch.autograd.grad((fast * upstream).sum(), params)
        grads_plain = torch.autograd.grad((plain * upstream).sum(), params)
        for g_fast, g_plain in zip(grads_fast, grads_plain, strict=True):
            assert g_fast.shape == g_plain.shape and torch.allclose(g_fast, g_plain, atol=1e-5)
    # an input that needs its own gradient gets it (the plain path)
    x.requires_grad_(True)
    (grad_x,) = torch.autograd.grad(data_linear(x, weight, bias).sum(), [x])
    assert torch.allclose(grad_x, weight.sum(0).expand(6, 5, 3))


def test_the_decoder_is_its_declared_net_and_blind_to_invalid_steps():
    torch.manual_seed(0)
    decoder = RewardDecoder(context_dim=2, obs_dim=2, act_dim=1, hidden=8, decode_horizon=3, beta_state=1.0)
    segment, valid = torch.randn(4, 6, 4), torch.rand(4, 6) > 0.3
    context = torch.randn(4, 2, requires_grad=True)
    decoded = decoder._decode(context, segment)
    inputs = torch.cat([context[:, None].expand(4, 6, 2), segment[..., :3]], -1)
    assert torch.allclose(decoded, decoder.net(inputs), atol=1e-6)
    # junk in the invalid steps changes neither the loss nor any gradient
    junk = torch.where(valid[..., None], segment, torch.full_like(segment, 1e3))
    grads = []
    for seg in (segment, junk):
        loss = decoder.loss(context[:, None], seg, valid, torch.zeros(4, 1, dtype=torch.long))[0]
        grads.append(torch.autograd.grad(loss, [context, *decoder.parameters()]))
    for a, b in zip(*grads, strict=True):
        assert torch.equal(a, b)
