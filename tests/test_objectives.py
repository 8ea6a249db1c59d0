"""Encoder objectives plug in through one interface: the agent and the logs take what an objective declares."""

import csv
import dataclasses

import numpy as np
import pytest
import torch
from torch import nn

from lcsac import Trainer, envs
from lcsac.config import Config
from lcsac.context import objectives
from lcsac.context.infonce import InfoNCE
from lcsac.context.reward_decoder import RewardDecoder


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


def test_the_state_term_by_hand_left_out_padding_and_constant_dims():
    decoder = RewardDecoder(context_dim=1, obs_dim=2, act_dim=1, hidden=2, decode_horizon=1, beta_state=0.5)
    assert decoder.columns == ("loss_reward", "reward_mae", "loss_state")
    with torch.no_grad():  # outputs = the last layer's bias: r̂ = 0, Δŝ = (1, 7)
        decoder.net[4].weight.zero_()
        decoder.net[4].bias.copy_(torch.tensor([0.0, 1.0, 7.0]))
    # (s0, s1, a, r) per step; segment B's last step is padding with junk in it
    a = [[0, 5, 0, -1], [1, 5, 0, -1], [3, 5, 0, -1]]
    b = [[0, 5, 0, -2], [2, 5, 0, -2], [100, -100, 9, 9]]
    segment, valid = torch.tensor([a, b], dtype=torch.float32), torch.tensor([[True] * 3, [True, True, False]])
    # changes of s0 with a successor: 1, 2 (A) and 2 (B): mean 5/3, variance 2/9; errors 0, 1, 1 -> mean 2/3;
    # s1 never changes, so its error (7 everywhere) is left out
    context = torch.zeros(2, 1, 1)
    assert decoder.state_loss(context[:, 0], segment, valid).item() == pytest.approx((2 / 3) / (2 / 9))
    loss, stats = decoder.loss(context, segment, valid, torch.zeros(2, 1, dtype=torch.long))
    reward_loss = (3 * 1 + 2 * 4) / 5  # r̂ = 0 against -1 (3 steps) and -2 (2 valid steps)
    assert stats["loss_reward"].item() == pytest.approx(reward_loss)
    assert stats["loss_state"].item() == pytest.approx(3.0) and loss.item() == pytest.approx(reward_loss + 1.5)


def test_the_variance_floor_by_hand_keeps_a_dim_that_hardly_moves_from_swamping_the_term():
    # one segment of 3 steps; changes of s0: 1, 3 (variance 1), of s1: 0, 0.002 (variance 1e-6)
    segment = torch.tensor([[[0, 0, 0, 0], [1, 0, 0, 0], [4, 0.002, 0, 0]]], dtype=torch.float32)
    valid, context = torch.ones(1, 3, dtype=torch.bool), torch.zeros(1, 1)
    losses = {}
    for floor in (0.0, 0.01):
        decoder = RewardDecoder(context_dim=1, obs_dim=2, act_dim=1, hidden=2, beta_state=1.0, state_var_floor=floor)
        with torch.no_grad():  # Δŝ = (2, 0) everywhere: errors (-1, 1) on s0, (0, -0.002) on s1
            decoder.net[4].weight.zero_()
            decoder.net[4].bias.copy_(torch.tensor([0.0, 2.0, 0.0]))
        losses[floor] = decoder.state_loss(context, segment, valid).item()
    assert losses[0.0] == pytest.approx((1 + 2e-6 / 1e-6) / 2, rel=1e-3)  # s1's tiny error counts double s0's
    v1 = 0.01 * (1 + 1e-6) / 2  # floored at 1 % of the mean variance
    assert losses[0.01] == pytest.approx((1 + 2e-6 / v1) / 2, rel=1e-3)
    lcsac_decoder = objectives.build(Config(), 2, 1)
    assert lcsac_decoder.state_var_floor == 0.01 and lcsac_decoder.ahead == 30


def test_standardized_state_targets_give_the_raw_loss_with_gradients_that_do_not_grow_as_variance_shrinks():
    segment = torch.tensor([[[0, 0, 0, 0], [1, 0, 0, 0], [4, 0.002, 0, 0]]], dtype=torch.float32)
    valid, context = torch.ones(1, 3, dtype=torch.bool), torch.zeros(1, 1)
    out = {}
    for standardize, bias in ((False, [0.0, 2.0, 0.001]), (True, [0.0, 0.0, 0.0])):  # both predict the mean
        decoder = RewardDecoder(context_dim=1, obs_dim=2, act_dim=1, hidden=2, beta_state=1.0, state_var_floor=0.01,
                                standardize_states=standardize)
        with torch.no_grad():
            decoder.net[4].weight.zero_()
            decoder.net[4].bias.copy_(torch.tensor(bias))
        out[standardize] = decoder.state_loss(context, segment, valid).item()
    v1 = 0.01 * (1 + 1e-6) / 2
    assert out[False] == pytest.approx((1 + 1e-6 / v1) / 2, rel=1e-3)  # errors 1 on s0, 0.001 on s1
    assert out[True] == pytest.approx(out[False], rel=1e-4)
    # raw: the curvature of (Δŝ_1 - Δs_1)^2 / V_1 is 1/V_1 = 200 against 1 for s0; standardized: every z-score's
    # is 1, so the same error in z moves both outputs alike
    shifted = RewardDecoder(1, 2, 1, hidden=2, beta_state=1.0, state_var_floor=0.01, standardize_states=True)
    with torch.no_grad():
        shifted.net[4].weight.zero_()
        shifted.net[4].bias.copy_(torch.tensor([0.0, 0.1, 0.1]))
    shifted.state_loss(context, segment, valid).backward()
    assert shifted.net[4].bias.grad[1].item() == pytest.approx(shifted.net[4].bias.grad[2].item())
    assert objectives.build(Config(), 2, 1).standardize_states


def test_the_variance_floor_does_not_bind_on_the_point_tasks():
    """Where every changing dim moves alike (the point's x and y), the floor leaves the term as it was."""
    env, rng = envs.make("lcsac/PointDynamics-v0"), np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    steps = []
    for _ in range(40):
        act = rng.uniform(-1, 1, 2).astype(np.float32)
        steps.append(np.concatenate([obs, act, [0.0]]))
        obs = env.step(act)[0]
    segment = torch.tensor(np.array(steps), dtype=torch.float32).reshape(4, 10, -1)
    valid, context = torch.ones(4, 10, dtype=torch.bool), torch.randn(4, 5)
    torch.manual_seed(0)
    plain = RewardDecoder(5, 4, 2, beta_state=1.0)
    floored = RewardDecoder(5, 4, 2, beta_state=1.0, state_var_floor=0.01)
    floored.load_state_dict(plain.state_dict())
    assert floored.state_loss(context, segment, valid).item() == plain.state_loss(context, segment, valid).item()


def test_the_state_term_trains_the_context_and_is_on_by_default_off_in_the_paper():
    torch.manual_seed(0)
    decoder = RewardDecoder(context_dim=2, obs_dim=3, act_dim=1, hidden=8, beta_state=1.0)
    context = torch.randn(4, 2, requires_grad=True)
    decoder.state_loss(context, torch.randn(4, 6, 5), torch.ones(4, 6, dtype=torch.bool)).backward()
    assert context.grad.abs().sum() > 0
    assert "loss_state" in objectives.build(Config(), 3, 1).columns  # lcsac's objective decodes states
    assert "loss_state" not in objectives.build(Config.from_dict({"preset": "paper"}), 3, 1).columns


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
    model = Trainer(tiny(steps=600, **fields))
    assert isinstance(model.algorithm.objective, MeanReward)
    scale = model.algorithm.objective.scale.item()
    model.learn(out=tmp_path / "run", progress=False)
    assert model.algorithm.objective.scale.item() != scale  # trained with the encoder
    with (tmp_path / "run" / "train.csv").open() as f:
        rows = list(csv.DictReader(f))
    expected = ["loss_mean_reward", *(["loss_kl"] if fields else []), "loss_presquash",  # the hinge: a default
                *(["loss_critic_encoder"] if fields else []), "context_std", "saturated"]
    assert list(rows[0])[6 : 6 + len(expected)] == expected
    assert np.isfinite(float(rows[-1]["loss_mean_reward"]))
    assert "mean_reward" in model.algorithm.state_dict()


def test_the_state_term_trains_in_the_loop_and_reaches_train_csv(tiny, tmp_path):
    model = Trainer(tiny(steps=600, env="lcsac/PointDynamics-v0"))
    model.learn(out=tmp_path / "run", progress=False)
    with (tmp_path / "run" / "train.csv").open() as f:
        states = [row["loss_state"] for row in csv.DictReader(f) if row.get("loss_state")]
    assert states and all(np.isfinite(float(v)) and float(v) > 0 for v in states)
    # a resumed model has the decoder's state outputs (1 + obs_dim) in its checkpoint
    assert Trainer.load(tmp_path / "run").algorithm.objective.net[-1].out_features == 1 + 4
