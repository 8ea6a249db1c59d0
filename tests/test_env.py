import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import lcsac  # noqa: F401  (registers the environment)
from lcsac.envs import POINT_GOAL_ID


def test_point_goal_passes_env_checker():
    check_env(gym.make(POINT_GOAL_ID).unwrapped)


def test_goals_reward_and_truncation():
    env = gym.make(POINT_GOAL_ID)
    goals = env.unwrapped.goals
    assert goals.shape == (10, 2)
    assert np.allclose(np.linalg.norm(goals, axis=1), 1.0) and (goals[:, 1] >= -1e-9).all()
    seen = set()
    for episode in range(60):
        obs, info = env.reset(seed=episode)
        assert np.array_equal(obs, np.zeros(2, np.float32))  # the goal is not in the observation
        seen.add(info["goal"])
        goal = goals[info["goal"]]
        for t in range(50):
            obs, rew, terminated, truncated, _ = env.step(np.array([1.0, 5.0]))  # clipped to [-1, 1]
            assert np.allclose(obs, np.minimum(0.1 * (t + 1), 2.0), atol=1e-6)
            assert np.isclose(rew, -np.linalg.norm(obs.astype(np.float64) - goal), atol=1e-6)
            assert not terminated and truncated == (t == 49)
    assert seen == set(range(10))
