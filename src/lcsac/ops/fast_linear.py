"""A linear layer on data, y = x Wᵀ + b, whose weight gradient is taken in the orientation CPU BLAS is fast in.

The encoder's first layer reads the transitions (|e| = |s| + |a| + 1 columns, 7 on PointDynamics) and the
reward decoder's first layer reads (s, a); neither input needs a gradient. For a weight of `out` rows and
such a narrow input, autograd's `linear` takes dJ/dW = gᵀ x, a product whose output has |e| columns, and
single-threaded MKL runs products with so few output columns several times slower than the same product
transposed: for x of [6400, 11] and g of [6400, 64], gᵀ x takes about 2.2 ms and (xᵀ g)ᵀ 0.4 ms (one core
of this machine). `data_linear` computes the same numbers the fast way.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


def weight_grad(x: Tensor, grad: Tensor) -> Tensor:
    """dJ/dW of y = x Wᵀ for a narrow input x [rows, in] and dJ/dy [rows, out], as (xᵀ g)ᵀ (contiguous, as W)."""
    return (x.t() @ grad).t().contiguous()


class _DataLinear(torch.autograd.Function):
    """y = x Wᵀ (+ b) for x [..., in] without a gradient; dJ/dW = (xᵀ g)ᵀ, dJ/db = Σ g."""

    @staticmethod
    def forward(ctx, x: Tensor, weight: Tensor, bias: Tensor | None) -> Tensor:
        rows = x.reshape(-1, x.shape[-1])
        ctx.save_for_backward(rows)
        ctx.has_bias = bias is not None
        y = rows @ weight.t() if bias is None else torch.addmm(bias, rows, weight.t())
        return y.view(*x.shape[:-1], weight.shape[0])

    @staticmethod
    def backward(ctx, grad: Tensor) -> tuple[None, Tensor, Tensor | None]:
        (rows,) = ctx.saved_tensors
        g = grad.reshape(-1, grad.shape[-1])
        return None, weight_grad(rows, g), g.sum(0) if ctx.has_bias else None


def _autocast_on(device_type: str) -> bool:
    """Whether autocast is on for this device type (`torch.is_autocast_enabled` takes the device from 2.4 on;
    pyproject allows PyTorch 2.2)."""
    try:
        return torch.is_autocast_enabled(device_type)
    except TypeError:
        return torch.is_autocast_cpu_enabled() if device_type == "cpu" else torch.is_autocast_enabled()


def data_linear(x: Tensor, weight: Tensor, bias: Tensor | None = None) -> Tensor:
    """`F.linear(x, weight, bias)` for an input that needs no gradient (data, not a network's output): the
    same values, and the weight's gradient by the fast product. Where x needs a gradient, nothing does
    (acting, `torch.no_grad`) or autocast is on, it is `F.linear` itself."""
    if (x.requires_grad or not (torch.is_grad_enabled() and weight.requires_grad)
            or _autocast_on(x.device.type)):
        return F.linear(x, weight, bias)
    return _DataLinear.apply(x, weight, bias)
