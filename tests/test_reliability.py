"""Exact resume, atomic checkpoints, safe loading and clear stops (nothing lost)."""

import csv
import os
import pickle
import signal
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np
import pytest
import torch

from lcsac import Trainer
from lcsac.cli import main
from lcsac.training import checkpoint
from lcsac.training.checkpoint import CheckpointError
from lcsac.training.trainer import TrainingError

CLI = [sys.executable, "-m", "lcsac.cli"]
# Episodes of PointGoal are 50 steps, so a checkpoint lands exactly every `checkpoint_every` steps.
SMALL = ["--set", "hidden_sizes=[16,16]", "--set", "encoder_hidden=8", "--set", "update_start=200",
         "--set", "context_update_every=250", "--set", "eval_every=500", "--set", "eval_episodes=2",
         "--set", "batch_size=16", "--set", "buffer_size=5000",
         "--set", "threads=1", "--set", "context_warmup_updates=10"]


def read_rows(path, drop=("wall_s", "steps_per_s")):
    with open(path) as f:
        return [{k: v for k, v in row.items() if k not in drop} for row in csv.DictReader(f)]


def final_parameters(run):
    state, _, _ = checkpoint.load(run / "checkpoint", with_arrays=False)
    return state["agent"]


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["lcsac", "rsac"])
def test_sigkill_after_a_checkpoint_then_resume_equals_a_straight_run(algo, tmp_path):
    straight, killed = tmp_path / "straight", tmp_path / "killed"
    args = ["train", "--algo", algo, "--steps", "2000", "--seed", "4", *SMALL, "--set", "checkpoint_every=1000",
            "--set", "segment_batch_size=2"]
    subprocess.run([*CLI, *args, "--out", str(straight)], check=True, capture_output=True)

    proc = subprocess.Popen([*CLI, *args, "--out", str(killed)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    meta = killed / "checkpoint" / "meta.json"
    deadline = time.time() + 120
    while not meta.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    assert checkpoint.load(killed / "checkpoint", with_arrays=False)[1]["step"] == 1000
    assert (killed / ".lock").exists()  # the killed writer's lock is left behind: resume takes it over

    resumed = subprocess.run([*CLI, "train", "--resume", str(killed)], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert read_rows(straight / "eval.csv") == read_rows(killed / "eval.csv")
    assert read_rows(straight / "train.csv") == read_rows(killed / "train.csv")
    a, b = final_parameters(straight), final_parameters(killed)
    assert {"sac", "encoder" if algo == "lcsac" else "rsac_encoders"} <= set(a)
    for part in (k for k in a if "optimizer" not in k):
        for name, value in a[part].items():
            assert torch.equal(value, b[part][name]), (part, name)


def test_resume_can_extend_a_finished_run_and_refuses_other_changes(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["train", "--algo", "sac", "--steps", "300", "--out", str(run), *SMALL]) == 0
    assert main(["train", "--resume", str(run), "--set", "lr=0.1"]) == 2
    assert "may change only" in capsys.readouterr().err
    assert main(["train", "--resume", str(run), "--steps", "400"]) == 0
    assert [int(r["step"]) for r in read_rows(run / "eval.csv")] == [0, 300, 400]
    # a config.yaml edited behind the checkpoint's back is refused, naming what differs
    text = (run / "config.yaml").read_text().replace("gamma: 0.99", "gamma: 0.5")
    (run / "config.yaml").write_text(text)
    assert main(["train", "--resume", str(run)]) == 2
    assert "gamma: checkpoint 0.99, now 0.5" in capsys.readouterr().err


def test_a_save_cut_short_leaves_the_previous_checkpoint_loadable(tiny, tmp_path, monkeypatch):
    model = Trainer(tiny(steps=300, checkpoint_every=100))
    model.learn(out=tmp_path / "run")
    ckpt = tmp_path / "run" / "checkpoint"
    good_step = checkpoint.load(ckpt, with_arrays=False)[1]["step"]
    real_replace = os.replace

    def interrupted(src, dst):  # the old checkpoint has been moved aside; the kill comes now
        if str(src).endswith(".tmp"):
            raise KeyboardInterrupt
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        model.save(ckpt)
    monkeypatch.setattr(os, "replace", real_replace)
    assert not (ckpt / "meta.json").exists() and (tmp_path / "run" / "checkpoint.old" / "meta.json").exists()
    assert checkpoint.load(ckpt)[1]["step"] == good_step
    resumed = Trainer.load(tmp_path / "run", resume=True, steps=400)
    resumed.learn(out=tmp_path / "run")
    assert resumed.step == 400 and checkpoint.load(ckpt)[1]["step"] == 400


class Payload:
    """Unpickling this runs code: it creates a marker file."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.mark.parametrize("victim", ["agent.pt", "buffers.npz", "meta.json"])
def test_a_malicious_pickle_in_a_checkpoint_is_refused_and_runs_nothing(victim, tiny, tmp_path):
    Trainer(tiny(steps=100)).learn(out=tmp_path / "run")
    marker = tmp_path / "pwned"
    (tmp_path / "run" / "checkpoint" / victim).write_bytes(pickle.dumps(Payload(str(marker))))
    with pytest.raises(CheckpointError, match="refused"):
        Trainer.load(tmp_path / "run", resume=True)
    assert main(["eval", str(tmp_path / "run")]) == 2 or victim == "buffers.npz"
    assert not marker.exists()


class NaNAfter(gym.Wrapper):
    def __init__(self, env, at):
        super().__init__(env)
        self.t, self.at = 0, at

    def step(self, action):
        obs, rew, term, trunc, info = self.env.step(action)
        self.t += 1
        if self.t == self.at:
            obs = np.array([np.nan, 0.0], dtype=np.float32)
        return obs, rew, term, trunc, info


def test_nan_observation_stops_the_run_naming_step_and_quantity(tiny, tmp_path):
    model = Trainer(tiny(steps=1000, checkpoint_every=100))
    model.env = NaNAfter(model.env, at=333)
    with pytest.raises(TrainingError, match=r"step 333: non-finite observation"):
        model.learn(out=tmp_path / "run")
    _, meta, _ = checkpoint.load(tmp_path / "run" / "checkpoint")
    assert meta["step"] == 300  # the last good checkpoint is intact
    assert Trainer.load(tmp_path / "run", resume=True).step == 300


def test_eval_of_a_run_stopped_early_says_so(tiny, tmp_path, capsys):
    model = Trainer(tiny(steps=1000, checkpoint_every=100))
    model.env = NaNAfter(model.env, at=333)
    with pytest.raises(TrainingError):
        model.learn(out=tmp_path / "run")
    capsys.readouterr()
    assert main(["eval", str(tmp_path / "run"), "--episodes", "1"]) == 0
    assert "stopped at step 300 of 1000" in capsys.readouterr().err
    finished = tmp_path / "finished"
    Trainer(tiny(steps=100)).learn(out=finished)
    capsys.readouterr()
    assert main(["eval", str(finished), "--episodes", "1"]) == 0
    assert "stopped at step" not in capsys.readouterr().err


def test_nan_loss_stops_the_run(tiny, tmp_path):
    model = Trainer(tiny(steps=1000, checkpoint_every=200, update_start=100))
    real = model.algorithm.sac_update

    def poisoned(batch):
        stats = real(batch)
        if model.step >= 450:
            stats["loss_q"] = torch.tensor(float("nan"))
        return stats

    model.algorithm.sac_update = poisoned
    with pytest.raises(TrainingError, match=r"step 450: non-finite loss_q"):
        model.learn(out=tmp_path / "run")
    assert checkpoint.load(tmp_path / "run" / "checkpoint")[1]["step"] == 400


class Exploding(gym.Env):
    """20-step episodes; the 300th step taken by any instance raises."""

    observation_space = gym.spaces.Box(-1, 1, (2,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    steps_taken = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(2, np.float32), {}

    def step(self, action):
        self.t += 1
        Exploding.steps_taken += 1
        if Exploding.steps_taken == 300:
            raise RuntimeError("simulator exploded")
        return np.zeros(2, np.float32), 0.0, False, self.t == 20, {}


def test_an_environment_that_raises_is_reported_with_id_and_step(tiny, capsys):
    gym.register("lcsac-test/Exploding-v0", entry_point=Exploding)
    code = main(["train", "--env", "lcsac-test/Exploding-v0", "--steps", "1000", "--set", "update_start=1000"])
    err = capsys.readouterr().err
    # the step-0 evaluation takes 10 episodes x 20 steps, so the 300th step is training step 100
    assert code == 1 and "lcsac-test/Exploding-v0 raised at step 100" in err and "simulator exploded" in err
    Exploding.steps_taken = 0
    code = main(["train", "--env", "lcsac-test/Exploding-v0", "--steps", "1000", "--set", "update_start=1000",
                 "--set", "eval_episodes=20"])
    assert code == 1 and "raised at step 0 (evaluation)" in capsys.readouterr().err


def test_unwritable_or_full_output_is_reported_before_training(tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["train", "--out", str(blocker / "run"), "--steps", "10"]) == 2
    assert "cannot write there" in capsys.readouterr().err
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**9, 10**9, 1000))
    assert main(["train", "--out", str(tmp_path / "full"), "--steps", "10"]) == 2
    assert "MiB free" in capsys.readouterr().err


def test_ctrl_c_saves_a_checkpoint_at_the_episode_end_and_the_run_resumes(tmp_path):
    run = tmp_path / "run"
    args = [*CLI, "train", "--algo", "sac", "--steps", "20000", "--out", str(run), *SMALL]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(read_rows(run / "train.csv") if (run / "train.csv").exists() else []) < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert f"lcsac train --resume {run}" in err
    meta = checkpoint.load(run / "checkpoint", with_arrays=False)[1]
    assert 300 <= meta["step"] < 20000 and meta["step"] % 50 == 0 and not meta["mid_episode"]
    resumed = subprocess.run([*CLI, "train", "--resume", str(run), "--steps", str(meta["step"] + 100)],
                             capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert int(read_rows(run / "eval.csv")[-1]["step"]) == meta["step"] + 100


def test_a_checkpoint_of_another_format_is_refused_saying_so(tiny, tmp_path):
    Trainer(tiny(steps=100)).learn(out=tmp_path / "run")
    meta_path = tmp_path / "run" / "checkpoint" / "meta.json"
    import json

    meta = json.loads(meta_path.read_text())
    meta.update(format_version=1, lcsac_version="0.0.1")
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"format 1 \(written by lcsac 0.0.1\) is not format 3"):
        Trainer.load(tmp_path / "run")
