"""Using a trained agent: the step-by-step policy, rollouts to look at, and the export that runs without lcsac."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from lcsac import Config, Trainer
from lcsac.cli import main
from lcsac.evaluation.evaluate import evaluate, make_eval_env
from lcsac.evaluation.export import export_policy
from lcsac.evaluation.policy import PolicyUsageError


def trained(tiny, algo, **fields):
    model = Trainer(tiny(algo=algo, steps=400, update_start=150, segment_batch_size=2, eval_every=10_000, **fields))
    model.learn()
    return model


def policy_actions(model, episodes, seed_env=None):
    """Actions of model.policy() on a fresh evaluation env (seeded like evaluate's)."""
    env = seed_env or make_eval_env(model.config)
    policy, actions = model.policy(), []
    for _ in range(episodes):
        obs, _ = env.reset()
        policy.reset(obs)
        done = False
        while not done:
            action = policy.act(obs)
            actions.append(action)
            obs, reward, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
            if not done:
                policy.observe(reward, obs)
    return np.array(actions)


# SAC, LC-SAC (windows of contexts in flight), raw-history SAC (the last K transitions), rsac (carried state)
ALGOS = [("sac", {}), ("lcsac", {}), ("sac", {"history_length": 2}), ("rsac", {})]


@pytest.mark.parametrize("algo, fields", ALGOS)
def test_the_step_by_step_policy_acts_as_evaluate_does(tiny, algo, fields):
    model = trained(tiny, algo, **fields)
    recorded = []
    act = model.algorithm.act

    def recording(obs, context, deterministic=False):
        a = act(obs, context, deterministic)
        recorded.append(a)
        return a

    model.algorithm.act = recording
    evaluate(model.algorithm, make_eval_env(model.config), episodes=3)
    model.algorithm.act = act
    ours = policy_actions(model, 3)
    assert len(ours) == 150
    np.testing.assert_array_equal(ours, np.array(recorded))


def test_misuse_is_refused_with_a_message(tiny):
    policy = trained(tiny, "lcsac").policy()
    with pytest.raises(PolicyUsageError, match="before reset"):
        policy.act(np.zeros(2))
    policy.reset(np.zeros(2, np.float32))
    with pytest.raises(PolicyUsageError, match="before act"):
        policy.observe(0.0, np.zeros(2))
    policy.act(np.zeros(2, np.float32))
    with pytest.raises(PolicyUsageError, match="twice without observe"):
        policy.act(np.zeros(2, np.float32))
    with pytest.raises(PolicyUsageError, match=r"shape \(3,\), this agent takes \(2,\)"):
        policy.observe(-1.0, np.zeros(3))
    with pytest.raises(PolicyUsageError, match="finite"):
        policy.observe(float("nan"), np.zeros(2))
    policy.observe(-1.0, np.ones(2))
    with pytest.raises(PolicyUsageError, match="differs from the observation"):
        policy.act(np.zeros(2))  # not the observation it was told about
    policy.act(np.ones(2))


def test_rollout_picture_has_one_trajectory_per_episode(tiny, tmp_path, capsys):
    model = Trainer(tiny(steps=300, update_start=150, eval_every=10_000))
    model.learn(out=tmp_path / "run")
    from lcsac.evaluation import rollout

    episodes = rollout.run_episodes(model.policy(), model.eval_env, 4)
    fig = rollout.plot_point_trajectories(episodes, model.eval_env, "t")
    paths = [line for line in fig.axes[0].lines if len(line.get_xdata()) > 1]
    assert len(paths) == 4
    for line, ep in zip(paths, episodes, strict=True):
        np.testing.assert_allclose(line.get_xydata(), np.array([o[:2] for o in ep.observations]))
        assert len(line.get_xdata()) == 51  # the start and 50 steps
    assert main(["rollout", str(tmp_path / "run"), "--episodes", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 3 and (tmp_path / "run" / "rollout.png").stat().st_size > 10_000


def video_frames(path: Path) -> tuple[tuple[int, int], str, int]:
    """(width, height), codec and frame count of a video, read back with FFmpeg."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    return meta["size"], meta["codec"], sum(1 for _ in reader)


def test_mujoco_rollout_writes_an_mp4_with_one_frame_per_step_and_a_gif_by_option(tiny, tmp_path, capsys):
    run = tmp_path / "hc"
    Trainer(tiny(algo="sac", env="HalfCheetah-v5", steps=30, update_start=1000, max_episode_steps=10,
               eval_every=10_000, eval_episodes=1)).learn(out=run)
    code = main(["rollout", str(run), "--episodes", "2"])  # no GL backend fails here: the set-up installs one
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert video_frames(run / "rollout.mp4") == ((320, 240), "h264", 2 * 11)  # each episode: start + 10 steps
    assert json.loads(captured.out)["frames"] == 22
    assert main(["rollout", str(run), "--episodes", "1", "--out", str(tmp_path / "r.gif")]) == 0
    from PIL import Image

    with Image.open(tmp_path / "r.gif") as gif:
        assert gif.n_frames == 11
    assert main(["rollout", str(run), "--out", str(tmp_path / "r.avi")]) == 2
    assert "a video (.mp4, .gif)" in capsys.readouterr().err


@pytest.mark.slow
def test_a_metaworld_episode_as_mp4_is_a_valid_video_under_2_mb(tmp_path, capsys):
    run = tmp_path / "reach"
    Trainer(Config(algo="sac", env="metaworld/reach-v3-10", steps=30, update_start=1000, eval_every=10_000,
                   eval_episodes=1, hidden_sizes=[32, 32], threads=1)).learn(out=run)
    assert main(["rollout", str(run), "--episodes", "1"]) == 0, capsys.readouterr().err
    assert video_frames(run / "rollout.mp4") == ((320, 240), "h264", 501)  # the start and 500 steps
    assert (run / "rollout.mp4").stat().st_size < 2 * 2**20


EXPORTED = """
import json, sys
sys.modules["lcsac"] = None  # lcsac cannot be imported here
import torch
extra = {"lcsac.json": ""}
program = torch.export.load(sys.argv[1], extra_files=extra)
meta = json.loads(extra["lcsac.json"])
policy = program.module()
steps = json.load(open(sys.argv[2]))
h = c = torch.zeros(1, *meta["state_shape"])
prev = torch.zeros(1, meta["obs_dim"] + meta["act_dim"] + 1)
actions = []
for step in steps:
    first = torch.tensor([step["first"]])
    action, h, c = policy(torch.tensor([step["obs"]]), prev, h, c, first)
    actions.append(action[0].tolist())
    prev = torch.tensor([step["obs"] + action[0].tolist() + [step["reward"]]])
print(json.dumps(actions))
"""


@pytest.mark.parametrize("algo, fields", ALGOS)
def test_the_export_runs_without_lcsac_and_gives_the_same_actions(tiny, tmp_path, algo, fields):
    model = trained(tiny, algo, **fields)
    export_policy(model.algorithm, tmp_path / "policy.pt2")
    env, policy, steps, expected = make_eval_env(model.config), model.policy(), [], []
    for _ in range(2):
        obs, _ = env.reset()
        policy.reset(obs)
        first, done = True, False
        while not done:
            action = policy.act(obs)
            expected.append(action)
            next_obs, reward, terminated, truncated, _ = env.step(action)
            steps.append({"obs": obs.tolist(), "reward": float(reward), "first": first})
            done, first = terminated or truncated, False
            if not done:
                policy.observe(reward, next_obs)
            obs = next_obs
    (tmp_path / "steps.json").write_text(json.dumps(steps))
    (tmp_path / "run.py").write_text(EXPORTED)
    result = subprocess.run([sys.executable, str(tmp_path / "run.py"), str(tmp_path / "policy.pt2"),
                             str(tmp_path / "steps.json")], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    np.testing.assert_allclose(np.array(json.loads(result.stdout)), np.array(expected), atol=1e-6)
    extra = {"lcsac.json": ""}
    torch.export.load(tmp_path / "policy.pt2", extra_files=extra)
    meta = json.loads(extra["lcsac.json"])  # what a caller feeding it from the raw env is told
    env = make_eval_env(model.config)
    assert meta["observation_space"]["shape"] == list(env.observation_space.shape)
    assert meta["action_space"]["low"] == env.action_space.low.tolist()
    assert meta["history_length"] == fields.get("history_length", 0)
    kind = {"lcsac": "encoder", "rsac": "encoder"}.get(algo, "raw" if fields else "none")
    assert meta["history"]["kind"] == kind
    if kind == "raw":
        assert meta["history"]["history_length"] == 2 and meta["state_shape"] == [2, env.observation_space.shape[0]
                                                                                  + env.action_space.shape[0] + 1]


def test_policy_runs_on_cuda_where_there_is_one(tiny):
    if not torch.cuda.is_available():
        pytest.skip("no CUDA device here")
    model = trained(tiny, "lcsac", device="cuda")
    assert policy_actions(model, 1).shape == (50, 2)


def test_without_a_gl_backend_rollout_says_so_in_one_line(tiny, tmp_path, capsys, monkeypatch):
    import mujoco

    run = tmp_path / "hc"
    Trainer(tiny(algo="sac", env="HalfCheetah-v5", steps=20, update_start=1000, max_episode_steps=10,
               eval_every=10_000, eval_episodes=1)).learn(out=run)

    def no_gl(*args, **kwargs):
        raise RuntimeError("Failed to initialize OpenGL")

    monkeypatch.setattr(mujoco, "Renderer", no_gl)
    assert main(["rollout", str(run), "--episodes", "1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no OpenGL backend" in err and "libosmesa6" in err
    assert not (run / "rollout.gif").exists()


class _TaskInView:
    """Two-step episodes whose task is 1, 2, 3, … in turn from a seeded reset; obs = [task], reward −|a − task|."""

    def __init__(self):
        self.task, self.t = 0, 0

    def reset(self, seed=None):
        self.task, self.t = (0 if seed is not None else self.task) + 1, 0
        return np.array([float(self.task)]), {}

    def step(self, action):
        self.t += 1
        return np.array([float(self.task)]), -abs(float(action[0]) - self.task), False, self.t == 2, {}


class _ActsOnItsContext:
    """An agent whose action is its context, which is 0 on the first step and the obs after it."""

    class _History:
        probed = False  # a probe would need a hidden task of its own

        def reset(self):
            return np.zeros(1, np.float32)

        def push(self, obs, act, rew):
            return np.asarray(obs, np.float32)

    def history(self, training):
        return self._History()

    def act(self, obs, context, deterministic):
        return np.asarray(context)


def test_swapping_contexts_costs_a_policy_what_acting_on_another_task_does():
    from lcsac.evaluation.evaluate import context_use

    result = context_use(_ActsOnItsContext(), _TaskInView(), episodes=3, reset_seed=0)
    # each pass: the seeded reset draws task 1, the episodes tasks 2-4. Own: −task on the first step
    # (c = 0), then exact (c = task): −2, −3, −4
    assert result["return_mean"] == pytest.approx(-3.0)
    # the same tasks again, acting with pass one's episode i + 1 contexts [0, 3], [0, 4], [0, 2]:
    # −2 − |3 − 2| = −3, −3 − |4 − 3| = −4, −4 − |2 − 4| = −6
    assert result["swapped"]["return_mean"] == pytest.approx(-13 / 3)
    assert result["swapped"]["return_std"] == pytest.approx(np.std([-3, -4, -6]))
    assert result["swap_loss_mean"] == pytest.approx(4 / 3)  # paired: losses 1, 1, 2
    assert result["swap_loss_se"] == pytest.approx(np.std([1, 1, 2], ddof=1) / np.sqrt(3))


def test_a_policy_that_ignores_its_context_loses_exactly_nothing(tiny):
    """Both passes replay the same episodes (the dynamics redrawn within them too), so the loss is paired."""
    from lcsac.evaluation.evaluate import context_use, make_eval_env

    model = Trainer(tiny(algo="lcsac", env="lcsac/PointDynamics-v0?every=7"))
    agent, env = model.algorithm, make_eval_env(model.config)
    blind = type("Blind", (), {"history": agent.history,
                               "act": lambda self, obs, context, deterministic: agent.act(obs, 0 * context, True)})()
    result = context_use(blind, env, episodes=4, reset_seed=5)
    assert result["swap_loss_mean"] == 0.0 and result["swapped"]["return_mean"] == result["return_mean"]
    seeing = context_use(agent, env, episodes=4, reset_seed=5)  # the untrained actor does read c
    assert seeing["return_mean"] != result["return_mean"] and seeing["swap_loss_mean"] != 0.0


def test_eval_swap_contexts_through_the_cli(tiny, tmp_path, capsys):
    for algo, out in (("lcsac", "run"), ("sac", "sac")):
        Trainer(tiny(algo=algo, steps=400, update_start=150, eval_every=10_000)).learn(tmp_path / out, progress=False)
    assert main(["eval", str(tmp_path / "run"), "--episodes", "3", "--swap-contexts"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert main(["eval", str(tmp_path / "run"), "--episodes", "3"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert {k: row[k] for k in plain} == plain  # the first pass is the ordinary evaluation
    assert set(row["swapped"]) == {"return_mean", "return_std", "success_mean"}
    assert row["swap_loss_mean"] == pytest.approx(row["return_mean"] - row["swapped"]["return_mean"])
    assert main(["eval", str(tmp_path / "sac"), "--swap-contexts"]) == 2
    assert "nothing to swap" in capsys.readouterr().err
    assert main(["eval", str(tmp_path / "run"), "--episodes", "1", "--swap-contexts"]) == 2
