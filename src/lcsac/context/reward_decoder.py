"""A task-discriminative encoder objective: decode rewards across the episode from the context.

`encoder_objective=reward` (an lcsac addition, in the spirit of VariBAD's reward decoder): the context
c_t of a window must predict the reward r_p = R(s_p, a_p) at every step p of a segment around it, the
window's own l steps and `decode_horizon` steps after it, given only (s_p, a_p):

    L_R = mean over valid p of (D(c_t, s_p, a_p) − r_p)²

On a hidden-goal task the reward at a state the window never visited is known only to an agent that
knows the goal, so this loss cannot be won by encoding the position, unlike in-batch InfoNCE, whose
negatives differ mostly in state and whose positive is predictable from the window's last step.

With `beta_state` > 0 (VariBAD's state decoder) the same network also predicts each step's change of
state, Δs_p = s_{p+1} − s_p, wherever both steps are in the segment; each state dimension's error is
divided by that dimension's variance in the batch (dimensions that do not change are left out), so the term
reads the same on any scale:

    L = L_R + beta_state · mean over valid p and changing dims j of (D_s(c_t, s_p, a_p)_j − Δs_pj)² / V_j,
    V_j = max(Var(Δs_j), state_var_floor · mean over changing dims k of Var(Δs_k))

With `standardize_states` the decoder outputs z-scores of Δs in the batch, ẑ_pj against
z_pj = (Δs_pj − mean_j) / √V_j, and the term is mean (ẑ_pj − z_pj)²: the same loss for Δŝ = mean + √V·ẑ, but
a gradient that stays O(1) per dimension where the raw form's grows as 1/V_j. The floor keeps a dimension
that hardly ever changes (an untouched object's position on Meta-World) from swamping the term. Where the
dynamics are hidden, a step's reward hardly depends on them, but its change of state is all dynamics.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from lcsac.ops.fast_linear import data_linear


class RewardDecoder(nn.Module):
    """D(c, s, a) -> r̂, an MLP with ReLU hidden layers; an encoder objective (`lcsac.objectives`):
    `encoder_objective=reward`."""

    state_key = "decoder"  # its name in checkpoints

    def __init__(self, context_dim: int, obs_dim: int, act_dim: int, hidden: int = 64,
                 decode_horizon: int = 1, beta_state: float = 0.0, state_var_floor: float = 0.0,
                 standardize_states: bool = False) -> None:
        super().__init__()
        self.obs_dim, self.act_dim, self.beta_state = obs_dim, act_dim, beta_state
        self.state_var_floor, self.standardize_states = state_var_floor, standardize_states
        self.ahead = max(decode_horizon, 1)  # steps after each window it reads
        self.columns = ("loss_reward", "reward_mae") + (("loss_state",) if beta_state > 0 else ())
        outputs = 1 + (obs_dim if beta_state > 0 else 0)  # r̂, then Δŝ
        self.net = nn.Sequential(nn.Linear(context_dim + obs_dim + act_dim, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(), nn.Linear(hidden, outputs))

    def loss(self, context: Tensor, segment: Tensor, valid: Tensor, position: Tensor
             ) -> tuple[Tensor, dict[str, Tensor]]:
        """The objective interface: every reward (and change of state) of the segment from the window's
        (last) context, decoded in one pass."""
        decoded = self._decode(context[:, -1], segment)
        loss, error = self._reward_loss(decoded, segment, valid)
        stats = {"loss_reward": loss.detach(), "reward_mae": error.detach()}
        if self.beta_state > 0:
            state_loss = self._state_loss(decoded, segment, valid)
            loss = loss + self.beta_state * state_loss
            stats["loss_state"] = state_loss.detach()
        return loss, stats

    def forward(self, context: Tensor, transitions: Tensor, valid: Tensor) -> tuple[Tensor, Tensor]:
        """Loss and the mean absolute error of the decoded rewards.

        context     [N, d]         one context per segment
        transitions [N, P, |e|]    the segment's (s, a, r), zeros where invalid
        valid       [N, P]         False where there is no transition (padding, another episode)
        """
        return self._reward_loss(self._decode(context, transitions), transitions, valid)

    def state_loss(self, context: Tensor, transitions: Tensor, valid: Tensor) -> Tensor:
        """Mean over the steps p with a successor in the segment and over the changing dimensions j of
        (Δŝ_pj − Δs_pj)² / V_j, V_j the variance over those steps of the batch (a constant, no gradient),
        floored at `state_var_floor` times its mean over the changing dims."""
        return self._state_loss(self._decode(context, transitions), transitions, valid)

    def _decode(self, context: Tensor, transitions: Tensor) -> Tensor:
        """D(c, s_p, a_p) at every step p of the segments: [N, P, outputs] (r̂, then Δŝ).

        The first layer, W [c; s_p; a_p] + b, is taken in its two parts, W_c c + b once per segment and
        W_sa [s_p; a_p] per step, added by broadcasting, so the context's P copies are never formed (nor the
        gradient of each copy, which was most of this layer's backward). Decoding only the valid steps was
        tried: an integer index made two runs of one seed differ in the last bits (its backward accumulates),
        and with boolean masks it was no faster than this."""
        first, d = self.net[0], context.shape[-1]
        per_segment = F.linear(context, first.weight[:, :d], first.bias)  # [N, hidden]
        per_step = data_linear(transitions[..., : self.obs_dim + self.act_dim], first.weight[:, d:])
        return self.net[1:](per_step + per_segment[:, None])

    @staticmethod
    def _reward_loss(decoded: Tensor, transitions: Tensor, valid: Tensor) -> tuple[Tensor, Tensor]:
        error = decoded[..., 0] - transitions[..., -1]
        weight = valid.float() / valid.sum().clamp(min=1)
        return (error.square() * weight).sum(), (error.abs() * weight).sum()

    def _state_loss(self, decoded: Tensor, transitions: Tensor, valid: Tensor) -> Tensor:
        states = transitions[..., : self.obs_dim]
        delta = states[:, 1:] - states[:, :-1]  # [N, P-1, obs]
        both = (valid[:, 1:] & valid[:, :-1]).float()[..., None]
        count = both.sum().clamp(min=1)
        mean = (delta * both).sum((0, 1)) / count
        var = (((delta - mean) * both).square().sum((0, 1)) / count).detach()
        changing = (var > 1e-12).float()
        floor = self.state_var_floor * (var * changing).sum() / changing.sum().clamp(min=1)
        scale = torch.maximum(var, floor).clamp(min=1e-12)  # V_j
        if self.standardize_states:  # ẑ against (Δs − mean) / √V: the same loss, O(1) gradients
            target, divisor = (delta - mean) / scale.sqrt(), 1.0
        else:
            target, divisor = delta, scale
        per_dim = ((decoded[:, :-1, 1:] - target).square() * both).sum((0, 1)) / count / divisor
        return (per_dim * changing).sum() / changing.sum().clamp(min=1)
