"""The private PyTorch kernels of the fast paths, detected once, each with a public fallback.

`fused.py` and the encoder update use three things PyTorch does not promise to keep: the fused Adam
kernel (`torch._fused_adam_`), the foreach ops (`torch._foreach_add_`, `torch._foreach_lerp_`), the
ReLU backward op (`aten.threshold_backward`) and LayerNorm's own forward and backward ops
(`native_layer_norm`, `aten.native_layer_norm_backward`). Everything else calls the functions below, which
use the kernel when this PyTorch has it and otherwise public API with the same numbers
(`torch.optim.Adam.step`, `Tensor.lerp_`, a mask product, LayerNorm's formulas). `use_public()` forces the
fallbacks (tests, or to rule the kernels out).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import torch
from torch import Tensor


def _fused_adam_on_cpu() -> bool:
    """Whether `torch.optim.Adam(fused=True)` works on CPU tensors here (PyTorch >= 2.4)."""
    try:
        torch.optim.Adam([torch.zeros(1, requires_grad=True)], fused=True)
    except (RuntimeError, TypeError, ValueError):
        return False
    return True


FUSED_ADAM = hasattr(torch, "_fused_adam_") and hasattr(torch, "_foreach_add_")
FOREACH_LERP = hasattr(torch, "_foreach_lerp_")
RELU_BACKWARD = hasattr(torch.ops.aten, "threshold_backward")
LAYER_NORM = hasattr(torch, "native_layer_norm") and hasattr(torch.ops.aten, "native_layer_norm_backward")
FUSED_ADAM_CPU = _fused_adam_on_cpu()

_force_public = False


@contextlib.contextmanager
def use_public(enabled: bool = True) -> Iterator[None]:
    """Within the block, every function here takes its public-API fallback."""
    global _force_public
    previous, _force_public = _force_public, enabled
    try:
        yield
    finally:
        _force_public = previous


def available() -> dict[str, bool]:
    """Which private kernels are in use (False: detected missing, or forced off by `use_public`)."""
    on = not _force_public
    return {"fused_adam": on and FUSED_ADAM, "foreach_lerp": on and FOREACH_LERP,
            "relu_backward": on and RELU_BACKWARD, "layer_norm": on and LAYER_NORM}


def is_plain_adam(optimizer: torch.optim.Optimizer) -> bool:
    """One-group Adam without amsgrad, weight decay or maximize: what `adam_step` can run."""
    return (type(optimizer) is torch.optim.Adam and len(optimizer.param_groups) == 1
            and not any(optimizer.param_groups[0][k] for k in ("amsgrad", "weight_decay", "maximize")))


def adam(params, lr: float) -> torch.optim.Adam:
    """Adam as every lcsac optimiser is built: fused where this PyTorch supports it on CPU."""
    return torch.optim.Adam(params, lr=lr, fused=FUSED_ADAM_CPU)


def relu_backward(grad: Tensor, out: Tensor) -> Tensor:
    """grad · (out > 0): the gradient through a ReLU, from its output."""
    if RELU_BACKWARD and not _force_public:
        return torch.ops.aten.threshold_backward(grad, out, 0.0)
    return grad * (out > 0)


def layer_norm(z: Tensor, eps: float) -> tuple[Tensor, Tensor, Tensor]:
    """x̂ = (z − mean z)/σ over the last dimension (σ² the biased variance + eps), with mean z and 1/σ."""
    if LAYER_NORM and not _force_public:
        return torch.native_layer_norm(z, z.shape[-1:], None, None, eps)
    var, mean = torch.var_mean(z, -1, correction=0, keepdim=True)
    inv_std = (var + eps).rsqrt()
    return (z - mean) * inv_std, mean, inv_std


def layer_norm_backward(grad: Tensor, z: Tensor, x_hat: Tensor, mean: Tensor, inv_std: Tensor) -> Tensor:
    """dJ/dz from dJ/dx̂ through `layer_norm`: (1/σ)(g − mean g − x̂ · mean(g x̂))."""
    if LAYER_NORM and not _force_public:
        return torch.ops.aten.native_layer_norm_backward(grad, z, z.shape[-1:], mean, inv_std, None, None,
                                                         [True, False, False])[0]
    return inv_std * (grad - grad.mean(-1, keepdim=True) - x_hat * (grad * x_hat).mean(-1, keepdim=True))


def lerp_(targets: list[Tensor], sources: list[Tensor], weight: float) -> None:
    """targets ← targets + weight · (sources − targets), in place (Polyak averaging)."""
    if FOREACH_LERP and not _force_public:
        torch._foreach_lerp_(targets, sources, weight)
        return
    for target, source in zip(targets, sources, strict=True):
        target.lerp_(source, weight)


def adam_step(optimizer: torch.optim.Adam, grads: list[Tensor]) -> None:
    """`optimizer.step()` with `grads` (in parameter order, one plain Adam group).

    With the fused kernel the Python wrapping around it (hooks, regrouping by device) is skipped: it costs
    as much as the kernel itself here. Otherwise, and for the first step (which creates the state), the
    gradients are handed to the public `step()`; `.grad` is left as it was found (None).
    """
    if not is_plain_adam(optimizer):
        raise ValueError("adam_step runs plain one-group Adam (no amsgrad, weight decay or maximize)")
    (group,) = optimizer.param_groups
    params = group["params"]
    states = [optimizer.state[p] for p in params]
    if not group["fused"] or not FUSED_ADAM or _force_public or not states[0]:
        for p, g in zip(params, grads, strict=True):
            p.grad = g
        optimizer.step()
        for p in params:
            p.grad = None
        return
    steps = [s["step"] for s in states]
    torch._foreach_add_(steps, 1)
    beta1, beta2 = group["betas"]
    torch._fused_adam_(params, grads, [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states], [],
                       steps, amsgrad=False, lr=group["lr"], beta1=beta1, beta2=beta2, weight_decay=0.0,
                       eps=group["eps"], maximize=False, grad_scale=None, found_inf=None)
