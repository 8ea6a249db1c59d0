"""Encoder objectives: what the context is trained to predict (L_CP in paper eq. 5), chosen by config.

An objective is an `nn.Module` (its parameters are trained with the encoder's) with

    columns    its statistics' names, the loss first (they become train.csv columns)
    ahead      how many transitions after each window it reads
    state_key  its name in checkpoints
    loss(context, segment, valid, position) -> (loss, {column: value})
        context  [N, J, d]    the contexts at the anchors (sampled when probabilistic)
        segment  [N, T, |e|]  each window of (s, a, r) and the `ahead` transitions after it (zeros where none)
        valid    [N, T]       False where the segment has no transition (padding, another episode)
        position [N, J]       each anchor's index in the segment

The candidates an objective scores (positives, negatives, rewards to decode) come from `segment`.
The optional critic and KL terms of eq. 5 are added by the agent, whatever the objective.

Adding one: a class with the four members above, an entry in `OBJECTIVES`, the same name among the
choices of `Config.encoder_objective`, and its test (`tests/test_objectives.py` checks the two lists).
LC-SAC anchors every window at its last step: `context` is [N, 1, d] and `position` each window's last index.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from torch import Tensor, nn

from lcsac.config import Config
from lcsac.context.infonce import InfoNCE
from lcsac.context.reward_decoder import RewardDecoder


class EncoderObjective(Protocol):
    columns: tuple[str, ...]
    ahead: int
    state_key: str

    def loss(self, context: Tensor, segment: Tensor, valid: Tensor, position: Tensor
             ) -> tuple[Tensor, dict[str, Tensor]]: ...


def _infonce(cfg: Config, obs_dim: int, act_dim: int) -> nn.Module:
    """The paper's: the last step of each window predicts the next (s, a, r)."""
    return InfoNCE(obs_dim + act_dim + 1, cfg.context_dim)


def _infonce_state(cfg: Config, obs_dim: int, act_dim: int) -> nn.Module:
    """The paper's Fig. 7 variant: the next s alone is the positive."""
    return InfoNCE(obs_dim, cfg.context_dim)


def _reward(cfg: Config, obs_dim: int, act_dim: int) -> nn.Module:
    """lcsac's: rewards over the window and 30 steps after it, and each step's change of state (standardised,
    each dimension's variance floored at 1 % of the mean): docs/decisions.md."""
    return RewardDecoder(cfg.context_dim, obs_dim, act_dim, decode_horizon=30, beta_state=1.0, state_var_floor=0.01,
                         standardize_states=True)


OBJECTIVES: dict[str, Callable[[Config, int, int], nn.Module]] = {"infonce": _infonce, "infonce-s": _infonce_state,
                                                                  "reward": _reward}


def build(cfg: Config, obs_dim: int, act_dim: int) -> nn.Module:
    """The objective `cfg.encoder_objective` for these observation and action sizes."""
    return OBJECTIVES[cfg.encoder_objective](cfg, obs_dim, act_dim)
