"""The contrastive prediction loss L_CP (InfoNCE, paper eq. 4) with a log-bilinear score.

f_k(e, c) = exp(e W_k cᵀ). For every anchor context c_n (row) the candidates are the positives of all
N windows in the batch (columns); the diagonal is the true next transition. The loss is the
cross-entropy of the N×N score matrix against its diagonal (computed with a max-subtracted logsumexp),
and `accuracy` is how often the positive gets the highest score (chance is 1/N).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class InfoNCE(nn.Module):
    """Holds W_k ∈ R^{|e|×d} for k = 1..horizon as a registered parameter (it moves with `.to`).

    An encoder objective (`lcsac.objectives`): `encoder_objective=infonce`.
    """

    state_key = "infonce"  # its name in checkpoints
    columns = ("loss_infonce", "infonce_acc")

    def __init__(self, positive_dim: int, context_dim: int, horizon: int = 1) -> None:
        super().__init__()
        self.W = nn.Parameter(torch.empty(horizon, positive_dim, context_dim))
        nn.init.normal_(self.W, std=(positive_dim * context_dim) ** -0.5)
        self.ahead = horizon  # steps after each anchor it reads

    def loss(self, context: Tensor, segment: Tensor, valid: Tensor, position: Tensor
             ) -> tuple[Tensor, dict[str, Tensor]]:
        """The objective interface: the positives are the `horizon` transitions after each anchor of the
        segment (their first `positive_dim` entries: (s, a, r) or s), the negatives the other windows'."""
        rows = torch.arange(segment.shape[0], device=segment.device)[:, None, None]
        ahead = position[:, :, None] + torch.arange(1, self.ahead + 1, device=segment.device)
        positives = segment[rows, ahead][..., : self.W.shape[1]]  # [N, J, K, |e|]
        loss, accuracy = self(context, positives, valid[rows, ahead])
        return loss, {"loss_infonce": loss.detach(), "infonce_acc": accuracy.detach()}

    def forward(self, context: Tensor, positives: Tensor, valid: Tensor | None = None
                ) -> tuple[Tensor, Tensor]:
        """Loss and top-1 accuracy.

        context   [N, J, d]      J anchors per window (LC-SAC anchors each at its last step: J = 1)
        positives [N, J, K, |e|] the transition k steps after each anchor
        valid     [N, J, K]      False where that transition does not exist (episode ended, padding):
                                 such pairs are neither scored as anchors nor offered as negatives.
        """
        n, j, k, _ = positives.shape
        projected = torch.einsum("njke,ked->njkd", positives, self.W)  # e W_k
        logits = torch.einsum("njd,mjkd->jknm", context, projected)  # [J, K, anchor n, candidate m]
        if valid is not None:  # by masks and weights, not by selecting rows: no host sync on a GPU
            valid = valid.permute(1, 2, 0)  # [J, K, N]
            logits = logits.masked_fill(~valid[:, :, None, :], float("-inf"))  # not offered as negatives
            logits = logits.masked_fill(~valid[:, :, :, None], 0.0)  # not scored (weight 0), kept finite
        logits = logits - logits.max(dim=-1, keepdim=True).values.detach()
        # cross-entropy against the diagonal: -log softmax(logits)[n, n]
        nll = torch.logsumexp(logits, dim=-1) - logits.diagonal(dim1=-2, dim2=-1)  # [J, K, N]
        hit = (logits.argmax(dim=-1) == torch.arange(n, device=context.device)).float()
        if valid is None:
            return nll.mean(), hit.mean()
        weight = valid.float() / valid.sum()
        return (nll * weight).sum(), (hit * weight).sum()
