"""Encoder objectives plug in through one interface: the agent and the logs take what an objective declares."""

import csv
import dataclasses

import numpy as np
import pytest
import torch
from torch import nn

from lcsac import LCSAC, objectives
from lcsac.config import Config
from lcsac.contrastive import InfoNCE
from lcsac.decoder import RewardDecoder


def test_every_config_choice_has_an_objective_and_every_objective_a_choice():
    choices = {f.name: f for f in dataclasses.fields(Config)}["encoder_objective"].metadata["choices"]
    assert set(choices) == set(objectives.OBJECTIVES)


def test_infonce_takes_its_positives_from_the_segment_after_each_anchor():
    torch.manual_seed(0)
    loss_fn = InfoNCE(positive_dim=2, context_dim=3, horizon=2)
    segment = torch.randn(4, 6, 3)  # |e| = 3, of which the positive is the first 2 entries
    valid = torch.ones(4, 6, dtype=torch.bool)
    valid[1, 4] = False
    position = torch.tensor([[1], [2], [3], [0]])
    context = torch.randn(4, 1, 3)
    loss, stats = loss_fn.loss(context, segment, valid, position)
    rows = torch.arange(4)
    positives = torch.stack([segment[rows, position[:, 0] + k, :2] for k in (1, 2)], dim=1)[:, None]
    mask = torch.stack([valid[rows, position[:, 0] + k] for k in (1, 2)], dim=1)[:, None]
    expected, accuracy = loss_fn(context, positives, mask)
    assert loss.item() == pytest.approx(expected.item())
    assert set(stats) == set(loss_fn.columns) and stats["infonce_acc"] == accuracy


def test_the_reward_decoder_decodes_the_whole_segment_from_the_last_context():
    torch.manual_seed(0)
    decoder = RewardDecoder(context_dim=2, obs_dim=1, act_dim=1, hidden=4, decode_horizon=3)
    assert decoder.ahead == 3
    segment, valid = torch.randn(3, 5, 3), torch.rand(3, 5) > 0.3
    context = torch.randn(3, 1, 2)
    loss, stats = decoder.loss(context, segment, valid, torch.full((3, 1), 1))
    assert loss.item() == pytest.approx(decoder(context[:, 0], segment, valid)[0].item())
    assert list(stats) == list(decoder.columns)


class MeanReward(nn.Module):
    """A toy objective: the context must give the mean reward of its window (first entry of c)."""

    state_key, columns, ahead = "mean_reward", ("loss_mean_reward",), 1

    def __init__(self) -> None:
        super().__init__()
        self.scale = nn.Parameter(torch.ones(()))

    def loss(self, context, segment, valid, position):
        target = (segment[..., -1] * valid).sum(1) / valid.sum(1).clamp(min=1)
        loss = (self.scale * context[:, -1, 0] - target).square().mean()
        return loss, {"loss_mean_reward": loss.detach()}


@pytest.mark.parametrize("fields", [{}, {"context_type": "probabilistic", "beta_kl": 0.1, "beta_critic": 0.5}])
def test_a_new_objective_trains_and_reaches_train_csv_without_touching_the_trainer(tiny, tmp_path, monkeypatch,
                                                                                   fields):
    monkeypatch.setitem(objectives.OBJECTIVES, "reward", lambda cfg, obs_dim, act_dim: MeanReward())
    model = LCSAC(tiny(steps=600, **fields))
    assert isinstance(model.agent.objective, MeanReward)
    scale = model.agent.objective.scale.item()
    model.learn(out=tmp_path / "run", progress=False)
    assert model.agent.objective.scale.item() != scale  # trained with the encoder
    with (tmp_path / "run" / "train.csv").open() as f:
        rows = list(csv.DictReader(f))
    expected = ["loss_mean_reward", *(["loss_kl", "loss_critic_encoder"] if fields else []),
                "context_std", "saturated"]
    assert list(rows[0])[6 : 6 + len(expected)] == expected
    assert np.isfinite(float(rows[-1]["loss_mean_reward"]))
    assert "mean_reward" in model.agent.state_dict()
