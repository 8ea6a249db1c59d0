"""lcsac/PointDynamics-v0: hidden rotation and gain of the action, on hand-computed steps."""

import math

import numpy as np
import pytest

from lcsac import envs
from lcsac.envs import EnvError


def test_a_step_moves_the_point_by_the_rotated_scaled_action():
    env = envs.make("lcsac/PointDynamics-v0")
    obs, info = env.reset(seed=0)
    theta, gain = math.radians(info["angle"]), info["gain"]
    goal = obs[2:]
    np.testing.assert_allclose(info["hidden_task"], [math.cos(theta), math.sin(theta), math.log(gain)], atol=1e-6)
    obs, reward, terminated, truncated, _ = env.step(np.array([1.0, 0.0]))
    expected = 0.1 * gain * np.array([math.cos(theta), math.sin(theta)])  # R(θ)·(1, 0)
    np.testing.assert_allclose(obs[:2], expected, atol=1e-6)
    np.testing.assert_allclose(obs[2:], goal)  # the goal is observed and stays
    assert reward == pytest.approx(-np.linalg.norm(expected - goal), abs=1e-6)
    assert not terminated and not truncated
    obs2, *_ = env.step(np.array([0.0, 2.0]))  # clipped to (0, 1): R(θ)·(0, 1) = (-sin θ, cos θ)
    np.testing.assert_allclose(obs2[:2] - obs[:2], 0.1 * gain * np.array([-math.sin(theta), math.cos(theta)]),
                               atol=1e-6)


def test_hand_computed_case_with_a_known_draw():
    env = envs.make("lcsac/PointDynamics-v0?goal=fixed&angle=90&gain=2:2").unwrapped
    env.reset(seed=1)
    env._theta = math.pi / 2  # a quarter turn: (1, 0) moves up, at twice the step
    obs, reward, *_ = env.step(np.array([1.0, 0.0]))
    np.testing.assert_allclose(obs, [0.0, 0.2], atol=1e-7)
    assert reward == pytest.approx(-0.8)
    assert env.observation_space.shape == (2,)


def test_every_k_redraws_the_dynamics_within_an_episode_and_the_draws_cover_the_range():
    env = envs.make("lcsac/PointDynamics-v0?every=5")
    _, info = env.reset(seed=3)
    tasks = [info["hidden_task"]]
    for _ in range(50):
        tasks.append(env.step(np.zeros(2))[-1]["hidden_task"])
    tasks = np.array(tasks)
    changes = np.flatnonzero(np.abs(np.diff(tasks, axis=0)).sum(1) > 0) + 1
    assert list(changes) == [5, 10, 15, 20, 25, 30, 35, 40, 45]  # steps 1-5 under one draw, 6-10 the next …
    per_episode = envs.make("lcsac/PointDynamics-v0")
    angles, gains = [], []
    for seed in range(300):
        info = per_episode.reset(seed=seed)[1]
        angles.append(info["angle"])
        gains.append(info["gain"])
    assert min(angles) < -150 and max(angles) > 150 and 0.5 <= min(gains) < 0.6 and 1.8 < max(gains) <= 2.0


@pytest.mark.parametrize("bad, message", [("angle=200", "0 to 180"), ("gain=2:1", "LOW <= HIGH"),
                                          ("goal=hidden", "visible, fixed"), ("n_goals=3", "unknown option"),
                                          ("every=0", ">= 1")])
def test_bad_options_are_refused_in_one_line(bad, message):
    with pytest.raises(EnvError, match=message):
        envs.make(f"lcsac/PointDynamics-v0?{bad}")
