"""The diagnostic scripts under scripts/ on tiny runs."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from lcsac.cli import main

ROOT = Path(__file__).resolve().parents[1]


def script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def train(out: Path, env: str) -> Path:
    fields = ["max_episode_steps=20", "update_start=1000", "eval_every=1000", "hidden_sizes=[16,16]", "threads=1"]
    assert main(["train", "--algo", "sac", "--env", env, "--steps", "60", "--out", str(out),
                 *[a for f in fields for a in ("--set", f)]]) == 0
    return out


def test_velocity_tracking_reads_each_episode_target_and_velocity(tmp_path: Path):
    t = script("velocity_tracking").tracking(train(tmp_path / "vel", "metarl/cheetah-vel-v5"), 4)
    assert t["step"] == 60 and len(t["target"]) == len(t["velocity"]) == 4
    assert np.all((t["target"] >= 0) & (t["target"] <= 3)) and len(set(t["target"])) == 4  # one draw an episode
    assert t["slope"] == pytest.approx(np.polyfit(t["target"], t["velocity"], 1)[0])
    assert t["error"] == pytest.approx(np.mean(np.abs(t["velocity"] - t["target"])))


def test_velocity_tracking_refuses_a_task_without_a_target_velocity(tmp_path: Path):
    with pytest.raises(SystemExit, match="not a target-velocity task"):
        script("velocity_tracking").tracking(train(tmp_path / "pg", "lcsac/PointGoal-v0"), 2)
