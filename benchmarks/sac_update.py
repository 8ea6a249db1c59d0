"""Milliseconds per SAC update: the fused path with PyTorch's private kernels, the same with the public
fallbacks (`lcsac.kernels.use_public`), and the readable autograd `SAC.update`, side by side.

    python benchmarks/sac_update.py [--threads T] [--batch B] [--rounds R] [--critic-layer-norm all|first|last]
    python benchmarks/sac_update.py --compare-norms

HalfCheetah sizes (|s| = 17, |a| = 6, no context), MLPs 2x256, one fixed batch; the three alternate within
each round and the best round of each is reported, with its ratio to the fused path. `--critic-layer-norm`
times all three with LayerNorm in those critic layers (LC-SAC's default: `first`). `--compare-norms` times
the fused path alone with the critics' LayerNorm off, after the first hidden layer and after every one,
alternating in each round: what each placement adds to SAC's update.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from lcsac.algorithms import losses
from lcsac.algorithms.fused import FusedUpdate
from lcsac.algorithms.losses import Batch, Optimizers
from lcsac.algorithms.networks import LAYER_NORM_CHOICES, SACNetworks
from lcsac.ops import kernels


def make_sac(layer_norm: str = "none") -> tuple[SACNetworks, Optimizers]:
    torch.manual_seed(0)
    nets = SACNetworks(17, 6, 0, -np.ones(6), np.ones(6), hidden_sizes=[256, 256], gamma=0.99, tau=0.005,
                       alpha=0.2, autotune_alpha=False, critic_layer_norm=layer_norm)
    return nets, Optimizers.adam(nets, 3e-4)


def readable(nets: SACNetworks, optimizers: Optimizers):
    """`losses.update` on stored (here empty) contexts: the reference the fused step must equal."""
    return lambda b: losses.update(nets, optimizers, b, losses.StoredContexts(b), list(nets.actor.parameters()))


def time_updates(update, batch: Batch, steps: int, public: bool = False) -> float:
    with kernels.use_public(public):
        for _ in range(10):
            update(batch)
        began = time.perf_counter()
        for _ in range(steps):
            update(batch)
        return (time.perf_counter() - began) / steps * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=200, help="updates per timing")
    parser.add_argument("--critic-layer-norm", nargs="?", const="all", default="none", choices=LAYER_NORM_CHOICES,
                        help="which critic layers have LayerNorm (alone: all)")
    parser.add_argument("--compare-norms", action="store_true", help="the fused path with none, first, all")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    g = torch.Generator().manual_seed(0)
    n = args.batch
    batch = Batch(torch.zeros(n, 0), torch.randn(n, 17, generator=g), torch.rand(n, 6, generator=g) * 2 - 1,
                  torch.randn(n, generator=g), torch.zeros(n, 0), torch.randn(n, 17, generator=g), torch.zeros(n))
    if args.compare_norms:
        runs = {f"fused, LayerNorm {norm}": (FusedUpdate(*make_sac(norm)), False) for norm in ("none", "first", "all")}
    else:
        fused_sac, public_sac, autograd_sac = (make_sac(args.critic_layer_norm) for _ in range(3))
        runs = {"fused (private kernels)": (FusedUpdate(*fused_sac), False),
                "fused (public fallbacks)": (FusedUpdate(*public_sac), True),
                "autograd losses.update": (readable(*autograd_sac), False)}
    best = {name: float("inf") for name in runs}
    for _ in range(args.rounds):
        for name, (update, public) in runs.items():
            best[name] = min(best[name], time_updates(update, batch, args.steps, public))
    norm = "" if args.compare_norms or args.critic_layer_norm == "none" else f" LayerNorm {args.critic_layer_norm}"
    print(f"SAC update, batch {n}, 2x256{norm}, "
          f"{args.threads} threads, best of {args.rounds} x {args.steps}; "
          f"kernels found: {kernels.available()}")
    base = next(iter(best.values()))
    for name, ms in best.items():
        print(f"  {name:26} {ms:7.3f} ms   {ms / base:5.2f}x")


if __name__ == "__main__":
    main()
