import math

import torch

from lcsac.context.encoder import ContextEncoder
from lcsac.context.infonce import InfoNCE


def test_infonce_matches_hand_computed_value():
    loss_fn = InfoNCE(positive_dim=2, context_dim=1)
    with torch.no_grad():
        loss_fn.W.copy_(torch.tensor([[[1.0], [2.0]]]))  # W = [1, 2]ᵀ
    context = torch.tensor([[[1.0]], [[-1.0]]])  # two anchors, d = 1
    positives = torch.tensor([[[[1.0, 0.0]]], [[[0.0, 1.0]]]])  # e W = 1 and 2
    # scores s[n, m] = e_m W c_n: row 0 = [1, 2], row 1 = [-1, -2]
    row0 = 1 - math.log(math.exp(1) + math.exp(2))  # log-softmax of the diagonal entries
    row1 = -2 - math.log(math.exp(-1) + math.exp(-2))
    expected = -0.5 * (row0 + row1)
    loss, accuracy = loss_fn(context, positives)
    assert math.isclose(loss.item(), expected, rel_tol=1e-6)
    assert accuracy.item() == 0.0  # both rows put the other window's positive first


def test_infonce_masks_missing_positives():
    loss_fn = InfoNCE(positive_dim=2, context_dim=1)
    with torch.no_grad():
        loss_fn.W.copy_(torch.tensor([[[1.0], [2.0]]]))
    context = torch.tensor([[[1.0]], [[-1.0]], [[5.0]]])
    positives = torch.tensor([[[[1.0, 0.0]]], [[[0.0, 1.0]]], [[[9.0, 9.0]]]])
    valid = torch.tensor([[[True]], [[True]], [[False]]])
    context.requires_grad_()
    masked, _ = loss_fn(context, positives, valid)
    unmasked, _ = loss_fn(context[:2], positives[:2])
    assert math.isclose(masked.item(), unmasked.item(), rel_tol=1e-6)
    # and the same gradients: none for the anchor without a positive, nothing non-finite from the masks
    grad_masked = torch.autograd.grad(masked, [context, loss_fn.W])
    grad_unmasked = torch.autograd.grad(unmasked, [context, loss_fn.W])
    assert torch.equal(grad_masked[0][2], torch.zeros(1, 1))
    torch.testing.assert_close(grad_masked[0][:2], grad_unmasked[0][:2])
    torch.testing.assert_close(grad_masked[1], grad_unmasked[1])


def test_infonce_gradient_reaches_encoder_and_W():
    torch.manual_seed(0)
    encoder = ContextEncoder(transition_dim=4, context_dim=3, hidden=8)
    loss_fn = InfoNCE(positive_dim=4, context_dim=3)
    seq = torch.randn(6, 5, 4)
    dist, _ = encoder(seq[:, :4])
    loss, _ = loss_fn(dist.mu[:, -1:], seq[:, 4:5, None])
    loss.backward()
    assert loss_fn.W.grad is not None and loss_fn.W.grad.abs().sum() > 0
    for name, p in encoder.named_parameters():
        assert p.grad is not None and p.grad.abs().sum() > 0, name


def test_W_is_a_registered_parameter():
    loss_fn = InfoNCE(positive_dim=3, context_dim=2, horizon=2)
    assert any(p is loss_fn.W for p in loss_fn.parameters())
    assert loss_fn.W.shape == (2, 3, 2)
    moved = loss_fn.to(torch.float64)
    assert isinstance(moved.W, torch.nn.Parameter) and moved.W.dtype == torch.float64
