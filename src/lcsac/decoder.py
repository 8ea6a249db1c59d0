"""A task-discriminative encoder objective: decode rewards across the episode from the context.

`encoder_objective=reward` (an lcsac addition, in the spirit of VariBAD's reward decoder): the context
c_t of a window must predict the reward r_p = R(s_p, a_p) at every step p of a segment around it, the
window's own l steps and `decode_horizon` steps after it, given only (s_p, a_p):

    L_R = mean over valid p of (D(c_t, s_p, a_p) − r_p)²

On a hidden-goal task the reward at a state the window never visited is known only to an agent that
knows the goal, so this loss cannot be won by encoding the position, unlike in-batch InfoNCE, whose
negatives differ mostly in state and whose positive is predictable from the window's last step.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class RewardDecoder(nn.Module):
    """D(c, s, a) -> r̂, an MLP with ReLU hidden layers; an encoder objective (`lcsac.objectives`):
    `encoder_objective=reward`."""

    state_key = "decoder"  # its name in checkpoints
    columns = ("loss_reward", "reward_mae")

    def __init__(self, context_dim: int, obs_dim: int, act_dim: int, hidden: int = 64,
                 decode_horizon: int = 1) -> None:
        super().__init__()
        self.obs_dim, self.act_dim = obs_dim, act_dim
        self.ahead = max(decode_horizon, 1)  # steps after each window it reads
        self.net = nn.Sequential(nn.Linear(context_dim + obs_dim + act_dim, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, 1))

    def loss(self, context: Tensor, segment: Tensor, valid: Tensor, position: Tensor
             ) -> tuple[Tensor, dict[str, Tensor]]:
        """The objective interface: every reward of the segment from the window's (last) context."""
        loss, error = self(context[:, -1], segment, valid)
        return loss, {"loss_reward": loss.detach(), "reward_mae": error.detach()}

    def forward(self, context: Tensor, transitions: Tensor, valid: Tensor) -> tuple[Tensor, Tensor]:
        """Loss and the mean absolute error of the decoded rewards.

        context     [N, d]         one context per segment
        transitions [N, P, |e|]    the segment's (s, a, r), zeros where invalid
        valid       [N, P]         False where there is no transition (padding, another episode)
        """
        n, p, _ = transitions.shape
        obs_act = transitions[..., : self.obs_dim + self.act_dim]
        inputs = torch.cat([context[:, None].expand(n, p, -1), obs_act], dim=-1)
        error = self.net(inputs)[..., 0] - transitions[..., -1]
        weight = valid.float() / valid.sum().clamp(min=1)
        return (error.square() * weight).sum(), (error.abs() * weight).sum()
