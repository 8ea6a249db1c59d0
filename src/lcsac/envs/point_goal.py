"""`lcsac/PointGoal-v0`: a pure-NumPy hidden-goal task that separates LC-SAC from SAC in minutes.

A point starts at the origin; every episode picks one of `n_goals` goals spread over the upper half of
the unit circle. The goal is not observed: only the reward (minus the distance to it) tells which one it
is, so a memoryless policy can at best head for a compromise point, while a policy that reads its recent
transitions (the context) can identify the goal after a step or two and go straight to it.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np


class PointGoalEnv(gym.Env):
    """2-D point, hidden goal; actions in [-1, 1]^2 move the point by at most `step_size` per axis."""

    metadata = {"render_modes": []}

    def __init__(self, n_goals: int = 10, episode_steps: int = 50, step_size: float = 0.1) -> None:
        if n_goals < 1 or episode_steps < 1 or step_size <= 0:
            raise ValueError("PointGoal needs n_goals >= 1, episode_steps >= 1 and step_size > 0")
        angles = np.linspace(0.0, math.pi, n_goals) if n_goals > 1 else np.array([math.pi / 2])
        self.goals = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        self.episode_steps = episode_steps
        self.step_size = step_size
        self.observation_space = gym.spaces.Box(-2.0, 2.0, shape=(2,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._pos = np.zeros(2)
        self._goal = self.goals[0]
        self.hidden_task_dim = 2  # info["hidden_task"]: the goal (x, y)
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._goal_index = int(self.np_random.integers(len(self.goals)))
        self._goal = self.goals[self._goal_index]
        self._pos = np.zeros(2)
        self._t = 0
        return self._pos.astype(np.float32), self._info()

    def _info(self) -> dict[str, Any]:
        return {"goal": self._goal_index, "hidden_task": self._goal.astype(np.float32)}

    def step(self, action):
        move = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0) * self.step_size
        self._pos = np.clip(self._pos + move, -2.0, 2.0)
        self._t += 1
        dx, dy = self._pos[0] - self._goal[0], self._pos[1] - self._goal[1]
        reward = -math.sqrt(dx * dx + dy * dy)
        truncated = self._t >= self.episode_steps
        return self._pos.astype(np.float32), reward, False, truncated, self._info()
