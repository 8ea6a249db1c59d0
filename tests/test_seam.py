"""The algorithm seam: a fourth algorithm defined here (SAC on the previous observation, a frame stack of
two) trains, evaluates, acts step by step, checkpoints and exports through the same trainer with no other
module changed; and the trainer, evaluation, policy and export hold no algorithm's name or branch on one."""

import ast
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from torch import nn

from lcsac import Trainer
from lcsac.algorithms import register
from lcsac.algorithms.sac import SoftActorCritic
from lcsac.config import ALGORITHMS
from lcsac.evaluation.export import META_FILE, export_policy

SRC = Path(__file__).resolve().parents[1] / "src" / "lcsac"


class PreviousObservation:
    """The context of a frame stack of two: the previous observation (zeros at an episode's start)."""

    probed = False

    def __init__(self, obs_dim: int) -> None:
        self.obs_dim = obs_dim
        self.context = np.zeros(obs_dim, np.float32)

    def reset(self) -> np.ndarray:
        self.context = np.zeros(self.obs_dim, np.float32)
        return self.context

    def push(self, obs, act, rew: float) -> np.ndarray:
        self.context = np.asarray(obs, np.float32).ravel().copy()
        return self.context

    def refresh(self) -> np.ndarray:
        return self.context

    def like(self, encoder):
        raise NotImplementedError

    @property
    def state(self):
        return None

    def torch_step(self) -> nn.Module:
        return PreviousObservationStep(self.obs_dim)


class PreviousObservationStep(nn.Module):
    def __init__(self, obs_dim: int) -> None:
        super().__init__()
        self.obs_dim = obs_dim
        self.register_buffer("start_h", torch.zeros(1, obs_dim))

    def forward(self, prev, h, c, first):
        frame = torch.where(first[:, None], torch.zeros_like(prev[:, : self.obs_dim]), prev[:, : self.obs_dim])
        return frame, frame[:, None], c


@pytest.fixture
def frame_stack():
    @register
    class FrameStackSAC(SoftActorCritic):
        name = "toy-frame-stack"

        def context_size(self) -> int:
            return self.obs_dim

        def new_history(self, training: bool) -> PreviousObservation:
            return PreviousObservation(self.obs_dim)

    yield FrameStackSAC
    del ALGORITHMS["toy-frame-stack"]


def test_a_toy_algorithm_trains_evaluates_acts_resumes_and_exports_through_the_trainer(frame_stack, tiny,
                                                                                        tmp_path):
    cfg = tiny(algo="toy-frame-stack", steps=400, update_start=100, eval_every=200)
    model = Trainer(cfg)
    before = [p.detach().clone() for p in model.algorithm.actor.parameters()]
    rows = model.learn(out=tmp_path / "run", progress=False)
    assert [r["step"] for r in rows] == [0, 200, 400] and all(np.isfinite(r["return_mean"]) for r in rows)
    assert any(not torch.equal(a, b) for a, b in zip(before, model.algorithm.actor.parameters(), strict=True))
    assert model.algorithm.rl_buffer.context.shape[1] == 2  # it stored its own contexts
    train_csv = (tmp_path / "run" / "train.csv").read_text().splitlines()
    assert train_csv[0].startswith("step,loss_q,loss_pi") and len(train_csv) > 1

    loaded = Trainer.load(tmp_path / "run", resume=True, steps=500)  # its checkpoint, with its buffers
    assert isinstance(loaded.algorithm, frame_stack) and len(loaded.algorithm.rl_buffer) == 400
    loaded.learn(out=tmp_path / "run", progress=False)
    assert loaded.step == 500

    # step by step in a loop of one's own, and exported: the same actions as the policy's
    meta = export_policy(model.algorithm, tmp_path / "policy.pt2")
    assert meta["algo"] == "toy-frame-stack"
    with zipfile.ZipFile(tmp_path / "policy.pt2") as z:
        assert json.loads(next(z.read(n) for n in z.namelist() if n.endswith(META_FILE)))["obs_dim"] == 2
    program = torch.export.load(str(tmp_path / "policy.pt2")).module()
    policy, env = model.policy(), model.eval_env
    obs, _ = env.reset(seed=1)
    policy.reset(obs)
    h = c = torch.zeros(1, *meta["state_shape"])
    prev, first = torch.zeros(1, 2 + 2 + 1), torch.ones(1, dtype=torch.bool)
    for _ in range(5):
        action = policy.act(obs)
        exported, h, c = program(torch.as_tensor(obs, dtype=torch.float32)[None], prev, h, c, first)
        np.testing.assert_allclose(exported[0].detach().numpy(), action, atol=1e-6)
        next_obs, reward, *_ = env.step(action)
        prev = torch.as_tensor(np.concatenate([obs, action, [reward]]), dtype=torch.float32)[None]
        first = torch.zeros(1, dtype=torch.bool)
        policy.observe(reward, next_obs)
        obs = next_obs


@pytest.mark.parametrize("module", ["training/trainer.py", "evaluation/evaluate.py", "evaluation/policy.py",
                                    "evaluation/export.py"])
def test_the_loop_evaluation_policy_and_export_name_no_algorithm(module):
    tree = ast.parse((SRC / module).read_text())
    names = set(ALGORITHMS) | {"sb3-ppo", "sb3-ddpg", "sb3-td3", "sb3-sac"}
    found = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value in names]
    assert not found, f"{module} names an algorithm: {found}"
    # no branch on which algorithm runs: nothing reaches for a part only some algorithms have
    parts = {"rsac", "encoder", "context_buffer", "rl_buffer", "encoders", "recurrent", "uses_context"}
    reached = [n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr in parts]
    assert not reached, f"{module} reaches for {reached}"
