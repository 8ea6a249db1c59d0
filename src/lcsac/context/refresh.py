"""The contexts stored in D_rl recomputed with the encoder as it now is, so that SAC learns from one
encoder's contexts at a time: the rule is that every burst of encoder updates is followed by a refresh
(with `refresh_contexts`; the paper keeps the contexts as stored at collection time).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from lcsac.context.encoder import ContextEncoder
from lcsac.replay_buffers import ContextBuffer, RLBuffer


@torch.no_grad()
def window_contexts(encoder: ContextEncoder, buffer: ContextBuffer, slots: np.ndarray, window: int,
                    device: torch.device) -> tuple[Tensor, Tensor]:
    """c and c' of the steps at `slots` from D_c's windows (D_c and D_rl share slots)."""
    seq = torch.as_tensor(buffer.windows(slots, window).seq, device=device)
    contexts = encoder(torch.cat([seq[:, :window], seq[:, 1:]]))[0].mu[:, -1]
    return contexts[: len(slots)], contexts[len(slots):]


@torch.no_grad()
def refresh_contexts(encoder: ContextEncoder, rl: RLBuffer, dc: ContextBuffer, window: int,
                     device: torch.device, chunk: int = 4096) -> None:
    """Recompute every c and c' stored in D_rl, one window per stored step: c'_t = q(e_{t-l+1..t}), and c_t
    is c'_{t-1} of the same episode (or the all-padding context at an episode start); only a step whose
    predecessor has left the FIFO has its c_t computed from its own window."""
    n = len(rl)
    if n == 0:
        return
    slots = np.arange(n)
    for start in range(0, n, chunk):
        part = slots[start : start + chunk]
        seq = torch.as_tensor(dc.windows(part, window).seq[:, 1:], device=device)
        rl.next_context[part] = encoder(seq)[0].mu[:, -1].cpu().numpy()
    step, offset = dc.global_step(slots), dc.offset[slots]
    has_prev = (offset > 0) & (step - 1 >= dc.total - n)
    rl.context[slots[has_prev]] = rl.next_context[(slots[has_prev] - 1) % dc.capacity]
    pad = encoder(torch.zeros(1, window, encoder.transition_dim, device=device))[0].mu[:, -1]
    rl.context[slots[offset == 0]] = pad.cpu().numpy()
    orphans = slots[(offset > 0) & ~has_prev]
    if len(orphans):
        rl.context[orphans] = window_contexts(encoder, dc, orphans, window, device)[0].cpu().numpy()
